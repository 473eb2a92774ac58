"""Saturation bounds and the two decoders."""

from __future__ import annotations

import torch

from wagdat.dynamics import BicycleState, rollout_bicycle_states
from wagdat.nn.decoder import BicycleDecoder, DisplacementDecoder, saturate


def test_saturation_never_exceeded() -> None:
    raw = torch.cat([torch.randn(1000, 2) * 100, torch.tensor([[1e9, -1e9], [-1e9, 1e9], [0.0, 0.0]])])
    c = saturate(raw, max_accel=3.0, max_decel=7.0, max_steer_rate=0.5)
    assert bool((c[:, 0] <= 3.0).all() and (c[:, 0] >= -7.0).all())
    assert bool((c[:, 1].abs() <= 0.5).all())
    assert bool((c[-1] == 0).all())
    torch.testing.assert_close(c[-3], torch.tensor([3.0, -0.5]))
    torch.testing.assert_close(c[-2], torch.tensor([-7.0, 0.5]))


def test_bicycle_decoder_kinematic_limits() -> None:
    torch.manual_seed(5)
    dec = BicycleDecoder(in_dim=6, hidden=16, max_accel=2.0, max_decel=5.0, max_steer_rate=0.4, max_steer=0.5)
    with torch.no_grad():
        dec.core.head.weight.mul_(1e4)  # force saturated controls
    m = 32
    zeros = torch.zeros(m)
    init = BicycleState(x=zeros, y=zeros, psi=zeros, v=torch.rand(m) * 10, delta=zeros)
    axle = torch.full((m,), 1.4)
    poses, controls, speeds = dec(torch.randn(m, 6), init, axle, axle, steps=8, dt=0.5)
    assert poses.shape == (m, 8, 3) and controls.shape == (m, 8, 2) and speeds.shape == (m, 8)
    dv = torch.diff(torch.cat([init.v[:, None], speeds], 1), dim=1) / 0.5
    assert bool((dv <= 2.0 + 1e-5).all() and (dv >= -5.0 - 1e-5).all())
    assert bool((speeds >= 0).all())
    assert bool((controls[..., 1].abs() <= 0.4).all())


def test_displacement_decoder_starts_at_constant_velocity() -> None:
    dec = DisplacementDecoder(in_dim=4, hidden=8, position_scale=1.0, cv_residual=True)
    with torch.no_grad():
        dec.core.head.weight.zero_()
    v0 = torch.tensor([1.0, 0.0])
    poses = dec(torch.randn(2, 4), v0, steps=3, dt=0.4)
    torch.testing.assert_close(poses[0, :, 0], torch.tensor([0.4, 0.8, 1.2]))
    torch.testing.assert_close(poses[0, :, 1:], torch.zeros(3, 2))
    # A standing agent keeps its heading (0) instead of atan2 of a zero step.
    torch.testing.assert_close(poses[1], torch.zeros(3, 3))


def test_zero_input_gru_matches_nn_gru() -> None:
    from wagdat.nn.decoder import _GRUCore

    torch.manual_seed(6)
    core = _GRUCore(in_dim=5, hidden=7, out_dim=2, input_every_step=False)
    x = torch.randn(4, 5)
    seq = torch.cat([x[:, None], torch.zeros(4, 3, 5)], dim=1)
    ref, _ = core.gru(seq)
    torch.testing.assert_close(core._zero_input_gru(x, 4), ref, atol=1e-6, rtol=1e-5)


def test_zero_input_gru_no_grad_path_matches_nn_gru() -> None:
    """Without gradients the core takes _zero_input_gru_no_grad (tanh through a sigmoid, states written in place):
    the same states as nn.GRU, saturated gates included, and the same outputs as the training path."""
    from wagdat.nn.decoder import _GRUCore

    torch.manual_seed(8)
    core = _GRUCore(in_dim=5, hidden=7, out_dim=2, input_every_step=False)
    with torch.no_grad():
        core.gru.weight_hh_l0.mul_(6.0)  # pre-activations far into tanh's and sigmoid's flat ends
        core.head.weight.normal_()
    x = torch.randn(40, 5) * 4.0
    seq = torch.cat([x[:, None], torch.zeros(40, 9, 5)], dim=1)
    ref, _ = core.gru(seq)
    with torch.no_grad():
        states = core._zero_input_gru_no_grad(x, 10)
        fast = core(x, 10)
        core.fast_inference = False
        plain = core(x, 10)
    # Float rounding only (the steep weights amplify it over the steps: the training path is off by as much).
    torch.testing.assert_close(states, ref.detach(), atol=2e-5, rtol=0)
    assert float(states.abs().max()) > 0.99  # the flat ends were reached
    torch.testing.assert_close(fast, plain, atol=1e-4, rtol=0)
    assert not torch.equal(fast, plain)  # two paths were taken


