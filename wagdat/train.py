"""Training of any registered predictor (``wagdat train``), on one process or under ``torchrun`` (DDP).

The flow: a TOML config file (``TrainConfig``: ``[model]``, ``[train]``, ``[data]``) and a dataset directory
(``DIR/{train,val,test}.npz``, ``DIR/maps/<network>.npz``, ``DIR/meta.json``, see ``wagdat.data``) go in; the
model named by ``[model] name`` is built with ``from_config(options, extra)`` and trained with Adam on its own
``training_loss``; after every ``val_every`` epochs it is scored on the validation split (minADE_K / minFDE_K
at the full horizon, K = ``[train] val_k``) and early stopping watches minADE_K. Written to ``OUT``
(atomically, by rank 0 only):

- ``best.pt`` / ``last.pt``: checkpoints (``wagdat.checkpoint.save_model``) with provenance in ``meta``;
- ``train_state.pt``: optimizer state, epoch, history and RNG state, so ``--resume`` continues from
  ``last.pt`` (a plain dict, loadable with ``torch.load(..., weights_only=True)``);
- ``history.json``: per-epoch figures; ``loss.png``: the loss and validation curves.

Distributed: when ``WORLD_SIZE`` > 1 (``torchrun --nproc_per_node 2 -m wagdat.train ...`` or ``wagdat train``
started by torchrun) the model is wrapped in ``DistributedDataParallel`` (gloo on CPU, nccl on GPU), each rank
reads its shard through a ``DistributedSampler``, validation sums are all-reduced so every rank takes the same
early-stopping decision, and only rank 0 writes files.
"""

from __future__ import annotations

import dataclasses
import io
import logging
import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from torch import Tensor, nn
from tqdm import tqdm

from wagdat import metrics
from wagdat.checkpoint import check_finite, load_failure, read_checkpoint, save_model
from wagdat.data.batch import SceneBatch
from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes, atomic_write_json, writable_folder
from wagdat.registry import model_class

logger = logging.getLogger(__name__)

TRAIN_STATE_VERSION = 1
HISTORY_FILE = "history.json"
LOSS_PLOT_FILE = "loss.png"
BEST_FILE = "best.pt"
LAST_FILE = "last.pt"
STATE_FILE = "train_state.pt"


# ----------------------------------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ModelSection:
    """``[model]``: which registered predictor to train and its own options.

    Attributes:
        name: a ``wagdat.registry`` name (``wagdat``, ``mm-mlp``, ``p-lstm``...).
        options: every other key of the section, passed unchanged to the model's ``from_config``.
    """

    name: str
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError("name: must be a non-empty string (a registered model name)")


