"""CLI commands of the model package: train, evaluate (registered by ``wagdat.cli``)."""

from __future__ import annotations

import typer


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Nothing yet: train and evaluate land with the model issue."""
