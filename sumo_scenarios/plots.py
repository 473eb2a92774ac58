"""Pictures of a recorded SUMO dataset: per network, its lanes with a sample of trajectories, and its density map.

``plot_dataset(DIR, OUT)`` reads ``DIR/tracks/<scenario>_seed<S>.npz`` (written by ``wagdat data sumo``) and
``DIR/maps/<network>.npz`` (the context map of the training rows, ``wagdat.data.context.ContextMap``); without a
map it bins all recorded centres in 1 m cells itself. One PNG per network: ``OUT/<network>.png``.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wagdat.data.tracks import Tracks, load_tracks
from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes

logger = logging.getLogger(__name__)

# one colour per SUMO vehicle class of our demand (others fall back to grey)
VCLASS_COLOURS = {
    "passenger": "tab:blue",
    "delivery": "tab:green",
    "truck": "tab:red",
    "bus": "tab:orange",
    "motorcycle": "tab:purple",
    "bicycle": "tab:brown",
}


# the part of each network where vehicles interact, drawn enlarged: (x0, x1, y0, y1) metres
FOCUS = {
    "roundabout": (-70.0, 70.0, -70.0, 70.0),
    "intersection": (-50.0, 50.0, -50.0, 50.0),
    "highway_ramp": (450.0, 900.0, -30.0, 6.0),
    "town": (-30.0, 330.0, -30.0, 330.0),  # held-out (sumo_scenarios.heldout): the 3 x 3 grid without its arms
}


def _net_file_of(name: str, tracks: Sequence[Tracks]) -> Path | None:
    """The net of ``name``: a training scenario's, a held-out network's, else the ``net_file`` its tracks recorded
    (``data sumo --net-file``) if that file still exists; None when none is found (the lanes are then not drawn)."""
    from sumo_scenarios.heldout import HELDOUT
    from sumo_scenarios.scenarios import SCENARIOS

    if name in SCENARIOS:
        return SCENARIOS[name].net_file
    if name in HELDOUT:
        return HELDOUT[name].net_file
    for t in tracks:
        path = t.meta.get("net_file")
        if path and Path(path).is_file():
            return Path(path)
    return None


def lane_shapes(net_file: str | os.PathLike) -> list[tuple[np.ndarray, float, bool]]:
    """Every lane of a net (internal ones too) as ``(shape [S, 2] metres, width metres, is_internal)``."""
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=True)
    out = []
    for edge in net.getEdges(withInternal=True):
        for lane in edge.getLanes():
            out.append((np.array(lane.getShape(), dtype=np.float64), float(lane.getWidth()), edge.getID()[0] == ":"))
    return out


def _density(
    name: str, tracks: Sequence[Tracks], maps_dir: Path
) -> tuple[np.ndarray, tuple[float, float, float, float], str]:
    """[H, W] density and its extent (x0, x1, y0, y1): the dataset's context map, or a 1 m histogram of centres."""
    path = maps_dir / f"{name}.npz"
    if path.is_file():
        from wagdat.data.context import ContextMap

        cmap = ContextMap.load(path)
        dens = cmap.density.numpy()
        h, w = dens.shape
        ox, oy = cmap.origin_xy
        r = cmap.resolution
        return dens, (ox, ox + w * r, oy, oy + h * r), f"context map ({path.name}, training rows)"
    x = np.concatenate([t.x for t in tracks])
    y = np.concatenate([t.y for t in tracks])
    x0, y0 = np.floor(x.min()) - 5.0, np.floor(y.min()) - 5.0
    x1, y1 = np.ceil(x.max()) + 5.0, np.ceil(y.max()) + 5.0
    hist, _, _ = np.histogram2d(y, x, bins=(int(y1 - y0), int(x1 - x0)), range=((y0, y1), (x0, x1)))  # rows: +y
    return hist / max(hist.max(), 1.0), (x0, x1, y0, y1), "1 m histogram of recorded centres"


