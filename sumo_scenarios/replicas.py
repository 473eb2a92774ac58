"""Replicated futures: several SUMO continuations of one saved state, and the error floor they imply.

SUMO's traffic is random twice over: hidden per-vehicle facts drawn at insertion (route, desired speed factor,
type) and noise drawn while driving (the Krauss driver imperfection ``sigma``, every step). A predictor sees
neither; an *oracle* that knows the full simulator state at t0 still cannot know the second. ``replicate_futures``
measures that second part: at each snapshot time it saves the running simulation's state
(``simulation.saveState``, positions and speeds to 6 decimals instead of SUMO's 2), then loads it ``replicas``
times and simulates ``horizon_s`` from each copy. ``simulation.loadState`` does not rewind SUMO's random number
generators (not even with ``--save-state.rng``, checked with SUMO 1.28), so each copy draws its own driving noise
from the same state. With ``route_replicas`` further copies of the same state also re-draw where each vehicle goes.

``floor_metrics`` scores the copies against one another: the oracle's single prediction is the mean of the other
copies (leave-one-out, so it never sees the future it is scored on), its best-of-K the K other copies themselves,
beside the constant-velocity model from the t0 state on the same agents. ``benchmarks/sumo_noise_floor.py``
prints them per scenario.

Shapes: N agents present at a snapshot, R replicas, T future frames ``dt`` apart.
"""

from __future__ import annotations

import dataclasses
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sumo_scenarios.convert import sumo_to_model
from sumo_scenarios.recorder import (
    LiveReader,
    SimulationSpec,
    _libsumo,
    start_simulation,
    steps_per_frame,
)
from wagdat.errors import UserError


@dataclass(frozen=True)
class Snapshot:
    """The vehicles at one saved state and their replicated futures.

    Attributes:
        time_s: simulated time of the saved state, seconds.
        ids: [N] SUMO vehicle ids present at ``time_s``.
        xy0: [N, 2] centre positions at ``time_s``, metres.
        heading0: [N] headings at ``time_s``, radians counter-clockwise from +x.
        speed0: [N] speeds at ``time_s``, m/s.
        futures: [R, N, T, 2] centre positions ``dt, 2 dt, ..., T dt`` after ``time_s`` in each replica that differs
            only in the driving noise; NaN where the vehicle had left the network.
        route_futures: [R', N, T, 2] the same from the replicas that also re-draw the routes (R' = 0: none run).
    """

    time_s: float
    ids: tuple[str, ...]
    xy0: np.ndarray
    heading0: np.ndarray
    speed0: np.ndarray
    futures: np.ndarray
    route_futures: np.ndarray


def _centres(reader: LiveReader) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """``(ids, xy [N, 2], heading [N], speed [N])`` of every vehicle now, in the model's conventions."""
    st = reader.read()
    x, y, heading = sumo_to_model(st.front_x, st.front_y, st.angle, st.length)
    return st.ids, np.stack([x, y], axis=-1).reshape(-1, 2), np.asarray(heading, np.float64), st.speed


@dataclass(frozen=True)
class _Routes:
    """The route file's routes and how many vehicles depart on each (the draw's weights)."""

    edges: tuple[tuple[str, ...], ...]
    weights: np.ndarray  # [R_routes] departures


def _route_table(args: Sequence[str]) -> _Routes:
    """The routes of the ``-r`` file of SUMO's command line ``args``, weighted by their ``<vehicle>`` departures."""
    if "-r" not in args:
        raise UserError("hidden routes need a route file (a scenario, or a net file with its routes), not a .sumocfg")
    root = ET.parse(args[list(args).index("-r") + 1]).getroot()
    count = Counter(v.get("route") for v in root.iter("vehicle"))
    edges, weights = [], []
    for route in root.iter("route"):
        rid = route.get("id")
        if rid and count[rid] > 0:
            edges.append(tuple(route.get("edges", "").split()))
            weights.append(count[rid])
    if not edges:
        raise UserError("hidden routes: the route file has no named route that a <vehicle> departs on")
    return _Routes(tuple(edges), np.asarray(weights, np.float64))


