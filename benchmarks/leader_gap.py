"""How much of the distance a vehicle drives in the next 5 s does the vehicle ahead tell, near or beyond 30 m?

Usage::

    python benchmarks/leader_gap.py [--tracks data/sumo/tracks] [--test-seed 4] [--epochs 30] [--threads 1]

The single sample's error is along the lane (RESULTS.md, "Single sample, trained longer"), and session 26's probe
(``speed_history.py``) found that neither a longer speed history nor the vehicle's size tells how far a vehicle
will go. The traffic ahead might: the model's graph has edges only within ``graph.edge_threshold_m`` (30 m, the
default, and the shipped model's until session 45, which this probe moved to 45 m), and a vehicle at 25 m/s closes
that in just over a second. For every recorded vehicle and every second step with 1.5 s of
history (the datasets' 4 points) and the full horizon recorded, this finds its leader at t0: the nearest vehicle
ahead along its heading (up to 150 m), within 2 m across it and 0.6 rad of its heading, and fits the distance
driven over the horizon on the vehicle's own speeds alone or with the leader's bumper-to-bumper gap and speed.
Two fits each: least squares on the features (values, squares, products with the last speed; for the leader the
gap, its speed, the speed difference, the inverse gap, the time headway and their products), and a small MLP (two
layers of 128, trained on the absolute error) on the same features. Fitted on the other seeds' recordings, scored
on ``--test-seed``'s: mean absolute error in metres, beside constant velocity, for all windows and for those whose
leader is nearer than 30 m (in the model's graph), 30-150 m ahead (not in it), or absent.
A probe, not a model: it shows whether the information is there, not what a network makes of it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from speed_history import recordings_by_network

from wagdat.data.tracks import Tracks

HISTORY = 3  # steps before t0: the datasets' 4 points at 0.5 s
STRIDE = 2
MAX_GAP_M = 150.0
NEAR_M = 30.0  # graph.edge_threshold_m's default (the shipped model's 45 m since session 45)
MAX_LATERAL_M = 2.0
MAX_HEADING_RAD = 0.6


def windows(tracks: Tracks, horizon: int) -> dict[str, np.ndarray]:
    """Per window: own speeds ``[W, HISTORY + 1]`` (t0 last), the distance driven over ``horizon`` steps, and the
    leader's gap (``MAX_GAP_M`` when none), speed (own when none) and presence."""
    order = np.lexsort((tracks.frame, tracks.agent))
    agent, frame = tracks.agent[order], tracks.frame[order]
    x, y, heading, speed = tracks.x[order], tracks.y[order], tracks.heading[order], tracks.speed[order]
    length = tracks.length[agent]
    by_frame = np.argsort(frame, kind="stable")
    cuts = np.flatnonzero(np.r_[True, np.diff(frame[by_frame]) != 0, True])
    rows_at = {int(frame[by_frame[a]]): by_frame[a:b] for a, b in zip(cuts[:-1], cuts[1:], strict=True)}
    out: dict[str, list] = {"speeds": [], "driven": [], "gap": [], "lead_speed": [], "has_leader": []}
    span = HISTORY + horizon + 1
    starts = np.flatnonzero(np.r_[True, agent[1:] != agent[:-1]])
    for lo, hi in zip(starts, np.r_[starts[1:], len(agent)], strict=True):
        for s in range(lo, hi - span + 1, STRIDE):
            if frame[s + span - 1] - frame[s] != span - 1:  # a gap in the record
                continue
            i = s + HISTORY  # t0
            out["speeds"].append(speed[s : i + 1])
            out["driven"].append(speed[i + 1 : s + span].sum() * tracks.dt)
            rows = rows_at[int(frame[i])]
            c, sn = np.cos(heading[i]), np.sin(heading[i])
            dx, dy = x[rows] - x[i], y[rows] - y[i]
            along, across = c * dx + sn * dy, c * dy - sn * dx
            turn = np.angle(np.exp(1j * (heading[rows] - heading[i])))
            ahead = (along > 0.1) & (np.abs(across) < MAX_LATERAL_M) & (np.abs(turn) < MAX_HEADING_RAD) & (rows != i)
            gap, lead_speed = MAX_GAP_M, speed[i]
            if ahead.any():
                k = np.flatnonzero(ahead)[np.argmin(along[ahead])]
                gap = min(max(along[k] - 0.5 * (length[i] + length[rows[k]]), 0.0), MAX_GAP_M)
                lead_speed = speed[rows[k]] if gap < MAX_GAP_M else speed[i]
            present = gap < MAX_GAP_M
            out["gap"].append(gap)
            out["lead_speed"].append(lead_speed)
            out["has_leader"].append(float(present))
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def concatenate(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}


