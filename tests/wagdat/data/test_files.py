"""Reading the user's files: a missing file, a folder for a file, and a truncated or empty ``.npz`` are each one
``UserError`` line naming the file, from every loader of ``wagdat.data``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.wagdat.data.conftest import random_tracks
from wagdat.data.context import ContextMap
from wagdat.data.files import input_file, open_npz
from wagdat.data.scenes import SceneSet, WindowSpec, extract_scenes
from wagdat.data.tracks import load_tracks, save_tracks
from wagdat.errors import UserError


def _truncated(path: Path) -> Path:
    """``path`` cut to half its bytes: the zip's central directory, at the end, is gone."""
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path


def test_input_file_says_missing_or_folder(tmp_path: Path) -> None:
    (tmp_path / "f.npz").write_bytes(b"x")
    assert input_file(tmp_path / "f.npz", "scene file") == tmp_path / "f.npz"
    with pytest.raises(UserError, match=r"nope.npz: scene file not found$"):
        input_file(tmp_path / "nope.npz", "scene file")
    with pytest.raises(UserError, match=r": is a folder, expected a scene file$"):
        input_file(tmp_path, "scene file")


def test_open_npz_reads_and_names_unreadable_files(tmp_path: Path) -> None:
    np.savez(tmp_path / "ok.npz", a=np.arange(3))
    with open_npz(tmp_path / "ok.npz") as z:
        assert z["a"].tolist() == [0, 1, 2]
    (tmp_path / "empty.npz").write_bytes(b"")
    for path in (tmp_path / "empty.npz", _truncated(tmp_path / "ok.npz")):
        pattern = r"\.npz: not a readable \.npz \(truncated or empty\?\)$"
        with pytest.raises(UserError, match=pattern) as info, open_npz(path) as z:
            z["a"]
        assert str(path) in str(info.value) and "\n" not in str(info.value)


def _save_tracks(path: Path) -> None:
    save_tracks(random_tracks(num_agents=5, num_frames=40), path)


def _save_scenes(path: Path) -> None:
    extract_scenes(random_tracks(num_agents=5, num_frames=40), WindowSpec.vehicles()).save(path)


def _save_map(path: Path) -> None:
    t = random_tracks(num_agents=5, num_frames=40)
    ContextMap.from_states(t.x, t.y, t.heading, t.speed, name="net").save(path)


LOADERS: list[tuple[Callable[[Path], None], Callable[[Path], Any]]] = [
    (_save_tracks, load_tracks),
    (_save_scenes, SceneSet.load),
    (_save_map, ContextMap.load),
]


@pytest.mark.parametrize(("save", "load"), LOADERS, ids=["tracks", "scenes", "context"])
def test_every_loader_turns_a_truncated_empty_or_folder_path_into_a_user_error(
    tmp_path: Path, save: Callable[[Path], None], load: Callable[[Path], Any]
) -> None:
    save(tmp_path / "good.npz")
    load(tmp_path / "good.npz")  # the real file reads back
    save(tmp_path / "cut.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    for name in ("cut.npz", "empty.npz"):
        with pytest.raises(UserError, match=rf"{name}: not a readable \.npz \(truncated or empty\?\)$"):
            load(_truncated(tmp_path / name) if name == "cut.npz" else tmp_path / name)
    (tmp_path / "dir.npz").mkdir()
    with pytest.raises(UserError, match=r"dir.npz: is a folder, expected a .* file$"):
        load(tmp_path / "dir.npz")
