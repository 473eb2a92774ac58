"""The ETH/UCY fold runner and table, and the protocol's leakage checks."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from wagdat.data.dataset import Collator, SceneDataset
from wagdat.data.eth_ucy import FOLDS, build_eth_ucy
from wagdat.errors import UserError
from wagdat.model import SocialWaGDAT
from wagdat.pedestrians import (
    DONE_FILE,
    PUBLISHED,
    evaluate_folds,
    export_models,
    fold_figures,
    format_table1,
    parse_list,
    train_folds,
)
from wagdat.train import open_dataset

FRAMES = 30  # 8 + 12 steps per window: t0 = 7 .. 17, 11 windows per file


def _tracks(seed: int) -> dict[int, np.ndarray]:
    """Four pedestrians walking with random turns: ped id -> [FRAMES, 2] positions (metres)."""
    rng = np.random.default_rng(seed)
    out = {}
    for p in range(1, 5):
        heading = np.cumsum(rng.normal(0, 0.2, FRAMES)) + rng.uniform(-math.pi, math.pi)
        steps = 0.5 * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
        out[p] = rng.uniform(-5, 5, 2) + np.cumsum(steps, axis=0)
    return out


def _write(path: Path, tracks: dict[int, np.ndarray]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [f"{10 * f}\t{p}.0\t{xy[f, 0]:.4f}\t{xy[f, 1]:.4f}\n" for p, xy in tracks.items() for f in range(FRAMES)]
    path.write_text("".join(rows))


def _fake_root(root: Path, folds: tuple[str, ...] = ("eth",)) -> None:
    for i, fold in enumerate(folds):
        for j, split in enumerate(("train", "val", "test")):
            _write(root / fold / split / f"{fold}_{split}.txt", _tracks(10 * i + j))
    (root / "README.md").write_text("fake")


def _model(data) -> SocialWaGDAT:  # noqa: ANN001 - a DatasetBundle-like object
    torch.manual_seed(0)
    extra = {"dt": data.dt, "history_steps": data.history_steps, "horizon_steps": data.horizon_steps}
    return SocialWaGDAT.from_config({"preset": "pedestrians"}, {**extra, "kind": data.kind, "patch_size": 16}).eval()


def _predict(model: SocialWaGDAT, batch) -> torch.Tensor:  # noqa: ANN001
    with torch.inference_mode():
        return model.predict(batch, 5, generator=torch.Generator().manual_seed(3))


def test_changing_a_windows_future_does_not_change_its_prediction(tmp_path: Path) -> None:
    _fake_root(tmp_path / "a")
    build_eth_ucy(tmp_path / "a", tmp_path / "out_a", ("eth",))
    # The same files, except every test position after frame 10 (t0 of window 3) moved by up to a metre.
    tracks = _tracks(2)
    rng = np.random.default_rng(7)
    changed = {p: np.concatenate([xy[:11], xy[11:] + rng.uniform(-1, 1, xy[11:].shape)]) for p, xy in tracks.items()}
    _fake_root(tmp_path / "b")
    _write(tmp_path / "b" / "eth" / "test" / "eth_test.txt", changed)
    build_eth_ucy(tmp_path / "b", tmp_path / "out_b", ("eth",))

    batches = []
    for out in ("out_a", "out_b"):
        data = open_dataset(tmp_path / out / "eth")
        test = SceneDataset(data.split("test"))
        assert int(test.scenes.t0[3]) == 10
        batches.append(Collator()([test[3]]))
    a, b = batches
    assert torch.equal(a.history, b.history) and torch.equal(a.history_mask, b.history_mask)
    assert a.future is not None and b.future is not None and not torch.allclose(a.future, b.future)
    model = _model(open_dataset(tmp_path / "out_a" / "eth"))
    assert torch.equal(_predict(model, a), _predict(model, b))
    # The check can fail: the same window with one history point moved predicts differently.
    moved = a.history.clone()
    moved[0, 0, -2, :2] += 0.5
    assert not torch.allclose(_predict(model, a), _predict(model, dataclasses.replace(a, history=moved)))


def test_parse_list() -> None:
    assert parse_list("all", FOLDS, "--folds") == list(FOLDS)
    assert parse_list(" eth, zara1 ", FOLDS, "--folds") == ["eth", "zara1"]
    with pytest.raises(UserError, match="--folds: unknown mars"):
        parse_list("eth,mars", FOLDS, "--folds")
    with pytest.raises(UserError, match="none given"):
        parse_list(" , ", FOLDS, "--folds")


def _report(models: dict[str, list[tuple[float, float]]], folds=FOLDS) -> dict:  # noqa: ANN001
    full = {}
    for i, f in enumerate(folds):
        res = {
            m: {"4.8s": {"minADE_20": c[i][0], "minFDE_20": c[i][1], "ADE_1_mean": 1.0, "FDE_1_mean": 2.0}}
            for m, c in models.items()
        }
        full[f] = {"counts": {"scenes": 10 + i, "agents": 20 + i}, "results": res, "versions": {}}
    return {"folds": full, "k": 20, "models": list(models)}


def test_table1_means_and_published_columns() -> None:
    cells = [(0.1, 0.2), (0.2, 0.4), (0.3, 0.6), (0.4, 0.8), (0.5, 1.0)]
    report = _report({"wagdat": cells, "cvm": [(1.0, 2.0)] * 5})
    figs = fold_figures(report, "wagdat", "minADE_20", "minFDE_20")
    assert figs[-1] == pytest.approx((0.3, 0.6))
    table = format_table1(report)
    assert "| AVG | 0.30/0.60 | 1.00/2.00 | 0.58/1.18 | 0.44/0.84 | 0.19/0.41 | 0.23/0.39 |" in table
    assert all(name in table for name in PUBLISHED)
    assert "| ZARA2 | 14 | 24 |" in table
    # Two folds only: no mean row, no published columns (they are five-scene figures).
    partial = format_table1(_report({"wagdat": cells[:2]}, folds=("eth", "hotel")))
    assert "AVG" not in partial and "(published)" not in partial


def test_train_and_evaluate_one_fold_end_to_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_root(tmp_path / "root")
    tiny = tmp_path / "tiny.toml"
    tiny.write_text(
        '[model]\nname = "mm-mlp"\n[train]\nepochs = 1\nbatch_size = 4\nthreads = 1\n[data]\ncontext = "off"\n'
    )
    monkeypatch.setattr("wagdat.pedestrians.config_path", lambda model: tiny)
    runs = tmp_path / "runs"
    summary = train_folds(tmp_path / "root", tmp_path / "data", runs, ["eth"], ["mm-mlp"], jobs=1, device="cpu")
    assert summary["failed"] == [] and [r["rc"] for r in summary["runs"]] == [0]
    assert (runs / "eth" / "mm-mlp" / "best.pt").exists()
    assert json.loads((runs / "eth" / "mm-mlp" / DONE_FILE).read_text())["model"] == "mm-mlp"
    assert "epoch 1" in (runs / "logs" / "eth-mm-mlp.log").read_text()
    # Finished runs are skipped.
    again = train_folds(tmp_path / "root", tmp_path / "data", runs, ["eth"], ["mm-mlp"], jobs=1, device="cpu")
    assert again["runs"] == []

    report = evaluate_folds(tmp_path / "data", runs, tmp_path / "eval", ["eth"], ["mm-mlp"], ["cvm"])
    fold = report["folds"]["eth"]
    assert fold["counts"] == {"scenes": 11, "agents": 44}
    for name in ("mm-mlp", "cvm"):
        ade = fold["results"][name]["4.8s"]["minADE_20"]
        assert math.isfinite(ade) and ade > 0
    assert (tmp_path / "eval" / "table.md").read_text().startswith("ADE/FDE in metres")
    # A rerun reuses the fold's results while the checkpoint is the same file; a changed one is scored again.
    fold_results = tmp_path / "eval" / "eth" / "results.json"
    before = fold_results.stat().st_mtime_ns
    assert evaluate_folds(tmp_path / "data", runs, tmp_path / "eval", ["eth"], ["mm-mlp"], ["cvm"]) == report
    assert fold_results.stat().st_mtime_ns == before
    evaluate_folds(tmp_path / "data", runs, tmp_path / "eval", ["eth"], ["mm-mlp"], ["cvm", "lr"])
    assert fold_results.stat().st_mtime_ns != before
    with pytest.raises(UserError, match="missing"):
        evaluate_folds(tmp_path / "data", runs, tmp_path / "eval2", ["eth"], ["s-gan"], [])
    with pytest.raises(UserError, match="--batch-size must be >= 1, got 0"):  # before any fold is scored
        evaluate_folds(tmp_path / "data", runs, tmp_path / "eval3", ["eth"], ["mm-mlp"], ["cvm"], batch_size=0)
    assert not (tmp_path / "eval3").exists()
    with pytest.raises(UserError, match="--device: expected auto, cpu or cuda, got 'tpu'"):  # before the data
        train_folds(tmp_path / "root", tmp_path / "data4", runs, ["eth"], ["mm-mlp"], jobs=1, device="tpu")
    assert not (tmp_path / "data4").exists()
    (tmp_path / "a_file").write_text("")
    with pytest.raises(UserError, match="--data: .*a_file exists and is not a folder"):  # before converting
        train_folds(tmp_path / "root", tmp_path / "a_file", runs, ["eth"], ["mm-mlp"], jobs=1, device="cpu")
    with pytest.raises(UserError, match="--out: .*a_file exists and is not a folder"):  # before scoring
        evaluate_folds(tmp_path / "data", runs, tmp_path / "a_file", ["eth"], ["mm-mlp"], ["cvm"])

    # Shipped under the fold's name, and served by the service under it.
    from service.registry import load_registry

    (shipped,) = export_models(runs, tmp_path / "models", ["eth"], run="mm-mlp")
    assert shipped.name == "wagdat-ped-eth.pt"
    registry = load_registry(tmp_path / "models", True, "wagdat-ped-eth")
    assert registry.models["wagdat-ped-eth"].info.kind == "pedestrian"
    with pytest.raises(UserError, match="missing"):
        export_models(runs, tmp_path / "models", ["hotel"])


def test_a_run_that_starts_from_another_trains_after_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """wagdat-modes-ft starts from the fold's wagdat-modes (--init-from); here it trains the point head alone."""
    _fake_root(tmp_path / "root")
    model = '[model]\nname = "wagdat"\npreset = "pedestrians"\nvariant = "T"\n[model.latent]\nprior = "modes"\n'
    model += "prior_modes = 3\n{head}[model.loss]\nvariety_samples = 3\n"
    train = '[train]\nepochs = 1\nbatch_size = 4\nthreads = 1\nval_k = 3\n{only}[data]\ncontext = "off"\n'
    configs = {
        "wagdat-modes": model.format(head="") + train.format(only=""),
        "wagdat-modes-ft": model.format(head="point_head = true\n")
        + train.format(only='train_only = ["point_head"]\nselect = "ade_1"\n'),
    }
    for name, text in configs.items():
        (tmp_path / f"{name}.toml").write_text(text)
    monkeypatch.setattr("wagdat.pedestrians.config_path", lambda m: tmp_path / f"{m}.toml")
    runs, root, data = tmp_path / "runs", tmp_path / "root", tmp_path / "data"
    with pytest.raises(UserError, match="starts from eth/wagdat-modes: train it too"):
        train_folds(root, data, runs, ["eth"], ["wagdat-modes-ft"], jobs=2, device="cpu")
    summary = train_folds(root, data, runs, ["eth"], ["wagdat-modes-ft", "wagdat-modes"], jobs=2, device="cpu")
    assert summary["failed"] == [] and [r["model"] for r in summary["runs"]] == ["wagdat-modes", "wagdat-modes-ft"]
    assert "--init-from" in (runs / "logs" / "eth-wagdat-modes-ft.log").read_text()
    base = torch.load(runs / "eth" / "wagdat-modes" / "best.pt", weights_only=True)["state_dict"]
    point = torch.load(runs / "eth" / "wagdat-modes-ft" / "best.pt", weights_only=True)["state_dict"]
    assert {k for k in point if k not in base} == {k for k in point if k.startswith("point_head.")}
    assert all(torch.equal(v, point[k]) for k, v in base.items())
    # A base run that fails leaves its dependent unstarted, and says so.
    (tmp_path / "wagdat-modes.toml").write_text(configs["wagdat-modes"].replace("prior_modes = 3", "prior_modes = 0"))
    summary = train_folds(root, data, tmp_path / "runs2", ["eth"], ["wagdat-modes", "wagdat-modes-ft"], jobs=2)
    assert [r["model"] for r in summary["runs"]] == ["wagdat-modes"] and summary["runs"][0]["rc"] != 0
    assert "eth/wagdat-modes-ft (not started: eth/wagdat-modes failed)" in summary["failed"]


