"""Randomised quasi-Monte Carlo prior noise (``latent.sample_noise = "sobol"``; ``"quantile"`` and ``"lattice"`` at
the end).

K independent standard-normal draws leave gaps and clumps: with 32 latent dimensions and a few dozen draws per
agent, some regions of the prior get two draws and others none. A scrambled Sobol' point set spreads the same
number of draws evenly: every coordinate of a 2^b-point set has exactly one point in each of the 2^b equal-width
strata of [0, 1), every pair of early coordinates one point per 2^b cells of a grid, and so on (a (t, b, d)-net);
the inverse normal CDF maps it to N(0, I) noise. Each point is still marginally N(0, I), so every sample remains a
draw of the model; what changes is that an agent's set of draws covers its prior the way a much larger i.i.d. set
would. (Measured on the SUMO validation scenes: minADE_20 of i.i.d. prior draws with this noise is below that of the
K-means selection over twice as many i.i.d. draws; RESULTS.md, "Sample selection".)

The randomisation is Matousek's: a random lower-triangular binary matrix (linear matrix scrambling) and a random
digital shift, drawn per agent and coordinate, applied to the net's leading b bits; the bits below are uniform (a
uniform offset within the point's stratum). Every agent gets its own independent randomisation, and its points a
random order, so agent i's k-th draw is independent of agent j's k-th (the net's point order would otherwise pair
them). All agents at once, ~30 tensor operations whatever their number: the scrambling is GF(2)-linear, so one
lookup table of 2^b entries per agent and coordinate holds it (built by doubling, b steps).

With S draws that are not a power of two, the first S points of the 2^b-point net are used (still stratified, less
evenly). Draws come from ``generator`` only, so a seeded request repeats.

``"quantile"`` keeps that noise but sets each agent's principal latent axis to a fixed one-dimensional design
(``quantile_points``, ``with_quantile_axis``): the trained latent is nearly one-dimensional, and along one axis a
best-of-K design is known (the K-median quantizer), where a Sobol' set is balanced only for 2^b draws.
``"lattice"`` sets the second most sensitive axis too (``with_lattice_axes``): the same design on it, paired with the
principal axis's design by a rank-1 (Fibonacci) lattice, so the K draws spread over the plane of the two axes
instead of pairing the second axis's values at random.
"""

from __future__ import annotations

import functools
import math

import torch
from torch import Tensor

# Random bits per integer drawn: torch.randint's upper bound stays below 2^63, and b <= 62 leaves room.
_WORD_BITS = 62
# Keeps u away from 0 and 1, where the inverse CDF is infinite: at most 5.3 standard deviations (float32 resolution).
_U_MARGIN = 2.0**-24


@functools.lru_cache(maxsize=64)
def _net(draws: int, dim: int) -> tuple[int, Tensor]:
    """The first ``draws`` points of the ``dim``-dimensional Sobol' sequence as b-bit integers [dim, draws]."""
    bits = max(1, math.ceil(math.log2(draws)))
    if bits > _WORD_BITS:
        raise ValueError(f"at most 2^{_WORD_BITS} draws, got {draws}")
    points = torch.quasirandom.SobolEngine(dim, scramble=False).draw(draws, dtype=torch.float64)
    # The first 2^b points of the sequence are multiples of 2^-b, so the b-bit integers are exact.
    return bits, torch.round(points * 2**bits).long().t().contiguous()


def sobol_normals(
    shape: tuple[int, ...], generator: torch.Generator | None = None, dtype: torch.dtype = torch.float32
) -> Tensor:
    """Standard-normal noise ``[M, S, D]``: per row, S scrambled Sobol' points in D dimensions, in random order.

    Args:
        shape: ``(M, S, D)``: rows (agents), draws per row, dimensions (the latent's).
        generator: where every random bit comes from (``None``: torch's global generator).
        dtype: of the result (on the CPU).

    Returns:
        ``[M, S, D]`` noise; each entry is N(0, 1) (within 5.3 standard deviations), rows independent.
    """
    m, s, d = shape
    if m == 0 or s == 0 or d == 0:
        return torch.zeros(m, s, d, dtype=dtype)
    bits, net = _net(s, d)  # [D, S]
    words = torch.randint(0, 2**_WORD_BITS, (m, d, bits + 1), generator=generator)  # the scrambles' random bits
    # table[v] = L v (mod 2) for every b-bit v, L lower triangular with a unit diagonal, column p from words[p]:
    # bit p of v toggles bit p and, at random, the bits below it.
    table = words.new_zeros(m, d, 1)
    for p in range(bits):
        column = (words[..., p : p + 1] & ((1 << p) - 1)) | (1 << p)
        table = torch.cat([table, table ^ column], dim=2)
    shift = words[..., bits:] & ((1 << bits) - 1)  # the digital shift, [M, D, 1]
    scrambled = (table ^ shift).gather(2, net[None].expand(m, -1, -1))  # [M, D, S]
    u = (scrambled.transpose(1, 2) + torch.rand(m, s, d, generator=generator)) / 2**bits  # within each stratum
    noise = torch.erfinv(2.0 * u.clamp(_U_MARGIN, 1.0 - _U_MARGIN) - 1.0) * math.sqrt(2.0)
    order = torch.rand(m, s, generator=generator).argsort(dim=1)  # a random order of each row's points
    return noise.gather(1, order[..., None].expand(-1, -1, d)).to(dtype)


