"""Recorder cost against bare SUMO stepping, and the three ways of reading vehicle states.

For each scenario, in one process and on the same seed: bare ``simulationStep()`` for warm-up + the recorded span
(only ``vehicle.getIDCount`` once per frame, to count vehicle-steps), then ``record()`` with each read method.
Every run includes SUMO's start and the warm-up, so the walls compare like with like. Vehicle-steps are the
number of (vehicle, SUMO step) pairs simulated in the recorded span. The best of ``--repeats`` runs is kept (the
machine is shared).

    python benchmarks/recording.py --seconds 600 --repeats 2
"""

from __future__ import annotations

import argparse
import time

from sumo_scenarios.recorder import (
    DEFAULT_STEP_LENGTH,
    READ_METHODS,
    SimulationSpec,
    record,
    start_simulation,
    steps_per_frame,
)
from sumo_scenarios.scenarios import scenario_names


def bare(name: str, seconds: float, seed: int, warmup_s: float, dt: float) -> tuple[float, int]:
    """(wall seconds, vehicle-steps in the recorded span) of bare stepping."""
    import libsumo

    k = steps_per_frame(dt, DEFAULT_STEP_LENGTH)
    frames = round(seconds / dt)
    t0 = time.perf_counter()
    with start_simulation(SimulationSpec(scenario=name, seed=seed, demand_s=warmup_s + seconds + 60.0)) as sim:
        sim.step(round(warmup_s / DEFAULT_STEP_LENGTH))
        vehicle_steps = 0
        for _ in range(frames):
            vehicle_steps += libsumo.vehicle.getIDCount() * k
            sim.step(k)
    return time.perf_counter() - t0, vehicle_steps


def recorded(name: str, seconds: float, seed: int, warmup_s: float, dt: float, method: str) -> tuple[float, int]:
    """(wall seconds, vehicle-steps) of ``record`` with ``method``."""
    k = steps_per_frame(dt, DEFAULT_STEP_LENGTH)
    t0 = time.perf_counter()
    tracks = record(name, seconds / 60.0, seed, dt=dt, warmup_s=warmup_s, read_method=method)
    return time.perf_counter() - t0, tracks.num_rows * k


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0, help="recorded simulated seconds per scenario")
    parser.add_argument("--warmup", type=float, default=90.0)
    parser.add_argument("--dt", type=float, default=0.5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--scenario", default="all")
    args = parser.parse_args()
    names = scenario_names() if args.scenario == "all" else (args.scenario,)
    header = f"{'scenario':<13} {'veh-steps':>10} {'bare':>11}" + "".join(f" {m:>22}" for m in READ_METHODS)
    print(
        f"vehicle-steps per second (recorded span {args.seconds:g} s + warm-up {args.warmup:g} s, dt {args.dt} s, "
        f"best of {args.repeats}); in brackets: wall time relative to bare stepping"
    )
    print(header)
    for name in names:
        # interleaved repeats: a burst of load from elsewhere on the machine hits every variant alike
        walls = {v: float("inf") for v in ("bare", *READ_METHODS)}
        vs = 0
        for _ in range(args.repeats):
            wall, vs = bare(name, args.seconds, args.seed, args.warmup, args.dt)
            walls["bare"] = min(walls["bare"], wall)
            for m in READ_METHODS:
                walls[m] = min(walls[m], recorded(name, args.seconds, args.seed, args.warmup, args.dt, m)[0])
        row = f"{name:<13} {vs:>10d} {vs / walls['bare']:>11,.0f}"
        for m in READ_METHODS:
            row += f" {vs / walls[m]:>14,.0f} ({walls[m] / walls['bare']:.2f}x)"
        print(row, flush=True)


if __name__ == "__main__":
    main()
