"""The kinematic bicycle model, written as its equations.

State ``(x, y, psi, v, delta)``: the reference point's position (metres), heading psi (radians,
counter-clockwise from +x), speed v (m/s) and steering angle delta (radians). Controls ``layout.CONTROL_FIELDS``:
acceleration a (m/s^2) and steering rate delta_dot (rad/s). Continuous-time equations, with l_f / l_r the
distances from the reference point to the front / rear axle::

    beta     = atan(l_r / (l_f + l_r) * tan(delta))     slip angle of the reference point's velocity
    x'       = v cos(psi + beta)
    y'       = v sin(psi + beta)
    psi'     = v cos(beta) tan(delta) / (l_f + l_r)      (= (v / l_r) sin(beta); this form holds at l_r = 0)
    v'       = a
    delta'   = delta_dot,   |delta| <= min(delta_max, atan(a_lat_max (l_f + l_r) / v^2),
                                           atan(yaw_rate_max (l_f + l_r) / v))             (clipped)

``bicycle_step`` integrates them over one sub-step ``h`` with the controls held constant: speed and steering
angle are linear in time, so their midpoints are exact; the position follows the exact arc of the mid-step
turn (chord length ``v_mid h sinc(dpsi / 2)`` along ``psi_mid + beta``). The scheme is exact for a constant
acceleration on a straight line and for a constant speed with a constant steering angle (a circle of radius
``(l_f + l_r) / (cos(beta) tan(delta))``), and second-order accurate otherwise.

The reference point matters: at the centre (``l_f = l_r``) the velocity leaves the heading by ``beta`` in every
turn; at the rear axle (``l_r = 0``) it follows the heading. Which one fits is a property of the data (SUMO's
vehicle centres move along their heading: see ``DecoderConfig.reference_point``).

The sub-step is written once over the array functions torch and numpy share (``_substep(..., xp)``): training and
GPU inference run it on tensors; CPU inference runs it on numpy arrays, whose per-operation overhead is lower on a
few hundred rows (``BicycleDecoder``: 1.6-2x faster; the two agree to float rounding, tested).

The steering bound shrinks with speed so that the lateral acceleration ``v^2 tan(delta) / (l_f + l_r)`` stays
below ``a_lat_max``: a fixed bound alone lets a fast, short vehicle (a motorcycle at 35 m/s) turn at several
rad/s, which no driver does, and makes the untrained decoder spin such agents off the road.
The optional yaw-rate bound (``max_yaw_rate``, ``None`` by default: no bound) caps
``psi' <= v tan(delta) / (l_f + l_r)`` the same way, for a lateral bound loose enough to let slow vehicles turn
faster than the feasibility metric allows.

With ``scale_steer_rate`` (``DecoderConfig.steer_rate_bound = "lateral_jerk"``) the steering rate shrinks with
the same factor, ``delta_dot * bound(v) / delta_max``: the control is then a share of the steering range the
speed allows per second, and the lateral jerk ``v^2 delta_dot / (l_f + l_r)`` it can cause stays below
``a_lat_max delta_dot_max / delta_max`` at any speed above the bound's corner (~6.7 m/s^3 with the defaults)
instead of growing with ``v^2``. Without it a steering-rate bias of 0.05 rad/s, 5 % of the control's range, moves
a vehicle at 25 m/s 0.25 m sideways within 0.5 s (``v^2 / L * delta_dot * t^3 / 6`` with L = 2.6 m), which is
the first-step drift measured in benchmarks/RESULTS.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
import torch
from torch import Tensor

from wagdat.layout import ACCEL, STEER_RATE

# Below this speed the heading change over a step is not observable from the motion (a stationary vehicle's
# heading jitters in the data), so the initial steering angle estimated from the history is set to zero.
STEER_MIN_SPEED = 0.6  # m/s


@dataclass(frozen=True)
class BicycleState:
    """The bicycle state; every field has the same shape ``[...]``.

    Attributes:
        x, y: centre position, metres.
        psi: heading, radians (wrapped to (-pi, pi]).
        v: speed, m/s (>= 0).
        delta: steering angle, radians.

    The fields are tensors, or numpy arrays on the CPU inference path (``rollout_bicycle_states`` takes either).
    """

    x: Tensor
    y: Tensor
    psi: Tensor
    v: Tensor
    delta: Tensor


def wrap_angle(angle: Tensor) -> Tensor:
    """Wrap radians to (-pi, pi] (a tensor, or a numpy array)."""
    ceil: Any = np.ceil if isinstance(angle, np.ndarray) else torch.ceil
    return angle - 2 * math.pi * ceil((angle - math.pi) / (2 * math.pi))


def slip_angle(delta: Tensor, l_f: Tensor, l_r: Tensor) -> Tensor:
    """``beta = atan(l_r / (l_f + l_r) * tan(delta))``; all ``[...]``, radians and metres."""
    return torch.atan(l_r / (l_f + l_r) * torch.tan(delta))


def yaw_rate(v: Tensor, delta: Tensor, l_f: Tensor, l_r: Tensor) -> Tensor:
    """``psi' = v cos(beta) tan(delta) / (l_f + l_r)``: the yaw rate (rad/s) of speed ``v`` at steering ``delta``,
    all ``[...]``; ``initial_steering`` inverts it."""
    return v * torch.cos(slip_angle(delta, l_f, l_r)) * torch.tan(delta) / (l_f + l_r)


class _Axles:
    """Per-vehicle constants of the bicycle equations, computed once per rollout instead of once per sub-step.

    Attributes:
        slip_ratio: ``l_r / (l_f + l_r)`` (``beta = atan(slip_ratio tan(delta))``).
        inv_wheelbase: ``1 / (l_f + l_r)``.
        lat_limit: ``a_lat_max (l_f + l_r)`` or ``None`` (``|delta| <= atan(lat_limit / v^2)``).
        yaw_limit: ``yaw_rate_max (l_f + l_r)`` or ``None`` (``|delta| <= atan(yaw_limit / v)``).
        scale_steer_rate: scale the steering rate by ``bound(v) / max_steer`` (needs a speed-dependent bound).
    """

    __slots__ = ("inv_wheelbase", "lat_limit", "scale_steer_rate", "slip_ratio", "yaw_limit")

    def __init__(
        self,
        l_f: Tensor,
        l_r: Tensor,
        max_lat_accel: float | None,
        scale_steer_rate: bool = False,
        max_yaw_rate: float | None = None,
    ) -> None:
        wheelbase = l_f + l_r
        self.slip_ratio = l_r / wheelbase
        self.inv_wheelbase = 1.0 / wheelbase
        self.lat_limit = None if max_lat_accel is None else max_lat_accel * wheelbase
        self.yaw_limit = None if max_yaw_rate is None else max_yaw_rate * wheelbase
        self.scale_steer_rate = scale_steer_rate and (self.lat_limit is not None or self.yaw_limit is not None)


def _speed_bound(v: Any, axles: _Axles, max_steer: float, xp: Any) -> Any:
    """``min(max_steer, atan(lat_limit / v^2), atan(yaw_limit / v))`` over the limits ``axles`` has (one at least)."""
    bound: Any = None
    if axles.lat_limit is not None:
        bound = xp.arctan(axles.lat_limit / xp.clip(v * v, 1e-6, None))
    if axles.yaw_limit is not None:
        yaw_bound = xp.arctan(axles.yaw_limit / xp.clip(v, 1e-6, None))
        bound = yaw_bound if bound is None else xp.minimum(bound, yaw_bound)
    return xp.clip(bound, None, max_steer)


def _substep(
    state: BicycleState, a: Tensor, delta_dot: Tensor, h: float, axles: _Axles, max_steer: float, xp: Any = torch
) -> BicycleState:
    """``bicycle_step`` without wrapping psi (the rollout wraps once per step).

    ``xp`` is ``torch`` or ``numpy``: only the functions both name alike (``clip``, ``maximum``, ``arctan``...).
    """
    # v' = a; the speed is clipped at zero: vehicles here never reverse, and a negative v would drive the model
    # backwards along its heading instead of stopping.
    v_new = xp.clip(state.v + h * a, 0.0, None)
    v_mid = 0.5 * (state.v + v_new)
    # delta' = delta_dot, clipped to min(max_steer, atan(a_lat_max (l_f + l_r) / v^2),
    # atan(yaw_rate_max (l_f + l_r) / v)) at the faster end (psi' <= v tan(delta) / (l_f + l_r)).
    if axles.lat_limit is None and axles.yaw_limit is None:
        delta_new = xp.clip(state.delta + h * delta_dot, -max_steer, max_steer)
    else:
        bound = _speed_bound(xp.maximum(state.v, v_new), axles, max_steer, xp)
        if axles.scale_steer_rate:
            delta_dot = delta_dot * bound * (1.0 / max_steer)
        delta_new = xp.clip(state.delta + h * delta_dot, -bound, bound)
    # beta = atan(l_r / (l_f + l_r) tan(delta)), at the mid-step steering angle.
    tan_delta = xp.tan(0.5 * (state.delta + delta_new))
    beta = xp.arctan(axles.slip_ratio * tan_delta)
    # psi' = v cos(beta) tan(delta) / (l_f + l_r)
    dpsi = v_mid * xp.cos(beta) * tan_delta * axles.inv_wheelbase * h
    # x' = v cos(psi + beta), y' = v sin(psi + beta): the chord of the arc turned by dpsi, along the mid-step
    # direction psi + dpsi / 2 + beta.
    chord = v_mid * xp.sinc(dpsi * (0.5 / math.pi)) * h
    direction = state.psi + 0.5 * dpsi + beta
    x_new = state.x + chord * xp.cos(direction)
    y_new = state.y + chord * xp.sin(direction)
    return BicycleState(x=x_new, y=y_new, psi=state.psi + dpsi, v=v_new, delta=delta_new)


def bicycle_step(
    state: BicycleState,
    control: Tensor,
    h: float,
    l_f: Tensor,
    l_r: Tensor,
    max_steer: float,
    max_lat_accel: float | None = None,
    scale_steer_rate: bool = False,
    max_yaw_rate: float | None = None,
) -> BicycleState:
    """Advance the bicycle by ``h`` seconds under constant controls.

    Args:
        state: fields ``[...]``.
        control: ``[..., 2]`` (``layout.CONTROL_FIELDS``: acceleration m/s^2, steering rate rad/s).
        h: sub-step, seconds.
        l_f, l_r: ``[...]`` metres.
        max_steer: bound of |delta|, radians.
        max_lat_accel: bound of the lateral acceleration, m/s^2 (``None``: only ``max_steer``).
        scale_steer_rate: shrink the steering rate with the speed-dependent bound (module docstring).
        max_yaw_rate: bound of the yaw rate, rad/s (``None``: none).

    Returns:
        The state after ``h`` (psi wrapped).
    """
    axles = _Axles(l_f, l_r, max_lat_accel, scale_steer_rate, max_yaw_rate)
    new = _substep(state, control[..., ACCEL], control[..., STEER_RATE], h, axles, max_steer)
    return BicycleState(x=new.x, y=new.y, psi=wrap_angle(new.psi), v=new.v, delta=new.delta)


def rollout_bicycle(
    initial: BicycleState,
    controls: Tensor,
    dt: float,
    l_f: Tensor,
    l_r: Tensor,
    max_steer: float,
    substeps: int = 1,
    max_lat_accel: float | None = None,
    scale_steer_rate: bool = False,
    max_yaw_rate: float | None = None,
) -> tuple[Tensor, BicycleState]:
    """Integrate a control sequence, each control held for ``dt`` and split into ``substeps`` sub-steps.

    Args:
        initial: fields ``[...]`` at t0.
        controls: ``[..., T, 2]``.
        dt: seconds per step.
        l_f, l_r: ``[...]`` metres.
        max_steer: radians.
        substeps: integration sub-steps per step.
        max_lat_accel: bound of the lateral acceleration, m/s^2 (``None``: none).
        scale_steer_rate: shrink the steering rate with the speed-dependent bound (module docstring).
        max_yaw_rate: bound of the yaw rate, rad/s (``None``: none).

    Returns:
        ``(poses [..., T, 3], final_state)``: x, y, psi after each step, and the state after the last one
        (``rollout_bicycle_states`` gives every step's speed and steering angle).
    """
    poses, states = rollout_bicycle_states(
        initial, controls, dt, l_f, l_r, max_steer, substeps, max_lat_accel, scale_steer_rate, max_yaw_rate
    )
    return poses, states[-1]


def rollout_bicycle_states(
    initial: BicycleState,
    controls: Tensor,
    dt: float,
    l_f: Tensor,
    l_r: Tensor,
    max_steer: float,
    substeps: int = 1,
    max_lat_accel: float | None = None,
    scale_steer_rate: bool = False,
    max_yaw_rate: float | None = None,
) -> tuple[Tensor, list[BicycleState]]:
    """Like ``rollout_bicycle`` but returns every step's state: ``(poses [..., T, 3], [state_1..state_T])``.

    Tensors in, tensors out; numpy arrays in (every input, one float dtype), numpy arrays out.
    """
    xp: ModuleType = np if isinstance(controls, np.ndarray) else torch
    h = dt / substeps
    axles = _Axles(l_f, l_r, max_lat_accel, scale_steer_rate, max_yaw_rate)
    accel, steer_rate = controls[..., ACCEL], controls[..., STEER_RATE]  # [..., T]
    state = initial
    states: list[BicycleState] = []
    for t in range(controls.shape[-2]):
        a, delta_dot = accel[..., t], steer_rate[..., t]
        for _ in range(substeps):
            state = _substep(state, a, delta_dot, h, axles, max_steer, xp)
        state = BicycleState(x=state.x, y=state.y, psi=wrap_angle(state.psi), v=state.v, delta=state.delta)
        states.append(state)
    poses = xp.stack([xp.stack([s.x, s.y, s.psi], -1) for s in states], -2)
    return poses, states


def steering_bound(
    speed: Tensor, wheelbase: Tensor, max_steer: float, max_lat_accel: float | None, max_yaw_rate: float | None
) -> Tensor:
    """The sub-steps' bound of |delta| at ``speed`` (``[...]``, radians): ``max_steer`` shrunk by the lateral and
    yaw-rate limits given (``None``: not that one)."""
    if max_lat_accel is None and max_yaw_rate is None:
        return torch.full_like(speed, max_steer)
    axles = _Axles(wheelbase, torch.zeros_like(wheelbase), max_lat_accel, max_yaw_rate=max_yaw_rate)
    return _speed_bound(speed, axles, max_steer, torch)


def initial_steering(
    yaw_rate: Tensor, speed: Tensor, l_f: Tensor, l_r: Tensor, max_steer: float, valid: Tensor
) -> Tensor:
    """Invert ``psi' = v cos(beta) tan(delta) / (l_f + l_r)`` for the steering angle of an observed yaw rate.

    With ``q = psi' (l_f + l_r) / v`` and ``r = l_r / (l_f + l_r)``: ``tan(delta) = q / sqrt(1 - (q r)^2)``
    (``q r = sin(beta)``, clipped to +-0.99); at the rear axle (``r = 0``) simply ``tan(delta) = q``.

    Args:
        yaw_rate: ``[...]`` rad/s (e.g. the last observed heading difference over dt).
        speed: ``[...]`` m/s.
        l_f, l_r: ``[...]`` metres.
        max_steer: radians; the result is clipped to it.
        valid: ``[...]`` bool, whether the yaw rate was observed; ``False`` gives 0.

    Returns:
        ``[...]`` steering angle delta, radians (0 where invalid or slower than ``STEER_MIN_SPEED``).
    """
    moving = valid & (speed > STEER_MIN_SPEED)
    safe_speed = torch.where(moving, speed, torch.ones_like(speed))
    wheelbase = l_f + l_r
    q = yaw_rate * wheelbase / safe_speed
    ratio = l_r / wheelbase
    sin_beta = torch.clamp(q * ratio, -0.99, 0.99)
    # Where sin(beta) was clipped, q follows it (only where r > 0: at r = 0 nothing is clipped).
    q = torch.where(ratio > 0, sin_beta / ratio.clamp(min=1e-12), q)
    delta = torch.atan(q / torch.sqrt(1.0 - sin_beta.square()))
    delta = torch.clamp(delta, -max_steer, max_steer)
    return torch.where(moving, delta, torch.zeros_like(delta))
