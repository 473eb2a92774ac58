"""The padded batch of scenes that every ``Predictor`` takes.

Shapes (B scenes, N agents padded per batch, T_h history steps, T_f future steps, D = ``layout.STATE_DIM``,
C = 3 context channels (density, vx, vy), P = patch side in cells):

- ``history`` [B, N, T_h, D], ``history_mask`` [B, N, T_h]: the observed states, oldest first; the last step is
  the prediction time t0. World coordinates (the scene's frame), metres and radians.
- ``agent_mask`` [B, N]: real agents (``False`` = padding). A real agent is observed at t0.
- ``future`` [B, N, T_f, D], ``future_mask`` [B, N, T_f]: ground truth (training and evaluation only).
- ``length``, ``width`` [B, N] metres (NaN = unknown); ``kind`` [B, N] ``AgentKind`` codes.
- ``context_history`` [B, N, T_h, C, P, P] and ``context_future`` [B, N, T_f, C, P, P]: agent-centred,
  heading-aligned patches of the density map and velocity field (zeros where masked), or ``None``.
- ``context_valid`` [B]: whether the scene had a context map (``False``: the patches are zeros and the model must
  not rely on them).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import torch
from torch import Tensor


@dataclass(frozen=True)
class SceneBatch:
    history: Tensor
    history_mask: Tensor
    agent_mask: Tensor
    length: Tensor
    width: Tensor
    kind: Tensor
    future: Tensor | None = None
    future_mask: Tensor | None = None
    context_history: Tensor | None = None
    context_future: Tensor | None = None
    context_valid: Tensor | None = None

    def __post_init__(self) -> None:
        if self.history.dim() != 4:
            raise ValueError(f"history must be [B, N, T_h, D], got shape {tuple(self.history.shape)}")
        b, n, t_h, _ = self.history.shape
        if self.history_mask.shape != (b, n, t_h):
            raise ValueError(f"history_mask must be {(b, n, t_h)}, got {tuple(self.history_mask.shape)}")
        for name in ("agent_mask", "length", "width", "kind"):
            if getattr(self, name).shape != (b, n):
                raise ValueError(f"{name} must be {(b, n)}, got {tuple(getattr(self, name).shape)}")
        if (self.future is None) != (self.future_mask is None):
            raise ValueError("future and future_mask come together")
        if self.future is not None and (self.future.shape[:2] != (b, n) or self.future.dim() != 4):
            raise ValueError(f"future must be [{b}, {n}, T_f, D], got {tuple(self.future.shape)}")

    @property
    def batch_size(self) -> int:
        return self.history.shape[0]

    @property
    def num_agents(self) -> int:
        return self.history.shape[1]

    @property
    def history_steps(self) -> int:
        return self.history.shape[2]

    def to(self, device: torch.device | str) -> SceneBatch:
        moved = {f.name: (v.to(device) if isinstance(v := getattr(self, f.name), Tensor) else v) for f in fields(self)}
        return SceneBatch(**moved)

    def without_future(self) -> SceneBatch:
        """The batch as a predictor sees it at test time: no ground truth."""
        return replace(self, future=None, future_mask=None, context_future=None)
