"""Randomised quasi-Monte Carlo prior noise (``latent.sample_noise = "sobol"``, ``"quantile"`` and ``"lattice"``)."""

from __future__ import annotations

import pytest
import torch

from wagdat.qmc import (
    QUANTILE_SPREAD,
    lattice_generator,
    quantile_points,
    sobol_normals,
    with_lattice_axes,
    with_quantile_axis,
)


def _strata(noise: torch.Tensor, bins: int) -> torch.Tensor:
    """Which of ``bins`` equal-probability strata of N(0, 1) each value falls in."""
    u = torch.special.ndtr(noise.double())
    return torch.floor(u * bins).long().clamp(max=bins - 1)


def test_shape_dtype_and_empty() -> None:
    x = sobol_normals((5, 20, 32), torch.Generator().manual_seed(0))
    assert x.shape == (5, 20, 32) and x.dtype == torch.float32 and bool(x.isfinite().all())
    assert sobol_normals((3, 7, 2), dtype=torch.float64).dtype == torch.float64
    assert sobol_normals((0, 20, 32)).shape == (0, 20, 32)


@pytest.mark.parametrize("draws", [32, 25])
def test_every_coordinate_puts_at_most_one_draw_per_stratum(draws: int) -> None:
    """A scrambled 32-point net: each coordinate has one point in each of 32 equal-probability strata (the first
    25 points of the net: at most one); i.i.d. draws would share strata (P(no two share) ~ 1e-13 for 32)."""
    x = sobol_normals((6, draws, 32), torch.Generator().manual_seed(1))
    s = _strata(x, 32)  # [M, S, D]
    counts = torch.zeros(6, 32, 32, dtype=torch.long).scatter_add_(1, s, torch.ones_like(s))  # [M, bins, D]
    assert int(counts.max()) == 1 and int(counts.sum()) == 6 * draws * 32


def test_the_first_two_coordinates_form_a_net() -> None:
    """Every 4 x 8 (and 8 x 4) grid cell of the first two coordinates' strata holds exactly one of 32 draws."""
    x = sobol_normals((4, 32, 8), torch.Generator().manual_seed(2))
    for rows, cols in ((4, 8), (8, 4), (2, 16)):
        cell = _strata(x[..., 0], rows) * cols + _strata(x[..., 1], cols)  # [M, S]
        counts = torch.zeros(4, rows * cols, dtype=torch.long).scatter_add_(1, cell, torch.ones_like(cell))
        assert bool((counts == 1).all()), (rows, cols)


def test_marginals_are_standard_normal_and_rows_independent() -> None:
    x = sobol_normals((4000, 20, 4), torch.Generator().manual_seed(3)).double()
    assert abs(float(x.mean())) < 0.01 and abs(float(x.var()) - 1.0) < 0.02
    assert abs(float((x < 1.0).double().mean()) - float(torch.special.ndtr(torch.tensor(1.0)))) < 0.005
    # Agent i's k-th draw tells nothing of agent j's k-th (each row has its own scramble and point order).
    a, b = x[0::2, :, 0].flatten(), x[1::2, :, 0].flatten()
    assert abs(float(torch.corrcoef(torch.stack([a, b]))[0, 1])) < 0.03
    # Within a row the draws are not independent: they spread (the sample mean varies far less than 1 / S).
    assert float(x[:, :, 0].mean(dim=1).var()) < 0.2 / 20


def test_draws_repeat_with_the_seed_only() -> None:
    a = sobol_normals((3, 16, 8), torch.Generator().manual_seed(4))
    b = sobol_normals((3, 16, 8), torch.Generator().manual_seed(4))
    c = sobol_normals((3, 16, 8), torch.Generator().manual_seed(5))
    assert torch.equal(a, b) and not torch.allclose(a, c)
    assert not torch.allclose(a[0], a[1])  # rows get their own randomisation
    assert float(a.abs().max()) < 5.4  # u is kept 2^-24 from 0 and 1: at most 5.3 standard deviations


def _kmedian_residual(q: torch.Tensor) -> torch.Tensor:
    """How far each point is from the median of its cell (cells bounded halfway between neighbouring points)."""
    inf = torch.tensor([float("inf")], dtype=torch.float64)
    cdf = torch.special.ndtr(torch.cat([-inf, (q[1:] + q[:-1]) / 2, inf]))
    return (torch.special.ndtri((cdf[:-1] + cdf[1:]) / 2) - q).abs()


