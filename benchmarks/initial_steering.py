"""What the history encoding knows about a vehicle's first turn, against what the decoder makes of it.

The unit throughout is the heading change over the first future step (0.5 s), radians. For each checkpoint and
network the script prints, over the vehicles faster than ``--min-speed`` of ``--test-scenes`` test scenes:

- ``floor``: the RMSE left by the turns sharper than the decoder's steering bound lets it follow from t0
  (each one's excess over the bicycle's yaw rate at the bound times dt), which no initial steering removes;
- ``model``: the RMSE of the heading change that the decoder's initial steering angle implies when held (its
  yaw rate at the step's mean speed times dt: what ``loss.initial_steer_weight`` measures), and the RMSE of
  the samples' mean heading change at 1 s against the truth's;
- ``probe``: the RMSE of a regression fitted to the truth's first-step heading change on ``--train-scenes``
  training scenes of the same network, from the model's frozen history encoding (``v_h``), from the vehicle's
  own kinematics (heading differences, speeds, the estimated steering) or from both; linear (least squares) and
  an MLP (two hidden layers of 128, Adam, ``--epochs`` passes).

A probe far below the model's error means the encoding carries the turn and the decoder does not use it.

    python benchmarks/initial_steering.py --checkpoint models/wagdat.pt [--checkpoint runs/x.pt] \
        [--dataset data/sumo] [--network roundabout] [--train-scenes 700] [--test-scenes 120]
"""

from __future__ import annotations

import argparse

import torch
from torch import Tensor

from wagdat.checkpoint import load_predictor
from wagdat.dynamics import steering_bound, wrap_angle, yaw_rate
from wagdat.layout import HEADING, SPEED
from wagdat.model import SocialWaGDAT
from wagdat.train import DataSettings, make_collator, make_torch_dataset, open_dataset


