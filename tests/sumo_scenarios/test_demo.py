"""``wagdat demo``: its options are checked before the service starts (10 s, and ``OUT/service.log``); the
fallback to the served models warns with the names. The demo itself runs end to end in ``test_cosim.py``'s
service tests and the README's benchmarks."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from sumo_scenarios import demo
from sumo_scenarios.demo import choose_models


def _no_service(*args: object, **kwargs: object) -> None:
    raise AssertionError("the service was started before the options were checked")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--scenarios", ""), "--scenarios: expected comma-separated scenario names, got ''"),
        (("--scenarios", "roundabout,mars"), "--scenarios: unknown scenario 'mars' (expected one of: roundabout,"),
        (("--scenarios", "roundabout,roundabout"), "--scenarios: a scenario is named twice"),
        (("--models", " , "), "--models: expected comma-separated model names, got ' , '"),
        (("--models", "cvm,cvm"), "--models: a model is named twice"),
        (("--seed", "-1"), "--seed: must be in 0..2147483647, got -1"),
        (("--duration", "0"), "--duration: must be positive and finite, got 0.0"),
        (("--duration", "nan"), "--duration: must be positive and finite, got nan"),
        (("--period", "0"), "--period: must be positive and finite, got 0.0"),
        (("-k", "0"), "-k: must be in 1..100, got 0"),
        (("--warmup", "-1"), "--warmup: must be >= 0 and finite, got -1.0"),
    ],
)
def test_demo_checks_every_option_before_starting_the_service(
    args: tuple[str, ...],
    message: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from wagdat.cli import main

    monkeypatch.setattr(demo, "serve", _no_service)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--out", str(out), "--no-progress", *args])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.strip().splitlines()[-1].startswith(f"error: {message}")
    assert "Traceback" not in err
    assert not out.exists()  # no service.log, no empty folder


def test_demo_checks_out_before_starting_the_service(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from wagdat.cli import main

    monkeypatch.setattr(demo, "serve", _no_service)
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--out", str(tmp_path / "a_file"), "--no-progress"])
    assert exc.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"error: --out: {tmp_path / 'a_file'} exists and is not a folder"
    )


def test_an_unserved_model_is_replaced_with_a_warning_naming_it(caplog: pytest.LogCaptureFixture) -> None:
    """The documented fallback (`--models`: "the served ones are used"), kept: the demo must run with no trained
    checkpoint. The warning names the model, what the service holds and what is compared instead."""
    with caplog.at_level(logging.WARNING, logger="sumo_scenarios.demo"):
        chosen = choose_models(["nosuch"], ["mm-mlp", "cvm", "cvm-s", "lr"])
    assert chosen == ("cvm", "lr")
    (record,) = caplog.records
    assert record.getMessage() == (
        "--models: nosuch not served (no such checkpoint in the model folder; the service holds mm-mlp, cvm, cvm-s, "
        "lr): comparing cvm, lr instead"
    )
    caplog.clear()
    assert choose_models(["cvm"], ["cvm", "lr"]) == ("cvm",)
    assert not caplog.records  # all served: no warning
