"""The co-simulation client: SUMO in lock-step with the prediction service, scored online.

Every ``period`` simulated seconds the vehicles' recent states (read by the recorder's ``LiveReader`` and
converted by ``sumo_scenarios.convert``: centre, radians counter-clockwise from +x) go to the service's
``POST /predict`` in one batched request per model; the hypotheses are kept, keyed by vehicle and time, until
SUMO has simulated the vehicle's real future, then scored with ``wagdat.metrics`` (minADE_K, minFDE_K, miss rate
at 1..5 s) and dropped, so memory stays bounded by the longest horizon.

The moving parts:

- ``wagdat.client.ServiceClient``: httpx with timeouts and bounded retries with back-off (``503`` honours
  ``Retry-After``); the public Python client of the service.
- ``StateRing`` / ``VehicleSlots``: the last few seconds of every vehicle's states on the SUMO step grid, one
  slot per vehicle, written and read with vectorised numpy indexing.
- ``score_predictions`` (``wagdat.metrics.min_ade_fde`` underneath), ``HorizonSums`` and ``ModelScores``: per
  model and horizon, sums and counts (mergeable across seeds and processes).
- ``CoSimulation``: the lock-step loop of one seed; ``run_cosim``: several seeds, in parallel processes if asked
  (libsumo runs one simulation per process), results merged.

Bookkeeping is explicit: a vehicle that leaves the network before a horizon ends is scored on the steps it has,
in a separate ``partial`` block; teleported vehicles are excluded and counted; vehicles with too short a history
are counted; periods the service missed are counted and their time spans reported.
"""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import logging
import math
import multiprocessing
import time
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from sumo_scenarios.convert import sumo_to_model
from sumo_scenarios.recorder import (  # the recorder's vClass -> kind choice, shared on purpose; SUMO's seed range
    _KIND_OF_VCLASS,
    SUMO_MAX_SEED,
)
from wagdat.client import (
    CONTRACT_MAX_SAMPLES,
    CallTiming,
    ModelSpec,
    ServiceClient,
    ServiceRejected,
    ServiceUnavailable,
    scene_samples,
)
from wagdat.config import SAMPLE_SELECTS
from wagdat.errors import UserError
from wagdat.layout import HEADING, SPEED, STATE_DIM, AgentKind, X, Y

log = logging.getLogger(__name__)

HORIZONS_S = (1.0, 2.0, 3.0, 4.0, 5.0)
MISS_THRESHOLD_M = 2.0
# The service's contract: a history needs at least two points (a position and a velocity).
MIN_HISTORY_POINTS = 2
# Due predictions are scored together every this many simulated seconds: a scoring call costs ~3 ms of Python
# whatever its size (one group or ten), and one call per period took a fifth of the roundabout's wall time
# (``benchmarks/cosim_speed.py``). The ring keeps that much more history, so the result is the same.
SCORE_EVERY_S = 2.0
MAX_SEED = SUMO_MAX_SEED  # SUMO's --seed is a C int (a larger one fails its start: "While processing option 'seed'")
# The elements of a route file that depart vehicles (persons and containers are not predicted).
_DEPARTING = frozenset({"vehicle", "trip", "flow"})


# --- configuration ---------------------------------------------------------------------------------------------


class ConfigError(ValueError):
    """A ``CosimConfig`` setting out of range.

    Attributes:
        field: the dataclass field (the CLI names its option instead: ``sumo_scenarios.cosim_commands``).
        problem: what is wrong with it, e.g. ``must be >= 0, got -1``.
    """

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.problem = problem


def _positive(x: float) -> bool:
    """``x`` > 0 and finite (NaN fails every comparison, so ``x <= 0`` alone lets it through)."""
    return math.isfinite(x) and x > 0


@dataclass(frozen=True)
class NetworkSource:
    """Which network SUMO runs: one of ours by name, a user ``.sumocfg``, or a user net + route file.

    Attributes:
        scenario: a registered scenario name (``roundabout``, ``intersection``, ``highway_ramp``).
        sumocfg: a user SUMO configuration file.
        net_file, route_file: a user network and its routes (both needed).
    """

    scenario: str | None = None
    sumocfg: Path | None = None
    net_file: Path | None = None
    route_file: Path | None = None

    def __post_init__(self) -> None:
        given = [self.scenario is not None, self.sumocfg is not None, self.net_file is not None]
        if sum(given) != 1:
            raise UserError("give exactly one of --scenario, --sumocfg, or --net-file with --route-file")
        if (self.net_file is None) != (self.route_file is None):
            raise UserError("--net-file and --route-file go together")
        for opt, path in (
            ("--sumocfg", self.sumocfg),
            ("--net-file", self.net_file),
            ("--route-file", self.route_file),
        ):
            if path is not None and not Path(path).is_file():
                raise UserError(f"{opt}: {path} does not exist or is not a file")

    @property
    def known(self) -> bool:
        """Whether this is one of our scenarios (the service holds context maps for those)."""
        return self.scenario is not None

    @property
    def name(self) -> str:
        """The scenario name, or the user file's stem (``my_city`` for ``my_city.sumocfg``)."""
        if self.scenario is not None:
            return self.scenario
        path = Path(self.sumocfg if self.sumocfg is not None else self.net_file)  # type: ignore[arg-type]
        stem = path.name
        for suffix in (".sumocfg", ".net.xml", ".xml"):
            if stem.endswith(suffix):
                return stem[: -len(suffix)]
        return path.stem

    def describe(self) -> dict[str, str | None]:
        return {
            "scenario": self.scenario,
            "sumocfg": str(self.sumocfg) if self.sumocfg else None,
            "net_file": str(self.net_file) if self.net_file else None,
            "route_file": str(self.route_file) if self.route_file else None,
        }


def _has_element(path: Path, tags: frozenset[str]) -> bool:
    """Whether ``path`` holds an element named one of ``tags`` (reading stops at the first)."""
    for event, elem in ET.iterparse(path, events=("start", "end")):
        if event == "start" and elem.tag.rsplit("}", 1)[-1] in tags:
            return True
        if event == "end":
            elem.clear()  # bounded memory on a big file
    return False


def check_source(source: NetworkSource) -> None:
    """Check a user network's files before the service is contacted or SUMO started.

    The files are checked as ``start_simulation`` checks them (``recorder.check_xml``: existence, well-formed XML,
    root element, a net with edges), a ``.sumocfg``'s net-file too; and a route file must depart a vehicle: SUMO
    would start on one that departs none, simulate an empty network, and the report would be a table of ``-``.

    Raises:
        UserError: the file, and what is wrong.
    """
    from sumo_scenarios.recorder import check_xml

    if source.sumocfg is not None:
        from sumo_scenarios.cosim_report import net_file_of

        check_xml(source.sumocfg, "sumocfg")
        net = net_file_of(source)
        if net is not None and net.is_file():  # a missing one: SUMO's own message names it
            check_xml(net, "net")
    elif source.net_file is not None and source.route_file is not None:
        check_xml(source.net_file, "net")
        routes = check_xml(source.route_file, "route")
        if not _has_element(routes, _DEPARTING):
            raise UserError(
                f"--route-file {source.route_file}: departs no vehicle (no <vehicle>, <trip> or <flow>): "
                "nothing to predict"
            )


