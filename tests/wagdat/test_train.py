"""Tests of ``wagdat.train`` and ``wagdat train``: config validation, a full run, resume, DDP, bad input.

A tiny fake model (``fake-linear``, registered here) and a tiny synthetic dataset folder written with the data
side's ``build_dataset`` keep every run to a second or two.
"""

from __future__ import annotations

import json
import logging
import math
import os
import socket
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from torch import Tensor, nn

from wagdat.checkpoint import load_predictor, read_checkpoint
from wagdat.cli import main as cli_main
from wagdat.data.batch import SceneBatch
from wagdat.data.build import build_dataset
from wagdat.data.scenes import SceneSet, WindowSpec
from wagdat.data.splits import SplitSpec
from wagdat.data.tracks import Tracks
from wagdat.errors import UserError
from wagdat.layout import HEADING, XY, AgentKind
from wagdat.model import SocialWaGDAT
from wagdat.predictor import PredictorInfo
from wagdat.registry import register_model
from wagdat.train import TrainConfig, TrainSettings, budget_cosine_lr, min_ade_fde_sums, train

CONFIG_DIR = Path(__file__).resolve().parents[2] / "wagdat" / "configs"


# --- fakes ------------------------------------------------------------------------------------------------------


@register_model("fake-linear")
class FakeLinear(nn.Module):
    """Constant-velocity extrapolation plus a learned per-step offset and a learned noise scale.

    Options: ``learn`` (False: the loss has no gradient, so parameters never move), ``use_context`` (adds the
    mean of the context patches to the offset, so the context pipeline is exercised).
    """

    def __init__(self, dt: float, history_steps: int, horizon_steps: int, learn: bool, use_context: bool) -> None:
        super().__init__()
        self.dt, self.learn, self.use_context = dt, learn, use_context
        self.offset = nn.Parameter(torch.zeros(horizon_steps, 2))
        self.log_noise = nn.Parameter(torch.tensor(0.0))
        self.ctx_weight = nn.Parameter(torch.zeros(2))
        self.info = PredictorInfo("fake-linear", "vehicle", dt, history_steps, horizon_steps, use_context)

    @classmethod
    def from_config(cls, config: dict[str, Any], extra: dict[str, Any]) -> FakeLinear:
        unknown = set(config) - {"learn", "use_context"}
        if unknown:
            raise ValueError(f"unknown options {sorted(unknown)}")
        return cls(
            extra["dt"],
            extra["history_steps"],
            extra["horizon_steps"],
            bool(config.get("learn", True)),
            bool(config.get("use_context", False)),
        )

    def config_dict(self) -> dict[str, Any]:
        return {"learn": self.learn, "use_context": self.use_context}

    def extra_state(self) -> dict[str, Any]:
        return {"dt": self.dt, "history_steps": self.info.history_steps, "horizon_steps": self.info.horizon_steps}

    def _mean(self, batch: SceneBatch, steps: int) -> Tensor:
        last = batch.history[:, :, -1]  # [B, N, 4]
        vel = torch.stack([torch.cos(last[..., HEADING]), torch.sin(last[..., HEADING])], -1) * last[..., 3:4]
        t = torch.arange(1, steps + 1, dtype=last.dtype) * self.dt  # [T]
        mean = last[:, :, None, XY] + vel[:, :, None] * t[:, None] + self.offset[:steps]  # [B, N, T, 2]
        if self.use_context and batch.context_history is not None:
            ctx = batch.context_history.mean(dim=(2, 3, 4, 5))  # [B, N]
            mean = mean + ctx[..., None, None] * self.ctx_weight
        return mean

    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        steps = batch.future.shape[2]
        mean = self._mean(batch, steps)
        mask = (batch.future_mask & batch.agent_mask[:, :, None]).float()
        l2 = (((mean - batch.future[..., XY]) ** 2).sum(-1) * mask).sum() / mask.sum().clamp(min=1)
        noise = (self.log_noise - 0.0) ** 2
        loss = l2 + noise if self.learn else (l2 + noise).detach() + 0.0 * self.log_noise
        return {"loss": loss, "l2": l2.detach(), "noise": noise.detach()}

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: torch.Generator | None = None,
        mode: str = "sample",
    ) -> Tensor:
        steps = horizon_steps or self.info.horizon_steps
        mean = self._mean(batch, steps)  # [B, N, T, 2]
        b, n = mean.shape[:2]
        if mode == "mean":
            xy = mean[:, :, None].expand(b, n, num_samples, steps, 2)
        else:
            z = torch.randn(b, n, num_samples, steps, 2, generator=generator)
            xy = mean[:, :, None] + z * self.log_noise.exp()
        d = torch.diff(xy, dim=3, prepend=batch.history[:, :, None, -1:, XY].expand(b, n, num_samples, 1, 2))
        heading = torch.atan2(d[..., 1], d[..., 0])
        out = torch.cat([xy, heading[..., None]], -1)
        return out * batch.agent_mask[:, :, None, None, None]


def synthetic_tracks(source: str, seed: int, duration_s: float = 120.0, dt: float = 0.5) -> Tracks:
    """Vehicles on gentle arcs (constant speed and yaw rate), a new one every 2 s, each living 16 s."""
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {k: [] for k in ("frame", "agent", "x", "y", "heading", "speed")}
    frames_total = int(duration_s / dt)
    life = int(16 / dt)
    agents = list(range(0, frames_total - 4, int(2 / dt)))
    for a, start in enumerate(agents):
        x, y = rng.uniform(-30, 30, size=2)
        psi = rng.uniform(-math.pi, math.pi)
        v = rng.uniform(4.0, 10.0)
        omega = rng.uniform(-0.15, 0.15)
        for f in range(start, min(start + life, frames_total)):
            rows["frame"].append(f)
            rows["agent"].append(a)
            rows["x"].append(x)
            rows["y"].append(y)
            rows["heading"].append(math.atan2(math.sin(psi), math.cos(psi)))
            rows["speed"].append(v)
            x, y, psi = x + v * math.cos(psi) * dt, y + v * math.sin(psi) * dt, psi + omega * dt
    m = len(rows["frame"])
    a_count = len(agents)
    return Tracks(
        frame=np.asarray(rows["frame"], np.int64),
        agent=np.asarray(rows["agent"], np.int64),
        x=np.asarray(rows["x"]),
        y=np.asarray(rows["y"]),
        heading=np.asarray(rows["heading"]),
        speed=np.asarray(rows["speed"]),
        lane=np.full(m, -1, np.int32),
        agent_name=np.asarray([f"{source}_{i:03d}" for i in range(a_count)]),
        kind=np.full(a_count, int(AgentKind.VEHICLE), np.int8),
        length=np.full(a_count, 4.5),
        width=np.full(a_count, 1.8),
        vclass=np.asarray(["passenger"] * a_count),
        lane_names=np.asarray([], dtype=str),
        dt=dt,
        source=source,
        meta={"seed": seed},
    )


