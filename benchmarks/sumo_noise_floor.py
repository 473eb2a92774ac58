"""The error floor of SUMO's driving noise: an oracle that knows the whole simulator state at t0.

At snapshots ``--every`` simulated seconds apart (after the recorder's warm-up) the simulation's state is saved and
continued ``--replicas`` times for ``--horizon`` seconds, twice over (two sets of continuations of the same
states, scored on the same agents: those in the network over the whole horizon in every copy):

- ``noise``: the copies differ only in the driving noise drawn after t0 (the Krauss ``sigma``; routes, desired
  speeds and types are part of the state). No predictor, knowing less, beats this oracle's K = 1 on average (up to
  the leave-one-out mean's few per cent above the true mean's error); its best-of-K, K independent true futures,
  is a reference only (a spread-out design of K samples can do better than independent draws).
- ``route``: each copy also re-draws every vehicle's route among those its lane can follow (a vehicle on a
  junction, or too near it to stop at its comfortable deceleration, keeps its own), so this oracle knows
  everything but the driving noise and where each vehicle goes beyond what its lane tells. Not a bound: a history
  can also tell a turn from a vehicle slowing for it.

Each copy in turn is the ground truth: the oracle's single prediction is the mean of the other copies
(leave-one-out), its best-of-K the other copies themselves; the constant-velocity model (from the t0 state) is
scored on the same agents and copies. ``sumo_scenarios.replicas`` holds the code and its tests.

    python benchmarks/sumo_noise_floor.py --seed 101 --snapshots 40 --replicas 21
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from sumo_scenarios.recorder import DEFAULT_WARMUP_S, SimulationSpec
from sumo_scenarios.replicas import floor_metrics, replicate_futures
from sumo_scenarios.scenarios import resolve_names
from wagdat.io import atomic_write_text

logger = logging.getLogger(__name__)
SHORT = {"roundabout": "RA", "intersection": "UI", "highway_ramp": "HR"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="all", help="a scenario name or 'all'")
    parser.add_argument("--seed", type=int, default=101, help="SUMO and demand seed (101: never trained on)")
    parser.add_argument("--snapshots", type=int, default=40, help="saved states per scenario")
    parser.add_argument("--every", type=float, default=10.0, help="simulated seconds between snapshots")
    parser.add_argument("--replicas", type=int, default=21, help="continuations per snapshot (K + 1 for best-of-K)")
    parser.add_argument("--horizon", type=float, default=5.0, help="seconds predicted")
    parser.add_argument("--dt", type=float, default=0.5, help="seconds between future frames")
    parser.add_argument("-k", type=int, default=20, help="the oracle's best-of-K")
    parser.add_argument("--out", type=Path, default=None, help="also write the figures as JSON here")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    rows: dict[str, dict[str, dict[str, float]]] = {}
    for name in resolve_names(args.scenario):
        times = [DEFAULT_WARMUP_S + i * args.every for i in range(args.snapshots)]
        # no SUMO warnings: a re-routed vehicle may brake hard for its new way, which the figures already count
        spec = SimulationSpec(
            scenario=name,
            seed=args.seed,
            demand_s=times[-1] + args.horizon + 60.0,
            extra_args=("--no-warnings", "true"),
        )
        start = time.perf_counter()
        snaps = replicate_futures(
            spec, times, args.replicas, route_replicas=args.replicas, horizon_s=args.horizon, dt=args.dt,
            seed=args.seed, progress=True,
        )  # fmt: skip
        rows[name] = floor_metrics(snaps, args.dt, args.k)
        logger.info("%s: %.0f s", name, time.perf_counter() - start)

    k = int(next(iter(rows.values()))["noise"]["k"])
    print(
        f"\nseed {args.seed}, {args.snapshots} snapshots {args.every:g} s apart, {args.replicas} replicas, "
        f"{args.horizon:g} s horizon; metres, mean over agents and ground-truth replicas; 'hidden': what the replicas "
        "draw anew (noise: the driving noise alone; route: also each vehicle's route, among those its lane can "
        "follow); the same agents in both\n"
    )
    print(
        f"| network | hidden | agents | CVM ADE / FDE | oracle K = 1 ADE / FDE | K = 1 / CVM "
        f"| oracle minADE_{k} / minFDE_{k} |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, by_level in rows.items():
        for level, f in by_level.items():
            print(
                f"| {SHORT.get(name, name)} | {level} | {f['agents']:.0f} | {f['cvm_ade']:.3f} / {f['cvm_fde']:.3f} "
                f"| {f['oracle_ade_1']:.3f} / {f['oracle_fde_1']:.3f} | {f['oracle_ade_1'] / f['cvm_ade']:.3f}x "
                f"| {f['oracle_min_ade_k']:.3f} / {f['oracle_min_fde_k']:.3f} |"
            )
    if args.out is not None:
        payload = {"args": vars(args) | {"out": str(args.out)}, "rows": rows}
        atomic_write_text(args.out, json.dumps(payload, indent=2))


if __name__ == "__main__":
    main()