def test_a_raised_time_budget_continues_finished_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_root(tmp_path / "root")
    config = tmp_path / "budget.toml"

    def write(minutes: float) -> None:
        config.write_text(
            '[model]\nname = "mm-mlp"\n[train]\nepochs = 5\nbatch_size = 4\nthreads = 1\n'
            f'max_train_minutes = {minutes}\n[data]\ncontext = "off"\n'
        )

    monkeypatch.setattr("wagdat.pedestrians.config_path", lambda model: config)
    runs = tmp_path / "runs"

    def train_epochs() -> tuple[list[dict], list[int]]:
        summary = train_folds(tmp_path / "root", tmp_path / "data", runs, ["eth"], ["mm-mlp"], jobs=1, device="cpu")
        history = json.loads((runs / "eth" / "mm-mlp" / "history.json").read_text())
        return summary["runs"], [e["epoch"] for e in history["epochs"]]

    write(1e-6)  # stops on the budget after one update
    done, epochs = train_epochs()
    assert [r["rc"] for r in done] == [0] and epochs == [1]
    assert train_epochs() == ([], [1])  # the same budget: finished, skipped
    write(2e-6)  # a larger budget continues the run where it stopped (one more update: the budget counts both)
    done, epochs = train_epochs()
    assert [r["rc"] for r in done] == [0] and epochs == [1, 2]
    assert "--resume --config" in (runs / "logs" / "eth-mm-mlp.log").read_text()
    assert train_epochs() == ([], [1, 2])
