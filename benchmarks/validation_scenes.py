"""What the validation-scene benchmarks share: their options, the first scenes of each network, best-of-K sums.

``sample_selection.py``, ``sample_order.py`` and ``attention_use.py`` each score a checkpoint on the first
``--scenes`` scenes of every network of a split (one collated batch list per network); this module holds that
part once. Run the benchmarks themselves, not this file.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from wagdat import metrics
from wagdat.checkpoint import load_predictor, read_checkpoint
from wagdat.data.batch import SceneBatch
from wagdat.evaluate import _metric_inputs, checkpoint_data_settings, network_subsets
from wagdat.train import DatasetBundle, make_collator, make_torch_dataset, open_dataset


def add_scene_arguments(p: argparse.ArgumentParser, *, threads: int) -> None:
    """``--checkpoint --dataset --split --scenes -k --batch-size --threads``, with the benchmarks' defaults."""
    p.add_argument("--checkpoint", type=Path, default=Path("models/wagdat.pt"))
    p.add_argument("--dataset", type=Path, default=Path("data/sumo"))
    p.add_argument("--split", default="val")
    p.add_argument("--scenes", type=int, default=96, help="per network (the first ones of the split)")
    p.add_argument("-k", "--num-samples", type=int, default=20)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--threads", type=int, default=threads)
    p.add_argument("--no-context", action="store_true", help="no context patches (as `wagdat evaluate --no-context`)")


@dataclass
class Scenes:
    """A checkpoint's predictor and the split it is scored on (``collate`` builds its batches, patches included)."""

    model: Any
    data: DatasetBundle
    split: Any
    collate: Callable[[list], SceneBatch]

    def networks(self, scenes: int, batch_size: int) -> Iterator[tuple[str, list[SceneBatch]]]:
        """``(network, batches)`` over the first ``scenes`` scenes of each network, in ``wagdat evaluate``'s order."""
        for net, subset in network_subsets(self.split, scenes):
            loader = torch.utils.data.DataLoader(make_torch_dataset(subset), batch_size=batch_size, collate_fn=list)
            yield net, [self.collate(items) for items in loader]

    def min_ade_fde_sums(
        self,
        batches: list[SceneBatch],
        k: int,
        generator: torch.Generator | None,
        model: Any = None,
        mode: str = "sample",
    ) -> torch.Tensor:
        """Sums of minADE_k and minFDE_k at the full horizon over the agents with a future (float64 ``[2]``), of
        ``model`` (default: the checkpoint's) predicting in ``mode``."""
        model = self.model if model is None else model
        total = torch.zeros(2, dtype=torch.float64)
        for batch in batches:
            samples = model.predict(batch.without_future(), k, generator=generator, mode=mode)  # [B, N, K, T, 3]
            x = _metric_inputs(batch, samples, self.data.dt, self.data.kind)
            d = metrics.min_ade_fde(x.samples, x.truth, x.mask)
            valid = batch.agent_mask.bool() & x.mask.any(-1)
            total += torch.stack([d.min_ade[valid].sum(), d.min_fde[valid].sum()]).double()
        return total


def agents_with_future(batches: list[SceneBatch]) -> int:
    """The agents the best-of-K sums run over."""
    return sum(int((b.agent_mask.bool() & b.future_mask.any(-1)).sum()) for b in batches)


def open_scenes(args: argparse.Namespace) -> Scenes:
    """Load ``args.checkpoint`` and ``args.split`` of ``args.dataset`` (patches as the checkpoint was trained)."""
    torch.set_num_threads(args.threads)
    model = load_predictor(args.checkpoint)
    payload, _ = read_checkpoint(args.checkpoint)
    data = open_dataset(args.dataset)
    use_context = model.info.uses_context and not args.no_context
    collate = make_collator(data.maps, checkpoint_data_settings(payload), use_context=use_context)
    return Scenes(model=model, data=data, split=data.split(args.split), collate=collate)
