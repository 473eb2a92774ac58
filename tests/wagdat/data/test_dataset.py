from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from tests.wagdat.data.conftest import random_tracks, tracks_from_rows
from wagdat.data.context import ContextMap, PatchSpec, sample_patches
from wagdat.data.dataset import (
    DATASET_FORMAT_VERSION,
    Collator,
    SceneDataset,
    attach_context,
    load_dataset_dir,
    load_maps,
    read_meta,
)
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.errors import UserError
from wagdat.layout import HEADING, XY

SPEC = WindowSpec(history_steps=3, future_steps=2, dt=0.5, stride_steps=1)
PATCH = PatchSpec(size=4, resolution=1.0, forward_offset=2.0)


def _scenes() -> SceneSet:
    rows = [(n, f, float(f) + k, float(k), 0.1 * k, 1.0) for k, n in enumerate("abc") for f in range(8)]
    rows += [("d", f, 3.0, 3.0, math.pi / 2, 0.5) for f in range(3, 8)]
    ra = extract_scenes(tracks_from_rows(rows, source="ra"), SPEC)
    hr = extract_scenes(tracks_from_rows(rows[:8], source="hr"), SPEC)
    return SceneSet.concat([ra, hr])


def _map(name: str) -> ContextMap:
    gen = torch.Generator().manual_seed(3)
    return ContextMap(
        density=torch.rand(20, 20, generator=gen),
        velocity=torch.randn(2, 20, 20, generator=gen),
        origin_xy=(-5.0, -5.0),
        name=name,
    )


def test_collate_pads_to_the_largest_scene() -> None:
    ds = SceneDataset(_scenes())
    samples = [ds[2], ds[len(ds) - 1]]  # t0=4 of "ra" (a, b, c, d) and a one-agent "hr" scene
    assert [s.num_agents for s in samples] == [4, 1] and samples[0].source == "ra"
    b = Collator()(samples)
    assert b.history.shape == (2, 4, 3, 4) and b.future.shape == (2, 4, 2, 4)
    assert b.agent_mask.tolist() == [[True] * 4, [True, False, False, False]]
    assert float(b.history[1, 1:].abs().sum()) == 0.0 and not b.history_mask[1, 1:].any()
    np.testing.assert_array_equal(b.history[0, 3].numpy(), samples[0].history[3])
    assert b.history_mask[0, 3].tolist() == [False, True, True]  # "d" appears at frame 3
    assert b.context_history is None and b.context_valid is None


def test_collate_context_matches_direct_sampling_and_masks() -> None:
    ds = SceneDataset(_scenes())
    samples = [ds[2], ds[len(ds) - 1]]
    maps = {"ra": _map("ra")}  # "hr" has no map
    b = Collator(maps, PATCH)(samples)
    assert b.context_history.shape == (2, 4, 3, 3, 4, 4) and b.context_future.shape == (2, 4, 2, 3, 4, 4)
    assert b.context_valid.tolist() == [True, False]
    assert float(b.context_history[1].abs().sum()) == 0.0 and float(b.context_future[1].abs().sum()) == 0.0
    h = torch.from_numpy(samples[0].history)
    direct = sample_patches(maps["ra"], h[..., XY], h[..., HEADING], PATCH)
    assert torch.allclose(b.context_history[0, :, 1:], direct[:, 1:], atol=1e-6)
    assert float(b.context_history[0, 3, 0].abs().sum()) == 0.0  # masked step of "d"
    f = torch.from_numpy(samples[0].future)
    assert torch.allclose(b.context_future[0], sample_patches(maps["ra"], f[..., XY], f[..., HEADING], PATCH))


def test_context_dropout_blanks_whole_scenes() -> None:
    ds = SceneDataset(_scenes())
    samples = [ds[i] for i in range(4)]
    b = Collator({"ra": _map("ra")}, PATCH, context_dropout=1.0)(samples)
    assert not b.context_valid.any() and float(b.context_history.abs().sum()) == 0.0
    gen = torch.Generator().manual_seed(0)
    b = Collator({"ra": _map("ra")}, PATCH, context_dropout=0.5, generator=gen)([ds[2]] * 32)
    kept = b.context_valid
    assert 0 < int(kept.sum()) < 32
    assert (b.context_history.flatten(1).abs().sum(1) > 0).tolist() == kept.tolist()


