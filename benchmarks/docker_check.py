"""The container image end to end: does ``docker/Dockerfile``'s image serve what this checkout serves?

    python benchmarks/docker_check.py [--engine docker|podman] [--image wagdat] [--requests 50] [--compose]

Needs a container engine and the image built from this checkout (README.md, "In a container"). Starts the image as
``docker/compose.yaml`` runs the service (read-only root, a tmpfs on /tmp) on a free loopback port, beside
``wagdat serve`` of this checkout on the same models, and checks, printing one line per check:

1. readiness: seconds from ``run`` to ``/readyz`` 200, and the image's health check passing;
2. it runs as the image's non-root user (uid 10001);
3. ``/v1/models`` lists the same models with the same versions (content hashes) as this checkout's service;
4. the same seeded request of one scene with 32 vehicles, K = 20, gives the same samples from both (to 1e-3 m);
5. bad input is a 422 that names the problem (a NaN coordinate, a body that is not JSON);
6. latency: ``--requests`` rounds of one request to each, alternating: p50 of each (informational);
7. SIGTERM (``ENGINE stop``) while a large request is being answered: that request still gets its 200, and the
   container exits with code 0;
8. the image with two inference processes (``WAGDAT_WORKERS=2``): a 64-scene request and two small ones answered,
   each process running at least one of the passes;
9. with ``--compose``: ``docker/compose.yaml`` brought up without a build, the co-simulation client runs the
   roundabout against the service over the compose network, and its report (``results.json``) is copied out of
   its volume and read.

Exits 1 when a check fails. Prints what it measured; nothing is written but a temporary folder, removed at the end.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx
from service_latency import free_port, scene_request, start_server, stop_server

from wagdat.client import ServiceClient

REPO = Path(__file__).resolve().parents[1]
IMAGE_UID = "10001"
SAME_SAMPLES_M = 1e-3
COMPOSE_TIMEOUT_S = 900
READY_TIMEOUT_S = 180


class Checks:
    """Collects PASS/FAIL lines; ``failed`` says whether any failed."""

    def __init__(self) -> None:
        self.failed = False

    def __call__(self, ok: bool, what: str, detail: str = "") -> bool:
        self.failed |= not ok
        print(f"{'PASS' if ok else 'FAIL'}  {what}{f': {detail}' if detail else ''}", flush=True)
        return ok


def engine_run(engine: str, *args: str, timeout: float = 600, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run([engine, *args], capture_output=True, text=True, timeout=timeout, check=check)


def logs(engine: str, container: str) -> str:
    """The tail of a container's output (its stdout and stderr)."""
    r = engine_run(engine, "logs", container, check=False)
    return (r.stdout + r.stderr)[-3000:]


def healthy(engine: str, name: str, timeout_s: float) -> tuple[bool, str]:
    """Whether the image's HEALTHCHECK passes: Docker's own status, or (podman, whose timers need systemd) one run."""
    if engine.endswith("podman"):
        r = engine_run(engine, "healthcheck", "run", name, check=False)
        return r.returncode == 0, (r.stdout + r.stderr).strip() or "healthy"
    deadline = time.monotonic() + timeout_s
    status = ""
    while time.monotonic() < deadline:
        status = engine_run(engine, "inspect", "--format", "{{.State.Health.Status}}", name).stdout.strip()
        if status in ("healthy", "unhealthy"):
            break
        time.sleep(1)
    return status == "healthy", status


def samples(body: dict[str, Any]) -> list[float]:
    return [x for scene in body["scenes"] for a in scene["agents"] for s in a["samples"] for p in s for x in p]


def p50_ms(client: httpx.Client, urls: list[str], payload: dict[str, Any], rounds: int) -> list[float]:
    """Per URL, the median of ``rounds`` sequential requests sent alternately (after 3 to warm up)."""
    times: list[list[float]] = [[] for _ in urls]
    for r in range(rounds + 3):
        for i, url in enumerate(urls):
            t0 = time.perf_counter()
            client.post(f"{url}/predict", json=payload).raise_for_status()
            if r >= 3:
                times[i].append((time.perf_counter() - t0) * 1000)
    return [statistics.median(t) for t in times]


