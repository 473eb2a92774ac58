"""ETH/UCY pedestrians: the loader and the leave-one-scene-out folds.

**Files.** Tab-separated ``frame_id ped_id x y`` (metres); consecutive frames of a pedestrian differ by 10 in
``frame_id`` (0.4 s). A file becomes one ``Tracks`` with ``frame = frame_id // 10`` (a ``frame_id`` that is not a
multiple of 10 is an error), ``kind`` PEDESTRIAN, length/width NaN, lane -1, ``dt`` 0.4 s. ``source`` is the
file's stem without a ``_train``/``_val`` suffix (``biwi_hotel_train.txt`` -> ``biwi_hotel``), so the val windows
of a scene find the map built from its train file; ``meta`` holds the file path and the stem.

**Heading and speed** come from backward differences only: row k uses rows k-1 and k of the same pedestrian
(speed = distance / elapsed time; heading = direction of motion). A track's first row, and the first row after a
gap in its frames, copies the next row's values (so an agent needs >= 2 observed steps at t0, the
``WindowSpec.min_history_steps`` default, or its t0 state would hold one step of future). A pedestrian who does not
move (under ``STATIONARY_M`` metres in a step) keeps its previous heading.

**Folds** (the standard protocol): fold ``<scene>`` trains on ``<scene>/train/*``, validates on ``<scene>/val/*``,
tests on ``<scene>/test/*``; windows of 8 observed + 12 predicted steps, a window at every frame (stride 1).
Windows are cut on the regular frame grid of each file (Social-GAN instead chains the *distinct* frame ids
present in a file, so its windows can jump over gaps in eth and hotel; ours never do).

**Counts.** A scene holds every pedestrian observed at t0 with >= 2 observed history steps; pedestrians that are
not present in all 20 frames are kept with masks. ``fold_counts`` reports both the windows and pedestrian-windows
we use and the Social-GAN view: pedestrians present in all 20 frames (``full_agents``) and windows with at least
two of them (``sgan_windows``, Social-GAN's ``min_ped=1`` rule ``num_peds_considered > 1``).

**Context maps.** One map per training file's scene, from that file's rows only (the train files are other
scenes, each with its own coordinate frame). The test scene of a fold therefore has no map of its own:
its scenes carry ``context_valid = False``. A causal online map of the test scene (built at each t0 from the
scene's rows before t0) is not built here; ``ContextMap.from_states`` on those rows gives it when needed.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from wagdat.data.build import DATASET_FORMAT_VERSION, map_from_tracks, split_summary, write_dataset
from wagdat.data.context import ContextMap
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.data.splits import SPLITS
from wagdat.data.tracks import Tracks
from wagdat.errors import UserError
from wagdat.layout import AgentKind

log = logging.getLogger(__name__)

FOLDS = ("eth", "hotel", "univ", "zara1", "zara2")
FRAME_STEP = 10  # frame_id units per 0.4 s step
DT = 0.4  # seconds between steps
STATIONARY_M = 1e-3  # metres per step below which a pedestrian keeps its previous heading


def source_name(path: Path) -> str:
    """The scene a file belongs to: its stem without a ``_train`` / ``_val`` suffix."""
    stem = path.stem
    for suffix in ("_train", "_val"):
        if stem.endswith(suffix):
            return stem[: -len(suffix)]
    return stem


def read_eth_ucy_file(path: str | Path) -> Tracks:
    """Read one ETH/UCY file into ``Tracks`` (module docstring); a ``UserError`` names the file and line."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: ETH/UCY file not found")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read ({exc})") from exc
    values = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 4:
            raise UserError(f"{path}:{lineno}: expected 4 fields (frame_id ped_id x y), got {len(parts)}")
        try:
            row = [float(v) for v in parts]
        except ValueError:
            raise UserError(f"{path}:{lineno}: non-numeric field in {line.strip()!r}") from None
        if not all(math.isfinite(v) for v in row):
            raise UserError(f"{path}:{lineno}: non-finite value in {line.strip()!r}")
        if row[0] != int(row[0]) or int(row[0]) % FRAME_STEP != 0:
            raise UserError(f"{path}:{lineno}: frame_id {parts[0]} is not a multiple of {FRAME_STEP}")
        if row[1] != int(row[1]):
            raise UserError(f"{path}:{lineno}: ped_id {parts[1]} is not an integer")
        values.append(row)
    if not values:
        raise UserError(f"{path}: empty ETH/UCY file (no rows)")
    data = np.array(values, np.float64)  # [M, 4]
    frame = (data[:, 0].astype(np.int64)) // FRAME_STEP
    ped = data[:, 1].astype(np.int64)
    ped_ids, agent = np.unique(ped, return_inverse=True)
    order = np.lexsort((frame, agent))
    frame, agent, x, y = frame[order], agent[order], data[order, 2], data[order, 3]
    dup = np.flatnonzero((np.diff(agent) == 0) & (np.diff(frame) == 0))
    if len(dup):
        k = order[dup[0] + 1]
        raise UserError(f"{path}: pedestrian {ped[k]} appears twice in frame_id {int(data[k, 0])}")
    heading, speed = backward_motion(agent, frame, x, y, DT)
    a = len(ped_ids)
    return Tracks(
        frame=frame,
        agent=agent.astype(np.int64),
        x=x,
        y=y,
        heading=heading,
        speed=speed,
        lane=np.full(len(frame), -1, np.int32),
        agent_name=np.array([str(p) for p in ped_ids]),
        kind=np.full(a, int(AgentKind.PEDESTRIAN), np.int8),
        length=np.full(a, np.nan),
        width=np.full(a, np.nan),
        vclass=np.array(["pedestrian"] * a),
        lane_names=np.zeros(0, dtype="<U1"),
        dt=DT,
        source=source_name(path),
        meta={"file": str(path), "stem": path.stem, "recording": path.stem},
    )


