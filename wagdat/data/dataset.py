"""The torch ``Dataset`` over a stored split, the collate that makes ``SceneBatch``es, and context attachment.

A dataset folder (``wagdat.data.build``) holds ``train.npz``, ``val.npz``, ``test.npz`` (``SceneSet``),
``maps/<network>.npz`` (``ContextMap``) and ``meta.json``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from wagdat.data.batch import SceneBatch
from wagdat.data.context import ContextMap, PatchSpec, sample_patches
from wagdat.data.files import input_file
from wagdat.data.scenes import SceneSet
from wagdat.data.splits import SPLITS
from wagdat.errors import UserError
from wagdat.layout import HEADING, STATE_DIM, XY

META_NAME = "meta.json"
MAPS_DIR = "maps"
DATASET_FORMAT_VERSION = 1  # of the folder's layout and meta.json (wagdat.data.build); read_meta checks it


@dataclass(frozen=True)
class SceneSample:
    """One scene of ``n`` agents, as ``SceneDataset`` yields it (numpy arrays: cheap to send to workers).

    Attributes:
        history: [n, T_h, 4] float32; history_mask: [n, T_h] bool.
        future: [n, T_f, 4] float32; future_mask: [n, T_f] bool.
        length, width: [n] float32 metres (NaN unknown); kind: [n] int8.
        source: network / scene name (picks the context map); recording: file id; t0: frame; index: scene index.
    """

    history: np.ndarray
    history_mask: np.ndarray
    future: np.ndarray
    future_mask: np.ndarray
    length: np.ndarray
    width: np.ndarray
    kind: np.ndarray
    source: str
    recording: str
    t0: int
    index: int

    @property
    def num_agents(self) -> int:
        return len(self.history)


class SceneDataset(torch.utils.data.Dataset):
    """Scenes of one stored split.

    Args:
        scenes: a ``SceneSet``, or the path of a split file (``train.npz``...).
    """

    def __init__(self, scenes: SceneSet | str | os.PathLike) -> None:
        self.scenes = scenes if isinstance(scenes, SceneSet) else SceneSet.load(scenes)
        self.spec = self.scenes.spec

    def __len__(self) -> int:
        return len(self.scenes)

    def __getitem__(self, i: int) -> SceneSample:
        s = self.scenes
        if not -len(s) <= i < len(s):
            raise IndexError(f"scene {i} out of range ({len(s)} scenes)")
        i = i % len(s)
        lo, hi = int(s.scene_offsets[i]), int(s.scene_offsets[i + 1])
        return SceneSample(
            history=s.history[lo:hi].copy(),
            history_mask=s.history_mask[lo:hi].copy(),
            future=s.future[lo:hi].copy(),
            future_mask=s.future_mask[lo:hi].copy(),
            length=s.length[lo:hi].copy(),
            width=s.width[lo:hi].copy(),
            kind=s.kind[lo:hi].copy(),
            source=s.source_of(i),
            recording=s.recording_of(i),
            t0=int(s.t0[i]),
            index=i,
        )

    def __repr__(self) -> str:
        return f"SceneDataset(scenes={len(self)}, agents={self.scenes.num_agents}, sources={list(self.scenes.sources)})"


class Collator:
    """Turns a list of ``SceneSample`` into one padded ``SceneBatch`` (pass as a DataLoader's ``collate_fn``).

    The batch is padded to its largest scene (``agent_mask``); padding values are zero. With ``maps`` and
    ``patch_spec`` it adds ``context_history`` [B, N, T_h, 3, P, P] and ``context_future`` [B, N, T_f, 3, P, P]
    (patches at the observed and ground-truth future states, zero at masked steps) and ``context_valid`` [B]
    (``False`` when the scene's network has no map or the scene drew context dropout; its patches are zeros).
    Patches are sampled with one ``sample_patches`` call per network present in the batch.

    Args:
        maps: network name -> map, or ``None`` (no context: the three context fields stay ``None``).
        patch_spec: the patch geometry (required with ``maps``).
        context_dropout: probability that a scene's context is blanked (training regularisation).
        generator: the random generator of the dropout draws (``None``: torch's global one).
    """

    def __init__(
        self,
        maps: dict[str, ContextMap] | None = None,
        patch_spec: PatchSpec | None = None,
        context_dropout: float = 0.0,
        generator: torch.Generator | None = None,
    ) -> None:
        if not 0.0 <= context_dropout <= 1.0:
            raise ValueError(f"context_dropout must be in [0, 1], got {context_dropout}")
        if maps is not None and patch_spec is None:
            raise ValueError("context maps need a patch_spec")
        self.maps = maps
        self.patch_spec = patch_spec
        self.context_dropout = context_dropout
        self.generator = generator

    def __repr__(self) -> str:
        names = sorted(self.maps) if self.maps is not None else None
        return f"Collator(maps={names}, patch_spec={self.patch_spec}, context_dropout={self.context_dropout})"

    def __call__(self, samples: Sequence[SceneSample]) -> SceneBatch:
        if not samples:
            raise ValueError("cannot collate an empty list of scenes")
        b = len(samples)
        counts = np.array([s.num_agents for s in samples], np.int64)
        n = max(int(counts.max()), 1)
        t_h, t_f = samples[0].history.shape[1], samples[0].future.shape[1]
        b_idx = torch.from_numpy(np.repeat(np.arange(b), counts))  # [A]
        slot = torch.from_numpy(np.concatenate([np.arange(c) for c in counts]))  # [A]

        def flat(name: str) -> Tensor:
            return torch.from_numpy(np.concatenate([getattr(s, name) for s in samples]))

        def padded(values: Tensor, fill: float | bool = 0) -> Tensor:
            out = torch.full((b, n, *values.shape[1:]), fill, dtype=values.dtype)
            out[b_idx, slot] = values
            return out

        hist, hist_mask = flat("history"), flat("history_mask")  # [A, T_h, 4], [A, T_h]
        fut, fut_mask = flat("future"), flat("future_mask")
        agent_mask = padded(torch.ones(len(b_idx), dtype=torch.bool), False)
        batch = SceneBatch(
            history=padded(hist),
            history_mask=padded(hist_mask, False),
            agent_mask=agent_mask,
            length=padded(flat("length")),
            width=padded(flat("width")),
            kind=padded(flat("kind")),
            future=padded(fut),
            future_mask=padded(fut_mask, False),
        )
        if self.maps is None or self.patch_spec is None:
            return batch

        p = self.patch_spec.size
        keep = torch.ones(b, dtype=torch.bool)
        if self.context_dropout > 0:
            keep = torch.rand(b, generator=self.generator) >= self.context_dropout
        valid = torch.tensor([s.source in self.maps for s in samples]) & keep  # [B]
        ctx_h = torch.zeros(b, n, t_h, 3, p, p)
        ctx_f = torch.zeros(b, n, t_f, 3, p, p)
        agent_source = np.repeat(np.array([s.source for s in samples], dtype=object), counts)
        agent_valid = valid[b_idx].numpy()
        for name in sorted({s.source for s in samples} & set(self.maps)):
            sel = torch.from_numpy(np.flatnonzero((agent_source == name) & agent_valid))
            if len(sel) == 0:
                continue
            states = torch.cat([hist[sel], fut[sel]], dim=1)  # [a, T_h + T_f, 4]
            mask = torch.cat([hist_mask[sel], fut_mask[sel]], dim=1)  # [a, T_h + T_f]
            ai, ti = mask.nonzero(as_tuple=True)  # only observed steps are sampled; the rest stay zero
            obs = states[ai, ti]  # [k, 4]
            patches = sample_patches(self.maps[name], obs[:, XY], obs[:, HEADING], self.patch_spec)  # [k, 3, P, P]
            bi, si = b_idx[sel][ai], slot[sel][ai]
            past = ti < t_h
            ctx_h[bi[past], si[past], ti[past]] = patches[past]
            ctx_f[bi[~past], si[~past], ti[~past] - t_h] = patches[~past]
        return replace(batch, context_history=ctx_h, context_future=ctx_f, context_valid=valid)


def attach_context(
    batch: SceneBatch, maps: dict[str, ContextMap], networks: Sequence[str | None], spec: PatchSpec
) -> SceneBatch:
    """Add history context patches to a batch (the service's path: no future patches).

    Args:
        batch: the batch; its ``history`` [B, N, T_h, 4] and masks are read.
        maps: network name -> map.
        networks: [B] the network of each scene (``None`` or a name without a map: no context for it).
        spec: the patch geometry.

    Returns:
        The batch with ``context_history`` [B, N, T_h, 3, P, P] (zeros at masked steps, padding agents and scenes
        without a map) and ``context_valid`` [B]; ``context_future`` is ``None``.
    """
    b, n, t_h, d = batch.history.shape
    if d != STATE_DIM:
        raise ValueError(f"history must end in {STATE_DIM} state fields, got {d}")
    if len(networks) != b:
        raise ValueError(f"networks has {len(networks)} entries for a batch of {b} scenes")
    p = spec.size
    ctx = torch.zeros(b, n, t_h, 3, p, p, dtype=torch.float32, device=batch.history.device)
    mask = (batch.history_mask & batch.agent_mask[..., None]).cpu()  # [B, N, T_h]
    on_map = torch.tensor([net is not None and net in maps for net in networks], dtype=torch.bool)
    hist = batch.history.detach().to("cpu", torch.float32)
    for name in sorted({net for net in networks if net is not None and net in maps}):
        rows = torch.tensor([net == name for net in networks], dtype=torch.bool)  # [B]
        bi, ni, ti = (mask & rows[:, None, None]).nonzero(as_tuple=True)  # observed steps of this network's scenes
        obs = hist[bi, ni, ti]  # [k, 4]
        patches = sample_patches(maps[name], obs[:, XY], obs[:, HEADING], spec)  # [k, 3, P, P]
        ctx[bi.to(ctx.device), ni.to(ctx.device), ti.to(ctx.device)] = patches.to(ctx.device)
    valid = on_map
    return replace(batch, context_history=ctx, context_future=None, context_valid=valid.to(batch.history.device))


def read_meta(directory: str | os.PathLike) -> dict[str, Any]:
    """``DIR/meta.json`` of a dataset folder; a ``UserError`` when the folder or the file is missing or bad, or was
    written in another ``format_version`` than ``DATASET_FORMAT_VERSION``."""
    directory = Path(directory)
    if not directory.is_dir():
        raise UserError(f"{directory}: dataset folder not found")
    path = directory / META_NAME
    if path.is_dir():
        raise UserError(f"{path}: is a folder, expected a file")
    if not path.is_file():
        raise UserError(f"{path}: not found (not a dataset folder, or its build did not finish)")
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: malformed dataset metadata ({exc})") from exc
    if not isinstance(meta, dict):
        raise UserError(f"{path}: malformed dataset metadata (not a JSON object)")
    version = meta.get("format_version")
    if version != DATASET_FORMAT_VERSION:
        found = "has no format_version" if version is None else f"has format_version {version!r}"
        raise UserError(f"{path}: {found}, this wagdat reads dataset format {DATASET_FORMAT_VERSION} (rebuild it)")
    return meta


def load_maps(directory: str | os.PathLike, listed: Sequence[str] = ()) -> dict[str, ContextMap]:
    """Every ``DIR/maps/<network>.npz``, by the map's name.

    Args:
        directory: the dataset folder.
        listed: the networks ``meta.json`` says have a map; each one's file must be there (without it a model
            would be scored, or trained, without context and nothing would say so).

    Raises:
        UserError: a listed map's file is missing, or a map file is unreadable.
    """
    maps_dir = Path(directory) / MAPS_DIR
    for name in listed:
        input_file(maps_dir / f"{name}.npz", f"context map file (meta.json lists network {name!r})")
    maps = {}
    if maps_dir.is_dir():
        for path in sorted(maps_dir.glob("*.npz")):
            cmap = ContextMap.load(path)
            maps[cmap.name or path.stem] = cmap
    return maps


def load_dataset_dir(
    directory: str | os.PathLike, splits: Sequence[str] = SPLITS, require_scenes: Sequence[str] = ()
) -> tuple[dict[str, SceneSet], dict[str, ContextMap], dict[str, Any]]:
    """Load a dataset folder.

    Args:
        directory: the folder ``build_dataset`` or ``wagdat data eth-ucy`` wrote.
        splits: the splits to load (``train``, ``val``, ``test``).
        require_scenes: the loaded splits that must hold scenes. Only the splits a command uses should: ``evaluate
            --split test`` works on a dataset whose ``val`` is empty (``wagdat.train.DatasetBundle.split`` checks
            the split it hands out).

    Returns:
        ``(splits, maps, meta)``: split name -> ``SceneSet``, network -> ``ContextMap``, the parsed meta.json.

    Raises:
        UserError: the folder, meta.json, a split file or a listed map is missing or malformed, meta.json's
            format version is not ``DATASET_FORMAT_VERSION``, or a split of ``require_scenes`` has no scenes.
    """
    directory = Path(directory)
    meta = read_meta(directory)
    out = {}
    for name in (*splits, *require_scenes):
        if name not in SPLITS:
            raise UserError(f"unknown split {name!r} (expected one of: {', '.join(SPLITS)})")
    for name in dict.fromkeys((*splits, *require_scenes)):
        scenes = SceneSet.load(directory / f"{name}.npz")
        if name in require_scenes and len(scenes) == 0:
            raise UserError(f"{directory / f'{name}.npz'}: split {name!r} has no scenes")
        out[name] = scenes
    listed = meta.get("maps")
    return out, load_maps(directory, tuple(listed) if isinstance(listed, dict) else ()), meta
