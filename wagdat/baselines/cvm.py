"""Constant-velocity baselines: ``cvm`` (deterministic) and ``cvm-s`` (heading-perturbed samples).

Velocity at t0, chosen per agent kind:

- vehicles: the last observed state's ``speed`` and ``heading`` (SUMO and the recorder give both exactly, and
  they are current at t0, where a backward difference lags half a step in curves and when braking);
- pedestrians: the backward difference of the last two valid observed positions (their heading and speed are
  inferred from positions anyway), falling back to the state's speed and heading if only t0 is observed.

The prediction is ``p(t0 + j dt) = p(t0) + j dt v`` for j = 1..T_f; the heading is that of v (the last heading
when standing still).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from wagdat.baselines.common import (
    backward_velocity,
    check_kind,
    check_num_samples,
    fit_history,
    last_state,
    resolve_horizon,
    rotation,
    state_velocity,
)
from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, XY
from wagdat.predictor import PredictorInfo, Randomness, SampleMode, agent_normal

# Below this speed (m/s) the direction of v is meaningless: keep the observed heading.
_STANDSTILL = 0.05


class ConstantVelocity:
    """Constant-velocity model (``cvm``): one deterministic trajectory, repeated for every sample.

    Args:
        dt: seconds per step; history_steps: T_h used; horizon_steps: T_f; kind: ``vehicle`` or ``pedestrian``.
        use_state_velocity: take v from the t0 state (default for vehicles) instead of the backward difference.
    """

    name = "cvm"

    def __init__(
        self, dt: float, history_steps: int, horizon_steps: int, kind: str, use_state_velocity: bool | None = None
    ) -> None:
        if dt <= 0 or history_steps < 1 or horizon_steps < 1:
            raise ValueError(f"need dt > 0 and steps >= 1, got dt={dt}, {history_steps}, {horizon_steps}")
        self.info = PredictorInfo(self.name, check_kind(kind), dt, history_steps, horizon_steps)
        self.use_state_velocity = (kind == "vehicle") if use_state_velocity is None else use_state_velocity

    def velocity(self, history: Tensor, mask: Tensor) -> Tensor:
        """v at t0 [B, N, 2] from history [B, N, T_h, D] and mask [B, N, T_h]."""
        sv = state_velocity(history)
        if self.use_state_velocity:
            return sv
        bv, defined = backward_velocity(history, mask, self.info.dt)
        return torch.where(defined[..., None], bv, sv)

    def _extrapolate(self, batch: SceneBatch, velocity: Tensor, heading: Tensor, steps: int) -> Tensor:
        """Poses [B, N, K, T, 3] from v [B, N, K, 2] and the heading [B, N, K] to report when v is ~0."""
        hist, _ = fit_history(batch, self.info.history_steps)
        p0 = last_state(hist)[..., XY]  # [B, N, 2]
        t = torch.arange(1, steps + 1, dtype=hist.dtype, device=hist.device) * self.info.dt  # [T]
        xy = p0[:, :, None, None] + t[:, None] * velocity[:, :, :, None]  # [B, N, K, T, 2]
        moving = torch.linalg.vector_norm(velocity, dim=-1) > _STANDSTILL
        psi = torch.where(moving, torch.atan2(velocity[..., 1], velocity[..., 0]), heading)  # [B, N, K]
        out = torch.cat([xy, psi[..., None, None].expand(*psi.shape, steps, 1)], -1)
        return torch.where(batch.agent_mask[:, :, None, None, None], out, torch.zeros_like(out))

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """[B, N, K, T_f, 3] poses; the same trajectory for every sample; padding agents zeros."""
        check_num_samples(num_samples)
        steps = resolve_horizon(horizon_steps, self.info.horizon_steps)
        hist, mask = fit_history(batch, self.info.history_steps)
        v = self.velocity(hist, mask)[:, :, None].expand(-1, -1, num_samples, -1)
        psi = last_state(hist)[..., HEADING, None].expand(-1, -1, num_samples)
        return self._extrapolate(batch, v, psi, steps)


class CVMS(ConstantVelocity):
    """Sampled constant-velocity model (``cvm-s``, Schöller et al.'s CVM-S): v rotated by N(0, sigma) per sample.

    ``mode="mean"`` gives the unperturbed CVM for every sample.

    Args:
        heading_std: sigma in radians (default 25 degrees).
    """

    name = "cvm-s"

    def __init__(
        self,
        dt: float,
        history_steps: int,
        horizon_steps: int,
        kind: str,
        use_state_velocity: bool | None = None,
        heading_std: float = math.radians(25.0),
    ) -> None:
        super().__init__(dt, history_steps, horizon_steps, kind, use_state_velocity)
        if heading_std < 0:
            raise ValueError(f"heading_std must be >= 0, got {heading_std}")
        self.heading_std = heading_std

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """[B, N, K, T_f, 3] poses, K independent heading perturbations per agent."""
        check_num_samples(num_samples)
        steps = resolve_horizon(horizon_steps, self.info.horizon_steps)
        hist, mask = fit_history(batch, self.info.history_steps)
        b, n = hist.shape[:2]
        v = self.velocity(hist, mask)  # [B, N, 2]
        psi0 = last_state(hist)[..., HEADING]
        if mode == "mean":
            delta = hist.new_zeros(b, n, num_samples)
        else:
            delta = agent_normal(generator, batch.agent_mask, (num_samples,), hist.dtype)
            delta = delta.to(hist.device) * self.heading_std
        vk = (rotation(delta) @ v[:, :, None, :, None]).squeeze(-1)  # [B, N, K, 2]
        return self._extrapolate(batch, vk, psi0[:, :, None] + delta, steps)
