"""Cross-collision of a scene's k-th samples as drawn, sorted by progress (``latent.sample_order``) and shuffled.

Usage::

    python benchmarks/sample_order.py [--checkpoint models/wagdat.pt] [--dataset data/sumo] [--split val]
        [--scenes 96]

For the first ``--scenes`` scenes of each network of the split, draws K samples per agent once (one seeded
generator; a Social-WaGDAT checkpoint with its ``sample_order`` set to ``"draw"``, any other predictor as it is)
and scores the cross-collision rate (agent i's k-th sample against agent j's k-th) for three pairings of the same
samples: as drawn, each agent's sorted by the distance it travels (what ``sample_order = "progress"`` returns),
and shuffled at random per agent (a control: the pairing of independent samples). Each agent's set of samples is
the same in all three columns, so minADE_K and the other per-agent figures are too.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch
from validation_scenes import add_scene_arguments, open_scenes

from wagdat import metrics
from wagdat.evaluate import _metric_inputs
from wagdat.model import SocialWaGDAT
from wagdat.selection import order_by_progress


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, threads=2)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    scenes = open_scenes(args)
    model, data = scenes.model, scenes.data
    if isinstance(model, SocialWaGDAT):  # draw here, order below, whatever the checkpoint's own setting
        latent = dataclasses.replace(model.config.latent, sample_order="draw")
        model.config = dataclasses.replace(model.config, latent=latent)
    columns = ("as drawn", "by progress", "shuffled")
    print(f"{args.checkpoint}: {args.split} split, first {args.scenes} scenes per network, K = {args.num_samples}")
    print("| network | agent pairs x K | " + " | ".join(columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for net, batches in scenes.networks(args.scenes, args.batch_size):
        totals = dict.fromkeys(columns, 0.0)
        pairs = 0
        generator = torch.Generator().manual_seed(args.seed)
        shuffler = torch.Generator().manual_seed(args.seed + 1)  # its own: the draws stay those of a plain run
        start = time.perf_counter()
        for batch in batches:
            samples = model.predict(batch.without_future(), args.num_samples, generator=generator)  # [B,N,K,T,3]
            # Sort in each agent's frame shifted to its present position (a translation keeps the distances).
            present = batch.history[:, :, -1, :2][:, :, None, None]  # [B, N, 1, 1, 2]
            shifted = torch.cat([samples[..., :2] - present, samples[..., 2:]], dim=-1)
            b, n, k = samples.shape[:3]
            by_progress = order_by_progress(shifted.flatten(0, 1)).view_as(samples)
            by_progress = torch.cat([by_progress[..., :2] + present, by_progress[..., 2:]], dim=-1)
            perm = torch.stack([torch.randperm(k, generator=shuffler) for _ in range(b * n)]).view(b, n, k)
            shuffled = samples.gather(2, perm[..., None, None].expand_as(samples))
            for column, paired in zip(columns, (samples, by_progress, shuffled), strict=True):
                inputs = _metric_inputs(batch, paired, data.dt, data.kind)
                result = metrics.METRICS["cross_collision_rate"](inputs, None)
                totals[column] += result.total()
            pairs += result.count()
        cells = [f"{totals[c] / max(pairs, 1):.4f}" for c in columns]
        print(f"| {net} | {pairs} | " + " | ".join(cells) + f" |   ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
