"""Forward+backward speed of Social-WaGDAT on synthetic batches, with the cost split per part.

Usage::

    python benchmarks/model_speed.py [--batch 64] [--mean-agents 12] [--max-agents 30] [--threads 2] [--iters 5]

Prints, for the full model and each variant: training samples/s (wall clock and process CPU time, since the
machine may be shared), the forward time split by part from ``torch.profiler`` (``record_function`` labels in
the model: state_mlp, relation_mlp, context_cnn, gdat, temporal_attention, cvae, decoder), and for the full model
each part's forward+backward time measured in isolation on the same batch's tensors. Finally the context CNN on
the valid patches only (what the model does) against the naive CNN over every padded (agent, step) entry.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import torch
from torch.profiler import ProfilerActivity, profile

from wagdat.model import SocialWaGDAT
from wagdat.nn.synthetic import synthetic_batch

LABELS = ("state_mlp", "relation_mlp", "context_cnn", "gdat", "temporal_attention", "cvae", "decoder")
VARIANTS = ("T+C+K", "T+C+K-noatt", "T", "T+C", "T+C-noatt")


def timed(fn: Callable[[], object], iters: int) -> tuple[float, float]:
    """Mean (wall seconds, process CPU seconds) per call, after one warm-up call."""
    fn()
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(iters):
        fn()
    return (time.perf_counter() - w0) / iters, (time.process_time() - c0) / iters


def forward_split(model: SocialWaGDAT, batch, iters: int = 2) -> dict[str, float]:
    """Forward CPU milliseconds per labelled part (``record_function`` regions, children included)."""
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(iters):
            model.training_loss(batch)
    out = {label: 0.0 for label in LABELS}
    for evt in prof.key_averages():
        if evt.key in out:
            out[evt.key] = evt.cpu_time_total / 1000 / iters
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--mean-agents", type=float, default=12.0)
    ap.add_argument("--max-agents", type=int, default=30)
    ap.add_argument("--history", type=int, default=4)
    ap.add_argument("--horizon", type=int, default=10)
    ap.add_argument("--patch", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--iters", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    g = torch.Generator().manual_seed(args.seed)
    batch = synthetic_batch(
        args.batch,
        args.max_agents,
        args.history,
        args.horizon,
        patch_size=args.patch,
        mean_agents=args.mean_agents,
        spread_m=60.0,
        generator=g,
    )
    agents = int(batch.agent_mask.sum())
    print(
        f"batch {args.batch} scenes, {agents} agents ({agents / args.batch:.1f}/scene, max {args.max_agents}), "
        f"T_h {args.history}, T_f {args.horizon}, P {args.patch}, threads {args.threads}, torch {torch.__version__}"
    )
    extra = {"dt": 0.5, "history_steps": args.history, "horizon_steps": args.horizon, "patch_size": args.patch}
    full_model = None
    for variant in VARIANTS:
        model = SocialWaGDAT.from_config({"variant": variant}, extra).train()
        full_model = full_model or model
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)

        def step(model: SocialWaGDAT = model, opt: torch.optim.Optimizer = opt) -> None:
            opt.zero_grad(set_to_none=True)
            model.training_loss(batch)["loss"].backward()
            opt.step()

        wall, cpu = timed(step, args.iters)
        split = forward_split(model, batch)
        parts = ", ".join(f"{k} {v:.0f}" for k, v in split.items() if v > 0)
        print(
            f"{variant:10s} train step {wall * 1000:7.0f} ms wall ({args.batch / wall:6.1f} samples/s), "
            f"{cpu * 1000:7.0f} ms CPU ({args.batch / cpu * args.threads:6.1f} samples/s at full use of "
            f"{args.threads} cores) | forward CPU ms: {parts}"
        )

    # Each part's forward+backward in isolation (full model, the batch's real tensors).
    model = full_model
    assert model is not None
    inputs = model._history_inputs(batch)
    agent = batch.agent_mask
    fmask = batch.future_mask & agent[..., None]
    future = torch.where(fmask[..., None], batch.future, torch.zeros_like(batch.future))
    fe = model.features
    origin, yaw = inputs.origin, inputs.yaw
    es, adj = fe.edges(future, fmask)
    nodes = fe.nodes(future, fmask, origin, yaw, batch.context_future, batch.context_valid).detach().requires_grad_()
    valid = fmask & batch.context_valid[:, None, None]
    patches = batch.context_future[valid]
    m = int(agent.sum())
    k = 1 + model.config.loss.variety_samples
    v_h = torch.randn(m, model.history_encoder.out_dim, requires_grad=True)
    z = torch.randn(m, k, model.config.latent.latent_dim)
    speed0 = batch.history[..., -1, 3][agent]
    zeros = torch.zeros(m)
    axles = (torch.full((m,), 2.7), torch.zeros(m))  # (l_f, l_r): the rear-axle reference, a 2.7 m wheelbase
    parts = {
        "relation_mlp (future graph edges)": lambda: fe.edges(future, fmask)[0].sum().backward(),
        "context_cnn (future, valid patches)": lambda: fe.context_cnn(patches).sum().backward(),
        "gdat+temporal (future graph)": lambda: model.future_encoder(nodes, fmask, es.detach(), adj).sum().backward(),
        f"decoder ({m} agents x {k} latents)": lambda: (
            model._decode(v_h, z, speed0, zeros, axles, args.horizon).sum().backward()
        ),
    }
    print("fwd+bwd of each part in isolation (full model):")
    for name, fn in parts.items():
        wall, cpu = timed(fn, args.iters)
        print(f"  {name:42s} {wall * 1000:7.1f} ms wall {cpu * 1000:7.1f} ms CPU")

    # The naive CNN: every padded (agent, step) entry of history and future, vs the valid ones only.
    cnn = fe.context_cnn
    assert cnn is not None
    all_patches = torch.cat(
        [batch.context_history.flatten(0, 2), batch.context_future.flatten(0, 2)], dim=0
    )  # [B*N*(T_h+T_f), 3, P, P]
    hvalid = inputs.mask & batch.context_valid[:, None, None]
    valid_patches = torch.cat([batch.context_history[hvalid], patches], dim=0)
    wall_n, cpu_n = timed(lambda: cnn(all_patches).sum().backward(), max(1, args.iters // 2))
    wall_v, cpu_v = timed(lambda: cnn(valid_patches).sum().backward(), max(1, args.iters // 2))
    print(
        f"context CNN fwd+bwd: valid patches only {valid_patches.shape[0]}: {wall_v * 1000:.0f} ms wall "
        f"{cpu_v * 1000:.0f} ms CPU; naive over all padded entries {all_patches.shape[0]}: {wall_n * 1000:.0f} ms "
        f"wall {cpu_n * 1000:.0f} ms CPU ({cpu_n / cpu_v:.1f}x)"
    )


if __name__ == "__main__":
    main()
