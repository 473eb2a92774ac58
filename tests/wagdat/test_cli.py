"""The ``wagdat`` command line: every command registered, and its start-up light."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import sys
from wagdat.cli import build_app
app = build_app()
names = sorted(c.name for c in app.registered_commands) + sorted(g.name for g in app.registered_groups)
heavy = sorted(m for m in ("torch", "httpx", "orjson", "libsumo", "fastapi") if m in sys.modules)
print("names=" + ",".join(names)); print("heavy=" + ",".join(heavy))
"""


def test_building_the_cli_imports_no_heavy_package() -> None:
    # `wagdat --help` (and any command before it runs) takes 0.3 s instead of 1.9 s when registering the commands
    # imports neither torch (wagdat.data's names load on first use) nor the co-simulation's client (httpx, orjson).
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120, check=True)
    out = dict(line.split("=", 1) for line in done.stdout.splitlines())
    names, heavy = out["names"], out["heavy"]
    assert set(names.split(",")) >= {"train", "evaluate", "serve", "cosim", "demo", "data", "scenarios", "checkpoint"}
    assert heavy == "", f"imported while building the CLI: {heavy}"


def test_python_m_wagdat_train_names_itself_in_its_usage() -> None:
    # What torchrun starts: `python -m wagdat.train OPTIONS` is the train command alone, and its help says so.
    done = subprocess.run(
        [sys.executable, "-m", "wagdat.train", "--help"], capture_output=True, text=True, timeout=120, check=True
    )
    assert "Usage: python -m wagdat.train [OPTIONS]" in done.stdout
    assert "--dataset" in done.stdout
