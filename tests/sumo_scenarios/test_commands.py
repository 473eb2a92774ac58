"""The CLI: ``scenarios build --check``, ``data sumo`` end to end on a tiny run, ``data plot``, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from sumo_scenarios.commands import _departures
from sumo_scenarios.heldout import get_heldout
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


def _data_sumo(out: Path, *argv: str) -> list[str]:
    return ["data", "sumo", *argv, "--minutes", "0.5", "--warmup", "5", "--out", str(out)]


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_scenarios_build_names_its_own_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["scenarios", "build", "--name", "mars", "--check"]) == 2
    assert _one_error_line(capsys).startswith("error: --name: unknown scenario 'mars'")


def test_data_sumo_checks_seed_and_history_before_simulating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ds"
    assert _run(_data_sumo(out, "--scenario", "roundabout", "--seed", "99999999999")) == 2
    assert "--seed must be in [0, 2147483647]" in _one_error_line(capsys)
    assert _run(_data_sumo(out, "--scenario", "roundabout", "--seed", "2147483647", "--seeds", "2")) == 2
    assert "--seed + --seeds - 1 must be in" in _one_error_line(capsys)
    assert _run(_data_sumo(out, "--scenario", "roundabout", "--history-steps", "100000")) == 2
    assert "--history-steps: at most 110" in _one_error_line(capsys)
    assert not out.exists()


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--minutes", "1e9", "--minutes must be in (0, 1440]"),
        ("--minutes", "nan", "--minutes must be in (0, 1440]"),
        ("--warmup", "1e12", "--warmup must be in [0, 86400] s"),
        ("--warmup", "nan", "--warmup must be in [0, 86400] s"),
    ],
)
def test_data_sumo_bounds_the_simulated_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, value: str, message: str
) -> None:
    # 1e9 minutes or a NaN warm-up would otherwise simulate for ever (or not at all) after the start-up
    out = tmp_path / "ds"
    argv = ["data", "sumo", "--scenario", "roundabout", "--minutes", "0.5", "--warmup", "5", "--out", str(out)]
    argv[argv.index(option) + 1] = value
    assert _run(argv) == 2
    assert message in _one_error_line(capsys)
    assert not out.exists()


def test_data_sumo_refuses_a_route_file_without_vehicles_and_a_net_file_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ds"
    net = get_heldout("town").net_file
    routes = tmp_path / "none.rou.xml"
    routes.write_text('<routes><vType id="car"/><route id="r" edges="in_W0"/></routes>\n')
    assert _run(_data_sumo(out, "--net-file", str(net), "--route-file", str(routes))) == 2
    assert f"{routes}: no <vehicle>, <trip> or <flow>" in _one_error_line(capsys)
    assert _run(_data_sumo(out, "--net-file", str(tmp_path), "--route-file", str(routes))) == 2
    assert _one_error_line(capsys) == f"error: {tmp_path}: is a folder, expected a net file"
    assert not out.exists()


def test_departures_count_and_last_time(tmp_path: Path) -> None:
    routes = tmp_path / "r.rou.xml"
    routes.write_text(
        '<routes><vehicle id="a" route="r" depart="12.5"/><trip id="b" depart="triggered"/>'
        '<flow id="c" route="r" begin="0" end="40" period="2"/></routes>'
    )
    assert _departures(routes) == (3, 40.0)
    routes.write_text('<routes><flow id="c" route="r" begin="0" period="2"/></routes>')  # SUMO runs it on
    assert _departures(routes) == (1, math.inf)
    routes.write_text('<routes><vType id="car"/></routes>')
    assert _departures(routes) == (0, None)


@pytest.mark.sumo
def test_data_sumo_that_fails_after_start_up_leaves_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    net = get_heldout("town").net_file
    bad = tmp_path / "bad.rou.xml"  # SUMO refuses it in the worker, after OUT/tracks/ was made
    bad.write_text('<routes><route id="r" edges="nope"/><vehicle id="v" route="r" depart="0"/></routes>\n')
    assert _run(_data_sumo(out, "--net-file", str(net), "--route-file", str(bad))) == 2
    assert f"{bad}: SUMO start failed" in capsys.readouterr().err
    assert not out.exists()
    # one vehicle that has left long before the recording starts: no tracks, so no dataset of 0 scenes
    early = tmp_path / "early.rou.xml"
    early.write_text('<routes><route id="r" edges="in_W0"/><vehicle id="v" route="r" depart="0"/></routes>\n')
    argv = ["data", "sumo", "--net-file", str(net), "--route-file", str(early), "--minutes", "0.5"]
    assert _run([*argv, "--warmup", "120", "--out", str(out)]) == 2
    assert f"{early}: no vehicle was in the network while recording" in capsys.readouterr().err
    assert not out.exists()


def test_plot_missing_dataset_is_user_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["data", "plot", "--dataset", str(tmp_path / "none"), "--out", str(tmp_path / "p")]) == 2
    assert "none" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
