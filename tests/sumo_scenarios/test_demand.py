"""Demand: deterministic for a seed, sorted, rates and the type mix as specified."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sumo_scenarios.demand import DemandSpec, Flow, departures, route_file_text, write_route_file
from sumo_scenarios.scenarios import SCENARIOS, get_scenario, resolve_names
from wagdat.errors import UserError


def test_same_seed_same_file_other_seed_differs() -> None:
    sc = get_scenario("roundabout")
    a = route_file_text(sc.demand, sc.net_file, 3, 300.0)
    assert a == route_file_text(sc.demand, sc.net_file, 3, 300.0)
    assert a != route_file_text(sc.demand, sc.net_file, 4, 300.0)


def test_departures_sorted_within_duration_and_rate() -> None:
    spec = DemandSpec(flows=(Flow("a", "x", "y", 720.0), Flow("b", "x", "y", 360.0)))
    deps = departures(spec, 0, 3600.0)
    times = np.array([d[0] for d in deps])
    assert np.all(np.diff(times) >= 0) and times.min() >= 0 and times.max() < 3600.0
    n_a = sum(d[1] == "a" for d in deps)
    n_b = sum(d[1] == "b" for d in deps)
    # Poisson counts: 720 +- 3 sd (sd = sqrt(720) ~ 27), 360 +- 3 sd (~19)
    assert abs(n_a - 720) < 81 and abs(n_b - 360) < 57


def test_type_mix_follows_shares() -> None:
    spec = DemandSpec(flows=(Flow("a", "x", "y", 3600.0),))
    deps = departures(spec, 1, 3600.0 * 3)
    counts = {t.id: 0 for t in spec.vehicle_types}
    for _t, _f, vt in deps:
        counts[vt] += 1
    total = sum(counts.values())
    share_sum = sum(t.share for t in spec.vehicle_types)
    for t in spec.vehicle_types:
        expected = t.share / share_sum
        assert abs(counts[t.id] / total - expected) < 4 * np.sqrt(expected * (1 - expected) / total) + 1e-3


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_route_file_valid_xml_with_types_and_routes(name: str, tmp_path: Path) -> None:
    sc = get_scenario(name)
    path = write_route_file(sc.demand, sc.net_file, 1, 120.0, tmp_path / "r.rou.xml")
    root = ET.parse(path).getroot()
    assert root.tag == "routes"
    vtypes = {e.get("id"): e for e in root.iter("vType")}
    assert {"car", "van", "truck", "bus", "motorcycle"} <= set(vtypes)
    assert all(v.get("speedFactor").startswith("normc(") for v in vtypes.values())
    routes = {e.get("id") for e in root.iter("route")}
    vehicles = list(root.iter("vehicle"))
    assert len(vehicles) > 10
    assert all(v.get("route") in routes and v.get("type") in vtypes for v in vehicles)
    ids = [v.get("id") for v in vehicles]
    assert len(set(ids)) == len(ids)


def test_unknown_edge_and_scenario_are_user_errors(tmp_path: Path) -> None:
    spec = DemandSpec(flows=(Flow("a", "nowhere", "out_E", 100.0),))
    with pytest.raises(UserError, match="nowhere"):
        route_file_text(spec, get_scenario("roundabout").net_file, 0, 60.0)
    with pytest.raises(UserError, match="unknown scenario 'nope'"):
        get_scenario("nope")
    assert resolve_names("all") == ("roundabout", "intersection", "highway_ramp")


def test_spec_validation() -> None:
    with pytest.raises(ValueError):
        Flow("a", "x", "y", -1.0)
    with pytest.raises(ValueError):
        DemandSpec(flows=())
    with pytest.raises(ValueError):
        DemandSpec(flows=(Flow("a", "x", "y", 1.0), Flow("a", "x", "y", 1.0)))
