"""Tests of ``wagdat.evaluate`` and ``wagdat evaluate`` on a tiny synthetic dataset and a fake trained model."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from tests.wagdat.test_train import make_dataset, run_cli, write_config
from wagdat.data.scenes import SceneSet
from wagdat.errors import UserError
from wagdat.evaluate import (
    EvalSettings,
    _focus_agent,
    _generator_seed,
    evaluate,
    format_table,
    horizons_for,
    network_label,
    network_order,
)
from wagdat.plots import _scene_view
from wagdat.train import TrainConfig, train


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(dataset dir, checkpoint of a fake model trained one epoch)."""
    root = tmp_path_factory.mktemp("eval")
    dataset = make_dataset(root / "ds")
    cfg = TrainConfig.from_toml(write_config(root / "c.toml", train="lr = 0.05")).replace_train(epochs=1)
    train(dataset, cfg, root / "run", device="cpu")
    return dataset, root / "run" / "best.pt"


def _walk_numbers(value: Any) -> list[float]:
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [float(value)]
    if isinstance(value, dict):
        return [x for v in value.values() for x in _walk_numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in _walk_numbers(v)]
    return []


def test_horizons() -> None:
    assert horizons_for("vehicle", 0.5, 10) == [2, 4, 6, 8, 10]
    assert horizons_for("pedestrian", 0.4, 12) == [12]
    assert horizons_for("vehicle", 0.4, 12) == [5, 10, 12]  # 2 s, 4 s and the full 4.8 s
    assert network_label("roundabout") == "RA (roundabout)" and network_label("eth") == "eth"


