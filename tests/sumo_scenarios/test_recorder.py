"""The recorder on short real recordings: tracks on lanes, headings along lanes, dt spacing, determinism,
read methods agreeing, and bad inputs turned into ``UserError`` with libsumo left closed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sumo_scenarios.convert import model_to_sumo
from sumo_scenarios.recorder import (
    READ_METHODS,
    SUMO_MAX_SEED,
    LiveReader,
    SimulationSpec,
    _error_text,
    check_seed,
    check_xml,
    record,
    start_simulation,
)
from sumo_scenarios.scenarios import SCENARIOS, get_scenario
from wagdat.data.tracks import Tracks, load_tracks, save_tracks
from wagdat.errors import UserError
from wagdat.layout import AgentKind

pytestmark = pytest.mark.sumo


@pytest.fixture(scope="module")
def recordings() -> dict[str, Tracks]:
    return {name: record(name, 1.0, 2, warmup_s=60.0) for name in SCENARIOS}


def _lane_segments(net_file: Path) -> dict[str, np.ndarray]:
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=True)
    return {lane.getID(): np.array(lane.getShape()) for e in net.getEdges(withInternal=True) for lane in e.getLanes()}


def _nearest(points: np.ndarray, shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance [P] of each point to a polyline [S+1, 2] and the direction [P] (rad) of the nearest segment."""
    a, d = shape[:-1], np.diff(shape, axis=0)  # [S, 2]
    u = np.clip(((points[:, None, :] - a[None]) * d[None]).sum(-1) / (d**2).sum(-1)[None], 0.0, 1.0)  # [P, S]
    dist = np.linalg.norm(points[:, None, :] - (a[None] + u[..., None] * d[None]), axis=-1)  # [P, S]
    j = dist.argmin(1)
    return dist[np.arange(len(points)), j], np.arctan2(d[j, 1], d[j, 0])


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_tracks_fields_and_meta(recordings: dict[str, Tracks], name: str) -> None:
    t = recordings[name]
    assert t.source == name and t.dt == 0.5 and t.num_agents > 10
    assert t.frame.min() == 0 and t.frame.max() == 119  # 60 s at 0.5 s
    assert np.all(t.speed >= 0) and np.all(np.isfinite(t.x)) and np.all(np.isfinite(t.y))
    assert np.all((t.heading > -np.pi) & (t.heading <= np.pi))
    assert np.all(t.lane >= 0) and t.lane.max() < len(t.lane_names)
    assert np.all(t.kind == AgentKind.VEHICLE)  # no bicycles in our demand; motorcycles count as vehicles
    assert set(t.vclass) <= {"passenger", "delivery", "truck", "bus", "motorcycle"}
    assert np.all(t.length >= 2.0) and np.all(t.width >= 0.8)
    assert t.agent_name[0] and all("." in n for n in t.agent_name)
    # sorted by (agent, frame), consecutive frames while a vehicle is in the network
    key = t.agent * 10_000 + t.frame
    assert np.all(np.diff(key) > 0)
    same = np.diff(t.agent) == 0
    assert np.all(np.diff(t.frame)[same] == 1)
    m = t.meta
    assert m["seed"] == 2 and m["sumo_version"].startswith("SUMO 1.") and m["step_length"] == 0.1
    assert m["warmup_s"] == 60.0 and m["teleports"] == 0 and m["teleported"] == [] and m["collisions"] == 0


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_positions_on_lanes_and_headings_along_them(recordings: dict[str, Tracks], name: str) -> None:
    t = recordings[name]
    shapes = _lane_segments(get_scenario(name).net_file)
    # the front bumper (converted back) lies on the lane SUMO reported: on its centre line except during a
    # (continuous, 2 s) lane change, and never further out than the lane's edge
    fx, fy, _ = model_to_sumo(t.x, t.y, t.heading, t.length[t.agent])
    front = np.stack([fx, fy], axis=1)
    front_dist = np.zeros(t.num_rows)
    for li in np.unique(t.lane):
        rows = t.lane == li
        front_dist[rows], _ = _nearest(front[rows], shapes[str(t.lane_names[li])])
    assert np.mean(front_dist < 0.01) > 0.9 and front_dist.max() < 1.7, np.quantile(front_dist, [0.9, 1.0])
    # the centre lies near some lane, and the heading follows that lane's direction
    all_shape_dist, all_dir = [], []
    centre = np.stack([t.x, t.y], axis=1)
    for shape in shapes.values():
        d, h = _nearest(centre, shape)
        all_shape_dist.append(d)
        all_dir.append(h)
    dist = np.stack(all_shape_dist)  # [L, M]
    j = dist.argmin(0)
    nearest = dist[j, np.arange(t.num_rows)]
    assert np.quantile(nearest, 0.99) < 1.0 and nearest.max() < 3.0
    dev = _angle_diff(t.heading, np.stack(all_dir)[j, np.arange(t.num_rows)])
    assert np.median(dev) < np.radians(1.0) and np.mean(dev < np.radians(10.0)) > 0.98


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_displacement_matches_speed(recordings: dict[str, Tracks], name: str) -> None:
    t = recordings[name]
    same = np.diff(t.agent) == 0
    disp = np.hypot(np.diff(t.x), np.diff(t.y))[same]
    mean_speed = 0.5 * (t.speed[1:] + t.speed[:-1])[same]
    err = np.abs(disp - mean_speed * t.dt)
    assert np.quantile(err, 0.99) < 0.5 and err.max() < 1.5
    moving = (mean_speed > 3.0) & (disp > 1.0)
    heading_of_motion = np.arctan2(np.diff(t.y), np.diff(t.x))[same][moving]
    assert np.median(_angle_diff(heading_of_motion, t.heading[1:][same][moving])) < np.radians(2.0)


