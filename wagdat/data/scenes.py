"""Scene windows cut from ``Tracks``: the samples every model trains and is evaluated on.

A *scene* is one prediction time ``t0`` of one recording: every agent observed at ``t0`` with its history
``t0-T_h+1 .. t0`` and its future ``t0+1 .. t0+T_f`` on the recording's frame grid. Agents that appear late or
leave early have those steps masked (``False``) and zeroed. Agents observed at ``t0`` with fewer than
``min_history_steps`` observed history steps are excluded from the scene and counted (``excluded_agents``).

Agents in a scene are sorted by their name (then by their index in the recording), so a scene is deterministic.

**Agent cap.** A scene with more than ``max_agents`` agents is split into sub-scenes by recursive spatial
bisection (a k-d split at the median of the axis with the larger spread of the agents' ``t0`` positions) until
each part holds at most ``max_agents``; no agent is dropped. The number of extra sub-scenes this made is counted
(``split_scenes``). Agents on either side of a cut no longer see each other: that is the price of a cap, and the
count tells how often it was paid.

**Stored format** (``SceneSet.save`` / ``SceneSet.load``, ``.npz`` written atomically, ``SCENES_FORMAT_VERSION``).
Ragged: per-agent arrays are flat over all scenes, ``scene_offsets [S+1]`` delimits scene ``s`` as agents
``scene_offsets[s]:scene_offsets[s+1]``. With A agents in total:

- ``history`` [A, T_h, 4] float32 (``layout.STATE_FIELDS``), ``history_mask`` [A, T_h] bool;
- ``future`` [A, T_f, 4] float32, ``future_mask`` [A, T_f] bool;
- ``length``, ``width`` [A] float32 metres (NaN unknown), ``kind`` [A] int8 ``AgentKind``;
- ``agent_index`` [A] int64 (index into the recording's ``Tracks`` agents), ``agent_name`` [A] str;
- ``scene_offsets`` [S+1] int64, ``t0`` [S] int64 frame, ``source_id`` [S] int32 into ``sources`` (network or
  scene name), ``recording_id`` [S] int32 into ``recordings`` (a file id such as ``roundabout_seed3``),
  ``seed`` [S] int64 (-1 unknown);
- ``header``: JSON with ``format_version``, the ``WindowSpec``, ``sources``, ``recordings`` and ``stats``.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from wagdat.data.files import input_file, open_npz
from wagdat.data.tracks import Tracks
from wagdat.errors import UserError
from wagdat.io import atomic_savez
from wagdat.layout import STATE_DIM, X, Y

log = logging.getLogger(__name__)

SCENES_FORMAT_VERSION = 1

# Counters every SceneSet carries in ``stats`` (summed by ``SceneSet.concat``).
STAT_KEYS = ("candidate_t0", "scenes", "agents", "excluded_agents", "split_scenes")


@dataclass(frozen=True)
class WindowSpec:
    """How scenes are cut.

    Attributes:
        history_steps: T_h, observed steps including t0.
        future_steps: T_f, predicted steps after t0.
        dt: seconds between steps; must equal the recording's ``Tracks.dt``.
        stride_steps: steps between two consecutive t0 of one recording. 2 for vehicles (0.5 s steps: a scene
            per second; consecutive scenes overlap heavily anyway), 1 for pedestrians (the Social-GAN
            convention: a window starts at every frame).
        max_agents: the most agents in one scene; larger scenes are split spatially (module docstring).
        min_history_steps: agents observed at t0 with fewer observed history steps are excluded and counted.
            2 by default: heading and speed come from backward differences, so a single observed step carries
            no motion of its own (ETH/UCY copies the next row's values into a track's first row).
    """

    history_steps: int
    future_steps: int
    dt: float
    stride_steps: int = 2
    max_agents: int = 64
    min_history_steps: int = 2

    def __post_init__(self) -> None:
        if self.history_steps < 1:
            raise ValueError(f"history_steps must be >= 1, got {self.history_steps}")
        if self.future_steps < 1:
            raise ValueError(f"future_steps must be >= 1, got {self.future_steps}")
        if not self.dt > 0:
            raise ValueError(f"dt must be positive seconds, got {self.dt}")
        if self.stride_steps < 1:
            raise ValueError(f"stride_steps must be >= 1, got {self.stride_steps}")
        if self.max_agents < 1:
            raise ValueError(f"max_agents must be >= 1, got {self.max_agents}")
        if not 1 <= self.min_history_steps <= self.history_steps:
            raise ValueError(f"min_history_steps must be in [1, {self.history_steps}], got {self.min_history_steps}")

    @property
    def window_steps(self) -> int:
        """Frames one window spans: T_h + T_f."""
        return self.history_steps + self.future_steps

    @classmethod
    def vehicles(cls) -> WindowSpec:
        """The paper's vehicle setting: 2 s observed, 5 s predicted at 0.5 s."""
        return cls(history_steps=4, future_steps=10, dt=0.5, stride_steps=2, max_agents=64)

    @classmethod
    def pedestrians(cls) -> WindowSpec:
        """ETH/UCY: 3.2 s observed, 4.8 s predicted at 0.4 s, a window at every frame."""
        return cls(history_steps=8, future_steps=12, dt=0.4, stride_steps=1, max_agents=128)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WindowSpec:
        return cls(**d)


