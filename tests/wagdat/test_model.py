"""Social-WaGDAT: invariances, masks, gradients, determinism, checkpoints."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import replace

import pytest
import torch

from wagdat.baselines.cvm import ConstantVelocity
from wagdat.checkpoint import load_predictor, save_model
from wagdat.config import ModelConfig
from wagdat.data.batch import SceneBatch
from wagdat.dynamics import STEER_MIN_SPEED, steering_bound
from wagdat.errors import UserError
from wagdat.layout import HEADING, SPEED, XY
from wagdat.model import SocialWaGDAT
from wagdat.nn.decoder import BicycleDecoder
from wagdat.nn.features import rotate
from wagdat.nn.synthetic import synthetic_batch
from wagdat.predictor import Predictor
from wagdat.registry import TrainableModel, model_class
from wagdat.train import _warm_start

EXTRA = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
VARIANTS = ["T+C+K", "T", "T+C", "T+C-noatt", "T+C+K-noatt"]


def _model(variant: str = "T+C+K", **config) -> SocialWaGDAT:
    """A model whose decoder head is non-zero, as after training (a fresh bicycle head is exactly zero)."""
    torch.manual_seed(0)
    model = SocialWaGDAT.from_config({"variant": variant, **config}, EXTRA).eval()
    torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)
    return model


def test_untrained_bicycle_decoder_rolls_on_at_constant_speed() -> None:
    torch.manual_seed(0)
    model = SocialWaGDAT.from_config({"variant": "T+C+K"}, EXTRA).eval()
    t = torch.arange(4, dtype=torch.float32) * 0.5
    history = torch.zeros(1, 1, 4, 4)
    history[..., 0], history[..., 3] = 8.0 * t, 8.0  # along +x at 8 m/s, heading 0
    batch = SceneBatch(
        history=history,
        history_mask=torch.ones(1, 1, 4, dtype=torch.bool),
        agent_mask=torch.ones(1, 1, dtype=torch.bool),
        length=torch.full((1, 1), 4.5),
        width=torch.full((1, 1), 1.8),
        kind=torch.zeros(1, 1, dtype=torch.long),
    )
    out = model.predict(batch, 2, generator=torch.Generator().manual_seed(0))  # [1, 1, 2, 6, 3]
    expected_x = 8.0 * 1.5 + 8.0 * 0.5 * torch.arange(1, 7, dtype=torch.float32)
    torch.testing.assert_close(out[0, 0, :, :, 0], expected_x.expand(2, -1), atol=1e-4, rtol=0)
    torch.testing.assert_close(out[0, 0, :, :, 1:], torch.zeros(2, 6, 2), atol=1e-5, rtol=0)


def _batch(seed: int = 0, **kw) -> SceneBatch:
    g = torch.Generator().manual_seed(seed)
    kw.setdefault("spread_m", 25.0)
    return synthetic_batch(3, 5, 4, 6, generator=g, **kw)


def _seeded(model: SocialWaGDAT, batch: SceneBatch, seed: int = 7, k: int = 3, **kw) -> torch.Tensor:
    return model.predict(batch, k, generator=torch.Generator().manual_seed(seed), **kw)


def test_registered_and_protocols() -> None:
    model = _model()
    assert model_class("wagdat") is SocialWaGDAT
    assert isinstance(model, Predictor) and isinstance(model, TrainableModel)
    assert model.info.name == "wagdat" and model.info.uses_context and model.info.horizon_steps == 6
    assert not _model("T").info.uses_context


@pytest.mark.parametrize("variant", VARIANTS)
def test_shapes_and_padding_zero(variant: str) -> None:
    model, batch = _model(variant), _batch()
    out = _seeded(model, batch, k=4)
    assert out.shape == (3, 5, 4, 6, 3)
    assert torch.isfinite(out).all()
    assert bool((out[~batch.agent_mask] == 0).all())
    heading = out[..., HEADING][batch.agent_mask]
    assert bool(((heading > -math.pi - 1e-6) & (heading <= math.pi + 1e-6)).all())
    assert model.predict(batch, 2, horizon_steps=2).shape == (3, 5, 2, 2, 3)
    with pytest.raises(ValueError, match="horizon_steps"):
        model.predict(batch, 2, horizon_steps=7)


@pytest.mark.parametrize("variant", ["T+C+K", "T+C"])
def test_permutation_equivariance(variant: str) -> None:
    model, batch = _model(variant), _batch(missing_prob=0.0)
    batch = replace(batch, agent_mask=torch.ones_like(batch.agent_mask))  # every slot real
    batch = replace(
        batch, length=torch.nan_to_num(batch.length, nan=4.0), history_mask=torch.ones_like(batch.history_mask)
    )
    perm = torch.tensor([3, 0, 4, 2, 1])
    permuted = SceneBatch(
        history=batch.history[:, perm],
        history_mask=batch.history_mask[:, perm],
        agent_mask=batch.agent_mask[:, perm],
        length=batch.length[:, perm],
        width=batch.width[:, perm],
        kind=batch.kind[:, perm],
        context_history=batch.context_history[:, perm],
        context_valid=batch.context_valid,
    )
    out = model.predict(batch, 2, mode="mean")
    out_p = model.predict(permuted, 2, mode="mean")
    torch.testing.assert_close(out_p, out[:, perm], atol=1e-4, rtol=1e-4)


def test_padding_agents_do_not_change_others() -> None:
    model, batch = _model(), _batch()
    out = _seeded(model, batch)
    b, n = batch.agent_mask.shape

    def pad(t: torch.Tensor, fill: float) -> torch.Tensor:
        extra = torch.full((b, 1, *t.shape[2:]), fill, dtype=t.dtype)
        return torch.cat([t, extra], dim=1)

    padded = SceneBatch(
        history=pad(batch.history, 1e4),  # garbage, masked
        history_mask=pad(batch.history_mask, True),  # even a "valid" mask must not matter for a padding agent
        agent_mask=pad(batch.agent_mask, False),
        length=pad(batch.length, 123.0),
        width=pad(batch.width, 1.0),
        kind=pad(batch.kind, 0),
        context_history=pad(batch.context_history, 7.0),
        context_valid=batch.context_valid,
    )
    out_p = _seeded(model, padded)
    torch.testing.assert_close(out_p[:, :n], out, atol=1e-5, rtol=1e-5)
    assert bool((out_p[:, n] == 0).all())


@pytest.mark.parametrize("variant", ["T+C+K", "T+C"])
def test_rotation_translation_invariance(variant: str) -> None:
    model, batch = _model(variant), _batch()
    angle, shift = 1.1, torch.tensor([37.0, -52.0])
    hist = batch.history.clone()
    hist[..., XY] = rotate(hist[..., XY], torch.tensor(angle)) + shift
    hist[..., HEADING] = hist[..., HEADING] + angle
    moved = replace(batch.without_future(), history=hist)
    out = _seeded(model, batch)
    out_m = _seeded(model, moved)
    real = batch.agent_mask
    expected_xy = rotate(out[..., :2], torch.tensor(angle)) + shift
    torch.testing.assert_close(out_m[..., :2][real], expected_xy[real], atol=2e-3, rtol=1e-4)
    d_heading = torch.remainder(out_m[..., 2] - out[..., 2] - angle + math.pi, 2 * math.pi) - math.pi
    assert float(d_heading[real].abs().max()) < 1e-3


def test_determinism_under_generator() -> None:
    model, batch = _model(), _batch()
    a, b = _seeded(model, batch, seed=1), _seeded(model, batch, seed=1)
    c = _seeded(model, batch, seed=2)
    assert torch.equal(a, b)
    assert not torch.allclose(a, c)
    m1, m2 = model.predict(batch, 3, mode="mean"), model.predict(batch, 3, mode="mean")
    assert torch.equal(m1, m2) and torch.equal(m1[:, :, 0], m1[:, :, 2])


def test_predict_under_inference_mode() -> None:
    model, batch = _model(), _batch()
    with torch.inference_mode():
        out = _seeded(model, batch)
    torch.testing.assert_close(out, _seeded(model, batch))


@pytest.mark.parametrize("variant", VARIANTS)
def test_training_loss_gradients_reach_every_parameter(variant: str) -> None:
    model = _model(variant).train()
    batch = replace(_batch(), context_valid=torch.tensor([True, False, True]))
    out = model.training_loss(batch)
    assert set(out) == {"loss", "l2", "kl", "mmd", "variety", "mode_ce", "point", "steer", "ade"}
    assert all(torch.isfinite(v) for v in out.values())
    out["loss"].backward()
    missing = [n for n, p in model.named_parameters() if p.grad is None or not bool(p.grad.abs().sum() > 0)]
    assert missing == []


MODES = {"latent": {"prior": "modes", "prior_modes": 3}, "loss": {"variety_samples": 3}}


@pytest.mark.parametrize("variant", ["T+C+K", "T"])
def test_mixture_prior_trains_every_parameter(variant: str) -> None:
    model = _model(variant, **MODES).train()
    out = model.training_loss(_batch())
    assert all(torch.isfinite(v) for v in out.values()) and float(out["mode_ce"].detach()) > 0
    out["loss"].backward()
    missing = [n for n, p in model.named_parameters() if p.grad is None or not bool(p.grad.abs().sum() > 0)]
    assert missing == [] and model.prior.net[-1].weight.grad.abs().sum() > 0


def test_mixture_kl_bound_takes_the_nearest_or_the_winning_mode() -> None:
    kl = {}
    for assignment in ("posterior", "winner"):
        model = _model("T", latent=MODES["latent"], loss={**MODES["loss"], "mode_assignment": assignment}).train()
        torch.manual_seed(5)
        kl[assignment] = float(model.training_loss(_batch())["kl"].detach())
    assert kl["winner"] > kl["posterior"] > 0  # the minimum over modes is below the winner's (3 random modes)


def test_free_bits_floor_each_dimension_and_stop_its_pull() -> None:
    batch = _batch()
    plain = _model("T").train()
    torch.manual_seed(5)
    kl_plain = plain.training_loss(batch)["kl"]
    floor = 0.5
    free = _model("T", loss={"kl_free_bits": floor}).train()
    torch.manual_seed(5)
    kl_free = free.training_loss(batch)["kl"]
    dims = free.config.latent.latent_dim
    # A fresh model's posterior and prior sit close: most dimensions carry less than the floor.
    assert float(kl_plain.detach()) < floor * dims <= float(kl_free.detach())
    kl_free.backward()
    flat = [p.grad for p in free.posterior.parameters() if p.grad is not None and bool(p.grad.abs().sum() > 0)]
    kl_plain.backward()
    pulled = [p.grad for p in plain.posterior.parameters() if p.grad is not None and bool(p.grad.abs().sum() > 0)]
    assert pulled and len(flat) < len(pulled)  # the floored dimensions send no gradient
    with pytest.raises(UserError, match="kl_free_bits needs a single-Gaussian prior"):
        _model("T", latent=MODES["latent"], loss={"kl_free_bits": 0.1})


def test_mixture_prior_samples_visit_the_modes_by_weight() -> None:
    model = _model("T", **MODES)
    head = model.prior.net[-1]
    with torch.no_grad():  # mode weights and means apart, variances at the clamp's floor (std exp(-5))
        head.weight.mul_(10.0)
        head.bias[3:].view(3, 2, -1)[:, 1] = -100.0
    batch = _batch()
    means = model.predict(batch, 2, mode="mean")
    six = _seeded(model, batch, k=6)
    agent = batch.agent_mask
    gap = lambda i, ref: float((six[:, :, i] - ref)[agent].abs().amax())  # noqa: E731
    assert gap(0, means[:, :, 0]) < 0.2 and gap(3, means[:, :, 0]) < 0.2  # the likeliest mode, again after 3
    assert gap(1, means[:, :, 0]) > 2.0 and gap(2, means[:, :, 0]) > 2.0 and gap(2, six[:, :, 1]) > 2.0
    torch.testing.assert_close(means[:, :, 1], means[:, :, 0])


POINT = {"latent": {**MODES["latent"], "point_head": True}, "loss": MODES["loss"]}


def test_point_head_trains_on_its_own_term_alone() -> None:
    model = _model("T", **POINT).train()
    torch.manual_seed(5)
    out = model.training_loss(_batch())
    assert float(out["point"].detach()) > 0
    head = {n for n, _ in model.named_parameters() if n.startswith("point_head.")}
    out["point"].backward(retain_graph=True)
    reached = {n for n, p in model.named_parameters() if p.grad is not None and bool(p.grad.abs().sum() > 0)}
    assert reached == head  # its inputs are detached: nothing else learns from it
    model.zero_grad(set_to_none=True)
    (out["loss"] - out["point"]).backward()  # point_weight 1: everything but the point term
    assert all(p.grad is None or not bool(p.grad.any()) for n, p in model.named_parameters() if n in head)


def test_point_head_averages_the_modes_and_constant_velocity_and_leaves_samples_alone() -> None:
    model = _model("T", **POINT)
    with torch.no_grad():  # modes apart, variances at the clamp's floor; the head's weights uniform
        model.prior.net[-1].weight.mul_(10.0)
        model.prior.net[-1].bias[3:].view(3, 2, -1)[:, 1] = -100.0
        model.point_head[-1].weight.zero_()
        model.point_head[-1].bias.zero_()
        model.point_head[-1].bias[3] = -100.0  # the constant-velocity candidate off: the modes' plain mean
    batch, agent = _batch(), _batch().agent_mask
    three = _seeded(model, batch, k=3)  # one sample per mode
    point = model.predict(batch, 2, mode="mean")
    gap = float((point[:, :, 0, :, :2] - three[..., :2].mean(2))[agent].abs().amax())
    assert gap < 0.05 and float((three[:, :, 0] - three[:, :, 1])[agent].abs().amax()) > 2.0
    torch.testing.assert_close(point[:, :, 1], point[:, :, 0])
    with torch.no_grad():  # all weight on one mode: the point prediction is that mode's trajectory
        model.point_head[-1].bias[1] = 100.0
    one = model.predict(batch, 1, mode="mean")[:, :, 0]
    nearest = min(float((one - three[:, :, i])[agent][..., :2].abs().amax()) for i in range(3))
    assert nearest < 0.05
    with torch.no_grad():  # all weight on the last candidate: the constant-velocity baseline's trajectory
        model.point_head[-1].bias[3] = 1000.0
    cv = ConstantVelocity(EXTRA["dt"], EXTRA["history_steps"], EXTRA["horizon_steps"], "vehicle").predict(batch, 1)
    straight = model.predict(batch, 1, mode="mean")
    assert float((straight - cv)[agent][..., :2].abs().amax()) < 1e-3
    torch.testing.assert_close(_seeded(model, batch, k=3), three)  # sampling ignores the head


def test_point_head_needs_the_mixture_and_the_variety_term() -> None:
    with pytest.raises(UserError, match="point_head needs latent.prior"):
        ModelConfig.from_dict({"latent": {"point_head": True}})
    with pytest.raises(UserError, match="variety_weight must be > 0"):
        ModelConfig.from_dict({"latent": POINT["latent"], "loss": {"variety_weight": 0.0}})


def test_euclidean_variety_is_at_most_the_root_of_the_squared_one() -> None:
    # Same draws: the best mean distance <= the best-MSE sample's mean distance <= the root of its MSE.
    losses = {}
    for distance in ("squared", "euclidean"):
        model = _model("T", loss={"variety_distance": distance}).train()
        torch.manual_seed(5)
        losses[distance] = float(model.training_loss(_batch())["variety"].detach())
    assert 0 < losses["euclidean"] <= math.sqrt(losses["squared"]) + 1e-6
    assert losses["euclidean"] != pytest.approx(losses["squared"])


def test_variety_final_weight_adds_the_last_steps_error() -> None:
    # One variety sample: it always wins, so the term is its mean error plus w times its final one (linear in w).
    terms = {}
    for weight in (0.0, 1.0, 2.0):
        model = _model(
            "T", loss={"variety_samples": 1, "variety_distance": "euclidean", "variety_final_weight": weight}
        )
        torch.manual_seed(5)
        terms[weight] = float(model.train().training_loss(_batch())["variety"].detach())
    assert terms[1.0] > terms[0.0] > 0
    assert terms[2.0] - terms[0.0] == pytest.approx(2 * (terms[1.0] - terms[0.0]), rel=1e-4)


def test_variety_early_weight_is_a_weighted_mean_over_the_steps() -> None:
    # One sample, every future step observed: each agent's term is sum_t e_t (1 + w r_t) / (T + w sum_t r_t) with
    # r falling linearly from 1 to 0, so term(w) * (T + w T / 2) is linear in w; and the untrained model's errors
    # grow with the horizon, so weighing the early steps more lowers the term.
    batch = _batch(missing_prob=0.0)
    steps = batch.future_mask.shape[-1]
    terms = {}
    for weight in (0.0, 1.0, 3.0):
        model = _model(
            "T", loss={"variety_samples": 1, "variety_distance": "euclidean", "variety_early_weight": weight}
        )
        torch.manual_seed(5)
        terms[weight] = float(model.train().training_loss(batch)["variety"].detach())
    scaled = {w: term * (steps + w * steps / 2) for w, term in terms.items()}
    assert scaled[3.0] - scaled[0.0] == pytest.approx(3 * (scaled[1.0] - scaled[0.0]), rel=1e-4)
    assert terms[3.0] < terms[1.0] < terms[0.0]
    with pytest.raises(UserError, match="variety_early_weight"):
        ModelConfig.from_dict({"loss": {"variety_early_weight": -1.0}})


def test_variety_steps_scores_the_first_steps_alone() -> None:
    # One sample, every future step observed: with N steps the term is the mean error over the first N, which the
    # untrained model keeps below the whole horizon's (its errors grow with the horizon); N = 1 is the first step's.
    batch = _batch(missing_prob=0.0)
    terms = {}
    for n in (0, 1, 2, 100):
        model = _model("T", loss={"variety_samples": 1, "variety_distance": "euclidean", "variety_steps": n})
        torch.manual_seed(5)
        terms[n] = float(model.train().training_loss(batch)["variety"].detach())
    assert 0 < terms[1] < terms[2] < terms[0] and terms[100] == pytest.approx(terms[0], rel=1e-6)
    model = _model("T", loss={"variety_samples": 1, "variety_distance": "euclidean", "variety_steps": 1})
    torch.manual_seed(5)
    model.train().training_loss(batch)["loss"].backward()
    assert all(p.grad is not None for p in model.decoder.parameters())
    for bad in (-1, 1.5):
        with pytest.raises(UserError, match="variety_steps"):
            ModelConfig.from_dict({"loss": {"variety_steps": bad}})


def test_kinematic_skip_starts_as_the_plain_decoder_and_keeps_the_invariances() -> None:
    plain, batch = _model(), _batch()
    skip = _model(decoder={"kinematic_skip": True})
    missing = skip.load_state_dict(plain.state_dict(), strict=False).missing_keys
    assert sorted(missing) == ["kinematic_skip.bias", "kinematic_skip.weight"]
    torch.testing.assert_close(_seeded(skip, batch), _seeded(plain, batch))  # zero-initialised: a warm start
    torch.nn.init.normal_(skip.kinematic_skip.weight, std=0.3)
    out = _seeded(skip, batch)
    assert not torch.allclose(out, _seeded(plain, batch), atol=1e-3)
    # The features are in each agent's t0 frame: moving the scene moves the samples with it.
    angle, shift = 0.7, torch.tensor([-20.0, 45.0])
    hist = batch.history.clone()
    hist[..., XY] = rotate(hist[..., XY], torch.tensor(angle)) + shift
    hist[..., HEADING] = hist[..., HEADING] + angle
    out_m = _seeded(skip, replace(batch.without_future(), history=hist))
    real = batch.agent_mask
    expected = rotate(out[..., :2], torch.tensor(angle)) + shift
    torch.testing.assert_close(out_m[..., :2][real], expected[real], atol=2e-3, rtol=1e-4)
    skip.train().training_loss(batch)["loss"].backward()
    assert bool(skip.kinematic_skip.weight.grad.abs().sum() > 0)


@pytest.mark.parametrize("own_decoder", [False, True])
def test_the_single_sample_reads_the_kinematic_skip_where_it_goes_through_the_main_decoder(own_decoder: bool) -> None:
    # As training decodes it: the point latent through the main decoder (with the skip), or its own decoder (without).
    latent = {"point_latent": True, "point_decoder": own_decoder}
    model, batch = _model(decoder={"kinematic_skip": True}, latent=latent), _batch()
    assert model.kinematic_skip is not None
    before = model.predict(batch, 2, mode="mean")
    torch.nn.init.normal_(model.kinematic_skip.weight, std=0.3)
    after = model.predict(batch, 2, mode="mean")
    assert torch.allclose(after, before) == own_decoder


def test_padding_never_reaches_the_loss() -> None:
    model = _model().train()
    batch = _batch()
    pad = ~batch.agent_mask
    poisoned = replace(
        batch,
        history=torch.where(pad[..., None, None], torch.nan, batch.history),
        future=torch.where(pad[..., None, None], torch.nan, batch.future),
        future_mask=batch.future_mask | pad[..., None],
        history_mask=batch.history_mask | pad[..., None],
        length=torch.where(pad, torch.nan, batch.length),
    )
    torch.manual_seed(3)
    ref = model.training_loss(batch)
    torch.manual_seed(3)
    out = model.training_loss(poisoned)
    for key in ref:
        torch.testing.assert_close(out[key], ref[key])


def test_variety_term_off_in_paper_preset() -> None:
    torch.manual_seed(0)
    model = SocialWaGDAT(ModelConfig.paper(), dt=0.5, history_steps=4, horizon_steps=6)
    out = model.training_loss(_batch())
    assert float(out["variety"].detach()) == 0.0 and model.prior is None
    assert ModelConfig.vehicles().loss.variety_weight > 0


def test_history_cut_and_horizon_prefix() -> None:
    model = _model()
    long = _batch(seed=3)
    g = torch.Generator().manual_seed(3)
    longer = synthetic_batch(3, 5, 6, 6, generator=g, spread_m=25.0)
    cut = replace(
        longer.without_future(),
        history=longer.history[:, :, 2:],
        history_mask=longer.history_mask[:, :, 2:],
        context_history=longer.context_history[:, :, 2:],
    )
    torch.testing.assert_close(_seeded(model, longer), _seeded(model, cut))
    full = _seeded(model, long)
    torch.testing.assert_close(_seeded(model, long, horizon_steps=3), full[:, :, :, :3])


def test_attention_weights_exposed() -> None:
    model, batch = _model(), _batch()
    model.predict(batch, 1, mode="mean")
    att = model.attention_weights["history"]
    topo = att["topological"]
    cfg = model.config.graph
    assert len(topo) == cfg.gdat_rounds
    assert topo[0].shape == (3, 4, cfg.gdat_heads, 5, 5)
    node_valid = (batch.history_mask & batch.agent_mask[..., None]).transpose(1, 2)  # [B, T, N]
    sums = topo[0].sum(-1)  # [B, T, H, N]
    v = node_valid[:, :, None, :].expand_as(sums)
    torch.testing.assert_close(sums[v], torch.ones_like(sums[v]))
    assert bool((sums[~v] == 0).all())
    assert att["temporal"].shape == (3, 5, cfg.temporal_heads, 4)


def test_full_model_without_attention_keeps_the_bicycle_and_equal_coefficients() -> None:
    full, noatt, batch = _model(), _model("T+C+K-noatt"), _batch()
    assert isinstance(noatt.decoder, BicycleDecoder) and not noatt.config.uses_attention
    # Every parameter of the ablation is one of the full model's, same shape: --init-from loads them all.
    shapes = {name: p.shape for name, p in full.named_parameters()}
    own = dict(noatt.named_parameters())
    assert own and all(shapes.get(name) == p.shape for name, p in own.items())
    assert {n for n in shapes if "raw_lambda" in n or "raw_mu" in n} and not {n for n in own if "raw_" in n}
    noatt.predict(batch, 1, mode="mean")
    att = noatt.attention_weights["history"]
    for alpha in att["topological"]:  # [B, T, H, N, N]: each valid row equal over its neighbours
        row_max = alpha.amax(-1, keepdim=True)
        support = alpha > 0
        torch.testing.assert_close(alpha[support], row_max.expand_as(alpha)[support])
    weights = att["temporal"]
    assert torch.allclose(weights[weights > 0], weights.amax(-1, keepdim=True).expand_as(weights)[weights > 0])
    with pytest.raises(ValueError, match="bicycle decoder"):
        ModelConfig.pedestrians("T+C+K-noatt")


def test_checkpoint_round_trip(tmp_path) -> None:
    model = SocialWaGDAT.from_config(
        {"variant": "T+C+K", "graph": {"gdat_rounds": 1}},
        {**EXTRA, "context_maps": {"roundabout": {"density": torch.ones(2, 2), "resolution": 1.0}}},
    )
    path = tmp_path / "m.pt"
    save_model(path, "wagdat", model, meta={"note": "test"})
    loaded = load_predictor(path)
    assert isinstance(loaded, SocialWaGDAT)
    assert loaded.config == model.config and loaded.info.version != "builtin"
    assert torch.equal(loaded.context_maps_state["roundabout"]["density"], torch.ones(2, 2))
    batch = _batch()
    torch.testing.assert_close(_seeded(loaded, batch), _seeded(model.eval(), batch), atol=0, rtol=0)


def test_pedestrian_model() -> None:
    torch.manual_seed(0)
    model = SocialWaGDAT.from_config({}, {"dt": 0.4, "history_steps": 4, "horizon_steps": 6, "kind": "pedestrian"})
    assert model.config.decoder_kind == "displacement" and model.info.kind == "pedestrian"
    batch = _batch(speed_mps=1.3, spread_m=8.0)
    assert torch.isfinite(model.training_loss(batch)["loss"])
    assert model.predict(batch, 2).shape == (3, 5, 2, 6, 3)


def test_bad_config_and_extra() -> None:
    with pytest.raises(UserError, match="decoder: unknown key"):
        SocialWaGDAT.from_config({"decoder": {"hiden": 3}}, EXTRA)
    with pytest.raises(UserError, match="variant"):
        SocialWaGDAT.from_config({"variant": "X"}, EXTRA)
    with pytest.raises(UserError, match="substeps"):
        SocialWaGDAT.from_config({"decoder": {"substeps": 0}}, EXTRA)
    with pytest.raises(KeyError, match="dt"):
        SocialWaGDAT.from_config({}, {"history_steps": 4, "horizon_steps": 6})
    cfg = ModelConfig.pedestrians()
    assert ModelConfig.from_dict(cfg.to_dict()) == cfg


def _older_checkpoint(tmp_path, model: SocialWaGDAT, version: int, removed: tuple[str, ...]):
    """Save ``model``, then rewrite the file as format ``version`` without the decoder options ``removed``."""
    save_model(tmp_path / "new.pt", "wagdat", model)
    payload = torch.load(tmp_path / "new.pt", weights_only=True)
    for key in removed:
        del payload["config"]["decoder"][key]
    payload["format_version"] = version
    torch.save(payload, tmp_path / f"v{version}.pt")
    return load_predictor(tmp_path / f"v{version}.pt")


def test_version_1_checkpoint_keeps_the_centre_reference(tmp_path) -> None:
    # Saved before decoder.reference_point existed: the model was trained integrating the centre, and must still
    # decode that way (the new default, rear_axle, would move its samples).
    decoder = {"reference_point": "centre", "steer_rate_bound": "fixed"}
    model = SocialWaGDAT.from_config({"variant": "T+C+K", "decoder": decoder}, EXTRA)
    torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)
    loaded = _older_checkpoint(tmp_path, model, 1, ("reference_point", "steer_rate_bound"))
    assert isinstance(loaded, SocialWaGDAT) and loaded.config.decoder.reference_point == "centre"
    assert loaded.config.decoder.steer_rate_bound == "fixed"
    batch = _batch()
    torch.testing.assert_close(_seeded(loaded, batch), _seeded(model.eval(), batch), atol=0, rtol=0)
    assert SocialWaGDAT.from_config({"variant": "T+C+K"}, EXTRA).config.decoder.reference_point == "rear_axle"


def test_version_2_checkpoint_keeps_the_fixed_steering_rate_bound(tmp_path) -> None:
    # Saved before decoder.steer_rate_bound existed: trained with the fixed bound, it must keep decoding so.
    model = SocialWaGDAT.from_config({"variant": "T+C+K", "decoder": {"steer_rate_bound": "fixed"}}, EXTRA)
    torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)
    torch.nn.init.normal_(model.decoder.core.head.bias, std=0.5)
    loaded = _older_checkpoint(tmp_path, model, 2, ("steer_rate_bound",))
    assert torch.load(tmp_path / "new.pt", weights_only=True)["format_version"] == 3
    assert isinstance(loaded, SocialWaGDAT) and loaded.config.decoder.steer_rate_bound == "fixed"
    batch = _batch()
    batch.history[..., SPEED] = 20.0  # fast: where the two bounds differ
    torch.testing.assert_close(_seeded(loaded, batch), _seeded(model.eval(), batch), atol=0, rtol=0)
    new = SocialWaGDAT.from_config({"variant": "T+C+K"}, EXTRA)
    assert new.config.decoder.steer_rate_bound == "lateral_jerk"
    new.load_state_dict(model.state_dict())
    assert not torch.allclose(_seeded(new.eval(), batch), _seeded(loaded, batch))


def test_yaw_rate_bound_from_config_holds_for_the_samples_and_survives_a_checkpoint(tmp_path) -> None:
    decoder = {"max_lateral_accel_mps2": 8.0, "max_steer_rate_rps": 2.0, "max_yaw_rate_rps": 1.0}
    bounded = SocialWaGDAT.from_config({"variant": "T+C+K", "decoder": decoder}, EXTRA)
    with torch.no_grad():  # hard left at a constant speed, every sample
        bounded.decoder.core.head.bias.copy_(torch.tensor([0.0, 3.0]))
    free = SocialWaGDAT.from_config({"variant": "T+C+K", "decoder": {**decoder, "max_yaw_rate_rps": 0.0}}, EXTRA)
    free.load_state_dict(bounded.state_dict())
    batch = _batch()
    batch.history[..., SPEED] = 6.0  # where 8 m/s^2 would allow 1.33 rad/s
    yaw = {}
    for name, model in (("bounded", bounded.eval()), ("free", free.eval())):
        out = _seeded(model, batch, k=4)[batch.agent_mask]  # [M, K, T, 3]
        steps = torch.diff(out[..., HEADING], dim=-1)
        yaw[name] = float((torch.remainder(steps + math.pi, 2 * math.pi) - math.pi).abs().max()) / 0.5
    assert yaw["bounded"] <= 1.0 + 1e-5 < 1.1 < yaw["free"]
    save_model(tmp_path / "m.pt", "wagdat", bounded)
    loaded = load_predictor(tmp_path / "m.pt")
    assert isinstance(loaded, SocialWaGDAT) and loaded.config.decoder.max_yaw_rate_rps == 1.0
    torch.testing.assert_close(_seeded(loaded, batch), _seeded(bounded, batch), atol=0, rtol=0)
    assert SocialWaGDAT.from_config({"variant": "T+C+K"}, EXTRA).decoder.max_yaw_rate is None  # default: none
    with pytest.raises(UserError, match="max_yaw_rate_rps"):
        SocialWaGDAT.from_config({"decoder": {"max_yaw_rate_rps": -1.0}}, EXTRA)


def test_learned_initial_steering_from_config_round_trips_and_old_files_load_without_it(tmp_path) -> None:
    model = SocialWaGDAT.from_config({"variant": "T+C+K", "decoder": {"initial_steer_offset_rad": 0.3}}, EXTRA)
    assert model.decoder.initial_steer is not None
    torch.nn.init.normal_(model.decoder.initial_steer.weight, std=1.0)
    batch = _batch()
    save_model(tmp_path / "m.pt", "wagdat", model)
    loaded = load_predictor(tmp_path / "m.pt")
    assert isinstance(loaded, SocialWaGDAT) and loaded.config.decoder.initial_steer_offset_rad == 0.3
    torch.testing.assert_close(_seeded(loaded, batch), _seeded(model.eval(), batch), atol=0, rtol=0)
    # A file saved before the option (no key, no head) loads without the head, as it was trained.
    _older_checkpoint(tmp_path, SocialWaGDAT.from_config({"variant": "T+C+K"}, EXTRA), 3, ())  # writes v3.pt
    payload = torch.load(tmp_path / "v3.pt", weights_only=True)
    del payload["config"]["decoder"]["initial_steer_offset_rad"]
    torch.save(payload, tmp_path / "v3.pt")
    old = load_predictor(tmp_path / "v3.pt")
    assert isinstance(old, SocialWaGDAT) and old.decoder.initial_steer is None
    with pytest.raises(UserError, match="initial_steer_offset_rad"):
        SocialWaGDAT.from_config({"decoder": {"initial_steer_offset_rad": -0.1}}, EXTRA)


@pytest.mark.parametrize("method", ["kmeans", "kmedoids"])
def test_selection_keeps_k_of_the_candidate_draws_and_leaves_the_mean_alone(tmp_path, method: str) -> None:
    iid = _model()
    km = _model(latent={"sample_select": method, "sample_candidates": 2.5})
    assert km.candidate_count(4) == 10 and iid.candidate_count(4) == 4 and km.candidate_count(1) == 3
    batch = _batch()
    candidates = _seeded(iid, batch, k=10)  # the same generator draws the same 10 prior samples
    kept = _seeded(km, batch, k=4)
    assert kept.shape == (*candidates.shape[:2], 4, *candidates.shape[3:])
    agent = batch.agent_mask.bool()
    hits = (kept[agent].flatten(2)[:, :, None] == candidates[agent].flatten(2)[:, None]).all(-1)  # [M, 4, 10]
    assert bool((hits.sum(-1) == 1).all()) and bool((hits.sum(1) <= 1).all())  # 4 distinct candidates each
    assert not torch.equal(kept, candidates[:, :, :4])  # not merely the first draws
    assert bool((kept[~agent] == 0).all())
    torch.testing.assert_close(km.predict(batch, 2, mode="mean"), iid.predict(batch, 2, mode="mean"), atol=0, rtol=0)
    # The setting travels with the checkpoint; a file without it samples i.i.d. as before.
    save_model(tmp_path / "km.pt", "wagdat", km)
    loaded = load_predictor(tmp_path / "km.pt")
    assert isinstance(loaded, SocialWaGDAT) and loaded.config.latent.sample_select == method
    torch.testing.assert_close(_seeded(loaded, batch, k=4), kept, atol=0, rtol=0)
    payload = torch.load(tmp_path / "km.pt", weights_only=True)
    del payload["config"]["latent"]["sample_select"], payload["config"]["latent"]["sample_candidates"]
    torch.save(payload, tmp_path / "old.pt")
    old = load_predictor(tmp_path / "old.pt")
    assert isinstance(old, SocialWaGDAT) and old.candidate_count(4) == 4
    bad_values = (
        {"sample_select": "nms"},
        {"sample_candidates": 0.5},
        {"sample_candidates": 5},
        {"sample_candidates": "2"},
    )
    for bad in bad_values:
        with pytest.raises(UserError, match=next(iter(bad))):
            SocialWaGDAT.from_config({"latent": bad}, EXTRA)


def test_a_call_may_override_the_sample_selection_either_way() -> None:
    iid = _model()
    km = _model(latent={"sample_select": "kmeans", "sample_candidates": 2.5})
    batch = _batch()
    assert (iid.sample_select, km.sample_select) == ("iid", "kmeans")
    assert km.candidate_count(4, "iid") == 4 and iid.candidate_count(4, "kmeans") == 8  # iid's default 2.0
    # The same weights and generator: the override gives what the other setting gives, sample for sample.
    torch.testing.assert_close(_seeded(km, batch, k=4, sample_select="iid"), _seeded(iid, batch, k=4), atol=0, rtol=0)
    as_km = _model(latent={"sample_select": "kmeans"})
    torch.testing.assert_close(_seeded(iid, batch, k=4, sample_select="kmeans"), _seeded(as_km, batch, k=4))
    assert not torch.equal(_seeded(iid, batch, k=4, sample_select="kmeans"), _seeded(iid, batch, k=4))
    as_kmedoids = _model(latent={"sample_select": "kmedoids", "sample_candidates": 2.5})
    by_kmedoids = _seeded(km, batch, k=4, sample_select="kmedoids")
    torch.testing.assert_close(by_kmedoids, _seeded(as_kmedoids, batch, k=4), atol=0, rtol=0)
    torch.testing.assert_close(_seeded(as_kmedoids, batch, k=4, sample_select="kmeans"), _seeded(km, batch, k=4))
    with pytest.raises(ValueError, match="sample_select"):
        iid.predict(batch, 2, sample_select="nms")  # type: ignore[arg-type]


def _drive_latent_axis(model: SocialWaGDAT, axis: int) -> None:
    """Make latent ``axis`` the one that drives the decoder, for every agent (its input weights 500x the others')."""
    zdim = model.config.latent.latent_dim
    with torch.no_grad():
        model.decoder.core.gru.weight_ih_l0[:, -zdim:].mul_(0.1)
        model.decoder.core.gru.weight_ih_l0[:, -zdim + axis].mul_(50.0)


def _assert_design_on_axis(plain: torch.Tensor, designed: torch.Tensor, axis: int) -> None:
    """``designed [M, S, Z]`` is ``plain`` with column ``axis`` replaced by the S design points in its rank order."""
    from wagdat.qmc import quantile_points

    design = quantile_points(plain.shape[1]).to(designed.dtype)
    others = [d for d in range(plain.shape[-1]) if d != axis]
    for m in range(plain.shape[0]):
        torch.testing.assert_close(designed[m, :, axis].sort().values, design, atol=0, rtol=0)
        assert torch.equal(designed[m, :, axis].argsort(), plain[m, :, axis].argsort())  # paired as drawn
        assert torch.equal(designed[m][:, others], plain[m][:, others])


def _record_prior_noise(monkeypatch) -> list[torch.Tensor]:
    """The list every later ``predict`` call appends its prior draws' noise ``[M, S, Z]`` to."""
    from wagdat import model as model_module

    drawn: list[torch.Tensor] = []
    real = model_module.reparameterize
    monkeypatch.setattr(model_module, "reparameterize", lambda m, lv, n: drawn.append(n) or real(m, lv, n))
    return drawn


def test_quantile_noise_puts_the_design_on_each_agents_principal_latent_axis(monkeypatch) -> None:
    """``latent.sample_noise = "quantile"``: the Sobol' draws, with each agent's most decoder-sensitive latent axis
    (input weight norm x prior standard deviation) set to the fixed design; the other axes as drawn."""
    sobol, quantile = _model(latent={"sample_noise": "sobol"}), _model(latent={"sample_noise": "quantile"})
    zdim = quantile.config.latent.latent_dim
    _drive_latent_axis(quantile, 5)
    sobol.load_state_dict(quantile.state_dict())
    logvar = torch.zeros(3, 4, zdim)
    assert quantile._principal_latent_axis(logvar).tolist() == [5, 5, 5]
    logvar[1, :, 9] = 12.0  # a prior 400x wider along axis 9 for the second agent
    assert quantile._principal_latent_axis(logvar).tolist() == [5, 9, 5]
    drawn = _record_prior_noise(monkeypatch)
    batch = _batch()
    a, b = _seeded(sobol, batch, k=8), _seeded(quantile, batch, k=8)
    plain, designed = drawn
    assert not torch.equal(a, b)
    assert plain.shape == designed.shape == (int(batch.agent_mask.sum()), 8, zdim)
    _assert_design_on_axis(plain, designed, 5)
    torch.testing.assert_close(_seeded(quantile, batch, k=8), b, atol=0, rtol=0)  # reproducible with the seed
    with pytest.raises(UserError, match="single-Gaussian prior"):
        SocialWaGDAT.from_config({"latent": {"prior": "modes", "sample_noise": "quantile"}}, EXTRA)


def test_lattice_noise_designs_each_agents_two_most_sensitive_latent_axes(monkeypatch) -> None:
    """``latent.sample_noise = "lattice"``: the quantile noise's draws with the second most decoder-sensitive axis set
    to the design as well, paired with the first by the lattice; every other axis as drawn."""
    from wagdat.qmc import with_lattice_axes

    quantile, lattice = _model(latent={"sample_noise": "quantile"}), _model(latent={"sample_noise": "lattice"})
    zdim = lattice.config.latent.latent_dim
    _drive_latent_axis(lattice, 5)
    with torch.no_grad():
        lattice.decoder.core.gru.weight_ih_l0[:, -zdim + 11].mul_(20.0)  # axis 11 the second most sensitive
    quantile.load_state_dict(lattice.state_dict())
    logvar = torch.zeros(3, 4, zdim)
    logvar[1, :, 9] = 12.0  # the second agent's prior 400x wider along axis 9: its first axis
    assert lattice._latent_axes(logvar, 2).tolist() == [[5, 11], [9, 5], [5, 11]]
    assert lattice._latent_axes(logvar, 1)[:, 0].tolist() == lattice._principal_latent_axis(logvar).tolist()
    drawn = _record_prior_noise(monkeypatch)
    batch = _batch()
    a, b = _seeded(quantile, batch, k=8), _seeded(lattice, batch, k=8)
    by_quantile, by_lattice = drawn
    assert not torch.equal(a, b)
    axes = torch.tensor([[5, 11]]).expand(by_quantile.shape[0], 2)
    # the same Sobol' draws and the same first axis: the lattice's noise is the quantile noise with axis 11 set
    torch.testing.assert_close(by_lattice, with_lattice_axes(by_quantile, axes), atol=0, rtol=0)
    torch.testing.assert_close(_seeded(lattice, batch, k=8), b, atol=0, rtol=0)  # reproducible with the seed
    for bad, message in (
        ({"prior": "modes", "sample_noise": "lattice"}, "single-Gaussian prior"),
        ({"latent_dim": 1, "sample_noise": "lattice"}, "latent_dim >= 2"),
    ):
        with pytest.raises(UserError, match=message):
            SocialWaGDAT.from_config({"latent": bad}, EXTRA)


def _cli(*argv: str) -> int:
    from wagdat.cli import main

    try:
        main(list(argv))
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_checkpoint_sampling_command_sets_the_selection_and_keeps_the_weights(tmp_path, capsys) -> None:
    iid = _model()
    save_model(tmp_path / "iid.pt", "wagdat", iid)
    source_bytes = (tmp_path / "iid.pt").read_bytes()
    argv = ("checkpoint", "sampling", str(tmp_path / "iid.pt"), "--out", str(tmp_path / "km.pt"), "--select", "kmeans")
    assert _cli(*argv) == 0
    assert "sample_select 'kmeans'" in capsys.readouterr().out
    assert (tmp_path / "iid.pt").read_bytes() == source_bytes  # the source is left alone
    km = load_predictor(tmp_path / "km.pt")
    assert isinstance(km, SocialWaGDAT) and km.config.latent.sample_select == "kmeans" and km.candidate_count(3) == 6
    expected = _model(latent={"sample_select": "kmeans"})
    batch = _batch()
    torch.testing.assert_close(_seeded(km, batch), _seeded(expected, batch), atol=0, rtol=0)
    meta = torch.load(tmp_path / "km.pt", weights_only=True)["meta"]["sampling"]
    assert meta == {
        "from_version": load_predictor(tmp_path / "iid.pt").info.version,
        "sample_select": "kmeans",
        "sample_candidates": 2.0,
        "sample_order": "draw",
        "sample_noise": "random",
    }
    # Back to i.i.d. in place, with another factor kept in the config.
    args = ("checkpoint", "sampling", str(tmp_path / "km.pt"), "--out", str(tmp_path / "km.pt"))
    assert _cli(*args, "--select", "iid", "--candidates", "3") == 0
    back = load_predictor(tmp_path / "km.pt")
    assert isinstance(back, SocialWaGDAT) and back.candidate_count(3) == 3
    torch.testing.assert_close(_seeded(back, batch), _seeded(iid, batch), atol=0, rtol=0)
    # Bad input: a clear one-line error, exit 2, nothing written.
    payload = torch.load(tmp_path / "iid.pt", weights_only=True)
    torch.save({**payload, "predictor": "mm-mlp"}, tmp_path / "other.pt")
    save_model(tmp_path / "modes.pt", "wagdat", SocialWaGDAT.from_config({"latent": {"prior": "modes"}}, EXTRA))
    capsys.readouterr()
    for argv, message in (
        ((str(tmp_path / "iid.pt"), "--select", "nms"), "--select: must be one of iid, kmeans, kmedoids, got 'nms'"),
        ((str(tmp_path / "iid.pt"), "--candidates", "0.5"), "--candidates: prior draws per kept sample, in [1, 4]"),
        ((str(tmp_path / "iid.pt"), "--candidates", "nan"), "--candidates: prior draws per kept sample, in [1, 4]"),
        ((str(tmp_path / "iid.pt"), "--order", "speed"), "--order: must be one of draw, progress, got 'speed'"),
        ((str(tmp_path / "iid.pt"), "--noise", "halton"), "--noise: must be one of random, sobol, quantile, lattice"),
        ((str(tmp_path / "iid.pt"),), "nothing to set"),
        ((str(tmp_path / "other.pt"), "--select", "iid"), "'mm-mlp' checkpoint"),
        ((str(tmp_path / "modes.pt"), "--noise", "quantile"), "'quantile' needs a single-Gaussian prior"),
        ((str(tmp_path / "missing.pt"), "--select", "iid"), "checkpoint not found"),
        ((str(tmp_path), "--select", "iid"), "is a folder, expected a checkpoint file"),
    ):
        assert _cli("checkpoint", "sampling", *argv, "--out", str(tmp_path / "bad.pt")) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "bad.pt").exists()
    # An --out the system refuses (a folder there): its path and the reason, exit 2.
    (tmp_path / "folder.pt").mkdir()
    assert (
        _cli(
            "checkpoint", "sampling", str(tmp_path / "iid.pt"), "--select", "iid", "--out", str(tmp_path / "folder.pt")
        )
        == 2
    )
    assert f"error: {tmp_path / 'folder.pt'}: Is a directory" in capsys.readouterr().err
    # Weights that diverged (NaN) are refused wherever the checkpoint is loaded.
    nan_state = {
        k: (torch.full_like(v, math.nan) if v.is_floating_point() else v) for k, v in payload["state_dict"].items()
    }
    torch.save({**payload, "state_dict": nan_state}, tmp_path / "nan.pt")
    assert (
        _cli("checkpoint", "sampling", str(tmp_path / "nan.pt"), "--select", "iid", "--out", str(tmp_path / "bad.pt"))
        == 2
    )
    assert "weight tensor(s) hold NaN or infinity" in capsys.readouterr().err
    with pytest.raises(UserError, match="hold NaN or infinity"):
        load_predictor(tmp_path / "nan.pt")
    assert not (tmp_path / "bad.pt").exists()


