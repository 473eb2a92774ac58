"""Offline evaluation (``wagdat evaluate``): every model and baseline on one split, scored by ``wagdat.metrics``.

For each network the split holds (RA = roundabout, UI = intersection, HR = highway_ramp, or whatever it holds),
plus ``all`` (every scored agent of the split pooled, not a mean of the networks' means), and for each horizon
(vehicles: every whole second up to the predicted length; pedestrians: only the full length, 4.8 s), each
predictor is scored with

- K samples (``mode="sample"``, K = ``-k``, 20 by default): minADE_K, minFDE_K (FDE of the ADE-best sample, the
  ETH/UCY convention), the independent min-over-samples FDE, miss rate (that FDE > 2 m), KDE-NLL;
- K = 1 with ``mode="mean"`` (the latent prior's mean, or the point head's average; deterministic): ADE / FDE;
- at the full horizon only, on the K samples: cross-collision rate and kinematic feasibility.

Written to ``OUT`` (atomically): ``results.json`` (every figure, the settings, model versions, counts of scenes
and agents), ``table.md`` (laid out like the paper's Table 3: rows scenario x horizon, columns models, cells
``minADE_K/minFDE_K``, then a table of the full-horizon figures) and ``plots/*.png`` (a few scenes per model like
the paper's Figure 4, and error against horizon per network). Deterministic given ``seed``: batches are in
stored order and every predictor draws from its own seeded generator.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from wagdat import metrics
from wagdat.checkpoint import load_predictor, read_checkpoint
from wagdat.data.batch import SceneBatch
from wagdat.dynamics import wrap_angle
from wagdat.errors import UserError
from wagdat.io import atomic_write_json, atomic_write_text, writable_folder
from wagdat.layout import HEADING, XY
from wagdat.predictor import Predictor
from wagdat.train import DatasetBundle, DataSettings, make_collator, make_torch_dataset, open_dataset, resolve_device

logger = logging.getLogger(__name__)

NETWORK_LABELS = {"roundabout": "RA", "intersection": "UI", "highway_ramp": "HR"}
ALL = "all"
MISS_THRESHOLD_M = 2.0
SAMPLE_METRICS = ("min_ade", "fde_of_best", "min_fde", "miss_rate", "kde_nll")
MEAN_METRICS = ("min_ade", "fde_of_best")
FULL_HORIZON_METRICS = ("cross_collision_rate", "kinematic_feasibility")
MAX_K = 1000  # samples per agent: at K = 1000 a batch of 64 scenes x 64 agents x 10 steps holds 0.7 GB of samples
MAX_SEED = 2**63 - 1  # torch.Generator.manual_seed takes a 64-bit integer


@dataclass(frozen=True)
class EvalSettings:
    """How ``evaluate`` runs.

    Attributes:
        split: the split to score (``test`` normally).
        k: samples per agent of the sampled figures (K of minADE_K), 2 to ``MAX_K``.
        seed: seeds every predictor's generator, 0 to ``MAX_SEED``.
        seeds: sample every model this many times, with generators seeded from ``seed``, ``seed + 1``...; the
            sampled figures are their means (each run scores the same agents), and ``results.json`` lists each
            run's minADE_K per horizon (``minADE_K_by_seed``) to show the spread. 1: one run (as before: ``seeds =
            1`` gives the same figures as ever). The K = 1 figures are computed once.
        batch_size: scenes per batch.
        network: score only this network's scenes (the held-out-network figure); ``None``: all.
        no_context: evaluate as if no map were known (no context patches; ``context_valid`` False).
        plot_scenes: scenes drawn per network and model, the busiest ones (0: no scene plots).
        plot_window_m: the least span each way of each scene plot, metres, around the scene's agent that turns
            the most (``_focus_agent``): a SUMO scene spans hundreds of metres, where the samples would not show
            (0: the whole scene).
        device: ``auto``, ``cpu`` or ``cuda``.
        max_scenes: score at most this many scenes per network, a fixed random subset drawn with ``seed``
            (0: all); for a quicker figure on a slow machine, reported in the results' counts.
    """

    split: str = "test"
    k: int = 20
    seed: int = 0
    seeds: int = 1
    batch_size: int = 64
    network: str | None = None
    no_context: bool = False
    plot_scenes: int = 3
    plot_window_m: float = 60.0
    device: str = "cpu"
    max_scenes: int = 0

    def __post_init__(self) -> None:
        if self.max_scenes < 0:
            raise ValueError(f"--max-scenes must be >= 0, got {self.max_scenes}")
        if self.k < 2:
            raise ValueError(f"-k must be >= 2 (KDE-NLL needs two samples), got {self.k}")
        if self.k > MAX_K:
            raise ValueError(f"-k must be <= {MAX_K} (the samples of a batch are held in memory at once), got {self.k}")
        if not 0 <= self.seed <= MAX_SEED:
            raise ValueError(f"--seed must be in [0, 2**63 - 1], got {self.seed}")
        if self.seeds < 1:
            raise ValueError(f"--seeds must be >= 1, got {self.seeds}")
        if self.batch_size < 1:
            raise ValueError(f"--batch-size must be >= 1, got {self.batch_size}")
        if self.plot_scenes < 0:
            raise ValueError(f"--plot-scenes must be >= 0, got {self.plot_scenes}")
        if not self.plot_window_m >= 0:
            raise ValueError(f"--plot-window must be >= 0 metres, got {self.plot_window_m}")


@dataclass
class _Entry:
    """One predictor under evaluation."""

    label: str
    predictor: Predictor
    source: str
    data: DataSettings | None  # patch settings when it reads context, else None
    horizon_steps: int
    acc_sample: dict[str, list[metrics.MetricAccumulator]] = field(default_factory=dict)  # per network, per seed
    acc_mean: dict[str, metrics.MetricAccumulator] = field(default_factory=dict)
    acc_full: dict[str, metrics.MetricAccumulator] = field(default_factory=dict)


def horizons_for(kind: str, dt: float, horizon_steps: int) -> list[int]:
    """Horizons in steps: every whole second up to the predicted length (vehicles), or only that length.

    Example: vehicles at dt 0.5 s with 10 steps give [2, 4, 6, 8, 10] (1..5 s); pedestrians with 12 steps of
    0.4 s give [12] (4.8 s).
    """
    if kind == "pedestrian":
        return [horizon_steps]
    out = []
    for second in range(1, int(math.floor(horizon_steps * dt + 1e-9)) + 1):
        steps = round(second / dt)
        if abs(steps * dt - second) < 1e-6 and steps <= horizon_steps:
            out.append(steps)
    if not out or out[-1] != horizon_steps:
        out.append(horizon_steps)
    return out


def network_label(name: str) -> str:
    """``RA (roundabout)`` for the paper's three networks, the name itself otherwise."""
    return f"{NETWORK_LABELS[name]} ({name})" if name in NETWORK_LABELS else name


