"""``wagdat serve``: the prediction service under uvicorn (registered by ``wagdat.cli``)."""

from __future__ import annotations

import logging
import os
import signal
import sys
from pathlib import Path
from types import FrameType

import typer

from wagdat.errors import UserError

logger = logging.getLogger(__name__)


class _HideStartupTraceback(logging.Filter):
    """uvicorn logs the lifespan's traceback on a failed start-up; the one-line reason is printed instead."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "ServiceStartupError" not in record.getMessage()


def _exit_zero(signum: int, frame: FrameType | None) -> None:
    # uvicorn re-raises the SIGTERM it caught once it has drained; a drained stop is a clean exit.
    sys.exit(0)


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
    from pydantic import ValidationError

    from service.main import create_app
    from service.settings import Settings

    # Options become WAGDAT_* variables so that every worker process reads the same settings.
    options = (("HOST", host), ("PORT", port), ("MODEL_DIR", model_dir), ("MODELS", models), ("WORKERS", workers))
    for name, value in options:
        if value is not None:
            os.environ[f"WAGDAT_{name}"] = str(value)
    try:
        settings = Settings()
    except ValidationError as exc:
        problems = "; ".join(f"WAGDAT_{'_'.join(map(str, e['loc'])).upper()}: {e['msg']}" for e in exc.errors())
        raise UserError(f"invalid settings: {problems}") from None
    if settings.model_dir is not None and not settings.model_dir.is_dir():
        raise UserError(f"--model-dir / WAGDAT_MODEL_DIR {settings.model_dir}: not a directory")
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
