"""How much the trained model's attention departs from equal weights, and what its predictions lose without it.

Usage::

    python benchmarks/attention_use.py [--checkpoint models/wagdat.pt] [--dataset data/sumo] [--split val]
        [--scenes 96] [--seeds 3] [--threads 1]

The paper's ablation retrains the model with equal coefficients ("T+C w/o attention"); this asks the trained
model instead. For the first ``--scenes`` scenes of each network of the split it prints:

- the history encoder's learned scales (lambda on the node distance, mu on the edge norm, per round and head);
- how far its coefficients are from equal ones: the mean normalised entropy of each valid node's topological
  row over its neighbours (1 = equal weights; rows with at least 2 neighbours, itself included), the mean
  weight a node gives itself against the equal share 1 / degree, and the same entropy for the temporal
  attention over each agent's valid steps;
- minADE_K at the full horizon (averaged over ``--seeds`` generator seeds) of the model as trained, with its
  topological coefficients replaced by equal ones, with its temporal weights replaced by equal ones, and with
  both, the weights otherwise untouched. A large loss says the trained model relies on the coefficients; a small
  one says it has learned to do without them. Neither is the retrained ablation, which adapts its weights.
"""

from __future__ import annotations

import argparse
import contextlib
import time
from collections.abc import Iterator

import torch
from torch import Tensor
from validation_scenes import add_scene_arguments, agents_with_future, open_scenes

from wagdat.model import SocialWaGDAT
from wagdat.nn.attention import TopologicalAttention

# (column, equal topological coefficients, equal temporal weights)
KNOCKOUTS = (
    ("as trained", False, False),
    ("equal topological", True, False),
    ("equal temporal", False, True),
    ("equal both", True, True),
)


def row_entropy(weights: Tensor, support: Tensor) -> tuple[Tensor, Tensor]:
    """Normalised entropy of each row of ``weights`` over its ``support`` (bool, same shape), and the support size.

    Rows are the last dimension; ``H / log(size)`` is 1 for equal weights and 0 for a one-hot row (meaningful for
    rows with at least two entries in their support; the callers keep those).
    """
    size = support.sum(-1)
    p = torch.where(support, weights, torch.zeros_like(weights))
    plogp = torch.where(p > 0, p * torch.log(p.clamp_min(1e-30)), torch.zeros_like(p))
    return -plogp.sum(-1) / torch.log(size.clamp_min(2).to(weights.dtype)), size


