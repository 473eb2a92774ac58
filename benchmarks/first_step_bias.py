"""Systematic sideways offset of a model's first predicted step, per network: the check behind the drift figures.

For the first ``--scenes`` test scenes of each network, the samples' mean position after one step is taken in
each vehicle's own frame at the prediction time (x along its heading, y to its left) for the vehicles faster
than ``--min-speed`` that have a first future step; the script prints the samples' mean lateral offset, the
truth's, their spread over vehicles, and the samples' mean along-track error. A model with a steering bias shows
a lateral offset the truth does not have (the model trained with the steering rate's fixed bound, shipped before
``decoder.steer_rate_bound``: 0.26 m on the highway ramp).

    python benchmarks/first_step_bias.py --checkpoint models/wagdat.pt [--checkpoint runs/x/best.pt] \
        [--dataset data/sumo] [--scenes 12] [--min-speed 5]
"""

from __future__ import annotations

import argparse

import torch

from wagdat.checkpoint import load_predictor
from wagdat.layout import HEADING, SPEED, XY
from wagdat.nn.features import rotate
from wagdat.train import DataSettings, make_collator, make_torch_dataset, open_dataset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", action="append", required=True, help="a model checkpoint (repeatable)")
    ap.add_argument("--dataset", default="data/sumo")
    ap.add_argument("--scenes", type=int, default=12, help="test scenes per network")
    ap.add_argument("--min-speed", type=float, default=5.0, help="m/s: vehicles at least this fast")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--no-context", action="store_true", help="predict without the context maps")
    args = ap.parse_args()
    torch.set_num_threads(1)
    data = open_dataset(args.dataset)
    split = data.split("test")
    networks = [split.source_of(i) for i in range(len(split))]  # each test scene's network
    ds = make_torch_dataset(split)
    collate = make_collator(data.maps, DataSettings(), not args.no_context)
    print(
        "| checkpoint | network | vehicles | lateral offset, samples (m) | truth (m) | spread over vehicles (m) "
        "| along-track error (m) |"
    )
    print("|---|---|---|---|---|---|---|")
    for path in args.checkpoint:
        predictor = load_predictor(path)
        for net in sorted(set(networks)):
            idx = [i for i, n in enumerate(networks) if n == net][: args.scenes]
            batch = collate([ds[i] for i in idx])
            gen = torch.Generator().manual_seed(0)
            samples = predictor.predict(batch.without_future(), args.samples, generator=gen)  # [B, N, K, T, 3]
            last = batch.history[:, :, -1]
            ok = batch.future_mask[..., 0].bool() & batch.agent_mask.bool() & (last[..., SPEED] > args.min_speed)
            origin, yaw = last[..., XY], last[..., HEADING]
            local = rotate(samples[..., 0, :2] - origin[:, :, None], -yaw[..., None])[ok].mean(1)  # [V, 2]
            truth = rotate(batch.future[..., 0, :2] - origin, -yaw)[ok]  # [V, 2]
            print(
                f"| {path} | {net} | {int(ok.sum())} | {local[:, 1].mean():.3f} | {truth[:, 1].mean():.3f} "
                f"| {local[:, 1].std():.3f} | {(local[:, 0] - truth[:, 0]).mean():.3f} |"
            )


if __name__ == "__main__":
    main()
