"""CLI commands of the model package: ``wagdat train`` and ``wagdat evaluate`` (registered by ``wagdat.cli``)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``train`` and ``evaluate`` to the root app."""

    @app.command("train")
    def train_command(
        dataset: Path = typer.Option(..., "--dataset", help="Dataset directory (train/val/test.npz, maps/)."),
        out: Path = typer.Option(..., "--out", help="Output directory: best.pt, last.pt, history.json, loss.png."),
        config: Path | None = typer.Option(
            None, "--config", help="Training config (TOML). Optional with --resume (the stored one is used)."
        ),
        resume: bool = typer.Option(False, "--resume", help="Continue from OUT/last.pt and OUT/train_state.pt."),
        epochs: int | None = typer.Option(None, "--epochs", help="Total epochs (overrides the config epochs)."),
        seed: int | None = typer.Option(None, "--seed", help="Overrides [train] seed."),
        threads: int | None = typer.Option(None, "--threads", help="torch threads (overrides the config threads)."),
        device: str = typer.Option("auto", "--device", help="auto (GPU when present), cpu or cuda."),
    ) -> None:
        """Train a registered model. Runs distributed when started by torchrun (WORLD_SIZE > 1)."""
        from wagdat.train import TrainConfig, train

        cfg = TrainConfig.from_toml(config) if config is not None else None
        result = train(
            dataset,
            cfg,
            out,
            resume=resume,
            epochs=epochs,
            seed=seed,
            threads=threads,
            device=device,
            config_source=str(config) if config is not None else None,
        )
        best = {k: v for k, v in result.best.items() if isinstance(v, int | float)}
        typer.echo(f"{result.stopped_because} after epoch {result.epochs_done}; best {best}; outputs in {out}")

    @app.command("evaluate")
    def evaluate_command(
        dataset: Path = typer.Option(..., "--dataset", help="Dataset directory."),
        out: Path = typer.Option(..., "--out", help="Output directory: results.json, table.md, plots/."),
        checkpoint: list[Path] = typer.Option([], "--checkpoint", help="A trained checkpoint (repeatable)."),
        baselines: str = typer.Option("", "--baselines", help="Builtin baselines, comma-separated: cvm,cvm-s,lr."),
        split: str = typer.Option("test", "--split", help="Split to score."),
        k: int = typer.Option(20, "-k", help="Samples per agent (K of minADE_K)."),
        seed: int = typer.Option(0, "--seed", help="Seeds every predictor's samples."),
        network: str | None = typer.Option(None, "--network", help="Score only this network's scenes."),
        no_context: bool = typer.Option(False, "--no-context", help="Evaluate as if no map were known."),
        batch_size: int = typer.Option(64, "--batch-size", help="Scenes per batch."),
        plot_scenes: int = typer.Option(3, "--plot-scenes", help="Scenes drawn per model (0: none)."),
        device: str = typer.Option("cpu", "--device", help="auto, cpu or cuda."),
        max_scenes: int = typer.Option(
            0, "--max-scenes", help="Score at most this many scenes per network (a seeded random subset; 0: all)."
        ),
    ) -> None:
        """Score checkpoints and baselines per network and horizon; write results.json, table.md and plots."""
        from wagdat.errors import UserError
        from wagdat.evaluate import EvalSettings, evaluate, format_table

        try:
            settings = EvalSettings(
                split=split,
                k=k,
                seed=seed,
                batch_size=batch_size,
                network=network,
                no_context=no_context,
                plot_scenes=plot_scenes,
                device=device,
                max_scenes=max_scenes,
            )
        except ValueError as exc:
            raise UserError(str(exc)) from None
        names = [b.strip() for b in baselines.split(",") if b.strip()]
        report = evaluate(checkpoint, dataset, out, names, settings)
        typer.echo(format_table(report))
