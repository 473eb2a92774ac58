"""Trainable baselines: learning, gradients, shapes, equivariance, checkpoints."""

from __future__ import annotations

import pytest
import torch

from tests.wagdat.baselines.conftest import DT, T_F, T_H, arc_batch
from wagdat.baselines import MMMLP, builtin_predictors
from wagdat.checkpoint import load_predictor, save_model
from wagdat.data.batch import SceneBatch
from wagdat.errors import UserError
from wagdat.metrics import min_ade_fde
from wagdat.predictor import Predictor
from wagdat.registry import TrainableModel, model_class

NAMES = ["mm-mlp", "p-lstm", "s-lstm", "s-gan"]
SMALL = {
    "mm-mlp": {"hidden": 64, "layers": 2},
    "p-lstm": {"hidden": 32, "embed": 16, "k_train": 4},
    "s-lstm": {"hidden": 32, "embed": 16, "k_train": 4},
    "s-gan": {"hidden": 32, "embed": 16, "k_train": 4, "adversarial_weight": 0.5},
}


def build(name: str, extra: dict) -> torch.nn.Module:
    return model_class(name).from_config(SMALL[name], extra)


def close_batch() -> SceneBatch:
    """Agents a few metres apart, so every interaction module has neighbours."""
    batch = arc_batch(b=2, n=4)
    batch.history[..., :2] *= 0.1
    batch.future[..., :2] *= 0.1
    return batch


def permute(batch: SceneBatch, perm: torch.Tensor) -> SceneBatch:
    fields = {k: getattr(batch, k) for k in ("history", "history_mask", "agent_mask", "length", "width", "kind")}
    fields = {k: v[:, perm] for k, v in fields.items()}
    return SceneBatch(**fields, future=batch.future[:, perm], future_mask=batch.future_mask[:, perm])


@pytest.mark.parametrize("name", NAMES)
def test_interfaces(name: str, extra: dict) -> None:
    m = build(name, extra)
    assert isinstance(m, TrainableModel) and isinstance(m, Predictor)
    assert m.info.name == name and m.info.horizon_steps == T_F
    with pytest.raises(ValueError, match="unknown"):
        model_class(name).from_config({"nope": 1}, extra)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_loss_decreases(name: str, extra: dict) -> None:
    torch.manual_seed(0)
    m = build(name, extra)
    batch = close_batch()
    opt = torch.optim.Adam(m.parameters(), lr=3e-3)
    first = None
    for _ in range(50):
        loss = m.training_loss(batch)["loss"]
        first = loss.item() if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert m.training_loss(batch)["loss"].item() < 0.7 * first


@pytest.mark.parametrize("name", NAMES)
def test_gradients_reach_every_parameter(name: str, extra: dict) -> None:
    m = build(name, extra)
    m.training_loss(close_batch())["loss"].backward()
    missing = [n for n, p in m.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0]
    assert not missing


@pytest.mark.parametrize("name", NAMES)
def test_predict_shape_padding_and_reproducibility(name: str, extra: dict) -> None:
    m = build(name, extra).eval()
    batch = close_batch()
    g = torch.Generator().manual_seed(2)
    out = m.predict(batch.without_future(), 5, generator=g)
    assert out.shape == (2, 4, 5, T_F, 3)
    assert torch.isfinite(out).all()
    assert (out[~batch.agent_mask] == 0).all()
    again = m.predict(batch.without_future(), 5, generator=torch.Generator().manual_seed(2))
    torch.testing.assert_close(out, again)
    assert m.predict(batch, 2, horizon_steps=3).shape == (2, 4, 2, 3, 3)