def make_dataset(out: Path, networks: tuple[str, ...] = ("roundabout", "intersection")) -> Path:
    """A tiny dataset folder: 120 s per network, 10 s split blocks (7 train / 1 val / 2 test)."""
    tracks = [synthetic_tracks(name, seed=i) for i, name in enumerate(networks)]
    build_dataset(tracks, out, WindowSpec.vehicles(), SplitSpec(block_s=10.0), progress=False)
    return out


def write_config(
    path: Path, model: str = "fake-linear", train: str = "", model_extra: str = "", data: str = ""
) -> Path:
    path.write_text(
        f'[model]\nname = "{model}"\n{model_extra}\n'
        f"[train]\nepochs = 2\nbatch_size = 8\nthreads = 1\nval_k = 5\n{train}\n"
        f"[data]\n{data}\n"
    )
    return path


def run_cli(args: list[str]) -> int:
    """Run ``wagdat ARGS``; returns the exit status."""
    try:
        cli_main(args)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("data") / "ds")


# --- config -----------------------------------------------------------------------------------------------------


def test_config_round_trip_and_overrides(tmp_path: Path) -> None:
    cfg = TrainConfig.from_toml(write_config(tmp_path / "c.toml", model_extra="learn = false"))
    assert cfg.model.name == "fake-linear" and cfg.model.options == {"learn": False}
    assert (cfg.train.epochs, cfg.train.batch_size, cfg.train.val_k, cfg.train.lr) == (2, 8, 5, 1e-3)
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.replace_train(epochs=7, seed=None).train.epochs == 7
    with pytest.raises(UserError, match="epochs"):
        cfg.replace_train(epochs=0)


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ('[model]\nname = "x"\n[trian]\n', "unknown section"),
        ('[model]\nname = "x"\n[train]\nlearning_rate = 0.1\n', "learning_rate"),
        ('[model]\nname = "x"\n[train]\nlr = -1.0\n', "lr: must be > 0"),
        ('[model]\nname = "x"\n[train]\nbatch_size = "big"\n', "batch_size must be int"),
        ('[model]\nname = "x"\n[train]\ncontext_dropout = 1.5\n', "context_dropout"),
        ('[model]\nname = "x"\n[train]\nsource_weights = { a = -1 }\n', "source_weights: must map"),
        ('[model]\nname = "x"\n[train]\nsource_weights = [1]\n', "source_weights must be dict"),
        ('[model]\nname = "x"\n[train]\nbucket_pool_batches = 0\nsource_weights = { a = 2 }\n', "needs bucket"),
        ('[model]\nname = "x"\n[data]\ncontext = "maybe"\n', "context"),
        ('[model]\nname = "x"\n[train]\nlr_schedule = "cosine_budget"\n', "needs max_train_minutes > 0"),
        ('[model]\nname = "x"\n[train]\nlr_schedule = "step"\n', "lr_schedule: must be"),
        ('[model]\nname = "x"\n[train]\nlr_final_factor = 2.0\n', "lr_final_factor: must be in [0, 1]"),
        ('[model]\nname = "x"\n[train]\nlr_scales = { features = 0 }\n', "lr_scales: must map"),
        ('[model]\nname = "x"\n[train]\nlr_scales = [0.2]\n', "lr_scales must be dict"),
        ("[train]\nlr = 0.1\n", "missing [model]"),
        ("[model]\nhidden = 3\n", "needs a 'name'"),
        ("[model\nname=", "not valid TOML"),
        ('extends = "nowhere.toml"\n', "nowhere.toml: config file not found (extended by"),
        ('extends = "bad.toml"\n', "makes a cycle"),
        ("extends = 3\n", "extends must be the path of a base config file"),
    ],
)
def test_config_errors_name_file_and_key(tmp_path: Path, body: str, needle: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(UserError) as err:
        TrainConfig.from_toml(path)
    assert str(path) in str(err.value) and needle in str(err.value)


def test_config_extends_merges_tables_and_replaces_values(tmp_path: Path) -> None:
    write_config(tmp_path / "base.toml", model_extra="learn = false", train="seed = 3\nsource_weights = { a = 2.0 }")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mid.toml").write_text(
        'extends = "../base.toml"\n[train]\nepochs = 5\nsource_weights = { b = 3.0 }\n'
    )
    (tmp_path / "leaf.toml").write_text('extends = "sub/mid.toml"\n[model]\nlearn = true\n[train]\nlr = 0.5\n')
    cfg = TrainConfig.from_toml(tmp_path / "leaf.toml")
    assert cfg.model.name == "fake-linear" and cfg.model.options == {"learn": True}
    assert (cfg.train.epochs, cfg.train.lr, cfg.train.seed, cfg.train.batch_size) == (5, 0.5, 3, 8)
    assert cfg.train.source_weights == {"a": 2.0, "b": 3.0}  # tables merge key by key
    assert "extends" not in cfg.to_dict() and TrainConfig.from_dict(cfg.to_dict()) == cfg
    (tmp_path / "typo.toml").write_text('extends = "leaf.toml"\n[train]\nepoch = 3\n')
    with pytest.raises(UserError, match=r"typo.toml \(extends .*leaf.toml -> .*mid.toml -> .*base.toml\): unknown key"):
        TrainConfig.from_toml(tmp_path / "typo.toml")


def test_phase_10_configs_are_phase_9s_with_their_changes() -> None:
    base = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft9_euclidean.toml")
    sq = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft13_sq.toml")
    assert (sq.train.lr, sq.train.seed, sq.model.options["loss"]["variety_distance"]) == (6.25e-5, 28, "squared")
    assert sq.model.options["loss"]["kl_free_bits"] == base.model.options["loss"]["kl_free_bits"] == 0.1
    assert sq.model.options["latent"] == base.model.options["latent"] and sq.data == base.data
    assert sq.train.keep_epochs and sq.train.source_weights == {}
    assert sq.replace_train(lr=base.train.lr, seed=base.train.seed).train == base.train
    hr = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft12_hr_sq.toml")
    assert hr.train.source_weights == {"highway_ramp": 2.0} and hr.model.options["loss"]["variety_weight"] == 2.0


