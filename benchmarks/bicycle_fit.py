"""How well can the bicycle decoder follow the truth at all? The floor behind the "Initial steering" figures.

For ``--scenes`` test scenes of one network (every n-th, spread over the split), each fully observed vehicle's
control sequence (acceleration, steering rate, through the decoder's own saturation) is fitted to its true future
by L-BFGS, starting from the checkpoint's own initial state (speed, the steering angle the last heading
difference implies, axles), with the checkpoint's decoder bounds or the ones given. The script prints, per band of
that initial steering angle, the fitted sequence's ADE over the first ``--fit-steps`` steps (the steps it was
fitted to) beside the checkpoint's and MM-MLP's minADE_K over the same steps. ``--free-initial-steer`` fits the
initial steering angle too: what a perfect initial estimate would give; ``--yaw-rate`` starts the fit from another
estimate of the initial yaw rate than the model's last heading difference (the bands stay the model's).

    python benchmarks/bicycle_fit.py [--checkpoint models/wagdat.pt] [--mm-mlp models/mm-mlp.pt] \
        [--dataset data/sumo] [--network roundabout] [--scenes 24] [--fit-steps 2] [--free-initial-steer] \
        [--max-lateral-accel 8] [--max-steer-rate 2] [--max-yaw-rate 1] [--yaw-rate last|quadratic|heading] \
        [--first-step-steer-rate-scale 3]

The fit is a non-convex optimisation: over the full horizon (``--fit-steps 10``) L-BFGS can stall, so read those
figures as upper bounds of the floor.
"""

from __future__ import annotations

import argparse

import torch

from wagdat import metrics
from wagdat.checkpoint import load_predictor, read_checkpoint
from wagdat.dynamics import BicycleState, initial_steering, rollout_bicycle_states, wrap_angle
from wagdat.evaluate import checkpoint_data_settings
from wagdat.layout import HEADING
from wagdat.model import SocialWaGDAT, _HistoryInputs
from wagdat.nn.decoder import BicycleDecoder, saturate
from wagdat.nn.features import rotate
from wagdat.train import make_collator, make_torch_dataset, open_dataset

BANDS = ((0.0, 0.02), (0.02, 0.1), (0.1, 10.0))  # |initial steering angle|, radians


def _min_ade(samples: torch.Tensor, truth: torch.Tensor, mask: torch.Tensor, steps: int) -> torch.Tensor:
    """``samples [M, K, T, 2]``, ``truth [M, T, 2]``, ``mask [M, T]`` -> minADE_K over ``steps`` per agent ``[M]``."""
    return metrics.min_ade_fde(samples[None], truth[None], mask[None], steps).min_ade[0]


def _fit(
    truth: torch.Tensor,
    weight: torch.Tensor,
    speed0: torch.Tensor,
    delta0: torch.Tensor,
    axles: tuple[torch.Tensor, torch.Tensor],
    saturation: tuple[float, float, float],
    limits: tuple,
    dt: float,
    free_initial_steer: bool,
    iterations: int,
    first_rate_scale: float = 1.0,
) -> torch.Tensor:
    """L-BFGS over each vehicle's raw controls (and initial steering): the fitted positions ``[M, T, 2]``."""
    m, t = truth.shape[:2]
    raw = torch.zeros(m, t, 2, requires_grad=True)
    delta = delta0.clone().requires_grad_(free_initial_steer)
    zeros = speed0.new_zeros(m)
    params = [raw, delta] if free_initial_steer else [raw]
    opt = torch.optim.LBFGS(params, lr=1, max_iter=iterations, history_size=20, line_search_fn="strong_wolfe")

    # The first step's steering-rate bound, scaled after the tanh: the rates it reaches are the decoder's
    # (saturate's first_step_rate_scale, which scales inside it to keep the slope at 0 for a warm start), but the
    # raw control stays on the other steps' scale, which L-BFGS fits better (session 28, 300 iterations: 0.036
    # against 0.043 m over all vehicles, 0.169 against 0.227 m from 0.1 rad, with the scale inside).
    first = torch.ones(t, 2)
    first[0, 1] = first_rate_scale

    def rollout() -> torch.Tensor:
        state = BicycleState(x=zeros, y=zeros, psi=zeros, v=speed0, delta=delta)
        poses, _ = rollout_bicycle_states(state, saturate(raw, *saturation) * first, dt, *axles, *limits)
        return poses[..., :2]

    def closure() -> torch.Tensor:
        opt.zero_grad()
        err = (((rollout() - truth).square().sum(-1) + 1e-6).sqrt() * weight).sum()
        err.backward()
        return err

    for _ in range(3):
        opt.step(closure)
    with torch.no_grad():
        return rollout()


