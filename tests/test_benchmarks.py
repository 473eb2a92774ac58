"""The benchmarks that reach into the model's internals still run against it.

They are scripts, not library code, so nothing else imports them: a change of a private helper's return type (the
history inputs became a NamedTuple in session 26) broke three of them without a failing test. Each runs here as a
user would run it, on a tiny synthetic dataset with the shipped models (the service's on an untrained model), a
few scenes only; the figures themselves are the benchmarks' business, here only that they print their table.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from tests.wagdat.test_train import make_dataset

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("bench") / "ds", ("roundabout", "intersection", "highway_ramp"))


def _run(script: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, f"{script} {' '.join(args)} failed:\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.mark.parametrize("yaw_rate", ["last", "quadratic", "heading"])
def test_bicycle_fit(dataset: Path, yaw_rate: str) -> None:
    out = _run(
        "bicycle_fit.py",
        *("--dataset", str(dataset), "--scenes", "2", "--samples", "3"),
        *("--yaw-rate", yaw_rate, "--lbfgs-iterations", "5"),
        *(("--first-step-steer-rate-scale", "3") if yaw_rate == "quadratic" else ()),
    )
    rows = [line for line in out.splitlines() if line.startswith("| all |")]
    assert len(rows) == 1
    vehicles, *ades = rows[0].strip("|").split("|")[1:]
    assert int(vehicles) > 0 and all(float(a) >= 0 for a in ades)


def test_attention_use(dataset: Path) -> None:
    out = _run("attention_use.py", "--dataset", str(dataset), "--split", "test", "--scenes", "2", "--seeds", "1")
    assert all(f"| {network} |" in out for network in ("roundabout", "intersection", "highway_ramp"))


def test_model_speed() -> None:
    out = _run("model_speed.py", "--batch", "2", "--mean-agents", "4", "--max-agents", "6", "--iters", "1")
    assert "context CNN fwd+bwd" in out and "decoder (" in out


def test_service_latency(tmp_path: Path) -> None:
    # An empty --model-dir: the benchmark serves an untrained model of the default config (the same compute).
    out = _run(
        "service_latency.py",
        *("--model-dir", str(tmp_path), "--requests", "2", "--clients", "2"),
        *("--duration", "0.5", "--overload-duration", "0.5"),
    )
    for label in ("samples as lists (the default)", "samples as base64"):
        assert f"| {label}: p50 / forward ratio" in out
    assert "| overload: only 200 and 503" in out and "| exit code after SIGTERM" in out
    row = _shipped_figures().latency_summary(out)  # the rows shipped_figures.py quotes, parsed from the real table
    assert row["forward_ms"] > 0 and row["lists_ratio"] > 0 and row["base64_ratio"] > 0
    assert row["only_200_503"] is True and row["exit_code"] == 0


def test_service_ab(tmp_path: Path) -> None:
    # HEAD against this checkout, each behind its own server, on an untrained model (an empty --model-dir).
    worktrees = ["git", "-C", str(ROOT), "worktree", "list", "--porcelain"]
    before = subprocess.run(worktrees, capture_output=True, text=True, check=True).stdout
    out = _run("service_ab.py", "--ref", "HEAD", "--model-dir", str(tmp_path), "--requests", "3")
    rows = [line for line in out.splitlines() if line.startswith(("| A: HEAD |", "| B: "))]
    assert len(rows) == 2
    for row in rows:
        p50, own, excess, ratio = (float(cell) for cell in row.strip("|").split("|")[1:])
        assert p50 > 0 and 0 < own < p50 and ratio == pytest.approx(p50 / (p50 - excess), rel=0.01)
    assert "B - A, median of the paired per-round differences:" in out
    assert subprocess.run(worktrees, capture_output=True, text=True, check=True).stdout == before  # removed again


def _shipped_figures() -> ModuleType:
    spec = importlib.util.spec_from_file_location("shipped_figures", ROOT / "benchmarks" / "shipped_figures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up while the module runs
    spec.loader.exec_module(module)
    return module


def test_shipped_figures(dataset: Path, tmp_path: Path) -> None:
    # The test split, the held-out evaluation (the same tiny dataset without its maps) and a short roundabout
    # co-simulation behind a real server, on the shipped models; the demo and the latency runs are tested on their own.
    out = _run(
        "shipped_figures.py",
        *("--dataset", str(dataset), "--heldout", str(dataset), "--out", str(tmp_path)),
        *("--max-scenes", "2", "--plot-scenes", "0"),
        *("--parts", "offline,heldout,cosim", "--cosim", "ra", "--cosim-duration", "10", "--cosim-seeds", "1"),
    )
    summary = json.loads((tmp_path / "shipped_figures.json").read_text())
    assert set(summary["offline"]) == {"roundabout", "intersection", "highway_ramp"}
    for row in summary["offline"].values():
        assert row["minADE_20"] > 0 and row["vs_mm_mlp"] > 0 and row["best_other"] in {"mm-mlp", "cvm", "cvm-s", "lr"}
    assert summary["heldout"]["vs_cvm"] > 0
    assert summary["cosim"]["ra"]["scored"] > 0 and summary["cosim"]["ra"]["vs_cvm"] > 0
    assert set(summary["times_s"]) == {"eval", "eval_heldout", "cosim_ra"}
    assert "| roundabout |" in out and "| ra |" in out
    assert (tmp_path / "eval" / "results.json").is_file() and (tmp_path / "cosim_ra" / "results.json").is_file()


def test_shipped_figures_refuses_a_missing_dataset(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "shipped_figures.py"), "--dataset", str(tmp_path / "none")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "none is missing (needed by the offline part" in done.stderr
    assert not (tmp_path / "none").exists()


def test_single_from_samples(dataset: Path) -> None:
    out = _run(
        "single_from_samples.py",
        *("--dataset", str(dataset), "--scenes", "2", "--train-scenes", "2", "--epochs", "1", "--threads", "1"),
    )
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert [row.split("|")[1].strip().split(":")[0] for row in rows] == [
        "the single sample (shipped K = 1)",
        "the sample nearest to it",
        "pick",
        "mix",
        "best of the 20 (oracle)",
    ]
    # The oracle is the best of the samples, so no single choice among them beats it on any network.
    oracle = [float(cell) for cell in rows[-1].strip("|").split("|")[1:]]
    for row in rows[1:3]:
        assert all(float(cell) >= best - 1e-6 for cell, best in zip(row.strip("|").split("|")[1:], oracle, strict=True))
