"""The container files against the code they run: CI has no container engine, so what can be checked without one is
checked here (the image itself: ``benchmarks/docker_check.py``, README "In a container").

- every ``wagdat`` command in ``docker/compose.yaml`` and the Dockerfile's ``CMD`` parses with the CLI as it is now
  (an option renamed in the code would otherwise break the compose run only);
- the Dockerfile copies only what exists and what its ignore file lets into the build context;
- the co-simulation's report goes to a named volume on the folder the image makes for it;
- ``docker/offline_base.sh`` is valid bash.
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
from pathlib import Path
from typing import Any

import pytest
import typer.main
import yaml

from wagdat.cli import build_app

DOCKER = Path(__file__).resolve().parents[1] / "docker"
REPO = DOCKER.parent


def parse(argv: list[str]) -> Any:
    """The context of the (sub)command that ``wagdat ARGV`` runs, parsed but not run; raises on a bad option."""
    cmd: Any = typer.main.get_command(build_app())
    ctx, name, args = None, "wagdat", list(argv)
    while True:
        ctx = cmd.make_context(name, args, parent=ctx)
        if not hasattr(cmd, "resolve_command"):  # a command, not a group
            return ctx
        # A group keeps the subcommand's name in _protected_args (click's public protected_args is deprecated since
        # 8.2 and warns); resolve_command is what click's own Group.invoke calls.
        name, cmd, args = cmd.resolve_command(ctx, [*ctx._protected_args, *ctx.args])


def dockerfile() -> list[str]:
    """The Dockerfile's instructions, continuation lines joined, comments dropped."""
    text = re.sub(r"\\\n", " ", (DOCKER / "Dockerfile").read_text())
    return [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


@pytest.fixture(scope="module")
def compose() -> dict[str, Any]:
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())


def test_compose_commands_parse(compose: dict[str, Any]) -> None:
    commands = {name: svc["command"] for name, svc in compose["services"].items()}
    assert set(commands) == {"service", "cosim"}
    for name, command in commands.items():
        assert command[0] == "wagdat", name
        parse(command[1:])
    cosim = parse(commands["cosim"][1:])
    assert cosim.params["wait_ready"] > 0  # an engine that ignores the health condition starts it at once
    assert cosim.params["service_url"] == "http://service:8000"


def test_the_parser_refuses_an_unknown_option() -> None:
    with pytest.raises(Exception, match="No such option"):
        parse(["cosim", "--no-such-option", "1"])


def test_dockerfile_cmd_parses() -> None:
    cmd = [line for line in dockerfile() if line.startswith("CMD ")]
    assert len(cmd) == 1
    argv = json.loads(cmd[0][len("CMD ") :])
    assert argv[0] == "wagdat"
    parse(argv[1:])


def test_dockerfile_copies_what_exists_and_the_context_holds() -> None:
    allowed = {
        line[1:].rstrip("/")
        for line in (DOCKER / "Dockerfile.dockerignore").read_text().splitlines()
        if line.startswith("!")
    }
    copies = [shlex.split(line)[1:-1] for line in dockerfile() if line.startswith("COPY ")]
    sources = [s for srcs in copies for s in srcs]
    assert "models" in sources and "wagdat" in sources
    for source in sources:
        assert (REPO / source).exists(), source
        assert source in allowed, f"{source} is copied but docker/Dockerfile.dockerignore keeps it out of the context"


def test_cosim_report_goes_to_a_named_volume_the_image_makes(compose: dict[str, Any]) -> None:
    volumes = compose["services"]["cosim"]["volumes"]
    assert volumes == ["cosim-out:/out"]  # a host folder would be created root's, unwritable by the image's user
    assert "cosim-out" in compose["volumes"]
    assert Path(parse(compose["services"]["cosim"]["command"][1:]).params["out"]) == Path("/out")
    assert any(
        line.startswith("RUN useradd") and "install -d -o wagdat" in line and "/out" in line for line in dockerfile()
    )


def test_offline_base_script_is_valid_bash() -> None:
    """``docker/offline_base.sh`` needs root, debootstrap and an engine to run; its syntax at least is checked."""
    r = subprocess.run(["bash", "-n", str(DOCKER / "offline_base.sh")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
