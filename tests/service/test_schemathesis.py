"""Schemathesis against the OpenAPI document of a real uvicorn server (in a thread, fake predictors).

Bounded: 60 generated cases per operation. Checks: no server error, status codes, content types, headers and
bodies all as the document declares. (``positive_data_acceptance`` is left out on purpose: a body can match the
schema and still name a model the service does not hold or a horizon past it, which is a documented 422.)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
import uvicorn
from hypothesis import HealthCheck, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from service.main import create_app
from service.settings import Settings
from tests.service.conftest import FakeCVM, make_registry

CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


@pytest.fixture(scope="module")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    model_dir: Path = tmp_path_factory.mktemp("models")
    app = create_app(Settings(model_dir=model_dir, max_body_bytes=64 * 1024), make_registry(FakeCVM()))
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="on"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.05)
    port = server.servers[0].sockets[0].getsockname()[1]
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(30)


# The document is the app's own (building the app loads nothing: models load in the lifespan); the calls go to the
# running server, whose /openapi.json is the same document.
schema = schemathesis.openapi.from_dict(create_app(Settings(), make_registry(FakeCVM())).openapi())


def test_served_document_is_the_tested_one(base_url: str) -> None:
    import httpx

    assert httpx.get(f"{base_url}/openapi.json").json() == schema.raw_schema


@schema.parametrize()
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
def test_api_conforms_to_its_schema(case: schemathesis.Case, base_url: str) -> None:
    case.call_and_validate(base_url=base_url, checks=CHECKS)