@dataclass(frozen=True)
class CosimConfig:
    """Settings of one co-simulation run (all seeds).

    Attributes:
        source: the network.
        service_url: base URL of the prediction service.
        models: model names to query, each on the same states.
        num_samples: K hypotheses per vehicle.
        duration_s: simulated seconds during which predictions are requested (after the warm-up); SUMO then runs
            on for the longest horizon so the last predictions are scored too.
        warmup_s: simulated seconds before the first request (fills the network, builds histories).
        seed: the first SUMO seed.
        period_s: seconds between requests (``None``: the largest dt of the queried models).
        step_length_s: SUMO step length in seconds; every model dt and the period must be multiples of it.
        horizons_s: the horizons scored, seconds.
        miss_threshold_m: a prediction misses when its best final error exceeds this, metres.
        min_history_points: vehicles with fewer observed points are counted, not sent.
        snapshots: prediction times kept whole for the snapshot plots (first seed only).
        connect_timeout_s, read_timeout_s: httpx timeouts, seconds.
        retries: retries after a failed request (transport error, 502/503/504) before the period is missed.
        backoff_s: first back-off, seconds; doubles with each retry.
        api_token: bearer token when the service requires one.
        wait_ready_s: wait up to this many seconds for the service's ``/readyz`` to answer 200 before the run (a
            client started beside the service, as in ``docker/compose.yaml``); 0: check once and fail at once.
        pipeline: requests on the wire at once, sent by worker threads while SUMO simulates on (0: send each one
            and wait for it in the loop); up to ``max(2, pipeline)`` periods per model are in flight. The client's
            JSON and scoring overlap the service's forward passes, and with 3 or more two requests wait in the
            service's queue and share one forward pass (seeded requests merge). On 2 cores with the service beside
            it, the roundabout every 0.5 s ran at 21.4x / 23.3x real time with 2, 25.8x / 25.5x with 3 and 24.0x /
            24.4x with 4 (``benchmarks/cosim_speed.py``, two rounds side by side).
        sample_select: ``"iid"``, ``"kmeans"`` or ``"kmedoids"``: asked of every queried model that offers the
            choice (its ``/v1/models`` ``sample_select`` is not null; the others are queried as usual); ``None``: each
            model's own. I.i.d. samples (the shipped model's own, with its quantile noise) cost about 0.6x the
            forward pass of the K-means or K-medoids selection from 1.6 K draws.
        progress: show a tqdm progress bar.

    Raises:
        UserError: a setting out of range that names its CLI option itself (``--duration``, ``-k``, ...).
        ConfigError: any other setting out of range (NaN and infinities included), naming the field; the CLI
            (``cosim_commands.cosim_config``) turns those of its options into ``UserError``s.
    """

    source: NetworkSource
    service_url: str = "http://127.0.0.1:8000"
    models: tuple[str, ...] = ("wagdat", "cvm")
    num_samples: int = 20
    duration_s: float = 120.0
    warmup_s: float = 30.0
    seed: int = 1
    period_s: float | None = None
    step_length_s: float = 0.1
    horizons_s: tuple[float, ...] = HORIZONS_S
    miss_threshold_m: float = MISS_THRESHOLD_M
    min_history_points: int = MIN_HISTORY_POINTS
    snapshots: int = 3
    connect_timeout_s: float = 2.0
    read_timeout_s: float = 30.0
    retries: int = 2
    backoff_s: float = 0.2
    api_token: str | None = None
    wait_ready_s: float = 0.0
    pipeline: int = 3
    sample_select: str | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        if not self.models:
            raise UserError("--models: give at least one model name")
        if len(set(self.models)) != len(self.models):
            raise UserError(f"--models: a model is named twice in {','.join(self.models)}")
        if not 1 <= self.num_samples <= CONTRACT_MAX_SAMPLES:
            raise UserError(f"-k: must be in 1..{CONTRACT_MAX_SAMPLES}, got {self.num_samples}")
        if not _positive(self.duration_s):
            raise UserError(f"--duration: must be positive and finite, got {self.duration_s}")
        if not (math.isfinite(self.warmup_s) and self.warmup_s >= 0):
            raise UserError(f"--warmup: must be >= 0 and finite, got {self.warmup_s}")
        if self.period_s is not None and not _positive(self.period_s):
            raise UserError(f"--period: must be positive and finite, got {self.period_s}")
        if not 0 < self.step_length_s <= 1.0:
            raise UserError(f"--step-length: must be in (0, 1] seconds, got {self.step_length_s}")
        if not self.horizons_s or not all(_positive(h) for h in self.horizons_s):
            raise ConfigError("horizons_s", f"must be positive and finite, got {self.horizons_s}")
        if not _positive(self.miss_threshold_m):
            raise ConfigError("miss_threshold_m", f"must be positive and finite, got {self.miss_threshold_m}")
        if self.min_history_points < MIN_HISTORY_POINTS:
            raise ConfigError("min_history_points", f"must be >= {MIN_HISTORY_POINTS}, got {self.min_history_points}")
        if not 0 <= self.pipeline <= 8:
            raise UserError(f"--pipeline: must be in 0..8, got {self.pipeline}")
        if self.sample_select is not None and self.sample_select not in SAMPLE_SELECTS:
            raise UserError(f"--sample-select: must be one of {', '.join(SAMPLE_SELECTS)}, got {self.sample_select!r}")
        if not 0 <= self.wait_ready_s <= 3600:
            raise UserError(f"--wait-ready: must be in 0..3600 seconds, got {self.wait_ready_s}")
        # Checked here, not only where SUMO starts: a bad seed must fail before the service is contacted.
        if not 0 <= self.seed <= MAX_SEED:
            raise ConfigError("seed", f"must be in 0..{MAX_SEED}, got {self.seed}")
        for name in ("snapshots", "retries"):
            if getattr(self, name) < 0:
                raise ConfigError(name, f"must be >= 0, got {getattr(self, name)}")
        if not (math.isfinite(self.backoff_s) and self.backoff_s >= 0):
            raise ConfigError("backoff_s", f"must be >= 0 and finite, got {self.backoff_s}")
        for name in ("connect_timeout_s", "read_timeout_s"):
            if not _positive(getattr(self, name)):
                raise ConfigError(name, f"must be a positive, finite number of seconds, got {getattr(self, name)}")
        if not self.service_url.startswith(("http://", "https://")):
            raise UserError(f"--service-url: expected http://HOST:PORT, got {self.service_url!r}")

    def settings(self) -> dict[str, Any]:
        """The run's settings as JSON-serialisable facts (for ``results.json``); the token is left out."""
        d = asdict(self)
        d["source"] = self.source.describe()
        d.pop("api_token")
        d.pop("progress")
        return d


def steps_of(seconds: float, step_length_s: float, what: str) -> int:
    """``seconds`` as a whole number of SUMO steps; a ``UserError`` when it is not a multiple of the step."""
    n = round(seconds / step_length_s)
    if n < 1 or abs(n * step_length_s - seconds) > 1e-6:
        raise UserError(f"{what} ({seconds} s) is not a positive multiple of the SUMO step length ({step_length_s} s)")
    return n


def parse_seeds(seeds: str | None, first: int) -> tuple[int, ...]:
    """``--seeds``: a count (``"3"``: first, first+1, first+2) or a comma-separated list (``"1,5,9"``)."""
    if seeds is None or seeds.strip() == "":
        return (first,)
    text = seeds.strip()
    try:
        if "," in text:
            out = tuple(int(s) for s in text.split(",") if s.strip())
        else:
            n = int(text)
            if n < 1:
                raise UserError(f"--seeds: a count must be >= 1, got {n}")
            out = tuple(range(first, first + n))
    except ValueError:
        raise UserError(f"--seeds: expected a count or a comma-separated list of integers, got {seeds!r}") from None
    if not out or len(set(out)) != len(out):
        raise UserError(f"--seeds: expected distinct seeds, got {seeds!r}")
    bad = [s for s in out if not 0 <= s <= MAX_SEED]
    if bad:
        raise UserError(f"--seeds: seeds must be in 0..{MAX_SEED}, got {bad[0]} (from {seeds!r} and --seed {first})")
    return out


