"""Best-of-K error by how sharply each vehicle turns in its first future step: where the first second is lost.

Every vehicle of ``--scenes`` test scenes of one network that is faster than ``--min-speed`` and observed over its
whole history and future falls in one of three groups by the truth's heading change over the first step (0.5 s):
*straight* (below ``--straight-rad``), *turning within reach* (a sharper turn the bicycle decoder can follow with
its steering bound held from t0) and *beyond the bound* (sharper than the lateral-acceleration bound lets the
bicycle turn: its yaw rate at the bound times dt, at the step's mean speed, with the bound and axles of the first
checkpoint's decoder). For each checkpoint (any predictor) the script prints minADE_K at 1 s and 5 s per group
and each group's share of the summed error.

    python benchmarks/turning_error.py --checkpoint models/wagdat.pt --checkpoint models/mm-mlp.pt \
        [--checkpoint runs/s_gan/best.pt] [--dataset data/sumo] [--network roundabout] [--scenes 100]
"""

from __future__ import annotations

import argparse

import torch

from wagdat.checkpoint import load_predictor
from wagdat.dynamics import steering_bound, wrap_angle, yaw_rate
from wagdat.layout import HEADING, SPEED, XY
from wagdat.model import SocialWaGDAT
from wagdat.train import DataSettings, make_collator, make_torch_dataset, open_dataset

GROUPS = ("straight", "turning within reach", "beyond the bound")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--checkpoint",
        action="append",
        required=True,
        help="a checkpoint (repeatable); the first one "
        "must be Social-WaGDAT with the bicycle decoder (its bound defines the groups)",
    )
    ap.add_argument("--dataset", default="data/sumo")
    ap.add_argument("--network", default="roundabout")
    ap.add_argument("--scenes", type=int, default=100, help="test scenes, evenly spaced through the split")
    ap.add_argument("--samples", type=int, default=20, help="K")
    ap.add_argument("--min-speed", type=float, default=2.0, help="m/s")
    ap.add_argument("--straight-rad", type=float, default=0.02, help="first-step heading change below this: straight")
    args = ap.parse_args()
    torch.set_num_threads(1)
    data = open_dataset(args.dataset)
    split = data.split("test")
    idx = [i for i in range(len(split)) if split.source_of(i) == args.network]
    if not idx:
        raise SystemExit(f"no test scenes of network {args.network!r}")
    idx = idx[:: max(1, len(idx) // args.scenes)][: args.scenes]
    ds, collate = make_torch_dataset(split), make_collator(data.maps, DataSettings(), True)
    models = [load_predictor(p) for p in args.checkpoint]
    ref = models[0]
    if not isinstance(ref, SocialWaGDAT) or ref.config.decoder_kind != "bicycle":
        raise SystemExit(f"{args.checkpoint[0]}: the first checkpoint must be Social-WaGDAT with the bicycle decoder")
    dec = ref.config.decoder
    groups: list[torch.Tensor] = []
    errors: list[list[torch.Tensor]] = [[] for _ in models]
    with torch.inference_mode():
        for start in range(0, len(idx), 8):
            batch = collate([ds[i] for i in idx[start : start + 8]])
            agent = batch.agent_mask.bool()
            start_state = ref.initial_state(batch)
            speed0, l_f, l_r = start_state.speed, start_state.l_f, start_state.l_r
            hist, fut = batch.history[agent], batch.future[agent]
            ok = batch.history_mask.all(-1) & batch.future_mask.all(-1) & (batch.kind == 0)
            ok = ok[agent] & (speed0 > args.min_speed)
            turn = wrap_angle(fut[:, 0, HEADING] - hist[:, -1, HEADING]).abs()
            bound = steering_bound(
                speed0, l_f + l_r, dec.max_steer_rad, dec.max_lateral_accel_mps2 or None, dec.max_yaw_rate_rps or None
            )
            reach = yaw_rate(0.5 * (speed0 + fut[:, 0, SPEED]), bound, l_f, l_r) * ref.dt
            group = torch.where(turn > reach, 2, torch.where(turn > args.straight_rad, 1, 0))
            groups.append(group[ok])
            for m, model in enumerate(models):
                gen = torch.Generator().manual_seed(0)
                pred = model.predict(batch.without_future(), args.samples, generator=gen)[agent]  # [M, K, T, 3]
                errors[m].append((pred[..., XY] - fut[:, None, :, XY]).norm(dim=-1)[ok])
    group = torch.cat(groups)
    counts = " / ".join(f"{int((group == g).sum())}" for g in range(3))
    print(f"{args.network}, {len(idx)} test scenes; vehicles {' / '.join(GROUPS)}: {counts}")
    print(f"| checkpoint | horizon | all | {' | '.join(GROUPS)} |")
    print("|---|---|---|---|---|---|")
    for path, errs in zip(args.checkpoint, errors, strict=True):
        err = torch.cat(errs)  # [V, K, T]
        ade = err.cumsum(-1) / torch.arange(1, err.shape[-1] + 1)
        for steps in (2, 10):
            if steps > err.shape[-1]:
                continue
            best = ade[..., steps - 1].min(1).values
            cells = [
                f"{float(best[group == g].mean()):.4f} ({float(best[group == g].sum() / best.sum()):.0%})"
                for g in range(3)
            ]
            print(f"| {path} | {steps * ref.dt:g} s | {float(best.mean()):.4f} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
