"""Which models the service holds: every checkpoint of the model directory plus the builtin baselines.

- Every ``*.pt`` in the model directory is loaded with ``wagdat.checkpoint.load_predictor``; its served name is
  the file's stem (``models/wagdat.pt`` -> ``wagdat``, ``models/wagdat-ped-eth.pt`` -> ``wagdat-ped-eth``), so
  two checkpoints of one architecture never collide; ``architecture`` reports ``info.name``.
- The builtin baselines (``cvm``, ``cvm-s``, ``lr`` from ``wagdat.baselines.builtin_predictors``) are built for
  each distinct (dt, history, horizon, kind) of the loaded checkpoints, or for the vehicle default
  (``DEFAULT_VEHICLE_SETUP``) when none is loaded. The set of the default model keeps the plain names; the set
  of another checkpoint is suffixed with that checkpoint's name (``cvm-wagdat-ped-eth``).
"""

from __future__ import annotations

import logging
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import torch

from service.convert import ConvertedScenes, samples_to_scenes, scenes_to_batch, warmup_scene
from service.schemas import SceneInput
from wagdat.config import SAMPLE_NOISES, SAMPLE_ORDERS, SAMPLE_SELECTS, SampleNoise, SampleOrder, SampleSelect
from wagdat.errors import UserError
from wagdat.predictor import Predictor, PredictorInfo, Randomness

logger = logging.getLogger(__name__)

# dt (s), history steps, horizon steps, kind of the builtin baselines when no checkpoint is loaded.
DEFAULT_VEHICLE_SETUP = (0.5, 4, 10, "vehicle")


class NonFinitePrediction(Exception):
    """The predictor produced NaN or infinite samples for a real agent (inputs outside its range)."""


@dataclass
class ServedModel:
    """One predictor the service answers for.

    Attributes:
        name: the value of ``model`` in a request.
        predictor: the ``wagdat.predictor.Predictor``.
        context_maps: network name -> ``ContextMap`` the predictor carries (empty: none).
        patch_spec: the predictor's ``PatchSpec`` or ``None``.
        source: the checkpoint file, ``None`` for a builtin.
    """

    name: str
    predictor: Predictor
    context_maps: dict[str, Any] = field(default_factory=dict)
    patch_spec: Any = None
    source: Path | None = None

    @property
    def info(self) -> PredictorInfo:
        return self.predictor.info

    @property
    def sample_select(self) -> SampleSelect | None:
        """How the predictor picks its K samples by default (``"iid"``, ``"kmeans"``, ``"kmedoids"``), ``None`` when
        it offers no choice (the baselines); a request's ``sample_select`` may override it only where it is not
        ``None``."""
        value = getattr(self.predictor, "sample_select", None)
        return cast("SampleSelect", value) if value in SAMPLE_SELECTS else None

    @property
    def sample_order(self) -> SampleOrder | None:
        """How the predictor orders each agent's samples (``"draw"``, ``"progress"``), ``None`` when it does not
        say (the baselines: MM-MLP's heads keep their own order)."""
        value = getattr(self.predictor, "sample_order", None)
        return cast("SampleOrder", value) if value in SAMPLE_ORDERS else None

    @property
    def sample_noise(self) -> SampleNoise | None:
        """Where the predictor's prior noise comes from (``"random"``, ``"sobol"``, ``"quantile"``, ``"lattice"``),
        ``None`` when it does not say (the baselines)."""
        value = getattr(self.predictor, "sample_noise", None)
        return cast("SampleNoise", value) if value in SAMPLE_NOISES else None

    def predict_scenes(
        self,
        scenes: list[SceneInput],
        num_samples: int,
        horizon_steps: int,
        seeds: Sequence[tuple[int | None, int]] | None = None,
        sample_select: str | None = None,
        mode: str = "sample",
    ) -> list[dict[str, Any]]:
        """Run the predictor on request scenes (blocking: call it from the inference thread).

        Args:
            scenes: the scenes of one request or of several merged ones, in order.
            seeds: ``(seed, number of scenes)`` per request, in the same order; a seeded request's scenes draw
                their samples one scene after the other from one generator seeded with it, so its samples are
                the same whether it runs alone or merged with others (to float rounding), and unseeded ones
                draw from torch's global generator (``None``: no request is seeded).
            sample_select: overrides the predictor's ``sample_select`` (``None``: its own; only for a model
                whose ``sample_select`` is not ``None``).
            mode: the predictor's ``mode``: ``"sample"`` (K samples) or ``"mean"`` (its single best guess, the
                K = 1 prediction of ``wagdat evaluate``, repeated K times).

        Returns:
            One ``ScenePrediction``-shaped dict per scene, in order.

        Raises:
            NonFinitePrediction: when a real agent's samples hold NaN or infinity.
        """
        converted: ConvertedScenes = scenes_to_batch(scenes, self.info, self.context_maps, self.patch_spec)
        seeds = [(None, len(scenes))] if seeds is None else seeds
        if sum(n for _, n in seeds) != len(scenes):
            raise ValueError(f"seeds cover {sum(n for _, n in seeds)} scenes, the batch holds {len(scenes)}")
        generator: Randomness = None
        if any(seed is not None for seed, _ in seeds):
            per_scene: list[torch.Generator | None] = []
            for seed, n in seeds:
                per_scene.extend([torch.Generator().manual_seed(seed) if seed is not None else None] * n)
            generator = per_scene
        options: dict[str, Any] = {"mode": mode}
        if sample_select is not None:
            if self.sample_select is None:
                raise ValueError(f"model {self.name!r} has no sample selection to override")
            options["sample_select"] = sample_select
        with torch.inference_mode():
            samples = self.predictor.predict(
                converted.batch, num_samples, horizon_steps=horizon_steps, generator=generator, **options
            )
        out = samples_to_scenes(samples, scenes, converted)
        if out is None:
            raise NonFinitePrediction(self.name)
        return out

    def warm_up(self) -> None:
        self.predict_scenes([warmup_scene()], 2, self.info.horizon_steps, [(0, 1)])


