"""Dynamic batching: concurrent compatible requests share one forward pass on the inference thread.

One asyncio task owns a FIFO of jobs. When a runner is free (the inference thread, or one of the inference
processes, ``service.pool``) it takes the oldest job and, when batching is on, merges every waiting job for the same
(model, K, horizon) into it, up to ``max_batch_scenes`` scenes and ``max_batch_points`` predicted points; while
other prediction requests are still arriving (received by the server but not yet queued) it waits up to the
batching window for them, so a lone request is never delayed. The merged scenes run as one ``SceneBatch`` off the
event loop (which never blocks), and the samples are split back per request. Jobs that arrive while every runner
is busy wait, and merge, for the next free one.

Seeded requests merge too: the predictor gets one generator per scene (``wagdat.predictor.Randomness``), each
seeded request's scenes drawing from one generator seeded with its seed, so "the same request with the same seed
gives the same samples" holds whatever else shares its forward pass (to float rounding at most, since a batched
matrix product may round a row differently; on 15 SUMO test scenes merged three at a time the shipped vehicle
model's samples came out identical to the lone ones). A client that keeps several seeded requests in flight, such as the
co-simulation, gets them merged when they queue. A merged pass that fails is retried request by request, so one
bad request cannot fail its neighbours.

The queue is bounded: past ``max_queue`` waiting jobs ``submit`` raises ``QueueFull`` (the route answers 503
with ``Retry-After``).
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import logging
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from service.registry import ServedModel
from service.schemas import SceneInput
from service.telemetry import ServiceMetrics

logger = logging.getLogger(__name__)

_POLL_S = 0.0005  # how often the batcher looks for new jobs while its window is open


class QueueFull(Exception):
    """Too many requests are waiting for the model."""


class BatcherClosed(Exception):
    """The service is shutting down and takes no new prediction."""


SceneResults = list[dict[str, Any]]
# (model, scenes, K, horizon steps, seeds per request, sample_select, mode) -> results: one merged forward pass.
PredictFn = Callable[
    [ServedModel, list[SceneInput], int, int, Sequence[tuple[int | None, int]], str | None, str], SceneResults
]


def predict_in_thread(
    model: ServedModel,
    scenes: list[SceneInput],
    num_samples: int,
    horizon_steps: int,
    seeds: Sequence[tuple[int | None, int]],
    sample_select: str | None,
    mode: str,
) -> SceneResults:
    """The default ``PredictFn``: the model's own ``predict_scenes``, in the calling (inference) thread."""
    return model.predict_scenes(scenes, num_samples, horizon_steps, seeds, sample_select, mode)


def request_points(scenes: Sequence[SceneInput], num_samples: int, horizon_steps: int) -> int:
    """Agents x samples x steps: the points a forward pass over ``scenes`` predicts (its cost and memory)."""
    return sum(len(scene.agents) for scene in scenes) * num_samples * horizon_steps


@dataclass
class _Job:
    model: ServedModel
    scenes: list[SceneInput]
    num_samples: int
    horizon_steps: int
    seed: int | None
    sample_select: str | None
    mode: str
    future: asyncio.Future[SceneResults]
    points: int = field(init=False)  # request_points, counted once: the batching window polls every 0.5 ms

    def __post_init__(self) -> None:
        self.points = request_points(self.scenes, self.num_samples, self.horizon_steps)

    @property
    def key(self) -> tuple[str, int, int, str | None, str]:
        return (self.model.name, self.num_samples, self.horizon_steps, self.sample_select, self.mode)