def check_compose(engine: str, compose: list[str], checks: Checks, tmp: Path) -> None:
    """Bring docker/compose.yaml up (no build: its image ``wagdat:latest``), wait for the co-simulation client to
    finish (at most ``COMPOSE_TIMEOUT_S``), read its report; the project is taken down before and after."""
    base = [*compose, "-f", str(REPO / "docker" / "compose.yaml")]
    subprocess.run([*base, "down", "-v", "-t", "40"], capture_output=True, text=True)  # what a past run left
    t0 = time.monotonic()
    try:
        try:
            up = subprocess.run(
                [*base, "up", "--no-build", "--abort-on-container-exit"],
                capture_output=True,
                text=True,
                timeout=COMPOSE_TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            checks(False, "compose: up", f"still running after {COMPOSE_TIMEOUT_S} s")
            return
        took = time.monotonic() - t0
        ids = engine_run(
            engine,
            "ps",
            "-a",
            "-q",
            "--filter",
            "label=com.docker.compose.project=wagdat",
            "--filter",
            "label=com.docker.compose.service=cosim",
        ).stdout.split()
        if not checks(len(ids) == 1, "compose: one co-simulation container", f"{len(ids)} found"):
            print(up.stdout[-3000:], up.stderr[-3000:])
            return
        code = engine_run(engine, "inspect", "--format", "{{.State.ExitCode}}", ids[0]).stdout.strip()
        if not checks(code == "0", "compose: the co-simulation client exited 0", f"code {code}, {took:.0f} s up"):
            print(logs(engine, ids[0]))
            return
        engine_run(engine, "cp", f"{ids[0]}:/out/results.json", str(tmp / "results.json"))
        res = json.loads((tmp / "results.json").read_text())
        scored = {m: d["counts"]["scored"] for m, d in res["per_model"].items()}
        ade = {m: round(d["per_horizon"]["5.0"]["min_ade"], 3) for m, d in res["per_model"].items()}
        checks(
            res["network"] == "roundabout" and all(n > 0 for n in scored.values()),
            "compose: the report from the client's volume",
            f"network {res['network']}, scored {scored}, minADE at 5 s {ade}",
        )
    finally:
        subprocess.run([*base, "down", "-v", "-t", "40"], capture_output=True, text=True)


def ready_after_s(url: str, since: float, timeout_s: float = READY_TIMEOUT_S) -> float:
    """Seconds from ``since`` until ``url``'s ``/readyz`` answers 200; ``inf`` after ``timeout_s``."""
    with ServiceClient(url, connect_timeout_s=1.0, retries=0) as probe:
        return time.monotonic() - since if probe.wait_ready(timeout_s, poll_s=0.2) else math.inf


def check_serving(client: httpx.Client, url: str, host_url: str, requests: int, checks: Checks) -> None:
    """The container's service against the host's: models, samples, bad input, latency."""
    payload = {**scene_request("wagdat", agents=32, k=20), "seed": 7}
    mine = {m["name"]: m["version"] for m in client.get(f"{url}/v1/models").json()["models"]}
    ours = {m["name"]: m["version"] for m in client.get(f"{host_url}/v1/models").json()["models"]}
    checks(mine == ours, "the same models and versions", ", ".join(f"{k} {v}" for k, v in mine.items()))

    a, b = (client.post(f"{u}/predict", json=payload) for u in (url, host_url))
    if checks(a.status_code == b.status_code == 200, "POST /predict", f"{a.status_code} / {b.status_code}"):
        diff = max(abs(x - y) for x, y in zip(samples(a.json()), samples(b.json()), strict=True))
        checks(diff <= SAME_SAMPLES_M, "the same samples as this checkout's service", f"max |diff| {diff:.2e} m")

    nan = json.dumps(payload).replace("[0.0, 0.0, 0.0]", "[NaN, 0.0, 0.0]", 1)
    for what, body in (("a NaN coordinate", nan), ("a body that is not JSON", "{")):
        r = client.post(f"{url}/predict", content=body, headers={"content-type": "application/json"})
        checks(r.status_code == 422, f"{what}: 422", r.text[:120])

    inside, outside = p50_ms(client, [url, host_url], payload, requests)
    print(f"INFO  p50 over {requests} requests: container {inside:.1f} ms, host {outside:.1f} ms", flush=True)


def big_request(scenes: int = 64) -> dict[str, Any]:
    """The 32-vehicle benchmark scene ``scenes`` times in one request (a forward pass of seconds)."""
    payload = scene_request("wagdat", agents=32, k=20)
    return {**payload, "scenes": payload["scenes"] * scenes}


def run_service(engine: str, image: str, name: str, *env: str) -> str:
    """Start ``image`` as ``name``, as the compose file runs the service (read-only root, a tmpfs on /tmp, one torch
    thread, plus ``env``'s ``KEY=VALUE``s), on a free loopback port; returns its URL (not waited for)."""
    port = free_port()
    run = ["run", "-d", "--name", name, "--read-only", "--tmpfs", "/tmp", "-p", f"127.0.0.1:{port}:8000"]
    for setting in ("WAGDAT_TORCH_THREADS=1", *env):
        run += ["-e", setting]
    engine_run(engine, *run, image)
    return f"http://127.0.0.1:{port}"


def check_stop(engine: str, name: str, client: httpx.Client, url: str, checks: Checks) -> None:
    """``ENGINE stop`` while a 64-scene request is in the service: it is answered, and the container exits 0."""
    big = big_request()
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pending = pool.submit(client.post, f"{url}/predict", json=big)
        time.sleep(0.3)  # the request is in the service
        t0 = time.monotonic()
        stop = engine_run(engine, "stop", "-t", "40", name, check=False)
        stopped_s = time.monotonic() - t0
        answer = pending.result(timeout=60)
    code = engine_run(engine, "inspect", "--format", "{{.State.ExitCode}}", name).stdout.strip()
    own = answer.headers.get("server-timing", "?")
    checks(
        answer.status_code == 200,
        "SIGTERM: the request in flight answered",
        f"{answer.status_code} ({len(big['scenes'])} scenes, {own}), stopped in {stopped_s:.1f} s",
    )
    checks(code == "0" and stop.returncode == 0, "SIGTERM: the container exited 0", f"code {code}")


def check_container(engine: str, image: str, model_dir: Path, requests: int, checks: Checks, tmp: Path) -> None:
    """Run ``image`` as the compose file runs the service, beside this checkout's ``wagdat serve``."""
    name = f"wagdat-check-{int(time.time())}"
    host, host_url = start_server(model_dir, True, 1, tmp / "host.log", 16)
    with httpx.Client(timeout=60, trust_env=False) as client:
        try:
            t0 = time.monotonic()
            url = run_service(engine, image, name)
            ready_s = ready_after_s(url, t0)
            if not checks(ready_s < math.inf, "ready", f"/readyz 200 {ready_s:.1f} s after run"):
                print(logs(engine, name))
                return
            ok, status = healthy(engine, name, 60)
            checks(ok, "the image's health check", status)
            uid = engine_run(engine, "exec", name, "id", "-u").stdout.strip()
            checks(uid == IMAGE_UID, "non-root user", f"uid {uid}")
            check_serving(client, url, host_url, requests, checks)
            check_stop(engine, name, client, url, checks)
        finally:
            engine_run(engine, "rm", "-f", name, check=False)
            stop_server(host)


def check_workers(engine: str, image: str, checks: Checks) -> None:
    """The image with two inference processes (``WAGDAT_WORKERS=2``): a 64-scene request answered, both used."""
    name = f"wagdat-check-workers-{int(time.time())}"
    small = scene_request("wagdat", agents=32, k=20)
    try:
        url = run_service(engine, image, name, "WAGDAT_WORKERS=2")
        with httpx.Client(timeout=120, trust_env=False) as client:
            ready_s = ready_after_s(url, time.monotonic())
            if not checks(ready_s < math.inf, "two inference processes: ready", f"after {ready_s:.1f} s"):
                print(logs(engine, name))
                return
            codes = [client.post(f"{url}/predict", json=body).status_code for body in (big_request(), small, small)]
            passes = [
                float(line.rsplit(" ", 1)[1])
                for line in client.get(f"{url}/metrics").text.splitlines()
                if line.startswith("wagdat_inference_process_passes_total{")
            ]
        checks(
            codes == [200, 200, 200] and len(passes) == 2 and min(passes) > 0,
            "two inference processes: a 64-scene request and two more answered, both processes used",
            f"answers {codes}, passes per process {passes}",
        )
    finally:
        engine_run(engine, "rm", "-f", name, check=False)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--engine", default=shutil.which("docker") and "docker" or "podman", help="docker or podman")
    p.add_argument("--image", default="wagdat")
    p.add_argument("--model-dir", type=Path, default=REPO / "models", help="what the image holds (for the host)")
    p.add_argument("--requests", type=int, default=50, help="rounds of the latency comparison")
    p.add_argument("--compose", action="store_true", help="also bring docker/compose.yaml up")
    p.add_argument("--compose-command", help='default: "docker compose" for docker, "podman-compose" for podman')
    args = p.parse_args()
    compose = args.compose_command or ("podman-compose" if args.engine.endswith("podman") else "docker compose")
    checks = Checks()
    with tempfile.TemporaryDirectory() as tmp:
        check_container(args.engine, args.image, args.model_dir, args.requests, checks, Path(tmp))
        check_workers(args.engine, args.image, checks)
        if args.compose:
            check_compose(args.engine, compose.split(), checks, Path(tmp))
    print("all checks passed" if not checks.failed else "some checks FAILED", flush=True)
    sys.exit(1 if checks.failed else 0)


if __name__ == "__main__":
    main()