def test_session32_configs_train_what_their_headers_say() -> None:
    from wagdat.checkpoint import _model_config

    head = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft32_steer_only_head.toml")
    loss = head.model.options["loss"]
    assert head.train.train_only == ("initial_steer_mlp",) and loss["initial_steer_weight"] > 0
    assert all(loss[k] == 0 for k in ("gamma", "alpha", "beta", "variety_weight", "mode_weight", "point_weight"))
    adapt = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft32_decoder_adapt.toml")
    assert adapt.train.train_only == ("decoder.core",) and adapt.model.options["decoder"]["first_step_steer_rate_scale"]
    # The soup's ingredients may differ in their loss and training only (wagdat checkpoint average checks the rest).
    whole = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft31_steer_first3.toml")
    for name in ("hr", "sq", "ui", "hr_sq"):
        ingredient = TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft32_steer_first3_{name}.toml")
        assert _model_config(ingredient.model.options) == _model_config(whole.model.options), name
        assert ingredient.train.seed != whole.train.seed and ingredient.train.lr == whole.train.lr, name


def test_session33_early_control_config_trains_the_map_alone_on_the_variety_term() -> None:
    cfg = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control.toml")
    loss = cfg.model.options["loss"]
    assert cfg.train.train_only == ("decoder.early_control",) and cfg.model.options["decoder"]["early_control_steps"]
    assert loss["variety_weight"] > 0 and loss["variety_noise"] == "quantile"
    assert all(loss[k] == 0 for k in ("gamma", "alpha", "beta", "mode_weight", "point_weight"))
    # The probe: the shipped model's own config (its single sample's decoder kept), the first two steps scored.
    first = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control_first.toml")
    loss = first.model.options["loss"]
    assert first.train.train_only == ("decoder.early_control",) and first.train.select == "min_ade"
    assert first.model.options["latent"]["point_decoder"] and loss["variety_steps"] == 2 and loss["variety_weight"]
    assert all(loss[k] == 0 for k in ("gamma", "alpha", "beta", "mode_weight", "point_weight"))
    weighted = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control_weighted.toml")
    loss = weighted.model.options["loss"]
    assert weighted.train.train_only == ("decoder.early_control",) and weighted.train.seed != first.train.seed
    assert loss["variety_steps"] == 0 and loss["variety_early_weight"] == 9.0
    whole = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control_whole.toml")
    slow = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control_slow.toml")
    for cfg in (whole, slow):  # the whole horizon, the early steps not weighed, the single sample's decoder kept
        loss = cfg.model.options["loss"]
        assert cfg.train.train_only == ("decoder.early_control",) and cfg.model.options["latent"]["point_decoder"]
        assert loss["variety_steps"] == 0 and loss.get("variety_early_weight", 0.0) == 0.0
    assert whole.train.seed == slow.train.seed and (whole.train.lr, slow.train.lr) == (1e-3, 1e-4)
    from wagdat.config import DecoderConfig

    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="early_control_steps must be a non-negative integer"):
            DecoderConfig(early_control_steps=bad)  # type: ignore[arg-type]
    from wagdat.config import ModelConfig
    from wagdat.errors import UserError

    with pytest.raises(UserError, match="decoder.early_control_steps act on the bicycle decoder's controls"):
        ModelConfig.from_dict({"variant": "T+C", "decoder": {"early_control_steps": 2}})


def test_session34_decoder_config_trains_the_samples_decoder_and_keeps_the_single_samples() -> None:
    from wagdat.train import _trainable_parameters

    cfg = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft34_decoder_slow.toml")
    slow = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft33_early_control_slow.toml")
    # The early controls' config (its loss, rate and seed) with the whole decoder trained, every epoch kept for the
    # recipe's mean of epochs 2 and 3.
    assert cfg.model.options == slow.model.options
    assert (cfg.train.lr, cfg.train.seed) == (slow.train.lr, slow.train.seed)
    assert cfg.train.train_only == ("decoder",) and cfg.train.keep_epochs and not slow.train.keep_epochs
    model = SocialWaGDAT.from_config(cfg.model.options, {"dt": 0.5, "history_steps": 4, "horizon_steps": 10})
    trained = {id(p) for p in _trainable_parameters(model, cfg.train.train_only, "test", log=False)}
    names = {n for n, p in model.named_parameters() if id(p) in trained}
    assert names and all(n.startswith("decoder.") for n in names)
    assert {"decoder.early_control.weight", "decoder.core.head.weight"} <= names
    # The single sample's own decoder (there is one, a copy of the samples') stays as it is, and so does the rest.
    assert any(n.startswith("point_decoder.") for n, _ in model.named_parameters())


