"""CLI commands of the model package: ``wagdat train``, ``wagdat evaluate``, the ``pedestrians`` and ``checkpoint``
groups (registered by ``wagdat.cli``)."""

from __future__ import annotations

import time
from pathlib import Path

import typer


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``train`` and ``evaluate`` to the root app, and the ``pedestrians`` and ``checkpoint`` groups."""
    peds = typer.Typer(help="ETH/UCY: train the leave-one-scene-out folds, evaluate them (Table 1).")
    app.add_typer(peds, name="pedestrians", no_args_is_help=True)
    ckpt = typer.Typer(
        help="Trained checkpoints: what they hold, change how they sample, average fine-tunes, without retraining."
    )
    app.add_typer(ckpt, name="checkpoint", no_args_is_help=True)

    @ckpt.command("sampling")
    def checkpoint_sampling(
        source: Path = typer.Argument(..., help="A trained Social-WaGDAT checkpoint."),
        out: Path = typer.Option(..., "--out", help="Where the re-configured checkpoint goes (may be SOURCE)."),
        select: str | None = typer.Option(
            None,
            "--select",
            help="iid (K independent prior draws), kmeans (K-means medoids of more draws) or kmedoids (of the same "
            "draws, the K of the least average displacement to the others); default: keep.",
        ),
        candidates: float | None = typer.Option(
            None,
            "--candidates",
            help="Prior draws per kept sample for kmeans and kmedoids, 1 to 4 (default: keep the stored value).",
        ),
        order: str | None = typer.Option(
            None,
            "--order",
            help="draw (as drawn) or progress (each agent's samples by distance travelled, so the k-th samples of a "
            "scene form one joint hypothesis); default: keep.",
        ),
        noise: str | None = typer.Option(
            None,
            "--noise",
            help="random (independent prior draws), sobol (a scrambled Sobol' set per agent: the draws cover "
            "the prior evenly), quantile (Sobol' with a fixed design along each agent's principal latent axis) or "
            "lattice (that design on the two most sensitive axes, paired by a rank-1 lattice); default: keep.",
        ),
    ) -> None:
        """Set latent.sample_select / sample_candidates / sample_order / sample_noise of a trained model; the
        weights stay."""
        from wagdat.checkpoint import SAMPLING_KEYS, load_predictor, set_sampling

        version = set_sampling(source, out, select, candidates, order, noise)
        latent = load_predictor(out).config.latent  # type: ignore[attr-defined]
        setting = ", ".join(f"{k} {getattr(latent, k)!r}" for k in SAMPLING_KEYS)
        typer.echo(f"wrote {out} (version {version}, {setting}, from {source})")

    @ckpt.command("average")
    def checkpoint_average(
        sources: list[Path] = typer.Argument(..., help="Two or more fine-tunes of one model (same architecture)."),
        out: Path = typer.Option(..., "--out", help="Where the averaged checkpoint goes."),
    ) -> None:
        """Average the weights of fine-tunes of one model (a "model soup"); the first's config and sampling stay."""
        from wagdat.checkpoint import average_checkpoints

        version = average_checkpoints(list(sources), out)
        typer.echo(f"wrote {out} (version {version}, the mean of {len(sources)} checkpoints' weights)")

    @ckpt.command("info")
    def checkpoint_info(
        paths: list[Path] = typer.Argument(..., help="One or more checkpoints."),
        as_json: bool = typer.Option(False, "--json", help="Print JSON (a list, one object per checkpoint)."),
    ) -> None:
        """What a checkpoint holds: version, data settings, context maps, resolved config, training record."""
        import json

        from wagdat.checkpoint import describe_checkpoint, format_description

        infos = [describe_checkpoint(p) for p in paths]
        if as_json:
            typer.echo(json.dumps(infos, indent=2, default=str))  # default: a foreign meta's odd values
        else:
            typer.echo("\n\n".join(format_description(i) for i in infos))

    @peds.command("train")
    def pedestrians_train(
        root: Path = typer.Option(Path("../shared/data/eth_ucy"), "--root", help="The ETH/UCY folder (read only)."),
        data_dir: Path = typer.Option(Path("data/eth_ucy"), "--data", help="Converted datasets (made if missing)."),
        out: Path = typer.Option(Path("runs/pedestrians"), "--out", help="OUT/<fold>/<model>/ and OUT/logs/."),
        folds: str = typer.Option("all", "--folds", help="Comma-separated folds (eth,hotel,univ,zara1,zara2)."),
        models: str = typer.Option(
            "all",
            "--models",
            help="Runs: wagdat-modes-ft (from wagdat-modes),wagdat-modes,wagdat,wagdat-tc,wagdat-tc-noatt,wagdat-k20,"
            "mm-mlp,p-lstm,s-lstm,s-gan.",
        ),
        jobs: int = typer.Option(2, "--jobs", help="Runs at a time (each its own process)."),
        threads: int = typer.Option(1, "--threads", help="torch threads per run."),
        device: str = typer.Option("auto", "--device", help="auto (a GPU when present), cpu or cuda."),
    ) -> None:
        """Train every fold's models (resumable: finished runs are skipped, interrupted ones resumed)."""
        from wagdat.data.eth_ucy import FOLDS
        from wagdat.errors import UserError
        from wagdat.pedestrians import FOLD_CONFIGS, parse_list, train_folds

        start = time.perf_counter()
        summary = train_folds(
            root,
            data_dir,
            out,
            parse_list(folds, FOLDS, "--folds"),
            parse_list(models, list(FOLD_CONFIGS), "--models"),
            jobs,
            device,
            threads,
        )
        for r in sorted(summary["runs"], key=lambda r: (r["fold"], r["model"])):
            typer.echo(f"{r['fold']:>6} {r['model']:<7} exit {r['rc']} in {r['seconds'] / 60:.1f} min")
        typer.echo(f"wall time {(time.perf_counter() - start) / 60:.1f} min; outputs in {out}")
        if summary["failed"]:
            raise UserError("failed: " + "; ".join(summary["failed"]))

    @peds.command("export")
    def pedestrians_export(
        runs: Path = typer.Option(Path("runs/pedestrians"), "--runs", help="The output of `pedestrians train`."),
        models_dir: Path = typer.Option(Path("models"), "--models-dir", help="Where the service finds models."),
        folds: str = typer.Option("all", "--folds", help="Comma-separated folds."),
        run: str = typer.Option("wagdat-modes-ft", "--run", help="Which trained run to ship."),
    ) -> None:
        """Ship each fold's model as MODELS_DIR/wagdat-ped-FOLD.pt (served under that name)."""
        from wagdat.data.eth_ucy import FOLDS
        from wagdat.pedestrians import FOLD_CONFIGS, export_models, parse_list

        parse_list(run, list(FOLD_CONFIGS), "--run")
        for path in export_models(runs, models_dir, parse_list(folds, FOLDS, "--folds"), run):
            typer.echo(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")

    @peds.command("evaluate")
    def pedestrians_evaluate(
        data_dir: Path = typer.Option(Path("data/eth_ucy"), "--data", help="Converted datasets."),
        runs: Path = typer.Option(Path("runs/pedestrians"), "--runs", help="The output of `pedestrians train`."),
        out: Path = typer.Option(Path("runs/pedestrians/eval"), "--out", help="results.json, table.md, OUT/<fold>/."),
        folds: str = typer.Option("all", "--folds", help="Comma-separated folds."),
        models: str = typer.Option("all", "--models", help="Trained models to score."),
        baselines: str = typer.Option("cvm,cvm-s,lr", "--baselines", help="Builtin baselines."),
        seed: int = typer.Option(0, "--seed", help="Seeds every predictor's samples."),
        batch_size: int = typer.Option(16, "--batch-size", help="Scenes per batch."),
        device: str = typer.Option("cpu", "--device", help="auto, cpu or cuda."),
    ) -> None:
        """Score every fold's test scene; print and write the Table 1 layout."""
        from wagdat.data.eth_ucy import FOLDS
        from wagdat.pedestrians import BUILTIN_BASELINES, FOLD_CONFIGS, evaluate_folds, format_table1, parse_list

        report = evaluate_folds(
            data_dir,
            runs,
            out,
            parse_list(folds, FOLDS, "--folds"),
            parse_list(models, list(FOLD_CONFIGS), "--models"),
            parse_list(baselines, BUILTIN_BASELINES, "--baselines") if baselines.strip() else [],
            seed,
            batch_size,
            device,
        )
        typer.echo(format_table1(report))

    @app.command("train")
    def train_command(
        dataset: Path = typer.Option(..., "--dataset", help="Dataset directory (train/val/test.npz, maps/)."),
        out: Path = typer.Option(..., "--out", help="Output directory: best.pt, last.pt, history.json, loss.png."),
        config: Path | None = typer.Option(
            None,
            "--config",
            help='Training config (TOML; a top-level extends = "base.toml" starts from another). '
            "Optional with --resume (the stored one is used).",
        ),
        resume: bool = typer.Option(False, "--resume", help="Continue from OUT/last.pt and OUT/train_state.pt."),
        epochs: int | None = typer.Option(None, "--epochs", help="Total epochs (overrides the config epochs)."),
        seed: int | None = typer.Option(None, "--seed", help="Overrides [train] seed."),
        threads: int | None = typer.Option(None, "--threads", help="torch threads (overrides the config threads)."),
        max_minutes: float | None = typer.Option(
            None,
            "--max-minutes",
            help="Wall-clock budget in minutes, 0 for none (overrides [train] max_train_minutes). It counts over "
            "every --resume: raise it to continue a run that its budget stopped.",
        ),
        device: str = typer.Option("auto", "--device", help="auto (GPU when present), cpu or cuda."),
        init_from: Path | None = typer.Option(
            None,
            "--init-from",
            help=(
                "Start a new run from this checkpoint's matching parameters (same model; changed heads and "
                "[train] init_fresh stay fresh)."
            ),
        ),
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
            max_train_minutes=max_minutes,
            device=device,
            config_source=str(config) if config is not None else None,
            init_from=init_from,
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
        seeds: int = typer.Option(
            1, "--seeds", help="Sample every model this many times (seeds SEED, SEED+1...) and report the means."
        ),
        network: str | None = typer.Option(None, "--network", help="Score only this network's scenes."),
        no_context: bool = typer.Option(False, "--no-context", help="Evaluate as if no map were known."),
        batch_size: int = typer.Option(64, "--batch-size", help="Scenes per batch."),
        plot_scenes: int = typer.Option(3, "--plot-scenes", help="Scenes drawn per network and model (0: none)."),
        plot_window: float = typer.Option(
            60.0,
            "--plot-window",
            help="Metres each scene plot spans at least, around the agent that turns the most (0: the whole scene).",
        ),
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
                seeds=seeds,
                batch_size=batch_size,
                network=network,
                no_context=no_context,
                plot_scenes=plot_scenes,
                plot_window_m=plot_window,
                device=device,
                max_scenes=max_scenes,
            )
        except ValueError as exc:
            raise UserError(str(exc)) from None
        names = [b.strip() for b in baselines.split(",") if b.strip()]
        report = evaluate(checkpoint, dataset, out, names, settings)
        typer.echo(format_table(report))
