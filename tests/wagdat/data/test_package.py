"""``wagdat.data`` re-exports its public names lazily: each one resolves to the object of its submodule."""

from __future__ import annotations

import importlib

import pytest

import wagdat.data


def test_every_public_name_resolves_to_its_submodules_object() -> None:
    assert sorted(wagdat.data.__all__) == sorted(wagdat.data._WHERE)
    for name, module in wagdat.data._WHERE.items():
        assert getattr(wagdat.data, name) is getattr(importlib.import_module(f"wagdat.data.{module}"), name)
    assert wagdat.data.context is importlib.import_module("wagdat.data.context")  # submodules, as before
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = wagdat.data.nothing
