"""The co-simulation: buffers and scoring by hand; end to end against a real service (its HTTP client:
``tests/wagdat/test_client.py``).

The end-to-end tests start ``wagdat serve`` as a subprocess on a free loopback port with an empty model folder
(the builtin ``cvm`` and ``lr`` are always served) and run short co-simulations of the roundabout.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import httpx
import numpy as np
import pytest
import torch

from sumo_scenarios.cosim import (
    ConfigError,
    CosimConfig,
    HorizonSums,
    ModelScores,
    NetworkSource,
    StateRing,
    VehicleSlots,
    parse_seeds,
    predict_payload,
    request_layout,
    run_cosim,
    score_predictions,
    steps_of,
    used_selection,
)
from sumo_scenarios.cosim_commands import cosim_config
from sumo_scenarios.cosim_report import format_table, nothing_scored, write_report
from sumo_scenarios.demo import choose_models, free_port, serve
from wagdat.client import ModelSpec, ServiceClient
from wagdat.errors import UserError
from wagdat.metrics import miss_rate

# --- settings and parsing -----------------------------------------------------------------------------------


def test_parse_seeds_count_and_list() -> None:
    assert parse_seeds(None, 4) == (4,)
    assert parse_seeds("3", 4) == (4, 5, 6)
    assert parse_seeds("1,5,9", 4) == (1, 5, 9)
    for bad in ("0", "x", "1,1", "1,a"):
        with pytest.raises(UserError, match="--seeds"):
            parse_seeds(bad, 1)


def test_steps_of_needs_a_multiple_of_the_step() -> None:
    assert steps_of(0.5, 0.1, "--period") == 5
    assert steps_of(1.0, 0.1, "--period") == 10
    with pytest.raises(UserError, match="--period"):
        steps_of(0.25, 0.1, "--period")


def test_network_source_validation(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="exactly one"):
        NetworkSource()
    with pytest.raises(UserError, match="exactly one"):
        NetworkSource(scenario="roundabout", sumocfg=tmp_path / "a.sumocfg")
    with pytest.raises(UserError, match="--route-file"):
        NetworkSource(net_file=tmp_path / "a.net.xml")
    with pytest.raises(UserError, match="does not exist"):
        NetworkSource(net_file=tmp_path / "a.net.xml", route_file=tmp_path / "a.rou.xml")
    net, rou = tmp_path / "my_town.net.xml", tmp_path / "r.rou.xml"
    net.write_text("<net/>")
    rou.write_text("<routes/>")
    src = NetworkSource(net_file=net, route_file=rou)
    assert src.name == "my_town" and not src.known
    assert NetworkSource(scenario="roundabout").known


def test_config_validation() -> None:
    src = NetworkSource(scenario="roundabout")
    with pytest.raises(UserError, match="-k"):
        CosimConfig(source=src, num_samples=0)
    with pytest.raises(UserError, match="twice"):
        CosimConfig(source=src, models=("cvm", "cvm"))
    with pytest.raises(UserError, match="--service-url"):
        CosimConfig(source=src, service_url="localhost:8000")
    assert "api_token" not in CosimConfig(source=src, api_token="s3cret").settings()
    with pytest.raises(UserError, match="--sample-select"):
        CosimConfig(source=src, sample_select="nms")
    for bad in (-1.0, 3601.0):
        with pytest.raises(UserError, match="--wait-ready: must be in 0..3600"):
            CosimConfig(source=src, wait_ready_s=bad)


def test_config_rejects_nan_and_inf() -> None:
    src = NetworkSource(scenario="roundabout")
    for field, option in (("duration_s", "--duration"), ("warmup_s", "--warmup"), ("period_s", "--period")):
        for bad in (math.nan, math.inf):
            with pytest.raises(UserError, match=f"^{option}: must be"):
                CosimConfig(source=src, **{field: bad})
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ConfigError, match="read_timeout_s: must be a positive, finite number") as exc:
            CosimConfig(source=src, read_timeout_s=bad)
        assert exc.value.field == "read_timeout_s" and not isinstance(exc.value, UserError)


def test_a_setting_no_option_sets_stays_a_value_error() -> None:
    """Only the fields an option sets become user errors: a caller's bad ``miss_threshold_m`` is a bug."""
    with pytest.raises(ConfigError, match="miss_threshold_m") as exc:
        cosim_config(source=NetworkSource(scenario="roundabout"), miss_threshold_m=0.0)
    assert not isinstance(exc.value, UserError)


