"""Synthetic scenes for the baseline tests: agents on arcs of constant speed and yaw rate."""

from __future__ import annotations

import math

import pytest
import torch

from wagdat.data.batch import SceneBatch
from wagdat.layout import AgentKind

DT = 0.5
T_H = 6
T_F = 8


def arc_batch(
    b: int = 2,
    n: int = 4,
    t_h: int = T_H,
    t_f: int = T_F,
    dt: float = DT,
    yaw_rate: float | None = None,
    generator: torch.Generator | None = None,
) -> SceneBatch:
    """Agents with random start, heading, speed in [2, 10] m/s and yaw rate (or the given one); the last agent
    of every scene is padding (garbage values, masked)."""
    g = generator or torch.Generator().manual_seed(1)
    t = torch.arange(t_h + t_f, dtype=torch.float32) * dt - (t_h - 1) * dt  # [T], t0 = 0
    x0 = torch.rand(b, n, 2, generator=g) * 40 - 20
    psi0 = (torch.rand(b, n, generator=g) * 2 - 1) * math.pi
    v = torch.rand(b, n, generator=g) * 8 + 2
    w = (torch.rand(b, n, generator=g) * 2 - 1) * 0.3 if yaw_rate is None else torch.full((b, n), yaw_rate)
    psi = psi0[..., None] + w[..., None] * t  # [B, N, T]
    safe_w = torch.where(w.abs() < 1e-6, torch.full_like(w, 1e-6), w)[..., None]
    straight = (w.abs() < 1e-6)[..., None]
    dx = torch.where(
        straight,
        v[..., None] * t * torch.cos(psi0[..., None]),
        v[..., None] / safe_w * (torch.sin(psi) - torch.sin(psi0[..., None])),
    )
    dy = torch.where(
        straight,
        v[..., None] * t * torch.sin(psi0[..., None]),
        -v[..., None] / safe_w * (torch.cos(psi) - torch.cos(psi0[..., None])),
    )
    states = torch.stack([x0[..., :1] + dx, x0[..., 1:] + dy, psi, v[..., None].expand_as(psi)], -1)
    agent_mask = torch.ones(b, n, dtype=torch.bool)
    agent_mask[:, -1] = False
    states[:, -1] = 1e3  # garbage in the padding agent: it must not leak anywhere
    hmask = agent_mask[:, :, None].expand(b, n, t_h).clone()
    fmask = agent_mask[:, :, None].expand(b, n, t_f).clone()
    return SceneBatch(
        history=states[:, :, :t_h].contiguous(),
        history_mask=hmask,
        agent_mask=agent_mask,
        length=torch.full((b, n), 4.5),
        width=torch.full((b, n), 1.8),
        kind=torch.full((b, n), int(AgentKind.VEHICLE), dtype=torch.int8),
        future=states[:, :, t_h:].contiguous(),
        future_mask=fmask,
    )


@pytest.fixture
def extra() -> dict:
    return {"dt": DT, "history_steps": T_H, "horizon_steps": T_F, "kind": "vehicle"}


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tiny models on a shared 2-core machine: intra-op threads only contend (measured ~30x slower under load)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
