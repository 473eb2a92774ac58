from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from tests.wagdat.data.conftest import random_tracks
from wagdat.data.build import build_dataset
from wagdat.data.context import ContextMap, PatchSpec
from wagdat.data.dataset import Collator, SceneDataset, load_dataset_dir
from wagdat.data.scenes import WindowSpec
from wagdat.data.splits import SplitSpec, block_ranges, rows_in_ranges


def _recordings():
    return [
        random_tracks(num_agents=60, num_frames=1200, source="roundabout", seed=1),
        random_tracks(num_agents=60, num_frames=1200, source="roundabout", seed=2),
        random_tracks(num_agents=40, num_frames=1200, source="highway_ramp", seed=1),
    ]


def test_build_writes_a_consistent_folder(tmp_path) -> None:
    spec = WindowSpec.vehicles()
    recs = _recordings()
    (tmp_path / "tracks").mkdir()  # the recorder's own files stay
    summary = build_dataset(recs, tmp_path, spec, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "maps",
        "meta.json",
        "test.npz",
        "tracks",
        "train.npz",
        "val.npz",
    ]
    assert sorted(p.name for p in (tmp_path / "maps").iterdir()) == ["highway_ramp.npz", "roundabout.npz"]
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta == summary and meta["format_version"] == 1 and meta["window_spec"] == spec.to_dict()
    splits, maps, _ = load_dataset_dir(tmp_path)
    for name, scenes in splits.items():
        s = meta["splits"][name]
        assert s["scenes"] == len(scenes) > 0 and s["agents"] == scenes.num_agents
        assert s["agents_per_scene_max"] == int(scenes.agents_per_scene.max())
        assert sum(v["scenes"] for v in s["per_source"].values()) == len(scenes)
    # The roundabout map holds the training rows of both roundabout recordings, and nothing else.
    masks = [rows_in_ranges(t.frame, block_ranges(t, spec, SplitSpec())["train"]) for t in recs[:2]]
    x = np.concatenate([t.x[m] for t, m in zip(recs[:2], masks, strict=True)])
    y = np.concatenate([t.y[m] for t, m in zip(recs[:2], masks, strict=True)])
    v = np.concatenate([(t.speed * np.cos(t.heading))[m] for t, m in zip(recs[:2], masks, strict=True)])
    w = np.concatenate([(t.speed * np.sin(t.heading))[m] for t, m in zip(recs[:2], masks, strict=True)])
    expected = ContextMap.build(x, y, v, w, name="roundabout")
    assert torch.equal(maps["roundabout"].density, expected.density)
    assert torch.allclose(maps["roundabout"].velocity, expected.velocity)
    batch = Collator(maps, PatchSpec())([SceneDataset(splits["train"])[i] for i in range(8)])
    assert batch.context_valid.all()


def test_failed_build_leaves_no_dataset_files(tmp_path, monkeypatch) -> None:
    def boom(self, path):
        raise OSError("disk full")

    monkeypatch.setattr(ContextMap, "save", boom)
    with pytest.raises(OSError, match="disk full"):
        build_dataset(_recordings(), tmp_path / "ds", WindowSpec.vehicles(), progress=False)
    assert not (tmp_path / "ds").exists()  # nor the folders the build made


def test_seed_split_builds(tmp_path) -> None:
    recs = [random_tracks(num_agents=30, num_frames=300, source="intersection", seed=s) for s in range(5)]
    meta = build_dataset(recs, tmp_path, WindowSpec.vehicles(), split=SplitSpec(mode="seeds"), progress=False)
    splits, _, _ = load_dataset_dir(tmp_path)
    assert set(splits["test"].seed.tolist()) == {0} and set(splits["val"].seed.tolist()) == {1}
    assert set(splits["train"].seed.tolist()) == {2, 3, 4} and meta["split_spec"]["mode"] == "seeds"


def _cli_build(tracks: Path, out: Path, *extra: str) -> int:
    """``wagdat data build --tracks TRACKS --out OUT EXTRA...``'s exit code."""
    from wagdat.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["data", "build", "--tracks", str(tracks), "--out", str(out), *extra])
    return int(exc.value.code or 0)


def _saved_recordings(folder: Path) -> Path:
    from wagdat.data.tracks import save_tracks

    for t in _recordings()[:2]:
        save_tracks(t, folder / f"{t.source}_seed{t.meta['seed']}.npz")
    return folder


def test_cli_build_from_tracks_files(tmp_path, capsys) -> None:
    tracks = _saved_recordings(tmp_path / "tracks")
    assert _cli_build(tracks, tmp_path / "ds") == 0
    assert "train:" in capsys.readouterr().out and (tmp_path / "ds" / "meta.json").is_file()
    (tmp_path / "bad.npz").write_bytes(b"junk")
    assert _cli_build(tmp_path / "bad.npz", tmp_path / "ds2") == 2 and "bad.npz" in capsys.readouterr().err
    assert not (tmp_path / "ds2").exists()
    (tmp_path / "a_file").write_text("")
    assert _cli_build(tracks, tmp_path / "a_file") == 2  # checked before the scenes are cut
    assert "--out:" in capsys.readouterr().err and (tmp_path / "a_file").read_text() == ""


def test_cli_build_takes_the_history_length(tmp_path, capsys) -> None:
    tracks = _saved_recordings(tmp_path / "tracks")
    assert _cli_build(tracks, tmp_path / "ds", "--history-steps", "6") == 0
    splits, _, meta = load_dataset_dir(tmp_path / "ds")
    assert meta["window_spec"]["history_steps"] == 6 and splits["train"].history.shape[1] == 6
    assert _cli_build(tracks, tmp_path / "ds1", "--history-steps", "1") == 2
    assert "--history-steps" in capsys.readouterr().err and not (tmp_path / "ds1").exists()


def test_cli_build_names_a_truncated_or_empty_tracks_file(tmp_path, capsys) -> None:
    tracks = _saved_recordings(tmp_path / "tracks")
    good = sorted(tracks.glob("*.npz"))[0]
    (tmp_path / "cut.npz").write_bytes(good.read_bytes()[:1000])
    (tmp_path / "empty.npz").write_bytes(b"")
    for name in ("cut.npz", "empty.npz"):
        assert _cli_build(tmp_path / name, tmp_path / "ds") == 2
        err = capsys.readouterr().err.strip()
        assert err == f"error: {tmp_path / name}: not a readable .npz (truncated or empty?)", err
    assert not (tmp_path / "ds").exists()


def test_cli_build_refuses_what_would_leave_splits_empty(tmp_path, capsys) -> None:
    tracks = _saved_recordings(tmp_path / "tracks")  # two recordings: seeds 1 and 2
    assert _cli_build(tracks, tmp_path / "ds", "--split", "seeds") == 2
    assert "--split seeds: needs recordings of at least 3 seeds" in capsys.readouterr().err
    # a window longer than a 60 s block (120 frames) would cut no scene at all: refused before reading the tracks
    assert _cli_build(tmp_path / "missing.npz", tmp_path / "ds", "--history-steps", "111") == 2
    assert "--history-steps: at most 110" in capsys.readouterr().err
    assert not (tmp_path / "ds").exists()
