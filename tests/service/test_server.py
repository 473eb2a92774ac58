"""The real server: ``wagdat serve`` as a subprocess on a free loopback port, with a checkpoint made here.

The checkpoint is a small ``mm-mlp`` (``wagdat.baselines``): loaded through ``wagdat.checkpoint.load_predictor``
like any shipped model. Stochastic samples are checked with the builtin ``cvm-s`` the server adds.
"""

from __future__ import annotations

import importlib.util
import os
import pickle
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
import torch

from service.convert import scenes_to_batch
from service.schemas import PredictRequest
from wagdat.checkpoint import load_predictor, save_model

pytestmark = [pytest.mark.integration, pytest.mark.slow]

SETUP = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6, "kind": "vehicle"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def make_checkpoint(model_dir: Path) -> Path:
    from wagdat.baselines import MMMLP

    torch.manual_seed(0)
    model = MMMLP.from_config({"hidden": 32, "layers": 1, "num_modes": 5}, dict(SETUP))
    path = model_dir / "mm-mlp.pt"
    save_model(path, "mm-mlp", model)
    return path


@dataclass
class Server:
    proc: subprocess.Popen[bytes]
    url: str
    log: Path
    checkpoint: Path


def start(
    model_dir: Path, log: Path, *extra: str, env_extra: dict[str, str] | None = None
) -> tuple[subprocess.Popen[bytes], str]:
    port = free_port()
    env = {**os.environ, "WAGDAT_TORCH_THREADS": "1", "WAGDAT_BATCH_WINDOW_MS": "2", **(env_extra or {})}
    env.pop("WAGDAT_API_TOKEN", None)
    cmd = [sys.executable, "-m", "wagdat.cli", "serve", "--port", str(port), "--model-dir", str(model_dir), *extra]
    with log.open("wb") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env)
    return proc, f"http://127.0.0.1:{port}"


def wait_ready(proc: subprocess.Popen[bytes], url: str, log: Path, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"server exited with {proc.returncode}:\n{log.read_text()}")
        try:
            if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.2)
    raise AssertionError(f"server not ready after {timeout} s:\n{log.read_text()}")


def stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM, then a kill after 30 s."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    root = tmp_path_factory.mktemp("serve")
    (root / "models").mkdir()
    checkpoint = make_checkpoint(root / "models")
    proc, url = start(root / "models", root / "server.log", "--models", "mm-mlp,cvm")  # the filter's CLI path
    try:
        wait_ready(proc, url, root / "server.log")
        yield Server(proc, url, root / "server.log", checkpoint)
    finally:
        stop(proc)


def request(num_scenes: int = 3, agents: int = 4, **kw: Any) -> dict[str, Any]:
    scenes = []
    for s in range(num_scenes):
        scene_agents = []
        for a in range(agents):
            y = 4.0 * a + s
            hist = [[float(t) * (1 + a), y, 0.05 * a] for t in range(5)]  # more points than history_steps
            scene_agents.append({"agent_id": f"v{a}", "kind": "vehicle", "length": 4.5, "history": hist})
        scenes.append({"scene_id": f"scene-{s}", "network": "roundabout", "agents": scene_agents})
    return {"scenes": scenes, **kw}


def test_models_and_batched_prediction_shapes(server: Server) -> None:
    models = httpx.get(f"{server.url}/v1/models").json()
    names = {m["name"]: m for m in models["models"]}
    assert models["default_model"] == "mm-mlp"  # no wagdat.pt: the first vehicle checkpoint
    assert {"mm-mlp", "cvm", "cvm-s", "lr"} <= set(names)
    assert names["mm-mlp"]["version"] == load_predictor(server.checkpoint).info.version
    assert names["cvm"]["version"] == "builtin" and names["cvm"]["horizon_steps"] == 6

    r = httpx.post(f"{server.url}/predict", json=request(num_samples=7, horizon_steps=5), timeout=30)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["model"] == "mm-mlp" and out["num_samples"] == 7 and out["horizon_steps"] == 5
    assert [s["scene_id"] for s in out["scenes"]] == ["scene-0", "scene-1", "scene-2"]
    for scene in out["scenes"]:
        assert scene["context_used"] is False  # mm-mlp holds no context map
        assert [a["agent_id"] for a in scene["agents"]] == ["v0", "v1", "v2", "v3"]
        for agent in scene["agents"]:
            assert torch.tensor(agent["samples"]).shape == (7, 5, 3)


