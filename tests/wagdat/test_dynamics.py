"""The kinematic bicycle cell against hand-integrated values."""

from __future__ import annotations

import math

import pytest
import torch

from wagdat.dynamics import (
    BicycleState,
    bicycle_step,
    initial_steering,
    rollout_bicycle,
    slip_angle,
    wrap_angle,
    yaw_rate,
)


def _state(shape: tuple[int, ...], v: float = 0.0, delta: float = 0.0, psi: float = 0.0) -> BicycleState:
    z = torch.zeros(shape, dtype=torch.float64)
    return BicycleState(x=z.clone(), y=z.clone(), psi=z + psi, v=z + v, delta=z + delta)


@pytest.mark.parametrize("shape", [(), (3,), (2, 4)])
def test_from_rest_constant_acceleration(shape: tuple[int, ...]) -> None:
    # 0.6 m/s^2 for 0.1 s from rest: x = 0.5 * 0.6 * 0.1^2 = 0.003 m, v = 0.06 m/s.
    control = torch.zeros(*shape, 2, dtype=torch.float64)
    control[..., 0] = 0.6
    one = torch.ones(shape, dtype=torch.float64)
    s = bicycle_step(_state(shape), control, 0.1, 1.35 * one, 1.35 * one, 0.6)
    torch.testing.assert_close(s.x, torch.full(shape, 0.003, dtype=torch.float64))
    torch.testing.assert_close(s.v, torch.full(shape, 0.06, dtype=torch.float64))
    torch.testing.assert_close(s.y, torch.zeros(shape, dtype=torch.float64))


def test_rollout_constant_acceleration_heading_rotated() -> None:
    # Heading pi/2 (north), 2 m/s^2 for 4 steps of 0.5 s: y(t) = t^2, x = 0.
    control = torch.tensor([[2.0, 0.0]] * 4, dtype=torch.float64)
    one = torch.ones((), dtype=torch.float64)
    poses, final = rollout_bicycle(_state((), psi=math.pi / 2), control, 0.5, one, one, 0.6, substeps=3)
    t = torch.tensor([0.5, 1.0, 1.5, 2.0], dtype=torch.float64)
    torch.testing.assert_close(poses[:, 1], t**2)
    torch.testing.assert_close(poses[:, 0], torch.zeros(4, dtype=torch.float64), atol=1e-12, rtol=0)
    torch.testing.assert_close(final.v, torch.tensor(4.0, dtype=torch.float64))


def test_constant_steering_traces_circle_of_predicted_radius() -> None:
    v, delta, l_f, l_r = 5.0, 0.2, 1.2, 1.5
    beta = math.atan(l_r / (l_f + l_r) * math.tan(delta))
    radius = l_r / math.sin(beta)
    # The centre lies to the left of the initial velocity direction (psi + beta = beta).
    centre = torch.tensor([-radius * math.sin(beta), radius * math.cos(beta)], dtype=torch.float64)
    controls = torch.zeros(20, 2, dtype=torch.float64)
    lf, lr = torch.tensor(l_f, dtype=torch.float64), torch.tensor(l_r, dtype=torch.float64)
    poses, final = rollout_bicycle(_state((), v=v, delta=delta), controls, 0.5, lf, lr, 0.6, substeps=1)
    dist = (poses[:, :2] - centre).norm(dim=-1)
    torch.testing.assert_close(dist, torch.full((20,), radius, dtype=torch.float64))
    # psi' = v / l_r sin(beta): after 10 s the heading turned by 10 v sin(beta) / l_r (wrapped).
    expected = torch.tensor(10 * v * math.sin(beta) / l_r, dtype=torch.float64)
    torch.testing.assert_close(final.psi, wrap_angle(expected))
    torch.testing.assert_close(slip_angle(torch.tensor(delta), torch.tensor(l_f), torch.tensor(l_r)).item(), beta)


def test_speed_never_negative_and_steering_clipped() -> None:
    control = torch.tensor([-8.0, 3.0], dtype=torch.float64)
    one = torch.ones((), dtype=torch.float64)
    state = _state((), v=1.0)
    for _ in range(10):
        state = bicycle_step(state, control, 0.25, one, one, 0.5)
        assert state.v >= 0.0
        assert abs(float(state.delta)) <= 0.5 + 1e-12
    assert float(state.v) == 0.0
    assert float(state.delta) == pytest.approx(0.5)