@dataclass
class ModelRegistry:
    """The served models by name, and the default one."""

    models: dict[str, ServedModel]
    default_model: str

    def __post_init__(self) -> None:
        if not self.models:
            raise UserError("no model to serve: the model directory holds no checkpoint and no builtin exists")
        if self.default_model not in self.models:
            raise ValueError(f"default model {self.default_model!r} is not among {sorted(self.models)}")

    def get(self, name: str | None) -> ServedModel | None:
        return self.models.get(self.default_model if name is None else name)

    def warm_up(self) -> None:
        for model in self.models.values():
            model.warm_up()


def _context_of(predictor: Predictor, source: Path | None) -> tuple[dict[str, Any], Any]:
    """The predictor's context maps (network -> ``ContextMap``) and ``PatchSpec``, if it reads context.

    A predictor may carry ``context_maps`` (maps) or ``context_maps_state`` (``ContextMap.to_state()`` dicts, as
    ``wagdat.model`` stores them), and ``patch_spec`` as a ``PatchSpec`` or its dict.
    """
    if not predictor.info.uses_context:
        return {}, None
    maps = getattr(predictor, "context_maps", None)
    states = getattr(predictor, "context_maps_state", None)
    spec = getattr(predictor, "patch_spec", None)
    if not (maps or states) or spec is None:
        return {}, None
    from wagdat.data.context import ContextMap, PatchSpec

    try:
        if not maps:
            maps = {name: ContextMap.from_state(state) for name, state in dict(states or {}).items()}
        if isinstance(spec, dict):
            spec = PatchSpec.from_dict(spec)
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{source or predictor.info.name}: unreadable context maps or patch spec ({exc})") from None
    return dict(maps), spec


def _served(name: str, predictor: Predictor, source: Path | None = None) -> ServedModel:
    maps, spec = _context_of(predictor, source)
    return ServedModel(name=name, predictor=predictor, context_maps=maps, patch_spec=spec, source=source)


