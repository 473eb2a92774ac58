"""The shipped vehicle model's forward pass on real test scenes: the inference paths against the training path's.

Usage::

    python benchmarks/inference_speed.py [--checkpoint models/wagdat.pt] [--dataset data/sumo] [--scenes 40]
    python benchmarks/inference_speed.py --reference gru
    python benchmarks/inference_speed.py --against-iid
    python benchmarks/inference_speed.py --checkpoint OTHER.pt --against kmeans:1.6
    python benchmarks/inference_speed.py --against-edges 30

For each of ``--scenes`` test scenes (one scene per forward pass, K = 20, as the co-simulation sends them), times
``predict`` as shipped (under inference on the CPU: the GRU's no-grad path, ``_GRUCore.fast_inference``, and the
bicycle rollout on numpy arrays, ``BicycleDecoder.numpy_inference``) against a reference, alternately in one
process (the machine may be shared: compare the two columns of one run only), and prints the mean time per scene
of each, their ratio and the largest position difference between the two. The reference is the training path
(both off; ``--reference training``, the default) or the training path's GRU alone (``--reference gru``).
``--against-iid`` times, the same way, the checkpoint's own ``latent.sample_select`` (for a checkpoint with K-means
or K-medoids selection from more candidates) against plain i.i.d. draws, both on the numpy rollout; ``--against
SELECT:FACTOR`` against that selection and candidate factor instead (``kmeans:1.6``: the sampling shipped in
sessions 12-19; the shipped model's own is i.i.d. draws with quantile noise, so ``--against kmedoids:1.6`` times
it against selection from 1.6 K draws of the same noise). ``--against-edges M`` times the checkpoint's graph reach
(``graph.edge_threshold_m``) against M metres, the same weights: what a longer reach costs in extra pairs for the
Relation MLP (its samples differ, so no position difference is printed).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import torch

from wagdat.checkpoint import load_predictor
from wagdat.config import SAMPLE_SELECTS
from wagdat.model import SocialWaGDAT
from wagdat.nn.decoder import BicycleDecoder
from wagdat.train import TrainConfig, make_collator, make_torch_dataset, open_dataset


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", type=Path, default=Path("models/wagdat.pt"))
    p.add_argument("--dataset", type=Path, default=Path("data/sumo"), help="built by `wagdat data build`")
    p.add_argument("--config", type=Path, default=Path("wagdat/configs/vehicles.toml"), help="for the patches")
    p.add_argument("--scenes", type=int, default=40)
    p.add_argument("-k", "--num-samples", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=3, help="timed passes per scene and path")
    p.add_argument("--reference", choices=("training", "gru"), default="training", help="what is turned off")
    p.add_argument("--against-iid", action="store_true", help="the checkpoint's sample selection against i.i.d.")
    p.add_argument("--against", help="the checkpoint's sample selection against SELECT:FACTOR (e.g. kmeans:1.6)")
    p.add_argument("--against-edges", type=float, metavar="M", help="the checkpoint's graph reach against M metres")
    args = p.parse_args(argv)
    if args.against_edges is not None and not args.against_edges > 0:
        raise SystemExit(f"--against-edges: a reach in metres above 0, got {args.against_edges}")
    if args.against_edges is not None and (args.against_iid or args.against is not None):
        raise SystemExit("--against-edges: one comparison at a time (not with --against or --against-iid)")
    if args.against_iid:
        args.against = "iid:1"
    if args.against is not None:
        select, _, factor = args.against.partition(":")
        if select not in SAMPLE_SELECTS or not factor.replace(".", "", 1).isdigit():
            choices = ", ".join(SAMPLE_SELECTS)
            raise SystemExit(f"--against: SELECT:FACTOR with SELECT one of {choices}, got {args.against!r}")
    torch.set_num_threads(args.threads)

    model = load_predictor(args.checkpoint)
    if not isinstance(model, SocialWaGDAT) or not isinstance(model.decoder, BicycleDecoder):
        raise SystemExit(f"{args.checkpoint}: not a Social-WaGDAT model with the bicycle decoder")
    cfg = TrainConfig.from_toml(args.config)
    data = open_dataset(args.dataset)
    test = make_torch_dataset(data.split("test"))
    collate = make_collator(data.maps, cfg.data, True)
    step = max(1, len(test) // args.scenes)
    batches = [collate([test[i]]) for i in range(0, len(test), step)][: args.scenes]

    own = model.config
    other = own
    if args.against is not None:
        try:
            latent = dataclasses.replace(own.latent, sample_select=select, sample_candidates=float(factor))
        except ValueError as exc:
            raise SystemExit(f"--against {args.against}: {exc}") from None
        other = dataclasses.replace(own, latent=latent)

    own_reach = model.features.edge_threshold_m

    def run(batch, default: bool) -> tuple[torch.Tensor, float]:
        """Time ``predict``; ``default`` is the path as shipped (the inference paths; with --against, the
        checkpoint's own selection; with --against-edges, its own reach), ``False`` the reference (the training
        path's GRU and rollout; with --against, its selection on the inference paths; with --against-edges, that
        reach)."""
        if args.against_edges is not None:
            model.features.edge_threshold_m = own_reach if default else args.against_edges
        elif args.against is not None:
            model.config = own if default else other
        else:
            model.decoder.numpy_inference = default or args.reference == "gru"
            model.decoder.core.fast_inference = default
        best = float("inf")
        out = torch.empty(0)
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            out = model.predict(batch, args.num_samples, generator=torch.Generator().manual_seed(0))
            best = min(best, time.perf_counter() - t0)
        return out, best

    totals = {True: 0.0, False: 0.0}
    worst = 0.0
    agents = 0
    for batch in batches:
        run(batch, True)  # warm-up for this shape
        got = {}
        for default in (False, True):
            got[default], seconds = run(batch, default)
            totals[default] += seconds
        mask = batch.agent_mask.bool()
        agents += int(mask.sum())
        worst = max(worst, float((got[True][mask][..., :2] - got[False][mask][..., :2]).abs().max()))
    model.config = own
    model.features.edge_threshold_m = own_reach
    n = len(batches)
    reference_ms, default_ms = totals[False] / n * 1e3, totals[True] / n * 1e3
    setting = f"K = {args.num_samples}, {args.threads} thread(s)"
    print(f"{args.checkpoint}: {n} test scenes, {agents / n:.1f} agents each, {setting}")
    if args.against is not None:
        model.config = other
        reference_draws = model.candidate_count(args.num_samples)
        model.config = own
        rows = (
            (f"{other.latent.sample_select} ({reference_draws} draws)", reference_ms),
            (f"{own.latent.sample_select} ({model.candidate_count(args.num_samples)} draws)", default_ms),
        )
        for label, ms in rows:
            print(f"  forward pass, {label + ':':<25}{ms:6.1f} ms per scene (best of {args.repeats})")
        print(f"  prior noise of both: {own.latent.sample_noise} (latent.sample_noise)")
        print(f"  ratio {default_ms / reference_ms:.2f}x")
        return 0
    if args.against_edges is not None:
        rows = ((f"edges to {args.against_edges:g} m", reference_ms), (f"edges to {own_reach:g} m", default_ms))
        for label, ms in rows:
            print(f"  forward pass, {label + ':':<25}{ms:6.1f} ms per scene (best of {args.repeats})")
        print(f"  ratio {default_ms / reference_ms:.3f}x (the checkpoint's reach over the other)")
        return 0
    reference = "the training path's GRU" + (" and rollout" if args.reference == "training" else "")
    print(f"  forward pass, {reference}: {reference_ms:6.1f} ms per scene (best of {args.repeats})")
    print(f"  forward pass, as served: {default_ms:6.1f} ms per scene")
    print(f"  ratio {reference_ms / default_ms:.2f}x; largest position difference {worst:.2e} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
