"""A Python client for the prediction service (``wagdat serve``): the one the co-simulation uses.

    from wagdat.client import ServiceClient

    with ServiceClient("http://127.0.0.1:8000") as client:
        prediction = client.predict_scenes([scene], model="wagdat", num_samples=20, seed=7)
        samples = prediction.scenes[0].samples  # float32 [agents, K, horizon_steps, 3]: x, y, heading

A scene is the ``POST /predict`` contract's JSON object (README, "The service API"): ``scene_id``, an optional
``network`` and ``agents``, each with ``agent_id``, ``kind`` and ``history`` (oldest point first, ``[x, y,
heading]`` or ``[x, y]``, metres and radians; lists or a numpy array). ``predict_scenes`` asks for the samples as
base64 (1.8x less to send than JSON lists, 10x faster to decode) and gives them back as numpy arrays, agents in request
order. ``predict`` sends any body as it is and gives the parsed answer back.

Transport errors and 502/503/504 answers are retried with back-off (a 503's ``Retry-After`` is honoured, capped);
after the retries ``ServiceUnavailable``; a 4xx answer is never retried: ``ServiceRejected``, with the service's
message (which names the offending field).
"""

from __future__ import annotations

import base64
import contextlib
import math
import statistics
import time
from dataclasses import dataclass
from typing import Any

import httpx
import numpy as np
import orjson

# Hard limits of the HTTP contract; /v1/models may announce lower ones.
CONTRACT_MAX_SCENES = 256
CONTRACT_MAX_AGENTS = 256
CONTRACT_MAX_SAMPLES = 100
# Header the service may set with its own processing time (seconds).
SERVER_TIMING_HEADER = "server-timing"  # the service sends "app;dur=MS"
# A 503's Retry-After is honoured up to this many seconds: a caller in a simulation loop should not stall longer.
MAX_RETRY_AFTER_S = 5.0


class ServiceUnavailable(Exception):
    """The service did not answer (after retries): connection refused, timeout, 5xx."""


class ServiceRejected(Exception):
    """The service answered with a 4xx: the request itself is wrong (or not allowed)."""


@dataclass(frozen=True)
class ModelSpec:
    """One model as ``GET /v1/models`` describes it.

    Attributes:
        name, version, kind: registry name, checkpoint hash (``builtin``), ``vehicle`` or ``pedestrian``.
        dt: seconds between history points and predicted steps.
        history_steps: the most history points it reads.
        horizon_steps: the longest horizon it predicts, in steps.
        max_scenes, max_agents, max_samples: the request limits that apply to it.
        max_predicted_points: agents x samples x steps that one request may ask for; ``None``: the service
            announces no such limit (one older than it).
        sample_select: how it picks its samples by default; ``None``: it offers no choice (or the service is
            older than the field).
    """

    name: str
    version: str
    kind: str
    dt: float
    history_steps: int
    horizon_steps: int
    max_scenes: int = CONTRACT_MAX_SCENES
    max_agents: int = CONTRACT_MAX_AGENTS
    max_samples: int = CONTRACT_MAX_SAMPLES
    sample_select: str | None = None
    max_predicted_points: int | None = None

    def __post_init__(self) -> None:
        if self.dt <= 0 or self.history_steps < 1 or self.horizon_steps < 1:
            raise ValueError(f"model {self.name!r}: bad dt/history_steps/horizon_steps in /v1/models")
        if min(self.max_scenes, self.max_agents, self.max_samples, self.max_predicted_points or 1) < 1:
            raise ValueError(f"model {self.name!r}: limits must be >= 1")


def _limit(d: dict[str, Any], *names: str, default: int) -> int:
    for n in names:
        if isinstance(d.get(n), int | float):
            return int(d[n])
    return default


