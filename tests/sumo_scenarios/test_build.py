"""The checked-in networks equal a fresh netconvert build, and every net + generated routes load without errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from sumo_scenarios.build import build_network_bytes, check_network, strip_header
from sumo_scenarios.demand import write_route_file
from sumo_scenarios.scenarios import SCENARIOS, get_scenario

pytestmark = pytest.mark.sumo


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_checked_in_net_equals_fresh_build(name: str) -> None:
    checked_in = get_scenario(name).net_file.read_bytes()
    assert b"generated on" not in checked_in[:300]  # stored without netconvert's dated header
    assert build_network_bytes(name) == checked_in
    assert check_network(name)


def test_strip_header() -> None:
    xml = (
        b'<?xml version="1.0" encoding="UTF-8"?>\n\n<!-- generated on 2026-01-01 by netconvert\n<cfg/>\n-->\n\n<net/>\n'
    )
    assert strip_header(xml) == b'<?xml version="1.0" encoding="UTF-8"?>\n\n<net/>\n'
    assert strip_header(b"<?xml version='1.0'?>\n<net/>") == b"<?xml version='1.0'?>\n<net/>"


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_net_and_routes_load_without_errors(name: str, tmp_path: Path) -> None:
    """The sumo binary loads the net and a generated route file and simulates 5 minutes: no error, no teleport."""
    import subprocess

    import sumolib

    sc = get_scenario(name)
    routes = write_route_file(sc.demand, sc.net_file, 7, 300.0, tmp_path / f"{name}.rou.xml")
    log = tmp_path / "log.txt"
    proc = subprocess.run(
        [
            sumolib.checkBinary("sumo"),
            "-n", str(sc.net_file), "-r", str(routes), "--end", "300", "--step-length", "0.1",
            "--xml-validation", "always", "--log", str(log), "--no-step-log", "--duration-log.statistics",
        ],
        capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip
    text = log.read_text()
    assert proc.returncode == 0, proc.stderr
    assert "Error" not in text, text
    assert "Teleport" not in text, text
    assert "Inserted:" in text
