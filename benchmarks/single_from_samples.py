"""Could the K samples make a better single prediction than the single sample's own decoder?

Usage::

    python benchmarks/single_from_samples.py [--checkpoint models/wagdat.pt] [--dataset data/sumo]
        [--train-scenes 100000] [--scenes 100000] [--epochs 6] [--threads 2]

The K = 1 target (at most 0.4x CVM's ADE) is unmet on the intersection and the highway ramp, while the best of the
K = 20 samples is about 3.5x closer to the truth than the single sample (RESULTS.md, "The single sample from the
samples"). A predictor that knew which sample to trust would close the gap; one that averaged them well might too.
For every agent with a future, this records the history encoding, the K samples and the single sample in the
agent's t0 frame (the first ``--train-scenes`` scenes of each network of the train split, ``--scenes`` of
``--split``), then trains two small heads on the frozen model's outputs and scores them on the second split:

- *pick*: a score per sample, an MLP of the history encoding and that sample (its positions, its offset from the
  single sample, its rank), trained on the expected ADE under the scores' softmax; the prediction is the top-scored
  sample, still a bicycle rollout;
- *mix*: the softmax-weighted average of the K samples and the single sample, trained on its ADE (an average of
  rollouts, so feasibility is no longer by construction: a probe of what the samples hold, not a candidate).

Beside them: the single sample, the sample nearest to it, and the best of the K (an oracle). ADE at the full
horizon, metres, over each agent's valid future steps, as ``wagdat evaluate``'s K = 1 figure. The samples are
drawn with a generator seeded ``--seed`` (one draw of the quantile design per agent). The whole train and
validation splits (the defaults) take 13 minutes with 2 threads.
"""

from __future__ import annotations

import argparse
import time

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from validation_scenes import Scenes, add_scene_arguments, open_scenes

from wagdat.layout import XY


def agent_outputs(
    scenes: Scenes, per_network: int, k: int, seed: int, batch_size: int
) -> tuple[dict[str, Tensor], list[str]]:
    """``vh`` [M, D] history encodings, ``samples`` [M, K, T, 2], ``single`` [M, T, 2], ``truth`` [M, T, 2],
    ``mask`` [M, T], ``network`` [M] (an index into the networks' names, the second value, in ``wagdat
    evaluate``'s order), for the agents with a future."""
    model = scenes.model
    generator = torch.Generator().manual_seed(seed)
    parts: dict[str, list[Tensor]] = {key: [] for key in ("vh", "samples", "single", "truth", "mask", "network")}
    names = []
    for index, (name, batches) in enumerate(scenes.networks(per_network, batch_size)):
        names.append(name)
        for batch in batches:
            assert batch.future is not None and batch.future_mask is not None
            with torch.inference_mode():
                inputs = model._history_inputs(batch)
                agent = batch.agent_mask.bool() & batch.future_mask.bool().any(-1)  # [B, N]
                ctx_valid = model._context_valid(batch, inputs.patches)
                vh = model._encode_history(inputs, ctx_valid, point=False)[0][agent]  # [M, D]
                observed = batch.without_future()
                samples = model.predict(observed, k, generator=generator)[agent][..., XY]  # [M, K, T, 2]
                single = model.predict(observed, 1, mode="mean")[agent][:, 0, :, XY]  # [M, T, 2]
                origin, yaw = inputs.origin[agent], inputs.yaw[agent]  # [M, 2], [M]
                parts["vh"].append(vh)
                parts["samples"].append(to_local(samples, origin, yaw))
                parts["single"].append(to_local(single, origin, yaw))
                parts["truth"].append(to_local(batch.future[agent][..., XY], origin, yaw))
                parts["mask"].append(batch.future_mask[agent].bool())
                parts["network"].append(torch.full((vh.shape[0],), index))
    return {key: torch.cat(value) for key, value in parts.items()}, names


def to_local(xy: Tensor, origin: Tensor, yaw: Tensor) -> Tensor:
    """World positions [M, ..., 2] in each agent's t0 frame (``origin`` [M, 2], ``yaw`` [M] radians)."""
    cos, sin = torch.cos(yaw), torch.sin(yaw)
    rot = torch.stack([cos, sin, -sin, cos], -1).view(-1, 2, 2)  # [M, 2, 2]: world -> local
    flat = (xy - origin.view(-1, *[1] * (xy.dim() - 2), 2)).reshape(xy.shape[0], -1, 2)  # [M, P, 2]
    return torch.einsum("mij,mpj->mpi", rot, flat).reshape(xy.shape)


def ade(traj: Tensor, truth: Tensor, mask: Tensor) -> Tensor:
    """Mean distance over the valid steps: ``traj`` [M, ..., T, 2] against ``truth`` [M, T, 2] -> [M, ...]."""
    extra = traj.dim() - truth.dim()
    truth = truth.view(truth.shape[0], *[1] * extra, *truth.shape[1:])
    m = mask.float().view(mask.shape[0], *[1] * extra, mask.shape[1])
    return ((traj - truth).norm(dim=-1) * m).sum(-1) / m.sum(-1)


