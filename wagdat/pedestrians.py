"""ETH/UCY, leave-one-scene-out: train every fold's models, evaluate them, lay the figures out like Table 1.

``wagdat pedestrians train`` converts the benchmark (``wagdat data eth-ucy``) when its dataset folder is missing,
then trains each (fold, model) pair in its own ``wagdat train`` process, ``--jobs`` at a time (one torch thread
each on a CPU; ``--device auto`` uses a GPU where one is present). Runs are resumable: a pair that finished has a
``done.json`` beside its checkpoints and is skipped; one that was interrupted continues with ``--resume`` under
the model's current config (its time budget counts across resumes), and so does a finished one that stopped on
its time budget when the config's ``max_train_minutes`` has been raised since. Each process logs to
``OUT/logs/FOLD-MODEL.log``; a progress bar counts the finished pairs. A run that starts from another run of its
fold (``FOLD_INIT``: the shipped ``wagdat-modes-ft`` from ``wagdat-modes``) is started with ``--init-from`` that
run's ``best.pt`` as soon as that run has finished (and not at all if it failed).

``wagdat pedestrians evaluate`` scores each fold's test scene with ``wagdat.evaluate`` (best-of-20 per agent,
the ADE-best sample's FDE, K = 1 with ``mode="mean"``, KDE-NLL, cross-collision) for the trained models and the
builtin baselines, with no context map (a test scene never has one: maps come from the fold's training files),
and writes ``results.json`` and ``table.md``: rows = scenes and their mean, columns = models, our figures beside
the published ones (labelled as published).
"""

from __future__ import annotations

import json
import logging
import math
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from tqdm import tqdm

from wagdat.data.eth_ucy import FOLDS
from wagdat.errors import UserError
from wagdat.io import atomic_write_json, atomic_write_text, writable_folder

logger = logging.getLogger(__name__)

# run name -> its training config (in wagdat/configs); "wagdat-modes-ft" is the shipped model: a second stage
# on "wagdat-modes" (variant T with the 20-mode mixture prior), at a lower rate, with the point head for the single
# sample; "wagdat-k20" variant T with the variety term over 20 samples of the Gaussian prior, "wagdat" the same
# with the default 4, "wagdat-tc" and "wagdat-tc-noatt" the T+C and T+C w/o attention ablations (10 minutes per
# fold; wagdat-k20 40, wagdat-modes 30, wagdat-modes-ft 10 more, the baselines 2).
FOLD_CONFIGS = {
    "wagdat": "pedestrians.toml",
    "wagdat-tc": "pedestrians_TC.toml",
    "wagdat-tc-noatt": "pedestrians_TC_noatt.toml",
    "wagdat-k20": "pedestrians_K20.toml",
    "wagdat-modes": "pedestrians_modes.toml",
    "wagdat-modes-ft": "pedestrians_modes_ft.toml",
    "mm-mlp": "pedestrians_mm_mlp.toml",
    "p-lstm": "pedestrians_p_lstm.toml",
    "s-lstm": "pedestrians_s_lstm.toml",
    "s-gan": "pedestrians_s_gan.toml",
}
# run -> the run of the same fold whose best.pt it starts from (``wagdat train --init-from``); trained after it.
FOLD_INIT = {"wagdat-modes-ft": "wagdat-modes"}
BUILTIN_BASELINES = ("cvm", "cvm-s", "lr")
DISPLAY_NAMES = {
    "wagdat": "Social-WaGDAT T (variety K = 4)",
    "wagdat-tc": "Social-WaGDAT T+C",
    "wagdat-tc-noatt": "Social-WaGDAT T+C w/o attention",
    "wagdat-k20": "Social-WaGDAT T, variety K = 20",
    "wagdat-modes": "Social-WaGDAT T, 20-mode prior",
    "wagdat-modes-ft": "Social-WaGDAT T, 20-mode prior, 2nd stage + point head (shipped)",
}
DONE_FILE = "done.json"
ONE_SAMPLE_TITLE = "One sample (K = 1: the latent prior's mean; with the point head, its average of the modes and CV)"
K = 20
FULL_HORIZON = "4.8s"