def _cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    """``wagdat ARGS...`` in this process: its exit code and its stderr."""
    from wagdat.cli import main

    with pytest.raises(SystemExit) as exc:
        main(list(args))
    return int(exc.value.code or 0), capsys.readouterr().err


# Nothing listens on port 1: a check that let a bad option through would fail on the service instead.
_NO_SERVICE = ("--models", "cvm", "--service-url", "http://127.0.0.1:1", "--no-progress")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--duration", "nan"), "--duration: must be positive and finite, got nan"),
        (("--duration", "inf"), "--duration: must be positive and finite, got inf"),
        (("--warmup", "nan"), "--warmup: must be >= 0 and finite, got nan"),
        (("--period", "inf"), "--period: must be positive and finite, got inf"),
        (("--seed", "-1"), "--seed: must be in 0..2147483647, got -1"),
        (("--seed", "2147483648"), "--seed: must be in 0..2147483647, got 2147483648"),
        (("--seeds", "1,-2"), "--seeds: seeds must be in 0..2147483647, got -2"),
        (("--retries", "-1"), "--retries: must be >= 0, got -1"),
        (("--snapshots", "-1"), "--snapshots: must be >= 0, got -1"),
        (("--timeout", "0"), "--timeout: must be a positive, finite number of seconds, got 0.0"),
        (("--timeout", "-1"), "--timeout: must be a positive, finite number of seconds, got -1.0"),
        (("--timeout", "nan"), "--timeout: must be a positive, finite number of seconds, got nan"),
    ],
)
def test_cosim_options_fail_with_one_line_naming_the_option(
    args: tuple[str, ...], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code, err = _cli(capsys, "cosim", "--scenario", "roundabout", *_NO_SERVICE, "--out", str(out), *args)
    assert code == 2
    assert err.strip().splitlines()[-1].startswith(f"error: {message}")
    assert "Traceback" not in err and not out.exists()


def _routes(path: Path, body: str) -> Path:
    path.write_text(f'<?xml version="1.0"?>\n<routes>{body}</routes>\n')
    return path


def test_cosim_rejects_a_route_file_that_departs_no_vehicle(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Else SUMO simulates an empty network and the run "succeeds" with a table of `-`."""
    from sumo_scenarios.scenarios import get_scenario

    net = get_scenario("roundabout").net_file
    routes = _routes(tmp_path / "empty.rou.xml", '<vType id="car"/><route id="r" edges="x"/>')
    code, err = _cli(capsys, "cosim", "--net-file", str(net), "--route-file", str(routes), *_NO_SERVICE)
    assert code == 2
    assert err.strip().splitlines()[-1] == (
        f"error: --route-file {routes}: departs no vehicle (no <vehicle>, <trip> or <flow>): nothing to predict"
    )
    # one flow is enough to pass (and to reach the service, which is not there)
    _routes(routes, '<vType id="car"/><flow id="f" from="a" to="b" begin="0" end="9" number="1"/>')
    code, err = _cli(capsys, "cosim", "--net-file", str(net), "--route-file", str(routes), *_NO_SERVICE)
    assert code == 2 and "error: --service-url" in err


def test_cosim_blames_a_net_without_edges_not_the_route_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    net = tmp_path / "bare.net.xml"
    net.write_text('<?xml version="1.0"?>\n<net version="1.20"><location netOffset="0.00,0.00"/></net>\n')
    routes = _routes(
        tmp_path / "r.rou.xml", '<route id="r" edges="in_W0 out_E0"/><vehicle id="v" route="r" depart="0"/>'
    )
    code, err = _cli(capsys, "cosim", "--net-file", str(net), "--route-file", str(routes), *_NO_SERVICE)
    last = err.strip().splitlines()[-1]
    assert code == 2 and last.startswith("error: ") and str(net) in last and "no edges" in last
    assert str(routes) not in last


def test_cosim_checks_out_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a_file").write_text("x")
    code, err = _cli(capsys, "cosim", "--scenario", "roundabout", *_NO_SERVICE, "--out", str(tmp_path / "a_file" / "o"))
    assert (
        code == 2
        and err.strip().splitlines()[-1]
        == f"error: --out: {tmp_path / 'a_file'} (above {tmp_path / 'a_file' / 'o'}) exists and is not a folder"
    )
    (tmp_path / "out" / "results.json").mkdir(parents=True)
    code, err = _cli(capsys, "cosim", "--scenario", "roundabout", *_NO_SERVICE, "--out", str(tmp_path / "out"))
    assert code == 2 and "results.json is a folder" in err.strip().splitlines()[-1]


def test_nothing_scored_says_why() -> None:
    def results(seen: int, requested: int, scored: int, **extra) -> dict:
        counts = {"requested": requested, "scored": scored}
        return {"counts": {"vehicles_seen": seen}, "per_model": {"cvm": {"counts": counts}}, **extra}

    assert nothing_scored(results(12, 40, 3)) is None
    assert "no vehicle was on the network" in str(nothing_scored(results(0, 0, 0)))
    assert "none during the predictions" in str(nothing_scored(results(5, 0, 0)))
    assert "40 prediction(s) were requested" in str(nothing_scored(results(5, 40, 0)))
    assert nothing_scored(results(0, 0, 0, interrupted=True)) is None  # Ctrl-C: the run says so itself


def test_the_sample_selection_is_asked_only_of_models_that_offer_it() -> None:
    wagdat = ModelSpec("wagdat", "abc", "vehicle", 0.5, 4, 10, sample_select="kmeans")
    cvm = ModelSpec("cvm", "builtin", "vehicle", 0.5, 4, 10)
    scenes = [{"scene_id": "t=1.0", "agents": []}]
    assert predict_payload(wagdat, 20, 10, 7, scenes, "iid")["sample_select"] == "iid"
    assert "sample_select" not in predict_payload(wagdat, 20, 10, 7, scenes, None)
    assert "sample_select" not in predict_payload(cvm, 20, 10, 7, scenes, "iid")
    base = predict_payload(cvm, 20, 10, 7, scenes, None)
    assert base == {
        "model": "cvm",
        "num_samples": 20,
        "horizon_steps": 10,
        "seed": 7,
        "samples_encoding": "base64",
        "scenes": scenes,
    }
    config = CosimConfig(source=NetworkSource(scenario="roundabout"), sample_select="iid")
    assert (used_selection(config, wagdat), used_selection(config, cvm)) == ("iid", None)
    assert used_selection(CosimConfig(source=NetworkSource(scenario="roundabout")), wagdat) == "kmeans"
    config = CosimConfig(source=NetworkSource(scenario="roundabout"), sample_select="kmedoids")
    assert predict_payload(wagdat, 20, 10, 7, scenes, config.sample_select)["sample_select"] == "kmedoids"
    with pytest.raises(UserError, match="--sample-select: must be one of iid, kmeans, kmedoids, got 'pam'"):
        CosimConfig(source=NetworkSource(scenario="roundabout"), sample_select="pam")


def test_choose_models_falls_back_to_builtins() -> None:
    assert choose_models(["wagdat", "cvm"], ["wagdat", "cvm", "lr"]) == ("wagdat", "cvm")
    # no trained model shipped: the builtins are compared instead
    assert choose_models(["wagdat", "mm-mlp", "cvm"], ["cvm", "cvm-s", "lr"]) == ("cvm", "lr")
    assert choose_models(["wagdat"], ["cvm", "lr"]) == ("cvm", "lr")


# --- buffers ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("preset", "expected", "workers"), [(None, "1", "1"), ("3", "3", "2")])
def test_serve_gives_the_service_one_torch_thread_unless_set(
    preset: str | None, expected: str, workers: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: dict[str, str] = {}

    class Exited:
        returncode = 2

        def __init__(self, cmd: list[str], env: dict[str, str], **kwargs: object) -> None:
            seen.update(env)

        def poll(self) -> int:
            return self.returncode

    if preset is None:
        monkeypatch.delenv("WAGDAT_TORCH_THREADS", raising=False)
    else:
        monkeypatch.setenv("WAGDAT_TORCH_THREADS", preset)
    monkeypatch.setattr("sumo_scenarios.demo.subprocess.Popen", Exited)
    monkeypatch.delenv("WAGDAT_WORKERS", raising=False)
    bad_start = pytest.raises(UserError, match="exited with code 2")
    with bad_start, serve(None, tmp_path / "s.log", port=free_port(), workers=int(workers)):
        pass
    assert (seen["WAGDAT_TORCH_THREADS"], seen["WAGDAT_WORKERS"]) == (expected, workers)
    monkeypatch.setenv("WAGDAT_WORKERS", "4")  # the environment's setting wins
    with pytest.raises(UserError, match="exited with code 2"), serve(None, tmp_path / "s.log", workers=2):
        pass
    assert seen["WAGDAT_WORKERS"] == "4"


@pytest.mark.integration
def test_serve_with_two_workers_answers_and_leaves_no_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two inference processes answer after readiness, in turn; one that is killed fails the request it had
    (503), is replaced, and the service answers on; stopping the service ends its whole process group."""
    started: list[subprocess.Popen] = []
    real_popen = subprocess.Popen

    def recording_popen(*args: object, **kwargs: object) -> subprocess.Popen:
        proc = real_popen(*args, **kwargs)  # type: ignore[call-overload]
        started.append(proc)
        return proc

    monkeypatch.delenv("WAGDAT_WORKERS", raising=False)
    monkeypatch.setattr("sumo_scenarios.demo.subprocess.Popen", recording_popen)
    (tmp_path / "models").mkdir()
    history = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]
    scene = {"scene_id": "s", "agents": [{"agent_id": "a", "kind": "vehicle", "history": history}]}
    request = {"model": "cvm", "num_samples": 2, "scenes": [scene]}
    with serve(tmp_path / "models", tmp_path / "s.log", workers=2) as url, httpx.Client(timeout=30) as client:
        for _ in range(6):  # one keep-alive connection: the passes still go to both processes, in turn
            r = client.post(f"{url}/predict", json=request)
            assert r.status_code == 200, r.text
        metrics = client.get(f"{url}/metrics").text
        for i in (0, 1):
            assert f'wagdat_inference_process_passes_total{{process="{i}"}} 3.0' in metrics, metrics
        (proc,) = started
        before = _inference_processes(proc.pid)
        assert len(before) == 2
        os.kill(before[0], signal.SIGKILL)
        statuses: list[int] = []
        for _ in range(2):  # the next two passes: one goes to each process
            r = client.post(f"{url}/predict", json=request)
            statuses.append(r.status_code)
            if r.status_code == 503:
                assert r.json()["detail"][0]["type"] == "inference_process_died", r.text
        assert sorted(statuses) == [200, 503]
        deadline = time.monotonic() + 60.0
        while len(after := _inference_processes(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(after) == 2 and before[0] not in after
        for _ in range(4):  # answered on, by the other process while the replacement loads
            r = client.post(f"{url}/predict", json=request)
            assert r.status_code == 200, r.text
    assert proc.returncode is not None
    assert _living_in_group(proc.pid) == []  # no inference process outlived the service


def _inference_processes(pgid: int) -> list[int]:
    """The service's inference processes (spawned ``multiprocessing`` children, not the resource tracker)."""
    found = []
    for pid in _living_in_group(pgid):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            found.append(pid)
    return found


def _living_in_group(pgid: int) -> list[int]:
    """Processes of group ``pgid`` that are not zombies (multiprocessing's resource tracker stays one until reaped)."""
    living = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # after "pid (comm)": state, ppid, pgrp, ...
        except (OSError, IndexError):
            continue  # gone meanwhile
        if int(fields[2]) == pgid and fields[0] != "Z":
            living.append(int(stat.parent.name))
    return living


def test_state_ring_gather_rejects_stale_entries() -> None:
    ring = StateRing(capacity=4, slots=2)
    for step in range(1, 7):  # slot 0 written at steps 1..6, slot 1 only at step 6
        ring.write(step, np.array([0]), np.array([[step, 0.0, 0.0, 1.0]]))
    ring.write(6, np.array([1]), np.array([[60.0, 0.0, 0.0, 1.0]]))
    values, valid = ring.gather(np.array([0, 1]), np.array([[3, 4, 5, 6], [3, 4, 5, 6]]))
    # slot 0: a ring of 4 holds steps 3..6
    assert valid[0].tolist() == [True, True, True, True]
    assert values[0, :, 0].tolist() == [3.0, 4.0, 5.0, 6.0]
    assert valid[1].tolist() == [False, False, False, True]
    # step 2 lies in the ring position of step 6: stale, so invalid
    _, valid = ring.gather(np.array([0]), np.array([[2]]))
    assert not valid[0, 0]


def test_vehicle_slots_quarantine_keeps_a_leavers_future() -> None:
    ring = StateRing(capacity=10, slots=1)
    slots = VehicleSlots(ring, quarantine=5)
    s, new = slots.update(1, ["a"])
    assert new == [int(s[0])]
    a = int(s[0])
    ring.write(1, s, np.zeros((1, 4)))
    s, _ = slots.update(2, ["b"])  # "a" left: its slot rests, "b" gets another (the ring grows)
    assert int(s[0]) != a
    s, _ = slots.update(7, ["b", "c"])  # step 2 + 5: a's slot is free again, and cleared for "c"
    assert int(s[1]) == a
    _, valid = ring.gather(np.array([a]), np.array([[1]]))
    assert not valid[0, 0]


# --- scoring ------------------------------------------------------------------------------------------------


def test_score_predictions_hand_values() -> None:
    # Two vehicles, K = 2, T = 2 (dt 1 s); truth moves 1 m along x per step.
    truth = np.array([[[1.0, 0.0], [2.0, 0.0]], [[1.0, 0.0], [2.0, 0.0]]])
    samples = np.zeros((2, 2, 2, 2), dtype=np.float32)
    samples[0, 0] = [[1.0, 0.0], [2.0, 0.0]]  # exact
    samples[0, 1] = [[1.0, 3.0], [2.0, 3.0]]  # 3 m off
    samples[1, 0] = [[1.0, 1.0], [2.0, 4.0]]  # errors 1, 4
    samples[1, 1] = [[1.0, 2.0], [2.0, 2.5]]  # errors 2, 2.5
    mask = np.array([[True, True], [True, False]])  # vehicle 1 left after step 1
    [(full, partial)] = score_predictions(samples, truth, mask, {"1.0": 1, "2.0": 2}, 2.0)
    # at 1 s both are complete: minADE 0 and 1; minFDE 0 and 1
    assert full["1.0"].n == 2 and full["1.0"].min_ade == pytest.approx(1.0)
    assert full["1.0"].min_fde == pytest.approx(1.0) and full["1.0"].misses == 0
    # at 2 s only vehicle 0 is complete (0 m); vehicle 1 is partial, scored on its one step (1 m)
    assert full["2.0"].n == 1 and full["2.0"].min_ade == pytest.approx(0.0)
    assert partial["2.0"].n == 1 and partial["2.0"].min_ade == pytest.approx(1.0)
    assert partial["1.0"].n == 0


def test_score_predictions_groups_and_miss_rate_agree_with_metrics() -> None:
    gen = np.random.default_rng(0)
    n, k, t = 12, 5, 10
    samples = gen.normal(0.0, 3.0, (n, k, t, 2)).astype(np.float32)
    truth = gen.normal(0.0, 1.0, (n, t, 2))
    mask = np.ones((n, t), dtype=bool)
    group = np.array([0, 1] * (n // 2))
    per_group = score_predictions(samples, truth, mask, {"5.0": t}, 2.0, group=group, num_groups=2)
    [(whole, _)] = score_predictions(samples, truth, mask, {"5.0": t}, 2.0)
    assert per_group[0][0]["5.0"].n + per_group[1][0]["5.0"].n == n
    assert per_group[0][0]["5.0"].min_ade + per_group[1][0]["5.0"].min_ade == pytest.approx(whole["5.0"].min_ade)
    ref = miss_rate(
        torch.from_numpy(samples)[None], torch.from_numpy(truth).float()[None], torch.from_numpy(mask)[None], 2.0
    )
    assert whole["5.0"].misses == round(ref.total())


def test_model_scores_merge_and_round_trip() -> None:
    a = ModelScores(full={"1.0": HorizonSums(n=2, min_ade=1.0, min_fde=2.0, fde_of_best=2.0, misses=1)})
    a.count("requested", 3)
    b = ModelScores.from_dict(json.loads(json.dumps(a.to_dict())))
    a.merge(b)
    assert a.full["1.0"].n == 4 and a.full["1.0"].misses == 2 and a.counts["requested"] == 6
    assert a.full["1.0"].means()["min_ade"] == pytest.approx(0.5)


# --- end to end against a real service ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory):
    """A real ``wagdat serve`` on loopback with an empty model folder (builtins only)."""
    root = tmp_path_factory.mktemp("service")
    (root / "models").mkdir()
    with serve(root / "models", root / "service.log") as url:
        yield url


def _config(url: str, **kw) -> CosimConfig:
    defaults = dict(
        source=NetworkSource(scenario="roundabout"),
        service_url=url,
        models=("cvm", "lr"),
        num_samples=5,
        duration_s=40.0,
        warmup_s=15.0,
        snapshots=1,
        progress=False,
        retries=1,
        backoff_s=0.05,
    )
    defaults.update(kw)
    return CosimConfig(**defaults)


@pytest.mark.sumo
@pytest.mark.integration
def test_cosim_end_to_end(service: str, tmp_path: Path) -> None:
    result = run_cosim(_config(service))
    res = write_report(result, tmp_path)
    for name in ("results.json", "table.md", "errors.png", "snapshot_0.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "results.json").read_text())["network"] == "roundabout"
    assert res["models"]["cvm"]["version"] == "builtin" and res["period_s"] == 0.5
    for m in ("cvm", "lr"):
        d = res["per_model"][m]
        c = d["counts"]
        # every sent prediction is accounted for: scored, left right away, or teleported
        assert c["requested"] > 200
        assert c["scored"] + c.get("no_future", 0) + c.get("teleported", 0) == c["requested"]
        assert c["scored"] >= 0.9 * c["requested"]
        assert c.get("missed", 0) == 0
        for h in ("1.0", "2.0", "3.0", "4.0", "5.0"):
            v = d["per_horizon"][h]
            assert v["n"] > 0 and math.isfinite(v["min_ade"]) and math.isfinite(v["min_fde"])
            assert 0.0 <= v["miss_rate"] <= 1.0
            assert v["fde_of_best"] >= v["min_fde"] - 1e-9  # the best final error is at most the ADE-best's
    cvm = res["per_model"]["cvm"]["per_horizon"]
    assert cvm["1.0"]["min_ade"] < cvm["5.0"]["min_ade"]
    assert cvm["1.0"]["min_ade"] < 1.5  # a constant-velocity guess 1 s ahead on a 30 m roundabout
    t = res["timing"]
    assert t["real_time_factor"] > 0 and t["http_s"] > 0 and t["sumo_s"] > 0
    assert "| 1 s |" in format_table(res)


@pytest.mark.sumo
@pytest.mark.integration
@pytest.mark.parametrize("pipeline", [0, 2])
def test_service_disappearing_mid_run_is_counted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, pipeline: int
) -> None:
    port = free_port()
    (tmp_path / "models").mkdir()
    cmd = [sys.executable, "-m", "wagdat.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    cmd += ["--model-dir", str(tmp_path / "models")]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        url = f"http://127.0.0.1:{port}"
        with ServiceClient(url, retries=0) as c:
            deadline = time.monotonic() + 120
            while not c.ready():
                assert time.monotonic() < deadline and proc.poll() is None, "service did not start"
                time.sleep(0.2)
        real_predict = ServiceClient.predict
        calls = {"n": 0}
        lock = threading.Lock()

        def predict_then_kill(self, payload, retries=None):
            with lock:
                calls["n"] += 1
                if calls["n"] == 21:  # 10 periods (2 models, cvm first) started, then the service dies
                    proc.kill()
                    proc.wait(10)
            return real_predict(self, payload, retries)

        monkeypatch.setattr(ServiceClient, "predict", predict_then_kill)
        t0 = time.monotonic()
        result = run_cosim(_config(url, duration_s=30.0, models=("cvm", "lr"), pipeline=pipeline))
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    res = write_report(result, tmp_path / "out")
    cvm, lr = res["per_model"]["cvm"], res["per_model"]["lr"]
    # 60 periods in 30 s; each model's 10 first periods were answered, the other 50 missed, each tried once while
    # the service is down. With requests from 2 worker threads, one call of the period before (the 19th or the
    # 20th) may still be on the wire when the service dies: then its model misses that period too.
    missed = sorted(m["counts"]["missed_periods"] for m in (cvm, lr))
    assert missed == [50, 50] if pipeline == 0 else missed in ([50, 50], [50, 51]), missed
    assert cvm["counts"]["scored"] > 50  # what was scored before the gap is kept
    assert cvm["per_horizon"]["1.0"]["n"] > 0
    gaps = res["service_gaps_s"]["1"]
    if pipeline == 0:
        assert gaps == [[pytest.approx(15.0 + 10 * 0.5), pytest.approx(15.0 + 29.5)]]
    else:  # the gap may start a period early, and answers taken in out of order may split it
        assert min(g[0] for g in gaps) >= 15.0 + 9 * 0.5 - 1e-6 and max(g[1] for g in gaps) == pytest.approx(44.5)
        assert sum(round((g[1] - g[0]) / 0.5) + 1 for g in gaps) >= 50
    assert "Service unavailable" in (tmp_path / "out" / "table.md").read_text()
    assert elapsed < 60  # no retry storm while the service is gone


@pytest.mark.integration
def test_unreachable_service_fails_fast_with_one_line() -> None:
    port = free_port()  # nothing listens there
    proc = subprocess.run(
        [sys.executable, "-m", "wagdat.cli", "cosim", "--scenario", "roundabout", "--models", "cvm"]
        + ["--service-url", f"http://127.0.0.1:{port}", "--no-progress"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("error: --service-url") and "unreachable" in lines[-1]
    assert "Traceback" not in proc.stderr
    # The CLI's wall time is mostly interpreter start and imports (torch, under load: 10-20 s); the check itself:
    t0 = time.monotonic()
    with pytest.raises(UserError, match="unreachable"):
        run_cosim(_config(f"http://127.0.0.1:{port}"))
    assert time.monotonic() - t0 < 5


@pytest.mark.integration
def test_wait_ready_gives_up_with_one_line() -> None:
    port = free_port()  # nothing listens there
    t0 = time.monotonic()
    with pytest.raises(UserError, match=r"--wait-ready: .* not ready within 1 s"):
        run_cosim(_config(f"http://127.0.0.1:{port}", wait_ready_s=1.0))
    assert 1.0 <= time.monotonic() - t0 < 5


@pytest.mark.sumo
@pytest.mark.integration
def test_cosim_started_before_the_service_waits_for_it(tmp_path: Path) -> None:
    """As in docker/compose.yaml where the engine cannot hold the client back: the client comes up first."""
    port = free_port()
    outcome: dict[str, object] = {}

    def client() -> None:
        try:
            url = f"http://127.0.0.1:{port}"
            outcome["result"] = run_cosim(
                _config(url, models=("cvm",), duration_s=10.0, warmup_s=10.0, wait_ready_s=120.0)
            )
        except Exception as exc:  # reported by the assertion below
            outcome["error"] = exc

    thread = threading.Thread(target=client)
    thread.start()
    time.sleep(1.0)  # the client is polling a port where nothing listens yet
    (tmp_path / "models").mkdir()
    with serve(tmp_path / "models", tmp_path / "service.log", port=port):
        thread.join(120)
    assert not thread.is_alive()
    assert "error" not in outcome, outcome.get("error")
    res = write_report(outcome["result"], tmp_path / "out")
    assert res["per_model"]["cvm"]["counts"]["scored"] > 0


@pytest.mark.integration
def test_unknown_model_is_a_user_error(service: str) -> None:
    with pytest.raises(UserError, match="not served.*it serves: .*cvm"):
        run_cosim(_config(service, models=("cvm", "no-such-model")))


@pytest.mark.sumo
@pytest.mark.integration
def test_user_network_from_net_and_route_files(service: str, tmp_path: Path, monkeypatch) -> None:
    from typer.testing import CliRunner

    from sumo_scenarios.demand import write_route_file
    from sumo_scenarios.scenarios import get_scenario
    from wagdat.cli import build_app

    scenario = get_scenario("roundabout")
    net = tmp_path / "my_town.net.xml"
    shutil.copy(scenario.net_file, net)
    routes = write_route_file(scenario.demand, net, 3, 120.0, tmp_path / "my_town.rou.xml")
    sent = []
    real_predict = ServiceClient.predict

    def spy(self, payload, retries=None):
        sent.append(payload)
        return real_predict(self, payload, retries)

    monkeypatch.setattr(ServiceClient, "predict", spy)
    out = tmp_path / "out"
    args = ["cosim", "--net-file", str(net), "--route-file", str(routes), "--service-url", service]
    args += ["--models", "cvm", "-k", "3", "--duration", "20", "--warmup", "15", "--out", str(out), "--no-progress"]
    r = CliRunner().invoke(build_app(), args)
    assert r.exit_code == 0, r.output
    res = json.loads((out / "results.json").read_text())
    assert res["network"] == "my_town" and res["network_known"] is False
    assert res["per_model"]["cvm"]["counts"]["scored"] > 0
    # an unknown network is not sent to the service as if it had a context map for it
    assert sent and all("network" not in scene for p in sent for scene in p["scenes"])
    assert "minADE_3" in r.output


@pytest.mark.sumo
@pytest.mark.integration
def test_a_run_that_scores_nothing_says_so(
    service: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture
) -> None:
    """Its one vehicle departs long after the predictions end: the report is written, with a warning why it is
    empty (not an error: the run did what it was asked, and its counts are the facts a user needs)."""
    from sumo_scenarios.scenarios import get_scenario

    routes = _routes(
        tmp_path / "late.rou.xml", '<flow id="f" begin="900" end="910" number="1" from="in_W" to="out_E"/>'
    )
    out = tmp_path / "out"
    args = ["cosim", "--net-file", str(get_scenario("roundabout").net_file), "--route-file", str(routes)]
    args += ["--service-url", service, "--models", "cvm", "--duration", "5", "--warmup", "5", "--out", str(out)]
    with caplog.at_level("WARNING"):
        code, _ = _cli(capsys, *args, "--no-progress")
    assert code == 0
    assert any(r.getMessage().startswith("nothing was scored: no vehicle was on the network") for r in caplog.records)
    assert "**Nothing was scored**: no vehicle was on the network" in (out / "table.md").read_text()


def test_requests_split_as_the_services_limits_need() -> None:
    spec = ModelSpec(name="m", version="v", kind="vehicle", dt=0.5, history_steps=4, horizon_steps=10)
    assert request_layout(300, 20, 10, spec) == (2, 256)  # 256 agents a scene; no point limit announced
    assert request_layout(0, 20, 10, spec) == (0, 256)
    # 2,000 points a request: at most 10 agents of K = 20 over 10 steps in a scene, and one such scene a request
    capped = replace(spec, max_predicted_points=2000)
    assert request_layout(25, 20, 10, capped) == (3, 1)
    assert request_layout(25, 5, 10, capped) == (1, 1)  # 25 agents x 5 x 10 = 1,250 points: one scene
    assert request_layout(90, 1, 10, replace(capped, max_agents=30)) == (3, 6)  # 30-agent scenes, 300 points each
