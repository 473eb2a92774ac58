"""Inference processes (``WAGDAT_WORKERS`` > 1): one HTTP process, N processes that run the forward passes.

Each inference process is spawned with the service's settings, loads every model itself, warms it up, and then
runs one merged forward pass at a time for the batcher (``ServedModel.predict_scenes`` on the scenes it is sent
through a pipe). The batcher hands each pass to whichever process is free, the longest idle first, so the passes
spread over the processes whatever connections the requests come on: a co-simulation's three connections no longer
land two or three on one process while another idles (with uvicorn's own worker processes, each owning the
connections it accepted, one of five roundabout runs put all three on one worker: 14.9x real time against 22-23x,
``benchmarks/cosim_speed.py``). The HTTP process keeps one set of metrics for the whole service.

A process that dies mid-pass (killed, out of memory) fails that pass's requests with ``InferenceProcessDied``
(the route answers 503) and is replaced in the background while the others serve on.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import queue
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from service.schemas import SceneInput
from wagdat.errors import UserError

logger = logging.getLogger(__name__)

_START_TIMEOUT_S = 600.0  # loading and warming up every model; a process silent for longer is given up


class InferenceProcessDied(RuntimeError):
    """The inference process running a pass exited before answering."""


@dataclass(frozen=True)
class ProcessSettings:
    """What an inference process needs to load and run the models (plain values: it crosses a process spawn)."""

    model_dir: Path
    must_exist: bool
    default_model: str
    models: tuple[str, ...] | None
    torch_threads: int
    retain_freed_memory: bool
    versions: dict[str, str] | None = None  # the HTTP process's models: name -> version; a process loading others quits


def init_inference_thread(threads: int, retain_memory: bool) -> None:
    """torch's threads and the allocator's retention for the thread (or process) that runs the forward passes."""
    import torch

    from wagdat.memory import retain_freed_memory

    if threads > 0:
        torch.set_num_threads(threads)
    if retain_memory and not retain_freed_memory():
        logger.info("retain_freed_memory: not glibc's malloc here; freed memory goes back to the system")


def _serve_passes(conn: Connection, settings: ProcessSettings) -> None:
    """The inference process: load, warm up, say ready (or why not), then answer passes until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the HTTP process stops us
    from service.registry import load_registry

    try:
        init_inference_thread(settings.torch_threads, settings.retain_freed_memory)
        registry = load_registry(settings.model_dir, settings.must_exist, settings.default_model, settings.models)
        found = {name: model.info.version for name, model in registry.models.items()}
        if settings.versions is not None and found != settings.versions:
            # A process started later (a replacement) reads the folder as it is then; answering with other
            # models than the ones the service lists and reports versions of would be wrong.
            changed = sorted(
                n for n in found.keys() | settings.versions.keys() if found.get(n) != settings.versions.get(n)
            )
            raise UserError(
                f"the model folder {settings.model_dir} changed since the service started ({', '.join(changed)}): "
                "restart the service to serve it"
            )
        registry.warm_up()
    except Exception as exc:  # the reason goes to the HTTP process, which reports it in one line
        message = str(exc) if isinstance(exc, UserError) else f"warm-up failed: {type(exc).__name__}: {exc}"
        conn.send(("error", message))
        return
    conn.send(("ready", os.getpid()))
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return  # the HTTP process is gone
        if job is None:
            return
        name, scenes, num_samples, horizon_steps, seeds, sample_select, mode = job
        try:
            model = registry.models[name]
            out = model.predict_scenes(scenes, num_samples, horizon_steps, seeds, sample_select, mode)
            conn.send(("ok", out))
        except Exception as exc:
            try:
                conn.send(("raised", exc))
            except Exception:  # an exception that does not pickle: its type and message instead
                conn.send(("raised", RuntimeError(f"{type(exc).__name__}: {exc}")))