def _scene_networks(split: Any) -> list[str]:
    return [split.source_of(i) for i in range(len(split))]


def network_order(names: Iterable[str]) -> list[str]:
    """The distinct networks of ``names``: the paper's order (RA, UI, HR) first, then any other by name."""
    return sorted(set(names), key=lambda n: (list(NETWORK_LABELS).index(n) if n in NETWORK_LABELS else 99, n))


def network_subsets(split: Any, per_network: int) -> list[tuple[str, Any]]:
    """Each network of ``split`` (in ``network_order``) with the split of its first ``per_network`` scenes."""
    nets = _scene_networks(split)
    return [(n, split.subset([i for i, s in enumerate(nets) if s == n][:per_network])) for n in network_order(nets)]


def checkpoint_data_settings(payload: Mapping[str, Any]) -> DataSettings:
    """The ``[data]`` settings (context patches) a checkpoint was trained with; defaults where it names none."""
    cfg = payload.get("meta", {}).get("config", {}).get("data", {})
    return DataSettings(**{k: v for k, v in cfg.items() if k in DataSettings.__dataclass_fields__})


def _load_entries(
    checkpoints: Sequence[str | os.PathLike], baselines: Sequence[str], data: DatasetBundle
) -> list[_Entry]:
    from wagdat.baselines import builtin_predictors
    from wagdat.registry import registered_models

    entries: list[_Entry] = []
    for path in checkpoints:
        payload, _ = read_checkpoint(path)
        predictor = load_predictor(path)
        info = predictor.info
        if abs(info.dt - data.dt) > 1e-6:
            raise UserError(f"{path}: model steps are {info.dt} s, dataset {data.path} has {data.dt} s")
        patch = checkpoint_data_settings(payload) if info.uses_context else None
        horizon = min(info.horizon_steps, data.horizon_steps)
        entries.append(_Entry(info.name, predictor, str(path), patch, horizon))
    if baselines:
        builtin = builtin_predictors(data.dt, data.history_steps, data.horizon_steps, data.kind)
        for name in baselines:
            if name not in builtin:
                hint = " (trained baselines come as --checkpoint)" if name in registered_models() else ""
                raise UserError(f"--baselines: unknown builtin baseline {name!r}{hint}; known: {', '.join(builtin)}")
            entries.append(_Entry(name, builtin[name], "builtin", None, data.horizon_steps))
    if not entries:
        raise UserError("nothing to evaluate: give --checkpoint PATH and/or --baselines NAMES")
    # Two checkpoints of the same model class are told apart by their folder name.
    counts: dict[str, int] = {}
    for e in entries:
        counts[e.label] = counts.get(e.label, 0) + 1
    seen: set[str] = set()
    for e in entries:
        if counts[e.label] > 1 and e.source != "builtin":
            e.label = f"{e.label}:{Path(e.source).parent.name}/{Path(e.source).stem}"
        if e.label in seen:
            raise UserError(f"{e.source}: evaluated twice (as {e.label!r})")
        seen.add(e.label)
    return entries


