"""Rerun the README's figures on the shipped models and print the headline ones in one summary.

    python benchmarks/shipped_figures.py [--model-dir models] [--dataset data/sumo] [--heldout data/heldout]
        [--heldout-net data/heldout_net] [--out runs] [--parts offline,heldout,cosim,demo,latency]

The README's own commands ("Figures measured"), in an order that keeps the 2-core machine busy without one part
disturbing another's timings:

1. ``offline``: ``wagdat evaluate`` on the test split (the shipped model, MM-MLP, CVM, CVM-S, LR; one torch thread)
   beside ``heldout``: the held-out town without a context map (the shipped model, MM-MLP, CVM);
2. ``cosim``: ``wagdat serve --workers 2`` on a free loopback port, then ``wagdat cosim`` on the intersection and
   the roundabout (600 s, seeds 101-103, two processes) and on the town (300 s, seed 301), one after another;
3. ``demo``: ``wagdat demo``, timed;
4. ``latency``: ``benchmarks/service_latency.py`` three times in a row.

Outputs go where the README's commands put them: OUT/eval, OUT/eval_heldout, OUT/cosim_ui, OUT/cosim_ra,
OUT/cosim_town, OUT/demo; each command's log to OUT/shipped_figures_logs/NAME.log. The summary is printed as
Markdown and written to OUT/shipped_figures.json (atomically). The margin over "the best other model" is over the
models of these evaluations; pass ``--also FILE`` (a ``results.json`` of ``wagdat evaluate`` on the same split,
such as the README's recurrent baselines' ``runs/eval_recurrent/results.json``) to count more. 17 minutes on the
2-core machine with the defaults (session 38); the test split's evaluation is most of it. ``data/heldout`` and
``data/heldout_net`` are built as the README's "Recording and datasets" says.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sumo_scenarios.demo import serve  # noqa: E402
from wagdat.errors import UserError  # noqa: E402
from wagdat.io import atomic_write_json  # noqa: E402

PARTS = ("offline", "heldout", "cosim", "demo", "latency")
COSIMS = {"ui": "intersection", "ra": "roundabout", "town": None}
HORIZON = "5.0s"
LATENCY_ROWS = {
    "forward_ms": "in-process forward pass (median, alternating)",
    "lists_ratio": "samples as lists (the default): p50 / forward ratio (target <= 1.3)",
    "base64_ratio": "samples as base64: p50 / forward ratio",
    "only_200_503": "overload: only 200 and 503",
    "exit_code": "exit code after SIGTERM",
}


def wagdat_cli() -> list[str]:
    """The ``wagdat`` entry point of this interpreter's environment."""
    return [sys.executable, "-m", "wagdat.cli"]


@dataclass
class Job:
    name: str
    proc: subprocess.Popen[bytes]
    started: float