def test_lateral_jerk_bound_scales_the_steering_rate_with_speed() -> None:
    # Wheelbase 2.7 m (rear axle), a_lat_max 4 m/s^2, max_steer 0.6: the bound atan(4 * 2.7 / v^2) is 0.6 up to
    # v = 3.9 m/s and 0.0173 rad at 25 m/s. A steering rate of 0.1 rad/s for 0.1 s (speed held):
    rate = torch.tensor([0.0, 0.1], dtype=torch.float64)
    l_f, l_r = torch.tensor(2.7, dtype=torch.float64), torch.tensor(0.0, dtype=torch.float64)
    for v, fixed_delta, scaled_delta in [(2.0, 0.01, 0.01), (25.0, 0.01, 0.01 * math.atan(10.8 / 625) / 0.6)]:
        fixed = bicycle_step(_state((), v=v), rate, 0.1, l_f, l_r, 0.6, 4.0)
        scaled = bicycle_step(_state((), v=v), rate, 0.1, l_f, l_r, 0.6, 4.0, scale_steer_rate=True)
        assert float(fixed.delta) == pytest.approx(fixed_delta)
        assert float(scaled.delta) == pytest.approx(scaled_delta)
    # At 25 m/s a 0.03 rad/s rate held for 0.5 s (below the bound): v^2 / L * rate * t^3 / 6 = 0.145 m sideways
    # with the fixed bound, 35x less with the scaled one.
    controls = torch.tensor([[0.0, 0.03]], dtype=torch.float64)
    lat = {}
    for scale in (False, True):
        poses, _ = rollout_bicycle(_state((), v=25.0), controls, 0.5, l_f, l_r, 0.6, 4, 4.0, scale)
        lat[scale] = float(poses[0, 1])
    by_hand = 625 / 2.7 * 0.03 * 0.125 / 6
    assert lat[False] == pytest.approx(by_hand, rel=0.05)
    assert lat[True] == pytest.approx(by_hand * math.atan(10.8 / 625) / 0.6, rel=0.05)
    # The full rate (1 rad/s) at 15, 25 and 35 m/s: the lateral jerk v^2 / L * delta_dot stays under 4 * 1 / 0.6.
    for v in (15.0, 25.0, 35.0):
        step = bicycle_step(
            _state((), v=v), torch.tensor([0.0, 1.0], dtype=torch.float64), 0.01, l_f, l_r, 0.6, 4.0, True
        )
        assert v**2 / 2.7 * float(step.delta) / 0.01 <= 4.0 / 0.6 + 1e-9


def test_yaw_rate_bound_holds_at_every_speed_and_binds_only_where_it_is_tighter() -> None:
    # Wheelbase 2.7 m (rear axle), a_lat_max 8 m/s^2, yaw_max 1 rad/s, max_steer 0.6, full steering for 3 s.
    speeds = torch.tensor([2.0, 5.0, 6.0, 7.0, 12.0, 20.0], dtype=torch.float64)
    l_f, l_r = torch.full_like(speeds, 2.7), torch.zeros_like(speeds)
    controls = torch.zeros(6, 6, 2, dtype=torch.float64)
    controls[..., 1] = 2.0
    yaw = {}
    for limit in (None, 1.0):
        state = BicycleState(x=0 * speeds, y=0 * speeds, psi=0 * speeds, v=speeds.clone(), delta=0 * speeds)
        poses, _ = rollout_bicycle(state, controls, 0.5, l_f, l_r, 0.6, 4, 8.0, True, limit)
        yaw[limit] = wrap_angle(poses[:, 1:, 2] - poses[:, :-1, 2]).abs().amax(dim=1) / 0.5
    assert float(yaw[1.0].max()) <= 1.0 + 1e-9
    # Without it the same controls turn at 1.27 / 1.33 / 1.14 rad/s at 5 / 6 / 7 m/s (v tan(bound) / 2.7, the
    # steering bound min(0.6, atan(8 * 2.7 / v^2))); at 2 m/s (0.51 rad/s), 12 and 20 m/s (the lateral bound:
    # 8 / v rad/s) the yaw bound changes nothing.
    assert float(yaw[None][1:4].min()) > 1.1
    torch.testing.assert_close(yaw[1.0][[0, 4, 5]], yaw[None][[0, 4, 5]])
    assert float(yaw[None][5]) == pytest.approx(0.4, rel=1e-3)


def test_yaw_rate_bound_numpy_rollout_matches_torch() -> None:
    import numpy as np

    from wagdat.dynamics import rollout_bicycle_states

    gen = torch.Generator().manual_seed(3)
    m = 32
    speeds = torch.rand(m, generator=gen, dtype=torch.float64) * 25
    state = BicycleState(x=0 * speeds, y=0 * speeds, psi=0 * speeds, v=speeds, delta=0 * speeds)
    controls = (torch.rand(m, 10, 2, generator=gen, dtype=torch.float64) - 0.5) * 4
    l_f, l_r = torch.full_like(speeds, 2.7), torch.zeros_like(speeds)
    args = (0.5, 0.6, 2, 8.0, True, 1.0)
    poses, _ = rollout_bicycle_states(state, controls, 0.5, l_f, l_r, *args[1:])
    state_np = BicycleState(**{k: getattr(state, k).numpy() for k in ("x", "y", "psi", "v", "delta")})
    poses_np, _ = rollout_bicycle_states(state_np, controls.numpy(), 0.5, l_f.numpy(), l_r.numpy(), *args[1:])
    assert isinstance(poses_np, np.ndarray)
    torch.testing.assert_close(torch.from_numpy(poses_np), poses)


