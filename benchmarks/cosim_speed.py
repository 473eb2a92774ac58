"""Real-time factor of the co-simulation and where its time goes.

Runs the roundabout with predictions every 0.5 s for every vehicle against a real service (started here as
``wagdat serve`` on loopback with an empty model folder unless ``--service-url`` is given), and, on the same
scenario and seed, SUMO with the recorder's ``LiveReader`` alone (the ceiling the co-simulation can reach).

    python benchmarks/cosim_speed.py --duration 300 --models cvm -k 20
    python benchmarks/cosim_speed.py --models wagdat --service-url URL --sample-select iid,kmeans --rounds 2
    python benchmarks/cosim_speed.py --models wagdat --model-dir models --workers 1,2 --rounds 2

``--sample-select iid,kmeans`` runs the co-simulation once per value (``--rounds`` times, alternating) against the
same service and prints the real-time factors side by side. ``--workers 1,2`` (without ``--service-url``) starts
one service per value, each with that many worker processes (one torch thread each) serving ``--model-dir``, and
alternates between them the same way.

Target: a real-time factor of at least 20.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import httpx

from sumo_scenarios.cosim import CosimConfig, NetworkSource, run_cosim
from sumo_scenarios.demo import serve
from sumo_scenarios.recorder import LiveReader, SimulationSpec, start_simulation

TARGET_RTF = 20.0


def bare_sumo(scenario: str, seed: int, simulated_s: float, read_every: int, step_length: float) -> float:
    """Wall seconds to simulate ``simulated_s`` reading every vehicle every ``read_every`` steps."""
    t0 = time.perf_counter()
    with start_simulation(SimulationSpec(scenario=scenario, seed=seed, step_length=step_length)) as sim:
        reader = LiveReader()
        for _ in range(round(simulated_s / step_length / read_every)):
            sim.step(read_every)
            reader.read()
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="roundabout")
    p.add_argument("--models", default="cvm")
    p.add_argument("-k", "--num-samples", type=int, default=20)
    p.add_argument("--period", type=float, default=0.5)
    p.add_argument("--duration", type=float, default=300.0, help="simulated seconds with predictions")
    p.add_argument("--warmup", type=float, default=60.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--service-url", default=None, help="an already running service (default: start one)")
    p.add_argument("--pipeline", type=int, default=CosimConfig.pipeline, help="requests on the wire at once (0: sync)")
    p.add_argument(
        "--sample-select",
        default="",
        help="iid, kmeans, kmedoids or several (iid,kmeans: run after run against the same service, side by side; "
        "default: each model's own)",
    )
    p.add_argument(
        "--model-dir", type=Path, default=None, help="checkpoints the started service serves (default: none, builtins)"
    )
    p.add_argument(
        "--workers", default="1", help="worker processes of the started service; 1,2: one service each, alternating"
    )
    p.add_argument("--rounds", type=int, default=1, help="runs of each setting, alternating")
    p.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    selects: list[str | None] = [v.strip() for v in args.sample_select.split(",") if v.strip()] or [None]
    try:
        workers = [int(v) for v in args.workers.split(",") if v.strip()]
    except ValueError:
        raise SystemExit(f"--workers: comma-separated integers, got {args.workers!r}") from None
    if not workers or min(workers) < 1:
        raise SystemExit(f"--workers: at least one count >= 1, got {args.workers!r}")
    if args.service_url and (workers != [1] or args.model_dir is not None):
        raise SystemExit("--workers and --model-dir apply to the service started here, not to --service-url")
    if not args.service_url and "WAGDAT_WORKERS" in os.environ:  # serve() would let it win over --workers
        raise SystemExit("WAGDAT_WORKERS is set: unset it and give --workers for the service started here")

    def run(url: str, select: str | None) -> dict:
        config = CosimConfig(
            source=NetworkSource(scenario=args.scenario),
            service_url=url,
            models=tuple(m.strip() for m in args.models.split(",")),
            num_samples=args.num_samples,
            duration_s=args.duration,
            warmup_s=args.warmup,
            seed=args.seed,
            period_s=args.period,
            snapshots=0,
            pipeline=args.pipeline,
            sample_select=select,
            progress=False,
        )
        before = process_passes(url)
        res = run_cosim(config).to_json()
        after = process_passes(url)
        res["process_passes"] = {k: after[k] - before.get(k, 0.0) for k in sorted(after)}
        return res

    def run_all(urls: dict[int | None, str]) -> list[tuple[int | None, str | None, dict]]:
        return [
            (w, select, run(url, select)) for _ in range(args.rounds) for w, url in urls.items() for select in selects
        ]

    if args.service_url:
        runs = run_all({None: args.service_url})
    else:
        with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
            model_dir = args.model_dir
            if model_dir is None:
                model_dir = Path(tmp) / "models"
                model_dir.mkdir()
            urls: dict[int | None, str] = {
                w: stack.enter_context(serve(model_dir, Path(tmp) / f"service{w}.log", workers=w)) for w in workers
            }
            runs = run_all(urls)
    sim_s = runs[0][2]["timing"]["simulated_s"]
    bare = bare_sumo(args.scenario, args.seed, sim_s, round(args.period / 0.1), 0.1)
    figures = [report(args, res, select, bare, w) for w, select, res in runs]
    if len(runs) > 1:
        side = ", ".join(_label(f) for f in figures)
        print(f"real-time factors side by side (run order): {side}")
    if args.json:
        args.json.write_text(json.dumps(figures if len(figures) > 1 else figures[0]))
    return 0 if all(f["rtf"] >= TARGET_RTF for f in figures) else 1


def process_passes(url: str) -> dict[str, float]:
    """Forward passes so far per inference process of the service (``/metrics``; empty with one worker or when
    the metrics cannot be read)."""
    try:
        text = httpx.get(f"{url}/metrics", timeout=5.0).text
    except httpx.HTTPError:
        return {}
    found = re.findall(r'^wagdat_inference_process_passes_total\{process="(\d+)"\} ([0-9.e+]+)$', text, re.M)
    return {index: float(count) for index, count in found}


def _label(figures: dict) -> str:
    """One run in the side-by-side line: its worker count and sample selection where set, its real-time factor."""
    parts = [f"{figures['workers']} workers"] if figures["workers"] else []
    parts += [figures["sample_select"]] if figures["sample_select"] else []
    return " ".join([*parts, f"{figures['rtf']:.1f}x"])


def report(args: argparse.Namespace, res: dict, select: str | None, bare: float, workers: int | None) -> dict:
    """Print one run's real-time factor and where its time went; return the figures (``workers``: of the service
    started here, ``None`` for ``--service-url``)."""
    t = res["timing"]
    sim_s, wall = t["simulated_s"], t["per_seed_wall_s"]
    used = {m: d.get("sample_select") for m, d in res["models"].items()}
    requests = sum(m["counts"].get("requests", 0) for m in res["per_model"].values())
    predicted = sum(m["counts"].get("requested", 0) for m in res["per_model"].values())
    encode = sum(m["timing"].get("encode_s", 0.0) for m in res["per_model"].values())
    decode = sum(m["timing"].get("decode_s", 0.0) for m in res["per_model"].values())
    # The main loop's wall time, and the requests' time on the wire: in worker threads with --pipeline > 0, where
    # it overlaps the loop (the loop then only waits for answers that are due), in the loop itself with 0.
    wait = t.get("wait_s", 0.0)
    loop = {"SUMO (step + read)": t["sumo_s"], "building requests": t["build_s"], "scoring": t["scoring_s"]}
    wire = {
        "HTTP exchange": t["http_s"],
        "  of which the service": t["service_s"],
        "JSON encode + decode (client)": encode + decode,
    }
    if args.pipeline:
        loop["waiting for answers"] = wait
    else:
        loop |= {"HTTP exchange": t["http_s"], "JSON encode + decode (client)": encode + decode}
    loop["other (loop, bookkeeping)"] = wall - sum(loop.values())
    parts = {**loop, **{f"wire: {k.strip()}": v for k, v in wire.items()}}
    rtf = sim_s / wall
    print(
        f"co-simulation speed: {args.scenario}, models {args.models}, K={args.num_samples}, period {args.period} s, "
        f"pipeline {args.pipeline}, "
        + (f"{workers} service worker(s), " if workers else "")
        + "sample selection "
        + (", ".join(f"{m} {v}" for m, v in used.items() if v) or "none offered")
    )
    print(f"  simulated {sim_s:.0f} s in {wall:.1f} s wall: real-time factor {rtf:.1f}x (target >= {TARGET_RTF:.0f}x)")
    print(f"  bare SUMO + LiveReader on the same run: {sim_s / bare:.0f}x real time ({bare:.2f} s)")
    print(
        f"  {requests} requests, {predicted} vehicle predictions ({predicted / max(requests, 1):.1f} per request), "
        f"{1e3 * t['http_s'] / max(requests, 1):.1f} ms per request"
    )
    print(f"  service time: {t['service_time_source']}")
    print(f"  {'main loop (shares of the wall time)':<36}{'seconds':>9}{'share':>8}")
    for name, sec in loop.items():
        print(f"  {name:<36}{sec:>9.2f}{100 * sec / wall:>7.1f}%")
    where = "worker threads, overlapping the loop" if args.pipeline else "inside the loop, above"
    print(f"  requests on the wire ({where}):")
    for name, sec in wire.items():
        print(f"  {name:<36}{sec:>9.2f}")
    if res.get("process_passes"):
        passes = ", ".join(f"{i}: {n:.0f}" for i, n in res["process_passes"].items())
        print(f"  forward passes per inference process: {passes}")
    return {
        "sample_select": select,
        "workers": workers,
        "used": used,
        "rtf": rtf,
        "bare_sumo_rtf": sim_s / bare,
        "timing": t,
        "parts": parts,
        "process_passes": res.get("process_passes", {}),
    }


if __name__ == "__main__":
    sys.exit(main())
