"""Start SUMO through libsumo, read vehicle states, and record ``Tracks``.

libsumo runs SUMO inside this process, one simulation per process: ``start_simulation`` refuses a second one
while the first is open. ``LiveReader`` reads the states of all vehicles at the current step in one of three
ways (``READ_METHODS``); ``benchmarks/recording.py`` measures them on our scenarios, and the fastest there is the
default (``DEFAULT_READ_METHOD``). ``record`` simulates a warm-up that is not recorded, then reads only at the
sampled steps (``dt / step_length`` SUMO steps apart) and converts SUMO's front-bumper / degrees-from-north
convention to centre / radians once, vectorised, at the end (``sumo_scenarios.convert``).

The co-simulation reuses ``start_simulation``, ``SumoSimulation`` and ``LiveReader``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sumo_scenarios.convert import sumo_to_model
from sumo_scenarios.scenarios import get_scenario
from wagdat.data.files import input_file
from wagdat.data.tracks import Tracks
from wagdat.errors import UserError
from wagdat.layout import AgentKind

logger = logging.getLogger(__name__)

READ_METHODS = ("getters", "subscriptions", "context")
# benchmarks/recording.py (600 simulated s per scenario, shared 2-core machine, two runs): per-vehicle getters were
# the fastest or tied on every scenario (0.83-1.38x bare stepping), subscriptions 0.88-2.5x, context 0.88-2.7x.
DEFAULT_READ_METHOD = "getters"
DEFAULT_STEP_LENGTH = 0.1  # s: SUMO's step; the dataset samples every dt / step_length steps
DEFAULT_WARMUP_S = 90.0  # s: long enough for the first vehicles to cross every network (~400 m at ~10 m/s)
DEFAULT_LANE_CHANGE_DURATION = 2.0  # s: continuous lane changes (see SimulationSpec)
DEFAULT_TIME_TO_TELEPORT = 300.0  # s: SUMO's default; teleports are counted and flagged, not hidden

# vClass -> AgentKind. Motorcycles are VEHICLE: they keep to lanes and follow the same car-following model, so the
# bicycle model applies; bicycles (not in our demand, possible in a user .sumocfg) are CYCLIST. `vclass` keeps
# the SUMO class in the tracks either way.
_KIND_OF_VCLASS = {"bicycle": AgentKind.CYCLIST, "pedestrian": AgentKind.PEDESTRIAN}

# the root elements SUMO expects, checked before libsumo sees a file: libsumo crashes the process (SIGSEGV) on a
# net file that is not well-formed XML instead of raising
_ROOTS = {"net": ("net",), "route": ("routes",), "sumocfg": ("configuration", "sumoConfiguration")}

SUMO_MAX_SEED = 2**31 - 1  # SUMO parses --seed as a C int
MAX_MINUTES = 24 * 60.0  # of traffic (recorded, or departed on a held-out network): a day; 1e9 is a typo, not a plan

_active: SumoSimulation | None = None  # libsumo's one simulation in this process


def check_seed(seed: int, option: str = "--seed") -> int:
    """``seed`` if SUMO takes it (``0 <= seed <= SUMO_MAX_SEED``); a ``UserError`` naming ``option`` otherwise."""
    if not 0 <= seed <= SUMO_MAX_SEED:
        raise UserError(f"{option} must be in [0, {SUMO_MAX_SEED}] (SUMO's seed is a 32-bit integer), got {seed}")
    return seed


def check_minutes(minutes: float, option: str = "--minutes") -> float:
    """``minutes`` if in (0, ``MAX_MINUTES``] (NaN is not); a ``UserError`` naming ``option`` otherwise."""
    if not 0 < minutes <= MAX_MINUTES:
        raise UserError(f"{option} must be in (0, {MAX_MINUTES:g}] (a day of traffic), got {minutes:g}")
    return minutes


def check_warmup(seconds: float, option: str = "--warmup") -> float:
    """``seconds`` if in [0, ``MAX_MINUTES`` * 60] (NaN is not); a ``UserError`` naming ``option`` otherwise."""
    if not 0 <= seconds <= MAX_MINUTES * 60.0:
        raise UserError(f"{option} must be in [0, {MAX_MINUTES * 60.0:g}] s (a day), got {seconds:g}")
    return seconds


def _libsumo():
    import libsumo  # imported lazily: importing the package must not need SUMO

    return libsumo


def sumo_version() -> str:
    """The SUMO version libsumo runs (``"SUMO 1.28.0"``)."""
    return str(_libsumo().simulation.getVersion()[1])


def check_xml(path: str | os.PathLike, what: str) -> Path:
    """Check that ``path`` exists and is well-formed XML with the root element SUMO expects for ``what``.

    Args:
        path: the file.
        what: ``"net"``, ``"route"`` or ``"sumocfg"``.

    Returns:
        The path (resolved).

    Raises:
        UserError: naming the file and the problem.
    """
    path = input_file(path, f"{what} file")
    edges = 0
    try:
        for _event, elem in ET.iterparse(path, events=("start",)):
            if elem.tag not in _ROOTS[what]:
                raise UserError(f"{path}: not a SUMO {what} file (root element <{elem.tag}>)")
            break
        # parse the rest too: a truncated file must fail here, not inside SUMO
        for _event, elem in ET.iterparse(path, events=("end",)):
            edges += elem.tag == "edge"
            elem.clear()
    except ET.ParseError as exc:
        raise UserError(f"{path}: malformed XML ({exc})") from None
    if what == "net" and edges == 0:  # else SUMO blames the route file for naming edges the net lacks
        raise UserError(f"{path}: the SUMO net has no edges")
    return path.resolve()


@dataclass(frozen=True)
class SimulationSpec:
    """What to simulate: exactly one of ``scenario``, ``sumocfg`` or ``net_file`` (with ``route_file``).

    Attributes:
        scenario: a registered scenario name; its route file is generated for ``seed`` (``demand_s`` long).
        sumocfg: a user's ``.sumocfg``.
        net_file, route_file: a network and its routes.
        seed: SUMO's ``--seed`` (and the demand's seed for a scenario).
        step_length: seconds per SUMO step.
        demand_s: seconds of generated demand (scenario only).
        time_to_teleport: SUMO's ``--time-to-teleport``, seconds (-1: never teleport).
        lane_change_duration: SUMO's ``--lanechange.duration``, seconds: a lane change moves the vehicle sideways
            over this time instead of in one step (0, SUMO's default, makes it jump a lane width in 0.1 s, which
            no trajectory model should learn).
        extra_args: more SUMO options, appended last.
    """

    scenario: str | None = None
    sumocfg: Path | None = None
    net_file: Path | None = None
    route_file: Path | None = None
    seed: int = 0
    step_length: float = DEFAULT_STEP_LENGTH
    demand_s: float = 3600.0
    time_to_teleport: float = DEFAULT_TIME_TO_TELEPORT
    lane_change_duration: float = DEFAULT_LANE_CHANGE_DURATION
    extra_args: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        given = [x is not None for x in (self.scenario, self.sumocfg, self.net_file)]
        if sum(given) != 1:
            raise ValueError("SimulationSpec needs exactly one of scenario, sumocfg or net_file")
        if (self.route_file is not None) != (self.net_file is not None):
            raise ValueError("SimulationSpec.route_file goes with net_file (and only with it)")
        if not self.step_length > 0:
            raise ValueError(f"step_length must be positive, got {self.step_length}")
        if not self.demand_s > 0:
            raise ValueError(f"demand_s must be positive, got {self.demand_s}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        if self.lane_change_duration < 0:
            raise ValueError(f"lane_change_duration must be >= 0, got {self.lane_change_duration}")

    @property
    def source(self) -> str:
        """The name the tracks carry: the scenario name, else the file's stem."""
        if self.scenario is not None:
            return self.scenario
        path = self.sumocfg if self.sumocfg is not None else self.net_file
        assert path is not None
        return Path(path).name.split(".")[0]


