"""The held-out town network: build reproducible, kept out of training, seeded routes, recordable end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sumo_scenarios.heldout import HELDOUT, build_heldout_bytes, check_heldout, get_heldout, write_heldout
from sumo_scenarios.scenarios import SCENARIOS, resolve_names
from wagdat.cli import main
from wagdat.data.tracks import load_tracks
from wagdat.errors import UserError


def _run(argv: list[str]) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_town_is_not_a_training_scenario() -> None:
    assert "town" in HELDOUT
    assert not set(HELDOUT) & set(SCENARIOS)
    assert "town" not in resolve_names("all")
    with pytest.raises(UserError, match="mountain"):
        get_heldout("mountain")


def test_town_demand_is_symmetric_and_sums_to_2500_veh_per_h() -> None:
    flows = HELDOUT["town"].demand.flows
    assert len(flows) == 12 * 11  # every arm to every other arm
    assert sum(f.rate for f in flows) == pytest.approx(2500.0)
    rate = {f.id: f.rate for f in flows}
    # gravity split: W1 -> E1 = 450 * 450 / (2500 - 450)
    assert rate["W1E1"] == pytest.approx(450.0 * 450.0 / 2050.0)
    assert rate["W1E1"] == pytest.approx(rate["E1W1"])


@pytest.mark.sumo
def test_checked_in_town_net_equals_fresh_build() -> None:
    net = get_heldout("town").net_file
    checked_in = net.read_bytes()
    assert b"generated on" not in checked_in[:300]
    assert build_heldout_bytes("town") == checked_in
    assert check_heldout("town")
    # 9 grid junctions: 4 right-before-left corners, 5 priority junctions
    text = checked_in.decode()
    assert text.count('type="right_before_left"') == 4
    assert sum(text.count(f'<junction id="J{i}{j}" type="priority"') for i in range(3) for j in range(3)) == 5


@pytest.mark.sumo
def test_routes_deterministic_per_seed(tmp_path: Path) -> None:
    a = write_heldout(tmp_path / "a", seed=7, minutes=2)
    b = write_heldout(tmp_path / "b", seed=7, minutes=2)
    c = write_heldout(tmp_path / "c", seed=8, minutes=2)
    assert a["route"].read_bytes() == b["route"].read_bytes()
    assert a["route"].read_bytes() != c["route"].read_bytes()
    assert a["net"].read_bytes() == get_heldout("town").net_file.read_bytes()
    text = a["route"].read_text()
    departs = [float(x.split('"')[0]) for x in text.split('depart="')[1:]]
    assert departs and max(departs) < 120.0 and departs == sorted(departs)
    # 2500 veh/h for 2 min: 83 expected; Poisson, so allow a wide band
    assert 50 < len(departs) < 120
    cfg = a["sumocfg"].read_text()
    assert '<net-file value="town.net.xml"/>' in cfg and '<seed value="7"/>' in cfg


def test_write_heldout_rejects_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="--minutes"):
        write_heldout(tmp_path / "x", minutes=0)
    with pytest.raises(UserError, match=r"--minutes must be in \(0, 1440\]"):  # 1e9 would run for hours
        write_heldout(tmp_path / "x", minutes=1e9)
    with pytest.raises(UserError, match="--seed"):
        write_heldout(tmp_path / "x", seed=-1)
    with pytest.raises(UserError, match=r"--seed must be in \[0, 2147483647\]"):  # SUMO's seed is 32-bit
        write_heldout(tmp_path / "x", seed=2**31)
    for scale in (0.0, -1.0):
        with pytest.raises(UserError, match="--scale must be > 0"):
            write_heldout(tmp_path / "x", scale=scale)
    assert not (tmp_path / "x").exists()


@pytest.mark.sumo  # sumolib reads the net for the routes
def test_failed_write_heldout_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import sumo_scenarios.heldout.network as network

    calls = []

    def write_then_fail(path: Path, data: bytes) -> None:
        calls.append(path)
        if len(calls) == 2:  # the net is written, the routes are not
            raise OSError(30, "Read-only file system", str(path))
        Path(path).parent.mkdir(parents=True, exist_ok=True)  # as wagdat.io.atomic_open does
        Path(path).write_bytes(data)

    monkeypatch.setattr(network, "atomic_write_bytes", write_then_fail)
    with pytest.raises(UserError, match=r"^--out: cannot write in .*x \(Read-only file system\)$"):
        write_heldout(tmp_path / "x", minutes=1)
    assert [p.name for p in calls] == ["town.net.xml", "town.rou.xml"] and not (tmp_path / "x").exists()
    (tmp_path / "y").mkdir()
    (tmp_path / "y" / "mine.txt").write_text("kept")
    calls.clear()
    with pytest.raises(UserError):
        write_heldout(tmp_path / "y", minutes=1)
    assert sorted(p.name for p in (tmp_path / "y").iterdir()) == ["mine.txt"]  # a folder it did not make stays


@pytest.mark.sumo
def test_recording_60_s_gives_tracks(tmp_path: Path) -> None:
    from sumo_scenarios.recorder import record

    paths = write_heldout(tmp_path, seed=3, minutes=2.5)
    tracks = record(paths["net"], 1.0, 3, warmup_s=60.0, route_file=paths["route"])
    assert tracks.source == "town"
    assert tracks.num_agents > 10 and tracks.frame.max() == 119
    assert tracks.meta["teleports"] == 0
    # every recorded centre lies on the network: the grid (0..300 m) plus its 120 m arms
    assert tracks.x.min() > -125.0 and tracks.x.max() < 425.0
    assert tracks.y.min() > -125.0 and tracks.y.max() < 425.0
    assert np.all(tracks.speed >= 0.0) and tracks.speed.max() < 20.0


@pytest.mark.sumo
@pytest.mark.slow
def test_cli_heldout_then_data_sumo_net_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net_dir, out = tmp_path / "net", tmp_path / "ds"
    assert _run(["scenarios", "heldout", "--out", str(net_dir), "--seed", "11", "--minutes", "2.5"]) == 0
    assert "cosim --net-file" in capsys.readouterr().out
    argv = ["data", "sumo", "--net-file", str(net_dir / "town.net.xml"), "--route-file", str(net_dir / "town.rou.xml")]
    argv += ["--minutes", "1.5", "--warmup", "30", "--seed", "11", "--jobs", "1", "--out", str(out)]
    assert _run(argv) == 0
    t = load_tracks(out / "tracks" / "town_seed11.npz")
    assert t.source == "town" and t.meta["seed"] == 11 and t.frame.max() == 179
    assert Path(t.meta["net_file"]) == (net_dir / "town.net.xml").resolve()
    for name in ("train.npz", "val.npz", "test.npz", "meta.json", "maps/town.npz"):
        assert (out / name).is_file(), name
    meta = json.loads((out / "meta.json").read_text())
    assert [r["source"] for r in meta["recordings"]] == ["town"]
    assert "town seed 11" in capsys.readouterr().out


def test_data_sumo_net_file_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    net = get_heldout("town").net_file
    missing = tmp_path / "none.rou.xml"
    assert _run(["data", "sumo", "--net-file", str(net), "--route-file", str(missing), "--out", str(out)]) == 2
    assert "none.rou.xml" in capsys.readouterr().err
    assert _run(["data", "sumo", "--net-file", str(net), "--out", str(out)]) == 2
    assert "--route-file" in capsys.readouterr().err
    argv = ["data", "sumo", "--scenario", "roundabout", "--net-file", str(net), "--route-file", str(net)]
    assert _run([*argv, "--out", str(out)]) == 2
    assert "--scenario" in capsys.readouterr().err
    assert not out.exists()
