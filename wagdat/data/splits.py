"""Train/val/test splits without leakage.

Two modes (``SplitSpec.mode``):

- ``"blocks"`` (default): each recording's frames are cut into consecutive time blocks of ``block_s`` seconds,
  starting at the recording's first frame; block ``k`` goes to ``pattern[k % len(pattern)]`` (default 7 train,
  1 val, 2 test: 70/10/20). ``extract_scenes`` then cuts a window only when all its frames, history and future,
  lie inside one block, so windows that would straddle two blocks are dropped and no frame of one split's
  windows appears in another split's windows.
- ``"seeds"``: whole recordings go to one split, by seed (``Tracks.meta["seed"]``): the sorted distinct seeds are
  dealt in order to test, val, then train, with ``round(0.2 n)`` test and ``round(0.1 n)`` val seeds (at least
  one each); fewer than three seeds are an error. Scenarios sharing a seed go to the same split.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from wagdat.data.scenes import WindowSpec
from wagdat.data.tracks import Tracks
from wagdat.errors import UserError

SPLITS = ("train", "val", "test")
DEFAULT_PATTERN = ("train",) * 7 + ("val",) + ("test",) * 2


@dataclass(frozen=True)
class SplitSpec:
    """How recordings are split.

    Attributes:
        mode: ``"blocks"`` (time blocks inside each recording) or ``"seeds"`` (whole recordings by seed).
        block_s: block length in seconds (``"blocks"`` only); at least one window long.
        pattern: the split of each block in turn, repeating (``"blocks"`` only).
    """

    mode: str = "blocks"
    block_s: float = 60.0
    pattern: tuple[str, ...] = DEFAULT_PATTERN

    def __post_init__(self) -> None:
        if self.mode not in ("blocks", "seeds"):
            raise ValueError(f"split mode must be 'blocks' or 'seeds', got {self.mode!r}")
        if not self.block_s > 0:
            raise ValueError(f"block_s must be positive seconds, got {self.block_s}")
        if not self.pattern or any(p not in SPLITS for p in self.pattern):
            raise ValueError(f"pattern must be a non-empty sequence of {SPLITS}, got {self.pattern}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["pattern"] = list(self.pattern)
        return d


def block_ranges(tracks: Tracks, spec: WindowSpec, split: SplitSpec) -> dict[str, list[tuple[int, int]]]:
    """Half-open frame ranges ``(start, stop)`` of each split's blocks in one recording (``"blocks"`` mode)."""
    out: dict[str, list[tuple[int, int]]] = {s: [] for s in SPLITS}
    if tracks.num_rows == 0:
        return out
    block = int(round(split.block_s / tracks.dt))
    if block < spec.window_steps:
        raise UserError(
            f"split block of {split.block_s} s ({block} frames) is shorter than one window ({spec.window_steps} frames)"
        )
    f_min, f_max = int(tracks.frame.min()), int(tracks.frame.max())
    for k, start in enumerate(range(f_min, f_max + 1, block)):
        out[split.pattern[k % len(split.pattern)]].append((start, min(start + block, f_max + 1)))
    return out


def seed_assignment(tracks: Sequence[Tracks]) -> dict[int, str]:
    """Seed -> split for ``"seeds"`` mode (module docstring).

    Raises:
        UserError: fewer than three distinct seeds. Val and test would be empty, and a user would find out only
            when ``train`` (no validation scenes) or ``evaluate`` (no test scenes) fails, after the build and
            perhaps hours of recording; an error at the build says what to do instead.
    """
    seeds = sorted({int(t.meta.get("seed", -1)) for t in tracks})
    n = len(seeds)
    if n < 3:
        raise UserError(
            f"--split seeds: needs recordings of at least 3 seeds (whole seeds go to test, val and train), "
            f"got {n} ({', '.join(map(str, seeds)) or 'none'}); record more seeds or use --split blocks"
        )
    n_test = max(1, round(0.2 * n))
    n_val = max(1, round(0.1 * n))
    out = {}
    for i, s in enumerate(seeds):
        out[s] = "test" if i < n_test else "val" if i < n_test + n_val else "train"
    return out


def split_ranges(
    tracks: Sequence[Tracks], spec: WindowSpec, split: SplitSpec
) -> list[dict[str, list[tuple[int, int]]]]:
    """For each recording, the frame ranges of each split (``[]``: none of that split)."""
    if split.mode == "blocks":
        return [block_ranges(t, spec, split) for t in tracks]
    assign = seed_assignment(tracks)
    out = []
    for t in tracks:
        ranges: dict[str, list[tuple[int, int]]] = {s: [] for s in SPLITS}
        if t.num_rows:
            ranges[assign[int(t.meta.get("seed", -1))]].append((int(t.frame.min()), int(t.frame.max()) + 1))
        out.append(ranges)
    return out


def rows_in_ranges(frame: np.ndarray, ranges: Sequence[tuple[int, int]]) -> np.ndarray:
    """[M] bool: rows whose frame lies in one of the half-open ranges."""
    keep = np.zeros(len(frame), bool)
    for a, b in ranges:
        keep |= (frame >= a) & (frame < b)
    return keep
