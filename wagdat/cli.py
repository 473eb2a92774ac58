"""The ``wagdat`` command line: one program, sub-commands registered by the packages that own them.

Each package keeps its commands next to its code in a ``commands`` module with a
``register(app, groups)`` function; this module only builds the groups and wires them, so that adding a
command never means editing a central list of options. ``main`` prints a ``UserError``, or an ``OSError`` on a
path (a read-only folder, a file where a folder goes), as one ``error:`` line and exits 2.
"""

from __future__ import annotations

import importlib
import logging
import sys

import typer

from wagdat.errors import UserError

COMMAND_MODULES = (
    "sumo_scenarios.commands",  # scenarios build, data sumo, cosim, demo
    "wagdat.data.commands",  # data eth-ucy, data maps, data plot
    "wagdat.commands",  # train, evaluate
    "service.commands",  # serve
    "sumo_scenarios.cosim_commands",  # cosim, demo
)

GROUPS = {
    "scenarios": "SUMO networks: build them from their plain-XML sources.",
    "data": "Datasets: record SUMO traffic, convert ETH/UCY, build context maps.",
}


def build_app() -> typer.Typer:
    app = typer.Typer(
        name="wagdat",
        help="Social-WaGDAT trajectory prediction: data, training, evaluation, service and co-simulation.",
        no_args_is_help=True,
        pretty_exceptions_enable=False,
        add_completion=False,
    )
    groups: dict[str, typer.Typer] = {}
    for name, help_text in GROUPS.items():
        groups[name] = typer.Typer(help=help_text, no_args_is_help=True)
        app.add_typer(groups[name], name=name)
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(app, groups)
    return app


def main(argv: list[str] | None = None, command: str | None = None, prog_name: str | None = None) -> None:
    """Run the CLI on ``argv`` (default ``sys.argv[1:]``); with ``command``, that sub-command alone, its usage line
    naming ``prog_name`` (``python -m wagdat.train``, which ``torchrun`` starts)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    app = build_app()
    try:
        if command is None:
            app(args=argv, standalone_mode=True)
        else:
            group = typer.main.get_command(app)
            group.commands[command].main(args=argv, prog_name=prog_name, standalone_mode=True)  # type: ignore[attr-defined]
    except UserError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except OSError as exc:  # a path the system refused (read-only, a file where a folder goes...): name it
        if exc.filename is None:
            raise
        where = exc.filename if exc.filename2 is None else exc.filename2  # a rename's destination, not its temp file
        reason = exc.strerror or str(exc)
        if isinstance(exc, FileExistsError | NotADirectoryError):  # what mkdir says when a file is in the way
            reason += " (a file stands where a folder is needed)"
        typer.echo(f"error: {where}: {reason}", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