@dataclass(frozen=True)
class SceneSet:
    """Ragged scenes (see the module docstring for every field's shape)."""

    history: np.ndarray
    history_mask: np.ndarray
    future: np.ndarray
    future_mask: np.ndarray
    length: np.ndarray
    width: np.ndarray
    kind: np.ndarray
    agent_index: np.ndarray
    agent_name: np.ndarray
    scene_offsets: np.ndarray
    t0: np.ndarray
    source_id: np.ndarray
    recording_id: np.ndarray
    seed: np.ndarray
    sources: tuple[str, ...]
    recordings: tuple[str, ...]
    spec: WindowSpec
    stats: dict[str, int] = field(default_factory=dict)

    AGENT_FIELDS = (
        "history",
        "history_mask",
        "future",
        "future_mask",
        "length",
        "width",
        "kind",
        "agent_index",
        "agent_name",
    )
    SCENE_FIELDS = ("t0", "source_id", "recording_id", "seed")

    def __post_init__(self) -> None:
        a = int(self.scene_offsets[-1]) if len(self.scene_offsets) else -1
        if len(self.scene_offsets) < 1 or self.scene_offsets[0] != 0 or np.any(np.diff(self.scene_offsets) < 0):
            raise ValueError("scene_offsets must start at 0 and not decrease")
        for name in self.AGENT_FIELDS:
            if len(getattr(self, name)) != a:
                raise ValueError(f"SceneSet.{name} has {len(getattr(self, name))} agents, expected {a}")
        s = len(self.scene_offsets) - 1
        for name in self.SCENE_FIELDS:
            if len(getattr(self, name)) != s:
                raise ValueError(f"SceneSet.{name} has {len(getattr(self, name))} scenes, expected {s}")
        t_h, t_f = self.spec.history_steps, self.spec.future_steps
        if self.history.shape[1:] != (t_h, STATE_DIM) or self.future.shape[1:] != (t_f, STATE_DIM):
            raise ValueError(
                f"history/future must be [A, {t_h}, {STATE_DIM}] / [A, {t_f}, {STATE_DIM}], got "
                f"{self.history.shape} / {self.future.shape}"
            )

    def __len__(self) -> int:
        return len(self.scene_offsets) - 1

    @property
    def num_agents(self) -> int:
        return int(self.scene_offsets[-1])

    @property
    def agents_per_scene(self) -> np.ndarray:
        """[S] int64."""
        return np.diff(self.scene_offsets)

    def source_of(self, i: int) -> str:
        return self.sources[int(self.source_id[i])]

    def recording_of(self, i: int) -> str:
        return self.recordings[int(self.recording_id[i])]

    def scene(self, i: int) -> dict[str, Any]:
        """Scene ``i`` as a dict of per-agent arrays (views, [n, ...]) plus ``t0``, ``source``, ``recording``."""
        if not 0 <= i < len(self):
            raise IndexError(f"scene {i} out of range ({len(self)} scenes)")
        lo, hi = int(self.scene_offsets[i]), int(self.scene_offsets[i + 1])
        out: dict[str, Any] = {name: getattr(self, name)[lo:hi] for name in self.AGENT_FIELDS}
        out.update(t0=int(self.t0[i]), source=self.source_of(i), recording=self.recording_of(i), seed=int(self.seed[i]))
        return out

    def subset(self, indices: Sequence[int] | np.ndarray) -> SceneSet:
        """The scenes ``indices`` (in that order); ``stats`` are kept as they were (they describe the cut)."""
        idx = np.asarray(indices, dtype=np.int64)
        counts = self.agents_per_scene[idx]
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        rows = (
            np.concatenate([np.arange(self.scene_offsets[i], self.scene_offsets[i + 1]) for i in idx])
            if len(idx)
            else np.zeros(0, np.int64)
        ).astype(np.int64)
        agent = {name: getattr(self, name)[rows] for name in self.AGENT_FIELDS}
        scene = {name: getattr(self, name)[idx] for name in self.SCENE_FIELDS}
        return SceneSet(
            **agent,
            **scene,
            scene_offsets=offsets,
            sources=self.sources,
            recordings=self.recordings,
            spec=self.spec,
            stats=dict(self.stats),
        )

    @classmethod
    def empty(cls, spec: WindowSpec) -> SceneSet:
        t_h, t_f = spec.history_steps, spec.future_steps
        return cls(
            history=np.zeros((0, t_h, STATE_DIM), np.float32),
            history_mask=np.zeros((0, t_h), bool),
            future=np.zeros((0, t_f, STATE_DIM), np.float32),
            future_mask=np.zeros((0, t_f), bool),
            length=np.zeros(0, np.float32),
            width=np.zeros(0, np.float32),
            kind=np.zeros(0, np.int8),
            agent_index=np.zeros(0, np.int64),
            agent_name=np.zeros(0, dtype="<U1"),
            scene_offsets=np.zeros(1, np.int64),
            t0=np.zeros(0, np.int64),
            source_id=np.zeros(0, np.int32),
            recording_id=np.zeros(0, np.int32),
            seed=np.zeros(0, np.int64),
            sources=(),
            recordings=(),
            spec=spec,
            stats=dict.fromkeys(STAT_KEYS, 0),
        )

    @classmethod
    def concat(cls, sets: Sequence[SceneSet], spec: WindowSpec | None = None) -> SceneSet:
        """Join scene sets cut with the same spec; source and recording names are merged, stats summed."""
        if not sets:
            if spec is None:
                raise ValueError("concat of no scene sets needs a spec")
            return cls.empty(spec)
        spec = spec or sets[0].spec
        for s in sets:
            if s.spec != spec:
                raise ValueError(f"cannot concat scene sets cut with different specs: {s.spec} vs {spec}")
        sources = tuple(dict.fromkeys(n for s in sets for n in s.sources))
        recordings = tuple(dict.fromkeys(n for s in sets for n in s.recordings))
        src_pos = {n: i for i, n in enumerate(sources)}
        rec_pos = {n: i for i, n in enumerate(recordings)}
        agent = {}
        for name in cls.AGENT_FIELDS:
            parts = [getattr(s, name) for s in sets]
            agent[name] = np.concatenate(parts) if name != "agent_name" else np.concatenate(parts).astype(str)
        offsets = [np.zeros(1, np.int64)]
        base = 0
        for s in sets:
            offsets.append(s.scene_offsets[1:] + base)
            base += s.num_agents
        src = [np.array([src_pos[n] for n in s.sources], np.int32)[s.source_id] for s in sets if len(s)]
        rec = [np.array([rec_pos[n] for n in s.recordings], np.int32)[s.recording_id] for s in sets if len(s)]
        stats = {k: sum(int(s.stats.get(k, 0)) for s in sets) for k in STAT_KEYS}
        return cls(
            **agent,
            scene_offsets=np.concatenate(offsets).astype(np.int64),
            t0=np.concatenate([s.t0 for s in sets]).astype(np.int64),
            source_id=np.concatenate(src).astype(np.int32) if src else np.zeros(0, np.int32),
            recording_id=np.concatenate(rec).astype(np.int32) if rec else np.zeros(0, np.int32),
            seed=np.concatenate([s.seed for s in sets]).astype(np.int64),
            sources=sources,
            recordings=recordings,
            spec=spec,
            stats=stats,
        )

    def summary(self) -> dict[str, Any]:
        """Counts for ``meta.json``: scenes, agents, agents per scene mean/max, excluded and split counts."""
        per = self.agents_per_scene
        return {
            "scenes": len(self),
            "agents": self.num_agents,
            "agents_per_scene_mean": round(float(per.mean()), 3) if len(per) else 0.0,
            "agents_per_scene_max": int(per.max()) if len(per) else 0,
            "excluded_agents": int(self.stats.get("excluded_agents", 0)),
            "split_scenes": int(self.stats.get("split_scenes", 0)),
        }

    def save(self, path: str | os.PathLike) -> None:
        """Write the set to ``path`` (.npz) atomically."""
        arrays = {name: getattr(self, name) for name in self.AGENT_FIELDS + self.SCENE_FIELDS}
        arrays["agent_name"] = np.asarray(self.agent_name).astype(str)
        arrays["scene_offsets"] = self.scene_offsets
        header = {
            "format_version": SCENES_FORMAT_VERSION,
            "spec": self.spec.to_dict(),
            "sources": list(self.sources),
            "recordings": list(self.recordings),
            "stats": {k: int(v) for k, v in self.stats.items()},
        }
        arrays["header"] = np.array(json.dumps(header))
        atomic_savez(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> SceneSet:
        """Read a set written by ``save``; a ``UserError`` names the file when it is missing or malformed."""
        path = input_file(path, "scene file")
        try:
            with open_npz(path) as z:
                header = json.loads(str(z["header"]))
                if header.get("format_version") != SCENES_FORMAT_VERSION:
                    raise UserError(
                        f"{path}: scenes format version {header.get('format_version')}, "
                        f"expected {SCENES_FORMAT_VERSION}"
                    )
                arrays = {name: z[name] for name in cls.AGENT_FIELDS + cls.SCENE_FIELDS + ("scene_offsets",)}
            return cls(
                **arrays,
                sources=tuple(header["sources"]),
                recordings=tuple(header["recordings"]),
                spec=WindowSpec.from_dict(header["spec"]),
                stats=dict(header.get("stats", {})),
            )
        except UserError:
            raise
        except (OSError, KeyError, ValueError, TypeError, json.JSONDecodeError) as exc:
            raise UserError(f"{path}: not a wagdat scenes file ({type(exc).__name__}: {exc})") from exc


def normalize_frames(frames: tuple[int, int] | Iterable[tuple[int, int]] | None) -> list[tuple[int, int]] | None:
    """``frames`` as a list of half-open ``(start, stop)`` ranges (or ``None``: the whole recording)."""
    if frames is None:
        return None
    if isinstance(frames, tuple) and len(frames) == 2 and all(isinstance(v, int | np.integer) for v in frames):
        frames = [frames]  # type: ignore[list-item]
    out = [(int(a), int(b)) for a, b in frames]  # type: ignore[misc]
    for a, b in out:
        if b < a:
            raise ValueError(f"frame range ({a}, {b}) ends before it starts")
    return out


def window_t0s(start: int, stop: int, spec: WindowSpec) -> np.ndarray:
    """[K] the t0 frames whose whole window ``t0-T_h+1 .. t0+T_f`` lies in ``[start, stop)``, every stride."""
    first = start + spec.history_steps - 1
    last = stop - 1 - spec.future_steps
    if last < first:
        return np.zeros(0, np.int64)
    return np.arange(first, last + 1, spec.stride_steps, dtype=np.int64)


def extract_scenes(
    tracks: Tracks,
    spec: WindowSpec,
    frames: tuple[int, int] | Iterable[tuple[int, int]] | None = None,
    recording: str | None = None,
) -> SceneSet:
    """Cut every scene of one recording.

    Args:
        tracks: one recording (rows sorted by agent, frame as ``Tracks`` promises; re-sorted if not).
        spec: the window spec; ``spec.dt`` must match ``tracks.dt``.
        frames: ``None`` (the whole recording) or one or several half-open ``(start, stop)`` frame ranges
            (the time blocks of a split): a window is cut only when all its frames, history and future, lie
            inside one range, and only rows inside that range are read.
        recording: the file id stored with each scene; default ``tracks.meta["recording"]`` or
            ``<source>_seed<seed>`` or ``source``.

    Returns:
        The scenes, in order of range then t0, agents sorted by name; ``stats`` counts candidate t0s, scenes,
        agents, excluded agents (observed at t0 with fewer than ``min_history_steps`` history steps) and extra
        sub-scenes made by the agent cap.
    """
    if abs(tracks.dt - spec.dt) > 1e-9:
        raise UserError(f"recording {tracks.source!r} has dt {tracks.dt} s but the window spec wants {spec.dt} s")
    seed = tracks.meta.get("seed", -1)
    seed = int(seed) if isinstance(seed, int | np.integer) else -1
    if recording is None:
        recording = str(tracks.meta.get("recording") or (f"{tracks.source}_seed{seed}" if seed >= 0 else tracks.source))
    stats = dict.fromkeys(STAT_KEYS, 0)
    t_h, t_f = spec.history_steps, spec.future_steps
    empty = replace(SceneSet.empty(spec), sources=(tracks.source,), recordings=(recording,), stats=stats)
    if tracks.num_rows == 0:
        return empty

    frame = tracks.frame.astype(np.int64)
    agent = tracks.agent.astype(np.int64)
    f_min, f_max = int(frame.min()), int(frame.max())
    span = f_max - f_min + 1 + t_h + t_f  # room for window frames outside the recording
    # One sortable key per row: lookups of (agent, frame) become one searchsorted.
    key = agent * span + (frame - f_min + t_h)
    order = np.argsort(key, kind="stable")
    key_sorted = key[order]

    ranges = normalize_frames(frames) or [(f_min, f_max + 1)]
    t0_all = np.concatenate([window_t0s(a, b, spec) for a, b in ranges]) if ranges else np.zeros(0, np.int64)
    block_lo = np.concatenate([np.full(len(window_t0s(a, b, spec)), a, np.int64) for a, b in ranges])
    block_hi = np.concatenate([np.full(len(window_t0s(a, b, spec)), b, np.int64) for a, b in ranges])
    stats["candidate_t0"] = len(t0_all)
    if len(t0_all) == 0:
        return empty

    # Rows at a candidate t0 -> (scene candidate, agent) pairs. A t0 may repeat across ranges only if ranges
    # overlap; treat each occurrence as its own candidate.
    rows_by_frame = np.argsort(frame, kind="stable")
    frame_sorted = frame[rows_by_frame]
    lo = np.searchsorted(frame_sorted, t0_all, side="left")
    hi = np.searchsorted(frame_sorted, t0_all, side="right")
    counts = hi - lo
    cand = np.repeat(np.arange(len(t0_all)), counts)
    pair_rows = rows_by_frame[np.concatenate([np.arange(a, b) for a, b in zip(lo, hi, strict=True)])]
    pair_agent = agent[pair_rows]
    pair_t0 = t0_all[cand]

    # Window frames of every pair: [P, T_h + T_f].
    offsets = np.arange(-t_h + 1, t_f + 1, dtype=np.int64)
    win_frames = pair_t0[:, None] + offsets[None, :]
    in_block = (win_frames >= block_lo[cand][:, None]) & (win_frames < block_hi[cand][:, None])
    win_keys = pair_agent[:, None] * span + (win_frames - f_min + t_h)
    pos = np.searchsorted(key_sorted, win_keys)
    pos_c = np.minimum(pos, len(key_sorted) - 1)
    found = (key_sorted[pos_c] == win_keys) & in_block
    src_rows = order[pos_c]  # [P, T]

    states = np.stack([tracks.x, tracks.y, tracks.heading, tracks.speed], axis=-1).astype(np.float32)
    win = np.where(found[..., None], states[src_rows], np.float32(0.0))  # [P, T, 4]

    hist_mask = found[:, :t_h]
    keep = hist_mask.sum(axis=1) >= spec.min_history_steps
    stats["excluded_agents"] = int((~keep).sum())

    # Deterministic order: candidate, then agent name, then agent index.
    name_rank = np.empty(tracks.num_agents, np.int64)
    name_rank[np.lexsort((np.arange(tracks.num_agents), tracks.agent_name.astype(str)))] = np.arange(tracks.num_agents)
    idx = np.nonzero(keep)[0]
    idx = idx[np.lexsort((name_rank[pair_agent[idx]], cand[idx]))]

    cand_k, agent_k = cand[idx], pair_agent[idx]
    win_k, found_k = win[idx], found[idx]
    # Scenes: runs of equal candidate; split those above the cap.
    bounds = np.flatnonzero(np.diff(cand_k)) + 1
    starts = np.concatenate([[0], bounds]) if len(idx) else np.zeros(0, np.int64)
    stops = np.concatenate([bounds, [len(idx)]]) if len(idx) else np.zeros(0, np.int64)
    pieces: list[np.ndarray] = []
    piece_cand: list[int] = []
    for a, b in zip(starts, stops, strict=True):
        members = np.arange(a, b)
        if b - a > spec.max_agents:
            parts = _spatial_split(win_k[members, t_h - 1, X : Y + 1], spec.max_agents)
            stats["split_scenes"] += len(parts) - 1
            pieces.extend(members[p] for p in parts)
            piece_cand.extend([int(cand_k[a])] * len(parts))
        else:
            pieces.append(members)
            piece_cand.append(int(cand_k[a]))

    sel = np.concatenate(pieces) if pieces else np.zeros(0, np.int64)
    scene_offsets = np.concatenate([[0], np.cumsum([len(p) for p in pieces])]).astype(np.int64)
    ag = agent_k[sel]
    stats["scenes"] = len(pieces)
    stats["agents"] = len(sel)
    out = SceneSet(
        history=np.ascontiguousarray(win_k[sel, :t_h]),
        history_mask=np.ascontiguousarray(found_k[sel, :t_h]),
        future=np.ascontiguousarray(win_k[sel, t_h:]),
        future_mask=np.ascontiguousarray(found_k[sel, t_h:]),
        length=tracks.length[ag].astype(np.float32),
        width=tracks.width[ag].astype(np.float32),
        kind=tracks.kind[ag].astype(np.int8),
        agent_index=ag.astype(np.int64),
        agent_name=tracks.agent_name[ag].astype(str),
        scene_offsets=scene_offsets,
        t0=t0_all[np.array(piece_cand, np.int64)] if piece_cand else np.zeros(0, np.int64),
        source_id=np.zeros(len(pieces), np.int32),
        recording_id=np.zeros(len(pieces), np.int32),
        seed=np.full(len(pieces), seed, np.int64),
        sources=(tracks.source,),
        recordings=(recording,),
        spec=spec,
        stats=stats,
    )
    return out


def _spatial_split(xy: np.ndarray, cap: int) -> list[np.ndarray]:
    """Recursive median bisection of points ``xy`` [n, 2] into index groups of at most ``cap``, in input order."""
    groups: list[np.ndarray] = []
    stack = [np.arange(len(xy))]
    while stack:
        g = stack.pop()
        if len(g) <= cap:
            groups.append(np.sort(g))
            continue
        pts = xy[g]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        order = g[np.lexsort((g, pts[:, axis]))]  # ties broken by position in the (name-sorted) scene
        half = len(order) // 2
        stack.append(order[half:])
        stack.append(order[:half])
    groups.sort(key=lambda g: int(g[0]))
    return groups