def sample_features(out: dict[str, Tensor]) -> Tensor:
    """Per sample [M, K, F]: its positions (/ 20 m), its offset from the single sample (/ 5 m), their mean
    distance (/ 5 m) and its rank in [-1, 1] (the samples come sorted by distance travelled)."""
    samples, single = out["samples"], out["single"]
    m, k = samples.shape[:2]
    offset = samples - single[:, None]  # [M, K, T, 2]
    gap = offset.norm(dim=-1).mean(-1, keepdim=True)  # [M, K, 1]
    rank = torch.linspace(-1, 1, k).view(1, k, 1).expand(m, k, 1)
    return torch.cat([samples.flatten(2) / 20, offset.flatten(2) / 5, gap / 5, rank], -1)


class SampleScorer(nn.Module):
    """Scores [M, K] from the history encoding [M, D] and per-sample features [M, K, F]; with ``single_logit``,
    a last column [M, 1] for the single sample (the mix)."""

    def __init__(self, d_h: int, d_f: int, hidden: int = 128, single_logit: bool = False) -> None:
        super().__init__()
        self.encoding = nn.Sequential(nn.Linear(d_h, hidden), nn.LeakyReLU(0.2))
        self.sample = nn.Linear(d_f, hidden)
        self.head = nn.Sequential(nn.LeakyReLU(0.2), nn.Linear(hidden, hidden), nn.LeakyReLU(0.2), nn.Linear(hidden, 1))
        self.single = (
            nn.Sequential(nn.Linear(d_h, hidden), nn.LeakyReLU(0.2), nn.Linear(hidden, 1)) if single_logit else None
        )

    def forward(self, vh: Tensor, feats: Tensor) -> Tensor:
        scores = self.head(self.encoding(vh)[:, None] + self.sample(feats))[..., 0]  # [M, K]
        return scores if self.single is None else torch.cat([scores, self.single(vh)], -1)


def mix(out: dict[str, Tensor], scores: Tensor, rows: Tensor | slice) -> Tensor:
    """The softmax-weighted average [M, T, 2] of the samples and the single sample."""
    candidates = torch.cat([out["samples"][rows], out["single"][rows][:, None]], 1)  # [M, K + 1, T, 2]
    return (F.softmax(scores, -1)[..., None, None] * candidates).sum(1)


def train_head(train: dict[str, Tensor], kind: str, epochs: int, seed: int) -> SampleScorer:
    torch.manual_seed(seed)
    head = SampleScorer(train["vh"].shape[1], train["feats"].shape[-1], single_logit=kind == "mix")
    opt = torch.optim.Adam(head.parameters(), 1e-3)
    count = train["vh"].shape[0]
    for epoch in range(epochs):
        start, total = time.perf_counter(), 0.0
        for rows in torch.randperm(count).split(512):
            scores = head(train["vh"][rows], train["feats"][rows])
            if kind == "pick":  # the expected ADE under the scores
                loss = (F.softmax(scores, -1) * train["ade"][rows]).sum(-1).mean()
            else:
                loss = ade(mix(train, scores, rows), train["truth"][rows], train["mask"][rows]).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(rows)
        seconds = time.perf_counter() - start
        print(f"  {kind}, epoch {epoch + 1}/{epochs}: train loss {total / count:.4f} m ({seconds:.0f} s)", flush=True)
    return head.eval()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, threads=2)
    p.add_argument("--train-scenes", type=int, default=100000, help="per network of the train split")
    p.add_argument("--epochs", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(scenes=100000)  # the whole split unless told
    args = p.parse_args(argv)
    split = args.split
    start = time.perf_counter()
    scenes = open_scenes(args)
    data: dict[str, dict[str, Tensor]] = {}
    for name, which, count in (("train", "train", args.train_scenes), ("scored", split, args.scenes)):
        scenes.split = scenes.data.split(which)
        data[name], networks = agent_outputs(scenes, count, args.num_samples, args.seed, args.batch_size)
        out = data[name]
        out["feats"], out["ade"] = sample_features(out), ade(out["samples"], out["truth"], out["mask"])
        print(f"{which}: {out['vh'].shape[0]} agents ({time.perf_counter() - start:.0f} s)")
    heads = {kind: train_head(data["train"], kind, args.epochs, args.seed) for kind in ("pick", "mix")}
    scored = data["scored"]
    with torch.no_grad():
        pick = heads["pick"](scored["vh"], scored["feats"]).argmax(-1, keepdim=True)
        rows = {
            "the single sample (shipped K = 1)": ade(scored["single"], scored["truth"], scored["mask"]),
            "the sample nearest to it": scored["ade"].gather(1, scored["feats"][..., -2].argmin(-1, keepdim=True))[
                :, 0
            ],
            "pick: the top-scored sample": scored["ade"].gather(1, pick)[:, 0],
            "mix: the weighted average": ade(
                mix(scored, heads["mix"](scored["vh"], scored["feats"]), slice(None)), scored["truth"], scored["mask"]
            ),
            f"best of the {args.num_samples} (oracle)": scored["ade"].min(-1).values,
        }
    print(f"\n{split} split, ADE at {scenes.model.info.horizon_steps * scenes.model.info.dt:g} s (m), per network")
    print("| prediction | " + " | ".join(networks) + " |")
    print("|---|" + "---|" * len(networks))
    for label, values in rows.items():
        cells = [f"{values[scored['network'] == i].mean():.4f}" for i in range(len(networks))]
        print(f"| {label} | " + " | ".join(cells) + " |")
    print(f"({time.perf_counter() - start:.0f} s in all)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
