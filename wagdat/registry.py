"""Registry of trainable predictor classes, so checkpoints and configs can name them.

A trainable predictor is a ``torch.nn.Module`` that also satisfies ``wagdat.predictor.Predictor`` and
``TrainableModel`` below. Register it with ``@register_model("mm-mlp")``; ``wagdat train`` builds it from a
config file, and ``wagdat.checkpoint.load_predictor`` rebuilds it from a checkpoint.
"""

from __future__ import annotations

import importlib
from typing import Any, Protocol, TypeVar, runtime_checkable

from torch import Tensor

from wagdat.data.batch import SceneBatch
from wagdat.errors import UserError
from wagdat.predictor import PredictorInfo


@runtime_checkable
class TrainableModel(Protocol):
    """What ``wagdat train`` and the checkpoint loader need beyond ``Predictor.predict``.

    - ``from_config(config, extra)``: build a fresh model; ``config`` is the model's section of the training
      config file (or the one stored in a checkpoint), ``extra`` holds what the data provides (``dt``,
      ``history_steps``, ``horizon_steps``, ``context_maps``...) or what ``extra_state`` stored.
    - ``config_dict()``: the full, resolved config (defaults filled in), JSON-serialisable.
    - ``extra_state()``: tensors and plain values beyond the state dict (context maps, normalisers).
    - ``training_loss(batch)``: a dict of scalar loss terms; ``"loss"`` is the one to minimise.
    """

    info: PredictorInfo

    @classmethod
    def from_config(cls, config: dict[str, Any], extra: dict[str, Any]) -> TrainableModel: ...

    def config_dict(self) -> dict[str, Any]: ...

    def extra_state(self) -> dict[str, Any]: ...

    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]: ...


T = TypeVar("T")

_MODELS: dict[str, type] = {}

# Modules whose import registers models; kept lazy so the CLI starts fast.
MODEL_MODULES = ("wagdat.model", "wagdat.baselines")


def register_model(name: str):  # type: ignore[no-untyped-def]
    """Class decorator: ``@register_model("wagdat")``."""

    def deco(cls: type[T]) -> type[T]:
        _MODELS[name] = cls
        return cls

    return deco


def _import_model_modules() -> None:
    for module in MODEL_MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise


def model_class(name: str) -> type:
    """The class registered as ``name``; ``UserError`` lists the known names otherwise."""
    _import_model_modules()
    if name not in _MODELS:
        raise UserError(f"unknown model {name!r} (known: {', '.join(sorted(_MODELS)) or 'none'})")
    return _MODELS[name]


def registered_models() -> list[str]:
    _import_model_modules()
    return sorted(_MODELS)