def test_predictions_match_the_in_process_predictor(server: Server) -> None:
    payload = request(num_samples=5)
    served = httpx.post(f"{server.url}/predict", json=payload, timeout=30).json()
    predictor = load_predictor(server.checkpoint)
    parsed = PredictRequest.model_validate(payload)
    batch = scenes_to_batch(parsed.scenes, predictor.info).batch
    with torch.inference_mode():
        local = predictor.predict(batch, 5)  # [B, N, K, T_f, 3]
    remote = torch.tensor(
        [[a["samples"] for a in s["agents"]] for s in served["scenes"]], dtype=torch.float64
    )  # [B, N, K, T_f, 3]
    torch.testing.assert_close(remote, local.double(), atol=1e-4, rtol=0)


def test_seeded_samples_are_reproducible_under_concurrency(server: Server) -> None:
    payload = request(num_scenes=2, agents=3, model="cvm-s", num_samples=6, seed=42)
    with httpx.Client(timeout=30) as c:
        alone = c.post(f"{server.url}/predict", json=payload).json()
        other = c.post(f"{server.url}/predict", json={**payload, "seed": 43}).json()
    assert alone["scenes"] != other["scenes"]  # cvm-s samples: the seed matters

    import concurrent.futures

    def call(p: dict[str, Any]) -> dict[str, Any]:
        return httpx.post(f"{server.url}/predict", json=p, timeout=30).json()

    unseeded = {k: v for k, v in payload.items() if k != "seed"}
    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        results = list(pool.map(call, [payload, unseeded] * 4))
    for seeded in results[::2]:
        assert seeded == alone


