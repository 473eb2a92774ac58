"""The model registry: which checkpoints of a folder are served (``WAGDAT_MODELS``)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from pydantic import ValidationError

from service.registry import load_registry
from service.settings import Settings
from wagdat.baselines import MMMLP
from wagdat.checkpoint import save_model
from wagdat.errors import UserError

SETUP = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6, "kind": "vehicle"}


@pytest.fixture
def model_dir(tmp_path: Path) -> Path:
    torch.manual_seed(0)
    for name in ("alpha", "beta"):
        model = MMMLP.from_config({"hidden": 8, "layers": 1, "num_modes": 2}, dict(SETUP))
        save_model(tmp_path / f"{name}.pt", "mm-mlp", model)
    return tmp_path


def test_every_checkpoint_without_a_filter(model_dir: Path) -> None:
    registry = load_registry(model_dir, True, "wagdat")
    assert {"alpha", "beta", "cvm"} <= set(registry.models)
    assert registry.default_model == "alpha"  # no "wagdat": the first vehicle checkpoint


def test_the_filter_loads_the_named_checkpoints_and_keeps_the_builtins(model_dir: Path) -> None:
    registry = load_registry(model_dir, True, "wagdat", ("beta", "cvm"))
    assert "alpha" not in registry.models
    assert registry.models["beta"].source == model_dir / "beta.pt"
    assert {"cvm", "cvm-s", "lr"} <= set(registry.models)
    assert registry.default_model == "beta"


def test_an_unknown_name_lists_the_folder_and_the_builtins(model_dir: Path) -> None:
    with pytest.raises(UserError) as err:
        load_registry(model_dir, True, "wagdat", ("beta", "gamma"))
    message = str(err.value)
    assert message.startswith(f"WAGDAT_MODELS / --models: gamma neither a checkpoint of {model_dir} ")
    assert message.endswith("(it holds alpha, beta) nor a builtin baseline (cvm, cvm-s, lr)")


def test_settings_parse_the_names(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WAGDAT_MODELS", " wagdat, mm-mlp ")
    assert Settings().model_names == ("wagdat", "mm-mlp")
    monkeypatch.setenv("WAGDAT_MODELS", "")
    assert Settings().model_names is None
    monkeypatch.setenv("WAGDAT_MODELS", "wagdat,,mm-mlp")
    with pytest.raises(ValidationError, match="an empty name"):
        Settings()