def test_checkpoint_average_command_writes_the_mean_of_the_weights(tmp_path, capsys) -> None:
    a = _model()
    b = _model(loss={"alpha": 0.1}, latent={"sample_noise": "sobol"})  # training and sampling keys may differ
    with torch.no_grad():
        for p in b.parameters():
            p.add_(torch.randn_like(p))
    save_model(tmp_path / "a.pt", "wagdat", a)
    save_model(tmp_path / "b.pt", "wagdat", b)
    argv = ("checkpoint", "average", str(tmp_path / "a.pt"), str(tmp_path / "b.pt"), "--out", str(tmp_path / "s.pt"))
    assert _cli(*argv) == 0
    assert "the mean of 2 checkpoints" in capsys.readouterr().out
    soup = load_predictor(tmp_path / "s.pt")
    assert isinstance(soup, SocialWaGDAT)
    for key, value in soup.state_dict().items():
        torch.testing.assert_close(value, (a.state_dict()[key] + b.state_dict()[key]) / 2)
    assert soup.config == a.config  # the first's config, its sampling and loss weights included
    batch = _batch()
    assert bool(_seeded(soup, batch).isfinite().all())
    versions = [load_predictor(tmp_path / n).info.version for n in ("a.pt", "b.pt")]
    meta = torch.load(tmp_path / "s.pt", weights_only=True)["meta"]["average"]
    assert meta == {"sources": [str(tmp_path / "a.pt"), str(tmp_path / "b.pt")], "from_versions": versions}
    # Bad input: a clear one-line error, exit 2, nothing written.
    save_model(tmp_path / "wide.pt", "wagdat", _model(latent={"latent_dim": 8}))
    save_model(tmp_path / "bounds.pt", "wagdat", _model(decoder={"max_accel_mps2": 2.0}))
    payload = torch.load(tmp_path / "a.pt", weights_only=True)
    torch.save({**payload, "predictor": "mm-mlp"}, tmp_path / "other.pt")
    capsys.readouterr()
    for names, message in (
        (("a.pt",), "at least two checkpoints"),
        (("a.pt", "wide.pt"), "model config differs"),
        (("a.pt", "bounds.pt"), "model config differs"),
        (("a.pt", "other.pt"), "'mm-mlp' checkpoint"),
        (("a.pt", "missing.pt"), "checkpoint not found"),
    ):
        paths = [str(tmp_path / n) for n in names]
        assert _cli("checkpoint", "average", *paths, "--out", str(tmp_path / "bad.pt")) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "bad.pt").exists()


