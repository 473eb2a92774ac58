"""Build the scenario networks from their plain-XML sources with netconvert.

``netconvert -c networks/<name>/<name>.netccfg`` writes the net with a leading XML comment that records the
date, the SUMO version and the options (with the output path). No netconvert option turns it off
(``--write-metadata`` only turns it into a ``<meta>`` element, still with a date), so the build strips that one
comment: the checked-in ``.net.xml`` is then a pure function of the sources and the netconvert version, and
``check_network`` can compare a fresh build byte for byte.
"""

from __future__ import annotations

import logging
import re
import subprocess
import tempfile
from pathlib import Path

from sumo_scenarios.scenarios import get_scenario
from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes

logger = logging.getLogger(__name__)

# The header netconvert writes right after the XML declaration: "<!-- generated on <date> by Eclipse SUMO ...-->".
_HEADER_COMMENT = re.compile(rb"\A(<\?xml[^>]*\?>\s*)<!-- generated on .*?-->\s*", re.DOTALL)


def netconvert_binary() -> str:
    """Path of the netconvert executable (``$SUMO_HOME/bin`` or the eclipse-sumo wheel, via sumolib)."""
    import sumolib

    binary = sumolib.checkBinary("netconvert")
    if not Path(binary).exists():
        raise UserError(f"netconvert not found ({binary}); install eclipse-sumo or set SUMO_HOME")
    return binary


def strip_header(xml: bytes) -> bytes:
    """``xml`` without netconvert's leading "generated on" comment (unchanged if there is none)."""
    return _HEADER_COMMENT.sub(rb"\1", xml, count=1)


def netconvert_bytes(netccfg: Path, name: str) -> bytes:
    """Run netconvert on ``netccfg`` in a temporary folder; the built net's bytes, header stripped."""
    if not netccfg.exists():
        raise UserError(f"{netccfg}: netconvert configuration missing")
    with tempfile.TemporaryDirectory(prefix=f"wagdat-net-{name}-") as tmp:
        out_file = Path(tmp) / f"{name}.net.xml"
        cmd = [netconvert_binary(), "-c", netccfg.name, "-o", str(out_file), "--no-warnings"]
        # run in the network folder: the .netccfg names its inputs relative to itself
        proc = subprocess.run(cmd, cwd=netccfg.parent, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            msg = (proc.stderr or proc.stdout).strip().splitlines()
            raise UserError(f"{netccfg}: netconvert failed: {' | '.join(msg[-5:])}")
        return strip_header(out_file.read_bytes())


def build_network_bytes(name: str) -> bytes:
    """Build the network ``name`` in a temporary folder and return the net file's bytes (header stripped)."""
    return netconvert_bytes(get_scenario(name).netccfg, name)


def build_network(name: str) -> Path:
    """Rebuild ``networks/<name>/<name>.net.xml`` from its sources (atomically) and return its path."""
    scenario = get_scenario(name)
    data = build_network_bytes(name)
    atomic_write_bytes(scenario.net_file, data)
    logger.info("built %s (%d bytes)", scenario.net_file, len(data))
    return scenario.net_file


def check_network(name: str) -> bool:
    """Whether the checked-in net of ``name`` equals a fresh build (ignoring netconvert's header comment)."""
    scenario = get_scenario(name)
    if not scenario.net_file.exists():
        return False
    return strip_header(scenario.net_file.read_bytes()) == build_network_bytes(name)
