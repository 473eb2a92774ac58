"""Checkpoints: one ``.pt`` file per trained predictor, loaded with ``torch.load(..., weights_only=True)``.

Layout of the file (a plain dict of tensors, numbers, strings, lists and dicts, so ``weights_only`` loads it):

- ``format_version``: int, ``CHECKPOINT_FORMAT_VERSION``;
- ``predictor``: the ``wagdat.registry`` name of the class that rebuilds it (``wagdat``, ``mm-mlp``, ...);
- ``config``: the predictor's configuration as a JSON-like dict (its frozen dataclass, serialised);
- ``state_dict``: the parameters;
- ``extra``: anything else the class needs (context maps, normalisation constants), tensors or plain values;
- ``meta``: provenance (dataset, epochs, metrics, git commit), informative only.

The version reported to clients is a content hash (sha256, first 12 hex digits) of the file's bytes.

Format versions: 2 adds ``decoder.reference_point`` to Social-WaGDAT's config, 3 ``decoder.steer_rate_bound``.
Older files still load: ``read_checkpoint`` upgrades them in memory (a version-1 ``wagdat`` decodes from the
vehicle centre, a version-1 or 2 one with the fixed steering-rate bound, what each was trained with), so the
default of a new option never silently changes an old model.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import os
from pathlib import Path
from typing import Any

import torch

from wagdat.config import CANDIDATES_RANGE, SAMPLE_NOISES, SAMPLE_ORDERS, SAMPLE_SELECTS
from wagdat.errors import UserError
from wagdat.io import atomic_write_bytes
from wagdat.predictor import Predictor
from wagdat.registry import model_class

CHECKPOINT_FORMAT_VERSION = 3
READABLE_FORMAT_VERSIONS = (1, 2, 3)


def _upgrade(payload: dict[str, Any], decoder_defaults: dict[str, Any], version: int) -> dict[str, Any]:
    """``payload`` as format ``version``: a Social-WaGDAT config gets ``decoder_defaults`` where it lacks them."""
    config = payload.get("config")
    if payload.get("predictor") == "wagdat" and isinstance(config, dict):
        decoder = {**decoder_defaults, **(config.get("decoder") or {})}
        payload = {**payload, "config": {**config, "decoder": decoder}}
    return {**payload, "format_version": version}


# What each older format's Social-WaGDAT was trained with, where a later format added an option.
_UPGRADES = {
    1: ({"reference_point": "centre"}, 2),  # the bicycle integrated the vehicle centre
    2: ({"steer_rate_bound": "fixed"}, 3),  # the steering rate had a fixed bound
}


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


def load_failure(exc: Exception) -> str:
    """One line for why ``torch.load`` failed: its weights-only unpickler's own reason rather than the paragraphs
    around it (which advise ``weights_only=False``, which a service must not do with a file it did not write)."""
    if isinstance(exc, EOFError | OSError) or not str(exc).strip():  # torch's reading of a cut-off file
        return f"the file ends early or is damaged: empty or truncated? ({type(exc).__name__}: {str(exc)[:80]})"
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    marker = "WeightsUnpickler error:"
    for i, line in enumerate(lines):
        if marker in line:
            reason = line.split(marker, 1)[1].strip() or (lines[i + 1] if i + 1 < len(lines) else "")
            return f"not a torch file of tensors and plain data; the weights-only loader says: {reason[:160]}"
    first = (lines[0] if lines else "").split(". ")[0]  # the first sentence: the rest is advice
    return f"{type(exc).__name__}: {first[:160]}"


def read_checkpoint(path: str | os.PathLike) -> tuple[dict[str, Any], str]:
    """Load the raw checkpoint dict and its content hash; ``UserError`` names the file and the problem."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{path}: is a folder, expected a checkpoint file (.pt)")
    if not path.is_file():
        raise UserError(f"{path}: checkpoint not found")
    data = path.read_bytes()
    try:
        payload = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for truncated or foreign files
        raise UserError(f"{path}: not a readable checkpoint ({load_failure(exc)})") from None
    if not isinstance(payload, dict) or "format_version" not in payload:
        raise UserError(f"{path}: not a wagdat checkpoint (no format_version)")
    if payload["format_version"] not in READABLE_FORMAT_VERSIONS:
        readable = ", ".join(map(str, READABLE_FORMAT_VERSIONS))
        raise UserError(
            f"{path}: checkpoint format version {payload['format_version']}, this wagdat reads versions {readable}"
        )
    stored = payload["format_version"]
    while payload["format_version"] in _UPGRADES:
        defaults, version = _UPGRADES[payload["format_version"]]
        payload = _upgrade(payload, defaults, version)
    if payload["format_version"] != stored:
        payload["upgraded_from"] = stored
    for key in ("predictor", "config", "state_dict"):
        if key not in payload:
            raise UserError(f"{path}: checkpoint has no {key!r}")
    return payload, content_hash(data)