# --- requests -------------------------------------------------------------------------------------------


def predict_payload(
    spec: ModelSpec, k: int, horizon: int, seed: int, scenes: list[dict[str, Any]], sample_select: str | None
) -> dict[str, Any]:
    """One ``POST /predict`` body; ``sample_select`` goes only to a model that offers the choice."""
    payload: dict[str, Any] = {
        "model": spec.name,
        "num_samples": k,
        "horizon_steps": horizon,
        "seed": seed,
        # One float32 string per scene: ~4x less to send and ~10x faster to decode than nested lists.
        "samples_encoding": "base64",
        "scenes": scenes,
    }
    if sample_select is not None and spec.sample_select is not None:
        payload["sample_select"] = sample_select
    return payload


def connect(config: CosimConfig) -> tuple[ServiceClient, dict[str, ModelSpec]]:
    """Open a client and check the service: reachable, and serving every model of ``config.models``.

    With ``config.wait_ready_s`` it first waits that long for ``/readyz`` to turn 200.

    Raises:
        UserError: unreachable (one line, within a few seconds, or once the wait is over), not ready within the
            wait, or a model it does not serve.
    """
    client = ServiceClient(
        config.service_url,
        connect_timeout_s=config.connect_timeout_s,
        read_timeout_s=config.read_timeout_s,
        retries=config.retries,
        backoff_s=config.backoff_s,
        api_token=config.api_token,
    )
    if config.wait_ready_s > 0 and not client.wait_ready(config.wait_ready_s):
        client.close()
        raise UserError(
            f"--wait-ready: the service at {config.service_url} was not ready within {config.wait_ready_s:g} s "
            "(GET /readyz never answered 200)"
        )
    try:
        served = client.models(retries=1)
    except ServiceUnavailable as exc:
        client.close()
        raise UserError(f"--service-url: the service at {config.service_url} is unreachable ({exc})") from None
    except (ServiceRejected, ValueError, KeyError, TypeError) as exc:
        client.close()
        raise UserError(f"--service-url: {config.service_url} did not give a usable /v1/models ({exc})") from None
    missing = [m for m in config.models if m not in served]
    if missing:
        client.close()
        raise UserError(
            f"--models: {', '.join(missing)} not served by {config.service_url} "
            f"(it serves: {', '.join(served) or 'nothing'})"
        )
    return client, {m: served[m] for m in config.models}


# --- live state buffers ----------------------------------------------------------------------------------------