# latent.sample_noise = "quantile": the share of the way from the midpoint quantiles to the K-median quantizer that
# the design's points go (chosen on the SUMO validation scenes with a one-off script, RESULTS.md "Quantile noise": 0.5 /
# 0.75 / 1 gave minADE_20 0.3840 / 0.3838 / 0.3836 m on RA, 0.0859 / 0.0860 / 0.0870 on UI, 0.3331 / 0.3300 / 0.3278
# on HR).
QUANTILE_SPREAD = 0.75
# Lloyd iterations for the K-median quantizer, from its high-resolution approximation (points at the quantiles of
# N(0, 2): density ~ f^(1/2)): converged to 1e-11 for 20 points, within 0.002 / 0.005 / 0.008 (of the N(0, 1) scale)
# for 64 / 100 / 400 (against 200,000 iterations; Lloyd's iteration settles slowest in the tails).
_LLOYD_ITERATIONS = 1000


@functools.lru_cache(maxsize=64)
def quantile_points(draws: int) -> Tensor:
    """The ``draws`` standard-normal values of the one-axis design, ascending (float64 ``[S]``).

    The K-median quantizer of N(0, 1) (the S points that minimise ``E min_k |z - q_k|``: best-of-S absolute
    error along one axis) is reached by Lloyd's iteration: cells bounded halfway between neighbouring points, each
    point the median of its cell. The design goes ``QUANTILE_SPREAD`` of the way to it from the midpoint quantiles
    ``Phi^-1((k + 1/2) / S)``, which are narrower. Cached per ``draws`` (~0.1 s the first time).
    """
    if draws < 1:
        raise ValueError(f"draws must be >= 1, got {draws}")
    k = torch.arange(draws, dtype=torch.float64)
    mid = torch.special.ndtri((k + 0.5) / draws)
    q = math.sqrt(2.0) * mid
    inf = torch.tensor([math.inf], dtype=torch.float64)
    for _ in range(_LLOYD_ITERATIONS):
        cdf = torch.special.ndtr(torch.cat([-inf, (q[1:] + q[:-1]) / 2, inf]))
        q = torch.special.ndtri((cdf[:-1] + cdf[1:]) / 2)
    return mid + QUANTILE_SPREAD * (q - mid)


def with_quantile_axis(noise: Tensor, axis: Tensor) -> Tensor:
    """``noise [M, S, D]`` with each row's column ``axis[m]`` replaced by the S design points (``quantile_points``).

    The points take the rank order of the values they replace, so their pairing with the other columns stays the
    noise's own (random for Sobol' noise) and no random bits are drawn: the same noise gives the same result.
    """
    m, s, d = noise.shape
    if m == 0 or s == 0 or d == 0:
        return noise
    if axis.shape != (m,):
        raise ValueError(f"axis must be [{m}], got {tuple(axis.shape)}")
    index = axis.to(device=noise.device, dtype=torch.long)[:, None, None].expand(m, s, 1)
    values = quantile_points(s).to(device=noise.device, dtype=noise.dtype)[_ranks(noise, index)]  # [M, S]
    return noise.scatter(2, index, values[..., None])


def _ranks(noise: Tensor, index: Tensor) -> Tensor:
    """Each row's ranks ``[M, S]`` (0 = smallest) of the column ``index [M, S, 1]`` picks out of ``noise``."""
    return noise.gather(2, index)[..., 0].argsort(dim=1).argsort(dim=1)


# latent.sample_noise = "lattice": the lattice's generator is the integer coprime with K nearest this share of K (the
# golden ratio's 1 - 1/phi, a Fibonacci lattice's: neighbouring ranks of the principal axis land far apart on the
# second).
_LATTICE_SHARE = (3.0 - math.sqrt(5.0)) / 2.0


def lattice_generator(draws: int) -> int:
    """The rank-1 lattice's generator g for ``draws`` points: the draw of rank r along the principal axis gets the
    design's point of rank ``(r * g) mod draws`` on the second axis. The integer coprime with ``draws`` nearest
    ``0.382 * draws`` (the smaller of two as near), so every design point is used once on each axis; 1 for up to
    two draws."""
    if draws < 1:
        raise ValueError(f"draws must be >= 1, got {draws}")
    if draws <= 2:
        return 1
    target = _LATTICE_SHARE * draws
    coprime = [g for g in range(1, draws) if math.gcd(g, draws) == 1]
    return min(coprime, key=lambda g: (abs(g - target), g))


def with_lattice_axes(noise: Tensor, axes: Tensor) -> Tensor:
    """``noise [M, S, D]`` with each row's column ``axes[m, 0]`` set to the design (as ``with_quantile_axis``) and
    column ``axes[m, 1]`` to the same S design points, the draw of rank r on the first getting the point of rank
    ``(r * lattice_generator(S)) mod S``: a fixed two-dimensional point set whose every projection on either axis
    is the design. The first axis keeps the rank order of the values it replaces (so the pairing with the other
    columns stays the noise's own); the second's old values are dropped. No random bits are drawn.
    """
    m, s, d = noise.shape
    if m == 0 or s == 0 or d == 0:
        return noise
    if axes.shape != (m, 2):
        raise ValueError(f"axes must be [{m}, 2], got {tuple(axes.shape)}")
    if bool((axes[:, 0] == axes[:, 1]).any()):
        raise ValueError("the two axes of a row must differ")
    axes = axes.to(device=noise.device, dtype=torch.long)
    ranks = _ranks(noise, axes[:, :1, None].expand(m, s, 1))  # [M, S]: the first axis's ranks, kept by its design
    out = with_quantile_axis(noise, axes[:, 0])
    design = quantile_points(s).to(device=noise.device, dtype=noise.dtype)
    values = design[(ranks * lattice_generator(s)) % s]  # [M, S]
    return out.scatter(2, axes[:, 1:, None].expand(m, s, 1), values[..., None])