# Published best-of-20 ADE/FDE (metres) per scene: eth, hotel, univ, zara1, zara2, and their mean.
PUBLISHED: dict[str, tuple[tuple[float, float], ...]] = {
    "Social-GAN (published)": ((0.81, 1.52), (0.72, 1.61), (0.60, 1.26), (0.34, 0.69), (0.42, 0.84), (0.58, 1.18)),
    "Social-WaGDAT (published)": ((0.52, 0.91), (0.61, 0.87), (0.43, 1.12), (0.33, 0.62), (0.32, 0.70), (0.44, 0.84)),
    "Trajectron++ (published)": ((0.39, 0.83), (0.12, 0.21), (0.20, 0.44), (0.15, 0.33), (0.11, 0.25), (0.19, 0.41)),
    "AgentFormer (published)": ((0.45, 0.75), (0.14, 0.22), (0.25, 0.45), (0.18, 0.30), (0.14, 0.24), (0.23, 0.39)),
}


def config_path(model: str) -> Path:
    """The shipped training config of ``model`` for a pedestrian fold."""
    if model not in FOLD_CONFIGS:
        raise UserError(f"unknown pedestrian model {model!r} (known: {', '.join(FOLD_CONFIGS)})")
    return Path(str(resources.files("wagdat") / "configs" / FOLD_CONFIGS[model]))


def parse_list(text: str, known: Sequence[str], what: str) -> list[str]:
    """``"a,b"`` -> ``["a", "b"]``, every item checked against ``known`` (``"all"``: all of them)."""
    if text.strip() == "all":
        return list(known)
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if t not in known]
    if bad or not items:
        raise UserError(f"{what}: unknown {', '.join(bad) or '(none given)'} (known: {', '.join(known)}, or all)")
    return items


@dataclass(frozen=True)
class FoldRun:
    fold: str
    model: str
    out: Path
    log: Path

    @property
    def done(self) -> bool:
        return (self.out / DONE_FILE).exists() and not self.budget_raised

    @property
    def budget_raised(self) -> bool:
        """Finished on its time budget, and the model's config now gives it more: the run is continued."""
        if not (self.out / DONE_FILE).exists():
            return False
        from wagdat.train import TrainConfig, budget_stop

        stopped_at = budget_stop(self.out)
        if stopped_at is None:
            return False
        return TrainConfig.from_toml(config_path(self.model)).train.max_train_minutes > stopped_at


def ensure_dataset(root: Path, data_dir: Path, folds: Sequence[str]) -> None:
    """Convert the benchmark into ``data_dir`` unless every fold's dataset is there."""
    if all((data_dir / f / "meta.json").exists() for f in folds):
        return
    if not root.is_dir():
        raise UserError(f"--root {root}: not a directory (the ETH/UCY benchmark, e.g. ../shared/data/eth_ucy)")
    from wagdat.data.eth_ucy import build_eth_ucy

    logger.info("converting %s into %s", root, data_dir)
    build_eth_ucy(root, data_dir, tuple(folds))


def _train_one(run: FoldRun, data_dir: Path, device: str, threads: int) -> tuple[FoldRun, int, float]:
    cmd = [sys.executable, "-m", "wagdat.cli", "train", "--dataset", str(data_dir / run.fold), "--out", str(run.out)]
    if (run.out / "last.pt").exists() and (run.out / "train_state.pt").exists():
        cmd.append("--resume")
    elif run.model in FOLD_INIT:
        cmd += ["--init-from", str(run.out.parent / FOLD_INIT[run.model] / "best.pt")]
    # A resumed run takes the model's config as it is now (a raised budget, say); the trainer counts the time spent.
    cmd += ["--config", str(config_path(run.model)), "--device", device, "--threads", str(threads)]
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}
    run.log.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with run.log.open("ab") as log:
        log.write(f"\n$ {' '.join(cmd)}\n".encode())
        log.flush()
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
    seconds = time.perf_counter() - start
    if rc == 0:
        atomic_write_json(run.out / DONE_FILE, {"fold": run.fold, "model": run.model, "seconds": seconds})
    return run, rc, seconds


