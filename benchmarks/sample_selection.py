"""Best-of-K under each way of sampling: prior noise (random, Sobol', quantile) x selection x candidates per sample.

Usage::

    python benchmarks/sample_selection.py [--checkpoint models/wagdat.pt] [--dataset data/sumo] [--split val]
        [--scenes 96] [--noise random,sobol,quantile] [--factors 1,1.25,1.6,2] [--select kmeans,kmedoids] [--seeds 3]

For the first ``--scenes`` scenes of each network of the split, runs ``predict`` once per column and seed with
``latent.sample_noise`` set to the column's noise and, for a factor f > 1, ``sample_select`` set to the column's
selection (``--select``: kmeans, kmedoids or both) with ``sample_candidates = f`` (f = 1: K i.i.d. prior draws,
the paper's sampling, one column whatever ``--select``), and prints minADE_K / minFDE_K at
the full horizon, averaged over ``--seeds`` generator seeds (the same seeds for every column), and below the table
each column's seed-to-seed range of minADE (the noise floor to read the differences against). Every column is what
``predict`` returns with that setting (the checkpoint's ``sample_order`` is kept: it does not change an agent's
set of samples). Pick the setting on the validation split, report on test.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch
from validation_scenes import add_scene_arguments, agents_with_future, open_scenes

from wagdat.config import SAMPLE_NOISES
from wagdat.model import SocialWaGDAT
from wagdat.selection import METHODS


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, threads=2)
    p.add_argument("--noise", default="random,sobol", help=f"prior noise, comma-separated ({', '.join(SAMPLE_NOISES)})")
    p.add_argument("--factors", default="1,1.25,1.6,2", help="candidates per kept sample (1: i.i.d.), comma-separated")
    p.add_argument("--select", default="kmeans", help="selection for factors > 1: kmeans, kmedoids or both")
    p.add_argument("--seeds", type=int, default=3, help="generator seeds 0..N-1, averaged")
    args = p.parse_args(argv)
    noises = [n.strip() for n in args.noise.split(",") if n.strip()]
    factors = [float(f) for f in args.factors.split(",")]
    selects = [s.strip() for s in args.select.split(",") if s.strip()]
    if not noises or any(n not in SAMPLE_NOISES for n in noises):
        raise SystemExit(f"--noise: one or more of {', '.join(SAMPLE_NOISES)}, got {args.noise!r}")
    if not selects or any(s not in METHODS for s in selects):
        raise SystemExit(f"--select: one or more of {', '.join(METHODS)}, got {args.select!r}")
    if not factors or any(not 1.0 <= f <= 4.0 for f in factors) or args.seeds < 1:
        raise SystemExit("--factors in [1, 4] and --seeds >= 1 are required")
    k = args.num_samples

    scenes = open_scenes(args)
    model = scenes.model
    if not isinstance(model, SocialWaGDAT):
        raise SystemExit(f"{args.checkpoint}: not a Social-WaGDAT model")
    own = model.config
    columns = [
        (noise, f, "iid" if f == 1.0 else s)
        for noise in noises
        for f in factors
        for s in (selects if f != 1.0 else selects[:1])
    ]

    def configured(noise: str, factor: float, select: str) -> None:
        latent = dataclasses.replace(own.latent, sample_select=select, sample_candidates=factor, sample_noise=noise)
        model.config = dataclasses.replace(own, latent=latent)

    def label(noise: str, factor: float, select: str) -> str:
        return f"{noise} x{factor:g} " + ("(i.i.d.)" if select == "iid" else select)

    labels = [label(*column) for column in columns]
    own_factor = own.latent.sample_candidates if own.latent.sample_select != "iid" else 1.0
    current = label(own.latent.sample_noise, own_factor, own.latent.sample_select)
    print(
        f"{args.checkpoint}: {args.split} split, first {args.scenes} scenes per network, K = {k}, {args.seeds} seeds;"
    )
    print(
        f"minADE_{k} / minFDE_{k} at {model.info.horizon_steps * model.info.dt:g} s, metres "
        f"(the checkpoint's own: {current})"
    )
    print("| network | agents | " + " | ".join(labels) + " |")
    print("|---|---|" + "---|" * len(columns))
    ranges = [0.0] * len(columns)
    for net, batches in scenes.networks(args.scenes, args.batch_size):
        start = time.perf_counter()
        cells = []
        count = agents_with_future(batches)
        for c, column in enumerate(columns):
            configured(*column)
            per_seed = []
            for seed in range(args.seeds):
                total = scenes.min_ade_fde_sums(batches, k, torch.Generator().manual_seed(seed))
                per_seed.append(total / count)
            figures = torch.stack(per_seed)  # [seeds, 2]
            ranges[c] = max(ranges[c], float(figures[:, 0].max() - figures[:, 0].min()))
            cells.append(f"{figures[:, 0].mean():.4f} / {figures[:, 1].mean():.4f}")
        print(f"| {net} | {count} | " + " | ".join(cells) + f" |   ({time.perf_counter() - start:.0f} s)", flush=True)
    model.config = own
    if args.seeds > 1:
        print(
            "seed-to-seed range of minADE, largest over the networks: "
            + ", ".join(f"{label} {r:.4f}" for label, r in zip(labels, ranges, strict=True))
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