def test_checkpoint_info_command_describes_what_a_checkpoint_holds(tmp_path, capsys) -> None:
    meta = {"dataset": "data/x", "config_file": "c.toml", "epochs": 3, "wall_time_s": 90.0, "device": "cpu"}
    meta["best"] = {"epoch": 2, "minADE_20": 0.5, "ADE_1": 1.25, "val_agents": 40.0}
    trained, plain = _model(latent={"sample_noise": "sobol"}), _model()
    save_model(tmp_path / "a.pt", "wagdat", trained, meta)
    save_model(tmp_path / "b.pt", "wagdat", plain)
    paths = [str(tmp_path / n) for n in ("a.pt", "b.pt")]
    assert _cli("checkpoint", "average", *paths, "--out", str(tmp_path / "s.pt")) == 0
    capsys.readouterr()
    assert _cli("checkpoint", "info", paths[0], str(tmp_path / "s.pt")) == 0
    out = capsys.readouterr().out
    version = load_predictor(tmp_path / "a.pt").info.version
    params = sum(p.numel() for p in trained.parameters())
    assert f"wagdat, version {version} (format 3, " in out and f"{params:,} parameters" in out
    assert f"history {EXTRA['history_steps']} points" in out and f"horizon {EXTRA['horizon_steps']} steps" in out
    assert "noise sobol" in out and "select iid" in out  # the resolved config: defaults filled in
    assert "on data/x with c.toml: 3 epochs, 1.5 min on cpu x 1" in out
    assert "epoch 2: minADE_20 0.500 m, ADE_1 1.250 m (40 validation agents)" in out
    assert f"the mean of 2: {paths[0]} ({version})" in out
    save_model(tmp_path / "one.pt", "wagdat", trained, {**meta, "epochs": 1})
    assert _cli("checkpoint", "info", str(tmp_path / "one.pt")) == 0
    assert "with c.toml: 1 epoch, 1.5 min" in capsys.readouterr().out
    assert _cli("checkpoint", "info", "--json", paths[1]) == 0
    (info,) = json.loads(capsys.readouterr().out)
    assert info["config"] == plain.config_dict() and info["parameters"] == params and info["meta"] == {}
    assert info["data"] == {"kind": "vehicle", **EXTRA}
    # Bad input: one line naming the file, exit 2.
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    for name, message in (("missing.pt", "checkpoint not found"), ("junk.pt", "not a readable checkpoint")):
        assert _cli("checkpoint", "info", str(tmp_path / name)) == 2
        err = capsys.readouterr().err
        assert message in err and name in err and "Traceback" not in err