def test_session35_decoder_configs_differ_from_session34s_in_rate_seed_and_network_weights_only() -> None:
    base = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft34_decoder_slow.toml")
    names = ("decoder_slower", "decoder_ra", "round2_ra", "round2_hr")
    slower, ra, r2_ra, r2_hr = (TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft35_{n}.toml") for n in names)
    for cfg in (slower, ra, r2_ra, r2_hr):
        # The same model, loss and trained part (the samples' decoder), every epoch kept for the recipe's means.
        assert cfg.model.options == base.model.options
        assert cfg.train.train_only == ("decoder",) and cfg.train.keep_epochs and cfg.train.threads == 1
    # Five draws of the batches.
    assert len({base.train.seed, slower.train.seed, ra.train.seed, r2_ra.train.seed, r2_hr.train.seed}) == 5
    assert slower.train.lr == base.train.lr / 2 and slower.train.source_weights == base.train.source_weights
    # The chain's intersection twice per epoch stays (TOML tables merge through extends); the roundabout joins it.
    assert base.train.source_weights == {"intersection": 2.0}
    assert ra.train.lr == base.train.lr and ra.train.source_weights == {"intersection": 2.0, "roundabout": 2.0}
    # The second round: both at half the rate, the roundabout or the highway ramp twice beside the intersection.
    assert r2_ra.train.lr == r2_hr.train.lr == slower.train.lr
    assert r2_ra.train.source_weights == ra.train.source_weights
    assert r2_hr.train.source_weights == {"intersection": 2.0, "highway_ramp": 2.0}


def test_session36_configs_change_round2s_seed_dropout_and_trained_part_only() -> None:
    r2_ra = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft35_round2_ra.toml")
    ra, dropout = (TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft36_round3_{n}.toml") for n in ("ra", "dropout"))
    assert len({r2_ra.train.seed, ra.train.seed, dropout.train.seed}) == 3
    assert r2_ra.train.context_dropout == 0.1 and dropout.train.context_dropout == 0.3
    assert ra.model.options == dropout.model.options == r2_ra.model.options
    assert ra.replace_train(seed=r2_ra.train.seed).train == r2_ra.train
    assert dropout.replace_train(seed=r2_ra.train.seed, context_dropout=0.1).train == r2_ra.train
    # The shipped no-map decoder: session 35's half-rate decoder run with the option on, trained alone on the scenes
    # context dropout hides.
    slower = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft35_decoder_slower.toml")
    nomap = TrainConfig.from_toml(CONFIG_DIR / "vehicles_ft36_nomap_decoder.toml")
    assert nomap.model.options["decoder"] == {**slower.model.options.get("decoder", {}), "nomap_decoder": True}
    assert {k: v for k, v in nomap.model.options.items() if k != "decoder"} == {
        k: v for k, v in slower.model.options.items() if k != "decoder"
    }
    changed = {"seed": slower.train.seed, "train_only": slower.train.train_only, "context_dropout": 0.1}
    assert nomap.train.train_only == ("nomap_decoder",) and nomap.train.context_dropout == 0.99
    assert nomap.replace_train(**changed).train == slower.train


def test_later_rounds_change_round2s_seeds_only() -> None:
    for net in ("ra", "hr"):
        round2 = TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft35_round2_{net}.toml")
        later = [
            TrainConfig.from_toml(CONFIG_DIR / f"vehicles_{name}_{net}.toml")
            for name in ("ft37_round4", "ft37_round5", "ft38_round6", "ft38_round7", "ft39_round8", "ft39_round9")
        ]
        assert len({round2.train.seed, *(c.train.seed for c in later)}) == 1 + len(later)
        for cfg in later:
            assert cfg.model.options == round2.model.options
            assert cfg.replace_train(seed=round2.train.seed).train == round2.train


def test_session40_probes_change_round8_in_what_their_headers_say() -> None:
    """The encoder probe trains the encoder too, at a fifth of the rate; the first-step probe triples the first
    step's steering-rate bound; both keep round 8's runs otherwise (new seeds)."""
    for net in ("ra", "hr"):
        round8 = TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft39_round8_{net}.toml")
        enc, first3 = (
            TrainConfig.from_toml(CONFIG_DIR / f"vehicles_ft40_{n}_{net}.toml") for n in ("encoder_slow", "first3")
        )
        assert len({round8.train.seed, enc.train.seed, first3.train.seed}) == 3
        assert enc.train.train_only == ("decoder", "features", "history_encoder")
        assert enc.train.lr_scales == {"features": 0.2, "history_encoder": 0.2}
        changed = {"seed": round8.train.seed, "train_only": round8.train.train_only, "lr_scales": {}}
        assert enc.replace_train(**changed).train == round8.train and enc.model.options == round8.model.options
        assert first3.model.options["decoder"] == {
            **round8.model.options["decoder"],
            "first_step_steer_rate_scale": 3.0,
        }
        assert first3.replace_train(seed=round8.train.seed).train == round8.train


def test_shipped_configs_parse_and_name_registered_models() -> None:
    from wagdat.registry import registered_models

    names = sorted(p.name for p in CONFIG_DIR.glob("*.toml"))
    expected = {
        "vehicles.toml",
        "vehicles_T.toml",
        "vehicles_TC.toml",
        "vehicles_TC_noatt.toml",
        "mm_mlp.toml",
        "p_lstm.toml",
        "s_lstm.toml",
        "s_gan.toml",
        "pedestrians.toml",
    }
    assert expected <= set(names)
    known = registered_models()
    for name in names:
        cfg = TrainConfig.from_toml(CONFIG_DIR / name)
        assert cfg.model.name in known, f"{name}: {cfg.model.name} not registered (known {known})"


# --- the metric -------------------------------------------------------------------------------------------------


def test_min_ade_fde_sums_by_hand() -> None:
    # one scene, agent 0 real with 2 valid steps of 3, agent 1 padding; K = 2 samples.
    future = torch.tensor([[[[1.0, 0.0], [2.0, 0.0], [9.0, 9.0]], [[0.0, 0.0]] * 3]])  # [1, 2, 3, 2]
    mask = torch.tensor([[[True, True, False], [False, False, False]]])
    samples = torch.zeros(1, 2, 2, 3, 3)
    samples[0, 0, 0, :, 0] = torch.tensor([1.0, 2.0, 3.0]) + torch.tensor([0.0, 1.0, 0.0])  # errors 0, 1
    samples[0, 0, 1, :, 1] = 3.0  # errors sqrt(10), sqrt(13)
    sums = min_ade_fde_sums(samples, future, mask, torch.tensor([[True, False]]))
    assert sums.tolist() == pytest.approx([0.5, 1.0, 1.0])


# --- end to end -------------------------------------------------------------------------------------------------


def test_train_writes_checkpoints_and_resume_continues(dataset: Path, tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.toml", train="lr = 0.05")
    out = tmp_path / "run"
    assert run_cli(["train", "--dataset", str(dataset), "--config", str(cfg), "--out", str(out)]) == 0
    for name in ("best.pt", "last.pt", "train_state.pt", "history.json", "loss.png"):
        assert (out / name).is_file(), name
    history = json.loads((out / "history.json").read_text())
    assert [e["epoch"] for e in history["epochs"]] == [1, 2]
    assert all(math.isfinite(e["val"]["minADE_5"]) and e["val"]["val_agents"] > 0 for e in history["epochs"])
    payload, _ = read_checkpoint(out / "last.pt")
    meta = payload["meta"]
    assert meta["epochs"] == 2 and meta["dataset"] == str(dataset.resolve())
    assert meta["samples_per_s"] > 0 and meta["config"]["model"]["name"] == "fake-linear"
    assert meta["best"]["epoch"] in (1, 2)
    # train_state loads with weights_only (the shipped contract) and holds the optimizer state.
    state = torch.load(out / "train_state.pt", weights_only=True)
    assert state["epoch"] == 2 and state["optimizer"]["state"]
    # the checkpoint predicts.
    model = load_predictor(out / "best.pt")
    from wagdat.data.dataset import Collator, SceneDataset
    from wagdat.data.scenes import SceneSet as _SS

    ds = SceneDataset(_SS.load(dataset / "test.npz"))
    batch = Collator()([ds[0], ds[1]])
    samples = model.predict(batch.without_future(), 3)
    assert samples.shape == (2, batch.num_agents, 3, 10, 3) and torch.isfinite(samples).all()

    before = torch.load(out / "last.pt", weights_only=True)["state_dict"]["offset"].clone()
    assert run_cli(["train", "--dataset", str(dataset), "--out", str(out), "--resume", "--epochs", "3"]) == 0
    history = json.loads((out / "history.json").read_text())
    assert [e["epoch"] for e in history["epochs"]] == [1, 2, 3]
    after = torch.load(out / "last.pt", weights_only=True)
    assert after["meta"]["epochs"] == 3 and not torch.equal(after["state_dict"]["offset"], before)
    assert not list(out.glob("epoch_*.pt"))  # only with [train] keep_epochs


def test_keep_epochs_writes_every_epoch(dataset: Path, tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.toml", train="lr = 0.05\nkeep_epochs = true")
    out = tmp_path / "run"
    assert run_cli(["train", "--dataset", str(dataset), "--config", str(cfg), "--out", str(out)]) == 0
    assert sorted(f.name for f in out.glob("epoch_*.pt")) == ["epoch_001.pt", "epoch_002.pt"]
    first, second = (torch.load(out / f"epoch_00{i}.pt", weights_only=True) for i in (1, 2))
    last = torch.load(out / "last.pt", weights_only=True)
    assert first["meta"]["epochs"] == 1 and second["meta"]["epochs"] == 2
    assert torch.equal(second["state_dict"]["offset"], last["state_dict"]["offset"])
    assert not torch.equal(first["state_dict"]["offset"], second["state_dict"]["offset"])


def test_resume_with_a_new_config_takes_its_learning_rate(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = write_config(tmp_path / "a.toml", train="lr = 0.05")
    args = ["train", "--dataset", str(dataset), "--out", str(out)]
    assert run_cli([*args, "--config", str(first), "--epochs", "1"]) == 0
    assert torch.load(out / "train_state.pt", weights_only=True)["optimizer"]["param_groups"][0]["lr"] == 0.05
    second = write_config(tmp_path / "b.toml", train="lr = 0.01")
    assert run_cli([*args, "--config", str(second), "--resume"]) == 0
    state = torch.load(out / "train_state.pt", weights_only=True)
    assert state["epoch"] == 2 and state["optimizer"]["param_groups"][0]["lr"] == 0.01
    assert [e["epoch"] for e in json.loads((out / "history.json").read_text())["epochs"]] == [1, 2]


def test_init_from_copies_the_matching_parameters(dataset: Path, tmp_path: Path) -> None:
    from wagdat.model import SocialWaGDAT
    from wagdat.train import _warm_start

    extra = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
    torch.manual_seed(0)
    source = SocialWaGDAT.from_config({}, extra)
    target = SocialWaGDAT.from_config({"latent": {"prior": "modes", "prior_modes": 3}}, extra)
    fresh_prior = {k: v.clone() for k, v in target.prior.state_dict().items()}
    _warm_start(target, {"predictor": "wagdat", "state_dict": source.state_dict()}, "src", "wagdat", True)
    src = source.state_dict()
    for key, value in target.state_dict().items():
        if key.startswith("prior.net.") and key.endswith(("4.weight", "4.bias")):  # the head that changed shape
            assert value.shape != src[key].shape and torch.equal(value, fresh_prior[key.removeprefix("prior.")])
        else:
            assert torch.equal(value, src[key]), key
    with pytest.raises(UserError, match="holds a 'wagdat' model"):
        _warm_start(target, {"predictor": "wagdat", "state_dict": {}}, "src", "fake-linear", False)
    with pytest.raises(UserError, match="shares no parameter"):
        _warm_start(target, {"predictor": "wagdat", "state_dict": {"x": torch.zeros(1)}}, "src", "wagdat", False)

    # End to end through the CLI: a finished run seeds a new one; --resume with it is refused.
    cfg = write_config(tmp_path / "a.toml")
    one = ["--dataset", str(dataset), "--config", str(cfg), "--epochs", "1"]
    assert run_cli(["train", *one, "--out", str(tmp_path / "a")]) == 0
    args = ["train", *one, "--init-from", str(tmp_path / "a" / "best.pt")]
    assert run_cli([*args, "--out", str(tmp_path / "b")]) == 0
    assert json.loads((tmp_path / "b" / "history.json").read_text())["epochs"][0]["epoch"] == 1
    assert run_cli([*args, "--out", str(tmp_path / "a"), "--resume"]) != 0
    # A checkpoint whose weights diverged is refused before training, not by the first step's NaN loss.
    payload = torch.load(tmp_path / "a" / "best.pt", weights_only=True)
    nan = {k: torch.full_like(v, math.nan) if v.is_floating_point() else v for k, v in payload["state_dict"].items()}
    torch.save({**payload, "state_dict": nan}, tmp_path / "nan.pt")
    assert run_cli(["train", *one, "--init-from", str(tmp_path / "nan.pt"), "--out", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c").exists()


def test_init_fresh_keeps_the_named_parameters_initialised() -> None:
    """A displacement decoder from a bicycle decoder's checkpoint: ``init_fresh`` leaves the GRU's output head
    (the same shape, another meaning) as initialised and copies the rest; a prefix naming nothing is an error."""
    from wagdat.model import SocialWaGDAT
    from wagdat.train import _warm_start

    extra = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
    torch.manual_seed(0)
    source = SocialWaGDAT.from_config({"variant": "T+C+K"}, extra)
    with torch.no_grad():
        source.decoder.core.head.weight.normal_()  # the bicycle's head starts at zero: make it differ
    target = SocialWaGDAT.from_config({"variant": "T+C"}, extra)
    own_head = {k: v.clone() for k, v in target.decoder.core.head.state_dict().items()}
    payload = {"predictor": "wagdat", "state_dict": source.state_dict()}
    _warm_start(target, payload, "src", "wagdat", True, ("decoder.core.head",))
    src = source.state_dict()
    for key, value in target.state_dict().items():
        if key.startswith("decoder.core.head."):
            assert value.shape == src[key].shape
            assert torch.equal(value, own_head[key.removeprefix("decoder.core.head.")])
        else:
            assert torch.equal(value, src[key]), key
    assert not torch.equal(target.decoder.core.head.weight, source.decoder.core.head.weight)
    with pytest.raises(UserError, match=r"a.toml: \[train\] init_fresh \['decoder.head'\] matches no parameter"):
        _warm_start(target, payload, "src", "wagdat", False, ("decoder.head",), "a.toml")
    with pytest.raises(ValueError, match="init_fresh: must be a list"):
        TrainSettings(init_fresh="decoder")  # type: ignore[arg-type]


def test_train_only_trains_the_named_head_and_selects_on_ade_1(dataset: Path, tmp_path: Path) -> None:
    """A point-head fine-tune: only ``point_head.*`` moves, best.pt is chosen on the single-sample ADE."""
    modes = 'preset = "pedestrians"\nvariant = "T"\n[model.latent]\nprior = "modes"\nprior_modes = 3\n'
    modes += "[model.loss]\nvariety_samples = 3\n"
    small = "max_train_scenes = 16\nval_max_scenes = 8\npatience = 0\n"
    base = write_config(tmp_path / "base.toml", "wagdat", small, modes)
    assert (
        run_cli(
            ["train", "--dataset", str(dataset), "--config", str(base), "--epochs", "1", "--out", str(tmp_path / "a")]
        )
        == 0
    )
    point = modes.replace("prior_modes = 3\n", "prior_modes = 3\npoint_head = true\n")
    cfg = write_config(tmp_path / "p.toml", "wagdat", small + 'train_only = ["point_head"]\nselect = "ade_1"', point)
    init = tmp_path / "a" / "best.pt"
    result = train(dataset, TrainConfig.from_toml(cfg), tmp_path / "b", device="cpu", init_from=init)
    before, after = read_checkpoint(init)[0]["state_dict"], result.model.state_dict()
    moved = {k for k in after if k not in before or not torch.equal(after[k], before[k])}
    assert moved and all(k.startswith("point_head.") for k in moved)
    assert math.isfinite(result.best["ADE_1"]) and result.best["epoch"] >= 1
    history = json.loads((tmp_path / "b" / "history.json").read_text())["epochs"]
    assert all(e["val"]["minADE_5"] == history[0]["val"]["minADE_5"] for e in history)  # the samples did not move
    assert len(history) == 2 and result.best["ADE_1"] == min(e["val"]["ADE_1"] for e in history)
    wrong = TrainConfig.from_toml(cfg).replace_train(train_only=("pointhead",))
    with pytest.raises(UserError, match=r"train_only \['pointhead'\] matches no parameter.*point_head"):
        train(dataset, wrong, tmp_path / "c", device="cpu", init_from=init)
    with pytest.raises(UserError, match="select: must be"):
        TrainConfig.from_toml(write_config(tmp_path / "s.toml", train='select = "fde"'))


def test_training_the_single_samples_parts_alone_skips_the_k_samples(
    dataset: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``train_only`` = the point parts: ``point_loss`` alone runs (never the full loss), only those parts move."""
    point = 'preset = "pedestrians"\nvariant = "T"\n[model.latent]\npoint_latent = true\npoint_decoder = true\n'
    point += "point_encoder = true\n"
    small = "max_train_scenes = 16\nval_max_scenes = 8\npatience = 0\n"
    base = write_config(tmp_path / "base.toml", "wagdat", small, point)
    train(dataset, TrainConfig.from_toml(base).replace_train(epochs=1), tmp_path / "a", device="cpu")
    only = small + 'train_only = ["point_latent", "point_decoder", "point_encoder"]\nselect = "ade_1"\nlr = 1e-2'
    cfg = TrainConfig.from_toml(write_config(tmp_path / "p.toml", "wagdat", only, point))

    def full_loss(*_: object) -> None:
        raise AssertionError("the full training loss ran")

    monkeypatch.setattr(SocialWaGDAT, "training_loss", full_loss)
    result = train(dataset, cfg, tmp_path / "b", device="cpu", init_from=tmp_path / "a" / "best.pt")
    before, after = read_checkpoint(tmp_path / "a" / "best.pt")[0]["state_dict"], result.model.state_dict()
    moved = {k for k in after if not torch.equal(after[k], before[k])}
    assert moved and all(k.startswith(("point_latent.", "point_decoder.", "point_encoder.")) for k in moved)
    assert any(k.startswith("point_encoder.") for k in moved)
    history = json.loads((tmp_path / "b" / "history.json").read_text())["epochs"]
    assert set(history[0]["train"]) == {"loss", "point"} and history[0]["train"]["point"] > 0
    off = TrainConfig.from_toml(
        write_config(tmp_path / "z.toml", "wagdat", only, point + "[model.loss]\npoint_weight = 0\n")
    )
    with pytest.raises(UserError, match="point_weight is 0"):
        train(dataset, off, tmp_path / "c", device="cpu", init_from=tmp_path / "a" / "best.pt")
    assert not (tmp_path / "c").exists()


def test_training_the_nomap_decoder_alone_moves_it_alone_and_needs_context_dropout(
    dataset: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    small = "max_train_scenes = 16\nval_max_scenes = 8\npatience = 0\n"
    base = write_config(tmp_path / "base.toml", "wagdat", small)
    train(dataset, TrainConfig.from_toml(base).replace_train(epochs=1), tmp_path / "a", device="cpu")
    nomap = "[model.decoder]\nnomap_decoder = true\n"
    only = small + 'train_only = ["nomap_decoder"]\nlr = 1e-2\n'
    cfg = TrainConfig.from_toml(write_config(tmp_path / "n.toml", "wagdat", only + "context_dropout = 0.5", nomap))
    result = train(dataset, cfg, tmp_path / "b", device="cpu", init_from=tmp_path / "a" / "best.pt")
    before, after = read_checkpoint(tmp_path / "a" / "best.pt")[0]["state_dict"], result.model.state_dict()
    moved = {k for k in after if k not in before or not torch.equal(after[k], before[k])}
    assert moved and all(k.startswith("nomap_decoder.") for k in moved)
    # It started as the main decoder and learned: its weights differ from the main decoder's now.
    assert any(
        not torch.equal(after[k], after["nomap_decoder." + k[len("decoder.") :]])
        for k in after
        if k.startswith("decoder.")
    )
    off = TrainConfig.from_toml(write_config(tmp_path / "z.toml", "wagdat", only, nomap))
    with pytest.raises(UserError, match="context_dropout"):
        train(dataset, off, tmp_path / "c", device="cpu", init_from=tmp_path / "a" / "best.pt")
    assert not (tmp_path / "c").exists()
    # A config without the option, started from that file, drops the no-map decoder: the log says which tensors.
    with caplog.at_level(logging.WARNING, logger="wagdat.train"):
        train(dataset, TrainConfig.from_toml(base), tmp_path / "d", device="cpu", init_from=tmp_path / "b" / "best.pt")
    unused = [r.getMessage() for r in caplog.records if "not used by the configured model" in r.getMessage()]
    assert len(unused) == 1 and "nomap_decoder." in unused[0] and "'decoder." not in unused[0]


def test_early_stopping_and_time_budget(dataset: Path, tmp_path: Path) -> None:
    frozen = TrainConfig.from_toml(write_config(tmp_path / "c.toml", model_extra="learn = false", train="patience = 1"))
    result = train(dataset, frozen.replace_train(epochs=5), tmp_path / "a", device="cpu")
    assert result.stopped_because == "early stopping" and result.epochs_done == 2
    assert result.best["epoch"] == 1

    budget = TrainConfig.from_toml(write_config(tmp_path / "d.toml", train="max_train_minutes = 1e-6"))
    result = train(dataset, budget.replace_train(epochs=5), tmp_path / "b", device="cpu")
    assert result.stopped_because.startswith("time budget") and result.epochs_done == 1
    assert (tmp_path / "b" / "best.pt").is_file()
    # the budget counts over every resume: raising it (--max-minutes; 0 is none) continues the run
    args = ["train", "--dataset", str(dataset), "--out", str(tmp_path / "b"), "--resume", "--epochs", "3"]
    assert run_cli([*args, "--max-minutes", "-1"]) == 2  # a clear error, the run untouched
    assert run_cli([*args, "--max-minutes", "0"]) == 0
    state = torch.load(tmp_path / "b" / "train_state.pt", weights_only=True)
    assert state["stopped_because"] == "epochs done" and state["epoch"] == 3


def test_budget_cosine_lr_falls_from_lr_to_its_final_share() -> None:
    assert budget_cosine_lr(1e-3, 0.05, 0.0) == pytest.approx(1e-3)
    assert budget_cosine_lr(1e-3, 0.05, 0.5) == pytest.approx(1e-3 * (0.05 + 0.95 * 0.5))
    assert budget_cosine_lr(1e-3, 0.05, 1.0) == pytest.approx(5e-5)
    assert budget_cosine_lr(1e-3, 0.05, 3.0) == pytest.approx(5e-5)  # past the budget (the epoch's last steps)
    rates = [budget_cosine_lr(1.0, 0.0, f / 10) for f in range(11)]
    assert all(a > b for a, b in zip(rates, rates[1:], strict=False))


def test_cosine_budget_run_ends_at_the_final_rate(dataset: Path, tmp_path: Path) -> None:
    body = 'max_train_minutes = 1e-6\nlr = 0.05\nlr_schedule = "cosine_budget"\nlr_final_factor = 0.1'
    config = TrainConfig.from_toml(write_config(tmp_path / "c.toml", train=body))
    result = train(dataset, config, tmp_path / "run", device="cpu")
    assert result.stopped_because.startswith("time budget")
    state = torch.load(tmp_path / "run" / "train_state.pt", weights_only=True)
    assert state["optimizer"]["param_groups"][0]["lr"] == pytest.approx(0.005)  # the budget was spent at once
    history = json.loads((tmp_path / "run" / "history.json").read_text())["epochs"]
    assert history[-1]["lr"] == pytest.approx(0.005)


def test_lr_scales_give_each_prefix_its_rate_and_adams_first_step_follows() -> None:
    """The longest matching prefix sets a parameter's rate; Adam's first step moves each weight by its rate."""
    from wagdat.train import _param_groups

    model = nn.Sequential(nn.Linear(3, 4), nn.Sequential(nn.Linear(4, 4), nn.Linear(4, 1)))
    scales = {"1": 0.5, "1.1": 0.1}
    groups = _param_groups(model, list(model.parameters()), scales, "test", log=False)
    by_scale = {g["lr_scale"]: {id(p) for p in g["params"]} for g in groups}
    names = [["0.weight", "0.bias"], ["1.0.weight", "1.0.bias"], ["1.1.weight", "1.1.bias"]]
    assert [g["param_names"] for g in groups] == names  # in the model's order, whatever the scales
    assert by_scale == {
        0.1: {id(model[1][1].weight), id(model[1][1].bias)},
        0.5: {id(model[1][0].weight), id(model[1][0].bias)},
        1.0: {id(model[0].weight), id(model[0].bias)},
    }
    optimizer = torch.optim.Adam(groups, lr=1e-2)
    for group in optimizer.param_groups:
        group["lr"] = 1e-2 * group["lr_scale"]
    before = [p.detach().clone() for p in model.parameters()]
    model(torch.randn(8, 3)).pow(2).sum().backward()
    optimizer.step()
    steps = [(p.detach() - b).abs().max().item() for p, b in zip(model.parameters(), before, strict=True)]
    assert steps == pytest.approx([1e-2, 1e-2, 5e-3, 5e-3, 1e-3, 1e-3], rel=1e-3)
    with pytest.raises(UserError, match=r"lr_scales \['2'\] matches no trained parameter"):
        _param_groups(model, list(model.parameters()), {"2": 0.5}, "test", log=False)
    with pytest.raises(UserError, match=r"lr_scales \['0'\] matches no trained parameter"):
        _param_groups(model, list(model[1].parameters()), {"0": 0.5}, "test", log=False)  # frozen by train_only


def test_lr_scales_through_training_and_resume(dataset: Path, tmp_path: Path) -> None:
    """The stored rates are ``lr`` times each group's scale; a resume with other groups is refused cleanly."""
    out = tmp_path / "run"
    first = write_config(tmp_path / "a.toml", train="lr = 0.05\nlr_scales = { offset = 0.1 }")
    args = ["train", "--dataset", str(dataset), "--out", str(out)]
    assert run_cli([*args, "--config", str(first), "--epochs", "1"]) == 0
    groups = torch.load(out / "train_state.pt", weights_only=True)["optimizer"]["param_groups"]
    assert sorted((g["lr_scale"], g["lr"]) for g in groups) == [(0.1, pytest.approx(0.005)), (1.0, 0.05)]
    assert json.loads((out / "history.json").read_text())["epochs"][0]["lr"] == pytest.approx(0.05)
    second = write_config(tmp_path / "b.toml", train="lr = 0.01\nlr_scales = { offset = 2.0 }")
    assert run_cli([*args, "--config", str(second), "--resume"]) == 0
    groups = torch.load(out / "train_state.pt", weights_only=True)["optimizer"]["param_groups"]
    assert sorted((g["lr_scale"], g["lr"]) for g in groups) == [(1.0, 0.01), (2.0, pytest.approx(0.02))]
    third = write_config(tmp_path / "c.toml", train="lr = 0.01")
    with pytest.raises(UserError, match="2 parameter group\\(s\\), the config gives 1"):
        train(dataset, TrainConfig.from_toml(third), out, device="cpu", resume=True, epochs=3)
    fourth = write_config(tmp_path / "d.toml", train="lr = 0.01\nlr_scales = { log_noise = 0.5 }")
    with pytest.raises(UserError, match="optimizer groups other parameters than the config"):
        train(dataset, TrainConfig.from_toml(fourth), out, device="cpu", resume=True, epochs=3)


def test_context_pipeline_trains(dataset: Path, tmp_path: Path) -> None:
    cfg = TrainConfig.from_toml(
        write_config(
            tmp_path / "c.toml",
            model_extra="use_context = true",
            train="context_dropout = 0.5\nlr = 0.05",
            data="patch_size = 4",
        )
    ).replace_train(epochs=1)
    result = train(dataset, cfg, tmp_path / "run", device="cpu")
    assert result.model.ctx_weight.abs().sum() > 0  # gradients reached the context path
    payload, _ = read_checkpoint(tmp_path / "run" / "best.pt")
    assert payload["meta"]["config"]["data"]["patch_size"] == 4


def test_mixed_buckets_hold_every_network(dataset: Path) -> None:
    from wagdat.train import DistInfo, _make_loader, make_torch_dataset, open_dataset

    train_split = open_dataset(dataset).split("train")
    ds = torch.utils.data.Subset(make_torch_dataset(train_split), list(range(0, len(train_split.t0), 2)))
    sources = np.asarray(train_split.source_id)[ds.indices]
    for mix in (False, True):
        _, sampler = _make_loader(ds, None, 8, True, 0, DistInfo(), 0, 50, mix)
        batches = list(sampler)
        assert sorted(i for b in batches for i in b) == list(range(len(ds)))
        if mix:  # every full batch holds both networks; the sampler got the Subset's own sources
            assert sampler.groups is not None and np.array_equal(sampler.groups, sources)
            assert all(len(set(sources[b])) == 2 for b in batches if len(b) == 8)
        else:
            assert sampler.groups is None


def test_source_weights_train_more_on_the_named_network(dataset: Path) -> None:
    from wagdat.train import DistInfo, _make_loader, _scene_weights, make_torch_dataset, open_dataset

    train_split = open_dataset(dataset).split("train")
    ds = make_torch_dataset(train_split)
    first, sources = train_split.sources[0], np.asarray(train_split.source_id)
    weights = _scene_weights(ds, {first: 3.0}, "cfg")
    assert np.array_equal(weights, np.where(sources == 0, 3.0, 1.0))
    _, sampler = _make_loader(ds, None, 8, True, 0, DistInfo(), 0, 50, True, weights)
    visits = np.bincount([i for b in sampler for i in b], minlength=len(ds))
    assert np.array_equal(visits, np.where(sources == 0, 3, 1))
    with pytest.raises(UserError, match=r"names nowhere .*its sources: " + ", ".join(train_split.sources)):
        _scene_weights(ds, {"nowhere": 2.0}, "cfg")


# --- bad input --------------------------------------------------------------------------------------------------


def test_bad_inputs_fail_cleanly(dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = write_config(tmp_path / "good.toml")
    out = tmp_path / "out"

    def fails(args: list[str], *needles: str) -> None:
        assert run_cli(["train", *args, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1, err
        for needle in needles:
            assert needle in err, err
        assert not out.exists(), "a failed run left files behind"

    fails(["--dataset", str(tmp_path / "nope"), "--config", str(good)], "nope", "not found")
    fails(["--dataset", str(dataset), "--config", str(tmp_path / "missing.toml")], "missing.toml")
    bad_key = tmp_path / "bad.toml"
    bad_key.write_text('[model]\nname = "fake-linear"\n[train]\nepoch = 3\n')
    fails(["--dataset", str(dataset), "--config", str(bad_key)], "bad.toml", "epoch")
    fails(["--dataset", str(dataset), "--config", str(write_config(tmp_path / "u.toml", model="no-such"))], "no-such")
    bad_opt = write_config(tmp_path / "o.toml", model_extra="wings = 2")
    fails(["--dataset", str(dataset), "--config", str(bad_opt)], "o.toml", "wings")
    fails(["--dataset", str(dataset), "--resume"], "train_state.pt")
    fails(["--dataset", str(dataset), "--config", str(good), "--seed", str(2**32)], "seed", "2**32 - 1")
    fails(["--dataset", str(dataset), "--config", str(good), "--threads", "100000"], "threads", "at most 256")
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert run_cli(["train", "--dataset", str(dataset), "--config", str(good), "--out", str(a_file / "run")]) == 2
    assert f"--out: {a_file} (above {a_file / 'run'}) exists and is not a folder" in capsys.readouterr().err

    empty = tmp_path / "empty_ds"
    make_dataset(empty, networks=("roundabout",))
    SceneSet.empty(WindowSpec.vehicles()).save(empty / "val.npz")
    fails(["--dataset", str(empty), "--config", str(good)], "val")


# --- distributed ------------------------------------------------------------------------------------------------


def _ddp_worker(rank: int, world: int, port: int, dataset: str, config: str, out: str, result_dir: str) -> None:
    os.environ.update(
        MASTER_ADDR="127.0.0.1",
        MASTER_PORT=str(port),
        RANK=str(rank),
        WORLD_SIZE=str(world),
        LOCAL_RANK=str(rank),
        LOCAL_WORLD_SIZE=str(world),
    )
    cfg = TrainConfig.from_toml(config)
    result = train(dataset, cfg, out, device="cpu")
    state = {k: v.detach().clone() for k, v in result.model.state_dict().items()}
    torch.save({"state": state, "history": len(result.history)}, Path(result_dir) / f"rank{rank}.pt")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_ddp_two_processes_keep_replicas_in_sync(dataset: Path, tmp_path: Path) -> None:
    import torch.multiprocessing as mp

    cfg = write_config(tmp_path / "c.toml", train="lr = 0.05\nmax_train_scenes = 24")
    out, res = tmp_path / "run", tmp_path / "res"
    res.mkdir()
    mp.spawn(_ddp_worker, args=(2, _free_port(), str(dataset), str(cfg), str(out), str(res)), nprocs=2, join=True)
    r0 = torch.load(res / "rank0.pt", weights_only=True)
    r1 = torch.load(res / "rank1.pt", weights_only=True)
    assert r0["history"] == r1["history"] == 2
    for name, value in r0["state"].items():
        assert torch.equal(value, r1["state"][name]), name
    assert r0["state"]["offset"].abs().sum() > 0  # it trained
    assert (out / "best.pt").is_file() and (out / "history.json").is_file()
    meta = read_checkpoint(out / "last.pt")[0]["meta"]
    assert meta["world_size"] == 2


@pytest.mark.slow
def test_real_model_trains_from_the_shipped_config(dataset: Path, tmp_path: Path) -> None:
    """The shipped default config builds the real Social-WaGDAT and trains it a few scenes end to end."""
    shipped = TrainConfig.from_toml(CONFIG_DIR / "vehicles.toml")
    cfg = shipped.replace_train(epochs=1, batch_size=4, max_train_scenes=8, val_max_scenes=4, val_k=3, threads=1)
    result = train(dataset, cfg, tmp_path / "run", device="cpu")
    assert result.epochs_done == 1 and math.isfinite(result.best["minADE_3"])
    model = load_predictor(tmp_path / "run" / "best.pt")
    assert model.info.name == "wagdat" and model.info.uses_context
