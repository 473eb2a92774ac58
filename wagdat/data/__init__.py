"""Datasets: tracks, scenes, splits, context maps, ETH/UCY, the torch Dataset and collate.

The names below are imported on first use (PEP 562), so that ``wagdat --help`` and the commands that need no
tensors do not pay for importing torch (about 1 s).
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from wagdat.data.batch import SceneBatch
    from wagdat.data.build import build_dataset
    from wagdat.data.context import ContextMap, PatchSpec, sample_patches
    from wagdat.data.dataset import Collator, SceneDataset, SceneSample, attach_context, load_dataset_dir
    from wagdat.data.files import input_file, open_npz
    from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
    from wagdat.data.splits import SplitSpec
    from wagdat.data.tracks import Tracks, load_tracks, save_tracks

_WHERE = {
    "SceneBatch": "batch",
    "build_dataset": "build",
    "ContextMap": "context",
    "PatchSpec": "context",
    "sample_patches": "context",
    "Collator": "dataset",
    "SceneDataset": "dataset",
    "SceneSample": "dataset",
    "attach_context": "dataset",
    "load_dataset_dir": "dataset",
    "input_file": "files",
    "open_npz": "files",
    "SceneSet": "scenes",
    "WindowSpec": "scenes",
    "extract_scenes": "scenes",
    "SplitSpec": "splits",
    "Tracks": "tracks",
    "load_tracks": "tracks",
    "save_tracks": "tracks",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(importlib.import_module(f"wagdat.data.{_WHERE[name]}"), name)
    elif importlib.util.find_spec(f"wagdat.data.{name}") is not None:  # a submodule, as the eager imports made them
        value = importlib.import_module(f"wagdat.data.{name}")
    else:
        raise AttributeError(f"module 'wagdat.data' has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


# Literal (not derived from _WHERE) so that static tools read it; tests/wagdat/data/test_package.py keeps the two equal.
__all__ = [
    "Collator",
    "ContextMap",
    "PatchSpec",
    "SceneBatch",
    "SceneDataset",
    "SceneSample",
    "SceneSet",
    "SplitSpec",
    "Tracks",
    "WindowSpec",
    "attach_context",
    "build_dataset",
    "extract_scenes",
    "input_file",
    "load_dataset_dir",
    "load_tracks",
    "open_npz",
    "sample_patches",
    "save_tracks",
]