def test_progress_order_pairs_the_agents_samples_by_distance_and_keeps_each_set(tmp_path) -> None:
    batch = _batch()
    agent = batch.agent_mask.bool()
    for select in ("iid", "kmeans", "kmedoids"):
        drawn = _model(latent={"sample_select": select})
        ordered = _model(latent={"sample_select": select, "sample_order": "progress"})
        a, b = _seeded(drawn, batch, k=5)[agent], _seeded(ordered, batch, k=5)[agent]  # [M, K, T, 3] world poses
        assert not torch.equal(a, b)
        # The same samples per agent, reordered: each of b's is one of a's, and none twice.
        hits = (b.flatten(2)[:, :, None] == a.flatten(2)[:, None]).all(-1)  # [M, K, K]
        assert bool((hits.sum(-1) == 1).all()) and bool((hits.sum(1) == 1).all())
        # Non-decreasing distance travelled from the present position along K.
        present = batch.history[:, :, -1, :2][agent]  # [M, 2]
        xy = torch.cat([present[:, None, None].expand(-1, 5, 1, 2), b[..., :2]], dim=2)
        travelled = (xy[:, :, 1:] - xy[:, :, :-1]).norm(dim=-1).sum(-1)  # [M, K]
        assert bool((travelled[:, 1:] >= travelled[:, :-1] - 1e-4).all())
        torch.testing.assert_close(ordered.predict(batch, 2, mode="mean"), drawn.predict(batch, 2, mode="mean"))
    save_model(tmp_path / "iid.pt", "wagdat", _model())
    assert (
        _cli("checkpoint", "sampling", str(tmp_path / "iid.pt"), "--out", str(tmp_path / "p.pt"), "--order", "progress")
        == 0
    )
    set_only_order = load_predictor(tmp_path / "p.pt")
    assert isinstance(set_only_order, SocialWaGDAT)
    assert (set_only_order.config.latent.sample_select, set_only_order.config.latent.sample_order) == (
        "iid",
        "progress",
    )


