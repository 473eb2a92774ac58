"""``models/train_shipped.sh``, the recipe of the shipped vehicle models, is a consistent chain of real commands.

The recipe itself takes many hours; here its ``--dry-run`` listing is checked: every config exists and loads,
every command parses with the real CLI, every checkpoint a step reads is written by an earlier step, and the
last steps write the two files the README says to copy into ``models/``.
"""

from __future__ import annotations

import os
import shlex
import subprocess
from pathlib import Path

import pytest
import typer.main

from wagdat.cli import build_app
from wagdat.train import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "models" / "train_shipped.sh"


def _script(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", str(SCRIPT), *args], capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=60
    )


@pytest.fixture(scope="module")
def commands() -> list[list[str]]:
    done = _script("--dry-run", env={"WAGDAT_RUNS": "out"})
    assert done.returncode == 0, done.stderr
    return [shlex.split(line[2:]) for line in done.stdout.splitlines() if line.startswith("+ ")]


def _option(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


def test_every_step_reads_what_an_earlier_step_wrote(commands: list[list[str]]) -> None:
    written: set[str] = set()
    trained = 0
    for argv in commands:
        if argv[:2] == ["wagdat", "train"]:
            config = _option(argv, "--config")
            assert config is not None and (ROOT / config).is_file(), argv
            settings = TrainConfig.from_toml(ROOT / config).train  # loads and validates, extends included
            assert _option(argv, "--dataset") == "data/sumo"
            init = _option(argv, "--init-from")
            assert init is None or init in written, f"{init} is read before any step writes it"
            out = _option(argv, "--out")
            assert out is not None and out.startswith("out/")
            written.add(f"{out}/best.pt")
            if settings.keep_epochs:  # every epoch's weights as epoch_NNN.pt
                epochs = int(_option(argv, "--epochs") or settings.epochs)
                written.update(f"{out}/epoch_{n:03d}.pt" for n in range(1, epochs + 1))
            trained += 1
        elif argv[:2] == ["wagdat", "checkpoint"]:
            out = _option(argv, "--out")
            sources = [a for a in argv[3:] if a.endswith(".pt") and a != out]
            assert sources and all(s in written for s in sources), argv
            written.add(str(out))
        elif argv[0] == "cp" and len(argv) == 3:  # the last run's best.pt as the end product
            assert argv[1] in written, argv
            written.add(argv[2])
        else:
            raise AssertionError(f"a step the recipe does not know: {argv}")
    assert trained == 64
    assert {"out/wagdat_shipped.pt", "out/mm_mlp/best.pt"} <= written


def test_every_command_parses_with_the_real_cli(commands: list[list[str]]) -> None:
    group = typer.main.get_command(build_app())
    for argv in commands:
        if argv[0] != "wagdat":
            continue
        ctx = group.make_context("wagdat", argv[1:], resilient_parsing=True)
        name, command, rest = group.resolve_command(ctx, argv[1:])
        assert command is not None, argv
        while isinstance(command, typer.core.TyperGroup):  # wagdat checkpoint sampling ...
            sub = command.make_context(name, rest, parent=ctx, resilient_parsing=True)
            name, command, rest = command.resolve_command(sub, rest)
        command.make_context(name, rest)  # a bad option or value raises click.UsageError


def test_a_missing_dataset_and_an_unknown_option_are_clear_errors(tmp_path: Path) -> None:
    done = _script(env={"WAGDAT_DATA": str(tmp_path / "nothing"), "WAGDAT_RUNS": str(tmp_path / "runs")})
    assert done.returncode == 2 and "no dataset at" in done.stderr and "wagdat data sumo" in done.stderr
    assert not (tmp_path / "runs").exists()
    done = _script("--fast")
    assert done.returncode == 2 and "unknown option --fast" in done.stderr
