"""Fakes and clients for the service tests: small predictors that satisfy ``wagdat.predictor.Predictor``."""

from __future__ import annotations

import threading
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

import httpx
import pytest
import torch
from torch import Tensor

from service.main import create_app
from service.registry import ModelRegistry, ServedModel
from service.settings import Settings
from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, SPEED, XY
from wagdat.predictor import PredictorInfo, Randomness, SampleMode, agent_normal


class FakeCVM:
    """Constant velocity along the t0 heading, plus N(0, noise^2) on x and y per sample and step.

    Records every batch it sees (``calls``) and the ``sample_select`` of each pass (``selects``), and can hold each
    forward pass on ``gate`` (an Event) to test queues. ``sample_select`` (default ``None``: the choice is not
    offered) is the one it announces, as Social-WaGDAT does; it samples the same way whatever the call asks.
    """

    def __init__(
        self,
        name: str = "fake",
        dt: float = 0.5,
        history_steps: int = 4,
        horizon_steps: int = 6,
        noise: float = 0.1,
        sample_select: str | None = None,
    ) -> None:
        self.info = PredictorInfo(
            name=name, kind="vehicle", dt=dt, history_steps=history_steps, horizon_steps=horizon_steps
        )
        self.noise = noise
        self.sample_select = sample_select
        self.calls: list[SceneBatch] = []
        self.selects: list[str | None] = []
        self.gate: threading.Event | None = None
        self.fail_if: Callable[[SceneBatch], bool] | None = None

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
        sample_select: str | None = None,
    ) -> Tensor:
        self.calls.append(batch)
        self.selects.append(sample_select)
        if self.gate is not None:
            self.gate.wait(10)
        if self.fail_if is not None and self.fail_if(batch):
            raise RuntimeError("fake failure")
        t_f = horizon_steps or self.info.horizon_steps
        last = batch.history[:, :, -1]  # [B, N, 4]
        b, n = last.shape[:2]
        step = torch.arange(1, t_f + 1, dtype=torch.float32) * self.info.dt  # [T_f]
        direction = torch.stack([last[..., HEADING].cos(), last[..., HEADING].sin()], -1)  # [B, N, 2]
        xy = last[..., None, XY] + (last[..., SPEED, None, None] * direction[..., None, :]) * step[:, None]  # [B,N,T,2]
        xy = xy[:, :, None].expand(b, n, num_samples, t_f, 2)  # [B, N, K, T_f, 2]
        noise = agent_normal(generator, batch.agent_mask, (num_samples, t_f, 2), torch.float32) * self.noise
        xy = xy + noise
        heading = last[..., HEADING, None, None].expand(b, n, num_samples, t_f)
        out = torch.cat([xy, heading[..., None]], -1)  # [B, N, K, T_f, 3]
        return out * batch.agent_mask[:, :, None, None, None]


def make_registry(*models: Any, default: str | None = None) -> ModelRegistry:
    served = {m.info.name: ServedModel(name=m.info.name, predictor=m) for m in models}
    return ModelRegistry(models=served, default_model=default or next(iter(served)))


def agent(agent_id: str, history: list[list[float]], kind: str = "vehicle") -> dict[str, Any]:
    return {"agent_id": agent_id, "kind": kind, "history": history}


def body(scenes: list[list[dict[str, Any]]], **kw: Any) -> dict[str, Any]:
    return {"scenes": [{"scene_id": f"s{i}", "agents": a} for i, a in enumerate(scenes)], **kw}


@asynccontextmanager
async def client_for(settings: Settings, registry: ModelRegistry | None) -> AsyncIterator[httpx.AsyncClient]:
    """An in-process client with the app's lifespan running."""
    app = create_app(settings, registry)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://service") as client:
            client.app = app  # type: ignore[attr-defined]
            yield client


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
def fake() -> FakeCVM:
    return FakeCVM()


@pytest.fixture
def settings(tmp_path: Any) -> Settings:
    return Settings(model_dir=tmp_path, batch_window_ms=0.0)
