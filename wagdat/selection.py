"""Picking K representative trajectories out of S > K samples (``latent.sample_select = "kmeans"`` or
``"kmedoids"``).

A generative model's K i.i.d. draws crowd where its density is high: for a best-of-K score, several draws land on
the same manoeuvre. Drawing S candidates and keeping the medoids of a K-means clustering keeps one sample per
cluster, so the K samples spread over the distribution the way its mass does (each kept sample stands for the
candidates of its cluster). The kept samples are real samples (the medoids, not the cluster means), so whatever
holds for every sample, kinematic feasibility included, holds for them.

Every agent is clustered on its own, all agents at once (no Python loop over agents). Every distance comes from
one Gram matrix per agent, computed once in float64: a centre is a mean of points, so its distances follow from
the points' inner products (``|x - c|^2 = x.x - 2 x.c + c.c``), and Lloyd's iterations never touch the coordinates
again. That keeps the selection to ~100 small tensor operations whatever S is (torch's per-operation overhead,
not arithmetic, is the cost at these sizes), and float64 keeps the cancellation in the subtraction far below any
distance that matters.

K-medoids (``"kmedoids"``) keeps instead the K candidates that leave all S the least average displacement to their
nearest kept one: best-of-K ADE of the model's own distribution, the quantity the benchmark scores. It works on
the S x S matrix of average displacements (no centres: every step of it picks among the candidates), starts
greedily (PAM's build) and swaps while a swap helps (PAM's swap phase, FastPAM1's scoring of every swap at once).

``order_by_progress`` (``latent.sample_order = "progress"``) then sorts each agent's kept samples by the distance
they travel, so that a scene's k-th samples pair the agents at the same rank of their speed distributions.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

# The selections that keep K of more candidates (latent.sample_select but "iid").
METHODS = ("kmeans", "kmedoids")
KMEANS_ITERATIONS = 10
KMEDOIDS_SWAPS = 8  # rounds of K-medoids swaps at most (one swap per agent each)
TIE_BREAK = 1e-3
SWAP_TOLERANCE = 1e-5  # the relative gain in cost below which K-medoids keeps its point (float32 sums)


def order_by_progress(poses: Tensor) -> Tensor:
    """Sort each agent's samples by the distance they travel, shortest first (``latent.sample_order = "progress"``).

    Args:
        poses: [M, K, T, >= 2] trajectories in each agent's t0 frame (its present position at the origin).

    Returns:
        The same samples, reordered along K (a stable sort: equal distances keep their order).
    """
    xy = poses[..., :2]
    steps = torch.cat([xy[..., :1, :], xy[..., 1:, :] - xy[..., :-1, :]], dim=-2)  # from the origin, then step by step
    travelled = steps.norm(dim=-1).sum(-1)  # [M, K]
    order = travelled.argsort(dim=-1, stable=True)
    return poses.gather(1, order[..., None, None].expand_as(poses))


def candidate_count(k: int, factor: float) -> int:
    """The draws behind ``k`` kept samples at ``factor`` candidates per kept sample: ``ceil(factor * k)``, at least k
    (a factor that is a float rounding above an integer, 1.1 * 10, does not add a draw)."""
    return max(k, math.ceil(factor * k - 1e-9))


def _gram(x: Tensor) -> tuple[Tensor, Tensor]:
    """The Gram matrices [M, S, S] of points x [M, S, D] (float64) and their diagonals [M, S]."""
    x64 = x.double()
    gram = torch.bmm(x64, x64.transpose(1, 2))
    return gram, torch.diagonal(gram, dim1=1, dim2=2)


def _check_k(k: int, s: int) -> None:
    if not 1 <= k <= s:
        raise ValueError(f"k must be in 1..{s}, got {k}")


def _farthest_points(gram: Tensor, sq: Tensor, k: int) -> Tensor:
    """``farthest_points`` on a Gram matrix [M, S, S] and its diagonal [M, S]."""
    m, s = sq.shape
    rows = torch.arange(m, device=sq.device)
    # |x_i - mean|^2 = x_i.x_i - 2 x_i.mean + mean.mean; the last term is the same for every i.
    first = (sq - 2.0 * gram.mean(dim=2)).argmin(dim=1)  # [M]
    pair = sq[:, :, None] + sq[:, None, :] - 2.0 * gram  # [M, S, S] squared distances
    taken = [first]
    nearest = pair[rows, first]  # [M, S] squared distance to the nearest point taken
    for _ in range(k - 1):
        nxt = nearest.argmax(dim=1)
        taken.append(nxt)
        nearest = torch.minimum(nearest, pair[rows, nxt])
    return torch.stack(taken, dim=1)


def farthest_points(x: Tensor, k: int) -> Tensor:
    """Farthest-point order: the point nearest the mean first, then each time the point farthest from those taken.

    Args:
        x: [M, S, D] points; k: how many to take (<= S).

    Returns:
        [M, k] indices into S, distinct per row.
    """
    _check_k(k, x.shape[1])
    return _farthest_points(*_gram(x), k)


def _centre_distances(gram: Tensor, sq: Tensor, members: Tensor) -> Tensor:
    """Squared distances [M, S, K] from every point to the mean of each cluster's ``members`` [M, S, K] (0/1,
    float64, at least one member per cluster)."""
    count = members.sum(dim=1)  # [M, K]
    inner = torch.bmm(gram, members) / count[:, None]  # [M, S, K]: x_i . c_j
    centre_sq = (members * inner).sum(dim=1) / count  # [M, K]: c_j . c_j
    return sq[:, :, None] - 2.0 * inner + centre_sq[:, None]


def kmeans_medoids(x: Tensor, k: int, iterations: int = KMEANS_ITERATIONS) -> Tensor:
    """The medoids of a K-means clustering of each row's points.

    Lloyd's iterations from farthest-point centres (each a cluster of one point to start; a cluster left empty
    keeps its centre), until no assignment changes or ``iterations`` ran; then each centre, in order, takes the
    nearest point not taken by an earlier centre (so the k indices are distinct; with k = S every point is kept),
    of points as near as each other (within ``TIE_BREAK``, relative) the earlier one.

    Args:
        x: [M, S, D] points (a trajectory flattened to D = T * 2 coordinates).
        k: clusters per row, 1..S.
        iterations: Lloyd's iterations at most.

    Returns:
        [M, k] indices into S, distinct per row.
    """
    m, s, _ = x.shape
    _check_k(k, s)
    gram, sq = _gram(x)
    members = torch.zeros(m, s, k, dtype=gram.dtype, device=x.device)
    members.scatter_(1, _farthest_points(gram, sq, k)[:, None, :], 1.0)  # [M, S, k]: one seed point per cluster
    assign = None
    for _ in range(iterations):
        new = _centre_distances(gram, sq, members).argmin(dim=-1)  # [M, S]
        if assign is not None and torch.equal(new, assign):
            break
        assign = new
        update = torch.zeros_like(members).scatter_(2, assign[..., None], 1.0)
        # A cluster left without points keeps its centre (its previous members define it).
        members = torch.where(update.sum(dim=1, keepdim=True) > 0, update, members)
    # A two-point cluster's mean is as far from both: a tie that float noise would break differently from one
    # batch to the next. Scaling each distance by up to 1 + TIE_BREAK with the draw's index breaks such ties
    # (equal up to rounding) toward the earlier draw and leaves real differences alone.
    order = torch.arange(s, device=x.device, dtype=gram.dtype) / s
    dist = _centre_distances(gram, sq, members).clamp(min=0.0).transpose(1, 2) * (1.0 + TIE_BREAK * order)
    picked = dist.argmin(dim=2)  # [M, k]
    if bool((picked.sort(dim=1).values.diff(dim=1) == 0).any()):  # two centres share a nearest point: resolve
        rows = torch.arange(m, device=x.device)
        free = torch.ones(m, s, dtype=torch.bool, device=x.device)
        chosen = []
        for j in range(k):
            i = dist[:, j].masked_fill(~free, float("inf")).argmin(dim=1)  # [M]
            free[rows, i] = False
            chosen.append(i)
        picked = torch.stack(chosen, dim=1)
    return picked


def ade_distances(x: Tensor) -> Tensor:
    """The average displacement between every two trajectories of a row: ``mean_t |x_i,t - x_j,t|``.

    Float32, one step at a time (an [M, S, S] block per step stays in the cache; on this project's CPU that is
    faster than ``torch.cdist`` over all steps in float64): for positions within kilometres of the origin (the
    model passes each agent's own frame) the rounding stays below a millimetre.

    Args:
        x: [M, S, T, 2] positions.

    Returns:
        [M, S, S] float32, symmetric, zero on the diagonal.
    """
    m, s, t, _ = x.shape
    xy = x.float().permute(3, 2, 0, 1).contiguous()  # [2, T, M, S]
    total = torch.zeros(m, s, s, dtype=torch.float32, device=x.device)
    for step in range(t):
        px, py = xy[0, step], xy[1, step]  # [M, S]
        total += torch.hypot(px[:, :, None] - px[:, None, :], py[:, :, None] - py[:, None, :])
    return total / t


def greedy_medoids(dist: Tensor, k: int) -> Tensor:
    """PAM's build phase: each row's k points taken one at a time, each time the point that most lowers the sum,
    over all points, of the distance to their nearest taken point (the first one: the point with the least total
    distance to all others; of equal points, the first).

    Args:
        dist: [M, S, S] symmetric distances; k: 1..S.

    Returns:
        [M, k] distinct indices into S, in the order taken.
    """
    m, s, _ = dist.shape
    _check_k(k, s)
    rows = torch.arange(m, device=dist.device)
    first = dist.sum(dim=1).argmin(dim=1)  # [M]
    taken = [first]
    near = dist[rows, first]  # [M, S]: each point's distance to its nearest taken point
    for _ in range(k - 1):
        cost = torch.minimum(dist, near[:, :, None]).sum(dim=1)  # [M, S]: the sum with point c taken too
        cost.scatter_(1, torch.stack(taken, dim=1), float("inf"))
        nxt = cost.argmin(dim=1)
        taken.append(nxt)
        near = torch.minimum(near, dist[rows, nxt])
    return torch.stack(taken, dim=1)


def kmedoids(dist: Tensor, start: Tensor, swaps: int = KMEDOIDS_SWAPS) -> Tensor:
    """K-medoids by swaps (PAM's swap phase, every swap of a row scored at once as in FastPAM1): each round, every
    row replaces one kept point by the point whose swap most lowers its cost (the sum, over all its points, of the
    distance to their nearest kept point), until no swap lowers a cost or ``swaps`` rounds ran.

    With ``d1``, ``d2`` each point's distances to its nearest and second-nearest kept point, the cost with kept
    slot j given to point c is ``sum_i min(d_ic, d1_i)`` plus, over the points whose nearest is j,
    ``min(d_ic, d2_i) - min(d_ic, d1_i)``: one column sum and one batched matrix product per round score every
    (j, c). A swap is taken only where it lowers the cost by more than ``SWAP_TOLERANCE``, relative, so float
    noise in the sums never decides it; of equal swaps, the first. Each row runs on its own: the rows it is batched
    with do not change its result.

    Args:
        dist: [M, S, S] symmetric distances.
        start: [M, k] distinct indices into S to start from.
        swaps: rounds at most.

    Returns:
        [M, k] distinct indices into S (slot j holds ``start``'s j-th or what replaced it).
    """
    m, s, _ = dist.shape
    kept = start.clone()
    k = kept.shape[1]
    if k == s:
        return kept
    rows = torch.arange(m, device=dist.device)
    inf = float("inf")
    for _ in range(swaps):
        to_kept = dist.gather(1, kept[:, :, None].expand(m, k, s))  # [M, k, S]: symmetric, so d(i, kept_j)
        d1, nearest = to_kept.min(dim=1)  # [M, S]
        own = torch.zeros(m, k, s, dtype=torch.bool, device=dist.device).scatter_(1, nearest[:, None], True)
        d2 = to_kept.masked_fill(own, inf).amin(dim=1) if k > 1 else torch.full_like(d1, inf)
        with_d1 = torch.minimum(dist, d1[:, :, None])  # [M, S(i), S(c)]
        delta = torch.minimum(dist, d2[:, :, None]).sub_(with_d1)
        cost_with = torch.baddbmm(with_d1.sum(dim=1)[:, None, :], own.to(dist.dtype), delta)  # [M, k, S(c)]
        kept_mask = torch.zeros(m, 1, s, dtype=torch.bool, device=dist.device).scatter_(2, kept[:, None], True)
        cost_with.masked_fill_(kept_mask, inf)  # a kept point cannot come in again
        best_cost, best = cost_with.view(m, k * s).min(dim=1)  # the first of equal minima
        swap = best_cost < d1.sum(dim=1) * (1.0 - SWAP_TOLERANCE)
        if not bool(swap.any()):
            break
        slot, point = best // s, best % s
        kept[rows, slot] = torch.where(swap, point, kept[rows, slot])
    return kept


def select_representatives(trajectories: Tensor, k: int, method: str = "kmeans") -> Tensor:
    """K of the S samples per agent: the medoids of a K-means clustering of their positions, or (``method =
    "kmedoids"``) K-medoids on the average displacement between the samples (``greedy_medoids``, then
    ``kmedoids``' swaps): the K samples that leave the S candidates the least average displacement to their
    nearest kept one, which is best-of-K ADE of the model's own distribution (K-means minimises the squared
    distance instead, on which outlying candidates weigh more).

    Args:
        trajectories: [M, S, T, P] samples (positions in the first two of P); S >= k.
        k: how many to keep.
        method: ``"kmeans"`` or ``"kmedoids"``.

    Returns:
        [M, k, T, P]: the kept samples, in the clustering's order (which carries no likelihood).

    Raises:
        ValueError: k not in 1..S, or an unknown method.
    """
    m, s, t, p = trajectories.shape
    _check_k(k, s)
    if method not in METHODS:
        raise ValueError(f"method must be {' or '.join(map(repr, METHODS))}, got {method!r}")
    if s == k:
        return trajectories
    if method == "kmedoids":
        dist = ade_distances(trajectories[..., :2])
        index = kmedoids(dist, greedy_medoids(dist, k))
    else:
        index = kmeans_medoids(trajectories[..., :2].reshape(m, s, t * 2), k)
    return trajectories.gather(1, index[:, :, None, None].expand(-1, -1, t, p))
