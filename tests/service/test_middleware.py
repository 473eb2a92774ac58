"""Bearer-token auth and the body-size limit (declared and streamed)."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator
from typing import Any

import pytest

from service.settings import Settings
from tests.service.conftest import FakeCVM, agent, body, client_for, make_registry

pytestmark = pytest.mark.anyio

OK_BODY = body([[agent("a", [[0.0, 0.0], [1.0, 0.0]])]], num_samples=1)


async def test_token_required_everywhere_but_health(tmp_path: Any, fake: FakeCVM) -> None:
    s = Settings(model_dir=tmp_path, api_token="s3cret")
    async with client_for(s, make_registry(fake)) as c:
        for path in ("/v1/models", "/metrics", "/openapi.json", "/docs"):
            r = await c.get(path)
            assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer", path
            assert r.json()["detail"][0]["loc"] == ["header", "authorization"]
        assert (await c.post("/predict", json=OK_BODY)).status_code == 401
        assert (await c.post("/predict", json=OK_BODY, headers={"Authorization": "Bearer wrong"})).status_code == 401
        assert (await c.post("/predict", json=OK_BODY, headers={"Authorization": "Basic s3cret"})).status_code == 401
        ok = await c.post("/predict", json=OK_BODY, headers={"Authorization": "Bearer s3cret"})
        assert ok.status_code == 200
        assert (await c.get("/healthz")).status_code == 200
        assert (await c.get("/readyz")).status_code == 200


async def test_empty_token_means_no_auth(tmp_path: Any, fake: FakeCVM, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WAGDAT_API_TOKEN", "")
    s = Settings(model_dir=tmp_path)
    assert s.api_token is None
    async with client_for(s, make_registry(fake)) as c:
        assert (await c.get("/v1/models")).status_code == 200


async def test_body_over_limit_is_413_by_header_and_by_stream(tmp_path: Any, fake: FakeCVM) -> None:
    s = Settings(model_dir=tmp_path, max_body_bytes=2048)
    big = json.dumps(body([[agent(str(i), [[0.0, 0.0], [1.0, 0.0]]) for i in range(60)]])).encode()
    assert len(big) > 2048

    async def chunks() -> AsyncIterator[bytes]:
        for i in range(0, len(big), 500):
            yield big[i : i + 500]

    async with client_for(s, make_registry(fake)) as c:
        declared = await c.post("/predict", content=big, headers={"content-type": "application/json"})
        streamed = await c.post("/predict", content=chunks(), headers={"content-type": "application/json"})
        small = await c.post("/predict", json=OK_BODY)
        metrics = (await c.get("/metrics")).text
    assert "content-length" not in {k.lower() for k in streamed.request.headers}
    for r in (declared, streamed):
        assert r.status_code == 413 and r.json()["detail"][0]["type"] == "body_too_large"
    assert small.status_code == 200
    assert 'wagdat_rejected_total{reason="body_too_large"} 2.0' in metrics
    assert 'wagdat_errors_total{route="/predict",status="413"} 2.0' in metrics


async def test_every_answer_carries_the_services_own_time(tmp_path: Any, fake: FakeCVM) -> None:
    async with client_for(Settings(model_dir=tmp_path), make_registry(fake)) as c:
        for r in (await c.post("/predict", json=OK_BODY), await c.get("/healthz"), await c.post("/predict", json={})):
            name, _, ms = r.headers["server-timing"].partition(";dur=")
            assert name == "app" and float(ms) >= 0.0, r.headers["server-timing"]