def test_sobol_noise_changes_the_draws_not_the_single_sample(tmp_path) -> None:
    batch = _batch()
    for select in ("iid", "kmeans", "kmedoids"):
        random = _model(latent={"sample_select": select})
        sobol = _model(latent={"sample_select": select, "sample_noise": "sobol"})
        assert (random.sample_noise, sobol.sample_noise) == ("random", "sobol")
        a, b = _seeded(sobol, batch, k=8), _seeded(sobol, batch, k=8)
        assert torch.equal(a, b) and bool(a.isfinite().all())  # a seed repeats
        assert not torch.allclose(a, _seeded(random, batch, k=8))
        assert not torch.allclose(a, _seeded(sobol, batch, seed=8, k=8))
        torch.testing.assert_close(sobol.predict(batch, 2, mode="mean"), random.predict(batch, 2, mode="mean"))
    save_model(tmp_path / "r.pt", "wagdat", _model())
    argv = ("checkpoint", "sampling", str(tmp_path / "r.pt"), "--out", str(tmp_path / "s.pt"), "--noise", "sobol")
    assert _cli(*argv) == 0
    loaded = load_predictor(tmp_path / "s.pt")
    assert isinstance(loaded, SocialWaGDAT) and loaded.sample_noise == "sobol"
    assert loaded.config.latent.sample_select == "iid"  # the rest kept
    torch.testing.assert_close(
        _seeded(loaded, batch), _seeded(_model(latent={"sample_noise": "sobol"}), batch), atol=0, rtol=0
    )