def test_wrap_angle_range() -> None:
    a = torch.tensor([0.0, math.pi, -math.pi, 3 * math.pi, -3.5 * math.pi, 7.0], dtype=torch.float64)
    w = wrap_angle(a)
    assert bool(((w > -math.pi) & (w <= math.pi + 1e-12)).all())
    torch.testing.assert_close(torch.cos(w), torch.cos(a))
    torch.testing.assert_close(torch.sin(w), torch.sin(a), atol=1e-12, rtol=0)


def test_initial_steering_inverts_yaw_rate() -> None:
    delta = torch.tensor([-0.3, 0.0, 0.1, 0.25], dtype=torch.float64)
    axle = torch.full((4,), 1.4, dtype=torch.float64)
    v = torch.full((4,), 6.0, dtype=torch.float64)
    yaw_rate = v / axle * torch.sin(slip_angle(delta, axle, axle))
    est = initial_steering(yaw_rate, v, axle, axle, 0.6, torch.ones(4, dtype=torch.bool))
    torch.testing.assert_close(est, delta)
    # Unobserved or (nearly) stationary: zero.
    slow = initial_steering(yaw_rate, v * 0.05, axle, axle, 0.6, torch.ones(4, dtype=torch.bool))
    assert bool((slow == 0).all())
    none = initial_steering(yaw_rate, v, axle, axle, 0.6, torch.zeros(4, dtype=torch.bool))
    assert bool((none == 0).all())


def test_rear_axle_reference_moves_along_its_heading_on_a_circle() -> None:
    # l_r = 0: no slip, so the reference point's velocity is its heading, on a circle of radius wheelbase/tan(delta).
    v, delta, wheelbase = 6.0, 0.15, 2.7
    lf, lr = torch.tensor(wheelbase, dtype=torch.float64), torch.tensor(0.0, dtype=torch.float64)
    controls = torch.zeros(12, 2, dtype=torch.float64)
    poses, final = rollout_bicycle(_state((), v=v, delta=delta), controls, 0.5, lf, lr, 0.6, substeps=2)
    assert bool(torch.isfinite(poses).all())
    radius = wheelbase / math.tan(delta)
    centre = torch.tensor([0.0, radius], dtype=torch.float64)  # to the left of the initial heading (+x)
    torch.testing.assert_close((poses[:, :2] - centre).norm(dim=-1), torch.full((12,), radius, dtype=torch.float64))
    # Moving along the heading: the chord of each step points along the mid-step heading.
    xy = torch.cat([torch.zeros(1, 2, dtype=torch.float64), poses[:, :2]])
    chord = torch.atan2(*(xy[1:] - xy[:-1]).flip(-1).unbind(-1))
    psi = torch.cat([torch.zeros(1, dtype=torch.float64), poses[:, 2]])
    mid = psi[:-1] + 0.5 * wrap_angle(psi[1:] - psi[:-1])
    torch.testing.assert_close(wrap_angle(chord - mid), torch.zeros(12, dtype=torch.float64), atol=1e-9, rtol=0)
    turned = torch.tensor(6.0 * v * math.tan(delta) / wheelbase, dtype=torch.float64)
    torch.testing.assert_close(final.psi, wrap_angle(turned))


@pytest.mark.parametrize("l_r", [0.0, 1.35])
def test_initial_steering_inverts_yaw_rate_at_either_reference(l_r: float) -> None:
    delta = torch.tensor([-0.3, 0.0, 0.1, 0.25], dtype=torch.float64)
    lf = torch.full((4,), 2.7 - l_r, dtype=torch.float64)
    lr = torch.full((4,), l_r, dtype=torch.float64)
    v = torch.full((4,), 6.0, dtype=torch.float64)
    state = BicycleState(x=v * 0, y=v * 0, psi=v * 0, v=v, delta=delta)
    # One tiny step with zero controls: its heading change over h is the yaw rate of (v, delta).
    h = 1e-4
    stepped = bicycle_step(state, torch.zeros(4, 2, dtype=torch.float64), h, lf, lr, 0.6).psi / h
    est = initial_steering(stepped, v, lf, lr, 0.6, torch.ones(4, dtype=torch.bool))
    torch.testing.assert_close(est, delta)
    torch.testing.assert_close(yaw_rate(v, delta, lf, lr), stepped)  # dynamics.yaw_rate is that yaw rate
