"""Held-out networks: SUMO networks our models never see in training, to measure generalisation.

They live apart from the training scenarios (``sumo_scenarios.scenarios.SCENARIOS``) on purpose: nothing that
iterates over the training scenarios (``wagdat data sumo --scenario all``, ``wagdat scenarios build``) finds them.
A user records or co-simulates one from its files, like any network of their own::

    wagdat scenarios heldout --out DIR --seed 201 --minutes 12     # DIR/town.net.xml, town.rou.xml, town.sumocfg
    wagdat data sumo --net-file DIR/town.net.xml --route-file DIR/town.rou.xml --minutes 10 --seed 201 --out D
    wagdat cosim --net-file DIR/town.net.xml --route-file DIR/town.rou.xml

``town``: a 3 x 3 grid of junctions 150 m apart with 12 arms of 120 m; a 2+2-lane avenue (row 1) crosses a
2+2-lane main street (column 1), the other streets have one lane per direction; the corner junctions are
right-before-left, the others priority junctions. None of the training networks has more than one junction,
turning traffic between junctions, right-before-left rules or vehicles queueing back from one junction into another.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
from dataclasses import dataclass
from pathlib import Path

from sumo_scenarios.build import netconvert_bytes, strip_header
from sumo_scenarios.demand import DemandSpec, Flow, route_file_text
from sumo_scenarios.recorder import check_minutes, check_seed
from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes, writable_folder

logger = logging.getLogger(__name__)

HELDOUT_DIR = Path(__file__).resolve().parent

# SUMO's step and continuous lane changes, as the recorder runs them (sumo_scenarios.recorder defaults)
_SUMOCFG_STEP_LENGTH = 0.1  # s
_SUMOCFG_LANE_CHANGE_DURATION = 2.0  # s


@dataclass(frozen=True)
class HeldoutNetwork:
    """One held-out network: plain-XML sources, a ``.netccfg`` and the built ``.net.xml`` in ``heldout/``.

    Attributes:
        name: the file stem (``town``) and so the ``source`` of its recorded tracks.
        description: one line for ``--help`` and reports.
        demand: the traffic demand (flows in vehicles per hour, the vehicle-type mix of the training scenarios).
    """

    name: str
    description: str
    demand: DemandSpec

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"held-out network name must be an identifier, got {self.name!r}")

    @property
    def netccfg(self) -> Path:
        """The netconvert configuration file (inputs and options)."""
        return HELDOUT_DIR / f"{self.name}.netccfg"

    @property
    def net_file(self) -> Path:
        """The checked-in SUMO network."""
        return HELDOUT_DIR / f"{self.name}.net.xml"


# town arms (fringe nodes): W/E<row> on the west/east side, S/N<col> on the south/north side
_TOWN_ARMS = ("W0", "W1", "W2", "E0", "E1", "E2", "S0", "S1", "S2", "N0", "N1", "N2")
# veh/h entering at each arm: the avenue (row 1) carries the most, the main street (column 1) less, residential
# streets little; 2500 veh/h in all. `sumo -c town.sumocfg` over 12 simulated minutes, seeds 201-204: 24-67
# vehicles in the network (minute samples, no growth), up to 29 of them halted, no teleports, at most 2 waiting to be
# inserted. 1.5x this demand grows queues at the right-before-left corners (100+ vehicles, teleports by 11 min).
_TOWN_RATES = {
    "W1": 450.0, "E1": 450.0, "S1": 300.0, "N1": 300.0,
    "W0": 125.0, "W2": 125.0, "E0": 125.0, "E2": 125.0, "S0": 125.0, "S2": 125.0, "N0": 125.0, "N2": 125.0,
}  # fmt: skip


def _town_flows() -> tuple[Flow, ...]:
    """Every arm to every other arm; an arm's traffic splits over the exits in proportion to their own rates
    (busy streets attract as much as they send)."""
    flows = []
    for a in _TOWN_ARMS:
        total = sum(_TOWN_RATES[b] for b in _TOWN_ARMS if b != a)
        for b in _TOWN_ARMS:
            if b != a:
                flows.append(Flow(f"{a}{b}", f"in_{a}", f"out_{b}", _TOWN_RATES[a] * _TOWN_RATES[b] / total))
    return tuple(flows)


HELDOUT: dict[str, HeldoutNetwork] = {
    n.name: n
    for n in (
        HeldoutNetwork(
            name="town",
            description="3x3 town grid (150 m blocks, 12 arms): 2+2-lane avenue and main street, 1-lane residential "
            "streets; priority junctions, right-before-left corners",
            demand=DemandSpec(flows=_town_flows()),
        ),
    )
}


def get_heldout(name: str) -> HeldoutNetwork:
    """The held-out network called ``name``; a ``UserError`` listing the valid names otherwise."""
    try:
        return HELDOUT[name]
    except KeyError:
        raise UserError(f"--name: unknown held-out network {name!r} (expected one of: {', '.join(HELDOUT)})") from None


def build_heldout_bytes(name: str) -> bytes:
    """Build the held-out network ``name`` with netconvert in a temporary folder; the net's bytes, header stripped."""
    return netconvert_bytes(get_heldout(name).netccfg, name)