def _rows(model: SocialWaGDAT, data, split_name: str, network: str, scenes: int, min_speed: float, samples: bool):
    """Per vehicle: v_h, own kinematics, the truth's first-step heading change, the decoder's implied one and
    (with ``samples``) the samples' mean heading-change error at 1 s."""
    split = data.split(split_name)
    idx = [i for i in range(len(split)) if split.source_of(i) == network]
    if not idx:
        raise SystemExit(f"no {split_name} scenes of network {network!r}")
    idx = idx[:: max(1, len(idx) // scenes)][:scenes]
    ds, collate = make_torch_dataset(split), make_collator(data.maps, DataSettings(), True)
    out: dict[str, list[Tensor]] = {k: [] for k in ("v_h", "kin", "truth", "implied", "beyond", "one_second")}
    with torch.inference_mode():
        for start in range(0, len(idx), 8):
            batch = collate([ds[i] for i in idx[start : start + 8]])
            agent = batch.agent_mask.bool()
            v_h, speed0, delta0, delta, l_f, l_r = model.initial_state(batch)
            hist, fut = batch.history[agent], batch.future[agent]
            ok = batch.history_mask[..., -2:].all(-1) & batch.future_mask[..., :2].all(-1) & (batch.kind == 0)
            ok = ok[agent] & (speed0 > min_speed)
            both = batch.history_mask[agent][:, 1:] & batch.history_mask[agent][:, :-1]
            turn = wrap_angle(hist[:, 1:, HEADING] - hist[:, :-1, HEADING]) * both
            kin = torch.cat([turn * 10.0, hist[..., SPEED] / 10.0, delta0[:, None] * 10.0], dim=-1)
            truth = wrap_angle(fut[:, 0, HEADING] - hist[:, -1, HEADING])
            v_mid = 0.5 * (speed0 + fut[:, 0, SPEED])
            implied = yaw_rate(v_mid, delta, l_f, l_r) * model.dt
            dec = model.config.decoder
            bound = steering_bound(
                speed0, l_f + l_r, dec.max_steer_rad, dec.max_lateral_accel_mps2 or None, dec.max_yaw_rate_rps or None
            )
            beyond = (truth.abs() - yaw_rate(v_mid, bound, l_f, l_r) * model.dt).clamp_min(0.0)
            pairs = (("v_h", v_h), ("kin", kin), ("truth", truth), ("implied", implied), ("beyond", beyond))
            for key, value in pairs:
                out[key].append(value[ok])
            if samples:
                gen = torch.Generator().manual_seed(0)
                pred = model.predict(batch.without_future(), 20, generator=gen)  # [B, N, K, T, 3]
                change = wrap_angle(pred[..., 1, HEADING] - batch.history[:, :, -1, HEADING][..., None])[agent]
                mean = torch.atan2(change.sin().mean(1), change.cos().mean(1))
                true_1s = wrap_angle(fut[:, 1, HEADING] - hist[:, -1, HEADING])
                out["one_second"].append(wrap_angle(mean - true_1s)[ok])
    return {k: torch.cat(v) if v else torch.empty(0) for k, v in out.items()}


def _rmse(x: Tensor) -> float:
    return float(x.square().mean().sqrt())


def _fit(train_x: Tensor, train_y: Tensor, test_x: Tensor, test_y: Tensor, hidden: int, epochs: int) -> float:
    """Test RMSE of a linear (``hidden = 0``, least squares) or MLP regression."""
    mean, std = train_x.mean(0), train_x.std(0).clamp_min(1e-6)
    a, b = (train_x - mean) / std, (test_x - mean) / std
    if hidden == 0:
        ones = lambda x: torch.cat([x, torch.ones(len(x), 1)], dim=1)  # noqa: E731
        w = torch.linalg.lstsq(ones(a), train_y[:, None]).solution
        return _rmse(ones(b) @ w - test_y[:, None])
    torch.manual_seed(0)
    net = torch.nn.Sequential(
        torch.nn.Linear(a.shape[1], hidden),
        torch.nn.ReLU(),
        torch.nn.Linear(hidden, hidden),
        torch.nn.ReLU(),
        torch.nn.Linear(hidden, 1),
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    for _ in range(epochs):
        for chunk in torch.randperm(len(a)).split(256):
            opt.zero_grad()
            ((net(a[chunk])[:, 0] - train_y[chunk]) ** 2).mean().backward()
            opt.step()
    with torch.no_grad():
        return _rmse(net(b)[:, 0] - test_y)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", action="append", required=True, help="a Social-WaGDAT checkpoint (repeatable)")
    ap.add_argument("--dataset", default="data/sumo")
    ap.add_argument("--network", default="roundabout")
    ap.add_argument("--train-scenes", type=int, default=700, help="training scenes the probes are fitted on")
    ap.add_argument("--test-scenes", type=int, default=120)
    ap.add_argument("--min-speed", type=float, default=2.0, help="m/s: vehicles at least this fast")
    ap.add_argument("--epochs", type=int, default=60, help="the MLP probe's passes over its rows")
    args = ap.parse_args()
    torch.set_num_threads(1)
    data = open_dataset(args.dataset)
    print(f"heading change over the first 0.5 s step, RMSE in rad; {args.network}, vehicles above {args.min_speed} m/s")
    print(
        "| checkpoint | vehicles | truth's spread | floor of the steering bound | model: held initial steering "
        "| model: samples' mean at 1 s | probe v_h, linear / MLP | probe own kinematics, linear / MLP "
        "| probe both, linear / MLP |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for path in args.checkpoint:
        model = load_predictor(path)
        if not isinstance(model, SocialWaGDAT) or model.config.decoder_kind != "bicycle":
            raise SystemExit(f"{path}: not a Social-WaGDAT checkpoint with the bicycle decoder")
        model.eval()
        train = _rows(model, data, "train", args.network, args.train_scenes, args.min_speed, samples=False)
        test = _rows(model, data, "test", args.network, args.test_scenes, args.min_speed, samples=True)
        cells = []
        for feats in (("v_h",), ("kin",), ("v_h", "kin")):
            tr = torch.cat([train[f] for f in feats], dim=1)
            te = torch.cat([test[f] for f in feats], dim=1)
            lin = _fit(tr, train["truth"], te, test["truth"], 0, args.epochs)
            net = _fit(tr, train["truth"], te, test["truth"], 128, args.epochs)
            cells.append(f"{lin:.4f} / {net:.4f}")
        print(
            f"| {path} | {len(test['truth'])} | {float(test['truth'].std()):.4f} | {_rmse(test['beyond']):.4f} "
            f"| {_rmse(test['implied'] - test['truth']):.4f} | {_rmse(test['one_second']):.4f} | "
            + " | ".join(cells)
            + " |",
            flush=True,
        )


if __name__ == "__main__":
    main()
