"""Helpers the baselines share: fitting the history window, agent frames, heading from motion.

Shapes: B scenes, N agents, T_h history steps, T_f future steps, D = ``layout.STATE_DIM``.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, SPEED, XY

KINDS = ("vehicle", "pedestrian")
# Below this displacement per step (metres) a heading from motion is noise: keep the previous heading.
MIN_STEP_FOR_HEADING = 1e-3


def check_kind(kind: str) -> str:
    if kind not in KINDS:
        raise ValueError(f"unknown agent kind {kind!r} (expected one of: {', '.join(KINDS)})")
    return kind


def check_extra(extra: dict, keys: tuple[str, ...] = ("dt", "history_steps", "horizon_steps")) -> None:
    missing = [k for k in keys if k not in extra]
    if missing:
        raise KeyError(f"extra lacks {', '.join(missing)}")


def fit_history(batch: SceneBatch, history_steps: int) -> tuple[Tensor, Tensor]:
    """The last ``history_steps`` observed steps: more are cut, fewer are left-padded as masked.

    Returns:
        history [B, N, history_steps, D] (zeros where masked), mask [B, N, history_steps].
    """
    hist, mask = batch.history, batch.history_mask & batch.agent_mask[:, :, None]
    t = hist.shape[2]
    if t >= history_steps:
        hist, mask = hist[:, :, t - history_steps :], mask[:, :, t - history_steps :]
    else:
        pad = history_steps - t
        hist = torch.cat([hist.new_zeros(*hist.shape[:2], pad, hist.shape[3]), hist], dim=2)
        mask = torch.cat([mask.new_zeros(*mask.shape[:2], pad), mask], dim=2)
    return torch.where(mask[..., None], hist, torch.zeros_like(hist)), mask


def resolve_horizon(requested: int | None, maximum: int) -> int:
    if requested is None:
        return maximum
    if not 1 <= requested <= maximum:
        raise ValueError(f"horizon_steps must be in 1..{maximum}, got {requested}")
    return requested


def check_num_samples(num_samples: int) -> None:
    if num_samples < 1:
        raise ValueError(f"num_samples must be >= 1, got {num_samples}")


def wrap_angle(a: Tensor) -> Tensor:
    """Angles wrapped to [-pi, pi)."""
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def last_state(history: Tensor) -> Tensor:
    """The state at t0 (the last step; a real agent is observed there). [B, N, T_h, D] -> [B, N, D]."""
    return history[:, :, -1]


def backward_velocity(history: Tensor, mask: Tensor, dt: float) -> tuple[Tensor, Tensor]:
    """Velocity from the last two valid observed steps (t0 and the latest valid one before it).

    Returns:
        velocity [B, N, 2] m/s (zeros where undefined), defined [B, N] bool (a valid step exists before t0).
    """
    t = history.shape[2]
    steps = torch.arange(t - 1, device=history.device)
    prev = torch.where(mask[:, :, :-1], steps, torch.full_like(steps, -1)).amax(-1)  # [B, N]
    defined = prev >= 0
    idx = prev.clamp(min=0)
    p_prev = history[:, :, :, XY].gather(2, idx[:, :, None, None].expand(-1, -1, 1, 2)).squeeze(2)
    gap = ((t - 1) - idx).to(history.dtype) * dt  # [B, N] seconds
    vel = (history[:, :, -1, XY] - p_prev) / gap[..., None]
    return torch.where(defined[..., None], vel, torch.zeros_like(vel)), defined


def state_velocity(history: Tensor) -> Tensor:
    """Velocity [B, N, 2] from the t0 state's speed and heading."""
    s = last_state(history)
    return s[..., SPEED, None] * torch.stack([torch.cos(s[..., HEADING]), torch.sin(s[..., HEADING])], -1)


def heading_from_motion(xy: Tensor, start_xy: Tensor, start_heading: Tensor) -> Tensor:
    """Heading of each step's displacement; kept from the previous step where the move is tiny.

    Args:
        xy: [..., T, 2] positions; start_xy: [..., 2] the position before step 0; start_heading: [...].

    Returns:
        [..., T] radians.
    """
    prev = torch.cat([start_xy[..., None, :], xy[..., :-1, :]], dim=-2)
    d = xy - prev
    moving = torch.linalg.vector_norm(d, dim=-1) > MIN_STEP_FOR_HEADING
    raw = torch.atan2(d[..., 1], d[..., 0])
    out = []
    h = start_heading
    for i in range(xy.shape[-2]):  # a loop over time steps, vectorised over agents and samples
        h = torch.where(moving[..., i], raw[..., i], h)
        out.append(h)
    return torch.stack(out, -1)


def rotation(angle: Tensor) -> Tensor:
    """Rotation matrices [..., 2, 2] for ``angle`` [...] (counter-clockwise)."""
    c, s = torch.cos(angle), torch.sin(angle)
    return torch.stack([torch.stack([c, -s], -1), torch.stack([s, c], -1)], -2)


def to_local(xy: Tensor, origin: Tensor, heading: Tensor) -> Tensor:
    """World points [B, N, ..., 2] into each agent's frame (origin [B, N, 2], x axis along heading [B, N])."""
    extra = xy.dim() - 3
    r = rotation(heading).view(*heading.shape, *([1] * extra), 2, 2)
    o = origin.view(*origin.shape[:2], *([1] * extra), 2)
    return ((xy - o)[..., None, :] @ r).squeeze(-2)  # row vector times R == R^T applied


def to_world(xy: Tensor, origin: Tensor, heading: Tensor) -> Tensor:
    """Inverse of ``to_local``."""
    extra = xy.dim() - 3
    r = rotation(heading).view(*heading.shape, *([1] * extra), 2, 2)
    o = origin.view(*origin.shape[:2], *([1] * extra), 2)
    return (r @ xy[..., None]).squeeze(-1) + o


def poses_from_xy(xy: Tensor, start_xy: Tensor, start_heading: Tensor, agent_mask: Tensor) -> Tensor:
    """World poses [B, N, K, T, 3] from positions [B, N, K, T, 2], heading from motion; padding agents zero.

    Args:
        start_xy: [B, N, 2] t0 positions; start_heading: [B, N] t0 headings; agent_mask: [B, N].
    """
    k = xy.shape[2]
    sx = start_xy[:, :, None].expand(-1, -1, k, -1)
    sh = start_heading[:, :, None].expand(-1, -1, k)
    heading = heading_from_motion(xy, sx, sh)
    out = torch.cat([xy, heading[..., None]], -1)
    return torch.where(agent_mask[:, :, None, None, None], out, torch.zeros_like(out))


def local_history_features(history: Tensor, mask: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Each agent's history in its own t0 frame (origin last position, x axis last heading).

    Returns:
        features [B, N, T_h, 6] (x, y, cos and sin of the relative heading, speed, valid flag; zeros where
        masked), origin [B, N, 2], heading [B, N].
    """
    s0 = last_state(history)
    origin, heading = s0[..., XY], s0[..., HEADING]
    xy = to_local(history[..., XY], origin, heading)  # [B, N, T_h, 2]
    rel = history[..., HEADING] - heading[..., None]
    feats = torch.cat(
        [
            xy,
            torch.cos(rel)[..., None],
            torch.sin(rel)[..., None],
            history[..., SPEED, None],
            mask[..., None].to(history.dtype),
        ],
        -1,
    )
    return feats * mask[..., None], origin, heading
