"""Dynamic batching: waiting compatible requests share a forward pass (seeded ones keep their samples); the queue
is bounded."""

from __future__ import annotations

import asyncio
import threading
from typing import Any

import httpx
import pytest

from service.settings import Settings
from tests.service.conftest import FakeCVM, agent, body, client_for, make_registry

pytestmark = pytest.mark.anyio


def req(x0: float, **kw: Any) -> dict[str, Any]:
    return body([[agent("a", [[x0, 0.0], [x0 + 1.0, 0.0]])]], num_samples=2, **kw)


async def _hold_first(c: httpx.AsyncClient, fake: FakeCVM) -> asyncio.Task[httpx.Response]:
    """Start a request whose forward pass blocks on ``fake.gate`` until the test sets it."""
    fake.gate = threading.Event()
    fake.calls.clear()  # drop the warm-up pass
    fake.selects.clear()
    first = asyncio.create_task(c.post("/predict", json=req(100.0)))
    for _ in range(500):
        if fake.calls:
            return first
        await asyncio.sleep(0.01)
    raise AssertionError("the first forward pass never started")


async def _queued(c: httpx.AsyncClient, n: int) -> None:
    for _ in range(500):
        if c.app.state.service.batcher.depth >= n:  # type: ignore[attr-defined]
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"{n} requests never queued")


async def test_waiting_requests_are_merged_and_split_back(tmp_path: Any) -> None:
    fake = FakeCVM(noise=0.0)
    async with client_for(Settings(model_dir=tmp_path, batch_window_ms=0.0), make_registry(fake)) as c:
        alone = [(await c.post("/predict", json=req(x))).json() for x in (0.0, 10.0, 20.0)]
        first = await _hold_first(c, fake)
        rest = [asyncio.create_task(c.post("/predict", json=req(x))) for x in (0.0, 10.0, 20.0)]
        await _queued(c, 3)
        fake.gate.set()  # type: ignore[union-attr]
        merged = [r.json() for r in await asyncio.gather(*rest)]
        assert (await first).status_code == 200
    assert [call.batch_size for call in fake.calls] == [1, 3]  # the three waiting requests: one pass
    assert merged == alone


async def test_seeded_requests_merge_and_keep_their_samples(tmp_path: Any) -> None:
    fake = FakeCVM(noise=1.0)
    async with client_for(Settings(model_dir=tmp_path), make_registry(fake)) as c:
        alone = (await c.post("/predict", json=req(0.0, seed=9))).json()
        first = await _hold_first(c, fake)
        tasks = [asyncio.create_task(c.post("/predict", json=req(0.0, seed=9))) for _ in range(2)]
        tasks.append(asyncio.create_task(c.post("/predict", json=req(0.0))))
        await _queued(c, 3)
        fake.gate.set()  # type: ignore[union-attr]
        out = [r.json() for r in await asyncio.gather(*tasks)]
        await first
    assert [call.batch_size for call in fake.calls] == [1, 3]  # the three waiting requests: one pass
    assert out[0] == alone and out[1] == alone
    assert out[2] != alone  # the unseeded one (same history) merged with them drew its own samples