def _alternative_steering(
    how: str,
    inputs: _HistoryInputs,
    agent: torch.Tensor,
    speed0: torch.Tensor,
    axles: tuple[torch.Tensor, torch.Tensor],
    max_steer: float,
    dt: float,
) -> torch.Tensor:
    """The initial steering angle from another yaw-rate estimate (``--yaw-rate``)."""
    psi = inputs.history[..., HEADING][agent]  # [M, T_h]
    valid = inputs.mask[agent]
    if how == "quadratic":
        d1 = wrap_angle(psi[:, -1] - psi[:, -2])
        d2 = wrap_angle(psi[:, -2] - psi[:, -3])
        yaw_rate = (1.5 * d1 - 0.5 * d2) / dt
        ok = valid[:, -1] & valid[:, -2] & valid[:, -3]
    else:  # the chord of the last step lags the heading by half the turn: 2 (psi_t0 - chord) / dt
        xy = inputs.history[..., :2][agent]
        step = xy[:, -1] - xy[:, -2]
        chord = torch.atan2(step[:, 1], step[:, 0])
        yaw_rate = 2.0 * wrap_angle(psi[:, -1] - chord) / dt
        ok = valid[:, -1] & valid[:, -2] & (step.norm(dim=-1) > 0.5)
    return initial_steering(yaw_rate, speed0, *axles, max_steer, ok)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", default="models/wagdat.pt", help="a Social-WaGDAT checkpoint (bicycle decoder)")
    ap.add_argument("--mm-mlp", default="models/mm-mlp.pt", help="the baseline to print beside it")
    ap.add_argument("--dataset", default="data/sumo")
    ap.add_argument("--network", default="roundabout")
    ap.add_argument("--scenes", type=int, default=24)
    ap.add_argument("--fit-steps", type=int, default=2, help="future steps fitted and scored (2 = the first second)")
    ap.add_argument("--free-initial-steer", action="store_true", help="fit the initial steering angle as well")
    ap.add_argument("--max-lateral-accel", type=float, help="m/s^2 (default: the checkpoint's)")
    ap.add_argument("--max-steer-rate", type=float, help="rad/s (default: the checkpoint's)")
    ap.add_argument("--max-yaw-rate", type=float, help="rad/s (default: the checkpoint's)")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--lbfgs-iterations", type=int, default=300, help="per L-BFGS step (three steps)")
    ap.add_argument(
        "--first-step-steer-rate-scale",
        type=float,
        default=1.0,
        help="scale the steering-rate bound of the first control step only (a faster first correction)",
    )
    ap.add_argument(
        "--yaw-rate",
        choices=("last", "quadratic", "heading"),
        default="last",
        help="initial yaw rate for the fit: the last heading difference (the model's), the slope at t0 of a "
        "quadratic through the last three headings, or from the last displacement's heading against t0's",
    )
    args = ap.parse_args()
    model = load_predictor(args.checkpoint)
    if not isinstance(model, SocialWaGDAT) or not isinstance(model.decoder, BicycleDecoder):
        raise SystemExit(f"{args.checkpoint}: not a Social-WaGDAT with the bicycle decoder")
    baseline = load_predictor(args.mm_mlp)
    dec = model.decoder
    lat = dec.max_lat_accel if args.max_lateral_accel is None else args.max_lateral_accel or None
    rate = dec.max_steer_rate if args.max_steer_rate is None else args.max_steer_rate
    yaw = dec.max_yaw_rate if args.max_yaw_rate is None else args.max_yaw_rate or None
    data = open_dataset(args.dataset)
    split = data.split("test")
    idx = [i for i in range(len(split)) if split.source_of(i) == args.network]
    if not idx:
        raise SystemExit(f"{args.dataset}: no test scenes of network {args.network!r}")
    idx = idx[:: max(1, len(idx) // args.scenes)][: args.scenes]
    ds = make_torch_dataset(split.subset(idx))
    collate = make_collator(data.maps, checkpoint_data_settings(read_checkpoint(args.checkpoint)[0]), True)
    steps = args.fit_steps
    rows: dict[str, list[torch.Tensor]] = {"delta0": [], "fit": [], "model": [], "mm-mlp": []}
    for start in range(0, len(ds), 8):
        batch = collate([ds[i] for i in range(start, min(start + 8, len(ds)))])
        agent = batch.agent_mask.bool()
        full = batch.future_mask[agent].all(-1)
        inputs = model._history_inputs(batch)
        with torch.no_grad():  # the history encodings, which a refined initial steering reads
            v_h = model._encode_history(inputs, model._context_valid(batch, inputs.patches), False)[0][agent]
            speed0, delta0, (l_f, l_r) = model._agent_dynamics(batch, inputs, agent, v_h)
        band0 = delta0
        if args.yaw_rate != "last":
            delta0 = _alternative_steering(args.yaw_rate, inputs, agent, speed0, (l_f, l_r), dec.max_steer, model.dt)
        origin, heading = inputs.origin[agent], inputs.yaw[agent]
        truth_world = batch.future[agent][..., :2]
        truth = rotate(truth_world - origin[:, None], -heading[:, None])  # [M, T, 2], each agent's t0 frame
        m, t = truth.shape[:2]
        weight = torch.zeros(m, t)
        weight[:, :steps] = batch.future_mask[agent][:, :steps].float()
        limits = (dec.max_steer, dec.substeps, lat, dec.scale_steer_rate, yaw)
        rollout = _fit(
            truth,
            weight,
            speed0,
            delta0,
            (l_f, l_r),
            (dec.max_accel, dec.max_decel, rate),
            limits,
            model.dt,
            args.free_initial_steer,
            args.lbfgs_iterations,
            args.first_step_steer_rate_scale,
        )
        with torch.no_grad():
            mask = batch.future_mask[agent]
            rows["fit"].append(_min_ade(rollout[:, None], truth, mask, steps)[full])
            observed = batch.without_future()
            for name, predictor in (("model", model), ("mm-mlp", baseline)):
                gen = torch.Generator().manual_seed(0)
                samples = predictor.predict(observed, args.samples, generator=gen)[agent][..., :2]
                rows[name].append(_min_ade(samples, truth_world, mask, steps)[full])
            rows["delta0"].append(band0[full].abs())
    r = {k: torch.cat(v) for k, v in rows.items()}
    bounds = f"lateral {lat} m/s^2, steering rate {rate} rad/s, yaw rate {yaw} rad/s"
    if args.first_step_steer_rate_scale != 1.0:
        bounds += f" (the first step's steering rate x{args.first_step_steer_rate_scale:g})"
    initial = "fitted" if args.free_initial_steer else "estimated"
    print(f"{args.network}: {len(idx)} test scenes, {len(r['fit'])} fully observed vehicles; bounds: {bounds}")
    print(
        f"ADE over the first {steps} steps (m); initial steering {initial}; model, MM-MLP: min over K = {args.samples}"
    )
    print("| initial steering, abs. | vehicles | bicycle fitted to the truth | model | MM-MLP |")
    print("|---|---|---|---|---|")
    for lo, hi in (*BANDS, (0.0, 10.0)):
        sel = (r["delta0"] >= lo) & (r["delta0"] < hi)
        label = "all" if (lo, hi) == (0.0, 10.0) else f"{lo}-{hi} rad" if hi < 10 else f">= {lo} rad"
        cells = " | ".join(f"{float(r[k][sel].mean()):.3f}" for k in ("fit", "model", "mm-mlp"))
        print(f"| {label} | {int(sel.sum())} | {cells} |")


if __name__ == "__main__":
    main()
