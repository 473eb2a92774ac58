"""The service's settings: one ``pydantic-settings`` class, read from ``WAGDAT_*`` environment variables.

Example: ``WAGDAT_MODEL_DIR=/srv/models WAGDAT_PORT=8080 WAGDAT_API_TOKEN=s3cret wagdat serve``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MODEL_DIR = REPO_ROOT / "models"

# The contract's hard limits (the OpenAPI schema states them); settings may only lower them.
CONTRACT_MAX_SCENES = 256
CONTRACT_MAX_AGENTS = 256
CONTRACT_MAX_SAMPLES = 100


class Settings(BaseSettings):
    """Everything the service reads from its environment (prefix ``WAGDAT_``).

    Attributes:
        model_dir: folder of ``*.pt`` checkpoints (``WAGDAT_MODEL_DIR``). ``None``: ``<repo>/models``, which may
            be absent (then only the builtin baselines are served); a folder named explicitly must exist.
        models: comma-separated names of the folder's checkpoints to serve (``WAGDAT_MODELS``, file names without
            ``.pt``; builtin baselines may be named too and are served in any case); ``None``: every checkpoint.
            A service for vehicles alone skips the pedestrian models' loading and memory (in every inference
            process); a name that is neither a checkpoint of the folder nor a builtin fails the start-up.
        default_model: the model a request without ``model`` gets (the vehicle model, ``wagdat``); when no such
            checkpoint is loaded, the first vehicle checkpoint, else the builtin ``cvm``.
        host, port: where ``wagdat serve`` listens.
        workers: inference processes (``service.pool``): above 1, the HTTP process hands each forward pass to
            whichever of them is free, whatever connection its request came on (each loads every model).
        max_scenes: scenes per request (at most 256).
        max_agents: agents per scene (at most 256).
        max_samples: K per request (at most 100).
        max_history_points: points per agent history accepted in a request (older ones would be cut anyway).
        max_predicted_points: agents x num_samples x horizon_steps of one request, summed over its scenes (what
            its forward pass computes and its answer carries); past it ``422`` ``limit_exceeded``. Merged requests
            share a pass only while their sum stays within it too. The default, 2 million, admits 7 scenes of 256
            agents at K = 100 over 10 steps (the shipped vehicle model: 2.4 GB peak, 6 s on 2 threads) or 256
            scenes of 39 agents at K = 20; the per-scene limits alone would allow 33 times that, tens of GB.
        max_body_bytes: request bodies above this get ``413``.
        body_timeout_s: how long the body of a request may take to arrive once its headers have, seconds; past it
            ``408`` and the connection is closed (a client that stalls mid-body holds no ``max_in_flight`` slot).
        batching: merge concurrent compatible requests into one forward pass.
        batch_window_ms: how long the batcher waits for more requests to merge, milliseconds; it only waits while
            other requests are still arriving, so a lone request is not delayed.
        max_batch_scenes: scenes in one merged forward pass.
        max_queue: requests waiting for the model; past it ``503`` with ``Retry-After``.
        max_in_flight: ``/predict`` requests being received, parsed, predicted or answered at once; past it ``503``
            before the body is read (bounds the work, and so the latency, of the requests that are accepted).
        retry_after_s: the ``Retry-After`` value sent with a ``503``, seconds.
        api_token: when set (non-empty), every endpoint but ``/healthz`` and ``/readyz`` needs
            ``Authorization: Bearer <token>``.
        torch_threads: ``torch.set_num_threads`` for the inference thread (0: torch's default).
        retain_freed_memory: keep freed memory in the process for the next forward pass instead of returning it to
            the system (glibc only, ``wagdat.memory``): no page faults on every pass's fresh tensors; the process
            keeps its peak heap.
        graceful_timeout_s: how long shutdown waits for in-flight requests, seconds.
        keep_alive_s: how long an idle HTTP/1.1 connection stays open, seconds. Longer than a client's own
            keep-alive expiry (httpx: 5 s), so the server never closes a connection a client is about to reuse
            (uvicorn's default of 5 s races httpx's: the client then reads a closed socket).
    """

    model_config = SettingsConfigDict(env_prefix="WAGDAT_", frozen=True, extra="ignore")

    model_dir: Path | None = None
    models: str | None = None
    default_model: str = "wagdat"
    host: str = "127.0.0.1"
    port: Annotated[int, Field(ge=0, le=65535)] = 8000
    workers: Annotated[int, Field(ge=1, le=64)] = 1
    max_scenes: Annotated[int, Field(ge=1, le=CONTRACT_MAX_SCENES)] = CONTRACT_MAX_SCENES
    max_agents: Annotated[int, Field(ge=1, le=CONTRACT_MAX_AGENTS)] = CONTRACT_MAX_AGENTS
    max_samples: Annotated[int, Field(ge=1, le=CONTRACT_MAX_SAMPLES)] = CONTRACT_MAX_SAMPLES
    max_history_points: Annotated[int, Field(ge=2, le=100_000)] = 1000
    max_predicted_points: Annotated[int, Field(ge=1)] = 2_000_000
    max_body_bytes: Annotated[int, Field(ge=1024)] = 16 * 1024 * 1024
    body_timeout_s: Annotated[float, Field(gt=0.0, le=3600.0)] = 30.0
    batching: bool = True
    batch_window_ms: Annotated[float, Field(ge=0.0, le=1000.0)] = 2.0
    max_batch_scenes: Annotated[int, Field(ge=1)] = 512
    max_queue: Annotated[int, Field(ge=1)] = 64
    max_in_flight: Annotated[int, Field(ge=1)] = 128
    retry_after_s: Annotated[int, Field(ge=1)] = 1
    api_token: SecretStr | None = None
    torch_threads: Annotated[int, Field(ge=0, le=1024)] = 0
    retain_freed_memory: bool = True
    graceful_timeout_s: Annotated[int, Field(ge=1)] = 30
    keep_alive_s: Annotated[int, Field(ge=1)] = 75

    @field_validator("api_token", mode="before")
    @classmethod
    def _empty_token_is_none(cls, value: object) -> object:
        # compose files pass ``WAGDAT_API_TOKEN: ${WAGDAT_API_TOKEN:-}``: an empty value means "no auth".
        return None if value == "" else value

    @field_validator("models", mode="after")
    @classmethod
    def _model_names(cls, value: str | None) -> str | None:
        if value is None or value.strip() == "":
            return None
        names = [n.strip() for n in value.split(",")]
        if any(not n for n in names):
            raise ValueError(f"an empty name in {value!r} (names separated by single commas)")
        return ",".join(names)

    @property
    def model_names(self) -> tuple[str, ...] | None:
        """``models`` as a tuple of names (``None``: every checkpoint)."""
        return None if self.models is None else tuple(self.models.split(","))

    @property
    def resolved_model_dir(self) -> Path:
        return self.model_dir if self.model_dir is not None else DEFAULT_MODEL_DIR