def test_same_seed_identical_other_seed_differs(recordings: dict[str, Tracks], tmp_path: Path) -> None:
    a = recordings["intersection"]
    b = record("intersection", 1.0, 2, warmup_s=60.0)
    for f in Tracks.ROW_FIELDS + Tracks.AGENT_FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    c = record("intersection", 1.0, 3, warmup_s=60.0)
    assert a.num_rows != c.num_rows or not np.array_equal(a.x, c.x)
    save_tracks(a, tmp_path / "a.npz")
    back = load_tracks(tmp_path / "a.npz")
    np.testing.assert_array_equal(back.x, a.x)
    assert back.meta == a.meta


def test_read_methods_agree() -> None:
    results = {m: record("highway_ramp", 0.5, 4, warmup_s=30.0, read_method=m) for m in READ_METHODS}
    ref = results["getters"]
    for m, t in results.items():
        for f in ("frame", "agent", "x", "y", "heading", "speed", "lane", "agent_name"):
            np.testing.assert_array_equal(getattr(t, f), getattr(ref, f), err_msg=f"{m}.{f}")


def test_gridlock_free_over_twelve_minutes() -> None:
    """The number of vehicles in each network stays bounded and nothing teleports over 12 simulated minutes."""
    import libsumo

    for name in SCENARIOS:
        with start_simulation(SimulationSpec(scenario=name, seed=1, demand_s=800.0)) as sim:
            counts = []
            for _minute in range(12):
                sim.step(600)
                counts.append(libsumo.vehicle.getIDCount())
            pending = len(libsumo.simulation.getPendingVehicles())
            assert sim.teleports == 0, name
        assert max(counts) < 120, (name, counts)
        assert max(counts[6:]) < 2.0 * max(counts[:6]) + 10, (name, counts)
        assert pending < 10, (name, pending)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_missing_and_malformed_files_are_user_errors(tmp_path: Path) -> None:
    net = get_scenario("roundabout").net_file
    with pytest.raises(UserError, match="nope.net.xml: net file not found"):
        start_simulation(SimulationSpec(net_file=tmp_path / "nope.net.xml", route_file=tmp_path / "r.rou.xml"))
    bad_net = _write(tmp_path / "bad.net.xml", '<?xml version="1.0"?>\n<net version="1.20">\n  <edge id="a"')
    with pytest.raises(UserError, match="bad.net.xml: malformed XML"):
        record(bad_net, 0.1, 0, route_file=bad_net)
    routes = _write(tmp_path / "r.rou.xml", "<routes/>")
    with pytest.raises(UserError, match="r.rou.xml: not a SUMO net file"):
        start_simulation(SimulationSpec(net_file=routes, route_file=routes))
    with pytest.raises(UserError, match="cfg.sumocfg: malformed XML"):
        record(_write(tmp_path / "cfg.sumocfg", "<configuration><input>"), 0.1, 0)
    with pytest.raises(UserError, match="unknown scenario 'nope'"):
        record("nope", 0.1, 0)
    with pytest.raises(UserError, match="--dt"):
        record("roundabout", 0.1, 0, dt=0.25, step_length=0.1)
    # valid XML that SUMO rejects: a route over an edge the network lacks
    wrong = _write(
        tmp_path / "wrong.rou.xml",
        '<routes><route id="r" edges="no_such_edge"/><vehicle id="v" route="r" depart="0"/></routes>',
    )
    with pytest.raises(UserError, match="wrong.rou.xml: SUMO .* failed") as info:
        record(net, 0.1, 0, route_file=wrong, warmup_s=1.0)
    assert "\n" not in str(info.value)  # libsumo's message spans two lines; ours is one
    # a sumocfg naming a missing net: SUMO's own message is quoted
    cfg = _write(
        tmp_path / "x.sumocfg", '<configuration><input><net-file value="missing.net.xml"/></input></configuration>'
    )
    with pytest.raises(UserError, match="not accessible"):
        record(cfg, 0.1, 0)
    # after all those failures libsumo is closed: a valid simulation starts
    with start_simulation(SimulationSpec(scenario="roundabout", seed=0, demand_s=30.0)) as sim:
        sim.step(10)
        assert sim.time == pytest.approx(1.0)
        assert isinstance(LiveReader().read().ids, tuple)


