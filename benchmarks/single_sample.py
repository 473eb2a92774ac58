"""The single sample (K = 1, ``mode="mean"``) of several checkpoints side by side, per network.

Usage::

    python benchmarks/single_sample.py --checkpoint models/wagdat.pt --others runs/x/best.pt [--split test]
        [--scenes 100000] [--threads 2]

For the first ``--scenes`` scenes of each network of the split (all of them with a large number), prints each
checkpoint's ADE / FDE of its single sample at the full horizon, over the agents with a future: the K = 1 figures
of ``wagdat evaluate`` (the same metric function over the same agents, so on the whole test split it repeats
evaluate's figures to the digit), without the K = 20 samples, plots and baselines that make evaluate take minutes.
The patches are collated as the first checkpoint was trained; pass checkpoints of one dataset layout.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from validation_scenes import add_scene_arguments, agents_with_future, open_scenes

from wagdat.checkpoint import load_predictor


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, threads=2)
    p.add_argument("--others", type=Path, nargs="*", default=[], help="more checkpoints, scored beside the first")
    args = p.parse_args(argv)
    scenes = open_scenes(args)
    models = [scenes.model, *(load_predictor(path) for path in args.others)]
    names = [str(args.checkpoint), *map(str, args.others)]
    horizon = scenes.model.info.horizon_steps * scenes.model.info.dt
    print(f"{args.split} split, first {args.scenes} scenes per network: K = 1 ADE / FDE at {horizon:g} s, metres")
    print("| network | agents | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(models))
    for net, batches in scenes.networks(args.scenes, args.batch_size):
        start = time.perf_counter()
        count = agents_with_future(batches)
        cells = []
        for model in models:
            total = scenes.min_ade_fde_sums(batches, 1, None, model=model, mode="mean")
            cells.append(f"{total[0] / count:.4f} / {total[1] / count:.4f}")
        print(f"| {net} | {count} | " + " | ".join(cells) + f" |   ({time.perf_counter() - start:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
