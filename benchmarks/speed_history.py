"""How much of the distance a vehicle drives in the next 5 s do a longer speed history and its size tell?

Usage::

    python benchmarks/speed_history.py [--tracks data/sumo/tracks] [--test-seed 4] [--horizon-s 5]

The single sample's error on the highway ramp and the intersection is along the lane: how far a vehicle will go
(RESULTS.md, "Single sample, trained longer"). Two inputs the model does not read could tell it more: a speed history
longer than the datasets' 1.5 s (4 points at 0.5 s), and the vehicle's size (the service's optional ``length``
and ``width``; in the SUMO scenarios each vehicle type has its own size, acceleration and desired-speed spread).
For every recorded vehicle and every second step with 8 s of history and the full horizon recorded, this fits
the distance driven over the horizon (the sum of the recorded speeds times dt) by least squares on the speeds
of the last H seconds (their values, squares and products with the last speed), with H = 1.5, 4 and 8 s, and at
1.5 s with the size class added (one-hot of the length rounded to 0.5 m, as a perception stack would report it,
times 1, the last speed and its square), or the exact length (the simulator's vehicle type: SUMO's calm and
assertive cars differ by 0.1 m here). Fitted on the recordings of the other seeds, scored on ``--test-seed``'s:
mean absolute and root-mean-square error in metres, beside constant velocity (the last speed times the horizon).
A fit is a linear probe, not a model: it shows whether the information is there, not what a network makes of it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from wagdat.data.tracks import Tracks, load_tracks

MAX_HISTORY_S = 8.0


def windows(tracks: Tracks, history: int, horizon: int, stride: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speeds ``[W, history + 1]`` (oldest first, the last at t0), the distance driven over the next ``horizon``
    steps ``[W]`` and the vehicle's length ``[W]``, for every ``stride``-th step with all of them recorded."""
    span = history + horizon + 1
    speeds, driven, lengths = [np.zeros((0, history + 1))], [np.zeros(0)], [np.zeros(0)]
    order = np.lexsort((tracks.frame, tracks.agent))
    agent, frame, speed = tracks.agent[order], tracks.frame[order], tracks.speed[order]
    starts = np.flatnonzero(np.r_[True, agent[1:] != agent[:-1]])
    for lo, hi in zip(starts, np.r_[starts[1:], len(agent)], strict=True):
        if hi - lo < span:
            continue
        s = sliding_window_view(speed[lo:hi], span)[::stride]  # [W, span]
        f = sliding_window_view(frame[lo:hi], span)[::stride]
        s = s[f[:, -1] - f[:, 0] == span - 1]  # no gap in the record
        speeds.append(s[:, : history + 1])
        driven.append(s[:, history + 1 :].sum(-1) * tracks.dt)
        lengths.append(np.full(len(s), tracks.length[agent[lo]]))
    return np.concatenate(speeds), np.concatenate(driven), np.concatenate(lengths)


def rounded(lengths: np.ndarray) -> np.ndarray:
    """Lengths to the nearest 0.5 m: a size class, not the simulator's type."""
    return np.round(lengths * 2) / 2


def speed_features(speeds: np.ndarray, points: int) -> np.ndarray:
    s = speeds[:, -points:]
    return np.column_stack([s, s**2, s * s[:, -1:], np.ones(len(s))])


def speed_probe(points: int) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The features of the last ``points`` speeds alone (the lengths ignored)."""
    return lambda speeds, _lengths: speed_features(speeds, points)


def class_features(speeds: np.ndarray, lengths: np.ndarray, classes: np.ndarray, points: int) -> np.ndarray:
    onehot = (lengths[:, None] == classes[None]).astype(float)  # [W, C]
    last = speeds[:, -1:]
    return np.column_stack([speed_features(speeds, points), onehot, onehot * last, onehot * last**2])


def stack(tracks: list[Tracks], history: int, horizon: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    got = [windows(t, history, horizon) for t in tracks]
    return np.concatenate([g[0] for g in got]), np.concatenate([g[1] for g in got]), np.concatenate([g[2] for g in got])


def network_row(fit: list[Tracks], test: list[Tracks], horizon_s: float) -> tuple[int, list[str]]:
    """The windows scored and the table's cells (MAE / RMSE) for one network."""
    dt = test[0].dt
    history, horizon = round(MAX_HISTORY_S / dt), round(horizon_s / dt)
    s_fit, d_fit, l_fit = stack(fit, history, horizon)
    s_test, d_test, l_test = stack(test, history, horizon)
    short = round(1.5 / dt) + 1  # the datasets' 4 points
    size_classes, exact = np.unique(rounded(l_fit)), np.unique(l_fit)
    probes: list[Callable[[np.ndarray, np.ndarray], np.ndarray]] = [
        *(speed_probe(round(seconds / dt) + 1) for seconds in (1.5, 4, 8)),
        lambda s, lengths: class_features(s, rounded(lengths), size_classes, short),
        lambda s, lengths: class_features(s, lengths, exact, short),
    ]

    def score(pred: np.ndarray) -> str:
        err = pred - d_test
        return f"{np.abs(err).mean():.3f} / {np.sqrt((err**2).mean()):.3f}"

    cells = [score(s_test[:, -1] * horizon * dt)]
    for features in probes:
        w, *_ = np.linalg.lstsq(features(s_fit, l_fit), d_fit, rcond=None)
        cells.append(score(features(s_test, l_test) @ w))
    return len(d_test), cells


def recordings_by_network(tracks_dir: Path, test_seed: int) -> dict[str, dict[bool, list[Tracks]]] | None:
    """The recordings ``NETWORK_seedS.npz`` of ``tracks_dir`` per network, split into those of ``test_seed`` (the
    key ``True``) and the others; ``None`` (after an error line) when there are none."""
    files = sorted(tracks_dir.glob("*_seed*.npz"))
    if not files:
        print(f"error: no recordings (*_seedN.npz) in {tracks_dir}", file=sys.stderr)
        return None
    by_network: dict[str, dict[bool, list[Tracks]]] = {}
    for path in files:
        network, _, seed = path.stem.rpartition("_seed")
        by_network.setdefault(network, {True: [], False: []})[int(seed) == test_seed].append(load_tracks(path))
    return by_network


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tracks", type=Path, default=Path("data/sumo/tracks"), help="a dataset's tracks/ folder")
    p.add_argument("--test-seed", type=int, default=4, help="the recordings scored (the others are fitted)")
    p.add_argument("--horizon-s", type=float, default=5.0)
    args = p.parse_args(argv)
    by_network = recordings_by_network(args.tracks, args.test_seed)
    if by_network is None:
        return 2
    print(f"distance driven over {args.horizon_s:g} s, MAE / RMSE in metres (fitted on the other seeds' recordings,")
    print(
        f"scored on seed {args.test_seed}'s); the fits read the speeds of the last 1.5 / 4 / 8 s, or 1.5 s and the size"
    )
    print("| network | windows | constant velocity | 1.5 s | 4 s | 8 s | 1.5 s + size class | 1.5 s + exact length |")
    print("|---|---|---|---|---|---|---|---|")
    for network, parts in sorted(by_network.items()):
        if not parts[True] or not parts[False]:
            print(f"| {network} | needs recordings of seed {args.test_seed} and of another seed | | | | | | |")
            continue
        count, cells = network_row(parts[False], parts[True], args.horizon_s)
        print(f"| {network} | {count} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
