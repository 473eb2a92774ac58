"""The co-simulation's report: ``results.json``, a Table-3-like ``table.md`` and PNG plots.

``table.md`` follows the paper's Table 3: models as columns, horizons 1..5 s as rows, cells ``minADE/minFDE`` in
metres (K samples, the best of K chosen separately for ADE and FDE, as ``wagdat.metrics.min_ade_fde``).
"""

from __future__ import annotations

import io
import logging
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes, atomic_write_json, atomic_write_text, writable_folder

log = logging.getLogger(__name__)

# Hypotheses drawn per vehicle in a snapshot (more only clutter the picture).
SNAPSHOT_MAX_SAMPLES = 10
# Half the side of a snapshot's window, metres: whole networks are ~400 m across, interactions ~50 m.
SNAPSHOT_HALF_WIDTH_M = 70.0


def busiest_window(points: np.ndarray, half_width: float = SNAPSHOT_HALF_WIDTH_M) -> tuple[np.ndarray, np.ndarray]:
    """The square window (lower, upper corners) centred on the point with the most others inside it.

    Args:
        points: [P, 2] vehicle positions, metres.
        half_width: half the window's side, metres.
    """
    d = np.abs(points[:, None, :] - points[None, :, :]).max(-1)  # [P, P] Chebyshev distance
    centre = points[int((d <= half_width).sum(1).argmax())]
    return centre - half_width, centre + half_width


def _fmt(x: float | None, digits: int = 2) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _model_header(name: str, model: dict[str, Any]) -> str:
    """``wagdat (63abbf46beb9, kmeans)``: the name, version and, where the model offers one, sample selection."""
    select = model.get("sample_select")
    return f"{name} ({model['version'][:12]}{', ' + select if select else ''})"


