"""Reading the user's input files: one place that turns a missing, misplaced or unreadable file into a ``UserError``.

``numpy.load`` fails on a bad ``.npz`` with errors that name neither the file nor the problem: ``zipfile.BadZipFile``
for a truncated one, ``EOFError`` for an empty one (which click turns into a bare "Aborted."), ``zlib.error`` for a
corrupt member. ``open_npz`` maps them all to one line that names the file.
"""

from __future__ import annotations

import contextlib
import os
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from wagdat.errors import UserError

# what numpy raises on a file that is not a complete .npz (besides ValueError for a pickle and OSError)
_UNREADABLE = (zipfile.BadZipFile, EOFError, zlib.error)


def input_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` if it is an existing file; a ``UserError`` naming it and ``what`` it should be otherwise.

    Args:
        path: the file.
        what: what the file holds, for the message (``"scene file"``, ``"net file"``...).

    Raises:
        UserError: ``"PATH: WHAT not found"``, or ``"PATH: is a folder, expected a WHAT"``.
    """
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{path}: is a folder, expected a {what}")
    if not path.is_file():
        raise UserError(f"{path}: {what} not found")
    return path


@contextlib.contextmanager
def open_npz(path: str | os.PathLike) -> Iterator[Any]:
    """``np.load(path, allow_pickle=False)`` as a context manager; an unreadable archive (truncated, empty, corrupt
    member) raises a ``UserError`` naming the file, also when it shows only while a member is read in the block.

    Other errors (a pickle: ``ValueError``; a missing member: ``KeyError``) reach the caller, which knows what the
    file should hold.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            yield z
    except _UNREADABLE as exc:
        raise UserError(f"{path}: not a readable .npz (truncated or empty?)") from exc
