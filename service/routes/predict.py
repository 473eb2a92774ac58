"""``POST /predict``: K sampled futures for every agent of every scene."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

import orjson
from fastapi import APIRouter, Request
from fastapi.responses import Response
from fastapi.routing import APIRoute
from pydantic import ValidationError

from service.batching import BatcherClosed, QueueFull, request_points
from service.convert import encode_base64
from service.deps import StateDep, get_state
from service.errors import ApiError
from service.pool import InferenceProcessDied
from service.registry import NonFinitePrediction
from service.schemas import ErrorResponse, PredictRequest, PredictResponse


class PredictRoute(APIRoute):
    """The route of ``/predict``: its body parsed and validated in one pass by pydantic's JSON parser when valid.

    FastAPI decodes a JSON body with the standard library, then validates the Python objects, then solves the
    route's dependencies: 0.9 ms of the 32-vehicle benchmark request (measured with timestamps along the request's
    path), a third of it saved by ``PredictRequest.model_validate_json`` on the raw bytes. Only a JSON body that
    validates takes this path; any other (a wrong content type, broken JSON, an invalid field) is handed to
    FastAPI's own handler unchanged, so every error answer is the one FastAPI builds. On a valid body the two
    agree (``tests/service/test_predict.py`` checks generated bodies). The OpenAPI document comes from the
    endpoint's signature as before.
    """

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        fastapi_handler = super().get_route_handler()

        async def handler(request: Request) -> Response:
            content_type = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
            if content_type == "application/json":
                try:
                    body = PredictRequest.model_validate_json(await request.body())
                except ValidationError:
                    return await fastapi_handler(request)  # the body is read once: Starlette keeps it
                return await predict(body, await get_state(request))
            return await fastapi_handler(request)

        return handler


router = APIRouter(tags=["predict"], route_class=PredictRoute)

ERROR_RESPONSES: dict[int | str, dict[str, object]] = {
    413: {"model": ErrorResponse, "description": "the body exceeds WAGDAT_MAX_BODY_BYTES"},
    422: {"model": ErrorResponse, "description": "a field is invalid; loc names it"},
    503: {"model": ErrorResponse, "description": "queue full or not ready: retry after Retry-After seconds"},
}


def _num_samples(body: PredictRequest, state: StateDep) -> int:
    # An absent num_samples is the contract's default of 20, lowered to the service's limit if that is smaller.
    if "num_samples" not in body.model_fields_set:
        return min(body.num_samples, state.settings.max_samples)
    return body.num_samples


def _check_limits(body: PredictRequest, state: StateDep, max_horizon: int) -> None:
    s = state.settings
    if _num_samples(body, state) > s.max_samples:
        raise ApiError(422, ["body", "num_samples"], f"at most {s.max_samples} samples", "limit_exceeded")
    if body.horizon_steps is not None and body.horizon_steps > max_horizon:
        raise ApiError(
            422,
            ["body", "horizon_steps"],
            f"at most the model's trained horizon of {max_horizon} steps",
            "limit_exceeded",
        )
    if len(body.scenes) > s.max_scenes:
        raise ApiError(422, ["body", "scenes"], f"at most {s.max_scenes} scenes per request", "limit_exceeded")
    for i, scene in enumerate(body.scenes):
        if len(scene.agents) > s.max_agents:
            raise ApiError(
                422, ["body", "scenes", i, "agents"], f"at most {s.max_agents} agents per scene", "limit_exceeded"
            )
        for j, agent in enumerate(scene.agents):
            if len(agent.history) > s.max_history_points:
                raise ApiError(
                    422,
                    ["body", "scenes", i, "agents", j, "history"],
                    f"at most {s.max_history_points} points per history",
                    "limit_exceeded",
                )


@router.post(
    "/predict",
    response_model=PredictResponse,
    summary="Sample K futures per agent",
    description=(
        "Histories are oldest first and spaced by the model's dt; samples come back in the request's coordinate "
        "frame, scenes and agents in request order. The same request with the same seed gives the same samples."
    ),
    responses=ERROR_RESPONSES,
)
async def predict(body: PredictRequest, state: StateDep) -> Response:
    registry, batcher = state.registry, state.batcher
    if registry is None or batcher is None or not state.ready or state.shutting_down:
        raise ApiError(503, [], "the service is starting or shutting down", "not_ready", {"Retry-After": "1"})
    model = registry.get(body.model)
    if model is None:
        known = ", ".join(sorted(registry.models))
        raise ApiError(422, ["body", "model"], f"unknown model {body.model!r} (served: {known})", "unknown_model")
    info = model.info
    if body.sample_select is not None and model.sample_select is None:
        raise ApiError(
            422,
            ["body", "sample_select"],
            f"model {model.name!r} offers no sample selection (its /v1/models sample_select is null): omit the field",
            "unsupported_option",
        )
    _check_limits(body, state, info.horizon_steps)
    horizon = body.horizon_steps if body.horizon_steps is not None else info.horizon_steps
    num_samples = _num_samples(body, state)
    points = request_points(body.scenes, num_samples, horizon)
    if points > state.settings.max_predicted_points:
        agents = sum(len(scene.agents) for scene in body.scenes)
        raise ApiError(
            422,
            ["body", "scenes"],
            f"{agents} agents x {num_samples} samples x {horizon} steps = {points} predicted points, more than the "
            f"service's limit of {state.settings.max_predicted_points} per request: send fewer agents or samples "
            "per request (or a shorter horizon_steps)",
            "limit_exceeded",
        )
    retry = {"Retry-After": str(state.settings.retry_after_s)}
    try:
        scenes = await batcher.submit(
            model, body.scenes, num_samples, horizon, body.seed, body.sample_select, body.mode
        )
    except QueueFull as exc:
        state.metrics.rejected.labels(reason="queue_full").inc()
        raise ApiError(503, [], f"the service is at capacity ({exc}): retry later", "queue_full", retry) from None
    except BatcherClosed:
        raise ApiError(503, [], "the service is shutting down", "not_ready", retry) from None
    except InferenceProcessDied as exc:
        raise ApiError(503, [], f"{exc}: retry later", "inference_process_died", retry) from None
    except NonFinitePrediction:
        raise ApiError(
            422,
            ["body", "scenes"],
            "the model produced non-finite values for these histories (coordinates or speeds out of its range)",
            "non_finite_prediction",
        ) from None
    if body.samples_encoding == "base64":
        scenes = encode_base64(scenes)
    payload = {
        "model": model.name,
        "model_version": info.version,
        "dt": info.dt,
        "horizon_steps": horizon,
        "num_samples": num_samples,
        "sample_select": body.sample_select or model.sample_select,
        "mode": body.mode,
        "scenes": scenes,
    }
    # Serialised here rather than through the response model: the samples are finite float64 arrays (checked in
    # samples_to_scenes), and validating ~10^5 numbers again would cost more than the forward pass of a small model.
    return Response(orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY), media_type="application/json")