def _redraw_routes(ids: Sequence[str], routes: _Routes, rng: np.random.Generator) -> None:
    """Give each vehicle of ``ids`` on a normal edge a route through that edge that its lane can follow."""
    ls = _libsumo()
    for vid in ids:
        edge = ls.vehicle.getRoadID(vid)
        if not edge or edge.startswith(":"):  # on a junction: its way through is already taken
            continue
        lane, speed = ls.vehicle.getLaneID(vid), ls.vehicle.getSpeed(vid)
        if ls.lane.getLength(lane) - ls.vehicle.getLanePosition(vid) < speed**2 / (2.0 * ls.vehicle.getDecel(vid)):
            continue  # it could not yield or slow for another way at its comfortable deceleration: committed
        reachable = {ls.lane.getEdgeID(link[0]) for link in ls.lane.getLinks(lane)}
        through = []
        for i, e in enumerate(routes.edges):
            if edge in e:
                rest = e[e.index(edge) :]
                if len(rest) == 1 or rest[1] in reachable:
                    through.append(i)
        if not through:
            continue
        p = routes.weights[through] / routes.weights[through].sum()
        chosen = routes.edges[through[int(rng.choice(len(through), p=p))]]
        try:
            ls.vehicle.setRoute(vid, list(chosen[chosen.index(edge) :]))
        except ls.TraCIException:  # SUMO refuses a route it cannot follow from here: keep its own
            continue


def replicate_futures(
    spec: SimulationSpec,
    snapshot_times_s: Sequence[float],
    replicas: int,
    *,
    route_replicas: int = 0,
    horizon_s: float = 5.0,
    dt: float = 0.5,
    seed: int = 0,
    progress: bool = False,
) -> list[Snapshot]:
    """Simulate ``spec``; at each snapshot time, ``replicas`` continuations of the same saved state.

    Args:
        spec: the simulation (its ``step_length`` must divide ``dt``).
        snapshot_times_s: increasing simulated times, seconds, each a whole number of SUMO steps and at least
            ``horizon_s`` after the previous one.
        replicas: continuations per snapshot that differ only in the driving noise (>= 2).
        route_replicas: further continuations of the same state (0 or >= 2) that also re-draw every vehicle's route
            once the state is loaded: one on a normal edge takes a route of the route file through that edge whose
            next edge its lane leads to (drawn by the file's departures per route, from that edge on; the lane is
            part of what a predictor sees, and our demand inserts vehicles on the best lane for their route); one
            on a junction, or too near the lane's end to stop before it at its comfortable deceleration, keeps its
            own.
        horizon_s: simulated seconds of each continuation (a whole multiple of ``dt``).
        dt: seconds between recorded future frames.
        seed: seeds the route draws.
        progress: a tqdm bar over the snapshots.

    Returns:
        one ``Snapshot`` per time; the main run goes on from the state after each snapshot's last replica.

    Raises:
        UserError: bad arguments; SUMO failed.
    """
    if replicas < 2 or route_replicas == 1 or route_replicas < 0:
        raise UserError(
            f"replicas must be at least 2, route replicas 0 or at least 2; got {replicas}, {route_replicas}"
        )
    times = [float(t) for t in snapshot_times_s]
    if not times or any(b < a + horizon_s for a, b in zip(times, times[1:], strict=False)):
        raise UserError("snapshot times must be given, increasing, each at least the horizon after the last")
    k = steps_per_frame(dt, spec.step_length)
    frames = round(horizon_s / dt)
    if frames < 1 or abs(frames * dt - horizon_s) > 1e-9:
        raise UserError(f"--horizon {horizon_s:g} s must be a positive whole multiple of dt {dt:g} s")
    spec = dataclasses.replace(spec, extra_args=(*spec.extra_args, "--save-state.precision", "6"))
    ls = _libsumo()
    out: list[Snapshot] = []
    with tempfile.TemporaryDirectory(prefix="wagdat-replicas-") as tmp, start_simulation(spec) as sim:
        state = str(Path(tmp) / "state.xml")
        reader = LiveReader()
        routes = _route_table(sim.args) if route_replicas else None
        rng = np.random.default_rng(seed)
        for t0 in tqdm(times, desc=f"{spec.source} seed {spec.seed}", unit="snapshot", disable=not progress):
            todo = round((t0 - sim.time) / spec.step_length)
            if todo < 0:
                raise UserError(f"snapshot time {t0:g} s lies before the simulation's {sim.time:g} s")
            sim.step(todo)
            ids, xy0, heading0, speed0 = _centres(reader)
            index = {v: i for i, v in enumerate(ids)}
            futures = np.full((replicas + route_replicas, len(ids), frames, 2), np.nan)
            ls.simulation.saveState(state)
            for r in range(replicas + route_replicas):
                ls.simulation.loadState(state)
                if r >= replicas:
                    assert routes is not None
                    _redraw_routes(ids, routes, rng)
                for f in range(frames):
                    sim.step(k)
                    now, xy, _, _ = _centres(reader)
                    rows = [(index[v], j) for j, v in enumerate(now) if v in index]
                    if rows:
                        agents, found = np.array(rows).T
                        futures[r, agents, f] = xy[found]
            out.append(Snapshot(t0, tuple(ids), xy0, heading0, speed0, futures[:replicas], futures[replicas:]))
    return out


