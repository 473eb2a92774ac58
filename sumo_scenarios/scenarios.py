"""The scenario registry: each SUMO scenario's network folder and its demand.

A scenario is a network (``networks/<name>/``: plain-XML sources, a ``.netccfg`` and the built ``.net.xml``) plus
the traffic demand that ``sumo_scenarios.demand`` turns into a route file for a seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sumo_scenarios.demand import DemandSpec, Flow
from wagdat.errors import UserError

NETWORKS_DIR = Path(__file__).resolve().parent / "networks"


@dataclass(frozen=True)
class Scenario:
    """One SUMO scenario.

    Attributes:
        name: the folder name under ``networks/`` and the ``source`` of its tracks (``roundabout``...).
        code: the short name used in the paper's tables (RA, UI, HR).
        description: one line for ``--help`` and reports.
        demand: the traffic demand (flows in vehicles per hour and the vehicle-type mix).
    """

    name: str
    code: str
    description: str
    demand: DemandSpec

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"scenario name must be an identifier, got {self.name!r}")

    @property
    def network_dir(self) -> Path:
        """The folder that holds the plain-XML sources and the built net."""
        return NETWORKS_DIR / self.name

    @property
    def netccfg(self) -> Path:
        """The netconvert configuration file (inputs and options)."""
        return self.network_dir / f"{self.name}.netccfg"

    @property
    def net_file(self) -> Path:
        """The checked-in SUMO network."""
        return self.network_dir / f"{self.name}.net.xml"


def _all_pairs(arms: tuple[str, ...], rates: dict[str, float], turn_share: dict[str, dict[str, float]]) -> tuple:
    """Flows from every arm to every other arm: ``rates[a]`` veh/h enter at ``a``, split by ``turn_share[a]``."""
    flows = []
    for a in arms:
        for b in arms:
            if a != b:
                flows.append(Flow(f"{a}{b}", f"in_{a}", f"out_{b}", rates[a] * turn_share[a][b]))
    return tuple(flows)


_RA_ARMS = ("E", "N", "W", "S")
# Rates (veh/h per entry) were tuned so queues form and clear: 20 simulated minutes on 3-5 seeds keep the number
# of vehicles in the network bounded with no teleports; the minor road of the intersection runs near capacity.
# Roundabout: each arm sends a third of its traffic to each other arm; the E-W axis carries more than N-S.
_RA_SPLIT = {a: {b: 1.0 / 3.0 for b in _RA_ARMS if b != a} for a in _RA_ARMS}
_UI_SPLIT = {
    # major road: mostly straight on; minor road: turns both ways and crosses
    "E": {"W": 0.7, "N": 0.15, "S": 0.15},
    "W": {"E": 0.7, "N": 0.15, "S": 0.15},
    "N": {"S": 0.4, "E": 0.3, "W": 0.3},
    "S": {"N": 0.4, "E": 0.3, "W": 0.3},
}

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            name="roundabout",
            code="RA",
            description="4-arm single-lane roundabout (radius 30 m, 180 m arms); entering traffic yields",
            demand=DemandSpec(flows=_all_pairs(_RA_ARMS, {"E": 520.0, "W": 520.0, "N": 420.0, "S": 420.0}, _RA_SPLIT)),
        ),
        Scenario(
            name="intersection",
            code="UI",
            description="unsignalised 4-arm priority junction: 2+2-lane major road E-W, 1+1-lane minor road N-S",
            demand=DemandSpec(flows=_all_pairs(_RA_ARMS, {"E": 500.0, "W": 500.0, "N": 170.0, "S": 170.0}, _UI_SPLIT)),
        ),
        Scenario(
            name="highway_ramp",
            code="HR",
            description="1.3 km 2-lane motorway with an on-ramp and a 250 m acceleration lane",
            demand=DemandSpec(
                flows=(
                    Flow("main", "up", "down", 3000.0),
                    Flow("ramp", "ramp", "down", 600.0),
                ),
                depart_lane="best",
            ),
        ),
    )
}


def scenario_names() -> tuple[str, ...]:
    """The registered scenario names, in a fixed order."""
    return tuple(SCENARIOS)


def get_scenario(name: str, option: str = "--scenario") -> Scenario:
    """The scenario called ``name``; a ``UserError`` naming ``option`` and listing the valid names otherwise."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise UserError(f"{option}: unknown scenario {name!r} (expected one of: {', '.join(SCENARIOS)})") from None


def resolve_names(name: str, option: str = "--scenario") -> tuple[str, ...]:
    """``"all"`` -> every scenario name; otherwise the one (validated) name, an error naming ``option`` if unknown."""
    if name == "all":
        return scenario_names()
    return (get_scenario(name, option).name,)
