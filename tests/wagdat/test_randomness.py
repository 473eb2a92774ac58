"""Per-scene generators: a scene's samples do not depend on the scenes batched with it (the service merges seeded
requests on that promise)."""

from __future__ import annotations

from dataclasses import fields

import pytest
import torch

from wagdat.baselines import builtin_predictors
from wagdat.data.batch import SceneBatch
from wagdat.model import SocialWaGDAT
from wagdat.nn.synthetic import synthetic_batch
from wagdat.predictor import Predictor, agent_normal, scene_generators
from wagdat.registry import model_class

EXTRA = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}


def _predictor(name: str) -> Predictor:
    torch.manual_seed(0)
    if name.startswith("wagdat"):
        latent = {
            "wagdat": {},
            "wagdat-kmeans": {"sample_select": "kmeans"},
            "wagdat-sobol": {"sample_select": "kmeans", "sample_noise": "sobol"},
            "wagdat-quantile": {"sample_select": "kmeans", "sample_noise": "quantile"},
        }[name]
        model = SocialWaGDAT.from_config({"variant": "T+C+K", "latent": latent}, EXTRA).eval()
        torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)  # as after training (a fresh head is 0)
        return model
    if name == "p-lstm":
        return model_class(name).from_config({"hidden": 32, "embed": 16, "k_train": 4}, EXTRA).eval()
    return builtin_predictors(0.5, 4, 6, "vehicle")[name]


def _scene(batch: SceneBatch, i: int) -> SceneBatch:
    """Scene ``i`` alone, cut to its real agents (as the service converts a lone request)."""
    real = batch.agent_mask[i].bool()
    out = {}
    for f in fields(batch):
        value = getattr(batch, f.name)
        if value is None:
            out[f.name] = None
        elif f.name == "context_valid":
            out[f.name] = value[i : i + 1]
        else:
            out[f.name] = value[i : i + 1][:, real]
    return SceneBatch(**out)


def _gens(*seeds: int) -> list[torch.Generator | None]:
    return [torch.Generator().manual_seed(s) for s in seeds]


@pytest.mark.parametrize("name", ["wagdat", "wagdat-kmeans", "wagdat-sobol", "wagdat-quantile", "cvm-s", "p-lstm"])
def test_scene_samples_do_not_depend_on_the_batch(name: str) -> None:
    predictor = _predictor(name)
    batch = synthetic_batch(3, 5, 4, 6, generator=torch.Generator().manual_seed(3), spread_m=25.0).without_future()
    assert not bool(batch.agent_mask.all())  # padding inside the merged batch, none in the lone scenes
    merged = predictor.predict(batch, 4, generator=_gens(11, 12, 13))
    for i, seed in enumerate((11, 12, 13)):
        alone = predictor.predict(_scene(batch, i), 4, generator=_gens(seed))
        real = batch.agent_mask[i].bool()
        torch.testing.assert_close(merged[i, real], alone[0], atol=1e-4, rtol=1e-5)
    other = predictor.predict(batch, 4, generator=_gens(11, 99, 13))
    torch.testing.assert_close(other[0], merged[0], atol=1e-5, rtol=0)
    assert not torch.allclose(other[1], merged[1])  # the seed of scene 1 matters, and only to scene 1


def test_one_generator_for_a_lone_scene_is_the_single_generator_draw() -> None:
    """A one-scene batch gives the same samples with ``[g]`` as with ``g``: seeded requests kept theirs."""
    batch = _scene(synthetic_batch(2, 4, 4, 6, generator=torch.Generator().manual_seed(5)).without_future(), 0)
    for name in ("wagdat", "wagdat-sobol", "cvm-s", "p-lstm"):
        predictor = _predictor(name)
        plain = predictor.predict(batch, 3, generator=torch.Generator().manual_seed(8))
        listed = predictor.predict(batch, 3, generator=_gens(8))
        assert torch.equal(plain, listed), name


def test_agent_normal_and_bad_generator_count() -> None:
    mask = torch.tensor([[True, True, False], [True, False, False]])
    noise = agent_normal(_gens(1, 2), mask, (2,), torch.float32)
    assert noise.shape == (2, 3, 2) and bool((noise[~mask] == 0).all())
    torch.testing.assert_close(noise[1, 0], torch.randn(1, 2, generator=torch.Generator().manual_seed(2))[0])
    assert scene_generators(torch.Generator(), 2) is None and scene_generators(None, 2) is None
    with pytest.raises(ValueError, match="one generator per scene"):
        scene_generators(_gens(1), 2)
