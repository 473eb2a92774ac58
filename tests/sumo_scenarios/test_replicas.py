"""Replicated futures from a saved SUMO state, and the oracle's error floor."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenarios.recorder import SimulationSpec, start_simulation
from sumo_scenarios.replicas import Snapshot, _redraw_routes, _route_table, floor_metrics, replicate_futures
from wagdat.errors import UserError


def _spec(name: str = "intersection") -> SimulationSpec:
    return SimulationSpec(scenario=name, seed=3, demand_s=200.0)


@pytest.mark.sumo
def test_replicas_share_the_state_and_differ_by_the_driving_noise() -> None:
    times = [100.0, 105.0]
    first = replicate_futures(_spec(), times, 3, route_replicas=2, horizon_s=2.0)
    again = replicate_futures(_spec(), times, 3, route_replicas=2, horizon_s=2.0)
    for a, b in zip(first, again, strict=True):  # the same seed gives the same copies
        assert a.ids == b.ids and len(a.ids) > 5
        np.testing.assert_array_equal(a.xy0, b.xy0)
        np.testing.assert_array_equal(a.futures, b.futures)
        np.testing.assert_array_equal(a.route_futures, b.route_futures)
        assert a.futures.shape == (3, len(a.ids), 4, 2) and a.route_futures.shape == (2, len(a.ids), 4, 2)
        assert np.isfinite(a.futures).all(axis=(0, 2, 3)).sum() > 5
    # each copy draws its own noise from the one state: different, but by centimetres to decimetres in 2 s
    fut = first[0].futures
    for i, j in ((0, 1), (1, 2)):
        assert 0.0 < np.nanmax(np.abs(fut[i] - fut[j])) < 1.0
    # the first frame lies near the t0 state's straight-on point (0.5 s at the t0 speed)
    snap = first[0]
    direction = np.stack([np.cos(snap.heading0), np.sin(snap.heading0)], -1)
    ahead = snap.xy0 + 0.5 * snap.speed0[:, None] * direction
    present = np.isfinite(fut[0, :, 0, 0])
    assert np.median(np.linalg.norm(fut[0, present, 0] - ahead[present], axis=-1)) < 0.5


@pytest.mark.sumo
def test_redrawn_routes_follow_the_lane() -> None:
    rng = np.random.default_rng(0)
    with start_simulation(_spec()) as sim:
        import libsumo as ls

        sim.step(1000)
        routes = _route_table(sim.args)
        assert len(routes.edges) == 12 and routes.weights.sum() > 0
        ids = ls.vehicle.getIDList()
        before = {v: tuple(ls.vehicle.getRoute(v)) for v in ids}
        changed = 0
        for _ in range(5):
            _redraw_routes(ids, routes, rng)
            for v in ids:
                edge, lane = ls.vehicle.getRoadID(v), ls.vehicle.getLaneID(v)
                route = ls.vehicle.getRoute(v)
                here = list(route).index(edge) if edge in route else -1
                end = ls.lane.getLength(lane) - ls.vehicle.getLanePosition(v)
                if edge.startswith(":") or end < ls.vehicle.getSpeed(v) ** 2 / (2 * ls.vehicle.getDecel(v)):
                    assert tuple(route) == before[v]  # on the junction or committed to it: its own route
                    continue
                assert here >= 0
                if here + 1 < len(route):
                    reachable = {ls.lane.getEdgeID(link[0]) for link in ls.lane.getLinks(lane)}
                    assert route[here + 1] in reachable
                changed += tuple(route[here:]) != before[v][before[v].index(edge) :]
        assert changed > 0  # some vehicle's lane allows more than one way on


def _straight(n: int, t: int, speed: float, dt: float) -> np.ndarray:
    """[N, T, 2]: agent i drives along +x from (0, 10 i) at ``speed``."""
    steps = np.arange(1, t + 1) * dt * speed
    out = np.zeros((n, t, 2))
    out[..., 0] = steps
    out[..., 1] = 10.0 * np.arange(n)[:, None]
    return out


def test_floor_metrics_by_hand() -> None:
    n, t, dt, d = 2, 4, 0.5, 0.3
    base = _straight(n, t, 2.0, dt)
    xy0 = np.stack([np.zeros(n), 10.0 * np.arange(n)], -1)
    offset = np.array([0.0, d])
    futures = np.stack([base + offset, base - offset])  # [R=2, N, T, 2]: one each side of the straight line
    none = np.zeros((0, n, t, 2))
    snap = Snapshot(0.0, ("a", "b"), xy0, np.zeros(n), np.full(n, 2.0), futures, none)
    assert set(floor_metrics([snap], dt)) == {"noise"}  # no route replicas: one set of figures
    f = floor_metrics([snap], dt, k=20)["noise"]
    # CVM drives the straight line: d from either copy; the leave-one-out oracle is the other copy: 2 d
    assert f["cvm_ade"] == pytest.approx(d) and f["cvm_fde"] == pytest.approx(d)
    assert f["oracle_ade_1"] == pytest.approx(2 * d) and f["oracle_min_ade_k"] == pytest.approx(2 * d)
    assert f["k"] == 1 and f["replicas"] == 2 and f["agents"] == n
    # an agent that leaves the network in one copy of either set is scored in neither; identical copies: zero
    gone = futures.copy()
    gone[1, 1, -1] = np.nan
    same = np.stack([base, base, base])
    state = (xy0, np.zeros(n), np.full(n, 2.0))
    g = floor_metrics([Snapshot(0.0, ("a", "b"), *state, same, gone)], dt)
    assert g["noise"]["agents"] == g["route"]["agents"] == 1
    assert g["noise"]["replicas"] == 3 and g["route"]["replicas"] == 2
    assert g["noise"]["oracle_ade_1"] == 0.0 and g["route"]["oracle_ade_1"] == pytest.approx(2 * d)
    empty = np.full((2, 1, t, 2), np.nan)
    with pytest.raises(UserError, match="no agent has a full future"):
        floor_metrics([Snapshot(0.0, ("a",), xy0[:1], np.zeros(1), np.ones(1), empty, empty[:0])], dt)


def test_bad_arguments_are_user_errors() -> None:
    with pytest.raises(UserError, match="at least 2"):
        replicate_futures(_spec(), [100.0], 1)
    with pytest.raises(UserError, match="at least 2"):
        replicate_futures(_spec(), [100.0], 3, route_replicas=1)
    with pytest.raises(UserError, match="increasing"):
        replicate_futures(_spec(), [100.0, 102.0], 3, horizon_s=5.0)
    with pytest.raises(UserError, match="whole multiple"):
        replicate_futures(_spec(), [100.0], 3, horizon_s=1.2)