def test_bicycle_decoder_numpy_inference_path_matches_torch() -> None:
    """Under inference on the CPU the rollout runs on numpy arrays; it must give the training path's poses."""
    torch.manual_seed(7)
    dec = BicycleDecoder(in_dim=6, hidden=16, max_lat_accel=4.0, scale_steer_rate=True)
    with torch.no_grad():
        dec.core.head.weight.normal_(std=0.5)  # varied, partly saturated controls
    m = 64
    zeros = torch.zeros(m)
    speed = torch.cat([torch.zeros(4), torch.rand(m - 4) * 30])  # standing vehicles: the speed clip at zero
    init = BicycleState(x=zeros, y=zeros, psi=zeros, v=speed, delta=(torch.rand(m) - 0.5) * 0.6)
    l_f, l_r = torch.rand(m) + 1.0, torch.rand(m) + 1.0
    x = torch.randn(m, 6)
    poses, controls, speeds = dec(x, init, l_f, l_r, steps=10, dt=0.5)  # grad on: the torch rollout
    assert poses.requires_grad
    with torch.inference_mode():
        poses_np, controls_np, speeds_np = dec(x, init, l_f, l_r, steps=10, dt=0.5)
    assert poses_np.dtype == poses.dtype and speeds_np.shape == speeds.shape
    torch.testing.assert_close(controls_np, controls.detach())
    torch.testing.assert_close(poses_np, poses.detach(), atol=1e-4, rtol=1e-5)
    torch.testing.assert_close(speeds_np, speeds.detach(), atol=1e-5, rtol=1e-5)
    assert float(poses.detach()[..., :2].abs().max()) > 20.0  # the vehicles went somewhere


