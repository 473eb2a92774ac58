"""The ``Predictor`` interface at the centre of the project.

Every model, learned or baseline, takes a padded ``SceneBatch`` and returns samples ``[B, N, K, T_f, 3]``
(``layout.POSE_FIELDS``: x, y, heading in the batch's world frame). Offline evaluation, the service and the
co-simulation all call this interface and score with ``wagdat.metrics``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import torch
from torch import Tensor

from wagdat.data.batch import SceneBatch

SampleMode = Literal["sample", "mean"]

# Where a predictor's random draws come from: one generator for the batch (``None``: torch's global one), or one
# per scene of the batch (``None`` entries: the global one). With one per scene, each scene's draws come from its
# own generator in its own shape, so a scene's samples do not depend on the other scenes batched with it: the
# service merges seeded requests into one forward pass that way. Generators live on the CPU whatever the model's
# device: every predictor draws its noise there and moves it (wagdat.qmc's scrambled draws, the baselines' noise),
# so a seed draws the same noise on any device; a generator on a GPU would fail them.
Randomness = torch.Generator | Sequence[torch.Generator | None] | None


def scene_generators(generator: Randomness, batch_size: int) -> Sequence[torch.Generator | None] | None:
    """The per-scene generators of ``generator``, or ``None`` when it is a single one (or ``None``).

    Raises:
        ValueError: a sequence whose length is not the batch size.
    """
    if generator is None or isinstance(generator, torch.Generator):
        return None
    if len(generator) != batch_size:
        raise ValueError(f"one generator per scene expected: got {len(generator)} for {batch_size} scenes")
    return generator


# A standard-normal draw: (shape, generator, dtype) -> tensor of that shape (torch.randn's, or wagdat.qmc's).
NormalDraw = Callable[[tuple[int, ...], torch.Generator | None, torch.dtype], Tensor]


def torch_normals(shape: tuple[int, ...], generator: torch.Generator | None, dtype: torch.dtype) -> Tensor:
    """Independent standard-normal draws (``torch.randn``), as ``NormalDraw``."""
    return torch.randn(shape, generator=generator, dtype=dtype)


def scene_normals(
    generators: Sequence[torch.Generator | None],
    agent_mask: Tensor,
    shape_of: Callable[[int], tuple[int, ...]],
    dtype: torch.dtype = torch.float32,
    draw: NormalDraw = torch_normals,
) -> list[Tensor]:
    """One standard-normal draw per scene: ``draw(shape_of(agents in scene b))`` from ``generators[b]``.

    Args:
        generators: [B] generators (``None``: torch's global one); consecutive scenes may share one, which then
            draws for them in scene order.
        agent_mask: [B, N] real agents.
        shape_of: the draw's shape for a scene with that many real agents.
        dtype: of the draws (on the CPU, where the generators live).
        draw: how a scene's noise is drawn (default ``torch.randn``; ``wagdat.qmc.sobol_normals`` for
            ``latent.sample_noise = "sobol"``).
    """
    counts = agent_mask.bool().sum(dim=1).tolist()
    return [draw(shape_of(c), g, dtype) for c, g in zip(counts, generators, strict=True)]


def agent_normal(generator: Randomness, agent_mask: Tensor, tail: tuple[int, ...], dtype: torch.dtype) -> Tensor:
    """Standard-normal draws ``[B, N, *tail]`` on the CPU: one ``randn`` over the batch for a single generator;
    for per-scene generators each scene's real agents draw ``[n_b, *tail]`` from their own (padding holds 0).
    """
    b, n = agent_mask.shape
    per_scene = scene_generators(generator, b)
    if per_scene is None:
        return torch.randn(b, n, *tail, generator=generator, dtype=dtype)  # type: ignore[arg-type]
    out = torch.zeros(b, n, *tail, dtype=dtype)
    mask = agent_mask.bool().cpu()
    out[mask] = torch.cat(scene_normals(per_scene, mask, lambda c: (c, *tail), dtype))
    return out


@dataclass(frozen=True)
class PredictorInfo:
    """What a client needs to know to call a predictor.

    Attributes:
        name: registry name (``wagdat``, ``cvm``, ``mm-mlp``...).
        kind: the agents it was built for: ``vehicle`` or ``pedestrian``.
        dt: seconds between steps of history and prediction.
        history_steps: T_h, the number of observed steps it uses (more are cut, fewer are masked).
        horizon_steps: T_f, the longest horizon it predicts.
        uses_context: whether it reads context patches.
        version: a content hash of the checkpoint ("builtin" for parameter-free baselines).
    """

    name: str
    kind: str
    dt: float
    history_steps: int
    horizon_steps: int
    uses_context: bool = False
    version: str = "builtin"


@runtime_checkable
class Predictor(Protocol):
    info: PredictorInfo

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """Predict ``num_samples`` futures per agent.

        Args:
            batch: the observed scenes (``future`` is ignored).
            num_samples: K.
            horizon_steps: steps to predict (default and maximum: ``info.horizon_steps``).
            generator: the source of randomness, for reproducible samples: one CPU generator, or one per scene
                (``Randomness``: each scene's samples then do not depend on the rest of the batch, up to float
                rounding).
            mode: ``"sample"`` draws K samples; ``"mean"`` gives the model's one deterministic prediction (for
                a latent model the prior's mean; Social-WaGDAT with ``latent.point_head``: its average of the
                modes and constant velocity) and repeats it K times.

        Returns:
            [B, N, K, T_f, 3] poses; padding agents hold zeros.
        """
        ...