def load_checkpoints(model_dir: Path, must_exist: bool, only: Collection[str] | None = None) -> dict[str, ServedModel]:
    """Load every ``*.pt`` of ``model_dir`` (sorted by name), or those whose names are in ``only``; ``UserError``
    names a bad file."""
    from wagdat.checkpoint import load_predictor

    if not model_dir.is_dir():
        if must_exist:
            raise UserError(f"model directory {model_dir} (WAGDAT_MODEL_DIR / --model-dir) does not exist")
        logger.warning("model directory %s does not exist: serving the builtin baselines only", model_dir)
        return {}
    models: dict[str, ServedModel] = {}
    for path in sorted(model_dir.glob("*.pt")):
        if only is not None and path.stem not in only:
            continue
        predictor = load_predictor(path)
        if not isinstance(predictor, Predictor):
            raise UserError(f"{path}: the checkpoint's model does not implement the Predictor interface")
        models[path.stem] = _served(path.stem, predictor, path)
        logger.info("loaded %s from %s (version %s)", path.stem, path, predictor.info.version)
    return models


def builtin_models(setups: Iterable[tuple[tuple[float, int, int, str], str | None]]) -> dict[str, ServedModel]:
    """The builtin baselines for each (dt, history, horizon, kind) setup, suffixed by the given owner name."""
    try:
        from wagdat.baselines import builtin_predictors  # type: ignore[attr-defined]
    except ImportError:
        logger.warning("wagdat.baselines.builtin_predictors is not available: no builtin baselines served")
        return {}
    models: dict[str, ServedModel] = {}
    seen: set[tuple[float, int, int, str]] = set()
    for setup, owner in setups:
        if setup in seen:
            continue
        seen.add(setup)
        dt, history_steps, horizon_steps, kind = setup
        for base, predictor in builtin_predictors(dt, history_steps, horizon_steps, kind).items():
            name = base if owner is None else f"{base}-{owner}"
            models[name] = _served(name, predictor)
    return models


def resolve_default(models: dict[str, ServedModel], preferred: str) -> str:
    if preferred in models:
        return preferred
    for name, model in models.items():
        if model.source is not None and model.info.kind == "vehicle":
            return name
    if "cvm" in models:
        return "cvm"
    return next(iter(models))


def load_registry(
    model_dir: Path, must_exist: bool, default_model: str, only: Collection[str] | None = None
) -> ModelRegistry:
    """Everything the service serves: checkpoints of ``model_dir`` (those named in ``only``, when given) and the
    builtin baselines. A name of ``only`` that is neither gives a ``UserError`` listing what there is."""
    checkpoints = load_checkpoints(model_dir, must_exist, only)
    default_ckpt = resolve_default(checkpoints, default_model) if checkpoints else None
    setups: list[tuple[tuple[float, int, int, str], str | None]] = []
    if default_ckpt is not None:
        info = checkpoints[default_ckpt].info
        setups.append(((info.dt, info.history_steps, info.horizon_steps, info.kind), None))
    for name, model in checkpoints.items():
        info = model.info
        setups.append(((info.dt, info.history_steps, info.horizon_steps, info.kind), name))
    if not setups:
        setups.append((DEFAULT_VEHICLE_SETUP, None))
    models = dict(checkpoints)
    for name, model in builtin_models(setups).items():
        models.setdefault(name, model)
    unknown = [n for n in only or () if n not in models]
    if unknown:
        on_disk = sorted(p.stem for p in model_dir.glob("*.pt")) if model_dir.is_dir() else []
        builtins = sorted(n for n, m in models.items() if m.source is None)
        raise UserError(
            f"WAGDAT_MODELS / --models: {', '.join(unknown)} neither a checkpoint of {model_dir} "
            f"(it holds {', '.join(on_disk) or 'none'}) nor a builtin baseline ({', '.join(builtins)})"
        )
    return ModelRegistry(models=models, default_model=resolve_default(models, default_model))
