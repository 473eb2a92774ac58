"""What one running service holds: its settings, metrics, models, batcher and lifecycle flags."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from service.batching import DynamicBatcher
from service.registry import ModelRegistry
from service.settings import Settings
from service.telemetry import ServiceMetrics


@dataclass
class ServiceState:
    """Mutable on purpose: the lifespan fills it in and flips its flags.

    Attributes:
        settings: the service's settings.
        metrics: its Prometheus metrics.
        registry: the served models (``None`` until start-up loaded them, unless given to ``create_app``).
        batcher: the queue in front of the inference thread or processes (``None`` outside the lifespan).
        executor: the inference thread (or, with ``workers`` > 1, the threads that hand passes to the inference
            processes).
        ready: every model loaded and warmed up, not shutting down.
        shutting_down: a stop was requested (SIGTERM or lifespan shutdown).
        startup_error: the one-line reason start-up failed.
        predict_in_flight: ``/predict`` requests received and not yet answered.
    """

    settings: Settings
    metrics: ServiceMetrics = field(default_factory=ServiceMetrics)
    registry: ModelRegistry | None = None
    batcher: DynamicBatcher | None = None
    executor: ThreadPoolExecutor | None = None
    ready: bool = False
    shutting_down: bool = False
    startup_error: str | None = None
    predict_in_flight: int = 0
