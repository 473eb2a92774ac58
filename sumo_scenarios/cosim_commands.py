"""CLI commands of the co-simulation: ``wagdat cosim`` and ``wagdat demo`` (registered by ``wagdat.cli``)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from wagdat.errors import UserError

if TYPE_CHECKING:
    from sumo_scenarios.cosim import CosimConfig

log = logging.getLogger(__name__)

# The options of `cosim` and `demo` that set a CosimConfig field whose check raises a ConfigError (a ValueError
# naming the field); the fields that name their option themselves (UserError) are not listed.
OPTION_OF_FIELD = {
    "seed": "--seed",
    "snapshots": "--snapshots",
    "retries": "--retries",
    "read_timeout_s": "--timeout",
}


def names(text: str, option: str, what: str) -> tuple[str, ...]:
    """``option``'s comma-separated ``what`` names; a ``UserError`` naming the option when there are none."""
    found = tuple(m.strip() for m in text.split(",") if m.strip())
    if not found:
        raise UserError(f"{option}: expected comma-separated {what} names, got {text!r}")
    return found


def cosim_config(**fields: Any) -> CosimConfig:
    """``CosimConfig(**fields)`` built from the command's options: an out-of-range setting is a ``UserError`` that
    names the option (``--timeout``), not the field (``read_timeout_s``).

    Only the construction is guarded: a ``ValueError`` later in the run is a bug, and keeps its traceback.
    """
    from sumo_scenarios.cosim import ConfigError, CosimConfig

    try:
        return CosimConfig(**fields)
    except ConfigError as exc:
        option = OPTION_OF_FIELD.get(exc.field)
        if option is None:  # a field no option sets: the caller's mistake, not the user's
            raise
        raise UserError(f"{option}: {exc.problem}") from None


