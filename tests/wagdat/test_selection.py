"""K-means and K-medoids selection of representative samples (``wagdat.selection``)."""

from __future__ import annotations

import itertools

import pytest
import torch

from wagdat.selection import (
    ade_distances,
    farthest_points,
    greedy_medoids,
    kmeans_medoids,
    kmedoids,
    select_representatives,
)


def test_farthest_points_start_at_the_mean_and_take_the_far_ends() -> None:
    x = torch.tensor([[[0.0], [1.0], [2.0], [3.0], [10.0]]])  # mean 3.2: the point at 3 first
    assert farthest_points(x, 3).tolist() == [[3, 4, 0]]  # then the farthest (10, 7 away), then 0 (3 from 3)
    with pytest.raises(ValueError, match="k must be in 1..5"):
        farthest_points(x, 6)


def test_kmeans_keeps_one_medoid_per_cluster() -> None:
    g = torch.Generator().manual_seed(0)
    centres = torch.tensor([[0.0, 0.0], [20.0, 0.0], [0.0, 20.0]])
    # 30 points in three tight clusters of 18, 9 and 3 points, shuffled.
    labels = torch.tensor([0] * 18 + [1] * 9 + [2] * 3)[torch.randperm(30, generator=g)]
    x = (centres[labels] + 0.1 * torch.randn(30, 2, generator=g))[None]
    idx = kmeans_medoids(x, 3)[0]
    assert sorted(labels[idx].tolist()) == [0, 1, 2]
    # Each medoid is the point nearest its cluster's mean.
    for i in idx.tolist():
        members = x[0, labels == labels[i]]
        assert int((members - members.mean(0)).norm(dim=1).argmin()) == int((x[0, i] == members).all(1).nonzero())


def test_kmeans_indices_are_distinct_even_for_duplicate_points() -> None:
    x = torch.zeros(2, 6, 4)  # every point the same: all centres share one nearest point
    idx = kmeans_medoids(x, 4)
    assert all(len(set(row)) == 4 for row in idx.tolist())
    assert sorted(kmeans_medoids(torch.randn(1, 5, 3), 5)[0].tolist()) == [0, 1, 2, 3, 4]


def test_kmedoids_indices_are_distinct_even_for_duplicate_samples() -> None:
    traj = torch.zeros(2, 6, 3, 2)  # a standing vehicle: every candidate the same, every distance 0
    out = select_representatives(traj, 4, "kmedoids")
    assert out.shape == (2, 4, 3, 2)
    dist = ade_distances(traj)
    idx = kmedoids(dist, greedy_medoids(dist, 4))
    assert idx.tolist() == [[0, 1, 2, 3]] * 2  # the first ones, and no swap: none lowers a zero cost


@pytest.mark.parametrize("method", ["kmeans", "kmedoids"])
def test_selected_samples_are_input_samples_chosen_per_agent_alone(method: str) -> None:
    g = torch.Generator().manual_seed(1)
    traj = torch.randn(7, 40, 6, 3, generator=g).cumsum(dim=2)  # [M, S, T, (x, y, heading)]
    out = select_representatives(traj, 20, method)
    assert out.shape == (7, 20, 6, 3)
    for m in range(7):
        flat = traj[m].flatten(1)
        hits = (out[m].flatten(1)[:, None] == flat[None]).all(-1)  # [20, 40]
        assert bool((hits.sum(1) == 1).all()) and int(hits.any(0).sum()) == 20  # 20 distinct input samples
        torch.testing.assert_close(select_representatives(traj[m : m + 1], 20, method)[0], out[m], atol=0, rtol=0)
    assert select_representatives(traj, 40, method) is traj
    with pytest.raises(ValueError, match="k must be in 1..40"):
        select_representatives(traj, 41, method)
    with pytest.raises(ValueError, match="method must be 'kmeans' or 'kmedoids', got 'iid'"):
        select_representatives(traj, 20, "iid")


def test_ade_distances_are_the_mean_distance_over_the_steps() -> None:
    g = torch.Generator().manual_seed(4)
    x = torch.randn(3, 5, 4, 2, generator=g)  # [M, S, T, 2]
    d = ade_distances(x)
    assert d.shape == (3, 5, 5) and d.dtype == torch.float32
    for m, i, j in itertools.product(range(3), range(5), range(5)):
        expected = (x[m, i].double() - x[m, j].double()).norm(dim=-1).mean()
        torch.testing.assert_close(d[m, i, j].double(), expected, atol=1e-6, rtol=0)


def _cost(dist: torch.Tensor, kept: list[int]) -> float:
    """The medoids' cost of one row: every point's distance to its nearest kept point, summed."""
    return float(dist[:, kept].min(dim=1).values.sum())


