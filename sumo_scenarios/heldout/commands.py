"""CLI command ``wagdat scenarios heldout`` (registered by ``sumo_scenarios.commands``)."""

from __future__ import annotations

from pathlib import Path

import typer

from wagdat.errors import UserError


def scenarios_heldout(
    out: Path | None = typer.Option(None, "--out", help="Folder for NAME.net.xml, NAME.rou.xml and NAME.sumocfg."),
    name: str = typer.Option("town", "--name", help="The held-out network (town)."),
    seed: int = typer.Option(201, "--seed", help="Seed of the routes (departure times, vehicle types) and of SUMO."),
    minutes: float = typer.Option(
        12.0,
        "--minutes",
        help="Simulated minutes of departures, at most 1440: cover warm-up + recording (10 min + 90 s: 11.5).",
    ),
    scale: float = typer.Option(1.0, "--scale", help="Multiplies every flow's rate (> 0)."),
    check: bool = typer.Option(
        False, "--check", help="Only compare the checked-in net with a fresh netconvert build; exit 1 on a diff."
    ),
    rebuild_net: bool = typer.Option(
        False, "--rebuild-net", help="Only rebuild the checked-in net from its plain-XML sources."
    ),
) -> None:
    """Write a held-out network (never used in training) with seeded routes, for `data sumo --net-file` or cosim."""
    from sumo_scenarios.heldout.network import build_heldout, check_heldout, get_heldout, write_heldout

    get_heldout(name)
    if check and rebuild_net:
        raise UserError("--check and --rebuild-net exclude each other")
    if check:
        ok = check_heldout(name)
        typer.echo(f"{name}: {'up to date' if ok else 'DIFFERS from a fresh build'}")
        if not ok:
            raise typer.Exit(1)
        return
    if rebuild_net:
        typer.echo(f"{name}: wrote {build_heldout(name)}")
        return
    if out is None:
        raise UserError("--out: a folder is needed (or --check / --rebuild-net)")
    paths = write_heldout(out, name=name, seed=seed, minutes=minutes, scale=scale)
    n_vehicles = paths["route"].read_text().count("<vehicle ")
    typer.echo(f"{name}: {n_vehicles} vehicles departing over {minutes:g} min (seed {seed})")
    for what, path in paths.items():
        typer.echo(f"  {what}: {path}")
    typer.echo(f"run it: wagdat cosim --net-file {paths['net']} --route-file {paths['route']}")
