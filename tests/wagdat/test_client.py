"""The service's Python client: retries, timing, readiness and decoding by hand (``httpx.MockTransport``), then
``predict_scenes`` and the README's example against a real ``wagdat serve`` on loopback."""

from __future__ import annotations

import base64
import binascii
import json
import re
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest

from sumo_scenarios.demo import serve
from wagdat.client import (
    Prediction,
    ServiceClient,
    ServiceRejected,
    ServiceUnavailable,
    parse_models,
    scene_samples,
    server_time_s,
)

REPO = Path(__file__).resolve().parents[2]


def test_parse_models_reads_limits_per_model() -> None:
    body = {
        "default_model": "cvm",
        "models": [
            {
                "name": "cvm",
                "version": "builtin",
                "kind": "vehicle",
                "dt": 0.5,
                "history_steps": 4,
                "horizon_steps": 10,
                "limits": {"max_scenes": 8, "max_agents_per_scene": 16, "max_samples": 50},
            }
        ],
    }
    spec = parse_models(body)["cvm"]
    assert (spec.dt, spec.history_steps, spec.horizon_steps) == (0.5, 4, 10)
    assert (spec.max_scenes, spec.max_agents, spec.max_samples) == (8, 16, 50)
    assert spec.sample_select is None and spec.max_predicted_points is None  # not announced
    body["models"][0]["limits"]["max_predicted_points"] = 4000
    assert parse_models(body)["cvm"].max_predicted_points == 4000
    body["models"].append({**body["models"][0], "name": "wagdat", "sample_select": "kmeans"})
    assert parse_models(body)["wagdat"].sample_select == "kmeans"


def test_client_retries_503_then_succeeds() -> None:
    calls = []

    def handler(request: httpx.Request) -> httpx.Response:
        calls.append(request)
        if len(calls) == 1:
            return httpx.Response(503, headers={"Retry-After": "0"}, json={"detail": "busy"})
        return httpx.Response(200, json={"scenes": []}, headers={"Server-Timing": "app;dur=4.0"})

    with ServiceClient("http://svc", transport=httpx.MockTransport(handler), retries=2, backoff_s=0.0) as c:
        body, timing = c.predict({"scenes": []})
    assert body == {"scenes": []} and timing.tries == 2 and timing.service_s == pytest.approx(0.004)


@pytest.mark.parametrize(
    ("header", "seconds"),
    [("app;dur=12.5", 0.0125), ("db;dur=3, app;desc=x;dur=7", 0.007), ("app", None), ("app;dur=x", None), (None, None)],
)
def test_server_timing_header(header: str | None, seconds: float | None) -> None:
    assert server_time_s(header) == (pytest.approx(seconds) if seconds is not None else None)


def test_client_gives_up_and_rejects() -> None:
    def down(request: httpx.Request) -> httpx.Response:
        raise httpx.ConnectError("connection refused", request=request)

    client = ServiceClient("http://svc", transport=httpx.MockTransport(down), retries=2, backoff_s=0.0)
    with client, pytest.raises(ServiceUnavailable, match="ConnectError"):
        client.predict({})
    seen = []

    def bad(request: httpx.Request) -> httpx.Response:
        seen.append(request)
        return httpx.Response(422, json={"detail": [{"msg": "bad"}]})

    client = ServiceClient("http://svc", transport=httpx.MockTransport(bad), retries=3, backoff_s=0.0)
    with client, pytest.raises(ServiceRejected, match="422"):
        client.predict({})
    assert len(seen) == 1  # a 4xx is not retried


def test_client_waits_for_readiness() -> None:
    answers = iter([httpx.ConnectError("refused"), 503, 503, 200])

    def handler(request: httpx.Request) -> httpx.Response:
        assert request.url.path == "/readyz"
        a = next(answers)
        if isinstance(a, Exception):
            raise httpx.ConnectError("refused", request=request)
        return httpx.Response(a)

    with ServiceClient("http://svc", transport=httpx.MockTransport(handler)) as c:
        assert c.wait_ready(10.0, poll_s=0.01)
    assert next(answers, None) is None  # it stopped at the first 200

    never = httpx.MockTransport(lambda request: httpx.Response(503))
    with ServiceClient("http://svc", transport=never) as c:
        t0 = time.monotonic()
        assert not c.wait_ready(0.2, poll_s=0.05)
        assert 0.2 <= time.monotonic() - t0 < 2


def test_wait_ready_keeps_its_deadline_on_a_service_that_never_answers() -> None:
    with socket.socket() as listener:  # accepts connections (the backlog), never answers
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)
        url = f"http://127.0.0.1:{listener.getsockname()[1]}"
        with ServiceClient(url, read_timeout_s=30.0) as c:
            t0 = time.monotonic()
            assert not c.wait_ready(0.5)
            assert time.monotonic() - t0 < 2  # not the 30-s read timeout


def test_scene_samples_reads_base64_and_lists() -> None:
    arr = np.arange(2 * 3 * 4 * 3, dtype=np.float32).reshape(2, 3, 4, 3) / 7
    packed = {
        "scene_id": "t=1.0",
        "agents": [{"agent_id": "a"}, {"agent_id": "b"}],
        "samples_base64": base64.b64encode(arr.astype("<f4").tobytes()).decode(),
    }
    np.testing.assert_array_equal(scene_samples(packed, ["a", "b"], 3, 4), arr)
    lists = {
        "scene_id": "t=1.0",
        "agents": [{"agent_id": "b", "samples": arr[1].tolist()}, {"agent_id": "a", "samples": arr[0].tolist()}],
    }
    np.testing.assert_array_equal(scene_samples(lists, ["a", "b"], 3, 4), arr)  # by id, from an older service
    with pytest.raises(ValueError, match="out of request order"):
        scene_samples(packed, ["b", "a"], 3, 4)
    with pytest.raises(ValueError, match="numbers for samples of shape"):
        scene_samples(packed, ["a", "b"], 3, 5)
    with pytest.raises(binascii.Error):
        scene_samples({**packed, "samples_base64": "not base64!"}, ["a", "b"], 3, 4)