@pytest.mark.parametrize("k", [1, 3])
def test_kmedoids_ends_where_no_single_swap_helps_and_never_loses_to_its_start(k: int) -> None:
    """Checked by brute force: after the swaps no exchange of one kept point for another point lowers a row's cost
    (PAM's local optimum), from the greedy start or any other, and the cost is never above the start's; on most
    of these small rows it is the best of all subsets (with k = 1, on every row: the point nearest all others)."""
    g = torch.Generator().manual_seed(5)
    traj = torch.randn(40, 9, 3, 2, generator=g).cumsum(dim=2) * torch.rand(40, 9, 1, 1, generator=g)
    dist = ade_distances(traj)
    greedy = greedy_medoids(dist, k)
    random_start = torch.stack([torch.randperm(9, generator=g)[:k] for _ in range(40)])
    optimal = 0
    for start in (greedy, random_start):
        done = kmedoids(dist, start)
        for m in range(40):
            kept = done[m].tolist()
            cost = _cost(dist[m], kept)
            assert len(set(kept)) == k and cost <= _cost(dist[m], start[m].tolist()) + 1e-6
            for j, c in itertools.product(range(k), set(range(9)) - set(kept)):
                assert _cost(dist[m], kept[:j] + [c] + kept[j + 1 :]) >= cost * (1 - 2e-5)
            optimal += cost <= min(_cost(dist[m], list(c)) for c in itertools.combinations(range(9), k)) + 1e-5
    assert optimal >= (80 if k == 1 else 0.8 * 80)
    assert torch.equal(kmedoids(dist, greedy, swaps=0), greedy)


def test_greedy_medoids_take_the_centre_first_then_what_lowers_the_cost_most() -> None:
    x = torch.tensor([0.0, 1.0, 2.0, 3.0, 10.0])
    dist = (x[:, None] - x[None]).abs()[None].double()  # one row of five points on a line
    # 2 (sum 17, the least) first; then 10 lowers the cost from 1+2+1+8 by 8; then 0 or 3 (each by 1): 0, the first
    assert greedy_medoids(dist, 3).tolist() == [[2, 4, 0]]
    with pytest.raises(ValueError, match="k must be in 1..5"):
        greedy_medoids(dist, 6)


def test_kmedoids_beats_kmeans_on_best_of_k_ade_of_the_candidates() -> None:
    """On skewed candidate sets the K-medoids samples leave the candidates nearer their nearest kept sample, on
    average, than the K-means medoids (the quantity best-of-K ADE measures when the truth is one of them)."""
    g = torch.Generator().manual_seed(6)
    steps = torch.randn(50, 32, 10, 2, generator=g) * torch.tensor([1.0, 0.3]) + torch.tensor([2.0, 0.0])
    steps = steps * torch.rand(50, 32, 1, 1, generator=g) ** 3  # a few fast candidates among many slow ones
    traj = steps.cumsum(dim=2)
    dist = ade_distances(traj)
    coverage = {}
    for method in ("kmeans", "kmedoids"):
        kept = select_representatives(traj, 8, method)
        coverage[method] = float(ade_distances(torch.cat([traj, kept], dim=1))[:, :32, 32:].min(dim=2).values.mean())
    assert coverage["kmedoids"] < 0.97 * coverage["kmeans"]
    assert float(dist.diagonal(dim1=1, dim2=2).abs().max()) == 0.0


def test_medoids_cover_a_two_mode_distribution_better_than_the_first_draws() -> None:
    """90 % of the candidates go straight, 10 % turn: 4 i.i.d. draws often miss the turn, the medoids keep it."""
    g = torch.Generator().manual_seed(2)
    t = torch.arange(1, 6, dtype=torch.float32)
    straight = torch.stack([t, torch.zeros(5)], dim=-1)
    turn = torch.stack([t, 0.5 * t**2], dim=-1)
    turns = torch.rand(200, 40, generator=g) < 0.1
    traj = torch.where(turns[..., None, None], turn, straight) + 0.05 * torch.randn(200, 40, 5, 2, generator=g)
    is_turn = lambda s: (s[..., -1, 1] > 5.0).any(dim=1)  # noqa: E731 - [M, K, T, 2] -> [M]
    has_turn = turns.any(dim=1)
    kept = select_representatives(traj, 4)
    assert bool((is_turn(kept) == has_turn).all())  # every agent with a turning candidate keeps one
    assert float(is_turn(traj[:, :4])[has_turn].float().mean()) < 0.5  # i.i.d. draws keep it for under half


def test_selection_does_not_move_with_the_frame_origin() -> None:
    """Distances come from a float64 Gram matrix: 300 m away from the origin (world coordinates of a large
    network) the same samples are kept, where float32 centre arithmetic changed the choice for some agents."""
    g = torch.Generator().manual_seed(3)
    steps = torch.randn(60, 40, 10, 2, generator=g) * torch.tensor([1.0, 0.05]) + torch.tensor([5.0, 0.0])
    traj = steps.cumsum(dim=2)  # [M, S, T, 2]: forward at ~5 m per step, spread sideways by centimetres
    flat = traj.reshape(60, 40, 20)
    shifted = flat + torch.tensor([300.0, -250.0]).repeat(10)
    torch.testing.assert_close(kmeans_medoids(shifted, 20), kmeans_medoids(flat, 20), atol=0, rtol=0)