async def test_requests_merge_only_with_the_same_sample_selection(tmp_path: Any) -> None:
    fake = FakeCVM(sample_select="kmeans")
    async with client_for(Settings(model_dir=tmp_path), make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        selects = ["iid", None, "iid", "kmeans", None]
        tasks = [
            asyncio.create_task(c.post("/predict", json=req(float(i), **({"sample_select": s} if s else {}))))
            for i, s in enumerate(selects)
        ]
        await _queued(c, len(selects))
        fake.gate.set()  # type: ignore[union-attr]
        out = [r.json() for r in await asyncio.gather(*tasks)]
        await first
    assert [o["sample_select"] for o in out] == ["iid", "kmeans", "iid", "kmeans", "kmeans"]
    # One pass per selection asked (an absent one is the model's own: not merged with an explicit "kmeans").
    passes = sorted(zip(fake.selects[1:], (call.batch_size for call in fake.calls[1:]), strict=True), key=str)
    assert passes == sorted([("iid", 2), (None, 2), ("kmeans", 1)], key=str)


async def test_merged_passes_stay_within_the_point_limit(tmp_path: Any) -> None:
    # Each request: 1 agent x 2 samples x 6 steps = 12 points; a pass holds at most 24 of them.
    fake = FakeCVM()
    s = Settings(model_dir=tmp_path, batch_window_ms=0.0, max_predicted_points=24)
    async with client_for(s, make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        rest = [asyncio.create_task(c.post("/predict", json=req(x))) for x in (0.0, 1.0, 2.0)]
        await _queued(c, 3)
        fake.gate.set()  # type: ignore[union-attr]
        assert all(r.status_code == 200 for r in await asyncio.gather(first, *rest))
    assert [call.batch_size for call in fake.calls] == [1, 2, 1]


async def test_batching_off_runs_each_request_alone(tmp_path: Any) -> None:
    fake = FakeCVM()
    async with client_for(Settings(model_dir=tmp_path, batching=False), make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        tasks = [asyncio.create_task(c.post("/predict", json=req(x))) for x in (0.0, 1.0)]
        await _queued(c, 2)
        fake.gate.set()  # type: ignore[union-attr]
        assert all(r.status_code == 200 for r in await asyncio.gather(first, *tasks))
    assert [call.batch_size for call in fake.calls] == [1, 1, 1]


async def test_full_queue_answers_503_with_retry_after(tmp_path: Any) -> None:
    fake = FakeCVM()
    async with client_for(Settings(model_dir=tmp_path, max_queue=2, retry_after_s=3), make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        queued = [asyncio.create_task(c.post("/predict", json=req(x))) for x in (0.0, 1.0)]
        await _queued(c, 2)
        refused = await c.post("/predict", json=req(2.0))
        fake.gate.set()  # type: ignore[union-attr]
        done = await asyncio.gather(first, *queued)
        metrics = (await c.get("/metrics")).text
    assert refused.status_code == 503 and refused.headers["retry-after"] == "3"
    assert refused.json()["detail"][0]["type"] == "queue_full"
    assert [r.status_code for r in done] == [200, 200, 200]
    assert 'wagdat_rejected_total{reason="queue_full"} 1.0' in metrics


async def test_a_failing_merged_pass_is_retried_one_by_one(tmp_path: Any) -> None:
    fake = FakeCVM(noise=0.0)
    async with client_for(Settings(model_dir=tmp_path), make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        fake.fail_if = lambda batch: batch.batch_size > 1
        tasks = [asyncio.create_task(c.post("/predict", json=req(x))) for x in (0.0, 1.0)]
        await _queued(c, 2)
        fake.gate.set()  # type: ignore[union-attr]
        out = await asyncio.gather(first, *tasks)
    assert [r.status_code for r in out] == [200, 200, 200]
    assert [call.batch_size for call in fake.calls] == [1, 2, 1, 1]


async def test_in_flight_limit_answers_503_before_reading_the_body(tmp_path: Any) -> None:
    fake = FakeCVM()
    async with client_for(Settings(model_dir=tmp_path, max_in_flight=1), make_registry(fake)) as c:
        first = await _hold_first(c, fake)
        refused = await c.post("/predict", json=req(2.0))
        fake.gate.set()  # type: ignore[union-attr]
        assert (await first).status_code == 200
        assert (await c.get("/healthz")).status_code == 200  # other routes are not limited
    assert refused.status_code == 503 and refused.headers["retry-after"] == "1"
    assert refused.json()["detail"][0]["type"] == "queue_full"


async def test_with_two_runners_two_passes_run_at_once_and_the_jobs_that_wait_merge() -> None:
    """``concurrency = 2`` (two inference processes): a second pass starts while the first runs; jobs that queue
    while both run merge into the next free runner's pass."""
    from concurrent.futures import ThreadPoolExecutor
    from types import SimpleNamespace

    from service.batching import DynamicBatcher
    from service.registry import ServedModel
    from service.telemetry import ServiceMetrics

    started: list[int] = []
    release = threading.Event()

    def predict(model: Any, scenes: list[Any], *args: Any) -> list[dict[str, Any]]:
        started.append(len(scenes))
        assert release.wait(10.0)
        return [{"scene": s.scene_id} for s in scenes]

    async def until(condition: Any) -> None:
        for _ in range(500):
            if condition():
                return
            await asyncio.sleep(0.01)
        raise AssertionError("never happened")

    executor = ThreadPoolExecutor(2)
    batcher = DynamicBatcher(executor, ServiceMetrics(), window_s=0.0, concurrency=2, predict=predict)
    batcher.start()
    model = ServedModel(name="fake", predictor=FakeCVM())
    jobs = []
    for i in range(4):
        scene = SimpleNamespace(scene_id=str(i), agents=[None])
        jobs.append(asyncio.create_task(batcher.submit(model, [scene], 2, 6, None)))  # type: ignore[list-item]
        if i < 2:
            await until(lambda i=i: len(started) == i + 1)  # each of the first two starts its own pass at once
    await until(lambda: batcher.depth == 2)  # both runners busy: the other two wait
    assert started == [1, 1]
    release.set()
    results = await asyncio.gather(*jobs)
    await batcher.close()
    executor.shutdown()
    assert started == [1, 1, 2]  # the two that waited shared one pass
    assert [r[0]["scene"] for r in results] == ["0", "1", "2", "3"]
