"""CLI commands of `wagdat.data` (registered by ``wagdat.cli``): ``data eth-ucy``, ``data build``."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from wagdat.errors import UserError

if TYPE_CHECKING:
    from wagdat.data.scenes import WindowSpec
    from wagdat.data.splits import SplitSpec


def eth_ucy(
    root: Path = typer.Option(..., "--root", help="The ETH/UCY folder (read only)."),
    out: Path = typer.Option(..., "--out", help="Output folder: OUT/<fold>/{train,val,test}.npz, maps/, meta.json."),
    fold: str = typer.Option("all", "--fold", help="all, eth, hotel, univ, zara1 or zara2."),
) -> None:
    """Convert ETH/UCY into leave-one-scene-out datasets (8 observed + 12 predicted steps, stride 1)."""
    from wagdat.data.eth_ucy import FOLDS, build_eth_ucy

    if fold != "all" and fold not in FOLDS:
        raise UserError(f"--fold: unknown fold {fold!r} (expected all or one of: {', '.join(FOLDS)})")
    folds = FOLDS if fold == "all" else (fold,)
    metas = build_eth_ucy(root, out, folds)
    for name, meta in metas.items():
        c = meta["counts"]["test"]
        typer.echo(
            f"{name}: test windows {c['windows']}, pedestrians {c['pedestrians']}, "
            f"pedestrian-windows {c['agent_windows']} ({c['full_agents']} fully observed for 20 frames), "
            f"Social-GAN windows {c['sgan_windows']}; train windows {meta['counts']['train']['windows']}, "
            f"val windows {meta['counts']['val']['windows']}"
        )


HISTORY_STEPS_HELP = (
    "Observed steps per window, t0 included (default: the window spec's, 4 for vehicles, 8 for pedestrians)."
)


def window_spec(kind: str, history_steps: int | None, split: SplitSpec | None = None) -> WindowSpec:
    """The ``vehicles`` or ``pedestrians`` window spec, with ``history_steps`` observed steps where given.

    Args:
        kind: ``vehicles`` or ``pedestrians``.
        history_steps: observed steps per window (``None``: the spec's).
        split: the split the dataset will be cut with; in ``blocks`` mode a window must fit in one block, checked
            here so that ``data sumo`` fails before it simulates, not after.

    Raises:
        UserError: an unknown kind, fewer history steps than the spec's minimum of observed steps, or so many that
            a window is longer than a split block.
    """
    from wagdat.data.scenes import WindowSpec

    if kind not in ("vehicles", "pedestrians"):
        raise UserError(f"--kind: unknown window spec {kind!r} (expected vehicles or pedestrians)")
    spec = WindowSpec.vehicles() if kind == "vehicles" else WindowSpec.pedestrians()
    if history_steps is None:
        return spec
    if history_steps < spec.min_history_steps:
        raise UserError(f"--history-steps: at least {spec.min_history_steps}, got {history_steps}")
    spec = dataclasses.replace(spec, history_steps=history_steps)
    if split is not None and split.mode == "blocks":
        block = int(round(split.block_s / spec.dt))  # frames, as wagdat.data.splits.block_ranges counts them
        if spec.window_steps > block:
            raise UserError(
                f"--history-steps: at most {block - spec.future_steps} (a window of {history_steps} + "
                f"{spec.future_steps} steps must fit in a {split.block_s:g} s split block of {block} frames), "
                f"got {history_steps}"
            )
    return spec


def build(
    tracks: list[Path] = typer.Option(..., "--tracks", help="Tracks files (.npz) or folders of them; repeatable."),
    out: Path = typer.Option(..., "--out", help="Dataset folder."),
    split: str = typer.Option("blocks", "--split", help="blocks (60 s time blocks 7/1/2) or seeds."),
    kind: str = typer.Option("vehicles", "--kind", help="Window spec: vehicles or pedestrians."),
    history_steps: int | None = typer.Option(None, "--history-steps", help=HISTORY_STEPS_HELP),
) -> None:
    """Build a dataset folder (splits, scenes, context maps) from recorded tracks."""
    from wagdat.data.build import build_dataset
    from wagdat.data.splits import SplitSpec
    from wagdat.data.tracks import load_tracks
    from wagdat.io import writable_folder

    if split not in ("blocks", "seeds"):
        raise UserError(f"--split: unknown split mode {split!r} (expected blocks or seeds)")
    split_spec = SplitSpec(mode=split)
    spec = window_spec(kind, history_steps, split_spec)  # bad --kind or --history-steps: before any file is read
    files: list[Path] = []
    for p in tracks:
        if p.is_dir():
            files.extend(sorted(p.glob("*.npz")))
        elif p.is_file():
            files.append(p)
        else:
            raise UserError(f"--tracks: {p} not found")
    if not files:
        raise UserError("--tracks: no .npz tracks files found")
    writable_folder(out, "--out")  # before the scenes are cut, not after
    meta = build_dataset([load_tracks(f) for f in files], out, spec, split_spec)
    for name, s in meta["splits"].items():
        typer.echo(f"{name}: {s['scenes']} scenes, {s['agents']} agents, {s['excluded_agents']} excluded")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``data eth-ucy`` and ``data build`` to the ``data`` group."""
    groups["data"].command("eth-ucy")(eth_ucy)
    groups["data"].command("build")(build)