@pytest.mark.parametrize("draws", [1, 2, 20, 32, 100])
def test_quantile_points_lie_between_the_midpoint_quantiles_and_the_kmedian_quantizer(draws: int) -> None:
    q = quantile_points(draws)
    assert q.shape == (draws,) and q.dtype == torch.float64
    assert bool((q[1:] > q[:-1]).all()) if draws > 1 else float(q[0]) == 0.0
    torch.testing.assert_close(q, -q.flip(0), rtol=0, atol=1e-12)  # symmetric about the prior's mean
    mid = torch.special.ndtri((torch.arange(draws, dtype=torch.float64) + 0.5) / draws)
    kmedian = mid + (q - mid) / QUANTILE_SPREAD  # the quantizer the design is a share of the way to
    assert float(_kmedian_residual(kmedian).max()) < (1e-6 if draws <= 32 else 1e-3)
    # Wider than the midpoint quantiles (the quantizer's tail cells are wider than equal-probability ones; with two
    # points both are the half-lines' medians).
    assert draws < 3 or float(q[-1]) > float(mid[-1])


def test_the_kmedian_quantizer_beats_the_midpoint_quantiles_on_best_of_k() -> None:
    """What the design is for: with 20 points, the mean distance from N(0, 1) draws to the nearest point."""
    z = torch.randn(200_000, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    mid = torch.special.ndtri((torch.arange(20, dtype=torch.float64) + 0.5) / 20)
    kmedian = mid + (quantile_points(20) - mid) / QUANTILE_SPREAD

    def error(points: torch.Tensor) -> float:
        return float((z[:, None] - points[None]).abs().min(dim=1).values.mean())

    assert error(kmedian) < error(quantile_points(20)) < error(mid)


def test_the_quantile_axis_takes_the_design_in_the_rank_order_of_the_values_it_replaces() -> None:
    noise = sobol_normals((4, 20, 6), torch.Generator().manual_seed(2))
    axis = torch.tensor([0, 5, 2, 0])
    out = with_quantile_axis(noise, axis)
    q = quantile_points(20).float()
    for m, a in enumerate(axis.tolist()):
        torch.testing.assert_close(out[m, :, a].sort().values, q)
        assert torch.equal(out[m, :, a].argsort(), noise[m, :, a].argsort())  # the pairing with the rest kept
        others = [d for d in range(6) if d != a]
        assert torch.equal(out[m][:, others], noise[m][:, others])
    assert torch.equal(with_quantile_axis(noise, axis), out)  # no random bits: the same noise, the same result
    assert with_quantile_axis(noise[:0], axis[:0]).shape == (0, 20, 6)
    with pytest.raises(ValueError, match=r"axis must be \[4\]"):
        with_quantile_axis(noise, axis[:3])
    with pytest.raises(ValueError, match="draws must be >= 1"):
        quantile_points(0)


@pytest.mark.parametrize(("draws", "generator"), [(1, 1), (2, 1), (3, 1), (20, 7), (32, 13), (25, 9)])
def test_the_lattice_generator_is_the_coprime_nearest_the_golden_share(draws: int, generator: int) -> None:
    import math

    assert lattice_generator(draws) == generator and math.gcd(generator, draws) == 1
    with pytest.raises(ValueError, match="draws must be >= 1"):
        lattice_generator(0)


def test_the_lattice_axes_take_the_design_on_both_axes_paired_by_the_lattice() -> None:
    noise = sobol_normals((4, 20, 6), torch.Generator().manual_seed(3))
    axes = torch.tensor([[0, 1], [5, 2], [2, 5], [3, 0]])
    out = with_lattice_axes(noise, axes)
    q = quantile_points(20).float()
    for m, (a, b) in enumerate(axes.tolist()):
        # the first axis exactly as with_quantile_axis sets it, the others (but the second) as drawn
        torch.testing.assert_close(out[m, :, a], with_quantile_axis(noise, axes[:, 0])[m, :, a], atol=0, rtol=0)
        torch.testing.assert_close(out[m, :, b].sort().values, q)  # every design point once on the second axis
        rank = out[m, :, a].argsort().argsort()
        torch.testing.assert_close(out[m, :, b], q[(rank * 7) % 20])  # rank r on the first: point 7r mod 20
        others = [d for d in range(6) if d not in (a, b)]
        assert torch.equal(out[m][:, others], noise[m][:, others])
    # The 20 pairs spread over the plane: in units of the design's ranks no two lie closer than 3 (a diagonal
    # pairing, rank r with rank r, would put neighbours 1.4 apart; the lattice's nearest pairs are (3, 1) apart).
    ranks = torch.stack([out[0, :, 0].argsort().argsort(), out[0, :, 1].argsort().argsort()], dim=1).double()
    gaps = torch.cdist(ranks, ranks) + torch.eye(20, dtype=torch.float64) * 100
    assert float(gaps.min()) >= 3.0
    assert torch.equal(with_lattice_axes(noise, axes), out)  # no random bits
    assert with_lattice_axes(noise[:0], axes[:0]).shape == (0, 20, 6)
    with pytest.raises(ValueError, match=r"axes must be \[4, 2\]"):
        with_lattice_axes(noise, axes[:, :1])
    with pytest.raises(ValueError, match="must differ"):
        with_lattice_axes(noise, torch.tensor([[0, 0], [1, 2], [2, 3], [3, 4]]))
