from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wagdat.cli import main
from wagdat.data.dataset import load_dataset_dir
from wagdat.data.eth_ucy import build_eth_ucy, read_eth_ucy_file
from wagdat.errors import UserError
from wagdat.layout import AgentKind

TINY = (
    "10\t1.0\t0.0\t0.0\n20\t1.0\t0.4\t0.0\n30\t1.0\t0.4\t0.4\n40\t1.0\t0.4\t0.4\n0\t2.0\t5.0\t5.0\n10\t2.0\t5.0\t4.0\n"
)


def test_reader_backward_differences(tmp_path) -> None:
    path = tmp_path / "crowds_tiny_train.txt"
    path.write_text(TINY)
    t = read_eth_ucy_file(path)
    assert t.source == "crowds_tiny" and t.dt == 0.4 and t.meta["stem"] == "crowds_tiny_train"
    assert t.agent_name.tolist() == ["1", "2"] and (t.kind == int(AgentKind.PEDESTRIAN)).all()
    assert np.isnan(t.length).all() and (t.lane == -1).all()
    assert t.frame.tolist() == [1, 2, 3, 4, 0, 1] and t.agent.tolist() == [0, 0, 0, 0, 1, 1]
    # Ped 1: steps +x 0.4 m, +y 0.4 m, still. Speeds 1 m/s, 1 m/s, 0; first row copies the second.
    np.testing.assert_allclose(t.speed[:4], [1.0, 1.0, 1.0, 0.0])
    np.testing.assert_allclose(t.heading[:4], [0.0, 0.0, math.pi / 2, math.pi / 2])  # still: keeps heading
    # Ped 2 walks -y at 2.5 m/s.
    np.testing.assert_allclose(t.heading[4:], [-math.pi / 2] * 2)
    np.testing.assert_allclose(t.speed[4:], [2.5, 2.5])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty"),
        ("10\t1\t0.0\n", r":1: expected 4 fields"),
        ("10\t1\t0\t0\n20\t1\tx\t0\n", r":2: non-numeric"),
        ("15\t1\t0\t0\n", r":1: frame_id 15 is not a multiple of 10"),
        ("10\t1\t0\t0\n10\t1\t1\t1\n", "appears twice"),
    ],
)
def test_reader_rejects_bad_files(tmp_path, text: str, message: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(UserError, match=f"bad.txt.*{message}" if not message.startswith(":") else f"bad.txt{message}"):
        read_eth_ucy_file(path)


def _independent_counts(path: Path) -> dict[str, int]:
    """Count windows straight from the file: 8 + 12 frames, a window at every frame, >= 2 observed steps at t0."""
    present: dict[int, set[int]] = {}
    for line in path.read_text().splitlines():
        fid, pid, _, _ = line.split("\t")
        present.setdefault(int(float(fid)) // 10, set()).add(int(float(pid)))
    frames = sorted(present)
    windows = agents = full = 0
    peds: set[int] = set()
    for t0 in range(frames[0] + 7, frames[-1] - 12 + 1):
        used = [p for p in present.get(t0, ()) if sum(p in present.get(t0 - k, ()) for k in range(8)) >= 2]
        if used:
            windows += 1
            agents += len(used)
            peds.update(used)
            full += sum(all(p in present.get(f, ()) for f in range(t0 - 7, t0 + 13)) for p in used)
    return {"windows": windows, "agent_windows": agents, "full_agents": full, "pedestrians": len(peds)}


def test_eth_fold_counts_match_an_independent_count(eth_ucy_root: Path, tmp_path) -> None:
    metas = build_eth_ucy(eth_ucy_root, tmp_path, folds=("eth",))
    counts = metas["eth"]["counts"]["test"]
    expected = _independent_counts(eth_ucy_root / "eth" / "test" / "biwi_eth.txt")
    assert {k: counts[k] for k in expected} == expected
    splits, maps, meta = load_dataset_dir(tmp_path / "eth")
    assert len(splits["test"]) == expected["windows"] and splits["test"].sources == ("biwi_eth",)
    assert "biwi_eth" not in maps and "biwi_hotel" in maps and meta["test_has_map"] is False
    # Val files find the map of their scene's train file.
    assert set(splits["val"].sources) <= set(maps)
    # Fully observed agents: no masked step at all.
    test = splits["test"]
    assert int((test.history_mask.all(1) & test.future_mask.all(1)).sum()) == expected["full_agents"]


def _fake_root(root: Path) -> None:
    lines = "".join(f"{10 * f}\t{p}.0\t{0.3 * f + p}\t{0.1 * f}\n" for p in (1, 2, 3) for f in range(30))
    for fold in ("eth",):
        for split in ("train", "val", "test"):
            (root / fold / split).mkdir(parents=True)
            (root / fold / split / f"scene_{split}.txt").write_text(lines)
    (root / "README.md").write_text("fake")


def test_cli_writes_fold_and_prints_counts(tmp_path, capsys) -> None:
    _fake_root(tmp_path / "root")
    with pytest.raises(SystemExit) as exc:
        main(["data", "eth-ucy", "--root", str(tmp_path / "root"), "--out", str(tmp_path / "out"), "--fold", "eth"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    # 30 frames, 3 pedestrians always present: t0 = 7 .. 17, 11 windows, 33 pedestrian-windows.
    assert "eth: test windows 11, pedestrians 3, pedestrian-windows 33 (33 fully observed" in out
    meta = json.loads((tmp_path / "out" / "eth" / "meta.json").read_text())
    assert meta["counts"]["test"]["sgan_windows"] == 11


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--fold", "mars"], "unknown fold 'mars'"),
        (["--root", "/nonexistent/eth_ucy"], "ETH/UCY root not found"),
    ],
)
def test_cli_bad_input_exits_2_without_output(tmp_path, capsys, args: list[str], message: str) -> None:
    _fake_root(tmp_path / "root")
    argv = ["data", "eth-ucy", "--root", str(tmp_path / "root"), "--out", str(tmp_path / "out"), *args]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_malformed_file_leaves_no_output(tmp_path) -> None:
    _fake_root(tmp_path / "root")
    (tmp_path / "root" / "eth" / "val" / "scene_val.txt").write_text("10\t1\t2\n")
    with pytest.raises(UserError, match=r"scene_val.txt:1: expected 4 fields"):
        build_eth_ucy(tmp_path / "root", tmp_path / "out", folds=("eth",))
    assert not (tmp_path / "out").exists()
