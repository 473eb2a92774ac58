"""Build a dataset folder from recordings: split, cut scenes, build context maps, write everything atomically.

Folder layout (``DATASET_FORMAT_VERSION``)::

    DIR/train.npz, DIR/val.npz, DIR/test.npz   SceneSet files (wagdat.data.scenes)
    DIR/maps/<network>.npz                      ContextMap files (wagdat.data.context), training rows only
    DIR/meta.json                               format version, specs, counts, build time; written last

Each file is written atomically and ``meta.json`` last (an old one is removed first), so a folder with a
``meta.json`` is always complete; a build that fails removes the files it had written.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from wagdat.data.context import ContextMap
from wagdat.data.dataset import DATASET_FORMAT_VERSION, MAPS_DIR, META_NAME
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.data.splits import SPLITS, SplitSpec, rows_in_ranges, split_ranges
from wagdat.data.tracks import Tracks
from wagdat.io import atomic_write_json

log = logging.getLogger(__name__)


def map_from_tracks(
    tracks: Sequence[Tracks], row_masks: Sequence[np.ndarray] | None = None, resolution: float = 1.0, name: str = ""
) -> ContextMap | None:
    """One ``ContextMap`` from the selected rows of several recordings of one network (``None``: no rows)."""
    parts = []
    for i, t in enumerate(tracks):
        keep = row_masks[i] if row_masks is not None else np.ones(t.num_rows, bool)
        if keep.any():
            parts.append((t.x[keep], t.y[keep], t.heading[keep], t.speed[keep]))
    if not parts:
        return None
    x, y, h, s = (np.concatenate(c) for c in zip(*parts, strict=True))
    return ContextMap.from_states(x, y, h, s, resolution=resolution, name=name)


def split_summary(parts: Sequence[SceneSet], spec: WindowSpec) -> dict[str, Any]:
    """Counts of one split (the scene sets cut from its recordings), in total and per source."""
    out = SceneSet.concat(parts, spec).summary()
    by_source: dict[str, list[SceneSet]] = {}
    for p in parts:
        for name in p.sources:
            by_source.setdefault(name, []).append(p)
    out["per_source"] = {name: SceneSet.concat(ps, spec).summary() for name, ps in sorted(by_source.items())}
    return out


def write_dataset(
    out_dir: Path, splits: dict[str, SceneSet], maps: dict[str, ContextMap], meta: dict[str, Any]
) -> dict[str, Any]:
    """Write split files, maps and (last) meta.json into ``out_dir``; on failure remove what was written (and the
    folders it made)."""
    out_dir = Path(out_dir)
    made = [d for d in (out_dir, out_dir / MAPS_DIR) if not d.exists()]
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / META_NAME).unlink(missing_ok=True)  # the folder is incomplete until the new meta lands
    written: list[Path] = []
    try:
        for name, scenes in splits.items():
            path = out_dir / f"{name}.npz"
            scenes.save(path)
            written.append(path)
        for name, cmap in maps.items():
            path = out_dir / MAPS_DIR / f"{name}.npz"
            cmap.save(path)
            written.append(path)
        atomic_write_json(out_dir / META_NAME, meta)
    except BaseException:
        for path in written:
            path.unlink(missing_ok=True)
        for folder in reversed(made):  # the deepest first; only if empty (another process may have used it)
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    return meta


def build_dataset(
    tracks: Sequence[Tracks],
    out_dir: Path,
    spec: WindowSpec,
    split: SplitSpec | None = None,
    map_resolution: float = 1.0,
    progress: bool = True,
) -> dict[str, Any]:
    """Split recordings, cut scenes, build one context map per network from training rows, write the folder.

    Args:
        tracks: the recordings (the SUMO recorder passes one per scenario x seed).
        out_dir: the dataset folder (created; files it already holds other than the dataset's are kept).
        spec: the window spec.
        split: the split (default ``SplitSpec()``: 60 s blocks, 7 train / 1 val / 2 test).
        map_resolution: metres per context-map cell.
        progress: show a tqdm bar over recordings.

    Returns:
        The summary written to ``meta.json``.
    """
    split = split or SplitSpec()
    start = time.perf_counter()
    ranges = split_ranges(tracks, spec, split)
    per_split: dict[str, list[SceneSet]] = {s: [] for s in SPLITS}
    train_rows: dict[str, list[tuple[Tracks, np.ndarray]]] = {}
    recordings = []
    for t, r in tqdm(list(zip(tracks, ranges, strict=True)), desc="scenes", unit="rec", disable=not progress):
        for s in SPLITS:
            if r[s]:
                per_split[s].append(extract_scenes(t, spec, frames=r[s]))
        train_rows.setdefault(t.source, []).append((t, rows_in_ranges(t.frame, r["train"])))
        recordings.append({"source": t.source, "seed": t.meta.get("seed"), "rows": t.num_rows, "agents": t.num_agents})
    splits = {s: SceneSet.concat(per_split[s], spec) for s in SPLITS}
    maps = {}
    for name, pairs in train_rows.items():
        cmap = map_from_tracks([p[0] for p in pairs], [p[1] for p in pairs], resolution=map_resolution, name=name)
        if cmap is None:
            log.warning("network %s has no training rows: no context map", name)
            continue
        maps[name] = cmap
    meta = {
        "format_version": DATASET_FORMAT_VERSION,
        "kind": "sumo",
        "window_spec": spec.to_dict(),
        "split_spec": split.to_dict(),
        "map_resolution": map_resolution,
        "maps": {n: {"shape": list(m.shape), "origin_xy": list(m.origin_xy)} for n, m in maps.items()},
        "recordings": recordings,
        "splits": {s: split_summary(per_split[s], spec) for s in SPLITS},
        "build_time_s": round(time.perf_counter() - start, 3),
    }
    for s in SPLITS:
        log.info("%s: %d scenes, %d agents", s, len(splits[s]), splits[s].num_agents)
    return write_dataset(Path(out_dir), splits, maps, meta)
