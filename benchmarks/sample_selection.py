"""Best-of-K with i.i.d. prior draws against K-means selection from more candidates (``latent.sample_select``).

Usage::

    python benchmarks/sample_selection.py [--checkpoint models/wagdat.pt] [--dataset data/sumo] [--split val]
        [--scenes 96] [--factors 1.5,2,3]

For the first ``--scenes`` scenes of each network of the split, draws ``max(factors) * K`` prior samples per
agent once (one seeded generator), and scores minADE_K / minFDE_K at the full horizon for: the first K draws
(i.i.d., the paper's sampling) and, per factor f, the K-means medoids of the first ``ceil(f * K)`` draws (what
``predict`` returns with ``sample_select = "kmeans"`` and ``sample_candidates = f``). All columns share the same
draws, so their differences are the selection's alone. Pick the factor on the validation split, report on test.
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
from wagdat.selection import candidate_count, select_representatives
from wagdat.train import make_collator, make_torch_dataset, open_dataset


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", type=Path, default=Path("models/wagdat.pt"))
    p.add_argument("--dataset", type=Path, default=Path("data/sumo"))
    p.add_argument("--split", default="val")
    p.add_argument("--scenes", type=int, default=96, help="per network (the first ones of the split)")
    p.add_argument("--factors", default="1.5,2,3", help="candidates per kept sample, comma-separated")
    p.add_argument("-k", "--num-samples", type=int, default=20)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    factors = [float(f) for f in args.factors.split(",")]
    k = args.num_samples

    model = load_predictor(args.checkpoint)
    if not isinstance(model, SocialWaGDAT):
        raise SystemExit(f"{args.checkpoint}: not a Social-WaGDAT model")
    # Draw i.i.d. here and select below, whatever the checkpoint's own setting; in the order drawn, so the first K
    # draws are an i.i.d. sample (latent.sample_order = "progress" would sort all the draws by distance first).
    latent = dataclasses.replace(model.config.latent, sample_select="iid", sample_order="draw")
    model.config = dataclasses.replace(model.config, latent=latent)
    payload, _ = read_checkpoint(args.checkpoint)
    settings = checkpoint_data_settings(payload)
    data = open_dataset(args.dataset)
    split = data.split(args.split)
    collate = make_collator(data.maps, settings, use_context=model.info.uses_context)
    draws = max(candidate_count(k, f) for f in factors)
    columns = ["iid"] + [f"kmeans x{f:g}" for f in factors]
    print(f"{args.checkpoint}: {args.split} split, first {args.scenes} scenes per network, K = {k}, {draws} draws")
    print("| network | agents | " + " | ".join(columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for net, subset in network_subsets(split, args.scenes):  # in the order wagdat evaluate lists them
        loader = torch.utils.data.DataLoader(make_torch_dataset(subset), batch_size=args.batch_size, collate_fn=list)
        sums = {c: torch.zeros(2, dtype=torch.float64) for c in columns}
        count = 0
        generator = torch.Generator().manual_seed(args.seed)
        start = time.perf_counter()
        for items in loader:
            batch = collate(items)
            samples = model.predict(batch.without_future(), draws, generator=generator)  # [B, N, S, T, 3]
            agent = batch.agent_mask.bool()
            picks = {"iid": samples[:, :, :k]}
            for f, column in zip(factors, columns[1:], strict=True):
                kept = samples.new_zeros(*samples.shape[:2], k, *samples.shape[3:])
                kept[agent] = select_representatives(samples[agent][:, : candidate_count(k, f)], k)
                picks[column] = kept
            for column, picked in picks.items():
                x = _metric_inputs(batch, picked, data.dt, data.kind)
                d = metrics.min_ade_fde(x.samples, x.truth, x.mask)
                valid = agent & x.mask.any(-1)
                sums[column] += torch.stack([d.min_ade[valid].sum(), d.min_fde[valid].sum()]).double()
            count += int((agent & batch.future_mask.any(-1)).sum())
        cells = [f"{s[0] / count:.3f} / {s[1] / count:.3f}" for s in sums.values()]
        print(f"| {net} | {count} | " + " | ".join(cells) + f" |   ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