def cosim(
    scenario: str | None = typer.Option(None, "--scenario", help="one of ours: roundabout, intersection, highway_ramp"),
    sumocfg: Path | None = typer.Option(None, "--sumocfg", help="a user SUMO configuration instead of a scenario"),
    net_file: Path | None = typer.Option(None, "--net-file", help="a user network (with --route-file)"),
    route_file: Path | None = typer.Option(None, "--route-file", help="the routes of --net-file"),
    service_url: str = typer.Option("http://127.0.0.1:8000", "--service-url", help="the prediction service"),
    models: str = typer.Option("wagdat,cvm", "--models", help="comma-separated models, compared on the same states"),
    num_samples: int = typer.Option(20, "-k", "--num-samples", help="K hypotheses per vehicle"),
    duration: float = typer.Option(120.0, "--duration", help="simulated seconds with predictions (after warm-up)"),
    warmup: float = typer.Option(30.0, "--warmup", help="simulated seconds before the first prediction"),
    seed: int = typer.Option(
        101, "--seed", help="the (first) SUMO seed (the shipped models were trained on seeds 1-4)"
    ),
    seeds: str | None = typer.Option(None, "--seeds", help="how many seeds from --seed (3) or a list (1,5,9)"),
    jobs: int = typer.Option(1, "--jobs", help="seeds simulated in parallel processes"),
    period: float | None = typer.Option(None, "--period", help="seconds between predictions (default: model dt)"),
    step_length: float = typer.Option(0.1, "--step-length", help="SUMO step length, seconds"),
    snapshots: int = typer.Option(3, "--snapshots", help="snapshot plots of predictions on the network"),
    retries: int = typer.Option(2, "--retries", help="retries of a failed request before the period is missed"),
    timeout: float = typer.Option(30.0, "--timeout", help="read timeout of a request, seconds"),
    api_token: str | None = typer.Option(None, "--api-token", envvar="WAGDAT_API_TOKEN", help="bearer token"),
    wait_ready: float = typer.Option(
        0.0, "--wait-ready", help="seconds to wait for the service's /readyz to turn 200 (0: fail at once)"
    ),
    pipeline: int = typer.Option(
        3, "--pipeline", help="requests on the wire at once while SUMO simulates on (0: send and wait)"
    ),
    sample_select: str | None = typer.Option(
        None,
        "--sample-select",
        help="iid, kmeans or kmedoids, for the models that offer the choice (default: each model's own; iid is faster)",
    ),
    out: Path = typer.Option(Path("runs/cosim"), "--out", help="output folder"),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="show a progress bar"),
) -> None:
    """Run SUMO in lock-step with the prediction service and score its predictions against the real future.

    Writes results.json, table.md (minADE/minFDE per horizon and model), errors.png and snapshot PNGs to --out.
    """
    # Imported here, as in the other command modules: every command would otherwise pay for torch, httpx and orjson
    # at start-up (1.3 s of `wagdat --help`), and need them installed.
    from sumo_scenarios.cosim import HORIZONS_S, NetworkSource, parse_seeds, run_cosim
    from sumo_scenarios.cosim_report import check_report_folder, nothing_scored, write_report

    logging.getLogger("httpx").setLevel(logging.WARNING)  # one INFO line per request otherwise
    # Every option is checked here, before the service is contacted and SUMO started.
    if scenario is not None:
        from sumo_scenarios.scenarios import get_scenario

        get_scenario(scenario)
    config = cosim_config(
        source=NetworkSource(scenario=scenario, sumocfg=sumocfg, net_file=net_file, route_file=route_file),
        service_url=service_url,
        models=names(models, "--models", "model"),
        num_samples=num_samples,
        duration_s=duration,
        warmup_s=warmup,
        seed=seed,
        period_s=period,
        step_length_s=step_length,
        horizons_s=HORIZONS_S,
        snapshots=snapshots,
        retries=retries,
        read_timeout_s=timeout,
        api_token=api_token,
        wait_ready_s=wait_ready,
        pipeline=pipeline,
        sample_select=sample_select,
        progress=progress,
    )
    run_seeds = parse_seeds(seeds, seed)
    check_report_folder(out)  # creates nothing: a run that fails leaves no folder behind
    # run_cosim checks --jobs and the user's network files before it contacts the service.
    result = run_cosim(config, run_seeds, jobs)
    results = write_report(result, out)
    typer.echo((out / "table.md").read_text())
    typer.echo(f"wrote {out}/results.json, table.md and plots")
    empty = nothing_scored(results)
    if empty:
        log.warning("%s: see the counts in %s/table.md", empty, out)
    if results["errors"]:
        raise UserError(f"seed(s) {', '.join(results['errors'])} failed: see {out}/results.json")
    if result.interrupted:
        raise typer.Exit(130)


def demo(
    out: Path = typer.Option(Path("runs/demo"), "--out", help="output folder"),
    scenarios: str = typer.Option("roundabout,intersection", "--scenarios", help="comma-separated scenarios"),
    models: str = typer.Option("wagdat,mm-mlp,cvm", "--models", help="models wanted (the served ones are used)"),
    duration: float = typer.Option(90.0, "--duration", help="simulated seconds with predictions per scenario"),
    warmup: float = typer.Option(30.0, "--warmup", help="simulated seconds before the first prediction"),
    num_samples: int = typer.Option(20, "-k", "--num-samples", help="K hypotheses per vehicle"),
    seed: int = typer.Option(101, "--seed", help="SUMO seed (the shipped models were trained on seeds 1-4)"),
    period: float = typer.Option(1.0, "--period", help="seconds between predictions"),
    model_dir: Path | None = typer.Option(None, "--model-dir", help="checkpoints to serve (default: models/)"),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="show progress bars"),
) -> None:
    """Start the service, co-simulate the roundabout and the intersection, print and write the comparison."""
    from sumo_scenarios.demo import run_demo

    logging.getLogger("httpx").setLevel(logging.WARNING)
    _, summary = run_demo(
        out=out,
        scenarios=names(scenarios, "--scenarios", "scenario"),
        models=names(models, "--models", "model"),
        duration_s=duration,
        warmup_s=warmup,
        num_samples=num_samples,
        seed=seed,
        model_dir=model_dir,
        progress=progress,
        period_s=period,
    )
    typer.echo(summary)
    typer.echo(f"reports in {out}/")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``wagdat cosim`` and ``wagdat demo`` to the root app."""
    app.command("cosim")(cosim)
    app.command("demo")(demo)
