"""``wagdat serve``: the prediction service under uvicorn (registered by ``wagdat.cli``)."""

from __future__ import annotations

import errno
import logging
import os
import signal
import socket
import sys
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

import typer

from wagdat.errors import UserError

if TYPE_CHECKING:
    from service.settings import Settings

logger = logging.getLogger(__name__)


class _HideStartupTraceback(logging.Filter):
    """uvicorn logs the lifespan's traceback on a failed start-up; the one-line reason is printed instead."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "ServiceStartupError" not in record.getMessage()


def _exit_zero(signum: int, frame: FrameType | None) -> None:
    # uvicorn re-raises the SIGTERM it caught once it has drained; a drained stop is a clean exit.
    sys.exit(0)


def _source(field: str, options: dict[str, object]) -> str:
    """Where a setting came from: its option (``--port``) when given, else its variable (``WAGDAT_PORT``)."""
    return f"--{field.replace('_', '-')}" if field in options else f"WAGDAT_{field.upper()}"


def _settings(options: dict[str, object]) -> Settings:
    """The service's ``Settings``: ``options`` (given on the command line) over the ``WAGDAT_*`` environment.

    Checked before anything starts; then the options become ``WAGDAT_*`` variables, so that every worker process
    reads the same settings.

    Raises:
        UserError: naming the option, or the variable, of each setting that is wrong, or of the host and port
            when they cannot be listened on (``_check_bindable``).
    """
    from pydantic import ValidationError

    from service.settings import Settings

    try:
        settings = Settings(**options)  # type: ignore[arg-type]  # init arguments override the environment
    except ValidationError as exc:
        problems = []
        for e in exc.errors():
            field = "_".join(map(str, e["loc"]))
            where = _source(field, options) if field else "settings"
            problems.append(f"{where}: {e['msg']} (got {e['input']!r})" if field else f"{where}: {e['msg']}")
        raise UserError("; ".join(problems)) from None
    if settings.model_dir is not None and not settings.model_dir.is_dir():
        raise UserError(f"{_source('model_dir', options)} {settings.model_dir}: not a directory")
    _check_bindable(settings.host, settings.port, options)
    for name, value in options.items():
        os.environ[f"WAGDAT_{name.upper()}"] = str(value)
    return settings


def _check_bindable(host: str, port: int, options: dict[str, object]) -> None:
    """Resolve ``host`` and bind ``host:port`` once, then let it go, so that a name that does not resolve (which
    uvicorn would only report as "[Errno -2] Name or service not known"), a port in use or an address not of this
    machine is one line naming the option, not uvicorn's log and "the service did not start". A race with another
    process that takes the port in between is still uvicorn's to report."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except (OSError, UnicodeError):  # socket.gaierror is an OSError; IDNA rejects some names (empty labels)
        raise UserError(f"{_source('host', options)} {host}: not an address or a resolvable name") from None
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn does: a socket in TIME_WAIT is free
        try:
            probe.bind(address)
        except OSError as exc:
            where = f"{_source('host', options)} {host} {_source('port', options)} {port}"
            if exc.errno == errno.EADDRINUSE:
                raise UserError(f"{where}: address already in use (another process listens there)") from None
            if exc.errno == errno.EACCES:
                raise UserError(f"{where}: permission denied (ports below 1024 need privileges)") from None
            raise UserError(f"{where}: cannot listen there ({exc.strerror})") from None


def serve(
    host: str | None = typer.Option(None, help="interface to listen on (WAGDAT_HOST, default 127.0.0.1)"),
    port: int | None = typer.Option(None, help="TCP port (WAGDAT_PORT, default 8000; 0: any free port)"),
    model_dir: Path | None = typer.Option(None, help="folder of *.pt checkpoints (WAGDAT_MODEL_DIR)"),
    models: str | None = typer.Option(
        None,
        help="comma-separated checkpoint names to serve, e.g. wagdat,mm-mlp (WAGDAT_MODELS; default: every *.pt of "
        "the folder; the builtin baselines are always served)",
    ),
    workers: int | None = typer.Option(
        None, help="inference processes, each running forward passes for every connection (WAGDAT_WORKERS, default 1)"
    ),
    log_level: str = typer.Option("info", help="uvicorn log level"),
) -> None:
    """Serve the predictors over HTTP until SIGTERM or Ctrl-C (readiness on /readyz)."""
    import uvicorn
    from uvicorn.config import LOG_LEVELS

    if log_level.lower() not in LOG_LEVELS:
        raise UserError(f"--log-level: unknown level {log_level!r} (expected one of: {', '.join(LOG_LEVELS)})")
    given = {"host": host, "port": port, "model_dir": model_dir, "models": models, "workers": workers}
    settings = _settings({name: value for name, value in given.items() if value is not None})

    from service.main import create_app  # torch and the models' code: once the options are known to be good

    logging.getLogger("uvicorn.error").addFilter(_HideStartupTraceback())
    common = {
        "host": settings.host,
        "port": settings.port,
        "log_level": log_level,
        "timeout_graceful_shutdown": settings.graceful_timeout_s,
        "timeout_keep_alive": settings.keep_alive_s,
        "lifespan": "on",
    }
    # One HTTP process; with --workers > 1 it runs the forward passes in that many inference processes.
    app = create_app(settings)
    server = uvicorn.Server(uvicorn.Config(app, **common))  # type: ignore[arg-type]
    signal.signal(signal.SIGTERM, _exit_zero)
    try:
        server.run()
    except SystemExit as exc:
        if not server.started:
            reason = app.state.service.startup_error or "see the log above"
            raise UserError(f"the service did not start: {reason}") from None
        raise typer.Exit(0 if exc.code in (None, 0) else 1) from None
    if not server.started:
        raise UserError(f"the service did not start: {app.state.service.startup_error or 'see the log above'}")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    app.command("serve")(serve)