@contextlib.contextmanager
def knocked_out(model: SocialWaGDAT, topological: bool, temporal: bool) -> Iterator[None]:
    """Equal coefficients in the history encoder's topological layers and/or its temporal pooling, then restore."""
    encoder = model.history_encoder
    saved = ([layer.use_attention for layer in encoder.layers], encoder.temporal.score)
    try:
        for layer in encoder.layers:
            layer.use_attention = layer.use_attention and not topological
        if temporal:
            encoder.temporal.score = None
        yield
    finally:
        for layer, flag in zip(encoder.layers, saved[0], strict=True):
            layer.use_attention = flag
        encoder.temporal.score = saved[1]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, threads=1)
    p.add_argument("--seeds", type=int, default=3, help="generator seeds 0..N-1, averaged")
    args = p.parse_args(argv)
    if args.seeds < 1 or args.scenes < 1:
        raise SystemExit("--seeds and --scenes must be >= 1")

    scenes = open_scenes(args)
    model = scenes.model
    if not isinstance(model, SocialWaGDAT) or not model.config.uses_attention:
        raise SystemExit(f"{args.checkpoint}: not a Social-WaGDAT model with learned attention")
    encoder = model.history_encoder
    k = args.num_samples

    print(f"{args.checkpoint}: {args.split} split, first {args.scenes} scenes per network, K = {k}")
    print("history encoder, learned scales per head (energy = lambda |v_i - v_j|^2 + mu |e_ij|^2):")
    for r, layer in enumerate(encoder.layers):
        lam = ", ".join(f"{x:.3g}" for x in layer.lambdas.tolist())
        mu = ", ".join(f"{x:.3g}" for x in layer.mus.tolist())
        print(f"  round {r + 1}: lambda {lam}; mu {mu}")

    # The topological rows need each layer's adjacency, which the layer gets as an input: hook it.
    captured: list[tuple[Tensor, Tensor, Tensor]] = []  # (alpha [G, H, N, N], adjacency [G, N, N], mask [G, N])

    def hook(module: TopologicalAttention, inputs: tuple, output: tuple[Tensor, Tensor]) -> None:
        _, node_mask, _, adjacency = inputs[:4]
        captured.append((output[1].detach(), adjacency.detach(), node_mask.detach()))

    rounds = len(encoder.layers)
    stats_rows = []
    error_rows = []
    for net, batches in scenes.networks(args.scenes, args.batch_size):
        start = time.perf_counter()
        count = agents_with_future(batches)
        # Statistics of the coefficients, from one pass of the model as trained.
        entropies: list[list[Tensor]] = [[] for _ in range(rounds)]
        self_weight: list[list[Tensor]] = [[] for _ in range(rounds)]
        equal_share: list[list[Tensor]] = [[] for _ in range(rounds)]
        temporal: list[Tensor] = []
        handles = [layer.register_forward_hook(hook) for layer in encoder.layers]
        try:
            for batch in batches:
                captured.clear()
                model.predict(batch.without_future(), k, generator=torch.Generator().manual_seed(0))
                for r, (alpha, adjacency, node_mask) in enumerate(captured[:rounds]):
                    support = (adjacency & node_mask[:, :, None])[:, None].expand_as(alpha)  # [G, H, N, N]
                    ent, size = row_entropy(alpha, support)  # [G, H, N] each
                    rows = size >= 2
                    entropies[r].append(ent[rows])
                    self_weight[r].append(torch.diagonal(alpha, dim1=-2, dim2=-1)[rows])
                    equal_share[r].append(1.0 / size[rows].to(alpha.dtype))
                weights = encoder.last_attention["temporal"]  # [B, N, H_t, T]
                steps = model._history_inputs(batch).mask  # [B, N, T]
                t_support = steps[:, :, None, :].expand_as(weights)
                ent, size = row_entropy(weights, t_support)
                temporal.append(ent[size >= 2])
        finally:
            for handle in handles:
                handle.remove()
        cells = []
        for r in range(rounds):
            ent = torch.cat(entropies[r])
            cells.append(
                f"{ent.mean():.3f} / {torch.cat(self_weight[r]).mean():.3f} vs {torch.cat(equal_share[r]).mean():.3f}"
            )
        t_ent = torch.cat(temporal)
        t_cell = f"{t_ent.mean():.3f}" if t_ent.numel() else "n/a"
        rows = int(torch.cat(entropies[0]).numel())
        stats_rows.append(f"| {net} | {rows} | " + " | ".join(cells) + f" | {t_cell} |")
        # minADE with and without the coefficients.
        figures = []
        for _, topological, temporal_off in KNOCKOUTS:
            with knocked_out(model, topological, temporal_off):
                total = sum(
                    float(scenes.min_ade_fde_sums(batches, k, torch.Generator().manual_seed(seed))[0])
                    for seed in range(args.seeds)
                )
                figures.append(total / (count * args.seeds))
        base = figures[0]
        error_rows.append(
            f"| {net} | {count} | {base:.4f} | "
            + " | ".join(f"{f:.4f} ({100 * (f / base - 1):+.1f} %)" for f in figures[1:])
            + f" |   ({time.perf_counter() - start:.0f} s)"
        )
        print(f"  {net}: done in {time.perf_counter() - start:.0f} s", flush=True)

    print()
    print("history encoder's coefficients, as trained (entropy 1 = equal weights; self weight vs equal share 1/deg):")
    heads = " | ".join(f"round {r + 1}: entropy / self weight" for r in range(rounds))
    print(f"| network | node rows (deg >= 2, x heads) | {heads} | temporal entropy |")
    print("|---|---|" + "---|" * rounds + "---|")
    for row in stats_rows:
        print(row)
    print()
    horizon = model.info.horizon_steps * model.info.dt
    print(f"minADE_{k} at {horizon:g} s, metres, mean of {args.seeds} seeds (the same weights in every column):")
    print("| network | agents | " + " | ".join(label for label, _, _ in KNOCKOUTS) + " |")
    print("|---|---|" + "---|" * len(KNOCKOUTS))
    for row in error_rows:
        print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
