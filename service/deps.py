"""``Annotated`` dependencies shared by the routes."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from service.state import ServiceState


async def get_state(request: Request) -> ServiceState:
    # async: FastAPI runs a plain def dependency in its worker threads, a thread hop per request (0.4 ms of the
    # benchmark request's 25 in the service, measured with timestamps along the request's path).
    state: ServiceState = request.app.state.service
    return state


StateDep = Annotated[ServiceState, Depends(get_state)]