def train_folds(
    root: Path,
    data_dir: Path,
    out: Path,
    folds: Sequence[str] = FOLDS,
    models: Sequence[str] = tuple(FOLD_CONFIGS),
    jobs: int = 2,
    device: str = "auto",
    threads: int = 1,
) -> dict[str, Any]:
    """Train every (fold, model) pair not yet done; returns ``{"runs": [...], "failed": [...]}``."""
    if jobs < 1 or threads < 1:
        raise UserError(f"--jobs and --threads must be >= 1, got {jobs}, {threads}")
    if device not in ("auto", "cpu", "cuda"):  # before converting the data: each run would fail on it
        raise UserError(f"--device: expected auto, cpu or cuda, got {device!r}")
    writable_folder(data_dir, "--data")
    writable_folder(out, "--out")
    for m in models:
        config_path(m)
    ensure_dataset(root, data_dir, folds)
    runs = [FoldRun(f, m, out / f / m, out / "logs" / f"{f}-{m}.log") for f in folds for m in models]
    for r in runs:  # a run that starts from another needs that one trained, now or before
        base = FOLD_INIT.get(r.model)
        if base and base not in models and not (out / r.fold / base / DONE_FILE).exists():
            raise UserError(f"{r.fold}/{r.model} starts from {r.fold}/{base}: train it too (--models {base},{r.model})")
    todo = [r for r in runs if not r.done]
    if len(todo) < len(runs):
        logger.info("%d of %d runs already done (their %s): skipped", len(runs) - len(todo), len(runs), DONE_FILE)
    # Runs start in FOLD_CONFIGS order, then fold order. A run that starts from another of its fold waits for
    # that one alone: it is queued when that one finishes.
    order = list(FOLD_CONFIGS)
    todo.sort(key=lambda r: (order.index(r.model), list(folds).index(r.fold)))
    queued = {(r.fold, r.model) for r in todo}
    waiting = [r for r in todo if (r.fold, FOLD_INIT.get(r.model, "")) in queued]
    records: list[dict[str, Any]] = []
    failed: list[str] = []
    with ThreadPoolExecutor(max_workers=jobs) as pool, tqdm(total=len(todo), desc="fold runs", unit="run") as bar:
        futures = {pool.submit(_train_one, r, data_dir, device, threads) for r in todo if r not in waiting}
        while futures:
            finished, futures = wait(futures, return_when=FIRST_COMPLETED)
            for fut in finished:
                run, rc, seconds = fut.result()
                records.append({"fold": run.fold, "model": run.model, "rc": rc, "seconds": round(seconds, 1)})
                if rc != 0:
                    failed.append(f"{run.fold}/{run.model} (exit {rc}, see {run.log})")
                bar.set_postfix_str(f"last: {run.fold}/{run.model} {seconds / 60:.1f} min")
                bar.update()
                for dep in [d for d in waiting if d.fold == run.fold and FOLD_INIT[d.model] == run.model]:
                    waiting.remove(dep)
                    if rc == 0:
                        futures.add(pool.submit(_train_one, dep, data_dir, device, threads))
                    else:
                        failed.append(f"{dep.fold}/{dep.model} (not started: {run.fold}/{run.model} failed)")
                        bar.update()
    return {"runs": records, "failed": failed}


