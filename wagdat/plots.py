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
    """minADE_K (left) and minFDE_K (right) against the horizon, one line per model.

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
        ax.grid(alpha=0.3)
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
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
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
        ax.plot(samples[i, b, :, 0], samples[i, b, :, 1], color="tab:red", lw=1.6, zorder=2)
    handles = [
        plt.Line2D([], [], color="tab:blue", lw=2, label="history"),
        plt.Line2D([], [], color="tab:green", lw=2, ls="--", label="ground truth"),
        plt.Line2D([], [], color="tab:orange", alpha=0.5, label="samples"),
        plt.Line2D([], [], color="tab:red", lw=1.6, label="best sample"),
    ]
    ax.legend(handles=handles, loc="best", fontsize=8)
    pts = np.concatenate(
        [history[history_mask.astype(bool)][:, :2], future[future_mask.astype(bool)][:, :2]], axis=0
    )  # [M, 2] every observed and true position
    if len(pts):
        lo, hi = pts.min(0), pts.max(0)
        pad = max(float((hi - lo).max()) * 0.15, 5.0)
        centre = (lo + hi) / 2
        half = float((hi - lo).max()) / 2 + pad
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    _save(fig, path)
