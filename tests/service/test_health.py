"""Liveness, readiness across the lifespan, /v1/models, /metrics, the OpenAPI document."""

from __future__ import annotations

from typing import Any

import httpx
import pytest

from service.main import create_app
from service.settings import Settings
from tests.service.conftest import FakeCVM, agent, body, client_for, make_registry

pytestmark = pytest.mark.anyio


async def test_readiness_follows_the_lifespan(tmp_path: Any, fake: FakeCVM) -> None:
    app = create_app(Settings(model_dir=tmp_path), make_registry(fake))
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://service") as c:
        assert (await c.get("/healthz")).status_code == 200
        before = await c.get("/readyz")
        assert before.status_code == 503 and before.json() == {"status": "starting"}
        assert (await c.post("/predict", json=body([[agent("a", [[0, 0], [1, 0]])]]))).status_code == 503
        async with app.router.lifespan_context(app):
            assert (await c.get("/readyz")).json() == {"status": "ready"}
            assert len(fake.calls) == 1  # warmed up before ready
            app.state.service.shutting_down = True  # what SIGTERM does first
            during = await c.get("/readyz")
            assert during.status_code == 503 and during.json() == {"status": "shutting down"}
            app.state.service.shutting_down = False
        after = await c.get("/readyz")
        assert after.status_code == 503 and (await c.get("/healthz")).status_code == 200


async def test_models_lists_every_model_with_limits(tmp_path: Any) -> None:
    a, b = FakeCVM(name="alpha", horizon_steps=3), FakeCVM(name="beta", dt=0.4, history_steps=8)
    async with client_for(Settings(model_dir=tmp_path, max_samples=50), make_registry(a, b)) as c:
        out = (await c.get("/v1/models")).json()
    assert out["default_model"] == "alpha"
    by_name = {m["name"]: m for m in out["models"]}
    assert set(by_name) == {"alpha", "beta"}
    assert by_name["beta"]["dt"] == 0.4 and by_name["beta"]["history_steps"] == 8
    assert by_name["alpha"]["limits"]["max_horizon_steps"] == 3
    assert by_name["alpha"]["limits"]["max_samples"] == 50
    assert by_name["alpha"]["default"] and not by_name["beta"]["default"]
    assert by_name["alpha"]["context_maps"] == []


async def test_metrics_count_requests_batches_and_latency(settings: Settings, fake: FakeCVM) -> None:
    async with client_for(settings, make_registry(fake)) as c:
        await c.post("/predict", json=body([[agent("a", [[0, 0], [1, 0]]), agent("b", [[0, 0], [1, 0]])]]))
        await c.post("/predict", json={"scenes": []})
        text = (await c.get("/metrics")).text
    assert 'wagdat_requests_total{method="POST",route="/predict",status="200"} 1.0' in text
    assert 'wagdat_errors_total{route="/predict",status="422"} 1.0' in text
    assert 'wagdat_request_latency_seconds_count{route="/predict"} 2.0' in text
    assert "wagdat_batch_scenes_count 1.0" in text  # the warm-up does not go through the batcher
    assert "wagdat_batch_agents_sum 2.0" in text
    assert 'wagdat_agents_predicted_total{model="fake"} 2.0' in text
    assert "wagdat_queue_depth 0.0" in text


async def test_openapi_has_an_example_on_every_body(settings: Settings, fake: FakeCVM) -> None:
    async with client_for(settings, make_registry(fake)) as c:
        doc = (await c.get("/openapi.json")).json()
    schemas = doc["components"]["schemas"]

    def has_example(content: dict[str, Any]) -> bool:
        for media in content.values():
            if "example" in media or "examples" in media:
                return True
            ref = media.get("schema", {}).get("$ref", "")
            if ref and "examples" in schemas[ref.split("/")[-1]]:
                return True
        return False

    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            if "requestBody" in op:
                assert has_example(op["requestBody"]["content"]), (path, method)
            for status, resp in op["responses"].items():
                assert has_example(resp.get("content", {})), (path, method, status)


async def test_health_checks_answer_head_too(settings: Settings, fake: FakeCVM) -> None:
    async with client_for(settings, make_registry(fake)) as c:
        for path in ("/healthz", "/readyz"):
            r = await c.head(path)
            assert r.status_code == 200 and r.content == b"", path
        paths = (await c.get("/openapi.json")).json()["paths"]
    assert set(paths["/healthz"]) == {"get"}  # HEAD stays out of the API document