def plot_network(
    name: str, tracks: Sequence[Tracks], out_path: str | os.PathLike, maps_dir: Path, max_tracks: int = 150
) -> Path:
    """One PNG: lanes + ``max_tracks`` trajectories (a fixed-seed sample, coloured by vClass) over the whole
    network; below, the interaction area enlarged (``FOCUS``) beside the density map of the same area."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_path = Path(out_path)
    # a long thin network (the highway) gets three stacked panels with y stretched; the others a 2 x 2 grid
    wide = name in FOCUS and (FOCUS[name][1] - FOCUS[name][0]) > 4 * (FOCUS[name][3] - FOCUS[name][2])
    fig = plt.figure(figsize=(16, 12) if wide else (16, 10), constrained_layout=True)
    if wide:
        grid = fig.add_gridspec(3, 1)
        ax_full, ax_zoom, ax_map = (fig.add_subplot(grid[i, 0]) for i in range(3))
    else:
        grid = fig.add_gridspec(2, 2)
        ax_full = fig.add_subplot(grid[0, :])
        ax_zoom = fig.add_subplot(grid[1, 0])
        ax_map = fig.add_subplot(grid[1, 1])
    net_file = _net_file_of(name, tracks)
    lanes = lane_shapes(net_file) if net_file is not None else []
    for ax in (ax_full, ax_zoom, ax_map):
        for shape, _width, internal in lanes:
            colour = "0.55" if ax is not ax_map else "0.35"
            ax.plot(shape[:, 0], shape[:, 1], color=colour, lw=0.5, ls=":" if internal else "-", zorder=1)
    rng = np.random.default_rng(0)
    pairs = [(ti, a) for ti, t in enumerate(tracks) for a in range(t.num_agents)]
    chosen = rng.choice(len(pairs), size=min(max_tracks, len(pairs)), replace=False) if pairs else []
    seen_classes: set[str] = set()
    for k in sorted(chosen):
        ti, a = pairs[k]
        t = tracks[ti]
        rows = t.agent == a
        vc = str(t.vclass[a])
        seen_classes.add(vc)
        colour = VCLASS_COLOURS.get(vc, "0.4")
        for ax in (ax_full, ax_zoom):
            ax.plot(t.x[rows], t.y[rows], color=colour, lw=0.7, alpha=0.7, zorder=3)
            ax.plot(t.x[rows][-1:], t.y[rows][-1:], "o", ms=2.5, color=colour, zorder=4)
    handles = [plt.Line2D([], [], color=VCLASS_COLOURS.get(vc, "0.4"), lw=2, label=vc) for vc in sorted(seen_classes)]
    if handles:
        ax_zoom.legend(handles=handles, loc="upper right", fontsize=8, title="vClass", framealpha=0.9)
    n_agents = sum(t.num_agents for t in tracks)
    seeds = sorted({t.meta.get("seed") for t in tracks if t.meta.get("seed") is not None})
    ax_full.set_title(
        f"{name}: {len(chosen)} of {n_agents} recorded trajectories (seeds {seeds}), centres; dot = last position"
    )
    ax_zoom.set_title(f"{name}: the interaction area")
    dens, extent, what = _density(name, tracks, maps_dir)
    # sqrt stretches the low densities of free-flowing lanes against the queues' peaks
    im = ax_map.imshow(np.sqrt(dens), origin="lower", extent=extent, cmap="magma", zorder=2, interpolation="nearest")
    fig.colorbar(im, ax=ax_map, shrink=0.8, label="sqrt(density)")
    ax_map.set_title(f"density: {what}")
    focus = FOCUS.get(name)
    for ax in (ax_full, ax_zoom, ax_map):
        ax.set_aspect("auto" if wide else "equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m] (stretched)" if wide else "y [m]")
        if focus is not None and ax is not ax_full:
            ax.set_xlim(focus[0], focus[1])
            ax.set_ylim(focus[2], focus[3])
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(out_path, buf.getvalue())
    return out_path


def plot_dataset(dataset: str | os.PathLike, out_dir: str | os.PathLike, max_tracks: int = 150) -> list[Path]:
    """One PNG per network of a ``wagdat data sumo`` folder; returns the paths written.

    Raises:
        UserError: the folder or its ``tracks/`` is missing or holds no tracks.
    """
    dataset, out_dir = Path(dataset), Path(out_dir)
    tracks_dir = dataset / "tracks"
    if not dataset.is_dir():
        raise UserError(f"--dataset: {dataset} is not a folder")
    files = sorted(tracks_dir.glob("*.npz")) if tracks_dir.is_dir() else []
    if not files:
        raise UserError(f"--dataset: {tracks_dir} holds no tracks files (*.npz); run `wagdat data sumo` first")
    if max_tracks < 1:
        raise UserError(f"--max-tracks must be >= 1, got {max_tracks}")
    by_source: dict[str, list[Tracks]] = {}
    for f in files:
        t = load_tracks(f)
        by_source.setdefault(t.source, []).append(t)
    written = []
    for name, tracks in sorted(by_source.items()):
        written.append(plot_network(name, tracks, out_dir / f"{name}.png", dataset / "maps", max_tracks))
        logger.info("wrote %s", written[-1])
    return written
