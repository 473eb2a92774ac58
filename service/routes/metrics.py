"""Prometheus metrics in the text exposition format."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest

from service.deps import StateDep

router = APIRouter(tags=["metrics"])

METRICS_EXAMPLE = "# HELP wagdat_queue_depth prediction requests waiting\n# TYPE wagdat_queue_depth gauge\n"


@router.get(
    "/metrics",
    summary="Prometheus metrics: requests, latency histograms, batch sizes, queue depth, errors by status",
    response_class=Response,
    responses={200: {"content": {"text/plain": {"schema": {"type": "string"}, "example": METRICS_EXAMPLE}}}},
)
async def metrics(state: StateDep) -> Response:
    if state.batcher is not None:
        state.metrics.queue_depth.set(state.batcher.depth)
    return Response(generate_latest(state.metrics.registry), media_type=CONTENT_TYPE_LATEST)