def _fit(params: list[torch.nn.Parameter], term: Callable[[], torch.Tensor], steps: int) -> tuple[float, float]:
    """Adam (lr 1e-2) on ``term()`` over ``params`` for ``steps`` steps: the term before and after."""
    opt = torch.optim.Adam(params, lr=1e-2)
    first = float(term().detach())
    for _ in range(steps):
        opt.zero_grad()
        term().backward()
        opt.step()
    return first, float(term().detach())


def test_point_latent_starts_at_the_prior_mean_and_trains_alone() -> None:
    ref = _model()
    model = _model(latent={"point_latent": True})
    loaded = model.load_state_dict(ref.state_dict(), strict=False)
    assert loaded.missing_keys and all(k.startswith("point_latent.") for k in loaded.missing_keys)
    batch = _batch()
    # Zero-initialised: the single sample is the prior mean's, and the samples do not use it.
    torch.testing.assert_close(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    torch.testing.assert_close(_seeded(model, batch), _seeded(ref, batch))
    model.train()
    terms = model.training_loss(batch)
    assert float(terms["point"].detach()) > 0
    for name, p in model.named_parameters():
        p.requires_grad_(name.startswith("point_latent."))  # what [train] train_only = ["point_latent"] does
    params = [p for p in model.parameters() if p.requires_grad]
    first, last = _fit(params, lambda: model.training_loss(batch)["point"], 30)
    assert last < first  # it learns the single sample's ADE
    model.eval()
    assert not torch.equal(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    torch.testing.assert_close(_seeded(model, batch), _seeded(ref, batch))  # the samples stay as they were
    with pytest.raises(UserError, match="point_latent"):
        SocialWaGDAT.from_config({"latent": {"point_latent": True, "prior": "standard"}}, EXTRA)


def test_point_decoder_starts_as_the_decoder_and_trains_only_the_single_sample(tmp_path) -> None:
    ref = _model(latent={"point_latent": True})
    model = _model(latent={"point_latent": True, "point_decoder": True})
    batch = _batch()
    # a warm start from a checkpoint without it copies the main decoder into it (train._warm_start's hook)
    _warm_start(model, {"predictor": "wagdat", "state_dict": ref.state_dict()}, "ref.pt", "wagdat", False)
    torch.testing.assert_close(model.point_decoder.state_dict(), model.decoder.state_dict())
    torch.testing.assert_close(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    assert model.warm_start_copies({"point_decoder.core.head.weight"}) == []  # a checkpoint that has it keeps it
    fresh = _model(latent={"point_latent": True, "point_decoder": True})
    before = {k: v.clone() for k, v in fresh.point_decoder.state_dict().items()}
    payload = {"predictor": "wagdat", "state_dict": ref.state_dict()}
    _warm_start(fresh, payload, "ref.pt", "wagdat", False, ("point_decoder",))  # [train] init_fresh: not filled
    torch.testing.assert_close(fresh.point_decoder.state_dict(), before)
    model.train()
    model.zero_grad()
    model.training_loss(batch)["point"].backward()  # everything trainable: the point term reaches its own parts
    reached = {n.split(".")[0] for n, p in model.named_parameters() if p.grad is not None and bool(p.grad.any())}
    assert reached == {"point_latent", "point_decoder"}
    variety = []
    for m in (model, ref.train()):
        torch.manual_seed(5)  # the same posterior and variety draws
        variety.append(m.training_loss(batch)["variety"])
    torch.testing.assert_close(variety[0], variety[1])  # the K samples' loss as without it
    ref.eval()
    params = [*model.point_latent.parameters(), *model.point_decoder.parameters()]
    first, last = _fit(params, lambda: model.training_loss(batch)["point"], 20)
    assert last < first
    model.eval()
    assert not torch.equal(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    torch.testing.assert_close(_seeded(model, batch), _seeded(ref, batch))  # the K samples stay as they were
    save_model(tmp_path / "p.pt", "wagdat", model)  # a checkpoint keeps it (weights_only load)
    loaded = load_predictor(tmp_path / "p.pt")
    torch.testing.assert_close(loaded.predict(batch, 2, mode="mean"), model.predict(batch, 2, mode="mean"))
    with pytest.raises(UserError, match="point_decoder needs latent.point_latent"):
        SocialWaGDAT.from_config({"latent": {"point_decoder": True}}, EXTRA)


@pytest.mark.parametrize("own", ["", "decoder", "encoder"])
def test_point_loss_is_the_point_term_with_its_gradients(own: str) -> None:
    parts = {"point_decoder": own in ("decoder", "encoder"), "point_encoder": own == "encoder"}
    model = _model(latent={"point_latent": True, **parts}).train()
    with torch.no_grad():  # a non-zero offset and decoder head, so that every point part gets gradients
        for p in model.point_latent.parameters():
            p.normal_(std=0.1)
        if model.point_decoder is not None:
            model.point_decoder.load_state_dict(model.decoder.state_dict())
    batch = _batch()
    parts = ("point_latent.", "point_decoder.", "point_encoder.")
    for name, p in model.named_parameters():
        p.requires_grad_(name.startswith(parts))  # what [train] train_only = [those three] does
    calls = []
    model.future_encoder.register_forward_hook(lambda *_: calls.append(1))
    grads = []
    for terms in (model.training_loss, model.point_loss):
        calls.clear()
        model.zero_grad()
        out = terms(batch)
        out["loss"].backward()
        grads.append({n: p.grad.clone() for n, p in model.named_parameters() if n.startswith(parts)})
        grads[-1]["value"] = out["point"].detach()
    assert set(out) == {"loss", "point"} and not calls  # point_loss: no future encoding (nor K samples)
    assert float(grads[0]["value"]) > 0 and any(bool(g.any()) for n, g in grads[1].items() if n != "value")
    if own == "encoder":
        assert any(n.startswith("point_encoder.") and bool(g.any()) for n, g in grads[1].items() if n != "value")
    torch.testing.assert_close(grads[1], grads[0])
    empty = replace(batch, future_mask=torch.zeros_like(batch.future_mask))
    assert float(model.point_loss(empty)["loss"]) == 0.0
    with pytest.raises(ValueError, match="latent.point_latent"):
        _model().point_loss(batch)
    with pytest.raises(ValueError, match="ground truth|future"):
        model.point_loss(replace(batch, future=None))


def test_point_encoder_starts_as_the_history_encoder_and_learns_only_the_single_sample() -> None:
    ref = _model(latent={"point_latent": True, "point_decoder": True})
    model = _model(latent={"point_latent": True, "point_decoder": True, "point_encoder": True})
    batch = _batch()
    with torch.no_grad():  # a trained offset and decoder, as after the point decoder's own training
        for p in [*ref.point_latent.parameters(), *ref.point_decoder.parameters()]:
            p.add_(0.05 * torch.randn_like(p))
    payload = {"predictor": "wagdat", "state_dict": ref.state_dict()}
    _warm_start(model, payload, "ref.pt", "wagdat", False)  # point_encoder copied from the history encoder
    torch.testing.assert_close(model.point_encoder.state_dict(), model.history_encoder.state_dict())
    torch.testing.assert_close(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    assert model.warm_start_copies({"point_encoder.x", "point_decoder.x"}) == []  # a checkpoint that has them
    model.train()
    model.zero_grad()
    model.training_loss(batch)["point"].backward()  # everything trainable: the point term reaches its own parts
    reached = {n.split(".")[0] for n, p in model.named_parameters() if p.grad is not None and bool(p.grad.any())}
    assert reached == {"point_latent", "point_decoder", "point_encoder"}
    trained = [p for n, p in model.named_parameters() if n.startswith("point_")]
    first, last = _fit(trained, lambda: model.point_loss(batch)["point"], 20)
    assert last < first
    model.eval()
    pairs = zip(model.point_encoder.parameters(), model.history_encoder.parameters(), strict=True)
    assert any(not torch.equal(a, b) for a, b in pairs)  # it moved; the history encoder did not
    torch.testing.assert_close(_seeded(model, batch), _seeded(ref, batch))  # the K samples stay as they were
    with pytest.raises(UserError, match="point_encoder needs latent.point_decoder"):
        SocialWaGDAT.from_config({"latent": {"point_latent": True, "point_encoder": True}}, EXTRA)


def test_variety_noise_sobol_draws_the_training_samples_as_inference_does() -> None:
    batch = _batch()
    losses = {}
    for noise in ("random", "sobol"):
        model = _model(loss={"variety_samples": 8, "variety_noise": noise}).train()
        torch.manual_seed(3)
        terms = model.training_loss(batch)
        terms["loss"].backward()
        variety = float(terms["variety"].detach())
        assert math.isfinite(variety) and variety > 0
        assert all(p.grad is not None for p in model.parameters() if p.requires_grad)
        losses[noise] = variety
    assert losses["random"] != losses["sobol"]  # the noise is drawn differently
    with pytest.raises(UserError, match="variety_noise"):
        SocialWaGDAT.from_config({"loss": {"variety_noise": "halton"}}, EXTRA)


def test_variety_noise_quantile_trains_on_the_design_inference_draws(monkeypatch) -> None:
    """``loss.variety_noise = "quantile"``: the variety samples' noise is the Sobol' set of ``"sobol"`` (the same
    seed) with each agent's principal latent axis set to the design, as ``latent.sample_noise = "quantile"`` draws."""
    k = 8
    sobol = _model(loss={"variety_samples": k, "variety_noise": "sobol"})
    quantile = _model(loss={"variety_samples": k, "variety_noise": "quantile"})
    _drive_latent_axis(quantile, 5)
    sobol.load_state_dict(quantile.state_dict())
    drawn = _record_prior_noise(monkeypatch)
    batch = _batch()
    variety = {}
    for name, model in (("sobol", sobol), ("quantile", quantile)):
        model.train()
        torch.manual_seed(3)
        drawn.clear()
        terms = model.training_loss(batch)
        terms["loss"].backward()
        variety[name] = [n for n in drawn if n.dim() == 3 and n.shape[1] == k][0]
        assert all(p.grad is not None for p in model.parameters() if p.requires_grad)
        assert math.isfinite(float(terms["variety"].detach()))
    _assert_design_on_axis(variety["sobol"], variety["quantile"], 5)
    with pytest.raises(UserError, match="single-Gaussian prior"):
        SocialWaGDAT.from_config({"latent": {"prior": "modes"}, "loss": {"variety_noise": "quantile"}}, EXTRA)


def test_unknown_checkpoint_version_is_a_clear_error(tmp_path) -> None:
    path = tmp_path / "m.pt"
    save_model(path, "wagdat", SocialWaGDAT.from_config({"variant": "T"}, EXTRA))
    payload = torch.load(path, weights_only=True)
    payload["format_version"] = 99
    torch.save(payload, path)
    with pytest.raises(UserError, match=r"m\.pt: checkpoint format version 99, this wagdat reads versions 1, 2, 3"):
        load_predictor(path)


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"garbage\n", "not a torch file of tensors and plain data; the weights-only loader says: Unsupported operand"),
        (b"PK\x03\x04cut", "RuntimeError: PytorchStreamReader failed reading zip archive"),
    ],
)
def test_an_unreadable_checkpoint_is_named_with_one_line_of_reason(tmp_path, content: bytes, reason: str) -> None:
    from wagdat.checkpoint import read_checkpoint

    path = tmp_path / "broken.pt"
    path.write_bytes(content)
    with pytest.raises(UserError) as info:
        read_checkpoint(path)
    message = str(info.value)
    assert message.startswith(f"{path}: not a readable checkpoint ({reason}")
    assert "\n" not in message and "weights_only` set to `False" not in message  # no advice to load it unsafely


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_initial_steer_mlp_starts_as_the_estimate_and_stays_within_the_bound(offset: float) -> None:
    decoder = {"initial_steer_offset_rad": offset}
    plain, batch = _model(decoder=decoder), _batch()
    refined = _model(decoder={**decoder, "initial_steer_hidden": 16})
    missing = refined.load_state_dict(plain.state_dict(), strict=False).missing_keys
    assert missing and all(k.startswith("initial_steer_mlp.") for k in missing)
    for mode in ("sample", "mean"):  # zero-initialised: a warm start decodes as before
        torch.testing.assert_close(_seeded(refined, batch, mode=mode), _seeded(plain, batch, mode=mode))
    assert refined.initial_steer_mlp is not None
    torch.nn.init.constant_(refined.initial_steer_mlp[-1].bias, 10.0)  # saturated: as far left as it goes
    assert not torch.allclose(_seeded(refined, batch), _seeded(plain, batch), atol=1e-3)
    inputs, agent = refined._history_inputs(batch), batch.agent_mask.bool()
    with torch.no_grad():
        v_h = refined._encode_history(inputs, refined._context_valid(batch, inputs.patches), False)[0][agent]
        speed0, delta0, (l_f, l_r) = refined._agent_dynamics(batch, inputs, agent, v_h)
        assert isinstance(refined.decoder, BicycleDecoder)
        delta = refined.decoder.initial_delta(v_h, speed0, delta0, l_f, l_r)
    dec = refined.config.decoder
    bound = steering_bound(speed0, l_f + l_r, dec.max_steer_rad, dec.max_lateral_accel_mps2, None)
    moving = speed0 > STEER_MIN_SPEED
    assert bool(moving.any())
    torch.testing.assert_close(delta[moving], bound[moving])


def _circling_vehicle(speed: float, yaw_rate: float, future_heading_error: float) -> SceneBatch:
    """One vehicle (4.5 m: wheelbase 2.7 m) on a circle at constant speed, as the rear-axle bicycle drives it, with
    ``future_heading_error`` added to its first future heading."""
    t = torch.arange(-3, 7, dtype=torch.float32) * 0.5  # 4 history steps, 6 future ones
    psi = yaw_rate * t
    radius = speed / yaw_rate
    states = torch.stack([radius * torch.sin(psi), radius * (1 - torch.cos(psi)), psi, torch.full_like(t, speed)], -1)
    future = states[4:].clone()
    future[0, HEADING] += future_heading_error
    return SceneBatch(
        history=states[None, None, :4],
        history_mask=torch.ones(1, 1, 4, dtype=torch.bool),
        agent_mask=torch.ones(1, 1, dtype=torch.bool),
        length=torch.full((1, 1), 4.5),
        width=torch.full((1, 1), 1.8),
        kind=torch.zeros(1, 1, dtype=torch.long),
        future=future[None, None],
        future_mask=torch.ones(1, 1, 6, dtype=torch.bool),
    )


def test_initial_steer_term_is_the_first_steps_heading_error_and_trains_the_mlp() -> None:
    model = _model(decoder={"initial_steer_hidden": 16}, loss={"initial_steer_weight": 2.0}).train()
    # Held, the steering the last heading difference implies turns the first step as the truth does.
    exact = model.training_loss(_circling_vehicle(6.0, 0.2, 0.0))
    assert float(exact["steer"].detach()) == pytest.approx(0.0, abs=1e-9)
    wrong = _circling_vehicle(6.0, 0.2, 0.05)
    terms = model.training_loss(wrong)
    assert float(terms["steer"].detach()) == pytest.approx(0.05**2, rel=1e-3)
    without = replace(model.config, loss=replace(model.config.loss, initial_steer_weight=0.0))
    plain = SocialWaGDAT(without, **EXTRA)
    plain.load_state_dict(model.state_dict())
    torch.manual_seed(1)
    base = plain.train().training_loss(wrong)
    torch.manual_seed(1)
    again = model.training_loss(wrong)
    # the weight applies
    assert float((again["loss"] - base["loss"]).detach()) == pytest.approx(2.0 * 0.05**2, rel=1e-3)
    assert model.initial_steer_mlp is not None
    opt = torch.optim.Adam(model.initial_steer_mlp.parameters(), lr=1e-2)
    for _ in range(30):
        opt.zero_grad()
        model.training_loss(wrong)["steer"].backward()
        opt.step()
    assert float(model.training_loss(wrong)["steer"].detach()) < 0.1 * 0.05**2


def test_initial_steer_options_need_the_bicycle_decoder() -> None:
    for section in ({"decoder": {"initial_steer_hidden": 8}}, {"loss": {"initial_steer_weight": 1.0}}):
        with pytest.raises(UserError, match="bicycle decoder"):
            ModelConfig.from_dict({"variant": "T+C", **section})
    with pytest.raises(UserError, match="initial_steer_hidden"):
        ModelConfig.from_dict({"decoder": {"initial_steer_hidden": -1}})


def test_initial_state_gives_the_steering_the_rollout_starts_from() -> None:
    model = _model(decoder={"initial_steer_offset_rad": 0.3})
    batch = _circling_vehicle(6.0, 0.2, 0.0)
    start = model.initial_state(batch)
    assert start.v_h.shape == (1, model.history_encoder.out_dim) and start.speed.shape == (1,)
    wheelbase = start.l_f + start.l_r
    # the estimate inverts the rear-axle bicycle's yaw rate exactly on a circle
    torch.testing.assert_close(6.0 * torch.tan(start.estimate) / wheelbase, torch.tensor([0.2]))
    torch.testing.assert_close(start.delta, start.estimate)  # the offset head starts at zero
    assert isinstance(model.decoder, BicycleDecoder) and model.decoder.initial_steer is not None
    torch.nn.init.constant_(model.decoder.initial_steer.bias, 0.5)
    moved = model.initial_state(batch).delta
    dec = model.config.decoder
    bound = steering_bound(start.speed, wheelbase, dec.max_steer_rad, dec.max_lateral_accel_mps2, None)
    expected = start.estimate + math.tanh(0.5) * bound * 0.3 / dec.max_steer_rad
    torch.testing.assert_close(moved, torch.minimum(expected, bound))


def test_initial_steer_options_with_a_single_history_step() -> None:
    # No heading difference: no estimate to refine, and the steering term is 0 rather than an index error.
    torch.manual_seed(0)
    config = {"decoder": {"initial_steer_hidden": 8}, "loss": {"initial_steer_weight": 1.0}}
    model = SocialWaGDAT.from_config(config, {**EXTRA, "history_steps": 1}).train()
    batch = synthetic_batch(2, 4, 1, 6, generator=torch.Generator().manual_seed(0), spread_m=25.0)
    terms = model.training_loss(batch)
    assert float(terms["steer"].detach()) == 0.0 and bool(torch.isfinite(terms["loss"]))


def test_nomap_decoder_decodes_only_the_scenes_without_a_context_map(tmp_path) -> None:
    ref = _model()
    model = _model(decoder={"nomap_decoder": True})
    # a warm start from a checkpoint without it copies the main decoder into it, so it decodes as before
    _warm_start(model, {"predictor": "wagdat", "state_dict": ref.state_dict()}, "ref.pt", "wagdat", False)
    torch.testing.assert_close(model.nomap_decoder.state_dict(), model.decoder.state_dict())
    batch = replace(_batch(), context_valid=torch.tensor([True, False, True]))
    torch.testing.assert_close(_seeded(model, batch), _seeded(ref, batch))
    torch.nn.init.normal_(model.nomap_decoder.core.head.weight, std=0.1)
    out, before = _seeded(model, batch), _seeded(ref, batch)
    torch.testing.assert_close(out[[0, 2]], before[[0, 2]])  # the scenes with a map: the main decoder
    real = batch.agent_mask[1]
    assert real.any() and not torch.allclose(out[1][real], before[1][real])  # the scene without: its own
    torch.testing.assert_close(model.predict(batch, 2, mode="mean"), ref.predict(batch, 2, mode="mean"))
    # Where the rollouts start: the map-less scene's agents from its decoder's initial steering, the others as before.
    offset = {"initial_steer_offset_rad": 0.3}
    steer_ref, steer = _model(decoder=offset), _model(decoder={**offset, "nomap_decoder": True})
    _warm_start(steer, {"predictor": "wagdat", "state_dict": steer_ref.state_dict()}, "ref.pt", "wagdat", False)
    assert isinstance(steer.nomap_decoder, BicycleDecoder) and steer.nomap_decoder.initial_steer is not None
    torch.nn.init.constant_(steer.nomap_decoder.initial_steer.bias, 0.5)
    own, main = steer.initial_state(batch).delta, steer_ref.initial_state(batch).delta
    rows = (~batch.context_valid)[:, None].expand_as(batch.agent_mask)[batch.agent_mask.bool()]
    torch.testing.assert_close(own[~rows], main[~rows])
    assert not torch.allclose(own[rows], main[rows])
    # No patches at all (a network the service holds no map for): every scene decodes with it.
    bare = replace(batch, context_history=None, context_future=None, context_valid=None)
    out, before = _seeded(model, bare), _seeded(ref, bare)
    for scene in range(3):
        real = bare.agent_mask[scene]
        assert not torch.allclose(out[scene][real], before[scene][real])
    # Training: only the map-less scene's agents reach it.
    model.train()
    for valid, reaches in ((torch.tensor([True, False, True]), True), (torch.ones(3, dtype=torch.bool), False)):
        model.zero_grad()
        model.training_loss(replace(batch, context_valid=valid))["variety"].backward()
        grads = [p.grad for p in model.nomap_decoder.parameters()]
        assert any(g is not None and bool(g.any()) for g in grads) == reaches
    model.eval()
    save_model(tmp_path / "n.pt", "wagdat", model)  # a checkpoint keeps it (weights_only load)
    torch.testing.assert_close(_seeded(load_predictor(tmp_path / "n.pt"), batch), _seeded(model, batch))
    with pytest.raises(UserError, match="nomap_decoder"):
        SocialWaGDAT.from_config({"variant": "T", "decoder": {"nomap_decoder": True}}, EXTRA)