class Runner:
    """Runs the commands from the repository's root, each with its log under ``logs`` and its wall time kept."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.times: dict[str, float] = {}
        logs.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, argv: Sequence[str], env: dict[str, str] | None = None) -> Job:
        print(f"[{time.strftime('%H:%M:%S')}] {name}: {' '.join(argv)}", flush=True)
        with (self.logs / f"{name}.log").open("wb") as log:
            proc = subprocess.Popen(
                list(argv), cwd=REPO, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})}
            )
        return Job(name, proc, time.perf_counter())

    def wait(self, job: Job) -> None:
        code = job.proc.wait()
        self.times[job.name] = time.perf_counter() - job.started
        print(
            f"[{time.strftime('%H:%M:%S')}] {job.name}: exit code {code} after {self.times[job.name]:.0f} s", flush=True
        )
        if code != 0:
            log = self.logs / f"{job.name}.log"
            tail = log.read_text(errors="replace")[-2000:]
            raise SystemExit(f"{job.name} failed with exit code {code} (log {log}):\n{tail}")

    def run(self, name: str, argv: Sequence[str], env: dict[str, str] | None = None) -> None:
        self.wait(self.start(name, argv, env))


def read_json(path: Path) -> dict[str, Any]:
    try:
        return dict(json.loads(path.read_text()))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"{path}: cannot read the results ({exc})") from exc


def offline_summary(results: dict[str, Any], also: Sequence[dict[str, Any]] = (), model: str = "wagdat") -> dict:
    """Per network at 5 s: the model's figures, MM-MLP's ratio and the margin over the best other model."""
    tables = [results["results"], *(a["results"] for a in also)]
    out: dict[str, Any] = {}
    for net in results["results"][model]:
        if net == "all":
            continue
        ours = results["results"][model][net]
        at = ours[HORIZON]
        others = {
            name: per[net][HORIZON]["minADE_20"]
            for table in tables
            for name, per in table.items()
            if name != model and net in per
        }
        row: dict[str, Any] = {
            "minADE_20": at["minADE_20"],
            "minFDE_20": at["minFDE_20"],
            "ADE_1": at["ADE_1_mean"],
            "miss_rate": at["miss_rate_20"],
            "kde_nll": at["kde_nll"],
            "cross_collision": ours["full"]["cross_collision_rate"],
            "feasible": ours["full"]["kinematic_feasibility"],
        }
        if "mm-mlp" in others:
            row["vs_mm_mlp"] = at["minADE_20"] / others["mm-mlp"]
        if others:
            best = min(others, key=others.__getitem__)
            row["best_other"] = best
            row["margin_pct"] = 100.0 * (1.0 - at["minADE_20"] / others[best])
        out[net] = row
    return out


def heldout_summary(results: dict[str, Any], model: str = "wagdat") -> dict:
    at = {name: per["all"][HORIZON] for name, per in results["results"].items()}
    row = {
        "minADE_20": at[model]["minADE_20"],
        "minFDE_20": at[model]["minFDE_20"],
        "miss_rate": at[model]["miss_rate_20"],
    }
    if "cvm" in at:
        row["vs_cvm"] = at[model]["minADE_20"] / at["cvm"]["minADE_20"]
    if "mm-mlp" in at:
        row["mm_mlp"] = at["mm-mlp"]["minADE_20"]
    return row


def cosim_summary(results: dict[str, Any], model: str = "wagdat") -> dict:
    at = {name: per["per_horizon"]["5.0"] for name, per in results["per_model"].items()}
    row = {"min_ade": at[model]["min_ade"], "miss_rate": at[model]["miss_rate"], "scored": at[model]["n"]}
    if "cvm" in at:
        row["vs_cvm"] = at[model]["min_ade"] / at["cvm"]["min_ade"]
    if "mm-mlp" in at:
        row["mm_mlp"] = at["mm-mlp"]["min_ade"]
    row["wall_s"] = results["timing"]["wall_s"]
    return row


def latency_summary(table: str) -> dict:
    """The rows of ``service_latency.py``'s Markdown table that the README quotes."""
    values = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2:
            values[cells[0]] = cells[1]
    row: dict[str, Any] = {}
    for key, label in LATENCY_ROWS.items():
        if label not in values:
            raise SystemExit(f"service_latency.py printed no row {label!r}")
        value = values[label]
        row[key] = value == "True" if key == "only_200_503" else float(value.split()[0])
    return row


