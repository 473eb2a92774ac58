"""Latency, throughput and overload behaviour of the prediction service over loopback HTTP.

    python benchmarks/service_latency.py [--model-dir models] [--model wagdat] [--requests 100] [--duration 10]
        [--overload-duration 30] [--threads 1]

Starts ``wagdat serve`` as a subprocess (twice: dynamic batching on, then off), then measures:

1. one request of one scene with 32 vehicles, K = 20, sent one after another: p50 and p99 latency over HTTP,
   the service's own time (``Server-Timing``), and the ratio of the p50 to the in-process forward pass
   (``Predictor.predict`` on the same converted batch, in this process, same torch threads), for the answer's
   samples as JSON lists (the default) and as base64 (``samples_encoding``, what the co-simulation asks for).
   They alternate, one request of each then one forward pass, while the server is idle between its requests: a
   ratio of two phases run one after the other moved with the machine's speed between them (1.22 / 1.50 / 1.31
   in three runs of session 25);
2. 16 concurrent clients sending that request for ``--duration`` seconds: agents predicted per second, with and
   without dynamic batching;
3. an open-loop load of 4x the sustainable request rate (the batched throughput of step 2) for
   ``--overload-duration`` seconds: the answers by status (only 200 and 503 expected), the p50/p99 latency of the
   200s, and whether the process is alive and ready afterwards.

Without a checkpoint in ``--model-dir`` a freshly initialised ``wagdat`` model (untrained: the same compute) is
written to a temporary folder and served. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx
import torch

REPO = Path(__file__).resolve().parents[1]
SETUP = {"dt": 0.5, "history_steps": 4, "horizon_steps": 10, "kind": "vehicle"}


def scene_request(model: str, agents: int = 32, k: int = 20) -> dict[str, Any]:
    hist = []
    for a in range(agents):
        lane, pos = divmod(a, 8)
        hist.append(
            {
                "agent_id": f"veh{a}",
                "kind": "vehicle",
                "length": 4.5,
                "width": 1.8,
                "history": [[pos * 12.0 + t * 5.0, lane * 3.5, 0.0] for t in range(4)],
            }
        )
    return {"model": model, "num_samples": k, "scenes": [{"scene_id": "bench", "agents": hist}]}


def percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q / 100 * (len(s) - 1))))]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(
    model_dir: Path, batching: bool, threads: int, log: Path, max_queue: int, tree: Path | None = None
) -> tuple[subprocess.Popen[bytes], str]:
    """``wagdat serve`` on a free loopback port, once ready; with ``tree``, importing ``service`` and ``wagdat``
    from that folder (first on ``PYTHONPATH``, and the working directory) instead of this checkout."""
    port = free_port()
    env = {
        **os.environ,
        **({"PYTHONPATH": os.pathsep.join(filter(None, [str(tree), os.environ.get("PYTHONPATH")]))} if tree else {}),
        "WAGDAT_BATCHING": "true" if batching else "false",
        "WAGDAT_TORCH_THREADS": str(threads),
        # A short queue bounds the wait of an accepted request (queue x forward pass); past it: 503.
        "WAGDAT_MAX_QUEUE": str(max_queue),
        "WAGDAT_MAX_IN_FLIGHT": str(2 * max_queue + 16),
    }
    cmd = [sys.executable, "-m", "wagdat.cli", "serve", "--port", str(port), "--model-dir", str(model_dir)]
    cmd += ["--log-level", "warning"]
    with log.open("wb") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=tree)
    return proc, wait_ready(proc, f"http://127.0.0.1:{port}", log, f"the server of {tree}" if tree else "server")


def wait_ready(proc: subprocess.Popen[bytes], url: str, log: Path, what: str = "server") -> str:
    """``url`` once its ``/readyz`` answers 200 (at most 180 s); exits with the log's tail if the process dies."""
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"{what} exited with {proc.returncode}: {log.read_text()[-3000:]}")
        try:
            if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                return url
        except httpx.TransportError:
            pass
        time.sleep(0.2)
    proc.kill()
    raise SystemExit(f"{what} not ready in 180 s")


def stop_server(proc: subprocess.Popen[bytes]) -> int:
    proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(60)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


def in_process_forward(model_dir: Path, model: str, payload: dict[str, Any], threads: int) -> Callable[[], float]:
    """A function that runs the service's forward pass on ``payload`` in this process and returns its ms."""
    from service.convert import scenes_to_batch
    from service.registry import load_registry
    from service.schemas import PredictRequest

    torch.set_num_threads(threads)
    served = load_registry(model_dir, True, model).models[model]
    req = PredictRequest.model_validate(payload)
    conv = scenes_to_batch(req.scenes, served.info, served.context_maps, served.patch_spec)

    def forward() -> float:
        with torch.inference_mode():
            start = time.perf_counter()
            served.predictor.predict(conv.batch, req.num_samples, horizon_steps=served.info.horizon_steps)
            return (time.perf_counter() - start) * 1000

    return forward