def evaluate_folds(
    data_dir: Path,
    runs_dir: Path,
    out: Path,
    folds: Sequence[str] = FOLDS,
    models: Sequence[str] = tuple(FOLD_CONFIGS),
    baselines: Sequence[str] = BUILTIN_BASELINES,
    seed: int = 0,
    batch_size: int = 16,
    device: str = "cpu",
    checkpoint_name: str = "best.pt",
) -> dict[str, Any]:
    """Evaluate each fold's test scene; write ``out/FOLD/`` (the evaluator's own outputs), results.json, table.md."""
    from wagdat.evaluate import EvalSettings, evaluate

    try:  # the options' errors before any fold is scored
        EvalSettings(k=K, seed=seed, batch_size=batch_size, no_context=True, device=device)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    writable_folder(out, "--out")
    report: dict[str, Any] = {"folds": {}, "k": K, "models": [*models, *baselines]}
    for fold in folds:
        checkpoints = []
        for m in models:
            path = runs_dir / fold / m / checkpoint_name
            if not path.exists():
                raise UserError(
                    f"{path}: missing (train it with `wagdat pedestrians train --folds {fold} --out {runs_dir}`)"
                )
            checkpoints.append(path)
        result = _reusable(out / fold / "results.json", checkpoints, baselines, seed)
        if result is None:
            settings = EvalSettings(k=K, seed=seed, batch_size=batch_size, no_context=True, device=device)
            result = evaluate(checkpoints, data_dir / fold, out / fold, list(baselines), settings)
        else:
            logger.info("%s: reusing %s (same checkpoints, baselines and seed)", fold, out / fold / "results.json")
        # The evaluator labels two checkpoints of one model class apart by their folder: map labels back to runs.
        run_of = {str(path): m for path, m in zip(checkpoints, models, strict=True)}
        key = {label: run_of.get(str(info["source"]), label) for label, info in result["models"].items()}
        report["folds"][fold] = {
            "counts": result["counts"]["all"],
            "results": {key[label]: per["all"] for label, per in result["results"].items()},
            "versions": {key[label]: info["version"] for label, info in result["models"].items()},
        }
    atomic_write_json(out / "results.json", report)
    atomic_write_text(out / "table.md", format_table1(report))
    return report


def export_models(
    runs_dir: Path,
    models_dir: Path,
    folds: Sequence[str] = FOLDS,
    run: str = "wagdat-modes-ft",
    prefix: str = "wagdat-ped",
) -> list[Path]:
    """Copy each fold's ``best.pt`` of ``run`` to ``models_dir/PREFIX-FOLD.pt`` (atomically), after loading it.

    The service serves every ``*.pt`` of its model directory under the file's stem, so these become the models
    ``wagdat-ped-eth`` ... ``wagdat-ped-zara2``, each trained without its own scene.
    """
    from wagdat.checkpoint import load_predictor
    from wagdat.io import atomic_write_bytes

    out = []
    for fold in folds:
        src = runs_dir / fold / run / "best.pt"
        if not src.exists():
            raise UserError(f"{src}: missing (train it with `wagdat pedestrians train --folds {fold} --models {run}`)")
        info = load_predictor(src).info  # a checkpoint that does not load is not shipped
        if info.kind != "pedestrian":
            raise UserError(f"{src}: a {info.kind} model, not a pedestrian one")
        dst = models_dir / f"{prefix}-{fold}.pt"
        atomic_write_bytes(dst, src.read_bytes())
        out.append(dst)
    return out


def _reusable(path: Path, checkpoints: Sequence[Path], baselines: Sequence[str], seed: int) -> dict[str, Any] | None:
    """A fold's earlier ``results.json`` when it scored exactly these checkpoint files (by content hash), the same
    baselines and seed, without a map; else ``None``. Lets several processes evaluate disjoint folds into one
    output folder, and a rerun skip what is done."""
    if not path.exists():
        return None
    from wagdat.checkpoint import content_hash

    try:
        old = json.loads(path.read_text())
        models = old["models"].items()
        stored = {str(info["source"]): info["version"] for _, info in models if info["source"] != "builtin"}
        stored_builtins = sorted(label for label, info in models if info["source"] == "builtin")
        settings = old["settings"]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    same = stored == {str(p): content_hash(p.read_bytes()) for p in checkpoints}
    if (
        not same
        or stored_builtins != sorted(baselines)
        or settings.get("seed") != seed
        or settings.get("k") != K
        or not settings.get("no_context")
    ):
        return None
    return old