def _metric_inputs(batch: SceneBatch, samples: torch.Tensor, dt: float, kind: str) -> metrics.MetricInputs:
    t = samples.shape[3]
    return metrics.MetricInputs(
        samples=samples,
        truth=batch.future[:, :, :t],
        mask=batch.future_mask[:, :, :t] & batch.agent_mask[:, :, None],
        agent_mask=batch.agent_mask,
        length=batch.length,
        width=batch.width,
        kind=batch.kind,
        dt=dt,
        kind_name=kind,
        initial_pose=batch.history[:, :, -1, : HEADING + 1],
    )


def _collate_key(entry: _Entry, no_context: bool) -> DataSettings | None:
    return None if no_context else entry.data


def evaluate(
    checkpoints: Sequence[str | os.PathLike],
    dataset_dir: str | os.PathLike,
    out_dir: str | os.PathLike,
    baselines: Sequence[str] = (),
    settings: EvalSettings | None = None,
) -> dict[str, Any]:
    """Score every checkpoint and builtin baseline on a split; write results.json, table.md and plots.

    Args:
        checkpoints: trained predictors (``wagdat train`` outputs).
        dataset_dir: a dataset directory.
        out_dir: where the outputs go.
        baselines: builtin baseline names (``cvm``, ``cvm-s``, ``lr``).
        settings: split, K, seed, network restriction, context switch...

    Returns:
        The content of ``results.json``.

    Raises:
        UserError: a missing dataset or checkpoint, an empty split, an unknown baseline or network.
    """
    settings = settings or EvalSettings()
    start = time.perf_counter()
    writable_folder(out_dir, "--out")  # before scoring, not after
    data = open_dataset(dataset_dir)
    split = data.split(settings.split)
    entries = _load_entries(checkpoints, baselines, data)
    device = resolve_device(settings.device, _single_process())

    scene_nets = _scene_networks(split)
    networks = network_order(scene_nets)
    if settings.network is not None:
        if settings.network not in networks:
            raise UserError(
                f"--network: {settings.network!r} has no scenes in {data.path}/{settings.split}.npz "
                f"(networks: {', '.join(networks)})"
            )
        networks = [settings.network]
    horizons = horizons_for(data.kind, data.dt, data.horizon_steps)

    for e in entries:
        hs = [h for h in horizons if h <= e.horizon_steps]
        for net in networks:
            e.acc_sample[net] = [
                metrics.MetricAccumulator(metrics=SAMPLE_METRICS, horizons=hs) for _ in range(settings.seeds)
            ]
            e.acc_mean[net] = metrics.MetricAccumulator(metrics=MEAN_METRICS, horizons=hs)
            e.acc_full[net] = metrics.MetricAccumulator(metrics=FULL_HORIZON_METRICS, horizons=(None,))
        if isinstance(e.predictor, torch.nn.Module):
            e.predictor.to(device)
    collators: dict[DataSettings | None, Any] = {}
    for e in entries:
        key = _collate_key(e, settings.no_context)
        if key not in collators:
            collators[key] = make_collator(data.maps, key or DataSettings(), use_context=key is not None)
    generators = {  # on the CPU whatever the device: predictors draw there (wagdat.predictor.Randomness)
        e.label: [torch.Generator().manual_seed(_generator_seed(settings.seed + r, i)) for r in range(settings.seeds)]
        for i, e in enumerate(entries)
    }

    counts: dict[str, dict[str, int]] = {}
    for net in networks:
        idx = [i for i, s in enumerate(scene_nets) if s == net]
        if 0 < settings.max_scenes < len(idx):
            pick = torch.randperm(len(idx), generator=torch.Generator().manual_seed(settings.seed))
            idx = sorted(idx[i] for i in pick[: settings.max_scenes].tolist())
        subset = split.subset(idx)
        counts[net] = {"scenes": len(subset), "agents": int(subset.num_agents)}
        loader = torch.utils.data.DataLoader(
            make_torch_dataset(subset), batch_size=settings.batch_size, shuffle=False, collate_fn=list
        )
        for items in tqdm(loader, desc=f"evaluate {net}", unit="batch"):
            batches = {key: collate(items).to(device) for key, collate in collators.items()}
            for e in entries:
                batch = batches[_collate_key(e, settings.no_context)]
                observed = batch.without_future()
                for r, gen in enumerate(generators[e.label]):
                    with torch.inference_mode():
                        sampled = e.predictor.predict(
                            observed, settings.k, horizon_steps=e.horizon_steps, generator=gen, mode="sample"
                        )
                        if r == 0:  # the prior's mean: no randomness, once (after the first draw, as always)
                            h = e.horizon_steps
                            mean = e.predictor.predict(observed, 1, horizon_steps=h, generator=gen, mode="mean")
                    x = _metric_inputs(batch, sampled, data.dt, data.kind)
                    e.acc_sample[net][r].update(x)
                    e.acc_full[net].update(x)
                e.acc_mean[net].update(_metric_inputs(batch, mean, data.dt, data.kind))
    counts[ALL] = {k: sum(c[k] for c in counts.values()) for k in ("scenes", "agents")}

    results = {e.label: _entry_results(e, networks, horizons, data.dt, settings.k) for e in entries}
    report = {
        "settings": {
            "dataset": str(data.path.resolve()),
            "split": settings.split,
            "k": settings.k,
            "seed": settings.seed,
            "seeds": settings.seeds,
            "network": settings.network,
            "no_context": settings.no_context,
            "kind": data.kind,
            "dt": data.dt,
            "history_steps": data.history_steps,
            "horizon_steps": data.horizon_steps,
            "horizons_s": [round(h * data.dt, 6) for h in horizons],
            "miss_threshold_m": MISS_THRESHOLD_M,
            "wall_time_s": None,
        },
        "models": {
            e.label: {
                "name": e.predictor.info.name,
                "version": e.predictor.info.version,
                "source": e.source,
                "uses_context": bool(e.predictor.info.uses_context) and not settings.no_context,
                "horizon_steps": e.horizon_steps,
            }
            for e in entries
        },
        "counts": counts,
        "results": results,
    }
    out_dir = Path(out_dir)
    if settings.plot_scenes:
        _plot_scenes(entries, split, scene_nets, networks, collators, data, settings, out_dir / "plots", device)
    _plot_horizons(results, networks, horizons, data.dt, settings.k, out_dir / "plots")
    report["settings"]["wall_time_s"] = round(time.perf_counter() - start, 3)
    report = _finite_or_none(report)
    table = format_table(report)
    atomic_write_text(out_dir / "table.md", table)
    atomic_write_json(out_dir / "results.json", report)  # last: its presence means the run finished
    return report


