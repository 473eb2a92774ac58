"""Parameter-free baselines: exact on the motions they model, deterministic where they should be."""

from __future__ import annotations

import math

import pytest
import torch

from tests.wagdat.baselines.conftest import DT, T_F, T_H, arc_batch
from wagdat.baselines import BUILTIN_NAMES, CVMS, ConstantVelocity, LinearRegression, builtin_predictors
from wagdat.layout import HEADING, XY
from wagdat.predictor import Predictor


@pytest.mark.parametrize("kind", ["vehicle", "pedestrian"])
def test_builtin_predictors_names_and_interface(kind: str) -> None:
    preds = builtin_predictors(DT, T_H, T_F, kind)
    assert tuple(preds) == BUILTIN_NAMES
    for name, p in preds.items():
        assert isinstance(p, Predictor)
        assert p.info.name == name and p.info.kind == kind and p.info.version == "builtin"
    with pytest.raises(ValueError, match="unknown agent kind"):
        builtin_predictors(DT, T_H, T_F, "boat")


@pytest.mark.parametrize("kind", ["vehicle", "pedestrian"])
@pytest.mark.parametrize("cls", [ConstantVelocity, LinearRegression])
def test_exact_on_a_straight_constant_speed_line(cls: type, kind: str) -> None:
    batch = arc_batch(yaw_rate=0.0)
    out = cls(DT, T_H, T_F, kind).predict(batch, 3)
    assert out.shape == (2, 4, 3, T_F, 3)
    real = batch.agent_mask
    torch.testing.assert_close(out[real][:, :, :, XY], batch.future[real][:, None, :, XY].expand(-1, 3, -1, -1))
    torch.testing.assert_close(
        torch.cos(out[real][..., HEADING] - batch.future[real][:, None, :, HEADING]),
        torch.ones(int(real.sum()), 3, T_F),
    )
    assert (out[~real] == 0).all()  # padding agents: zeros, whatever garbage they held


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_padding_garbage_does_not_leak(name: str) -> None:
    p = builtin_predictors(DT, T_H, T_F, "vehicle")[name]
    a = arc_batch()
    b = arc_batch()
    b.history[:, -1] = -7e5
    g1, g2 = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    torch.testing.assert_close(p.predict(a, 4, generator=g1), p.predict(b, 4, generator=g2))


def test_cvm_backward_difference_across_a_masked_step() -> None:
    batch = arc_batch(yaw_rate=0.0)
    batch.history_mask[:, :, -2] = False  # the previous valid step is two steps back
    batch.history[:, :, -2] = 1e4  # and the masked step holds garbage
    batch.history[:, :, :, 3] = 0.0  # speeds zeroed: the pedestrian CVM must not use them
    out = ConstantVelocity(DT, T_H, T_F, "pedestrian").predict(batch, 1)
    real = batch.agent_mask
    torch.testing.assert_close(out[real][:, 0, :, XY], batch.future[real][:, :, XY])


def test_cvm_falls_back_to_the_state_velocity_with_one_observed_step() -> None:
    batch = arc_batch(yaw_rate=0.0)
    batch.history_mask[:, :, :-1] = False
    out = ConstantVelocity(DT, T_H, T_F, "pedestrian").predict(batch, 1)
    out_lr = LinearRegression(DT, T_H, T_F, "pedestrian").predict(batch, 1)
    real = batch.agent_mask
    torch.testing.assert_close(out[real][:, 0, :, XY], batch.future[real][:, :, XY])
    torch.testing.assert_close(out_lr, out)


def test_lr_is_the_least_squares_line() -> None:
    # x observed 0, 1, 3 at t = -2, -1, 0 (dt 1): slope 1.5, mean (t, x) = (-1, 4/3), intercept at t0 = 17/6.
    batch = arc_batch(b=1, n=2, t_h=3, t_f=2, dt=1.0, yaw_rate=0.0)
    batch.history[0, 0, :, 0] = torch.tensor([0.0, 1.0, 3.0])
    batch.history[0, 0, :, 1] = 0.0
    out = LinearRegression(1.0, 3, 2, "vehicle").predict(batch, 1)
    assert out[0, 0, 0, :, 0].tolist() == pytest.approx([17 / 6 + 1.5, 17 / 6 + 3.0])
    assert out[0, 0, 0, :, HEADING].tolist() == pytest.approx([0.0, 0.0])


def test_history_window_is_cut_or_padded() -> None:
    batch = arc_batch(yaw_rate=0.0)
    short = ConstantVelocity(DT, 2, T_F, "pedestrian").predict(batch, 1)
    long = ConstantVelocity(DT, 12, T_F, "pedestrian").predict(batch, 1)
    torch.testing.assert_close(short, long)
    assert LinearRegression(DT, 3, 4, "vehicle").predict(batch, 2, horizon_steps=2).shape == (2, 4, 2, 2, 3)
    with pytest.raises(ValueError, match="horizon_steps"):
        LinearRegression(DT, 3, 4, "vehicle").predict(batch, 2, horizon_steps=5)


def test_cvm_s_heading_spread() -> None:
    batch = arc_batch(b=1, n=2, yaw_rate=0.0)
    p = CVMS(DT, T_H, T_F, "vehicle")
    k = 4000
    out = p.predict(batch, k, generator=torch.Generator().manual_seed(0))
    cvm = ConstantVelocity(DT, T_H, T_F, "vehicle").predict(batch, 1)
    d = out[0, 0, :, -1, XY] - batch.history[0, 0, -1, XY]
    d_cvm = cvm[0, 0, 0, -1, XY] - batch.history[0, 0, -1, XY]
    angle = torch.atan2(d[:, 1], d[:, 0]) - torch.atan2(d_cvm[1], d_cvm[0])
    angle = torch.remainder(angle + math.pi, 2 * math.pi) - math.pi
    # std of a N(0, sigma) estimate from 4000 draws: relative standard error ~1.1 %, test at ~5 sigma.
    assert angle.std().item() == pytest.approx(math.radians(25.0), rel=0.06)
    assert abs(angle.mean().item()) < 0.05
    # the speed is untouched, the heading is the perturbed direction
    torch.testing.assert_close(torch.linalg.vector_norm(d, dim=-1), torch.linalg.vector_norm(d_cvm).expand(k))
    again = p.predict(batch, k, generator=torch.Generator().manual_seed(0))
    assert torch.equal(out, again)
    mean = p.predict(batch, 3, mode="mean")
    torch.testing.assert_close(mean, cvm.expand(-1, -1, 3, -1, -1))