def load_predictor(path: str | os.PathLike) -> Predictor:
    """Rebuild the trained predictor stored at ``path`` (in eval mode, its ``info.version`` the content hash)."""
    payload, version = read_checkpoint(path)
    name = payload["predictor"]
    model = build_model(path, name, payload["config"], payload.get("extra", {}), payload["state_dict"])
    model.eval()
    model.info = dataclasses.replace(model.info, version=version)
    return model


def build_model(
    path: str | os.PathLike, name: str, config: dict[str, Any], extra: dict[str, Any], state_dict: dict[str, Any]
) -> Any:
    """The registered model ``name`` built from ``config`` and ``extra`` with ``state_dict`` loaded, as
    ``load_predictor`` loads it; a config that does not build or weights that do not fit are a ``UserError``
    naming ``path``."""
    try:
        cls = model_class(name)
    except UserError as exc:
        raise UserError(f"{path}: {exc}") from None
    try:
        model = cls.from_config(config, extra)
        model.load_state_dict(state_dict)
    except (UserError, KeyError, TypeError, ValueError, RuntimeError) as exc:
        first = " ".join(str(exc).split())  # one line: torch's mismatch report spans several
        raise UserError(f"{path}: checkpoint does not match model {name!r} ({first[:300]})") from None
    check_finite(path, state_dict)
    return model


def check_finite(path: str | os.PathLike, state_dict: dict[str, Any]) -> None:
    """A ``UserError`` naming ``path`` when a floating-point tensor of ``state_dict`` holds NaN or infinity."""
    bad = [
        key
        for key, value in state_dict.items()
        if isinstance(value, torch.Tensor) and value.is_floating_point() and not bool(torch.isfinite(value).all())
    ]
    if bad:
        raise UserError(
            f"{path}: {len(bad)} weight tensor(s) hold NaN or infinity ({', '.join(bad[:3])}"
            f"{', ...' if len(bad) > 3 else ''}): a run that diverged?"
        )


def save_model(path: str | os.PathLike, name: str, model: Any, meta: dict[str, Any] | None = None) -> str:
    """Save a registered ``TrainableModel`` (see ``wagdat.registry``); returns the content hash."""
    return save_checkpoint(path, name, model.config_dict(), model.state_dict(), model.extra_state(), meta)


# The config keys that change how a trained Social-WaGDAT samples, not what it learned: safe to set afterwards.
SAMPLING_KEYS = ("sample_select", "sample_candidates", "sample_order", "sample_noise")


def set_sampling(
    source: str | os.PathLike,
    target: str | os.PathLike,
    select: str | None = None,
    candidates: float | None = None,
    order: str | None = None,
    noise: str | None = None,
) -> str:
    """Write ``source``'s Social-WaGDAT to ``target`` with ``latent.sample_select``, ``sample_candidates``,
    ``sample_order`` and ``sample_noise`` set (``None``: keep the stored value).

    The weights and everything else stay as trained; ``meta["sampling"]`` records the source's version and the
    setting. ``target`` may be ``source`` (written atomically). Returns the new content hash.

    Raises:
        UserError: an unreadable checkpoint, one that is not Social-WaGDAT, nothing to set, or a bad value (named).
    """
    if select is None and candidates is None and order is None and noise is None:
        raise UserError("nothing to set: give --select, --candidates, --order or --noise")
    for flag, value, choices in (
        ("--select", select, SAMPLE_SELECTS),
        ("--order", order, SAMPLE_ORDERS),
        ("--noise", noise, SAMPLE_NOISES),
    ):
        if value is not None and value not in choices:
            raise UserError(f"{flag}: must be one of {', '.join(choices)}, got {value!r}")
    low, high = CANDIDATES_RANGE
    if candidates is not None and not low <= candidates <= high:  # NaN fails too
        raise UserError(f"--candidates: prior draws per kept sample, in [{low:g}, {high:g}], got {candidates!r}")
    payload, version = read_checkpoint(source)
    if payload["predictor"] != "wagdat":
        raise UserError(f"{source}: a {payload['predictor']!r} checkpoint; sample selection is Social-WaGDAT's")
    latent = dict(payload["config"].get("latent") or {})
    values = (select, candidates, order, noise)
    for key, value in zip(SAMPLING_KEYS, values, strict=True):
        if value is not None:
            latent[key] = value
    config = {**payload["config"], "latent": latent}
    build_model(source, "wagdat", config, payload.get("extra", {}), payload["state_dict"])  # as it will load
    setting = {k: latent[k] for k in SAMPLING_KEYS if k in latent}
    meta = {**payload.get("meta", {}), "sampling": {"from_version": version, **setting}}
    return save_checkpoint(target, "wagdat", config, payload["state_dict"], payload.get("extra", {}), meta)


