"""Linear-regression baseline (``lr``): least-squares straight line through the valid observed positions.

Per agent, x(t) and y(t) are fitted independently as ``a + b t`` over the valid history steps (ordinary least
squares, closed form, vectorised) and evaluated at the future times. With a single valid step the slope falls
back to the t0 state's velocity (speed and heading) and the line passes through p(t0). The heading is the
direction of the slope (the last heading when the slope is ~0).
"""

from __future__ import annotations

import torch
from torch import Tensor

from wagdat.baselines.common import (
    check_kind,
    check_num_samples,
    fit_history,
    last_state,
    resolve_horizon,
    state_velocity,
)
from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, XY
from wagdat.predictor import PredictorInfo, Randomness, SampleMode

_STANDSTILL = 0.05  # m/s: below it the slope's direction is meaningless


class LinearRegression:
    """Least-squares linear extrapolation (deterministic; the same trajectory for every sample).

    Args:
        dt: seconds per step; history_steps: T_h used; horizon_steps: T_f; kind: ``vehicle`` or ``pedestrian``.
    """

    name = "lr"

    def __init__(self, dt: float, history_steps: int, horizon_steps: int, kind: str) -> None:
        if dt <= 0 or history_steps < 1 or horizon_steps < 1:
            raise ValueError(f"need dt > 0 and steps >= 1, got dt={dt}, {history_steps}, {horizon_steps}")
        self.info = PredictorInfo(self.name, check_kind(kind), dt, history_steps, horizon_steps)

    def fit(self, history: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
        """Intercept at t0 [B, N, 2] and slope [B, N, 2] (m/s); time measured from t0."""
        t_h = history.shape[2]
        t = (torch.arange(t_h, dtype=history.dtype, device=history.device) - (t_h - 1)) * self.info.dt  # [T_h]
        w = mask.to(history.dtype)  # [B, N, T_h]
        n = w.sum(-1).clamp(min=1)  # [B, N]
        t_mean = (w * t).sum(-1) / n  # [B, N]
        p = history[..., XY]  # [B, N, T_h, 2]
        p_mean = (w[..., None] * p).sum(-2) / n[..., None]  # [B, N, 2]
        dt_c = (t - t_mean[..., None]) * w  # [B, N, T_h]
        sxx = (dt_c**2).sum(-1)  # [B, N]
        sxy = (dt_c[..., None] * (p - p_mean[:, :, None])).sum(-2)  # [B, N, 2]
        ok = (w.sum(-1) >= 2) & (sxx > 0)
        slope = torch.where(ok[..., None], sxy / sxx.clamp(min=1e-12)[..., None], state_velocity(history))
        intercept = torch.where(ok[..., None], p_mean - slope * t_mean[..., None], last_state(history)[..., XY])
        return intercept, slope

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """[B, N, K, T_f, 3] poses; padding agents zeros."""
        check_num_samples(num_samples)
        steps = resolve_horizon(horizon_steps, self.info.horizon_steps)
        hist, mask = fit_history(batch, self.info.history_steps)
        a, b = self.fit(hist, mask)
        t = torch.arange(1, steps + 1, dtype=hist.dtype, device=hist.device) * self.info.dt
        xy = a[:, :, None] + t[:, None] * b[:, :, None]  # [B, N, T, 2]
        moving = torch.linalg.vector_norm(b, dim=-1) > _STANDSTILL
        psi = torch.where(moving, torch.atan2(b[..., 1], b[..., 0]), last_state(hist)[..., HEADING])  # [B, N]
        out = torch.cat([xy, psi[:, :, None, None].expand(-1, -1, steps, 1)], -1)
        out = out[:, :, None].expand(-1, -1, num_samples, -1, -1).contiguous()
        return torch.where(batch.agent_mask[:, :, None, None, None], out, torch.zeros_like(out))
