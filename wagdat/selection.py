"""Picking K representative trajectories out of S > K samples (``latent.sample_select = "kmeans"``).

A generative model's K i.i.d. draws crowd where its density is high: for a best-of-K score, several draws land on
the same manoeuvre. Drawing S candidates and keeping the medoids of a K-means clustering keeps one sample per
cluster, so the K samples spread over the distribution the way its mass does (each kept sample stands for the
candidates of its cluster). The kept samples are real samples (the medoids, not the cluster means), so whatever
holds for every sample, kinematic feasibility included, holds for them.

Every agent is clustered on its own, all agents at once (no Python loop over agents): the distances are computed
element-wise (``torch.cdist`` without the matrix-product form), so an agent's selection does not depend on the other
agents batched with it.
"""

from __future__ import annotations

import torch
from torch import Tensor

KMEANS_ITERATIONS = 10
TIE_BREAK = 1e-3


def _sq_dist(x: Tensor, c: Tensor) -> Tensor:
    """Squared distances [M, S, K] between points x [M, S, D] and centres c [M, K, D]."""
    return torch.cdist(x, c, compute_mode="donot_use_mm_for_euclid_dist").square()


def farthest_points(x: Tensor, k: int) -> Tensor:
    """Farthest-point order: the point nearest the mean first, then each time the point farthest from those taken.

    Args:
        x: [M, S, D] points; k: how many to take (<= S).

    Returns:
        [M, k] indices into S, distinct per row.
    """
    m, s, _ = x.shape
    if not 1 <= k <= s:
        raise ValueError(f"k must be in 1..{s}, got {k}")
    rows = torch.arange(m, device=x.device)
    first = _sq_dist(x, x.mean(dim=1, keepdim=True))[..., 0].argmin(dim=1)  # [M]
    taken = [first]
    nearest = _sq_dist(x, x[rows, first][:, None])[..., 0]  # [M, S] squared distance to the nearest taken
    for _ in range(k - 1):
        nxt = nearest.argmax(dim=1)
        taken.append(nxt)
        nearest = torch.minimum(nearest, _sq_dist(x, x[rows, nxt][:, None])[..., 0])
    return torch.stack(taken, dim=1)


def kmeans_medoids(x: Tensor, k: int, iterations: int = KMEANS_ITERATIONS) -> Tensor:
    """The medoids of a K-means clustering of each row's points.

    Lloyd's iterations from farthest-point centres; then each centre, in order, takes the nearest point not taken
    by an earlier centre (so the k indices are distinct; with k = S every point is kept), of points as near as
    each other (within ``TIE_BREAK``, relative) the earlier one.

    Args:
        x: [M, S, D] points (a trajectory flattened to D = T * 2 coordinates).
        k: clusters per row, 1..S.
        iterations: Lloyd's iterations.

    Returns:
        [M, k] indices into S, distinct per row.
    """
    m, s, d = x.shape
    centres = x.gather(1, farthest_points(x, k)[..., None].expand(-1, -1, d))  # [M, k, D]
    for _ in range(iterations):
        assign = _sq_dist(x, centres).argmin(dim=-1)  # [M, S]
        onehot = torch.nn.functional.one_hot(assign, k).to(x.dtype)  # [M, S, k]
        count = onehot.sum(dim=1)  # [M, k]
        means = torch.einsum("msk,msd->mkd", onehot, x) / count.clamp(min=1)[..., None]
        centres = torch.where(count[..., None] > 0, means, centres)  # an empty cluster keeps its centre
    # A two-point cluster's mean is as far from both: a tie that float noise would break differently from one
    # batch to the next. Scaling each distance by up to 1 + TIE_BREAK with the draw's index breaks such ties
    # (equal up to rounding) toward the earlier draw and leaves real differences alone.
    order = torch.arange(s, device=x.device, dtype=x.dtype) / s
    dist = _sq_dist(x, centres).transpose(1, 2) * (1.0 + TIE_BREAK * order)  # [M, k, S]
    rows = torch.arange(m, device=x.device)
    free = torch.ones(m, s, dtype=torch.bool, device=x.device)
    picked = []
    for j in range(k):
        i = dist[:, j].masked_fill(~free, float("inf")).argmin(dim=1)  # [M]
        free[rows, i] = False
        picked.append(i)
    return torch.stack(picked, dim=1)


def select_representatives(trajectories: Tensor, k: int) -> Tensor:
    """K of the S samples per agent: the medoids of a K-means clustering of their positions.

    Args:
        trajectories: [M, S, T, P] samples (positions in the first two of P); S >= k.
        k: how many to keep.

    Returns:
        [M, k, T, P]: the kept samples, in the clustering's order (which carries no likelihood).

    Raises:
        ValueError: k not in 1..S.
    """
    m, s, t, p = trajectories.shape
    if not 1 <= k <= s:
        raise ValueError(f"k must be in 1..{s}, got {k}")
    if s == k:
        return trajectories
    index = kmeans_medoids(trajectories[..., :2].reshape(m, s, t * 2), k)
    return trajectories.gather(1, index[:, :, None, None].expand(-1, -1, t, p))
