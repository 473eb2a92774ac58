"""``wagdat demo``: the README's first command.

Starts ``wagdat serve`` as a real subprocess on a free loopback port with the shipped model folder, waits for
``/readyz``, co-simulates the roundabout and the intersection with the wanted models (falling back, with a
warning, to those the service holds), prints the comparison and writes the reports, and stops the service on
every way out (success, error, Ctrl-C).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from sumo_scenarios.cosim import NetworkSource, ServiceClient, run_cosim
from sumo_scenarios.cosim_report import write_report
from wagdat.errors import UserError
from wagdat.io import atomic_write_text

log = logging.getLogger(__name__)

READY_TIMEOUT_S = 120.0  # loading and warming up a checkpoint on 2 busy cores
STOP_TIMEOUT_S = 15.0  # graceful shutdown before SIGKILL
GROUP_EXIT_TIMEOUT_S = 5.0  # how long stop() waits for the SIGKILLed group's processes to be gone (~1.3 s measured)
# Used when none of the wanted models is served: the builtins every service holds.
FALLBACK_MODELS = ("cvm", "lr")
# Predictions once a simulated second (not every 0.5 s model step): consecutive predictions overlap 90 % of their
# horizon, so this halves the service's load at little cost in statistics, and keeps the demo within 5 minutes
# on 2 shared cores (measured: 4 min 13 s with 0.5 s, cvm + lr, 120 s per scenario, on a busy machine).
DEMO_PERIOD_S = 1.0
# torch threads of the service started here (unless WAGDAT_TORCH_THREADS is set): SUMO and the co-simulation
# client keep the other core busy, and a second thread only makes the two contend (measured on the 2-core
# machine with benchmarks/cosim_speed.py, roundabout, pipeline 2, session 5: 16.1x / 16.3x real time with 1,
# 12.5x with 2).
SERVICE_TORCH_THREADS = 1
# Worker processes of the demo's service (unless WAGDAT_WORKERS is set): the co-simulation keeps up to three
# requests on the wire and the demo queries three models, so a second process answers while the first computes;
# each runs SERVICE_TORCH_THREADS thread(s). Measured on the 2-core machine (session 12, `wagdat demo` with
# WAGDAT_WORKERS=1 then 2): real-time factor 30.0x -> 52.9x on RA, 41.1x -> 72.7x on UI.
SERVICE_WORKERS = max(1, min(2, os.cpu_count() or 1))


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _tail(path: Path, lines: int = 5) -> str:
    try:
        text = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    return " | ".join(text[-lines:])


@contextlib.contextmanager
def serve(
    model_dir: Path | None,
    log_path: Path,
    port: int | None = None,
    ready_timeout_s: float = READY_TIMEOUT_S,
    workers: int = 1,
) -> Iterator[str]:
    """Run ``wagdat serve`` on loopback for the duration of the block; yields its base URL.

    The service runs in its own session, so a Ctrl-C reaches this process only, and it is stopped here (SIGTERM,
    then SIGKILL of its process group) however the block ends. It gets ``SERVICE_TORCH_THREADS`` torch threads
    and ``workers`` processes unless the environment sets ``WAGDAT_TORCH_THREADS`` / ``WAGDAT_WORKERS``. A worker
    accepts connections only once it has loaded the models, so requests after readiness never meet one that is
    still starting.

    Args:
        model_dir: ``--model-dir`` (``None``: the service's default, ``<repo>/models``).
        log_path: where the service's output goes.
        port: the port (default: a free one).
        ready_timeout_s: how long to wait for ``/readyz``.
        workers: uvicorn worker processes.

    Raises:
        UserError: the service exited or did not become ready in time (the message quotes its log).
    """
    port = port or free_port()
    cmd = [sys.executable, "-m", "wagdat.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    if model_dir is not None:
        cmd += ["--model-dir", str(model_dir)]
    log_path.parent.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{port}"
    env = {**os.environ}
    env.setdefault("WAGDAT_TORCH_THREADS", str(SERVICE_TORCH_THREADS))
    env.setdefault("WAGDAT_WORKERS", str(workers))
    with open(log_path, "wb") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=env)
    try:
        with ServiceClient(url, connect_timeout_s=1.0, retries=0) as client:
            deadline = time.monotonic() + ready_timeout_s
            while not client.ready():
                if proc.poll() is not None:
                    raise UserError(
                        f"wagdat serve exited with code {proc.returncode} before it was ready: {_tail(log_path)}"
                    )
                if time.monotonic() > deadline:
                    raise UserError(f"wagdat serve was not ready within {ready_timeout_s:.0f} s (log: {log_path})")
                time.sleep(0.2)
        log.info("service ready at %s (pid %d, %s worker process(es))", url, proc.pid, env["WAGDAT_WORKERS"])
        yield url
    finally:
        stop(proc)


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM ``proc`` (graceful shutdown), SIGKILL it if it outlives ``STOP_TIMEOUT_S``, then SIGKILL what is
    left of its process group (its own session, ``serve``): a worker that outlived the supervisor, or
    multiprocessing's resource tracker, which ignores SIGTERM and was seen still running for up to ~1 s after a
    clean shutdown with two workers; it returns once the group is gone (at most ``GROUP_EXIT_TIMEOUT_S`` more: a
    SIGKILLed process is still exiting for a moment after the signal is sent). A process that had already exited is
    left as it is."""
    if proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        proc.wait(5)
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        return
    deadline = time.monotonic() + GROUP_EXIT_TIMEOUT_S
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)  # succeeds while any process of the group remains
        except (ProcessLookupError, PermissionError):
            return
        time.sleep(0.02)