def _answer(request: httpx.Request) -> httpx.Response:
    """A service that answers every agent's samples with its index, in base64, after checking the request."""
    body = json.loads(request.content)
    assert body["samples_encoding"] == "base64" and body["num_samples"] == 2 and "horizon_steps" not in body
    scenes = []
    for scene in body["scenes"]:
        n = len(scene["agents"])
        arr = np.broadcast_to(np.arange(n, dtype="<f4")[:, None, None, None], (n, 2, 3, 3))
        scenes.append(
            {
                "scene_id": scene["scene_id"],
                "context_used": "network" in scene,
                "agents": [{"agent_id": a["agent_id"]} for a in scene["agents"]],
                "samples_base64": base64.b64encode(np.ascontiguousarray(arr).tobytes()).decode(),
            }
        )
    meta = {"model": "cvm", "model_version": "builtin", "dt": 0.5, "horizon_steps": 3, "num_samples": 2}
    return httpx.Response(200, json={**meta, "sample_select": None, "mode": "sample", "scenes": scenes[::-1]})


def test_predict_scenes_decodes_in_request_order() -> None:
    scenes = [
        {"scene_id": "a", "agents": [{"agent_id": "x", "kind": "vehicle", "history": np.zeros((4, 3))}]},
        {
            "scene_id": "b",
            "network": "roundabout",
            "agents": [{"agent_id": i, "kind": "vehicle", "history": [[0.0, 0.0], [1.0, 0.0]]} for i in "pq"],
        },
    ]
    with ServiceClient("http://svc", transport=httpx.MockTransport(_answer)) as client:
        got = client.predict_scenes(scenes, model="cvm", num_samples=2)
    assert isinstance(got, Prediction) and (got.model, got.horizon_steps, got.num_samples) == ("cvm", 3, 2)
    assert [s.scene_id for s in got.scenes] == ["a", "b"]  # the answer's order was reversed
    assert [s.context_used for s in got.scenes] == [False, True]
    assert got.scenes[1].agent_ids == ["p", "q"] and got.scenes[1].samples.shape == (2, 2, 3, 3)
    np.testing.assert_array_equal(got.scenes[1].samples[:, 0, 0, 0], [0.0, 1.0])
    got.scenes[1].samples[0] = 0.0  # the caller's to change
    assert got.timing.tries == 1 and got.timing.bytes_received > 0


def test_predict_scenes_refuses_an_answer_without_the_samples() -> None:
    short = httpx.MockTransport(lambda r: httpx.Response(200, json={"model": "cvm", "scenes": []}))
    with ServiceClient("http://svc", transport=short) as client, pytest.raises(ValueError, match="without the samples"):
        client.predict_scenes([{"scene_id": "a", "agents": []}])


@pytest.fixture(scope="module")
def shipped_service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``wagdat serve`` of the shipped models, only ``wagdat`` loaded (and the builtins)."""
    log = tmp_path_factory.mktemp("service") / "service.log"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("WAGDAT_MODELS", "wagdat")
        with serve(REPO / "models", log) as url:
            yield url


def _scene() -> dict:
    hist = [[10.0, 2.0, 0.0], [14.0, 2.0, 0.0], [18.0, 2.1, 0.02], [22.0, 2.2, 0.03]]
    agents = [{"agent_id": "veh1", "kind": "vehicle", "history": hist}]
    agents.append({"agent_id": "veh2", "kind": "vehicle", "history": np.array([[0.0, 5.0], [3.0, 5.0]])})
    return {"scene_id": "t=120.0", "network": "roundabout", "agents": agents}


@pytest.mark.integration
def test_predict_scenes_equals_the_lists_answer(shipped_service: str) -> None:
    with ServiceClient(shipped_service) as client:
        got = client.predict_scenes([_scene()], model="wagdat", num_samples=5, seed=3)
        lists, _ = client.predict(
            {"model": "wagdat", "num_samples": 5, "seed": 3, "scenes": [{**_scene(), "agents": _lists()}]}
        )
        with pytest.raises(ServiceRejected, match="422.*num_samples"):
            client.predict_scenes([_scene()], model="wagdat", num_samples=0)
    assert got.model == "wagdat" and len(got.model_version) == 12 and got.scenes[0].context_used
    assert got.scenes[0].samples.shape == (2, 5, got.horizon_steps, 3)
    want = np.asarray([a["samples"] for a in lists["scenes"][0]["agents"]], dtype=np.float32)
    np.testing.assert_allclose(got.scenes[0].samples, want, atol=1e-4)  # the lists are rounded to 10 micrometres


def _lists() -> list[dict]:
    return [{**a, "history": np.asarray(a["history"]).tolist()} for a in _scene()["agents"]]


@pytest.mark.integration
def test_the_readmes_python_example_runs(shipped_service: str) -> None:
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("### From Python") :]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None
    assert "http://127.0.0.1:8000" in code.group(1)
    run = subprocess.run(
        [sys.executable, "-c", code.group(1).replace("http://127.0.0.1:8000", shipped_service)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert re.fullmatch(r"[0-9a-f]{12} \(2, 20, 10, 3\) True\n", run.stdout), run.stdout
