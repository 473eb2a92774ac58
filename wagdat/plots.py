"""Figures of training and evaluation, written as PNG files atomically (matplotlib's Agg backend, no display).

- ``plot_training_history``: loss terms and validation minADE_K / minFDE_K per epoch (``wagdat train``).
- ``plot_error_vs_horizon``: minADE_K and minFDE_K against the horizon, one line per model (``wagdat evaluate``).
- ``plot_scene``: one test scene like the paper's Figure 4: history, ground truth, the sampled distribution and
  the best sample of each agent over the lanes of the SUMO net (when one is known) or the density map.
"""

from __future__ import annotations

import io
import logging
import math
import os
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from wagdat.io import atomic_write_bytes

logger = logging.getLogger(__name__)

REPO_ROOT = Path(__file__).resolve().parents[1]
NETWORKS_DIR = REPO_ROOT / "sumo_scenarios" / "networks"


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | os.PathLike) -> None:
    plt = _pyplot()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def plot_training_history(history: Sequence[Mapping[str, Any]], path: str | os.PathLike, k: int = 20) -> None:
    """Loss terms (left) and validation minADE_K / minFDE_K (right) against the epoch.

    Args:
        history: per-epoch records as in ``history.json``: ``{"epoch", "train": {term: mean}, "val": {...}}``.
        path: the PNG to write.
        k: K of the validation metrics (their names are ``minADE_{k}``, ``minFDE_{k}``).
    """
    plt = _pyplot()
    fig, (ax_loss, ax_val) = plt.subplots(1, 2, figsize=(10, 3.8))
    epochs = [int(r["epoch"]) for r in history]
    terms = sorted({t for r in history for t in r.get("train", {})})
    for term in terms:
        ys = [_num(r.get("train", {}).get(term)) for r in history]
        ax_loss.plot(epochs, ys, marker="o", ms=3, label=term, lw=2.0 if term == "loss" else 1.0)
    ax_loss.set_xlabel("epoch")
    ax_loss.set_ylabel("training loss terms (epoch mean)")
    if terms:
        ax_loss.legend(fontsize=8)
    for name in (f"minADE_{k}", f"minFDE_{k}"):
        pts = [(int(r["epoch"]), _num(r["val"].get(name))) for r in history if r.get("val")]
        if pts:
            ax_val.plot(*zip(*pts, strict=True), marker="o", ms=3, label=name)
    ax_val.set_xlabel("epoch")
    ax_val.set_ylabel("validation error (m)")
    ax_val.legend(fontsize=8)
    fig.suptitle("training history")
    _save(fig, path)


def _num(value: Any) -> float:
    return float(value) if value is not None else math.nan


def plot_error_vs_horizon(
    curves: Mapping[str, Mapping[str, Sequence[float]]],
    horizons_s: Sequence[float],
    path: str | os.PathLike,
    k: int,
    title: str = "",
) -> None:
    """minADE_K (left) and minFDE_K (right) against the horizon, one line per model, on a log scale (the
    learned models' centimetres and the baselines' metres in one plot).

    Args:
        curves: model name -> ``{"ade": [H], "fde": [H]}`` in metres (NaN where not scored).
        horizons_s: [H] horizons in seconds.
        path: the PNG to write.
        k: K, for the labels.
        title: the figure title (e.g. the network).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, curve in curves.items():
        for ax, key in zip(axes, ("ade", "fde"), strict=True):
            ax.plot(horizons_s, curve[key], marker="o", ms=3, label=name)
    for ax, label in zip(axes, (f"minADE_{k} (m)", f"minFDE_{k} (m)"), strict=True):
        ax.set_xlabel("horizon (s)")
        ax.set_ylabel(label)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "error against horizon")
    _save(fig, path)


@lru_cache(maxsize=8)
def _lane_shapes(network: str) -> tuple[np.ndarray, ...] | None:
    """The lane centre lines of ``sumo_scenarios/networks/<network>/<network>.net.xml`` (None: no such net)."""
    net_file = NETWORKS_DIR / network / f"{network}.net.xml"
    if not net_file.is_file():
        return None
    try:
        import sumolib

        net = sumolib.net.readNet(str(net_file), withInternal=True)
    except Exception as exc:  # sumolib raises plain Exceptions and XML errors for a bad file
        logger.warning("%s: cannot read the SUMO net for plotting (%s)", net_file, exc)
        return None
    return tuple(np.asarray(lane.getShape(), dtype=float) for edge in net.getEdges() for lane in edge.getLanes())


def _scene_view(
    history: np.ndarray,
    history_mask: np.ndarray,
    future: np.ndarray,
    future_mask: np.ndarray,
    focus: int | None,
    window_m: float,
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """``plot_scene``'s axis limits ``((x0, x1), (y0, y1))``: every agent's observed and true positions in a square,
    or with ``focus`` that agent's, padded to at least ``window_m`` each way; ``None`` with nothing observed."""
    agents = slice(None) if focus is None else slice(focus, focus + 1)
    pts = np.concatenate(
        [
            history[agents][history_mask[agents].astype(bool)][:, :2],
            future[agents][future_mask[agents].astype(bool)][:, :2],
        ],
        axis=0,
    )  # [M, 2]
    if not len(pts):
        return None
    lo, hi = pts.min(0), pts.max(0)
    centre = (lo + hi) / 2
    if focus is None:
        half = float((hi - lo).max()) / 2 + max(float((hi - lo).max()) * 0.15, 5.0)
        halves = (half, half)
    else:
        halves = tuple(max(float(e) / 2 + 5.0, window_m / 2) for e in hi - lo)
    return (
        (float(centre[0] - halves[0]), float(centre[0] + halves[0])),
        (float(centre[1] - halves[1]), float(centre[1] + halves[1])),
    )


