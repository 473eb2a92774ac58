"""Metrics against hand-computed values; masked agents and steps never count."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.stats import gaussian_kde

from wagdat.layout import AgentKind
from wagdat.metrics import (
    KDE_LOG_PDF_LOWER_BOUND,
    METRICS,
    Footprint,
    KinematicLimits,
    MetricAccumulator,
    MetricInputs,
    MetricResult,
    cross_collision_rate,
    kde_nll,
    kinematic_feasibility,
    min_ade_fde,
    miss_rate,
)


def _displacement_case() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """B=1, N=3 (agent 2 is padding), K=2, T=2."""
    samples = torch.zeros(1, 3, 2, 2, 2)
    truth = torch.zeros(1, 3, 2, 2)
    mask = torch.tensor([[[True, True], [True, False], [False, False]]])
    truth[0, 0] = torch.tensor([[1.0, 0.0], [2.0, 0.0]])
    samples[0, 0, 0] = torch.tensor([[1.0, 0.0], [2.0, 1.5]])  # errors 0, 1.5: ADE 0.75, FDE 1.5
    samples[0, 0, 1] = torch.tensor([[1.0, 2.0], [2.0, 0.0]])  # errors 2, 0:   ADE 1.0,  FDE 0
    truth[0, 1] = torch.tensor([[0.0, 0.0], [99.0, 99.0]])  # step 1 masked: garbage
    samples[0, 1, 0] = torch.tensor([[3.0, 4.0], [0.0, 0.0]])  # error 5
    samples[0, 1, 1] = torch.tensor([[0.0, 1.0], [50.0, 50.0]])  # error 1
    truth[0, 2] = 1e6
    return samples, truth, mask


def test_min_ade_fde_hand_values() -> None:
    s, t, m = _displacement_case()
    d = min_ade_fde(s, t, m)
    assert d.min_ade[0].tolist() == pytest.approx([0.75, 1.0, 0.0])
    assert d.fde_of_best[0].tolist() == pytest.approx([1.5, 1.0, 0.0])
    assert d.min_fde[0].tolist() == pytest.approx([0.0, 1.0, 0.0])
    assert d.best[0, :2].tolist() == [0, 1]
    assert d.valid[0].tolist() == [True, True, False]
    assert d.complete[0].tolist() == [True, False, False]
    assert d.result("min_ade").mean() == pytest.approx((0.75 + 1.0) / 2)


def test_min_ade_fde_at_a_shorter_horizon() -> None:
    s, t, m = _displacement_case()
    d = min_ade_fde(s, t, m, horizon_steps=1)
    assert d.min_ade[0].tolist() == pytest.approx([0.0, 1.0, 0.0])
    assert d.fde_of_best[0].tolist() == pytest.approx([0.0, 1.0, 0.0])
    assert d.complete[0].tolist() == [True, True, False]
    with pytest.raises(ValueError, match="horizon_steps"):
        min_ade_fde(s, t, m, horizon_steps=3)


def test_min_ade_fde_ignores_garbage_at_masked_steps() -> None:
    s, t, m = _displacement_case()
    s2, t2 = s.clone(), t.clone()
    t2[0, 1, 1] = -1e9
    s2[0, 2] = 1e9
    a, b = min_ade_fde(s, t, m), min_ade_fde(s2, t2, m)
    assert torch.equal(a.min_ade, b.min_ade) and torch.equal(a.min_fde, b.min_fde)


def test_miss_rate_hand_values() -> None:
    s, t, m = _displacement_case()
    r = miss_rate(s, t, m, threshold=0.5)  # min FDEs 0 and 1
    assert r.value[0].tolist() == [0.0, 1.0, 0.0]
    assert r.mean() == pytest.approx(0.5)
    assert miss_rate(s, t, m, threshold=1.0).mean() == 0.0


def test_kde_nll_matches_scipy() -> None:
    g = torch.Generator().manual_seed(3)
    samples = torch.randn(1, 2, 20, 3, 2, generator=g, dtype=torch.float64) * torch.tensor([1.0, 0.5])
    truth = torch.randn(1, 2, 3, 2, generator=g, dtype=torch.float64)
    mask = torch.tensor([[[True, True, True], [True, False, True]]])
    r = kde_nll(samples, truth, mask)
    expected = []
    for i in range(2):
        nll = []
        for t in range(3):
            if not mask[0, i, t]:
                continue
            kde = gaussian_kde(samples[0, i, :, t].numpy().T)
            nll.append(-max(float(kde.logpdf(truth[0, i, t].numpy())[0]), KDE_LOG_PDF_LOWER_BOUND))
        expected.append(np.mean(nll))
    assert r.value[0].tolist() == pytest.approx(expected, rel=1e-4)
    assert r.valid[0].tolist() == [True, True]


def test_kde_nll_of_identical_samples_is_the_clip_bound() -> None:
    samples = torch.zeros(1, 1, 5, 2, 2)
    truth = torch.ones(1, 1, 2, 2)
    r = kde_nll(samples, truth, torch.ones(1, 1, 2, dtype=torch.bool))
    assert r.value.item() == pytest.approx(-KDE_LOG_PDF_LOWER_BOUND)
    with pytest.raises(ValueError, match="2 samples"):
        kde_nll(samples[:, :, :1], truth, torch.ones(1, 1, 2, dtype=torch.bool))


def _poses(xy_heading: list[list[tuple[float, float, float]]]) -> torch.Tensor:
    """[N][T] (x, y, heading) -> [1, N, 1, T, 3]."""
    return torch.tensor(xy_heading, dtype=torch.float32)[None, :, None]


def test_cross_collision_pedestrian_discs() -> None:
    # Two pedestrians 0.3 m apart at step 1 (< 0.2 + 0.2), a third 0.5 m from the second (no overlap).
    s = _poses([[(0, 0, 0), (0, 0, 0)], [(5, 0, 0), (0.3, 0, 0)], [(5, 0.5, 0), (0.8, 0, 0)]])
    kind = torch.full((1, 3), int(AgentKind.PEDESTRIAN), dtype=torch.int8)
    nan = torch.full((1, 3), math.nan)
    r = cross_collision_rate(s, torch.ones(1, 3, dtype=torch.bool), nan, nan, kind)
    assert r.value[0, 0].tolist() == [[0, 1, 0], [0, 0, 0], [0, 0, 0]]
    assert r.count() == 3 and r.mean() == pytest.approx(1 / 3)


def test_cross_collision_vehicle_circles_and_padding() -> None:
    # Cars 4.5 x 1.8 heading +x. Sample 0: end to end 4.0 m apart (overlap); sample 1: 6 m apart (clear).
    # Agent 2 is padding sitting on top of agent 0: never counted.
    s = torch.zeros(1, 3, 2, 1, 3)
    s[0, 1, 0, 0, 0] = 4.0
    s[0, 1, 1, 0, 0] = 6.0
    length, width = torch.full((1, 3), 4.5), torch.full((1, 3), 1.8)
    mask = torch.tensor([[True, True, False]])
    r = cross_collision_rate(s, mask, length, width)
    assert r.count() == 2  # one real pair, two sample indices
    assert r.value[0, :, 0, 1].tolist() == [1.0, 0.0]
    # Side by side: 1.5 m apart laterally overlaps, 3.0 m does not.
    s2 = torch.zeros(1, 2, 2, 1, 3)
    s2[0, 1, 0, 0, 1] = 1.5
    s2[0, 1, 1, 0, 1] = 3.0
    r2 = cross_collision_rate(s2, torch.ones(1, 2, dtype=torch.bool), length[:, :2], width[:, :2])
    assert r2.value[0, :, 0, 1].tolist() == [1.0, 0.0]


def test_footprint_discs_cover_the_rectangle() -> None:
    fp = Footprint()
    ln, wd = 4.5, 1.8
    r = math.hypot(ln / (2 * fp.circles), wd / 2)
    corner_to_last_disc = math.hypot(ln / 2 - (ln / 2 - ln / (2 * fp.circles)), wd / 2)
    assert corner_to_last_disc <= r + 1e-9
    with pytest.raises(ValueError):
        Footprint(circles=0)


def test_kinematic_feasibility_hand_values() -> None:
    # dt 0.1: x = 0, 1, 2, 3.5 -> speeds 10, 10, 15 -> accelerations 0, 50 m/s^2: step 3 infeasible.
    s = _poses([[(0, 0, 0), (1, 0, 0), (2, 0, 0), (3.5, 0, 0)]])
    r = kinematic_feasibility(s, 0.1)
    assert r.valid[0, 0, 0].tolist() == [False, True, True, True]
    assert r.value[0, 0, 0].tolist() == [0.0, 1.0, 1.0, 0.0]
    assert r.mean() == pytest.approx(2 / 3)
    r0 = kinematic_feasibility(
        s, 0.1, initial_pose=torch.tensor([[[-1.0, 0.0, 0.0]]]), initial_speed=torch.tensor([[10.0]])
    )
    assert r0.mean() == pytest.approx(3 / 4)


def test_kinematic_feasibility_yaw_rate_and_curvature() -> None:
    # 10 m/s with 0.2 rad per 0.1 s: yaw rate 2 rad/s > 1.1.
    s = _poses([[(0, 0, 0), (1, 0, 0.2)]])
    assert kinematic_feasibility(s, 0.1).mean() == 0.0
    # 2 m/s with 0.1 rad per 0.1 s: yaw rate 1.0 (ok) but curvature 0.5 1/m > 0.44.
    s = _poses([[(0, 0, 0), (0.2, 0, 0.1)]])
    assert kinematic_feasibility(s, 0.1).mean() == 0.0
    assert kinematic_feasibility(s, 0.1, KinematicLimits.for_kind("pedestrian")).mean() == 1.0


def test_kinematic_feasibility_accepts_a_bicycle_at_its_bounds() -> None:
    # A circle at curvature 0.26 1/m (steering 0.6 rad on a 2.7 m wheelbase) at 3 m/s, braking at 8 m/s^2.
    dt, kappa = 0.1, math.tan(0.6) / 2.7
    v = torch.clamp(3.0 + 1.0 - 8.0 * torch.arange(30) * dt, min=0.5)
    s = torch.cumsum(v * dt, 0)
    psi = kappa * s
    xy = torch.stack([torch.sin(psi) / kappa, (1 - torch.cos(psi)) / kappa], -1)
    poses = torch.cat([xy, psi[:, None]], -1)[None, None, None]
    assert kinematic_feasibility(poses, dt).mean() == 1.0


def test_masked_agents_never_counted_in_feasibility() -> None:
    s = _poses([[(0, 0, 0), (1, 0, 0)], [(0, 0, 0), (100, 0, 3)]])
    r = kinematic_feasibility(s, 0.1, agent_mask=torch.tensor([[True, False]]))
    assert r.count() == 1 and r.mean() == 1.0


def test_metric_result_checks_shapes() -> None:
    with pytest.raises(ValueError):
        MetricResult(torch.zeros(2), torch.ones(3, dtype=torch.bool))
    assert math.isnan(MetricResult(torch.zeros(2), torch.zeros(2, dtype=torch.bool)).mean())


def _inputs(samples: torch.Tensor, truth: torch.Tensor, mask: torch.Tensor) -> MetricInputs:
    b, n = truth.shape[:2]
    return MetricInputs(
        samples=samples,
        truth=truth,
        mask=mask,
        agent_mask=mask.any(-1),
        length=torch.full((b, n), 4.5),
        width=torch.full((b, n), 1.8),
        kind=torch.zeros(b, n, dtype=torch.int8),
        dt=0.1,
    )


def test_accumulator_sums_and_counts_across_batches() -> None:
    s, t, m = _displacement_case()
    s3 = torch.cat([s, torch.zeros(1, 3, 2, 2, 1)], -1)
    acc = MetricAccumulator(metrics=("min_ade", "min_fde", "miss_rate"), horizons=(None, 1))
    acc.update(_inputs(s3, t, m))  # agents: minADE 0.75 and 1.0
    one = torch.zeros(1, 1, 2, 2, 3)  # a second batch: one agent, truth at 3 m -> minADE 3
    acc.update(
        _inputs(one, torch.full((1, 1, 2, 2), 3.0) * torch.tensor([1.0, 0.0]), torch.ones(1, 1, 2, dtype=torch.bool))
    )
    res = acc.result()
    assert res["min_ade"] == pytest.approx((0.75 + 1.0 + 3.0) / 3)  # not the mean of the batch means
    assert res["min_ade@1"] == pytest.approx((0.0 + 1.0 + 3.0) / 3)
    assert acc.counts["min_ade"] == 3
    other = MetricAccumulator(metrics=("min_ade",))
    other.update(_inputs(one, torch.zeros(1, 1, 2, 2), torch.ones(1, 1, 2, dtype=torch.bool)))
    acc.merge(other)
    assert acc.counts["min_ade"] == 4
    with pytest.raises(ValueError, match="unknown metrics"):
        MetricAccumulator(metrics=("nope",))


def test_every_registered_metric_runs() -> None:
    s, t, m = _displacement_case()
    s3 = torch.cat([s, torch.zeros(1, 3, 2, 2, 1)], -1)
    for name, fn in METRICS.items():
        r = fn(_inputs(s3, t, m), None)
        assert r.value.shape == r.valid.shape, name
        assert torch.isfinite(r.value).all() and r.count() > 0, name
        assert not (r.value * ~r.valid).any(), name