def features(w: dict[str, np.ndarray], leader: bool) -> np.ndarray:
    s = w["speeds"]
    v = s[:, -1:]
    cols = [s, s**2, s * v, np.ones((len(s), 1))]
    if leader:
        gap, lead, has = w["gap"][:, None], w["lead_speed"][:, None], w["has_leader"][:, None]
        dv, inverse = lead - v, 1.0 / (gap + 2.0)
        headway = np.minimum(gap / np.maximum(v, 0.5), 10.0)
        cols += [gap, gap**2 / MAX_GAP_M, lead, dv, dv * has, inverse, inverse * v, inverse * dv]
        cols += [headway, headway * v, has, has * v, dv * inverse * v, np.minimum(gap, NEAR_M)]
    return np.column_stack(cols)


def mlp_errors(fit_x: np.ndarray, fit_y: np.ndarray, test_x: np.ndarray, test_y: np.ndarray, epochs: int) -> np.ndarray:
    import torch

    torch.manual_seed(0)
    mean, std = fit_x.mean(0), fit_x.std(0) + 1e-6
    xf = torch.tensor((fit_x - mean) / std, dtype=torch.float32)
    xt = torch.tensor((test_x - mean) / std, dtype=torch.float32)
    yf = torch.tensor(fit_y, dtype=torch.float32)
    net = torch.nn.Sequential(
        torch.nn.Linear(fit_x.shape[1], 128),
        torch.nn.ReLU(),
        torch.nn.Linear(128, 128),
        torch.nn.ReLU(),
        torch.nn.Linear(128, 1),
    )
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    for _ in range(epochs):
        for idx in torch.randperm(len(xf)).split(512):
            loss = (net(xf[idx]).squeeze(-1) - yf[idx]).abs().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        return net(xt).squeeze(-1).double().numpy() - test_y


def network_rows(fit: dict[str, np.ndarray], test: dict[str, np.ndarray], horizon: int, dt: float, epochs: int):
    groups = {
        "all": np.ones(len(test["gap"]), dtype=bool),
        f"leader < {NEAR_M:g} m": test["gap"] < NEAR_M,
        f"leader {NEAR_M:g}-{MAX_GAP_M:g} m": (test["gap"] >= NEAR_M) & (test["has_leader"] > 0),
        "no leader": test["has_leader"] == 0,
    }
    errors = {"constant velocity": test["speeds"][:, -1] * horizon * dt - test["driven"]}
    columns = {leader: (features(fit, leader), features(test, leader)) for leader in (False, True)}
    for leader, (fx, tx) in columns.items():
        w, *_ = np.linalg.lstsq(fx, fit["driven"], rcond=None)
        errors[f"linear, {'own + leader' if leader else 'own'}"] = tx @ w - test["driven"]
    for leader, (fx, tx) in columns.items():
        errors[f"MLP, {'own + leader' if leader else 'own'}"] = mlp_errors(
            fx, fit["driven"], tx, test["driven"], epochs
        )
    for group, mask in groups.items():
        cells = [f"{np.abs(e[mask]).mean():.3f}" for e in errors.values()]
        yield group, int(mask.sum()), cells, list(errors)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tracks", type=Path, default=Path("data/sumo/tracks"), help="a dataset's tracks/ folder")
    p.add_argument("--test-seed", type=int, default=4, help="the recordings scored (the others are fitted)")
    p.add_argument("--horizon-s", type=float, default=5.0)
    p.add_argument("--epochs", type=int, default=30, help="the MLP's epochs over the fitted windows")
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    by_network = recordings_by_network(args.tracks, args.test_seed)
    if by_network is None:
        return 2
    print(f"distance driven over {args.horizon_s:g} s, MAE in metres (fitted on the other seeds' recordings, scored")
    print(f"on seed {args.test_seed}'s); own: the last 1.5 s of speeds; leader: the vehicle ahead's gap and speed")
    header = False
    for network, parts in sorted(by_network.items()):
        if not parts[True] or not parts[False]:
            print(f"{network}: needs recordings of seed {args.test_seed} and of another seed")
            continue
        dt = parts[True][0].dt
        horizon = round(args.horizon_s / dt)
        fit, test = (concatenate([windows(t, horizon) for t in parts[scored]]) for scored in (False, True))
        for group, count, cells, names in network_rows(fit, test, horizon, dt, args.epochs):
            if not header:
                print("| network | windows | " + " | ".join(names) + " |")
                print("|---|---|" + "---|" * len(names))
                header = True
            print(f"| {network}, {group} | {count} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
