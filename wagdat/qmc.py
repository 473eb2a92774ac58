"""Randomised quasi-Monte Carlo prior noise (``latent.sample_noise = "sobol"``).

K independent standard-normal draws leave gaps and clumps: with 32 latent dimensions and a few dozen draws per
agent, some regions of the prior get two draws and others none. A scrambled Sobol' point set spreads the same
number of draws evenly: every coordinate of a 2^b-point set has exactly one point in each of the 2^b equal-width
strata of [0, 1), every pair of early coordinates one point per 2^b cells of a grid, and so on (a (t, b, d)-net);
the inverse normal CDF maps it to N(0, I) noise. Each point is still marginally N(0, I), so every sample remains a
draw of the model; what changes is that an agent's set of draws covers its prior the way a much larger i.i.d. set
would. (Measured on the SUMO validation scenes: minADE_20 of i.i.d. prior draws with this noise is below that of the
K-means selection over twice as many i.i.d. draws; README, "Sample selection".)

The randomisation is Matousek's: a random lower-triangular binary matrix (linear matrix scrambling) and a random
digital shift, drawn per agent and coordinate, applied to the net's leading b bits; the bits below are uniform (a
uniform offset within the point's stratum). Every agent gets its own independent randomisation, and its points a
random order, so agent i's k-th draw is independent of agent j's k-th (the net's point order would otherwise pair
them). All agents at once, ~30 tensor operations whatever their number: the scrambling is GF(2)-linear, so one
lookup table of 2^b entries per agent and coordinate holds it (built by doubling, b steps).

With S draws that are not a power of two, the first S points of the 2^b-point net are used (still stratified, less
evenly). Draws come from ``generator`` only, so a seeded request repeats.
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