def _equal(a: Any, b: Any) -> bool:
    """Deep equality of checkpoint parts (dicts, lists, tensors, plain values)."""
    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        return isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor) and a.shape == b.shape and torch.equal(a, b)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def _model_config(config: dict[str, Any]) -> dict[str, Any]:
    """The config without what averaging may differ in: the loss weights (training only) and the sampling keys."""
    latent = {k: v for k, v in (config.get("latent") or {}).items() if k not in SAMPLING_KEYS}
    return {**{k: v for k, v in config.items() if k != "loss"}, "latent": latent}


def average_checkpoints(sources: list[str | os.PathLike], target: str | os.PathLike) -> str:
    """Write the uniform average of the weights of ``sources`` to ``target`` (a "model soup": fine-tunes of one
    model, whatever their seeds or loss weights, averaged parameter by parameter, Wortsman et al. 2022).

    The sources must be the same predictor with the same architecture and data settings (config, apart from the
    loss weights and the sampling keys, and ``extra`` equal), their integer tensors equal. The result keeps the
    first source's config (its sampling and loss weights), ``extra`` and training record (``meta``, whose data
    settings ``wagdat evaluate`` reads); ``meta["average"]`` lists the sources and their versions. Returns the new
    content hash.

    Raises:
        UserError: fewer than two sources, an unreadable one, or one that differs from the first (named).
    """
    if len(sources) < 2:
        raise UserError(f"averaging needs at least two checkpoints, got {len(sources)}")
    first, *rest = (read_checkpoint(path) for path in sources)
    base = first[0]
    sums = {k: v.double() if v.is_floating_point() else v for k, v in base["state_dict"].items()}
    for path, (payload, _) in zip(sources[1:], rest, strict=True):
        if payload["predictor"] != base["predictor"]:
            raise UserError(f"{path}: a {payload['predictor']!r} checkpoint, {sources[0]} is {base['predictor']!r}")
        if not _equal(_model_config(payload["config"]), _model_config(base["config"])):
            raise UserError(f"{path}: its model config differs from {sources[0]}'s (beyond the loss and sampling)")
        if not _equal(payload.get("extra", {}), base.get("extra", {})):
            raise UserError(f"{path}: trained on other data settings than {sources[0]} (extra differs)")
        state = payload["state_dict"]
        if state.keys() != sums.keys() or any(state[k].shape != sums[k].shape for k in sums):
            raise UserError(f"{path}: its parameters differ from {sources[0]}'s in names or shapes")
        for key, value in state.items():
            if value.is_floating_point():
                sums[key] = sums[key] + value.double()
            elif not torch.equal(value, sums[key]):
                raise UserError(f"{path}: its {key!r} (not a float tensor) differs from {sources[0]}'s")
    count = len(sources)
    state_dict = {
        k: (v / count).to(base["state_dict"][k].dtype) if v.is_floating_point() else v for k, v in sums.items()
    }
    build_model(sources[0], base["predictor"], base["config"], base.get("extra", {}), state_dict)  # as it will load
    versions = [first[1]] + [version for _, version in rest]
    meta = {**base.get("meta", {}), "average": {"sources": [str(p) for p in sources], "from_versions": versions}}
    return save_checkpoint(target, base["predictor"], base["config"], state_dict, base.get("extra", {}), meta)


