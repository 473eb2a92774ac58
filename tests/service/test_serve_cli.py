"""``wagdat serve``'s options: checked before the app is built, each problem one line naming the option it came
from (or the ``WAGDAT_*`` variable); the real server runs in ``test_server.py``."""

from __future__ import annotations

import os
import socket

import pytest

import service.main
from service.settings import Settings

VARIABLES = ("WAGDAT_HOST", "WAGDAT_PORT", "WAGDAT_MODEL_DIR", "WAGDAT_MODELS", "WAGDAT_WORKERS")


class _Built(Exception):
    """Raised instead of building the app: the options passed."""


@pytest.fixture
def built(monkeypatch: pytest.MonkeyPatch) -> list[Settings]:
    """The settings ``create_app`` was called with (then the command stops); the ``WAGDAT_*`` variables that
    ``serve`` exports for its workers are restored after the test."""
    for name in VARIABLES:
        monkeypatch.delenv(name, raising=False)
    seen: list[Settings] = []

    def create_app(settings: Settings) -> None:
        seen.append(settings)
        raise _Built

    monkeypatch.setattr(service.main, "create_app", create_app)
    return seen


def _serve(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    from wagdat.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["serve", *args])
    return int(exc.value.code or 0), capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("--log-level", "bogus"),
            "--log-level: unknown level 'bogus' (expected one of: critical, error, warning, info, debug, trace)",
        ),
        (("--port", "-1"), "--port: Input should be greater than or equal to 0 (got -1)"),
        (("--port", "70000"), "--port: Input should be less than or equal to 65535 (got 70000)"),
        (("--workers", "0"), "--workers: Input should be greater than or equal to 1 (got 0)"),
        (("--host", "999.1.1.1"), "--host 999.1.1.1: not an address or a resolvable name"),
        (("--host", "bad..name"), "--host bad..name: not an address or a resolvable name"),
    ],
)
def test_a_bad_option_is_one_line_naming_it(
    args: tuple[str, ...], message: str, built: list[Settings], capsys: pytest.CaptureFixture[str]
) -> None:
    code, err = _serve(capsys, *args)
    assert code == 2 and not built
    assert err.strip().splitlines() == [f"error: {message}"]
    assert not any(name in os.environ for name in VARIABLES)  # nothing exported for workers


def test_a_bad_variable_is_named_as_the_variable(
    built: list[Settings], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("WAGDAT_PORT", "abc")
    code, err = _serve(capsys)
    assert code == 2 and err.strip().splitlines()[-1].startswith("error: WAGDAT_PORT: Input should be a valid integer")
    monkeypatch.setenv("WAGDAT_HOST", "999.1.1.1")
    code, err = _serve(capsys, "--port", "0")  # the option overrides the variable, and is good
    assert code == 2 and err.strip().splitlines()[-1] == (
        "error: WAGDAT_HOST 999.1.1.1: not an address or a resolvable name"
    )


def test_good_options_reach_the_app_and_the_workers(
    built: list[Settings], capsys: pytest.CaptureFixture[str], tmp_path
) -> None:
    with pytest.raises(_Built):
        _serve(capsys, "--host", "localhost", "--port", "0", "--workers", "2", "--model-dir", str(tmp_path))
    (settings,) = built
    assert (settings.host, settings.port, settings.workers, settings.model_dir) == ("localhost", 0, 2, tmp_path)
    # the worker processes read the same settings from the environment
    assert (os.environ["WAGDAT_PORT"], os.environ["WAGDAT_WORKERS"]) == ("0", "2")
    assert os.environ["WAGDAT_MODEL_DIR"] == str(tmp_path)


def test_a_port_in_use_or_an_address_not_here_is_one_line(
    built: list[Settings], capsys: pytest.CaptureFixture[str]
) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code, err = _serve(capsys, "--host", "127.0.0.1", "--port", str(port))
    assert code == 2 and not built
    assert err.strip().splitlines() == [
        f"error: --host 127.0.0.1 --port {port}: address already in use (another process listens there)"
    ]
    code, err = _serve(capsys, "--host", "192.0.2.1", "--port", "0")  # TEST-NET-1: no interface of this machine
    assert code == 2 and not built
    assert err.strip().splitlines()[-1].startswith("error: --host 192.0.2.1 --port 0: cannot listen there (")