def plot_scene(
    path: str | os.PathLike,
    history: np.ndarray,
    history_mask: np.ndarray,
    future: np.ndarray,
    future_mask: np.ndarray,
    samples: np.ndarray,
    best: np.ndarray,
    network: str | None = None,
    density: tuple[np.ndarray, tuple[float, float], float] | None = None,
    title: str = "",
    focus: int | None = None,
    window_m: float = 60.0,
) -> None:
    """One scene like the paper's Figure 4.

    Args:
        path: the PNG to write.
        history: [N, T_h, >=2] observed positions (world frame, metres); history_mask: [N, T_h].
        future: [N, T_f, >=2] ground truth; future_mask: [N, T_f].
        samples: [N, K, T_f, >=2] predicted positions.
        best: [N] index of each agent's best sample (by ADE).
        network: a SUMO network name; its lanes are drawn when ``sumo_scenarios/networks/<network>`` holds a net.
        density: (density [H, W], origin_xy, resolution) drawn underneath when no net is known.
        title: the axes title.
        focus: an agent to centre the view on (its best sample drawn bolder, its t0 position circled): the view
            spans at least ``window_m`` metres each way around its history and true future, more where they reach
            farther; ``None``: the whole scene, square.
        window_m: that least span, metres.
    """
    view = _scene_view(history, history_mask, future, future_mask, focus, window_m)
    plt = _pyplot()
    if view is None:
        fig, ax = plt.subplots(figsize=(7, 7))
    else:  # the figure takes the view's shape (a highway's view is long and low), within 7 x 3-7 inches
        (x0, x1), (y0, y1) = view
        fig, ax = plt.subplots(figsize=(7, min(7.0, max(3.0, 7 * (y1 - y0) / (x1 - x0)))))
    lanes = _lane_shapes(network) if network else None
    if lanes:
        for shape in lanes:
            ax.plot(shape[:, 0], shape[:, 1], color="0.75", lw=2.5, solid_capstyle="round", zorder=0)
    elif density is not None:
        grid, origin, res = density
        h, w = grid.shape
        extent = (origin[0], origin[0] + w * res, origin[1], origin[1] + h * res)
        ax.imshow(grid, origin="lower", extent=extent, cmap="Greys", alpha=0.6, zorder=0)
    n = history.shape[0]
    for i in range(n):  # a plot loop over agents: drawing, not model code
        hm, fm = history_mask[i].astype(bool), future_mask[i].astype(bool)
        if not hm.any():
            continue
        for k in range(samples.shape[1]):
            ax.plot(samples[i, k, :, 0], samples[i, k, :, 1], color="tab:orange", alpha=0.15, lw=0.8, zorder=1)
        ax.plot(history[i, hm, 0], history[i, hm, 1], color="tab:blue", lw=2, marker=".", zorder=3)
        if fm.any():
            ax.plot(future[i, fm, 0], future[i, fm, 1], color="tab:green", lw=2, ls="--", zorder=3)
        b = int(best[i])
        ax.plot(samples[i, b, :, 0], samples[i, b, :, 1], color="tab:red", lw=2.4 if i == focus else 1.6, zorder=2)
    if focus is not None and history_mask[focus].any():
        t0 = history[focus, history_mask[focus].astype(bool)][-1]
        ax.plot(t0[0], t0[1], marker="o", ms=9, mfc="none", mec="black", mew=1.5, zorder=4)
    handles = [
        plt.Line2D([], [], color="tab:blue", lw=2, label="history"),
        plt.Line2D([], [], color="tab:green", lw=2, ls="--", label="ground truth"),
        plt.Line2D([], [], color="tab:orange", alpha=0.5, label="samples"),
        plt.Line2D([], [], color="tab:red", lw=1.6, label="best sample"),
    ]
    ax.legend(handles=handles, loc="best", fontsize=8)
    if view is not None:
        ax.set_xlim(*view[0])
        ax.set_ylim(*view[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    _save(fig, path)
