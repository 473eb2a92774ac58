"""Synthetic ``SceneBatch``es (random but plausible trajectories and patches) for tests and benchmarks."""

from __future__ import annotations

import math

import torch

from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, SPEED, STATE_DIM, AgentKind, X, Y


def synthetic_batch(
    batch_size: int = 4,
    max_agents: int = 6,
    history_steps: int = 4,
    future_steps: int = 10,
    dt: float = 0.5,
    patch_size: int = 16,
    mean_agents: float | None = None,
    with_context: bool = True,
    with_future: bool = True,
    spread_m: float = 40.0,
    speed_mps: float = 8.0,
    missing_prob: float = 0.1,
    generator: torch.Generator | None = None,
) -> SceneBatch:
    """A padded batch of random scenes: agents drive at random speeds and gentle yaw rates.

    Args:
        batch_size: B.
        max_agents: N (the padded agent count); each scene has between 1 and N real agents (mean ``mean_agents``
            when given, else uniform).
        history_steps, future_steps: T_h, T_f.
        dt: seconds per step.
        patch_size: P of the random context patches.
        mean_agents: the mean number of real agents per scene.
        with_context: attach random patches (``context_valid`` random with 80 % True).
        with_future: attach the ground truth.
        spread_m: side of the square the agents start in, metres.
        speed_mps: mean speed.
        missing_prob: probability that a history step (except t0) or a future step is masked.
        generator: randomness.

    Returns:
        A ``SceneBatch`` in world coordinates; padding agents hold garbage (random values), masked out.
    """
    g = generator
    b, n, t_h, t_f = batch_size, max_agents, history_steps, future_steps
    t = t_h + t_f
    if mean_agents is None:
        counts = torch.randint(1, n + 1, (b,), generator=g)
    else:
        p = min(max((mean_agents - 1) / max(n - 1, 1), 0.0), 1.0)
        counts = 1 + (torch.rand(b, n - 1, generator=g) < p).sum(-1)
    agent_mask = torch.arange(n)[None] < counts[:, None]  # [B, N]
    start = (torch.rand(b, n, 2, generator=g) - 0.5) * spread_m
    heading0 = (torch.rand(b, n, generator=g) * 2 - 1) * math.pi
    speed = (speed_mps * (0.5 + torch.rand(b, n, generator=g))).clamp_min(0.0)
    yaw_rate = (torch.rand(b, n, generator=g) - 0.5) * 0.4  # rad/s
    accel = (torch.rand(b, n, generator=g) - 0.5) * 1.0  # m/s^2
    steps = torch.arange(t, dtype=torch.float32) * dt  # [T]
    heading = heading0[..., None] + yaw_rate[..., None] * steps  # [B, N, T]
    v = (speed[..., None] + accel[..., None] * steps).clamp_min(0.0)
    dxy = torch.stack([v * torch.cos(heading), v * torch.sin(heading)], dim=-1) * dt
    xy = start[:, :, None] + torch.cumsum(dxy, dim=2) - dxy[:, :, :1]
    states = torch.zeros(b, n, t, STATE_DIM)
    states[..., X], states[..., Y] = xy[..., 0], xy[..., 1]
    states[..., HEADING] = torch.atan2(torch.sin(heading), torch.cos(heading))
    states[..., SPEED] = v
    mask = (torch.rand(b, n, t, generator=g) >= missing_prob) & agent_mask[..., None]
    mask[:, :, t_h - 1] = agent_mask  # a real agent is observed at t0
    garbage = torch.randn(b, n, t, STATE_DIM, generator=g) * 1e3
    states = torch.where(agent_mask[..., None, None], states, garbage)
    length = torch.where(agent_mask, 3.5 + 2 * torch.rand(b, n, generator=g), torch.nan)
    length[:, 0] = torch.nan  # an unknown length in every scene
    kind = torch.full((b, n), int(AgentKind.VEHICLE), dtype=torch.int8)
    ctx_h = ctx_f = ctx_valid = None
    if with_context:
        ctx_h = torch.rand(b, n, t_h, 3, patch_size, patch_size, generator=g)
        ctx_f = torch.rand(b, n, t_f, 3, patch_size, patch_size, generator=g)
        ctx_valid = torch.rand(b, generator=g) < 0.8
    return SceneBatch(
        history=states[:, :, :t_h].contiguous(),
        history_mask=mask[:, :, :t_h].contiguous(),
        agent_mask=agent_mask,
        length=length,
        width=torch.where(agent_mask, torch.full((b, n), 1.8), torch.nan),
        kind=kind,
        future=states[:, :, t_h:].contiguous() if with_future else None,
        future_mask=mask[:, :, t_h:].contiguous() if with_future else None,
        context_history=ctx_h,
        context_future=ctx_f if with_future else None,
        context_valid=ctx_valid,
    )
