"""Datasets: tracks, scenes, splits, context maps, ETH/UCY, the torch Dataset and collate."""

from wagdat.data.batch import SceneBatch
from wagdat.data.build import build_dataset
from wagdat.data.context import ContextMap, PatchSpec, sample_patches
from wagdat.data.dataset import Collator, SceneDataset, SceneSample, attach_context, load_dataset_dir
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.data.splits import SplitSpec
from wagdat.data.tracks import Tracks, load_tracks, save_tracks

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
    "load_dataset_dir",
    "load_tracks",
    "sample_patches",
    "save_tracks",
]