def parse_models(body: Any) -> dict[str, ModelSpec]:
    """``GET /v1/models``'s body -> specs by name.

    Accepts ``{"models": [...], "limits": {...}}`` or a bare list; limits may be given per model or once.
    """
    entries = body.get("models", []) if isinstance(body, dict) else body
    if not isinstance(entries, list):
        raise ValueError("/v1/models: expected a list of models")
    top = body.get("limits", {}) if isinstance(body, dict) else {}
    out: dict[str, ModelSpec] = {}
    for e in entries:
        lim = {**(top if isinstance(top, dict) else {}), **(e.get("limits") or {})}
        out[str(e["name"])] = ModelSpec(
            name=str(e["name"]),
            version=str(e.get("version", "unknown")),
            kind=str(e.get("kind", "vehicle")),
            dt=float(e["dt"]),
            history_steps=int(e["history_steps"]),
            horizon_steps=int(e["horizon_steps"]),
            max_scenes=_limit(lim, "max_scenes", "scenes", default=CONTRACT_MAX_SCENES),
            max_agents=_limit(lim, "max_agents", "max_agents_per_scene", "agents", default=CONTRACT_MAX_AGENTS),
            max_samples=_limit(lim, "max_samples", "max_num_samples", "num_samples", default=CONTRACT_MAX_SAMPLES),
            sample_select=str(e["sample_select"]) if e.get("sample_select") is not None else None,
            max_predicted_points=_limit(lim, "max_predicted_points", default=0) or None,
        )
    return out


@dataclass
class CallTiming:
    """Where one ``/predict`` call's time went, seconds.

    Attributes:
        http_s: wall time of the HTTP exchange (all tries, back-off excluded).
        service_s: the service's own time from ``Server-Timing: app;dur=MS``, or ``None`` when it sent none.
        encode_s, decode_s: JSON encoding of the request, decoding of the response.
        tries: HTTP attempts made.
        bytes_sent, bytes_received: body sizes.
    """

    http_s: float = 0.0
    service_s: float | None = None
    encode_s: float = 0.0
    decode_s: float = 0.0
    tries: int = 0
    bytes_sent: int = 0
    bytes_received: int = 0


def server_time_s(header: str | None) -> float | None:
    """Seconds of the ``app`` metric of a ``Server-Timing`` header (``app;dur=12.5`` -> 0.0125), else ``None``."""
    for metric in (header or "").split(","):
        name, *params = (p.strip() for p in metric.split(";"))
        if name != "app":
            continue
        for param in params:
            key, _, value = param.partition("=")
            if key.strip() == "dur":
                with contextlib.suppress(ValueError):
                    return float(value) / 1000.0
    return None


def scene_samples(scene: dict[str, Any], agent_ids: list[str], num_samples: int, horizon_steps: int) -> np.ndarray:
    """One answered scene's samples as float32 ``[agents, K, T, 3]``, in the order of ``agent_ids``.

    Reads ``samples_base64`` (little-endian float32, agents in request order) or, from a service that answered with
    nested lists, each agent's ``samples``.

    Raises:
        ValueError (``binascii.Error`` included), KeyError: the scene does not hold those agents' samples.
    """
    if scene.get("samples_base64") is None:
        lists = {a["agent_id"]: a["samples"] for a in scene["agents"]}
        return np.asarray([lists[a] for a in agent_ids], dtype=np.float32)
    if [a["agent_id"] for a in scene["agents"]] != agent_ids:
        raise ValueError(f"scene {scene.get('scene_id')!r}: agents answered out of request order")
    raw = base64.b64decode(scene["samples_base64"], validate=True)
    shape = (len(agent_ids), num_samples, horizon_steps, 3)
    if len(raw) != 4 * math.prod(shape):
        raise ValueError(f"scene {scene.get('scene_id')!r}: {len(raw) // 4} numbers for samples of shape {shape}")
    return np.frombuffer(raw, dtype="<f4").reshape(shape)


def _error_message(resp: httpx.Response) -> str:
    try:
        body = resp.json()
    except ValueError:
        return resp.text[:200]
    if isinstance(body, dict):
        for key in ("detail", "message", "error"):
            if key in body:
                return str(body[key])[:300]
    return str(body)[:300]


