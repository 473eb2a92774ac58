"""CLI commands of `sumo_scenarios` (registered by ``wagdat.cli``).

``scenarios build``: rebuild (or ``--check``) the networks with netconvert; ``scenarios heldout``: write the held-out
network (``sumo_scenarios.heldout``); ``data sumo``: record scenarios (or a ``--net-file`` + ``--route-file``) x seeds
in parallel processes and build the dataset; ``data plot``: one PNG per network of a dataset folder.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import math
import multiprocessing
from pathlib import Path

import typer

from wagdat.data.commands import HISTORY_STEPS_HELP, window_spec
from wagdat.errors import UserError

logger = logging.getLogger(__name__)


def scenarios_build(
    name: str = typer.Option("all", "--name", help="Network to build: roundabout, intersection, highway_ramp or all."),
    check: bool = typer.Option(
        False, "--check", help="Build into a temporary folder and compare with the checked-in net; exit 1 on a diff."
    ),
) -> None:
    """Regenerate the scenario networks (.net.xml) from their plain-XML sources with netconvert."""
    from sumo_scenarios.build import build_network, check_network
    from sumo_scenarios.scenarios import resolve_names

    names = resolve_names(name, "--name")
    if check:
        stale = [n for n in names if not check_network(n)]
        for n in names:
            typer.echo(f"{n}: {'DIFFERS from a fresh build' if n in stale else 'up to date'}")
        if stale:
            raise typer.Exit(1)
        return
    for n in names:
        typer.echo(f"{n}: wrote {build_network(n)}")


def _record_job(
    scenario: str,
    minutes: float,
    seed: int,
    dt: float,
    warmup_s: float,
    position: int,
    out: str,
    route_file: str | None = None,
):
    """One recording in a worker process: record, save the tracks atomically, return (path, meta).

    ``scenario`` is a scenario name, or a net file path with ``route_file``.
    """
    from sumo_scenarios.recorder import record
    from wagdat.data.tracks import save_tracks

    tracks = record(
        scenario,
        minutes,
        seed,
        dt=dt,
        warmup_s=warmup_s,
        route_file=route_file,
        progress=True,
        progress_position=position,
    )
    if route_file is not None:
        # provenance, and lets `data plot` draw the lanes of a network that is not one of ours
        tracks.meta["net_file"] = scenario
        tracks.meta["route_file"] = route_file
    save_tracks(tracks, out)
    return out, tracks.meta, tracks.num_agents, tracks.num_rows


def _departures(route_file: Path) -> tuple[int, float | None]:
    """``(departing elements, latest departure s)`` of a route file: the ``<vehicle>``, ``<trip>`` and ``<flow>``
    elements, and the latest ``depart`` of a vehicle/trip or ``end`` of a flow (``inf`` for a flow without one,
    which SUMO runs on; ``None`` when no element gives a time)."""
    import xml.etree.ElementTree as ET

    count, last = 0, None
    for _event, elem in ET.iterparse(route_file, events=("end",)):
        if elem.tag not in ("vehicle", "trip", "flow"):
            continue
        count += 1
        value = elem.get("end") if elem.tag == "flow" else elem.get("depart")
        try:
            t = float(value) if value is not None else (math.inf if elem.tag == "flow" else None)
        except ValueError:  # "triggered", "now"...: not a time
            t = None
        if t is not None:
            last = t if last is None else max(last, t)
        elem.clear()
    return count, last


def _remove_outputs(files: list[Path], folders: list[Path]) -> None:
    """Remove the files a failed run wrote, then the folders it made (the deepest first, only if empty)."""
    for p in files:
        p.unlink(missing_ok=True)
    for folder in reversed(folders):
        with contextlib.suppress(OSError):
            folder.rmdir()


def data_sumo(
    scenario: str | None = typer.Option(
        None, "--scenario", help="roundabout, intersection, highway_ramp or all (default: all, unless --net-file)."
    ),
    net_file: Path | None = typer.Option(
        None, "--net-file", help="Record this network (e.g. a held-out one), not our scenarios; needs --route-file."
    ),
    route_file: Path | None = typer.Option(
        None, "--route-file", help="The routes of --net-file; departures must cover --warmup + --minutes."
    ),
    minutes: float = typer.Option(
        10.0, "--minutes", help="Recorded simulated minutes per seed (after the warm-up), at most 1440."
    ),
    seed: int = typer.Option(1, "--seed", help="First seed."),
    seeds: int = typer.Option(1, "--seeds", help="Number of seeds: seed, seed+1, ..."),
    jobs: int = typer.Option(1, "--jobs", help="Parallel processes (libsumo runs one simulation per process)."),
    dt: float = typer.Option(
        0.5, "--dt", help="Seconds between recorded frames: the vehicle dataset's 0.5 s (checked before recording)."
    ),
    warmup: float = typer.Option(90.0, "--warmup", help="Simulated seconds before recording starts."),
    out: Path = typer.Option(..., "--out", help="Output folder: OUT/tracks/*.npz, then the dataset files."),
    history_steps: int | None = typer.Option(None, "--history-steps", help=HISTORY_STEPS_HELP),
) -> None:
    """Record SUMO traffic (scenarios, or one --net-file, x seeds) with libsumo and build the dataset from it.

    With --net-file the tracks' source is the file's stem (town.net.xml -> town) and every seed replays the same
    --route-file (only SUMO's seed changes: speed factors, driver imperfection); write one route file per seed and
    run once per seed for different departures.
    """
    from sumo_scenarios.recorder import check_minutes, check_seed, check_warmup, check_xml, steps_per_frame
    from sumo_scenarios.scenarios import resolve_names
    from wagdat.data.splits import SplitSpec
    from wagdat.io import writable_folder

    if net_file is not None or route_file is not None:
        if scenario is not None:
            raise UserError("--scenario and --net-file exclude each other")
        if net_file is None or route_file is None:
            raise UserError("--net-file and --route-file go together")
        net_file, route_file = check_xml(net_file, "net"), check_xml(route_file, "route")
        names = (net_file.name.split(".")[0],)
        targets = {names[0]: (str(net_file), str(route_file))}
    else:
        names = resolve_names(scenario or "all")
        targets = {n: (n, None) for n in names}
    check_minutes(minutes)
    if seeds < 1 or seed < 0:
        raise UserError(f"--seed must be >= 0 and --seeds >= 1, got {seed} and {seeds}")
    check_seed(seed)
    check_seed(seed + seeds - 1, "--seed + --seeds - 1")  # the last seed run
    if jobs < 1:
        raise UserError(f"--jobs must be >= 1, got {jobs}")
    check_warmup(warmup)
    steps_per_frame(dt, 0.1)
    split = SplitSpec()  # build_dataset's default, which the dataset below is cut with
    spec = window_spec("vehicles", history_steps, split)  # before simulating: a window must fit in a split block
    if abs(dt - spec.dt) > 1e-9:  # the dataset's windows need the recording's frames at their spacing
        raise UserError(
            f"--dt {dt:g} s: the vehicle dataset's windows are {spec.dt:g} s apart; record at --dt {spec.dt:g}"
        )
    writable_folder(out, "--out")  # before simulating
    if route_file is not None:
        count, last = _departures(route_file)
        if count == 0:
            raise UserError(f"{route_file}: no <vehicle>, <trip> or <flow>: the recording would hold no traffic")
        end = warmup + minutes * 60.0
        if last is not None and last < end - 60.0:
            typer.echo(
                f"warning: {route_file}: last departure at {last:g} s, but the recording runs to {end:g} s "
                "(--warmup + --minutes): traffic thins out at the end",
                err=True,
            )

    runs = [(n, s) for n in names for s in range(seed, seed + seeds)]
    tracks_dir = out / "tracks"
    made = [d for d in (out, tracks_dir) if not d.exists()]  # removed again if the run fails (when still empty)
    tracks_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    results = {}
    try:
        # spawn: a fresh interpreter per worker, so no libsumo state is inherited; one simulation per process
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=min(jobs, len(runs)), mp_context=ctx) as pool:
            futures = {
                pool.submit(
                    _record_job,
                    targets[n][0],
                    minutes,
                    s,
                    dt,
                    warmup,
                    i % jobs,
                    str(tracks_dir / f"{n}_seed{s}.npz"),
                    targets[n][1],
                ): (n, s)
                for i, (n, s) in enumerate(runs)
            }
            for fut in concurrent.futures.as_completed(futures):
                path, meta, agents, rows = fut.result()
                written.append(Path(path))
                results[futures[fut]] = (Path(path), meta, agents, rows)
        for n, s in runs:
            path, meta, agents, rows = results[(n, s)]
            typer.echo(
                f"{n} seed {s}: {agents} vehicles, {rows} rows, teleports {meta['teleports']}, collisions "
                f"{meta['collisions']}, vehicles in network per minute {meta['vehicles_per_minute']} -> {path}"
            )
        if not any(results[r][3] for r in runs):
            what = route_file if route_file is not None else ", ".join(names)
            raise UserError(f"{what}: no vehicle was in the network while recording: the dataset would be empty")

        from wagdat.data.build import build_dataset
        from wagdat.data.tracks import load_tracks

        summary = build_dataset([load_tracks(results[r][0]) for r in runs], out, spec, split)
    except BaseException:  # a failed run leaves nothing: no tracks, no empty OUT/tracks/
        _remove_outputs(written, made)
        raise
    for name, counts in summary.get("splits", {}).items():
        typer.echo(f"{name}: {counts.get('scenes')} scenes, {counts.get('agents')} agents")


def data_plot(
    dataset: Path = typer.Option(
        ...,
        "--dataset",
        help="A folder written by `wagdat data sumo`: tracks/, and maps/ when there (else the density of all tracks).",
    ),
    out: Path = typer.Option(..., "--out", help="Folder for the PNGs (<network>.png)."),
    max_tracks: int = typer.Option(150, "--max-tracks", help="Trajectories drawn per network (a fixed sample)."),
) -> None:
    """Plot each network's lanes, a sample of recorded trajectories by vehicle class, and its density map."""
    from sumo_scenarios.plots import plot_dataset

    for path in plot_dataset(dataset, out, max_tracks=max_tracks):
        typer.echo(f"wrote {path}")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``scenarios build``, ``scenarios heldout``, ``data sumo`` and ``data plot``."""
    from sumo_scenarios.heldout.commands import scenarios_heldout

    groups["scenarios"].command("build")(scenarios_build)
    groups["scenarios"].command("heldout")(scenarios_heldout)
    groups["data"].command("sumo")(data_sumo)
    groups["data"].command("plot")(data_plot)
