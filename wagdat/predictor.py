"""The ``Predictor`` interface at the centre of the project.

Every model, learned or baseline, takes a padded ``SceneBatch`` and returns samples ``[B, N, K, T_f, 3]``
(``layout.POSE_FIELDS``: x, y, heading in the batch's world frame). Offline evaluation, the service and the
co-simulation all call this interface and score with ``wagdat.metrics``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import torch
from torch import Tensor

from wagdat.data.batch import SceneBatch

SampleMode = Literal["sample", "mean"]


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
        generator: torch.Generator | None = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """Predict ``num_samples`` futures per agent.

        Args:
            batch: the observed scenes (``future`` is ignored).
            num_samples: K.
            horizon_steps: steps to predict (default and maximum: ``info.horizon_steps``).
            generator: the source of randomness, for reproducible samples.
            mode: ``"sample"`` draws K samples; ``"mean"`` uses the latent prior's mean (deterministic) and
                repeats it K times.

        Returns:
            [B, N, K, T_f, 3] poses; padding agents hold zeros.
        """
        ...
