"""The app factory and its lifespan.

``create_app()`` reads ``Settings`` from the environment; the lifespan loads the models (never at import), warms
each up on the inference thread, starts the batcher and only then turns ``/readyz`` to 200. With ``workers`` > 1
the forward passes run in that many inference processes instead (``service.pool``), each loading and warming up
the models itself before the service is ready. On shutdown readiness turns 503 first, queued predictions finish,
then the inference thread (or processes) stop.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI

from service.batching import DynamicBatcher, PredictFn, SceneResults, predict_in_thread
from service.errors import install_handlers
from service.middleware import ServiceMiddleware
from service.pool import InferencePool, ProcessSettings, init_inference_thread
from service.registry import ModelRegistry, ServedModel, load_registry
from service.routes import health, metrics, models, predict
from service.schemas import ErrorResponse
from service.settings import Settings
from service.state import ServiceState
from wagdat import __version__
from wagdat.errors import UserError

logger = logging.getLogger(__name__)

API_DESCRIPTION = """\
Social-WaGDAT trajectory prediction as a service.

Every error answers with one body: `{"detail": [{"loc": [...], "msg": "...", "type": "..."}]}`, where `loc` is the
path to the offending field. When `WAGDAT_API_TOKEN` is set, every endpoint but `/healthz` and `/readyz` needs
`Authorization: Bearer <token>`.
"""


class ServiceStartupError(RuntimeError):
    """Start-up failed (a missing or corrupt checkpoint...); the message is one line for the operator."""


def _in_pool(pool: InferencePool) -> PredictFn:
    def predict(model: ServedModel, *args: Any) -> SceneResults:
        return pool.predict(model.name, *args)

    return predict


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    state: ServiceState = app.state.service
    s = state.settings
    loop = asyncio.get_running_loop()
    # Inference processes need a model directory to load from; a registry handed to create_app stays in-process.
    use_pool = s.workers > 1 and state.registry is None
    pool: InferencePool | None = None
    if not use_pool:  # the one inference thread
        executor = ThreadPoolExecutor(
            max_workers=1,
            thread_name_prefix="wagdat-inference",
            initializer=init_inference_thread,
            initargs=(s.torch_threads, s.retain_freed_memory),
        )
    else:  # the threads that hand passes to the processes
        executor = ThreadPoolExecutor(max_workers=s.workers, thread_name_prefix="wagdat-inference")
    state.executor = executor
    predict: PredictFn = predict_in_thread
    try:
        if state.registry is None:
            registry = await loop.run_in_executor(
                executor, load_registry, s.resolved_model_dir, s.model_dir is not None, s.default_model, s.model_names
            )
            state.registry = registry
        if not use_pool:
            await loop.run_in_executor(executor, state.registry.warm_up)
        else:  # the HTTP process keeps its registry for the routes; the processes load and warm up their own
            passes = state.metrics.process_passes
            pool = InferencePool(
                _process_settings(s, state.registry), s.workers, lambda i: passes.labels(process=str(i)).inc()
            )
            await loop.run_in_executor(executor, pool.start)
            predict = _in_pool(pool)
    except (UserError, Exception) as exc:  # a pool that failed to start has stopped its processes itself
        executor.shutdown(wait=False, cancel_futures=True)
        message = str(exc) if isinstance(exc, UserError) else f"warm-up failed: {type(exc).__name__}: {exc}"
        state.startup_error = message
        logger.error("start-up failed: %s", message)
        raise ServiceStartupError(message) from None
    batcher = DynamicBatcher(
        executor,
        state.metrics,
        enabled=s.batching,
        window_s=s.batch_window_ms / 1000.0,
        max_batch_scenes=s.max_batch_scenes,
        max_batch_points=s.max_predicted_points,
        max_queue=s.max_queue,
        arrivals=lambda: state.predict_in_flight,
        concurrency=s.workers if use_pool else 1,
        predict=predict,
    )
    batcher.start()
    state.batcher = batcher
    state.ready = True
    logger.info("ready: serving %s (default %s)", ", ".join(state.registry.models), state.registry.default_model)
    try:
        yield
    finally:
        state.shutting_down = True
        state.ready = False
        await batcher.close()
        state.batcher = None
        if pool is not None:
            await loop.run_in_executor(None, pool.close)
        executor.shutdown(wait=True)
        logger.info("stopped")


def _process_settings(s: Settings, registry: ModelRegistry) -> ProcessSettings:
    return ProcessSettings(
        model_dir=s.resolved_model_dir,
        must_exist=s.model_dir is not None,
        default_model=s.default_model,
        models=s.model_names,
        torch_threads=s.torch_threads,
        retain_freed_memory=s.retain_freed_memory,
        versions={name: model.info.version for name, model in registry.models.items()},
    )


def create_app(settings: Settings | None = None, registry: ModelRegistry | None = None) -> FastAPI:
    """Build the service.

    Args:
        settings: defaults to ``Settings()`` (the ``WAGDAT_*`` environment).
        registry: models to serve instead of loading the model directory (tests, embedding).
    """
    settings = settings if settings is not None else Settings()
    state = ServiceState(settings=settings, registry=registry)
    common: dict[int | str, dict[str, Any]] = {
        400: {
            "model": ErrorResponse,
            "description": (
                "malformed HTTP framing (a Content-Length that is not a number, two of them...): answered by the "
                "HTTP server itself, as plain text 'Invalid HTTP request received.', before the service sees it"
            ),
        },
        401: {"model": ErrorResponse, "description": "bearer token missing or wrong (when WAGDAT_API_TOKEN is set)"},
    }
    app = FastAPI(
        title="wagdat prediction service",
        version=__version__,
        description=API_DESCRIPTION,
        lifespan=lifespan,
        responses=common,
    )
    app.state.service = state
    install_handlers(app)
    for router in (predict.router, models.router, health.router, metrics.router):
        app.include_router(router)
    app.add_middleware(ServiceMiddleware, state=state)
    return app