def _error_text(*log_paths: Path) -> str:
    """The last few "Error: ..." messages of SUMO's logs, each on one line: SUMO continues a message on indented
    lines ("Error: While processing option 'seed':" then " '99999999999' is not a valid integer.")."""
    errors: list[str] = []
    for path in log_paths:
        try:
            lines = path.read_text(errors="replace").splitlines()
        except OSError:
            continue
        continuing = False
        for ln in lines:
            if ln.startswith("Error"):
                errors.append(ln.strip())
                continuing = True
            elif continuing and ln[:1].isspace() and ln.strip():
                errors[-1] += " " + ln.strip()
            else:
                continuing = False
    return " | ".join(dict.fromkeys(errors[-3:]))


@contextlib.contextmanager
def _stderr_to(path: Path) -> Iterator[None]:
    """Send file descriptor 2 (where SUMO writes errors it finds before its ``--error-log`` opens) to ``path``."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(path, "wb") as fh:
            os.dup2(fh.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


class SumoSimulation:
    """The one running libsumo simulation of this process (a context manager; ``close`` ends it).

    Attributes:
        spec: what was started.
        net_file: the network file (None when a ``.sumocfg`` names it).
        teleported: ids of the vehicles that started a teleport so far.
        teleports: number of teleports started so far.
    """

    def __init__(self, spec: SimulationSpec, args: list[str], log_path: Path, tmp: tempfile.TemporaryDirectory):
        self.spec = spec
        self.args = args
        self.net_file: Path | None = spec.net_file
        self.teleported: set[str] = set()
        self.teleports = 0
        self._log_path = log_path
        self._tmp = tmp
        self._closed = False

    @property
    def time(self) -> float:
        """Simulated seconds."""
        return float(_libsumo().simulation.getTime())

    def _fail(self, exc: Exception, what: str) -> UserError:
        detail = _error_text(self._log_path, self._log_path.with_suffix(".stderr")) or str(exc)
        detail = " ".join(detail.split())  # one line: libsumo's own messages span several
        self.close()
        path = self.spec.sumocfg or self.spec.route_file or self.spec.net_file or self.spec.scenario
        return UserError(f"{path}: SUMO {what} failed: {detail}")

    def step(self, n: int = 1) -> None:
        """Advance ``n`` SUMO steps, counting teleports.

        Raises:
            UserError: SUMO failed (e.g. a route names an edge the network lacks); the simulation is closed.
        """
        ls = _libsumo()
        step, starting = ls.simulationStep, ls.simulation.getStartingTeleportIDList
        try:
            for _ in range(n):
                step()
                tele = starting()
                if tele:
                    self.teleports += len(tele)
                    self.teleported.update(tele)
        except (ls.TraCIException, ls.FatalTraCIError) as exc:
            try:
                when = f" at t={self.time:.1f} s"
            except Exception:  # noqa: BLE001 - after a fatal error libsumo may not answer any more
                when = ""
            raise self._fail(exc, f"step{when}") from None

    def close(self) -> None:
        """End the simulation (idempotent) and remove its temporary files."""
        global _active
        if self._closed:
            return
        self._closed = True
        try:
            _libsumo().close()
        except Exception:  # noqa: BLE001 - closing after a failed start may raise; libsumo is closed either way
            logger.debug("libsumo.close raised", exc_info=True)
        self._tmp.cleanup()
        if _active is self:
            _active = None

    def __enter__(self) -> SumoSimulation:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def start_simulation(spec: SimulationSpec) -> SumoSimulation:
    """Start ``spec`` in libsumo (no GUI) and return the running simulation.

    For a scenario the route file is generated into a temporary folder for ``spec.seed``. Inputs are checked
    first (existence, well-formed XML, root element), SUMO's errors go to a log that the ``UserError`` quotes,
    and a failed start leaves libsumo closed.

    Raises:
        UserError: unknown scenario, missing or malformed file, or SUMO refused to start.
        RuntimeError: another simulation is open in this process.
    """
    global _active
    if _active is not None:
        raise RuntimeError("a libsumo simulation is already running in this process (libsumo allows one)")
    check_seed(spec.seed)
    ls = _libsumo()
    tmp = tempfile.TemporaryDirectory(prefix="wagdat-sumo-")
    try:
        log_path = Path(tmp.name) / "sumo-errors.log"
        if spec.scenario is not None:
            from sumo_scenarios.demand import write_route_file

            scenario = get_scenario(spec.scenario)
            net = check_xml(scenario.net_file, "net")
            routes = write_route_file(scenario.demand, net, spec.seed, spec.demand_s, Path(tmp.name) / "demand.rou.xml")
            inputs = ["-n", str(net), "-r", str(routes)]
            net_file: Path | None = net
        elif spec.sumocfg is not None:
            inputs = ["-c", str(check_xml(spec.sumocfg, "sumocfg"))]
            net_file = None
        else:
            assert spec.net_file is not None and spec.route_file is not None
            net_file = check_xml(spec.net_file, "net")
            inputs = ["-n", str(net_file), "-r", str(check_xml(spec.route_file, "route"))]
        args = [
            "sumo",
            *inputs,
            "--step-length", f"{spec.step_length:g}",
            "--seed", str(spec.seed),
            "--time-to-teleport", f"{spec.time_to_teleport:g}",
            "--lanechange.duration", f"{spec.lane_change_duration:g}",
            "--no-step-log", "true",
            "--duration-log.disable", "true",
            "--error-log", str(log_path),
            *spec.extra_args,
        ]  # fmt: skip
    except BaseException:
        tmp.cleanup()
        raise
    sim = SumoSimulation(spec, args, log_path, tmp)
    sim.net_file = net_file
    try:
        with _stderr_to(log_path.with_suffix(".stderr")):
            ls.start(args)
    except (ls.TraCIException, ls.FatalTraCIError) as exc:
        raise sim._fail(exc, "start") from None
    _active = sim
    logger.debug("started %s", " ".join(args))
    return sim


@dataclass(frozen=True)
class VehicleStates:
    """States of the N vehicles in the network at one step, in SUMO's conventions (convert with ``convert``).

    Attributes:
        ids: [N] SUMO vehicle ids.
        front_x, front_y: [N] front-bumper position, metres.
        angle: [N] degrees clockwise from north.
        speed: [N] m/s.
        lane: [N] int32 index into ``LiveReader.lane_names`` (-1: not on a lane, e.g. teleporting).
        length, width: [N] metres.
        vclass: [N] SUMO vehicle classes.
    """

    ids: tuple[str, ...]
    front_x: np.ndarray
    front_y: np.ndarray
    angle: np.ndarray
    speed: np.ndarray
    lane: np.ndarray
    length: np.ndarray
    width: np.ndarray
    vclass: tuple[str, ...]

    @property
    def num_vehicles(self) -> int:
        return len(self.ids)


class LiveReader:
    """Reads the states of all vehicles at the current step of the running simulation.

    Length, width and vClass of each vehicle are read once, the first time it is seen (they do not change).

    Methods (``method``):
        ``getters``: ``vehicle.getIDList`` then four getters per vehicle (position, angle, speed, lane).
        ``subscriptions``: each new vehicle subscribes the four variables; one ``getAllSubscriptionResults``
            per read. SUMO then evaluates the subscriptions at every step, sampled or not.
        ``context``: a one-shot context subscription around a junction covering the whole network, evaluated
            by SUMO at the moment of the read, then dropped.

    Args:
        method: one of ``READ_METHODS``.
    """

    def __init__(self, method: str = DEFAULT_READ_METHOD):
        if method not in READ_METHODS:
            raise UserError(f"--read-method: unknown method {method!r} (expected one of: {', '.join(READ_METHODS)})")
        ls = _libsumo()
        self.method = method
        self.lane_names: tuple[str, ...] = tuple(ls.lane.getIDList())
        self._lane_index = {name: i for i, name in enumerate(self.lane_names)}
        self._lane_index[""] = -1
        self._static: dict[str, tuple[float, float, str]] = {}
        self._vars = (ls.VAR_POSITION, ls.VAR_ANGLE, ls.VAR_SPEED, ls.VAR_LANE_ID)
        self._subscribed: set[str] = set()
        if method == "context":
            (x0, y0), (x1, y1) = ls.simulation.getNetBoundary()
            self._junction = ls.junction.getIDList()[0]
            jx, jy = ls.junction.getPosition(self._junction)
            # every lane lies within this distance of the junction
            self._radius = math.hypot(max(abs(x0 - jx), abs(x1 - jx)), max(abs(y0 - jy), abs(y1 - jy))) + 10.0

    def _statics(self, ids: Sequence[str]) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        veh = _libsumo().vehicle
        static = self._static
        for vid in ids:
            if vid not in static:
                static[vid] = (veh.getLength(vid), veh.getWidth(vid), veh.getVehicleClass(vid))
        rows = [static[vid] for vid in ids]
        length = np.fromiter((r[0] for r in rows), np.float64, len(rows))
        width = np.fromiter((r[1] for r in rows), np.float64, len(rows))
        return length, width, tuple(r[2] for r in rows)

    def _read_getters(self) -> tuple[tuple[str, ...], list, list, list, list]:
        veh = _libsumo().vehicle
        ids = veh.getIDList()
        get_pos, get_angle, get_speed, get_lane = veh.getPosition, veh.getAngle, veh.getSpeed, veh.getLaneID
        pos = [get_pos(v) for v in ids]
        angle = [get_angle(v) for v in ids]
        speed = [get_speed(v) for v in ids]
        lane = [get_lane(v) for v in ids]
        return ids, pos, angle, speed, lane

    def _read_results(self, results: dict) -> tuple[tuple[str, ...], list, list, list, list]:
        p, a, s, ln = self._vars
        ids = tuple(results)
        vals = [results[v] for v in ids]
        return ids, [r[p] for r in vals], [r[a] for r in vals], [r[s] for r in vals], [r[ln] for r in vals]

    def read_raw(self) -> tuple[tuple[str, ...], list, list, list, list]:
        """The current states as plain Python sequences, no numpy (the recorder's hot path).

        Returns:
            ``(ids, front_xy, angle, speed, lane_id)``: N ids, N (x, y) front-bumper tuples in metres, N angles in
            degrees clockwise from north, N speeds in m/s, N SUMO lane ids ("" when not on a lane).
        """
        ls = _libsumo()
        if self.method == "getters":
            return self._read_getters()
        if self.method == "subscriptions":
            veh = ls.vehicle
            current = veh.getIDList()
            for vid in current:
                if vid not in self._subscribed:
                    veh.subscribe(vid, self._vars)
                    self._subscribed.add(vid)
            self._subscribed.intersection_update(current)
            results = veh.getAllSubscriptionResults()
            return self._read_results({v: results[v] for v in current if v in results})
        jn, dom = ls.junction, ls.CMD_GET_VEHICLE_VARIABLE
        jn.subscribeContext(self._junction, dom, self._radius, self._vars)
        results = jn.getContextSubscriptionResults(self._junction)
        jn.unsubscribeContext(self._junction, dom, self._radius)
        return self._read_results(results)

    def statics(self, vehicle_id: str) -> tuple[float, float, str]:
        """``(length m, width m, vClass)`` of a vehicle, read from SUMO the first time it is asked for."""
        st = self._static.get(vehicle_id)
        if st is None:
            veh = _libsumo().vehicle
            st = self._static[vehicle_id] = (
                veh.getLength(vehicle_id),
                veh.getWidth(vehicle_id),
                veh.getVehicleClass(vehicle_id),
            )
        return st

    def lane_index(self, lane_id: str) -> int:
        """Index of ``lane_id`` in ``lane_names`` (-1 for "" or an unknown lane)."""
        return self._lane_index.get(lane_id, -1)

    def read(self) -> VehicleStates:
        """The states of every vehicle in the network now (SUMO conventions), as numpy arrays."""
        ids, pos, angle, speed, lane = self.read_raw()
        n = len(ids)
        xy = np.array(pos, dtype=np.float64).reshape(n, 2)  # [N, 2]
        length, width, vclass = self._statics(ids)
        lane_index = self._lane_index
        return VehicleStates(
            ids=tuple(ids),
            front_x=xy[:, 0],
            front_y=xy[:, 1],
            angle=np.array(angle, dtype=np.float64),
            speed=np.array(speed, dtype=np.float64),
            lane=np.fromiter((lane_index.get(ln, -1) for ln in lane), np.int32, n),
            length=length,
            width=width,
            vclass=vclass,
        )


def steps_per_frame(dt: float, step_length: float) -> int:
    """SUMO steps between recorded frames; a `UserError` unless ``dt`` is a whole multiple of ``step_length``."""
    k = round(dt / step_length)
    if k < 1 or abs(k * step_length - dt) > 1e-9 * max(1.0, dt):
        raise UserError(f"--dt {dt:g} s must be a whole multiple of the step length {step_length:g} s")
    return k


def _spec_for(
    scenario: str | os.PathLike, seed: int, step_length: float, demand_s: float, route_file: str | os.PathLike | None
) -> SimulationSpec:
    text = os.fspath(scenario)
    if text.endswith(".sumocfg"):
        return SimulationSpec(sumocfg=Path(text), seed=seed, step_length=step_length)
    if text.endswith(".net.xml") or route_file is not None:
        if route_file is None:
            raise UserError(f"{text}: a net file needs a route file (route_file=...)")
        return SimulationSpec(net_file=Path(text), route_file=Path(route_file), seed=seed, step_length=step_length)
    get_scenario(text)  # validates the name
    return SimulationSpec(scenario=text, seed=seed, step_length=step_length, demand_s=demand_s)


def record(
    scenario: str | os.PathLike,
    minutes: float,
    seed: int,
    dt: float = 0.5,
    step_length: float = DEFAULT_STEP_LENGTH,
    warmup_s: float = DEFAULT_WARMUP_S,
    *,
    route_file: str | os.PathLike | None = None,
    read_method: str = DEFAULT_READ_METHOD,
    progress: bool = False,
    progress_position: int = 0,
) -> Tracks:
    """Simulate ``warmup_s`` unrecorded, then record ``minutes`` of traffic sampled every ``dt`` seconds.

    Args:
        scenario: a registered scenario name, a ``.sumocfg`` path, or a ``.net.xml`` path (with ``route_file``).
        minutes: recorded simulated minutes.
        seed: SUMO's seed and (scenario) the demand's seed.
        dt: seconds between recorded frames; a whole multiple of ``step_length``.
        step_length: SUMO's step, seconds.
        warmup_s: simulated seconds before frame 0 (fills the network); not recorded.
        route_file: the routes of a ``.net.xml`` scenario.
        read_method: one of ``READ_METHODS``.
        progress: show a tqdm bar of simulated time.
        progress_position: the bar's line (parallel recordings).

    Returns:
        ``Tracks`` sorted by (agent, frame); frame 0 is simulated time ``warmup_s``. ``meta`` holds the seed,
        SUMO version, step length, warm-up, teleports (count and the flagged vehicle ids), collisions, the
        number of vehicles in the network per recorded minute and the longest insertion backlog.

    Raises:
        UserError: bad scenario, file, or arguments; SUMO failed.
    """
    check_minutes(minutes)
    check_warmup(warmup_s, "warmup_s")
    k = steps_per_frame(dt, step_length)
    n_frames = round(minutes * 60.0 / dt)
    warmup_steps = round(warmup_s / step_length)
    spec = _spec_for(scenario, seed, step_length, warmup_s + minutes * 60.0 + 60.0, route_file)
    ls = _libsumo()

    frame_col: list[int] = []
    agent_col: list[int] = []
    pos_col: list[tuple[float, float]] = []
    angle_col: list[float] = []
    speed_col: list[float] = []
    lane_col: list[str] = []
    agent_of: dict[str, int] = {}
    agent_static: list[tuple[float, float, str]] = []
    per_minute: list[int] = []
    max_pending = 0
    frames_per_minute = max(1, round(60.0 / dt))
    with (
        start_simulation(spec) as sim,
        tqdm(
            total=round(warmup_s + minutes * 60.0),
            desc=f"{spec.source} seed {seed}",
            unit="sim s",
            disable=not progress,
            position=progress_position,
            leave=progress_position == 0,
        ) as bar,
    ):
        sim.step(warmup_steps)
        bar.update(round(warmup_s))
        reader = LiveReader(read_method)
        for f in range(n_frames):
            ids, pos, angle, speed, lane = reader.read_raw()
            for vid in ids:
                a = agent_of.get(vid)
                if a is None:
                    a = agent_of[vid] = len(agent_static)
                    agent_static.append(reader.statics(vid))
                agent_col.append(a)
            frame_col.extend([f] * len(ids))
            pos_col.extend(pos)
            angle_col.extend(angle)
            speed_col.extend(speed)
            lane_col.extend(lane)
            if f % frames_per_minute == 0:
                per_minute.append(len(ids))
                max_pending = max(max_pending, len(ls.simulation.getPendingVehicles()))
            if f + 1 < n_frames:
                sim.step(k)
            bar.update(round((f + 1) * dt) - round(f * dt))
        collisions = int(ls.simulation.getCollidingVehiclesNumber())
        teleported = sorted(sim.teleported)
        teleports = sim.teleports
        version = sumo_version()
        lane_names = reader.lane_names
        lane_of = {name: reader.lane_index(name) for name in set(lane_col)}

    m = len(frame_col)
    frame = np.array(frame_col, dtype=np.int64)
    agent = np.array(agent_col, dtype=np.int64)
    front = np.array(pos_col, dtype=np.float64).reshape(m, 2)  # [M, 2]
    length = np.array([st[0] for st in agent_static], dtype=np.float64)
    x, y, heading = sumo_to_model(front[:, 0], front[:, 1], np.array(angle_col, dtype=np.float64), length[agent])
    order = np.lexsort((frame, agent))  # sort by (agent, frame)
    vclass = np.array([st[2] for st in agent_static], dtype=str)
    kind = np.array([_KIND_OF_VCLASS.get(vc, AgentKind.VEHICLE) for vc in vclass], dtype=np.int8)
    meta = {
        "seed": seed,
        "sumo_version": version,
        "step_length": step_length,
        "warmup_s": warmup_s,
        "minutes": minutes,
        "read_method": read_method,
        "teleports": teleports,
        "teleported": teleported,
        "collisions": collisions,
        "vehicles_per_minute": per_minute,
        "max_pending_insertions": max_pending,
        "time_to_teleport": spec.time_to_teleport,
        "lane_change_duration": spec.lane_change_duration,
    }
    if spec.scenario is not None:
        meta["scenario_code"] = get_scenario(spec.scenario).code
    if teleports:
        logger.warning("%s seed %d: %d teleport(s) (%s)", spec.source, seed, teleports, ", ".join(teleported[:5]))
    return Tracks(
        frame=frame[order],
        agent=agent[order],
        x=x[order],
        y=y[order],
        heading=heading[order],
        speed=np.array(speed_col, dtype=np.float64)[order],
        lane=np.fromiter((lane_of[ln] for ln in lane_col), np.int32, m)[order],
        agent_name=np.array(list(agent_of), dtype=str),
        kind=kind,
        length=length,
        width=np.array([st[1] for st in agent_static], dtype=np.float64),
        vclass=vclass,
        lane_names=np.array(lane_names, dtype=str),
        dt=float(dt),
        source=spec.source,
        meta=meta,
    )