def format_table(results: dict[str, Any]) -> str:
    """``table.md``'s text from ``results.json``'s content: minADE/minFDE per horizon and model, then counts."""
    models = list(results["per_model"])
    k = results["num_samples"]
    lines = [
        f"# Co-simulation on `{results['network']}`: minADE_{k} / minFDE_{k} (m)",
        "",
        f"Seeds {', '.join(map(str, results['seeds']))}; predictions every {results['period_s']:g} s for every "
        f"vehicle; K = {k}; only predictions whose vehicle stayed on the network for the whole horizon.",
        "",
        "| Horizon | " + " | ".join(_model_header(m, results["models"][m]) for m in models) + " |",
        "|---" * (len(models) + 1) + "|",
    ]
    for h in results["horizons_s"]:
        key = f"{h:.1f}"
        cells = []
        for m in models:
            v = results["per_model"][m]["per_horizon"].get(key)
            cells.append("-" if v is None else f"{_fmt(v['min_ade'])}/{_fmt(v['min_fde'])}")
        lines.append(f"| {h:g} s | " + " | ".join(cells) + " |")
    lines += ["", f"Miss rate (minFDE > {results['miss_threshold_m']:g} m):", ""]
    lines += ["| Horizon | " + " | ".join(models) + " |", "|---" * (len(models) + 1) + "|"]
    for h in results["horizons_s"]:
        key = f"{h:.1f}"
        cells = []
        for m in models:
            v = results["per_model"][m]["per_horizon"].get(key)
            cells.append("-" if v is None or v["miss_rate"] is None else f"{100 * v['miss_rate']:.1f} %")
        lines.append(f"| {h:g} s | " + " | ".join(cells) + " |")
    lines += ["", "Counts (predictions, per model):", ""]
    keys = (
        "requested",
        "scored",
        "left_early",
        "no_future",
        "teleported",
        "short_history",
        "partial_history",
        "missed",
        "missed_periods",
    )
    lines += ["| | " + " | ".join(models) + " |", "|---" * (len(models) + 1) + "|"]
    for key in keys:
        lines.append(
            f"| {key} | " + " | ".join(str(results["per_model"][m]["counts"].get(key, 0)) for m in models) + " |"
        )
    t = results["timing"]
    rtf = t.get("real_time_factor")
    n_seeds = len(results["seeds"])
    lines += [
        "",
        f"Simulated {t['simulated_s']:.0f} s ({n_seeds} seed{'s' if n_seeds > 1 else ''}) in "
        f"{t['per_seed_wall_s']:.1f} s of wall time (summed over the seeds' processes): real-time factor "
        f"{_fmt(rtf, 1)}x. Of that: SUMO {t['sumo_s']:.1f} s, HTTP {t['http_s']:.1f} s (the service ~"
        f"{t['service_s']:.1f} s, {t['service_time_source']}), scoring {t['scoring_s']:.1f} s; the whole run "
        f"took {t['wall_s']:.1f} s.",
    ]
    if results.get("interrupted"):
        lines += ["", "**Interrupted**: the figures cover the part that was simulated."]
    empty = nothing_scored(results)
    if empty:
        lines += ["", f"**Nothing was scored**: {empty.removeprefix('nothing was scored: ')}."]
    gaps = results.get("service_gaps_s") or {}
    if gaps:
        spans = "; ".join(f"seed {s}: " + ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in g) for s, g in gaps.items())
        lines += ["", f"Service unavailable (periods missed) at: {spans}."]
    return "\n".join(lines) + "\n"


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_errors(results: dict[str, Any], path: Path) -> None:
    """Error against horizon per model: minADE, minFDE and miss rate."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for m, d in results["per_model"].items():
        hs = sorted(d["per_horizon"], key=float)
        x = [float(h) for h in hs]
        for ax, key, scale in zip(axes, ("min_ade", "min_fde", "miss_rate"), (1, 1, 100), strict=True):
            y = [d["per_horizon"][h][key] for h in hs]
            y = [np.nan if v is None else scale * v for v in y]
            ax.plot(x, y, marker="o", label=m)
    k = results["num_samples"]
    for ax, title in zip(axes, (f"minADE_{k} (m)", f"minFDE_{k} (m)", "miss rate (%)"), strict=True):
        ax.set_xlabel("horizon (s)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle(f"co-simulation on {results['network']} (seeds {', '.join(map(str, results['seeds']))})", y=1.03)
    atomic_write_bytes(path, _png(fig))
    plt.close(fig)


def net_file_of(source: Any) -> Path | None:
    """The ``.net.xml`` a ``NetworkSource`` runs on (for a ``.sumocfg``: its ``net-file`` entry)."""
    if source.net_file is not None:
        return Path(source.net_file)
    if source.scenario is not None:
        from sumo_scenarios.scenarios import get_scenario

        return get_scenario(source.scenario).net_file
    try:
        root = ET.parse(source.sumocfg).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UserError(f"{source.sumocfg}: not a readable SUMO configuration ({exc})") from exc
    node = root.find(".//net-file")
    if node is None or not node.get("value"):
        return None
    first = node.get("value", "").split(",")[0].strip()
    return (Path(source.sumocfg).parent / first).resolve()


def lane_shapes(net_file: Path) -> list[np.ndarray]:
    """Every lane's polyline [P, 2] (metres, the network's frame), internal lanes included."""
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=True)
    return [np.asarray(lane.getShape(), dtype=float) for e in net.getEdges(withInternal=True) for lane in e.getLanes()]


def plot_snapshot(snapshot: dict[str, Any], lanes: list[np.ndarray], path: Path, title: str) -> None:
    """One prediction time: lanes, each vehicle's history, hypotheses and real future; one panel per model."""
    plt = _pyplot()
    models = [m for m, g in snapshot["models"].items() if isinstance(g, dict)]
    if not models:
        return
    from matplotlib.collections import LineCollection

    fig, axes = plt.subplots(1, len(models), figsize=(6.5 * len(models), 6.2), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, (ax, m) in enumerate(zip(axes[0], models, strict=True)):
        g = snapshot["models"][m]
        hist, samples, truth = g["history"], g["samples"], g["truth"]
        now = hist[:, -1]  # [n, 2] positions at the prediction time
        c = colours[j % len(colours)]
        # One collection per layer: thousands of separate Line2D artists take seconds to draw.
        ax.add_collection(LineCollection(lanes, colors="0.85", linewidths=3.0, capstyle="round", zorder=0))
        hyp = samples[:, :SNAPSHOT_MAX_SAMPLES].reshape(-1, samples.shape[2], 2)  # [n * k, T, 2]
        start = np.repeat(now, min(SNAPSHOT_MAX_SAMPLES, samples.shape[1]), axis=0)[:, None]  # [n * k, 1, 2]
        ax.add_collection(
            LineCollection(list(np.concatenate([start, hyp], 1)), colors=c, linewidths=0.7, alpha=0.35, zorder=1)
        )
        ax.add_collection(LineCollection(list(hist), colors="k", linewidths=1.5, zorder=2))
        fut = np.concatenate([now[:, None], truth], 1)  # [n, 1 + T, 2]: NaN after a vehicle left
        ax.add_collection(LineCollection(list(fut), colors="tab:green", linewidths=1.5, linestyles="--", zorder=3))
        ax.plot(now[:, 0], now[:, 1], "ko", ms=2.5, zorder=4)
        if len(now):
            lo, hi = busiest_window(now)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(f"{m}: t = {snapshot['time_s']:.1f} s ({len(hist)} vehicles on the network)")
        ax.plot([], [], color="k", label="history")
        ax.plot([], [], color="tab:green", ls="--", label="real future")
        ax.plot([], [], color=c, label="hypotheses")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.suptitle(title)
    atomic_write_bytes(path, _png(fig))
    plt.close(fig)


REPORT_FILES = ("results.json", "table.md", "errors.png")


def check_report_folder(out_dir: Path, option: str = "--out") -> None:
    """Check, before a run, that ``write_report`` will be able to write into ``out_dir`` (not after minutes of
    simulation). Nothing is created: the nearest existing folder on the way is checked for writing.

    Raises:
        UserError: naming ``option``: a file in the way, a folder that cannot be written, or a report file that is a
            folder.
    """
    out_dir = Path(out_dir)
    writable_folder(out_dir, option)  # the folder, or the nearest existing one above it
    for name in REPORT_FILES:
        if (out_dir / name).is_dir():
            raise UserError(f"{option}: {out_dir / name} is a folder, where the report's {name} goes")


def nothing_scored(results: dict[str, Any]) -> str | None:
    """Why a run scored no prediction of any model (``None`` when it scored some, or was cut short)."""
    if results.get("interrupted") or results.get("errors"):
        return None  # the run's own messages say what happened
    if any(d["counts"].get("scored", 0) for d in results["per_model"].values()):
        return None
    seen = results["counts"].get("vehicles_seen", 0)
    requested = sum(d["counts"].get("requested", 0) for d in results["per_model"].values())
    if seen == 0:
        why = "no vehicle was on the network (does the demand depart any vehicle before the run ends?)"
    elif requested == 0:
        why = f"{seen} vehicle(s) were seen, but none during the predictions (after --warmup, for --duration)"
    else:
        why = f"{requested} prediction(s) were requested, but none could be scored against a real future"
    return f"nothing was scored: {why}"


def write_report(result: Any, out_dir: Path) -> dict[str, Any]:
    """Write ``results.json``, ``table.md``, ``errors.png`` and ``snapshot_*.png`` into ``out_dir``.

    Args:
        result: a ``sumo_scenarios.cosim.CosimResult``.
        out_dir: the output folder (created).

    Returns:
        ``results.json``'s content.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = result.to_json()
    # The numbers first: plots can fail (a user net sumolib cannot read) without losing them.
    atomic_write_json(out_dir / "results.json", results)
    atomic_write_text(out_dir / "table.md", format_table(results))
    plot_errors(results, out_dir / "errors.png")
    snapshots = result.snapshots()
    if snapshots:
        try:
            net_file = net_file_of(result.config.source)
            lanes = lane_shapes(net_file) if net_file is not None else []
        except Exception as exc:  # noqa: BLE001 - the snapshots still show the vehicles without the lanes
            log.warning("could not read the network's lanes for the snapshots: %s", exc)
            lanes = []
        for i, snap in enumerate(snapshots):
            plot_snapshot(
                snap,
                lanes,
                out_dir / f"snapshot_{i}.png",
                f"{results['network']}, seed {results['seeds'][0]}: history (black), real future (green), "
                f"hypotheses (K = {results['num_samples']}, {SNAPSHOT_MAX_SAMPLES} drawn)",
            )
    return results