def _is_number(value: Any) -> bool:
    """A finite int or float, not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


MAX_SEED = 2**32 - 1
MAX_THREADS = 256


@dataclass(frozen=True)
class TrainSettings:
    """``[train]``: the optimisation schedule.

    Attributes:
        lr: Adam learning rate (1e-3, the paper's); on ``--resume`` it replaces the stored optimizer's rate.
        weight_decay: Adam L2 penalty (0: none).
        batch_size: scenes per step (per process under DDP).
        epochs: the most epochs to run (early stopping or the time budget may end sooner).
        patience: epochs (validated ones) without a better validation minADE_K before stopping; 0 disables.
        val_k: K of the validation minADE_K / minFDE_K (20: the product is judged best-of-20).
        val_every: validate every this many epochs (the last epoch is always validated).
        val_max_scenes: score at most this many validation scenes (0: all), to keep validation cheap.
        max_train_scenes: train on at most this many training scenes (a fixed random subset; 0: all).
        seed: seeds model initialisation, shuffling, context dropout and validation samples.
        threads: ``torch.set_num_threads`` (under DDP on CPU, divided among the local processes).
        context_dropout: probability of hiding a scene's context map during training (``context_valid`` False),
            so the model also learns the no-map case.
        grad_clip: clip the gradients' global L2 norm to this (0: no clipping).
        max_train_minutes: wall-clock budget for the whole run in minutes (0: none), counted over every
            ``--resume`` of it; when reached, the epoch ends early, is validated and saved, and training stops.
        num_workers: DataLoader worker processes (0: collate in the training process).
        bucket_pool_batches: batches per size-sorted pool of ``SizeBucketBatchSampler`` (each training batch
            holds scenes of similar agent count, so it pads less); 0: plain shuffled batches.
        train_only: train only the parameters whose names start with one of these prefixes (module names such
            as ``"point_head"``; empty: all); the others stay as initialised (``--init-from``) and get no gradient.
            When it selects the single sample's parts alone (``point_latent``, ``point_decoder``,
            ``point_encoder``), training runs their term alone (``SocialWaGDAT.point_loss``: no K-sample decode,
            ~3x the scenes/s; the same gradients).
        init_fresh: parameter-name prefixes that ``--init-from`` does not copy (they keep the new model's
            initialisation although the checkpoint has them), for a part whose meaning the config changed with
            its shape kept: ``["decoder.core.head"]`` when a displacement decoder starts from a bicycle decoder's
            GRU (the head's two outputs are controls there, metres here).
        select: the validation figure that picks ``best.pt`` and drives early stopping: ``"min_ade"`` (minADE_K,
            the default) or ``"ade_1"`` (the single-sample ADE, ``mode="mean"``, for a run that trains only
            the single-sample head, ``train_only = ["point_head"]``, where minADE_K does not move).
        bucket_mix_sources: with bucketing, sort each pool by size within each source (network or scene) so
            every batch mixes the sources in their shares (the vehicle config: by raw size most SUMO batches hold
            one network). ``False`` (default): by raw size, which on ETH/UCY keeps the crowds together (8x
            cheaper steps than mixing them into every batch, measured on the eth fold).
        source_weights: visits per epoch of each scene of a source (network or scene name -> weight, TOML
            ``{ highway_ramp = 2.0 }``; unnamed sources 1), to train more on one network; a fraction is a chance
            per scene and epoch. Needs bucketing (``bucket_pool_batches > 0``).
        keep_epochs: also write every epoch's weights as ``epoch_NNN.pt`` beside ``last.pt`` (ingredients for
            ``wagdat checkpoint average`` over epochs; ~4 MB each for the vehicle model).
        lr_schedule: ``"constant"`` (default: ``lr`` throughout) or ``"cosine_budget"``: the rate falls from ``lr``
            to ``lr * lr_final_factor`` along a half cosine over the wall-clock budget (``max_train_minutes``, which
            it needs; the time counted as the budget counts it, over every ``--resume``), so a run that the budget
            ends finishes at a low rate instead of stopping mid-descent.
        lr_final_factor: the rate at the end of the budget over ``lr`` (``cosine_budget`` only).
        lr_scales: learning-rate multipliers by parameter-name prefix (TOML ``{ features = 0.2 }``): a trained
            parameter learns at ``lr`` times the factor of the longest prefix its name starts with (1 where none
            does), with the schedule applied on top, so a fine-tune can move the encoder more slowly than the
            decoder. Each prefix must match a parameter that ``train_only`` trains.
    """

    lr: float = 1e-3
    weight_decay: float = 0.0
    batch_size: int = 64
    epochs: int = 20
    patience: int = 5
    val_k: int = 20
    val_every: int = 1
    val_max_scenes: int = 0
    max_train_scenes: int = 0
    seed: int = 0
    threads: int = 2
    context_dropout: float = 0.0
    grad_clip: float = 5.0
    max_train_minutes: float = 0.0
    num_workers: int = 0
    bucket_pool_batches: int = 50
    bucket_mix_sources: bool = False
    train_only: tuple[str, ...] = ()
    init_fresh: tuple[str, ...] = ()
    select: Literal["min_ade", "ade_1"] = "min_ade"
    source_weights: dict[str, float] = field(default_factory=dict)
    keep_epochs: bool = False
    lr_schedule: Literal["constant", "cosine_budget"] = "constant"
    lr_final_factor: float = 0.05
    lr_scales: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        weights = self.source_weights
        if not isinstance(weights, Mapping) or not all(
            isinstance(k, str) and _is_number(v) and v >= 0 for k, v in weights.items()
        ):
            raise ValueError(f"source_weights: must map source names to finite numbers >= 0, got {weights!r}")
        object.__setattr__(self, "source_weights", {k: float(v) for k, v in weights.items()})
        scales = self.lr_scales
        if not isinstance(scales, Mapping) or not all(
            isinstance(k, str) and k and _is_number(v) and v > 0 for k, v in scales.items()
        ):
            raise ValueError(f"lr_scales: must map parameter-name prefixes to finite numbers > 0, got {scales!r}")
        object.__setattr__(self, "lr_scales", {k: float(v) for k, v in scales.items()})
        if self.source_weights and self.bucket_pool_batches == 0:
            raise ValueError("source_weights: needs bucket_pool_batches > 0")
        for name in ("train_only", "init_fresh"):
            prefixes = getattr(self, name)
            if isinstance(prefixes, str) or not all(isinstance(p, str) and p for p in prefixes):
                raise ValueError(f"{name}: must be a list of parameter-name prefixes, got {prefixes!r}")
            object.__setattr__(self, name, tuple(prefixes))
        if self.lr_schedule not in ("constant", "cosine_budget"):
            raise ValueError(f"lr_schedule: must be 'constant' or 'cosine_budget', got {self.lr_schedule!r}")
        if self.lr_schedule == "cosine_budget" and not self.max_train_minutes > 0:
            raise ValueError("lr_schedule: 'cosine_budget' needs max_train_minutes > 0 (the budget it decays over)")
        if not 0.0 <= self.lr_final_factor <= 1.0:
            raise ValueError(f"lr_final_factor: must be in [0, 1], got {self.lr_final_factor!r}")
        if self.select not in ("min_ade", "ade_1"):
            raise ValueError(f"select: must be 'min_ade' or 'ade_1', got {self.select!r}")
        positive = ("lr", "batch_size", "epochs", "val_k", "val_every", "threads")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        non_negative = (
            "weight_decay",
            "patience",
            "val_max_scenes",
            "max_train_scenes",
            "seed",
            "grad_clip",
            "max_train_minutes",
            "num_workers",
            "bucket_pool_batches",
        )
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)!r}")
        if self.seed > MAX_SEED:
            raise ValueError(f"seed: must be at most 2**32 - 1 (numpy's seeds), got {self.seed!r}")
        if self.threads > MAX_THREADS:  # torch.set_num_threads(100000) crashes the process
            raise ValueError(f"threads: must be at most {MAX_THREADS}, got {self.threads!r}")
        if not 0.0 <= self.context_dropout < 1.0:
            raise ValueError(f"context_dropout: must be in [0, 1), got {self.context_dropout!r}")


@dataclass(frozen=True)
class DataSettings:
    """``[data]``: how batches are cut from the dataset.

    Attributes:
        patch_size: side of the context patch in cells (P; the model's Context CNN input).
        patch_resolution: metres per patch cell.
        patch_forward_offset: metres ahead of the agent (along its heading) of the patch centre.
        context: attach context patches: ``"auto"`` (when the model's ``info.uses_context``), ``"on"``, ``"off"``.
    """

    patch_size: int = 16
    patch_resolution: float = 1.0
    patch_forward_offset: float = 4.0
    context: str = "auto"

    def __post_init__(self) -> None:
        if self.patch_size <= 0:
            raise ValueError(f"patch_size: must be > 0, got {self.patch_size!r}")
        if self.patch_resolution <= 0:
            raise ValueError(f"patch_resolution: must be > 0, got {self.patch_resolution!r}")
        if self.context not in ("auto", "on", "off"):
            raise ValueError(f"context: must be 'auto', 'on' or 'off', got {self.context!r}")


@dataclass(frozen=True)
class TrainConfig:
    """A whole training config file: ``[model]``, ``[train]``, ``[data]``."""

    model: ModelSection
    train: TrainSettings = field(default_factory=TrainSettings)
    data: DataSettings = field(default_factory=DataSettings)

    def to_dict(self) -> dict[str, Any]:
        """The JSON/TOML-like form; ``from_dict(to_dict())`` gives the same config."""
        return {
            "model": {"name": self.model.name, **self.model.options},
            "train": dataclasses.asdict(self.train),
            "data": dataclasses.asdict(self.data),
        }

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], source: str = "config") -> TrainConfig:
        """Build and validate a config; ``UserError`` names ``source``, the key and the problem."""
        unknown = sorted(set(raw) - {"model", "train", "data"})
        if unknown:
            raise UserError(f"{source}: unknown section(s) {', '.join(unknown)} (expected model, train, data)")
        if "model" not in raw:
            raise UserError(f"{source}: missing [model] section")
        model_raw = dict(_section(raw, "model", source))
        if "name" not in model_raw:
            raise UserError(f"{source}: [model] needs a 'name' (a registered model)")
        name = model_raw.pop("name")
        try:
            model = ModelSection(name=name, options=model_raw)
        except ValueError as exc:
            raise UserError(f"{source}: [model] {exc}") from None
        train = _build_section(TrainSettings, _section(raw, "train", source), "train", source)
        data = _build_section(DataSettings, _section(raw, "data", source), "data", source)
        return cls(model=model, train=train, data=data)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> TrainConfig:
        """Read a TOML config file; ``UserError`` names the file if it is missing or malformed.

        A top-level ``extends = "base.toml"`` (a path relative to the file) reads the base first and lays this
        file over it: tables merge key by key, every other value (arrays included) replaces the base's. Bases may
        extend others in turn; an error in the merged config names every file of the chain.
        """
        raw, bases = _read_config_toml(Path(path), ())
        source = str(path) + (f" (extends {' -> '.join(map(str, bases))})" if bases else "")
        return cls.from_dict(raw, source=source)

    def replace_train(self, **changes: Any) -> TrainConfig:
        """A copy with ``[train]`` fields changed (command-line overrides); ``UserError`` on a bad value."""
        changes = {k: v for k, v in changes.items() if v is not None}
        try:
            return dataclasses.replace(self, train=dataclasses.replace(self.train, **changes))
        except ValueError as exc:
            raise UserError(f"command line: {exc}") from None


def _read_config_toml(path: Path, chain: tuple[Path, ...]) -> tuple[dict[str, Any], tuple[Path, ...]]:
    """The raw tables of ``path`` with its ``extends`` chain resolved, and the base files read (nearest first);
    ``chain`` holds the files that extend ``path``."""
    via = "".join(f" (extended by {p})" for p in reversed(chain))
    if not path.is_file():
        raise UserError(f"{path}: config file not found{via}")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: not valid TOML ({exc}){via}") from None
    base_name = raw.pop("extends", None)
    if base_name is None:
        return raw, ()
    if not isinstance(base_name, str) or not base_name:
        raise UserError(f"{path}: extends must be the path of a base config file, got {base_name!r}")
    base = path.parent / base_name
    if base.resolve() in {p.resolve() for p in (*chain, path)}:
        raise UserError(f"{path}: extends {base_name!r} makes a cycle ({' -> '.join(map(str, (*chain, path, base)))})")
    base_raw, bases = _read_config_toml(base, (*chain, path))
    return _merge_tables(base_raw, raw), (base, *bases)


def _merge_tables(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``over`` laid over ``base``: tables present in both merge recursively, anything else is replaced."""
    merged = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = _merge_tables(merged[key], value)
        else:
            merged[key] = value
    return merged


def _section(raw: Mapping[str, Any], name: str, source: str) -> Mapping[str, Any]:
    value = raw.get(name, {})
    if not isinstance(value, Mapping):
        raise UserError(f"{source}: [{name}] must be a table")
    return value


def _build_section(cls: type, values: Mapping[str, Any], section: str, source: str) -> Any:
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise UserError(
            f"{source}: unknown key(s) in [{section}]: {', '.join(unknown)} (known: {', '.join(sorted(known))})"
        )
    defaults = cls()
    for key, value in values.items():
        expected = type(getattr(defaults, key))
        ok = isinstance(value, expected) and not (expected is not bool and isinstance(value, bool))
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True
        if expected is tuple and isinstance(value, list):  # a TOML array
            ok = True
        if not ok:
            name = "a list" if expected is tuple else expected.__name__
            raise UserError(f"{source}: [{section}] {key} must be {name}, got {value!r}")
    try:
        return cls(**{k: (float(v) if isinstance(getattr(defaults, k), float) else v) for k, v in values.items()})
    except ValueError as exc:
        raise UserError(f"{source}: [{section}] {exc}") from None


# ----------------------------------------------------------------------------------------------------------------
# Data
# ----------------------------------------------------------------------------------------------------------------


@dataclass
class DatasetBundle:
    """A dataset directory opened for training or evaluation.

    Attributes:
        path: the directory.
        splits: split name -> the stored scene set (``wagdat.data``'s ragged storage).
        maps: network name -> ``ContextMap`` (built from the training split).
        meta: ``meta.json``.
        dt, history_steps, horizon_steps: the window spec (seconds, steps).
        kind: ``"vehicle"`` or ``"pedestrian"`` (the agents the dataset holds).
    """

    path: Path
    splits: dict[str, Any]
    maps: dict[str, Any]
    meta: dict[str, Any]
    dt: float
    history_steps: int
    horizon_steps: int
    kind: str

    def split(self, name: str) -> Any:
        """The scene set of split ``name``; ``UserError`` if it is absent or holds no scenes."""
        if name not in self.splits:
            raise UserError(f"{self.path}: no split {name!r} (has: {', '.join(sorted(self.splits))})")
        split = self.splits[name]
        if scene_count(split) == 0:
            raise UserError(f"{self.path}/{name}.npz: split {name!r} holds no scenes")
        return split


def open_dataset(path: str | os.PathLike) -> DatasetBundle:
    """Open a dataset directory written by ``wagdat.data.build``; ``UserError`` names what is wrong."""
    from wagdat.data import dataset as data_mod  # lazy: keeps ``wagdat --help`` fast

    path = Path(path)
    if not path.is_dir():
        raise UserError(f"{path}: dataset directory not found")
    splits, maps, meta = data_mod.load_dataset_dir(path)
    spec = meta.get("spec", meta.get("window_spec", {}))
    try:
        dt = float(spec["dt"])
        history_steps = int(spec["history_steps"])
        horizon_steps = int(spec.get("future_steps", spec.get("horizon_steps")))
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{path}/meta.json: no usable window spec ({exc})") from None
    # meta.json's own "kind" names the data's origin (``sumo``...), so the agents' kind comes from the agents.
    kind = str(meta.get("agent_kind") or _infer_kind(splits))
    return DatasetBundle(path, dict(splits), dict(maps or {}), dict(meta), dt, history_steps, horizon_steps, kind)


def _infer_kind(splits: Mapping[str, Any]) -> str:
    from wagdat.layout import AgentKind

    for split in splits.values():
        kinds = getattr(split, "kind", None)
        if kinds is not None and len(kinds):
            values = torch.as_tensor(kinds)
            share = (values == int(AgentKind.PEDESTRIAN)).float().mean().item()
            return "pedestrian" if share > 0.5 else "vehicle"
    return "vehicle"


def scene_count(split: Any) -> int:
    """Scenes in a stored split (a ``SceneSet`` or any sized dataset)."""
    return len(split)


def make_torch_dataset(split: Any) -> torch.utils.data.Dataset:
    """The ``torch`` Dataset over a stored split."""
    from wagdat.data import dataset as data_mod

    if isinstance(split, torch.utils.data.Dataset):
        return split
    return data_mod.SceneDataset(split)


def make_collator(
    maps: Mapping[str, Any] | None,
    data: DataSettings,
    use_context: bool,
    context_dropout: float = 0.0,
    generator: torch.Generator | None = None,
) -> Any:
    """The data side's ``Collator``: patches from ``maps`` when ``use_context``, else no context at all."""
    from wagdat.data import context as context_mod
    from wagdat.data import dataset as data_mod

    if not use_context:
        return data_mod.Collator(None, None)
    spec = context_mod.PatchSpec(
        size=data.patch_size, resolution=data.patch_resolution, forward_offset=data.patch_forward_offset
    )
    return data_mod.Collator(dict(maps or {}), spec, context_dropout=context_dropout, generator=generator)


def maps_state(maps: Mapping[str, Any]) -> dict[str, Any]:
    """The context maps as plain dicts of float16 tensors (``ContextMap.to_state``), for checkpoints.

    Float16 halves the shipped vehicle model (the maps are most of its bytes); the rounding (2.4e-4 on the
    density, 0.016 m/s on the fastest velocity cell) is far below what the 1 m cells resolve.
    """
    return {name: cmap.to_state(half=True) for name, cmap in maps.items()}


# ----------------------------------------------------------------------------------------------------------------
# Distributed helpers
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DistInfo:
    """Where this process stands in a (possibly single-process) run."""

    rank: int = 0
    world_size: int = 1
    local_rank: int = 0
    local_world_size: int = 1

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def dist_from_env() -> DistInfo:
    """Read torchrun's environment (``WORLD_SIZE``, ``RANK``, ``LOCAL_RANK``, ``LOCAL_WORLD_SIZE``)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return DistInfo()
    return DistInfo(
        rank=int(os.environ.get("RANK", "0")),
        world_size=world,
        local_rank=int(os.environ.get("LOCAL_RANK", "0")),
        local_world_size=int(os.environ.get("LOCAL_WORLD_SIZE", str(world))),
    )


def resolve_device(device: str, dist: DistInfo) -> torch.device:
    """``auto``: the local GPU when one is present, else the CPU; ``UserError`` for an unusable choice."""
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda":
        if not torch.cuda.is_available():
            raise UserError("--device cuda: no GPU is available")
        return torch.device("cuda", dist.local_rank % torch.cuda.device_count())
    if device == "cpu":
        return torch.device("cpu")
    raise UserError(f"--device: expected auto, cpu or cuda, got {device!r}")


class _LossModule(nn.Module):
    """Routes ``forward`` to ``training_loss`` (``point_loss`` with ``point_only``) so that DDP's forward hooks run
    (gradient sync needs them)."""

    def __init__(self, model: nn.Module, point_only: bool = False) -> None:
        super().__init__()
        self.model = model
        self.point_only = point_only

    def forward(self, batch: SceneBatch) -> dict[str, Tensor]:
        return self.model.point_loss(batch) if self.point_only else self.model.training_loss(batch)


POINT_PARTS = ("point_latent", "point_decoder", "point_encoder")


def _trains_only(model: nn.Module, trained: list[nn.Parameter], prefixes: tuple[str, ...]) -> bool:
    """Whether every trained parameter's name lies under one of the module ``prefixes``."""
    chosen = {id(p) for p in trained}
    return all(_has_prefix(n, prefixes) for n, p in model.named_parameters() if id(p) in chosen)


def _point_parts_only(model: nn.Module, trained: list[nn.Parameter], where: str) -> bool:
    """Whether every trained parameter belongs to the single sample's parts (``latent.point_latent``,
    ``point_decoder``, ``point_encoder``): then only the point term reaches them and ``point_loss`` gives its gradients
    without the K-sample decode. Raises a UserError when that term is off (``loss.point_weight = 0``)."""
    if getattr(model, "point_latent", None) is None or not _trains_only(model, trained, POINT_PARTS):
        return False
    if model.config.loss.point_weight <= 0:
        raise UserError(f"{where}: [train] train_only selects the single sample's parts, but loss.point_weight is 0")
    return True


def _nomap_decoder_only(model: nn.Module, trained: list[nn.Parameter], settings: TrainSettings, where: str) -> bool:
    """Whether every trained parameter belongs to ``decoder.nomap_decoder``, which only the scenes without a context
    map reach: then ``context_dropout`` must hide some (a UserError if it is 0)."""
    if getattr(model, "nomap_decoder", None) is None or not _trains_only(model, trained, ("nomap_decoder",)):
        return False
    if settings.context_dropout <= 0:
        raise UserError(
            f"{where}: [train] train_only selects decoder.nomap_decoder, which only scenes without a context map "
            "reach: set [train] context_dropout (0.99 trains it on nearly every scene)"
        )
    return True


def _all_reduce_sum(values: Tensor, dist: DistInfo) -> Tensor:
    if dist.enabled:
        torch.distributed.all_reduce(values, op=torch.distributed.ReduceOp.SUM)
    return values


# ----------------------------------------------------------------------------------------------------------------
# Validation metric
# ----------------------------------------------------------------------------------------------------------------


def min_ade_fde_sums(samples: Tensor, future: Tensor, future_mask: Tensor, agent_mask: Tensor) -> Tensor:
    """Sums of per-agent minADE_K and minFDE_K at the full horizon, and the number of agents scored.

    Uses ``wagdat.metrics.min_ade_fde``: the best sample is chosen by ADE over the agent's valid future steps and
    its FDE is taken at the last valid step (``fde_of_best``, the ETH/UCY convention), so minADE and minFDE
    describe the same sample, as ``wagdat evaluate`` reports them.

    Args:
        samples: [B, N, K, T_f, >=2] predicted poses (x, y first).
        future: [B, N, >=T_f, >=2] ground truth.
        future_mask: [B, N, >=T_f] valid ground-truth steps.
        agent_mask: [B, N] real agents.

    Returns:
        [3] float64 on the CPU: (sum of minADE_K, sum of minFDE_K, agents scored); agents with no valid future
        step are not scored.
    """
    t_f = samples.shape[3]
    mask = future_mask[:, :, :t_f] & agent_mask[:, :, None]  # [B, N, T_f]
    d = metrics.min_ade_fde(samples, future[:, :, :t_f], mask)
    return torch.tensor(
        [d.result("min_ade").total(), d.result("fde_of_best").total(), float(d.valid.sum())], dtype=torch.float64
    )


def validate(
    model: nn.Module,
    batches: Iterable[SceneBatch],
    k: int,
    device: torch.device,
    dist: DistInfo,
    seed: int,
) -> dict[str, float]:
    """minADE_K / minFDE_K, and ADE_1 / FDE_1 of the single deterministic prediction (``mode="mean"``),
    in metres, of ``model`` over ``batches`` (all ranks' shards summed)."""
    model.eval()
    generator = torch.Generator().manual_seed(seed + 7919 * dist.rank)  # on the CPU, as predictors draw (Randomness)
    sums = torch.zeros(5, dtype=torch.float64)
    with torch.inference_mode():
        for batch in batches:
            batch = batch.to(device)
            observed = batch.without_future()
            samples = model.predict(observed, k, generator=generator)
            sums[:3] += min_ade_fde_sums(samples, batch.future, batch.future_mask, batch.agent_mask)
            single = model.predict(observed, 1, mode="mean")
            sums[3:] += min_ade_fde_sums(single, batch.future, batch.future_mask, batch.agent_mask)[:2]
    model.train()
    sums = _all_reduce_sum(sums.to(device) if device.type == "cuda" else sums, dist).cpu()
    agents = float(sums[2])
    keys = (f"minADE_{k}", f"minFDE_{k}", "ADE_1", "FDE_1")
    if agents == 0:
        return {**dict.fromkeys(keys, math.nan), "val_agents": 0.0}
    return {
        **{key: float(sums[i]) / agents for i, key in enumerate(keys[:2])},
        **{key: float(sums[3 + i]) / agents for i, key in enumerate(keys[2:])},
        "val_agents": agents,
    }


# ----------------------------------------------------------------------------------------------------------------
# The training loop
# ----------------------------------------------------------------------------------------------------------------


@dataclass
class TrainResult:
    """What a run returns (rank 0 has written the files; every rank returns its replica)."""

    model: nn.Module
    history: list[dict[str, Any]]
    best: dict[str, Any]
    epochs_done: int
    stopped_because: str
    out_dir: Path


def _seed_everything(seed: int) -> None:
    import random

    import numpy as np

    random.seed(seed)
    np.random.seed(seed)  # noqa: NPY002 - for code that still uses numpy's global generator
    torch.manual_seed(seed)


def _save_train_state(path: Path, state: dict[str, Any]) -> None:
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(path, buf.getvalue())


def _load_train_state(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise UserError(f"{path}: no training state to resume from")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a truncated or foreign file
        raise UserError(f"{path}: unreadable training state ({load_failure(exc)})") from None
    if not isinstance(state, dict) or state.get("version") != TRAIN_STATE_VERSION:
        raise UserError(f"{path}: not a wagdat training state (version {TRAIN_STATE_VERSION} expected)")
    return state


def budget_stop(out_dir: str | os.PathLike) -> float | None:
    """The time budget (minutes) a finished run in ``out_dir`` stopped on, or ``None`` if it stopped otherwise.

    Raising ``max_train_minutes`` above it and resuming with the new config continues such a run.
    """
    state = _load_train_state(Path(out_dir) / STATE_FILE)
    if not str(state.get("stopped_because", "")).startswith("time budget"):
        return None
    return float(state["config"]["train"]["max_train_minutes"])


def _subset_indices(n: int, limit: int, seed: int) -> list[int]:
    if limit <= 0 or limit >= n:
        return list(range(n))
    g = torch.Generator().manual_seed(seed)
    return sorted(torch.randperm(n, generator=g)[:limit].tolist())


def _per_scene(dataset: torch.utils.data.Dataset, field: Callable[[Any], Any]) -> np.ndarray | None:
    """``field(scene_set)``, one value per scene, of a ``SceneDataset`` or a ``Subset`` of one (``None`` when the
    dataset has no scene set or ``field`` gives ``None``)."""
    if isinstance(dataset, torch.utils.data.Subset):
        inner = _per_scene(dataset.dataset, field)
        return None if inner is None else inner[np.asarray(dataset.indices, dtype=np.int64)]
    scenes = getattr(dataset, "scenes", None)
    values = None if scenes is None else field(scenes)
    return None if values is None else np.asarray(values)


def _scene_sizes(dataset: torch.utils.data.Dataset) -> np.ndarray | None:
    """Agents per scene."""
    return _per_scene(dataset, lambda scenes: _diff_or_none(getattr(scenes, "scene_offsets", None)))


def _diff_or_none(offsets: Any) -> np.ndarray | None:
    return None if offsets is None else np.diff(np.asarray(offsets))


def _scene_sources(dataset: torch.utils.data.Dataset) -> np.ndarray | None:
    """The source (network or scene) id of each scene."""
    return _per_scene(dataset, lambda scenes: getattr(scenes, "source_id", None))


def _scene_weights(dataset: torch.utils.data.Dataset, weights: Mapping[str, float], where: str) -> np.ndarray:
    """Each scene's ``[train] source_weights`` entry (1 for a source it does not name)."""
    names = _per_scene(dataset, lambda scenes: np.asarray(scenes.sources)[scenes.source_id])
    if names is None:
        raise UserError(f"{where}: [train] source_weights: the training split names no sources")
    known = list(dict.fromkeys(names.tolist()))
    unknown = sorted(set(weights) - set(known))
    if unknown:
        raise UserError(
            f"{where}: [train] source_weights names {', '.join(unknown)} that the training split does not have "
            f"(its sources: {', '.join(known)})"
        )
    return np.array([weights.get(name, 1.0) for name in names.tolist()], dtype=np.float64)


def _make_loader(
    dataset: torch.utils.data.Dataset,
    collate: Any,
    batch_size: int,
    shuffle: bool,
    seed: int,
    dist: DistInfo,
    num_workers: int,
    bucket_pool_batches: int = 0,
    bucket_mix_sources: bool = False,
    weights: np.ndarray | None = None,
) -> tuple[torch.utils.data.DataLoader, Any]:
    generator = torch.Generator().manual_seed(seed)
    sizes = _scene_sizes(dataset) if shuffle and bucket_pool_batches > 0 else None
    if sizes is not None:
        from wagdat.data.sampling import SizeBucketBatchSampler

        groups = _scene_sources(dataset) if bucket_mix_sources else None
        batch_sampler = SizeBucketBatchSampler(
            sizes, batch_size, True, seed, bucket_pool_batches, dist.rank, dist.world_size, groups, weights
        )
        loader = torch.utils.data.DataLoader(
            dataset, batch_sampler=batch_sampler, collate_fn=collate, num_workers=num_workers, generator=generator
        )
        return loader, batch_sampler
    sampler = None
    if dist.enabled:
        sampler = torch.utils.data.distributed.DistributedSampler(
            dataset, num_replicas=dist.world_size, rank=dist.rank, shuffle=shuffle, seed=seed
        )
    loader = torch.utils.data.DataLoader(
        dataset,
        batch_size=batch_size,
        shuffle=shuffle and sampler is None,
        sampler=sampler,
        collate_fn=collate,
        num_workers=num_workers,
        generator=generator,
    )
    return loader, sampler


def _loss_terms_to_float(terms: Mapping[str, Tensor]) -> dict[str, float]:
    return {k: float(v.detach()) for k, v in terms.items() if isinstance(v, Tensor) and v.dim() == 0}


class _RunningMeans:
    def __init__(self) -> None:
        self.sums: dict[str, float] = {}
        self.count = 0

    def add(self, terms: Mapping[str, float]) -> None:
        for k, v in terms.items():
            self.sums[k] = self.sums.get(k, 0.0) + v
        self.count += 1

    def means(self) -> dict[str, float]:
        return {k: v / max(self.count, 1) for k, v in self.sums.items()}


def _has_prefix(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _warm_start(
    model: nn.Module,
    payload: dict[str, Any],
    source: str,
    name: str,
    log: bool,
    fresh: tuple[str, ...] = (),
    where: str = "config",
) -> None:
    """Copy the parameters of ``payload`` whose names and shapes match ``model``'s, but those under a ``fresh``
    prefix (``[train] init_fresh``, each of which must name a parameter of the model); then let the model copy
    loaded parts into the parts the checkpoint lacks (its ``warm_start_copies``, when it has one); log the ones
    left fresh."""
    if payload["predictor"] != name:
        raise UserError(f"{source}: holds a {payload['predictor']!r} model, config asks for {name!r}")
    own = model.state_dict()
    unmatched = [p for p in fresh if not any(_has_prefix(k, (p,)) for k in own)]
    if unmatched:
        raise UserError(f"{where}: [train] init_fresh {unmatched} matches no parameter of the model")
    shared = {
        k: v
        for k, v in payload["state_dict"].items()
        if k in own and own[k].shape == v.shape and not _has_prefix(k, fresh)
    }
    if not shared:
        raise UserError(f"{source}: shares no parameter (name and shape) with the configured model")
    model.load_state_dict(shared, strict=False)
    warm_copies = getattr(model, "warm_start_copies", None)  # parts that start as copies of loaded ones
    kept_fresh = {k for k in own if _has_prefix(k, fresh)}  # init_fresh: not to be filled either
    copies = warm_copies(set(shared) | kept_fresh) if callable(warm_copies) else []
    if log:
        left = sorted(k for k in own if k not in shared and k not in copies)
        logger.info(
            "initialised from %s: %d tensors copied, %d filled from the model's own loaded parts, %d fresh %s",
            source, len(shared), len(copies), len(left), left,
        )  # fmt: skip
        unused = sorted(k for k in payload["state_dict"] if k not in shared and not _has_prefix(k, fresh))
        if unused:  # e.g. a part the checkpoint has and the config leaves off: the new run will not have it
            logger.warning("%s: %d of its tensors not used by the configured model: %s", source, len(unused), unused)


def _trainable_parameters(model: nn.Module, prefixes: tuple[str, ...], where: str, log: bool) -> list[nn.Parameter]:
    """The parameters ``[train] train_only`` selects (all when empty); the others get ``requires_grad=False``."""
    if not prefixes:
        return list(model.parameters())
    named = dict(model.named_parameters())
    chosen = {n for n in named if _has_prefix(n, prefixes)}
    unmatched = [p for p in prefixes if not any(_has_prefix(n, (p,)) for n in named)]
    if unmatched:
        parts = sorted({n.split(".")[0] for n in named})
        raise UserError(
            f"{where}: [train] train_only {unmatched} matches no parameter of the model (its parts: {', '.join(parts)})"
        )
    for name, param in named.items():
        param.requires_grad_(name in chosen)
    if log:
        logger.info("training only %s: %d of %d tensors", list(prefixes), len(chosen), len(named))
    return [named[n] for n in sorted(chosen)]


def _param_groups(
    model: nn.Module, trained: list[nn.Parameter], scales: dict[str, float], where: str, log: bool
) -> list[dict[str, Any]]:
    """The optimizer's parameter groups: ``trained`` split by ``[train] lr_scales`` (the longest matching prefix
    wins), each group with its ``lr_scale`` and ``param_names``; one group with scale 1 when no scale is given."""
    if not scales:
        return [{"params": trained, "lr_scale": 1.0}]
    trained_ids = {id(p) for p in trained}
    names = [n for n, p in model.named_parameters() if id(p) in trained_ids]
    unmatched = [k for k in scales if not any(_has_prefix(n, (k,)) for n in names)]
    if unmatched:
        raise UserError(f"{where}: [train] lr_scales {unmatched} matches no trained parameter (see train_only)")
    named = dict(model.named_parameters())
    by_scale: dict[float, list[str]] = {}
    for name in names:
        matching = [k for k in scales if _has_prefix(name, (k,))]
        by_scale.setdefault(scales[max(matching, key=len)] if matching else 1.0, []).append(name)
    if log:
        counts = ", ".join(f"x{s:g}: {len(ns)} tensors" for s, ns in sorted(by_scale.items()))
        logger.info("learning-rate scales: %s", counts)
    # In the model's order of their first parameters (a new scale for the same parts keeps the groups as they were);
    # the names travel with the optimizer's state, so that --resume can tell whether its groups still fit.
    return [{"params": [named[n] for n in ns], "param_names": ns, "lr_scale": s} for s, ns in by_scale.items()]


def budget_cosine_lr(lr: float, final_factor: float, fraction: float) -> float:
    """The ``cosine_budget`` rate at ``fraction`` of the budget (clipped to [0, 1]): ``lr`` at 0,
    ``lr * final_factor`` at 1, along a half cosine."""
    f = min(max(fraction, 0.0), 1.0)
    return lr * (final_factor + (1.0 - final_factor) * 0.5 * (1.0 + math.cos(math.pi * f)))


def train(
    dataset_dir: str | os.PathLike,
    config: TrainConfig | None,
    out_dir: str | os.PathLike,
    *,
    resume: bool = False,
    epochs: int | None = None,
    seed: int | None = None,
    threads: int | None = None,
    max_train_minutes: float | None = None,
    device: str = "auto",
    config_source: str | None = None,
    init_from: str | os.PathLike | None = None,
) -> TrainResult:
    """Train the model of ``config`` on ``dataset_dir`` and write checkpoints and history into ``out_dir``.

    Args:
        dataset_dir: a dataset directory (``wagdat.data``'s layout).
        config: the training config; ``None`` only with ``resume`` (the stored one is used).
        out_dir: where ``best.pt``, ``last.pt``, ``train_state.pt``, ``history.json``, ``loss.png`` go.
        resume: continue from ``out_dir/last.pt`` and ``out_dir/train_state.pt``; ``epochs`` is the total.
        epochs, seed, threads, max_train_minutes: override the config's ``[train]`` values (the budget counts
            over every ``resume``: raise it to continue a run that its budget stopped).
        device: ``auto`` (GPU if present), ``cpu`` or ``cuda``.
        config_source: the config file's path, recorded in the checkpoints' meta.
        init_from: a checkpoint of the same model to start from (a new run, not ``resume``): every parameter
            whose name and shape match is copied, the others (a head the new config changed) keep their fresh
            initialisation; the optimizer, epochs and history start anew.

    Returns:
        The trained model (this rank's replica), the history, the best validation figures.

    Raises:
        UserError: a missing or empty dataset, a bad config, an unknown model, nothing to resume from, an
            ``init_from`` checkpoint of another model or sharing no parameter.
    """
    out_dir = Path(out_dir)
    if resume and init_from is not None:
        raise UserError("--init-from starts a new run; --resume continues one: give one of them")
    init_payload = read_checkpoint(init_from)[0] if init_from is not None else None
    if init_payload is not None:
        check_finite(init_from, init_payload["state_dict"])  # else the first step fails on a NaN loss
    dist = dist_from_env()
    resume_state: dict[str, Any] | None = None
    last_payload: dict[str, Any] | None = None
    if resume:
        resume_state = _load_train_state(out_dir / STATE_FILE)
        last_payload, _ = read_checkpoint(out_dir / LAST_FILE)
        if config is None:
            config = TrainConfig.from_dict(resume_state["config"], source=str(out_dir / STATE_FILE))
    if config is None:
        raise UserError("--config is required (unless --resume continues a run)")
    config = config.replace_train(epochs=epochs, seed=seed, threads=threads, max_train_minutes=max_train_minutes)
    settings = config.train
    cls = model_class(config.model.name)  # UserError for an unknown name, before any heavy work
    writable_folder(out_dir, "--out")  # before an epoch of training, not after

    data = open_dataset(dataset_dir)
    train_split = data.split("train")
    val_split = data.split("val")

    dev = resolve_device(device, dist)
    torch.set_num_threads(max(1, settings.threads // (dist.local_world_size if dev.type == "cpu" else 1)))
    own_process_group = dist.enabled and not torch.distributed.is_initialized()
    if own_process_group:
        backend = "nccl" if dev.type == "cuda" else "gloo"
        if dev.type == "cuda":
            torch.cuda.set_device(dev)
        torch.distributed.init_process_group(backend=backend)
    _seed_everything(settings.seed)

    extra = {
        "dt": data.dt,
        "history_steps": data.history_steps,
        "horizon_steps": data.horizon_steps,
        "kind": data.kind,
        "context_maps": maps_state(data.maps),
        "patch_spec": {
            "size": config.data.patch_size,
            "resolution": config.data.patch_resolution,
            "forward_offset": config.data.patch_forward_offset,
        },
        "patch_size": config.data.patch_size,
    }
    where = config_source or "config"
    try:
        model = cls.from_config(dict(config.model.options), extra)
    except UserError as exc:
        raise UserError(f"{where}: [model] {exc}") from None
    except (TypeError, ValueError, KeyError) as exc:
        raise UserError(f"{where}: [model] options rejected by {config.model.name!r}: {exc}") from None
    if resume and last_payload is not None:
        if last_payload["predictor"] != config.model.name:
            raise UserError(
                f"{out_dir / LAST_FILE}: holds a {last_payload['predictor']!r} model, config asks for "
                f"{config.model.name!r}"
            )
        model.load_state_dict(last_payload["state_dict"])
    if init_payload is not None:
        _warm_start(model, init_payload, str(init_from), config.model.name, dist.is_main, settings.init_fresh, where)
    model.to(dev)
    model.train()

    use_context = {"on": True, "off": False}.get(config.data.context, bool(getattr(model.info, "uses_context", False)))
    collate_gen = torch.Generator().manual_seed(settings.seed + 104729 * (dist.rank + 1))
    train_collate = make_collator(data.maps, config.data, use_context, settings.context_dropout, collate_gen)
    val_collate = make_collator(data.maps, config.data, use_context)
    train_ds = make_torch_dataset(train_split)
    val_ds = make_torch_dataset(val_split)
    train_idx = _subset_indices(len(train_ds), settings.max_train_scenes, settings.seed)
    val_idx = _subset_indices(len(val_ds), settings.val_max_scenes, settings.seed + 1)
    train_ds = torch.utils.data.Subset(train_ds, train_idx) if len(train_idx) < len(train_ds) else train_ds
    val_ds = torch.utils.data.Subset(val_ds, val_idx) if len(val_idx) < len(val_ds) else val_ds

    train_loader, train_sampler = _make_loader(
        train_ds,
        train_collate,
        settings.batch_size,
        True,
        settings.seed,
        dist,
        settings.num_workers,
        settings.bucket_pool_batches,
        settings.bucket_mix_sources,
        _scene_weights(train_ds, settings.source_weights, where) if settings.source_weights else None,
    )
    val_loader, _ = _make_loader(val_ds, val_collate, settings.batch_size, False, settings.seed, dist, 0)

    # Before DDP wraps the model: it registers gradient hooks for the parameters that require gradients.
    trained = _trainable_parameters(model, settings.train_only, where, dist.is_main)
    point_only = _point_parts_only(model, trained, where)
    nomap_only = _nomap_decoder_only(model, trained, settings, where)
    if point_only and dist.is_main:
        logger.info("only the single sample's parts learn: training on its term alone (no K-sample decode)")
    wrapped: nn.Module = _LossModule(model, point_only)
    if dist.enabled:
        wrapped = nn.parallel.DistributedDataParallel(
            wrapped,
            device_ids=[dev.index] if dev.type == "cuda" else None,
            # Variants leave some parameters unused on a step (the no-context embedding when every scene has a
            # map, the future encoder at test time): DDP must not wait for their gradients.
            find_unused_parameters=True,
            # The model's buffers are constants built at construction (the Context CNN's dense-layer indices,
            # 1.2 MB): broadcasting them from rank 0 before every forward pass would double the traffic.
            broadcast_buffers=False,
        )
    optimizer = torch.optim.Adam(
        _param_groups(model, trained, settings.lr_scales, where, dist.is_main),
        lr=settings.lr,
        weight_decay=settings.weight_decay,
    )
    group_scales = [float(group["lr_scale"]) for group in optimizer.param_groups]
    for group in optimizer.param_groups:
        group["lr"] = settings.lr * group["lr_scale"]

    history: list[dict[str, Any]] = []
    ade_key = f"minADE_{settings.val_k}"
    select_key = ade_key if settings.select == "min_ade" else "ADE_1"
    best: dict[str, Any] = {"epoch": 0, select_key: math.inf}
    start_epoch = 1
    bad_epochs = 0
    wall_before = 0.0
    if resume_state is not None:
        stored_groups = len(resume_state["optimizer"]["param_groups"])
        changed = "([train] lr_scales or train_only changed); start a new run with --init-from"
        if stored_groups != len(group_scales):
            raise UserError(
                f"{where}: --resume: the run's optimizer has {stored_groups} parameter group(s), the config gives "
                f"{len(group_scales)} {changed}"
            )
        stored_names = [g.get("param_names") for g in resume_state["optimizer"]["param_groups"]]
        names_now = [g.get("param_names") for g in optimizer.param_groups]
        if any(n is not None for n in stored_names + names_now) and stored_names != names_now:
            raise UserError(f"{where}: --resume: the run's optimizer groups other parameters than the config {changed}")
        try:
            optimizer.load_state_dict(resume_state["optimizer"])
        except ValueError as exc:  # the same number of groups, of other sizes
            raise UserError(f"{where}: --resume: the run's optimizer does not fit the config {changed}: {exc}") from exc
        # The config's learning rate wins over the stored one, so a resumed run can continue at a lower rate.
        for group, scale in zip(optimizer.param_groups, group_scales, strict=True):
            group["lr_scale"] = scale  # a run from before lr_scales stored none
            if group["lr"] != settings.lr * scale and dist.is_main and settings.lr_schedule == "constant":
                logger.info("resumed optimizer: learning rate %g -> %g (config)", group["lr"], settings.lr * scale)
            group["lr"] = settings.lr * scale
        history = list(resume_state["history"])
        best = dict(resume_state["best"])
        start_epoch = int(resume_state["epoch"]) + 1
        bad_epochs = int(resume_state["bad_epochs"])
        wall_before = float(resume_state["wall_time_s"])
        torch.set_rng_state(resume_state["rng_cpu"])
        if resume_state.get("stopped_because") == "early stopping":
            logger.info("resumed run had stopped early; continuing anyway up to epoch %d", settings.epochs)
            bad_epochs = 0

    budget_s = settings.max_train_minutes * 60.0
    run_start = time.perf_counter()
    stopped_because = "epochs done"
    epoch = start_epoch - 1
    trained_scenes = 0
    trained_agents = 0
    train_time = 0.0
    if dist.is_main:
        # out_dir is created by the first atomic write, so a run that fails before its first epoch leaves nothing.
        logger.info(
            "training %s on %s: %d train / %d val scenes, device %s, world size %d, epochs %d..%d",
            config.model.name,
            data.path,
            len(train_ds),
            len(val_ds),
            dev,
            dist.world_size,
            start_epoch,
            settings.epochs,
        )
    for epoch in range(start_epoch, settings.epochs + 1):
        if train_sampler is not None:
            train_sampler.set_epoch(epoch)
        train_loader.generator.manual_seed(settings.seed + epoch)
        running = _RunningMeans()
        epoch_start = time.perf_counter()
        out_of_time = False
        bar = tqdm(train_loader, desc=f"epoch {epoch}/{settings.epochs}", disable=not dist.is_main, leave=False)
        for batch in bar:
            batch = batch.to(dev)
            terms = wrapped(batch)
            loss = terms["loss"]
            if nomap_only and not loss.requires_grad:  # no scene of this batch lost its map: a step with zero
                # gradients (Adam's moments still move it), which every replica of a distributed run takes as well
                loss = loss + sum(p.sum() for p in trained) * 0.0
            if not loss.requires_grad:
                raise UserError(f"{where}: [train] train_only {list(settings.train_only)}: no loss term reaches them")
            if not torch.isfinite(loss):
                raise RuntimeError(f"non-finite training loss at epoch {epoch}: {_loss_terms_to_float(terms)}")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if settings.grad_clip > 0:
                nn.utils.clip_grad_norm_(model.parameters(), settings.grad_clip)
            if budget_s > 0:
                # One reduction per step: whether any process is out of time (this step is its last), and the
                # processes' mean clock, so that every process steps at the same scheduled rate.
                spent = time.perf_counter() - run_start + wall_before
                clock = torch.tensor([float(spent >= budget_s), spent], dtype=torch.float64)
                clock = _all_reduce_sum(clock.to(dev), dist).cpu()
                out_of_time = bool(clock[0] > 0)
                if settings.lr_schedule == "cosine_budget":
                    fraction = float(clock[1]) / dist.world_size / budget_s
                    rate = budget_cosine_lr(settings.lr, settings.lr_final_factor, fraction)
                    for group in optimizer.param_groups:
                        group["lr"] = rate * group["lr_scale"]
            optimizer.step()
            running.add(_loss_terms_to_float(terms))
            trained_scenes += batch.batch_size * dist.world_size
            trained_agents += int(batch.agent_mask.sum()) * dist.world_size
            bar.set_postfix({k: f"{v:.3g}" for k, v in running.means().items()})
            if out_of_time:
                break
        bar.close()
        train_time_epoch = time.perf_counter() - epoch_start
        train_time += train_time_epoch
        record: dict[str, Any] = {
            "epoch": epoch,
            "train": running.means(),
            "train_s": time.perf_counter() - epoch_start,
            "lr": float(optimizer.param_groups[0]["lr"] / optimizer.param_groups[0]["lr_scale"]),  # at the last step
        }
        last_epoch = epoch == settings.epochs or out_of_time
        improved = False
        if epoch % settings.val_every == 0 or last_epoch:
            val = validate(model, val_loader, settings.val_k, dev, dist, settings.seed)
            record["val"] = val
            if val[select_key] < best.get(select_key, math.inf):  # a resumed run may have changed `select`
                best = {"epoch": epoch, **val}
                bad_epochs = 0
                improved = True
            else:
                bad_epochs += 1
            if dist.is_main:
                logger.info(
                    "epoch %d: loss %.4g, lr %.3g, val %s %.3f m, minFDE_%d %.3f m, ADE_1 %.3f m%s",
                    epoch,
                    record["train"].get("loss", math.nan),
                    record["lr"],
                    ade_key,
                    val[ade_key],
                    settings.val_k,
                    val[f"minFDE_{settings.val_k}"],
                    val["ADE_1"],
                    " (best)" if improved else "",
                )
        history.append(record)
        wall = wall_before + time.perf_counter() - run_start
        if out_of_time:
            stopped_because = f"time budget of {settings.max_train_minutes} min"
        elif settings.patience and bad_epochs >= settings.patience:
            stopped_because = "early stopping"
        if dist.is_main:
            meta = {
                "dataset": str(data.path.resolve()),
                "config_file": config_source,
                "config": config.to_dict(),
                "epochs": epoch,
                "best": _jsonable(best),
                "last_val": record.get("val"),
                "wall_time_s": wall,
                "samples_per_s": trained_scenes / train_time if train_time > 0 else None,
                "agents_per_s": trained_agents / train_time if train_time > 0 else None,
                "world_size": dist.world_size,
                "device": str(dev),
            }
            save_model(out_dir / LAST_FILE, config.model.name, model, meta)
            if settings.keep_epochs:
                save_model(out_dir / f"epoch_{epoch:03d}.pt", config.model.name, model, meta)
            if improved or not (out_dir / BEST_FILE).exists():
                save_model(out_dir / BEST_FILE, config.model.name, model, meta)
            _save_train_state(
                out_dir / STATE_FILE,
                {
                    "version": TRAIN_STATE_VERSION,
                    "config": config.to_dict(),
                    "optimizer": optimizer.state_dict(),
                    "epoch": epoch,
                    "best": best,
                    "bad_epochs": bad_epochs,
                    "history": history,
                    "wall_time_s": wall,
                    "rng_cpu": torch.get_rng_state(),
                    "stopped_because": stopped_because,
                },
            )
            _write_history(out_dir, history, best, settings.val_k)
        if stopped_because != "epochs done":
            break
    if dist.is_main:
        logger.info("finished after epoch %d (%s); best %s", epoch, stopped_because, _jsonable(best))
    if own_process_group:
        # Every rank past its last collective before any tears the group down: rank 0 still writes the history and
        # its plot while the others are done, and a peer destroying its gloo pair meanwhile aborted a rank at exit
        # ("terminate called without an active exception", seen once in CI).
        torch.distributed.barrier()
        torch.distributed.destroy_process_group()
    return TrainResult(model, history, best, epoch, stopped_because, out_dir)


def _jsonable(values: Mapping[str, Any]) -> dict[str, Any]:
    return dict(_finite_or_none(dict(values)))


def _write_history(out_dir: Path, history: list[dict[str, Any]], best: Mapping[str, Any], k: int) -> None:
    from wagdat.plots import plot_training_history

    clean = _finite_or_none(history)
    atomic_write_json(out_dir / HISTORY_FILE, {"epochs": clean, "best": _jsonable(best), "val_k": k})
    plot_training_history(clean, out_dir / LOSS_PLOT_FILE, k=k)


def _finite_or_none(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> None:
    """``python -m wagdat.train ...`` (what ``torchrun`` starts): the ``wagdat train`` command."""
    from wagdat.cli import main as cli_main

    cli_main(argv if argv is not None else sys.argv[1:], command="train", prog_name="python -m wagdat.train")


if __name__ == "__main__":
    main()
