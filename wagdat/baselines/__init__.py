"""Baseline predictors behind the same ``Predictor`` interface.

Parameter-free ones come from ``builtin_predictors``; importing this package registers the trainable ones
(``mm-mlp``, ``p-lstm``, ``s-lstm``, ``s-gan``) with ``wagdat.registry``.
"""

from __future__ import annotations

from wagdat.baselines.cvm import CVMS, ConstantVelocity
from wagdat.baselines.lr import LinearRegression
from wagdat.baselines.mm_mlp import MMMLP, MMMLPConfig
from wagdat.baselines.plstm import PLSTM
from wagdat.baselines.seq2seq import NoisySeq2Seq, Seq2SeqConfig
from wagdat.baselines.sgan import SGAN, SGANConfig
from wagdat.baselines.slstm import SLSTM, SLSTMConfig
from wagdat.predictor import Predictor

BUILTIN_NAMES = ("cvm", "cvm-s", "lr")


def builtin_predictors(dt: float, history_steps: int, horizon_steps: int, kind: str) -> dict[str, Predictor]:
    """The parameter-free baselines for one setting, by name: ``cvm``, ``cvm-s``, ``lr``.

    Args:
        dt: seconds per step; history_steps: T_h; horizon_steps: T_f; kind: ``vehicle`` or ``pedestrian``.
    """
    return {
        "cvm": ConstantVelocity(dt, history_steps, horizon_steps, kind),
        "cvm-s": CVMS(dt, history_steps, horizon_steps, kind),
        "lr": LinearRegression(dt, history_steps, horizon_steps, kind),
    }


__all__ = [
    "BUILTIN_NAMES",
    "CVMS",
    "MMMLP",
    "ConstantVelocity",
    "LinearRegression",
    "MMMLPConfig",
    "NoisySeq2Seq",
    "PLSTM",
    "SGAN",
    "SGANConfig",
    "SLSTM",
    "SLSTMConfig",
    "Seq2SeqConfig",
    "builtin_predictors",
]