def interleaved_latency_ms(
    url: str, payloads: dict[str, dict[str, Any]], forward: Callable[[], float], n: int
) -> tuple[dict[str, list[float]], dict[str, list[float]], list[float]]:
    """``n`` rounds (after 3 to warm up) of one sequential request per payload, then one in-process forward pass:
    per payload the requests' latency at the client and their ``Server-Timing``, and the forward passes' times, ms.
    The client reads each answer's body but does not parse it (parsing is the client's work, not the service's)."""
    http: dict[str, list[float]] = {name: [] for name in payloads}
    server: dict[str, list[float]] = {name: [] for name in payloads}
    fwd: list[float] = []
    with httpx.Client(timeout=60) as c:
        for i in range(n + 3):
            for name, payload in payloads.items():
                start = time.perf_counter()
                response = c.post(f"{url}/predict", json=payload)
                elapsed = (time.perf_counter() - start) * 1000
                response.raise_for_status()
                own = server_ms(response)
                if i >= 3:
                    http[name].append(elapsed)
                    if own is not None:
                        server[name].append(own)
            forward_ms = forward()
            if i >= 3:
                fwd.append(forward_ms)
    return http, server, fwd


async def closed_loop(url: str, payload: dict[str, Any], clients: int, duration: float) -> tuple[float, float]:
    """``clients`` clients, each sending the next request when its answer arrives; returns (req/s, agents/s)."""
    agents = sum(len(s["agents"]) for s in payload["scenes"])
    done = 0
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(timeout=120, limits=limits) as c:
        stop = time.monotonic() + duration

        async def client() -> None:
            nonlocal done
            while time.monotonic() < stop:
                r = await c.post(f"{url}/predict", json=payload)
                if r.status_code == 200:
                    done += 1

        start = time.monotonic()
        await asyncio.gather(*(client() for _ in range(clients)))
        elapsed = time.monotonic() - start
    return done / elapsed, done * agents / elapsed


def server_ms(response: httpx.Response) -> float | None:
    """The service's own time (``Server-Timing: app;dur=MS``), or ``None`` without the header."""
    value = response.headers.get("server-timing", "")
    _, _, dur = value.partition("dur=")
    return float(dur) if dur else None


async def open_loop(url: str, payload: dict[str, Any], rate: float, duration: float) -> dict[str, Any]:
    """Requests started at ``rate`` per second whatever the answers.

    Returns the statuses, the client-side latencies of the 200s (``ok_ms``: includes the client's own queueing
    for a connection) and the server's own time of the 200s and the 503s (``Server-Timing``).
    """
    statuses: dict[str, int] = {}
    ok_ms: list[float] = []
    server: dict[str, list[float]] = {"200": [], "503": []}
    # Idle connections expire on the client first (2 s, the server keeps them 75 s): no reuse of a socket the
    # server is closing.
    limits = httpx.Limits(max_connections=512, max_keepalive_connections=512, keepalive_expiry=2.0)
    async with httpx.AsyncClient(timeout=120, limits=limits) as c:

        async def one() -> None:
            start = time.perf_counter()
            try:
                r = await c.post(f"{url}/predict", json=payload)
                key = str(r.status_code)
                if r.status_code == 200:
                    ok_ms.append((time.perf_counter() - start) * 1000)
                ms = server_ms(r)
                if ms is not None and key in server:
                    server[key].append(ms)
            except httpx.HTTPError as exc:
                key = type(exc).__name__
            statuses[key] = statuses.get(key, 0) + 1

        tasks = []
        start = time.monotonic()
        i = 0
        while (now := time.monotonic()) < start + duration:
            due = start + i / rate
            if due > now:
                await asyncio.sleep(due - now)
            tasks.append(asyncio.create_task(one()))
            i += 1
        await asyncio.gather(*tasks)
    return {"statuses": statuses, "ok_ms": ok_ms, "server_ms": server, "sent": i}


