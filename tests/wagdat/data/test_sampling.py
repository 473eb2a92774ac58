from __future__ import annotations

import numpy as np
import pytest

from wagdat.data.sampling import SizeBucketBatchSampler, padded_pairs


def _sizes(n: int = 1000) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.where(rng.random(n) < 0.1, rng.integers(30, 70, n), rng.integers(1, 12, n))


def test_every_scene_once_per_epoch_in_batches_of_the_size_asked() -> None:
    sizes = _sizes()
    sampler = SizeBucketBatchSampler(sizes, 16, seed=3, pool_batches=10)
    batches = list(sampler)
    assert len(batches) == len(sampler)
    flat = [i for b in batches for i in b]
    assert sorted(flat) == list(range(len(sizes)))
    # Only the last batch of each pool of 160 scenes may be short: 1000 = 6 * 160 + 40.
    assert sum(len(b) < 16 for b in batches) <= 7


def test_bucketing_cuts_the_padded_pairs_and_epochs_differ() -> None:
    sizes = _sizes()
    plain = list(SizeBucketBatchSampler(sizes, 16, pool_batches=1))
    bucketed = SizeBucketBatchSampler(sizes, 16, pool_batches=50)
    first = list(bucketed)
    assert padded_pairs(first, sizes) * 3 < padded_pairs(plain, sizes)
    assert list(bucketed) == first  # same epoch, same order
    bucketed.set_epoch(1)
    assert list(bucketed) != first


def test_ranks_get_disjoint_equal_shares() -> None:
    sizes = _sizes(999)
    shares = [list(SizeBucketBatchSampler(sizes, 16, seed=1, rank=r, world_size=2)) for r in (0, 1)]
    assert len(shares[0]) == len(shares[1]) == len(SizeBucketBatchSampler(sizes, 16, seed=1, rank=0, world_size=2))
    assert not {i for b in shares[0] for i in b} & {i for b in shares[1] for i in b}


def test_no_shuffle_keeps_the_order() -> None:
    assert list(SizeBucketBatchSampler([3, 1, 2, 5, 4], 2, shuffle=False)) == [[0, 1], [2, 3], [4]]


def test_weights_set_the_visits_per_epoch() -> None:
    sizes = _sizes(400)
    weights = np.where(np.arange(400) < 100, 2.0, np.where(np.arange(400) < 200, 0.0, 0.5))
    sampler = SizeBucketBatchSampler(sizes, 16, seed=4, weights=weights)
    visits = np.zeros(400, dtype=np.int64)
    for epoch in range(40):
        sampler.set_epoch(epoch)
        for batch in sampler:
            np.add.at(visits, batch, 1)
    assert (visits[:100] == 80).all() and (visits[100:200] == 0).all()  # whole weights: exactly so often
    assert 0.45 < visits[200:].mean() / 40 < 0.55 and len(set(visits[200:])) > 5  # a fraction: a chance
    assert len(SizeBucketBatchSampler(sizes, 16, weights=np.ones(400))) == len(SizeBucketBatchSampler(sizes, 16))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"batch_size": 0},
        {"pool_batches": 0},
        {"rank": 2, "world_size": 2},
        {"weights": [1.0]},
        {"weights": [1.0, -0.5]},
        {"weights": [1.0, float("nan")]},
    ],
)
def test_bad_arguments(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        SizeBucketBatchSampler([1, 2], **{"batch_size": 2, **kwargs})


def test_groups_mix_every_batch_in_their_shares_while_grouping_sizes() -> None:
    # Two "networks": group 1's scenes are all larger than group 0's, so sorting by raw size alone puts every
    # batch (but the one at the boundary) in a single group.
    rng = np.random.default_rng(1)
    groups = rng.permutation(np.repeat([0, 1], 800))
    sizes = np.where(groups == 1, rng.integers(40, 60, 1600), rng.integers(5, 30, 1600))
    by_size = list(SizeBucketBatchSampler(sizes, 16, seed=2, pool_batches=50))
    mixed = list(SizeBucketBatchSampler(sizes, 16, seed=2, pool_batches=50, groups=groups))
    assert sorted(i for b in mixed for i in b) == list(range(1600))
    share = lambda batches: np.array([np.mean(groups[b]) for b in batches if len(b) == 16])  # noqa: E731
    assert np.mean((share(by_size) == 0) | (share(by_size) == 1)) > 0.9
    assert np.all((share(mixed) > 0.2) & (share(mixed) < 0.8))
    # Still grouped by size within each group: far less padding than plain shuffled batches.
    plain = list(SizeBucketBatchSampler(sizes, 16, seed=2, pool_batches=1))
    within = [np.ptp(sizes[b][groups[b] == 0]) for b in mixed if len(b) == 16]
    within_plain = [np.ptp(sizes[b][groups[b] == 0]) for b in plain if len(b) == 16]
    assert np.mean(within) * 3 < np.mean(within_plain)


def test_groups_must_match_the_sizes() -> None:
    with pytest.raises(ValueError, match="groups"):
        SizeBucketBatchSampler([1, 2, 3], 2, groups=[0, 1])
