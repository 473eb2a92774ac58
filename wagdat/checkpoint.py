"""Checkpoints: one ``.pt`` file per trained predictor, loaded with ``torch.load(..., weights_only=True)``.

Layout of the file (a plain dict of tensors, numbers, strings, lists and dicts, so ``weights_only`` loads it):

- ``format_version``: int, ``CHECKPOINT_FORMAT_VERSION``;
- ``predictor``: the registry name of the class that rebuilds it (``wagdat``, ``mm-mlp``, ...);
- ``config``: the predictor's configuration as a JSON-like dict (its frozen dataclass, serialised);
- ``state_dict``: the parameters;
- ``extra``: anything else the class needs (context maps, normalisation constants), tensors or plain values;
- ``meta``: provenance (dataset, epochs, metrics, git commit), informative only.

The version reported to clients is a content hash (sha256, first 12 hex digits) of the file's bytes.
"""

from __future__ import annotations

import hashlib
import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes
from wagdat.predictor import Predictor

CHECKPOINT_FORMAT_VERSION = 1

# name -> function(config, state_dict, extra, version) -> Predictor
_LOADERS: dict[str, Callable[[dict[str, Any], dict[str, Any], dict[str, Any], str], Predictor]] = {}


def register_loader(
    name: str,
) -> Callable[[Callable[..., Predictor]], Callable[..., Predictor]]:
    """Decorator: ``@register_loader("mm-mlp")`` on a function that rebuilds a predictor from a checkpoint."""

    def deco(fn: Callable[..., Predictor]) -> Callable[..., Predictor]:
        _LOADERS[name] = fn
        return fn

    return deco


def save_checkpoint(
    path: str | os.PathLike,
    predictor: str,
    config: dict[str, Any],
    state_dict: dict[str, Any],
    extra: dict[str, Any] | None = None,
    meta: dict[str, Any] | None = None,
) -> str:
    """Write a checkpoint atomically; returns its content hash (the version clients see)."""
    payload = {
        "format_version": CHECKPOINT_FORMAT_VERSION,
        "predictor": predictor,
        "config": config,
        "state_dict": {k: v.detach().cpu() for k, v in state_dict.items()},
        "extra": extra or {},
        "meta": meta or {},
    }
    buf = io.BytesIO()
    torch.save(payload, buf)
    data = buf.getvalue()
    atomic_write_bytes(path, data)
    return content_hash(data)


def content_hash(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:12]


def read_checkpoint(path: str | os.PathLike) -> tuple[dict[str, Any], str]:
    """Load the raw checkpoint dict and its content hash; ``UserError`` names the file and the problem."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: checkpoint not found")
    data = path.read_bytes()
    try:
        payload = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for truncated or foreign files
        raise UserError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(payload, dict) or "format_version" not in payload:
        raise UserError(f"{path}: not a wagdat checkpoint (no format_version)")
    if payload["format_version"] != CHECKPOINT_FORMAT_VERSION:
        raise UserError(
            f"{path}: checkpoint format version {payload['format_version']}, "
            f"this wagdat reads version {CHECKPOINT_FORMAT_VERSION}"
        )
    for key in ("predictor", "config", "state_dict"):
        if key not in payload:
            raise UserError(f"{path}: checkpoint has no {key!r}")
    return payload, content_hash(data)


def load_predictor(path: str | os.PathLike) -> Predictor:
    """Rebuild the predictor stored at ``path``."""
    payload, version = read_checkpoint(path)
    _import_builtin_loaders()
    name = payload["predictor"]
    if name not in _LOADERS:
        raise UserError(f"{path}: unknown predictor {name!r} (known: {', '.join(sorted(_LOADERS))})")
    try:
        return _LOADERS[name](payload["config"], payload["state_dict"], payload.get("extra", {}), version)
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise UserError(f"{path}: checkpoint does not match predictor {name!r} ({exc})") from None


def _import_builtin_loaders() -> None:
    # Importing the modules registers their loaders; kept lazy so that reading a checkpoint's header is cheap.
    import importlib

    for module in ("wagdat.model", "wagdat.baselines"):
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
