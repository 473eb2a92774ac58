"""Inference processes (``service.pool``): what one says when it starts, run in this process for speed."""

from __future__ import annotations

import multiprocessing
import signal
from pathlib import Path

import pytest

from service.pool import ProcessSettings, _serve_passes


@pytest.fixture
def sigint_kept():
    handler = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, handler)  # the process ignores Ctrl-C; this test process must not


def _start(tmp_path: Path, versions: dict[str, str] | None) -> tuple[str, object]:
    """Run an inference process's start-up here and return what it told the service."""
    ours, theirs = multiprocessing.Pipe()
    settings = ProcessSettings(tmp_path, True, "cvm", None, 0, False, versions)
    ours.send(None)  # read after start-up: stop
    _serve_passes(theirs, settings)
    return ours.recv()


def test_an_inference_process_serves_only_the_models_the_service_lists(tmp_path: Path, sigint_kept: None) -> None:
    assert _start(tmp_path, None)[0] == "ready"  # an empty folder: the builtins
    listed = {"cvm": "builtin", "cvm-s": "builtin", "lr": "builtin"}
    assert _start(tmp_path, listed)[0] == "ready"
    status, message = _start(tmp_path, {**listed, "wagdat": "ec0c2238696f"})  # the folder lost a model since
    assert status == "error"
    assert (
        str(message)
        == f"the model folder {tmp_path} changed since the service started (wagdat): restart the service to serve it"
    )
