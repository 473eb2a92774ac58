from pathlib import Path

import numpy as np
import pytest

from wagdat.errors import UserError
from wagdat.io import atomic_savez, atomic_write_text, writable_folder


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    atomic_write_text(target, "one")
    atomic_write_text(target, "two")
    assert target.read_text() == "two"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_failed_write_keeps_old_file(tmp_path: Path) -> None:
    target = tmp_path / "a.npz"
    atomic_savez(target, {"x": np.arange(3)})

    class Unwritable:
        def __array__(self, *args: object, **kwargs: object) -> np.ndarray:
            raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        atomic_savez(target, {"x": Unwritable()})  # type: ignore[dict-item]
    assert np.load(target)["x"].tolist() == [0, 1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz"]


def test_atomic_write_gives_the_usual_file_mode(tmp_path: Path) -> None:
    import os

    umask = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(umask)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644


def test_a_temporary_file_that_cannot_be_made_is_named_on_the_destination(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import tempfile

    def read_only(*args: object, **kwargs: object) -> None:
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / ".a.txt.x1y2.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    with pytest.raises(OSError) as info:
        atomic_write_text(tmp_path / "a.txt", "one")
    assert info.value.filename == str(tmp_path / "a.txt") and info.value.errno == errno.EROFS


def test_writable_folder_checks_without_leaving_anything(tmp_path: Path) -> None:
    assert writable_folder(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []  # checked in the nearest existing folder, nothing made
    (tmp_path / "f").write_text("")
    with pytest.raises(UserError, match="--out: .*f exists and is not a folder"):
        writable_folder(tmp_path / "f", "--out")
    with pytest.raises(UserError, match=r"--out: .*f \(above .*run\) exists and is not a folder"):
        writable_folder(tmp_path / "f" / "run", "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]