def _table(caption: str, header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = [caption, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return [*lines, *("| " + " | ".join(row) + " |" for row in rows), ""]


def markdown(summary: dict[str, Any]) -> str:
    lines = [f"# The shipped model's figures ({summary['model_dir']})", ""]
    if "offline" in summary:
        rows = [
            [
                net,
                f"{r['minADE_20']:.4f}/{r['minFDE_20']:.4f}",
                f"{r['vs_mm_mlp']:.3f}x" if "vs_mm_mlp" in r else "-",
                f"{r['margin_pct']:.1f} % ({r['best_other']})" if "margin_pct" in r else "-",
                f"{r['ADE_1']:.3f}",
                f"{r['miss_rate']:.3f}",
                f"{r['kde_nll']:.2f}",
                f"{r['cross_collision']:.4f}",
                f"{r['feasible']:.5f}",
            ]
            for net, r in summary["offline"].items()
        ]
        header = ["network", "minADE/minFDE", "vs MM-MLP", "margin", "K = 1", "miss", "NLL", "collision", "feasible"]
        caption = (
            "Test split, 5 s: minADE_20 / minFDE_20 (m), against MM-MLP, the margin over the best other model, "
            "K = 1 ADE, miss rate, KDE-NLL, cross-collision, feasible steps."
        )
        lines += _table(caption, header, rows)
    if "heldout" in summary:
        r = summary["heldout"]
        vs = f", {r['vs_cvm']:.3f}x CVM" if "vs_cvm" in r else ""
        lines += [
            f"Held-out network, 5 s: minADE_20 / minFDE_20 {r['minADE_20']:.4f} / {r['minFDE_20']:.4f} m{vs}, "
            f"miss rate {r['miss_rate']:.3f}.",
            "",
        ]
    if "cosim" in summary:
        rows = [
            [
                name,
                f"{r['min_ade']:.4f}",
                f"{r['vs_cvm']:.4f}x" if "vs_cvm" in r else "-",
                f"{r['mm_mlp']:.4f}" if "mm_mlp" in r else "-",
                f"{100 * r['miss_rate']:.1f} %",
                str(r["scored"]),
                f"{r['wall_s']:.0f} s",
            ]
            for name, r in summary["cosim"].items()
        ]
        header = ["run", "wagdat", "vs CVM", "MM-MLP", "miss", "scored", "wall"]
        lines += _table("Co-simulation, 5 s: minADE_20 (m).", header, rows)
    if "demo" in summary:
        r = summary["demo"]
        lines += [f"`wagdat demo`: {r['wall_s']:.1f} s for the command; at 5 s {r['at_5s']}.", ""]
    if "latency" in summary:
        rows = [
            [
                str(i),
                f"{r['forward_ms']:.1f} ms",
                f"{r['lists_ratio']:.2f}",
                f"{r['base64_ratio']:.2f}",
                str(r["only_200_503"]),
                f"{r['exit_code']:.0f}",
            ]
            for i, r in enumerate(summary["latency"], 1)
        ]
        header = ["run", "forward", "lists p50 / forward", "base64", "only 200/503", "exit"]
        lines += _table("Service latency:", header, rows)
    lines.append("Wall time per command: " + ", ".join(f"{k} {v:.0f} s" for k, v in summary["times_s"].items()))
    return "\n".join(lines)


def parse_parts(text: str) -> list[str]:
    parts = [p.strip() for p in text.split(",") if p.strip()]
    unknown = sorted(set(parts) - set(PARTS))
    if unknown or not parts:
        raise argparse.ArgumentTypeError(f"unknown part(s) {unknown}; choose from {','.join(PARTS)}")
    return parts


def parse_cosims(text: str) -> list[str]:
    names = [p.strip() for p in text.split(",") if p.strip()]
    unknown = sorted(set(names) - set(COSIMS))
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"unknown co-simulation(s) {unknown}; choose from {','.join(COSIMS)}")
    return names


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model-dir", type=Path, default=Path("models"), help="the served models (wagdat.pt, mm-mlp.pt)")
    p.add_argument("--dataset", type=Path, default=Path("data/sumo"), help="the SUMO dataset (test split)")
    p.add_argument("--heldout", type=Path, default=Path("data/heldout"), help="the held-out network's dataset")
    p.add_argument("--heldout-net", type=Path, default=Path("data/heldout_net"), help="town.net.xml, town.rou.xml")
    p.add_argument("--out", type=Path, default=Path("runs"), help="where the commands write (default runs/)")
    p.add_argument("--parts", type=parse_parts, default=list(PARTS), help=f"comma-separated, of {','.join(PARTS)}")
    p.add_argument("--cosim", type=parse_cosims, default=list(COSIMS), help="co-simulations: ui,ra,town")
    p.add_argument("--cosim-duration", type=float, default=600.0, help="simulated s of the ui and ra runs")
    p.add_argument("--cosim-seeds", type=int, default=3, help="seeds of the ui and ra runs, from 101")
    p.add_argument("--town-duration", type=float, default=300.0, help="simulated s of the town run (seed 301)")
    p.add_argument("--latency-runs", type=int, default=3)
    p.add_argument("--max-scenes", type=int, default=None, help="test scenes per network (default: all)")
    p.add_argument("--plot-scenes", type=int, default=3, help="scene plots per network and model (0: none)")
    p.add_argument("--also", type=Path, action="append", default=[], help="more results.json for the margin")
    args = p.parse_args(argv)

    model_dir = args.model_dir.resolve()
    for name in ("dataset", "heldout", "heldout_net"):  # the commands run from the repository's root
        setattr(args, name, getattr(args, name).resolve())
    for name in ("wagdat.pt", "mm-mlp.pt"):
        if not (model_dir / name).is_file():
            p.error(f"{model_dir / name} is missing: --model-dir must hold the shipped models")
    needs = {"offline": [args.dataset], "heldout": [args.heldout]}
    if "cosim" in args.parts and "town" in args.cosim:
        needs["cosim"] = [args.heldout_net / "town.net.xml", args.heldout_net / "town.rou.xml"]
    for part, paths in needs.items():
        for path in paths if part in args.parts else ():
            if not path.exists():
                p.error(f"{path} is missing (needed by the {part} part; see the README's 'Recording and datasets')")
    also = [read_json(path) for path in args.also]

    out = args.out.resolve()
    runner = Runner(out / "shipped_figures_logs")
    summary: dict[str, Any] = {"model_dir": str(model_dir)}
    wagdat, mm = str(model_dir / "wagdat.pt"), str(model_dir / "mm-mlp.pt")
    one_thread = {"OMP_NUM_THREADS": "1"}
    limit = ["--max-scenes", str(args.max_scenes)] if args.max_scenes else []
    limit += ["--plot-scenes", str(args.plot_scenes)]
    evaluate = [*wagdat_cli(), "evaluate", "--checkpoint", wagdat, "--checkpoint", mm, "-k", "20", "--batch-size", "8"]

    offline = None
    if "offline" in args.parts:
        argv_eval = [*evaluate, "--dataset", str(args.dataset), "--baselines", "cvm,cvm-s,lr"]
        offline = runner.start("eval", [*argv_eval, *limit, "--out", str(out / "eval")], env=one_thread)
    try:
        if "heldout" in args.parts:
            argv_held = [*evaluate, "--dataset", str(args.heldout), "--baselines", "cvm", "--no-context"]
            runner.run("eval_heldout", [*argv_held, *limit, "--out", str(out / "eval_heldout")], env=one_thread)
            summary["heldout"] = heldout_summary(read_json(out / "eval_heldout" / "results.json"))
        if offline is not None:
            runner.wait(offline)
            summary["offline"] = offline_summary(read_json(out / "eval" / "results.json"), also)
    finally:  # the held-out evaluation failed: do not leave the other running
        if offline is not None and offline.proc.poll() is None:
            offline.proc.terminate()
            offline.proc.wait()

    if "cosim" in args.parts:
        summary["cosim"] = {}
        # the demo's own server helper: a free loopback port, /readyz, and a stop that leaves no worker behind
        with serve(model_dir, runner.logs / "serve.log", workers=2) as url:
            for name in args.cosim:
                cosim = [*wagdat_cli(), "cosim", "--service-url", url, "--models", "wagdat,mm-mlp,cvm", "--no-progress"]
                scenario = COSIMS[name]
                if scenario is None:
                    cosim += ["--net-file", str(args.heldout_net / "town.net.xml")]
                    cosim += ["--route-file", str(args.heldout_net / "town.rou.xml")]
                    cosim += ["--duration", str(args.town_duration), "--seed", "301"]
                else:
                    cosim += ["--scenario", scenario, "--duration", str(args.cosim_duration), "--seed", "101"]
                    cosim += ["--seeds", str(args.cosim_seeds), "--jobs", "2"]
                runner.run(f"cosim_{name}", [*cosim, "--out", str(out / f"cosim_{name}")])
                summary["cosim"][name] = cosim_summary(read_json(out / f"cosim_{name}" / "results.json"))

    if "demo" in args.parts:
        runner.run("demo", [*wagdat_cli(), "demo", "--model-dir", str(model_dir), "--out", str(out / "demo")])
        at_5s = []
        for scenario, short in (("roundabout", "RA"), ("intersection", "UI")):
            row = read_json(out / "demo" / scenario / "results.json")["per_model"]["wagdat"]["per_horizon"]["5.0"]
            at_5s.append(f"{short} {row['min_ade']:.2f}/{row['min_fde']:.2f} m")
        summary["demo"] = {"wall_s": runner.times["demo"], "at_5s": ", ".join(at_5s)}

    if "latency" in args.parts:
        summary["latency"] = []
        script = [sys.executable, str(REPO / "benchmarks" / "service_latency.py"), "--model-dir", str(model_dir)]
        for i in range(1, args.latency_runs + 1):
            runner.run(f"latency_{i}", [*script, "--model", "wagdat", "--overload-duration", "10"])
            summary["latency"].append(latency_summary((runner.logs / f"latency_{i}.log").read_text()))

    summary["times_s"] = runner.times
    atomic_write_json(out / "shipped_figures.json", summary)
    print(markdown(summary))


if __name__ == "__main__":
    try:
        main()
    except UserError as exc:  # the service did not start: say why, without a traceback
        raise SystemExit(f"error: {exc}") from None