class ServiceClient:
    """A small synchronous client for the prediction service.

    Args:
        base_url: ``http://host:port``.
        connect_timeout_s, read_timeout_s: httpx timeouts.
        retries: retries after a transport error or a 502/503/504 (0: one try only).
        backoff_s: first back-off; doubles with each retry (a 503's ``Retry-After`` takes precedence, capped).
        api_token: sent as ``Authorization: Bearer`` when given.
        transport: an httpx transport (tests pass ``httpx.MockTransport``).
    """

    def __init__(
        self,
        base_url: str,
        *,
        connect_timeout_s: float = 2.0,
        read_timeout_s: float = 30.0,
        retries: int = 2,
        backoff_s: float = 0.2,
        api_token: str | None = None,
        transport: httpx.BaseTransport | None = None,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.retries = retries
        self.backoff_s = backoff_s
        headers = {"content-type": "application/json", "accept": "application/json"}
        if api_token:
            headers["authorization"] = f"Bearer {api_token}"
        timeout = httpx.Timeout(read_timeout_s, connect=connect_timeout_s)
        # trust_env=False: a proxy from the environment must not sit between us and a loopback service.
        self._http = httpx.Client(
            base_url=self.base_url, headers=headers, timeout=timeout, trust_env=False, transport=transport
        )

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> ServiceClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _send(self, method: str, path: str, content: bytes | None, retries: int) -> tuple[httpx.Response, float, int]:
        """One request with retries; returns the response, the HTTP time and the number of tries."""
        http_s = 0.0
        last: str = ""
        for attempt in range(retries + 1):
            wait = self.backoff_s * 2**attempt
            t0 = time.perf_counter()
            try:
                resp = self._http.request(method, path, content=content)
            except httpx.TransportError as exc:
                http_s += time.perf_counter() - t0
                last = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
            else:
                http_s += time.perf_counter() - t0
                if resp.status_code < 400:
                    return resp, http_s, attempt + 1
                if resp.status_code in (502, 503, 504):
                    last = f"HTTP {resp.status_code}: {_error_message(resp)}"
                    retry_after = resp.headers.get("retry-after")
                    if retry_after is not None:
                        with contextlib.suppress(ValueError):
                            wait = min(float(retry_after), MAX_RETRY_AFTER_S)
                else:
                    raise ServiceRejected(f"{method} {path}: HTTP {resp.status_code}: {_error_message(resp)}")
            if attempt < retries:
                time.sleep(wait)
        raise ServiceUnavailable(f"{method} {self.base_url}{path}: {last}")

    def get_json(self, path: str, retries: int | None = None) -> Any:
        resp, _, _ = self._send("GET", path, None, self.retries if retries is None else retries)
        return resp.json()

    def models(self, retries: int | None = None) -> dict[str, ModelSpec]:
        """``GET /v1/models`` parsed into ``ModelSpec`` by name."""
        return parse_models(self.get_json("/v1/models", retries))

    def ready(self, timeout_s: float | None = None) -> bool:
        """Whether ``GET /readyz`` answers 200 right now (one try; ``timeout_s``: instead of the client's timeouts)."""
        try:
            return self._http.get("/readyz", timeout=timeout_s or self._http.timeout).status_code == 200
        except httpx.TransportError:
            return False

    def wait_ready(self, timeout_s: float, poll_s: float = 0.5) -> bool:
        """Poll ``GET /readyz`` until it answers 200 (``True``) or ``timeout_s`` has passed (``False``); a service
        that accepts the connection but does not answer is not waited for past the deadline."""
        deadline = time.monotonic() + timeout_s
        while not self.ready(max(0.05, deadline - time.monotonic())):
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            time.sleep(min(poll_s, left))
        return True

    def round_trip_s(self, tries: int = 5) -> float:
        """Median wall time of a ``GET /readyz``: the transport cost to subtract when no process-time header."""
        times = []
        for _ in range(tries):
            t0 = time.perf_counter()
            with contextlib.suppress(httpx.TransportError):
                self._http.get("/readyz")
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    def predict(self, payload: dict[str, Any], retries: int | None = None) -> tuple[dict[str, Any], CallTiming]:
        """``POST /predict``.

        Raises:
            ServiceUnavailable: no answer after the retries.
            ServiceRejected: a 4xx answer.
        """
        timing = CallTiming()
        t0 = time.perf_counter()
        # orjson: several times faster than json on these bodies of numbers (the client's JSON was 20 % of a run).
        content = orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)
        timing.encode_s = time.perf_counter() - t0
        timing.bytes_sent = len(content)
        resp, timing.http_s, timing.tries = self._send(
            "POST", "/predict", content, self.retries if retries is None else retries
        )
        timing.service_s = server_time_s(resp.headers.get(SERVER_TIMING_HEADER))
        t0 = time.perf_counter()
        raw = resp.content
        timing.bytes_received = len(raw)
        body = orjson.loads(raw)
        timing.decode_s = time.perf_counter() - t0
        return body, timing

    def predict_scenes(
        self,
        scenes: list[dict[str, Any]],
        *,
        model: str | None = None,
        num_samples: int = 20,
        horizon_steps: int | None = None,
        seed: int | None = None,
        mode: str = "sample",
        sample_select: str | None = None,
        retries: int | None = None,
    ) -> Prediction:
        """``POST /predict`` for ``scenes``; the samples come back as numpy arrays.

        Args:
            scenes: the contract's scene objects (``scene_id``, optional ``network``, ``agents``).
            model: a name of ``GET /v1/models`` (``None``: the service's default model).
            num_samples: K, 1..100.
            horizon_steps: predicted steps (``None``: the model's trained horizon).
            seed: the same request with the same seed gives the same samples (``None``: unseeded).
            mode: ``"sample"`` or ``"mean"`` (the single best guess).
            sample_select: ``"iid"``, ``"kmeans"`` or ``"kmedoids"`` for a model that offers the choice.
            retries: instead of the client's own.

        Raises:
            ServiceUnavailable: no answer after the retries.
            ServiceRejected: a 4xx answer (its message names the field).
            ValueError: an answer that does not hold the samples asked for.
        """
        payload: dict[str, Any] = {"num_samples": num_samples, "mode": mode, "samples_encoding": "base64"}
        optional = {"model": model, "horizon_steps": horizon_steps, "seed": seed, "sample_select": sample_select}
        payload.update({k: v for k, v in optional.items() if v is not None})
        payload["scenes"] = scenes
        body, timing = self.predict(payload, retries)
        try:
            k, t = int(body["num_samples"]), int(body["horizon_steps"])
            answered = {scene["scene_id"]: scene for scene in body["scenes"]}
            out = []
            for scene in scenes:
                got = answered[scene["scene_id"]]
                ids = [str(a["agent_id"]) for a in scene["agents"]]
                samples = scene_samples(got, ids, k, t).copy()  # writable: base64's are a view of the answer's bytes
                out.append(ScenePrediction(got["scene_id"], bool(got["context_used"]), ids, samples))
            return Prediction(
                model=str(body["model"]),
                model_version=str(body["model_version"]),
                dt=float(body["dt"]),
                horizon_steps=t,
                num_samples=k,
                mode=str(body.get("mode", mode)),
                sample_select=body.get("sample_select"),
                scenes=out,
                timing=timing,
            )
        except (KeyError, TypeError) as exc:
            raise ValueError(f"POST /predict: an answer without the samples asked for ({exc!r})") from None


@dataclass(frozen=True)
class ScenePrediction:
    """One scene of an answer.

    Attributes:
        scene_id, context_used: as the service answered (``context_used``: the scene's network map fed the model).
        agent_ids: the scene's agents, in request order.
        samples: float32 ``[agents, K, horizon_steps, 3]``: x, y (metres) and heading (radians) in the request's
            frame, agents in the order of ``agent_ids``.
    """

    scene_id: str
    context_used: bool
    agent_ids: list[str]
    samples: np.ndarray


@dataclass(frozen=True)
class Prediction:
    """The answer to ``ServiceClient.predict_scenes``.

    Attributes:
        model, model_version: the model that answered and its checkpoint's content hash (``builtin`` for the
            parameter-free baselines).
        dt: seconds between predicted points.
        horizon_steps, num_samples: T and K of every scene's samples.
        mode: ``sample`` (K samples) or ``mean`` (the model's single best guess in each of the K places).
        sample_select: how the samples were drawn (``None``: the model offers no choice).
        scenes: in request order.
        timing: where the call's time went.
    """

    model: str
    model_version: str
    dt: float
    horizon_steps: int
    num_samples: int
    mode: str
    sample_select: str | None
    scenes: list[ScenePrediction]
    timing: CallTiming