def test_net_file_checks_name_a_folder_and_a_net_without_edges(tmp_path: Path) -> None:
    with pytest.raises(UserError, match=r": is a folder, expected a net file$"):
        check_xml(tmp_path, "net")
    empty = _write(tmp_path / "e.net.xml", '<?xml version="1.0"?>\n<net version="1.20"><location/></net>\n')
    with pytest.raises(UserError, match=r"e.net.xml: the SUMO net has no edges$"):
        check_xml(empty, "net")
    routes = _write(tmp_path / "r.rou.xml", "<routes/>")
    assert check_xml(routes, "route") == routes.resolve()  # a route file needs no edges
    # before SUMO, which would blame the route file for naming edges the net lacks
    with pytest.raises(UserError, match="e.net.xml: the SUMO net has no edges"):
        start_simulation(SimulationSpec(net_file=empty, route_file=routes))


def test_seeds_sumo_cannot_take_are_refused_before_it_starts() -> None:
    assert check_seed(SUMO_MAX_SEED) == 2**31 - 1
    with pytest.raises(UserError, match=r"^--seed must be in \[0, 2147483647\] .*, got 2147483648$"):
        start_simulation(SimulationSpec(scenario="roundabout", seed=2**31))  # SUMO would cut its own message off
    with pytest.raises(UserError, match=r"^--first-seed must be in .*, got -1$"):
        check_seed(-1, "--first-seed")


def test_sumo_errors_keep_their_continuation_lines(tmp_path: Path) -> None:
    log = _write(
        tmp_path / "log",
        "Warning: x\nError: While processing option 'seed':\n '99999999999' is not a valid integer.\nQuitting.\n",
    )
    assert _error_text(log) == "Error: While processing option 'seed': '99999999999' is not a valid integer."


def test_one_simulation_per_process() -> None:
    spec = SimulationSpec(scenario="roundabout", seed=0, demand_s=30.0)
    with start_simulation(spec), pytest.raises(RuntimeError, match="already running"):
        start_simulation(SimulationSpec(scenario="roundabout", seed=0, demand_s=30.0))
    with pytest.raises(UserError, match="--read-method"):
        LiveReader("fast")


def test_spec_validation() -> None:
    with pytest.raises(ValueError):
        SimulationSpec()
    with pytest.raises(ValueError):
        SimulationSpec(scenario="roundabout", net_file=Path("x.net.xml"))
    with pytest.raises(ValueError):
        SimulationSpec(scenario="roundabout", step_length=0.0)
    assert SimulationSpec(sumocfg=Path("/a/my_city.sumocfg")).source == "my_city"
