"""Decoders: a GRU whose outputs drive either the kinematic bicycle cell or a sum of displacements.

Both decode in the agent's t0 frame (origin at its last observed position, x axis along its heading); the model
transforms the poses back to world coordinates.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor, nn

from wagdat.dynamics import BicycleState, rollout_bicycle_states, steering_bound, wrap_angle
from wagdat.layout import ACCEL, STEER_RATE


def saturate(
    raw: Tensor, max_accel: float, max_decel: float, max_steer_rate: float, first_step_rate_scale: float = 1.0
) -> Tensor:
    """Map raw GRU outputs to bounded controls with scaled tanh (differentiable, strictly inside the bounds).

    Args:
        raw: [..., 2] unbounded; [..., T, 2] with ``first_step_rate_scale``.
        max_accel: m/s^2 (upper bound of the acceleration).
        max_decel: m/s^2, positive (the acceleration's lower bound is ``-max_decel``).
        max_steer_rate: rad/s (bound of |steering rate|).
        first_step_rate_scale: the first step's steering-rate bound is this times ``max_steer_rate``, as
            ``scale * max_steer_rate * tanh(raw / scale)``: the same slope at 0 as the other steps
            (``DecoderConfig.first_step_steer_rate_scale``).

    Returns:
        [..., 2] (``layout.CONTROL_FIELDS``): acceleration in (-max_decel, max_accel), steering rate in
        (-max_steer_rate, max_steer_rate) (the first step's scaled). A raw output of 0 gives zero controls.
    """
    rate_bound: Tensor | float = max_steer_rate
    if first_step_rate_scale != 1.0:
        scale = torch.ones(raw.shape[-2], dtype=raw.dtype, device=raw.device)  # [T]
        scale[0] = first_step_rate_scale
        raw = torch.stack([raw[..., ACCEL], raw[..., STEER_RATE] / scale], dim=-1)
        rate_bound = max_steer_rate * scale
    t = torch.tanh(raw)
    a = t[..., ACCEL]
    # Asymmetric bounds around 0: tanh scaled by max_accel above 0 and by max_decel below.
    accel = torch.where(a >= 0, a * max_accel, a * max_decel)
    rate = t[..., STEER_RATE] * rate_bound
    return torch.stack([accel, rate], dim=-1)


class _GRUCore(nn.Module):
    """GRU fed ``x`` at the first step and zeros after (or ``x`` at every step), then a linear head."""

    def __init__(self, in_dim: int, hidden: int, out_dim: int, input_every_step: bool) -> None:
        super().__init__()
        self.in_dim, self.hidden, self.input_every_step = in_dim, hidden, input_every_step
        self.gru = nn.GRU(in_dim, hidden, batch_first=True)
        self.head = nn.Linear(hidden, out_dim)
        # Without gradients the zero-input GRU runs _zero_input_gru_no_grad; False keeps the training path
        # (benchmarks/inference_speed.py times one against the other).
        self.fast_inference = True

    def forward(self, x: Tensor, steps: int) -> Tensor:
        """``x [M, in_dim]`` -> ``[M, steps, out_dim]``."""
        if self.input_every_step:
            out, _ = self.gru(x[:, None].expand(-1, steps, -1))  # [M, T, hidden]
        elif self.fast_inference and not torch.is_grad_enabled():
            out = self._zero_input_gru_no_grad(x, steps)
        else:
            out = self._zero_input_gru(x, steps)
        return self.head(out)

    def _zero_input_gru(self, x: Tensor, steps: int) -> Tensor:
        """``nn.GRU`` on the sequence ``[x, 0, 0, ...]`` from ``h = 0``, written out with the same weights.

        After the first step the input gates are just ``b_ih``, so the input projection runs once instead of T
        times, and the reset and update gates' share of ``b_ih`` joins the hidden projection's bias; at the first
        step ``h = 0``, so the hidden projection is just ``b_hh`` there. About twice as fast as ``nn.GRU`` on CPU
        (measured, forward + backward), the same results to float rounding.
        """
        hid = self.hidden
        outs = [self._first_state(x)]
        w_hh, bias_h, b_in = self._recurrence(1.0)
        for _ in range(1, steps):
            # split, not slices: the backward pass of a split is one concatenation, that of each slice a zeroed
            # [M, 3H] tensor plus a copy (measured: 14 ms of a 390 ms training step).
            gh_rz, gh_n = torch.addmm(bias_h, outs[-1], w_hh).split([2 * hid, hid], dim=1)  # [M, 2H], [M, H]
            r, z = torch.sigmoid(gh_rz).split(hid, dim=1)
            n = torch.tanh(torch.addcmul(b_in, r, gh_n))
            outs.append(torch.lerp(n, outs[-1], z))  # (1 - z) * n + z * h
        return torch.stack(outs, dim=1)  # [M, T, H]

    def _zero_input_gru_no_grad(self, x: Tensor, steps: int) -> Tensor:
        """``_zero_input_gru`` without autograd: each step writes its state into the output in place, and the n
        gate's tanh is computed as ``tanh(a) = 2 sigmoid(2 a) - 1`` with its weights and biases doubled once.

        torch's tanh costs ~3x its sigmoid per element on the CPU (measured: 0.56 against 0.15 ms over 1184 x 128),
        and the final stack of the T states is a copy of the whole output; together they were about half of the
        GRU's time outside its matrix products (which are compute-bound), measured over 1184 rows. The same
        results to float rounding (about 1e-7 in the states).
        """
        hid = self.hidden
        out = torch.empty(x.shape[0], steps, hid, dtype=x.dtype, device=x.device)  # [M, T, H]
        out[:, 0] = self._first_state(x)
        w_hh, bias_h, b_in = self._recurrence(2.0)
        minus_one = torch.tensor(-1.0, dtype=x.dtype, device=x.device)
        for t in range(1, steps):
            h = out[:, t - 1]
            gh = torch.addmm(bias_h, h, w_hh)  # [M, 3H], the n part doubled
            rz = torch.sigmoid(gh[:, : 2 * hid])
            r, z = rz[:, :hid], rz[:, hid:]
            s = torch.sigmoid_(torch.addcmul(b_in, r, gh[:, 2 * hid :]))  # sigmoid(2 a)
            torch.lerp(torch.add(minus_one, s, alpha=2.0), h, z, out=out[:, t])  # n = 2 s - 1
        return out

    def _first_state(self, x: Tensor) -> Tensor:
        """The state after the first step, fed ``x [M, in_dim]`` from ``h = 0``: ``h' = (1 - z) * n`` with the
        hidden projection just ``b_hh``. Gate order r, z, n; the reset and update gates in one op each."""
        g, hid = self.gru, self.hidden
        b_hh = g.bias_hh_l0
        gi_rz, gi_n = torch.addmm(g.bias_ih_l0, x, g.weight_ih_l0.t()).split([2 * hid, hid], dim=1)
        b_rz, b_n = b_hh.split([2 * hid, hid])
        r, z = torch.sigmoid(gi_rz + b_rz).split(hid, dim=1)
        n = torch.tanh(torch.addcmul(gi_n, r, b_n))
        return n - z * n

    def _recurrence(self, n_scale: float) -> tuple[Tensor, Tensor, Tensor]:
        """The weights of every step after the first (input zero, so the input part of every gate is ``b_ih``
        alone): ``W_hh^T [H, 3H]``, the bias added to the hidden projection ``[3H]`` (the reset and update gates'
        share of ``b_ih`` joined to ``b_hh``), and the n gate's input bias ``[H]``; the n gate's parts times
        ``n_scale`` (2 for the no-grad path's tanh through a sigmoid)."""
        g, hid = self.gru, self.hidden
        b_ih, b_hh, w = g.bias_ih_l0, g.bias_hh_l0, g.weight_hh_l0
        if n_scale != 1.0:
            w = torch.cat([w[: 2 * hid], n_scale * w[2 * hid :]])
        bias_h = torch.cat([b_ih[: 2 * hid] + b_hh[: 2 * hid], n_scale * b_hh[2 * hid :]])
        return w.t(), bias_h, n_scale * b_ih[2 * hid :]


class BicycleDecoder(nn.Module):
    """GRU -> saturation -> kinematic bicycle cell.

    Shapes:
        x [M, in_dim], initial ``BicycleState`` fields [M] (own frame: x = y = psi = 0), l_f, l_r [M]
        -> poses [M, T, 3], controls [M, T, 2], speeds [M, T].
    """

    def __init__(
        self,
        in_dim: int,
        hidden: int = 128,
        input_every_step: bool = False,
        max_accel: float = 4.0,
        max_decel: float = 8.0,
        max_steer_rate: float = 1.0,
        max_steer: float = 0.6,
        substeps: int = 2,
        max_lat_accel: float | None = 4.0,
        scale_steer_rate: bool = False,
        max_yaw_rate: float | None = None,
        initial_steer_offset: float = 0.0,
        steer_input_dim: int | None = None,
        first_step_steer_rate_scale: float = 1.0,
        early_control_steps: int = 0,
    ) -> None:
        super().__init__()
        self.core = _GRUCore(in_dim, hidden, 2, input_every_step)
        # With early_control_steps = E > 0: a linear map of the input (history encoding and latent) added to the
        # GRU's raw outputs of the first E steps (DecoderConfig.early_control_steps). Zero-initialised: a warm start
        # decodes as before.
        self.early_control: nn.Linear | None = None
        self.early_control_steps = early_control_steps
        if early_control_steps > 0:
            self.early_control = nn.Linear(in_dim, 2 * early_control_steps)
            nn.init.zeros_(self.early_control.weight)
            nn.init.zeros_(self.early_control.bias)
        # The steering angle at t0 is not observed: the model starts from the one the last heading difference
        # implies, plus, with initial_steer_offset > 0, a learned offset within +-initial_steer_offset (scaled
        # down with the speed's steering bound, see forward) from the first steer_input_dim features of the input
        # (the model passes the history encoding's: the present's steering is no property of the sampled future;
        # fed the latent too, the offset followed the posterior's z in training and scattered the prior's samples,
        # RESULTS.md), clipped to the speed's steering bound.
        # Zero-initialised: it starts as the estimate.
        self.initial_steer_offset = initial_steer_offset
        self.steer_input_dim = in_dim if steer_input_dim is None else steer_input_dim
        self.initial_steer: nn.Linear | None = None
        if initial_steer_offset > 0:
            self.initial_steer = nn.Linear(self.steer_input_dim, 1)
            nn.init.zeros_(self.initial_steer.weight)
            nn.init.zeros_(self.initial_steer.bias)
        # CPU inference rolls the bicycle out on numpy arrays (see forward); False keeps torch (benchmarks).
        self.numpy_inference = True
        self.scale_steer_rate = scale_steer_rate
        self.max_accel, self.max_decel, self.max_steer_rate = max_accel, max_decel, max_steer_rate
        self.max_steer, self.substeps, self.max_lat_accel = max_steer, substeps, max_lat_accel
        self.max_yaw_rate = max_yaw_rate
        self.first_step_steer_rate_scale = first_step_steer_rate_scale
        # Zero initial controls: the untrained decoder rolls the bicycle on at constant speed and steering.
        # Even a small random head (std 1e-2) integrates, over 10 steps of 0.5 s, to metres of error on every
        # agent (measured: ADE 6.9 m against 2.0 m with a zero head on a training batch), which the first
        # hundreds of updates then spend undoing. The head's weights still get gradients from the GRU state.
        nn.init.zeros_(self.core.head.weight)
        nn.init.zeros_(self.core.head.bias)

    def initial_delta(self, x: Tensor, v: Tensor, delta: Tensor, l_f: Tensor, l_r: Tensor) -> Tensor:
        """The steering angle the rollout starts from ``[M]``: ``delta`` plus the learned offset (when there is
        one) from the first ``steer_input_dim`` features of ``x`` ``[M, >= steer_input_dim]``, clipped."""
        if self.initial_steer is None:
            return delta
        bound = steering_bound(v, l_f + l_r, self.max_steer, self.max_lat_accel, self.max_yaw_rate)
        # A share of the steering range the speed allows, as the lateral-jerk steering rate: an offset in
        # radians would reach the whole bound at highway speed (0.017 rad at 25 m/s) with a tiny output.
        share = torch.tanh(self.initial_steer(x[:, : self.steer_input_dim])[:, 0])
        offset = share * bound * (self.initial_steer_offset / self.max_steer)
        return torch.maximum(torch.minimum(delta + offset, bound), -bound)

    def forward(
        self, x: Tensor, initial: BicycleState, l_f: Tensor, l_r: Tensor, steps: int, dt: float
    ) -> tuple[Tensor, Tensor, Tensor]:
        raw = self.core(x, steps)  # [M, T, 2]
        if self.early_control is not None:
            e = min(self.early_control_steps, steps)
            early = self.early_control(x).view(-1, self.early_control_steps, 2)[:, :e]  # [M, E, 2]
            raw = torch.cat([raw[:, :e] + early, raw[:, e:]], dim=1)
        if self.initial_steer is not None:
            delta = self.initial_delta(x, initial.v, initial.delta, l_f, l_r)
            initial = BicycleState(x=initial.x, y=initial.y, psi=initial.psi, v=initial.v, delta=delta)
        # A first step's scaled rate bound keeps the slope at 0, so a model trained without it keeps its small
        # corrections (a faster first correction of the estimated steering, DecoderConfig).
        rates = (self.max_steer_rate, self.first_step_steer_rate_scale)
        controls = saturate(raw, self.max_accel, self.max_decel, *rates)
        limits = (self.max_steer, self.substeps, self.max_lat_accel, self.scale_steer_rate, self.max_yaw_rate)
        if torch.is_grad_enabled() or controls.device.type != "cpu" or not self.numpy_inference:
            poses, states = rollout_bicycle_states(initial, controls, dt, l_f, l_r, *limits)
            return poses, controls, torch.stack([s.v for s in states], dim=-1)  # speeds [M, T]
        # CPU inference: the same equations on numpy arrays, 1.6-2x faster over 500 rows (10 steps x 2 sub-steps:
        # 3.1-3.9 ms against 1.8-2.0 ms measured; torch's per-operation overhead dominates at that size), the same
        # to float rounding.
        init_np = BicycleState(**{k: getattr(initial, k).numpy() for k in ("x", "y", "psi", "v", "delta")})
        poses_np, states_np = rollout_bicycle_states(init_np, controls.numpy(), dt, l_f.numpy(), l_r.numpy(), *limits)
        speeds = torch.from_numpy(np.stack([s.v for s in states_np], -1))
        return torch.from_numpy(poses_np), controls, speeds


class DisplacementDecoder(nn.Module):
    """GRU -> per-step displacement (metres, own frame), summed into positions; heading from the motion.

    With ``cv_residual`` the GRU predicts the residual on top of the constant-velocity step
    ``(v0 dt, 0)`` (our addition, see ``DecoderConfig``). The heading of a step that moves less than
    ``min_step_m`` repeats the previous heading (the direction of a tiny displacement is noise).

    Shapes:
        x [M, in_dim], v0 [M] (m/s along the agent's heading) -> poses [M, T, 3].
    """

    def __init__(
        self,
        in_dim: int,
        hidden: int = 128,
        input_every_step: bool = False,
        position_scale: float = 1.0,
        cv_residual: bool = True,
        min_step_m: float = 0.05,
    ) -> None:
        super().__init__()
        self.core = _GRUCore(in_dim, hidden, 2, input_every_step)
        self.position_scale, self.cv_residual, self.min_step_m = position_scale, cv_residual, min_step_m
        if cv_residual:
            nn.init.normal_(self.core.head.weight, std=1e-2)
            nn.init.zeros_(self.core.head.bias)

    def forward(self, x: Tensor, v0: Tensor, steps: int, dt: float) -> Tensor:
        step = self.core(x, steps) * self.position_scale  # [M, T, 2] metres
        if self.cv_residual:
            step = step + torch.stack([v0 * dt, torch.zeros_like(v0)], dim=-1)[:, None, :]
        xy = step.cumsum(dim=1)  # [M, T, 2]
        # The heading is read off the motion and carries no gradient (atan2's is undefined at a zero step).
        motion = step.detach()
        moved = motion.norm(dim=-1) >= self.min_step_m  # [M, T]
        heading = torch.atan2(motion[..., 1], motion[..., 0])
        headings = []
        prev = torch.zeros_like(v0)
        for t in range(steps):
            prev = torch.where(moved[:, t], heading[:, t], prev)
            headings.append(prev)
        psi = wrap_angle(torch.stack(headings, dim=1))  # [M, T]
        return torch.cat([xy, psi[..., None]], dim=-1)
