"""The checkpoints shipped in models/ load (weights only), predict finite samples, and are all served."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from service.registry import load_registry
from wagdat.checkpoint import load_predictor
from wagdat.data.batch import SceneBatch
from wagdat.data.eth_ucy import FOLDS

MODELS = Path(__file__).resolve().parents[1] / "models"
SHIPPED = sorted(MODELS.glob("*.pt"))


def _scene(history_steps: int, speed: float, dt: float) -> SceneBatch:
    t = torch.arange(history_steps, dtype=torch.float32) * dt
    hist = torch.zeros(1, 2, history_steps, 4)  # two agents walking / driving in parallel
    hist[0, :, :, 0] = t * speed
    hist[0, 1, :, 1] = 3.0
    hist[..., 3] = speed
    return SceneBatch(
        history=hist,
        history_mask=torch.ones(1, 2, history_steps, dtype=torch.bool),
        agent_mask=torch.ones(1, 2, dtype=torch.bool),
        length=torch.full((1, 2), float("nan")),
        width=torch.full((1, 2), float("nan")),
        kind=torch.zeros(1, 2, dtype=torch.int8),
    )


def test_the_expected_models_are_shipped() -> None:
    names = {p.stem for p in SHIPPED}
    assert {"wagdat", "mm-mlp", *(f"wagdat-ped-{f}" for f in FOLDS)} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_model_loads_and_predicts(path: Path) -> None:
    predictor = load_predictor(path)
    info = predictor.info
    if path.stem.startswith("wagdat-ped-"):
        assert (info.kind, info.dt, info.history_steps, info.horizon_steps) == ("pedestrian", 0.4, 8, 12)
    else:
        assert (info.kind, info.dt, info.history_steps, info.horizon_steps) == ("vehicle", 0.5, 4, 10)
    speed = 1.3 if info.kind == "pedestrian" else 10.0
    batch = _scene(info.history_steps, speed, info.dt)
    with torch.inference_mode():
        samples = predictor.predict(batch, 6, generator=torch.Generator().manual_seed(0))
    assert samples.shape == (1, 2, 6, info.horizon_steps, 3) and bool(torch.isfinite(samples).all())
    # Moving forward along +x: every sample ends ahead of the last observed point.
    assert bool((samples[0, :, :, -1, 0] > batch.history[0, :, -1, 0][:, None]).all())


def test_the_service_serves_every_shipped_model() -> None:
    registry = load_registry(MODELS, True, "wagdat")
    assert {p.stem for p in SHIPPED} <= set(registry.models)
    assert registry.default_model == "wagdat"