def ensure_model_dir(model_dir: Path | None, tmp: Path) -> tuple[Path, str]:
    if model_dir is not None and any(model_dir.glob("*.pt")):
        return model_dir, "checkpoints of " + str(model_dir)
    from wagdat.baselines import MMMLP
    from wagdat.checkpoint import save_model
    from wagdat.model import SocialWaGDAT

    torch.manual_seed(0)
    save_model(tmp / "wagdat.pt", "wagdat", SocialWaGDAT.from_config({}, dict(SETUP)))
    save_model(tmp / "mm-mlp.pt", "mm-mlp", MMMLP.from_config({}, dict(SETUP)))
    return tmp, "untrained, default config, written to a temporary folder"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model-dir", type=Path, default=REPO / "models")
    p.add_argument("--model", default="wagdat")
    p.add_argument("--requests", type=int, default=100, help="sequential requests for p50/p99")
    p.add_argument("--clients", type=int, default=16)
    p.add_argument("--duration", type=float, default=10.0, help="seconds of each closed-loop throughput run")
    p.add_argument("--overload-duration", type=float, default=30.0)
    p.add_argument("--threads", type=int, default=1, help="torch threads, in the server and in-process")
    p.add_argument("--max-queue", type=int, default=8, help="WAGDAT_MAX_QUEUE of the server")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        model_dir, source = ensure_model_dir(args.model_dir if args.model_dir.exists() else None, tmp)
        payload = scene_request(args.model)
        rows: list[tuple[str, str]] = [("model", f"{args.model} ({source})"), ("torch threads", str(args.threads))]
        rows.append(("max queue", str(args.max_queue)))

        proc, url = start_server(
            model_dir, batching=True, threads=args.threads, log=tmp / "on.log", max_queue=args.max_queue
        )
        try:
            forward_fn = in_process_forward(model_dir, args.model, payload, args.threads)
            payloads = {"list": payload, "base64": {**payload, "samples_encoding": "base64"}}
            lat, own, fwd = interleaved_latency_ms(url, payloads, forward_fn, args.requests)
            forward = statistics.median(fwd)
            rows.append(("in-process forward pass (median, alternating)", f"{forward:.1f} ms"))
            for name, label in (("list", "samples as lists (the default)"), ("base64", "samples as base64")):
                p50, p99 = percentile(lat[name], 50), percentile(lat[name], 99)
                target = " (target <= 1.3)" if name == "list" else ""
                rows += [
                    (f"1 scene x 32 vehicles, K=20, {label}: HTTP p50 / p99", f"{p50:.1f} ms / {p99:.1f} ms"),
                    (
                        f"{label}: the service's own time p50 (Server-Timing)",
                        f"{percentile(own[name], 50):.1f} ms" if own[name] else "-",
                    ),
                    (f"{label}: p50 / forward ratio{target}", f"{p50 / forward:.2f}"),
                ]
            rps_on, aps_on = asyncio.run(closed_loop(url, payload, args.clients, args.duration))
            overload = asyncio.run(open_loop(url, payload, 4 * rps_on, args.overload_duration))
            alive = proc.poll() is None
            health = httpx.get(f"{url}/healthz", timeout=10).status_code if alive else None
            ready = httpx.get(f"{url}/readyz", timeout=10).status_code if alive else None
        finally:
            code_on = stop_server(proc)
        proc, url = start_server(
            model_dir, batching=False, threads=args.threads, log=tmp / "off.log", max_queue=args.max_queue
        )
        try:
            rps_off, aps_off = asyncio.run(closed_loop(url, payload, args.clients, args.duration))
        finally:
            stop_server(proc)

        ok = overload["ok_ms"]
        srv = overload["server_ms"]
        statuses = overload["statuses"]
        rows += [
            (f"{args.clients} clients, batching on: agents/s", f"{aps_on:.0f} ({rps_on:.1f} req/s)"),
            (f"{args.clients} clients, batching off: agents/s", f"{aps_off:.0f} ({rps_off:.1f} req/s)"),
            ("batching speed-up", f"{aps_on / aps_off:.2f}x" if aps_off else "n/a"),
            (
                f"overload {4 * rps_on:.1f} req/s for {args.overload_duration:.0f} s: answers",
                ", ".join(f"{k}: {v}" for k, v in sorted(statuses.items())) + f" (sent {overload['sent']})",
            ),
            ("overload: only 200 and 503", str(set(statuses) <= {"200", "503"})),
            (
                "overload: 200s p50 / p99 (client side)",
                f"{percentile(ok, 50):.0f} ms / {percentile(ok, 99):.0f} ms" if ok else "no 200",
            ),
            (
                "overload: server's own time, 200s p50 / p99",
                f"{percentile(srv['200'], 50):.0f} ms / {percentile(srv['200'], 99):.0f} ms" if srv["200"] else "-",
            ),
            (
                "overload: server's own time, 503s p50 / p99",
                f"{percentile(srv['503'], 50):.1f} ms / {percentile(srv['503'], 99):.1f} ms" if srv["503"] else "-",
            ),
            ("after overload: alive, /healthz, /readyz", f"{alive}, {health}, {ready}"),
            ("exit code after SIGTERM", str(code_on)),
        ]
    width = max(len(k) for k, _ in rows)
    print(f"| {'measure':<{width}} | value |")
    print(f"|{'-' * (width + 2)}|-------|")
    for k, v in rows:
        print(f"| {k:<{width}} | {v} |")


if __name__ == "__main__":
    main()