def build_heldout(name: str) -> Path:
    """Rebuild the checked-in ``heldout/<name>.net.xml`` from its sources (atomically) and return its path."""
    network = get_heldout(name)
    data = build_heldout_bytes(name)
    atomic_write_bytes(network.net_file, data)
    logger.info("built %s (%d bytes)", network.net_file, len(data))
    return network.net_file


def check_heldout(name: str) -> bool:
    """Whether the checked-in net of ``name`` equals a fresh build (ignoring netconvert's header comment)."""
    network = get_heldout(name)
    if not network.net_file.exists():
        return False
    return strip_header(network.net_file.read_bytes()) == build_heldout_bytes(name)


def sumocfg_text(name: str, seed: int, end_s: float) -> str:
    """A ``.sumocfg`` that runs ``<name>.net.xml`` with ``<name>.rou.xml`` (same folder) until ``end_s``."""
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f"<!-- wagdat held-out network {name}: seed {seed}, routes until {end_s:g} s -->\n"
        "<configuration>\n"
        "    <input>\n"
        f'        <net-file value="{name}.net.xml"/>\n'
        f'        <route-files value="{name}.rou.xml"/>\n'
        "    </input>\n"
        "    <time>\n"
        '        <begin value="0"/>\n'
        f'        <end value="{end_s:g}"/>\n'
        f'        <step-length value="{_SUMOCFG_STEP_LENGTH:g}"/>\n'
        "    </time>\n"
        "    <processing>\n"
        f'        <lanechange.duration value="{_SUMOCFG_LANE_CHANGE_DURATION:g}"/>\n'
        "    </processing>\n"
        "    <random_number>\n"
        f'        <seed value="{seed}"/>\n'
        "    </random_number>\n"
        "</configuration>\n"
    )


def write_heldout(
    out_dir: str | Path, name: str = "town", seed: int = 201, minutes: float = 12.0, scale: float = 1.0
) -> dict[str, Path]:
    """Write a held-out network with routes for ``seed`` into ``out_dir``: ``<name>.net.xml``, ``.rou.xml``,
    ``.sumocfg``.

    The routes depart over ``[0, minutes * 60)`` simulated seconds. A recording of it needs them to cover its warm-up
    and its recorded time: ``wagdat data sumo --minutes 10`` (90 s warm-up) needs ``minutes >= 11.5``.

    Args:
        out_dir: the folder (created).
        name: a ``HELDOUT`` name.
        seed: the demand's seed (departure times and vehicle types); also SUMO's seed in the ``.sumocfg``.
        minutes: simulated minutes of departures.
        scale: multiplies every flow's rate.

    Returns:
        ``{"net": ..., "route": ..., "sumocfg": ...}`` paths.

    Raises:
        UserError: unknown name, a seed SUMO does not take, minutes not in (0, 1440] (``recorder.MAX_MINUTES``),
            a scale not positive, or an output that cannot be written (then nothing of it is left in ``out_dir``).
    """
    network = get_heldout(name)
    check_seed(seed)
    check_minutes(minutes)
    if not scale > 0:
        raise UserError(f"--scale must be > 0 (0 departs no vehicle), got {scale:g}")
    out_dir = writable_folder(out_dir, "--out")
    demand = dataclasses.replace(network.demand, scale=scale)
    duration_s = minutes * 60.0
    # every file's content first, so that a failure (a bad argument, no memory) leaves no partial network behind
    route_text = route_file_text(demand, network.net_file, seed, duration_s)
    if "<vehicle " not in route_text:
        raise UserError(f"--minutes {minutes:g} x --scale {scale:g}: no vehicle departs; raise either")
    contents = {
        "net": (out_dir / f"{name}.net.xml", network.net_file.read_bytes()),
        "route": (out_dir / f"{name}.rou.xml", route_text.encode("utf-8")),
        "sumocfg": (out_dir / f"{name}.sumocfg", sumocfg_text(name, seed, duration_s).encode("utf-8")),
    }
    made = not out_dir.exists()
    written: list[Path] = []
    try:
        for path, data in contents.values():
            atomic_write_bytes(path, data)
            written.append(path)
    except BaseException as exc:
        for path in written:
            path.unlink(missing_ok=True)
        if made:
            with contextlib.suppress(OSError):
                out_dir.rmdir()
        if isinstance(exc, OSError):
            raise UserError(f"--out: cannot write in {out_dir} ({exc.strerror or exc})") from None
        raise
    paths = {what: path for what, (path, _data) in contents.items()}
    logger.info("wrote %s", ", ".join(str(p) for p in paths.values()))
    return paths