def test_evaluate_cli_writes_results_table_and_plots(
    trained: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dataset, ckpt = trained
    out = tmp_path / "eval"
    args = ["evaluate", "--checkpoint", str(ckpt), "--dataset", str(dataset), "--baselines", "cvm,lr"]
    assert run_cli([*args, "-k", "5", "--plot-scenes", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    report = json.loads((out / "results.json").read_text())
    table = (out / "table.md").read_text()
    assert "| scenario | horizon | fake-linear | cvm | lr |" in table and table.strip() in printed
    assert list(report["results"]) == ["fake-linear", "cvm", "lr"]
    assert set(report["counts"]) == {"roundabout", "intersection", "all"}
    assert report["counts"]["all"]["scenes"] == sum(
        report["counts"][n]["scenes"] for n in ("roundabout", "intersection")
    )
    assert report["models"]["fake-linear"]["version"] != "builtin" and report["models"]["cvm"]["source"] == "builtin"
    # every figure is a finite number (none was left NaN / null)
    for model, per_net in report["results"].items():
        for net, per in per_net.items():
            assert set(per) == {"1.0s", "2.0s", "3.0s", "4.0s", "5.0s", "full"}, (model, net)
            assert None not in per["5.0s"].values() and None not in per["full"].values(), (model, net)
            assert all(math.isfinite(x) for x in _walk_numbers(per))
            assert 0 <= per["5.0s"]["miss_rate_5"] <= 1 and 0 <= per["full"]["kinematic_feasibility"] <= 1
    # CVM's error grows with the horizon (the synthetic vehicles drive on arcs)
    cvm = report["results"]["cvm"]["all"]
    ades = [cvm[f"{s}.0s"]["minADE_5"] for s in range(1, 6)]
    fdes = [cvm[f"{s}.0s"]["minFDE_5"] for s in range(1, 6)]
    assert all(a < b for a, b in zip(ades, ades[1:], strict=False)), ades
    assert all(a < b for a, b in zip(fdes, fdes[1:], strict=False)), fdes
    # a deterministic baseline: its K = 1 mean equals its best of K
    assert cvm["5.0s"]["ADE_1_mean"] == pytest.approx(cvm["5.0s"]["minADE_5"])
    # pooled "all" lies between the networks
    per_net = [report["results"]["cvm"][n]["5.0s"]["minADE_5"] for n in ("roundabout", "intersection")]
    assert min(per_net) - 1e-9 <= cvm["5.0s"]["minADE_5"] <= max(per_net) + 1e-9
    plots = sorted(p.name for p in (out / "plots").glob("*.png"))
    # --plot-scenes 1: one scene per network (two) for each of the three predictors
    assert "error_vs_horizon_all.png" in plots and sum(p.startswith("scene") for p in plots) == 6


def test_evaluate_is_deterministic_and_restricts_networks(trained: tuple[Path, Path], tmp_path: Path) -> None:
    dataset, ckpt = trained
    settings = EvalSettings(k=4, seed=3, plot_scenes=0)
    a = evaluate([ckpt], dataset, tmp_path / "a", ["cvm-s"], settings)
    b = evaluate([ckpt], dataset, tmp_path / "b", ["cvm-s"], settings)
    assert a["results"] == b["results"]
    c = evaluate([ckpt], dataset, tmp_path / "c", ["cvm-s"], EvalSettings(k=4, seed=4, plot_scenes=0))
    assert c["results"]["cvm-s"] != a["results"]["cvm-s"]  # another seed, other samples

    only = evaluate([ckpt], dataset, tmp_path / "d", [], EvalSettings(k=4, network="roundabout", plot_scenes=0))
    assert set(only["counts"]) == {"roundabout", "all"} and only["counts"]["all"] == only["counts"]["roundabout"]
    assert only["results"]["fake-linear"]["roundabout"] == only["results"]["fake-linear"]["all"]
    no_ctx = evaluate([ckpt], dataset, tmp_path / "e", [], EvalSettings(k=4, no_context=True, plot_scenes=0))
    assert no_ctx["settings"]["no_context"] and "No context maps used" in format_table(no_ctx)


def test_evaluate_bad_inputs(trained: tuple[Path, Path], tmp_path: Path) -> None:
    dataset, ckpt = trained
    with pytest.raises(UserError, match="unknown builtin baseline 'nope'"):
        evaluate([], dataset, tmp_path / "o", ["nope"])
    with pytest.raises(UserError, match="trained baselines come as --checkpoint"):
        evaluate([], dataset, tmp_path / "o", ["mm-mlp"])
    with pytest.raises(UserError, match="checkpoint not found"):
        evaluate([tmp_path / "missing.pt"], dataset, tmp_path / "o", [])
    with pytest.raises(UserError, match="has no scenes"):
        evaluate([ckpt], dataset, tmp_path / "o", [], EvalSettings(network="highway_ramp"))
    with pytest.raises(UserError, match="nothing to evaluate"):
        evaluate([], dataset, tmp_path / "o", [])
    with pytest.raises(UserError, match="not found"):
        evaluate([ckpt], tmp_path / "no_dataset", tmp_path / "o", [])
    assert not (tmp_path / "o").exists()
    with pytest.raises(ValueError, match="-k"):
        EvalSettings(k=1)


def test_settings_bound_k_and_seed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert EvalSettings(k=1000, seed=2**63 - 1).k == 1000
    with pytest.raises(ValueError, match=r"-k must be <= 1000"):
        EvalSettings(k=1001)
    for seed in (-1, 2**63):
        with pytest.raises(ValueError, match=r"--seed must be in \[0, 2\*\*63 - 1\]"):
            EvalSettings(seed=seed)
    # the CLI turns them into one error line before it reads anything (the dataset here does not exist)
    for option, value in (("-k", "100000000"), ("--seed", "99999999999999999999"), ("--seed", "-1")):
        args = ["evaluate", "--dataset", str(tmp_path / "none"), "--out", str(tmp_path / "o"), "--baselines", "cvm"]
        assert run_cli([*args, option, value]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"error: {option} must be") and "\n" not in err, err
    assert not (tmp_path / "o").exists()


def test_generator_seeds_keep_their_values_and_never_overflow() -> None:
    assert _generator_seed(3, 2) == 3002  # the seeds every figure so far was drawn with
    top = _generator_seed(2**63 - 1 + 5, 7)  # --seed 2**63 - 1 with --seeds 6
    assert 0 <= top < 2**64 and torch.Generator().manual_seed(top).initial_seed() == top


def _copy(dataset: Path, to: Path) -> Path:
    shutil.copytree(dataset, to)
    return to


def test_evaluate_needs_only_the_scored_split(trained: tuple[Path, Path], tmp_path: Path) -> None:
    dataset = _copy(trained[0], tmp_path / "ds")
    test = SceneSet.load(dataset / "test.npz")
    SceneSet.empty(test.spec).save(dataset / "val.npz")
    report = evaluate([], dataset, tmp_path / "o", ["cvm"], EvalSettings(k=4, plot_scenes=0))
    assert report["counts"]["all"]["scenes"] == len(test)
    with pytest.raises(UserError, match="val.npz: split 'val' holds no scenes"):
        evaluate([], dataset, tmp_path / "o2", ["cvm"], EvalSettings(split="val", k=4, plot_scenes=0))


def test_evaluate_refuses_a_damaged_dataset(trained: tuple[Path, Path], tmp_path: Path) -> None:
    dataset = _copy(trained[0], tmp_path / "ds")
    data = (dataset / "test.npz").read_bytes()
    (dataset / "test.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(UserError, match=r"test.npz: not a readable \.npz \(truncated or empty\?\)"):
        evaluate([], dataset, tmp_path / "o", ["cvm"])
    (dataset / "test.npz").write_bytes(data)
    (dataset / "maps" / "roundabout.npz").unlink()  # a context model would be scored without its map
    with pytest.raises(UserError, match="maps/roundabout.npz: context map file .* not found"):
        evaluate([], dataset, tmp_path / "o", ["cvm"])
    meta = json.loads((dataset / "meta.json").read_text())
    (dataset / "meta.json").write_text(json.dumps(meta | {"format_version": 99}))
    with pytest.raises(UserError, match="meta.json: has format_version 99"):
        evaluate([], dataset, tmp_path / "o", ["cvm"])
    assert not (tmp_path / "o").exists()


def test_networks_come_in_the_papers_order_then_by_name() -> None:
    names = ["town", "highway_ramp", "roundabout", "alpha", "intersection", "roundabout"]
    assert network_order(names) == ["roundabout", "intersection", "highway_ramp", "alpha", "town"]


def test_several_seeds_average_runs_that_each_match_a_single_seed_run(
    trained: tuple[Path, Path], tmp_path: Path
) -> None:
    """``--seeds 2`` from seed 3: each run is the one-seed evaluation with seed 3 or 4; the figures are their means."""
    dataset, ckpt = trained
    one = [
        evaluate([ckpt], dataset, tmp_path / f"s{s}", ["cvm-s"], EvalSettings(k=4, seed=s, plot_scenes=0))
        for s in (3, 4)
    ]
    two = evaluate([ckpt], dataset, tmp_path / "two", ["cvm-s"], EvalSettings(k=4, seed=3, seeds=2, plot_scenes=0))
    assert two["settings"]["seeds"] == 2
    for net in ("roundabout", "intersection", "all"):
        for h in ("1.0s", "5.0s"):
            runs = [o["results"]["cvm-s"][net][h] for o in one]
            both = two["results"]["cvm-s"][net][h]
            assert both["minADE_4_by_seed"] == pytest.approx([r["minADE_4"] for r in runs], rel=1e-9)
            assert both["minADE_4"] == pytest.approx(sum(r["minADE_4"] for r in runs) / 2, rel=1e-9)
            assert both["agents"] == runs[0]["agents"]
            assert both["ADE_1_mean"] == runs[0]["ADE_1_mean"]  # the prior's mean: once
    assert runs[0]["minADE_4"] != runs[1]["minADE_4"]  # the two seeds differ, so the test can tell
    assert "means over 2 generator seeds (3..4)" in format_table(two)
    assert "minADE_4_by_seed" not in one[0]["results"]["cvm-s"]["all"]["5.0s"]
    with pytest.raises(ValueError, match="--seeds"):
        EvalSettings(seeds=0)


def test_scene_plots_centre_on_the_agent_that_turns_the_most() -> None:
    # Three agents observed throughout: straight on, braking hard, turning left by 0.8 rad; one that leaves.
    history = torch.zeros(4, 4, 4)
    history[:, :, 0] = torch.arange(4.0) * 5.0  # 10 m/s along x, dt 0.5 s
    future = torch.zeros(4, 10, 4)
    future[:, :, 0] = 15.0 + torch.arange(1.0, 11.0) * 5.0
    future[1, :, 0] = 16.0  # braking: far from constant velocity, but no turn
    future[2, :, 2] = torch.linspace(0.08, 0.8, 10)  # turning
    hmask, fmask = torch.ones(4, 4, dtype=torch.bool), torch.ones(4, 10, dtype=torch.bool)
    fmask[3, 5:] = False
    future[3, :, 2] = 2.0  # turns the most, but is not observed to the end
    assert _focus_agent(history, hmask, future, fmask) == 2
    future[2, :, 2] = 0.0  # nobody turns: the one farthest from constant velocity
    assert _focus_agent(history, hmask, future, fmask) == 1


def test_scene_view_spans_the_window_around_the_focus_agent() -> None:
    history = np.zeros((2, 4, 4))
    history[0, :, 0] = np.arange(4) * 5.0
    history[1, :, 1] = 500.0  # far away: outside the view
    future = np.zeros((2, 10, 4))
    future[0, :, 0] = 15.0 + np.arange(1, 11) * 5.0  # the focus agent covers x 0..65, y 0
    hmask, fmask = np.ones((2, 4), dtype=bool), np.ones((2, 10), dtype=bool)
    (x0, x1), (y0, y1) = _scene_view(history, hmask, future, fmask, focus=0, window_m=60.0)
    assert (x0, x1) == pytest.approx((-5.0, 70.0)) and (y0, y1) == pytest.approx((-30.0, 30.0))
    (x0, x1), (y0, y1) = _scene_view(history, hmask, future, fmask, focus=None, window_m=60.0)
    assert x1 - x0 == pytest.approx(y1 - y0) and y1 > 500.0  # the whole scene, square


def test_an_out_that_is_a_file_fails_before_scoring(tmp_path: Path) -> None:
    (tmp_path / "a_file").write_text("")
    # The dataset does not exist: the --out check comes first, before anything is read or scored.
    with pytest.raises(UserError, match="--out: .*a_file exists and is not a folder"):
        evaluate([], tmp_path / "no_dataset", tmp_path / "a_file", ["cvm"])