def test_learned_initial_steering_starts_as_the_estimate_and_stays_within_the_speed_bound() -> None:
    torch.manual_seed(3)
    m = 6
    speed = torch.tensor([2.0, 2.0, 8.0, 8.0, 20.0, 20.0])
    zeros = torch.zeros(m)
    init = BicycleState(x=zeros, y=zeros, psi=zeros, v=speed, delta=torch.full((m,), 0.01))
    l_f, l_r = torch.full((m,), 2.7), torch.zeros(m)
    x = torch.randn(m, 6)
    limits = {"max_lat_accel": 4.0, "scale_steer_rate": True, "max_yaw_rate": 1.0}
    plain = BicycleDecoder(in_dim=6, hidden=16, **limits)
    learned = BicycleDecoder(in_dim=6, hidden=16, initial_steer_offset=0.3, **limits)
    learned.core.load_state_dict(plain.core.state_dict())
    with torch.no_grad():
        plain.core.head.weight.normal_(std=0.3)
        learned.core.head.weight.copy_(plain.core.head.weight)
    # Zero-initialised: the same samples as the estimate alone (0.01 rad is within every speed's bound here).
    start = learned(x, init, l_f, l_r, 10, 0.5)[0]
    torch.testing.assert_close(start, plain(x, init, l_f, l_r, 10, 0.5)[0])
    # ... and the head learns from there: a loss on the poses reaches its weights.
    start[..., 1].sum().backward()
    assert learned.initial_steer is not None and learned.initial_steer.weight.grad is not None
    assert float(learned.initial_steer.weight.grad.abs().sum()) > 0
    # A saturated offset: +-0.3 rad times the speed's steering bound over 0.6 rad (2 m/s: the whole 0.6 rad;
    # 8 m/s: atan(4 * 2.7 / 64) = 0.167 rad; 20 m/s: 0.027 rad), the sum clipped to the bound.
    with torch.no_grad():
        learned.initial_steer.weight.zero_()
        learned.initial_steer.weight[0, 0] = 50.0
    x[:, 0] = torch.tensor([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    bound = torch.atan(torch.minimum(4.0 * 2.7 / speed**2, 1.0 * 2.7 / speed)).clamp(max=0.6)
    expected = torch.minimum(torch.maximum(0.01 + x[:, 0] * 0.3 * bound / 0.6, -bound), bound)
    torch.testing.assert_close(expected[:4], torch.tensor([0.31, -0.29, 0.0935, -0.0735]), atol=2e-4, rtol=0)
    by_hand = BicycleState(x=zeros, y=zeros, psi=zeros, v=speed, delta=expected)
    controls = saturate(learned.core(x, 10), 4.0, 8.0, 1.0)
    want, _ = rollout_bicycle_states(by_hand, controls, 0.5, l_f, l_r, 0.6, 2, 4.0, True, 1.0)
    poses, _, _ = learned(x, init, l_f, l_r, 10, 0.5)
    torch.testing.assert_close(poses, want, atol=1e-5, rtol=1e-5)


def _straight_at_8_mps(m: int, seed: int) -> tuple[BicycleState, torch.Tensor, torch.Tensor]:
    """``m`` vehicles going straight at 8 m/s from the origin, axles of 1.4 m, and random decoder inputs [m, 6]."""
    torch.manual_seed(seed)
    zeros = torch.zeros(m)
    init = BicycleState(x=zeros, y=zeros, psi=zeros, v=torch.full((m,), 8.0), delta=zeros)
    return init, torch.full((m,), 1.4), torch.randn(m, 6)


def test_first_step_steering_rate_scale_widens_the_first_bound_alone_with_the_same_slope() -> None:
    m = 16
    init, axle, x = _straight_at_8_mps(m, seed=5)
    plain = BicycleDecoder(in_dim=6, hidden=16, max_steer_rate=0.4)
    fast = BicycleDecoder(in_dim=6, hidden=16, max_steer_rate=0.4, first_step_steer_rate_scale=3.0)
    fast.load_state_dict(plain.state_dict())

    def controls(dec: BicycleDecoder) -> torch.Tensor:
        return dec(x, init, axle, axle, 6, 0.5)[1]  # [M, T, 2]

    with torch.no_grad():  # tiny raw outputs: the same controls (the slope at 0 is kept)
        for dec in (plain, fast):
            dec.core.head.bias.fill_(1e-3)
    torch.testing.assert_close(controls(fast), controls(plain), atol=1e-9, rtol=1e-6)
    with torch.no_grad():  # saturated: the first step's rate reaches past the bound, within 3x it; the rest as before
        big = torch.randn_like(plain.core.head.weight) * 1e4
        for dec in (plain, fast):
            dec.core.head.weight.copy_(big)
    with torch.no_grad():
        fast_c, plain_c = controls(fast), controls(plain)
    assert bool((fast_c[:, 0, 1].abs() <= 1.2 + 1e-6).all()) and float(fast_c[:, 0, 1].abs().max()) > 1.1
    assert bool((plain_c[..., 1].abs() <= 0.4 + 1e-6).all())
    torch.testing.assert_close(fast_c[:, 1:], plain_c[:, 1:])
    torch.testing.assert_close(fast_c[:, 0, 0], plain_c[:, 0, 0])  # the acceleration untouched


def test_early_controls_start_at_zero_move_only_the_first_steps_and_keep_the_bounds() -> None:
    m = 12
    init, axle, x = _straight_at_8_mps(m, seed=7)
    plain = BicycleDecoder(in_dim=6, hidden=16, max_steer_rate=0.4)
    early = BicycleDecoder(in_dim=6, hidden=16, max_steer_rate=0.4, early_control_steps=2)
    early.load_state_dict(plain.state_dict(), strict=False)  # the map is the only new part
    assert early.early_control is not None and plain.early_control is None
    with torch.no_grad():
        for dec in (plain, early):
            dec.core.head.weight.normal_(std=0.3)
        early.core.head.weight.copy_(plain.core.head.weight)
    # Zero-initialised: the same poses and controls as without it ...
    poses, controls, _ = early(x, init, axle, axle, 6, 0.5)
    want_poses, want_controls, _ = plain(x, init, axle, axle, 6, 0.5)
    torch.testing.assert_close(poses, want_poses)
    torch.testing.assert_close(controls, want_controls)
    # ... and it learns from there: a loss on the poses reaches its weights.
    poses[..., 1].sum().backward()
    assert early.early_control.weight.grad is not None and float(early.early_control.weight.grad.abs().sum()) > 0
    # Set: the first two steps' raw controls move by the map of x, the later ones do not; the bounds hold.
    with torch.no_grad():
        early.early_control.weight.normal_(std=100.0)
        moved = early(x, init, axle, axle, 6, 0.5)[1]
        raw = plain.core(x, 6)
        raw[:, :2] += early.early_control(x).view(m, 2, 2)
        torch.testing.assert_close(moved, saturate(raw, 4.0, 8.0, 0.4))
    torch.testing.assert_close(moved[:, 2:], want_controls[:, 2:].detach())
    assert not torch.allclose(moved[:, :2], want_controls[:, :2].detach())
    assert bool((moved[..., 1].abs() <= 0.4 + 1e-6).all()) and float(moved[:, :2, 1].abs().max()) > 0.39
    # A horizon shorter than the map's steps uses the first ones.
    assert early(x, init, axle, axle, 1, 0.5)[1].shape == (m, 1, 2)
