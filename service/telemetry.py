"""Prometheus metrics of one service process (a registry per app, so several apps can live in one process)."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram

LATENCY_BUCKETS = (0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)
BATCH_BUCKETS = (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024)


class ServiceMetrics:
    """The service's metrics.

    Attributes:
        requests: ``wagdat_requests_total{method, route, status}``.
        errors: ``wagdat_errors_total{route, status}`` (answers with status >= 400).
        latency: ``wagdat_request_latency_seconds{route}``, from the first byte read to the last byte sent.
        inference: ``wagdat_inference_seconds{model}``, one forward pass (merged or not).
        batch_requests / batch_scenes / batch_agents: requests, scenes and agents per forward pass.
        queue_depth: ``wagdat_queue_depth``, prediction requests waiting for the model.
        in_flight: ``wagdat_predict_in_flight``, prediction requests received and not yet answered.
        agents_predicted: ``wagdat_agents_predicted_total{model}``.
        rejected: ``wagdat_rejected_total{reason}`` (queue_full, body_too_large, body_timeout, unsupported_encoding,
            unauthorized).
        process_passes: ``wagdat_inference_process_passes_total{process}``, forward passes answered by each
            inference process (``WAGDAT_WORKERS`` > 1; its index, 0..N-1): how evenly the load spreads.
    """

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        r = self.registry
        self.requests = Counter("wagdat_requests", "HTTP requests", ["method", "route", "status"], registry=r)
        self.errors = Counter("wagdat_errors", "HTTP answers with status >= 400", ["route", "status"], registry=r)
        self.latency = Histogram(
            "wagdat_request_latency_seconds", "HTTP request latency", ["route"], buckets=LATENCY_BUCKETS, registry=r
        )
        self.inference = Histogram(
            "wagdat_inference_seconds", "one forward pass", ["model"], buckets=LATENCY_BUCKETS, registry=r
        )
        self.batch_requests = Histogram(
            "wagdat_batch_requests", "requests merged per forward pass", buckets=BATCH_BUCKETS, registry=r
        )
        self.batch_scenes = Histogram(
            "wagdat_batch_scenes", "scenes per forward pass", buckets=BATCH_BUCKETS, registry=r
        )
        self.batch_agents = Histogram(
            "wagdat_batch_agents", "agents per forward pass", buckets=(*BATCH_BUCKETS, 4096, 16384, 65536), registry=r
        )
        self.queue_depth = Gauge("wagdat_queue_depth", "prediction requests waiting for the model", registry=r)
        self.in_flight = Gauge("wagdat_predict_in_flight", "prediction requests being handled", registry=r)
        self.agents_predicted = Counter("wagdat_agents_predicted", "agents predicted", ["model"], registry=r)
        self.rejected = Counter("wagdat_rejected", "requests refused before the model", ["reason"], registry=r)
        self.process_passes = Counter(
            "wagdat_inference_process_passes", "forward passes per inference process", ["process"], registry=r
        )
