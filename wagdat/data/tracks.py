"""Agent tracks on a regular time grid: what the SUMO recorder and the ETH/UCY loader produce.

A ``Tracks`` object is columnar. Per-row arrays have shape ``[M]`` (one row per agent and step) and are sorted by
``(agent, frame)``; per-agent arrays have shape ``[A]`` and are indexed by the row's ``agent`` column
(0..A-1). Time of a row is ``frame * dt`` seconds.

Stored as ``.npz`` (``save_tracks`` / ``load_tracks``) with ``format_version``; see the README's "Data formats".
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wagdat.data.files import input_file, open_npz
from wagdat.errors import UserError
from wagdat.io import atomic_savez

TRACKS_FORMAT_VERSION = 1


@dataclass(frozen=True)
class Tracks:
    """Columnar agent tracks.

    Attributes:
        frame: [M] int64 step index on the grid of ``dt``.
        agent: [M] int64 agent index into the per-agent arrays.
        x, y: [M] float64 centre position, metres.
        heading: [M] float64 radians counter-clockwise from +x, in (-pi, pi].
        speed: [M] float64 m/s.
        lane: [M] int32 index into ``lane_names`` (-1: unknown / not on a lane).
        agent_name: [A] str, the source's id (SUMO vehicle id, ETH/UCY pedestrian id).
        kind: [A] int8 ``AgentKind`` code.
        length, width: [A] float64 metres (NaN when unknown).
        vclass: [A] str, SUMO vehicle class or ``"pedestrian"``.
        lane_names: [L] str.
        dt: seconds between frames.
        source: the network or scene name (``roundabout``, ``eth``...).
        meta: free-form JSON-serialisable facts (seed, SUMO version, teleports...).
    """

    frame: np.ndarray
    agent: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    lane: np.ndarray
    agent_name: np.ndarray
    kind: np.ndarray
    length: np.ndarray
    width: np.ndarray
    vclass: np.ndarray
    lane_names: np.ndarray
    dt: float
    source: str
    meta: dict = field(default_factory=dict)

    ROW_FIELDS = ("frame", "agent", "x", "y", "heading", "speed", "lane")
    AGENT_FIELDS = ("agent_name", "kind", "length", "width", "vclass")

    def __post_init__(self) -> None:
        m = len(self.frame)
        for name in self.ROW_FIELDS:
            if len(getattr(self, name)) != m:
                raise ValueError(f"Tracks.{name} has {len(getattr(self, name))} rows, expected {m}")
        a = len(self.agent_name)
        for name in self.AGENT_FIELDS:
            if len(getattr(self, name)) != a:
                raise ValueError(f"Tracks.{name} has {len(getattr(self, name))} agents, expected {a}")
        if m and (self.agent.min() < 0 or self.agent.max() >= a):
            raise ValueError("Tracks.agent indexes outside the per-agent arrays")
        if self.dt <= 0:
            raise ValueError(f"Tracks.dt must be positive, got {self.dt}")

    @property
    def num_rows(self) -> int:
        return len(self.frame)

    @property
    def num_agents(self) -> int:
        return len(self.agent_name)


def save_tracks(tracks: Tracks, path: str | os.PathLike) -> None:
    """Write ``tracks`` to ``path`` (.npz) atomically: a temporary file in the same folder, then a rename."""
    path = Path(path)
    arrays = {name: getattr(tracks, name) for name in Tracks.ROW_FIELDS + Tracks.AGENT_FIELDS}
    arrays["lane_names"] = tracks.lane_names
    header = {
        "format_version": TRACKS_FORMAT_VERSION,
        "dt": tracks.dt,
        "source": tracks.source,
        "meta": tracks.meta,
    }
    arrays["header"] = np.array(json.dumps(header))
    atomic_savez(path, arrays)


def load_tracks(path: str | os.PathLike) -> Tracks:
    """Read a tracks file written by ``save_tracks``; a ``UserError`` names the file if it is not one."""
    path = input_file(path, "tracks file")
    try:
        with open_npz(path) as z:
            header = json.loads(str(z["header"]))
            if header.get("format_version") != TRACKS_FORMAT_VERSION:
                raise UserError(
                    f"{path}: tracks format version {header.get('format_version')}, expected {TRACKS_FORMAT_VERSION}"
                )
            fields = {name: z[name] for name in Tracks.ROW_FIELDS + Tracks.AGENT_FIELDS}
            lane_names = z["lane_names"]
    except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:  # ValueError: not an .npz (pickle guard)
        raise UserError(f"{path}: not a wagdat tracks file ({exc})") from exc
    return Tracks(
        **fields,
        lane_names=lane_names,
        dt=float(header["dt"]),
        source=str(header["source"]),
        meta=dict(header.get("meta", {})),
    )
