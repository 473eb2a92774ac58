from __future__ import annotations

import json

import numpy as np
import pytest

from tests.wagdat.data.conftest import random_tracks, tracks_from_rows
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.errors import UserError
from wagdat.layout import HEADING, SPEED, X, Y

SPEC = WindowSpec(history_steps=3, future_steps=2, dt=0.5, stride_steps=1, max_agents=8, min_history_steps=2)


def _rows():
    # "b" is there for frames 0..9; "a" only for frames 3..5 (appears late, leaves early).
    rows = [("b", f, float(f), 0.0, 0.0, 2.0) for f in range(10)]
    rows += [("a", f, 10.0 + f, 5.0, 1.0, 3.0) for f in range(3, 6)]
    return rows


def test_window_specs_defaults() -> None:
    v, p = WindowSpec.vehicles(), WindowSpec.pedestrians()
    assert (v.history_steps, v.future_steps, v.dt, v.stride_steps) == (4, 10, 0.5, 2)
    assert (p.history_steps, p.future_steps, p.dt, p.stride_steps) == (8, 12, 0.4, 1)
    with pytest.raises(ValueError, match="min_history_steps"):
        WindowSpec(history_steps=2, future_steps=1, dt=0.5, min_history_steps=3)
    assert WindowSpec.from_dict(v.to_dict()) == v


def test_extract_masks_values_sorting_and_exclusion() -> None:
    tracks = tracks_from_rows(_rows())
    s = extract_scenes(tracks, SPEC)
    # t0 from 2 (first full history) to 7 (last full future): 6 candidates, each with b present.
    assert s.t0.tolist() == [2, 3, 4, 5, 6, 7]
    assert s.stats["candidate_t0"] == 6
    # "a" at t0=3 has one observed history step -> excluded (once); at t0=4, 5 it is in (sorted first).
    assert s.stats["excluded_agents"] == 1
    assert s.agents_per_scene.tolist() == [1, 1, 2, 2, 1, 1]
    sc = s.scene(2)  # t0 = 4
    assert sc["t0"] == 4 and sc["agent_name"].tolist() == ["a", "b"]
    a_hist, a_hm = sc["history"][0], sc["history_mask"][0]
    assert a_hm.tolist() == [False, True, True]  # frames 2, 3, 4
    assert a_hist[0].tolist() == [0, 0, 0, 0]  # masked step zeroed
    assert a_hist[2, X] == 14.0 and a_hist[2, Y] == 5.0 and a_hist[2, HEADING] == 1.0 and a_hist[2, SPEED] == 3.0
    assert sc["future_mask"][0].tolist() == [True, False]  # frame 5 present, frame 6 gone
    assert sc["future"][0, 0, X] == 15.0 and sc["future"][0, 1].tolist() == [0, 0, 0, 0]
    b_fut = sc["future"][1]
    assert b_fut[:, X].tolist() == [5.0, 6.0] and sc["future_mask"][1].all()
    assert s.stats["agents"] == s.num_agents == 8


def test_frame_ranges_keep_windows_inside() -> None:
    tracks = tracks_from_rows(_rows())
    s = extract_scenes(tracks, SPEC, frames=[(0, 5), (5, 10)])
    # Range [0, 5): t0 in 2..2; range [5, 10): t0 in 7..7.
    assert s.t0.tolist() == [2, 7]
    win = s.t0[:, None] + np.arange(-2, 3)[None]
    assert (win[0] < 5).all() and (win[1] >= 5).all()


def test_agent_cap_splits_spatially_and_drops_nobody() -> None:
    rows = [(f"p{i}", f, float(i) * 10.0, 0.0, 0.0, 1.0) for i in range(5) for f in range(5)]
    spec = WindowSpec(history_steps=3, future_steps=2, dt=0.5, stride_steps=1, max_agents=2)
    s = extract_scenes(tracks_from_rows(rows), spec)
    assert len(s) == 3 and s.stats["split_scenes"] == 2
    assert s.agents_per_scene.max() <= 2
    assert sorted(s.agent_name.tolist()) == [f"p{i}" for i in range(5)]
    # Median bisection along x keeps neighbours together.
    groups = [set(s.scene(i)["agent_name"].tolist()) for i in range(3)]
    assert {"p0", "p1"} in groups


def test_dt_mismatch_is_a_user_error() -> None:
    with pytest.raises(UserError, match="dt"):
        extract_scenes(tracks_from_rows(_rows(), dt=0.1), SPEC)


def test_save_load_roundtrip_and_bad_files(tmp_path) -> None:
    s = extract_scenes(random_tracks(), WindowSpec.vehicles())
    assert len(s) > 10
    path = tmp_path / "train.npz"
    s.save(path)
    back = SceneSet.load(path)
    for name in SceneSet.AGENT_FIELDS + SceneSet.SCENE_FIELDS + ("scene_offsets",):
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
    assert back.spec == s.spec and back.sources == s.sources and back.stats == s.stats

    with np.load(path) as z:
        arrays = dict(z)
    header = json.loads(str(arrays["header"]))
    header["format_version"] = 999
    arrays["header"] = np.array(json.dumps(header))
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(UserError, match="old.npz.*version 999"):
        SceneSet.load(tmp_path / "old.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="junk.npz"):
        SceneSet.load(tmp_path / "junk.npz")
    with pytest.raises(UserError, match="missing.npz"):
        SceneSet.load(tmp_path / "missing.npz")


def test_concat_and_subset() -> None:
    s1 = extract_scenes(random_tracks(source="ra", seed=1), WindowSpec.vehicles())
    s2 = extract_scenes(random_tracks(source="hr", seed=2), WindowSpec.vehicles())
    c = SceneSet.concat([s1, s2])
    assert len(c) == len(s1) + len(s2) and c.num_agents == s1.num_agents + s2.num_agents
    assert c.source_of(0) == "ra" and c.source_of(len(c) - 1) == "hr"
    assert c.stats["excluded_agents"] == s1.stats["excluded_agents"] + s2.stats["excluded_agents"]
    last = c.scene(len(c) - 1)
    np.testing.assert_array_equal(last["history"], s2.scene(len(s2) - 1)["history"])
    sub = c.subset([len(c) - 1, 0])
    np.testing.assert_array_equal(sub.scene(0)["future"], last["future"])
    assert sub.seed.tolist() == [2, 1]