def backward_motion(
    agent: np.ndarray, frame: np.ndarray, x: np.ndarray, y: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Heading [M] (radians) and speed [M] (m/s) from backward differences (module docstring).

    Rows must be sorted by (agent, frame). Segments are runs of consecutive frames of one agent.
    """
    m = len(frame)
    heading = np.zeros(m)
    speed = np.zeros(m)
    if m == 0:
        return heading, speed
    cont = np.zeros(m, bool)  # row k continues row k-1 (same agent, next frame)
    cont[1:] = (agent[1:] == agent[:-1]) & (frame[1:] == frame[:-1] + 1)
    dx = np.zeros(m)
    dy = np.zeros(m)
    dx[1:], dy[1:] = x[1:] - x[:-1], y[1:] - y[:-1]
    step = np.hypot(dx, dy)
    speed[cont] = step[cont] / dt
    moving = cont & (step >= STATIONARY_M)
    raw = np.arctan2(dy, dx)
    # Carry the last moving heading forward within a segment: index of the last moving row up to k.
    seg_start = np.flatnonzero(~cont)
    seg_id = np.cumsum(~cont) - 1
    last = np.where(moving, np.arange(m), -1)
    last = np.maximum.accumulate(last)
    valid = last >= seg_start[seg_id]
    heading[valid] = raw[last[valid]]
    # A segment's first row copies its second row (when there is one).
    first = seg_start
    has_next = first + 1 < m
    has_next[has_next] &= cont[first[has_next] + 1]
    heading[first[has_next]] = heading[first[has_next] + 1]
    speed[first[has_next]] = speed[first[has_next] + 1]
    # Stationary rows before any motion in a segment keep heading 0 (no previous heading exists); when the
    # segment's first motion comes later, they keep 0 too: backward only, never borrowed from the future.
    return heading, speed


def fold_files(root: Path, fold: str) -> dict[str, list[Path]]:
    """``{split: [files]}`` of one fold; a ``UserError`` when the root, fold or a split folder is missing/empty."""
    if fold not in FOLDS:
        raise UserError(f"unknown ETH/UCY fold {fold!r} (expected all or one of: {', '.join(FOLDS)})")
    if not root.is_dir():
        raise UserError(f"{root}: ETH/UCY root not found")
    out = {}
    for split in SPLITS:
        folder = root / fold / split
        files = sorted(folder.glob("*.txt")) if folder.is_dir() else []
        if not files:
            raise UserError(f"{folder}: no ETH/UCY .txt files (missing or empty folder)")
        out[split] = files
    return out


def fold_counts(parts: list[SceneSet]) -> dict[str, int]:
    """Windows, pedestrian-windows, fully observed pedestrian-windows, Social-GAN windows and pedestrians."""
    windows = sum(len(p) for p in parts)
    agents = sum(p.num_agents for p in parts)
    full = 0
    sgan = 0
    peds = 0
    for p in parts:
        ok = p.history_mask.all(axis=1) & p.future_mask.all(axis=1)
        full += int(ok.sum())
        if len(p):
            sgan += int((np.add.reduceat(ok.astype(np.int64), p.scene_offsets[:-1]) >= 2).sum())
        peds += len(np.unique(p.agent_index))
    return {"windows": windows, "agent_windows": agents, "full_agents": full, "sgan_windows": sgan, "pedestrians": peds}


def build_eth_ucy(
    root: str | Path,
    out_dir: str | Path,
    folds: tuple[str, ...] = FOLDS,
    spec: WindowSpec | None = None,
    map_resolution: float = 1.0,
) -> dict[str, dict[str, Any]]:
    """Write ``out_dir/<fold>/{train,val,test}.npz``, ``maps/``, ``meta.json`` for each fold.

    Every file of every fold is read and checked before anything is written, so bad input leaves no output.

    Returns:
        fold -> its meta (with ``counts[split]`` from ``fold_counts``).
    """
    root, out_dir = Path(root), Path(out_dir)
    spec = spec or WindowSpec.pedestrians()
    files = {fold: fold_files(root, fold) for fold in folds}
    cache: dict[Path, Tracks] = {}
    for fold in folds:
        for paths in files[fold].values():
            for path in paths:
                if path not in cache:
                    cache[path] = read_eth_ucy_file(path)
    metas = {}
    for fold in folds:
        start = time.perf_counter()
        parts = {s: [extract_scenes(cache[p], spec) for p in files[fold][s]] for s in SPLITS}
        splits = {s: SceneSet.concat(parts[s], spec) for s in SPLITS}
        maps: dict[str, ContextMap] = {}
        for path in files[fold]["train"]:
            t = cache[path]
            cmap = map_from_tracks([t], resolution=map_resolution, name=t.source)
            if cmap is not None:
                maps[t.source] = cmap
        meta = {
            "format_version": DATASET_FORMAT_VERSION,
            "kind": "eth_ucy",
            "fold": fold,
            "root": str(root),
            "files": {s: [str(p.relative_to(root)) for p in files[fold][s]] for s in SPLITS},
            "window_spec": spec.to_dict(),
            "split_spec": {"mode": "files", "protocol": "leave-one-scene-out"},
            "map_resolution": map_resolution,
            "maps": {n: {"shape": list(m.shape), "origin_xy": list(m.origin_xy)} for n, m in maps.items()},
            "test_has_map": any(src in maps for src in splits["test"].sources),
            "splits": {s: split_summary(parts[s], spec) for s in SPLITS},
            "counts": {s: fold_counts(parts[s]) for s in SPLITS},
        }
        meta["build_time_s"] = round(time.perf_counter() - start, 3)
        write_dataset(out_dir / fold, splits, maps, meta)
        metas[fold] = meta
        log.info("fold %s: %s", fold, meta["counts"]["test"])
    return metas