def test_attach_context_equals_collated_history_patches() -> None:
    ds = SceneDataset(_scenes())
    samples = [ds[2], ds[len(ds) - 1], ds[0]]
    maps = {"ra": _map("ra")}
    full = Collator(maps, PATCH)(samples)
    served = attach_context(full.without_future(), maps, ["ra", None, "ra"], PATCH)
    assert served.context_future is None and served.context_valid.tolist() == [True, False, True]
    assert torch.allclose(served.context_history, full.context_history, atol=1e-6)
    with pytest.raises(ValueError, match="networks"):
        attach_context(full, maps, ["ra"], PATCH)


def _meta(directory, **fields) -> None:  # noqa: ANN001 - a tmp_path
    (directory / "meta.json").write_text(json.dumps({"format_version": DATASET_FORMAT_VERSION, **fields}))


def test_load_dataset_dir_errors(tmp_path) -> None:
    with pytest.raises(UserError, match="not found"):
        load_dataset_dir(tmp_path / "nope")
    _meta(tmp_path)
    extract_scenes(random_tracks(), WindowSpec.vehicles()).save(tmp_path / "train.npz")
    SceneSet.empty(WindowSpec.vehicles()).save(tmp_path / "val.npz")
    splits, maps, meta = load_dataset_dir(tmp_path, splits=("train",))
    assert len(splits["train"]) > 0 and maps == {} and meta == {"format_version": DATASET_FORMAT_VERSION}
    with pytest.raises(UserError, match="val.npz.*'val' has no scenes"):
        load_dataset_dir(tmp_path, splits=("train", "val"), require_scenes=("train", "val"))
    with pytest.raises(UserError, match="test.npz: scene file not found"):
        load_dataset_dir(tmp_path, splits=("train", "test"))
    (tmp_path / "test.npz").mkdir()
    with pytest.raises(UserError, match="test.npz: is a folder, expected a scene file"):
        load_dataset_dir(tmp_path, splits=("train", "test"))


def test_only_the_required_splits_need_scenes(tmp_path) -> None:
    """``evaluate --split test`` needs test scenes, not val ones: an empty val split loads unless required."""
    _meta(tmp_path)
    scenes = extract_scenes(random_tracks(), WindowSpec.vehicles())
    for name in ("train", "test"):
        scenes.save(tmp_path / f"{name}.npz")
    SceneSet.empty(WindowSpec.vehicles()).save(tmp_path / "val.npz")
    splits, _, _ = load_dataset_dir(tmp_path, require_scenes=("test",))
    assert len(splits["val"]) == 0 and len(splits["test"]) == len(scenes)
    with pytest.raises(UserError, match="val.npz: split 'val' has no scenes"):
        load_dataset_dir(tmp_path, require_scenes=("train", "val"))


@pytest.mark.parametrize(("version", "said"), [(99, "has format_version 99"), (None, "has no format_version")])
def test_meta_of_another_format_version_is_refused(tmp_path, version: int | None, said: str) -> None:
    (tmp_path / "meta.json").write_text(json.dumps({} if version is None else {"format_version": version}))
    with pytest.raises(UserError, match=rf"meta.json: {said}, this wagdat reads dataset format 1"):
        read_meta(tmp_path)


def test_a_listed_context_map_must_be_there(tmp_path) -> None:
    """Without its map a context model would be scored without context, and much worse, with no word said."""
    _meta(tmp_path, maps={"ra": {}, "hr": {}})
    scenes = extract_scenes(random_tracks(), WindowSpec.vehicles())
    for name in ("train", "val", "test"):
        scenes.save(tmp_path / f"{name}.npz")
    (tmp_path / "maps").mkdir()
    _map("ra").save(tmp_path / "maps" / "ra.npz")
    with pytest.raises(UserError, match=r"maps/hr.npz: context map file \(meta.json lists network 'hr'\) not found"):
        load_dataset_dir(tmp_path)
    _map("hr").save(tmp_path / "maps" / "hr.npz")
    assert sorted(load_maps(tmp_path, ["ra", "hr"])) == ["hr", "ra"] == sorted(load_dataset_dir(tmp_path)[1])
