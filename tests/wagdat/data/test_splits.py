from __future__ import annotations

import numpy as np
import pytest

from tests.wagdat.data.conftest import random_tracks
from wagdat.data.scenes import WindowSpec, extract_scenes
from wagdat.data.splits import SPLITS, SplitSpec, block_ranges, seed_assignment, split_ranges
from wagdat.errors import UserError


def _window_frames(scenes, spec: WindowSpec, history: bool = True, future: bool = True) -> set[tuple[str, int]]:
    lo = -spec.history_steps + 1 if history else 1
    hi = spec.future_steps if future else 0
    out = set()
    for i in range(len(scenes)):
        for f in range(int(scenes.t0[i]) + lo, int(scenes.t0[i]) + hi + 1):
            out.add((scenes.recording_of(i), f))
    return out


def test_blocks_follow_the_7_1_2_pattern() -> None:
    tracks = random_tracks(num_frames=2400)  # 1200 s at 0.5 s: 20 blocks of 60 s
    ranges = block_ranges(tracks, WindowSpec.vehicles(), SplitSpec())
    f0 = int(tracks.frame.min())
    assert [len(ranges[s]) for s in SPLITS] == [14, 2, 4]
    assert ranges["val"][0] == (f0 + 7 * 120, f0 + 8 * 120)
    assert ranges["test"][0] == (f0 + 8 * 120, f0 + 9 * 120)


def test_no_frame_of_one_split_appears_in_another() -> None:
    spec = WindowSpec.vehicles()
    recs = [random_tracks(num_agents=80, num_frames=2400, seed=s) for s in (1, 2)]
    frames = {s: set() for s in SPLITS}
    t0s = {s: set() for s in SPLITS}
    first = {f"net_seed{t.meta['seed']}": int(t.frame.min()) for t in recs}
    for tracks, ranges in zip(recs, split_ranges(recs, spec, SplitSpec()), strict=True):
        for s in SPLITS:
            scenes = extract_scenes(tracks, spec, frames=ranges[s])
            assert len(scenes) > 0
            frames[s] |= _window_frames(scenes, spec)
            t0s[s] |= {(scenes.recording_of(i), int(scenes.t0[i])) for i in range(len(scenes))}
    for a in SPLITS:
        for b in SPLITS:
            if a < b:
                assert not frames[a] & frames[b], (a, b)
    # A window straddling a block edge would start before the edge and end after it: none are cut.
    in_block = [(t0 - first[rec]) % 120 for rec, t0 in t0s["train"] | t0s["val"] | t0s["test"]]
    assert min(in_block) == spec.history_steps - 1 and max(in_block) + spec.future_steps <= 119


def test_seed_mode_assigns_whole_recordings() -> None:
    spec = WindowSpec.vehicles()
    recs = [random_tracks(num_frames=300, seed=s) for s in range(10)]
    assign = seed_assignment(recs)
    assert [assign[s] for s in range(10)] == ["test", "test", "val"] + ["train"] * 7
    ranges = split_ranges(recs, spec, SplitSpec(mode="seeds"))
    for tracks, r in zip(recs, ranges, strict=True):
        held = [s for s in SPLITS if r[s]]
        assert held == [assign[tracks.meta["seed"]]]
        assert r[held[0]] == [(int(tracks.frame.min()), int(tracks.frame.max()) + 1)]


def test_seed_mode_needs_three_seeds() -> None:
    assert set(seed_assignment([random_tracks(seed=s) for s in range(3)]).values()) == set(SPLITS)
    with pytest.raises(UserError, match=r"--split seeds: needs recordings of at least 3 seeds.*got 1 \(4\)"):
        split_ranges([random_tracks(seed=4)] * 2, WindowSpec.vehicles(), SplitSpec(mode="seeds"))


def test_bad_split_specs() -> None:
    with pytest.raises(ValueError, match="mode"):
        SplitSpec(mode="random")
    with pytest.raises(ValueError, match="pattern"):
        SplitSpec(pattern=("train", "holdout"))
    with pytest.raises(UserError, match="shorter than one window"):
        block_ranges(random_tracks(), WindowSpec.vehicles(), SplitSpec(block_s=5.0))
    assert np.isclose(SplitSpec().block_s, 60.0)