def _generator_seed(seed: int, predictor: int) -> int:
    """The seed of predictor number ``predictor``'s generator for run seed ``seed``: ``seed * 1000 + predictor``
    (as ever), wrapped to the 64 bits ``manual_seed`` takes, so that a large ``--seed`` cannot overflow it."""
    return (seed * 1000 + predictor) % 2**64


def _single_process():  # type: ignore[no-untyped-def]
    from wagdat.train import DistInfo

    return DistInfo()


def _merged(accs: list[metrics.MetricAccumulator]) -> metrics.MetricAccumulator:
    out = metrics.MetricAccumulator(metrics=accs[0].metrics, horizons=accs[0].horizons)
    for acc in accs:
        out.merge(acc)
    return out


def _entry_results(e: _Entry, networks: list[str], horizons: list[int], dt: float, k: int) -> dict[str, Any]:
    """Per network (and ``all``) the figures of one predictor, keyed by horizon (``"2.0s"``) and ``full``; with
    several seeds the sampled figures are means over the runs and ``minADE_K_by_seed`` lists each run's."""
    out: dict[str, Any] = {}
    seeds = len(e.acc_sample[networks[0]])
    per_seed = {net: e.acc_sample[net] for net in networks}  # [seed] per network, then all networks pooled
    per_seed[ALL] = [_merged([e.acc_sample[net][r] for net in networks]) for r in range(seeds)]
    pooled_m = _merged([e.acc_mean[net] for net in networks])
    pooled_f = _merged([e.acc_full[net] for net in networks])
    groups = [(net, e.acc_mean[net], e.acc_full[net]) for net in networks] + [(ALL, pooled_m, pooled_f)]
    for net, acc_m, acc_f in groups:
        acc_s = _merged(per_seed[net])
        by_seed = [acc.result() for acc in per_seed[net]] if seeds > 1 else None
        rs, rm, rf = acc_s.result(), acc_m.result(), acc_f.result()
        per: dict[str, Any] = {}
        for h in horizons:
            if h > e.horizon_steps:
                continue
            key = metrics.MetricAccumulator.key
            per[f"{h * dt:.1f}s"] = {
                "steps": h,
                f"minADE_{k}": rs.get(key("min_ade", h), math.nan),
                f"minFDE_{k}": rs.get(key("fde_of_best", h), math.nan),
                f"minFDE_{k}_independent": rs.get(key("min_fde", h), math.nan),
                f"miss_rate_{k}": rs.get(key("miss_rate", h), math.nan),
                "kde_nll": rs.get(key("kde_nll", h), math.nan),
                "ADE_1_mean": rm.get(key("min_ade", h), math.nan),
                "FDE_1_mean": rm.get(key("fde_of_best", h), math.nan),
                "agents": acc_s.counts.get(key("min_ade", h), 0) // seeds,
            }
            if by_seed is not None:
                per[f"{h * dt:.1f}s"][f"minADE_{k}_by_seed"] = [r.get(key("min_ade", h), math.nan) for r in by_seed]
        per["full"] = {
            "cross_collision_rate": rf.get("cross_collision_rate", math.nan),
            "kinematic_feasibility": rf.get("kinematic_feasibility", math.nan),
            "collision_pairs": acc_f.counts.get("cross_collision_rate", 0) // seeds,
            "feasibility_steps": acc_f.counts.get("kinematic_feasibility", 0) // seeds,
        }
        out[net] = per
    return out


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    return value


