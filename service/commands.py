"""CLI commands of `service` (registered by ``wagdat.cli``)."""

from __future__ import annotations

import typer


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Placeholder until this package's commands land."""