def choose_models(wanted: Sequence[str], served: Sequence[str]) -> tuple[str, ...]:
    """The wanted models the service holds, in the wanted order.

    When some are missing (no trained checkpoint shipped yet), the builtins of ``FALLBACK_MODELS`` the service
    holds are added so there is still a comparison, with a warning that says so.
    """
    have = tuple(m for m in wanted if m in served)
    missing = [m for m in wanted if m not in served]
    if not missing:
        return tuple(have)
    extra = tuple(m for m in FALLBACK_MODELS if m in served and m not in have)
    chosen = have + extra
    if not chosen:
        raise UserError(f"the service serves none of {', '.join(wanted)} nor {', '.join(FALLBACK_MODELS)}")
    log.warning(
        "--models: %s not served (no such checkpoint in the model folder; the service holds %s): comparing %s instead",
        ", ".join(missing),
        ", ".join(served),
        ", ".join(chosen),
    )
    return chosen


def _default_model_dir() -> Path | None:
    from service.settings import DEFAULT_MODEL_DIR

    # An explicit --model-dir must exist for the service; the default may be absent (builtins only).
    return DEFAULT_MODEL_DIR if DEFAULT_MODEL_DIR.is_dir() else None


def run_demo(
    out: Path,
    scenarios: Sequence[str] = ("roundabout", "intersection"),
    models: Sequence[str] = ("wagdat", "mm-mlp", "cvm"),
    duration_s: float = 90.0,
    warmup_s: float = 30.0,
    num_samples: int = 20,
    seed: int = 101,
    model_dir: Path | None = None,
    progress: bool = True,
    period_s: float | None = DEMO_PERIOD_S,
) -> tuple[dict[str, Any], str]:
    """Serve, co-simulate each scenario, write ``out/<scenario>/`` reports and ``out/summary.md``.

    Every option is checked before the service starts (it takes 10 s and writes ``out/service.log``).

    Returns:
        scenario name -> its ``results.json`` content, and the summary's text (the tables).

    Raises:
        UserError: a bad option, or the service failed to start.
    """
    from sumo_scenarios.cosim_commands import cosim_config
    from sumo_scenarios.cosim_report import check_report_folder
    from sumo_scenarios.scenarios import scenario_names

    unknown = [name for name in scenarios if name not in scenario_names()]
    if unknown:
        raise UserError(
            f"--scenarios: unknown scenario {', '.join(map(repr, unknown))} "
            f"(expected one of: {', '.join(scenario_names())})"
        )
    if len(set(scenarios)) != len(scenarios):
        raise UserError(f"--scenarios: a scenario is named twice in {','.join(scenarios)}")
    if model_dir is not None and not Path(model_dir).is_dir():
        raise UserError(f"--model-dir: {model_dir} is not a folder")
    # The service's URL and the models it serves are known once it runs; everything else is checked now.
    configs = [
        cosim_config(
            source=NetworkSource(scenario=name),
            service_url="http://127.0.0.1",
            models=tuple(models),
            num_samples=num_samples,
            duration_s=duration_s,
            warmup_s=warmup_s,
            seed=seed,
            period_s=period_s,
            progress=progress,
        )
        for name in scenarios
    ]
    out = Path(out)
    check_report_folder(out)
    for name in scenarios:
        check_report_folder(out / name)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results: dict[str, Any] = {}
    tables: list[str] = []
    with serve(
        model_dir if model_dir is not None else _default_model_dir(), out / "service.log", workers=SERVICE_WORKERS
    ) as url:
        with ServiceClient(url) as client:
            served = list(client.models())
        chosen = choose_models(models, served)
        for config in configs:
            name = config.source.name
            result = run_cosim(replace(config, service_url=url, models=chosen))
            results[name] = write_report(result, out / name)
            tables.append((out / name / "table.md").read_text())
            if result.interrupted:
                break
    wall = time.perf_counter() - t0
    summary = "\n".join(tables) + f"\nDemo wall time {wall:.0f} s (service start included).\n"
    if set(chosen) != set(models):
        summary += f"\nModels wanted: {', '.join(models)}; served and compared: {', '.join(chosen)}.\n"
    atomic_write_text(out / "summary.md", summary)
    return results, summary
