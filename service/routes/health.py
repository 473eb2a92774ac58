"""Liveness and readiness (GET, or HEAD for health checkers that send it)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from service.deps import StateDep
from service.schemas import HealthResponse

router = APIRouter(tags=["health"])


@router.head("/healthz", include_in_schema=False)
@router.get("/healthz", response_model=HealthResponse, summary="Liveness: 200 while the process runs")
async def healthz() -> HealthResponse:
    return HealthResponse(status="alive")


@router.head("/readyz", include_in_schema=False)
@router.get(
    "/readyz",
    response_model=HealthResponse,
    summary="Readiness: 200 once every model is loaded and warmed up; 503 before and while shutting down",
    responses={503: {"model": HealthResponse, "description": "starting or shutting down"}},
)
async def readyz(state: StateDep) -> JSONResponse:
    if state.ready and not state.shutting_down:
        return JSONResponse({"status": "ready"})
    status = "shutting down" if state.shutting_down else "starting"
    return JSONResponse({"status": status}, status_code=503, headers={"Retry-After": "1"})
