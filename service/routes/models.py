"""What the service serves."""

from __future__ import annotations

from fastapi import APIRouter

from service.deps import StateDep
from service.errors import ApiError
from service.schemas import ErrorResponse, Limits, ModelDescription, ModelsResponse

router = APIRouter(tags=["models"])


@router.get(
    "/v1/models",
    response_model=ModelsResponse,
    summary="Every served model with its version, kind, time grid, context maps and limits",
    responses={503: {"model": ErrorResponse, "description": "models not loaded yet"}},
)
async def list_models(state: StateDep) -> ModelsResponse:
    registry = state.registry
    if registry is None or not state.ready:
        raise ApiError(503, [], "the models are still loading", "not_ready", {"Retry-After": "1"})
    s = state.settings
    out = []
    for name, model in registry.models.items():
        info = model.info
        limits = Limits(
            max_scenes=s.max_scenes,
            max_agents_per_scene=s.max_agents,
            max_samples=s.max_samples,
            max_horizon_steps=info.horizon_steps,
            max_history_points=s.max_history_points,
            max_body_bytes=s.max_body_bytes,
            max_predicted_points=s.max_predicted_points,
        )
        out.append(
            ModelDescription(
                name=name,
                version=info.version,
                architecture=info.name,
                kind=info.kind,
                dt=info.dt,
                history_steps=info.history_steps,
                horizon_steps=info.horizon_steps,
                uses_context=info.uses_context,
                context_maps=sorted(model.context_maps) if model.patch_spec is not None else [],
                sample_select=model.sample_select,
                sample_order=model.sample_order,
                sample_noise=model.sample_noise,
                default=name == registry.default_model,
                limits=limits,
            )
        )
    return ModelsResponse(default_model=registry.default_model, models=out)