class DynamicBatcher:
    """The queue in front of the inference thread (or the inference processes).

    Args:
        executor: runs the forward passes (as many threads as ``concurrency``).
        metrics: where queue depth, batch sizes and inference time go.
        enabled: merge compatible jobs (``False``: every request is its own forward pass).
        window_s: how long to wait for more jobs while requests are still arriving, seconds.
        max_batch_scenes: scenes in one merged pass.
        max_batch_points: predicted points (``request_points``) in one merged pass: a job joins a group only while
            the sum stays within it (a lone job runs whatever its size: the route bounds that).
        max_queue: waiting jobs before ``QueueFull``.
        arrivals: the number of prediction requests received and not yet answered (to know whether more are
            coming); ``None``: always wait the full window.
        concurrency: forward passes at once (the inference processes; 1 for the inference thread).
        predict: runs one merged pass in an executor thread (``predict_in_thread``, or ``InferencePool.predict``
            through a wrapper).
    """

    def __init__(
        self,
        executor: Executor,
        metrics: ServiceMetrics,
        *,
        enabled: bool = True,
        window_s: float = 0.002,
        max_batch_scenes: int = 512,
        max_batch_points: int | None = None,
        max_queue: int = 64,
        arrivals: Callable[[], int] | None = None,
        concurrency: int = 1,
        predict: PredictFn = predict_in_thread,
    ) -> None:
        if window_s < 0 or max_batch_scenes < 1 or max_queue < 1 or concurrency < 1:
            raise ValueError("window_s >= 0 and max_batch_scenes, max_queue, concurrency >= 1 are required")
        self._executor = executor
        self._metrics = metrics
        self._enabled = enabled
        self._window_s = window_s
        self._max_batch_scenes = max_batch_scenes
        self._max_batch_points = max_batch_points
        self._max_queue = max_queue
        self._arrivals = arrivals
        self._pending: collections.deque[_Job] = collections.deque()
        self._predict = predict
        self._slots = asyncio.Semaphore(concurrency)
        self._running: set[asyncio.Task[None]] = set()
        self._wakeup = asyncio.Event()
        self._idle = asyncio.Event()
        self._idle.set()
        self._closed = False
        self._task: asyncio.Task[None] | None = None

    @property
    def depth(self) -> int:
        """Jobs waiting (not yet running)."""
        return len(self._pending)

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._loop(), name="wagdat-batcher")

    async def submit(
        self,
        model: ServedModel,
        scenes: list[SceneInput],
        num_samples: int,
        horizon_steps: int,
        seed: int | None,
        sample_select: str | None = None,
        mode: str = "sample",
    ) -> SceneResults:
        """Queue a prediction and wait for its result (one dict per scene, in order); ``sample_select`` and
        ``mode`` as ``ServedModel.predict_scenes`` takes them (jobs merge only with the same ones)."""
        if self._closed or self._task is None:
            raise BatcherClosed("the service is shutting down")
        if len(self._pending) >= self._max_queue:
            raise QueueFull(f"{len(self._pending)} requests are waiting for the model")
        future: asyncio.Future[SceneResults] = asyncio.get_running_loop().create_future()
        self._pending.append(_Job(model, scenes, num_samples, horizon_steps, seed, sample_select, mode, future))
        self._idle.clear()
        self._metrics.queue_depth.set(len(self._pending))
        self._wakeup.set()
        return await future

    async def close(self) -> None:
        """Finish every queued job, then stop the batching task."""
        self._closed = True
        await self._idle.wait()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    def _more_coming(self, grouped: int) -> bool:
        if self._arrivals is None:
            return True
        return self._arrivals() > grouped + len(self._pending)

    def _take_compatible(self, group: list[_Job], scenes: int) -> int:
        key = group[0].key
        points = sum(job.points for job in group)
        limit = self._max_batch_points
        kept: collections.deque[_Job] = collections.deque()
        while self._pending:
            job = self._pending.popleft()
            fits = scenes + len(job.scenes) <= self._max_batch_scenes
            if job.key == key and fits and (limit is None or points + job.points <= limit):
                group.append(job)
                scenes += len(job.scenes)
                points += job.points
            else:
                kept.append(job)
        self._pending = kept
        return scenes

    async def _collect(self) -> list[_Job]:
        first = self._pending.popleft()
        group = [first]
        if not self._enabled:
            return group
        scenes = self._take_compatible(group, len(first.scenes))
        deadline = time.monotonic() + self._window_s
        while scenes < self._max_batch_scenes and time.monotonic() < deadline and self._more_coming(len(group)):
            await asyncio.sleep(_POLL_S)
            scenes = self._take_compatible(group, scenes)
        return group

    def _mark_idle(self) -> None:
        if not self._pending and not self._running:
            self._idle.set()

    async def _loop(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            while not self._pending:
                self._mark_idle()
                self._wakeup.clear()
                await self._wakeup.wait()
            await self._slots.acquire()  # a free runner; jobs that queue meanwhile merge into its pass
            group = await self._collect()
            self._metrics.queue_depth.set(len(self._pending))
            task = loop.create_task(self._run(group), name="wagdat-pass")
            self._running.add(task)
            task.add_done_callback(self._pass_done)

    def _pass_done(self, task: asyncio.Task[None]) -> None:
        self._running.discard(task)
        self._slots.release()
        self._mark_idle()

    async def _run(self, group: list[_Job]) -> None:
        loop = asyncio.get_running_loop()

        def run() -> None:
            # The answers go to the event loop straight from this thread: the requests resume in the next turn
            # of the loop, before this task learns that the pass is over.
            loop.call_soon_threadsafe(self._resolve, group, self._run_group(group))

        try:
            await loop.run_in_executor(self._executor, run)
        except Exception as exc:  # the executor itself failed (shut down): fail the jobs, keep the loop
            self._resolve(group, [exc] * len(group))

    def _resolve(self, group: list[_Job], outcomes: list[SceneResults | BaseException]) -> None:
        for job, outcome in zip(group, outcomes, strict=True):
            if job.future.done():
                continue
            if isinstance(outcome, BaseException):
                job.future.set_exception(outcome)
            else:
                job.future.set_result(outcome)

    def _run_group(self, group: list[_Job]) -> list[SceneResults | BaseException]:
        """On an executor thread: one forward pass for the group; request by request if it fails."""
        first = group[0]
        scenes = [scene for job in group for scene in job.scenes]
        start = time.perf_counter()
        try:
            seeds = [(job.seed, len(job.scenes)) for job in group]
            merged = self._predict(
                first.model, scenes, first.num_samples, first.horizon_steps, seeds, first.sample_select, first.mode
            )
        except Exception as exc:
            if len(group) == 1:
                return [exc]
            logger.warning("merged forward pass of %d requests failed (%s): retrying one by one", len(group), exc)
            out: list[SceneResults | BaseException] = []
            for job in group:
                out.extend(self._run_group([job]))
            return out
        self._observe(first.model.name, len(group), scenes, time.perf_counter() - start)
        results: list[SceneResults | BaseException] = []
        offset = 0
        for job in group:
            results.append(merged[offset : offset + len(job.scenes)])
            offset += len(job.scenes)
        return results

    def _observe(self, model: str, requests: int, scenes: list[SceneInput], seconds: float) -> None:
        agents = sum(len(scene.agents) for scene in scenes)
        self._metrics.inference.labels(model=model).observe(seconds)
        self._metrics.batch_requests.observe(requests)
        self._metrics.batch_scenes.observe(len(scenes))
        self._metrics.batch_agents.observe(agents)
        self._metrics.agents_predicted.labels(model=model).inc(agents)
