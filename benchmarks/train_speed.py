"""Training throughput of every shipped config on a dataset, and the projected wall time of the default schedule.

    python benchmarks/train_speed.py --dataset DIR [--steps 8] [--threads 2] [--configs vehicles.toml,mm_mlp.toml]
        [--reference --rounds 2] [--full-loss --rounds 2]

For each config: the model is built as ``wagdat train`` builds it, one warm-up step is run, then ``--steps``
optimizer steps (collate included, batches of the config's ``batch_size``) are timed, giving scenes/s and
agents/s; validation throughput (K = ``val_k`` samples) is timed on a few batches too. The default config
(``vehicles.toml``) is then projected: ``epochs x (train scenes / train rate + validated scenes / val rate)``,
and the number of epochs that fit its ``max_train_minutes`` budget. Prints a Markdown table.

With ``--reference`` every config is also timed with the plain forms that the model's fast paths replaced (every
Context CNN layer through ``Conv2d``, ``F.affine_grid`` for the context patches' grids, the topological attention's
energy and softmax through autograd, S-LSTM's social pooling through the dense grid), alternating with the
shipped code for ``--rounds`` rounds in one run, and the ratio of the medians is printed (the GRU's split gates have
no switch and run in both).

Each config trains what ``wagdat train`` trains (``[train] train_only``), through the loss it picks: the single
sample's term alone (``SocialWaGDAT.point_loss``) where only the single sample's parts learn. ``--full-loss`` times
such configs against the full training loss instead (alternating, as ``--reference`` does).
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import statistics
import time
from collections.abc import Iterator
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import Tensor

import wagdat.baselines.slstm as slstm_module
import wagdat.data.context as context_module
import wagdat.nn.attention as attention_module
import wagdat.nn.features as features_module
from wagdat.registry import model_class
from wagdat.train import (
    TrainConfig,
    _point_parts_only,
    _subset_indices,
    _trainable_parameters,
    make_collator,
    make_torch_dataset,
    maps_state,
    open_dataset,
)

CONFIG_DIR = Path(__file__).resolve().parents[1] / "wagdat" / "configs"
DEFAULT = "vehicles.toml"


def _autograd_kernel_attention(
    node_sq: Tensor, edge_sq: Tensor, lambdas: Tensor, mus: Tensor, allowed: Tensor
) -> Tensor:
    """The attention coefficients as the model computed them before ``kernel_attention``: autograd throughout."""
    g, n, _ = node_sq.shape
    h = lambdas.shape[0]
    energy = lambdas[None, :, None, None] * node_sq[:, None] + mus[None, :, None, None] * edge_sq[:, None]
    return attention_module.masked_softmax(-energy, allowed[:, None].expand(g, h, n, n), dim=-1)


def _dense_embed_grid_pool(  # type: ignore[no-untyped-def]
    h: Tensor, pos: Tensor, valid: Tensor, heading: Tensor, grid_size: int, cell_size: float, linear
) -> Tensor:
    """S-LSTM's pooling as it was before ``embed_grid_pool``: a one-hot cell assignment [B, N, N, G*G], one
    ``einsum`` into the dense grid [B, N, G*G*H], then the linear layer on it."""
    b, n, hid = h.shape
    g = grid_size
    rel = slstm_module.relative_positions(pos.detach(), heading.detach())
    cell = torch.floor(rel / cell_size + g / 2).long()
    inside = ((cell >= 0) & (cell < g)).all(-1)
    inside &= valid[:, :, None] & valid[:, None, :] & ~torch.eye(n, dtype=torch.bool, device=h.device)
    idx = (cell[..., 0] * g + cell[..., 1]).clamp(0, g * g - 1)
    onehot = F.one_hot(idx, g * g).to(h.dtype) * inside[..., None]
    return linear(torch.einsum("bijc,bjh->bich", onehot, h).reshape(b, n, g * g * hid))


@contextlib.contextmanager
def reference_implementations() -> Iterator[None]:
    """Swap the fast paths for their plain forms (module docstring); models must be built inside."""
    saved = (
        context_module._affine_grid,
        attention_module.kernel_attention,
        features_module.DENSE_CONV_MAX,
        slstm_module.embed_grid_pool,
    )
    context_module._affine_grid = lambda theta, p: F.affine_grid(theta, [theta.shape[0], 1, p, p], align_corners=False)
    attention_module.kernel_attention = _autograd_kernel_attention
    features_module.DENSE_CONV_MAX = 0  # no Context CNN layer runs as a dense matrix
    slstm_module.embed_grid_pool = _dense_embed_grid_pool
    try:
        yield
    finally:
        (
            context_module._affine_grid,
            attention_module.kernel_attention,
            features_module.DENSE_CONV_MAX,
            slstm_module.embed_grid_pool,
        ) = saved


def measure(config_path: Path, data, steps: int, val_batches: int, lean: bool = True) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """Scenes and agents per second, training and validating; ``lean=False``: the full training loss even where
    ``wagdat train`` would train on the single sample's term alone."""
    cfg = TrainConfig.from_toml(config_path)
    s = cfg.train
    torch.manual_seed(s.seed)
    extra = {
        "dt": data.dt,
        "history_steps": data.history_steps,
        "horizon_steps": data.horizon_steps,
        "kind": data.kind,
        "context_maps": maps_state(data.maps),
        "patch_spec": {
            "size": cfg.data.patch_size,
            "resolution": cfg.data.patch_resolution,
            "forward_offset": cfg.data.patch_forward_offset,
        },
        "patch_size": cfg.data.patch_size,
    }
    model = model_class(cfg.model.name).from_config(dict(cfg.model.options), extra)
    model.train()
    use_context = {"on": True, "off": False}.get(cfg.data.context, bool(model.info.uses_context))
    gen = torch.Generator().manual_seed(s.seed)
    collate = make_collator(data.maps, cfg.data, use_context, s.context_dropout, gen)
    train_ds = make_torch_dataset(data.split("train"))
    loader = torch.utils.data.DataLoader(
        train_ds, batch_size=s.batch_size, shuffle=True, collate_fn=collate, generator=gen, drop_last=True
    )
    trained = _trainable_parameters(model, s.train_only, config_path.name, False)
    loss_of = model.point_loss if lean and _point_parts_only(model, trained, config_path.name) else model.training_loss
    opt = torch.optim.Adam(trained, lr=s.lr)
    batches = itertools.cycle(loader)

    def step() -> tuple[int, int]:
        batch = next(batches)
        loss = loss_of(batch)["loss"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(trained, s.grad_clip or float("inf"))
        opt.step()
        return batch.batch_size, int(batch.agent_mask.sum())

    step()  # warm-up
    scenes = agents = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        b, a = step()
        scenes, agents = scenes + b, agents + a
    train_s = time.perf_counter() - t0

    model.eval()
    val_collate = make_collator(data.maps, cfg.data, use_context)
    val_ds = make_torch_dataset(data.split("val"))
    val_loader = torch.utils.data.DataLoader(val_ds, batch_size=s.batch_size, collate_fn=val_collate)
    val_scenes = 0
    t0 = time.perf_counter()
    with torch.inference_mode():
        for batch in itertools.islice(val_loader, val_batches):
            model.predict(batch.without_future(), s.val_k, generator=torch.Generator().manual_seed(0))
            val_scenes += batch.batch_size
    val_s = time.perf_counter() - t0
    n_val = len(_subset_indices(len(val_ds), s.val_max_scenes, s.seed + 1))
    return {
        "scenes_per_s": scenes / train_s,
        "agents_per_s": agents / train_s,
        "val_scenes_per_s": val_scenes / val_s,
        "train_scenes": float(len(_subset_indices(len(train_ds), s.max_train_scenes, s.seed))),
        "val_scenes": float(n_val),
        "epochs": float(s.epochs),
        "budget_min": s.max_train_minutes,
        "params": float(sum(p.numel() for p in model.parameters())),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--steps", type=int, default=8, help="timed optimizer steps per config")
    parser.add_argument("--val-batches", type=int, default=2)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--configs", default="", help="comma-separated config file names (default: all shipped)")
    parser.add_argument(
        "--reference", action="store_true", help="also time the plain implementations, alternating (docstring)"
    )
    parser.add_argument(
        "--full-loss", action="store_true", help="time the full training loss against the single sample's term"
    )
    parser.add_argument("--rounds", type=int, default=2, help="with --reference or --full-loss: rounds of each")
    args = parser.parse_args()
    if args.reference or args.full_loss:
        compare(args)
        return
    torch.set_num_threads(args.threads)
    data = open_dataset(args.dataset)
    names = [n for n in args.configs.split(",") if n] or sorted(p.name for p in CONFIG_DIR.glob("*.toml"))
    names = [n for n in names if not (n == "pedestrians.toml" and data.kind != "pedestrian")]
    print(f"dataset {args.dataset}: kind {data.kind}, torch threads {args.threads}, {args.steps} timed steps")
    print("| config | params | train scenes/s | train agents/s | val scenes/s (K=val_k) | epoch (min) |")
    print("|---|---|---|---|---|---|")
    results = {}
    for name in names:
        r = measure(CONFIG_DIR / name, data, args.steps, args.val_batches)
        results[name] = r
        epoch_min = (r["train_scenes"] / r["scenes_per_s"] + r["val_scenes"] / r["val_scenes_per_s"]) / 60
        print(
            f"| {name} | {int(r['params'])} | {r['scenes_per_s']:.1f} | {r['agents_per_s']:.0f} | "
            f"{r['val_scenes_per_s']:.1f} | {epoch_min:.2f} |",
            flush=True,
        )
    if DEFAULT in results:
        r = results[DEFAULT]
        epoch_min = (r["train_scenes"] / r["scenes_per_s"] + r["val_scenes"] / r["val_scenes_per_s"]) / 60
        total = epoch_min * r["epochs"]
        fit = int(r["budget_min"] // epoch_min) if r["budget_min"] and epoch_min > 0 else int(r["epochs"])
        print(
            f"\n{DEFAULT}: {int(r['train_scenes'])} train scenes, {epoch_min:.2f} min per epoch; "
            f"{int(r['epochs'])} epochs would take {total:.1f} min; the {r['budget_min']:.0f} min budget "
            f"fits {min(fit, int(r['epochs']))} epochs."
        )


def compare(args: argparse.Namespace) -> None:
    """``--reference`` / ``--full-loss``: the shipped code alternating with the plain implementations / the full
    training loss, medians and their ratio per config."""
    torch.set_num_threads(args.threads)
    data = open_dataset(args.dataset)
    names = [n for n in args.configs.split(",") if n] or [DEFAULT]
    plain_name = "full loss" if args.full_loss else "plain implementations"
    print(f"dataset {args.dataset}: torch threads {args.threads}, {args.steps} timed steps, {args.rounds} rounds each")
    print(f"| config | round | train scenes/s, shipped | {plain_name} | val scenes/s, shipped | {plain_name} |")
    print("|---|---|---|---|---|---|")
    for name in names:
        rates: dict[str, list[float]] = {"fast": [], "plain": [], "val_fast": [], "val_plain": []}
        for r in range(args.rounds):
            fast = measure(CONFIG_DIR / name, data, args.steps, args.val_batches)
            if args.full_loss:
                plain = measure(CONFIG_DIR / name, data, args.steps, args.val_batches, lean=False)
            else:
                with reference_implementations():
                    plain = measure(CONFIG_DIR / name, data, args.steps, args.val_batches)
            rates["fast"].append(fast["scenes_per_s"])
            rates["plain"].append(plain["scenes_per_s"])
            rates["val_fast"].append(fast["val_scenes_per_s"])
            rates["val_plain"].append(plain["val_scenes_per_s"])
            print(
                f"| {name} | {r + 1} | {fast['scenes_per_s']:.1f} | {plain['scenes_per_s']:.1f} | "
                f"{fast['val_scenes_per_s']:.1f} | {plain['val_scenes_per_s']:.1f} |",
                flush=True,
            )
        med = {k: statistics.median(v) for k, v in rates.items()}
        print(
            f"\n{name}: training {med['fast'] / med['plain']:.2f}x the {plain_name}'s scenes/s "
            f"(medians {med['fast']:.1f} / {med['plain']:.1f}), validation {med['val_fast'] / med['val_plain']:.2f}x "
            f"({med['val_fast']:.1f} / {med['val_plain']:.1f})"
        )


if __name__ == "__main__":
    main()
