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
from pathlib import Path

import torch

from wagdat import metrics
from wagdat.checkpoint import load_predictor, read_checkpoint
from wagdat.evaluate import _metric_inputs, checkpoint_data_settings, network_subsets
from wagdat.model import SocialWaGDAT
from wagdat.selection import order_by_progress
from wagdat.train import make_collator, make_torch_dataset, open_dataset


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", type=Path, default=Path("models/wagdat.pt"))
    p.add_argument("--dataset", type=Path, default=Path("data/sumo"))
    p.add_argument("--split", default="val")
    p.add_argument("--scenes", type=int, default=96, help="per network (the first ones of the split)")
    p.add_argument("-k", "--num-samples", type=int, default=20)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)

    model = load_predictor(args.checkpoint)
    if isinstance(model, SocialWaGDAT):  # draw here, order below, whatever the checkpoint's own setting
        latent = dataclasses.replace(model.config.latent, sample_order="draw")
        model.config = dataclasses.replace(model.config, latent=latent)
    payload, _ = read_checkpoint(args.checkpoint)
    data = open_dataset(args.dataset)
    split = data.split(args.split)
    collate = make_collator(data.maps, checkpoint_data_settings(payload), use_context=model.info.uses_context)
    columns = ("as drawn", "by progress", "shuffled")
    print(f"{args.checkpoint}: {args.split} split, first {args.scenes} scenes per network, K = {args.num_samples}")
    print("| network | agent pairs x K | " + " | ".join(columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for net, subset in network_subsets(split, args.scenes):
        loader = torch.utils.data.DataLoader(make_torch_dataset(subset), batch_size=args.batch_size, collate_fn=list)
        totals = dict.fromkeys(columns, 0.0)
        pairs = 0
        generator = torch.Generator().manual_seed(args.seed)
        shuffler = torch.Generator().manual_seed(args.seed + 1)  # its own: the draws stay those of a plain run
        start = time.perf_counter()
        for items in loader:
            batch = collate(items)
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