def floor_metrics(snapshots: Sequence[Snapshot], dt: float, k: int = 20) -> dict[str, dict[str, float]]:
    """The oracle's errors against the replicas, and CVM's, over the agents whose every replica has a full future.

    Each replica in turn is the ground truth; the oracle's single prediction is the mean of the other replicas'
    positions at each step (the L2-optimal guess from what the replicas share, leave-one-out), its best-of-``k`` the
    ``min(k, R - 1)`` other replicas. ``cvm``: straight on from the t0 state at the t0 speed (the vehicle
    baseline's ``use_state_velocity``). The agents scored are the same for both sets of replicas: those present
    over the whole horizon in every replica of either set.

    Returns:
        ``{"noise": figures, "route": figures}`` (``"route"`` only when route replicas ran), each with ``agents``
        (agent-snapshots scored), ``replicas``, ``k``, ``cvm_ade`` / ``cvm_fde``, ``oracle_ade_1`` /
        ``oracle_fde_1``, ``oracle_min_ade_k`` / ``oracle_min_fde_k`` (FDE of the ADE-best), in metres but the
        counts; every error the mean over agents and ground-truth replicas.
    """
    sets = {"noise": lambda s: s.futures, "route": lambda s: s.route_futures}
    if not all(len(s.route_futures) for s in snapshots):
        del sets["route"]
    parts: dict[str, dict[str, list[np.ndarray]]] = {name: {} for name in sets}
    agents, counts = 0, {name: 0 for name in sets}
    for snap in snapshots:
        full = np.ones(len(snap.ids), dtype=bool)
        for get in sets.values():
            full &= np.isfinite(get(snap)).all(axis=(0, 2, 3))  # [N]
        if not full.any():
            continue
        agents += int(full.sum())
        for name, get in sets.items():
            fut = get(snap)[:, full]  # [R, N, T, 2]
            counts[name] = len(fut)
            for key, value in _scores(fut, snap.xy0[full], snap.heading0[full], snap.speed0[full], dt, k).items():
                parts[name].setdefault(key, []).append(value)
    if not agents:
        raise UserError("no agent has a full future in every replica (snapshots too late, or horizon too long)")
    return {
        name: {"agents": float(agents), "replicas": float(counts[name]), "k": float(min(k, counts[name] - 1))}
        | {key: float(np.concatenate(values).mean()) for key, values in parts[name].items()}
        for name in sets
    }


def _scores(
    fut: np.ndarray, xy0: np.ndarray, heading0: np.ndarray, speed0: np.ndarray, dt: float, k: int
) -> dict[str, np.ndarray]:
    """Per (ground-truth replica, agent) errors of CVM and the oracle on ``fut`` [R, N, T, 2] (``floor_metrics``)."""
    r, n, t, _ = fut.shape
    k = min(k, r - 1)
    steps = np.arange(1, t + 1) * dt  # [T]
    direction = np.stack([np.cos(heading0), np.sin(heading0)], axis=-1)  # [N, 2]
    cvm = xy0[:, None] + (speed0[:, None, None] * direction[:, None]) * steps[:, None]  # [N, T, 2]
    d_cvm = np.linalg.norm(fut - cvm[None], axis=-1)  # [R, N, T]
    out: dict[str, list[np.ndarray]] = {"cvm_ade": [d_cvm.mean(-1).ravel()], "cvm_fde": [d_cvm[..., -1].ravel()]}
    for truth in range(r):
        others = np.delete(fut, truth, axis=0)  # [R-1, N, T, 2]
        d1 = np.linalg.norm(others.mean(0) - fut[truth], axis=-1)  # [N, T]
        dk = np.linalg.norm(others[:k] - fut[truth][None], axis=-1)  # [K, N, T]
        best = dk.mean(-1).argmin(0)  # [N]
        out.setdefault("oracle_ade_1", []).append(d1.mean(-1))
        out.setdefault("oracle_fde_1", []).append(d1[:, -1])
        out.setdefault("oracle_min_ade_k", []).append(dk.mean(-1)[best, np.arange(n)])
        out.setdefault("oracle_min_fde_k", []).append(dk[best, np.arange(n), -1])
    return {key: np.concatenate(values) for key, values in out.items()}


__all__ = ["Snapshot", "floor_metrics", "replicate_futures"]
