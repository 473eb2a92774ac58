"""Shared fixtures: fixed seeds, the ETH/UCY root, a small synthetic Tracks factory."""

from __future__ import annotations

import os
import random
from pathlib import Path

import numpy as np
import pytest
import torch

REPO_ROOT = Path(__file__).resolve().parents[1]
ETH_UCY_ROOT = Path(os.environ.get("WAGDAT_ETH_UCY", REPO_ROOT.parent / "shared" / "data" / "eth_ucy"))


# Small tensors run faster on one thread, and tests must not oversubscribe the 2 CI cores.
torch.set_num_threads(1)


@pytest.fixture(autouse=True)
def _fixed_seeds() -> None:
    random.seed(0)
    np.random.seed(0)  # noqa: NPY002 - seeds code that still uses the legacy global generator
    torch.manual_seed(0)


@pytest.fixture
def eth_ucy_root() -> Path:
    if not (ETH_UCY_ROOT / "README.md").exists():
        pytest.fail(f"ETH/UCY data not found at {ETH_UCY_ROOT} (set WAGDAT_ETH_UCY)")
    return ETH_UCY_ROOT