class _Process:
    """One inference process and the parent's end of its pipe."""

    def __init__(self, index: int, settings: ProcessSettings) -> None:
        ctx = multiprocessing.get_context("spawn")  # never fork a process that holds torch's thread pools
        self.index = index
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_serve_passes, args=(child, settings), name=f"wagdat-inference-{index}", daemon=True
        )
        self.process.start()
        child.close()

    def wait_ready(self, timeout_s: float) -> None:
        if not self.conn.poll(timeout_s):
            self.stop(0.0)
            raise UserError(f"inference process {self.index} did not load its models within {timeout_s:.0f} s")
        try:
            status, payload = self.conn.recv()
        except (EOFError, OSError):
            self.process.join(5.0)
            raise UserError(
                f"inference process {self.index} exited while loading the models (exit code {self.process.exitcode})"
            ) from None
        if status != "ready":
            self.stop(5.0)
            raise UserError(str(payload))

    def stop(self, timeout_s: float) -> None:
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)
        self.process.join(timeout_s)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(5.0)
        self.conn.close()


class InferencePool:
    """N inference processes; ``predict`` (blocking, from one of N threads) runs a pass on a free one.

    Args:
        settings: what each process loads.
        size: the number of processes.
        on_pass: called with a process's index after each pass it answered (the service counts them).
    """

    def __init__(self, settings: ProcessSettings, size: int, on_pass: Callable[[int], None] | None = None) -> None:
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size}")
        self.settings = settings
        self.size = size
        self._on_pass = on_pass
        self._free: queue.Queue[_Process] = queue.Queue()  # FIFO: the longest idle process takes the next pass
        self._all: list[_Process] = []
        self._lock = threading.Lock()
        self._closed = False

    def start(self) -> None:
        """Spawn every process (they load in parallel) and wait until each is ready; ``UserError`` says why not."""
        cores = os.cpu_count() or 1
        threads = self.settings.torch_threads or cores  # 0: torch's default, one per core
        if self.size * threads > cores:
            logger.warning(
                "%d inference processes x %d torch thread(s) on %d cores: the passes will contend for them "
                "(set WAGDAT_TORCH_THREADS, or fewer --workers; each process also holds every served model in memory)",
                self.size,
                threads,
                cores,
            )
        started = time.perf_counter()
        procs = [_Process(i, self.settings) for i in range(self.size)]
        self._all = procs
        try:
            for proc in procs:
                proc.wait_ready(max(1.0, _START_TIMEOUT_S - (time.perf_counter() - started)))
        except BaseException:
            self.close()
            raise
        for proc in procs:
            self._free.put(proc)
        logger.info("%d inference processes ready in %.1f s", self.size, time.perf_counter() - started)

    def predict(
        self,
        name: str,
        scenes: list[SceneInput],
        num_samples: int,
        horizon_steps: int,
        seeds: Sequence[tuple[int | None, int]] | None,
        sample_select: str | None,
        mode: str = "sample",
    ) -> list[dict[str, Any]]:
        """``ServedModel.predict_scenes`` of model ``name`` in a free inference process (waits for one)."""
        try:
            proc = self._free.get(timeout=_START_TIMEOUT_S)  # at once, unless every process is being replaced
        except queue.Empty:
            raise InferenceProcessDied("no inference process is running") from None
        try:
            proc.conn.send((name, scenes, num_samples, horizon_steps, seeds, sample_select, mode))
            status, payload = proc.conn.recv()
        except (EOFError, OSError) as exc:
            code = proc.process.exitcode
            threading.Thread(target=self._replace, args=(proc,), name="wagdat-inference-restart", daemon=True).start()
            raise InferenceProcessDied(
                f"the inference process running this request exited (exit code {code}); another is starting"
            ) from exc
        self._free.put(proc)
        if self._on_pass is not None:
            self._on_pass(proc.index)
        if status == "raised":
            raise payload
        return payload

    def _replace(self, dead: _Process) -> None:
        """A fresh process in the place of one that died (loading takes seconds; the others serve meanwhile)."""
        logger.error("inference process %d exited (exit code %s): starting another", dead.index, dead.process.exitcode)
        dead.stop(0.0)
        with self._lock:
            if self._closed:
                return
            fresh = _Process(dead.index, self.settings)
            self._all[dead.index] = fresh
        try:
            fresh.wait_ready(_START_TIMEOUT_S)
        except UserError as exc:  # the others keep serving; this slot stays empty
            logger.error("inference process %d could not be restarted: %s", dead.index, exc)
            return
        self._free.put(fresh)

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop every process (after the pass it is running)."""
        with self._lock:
            self._closed = True
            procs = list(self._all)
        for proc in procs:
            proc.stop(timeout_s)
