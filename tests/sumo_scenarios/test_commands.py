"""The CLI: ``scenarios build --check``, ``data sumo`` end to end on a tiny run, ``data plot``, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wagdat.cli import main
from wagdat.data.tracks import load_tracks


def _run(argv: list[str]) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


@pytest.mark.sumo
def test_scenarios_build_check(capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["scenarios", "build", "--name", "all", "--check"]) == 0
    out = capsys.readouterr().out
    assert out.count("up to date") == 3


def test_unknown_scenario_exits_2_without_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "ds"
    assert _run(["data", "sumo", "--scenario", "mountain", "--minutes", "1", "--out", str(out_dir)]) == 2
    err = capsys.readouterr().err
    assert "--scenario" in err and "mountain" in err and len(err.strip().splitlines()) == 1
    assert not out_dir.exists()
    assert _run(["data", "sumo", "--scenario", "roundabout", "--dt", "0.25", "--out", str(out_dir)]) == 2
    assert not out_dir.exists()
    capsys.readouterr()
    assert _run(["data", "sumo", "--scenario", "roundabout", "--history-steps", "1", "--out", str(out_dir)]) == 2
    assert "--history-steps" in capsys.readouterr().err and not out_dir.exists()
    assert _run(["data", "sumo", "--scenario", "roundabout", "--dt", "0.2", "--out", str(out_dir)]) == 2
    assert "--dt 0.2 s" in capsys.readouterr().err and not out_dir.exists()  # refused before recording
    assert _run(["scenarios", "build", "--name", "mountain"]) == 2


@pytest.mark.sumo
@pytest.mark.slow
def test_data_sumo_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    argv = ["data", "sumo", "--scenario", "roundabout", "--minutes", "2", "--warmup", "30", "--seed", "5"]
    assert _run([*argv, "--seeds", "2", "--jobs", "2", "--out", str(out)]) == 0
    for seed in (5, 6):
        t = load_tracks(out / "tracks" / f"roundabout_seed{seed}.npz")
        assert t.source == "roundabout" and t.meta["seed"] == seed and t.frame.max() == 239
    a, b = (load_tracks(out / "tracks" / f"roundabout_seed{s}.npz") for s in (5, 6))
    assert a.num_rows != b.num_rows or not np.array_equal(a.x, b.x)
    for name in ("train.npz", "val.npz", "test.npz", "meta.json", "maps/roundabout.npz"):
        assert (out / name).is_file(), name
    meta = json.loads((out / "meta.json").read_text())
    assert {r["seed"] for r in meta["recordings"]} == {5, 6}
    assert "roundabout seed 5" in capsys.readouterr().out

    plots = tmp_path / "plots"
    assert _run(["data", "plot", "--dataset", str(out), "--out", str(plots)]) == 0
    png = plots / "roundabout.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_missing_dataset_is_user_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["data", "plot", "--dataset", str(tmp_path / "none"), "--out", str(tmp_path / "p")]) == 2
    assert "none" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
