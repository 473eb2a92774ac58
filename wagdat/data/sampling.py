"""Batches of scenes of similar size: the padding of a batch costs as its largest scene.

Every pairwise tensor of the model (relation features, attention energies) is ``[B, T, N, N]`` with N the largest
scene of the batch, so a batch that mixes one crowd of 60 pedestrians with 63 scenes of 5 pays for 64 crowds. The
sampler shuffles the scenes, cuts the shuffled order into pools of ``pool_batches`` batches, sorts each pool by
scene size, cuts it into batches and shuffles the batches: each batch holds scenes of similar size, the epoch still
visits every scene once in a random order, and a pool of 50 batches keeps the batches' mix close to the data's.

With ``groups`` (the scenes' network, ``SceneSet.source_id``) a pool is sorted by each scene's size *rank within
its group* instead of its raw size, so every batch holds each group in its share of the pool, at a similar
quantile of that group's sizes. Sorting by raw size alone puts one network in most batches when networks differ
in size (SUMO training split: 46 vehicles per highway-ramp scene, 30 per roundabout scene, 24 per intersection
scene), so most updates see a single network; with groups every update sees all three.

Measured with ``padded_pairs`` over one epoch of each sampler: the padded pair count ``sum_b B * N_b^2`` drops
7.7-8.0x on the ETH/UCY folds' training splits (5.0x on the univ fold's, whose scenes are smaller) at 64 scenes
per batch, and 2.3x on the SUMO training split at 16 (28.2 -> 12.3 million pairs per epoch; with the networks as
groups 20.3 million, and the largest network's share of a batch 0.38 on average against 0.74 by raw size).

With ``weights`` (one per scene, ``[train] source_weights``) an epoch visits scene i ``floor(w_i)`` times plus once
more with probability ``w_i - floor(w_i)``, drawn afresh each epoch (weight 1: once, as without weights).

Under DistributedDataParallel every rank draws the same batch order (same seed and epoch) and takes batches
``rank, rank + world, ...`` of it, truncated to the same count on every rank.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import torch


class SizeBucketBatchSampler(torch.utils.data.Sampler[list[int]]):
    """Yields lists of dataset indices, ``batch_size`` scenes each (the last of a pool may hold fewer).

    Args:
        sizes: agents per scene, one per dataset index.
        batch_size: scenes per batch.
        shuffle: ``False`` gives the dataset order cut into batches (no sorting: validation).
        seed: with ``set_epoch``, fixes the order of an epoch.
        pool_batches: batches per sorted pool (1: plain shuffled batches).
        rank, world_size: this process's share under DDP.
        groups: optional group label per dataset index (e.g. the network); batches then mix the groups in
            their shares of each pool, sorted by size within each group (module docstring).
        weights: optional visits per epoch of each dataset index (non-negative, expected value; module
            docstring); shuffled orders only.
    """

    def __init__(
        self,
        sizes: Sequence[int] | np.ndarray,
        batch_size: int,
        shuffle: bool = True,
        seed: int = 0,
        pool_batches: int = 50,
        rank: int = 0,
        world_size: int = 1,
        groups: Sequence[int] | np.ndarray | None = None,
        weights: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        if batch_size < 1 or pool_batches < 1:
            raise ValueError(f"batch_size and pool_batches must be >= 1, got {batch_size}, {pool_batches}")
        if not 0 <= rank < world_size:
            raise ValueError(f"rank {rank} outside world size {world_size}")
        self.sizes = np.asarray(sizes, dtype=np.int64)
        self.groups = None if groups is None else np.asarray(groups, dtype=np.int64)
        if self.groups is not None and self.groups.shape != self.sizes.shape:
            raise ValueError(f"groups has {self.groups.shape} entries for {self.sizes.shape} scenes")
        self.weights = None if weights is None else np.asarray(weights, dtype=np.float64)
        if self.weights is not None:
            if self.weights.shape != self.sizes.shape:
                raise ValueError(f"weights has {self.weights.shape} entries for {self.sizes.shape} scenes")
            if not (np.isfinite(self.weights).all() and (self.weights >= 0).all()):
                raise ValueError("weights must be finite and >= 0")
        self.batch_size, self.shuffle, self.seed = batch_size, shuffle, seed
        self.pool_batches, self.rank, self.world_size = pool_batches, rank, world_size
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def _all_batches(self) -> list[list[int]]:
        n = len(self.sizes)
        if not self.shuffle:
            return [list(range(i, min(i + self.batch_size, n))) for i in range(0, n, self.batch_size)]
        rng = np.random.default_rng([self.seed, self.epoch])
        if self.weights is None:
            order = rng.permutation(n)
        else:
            whole = np.floor(self.weights)
            visits = whole.astype(np.int64) + (rng.random(n) < self.weights - whole)
            order = rng.permutation(np.repeat(np.arange(n), visits))
        n = len(order)
        pool = self.batch_size * self.pool_batches
        batches: list[list[int]] = []
        for start in range(0, n, pool):
            chunk = order[start : start + pool]
            chunk = chunk[np.argsort(self._sort_keys(chunk), kind="stable")]
            batches += [chunk[i : i + self.batch_size].tolist() for i in range(0, len(chunk), self.batch_size)]
        return [batches[i] for i in rng.permutation(len(batches))]

    def _sort_keys(self, chunk: np.ndarray) -> np.ndarray:
        """Raw sizes, or with groups each scene's size quantile within its group in this chunk."""
        if self.groups is None:
            return self.sizes[chunk]
        keys = np.empty(len(chunk), dtype=np.float64)
        labels = self.groups[chunk]
        for g in np.unique(labels):
            where = np.flatnonzero(labels == g)
            ranks = np.empty(len(where), dtype=np.float64)
            ranks[np.argsort(self.sizes[chunk[where]], kind="stable")] = np.arange(len(where))
            keys[where] = (ranks + 0.5) / len(where)
        return keys

    def __iter__(self) -> Iterator[list[int]]:
        batches = self._all_batches()
        per_rank = len(batches) // self.world_size if self.world_size > 1 else len(batches)
        yield from batches[self.rank :: self.world_size][:per_rank]

    def __len__(self) -> int:
        n = -(-len(self.sizes) // self.batch_size) if not self.shuffle else len(self._all_batches())
        return n // self.world_size if self.world_size > 1 else n


def padded_pairs(batches: Sequence[Sequence[int]], sizes: Sequence[int] | np.ndarray) -> int:
    """``sum_b len(b) * max_size_b^2``: the pair count a run of padded batches computes."""
    s = np.asarray(sizes)
    return int(sum(len(b) * int(s[list(b)].max()) ** 2 for b in batches if len(b)))