def _cell(fig: dict[str, Any] | None, ade: str, fde: str) -> tuple[float, float]:
    if fig is None:
        return math.nan, math.nan
    a, f = fig.get(ade), fig.get(fde)
    return (math.nan if a is None else float(a)), (math.nan if f is None else float(f))


def fold_figures(report: dict[str, Any], model: str, ade: str, fde: str) -> list[tuple[float, float]]:
    """Per fold (in ``FOLDS`` order, those present) ``(ADE, FDE)`` of ``model`` at 4.8 s, then their mean."""
    cells = [
        _cell(report["folds"][f]["results"].get(model, {}).get(FULL_HORIZON), ade, fde)
        for f in FOLDS
        if f in report["folds"]
    ]
    if len(cells) == len(FOLDS):
        cells.append((sum(c[0] for c in cells) / len(cells), sum(c[1] for c in cells) / len(cells)))
    return cells


def format_table1(report: dict[str, Any]) -> str:
    """The paper's Table 1 layout: scenes as rows, models as columns, cells ``ADE/FDE`` in metres."""
    folds = [f for f in FOLDS if f in report["folds"]]
    rows = [f.upper() for f in folds] + (["AVG"] if len(folds) == len(FOLDS) else [])
    k = report["k"]

    def fmt(c: tuple[float, float]) -> str:
        return "-" if not all(math.isfinite(v) for v in c) else f"{c[0]:.2f}/{c[1]:.2f}"

    def table(title: str, ade: str, fde: str, published: bool) -> list[str]:
        cols = list(report["models"])
        cells = {m: fold_figures(report, m, ade, fde) for m in cols}
        names = cols + (list(PUBLISHED) if published and len(folds) == len(FOLDS) else [])
        header = [DISPLAY_NAMES.get(n, n) for n in names]
        lines = [f"### {title}", "", "| scene | " + " | ".join(header) + " |", "|---|" + "---|" * len(names)]
        for i, row in enumerate(rows):
            ours = [fmt(cells[m][i]) for m in cols]
            pub = [fmt(PUBLISHED[p][i]) for p in names[len(cols) :]]
            lines.append(f"| {row} | " + " | ".join(ours + pub) + " |")
        return [*lines, ""]

    out = [
        f"ADE/FDE in metres at 4.8 s (12 steps of 0.4 s after 8 observed), test scene of each leave-one-out fold, "
        f"no context map at test time. Deterministic baselines (cvm, lr) give one trajectory for all {k} samples.",
        "",
        *table(f"Best-of-{k} per agent (FDE of the ADE-best sample)", f"minADE_{k}", f"minFDE_{k}", True),
        *table(ONE_SAMPLE_TITLE, "ADE_1_mean", "FDE_1_mean", False),
        "### KDE-NLL (nats, lower is better) and cross-collision rate of the samples",
        "",
        "| scene | " + " | ".join(DISPLAY_NAMES.get(m, m) for m in report["models"]) + " |",
        "|---|" + "---|" * len(report["models"]),
    ]
    for f in folds:
        res = report["folds"][f]["results"]
        cells = []
        for m in report["models"]:
            r = res.get(m, {})
            nll, coll = r.get(FULL_HORIZON, {}).get("kde_nll"), r.get("full", {}).get("cross_collision_rate")
            cells.append(f"{'-' if nll is None else f'{nll:.2f}'} / {'-' if coll is None else f'{coll:.4f}'}")
        out.append(f"| {f.upper()} | " + " | ".join(cells) + " |")
    out += ["", "| scene | test windows | pedestrian-windows scored |", "|---|---|---|"]
    for f in folds:
        c = report["folds"][f]["counts"]
        out.append(f"| {f.upper()} | {c['scenes']} | {c['agents']} |")
    return "\n".join(out) + "\n"
