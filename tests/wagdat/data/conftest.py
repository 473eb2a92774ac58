"""A small literal ``Tracks`` factory for the data tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from wagdat.data.tracks import Tracks
from wagdat.layout import AgentKind


def tracks_from_rows(
    rows: list[tuple[str, int, float, float, float, float]], dt: float = 0.5, source: str = "net", seed: int = 0
) -> Tracks:
    """rows: (agent name, frame, x, y, heading, speed); agents indexed in order of first appearance."""
    names = list(dict.fromkeys(r[0] for r in rows))
    pos = {n: i for i, n in enumerate(names)}
    rows = sorted(rows, key=lambda r: (pos[r[0]], r[1]))
    a = len(names)
    return Tracks(
        frame=np.array([r[1] for r in rows], np.int64),
        agent=np.array([pos[r[0]] for r in rows], np.int64),
        x=np.array([r[2] for r in rows], np.float64),
        y=np.array([r[3] for r in rows], np.float64),
        heading=np.array([r[4] for r in rows], np.float64),
        speed=np.array([r[5] for r in rows], np.float64),
        lane=np.full(len(rows), -1, np.int32),
        agent_name=np.array(names),
        kind=np.full(a, int(AgentKind.VEHICLE), np.int8),
        length=np.full(a, 4.5),
        width=np.full(a, 1.8),
        vclass=np.array(["passenger"] * a),
        lane_names=np.zeros(0, dtype="<U1"),
        dt=dt,
        source=source,
        meta={"seed": seed},
    )


def random_tracks(
    num_agents: int = 40, num_frames: int = 400, dt: float = 0.5, source: str = "net", seed: int = 0
) -> Tracks:
    """Agents driving straight lines that enter and leave at random frames."""
    rng = np.random.default_rng(seed)
    rows = []
    for a in range(num_agents):
        start = int(rng.integers(0, num_frames - 5))
        stop = int(min(num_frames, start + rng.integers(5, 120)))
        x0, y0 = rng.uniform(0, 100, 2)
        h = float(rng.uniform(-np.pi, np.pi))
        v = float(rng.uniform(1, 10))
        for f in range(start, stop):
            d = v * dt * (f - start)
            rows.append((f"v{a:03d}", f, x0 + d * np.cos(h), y0 + d * np.sin(h), h, v))
    return tracks_from_rows(rows, dt=dt, source=source, seed=seed)


@pytest.fixture
def make_tracks() -> Callable[..., Tracks]:
    return tracks_from_rows
