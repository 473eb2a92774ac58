"""Traffic demand: route files generated deterministically from a seed.

Every flow is a Poisson process of departures (exponential headways at the flow's rate); each departing vehicle
draws its type from a mix of ``vType`` s (passenger cars calm and assertive, delivery vans, trucks, buses,
motorcycles). The types differ in size, acceleration, driver imperfection (``sigma``), headway (``tau``), desired
speed spread (``speedFactor="normc(mean, dev, min, max)"``, sampled per vehicle by SUMO from its ``--seed``) and
lane-change behaviour (``lcCooperative``, ``lcAssertive``, ``lcSpeedGain``, ``lcKeepRight``), so the traffic is
heterogeneous. Routes are the shortest paths on the network between the flow's edges (``sumolib``).

The same ``(spec, seed, duration)`` always gives the same file, byte for byte.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from wagdat.errors import UserError
from wagdat.io import atomic_write_text

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class VehicleType:
    """One SUMO ``vType`` and its share of the departures.

    Attributes:
        id: the ``vType`` id.
        vclass: SUMO vehicle class (``passenger``, ``delivery``, ``truck``, ``bus``, ``motorcycle``...).
        share: relative weight in the mix (normalised over the mix).
        length, width: metres.
        accel, decel: m/s^2, maximum acceleration and comfortable deceleration.
        sigma: Krauss driver imperfection in [0, 1].
        tau: desired time headway, seconds.
        min_gap: metres kept to the leader at standstill.
        max_speed: m/s, the vehicle's top speed.
        speed_factor: SUMO distribution of the factor on the lane speed limit, e.g. ``normc(1,0.1,0.7,1.3)``.
        lc_cooperative, lc_assertive, lc_speed_gain, lc_keep_right: LC2013 lane-change parameters.
        impatience: in [0, 1], how much a vehicle that has waited forces its way into gaps at junctions.
    """

    id: str
    vclass: str
    share: float
    length: float
    width: float
    accel: float
    decel: float
    sigma: float
    tau: float
    min_gap: float
    max_speed: float
    speed_factor: str
    lc_cooperative: float = 1.0
    lc_assertive: float = 1.0
    lc_speed_gain: float = 1.0
    lc_keep_right: float = 1.0
    impatience: float = 0.0

    def __post_init__(self) -> None:
        if self.share < 0:
            raise ValueError(f"vType {self.id}: share must be >= 0, got {self.share}")
        if not 0.0 <= self.sigma <= 1.0:
            raise ValueError(f"vType {self.id}: sigma must lie in [0, 1], got {self.sigma}")
        if min(self.length, self.width, self.accel, self.decel, self.tau, self.max_speed) <= 0:
            raise ValueError(f"vType {self.id}: sizes, accelerations, tau and max_speed must be positive")
        if not 0.0 <= self.impatience <= 1.0:
            raise ValueError(f"vType {self.id}: impatience must lie in [0, 1], got {self.impatience}")

    def to_xml(self) -> str:
        attrs = {
            "id": self.id,
            "vClass": self.vclass,
            "length": f"{self.length:g}",
            "width": f"{self.width:g}",
            "accel": f"{self.accel:g}",
            "decel": f"{self.decel:g}",
            "sigma": f"{self.sigma:g}",
            "tau": f"{self.tau:g}",
            "minGap": f"{self.min_gap:g}",
            "maxSpeed": f"{self.max_speed:g}",
            "speedFactor": self.speed_factor,
            "lcCooperative": f"{self.lc_cooperative:g}",
            "lcAssertive": f"{self.lc_assertive:g}",
            "lcSpeedGain": f"{self.lc_speed_gain:g}",
            "lcKeepRight": f"{self.lc_keep_right:g}",
            "impatience": f"{self.impatience:g}",
        }
        return "<vType " + " ".join(f"{k}={quoteattr(v)}" for k, v in attrs.items()) + "/>"


# The mix: about 70 % cars (a fifth of them assertive), vans, trucks, buses and motorcycles.
DEFAULT_VEHICLE_TYPES: tuple[VehicleType, ...] = (
    VehicleType("car", "passenger", 0.55, 4.5, 1.8, 2.6, 4.5, 0.5, 1.0, 2.5, 50.0, "normc(1.0,0.1,0.7,1.3)"),
    VehicleType(
        "car_assertive",
        "passenger",
        0.15,
        4.6,
        1.8,
        3.2,
        5.0,
        0.7,
        0.7,
        1.8,
        55.0,
        "normc(1.1,0.1,0.8,1.4)",
        lc_cooperative=0.3,
        lc_assertive=2.0,
        lc_speed_gain=2.0,
        lc_keep_right=0.5,
        impatience=0.5,
    ),
    VehicleType(
        "van",
        "delivery",
        0.12,
        6.0,
        2.1,
        2.0,
        4.0,
        0.5,
        1.1,
        2.5,
        38.0,
        "normc(0.95,0.08,0.7,1.2)",
        lc_cooperative=0.8,
    ),
    VehicleType(
        "truck",
        "truck",
        0.07,
        12.0,
        2.5,
        1.0,
        3.5,
        0.4,
        1.4,
        3.0,
        25.0,
        "normc(0.9,0.05,0.7,1.0)",
        lc_cooperative=1.0,
        lc_assertive=0.8,
        lc_speed_gain=0.5,
    ),
    VehicleType(
        "bus",
        "bus",
        0.04,
        12.0,
        2.5,
        1.2,
        4.0,
        0.3,
        1.3,
        3.0,
        25.0,
        "normc(0.9,0.05,0.7,1.0)",
        lc_speed_gain=0.5,
    ),
    VehicleType(
        "motorcycle",
        "motorcycle",
        0.07,
        2.2,
        0.9,
        4.0,
        6.0,
        0.6,
        0.8,
        2.0,
        55.0,
        "normc(1.1,0.12,0.8,1.5)",
        lc_assertive=1.5,
        lc_speed_gain=1.5,
        impatience=0.3,
    ),
)


@dataclass(frozen=True)
class Flow:
    """Poisson departures from one edge to another.

    Attributes:
        id: prefix of the vehicle ids (``<id>.<k>``).
        from_edge, to_edge: SUMO edge ids of the first and last edge of the route.
        rate: vehicles per hour.
    """

    id: str
    from_edge: str
    to_edge: str
    rate: float

    def __post_init__(self) -> None:
        if self.rate < 0:
            raise ValueError(f"flow {self.id}: rate must be >= 0 veh/h, got {self.rate}")


@dataclass(frozen=True)
class DemandSpec:
    """A scenario's demand.

    Attributes:
        flows: the origin-destination flows.
        vehicle_types: the type mix (shares normalised over the mix).
        depart_lane: SUMO ``departLane`` (``best``: the lane with the longest free run for the route).
        depart_speed: SUMO ``departSpeed`` (``max``: the highest safe speed at insertion).
        scale: multiplies every flow's rate (density knob).
    """

    flows: tuple[Flow, ...]
    vehicle_types: tuple[VehicleType, ...] = field(default=DEFAULT_VEHICLE_TYPES)
    depart_lane: str = "best"
    depart_speed: str = "max"
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not self.flows:
            raise ValueError("DemandSpec needs at least one flow")
        if not self.vehicle_types or sum(t.share for t in self.vehicle_types) <= 0:
            raise ValueError("DemandSpec needs vehicle types with a positive total share")
        if self.scale < 0:
            raise ValueError(f"DemandSpec.scale must be >= 0, got {self.scale}")
        ids = [f.id for f in self.flows]
        if len(set(ids)) != len(ids):
            raise ValueError(f"DemandSpec flow ids must be unique, got {ids}")


def _routes(net_file: Path, flows: tuple[Flow, ...]) -> dict[str, list[str]]:
    """Shortest route (edge ids) of every flow on the network."""
    import sumolib  # imported here: reading a net is only needed when routes are generated

    net = sumolib.net.readNet(str(net_file))
    routes = {}
    for f in flows:
        try:
            src, dst = net.getEdge(f.from_edge), net.getEdge(f.to_edge)
        except KeyError as exc:
            raise UserError(f"{net_file}: flow {f.id} names an edge the network lacks ({exc})") from None
        path, _cost = net.getShortestPath(src, dst)
        if not path:
            raise UserError(f"{net_file}: no route from {f.from_edge} to {f.to_edge} (flow {f.id})")
        routes[f.id] = [e.getID() for e in path]
    return routes


def departures(spec: DemandSpec, seed: int, duration_s: float) -> list[tuple[float, str, str]]:
    """The departures of ``spec`` over ``[0, duration_s)``, sorted by time.

    Each flow draws from its own stream (``SeedSequence(seed).spawn``), so adding a flow does not reshuffle the
    others.

    Returns:
        ``(depart_s, flow_id, vtype_id)`` tuples, times rounded to 0.1 s, sorted by (time, flow order).
    """
    if duration_s <= 0:
        raise ValueError(f"duration_s must be positive, got {duration_s}")
    shares = np.array([t.share for t in spec.vehicle_types], dtype=np.float64)
    shares /= shares.sum()
    streams = np.random.SeedSequence(seed).spawn(len(spec.flows))
    out: list[tuple[float, int, str, str]] = []
    for order, (flow, stream) in enumerate(zip(spec.flows, streams, strict=True)):
        rng = np.random.default_rng(stream)
        rate_per_s = flow.rate * spec.scale / 3600.0
        if rate_per_s <= 0:
            continue
        # enough headways to pass duration_s with overwhelming probability, then cut
        n = int(rate_per_s * duration_s + 10 * np.sqrt(rate_per_s * duration_s) + 10)
        times = np.cumsum(rng.exponential(1.0 / rate_per_s, size=n))
        times = times[times < duration_s]
        types = rng.choice(len(shares), size=len(times), p=shares)
        for t, k in zip(times, types, strict=True):
            out.append((round(float(t), 1), order, flow.id, spec.vehicle_types[k].id))
    out.sort(key=lambda d: (d[0], d[1]))
    return [(t, fid, vt) for t, _o, fid, vt in out]


def route_file_text(spec: DemandSpec, net_file: str | os.PathLike, seed: int, duration_s: float) -> str:
    """The route file (XML text) of ``spec`` for ``seed``: vTypes, one route per flow, the vehicles."""
    net_file = Path(net_file)
    routes = _routes(net_file, spec.flows)
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<!-- wagdat demand: seed {seed}, {duration_s:g} s, scale {spec.scale:g} -->",
        "<routes>",
    ]
    lines += ["    " + t.to_xml() for t in spec.vehicle_types]
    for f in spec.flows:
        lines.append(f"    <route id={quoteattr('r_' + f.id)} edges={quoteattr(' '.join(routes[f.id]))}/>")
    counters = {f.id: 0 for f in spec.flows}
    for t, fid, vt in departures(spec, seed, duration_s):
        k = counters[fid]
        counters[fid] += 1
        lines.append(
            f'    <vehicle id="{fid}.{k}" type="{vt}" route="r_{fid}" depart="{t:.1f}" '
            f'departLane="{spec.depart_lane}" departSpeed="{spec.depart_speed}"/>'
        )
    lines.append("</routes>")
    return "\n".join(lines) + "\n"


def write_route_file(
    spec: DemandSpec, net_file: str | os.PathLike, seed: int, duration_s: float, out_path: str | os.PathLike
) -> Path:
    """Write the route file of ``spec`` for ``seed`` to ``out_path`` (atomically) and return the path."""
    out_path = Path(out_path)
    text = route_file_text(spec, net_file, seed, duration_s)
    atomic_write_text(out_path, text)
    logger.debug("wrote %s (%d vehicles)", out_path, text.count("<vehicle "))
    return out_path