def _fmt(value: Any, digits: int = 2) -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def format_table(report: Mapping[str, Any]) -> str:
    """``table.md``: the paper's Table 3 layout (cells ``minADE_K/minFDE_K``, metres) and the full-horizon table."""
    k = report["settings"]["k"]
    models = list(report["results"])
    nets = [n for n in report["counts"] if n != ALL] + [ALL]
    lines = [
        f"# {report['settings']['split']} split of {report['settings']['dataset']}",
        "",
        f"minADE_{k} / minFDE_{k} in metres (FDE of the ADE-best sample); K = 1, each model's single best guess "
        "(predict mode 'mean'), in results.json (ADE_1_mean, FDE_1_mean)."
        + (" No context maps used." if report["settings"]["no_context"] else "")
        + _seeds_note(report),
        "",
        "| scenario | horizon | " + " | ".join(models) + " |",
        "|---|---|" + "---|" * len(models),
    ]
    first = report["results"][models[0]]
    for net in nets:
        horizons = [h for h in first.get(net, {}) if h != "full"]
        for h in horizons:
            cells = []
            for m in models:
                r = report["results"][m].get(net, {}).get(h)
                cells.append("-" if r is None else f"{_fmt(r[f'minADE_{k}'])}/{_fmt(r[f'minFDE_{k}'])}")
            lines.append(f"| {network_label(net)} | {h} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"At the full horizon ({report['settings']['horizons_s'][-1]} s): miss rate (K = {k}, final error > "
        f"{report['settings']['miss_threshold_m']} m), KDE-NLL (nats), cross-collision rate, kinematic feasibility.",
        "",
        "| scenario | model | miss rate | KDE-NLL | collisions | feasible | agents |",
        "|---|---|---|---|---|---|---|",
    ]
    for net in nets:
        for m in models:
            per = report["results"][m].get(net, {})
            steps = [h for h in per if h != "full"]
            last = per[steps[-1]] if steps else {}
            full = per.get("full", {})
            lines.append(
                f"| {network_label(net)} | {m} | {_fmt(last.get(f'miss_rate_{k}'), 3)} | {_fmt(last.get('kde_nll'))} "
                f"| {_fmt(full.get('cross_collision_rate'), 4)} | {_fmt(full.get('kinematic_feasibility'), 4)} "
                f"| {last.get('agents', 0)} |"
            )
    return "\n".join(lines) + "\n"


def _seeds_note(report: Mapping[str, Any]) -> str:
    """With several seeds: that the figures are means, and each model's range of minADE_K at the full horizon."""
    seeds = report["settings"].get("seeds", 1)
    if seeds < 2:
        return ""
    k = report["settings"]["k"]
    ranges = []
    for model, per_net in report["results"].items():
        per = per_net.get(ALL, {})
        steps = [h for h in per if h != "full"]
        runs = [v for v in per[steps[-1]].get(f"minADE_{k}_by_seed", []) if v is not None] if steps else []
        if runs:
            ranges.append(f"{model} {_fmt(min(runs), 4)}-{_fmt(max(runs), 4)}")
    seed = report["settings"]["seed"]
    return (
        f" Sampled figures: means over {seeds} generator seeds ({seed}..{seed + seeds - 1}); minADE_{k} at the full"
        f" horizon, all networks, ranged {', '.join(ranges)} m over them."
    )


def _plot_horizons(
    results: Mapping[str, Any], networks: list[str], horizons: list[int], dt: float, k: int, plot_dir: Path
) -> None:
    from wagdat.plots import plot_error_vs_horizon

    for net in [*networks, ALL] if len(networks) > 1 else networks:
        curves = {}
        for model, per_net in results.items():
            per = per_net[net]
            curves[model] = {
                "ade": [per.get(f"{h * dt:.1f}s", {}).get(f"minADE_{k}", math.nan) for h in horizons],
                "fde": [per.get(f"{h * dt:.1f}s", {}).get(f"minFDE_{k}", math.nan) for h in horizons],
            }
        plot_error_vs_horizon(
            curves, [h * dt for h in horizons], plot_dir / f"error_vs_horizon_{net}.png", k, network_label(net)
        )


def _plot_scenes(
    entries: list[_Entry],
    split: Any,
    scene_nets: list[str],
    networks: list[str],
    collators: Mapping[DataSettings | None, Any],
    data: DatasetBundle,
    settings: EvalSettings,
    plot_dir: Path,
    device: torch.device,
) -> None:
    """Draw ``settings.plot_scenes`` scenes of every network (the busiest ones, for something to see) for every
    predictor, each around the same agent for every predictor (``_focus_agent``)."""
    from wagdat.plots import plot_scene

    agents_per_scene = np.asarray(split.agents_per_scene)
    chosen: list[int] = []
    for net in networks:
        candidates = np.asarray([i for i, s in enumerate(scene_nets) if s == net], dtype=np.int64)
        order = np.argsort(-agents_per_scene[candidates], kind="stable")[: settings.plot_scenes]
        chosen += [int(i) for i in candidates[order]]
    if not chosen:
        return
    dataset = make_torch_dataset(split)
    items = [dataset[i] for i in chosen]
    batches = {key: collate(items).to(device) for key, collate in collators.items()}
    for e in entries:
        batch = batches[_collate_key(e, settings.no_context)]
        gen = torch.Generator().manual_seed(settings.seed)  # on the CPU whatever the device (Randomness)
        with torch.inference_mode():
            samples = e.predictor.predict(
                batch.without_future(), settings.k, horizon_steps=e.horizon_steps, generator=gen
            )
        t = samples.shape[3]
        mask = batch.future_mask[:, :, :t] & batch.agent_mask[:, :, None]
        best = metrics.min_ade_fde(samples, batch.future[:, :, :t], mask).best
        for b, scene in enumerate(chosen):
            n = int(batch.agent_mask[b].sum())
            focus = _focus_agent(batch.history[b, :n], batch.history_mask[b, :n], batch.future[b, :n, :t], mask[b, :n])
            net = scene_nets[scene]
            cmap = data.maps.get(net)
            density = None
            if cmap is not None:
                density = (cmap.density.cpu().numpy(), tuple(cmap.origin_xy), float(cmap.resolution))
            safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in e.label)
            plot_scene(
                plot_dir / f"scene{scene}_{safe}.png",
                history=batch.history[b, :n].cpu().numpy(),
                history_mask=batch.history_mask[b, :n].cpu().numpy(),
                future=batch.future[b, :n, :t].cpu().numpy(),
                future_mask=mask[b, :n].cpu().numpy(),
                samples=samples[b, :n].cpu().numpy(),
                best=best[b, :n].cpu().numpy(),
                network=net,
                density=density,
                title=f"{e.label} on {network_label(net)}, scene {scene}, K = {settings.k}",
                focus=focus if settings.plot_window_m > 0 else None,
                window_m=settings.plot_window_m,
            )


def _focus_agent(
    history: torch.Tensor, history_mask: torch.Tensor, future: torch.Tensor, future_mask: torch.Tensor
) -> int:
    """The agent a scene plot centres on (``history [N, T_h, 4]``, ``future [N, T_f, 4]`` and their masks): of
    those observed over the whole window, the one that turns the most over its true future (ties: the one farthest
    from constant velocity at the end, the most braking); of every observed agent if none is observed throughout.
    It does not depend on the predictor, so every predictor's plot of a scene shows the same place."""
    last = history[:, -1, XY]
    prev = history[:, -2, XY] if history.shape[1] >= 2 else last
    cv_miss = (future[:, -1, XY] - (last + (last - prev) * future.shape[1])).norm(dim=-1)
    turn = wrap_angle(future[:, -1, HEADING] - history[:, -1, HEADING]).abs()
    score = turn + 1e-3 * cv_miss  # radians first; a metre of braking weighs a milliradian
    eligible = history_mask.all(-1) & future_mask.all(-1)
    if not bool(eligible.any()):
        eligible = history_mask.any(-1)
    return int(torch.where(eligible, score, torch.full_like(score, -1.0)).argmax())