@pytest.mark.parametrize("name", NAMES)
def test_permutation_equivariance(name: str, extra: dict) -> None:
    m = build(name, extra).eval()
    batch = close_batch()
    perm = torch.tensor([2, 0, 3, 1])
    out = m.predict(batch, 3, mode="mean")
    out_p = m.predict(permute(batch, perm), 3, mode="mean")
    torch.testing.assert_close(out_p, out[:, perm], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_checkpoint_round_trip(name: str, extra: dict, tmp_path) -> None:
    m = build(name, extra).eval()
    path = tmp_path / f"{name}.pt"
    version = save_model(path, name, m)
    loaded = load_predictor(path)
    assert type(loaded) is type(m) and loaded.info.version == version
    batch = close_batch()
    g1, g2 = torch.Generator().manual_seed(4), torch.Generator().manual_seed(4)
    torch.testing.assert_close(loaded.predict(batch, 3, generator=g1), m.predict(batch, 3, generator=g2))


def test_checkpoint_with_a_foreign_config_is_a_user_error(extra: dict, tmp_path) -> None:
    m = build("p-lstm", extra)
    path = tmp_path / "bad.pt"
    save_model(path, "s-lstm", m)  # the state dict of one model under another's name
    with pytest.raises(UserError, match="bad.pt"):
        load_predictor(path)


def test_mm_mlp_mode_order_and_cycling(extra: dict) -> None:
    m = MMMLP.from_config({"hidden": 32, "layers": 1, "num_modes": 4}, extra).eval()
    batch = arc_batch()
    with torch.no_grad():
        m.prob_head.bias.copy_(torch.tensor([0.0, 30.0, 10.0, 20.0]))  # order 1, 3, 2, 0 for every agent
        m.prob_head.weight.zero_()
        traj, _, _, _ = m(batch)
    top2 = m.predict(batch, 2)
    six = m.predict(batch, 6)
    torch.testing.assert_close(six[:, :, :4], m.predict(batch, 4))
    torch.testing.assert_close(six[:, :, 4:], top2)  # K' > M cycles through the sorted modes
    torch.testing.assert_close(m.predict(batch, 3, mode="mean"), top2[:, :, :1].expand(-1, -1, 3, -1, -1))
    # mode 1 (the most probable) in world coordinates is sample 0
    _, _, origin, heading = m(batch)
    from wagdat.baselines.common import to_world

    world = to_world(traj[:, :, 1], origin, heading)
    real = batch.agent_mask
    torch.testing.assert_close(top2[:, :, 0, :, :2][real], world[real])


@pytest.mark.slow
def test_mm_mlp_beats_cvm_on_its_training_data(extra: dict) -> None:
    torch.manual_seed(0)
    batch = arc_batch(b=32, n=8, generator=torch.Generator().manual_seed(7))
    m = MMMLP.from_config({}, extra)
    opt = torch.optim.Adam(m.parameters(), lr=1e-3)
    for _ in range(150):
        loss = m.training_loss(batch)["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
    m.eval()
    mlp = min_ade_fde(m.predict(batch, 20), batch.future, batch.future_mask).result("min_ade").mean()
    cvm_pred = builtin_predictors(DT, T_H, T_F, "vehicle")["cvm"].predict(batch, 1)
    cvm = min_ade_fde(cvm_pred, batch.future, batch.future_mask).result("min_ade").mean()
    assert mlp < 0.2 * cvm


def test_slstm_grid_pooling_matches_its_definition() -> None:
    """The dense grid against a loop over pairs; the embedding computed pair by pair against linear(grid)."""
    from wagdat.baselines.slstm import embed_grid_pool, grid_pool

    torch.manual_seed(0)
    b, n, hid, g, cell = 3, 6, 5, 4, 2.0
    h = torch.randn(b, n, hid, requires_grad=True)
    pos = torch.randn(b, n, 2) * 4.0
    heading = torch.rand(b, n) * 6.0
    valid = torch.rand(b, n) > 0.2
    expected = torch.zeros(b, n, g, g, hid)
    for s in range(b):
        for i in range(n):
            c, si = torch.cos(heading[s, i]), torch.sin(heading[s, i])
            for j in range(n):
                if i == j or not (valid[s, i] and valid[s, j]):
                    continue
                dx, dy = (pos[s, j] - pos[s, i]).tolist()
                local = torch.stack([c * dx + si * dy, -si * dx + c * dy])
                m, k = torch.floor(local / cell + g / 2).long().tolist()
                if 0 <= m < g and 0 <= k < g:
                    expected[s, i, m, k] += h[s, j].detach()
    assert expected.abs().sum() > 0  # some pairs fall inside a grid
    dense = grid_pool(h, pos, valid, heading, g, cell)
    torch.testing.assert_close(dense, expected.view(b, n, -1))

    linear = torch.nn.Linear(g * g * hid, 7)
    fast = embed_grid_pool(h, pos, valid, heading, g, cell, linear)
    slow = linear(dense)
    torch.testing.assert_close(fast, slow)
    grads_fast = torch.autograd.grad(fast.square().sum(), [h, linear.weight, linear.bias])
    grads_slow = torch.autograd.grad(
        linear(grid_pool(h, pos, valid, heading, g, cell)).square().sum(), [h, linear.weight, linear.bias]
    )
    for a, e in zip(grads_fast, grads_slow, strict=True):
        torch.testing.assert_close(a, e)
    # no neighbour anywhere: the bias alone
    far = embed_grid_pool(h, pos * 100.0, valid, heading, g, cell, linear)
    torch.testing.assert_close(far, linear.bias.expand(b, n, 7))