def test_generated_openapi_client_calls_predict(server: Server, tmp_path: Path) -> None:
    out = tmp_path / "wagdat_client"
    done = subprocess.run(
        [str(Path(sys.executable).parent / "openapi-python-client"), "generate", "--url", f"{server.url}/openapi.json",
         "--output-path", str(out), "--meta", "none"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    spec = importlib.util.spec_from_file_location(
        "wagdat_client", out / "__init__.py", submodule_search_locations=[str(out)]
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["wagdat_client"] = module
    try:
        spec.loader.exec_module(module)
        from wagdat_client.api.predict import predict_predict_post  # type: ignore[import-not-found]
        from wagdat_client.client import Client  # type: ignore[import-not-found]
        from wagdat_client.models import PredictRequest as GeneratedRequest  # type: ignore[import-not-found]

        client = Client(base_url=server.url, raise_on_unexpected_status=True)
        response = predict_predict_post.sync_detailed(client=client, body=GeneratedRequest.from_dict(request(1, 2)))
        assert response.status_code == 200
        parsed = response.parsed
        assert parsed.model == "mm-mlp" and len(parsed.scenes[0].agents) == 2
        assert len(parsed.scenes[0].agents[0].samples) == 20
    finally:
        for name in [n for n in sys.modules if n == "wagdat_client" or n.startswith("wagdat_client.")]:
            del sys.modules[name]


def test_sigterm_drains_an_in_flight_request_then_exits_zero(tmp_path: Path) -> None:
    (tmp_path / "models").mkdir()
    make_checkpoint(tmp_path / "models")
    proc, url = start(tmp_path / "models", tmp_path / "server.log")
    try:
        wait_ready(proc, url, tmp_path / "server.log")
        port = int(url.rsplit(":", 1)[1])
        body = httpx.Request("POST", f"{url}/predict", json=request(1, 2)).read()
        sock = socket.create_connection(("127.0.0.1", port), timeout=30)
        head = (
            "POST /predict HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\n\r\n"
        )
        sock.sendall(head.encode() + body[:10])  # the request is in flight: its body is still arriving
        deadline = time.monotonic() + 10
        while "wagdat_predict_in_flight 1.0" not in httpx.get(f"{url}/metrics").text:
            assert time.monotonic() < deadline, "the request never reached the app"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.5)
        assert proc.poll() is None, "the server exited with a request in flight"
        sock.sendall(body[10:])
        answer = b""
        while b"\r\n\r\n" not in answer or len(answer.split(b"\r\n\r\n", 1)[1]) < 50:
            chunk = sock.recv(65536)
            if not chunk:
                break
            answer += chunk
        sock.close()
        assert answer.startswith(b"HTTP/1.1 200"), answer[:300]
        assert proc.wait(30) == 0, (tmp_path / "server.log").read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_body_that_stalls_gets_408_and_frees_its_slot(tmp_path: Path) -> None:
    # One /predict slot; a client sends the headers and half its body, then stops: the service answers 408 after
    # the body timeout, closes the connection, and the next request gets the slot.
    (tmp_path / "models").mkdir()
    make_checkpoint(tmp_path / "models")
    env = {"WAGDAT_BODY_TIMEOUT_S": "1.5", "WAGDAT_MAX_IN_FLIGHT": "1"}
    proc, url = start(tmp_path / "models", tmp_path / "server.log", env_extra=env)
    try:
        wait_ready(proc, url, tmp_path / "server.log")
        body = httpx.Request("POST", f"{url}/predict", json=request(1, 2)).read()
        sock = socket.create_connection(("127.0.0.1", int(url.rsplit(":", 1)[1])), timeout=30)
        head = (
            "POST /predict HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\n\r\n"
        )
        sock.sendall(head.encode() + body[:10])
        start_s = time.monotonic()
        deadline = start_s + 10
        while "wagdat_predict_in_flight 1.0" not in httpx.get(f"{url}/metrics").text:
            assert time.monotonic() < deadline, "the request never reached the app"
            time.sleep(0.05)
        held = httpx.post(f"{url}/predict", json=request(1, 2), timeout=30)
        assert held.status_code == 503  # the stalled body holds the one slot
        answer = b""
        while chunk := sock.recv(65536):  # until the server closes the connection
            answer += chunk
        waited = time.monotonic() - start_s
        sock.close()
        assert answer.startswith(b"HTTP/1.1 408"), answer[:300]
        assert b"body_timeout" in answer
        assert 1.0 < waited < 10.0, waited
        after = httpx.post(f"{url}/predict", json=request(1, 2), timeout=30)
        assert after.status_code == 200, after.text
    finally:
        stop(proc)


def failed_start(model_dir: Path, log: Path, *extra: str) -> str:
    """Start a server that must refuse to start: check it exits with 2 and return its log."""
    proc, _ = start(model_dir, log, *extra)
    try:
        code = proc.wait(60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    text = log.read_text()
    assert code == 2, text
    return text


@pytest.mark.parametrize("content", [b"not a checkpoint", b"garbage\n", pickle.dumps(Path("x")), None])
def test_bad_model_dir_fails_start_up_with_one_line(tmp_path: Path, content: bytes | None) -> None:
    model_dir = tmp_path / "models"
    if content is not None:
        model_dir.mkdir()
        (model_dir / "broken.pt").write_bytes(content)
    log = failed_start(model_dir, tmp_path / "server.log")
    errors = [line for line in log.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and ("broken.pt" in errors[0] or "models" in errors[0]), log
    assert log.rstrip().splitlines()[-1] == errors[0], log  # the reason is that one line, nothing after it
    assert "Traceback" not in log, log


def test_an_unknown_model_name_fails_start_up_with_one_line(tmp_path: Path) -> None:
    (tmp_path / "models").mkdir()
    make_checkpoint(tmp_path / "models")
    log = failed_start(tmp_path / "models", tmp_path / "server.log", "--models", "mm-mlp,wagdat")
    last = log.rstrip().splitlines()[-1]
    assert last.startswith("error: the service did not start: WAGDAT_MODELS / --models: wagdat neither a "), log
    assert "(it holds mm-mlp)" in last and "Traceback" not in log, log