def describe_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """What the checkpoint at ``path`` holds, as plain data (``wagdat checkpoint info``): its version, format,
    size, parameter count, data settings (``kind``, ``dt``, steps), context maps, the resolved model config (every
    default filled in), and the training record (``meta`` as stored, JSON-clean as wagdat writes it: dataset,
    config file, epochs, best validation figures, and the ``average`` / ``sampling`` steps that made it).

    Raises:
        UserError: a missing or unreadable checkpoint, or one that does not build (named, as ``load_predictor``).
    """
    path = Path(path)
    payload, version = read_checkpoint(path)
    extra = payload.get("extra") or {}
    model = build_model(path, payload["predictor"], payload["config"], extra, payload["state_dict"])
    maps = extra.get("context_maps") or {}
    return {
        "path": str(path),
        "predictor": payload["predictor"],
        "version": version,
        "format_version": payload.get("upgraded_from", payload["format_version"]),
        "size_bytes": path.stat().st_size,
        "parameters": sum(int(p.numel()) for p in model.parameters()),
        "data": {k: extra[k] for k in ("kind", "dt", "history_steps", "horizon_steps") if k in extra},
        "context_maps": {
            name: {"cells": list(m["density"].shape), "resolution_m": float(m["resolution"])}
            for name, m in maps.items()
        },
        "patch_spec": extra.get("patch_spec"),
        "config": model.config_dict(),
        "meta": payload.get("meta") or {},
    }


def format_description(info: dict[str, Any]) -> str:
    """``describe_checkpoint``'s result as a few aligned lines for a terminal."""
    lines = [
        (
            "model",
            f"{info['predictor']}, version {info['version']} (format {info['format_version']}, "
            f"{info['size_bytes'] / 1e6:.1f} MB, {info['parameters']:,} parameters)",
        )
    ]
    data = info["data"]
    if data:
        dt = float(data.get("dt", 0.0))
        steps = []
        if "history_steps" in data:  # points up to t0, so one interval fewer than points
            steps.append(f"history {data['history_steps']} points ({(data['history_steps'] - 1) * dt:g} s to t0)")
        if "horizon_steps" in data:
            steps.append(f"horizon {data['horizon_steps']} steps ({data['horizon_steps'] * dt:g} s)")
        lines.append(("data", ", ".join([str(data.get("kind", "?")), f"dt {dt:g} s", *steps])))
    maps = info["context_maps"]
    if maps:
        bins = sorted({m["resolution_m"] for m in maps.values()})
        text = f"{len(maps)} maps ({', '.join(sorted(maps))}; {'/'.join(f'{b:g}' for b in bins)} m bins)"
        patch = info.get("patch_spec") or {}
        if patch:
            text += (
                f"; patches of {patch['size']} x {patch['size']} cells at {patch['resolution']:g} m, "
                f"{patch['forward_offset']:g} m ahead"
            )
        lines.append(("context", text))
    config = info["config"]
    latent = config.get("latent") or {}
    if "variant" in config:
        text = f"variant {config['variant']}"
        if latent:
            text += "; samples " + ", ".join(f"{k.removeprefix('sample_')} {latent[k]}" for k in SAMPLING_KEYS)
        lines.append(("config", text))
    meta = info["meta"]
    if "epochs" in meta or "dataset" in meta:
        minutes = f", {meta['wall_time_s'] / 60:.1f} min" if "wall_time_s" in meta else ""
        where = f" on {meta['device']} x {meta.get('world_size', 1)}" if "device" in meta else ""
        epochs = meta.get("epochs", "?")
        lines.append(
            (
                "trained",
                f"on {meta.get('dataset', '?')} with {meta.get('config_file') or 'a config'}: "
                f"{epochs} epoch{'' if epochs == 1 else 's'}{minutes}{where}",
            )
        )
    else:
        lines.append(("trained", "no training record"))
    best = meta.get("best") or {}
    figures = [f"{k} {v:.3f} m" for k, v in best.items() if ("ADE" in k or "FDE" in k) and isinstance(v, float)]
    if figures:
        agents = f" ({int(best['val_agents']):,} validation agents)" if "val_agents" in best else ""
        lines.append(("best", f"epoch {best.get('epoch', '?')}: {', '.join(figures)}{agents}"))
    average = meta.get("average")
    if average:
        sources = ", ".join(
            f"{s} ({v})" for s, v in zip(average.get("sources", []), average.get("from_versions", []), strict=False)
        )
        lines.append(
            ("averaged", f"the mean of {len(average.get('sources', []))}: {sources} (record above: the first's)")
        )
    sampling = meta.get("sampling")
    if sampling:
        lines.append(("sampling", f"set by wagdat checkpoint sampling, from version {sampling.get('from_version')}"))
    width = max(len(k) for k, _ in lines)
    return "\n".join([info["path"], *(f"  {k:<{width}}  {v}" for k, v in lines)])