class StateRing:
    """The last ``capacity`` SUMO steps of every vehicle's state, one row (slot) per vehicle.

    Attributes:
        states: [S, C, 4] float64 ``layout.STATE_FIELDS`` (x, y, heading, speed) at ring position ``step % C``.
        step: [S, C] int64 the SUMO step each entry was written at (-1: empty); an entry is valid for step s
            only if ``step[slot, s % C] == s``, so stale entries never pass for recent ones.
    """

    def __init__(self, capacity: int, slots: int = 256) -> None:
        if capacity < 2:
            raise ValueError(f"capacity must be >= 2, got {capacity}")
        self.capacity = capacity
        self.states = np.zeros((slots, capacity, STATE_DIM))
        self.step = np.full((slots, capacity), -1, dtype=np.int64)

    @property
    def num_slots(self) -> int:
        return self.states.shape[0]

    def grow(self, slots: int) -> None:
        """Make room for at least ``slots`` slots (doubling)."""
        n = self.num_slots
        if slots <= n:
            return
        new = max(slots, 2 * n)
        self.states = np.concatenate([self.states, np.zeros((new - n, self.capacity, STATE_DIM))])
        self.step = np.concatenate([self.step, np.full((new - n, self.capacity), -1, dtype=np.int64)])

    def clear(self, slot: int) -> None:
        self.step[slot] = -1

    def write(self, step: int, slots: np.ndarray, values: np.ndarray) -> None:
        """Store ``values`` [n, 4] of ``slots`` [n] at ``step``."""
        pos = step % self.capacity
        self.states[slots, pos] = values
        self.step[slots, pos] = step

    def gather(self, slots: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States of ``slots`` [n] at ``steps`` [n, T] -> values [n, T, 4] and valid [n, T]."""
        pos = steps % self.capacity
        rows = slots[:, None]
        valid = (self.step[rows, pos] == steps) & (steps >= 0)
        return self.states[rows, pos], valid


class VehicleSlots:
    """Maps SUMO vehicle ids to ``StateRing`` slots; a freed slot rests ``quarantine`` steps before reuse.

    The quarantine outlasts the longest prediction horizon, so a prediction made before a vehicle left is scored
    against that vehicle's entries and never against a newcomer's.

    Attributes:
        vehicle_id: [S] the id holding each slot ("" when free).
        length, width: [S] metres.
        kind: [S] the contract's agent kind (``vehicle``, ``cyclist``).
        teleport_step: [S] the step the slot's vehicle started a teleport (-1: none).
    """

    def __init__(self, ring: StateRing, quarantine: int) -> None:
        self.ring = ring
        self.quarantine = quarantine
        self.index: dict[str, int] = {}
        self.vehicle_id: list[str] = [""] * ring.num_slots
        self.length = np.full(ring.num_slots, np.nan)
        self.width = np.full(ring.num_slots, np.nan)
        self.kind: list[str] = ["vehicle"] * ring.num_slots
        self.teleport_step = np.full(ring.num_slots, -1, dtype=np.int64)
        self._free: list[int] = list(range(ring.num_slots - 1, -1, -1))
        self._resting: list[tuple[int, int]] = []  # (free again at step, slot), in step order

    def _grow(self) -> None:
        n = self.ring.num_slots
        self.ring.grow(n + 1)
        m = self.ring.num_slots
        self.vehicle_id += [""] * (m - n)
        self.kind += ["vehicle"] * (m - n)
        self.length = np.concatenate([self.length, np.full(m - n, np.nan)])
        self.width = np.concatenate([self.width, np.full(m - n, np.nan)])
        self.teleport_step = np.concatenate([self.teleport_step, np.full(m - n, -1, dtype=np.int64)])
        self._free = list(range(m - 1, n - 1, -1)) + self._free

    def _allocate(self, vid: str) -> int:
        if not self._free:
            self._grow()
        slot = self._free.pop()
        self.ring.clear(slot)
        self.vehicle_id[slot] = vid
        self.teleport_step[slot] = -1
        self.length[slot] = np.nan
        self.width[slot] = np.nan
        self.kind[slot] = "vehicle"
        self.index[vid] = slot
        return slot

    def release(self, vid: str, step: int) -> int | None:
        slot = self.index.pop(vid, None)
        if slot is not None:
            self._resting.append((step + self.quarantine, slot))
        return slot

    def update(self, step: int, ids: Sequence[str]) -> tuple[np.ndarray, list[int]]:
        """The slots of ``ids`` (allocating for newcomers); frees the slots of vehicles no longer listed.

        Returns:
            slots [n] int64 aligned with ``ids``, and the list of newly allocated slots.
        """
        while self._resting and self._resting[0][0] <= step:
            self._free.append(self._resting.pop(0)[1])
        current = set(ids)
        for vid in [v for v in self.index if v not in current]:
            self.release(vid, step)
        new: list[int] = []
        slots = np.empty(len(ids), dtype=np.int64)
        for i, vid in enumerate(ids):
            slot = self.index.get(vid)
            if slot is None:
                slot = self._allocate(vid)
                new.append(slot)
            slots[i] = slot
        return slots, new


# --- scoring ---------------------------------------------------------------------------------------------------


@dataclass
class HorizonSums:
    """Sums and counts at one horizon (mergeable).

    Attributes:
        n: scored predictions; min_ade, min_fde, fde_of_best: sums of metres; misses: predictions whose
            minFDE exceeds the miss threshold.
    """

    n: int = 0
    min_ade: float = 0.0
    min_fde: float = 0.0
    fde_of_best: float = 0.0
    misses: int = 0

    def add(self, other: HorizonSums) -> None:
        self.n += other.n
        self.min_ade += other.min_ade
        self.min_fde += other.min_fde
        self.fde_of_best += other.fde_of_best
        self.misses += other.misses

    def means(self) -> dict[str, float | int | None]:
        def m(x: float) -> float | None:
            return x / self.n if self.n else None

        return {
            "n": self.n,
            "min_ade": m(self.min_ade),
            "min_fde": m(self.min_fde),
            "fde_of_best": m(self.fde_of_best),
            "miss_rate": m(float(self.misses)),
        }


@dataclass
class ModelScores:
    """One model's figures over a run.

    Attributes:
        full: per horizon (seconds, as text: ``"1.0"``) the predictions whose real future covers the horizon.
        partial: per horizon those whose vehicle left the network before it: scored on the steps they have.
        counts: predictions requested, scored, left_early (vehicle left before the longest horizon), no_future
            (left before the first predicted step), teleported (excluded), short_history (not sent),
            missed (periods' vehicles the service did not answer), plus requests, failed_requests.
        timing: http_s, service_s, encode_s, decode_s (seconds, summed over calls), calls, bytes.
    """

    full: dict[str, HorizonSums] = field(default_factory=dict)
    partial: dict[str, HorizonSums] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)

    def count(self, key: str, n: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + n

    def time(self, key: str, seconds: float) -> None:
        self.timing[key] = self.timing.get(key, 0.0) + seconds

    def merge(self, other: ModelScores) -> None:
        for mine, theirs in ((self.full, other.full), (self.partial, other.partial)):
            for h, s in theirs.items():
                mine.setdefault(h, HorizonSums()).add(s)
        for key, n in other.counts.items():
            self.count(key, n)
        for key, seconds in other.timing.items():
            self.time(key, seconds)

    def to_dict(self) -> dict[str, Any]:
        return {
            "full": {h: asdict(s) for h, s in self.full.items()},
            "partial": {h: asdict(s) for h, s in self.partial.items()},
            "counts": dict(self.counts),
            "timing": dict(self.timing),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ModelScores:
        return cls(
            full={h: HorizonSums(**s) for h, s in d["full"].items()},
            partial={h: HorizonSums(**s) for h, s in d["partial"].items()},
            counts=dict(d["counts"]),
            timing=dict(d["timing"]),
        )


def horizon_key(seconds: float) -> str:
    return f"{seconds:.1f}"


def score_predictions(
    samples: np.ndarray,
    truth: np.ndarray,
    mask: np.ndarray,
    horizons_steps: dict[str, int],
    miss_threshold_m: float,
    group: np.ndarray | None = None,
    num_groups: int = 1,
) -> list[tuple[dict[str, HorizonSums], dict[str, HorizonSums]]]:
    """Score predictions as ``wagdat.metrics.min_ade_fde`` does at several horizons, summed per group.

    Several groups (models, request times) are scored in one call to keep the per-call overhead of torch low.

    Args:
        samples: [N, K, T, 2] predicted positions, metres.
        truth: [N, T, 2] real positions, metres.
        mask: [N, T] valid real steps (a prefix: a vehicle that left has no later steps).
        horizons_steps: horizon name -> steps (each in 1..T).
        miss_threshold_m: the miss threshold, metres.
        group: [N] int group of each prediction in 0..num_groups-1 (default: all in group 0).
        num_groups: G.

    Returns:
        G pairs ``(full, partial)`` of sums per horizon: ``full`` over vehicles whose real future reaches the
        horizon, ``partial`` over those with some but not all steps (scored on the steps they have).
    """
    import torch

    from wagdat.metrics import displacement_errors, min_ade_fde_of_errors

    n = samples.shape[0]
    grp = np.zeros(n, dtype=np.int64) if group is None else np.asarray(group, dtype=np.int64)
    s = torch.from_numpy(np.ascontiguousarray(samples, dtype=np.float32))[None]  # [1, N, K, T, 2]
    g = torch.from_numpy(np.ascontiguousarray(truth, dtype=np.float32))[None]  # [1, N, T, 2]
    m = torch.from_numpy(np.ascontiguousarray(mask, dtype=bool))[None]  # [1, N, T]
    out: list[tuple[dict[str, HorizonSums], dict[str, HorizonSums]]] = [({}, {}) for _ in range(num_groups)]

    def per_group(values: np.ndarray, sel: np.ndarray) -> np.ndarray:
        return np.bincount(grp, weights=np.where(sel, values, 0.0), minlength=num_groups)

    err = displacement_errors(s, g, m, max(horizons_steps.values()))  # [1, N, K, H]: every horizon's first steps
    for key, h in horizons_steps.items():
        d = min_ade_fde_of_errors(err[..., :h], m[..., :h])
        complete = d.complete.numpy()[0]
        part = d.valid.numpy()[0] & ~complete
        # A miss exactly as ``wagdat.metrics.miss_rate`` defines it (min_fde > threshold), without computing
        # min_ade_fde a second time; a test checks that both agree.
        miss = (d.min_fde > miss_threshold_m).numpy()[0].astype(np.float64)
        min_ade, min_fde = d.min_ade.double().numpy()[0], d.min_fde.double().numpy()[0]
        fde_best = d.fde_of_best.double().numpy()[0]
        for which, sel in ((0, complete), (1, part)):
            counts = per_group(np.ones(n), sel)
            ade, fde, fob, misses = (per_group(v, sel) for v in (min_ade, min_fde, fde_best, miss))
            for j in range(num_groups):
                out[j][which][key] = HorizonSums(
                    n=int(round(counts[j])),
                    min_ade=float(ade[j]),
                    min_fde=float(fde[j]),
                    fde_of_best=float(fob[j]),
                    misses=int(round(misses[j])),
                )
    return out


# --- one simulation --------------------------------------------------------------------------------------------


def request_layout(n: int, k: int, horizon: int, spec: ModelSpec) -> tuple[int, int]:
    """How ``n`` vehicles go to the service within ``spec``'s limits: the number of scenes (as few as the agents
    per scene and the point limit allow) and the scenes per request (as many as the limits allow)."""
    points = spec.max_predicted_points
    per_scene = spec.max_agents if points is None else max(1, min(spec.max_agents, points // (k * horizon)))
    n_scenes = math.ceil(n / per_scene)
    if n_scenes == 0:
        return 0, spec.max_scenes
    largest = math.ceil(n / n_scenes)  # np.array_split's largest part
    per_request = spec.max_scenes if points is None else max(1, min(spec.max_scenes, points // (largest * k * horizon)))
    return n_scenes, per_request


@dataclass
class PendingGroup:
    """Predictions of one model made at one step, waiting for their real future.

    Attributes:
        model: model name; step0: the SUMO step of the last observed state; stride: SUMO steps per model dt.
        slots: [n] ring slots; vehicle_ids: [n] SUMO ids.
        samples: [n, K, T, 2] float32 predicted positions.
        due: the step at which the longest scored horizon has been simulated.
        history: [n, H, 2] observed positions (kept only for snapshots), NaN-padded at the front.
    """

    model: str
    step0: int
    stride: int
    slots: np.ndarray
    vehicle_ids: list[str]
    samples: np.ndarray
    due: int
    history: np.ndarray | None = None


@dataclass
class _Fetched:
    """What a worker thread brings back from the service for one model and period."""

    samples: np.ndarray | None = None
    timings: list[CallTiming] = field(default_factory=list)
    error: Exception | None = None
    requests: int = 0


@dataclass
class _Inflight:
    """A request in flight: what the main thread needs to queue its answer for scoring."""

    model: str
    step0: int
    t_s: float
    slots: np.ndarray
    vehicle_ids: list[str]
    history: np.ndarray | None
    snapshot: dict[str, Any] | None
    future: concurrent.futures.Future


@dataclass
class SeedResult:
    """What one seed's simulation produced (plain data: it crosses process boundaries)."""

    seed: int
    models: dict[str, dict[str, Any]]
    counts: dict[str, int]
    timing: dict[str, float]
    gaps: list[list[float]]
    snapshots: list[dict[str, Any]]
    interrupted: bool = False
    error: str | None = None


def _plan_snapshots(first: int, last: int, period: int, n: int) -> set[int]:
    """``n`` prediction steps spread evenly over [first, last)."""
    times = list(range(first, last, period))
    if not times or n == 0:
        return set()
    picks = {times[min(len(times) - 1, int(len(times) * (i + 1) / (n + 1)))] for i in range(n)}
    return picks


class CoSimulation:
    """One seed's lock-step co-simulation.

    Args:
        config: the run's settings.
        specs: the models to query (from ``connect``).
        client: the service client.
        seed: the SUMO seed of this run.
        transport_s: median round trip of a trivial request (the service time estimate when no header).
        keep_snapshots: whether to keep whole predictions for the snapshot plots.
        progress_position: tqdm position (several seeds in parallel).
    """

    def __init__(
        self,
        config: CosimConfig,
        specs: dict[str, ModelSpec],
        client: ServiceClient,
        seed: int,
        transport_s: float = 0.0,
        keep_snapshots: bool = True,
        progress_position: int = 0,
    ) -> None:
        self.config = config
        self.specs = specs
        self.client = client
        self.seed = seed
        self.transport_s = transport_s
        self.keep_snapshots = keep_snapshots
        self.progress_position = progress_position
        dt_step = config.step_length_s
        self.stride = {m: steps_of(s.dt, dt_step, f"model {m}'s dt") for m, s in specs.items()}
        period_s = config.period_s if config.period_s is not None else max(s.dt for s in specs.values())
        self.period_s = period_s
        self.period = steps_of(period_s, dt_step, "--period")
        # SUMO is read only every `read_every` steps: every request time, history point and future point lies
        # on that grid (the dataset's own trick: read at the sampled steps only).
        self.read_every = math.gcd(self.period, *self.stride.values())
        self.warmup = round(config.warmup_s / dt_step)
        self.duration = round(config.duration_s / dt_step)
        max_h = max(config.horizons_s)
        # Ask each model for just enough steps to reach the longest horizon (or its own longest one).
        self.request_horizon = {m: min(s.horizon_steps, math.ceil(max_h / s.dt - 1e-9)) for m, s in specs.items()}
        self.horizon_steps = {
            m: {
                horizon_key(h): round(h / s.dt)
                for h in config.horizons_s
                if round(h / s.dt) <= self.request_horizon[m] and abs(round(h / s.dt) * s.dt - h) < 1e-6
            }
            for m, s in specs.items()
        }
        for m, hs in self.horizon_steps.items():
            dropped = [h for h in map(horizon_key, config.horizons_s) if h not in hs]
            if dropped:
                log.warning(
                    "model %s predicts %.1f s at most: horizons %s s are not scored for it",
                    m,
                    self.request_horizon[m] * specs[m].dt,
                    ", ".join(dropped),
                )
        self.drain = max(self.request_horizon[m] * self.stride[m] for m in specs)
        history_span = max((s.history_steps - 1) * self.stride[m] + 1 for m, s in specs.items())
        # Scoring every `score_every` steps (a multiple of the read grid) lets a due prediction wait that long.
        self.score_every = self.read_every * max(1, round(SCORE_EVERY_S / dt_step / self.read_every))
        capacity = history_span + self.drain + self.score_every + 2
        self.ring = StateRing(capacity)
        self.vehicles = VehicleSlots(self.ring, quarantine=capacity)
        self.scores = {m: ModelScores() for m in specs}
        self.counts: dict[str, int] = {}
        self.timing: dict[str, float] = {}
        self.pending: list[PendingGroup] = []
        self.snapshot_steps = (
            _plan_snapshots(self.warmup, self.warmup + self.duration, self.period, config.snapshots)
            if keep_snapshots
            else set()
        )
        self.snapshots: list[dict[str, Any]] = []
        self.gaps: list[list[float]] = []
        self._failing = False  # the last request failed: try once only until one succeeds (no retry storms)
        self._warned_rejected: set[str] = set()
        self._teleports_seen = 0
        self._teleported_ids: set[str] = set()
        self.current_ids: list[str] = []
        self.inflight: collections.deque[_Inflight] = collections.deque()
        self.max_inflight = max(2, config.pipeline) * len(specs)
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None
        self.current_slots = np.zeros(0, dtype=np.int64)

    # -- the loop ---------------------------------------------------------------------------------------------

    def _count(self, key: str, n: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + n

    def _time(self, key: str, seconds: float) -> None:
        self.timing[key] = self.timing.get(key, 0.0) + seconds

    def run(self) -> SeedResult:
        """Simulate warm-up + duration + the longest horizon, requesting and scoring as it goes.

        A ``KeyboardInterrupt`` ends the loop early: what was scored so far is returned (``interrupted``).
        """
        import torch

        from sumo_scenarios.recorder import LiveReader, SimulationSpec, start_simulation

        # Scoring runs small tensors: one thread is several times faster than a pool fighting SUMO and the
        # service for the cores (measured: 9.8 ms vs 92 ms per group on 2 busy cores).
        torch.set_num_threads(1)

        total = self.warmup + self.duration + self.drain
        interrupted = False
        wall0 = time.perf_counter()
        src = self.config.source
        spec = SimulationSpec(
            scenario=src.scenario,
            sumocfg=src.sumocfg,
            net_file=src.net_file,
            route_file=src.route_file,
            seed=self.seed,
            step_length=self.config.step_length_s,
            demand_s=total * self.config.step_length_s + 60.0,
        )
        sim = start_simulation(spec)
        self._time("sumo_start_s", time.perf_counter() - wall0)
        step = 0
        if self.config.pipeline:
            self._pool = concurrent.futures.ThreadPoolExecutor(self.config.pipeline, thread_name_prefix="cosim-http")
        try:
            reader = LiveReader()
            bar = tqdm(
                total=round(total * self.config.step_length_s),
                desc=f"cosim {src.name} seed {self.seed}",
                unit="sim s",
                disable=not self.config.progress,
                position=self.progress_position,
                leave=self.progress_position == 0,
                mininterval=0.5,
            )
            with bar:
                # Read only on the grid every request and every history/future point lies on.
                first = self.warmup % self.read_every or self.read_every
                shown = 0
                for target in range(first, total + 1, self.read_every):
                    t0 = time.perf_counter()
                    sim.step(target - step)
                    step = target
                    states = reader.read()
                    t1 = time.perf_counter()
                    self._time("sumo_s", t1 - t0)
                    self._observe(step, states, sim)
                    self._collect(step)
                    predicting = self.warmup <= step < self.warmup + self.duration
                    if predicting and (step - self.warmup) % self.period == 0:
                        self._predict(step)
                    if (step - first) % self.score_every == 0:
                        self._score_due(step)
                    self._time("client_s", time.perf_counter() - t1)  # everything but SUMO
                    now = int(step * self.config.step_length_s)
                    if now > shown:
                        bar.update(now - shown)
                        shown = now
                self._collect(None)
                self._score_due(step)
        except KeyboardInterrupt:
            interrupted = True
            log.warning(
                "interrupted at %.1f s simulated: writing what was scored so far", step * self.config.step_length_s
            )
            with contextlib.suppress(KeyboardInterrupt):
                self._score_due(step)  # what was due by now, not yet scored: the ring still holds its future
        finally:
            # After a Ctrl-C the requests not sent yet are dropped; those on the wire finish (bounded by timeouts).
            if self._pool is not None:
                self._pool.shutdown(wait=not interrupted, cancel_futures=True)
            with contextlib.suppress(Exception):
                sim.close()
        self.timing["wall_s"] = time.perf_counter() - wall0
        self.timing["simulated_s"] = step * self.config.step_length_s
        self.counts["steps"] = step
        self.counts["pending_unscored"] = sum(len(g.vehicle_ids) for g in self.pending) + sum(
            len(r.vehicle_ids) for r in self.inflight
        )
        self.pending.clear()
        self.inflight.clear()
        # Only snapshots whose predictions were scored can be drawn (and only plain data crosses processes).
        for snap in self.snapshots:
            snap["models"] = {m: g for m, g in snap["models"].items() if isinstance(g, dict)}
        self.snapshots = [snap for snap in self.snapshots if snap["models"]]
        return SeedResult(
            seed=self.seed,
            models={m: s.to_dict() for m, s in self.scores.items()},
            counts=dict(self.counts),
            timing=dict(self.timing),
            gaps=self.gaps,
            snapshots=self.snapshots,
            interrupted=interrupted,
        )

    def _observe(self, step: int, states: Any, sim: Any) -> None:
        """Write the step's states into the ring (converted once, vectorised); note teleports and newcomers."""
        if sim.teleports != self._teleports_seen:
            for vid in sim.teleported - self._teleported_ids:
                slot = self.vehicles.index.get(vid)
                if slot is not None:
                    self.vehicles.teleport_step[slot] = step
                    self.vehicles.release(vid, step)
            self._count("teleports", sim.teleports - self._teleports_seen)
            self._teleports_seen = sim.teleports
            self._teleported_ids = set(sim.teleported)
        # A vehicle off every lane is teleporting (or parked): it is not on the network for us.
        on = states.lane >= 0
        ids = list(states.ids) if on.all() else [v for v, o in zip(states.ids, on, strict=True) if o]
        x, y, heading = sumo_to_model(states.front_x[on], states.front_y[on], states.angle[on], states.length[on])
        slots, new = self.vehicles.update(step, ids)
        self.current_ids = ids
        self.current_slots = slots
        if len(slots):
            values = np.empty((len(slots), STATE_DIM))
            values[:, X] = x
            values[:, Y] = y
            values[:, HEADING] = heading
            values[:, SPEED] = states.speed[on]
            self.ring.write(step, slots, values)
        if new:
            length, width = states.length[on], states.width[on]
            vclass = [c for c, o in zip(states.vclass, on, strict=True) if o]
            pos = {int(s): i for i, s in enumerate(slots)}
            for slot in new:
                i = pos[slot]
                self.vehicles.length[slot] = length[i]
                self.vehicles.width[slot] = width[i]
                self.vehicles.kind[slot] = _KIND_OF_VCLASS.get(vclass[i], AgentKind.VEHICLE).name.lower()
            self._count("vehicles_seen", len(new))

    def _histories(self, step: int, slots: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
        """[n, H, 4] states at the model's dt ending at ``step`` and the number of contiguous valid points [n]."""
        spec = self.specs[model]
        h = spec.history_steps
        r = self.stride[model]
        steps = step - r * np.arange(h - 1, -1, -1)  # [H], oldest first
        values, valid = self.ring.gather(slots, np.broadcast_to(steps, (len(slots), h)))
        # Points count only as a contiguous run ending now: a gap (teleport, re-entry) cuts the history.
        run = np.cumprod(valid[:, ::-1], axis=1).sum(axis=1)
        return values, run

    def _predict(self, step: int) -> None:
        """One period: a batched request per model for every vehicle on the network, sent in the background."""
        self._count("periods")
        ids, slots = self.current_ids, self.current_slots
        if not ids:
            return
        t_s = step * self.config.step_length_s
        snapshot = {"time_s": t_s, "step": step, "models": {}} if step in self.snapshot_steps else None
        if snapshot is not None:
            self.snapshots.append(snapshot)
        for model, spec in self.specs.items():
            scores = self.scores[model]
            t0 = time.perf_counter()
            values, run = self._histories(step, slots, model)
            ok = run >= self.config.min_history_points
            scores.count("short_history", int((~ok).sum()))
            scores.count("partial_history", int((ok & (run < spec.history_steps)).sum()))
            sel = np.flatnonzero(ok)
            if len(sel) == 0:
                continue
            agents = []
            for i in sel:
                slot = slots[i]
                hist = values[i, spec.history_steps - run[i] :, : HEADING + 1]
                agent: dict[str, Any] = {
                    "agent_id": ids[i],
                    "kind": self.vehicles.kind[slot],
                    "history": np.round(hist, 3).tolist(),
                }
                length, width = self.vehicles.length[slot], self.vehicles.width[slot]
                if np.isfinite(length) and np.isfinite(width):
                    agent["length"] = float(length)
                    agent["width"] = float(width)
                agents.append(agent)
            history = None
            if snapshot is not None:
                history = values[sel][:, :, :2].copy()
                pad = np.arange(spec.history_steps)[None, :] < (spec.history_steps - run[sel])[:, None]
                history[pad] = np.nan
            self._time("build_s", time.perf_counter() - t0)
            # With pipelining, at most max(2, pipeline) periods per model are in flight (bounded memory); without,
            # none ever waits here.
            while len(self.inflight) >= self.max_inflight:
                self._collect_one()
            retries = 0 if self._failing else None
            args = (model, spec, step, t_s, agents, values[sel, -1, X], retries)
            if self._pool is not None:
                future = self._pool.submit(self._fetch, *args)
            else:
                future = concurrent.futures.Future()
                future.set_result(self._fetch(*args))
            self.inflight.append(
                _Inflight(model, step, t_s, slots[sel], [ids[i] for i in sel], history, snapshot, future)
            )

    def _collect(self, step: int | None) -> None:
        """Take in the answered requests (in order); wait for those whose predictions are due by ``step``.

        ``step=None`` waits for every request in flight.
        """
        while self.inflight:
            head = self.inflight[0]
            due = head.step0 + self.stride[head.model] * self.request_horizon[head.model]
            if head.future.done() or step is None or due <= step:
                self._collect_one()
            else:
                break

    def _collect_one(self) -> None:
        """Account for the oldest request in flight (waiting for it) and queue its predictions for scoring."""
        r = self.inflight.popleft()
        t0 = time.perf_counter()
        res: _Fetched = r.future.result()
        self._time("wait_s", time.perf_counter() - t0)
        scores = self.scores[r.model]
        scores.count("requests", res.requests)
        for timing in res.timings:
            scores.time("http_s", timing.http_s)
            scores.time("encode_s", timing.encode_s)
            scores.time("decode_s", timing.decode_s)
            if timing.service_s is not None:
                scores.time("service_s", timing.service_s)
            else:
                scores.time("service_s_estimated", max(0.0, timing.http_s - self.transport_s * timing.tries))
            scores.time("bytes_sent", timing.bytes_sent)
            scores.time("bytes_received", timing.bytes_received)
        if res.samples is None:
            assert res.error is not None
            self._missed(r.model, r.t_s, len(r.slots), res.error)
            return
        if self._failing:
            log.warning("service back at %.1f s simulated", r.t_s)
            self._failing = False
        scores.count("requested", len(r.slots))
        group = PendingGroup(
            model=r.model,
            step0=r.step0,
            stride=self.stride[r.model],
            slots=r.slots,
            vehicle_ids=r.vehicle_ids,
            samples=res.samples,
            due=r.step0 + self.stride[r.model] * res.samples.shape[2],
            history=r.history,
        )
        if r.snapshot is not None:
            r.snapshot["models"][r.model] = group
        self.pending.append(group)

    def _fetch(
        self,
        model: str,
        spec: ModelSpec,
        step: int,
        t_s: float,
        agents: list[dict[str, Any]],
        x_now: np.ndarray,
        retries: int | None,
    ) -> _Fetched:
        """Send ``agents`` (split by the limits) and decode samples [n, K, T, 2] (runs in a worker thread).

        It touches no shared state: the main thread does the accounting in ``_collect_one``.
        """
        k = min(self.config.num_samples, spec.max_samples)
        horizon = self.request_horizon[model]
        # Split only as the limits need: chunks of neighbouring vehicles (sorted by x) keep most interactions.
        n = len(agents)
        n_scenes, per_request = request_layout(n, k, horizon, spec)
        order = np.argsort(x_now, kind="stable") if n_scenes > 1 else np.arange(n)
        scenes = []
        for j, idx in enumerate(np.array_split(order, n_scenes)):
            scene: dict[str, Any] = {
                "scene_id": f"t={t_s:.1f}" + (f"#{j}" if n_scenes > 1 else ""),
                "agents": [agents[i] for i in idx],
            }
            if self.config.source.known:
                scene["network"] = self.config.source.name
            scenes.append((idx, scene))
        out = np.empty((n, k, horizon, 2), dtype=np.float32)
        fetched = _Fetched()
        for r0 in range(0, len(scenes), per_request):
            part = scenes[r0 : r0 + per_request]
            payload = predict_payload(
                spec, k, horizon, self.seed * 1_000_003 + step, [sc for _, sc in part], self.config.sample_select
            )
            fetched.requests += 1
            try:
                body, timing = self.client.predict(payload, retries=retries)
            except (ServiceUnavailable, ServiceRejected) as exc:
                fetched.error = exc
                return fetched
            fetched.timings.append(timing)
            t0 = time.perf_counter()
            try:
                got = {sc["scene_id"]: sc for sc in body["scenes"]}
                shape = (int(body["num_samples"]), int(body["horizon_steps"]))
                for idx, scene in part:
                    arr = scene_samples(got[scene["scene_id"]], [a["agent_id"] for a in scene["agents"]], *shape)
                    out[idx] = arr[:, :k, :horizon, :2]  # [n_j, K, T, 2]
            except (KeyError, TypeError, ValueError, IndexError) as exc:  # binascii.Error is a ValueError
                fetched.error = ValueError(f"malformed /predict response: {exc}")
                return fetched
            finally:
                timing.decode_s += time.perf_counter() - t0
        fetched.samples = out
        return fetched

    def _missed(self, model: str, t_s: float, n: int, exc: Exception) -> None:
        scores = self.scores[model]
        scores.count("failed_requests")
        scores.count("missed_periods")
        scores.count("missed", n)
        if isinstance(exc, ServiceRejected):
            if model not in self._warned_rejected:
                log.warning(
                    "model %s: the service rejected a request (%s); such periods are counted as missed", model, exc
                )
                self._warned_rejected.add(model)
        elif not self._failing:
            log.warning(
                "service unavailable at %.1f s simulated (%s): the run goes on, missed periods are counted", t_s, exc
            )
            self._failing = True
        if self.gaps and self.gaps[-1][1] >= t_s - self.period_s - 1e-6:
            self.gaps[-1][1] = t_s
        else:
            self.gaps.append([t_s, t_s])

    def _score_due(self, step: int) -> None:
        if not self.pending or min(g.due for g in self.pending) > step:
            return
        t0 = time.perf_counter()
        due = [g for g in self.pending if g.due <= step]
        self.pending = [g for g in self.pending if g.due > step]
        # Groups with the same horizon layout are scored in one call.
        by_layout: dict[tuple, list[tuple[PendingGroup, np.ndarray, np.ndarray]]] = {}
        for g in due:
            truth, mask = self._truth(g)
            layout = (g.samples.shape[1:], tuple(self.horizon_steps[g.model].items()))
            by_layout.setdefault(layout, []).append((g, truth, mask))
        for (_, horizons), items in by_layout.items():
            sums = score_predictions(
                np.concatenate([g.samples for g, _, _ in items]),
                np.concatenate([t for _, t, _ in items]),
                np.concatenate([m for _, _, m in items]),
                dict(horizons),
                self.config.miss_threshold_m,
                group=np.concatenate([np.full(len(g.slots), j) for j, (g, _, _) in enumerate(items)]),
                num_groups=len(items),
            )
            for (g, truth, mask), (full, partial) in zip(items, sums, strict=True):
                scores = self.scores[g.model]
                for h, hs in full.items():
                    scores.full.setdefault(h, HorizonSums()).add(hs)
                for h, hs in partial.items():
                    scores.partial.setdefault(h, HorizonSums()).add(hs)
                if g.history is not None:
                    self._keep_snapshot(g, truth, mask)
        self._time("scoring_s", time.perf_counter() - t0)

    def _truth(self, g: PendingGroup) -> tuple[np.ndarray, np.ndarray]:
        """The real future of a group: positions [n, T, 2] and valid steps [n, T]; counts what is excluded."""
        scores = self.scores[g.model]
        n, _, t, _ = g.samples.shape
        steps = g.step0 + g.stride * np.arange(1, t + 1)  # [T]
        values, valid = self.ring.gather(g.slots, np.broadcast_to(steps, (n, t)))
        valid = np.cumprod(valid, axis=1).astype(bool)  # a prefix: nothing after the vehicle left
        tele = self.vehicles.teleport_step[g.slots]
        keep = ~((tele > g.step0) & (tele <= g.due))
        has = valid.sum(axis=1)
        scores.count("teleported", int((~keep).sum()))
        scores.count("no_future", int((keep & (has == 0)).sum()))
        scores.count("left_early", int((keep & (has > 0) & (has < t)).sum()))
        scores.count("scored", int((keep & (has > 0)).sum()))
        return values[:, :, :2], valid & keep[:, None]

    def _keep_snapshot(self, g: PendingGroup, truth: np.ndarray, mask: np.ndarray) -> None:
        for snap in self.snapshots:
            if snap["models"].get(g.model) is g:
                assert g.history is not None
                snap["models"][g.model] = {
                    "vehicle_ids": g.vehicle_ids,
                    "history": g.history.astype(np.float32),
                    "samples": g.samples,
                    "truth": np.where(mask[..., None], truth, np.nan).astype(np.float32),
                    "dt": self.specs[g.model].dt,
                }


# --- several seeds ---------------------------------------------------------------------------------------------


def _run_seed(
    config: CosimConfig,
    specs: dict[str, ModelSpec],
    seed: int,
    transport_s: float,
    keep_snapshots: bool,
    position: int,
) -> SeedResult:
    """One seed in this process (the worker function of ``--jobs``)."""
    client = ServiceClient(
        config.service_url,
        connect_timeout_s=config.connect_timeout_s,
        read_timeout_s=config.read_timeout_s,
        retries=config.retries,
        backoff_s=config.backoff_s,
        api_token=config.api_token,
    )
    with client:
        sim = CoSimulation(config, specs, client, seed, transport_s, keep_snapshots, position)
        return sim.run()


def _worker(*args: Any) -> SeedResult:
    """Process-pool entry point: logging set up, errors turned into a result (the other seeds go on)."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    seed = args[2]
    try:
        return _run_seed(*args)
    except KeyboardInterrupt:  # interrupted before the loop could catch it
        return SeedResult(seed=seed, models={}, counts={}, timing={}, gaps=[], snapshots=[], interrupted=True)
    except Exception as exc:  # noqa: BLE001 - reported in results.json and the log, the run goes on
        return SeedResult(
            seed=seed, models={}, counts={}, timing={}, gaps=[], snapshots=[], error=f"{type(exc).__name__}: {exc}"
        )


@dataclass
class CosimResult:
    """A whole run: its settings, the models, each seed's result and the merged figures."""

    config: CosimConfig
    specs: dict[str, ModelSpec]
    seeds: list[SeedResult]
    period_s: float
    transport_s: float
    wall_s: float

    @property
    def interrupted(self) -> bool:
        return any(s.interrupted for s in self.seeds)

    def merged(self) -> dict[str, ModelScores]:
        out = {m: ModelScores() for m in self.specs}
        for s in self.seeds:
            for m, d in s.models.items():
                out[m].merge(ModelScores.from_dict(d))
        return out

    def snapshots(self) -> list[dict[str, Any]]:
        return [snap for s in self.seeds for snap in s.snapshots]

    def to_json(self) -> dict[str, Any]:
        """Every figure and the run's settings, JSON-serialisable (the content of ``results.json``)."""
        merged = self.merged()
        counts: dict[str, int] = {}
        timing: dict[str, float] = {}
        for s in self.seeds:
            for key, n in s.counts.items():
                counts[key] = counts.get(key, 0) + n
            for key, seconds in s.timing.items():
                timing[key] = timing.get(key, 0.0) + seconds
        sim_s = timing.get("simulated_s", 0.0)
        per_seed_wall = timing.get("wall_s", 0.0)
        model_http = sum(sc.timing.get("http_s", 0.0) for sc in merged.values())
        model_service = sum(
            sc.timing.get("service_s", sc.timing.get("service_s_estimated", 0.0)) for sc in merged.values()
        )
        models_out = {}
        for m, sc in merged.items():
            spec = self.specs[m]
            models_out[m] = {
                "spec": asdict(spec),
                "per_horizon": {h: sc.full[h].means() for h in sorted(sc.full, key=float)},
                "partial": {h: sc.partial[h].means() for h in sorted(sc.partial, key=float)},
                "counts": sc.counts,
                "timing": sc.timing,
                "sums": sc.to_dict(),
            }
        return {
            "network": self.config.source.name,
            "network_known": self.config.source.known,
            "seeds": [s.seed for s in self.seeds],
            "models": {
                m: {"version": s.version, "dt": s.dt, "sample_select": used_selection(self.config, s)}
                for m, s in self.specs.items()
            },
            "num_samples": self.config.num_samples,
            "period_s": self.period_s,
            "horizons_s": list(self.config.horizons_s),
            "miss_threshold_m": self.config.miss_threshold_m,
            "settings": self.config.settings(),
            "interrupted": self.interrupted,
            "errors": {str(s.seed): s.error for s in self.seeds if s.error},
            "counts": counts,
            "service_gaps_s": {str(s.seed): s.gaps for s in self.seeds if s.gaps},
            "timing": {
                "wall_s": self.wall_s,
                "simulated_s": sim_s,
                # per-process: each seed's simulated time over its own wall time (seeds in parallel add up)
                "real_time_factor": sim_s / per_seed_wall if per_seed_wall > 0 else None,
                "real_time_factor_overall": sim_s / self.wall_s if self.wall_s > 0 else None,
                "sumo_s": timing.get("sumo_s", 0.0),
                "sumo_start_s": timing.get("sumo_start_s", 0.0),
                "http_s": model_http,
                "service_s": model_service,
                "service_time_source": (
                    "Server-Timing header"
                    if all("service_s" in sc.timing for sc in merged.values() if sc.timing)
                    else f"estimated: HTTP time minus a {self.transport_s * 1e3:.2f} ms round trip"
                ),
                "transport_round_trip_s": self.transport_s,
                "scoring_s": timing.get("scoring_s", 0.0),
                "build_s": timing.get("build_s", 0.0),
                "wait_s": timing.get("wait_s", 0.0),  # the loop waiting for answers in flight (--pipeline > 0)
                "client_s": timing.get("client_s", 0.0),  # the loop outside SUMO: requests, HTTP, scoring
                "per_seed_wall_s": per_seed_wall,
            },
            "per_model": models_out,
        }


def used_selection(config: CosimConfig, spec: ModelSpec) -> str | None:
    """The sample selection a model's answers use in this run (``None``: it offers no choice)."""
    if spec.sample_select is None:
        return None
    return config.sample_select or spec.sample_select


def run_cosim(config: CosimConfig, seeds: Sequence[int] | None = None, jobs: int = 1) -> CosimResult:
    """Run the co-simulation for every seed (``jobs`` processes at a time) and merge the results.

    Raises:
        UserError: bad settings, a user network's bad files (``check_source``), an unreachable service, a model it
            does not serve.
    """
    seeds = tuple(seeds) if seeds else (config.seed,)
    if jobs < 1:
        raise UserError(f"--jobs: must be >= 1, got {jobs}")
    check_source(config.source)
    wall0 = time.perf_counter()
    client, specs = connect(config)
    with client:
        transport_s = client.round_trip_s()
        # validate the grid once, up front, so a bad --period fails before SUMO starts
        for m, s in specs.items():
            steps_of(s.dt, config.step_length_s, f"model {m}'s dt")
        period_s = config.period_s if config.period_s is not None else max(s.dt for s in specs.values())
        steps_of(period_s, config.step_length_s, "--period")
        for m, s in specs.items():
            if config.num_samples > s.max_samples:
                log.warning("model %s takes at most K=%d: asking for that", m, s.max_samples)
        if config.sample_select is not None and all(s.sample_select is None for s in specs.values()):
            log.warning("--sample-select %s: no queried model offers a sample selection", config.sample_select)
        results: list[SeedResult] = []
        if jobs == 1 or len(seeds) == 1:
            for i, seed in enumerate(seeds):
                sim = CoSimulation(config, specs, client, seed, transport_s, keep_snapshots=i == 0)
                results.append(sim.run())
                if results[-1].interrupted:
                    break
        else:
            results = _run_parallel(config, specs, seeds, jobs, transport_s)
    return CosimResult(config, specs, results, period_s, transport_s, time.perf_counter() - wall0)


def _run_parallel(
    config: CosimConfig, specs: dict[str, ModelSpec], seeds: Sequence[int], jobs: int, transport_s: float
) -> list[SeedResult]:
    # spawn: libsumo holds one simulation per process and must not inherit a parent's state.
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=min(jobs, len(seeds)), mp_context=ctx) as pool:
        futures = {
            pool.submit(_worker, config, specs, seed, transport_s, i == 0, i % jobs): seed
            for i, seed in enumerate(seeds)
        }
        results: dict[int, SeedResult] = {}
        pending = set(futures)
        interrupted = False
        while pending:
            try:
                done, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
            except KeyboardInterrupt:
                # The workers got the same Ctrl-C and return what they scored; collect it, start nothing new.
                interrupted = True
                for f in pending:
                    f.cancel()
                continue
            for f in done:
                if f.cancelled():
                    continue
                try:
                    results[futures[f]] = f.result()
                except Exception as exc:  # noqa: BLE001 - a crashed worker process
                    seed = futures[f]
                    results[seed] = SeedResult(seed, {}, {}, {}, [], [], error=f"{type(exc).__name__}: {exc}")
        if interrupted:
            log.warning("interrupted: merging the seeds that reported")
    for seed, res in sorted(results.items()):
        if res.error:
            log.error("seed %d failed: %s", seed, res.error)
    return [results[s] for s in seeds if s in results]
