"""Atomic file writes: write a temporary file in the target's folder, then ``os.replace``.

A reader (or a crash) never sees a half-written PNG, HTML or NPZ file: the
target either keeps its previous content or gets the complete new one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from rattle6d.exceptions import Rattle6dError


def _file_mode() -> int:
    """Mode of a new file under the process umask (mkstemp would give 0600)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


class VizError(Rattle6dError):
    """A visualisation input (run log, results, output path) is unusable."""


def write_atomic(path: Path | str, write: Callable[[BinaryIO], None]) -> Path:
    """Write a file atomically.

    Args:
        path: Target file; its folder is created if missing.
        write: Callback filling the open binary temporary file.

    Returns:
        The target path.

    Raises:
        VizError: The folder cannot be created or written to.
        Exception: Whatever ``write`` raises (the temporary file is removed first,
            the target is left untouched).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise VizError(f"cannot write {path}: {err.strerror or err}") from None
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), _FILE_MODE)
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: Path | str, text: str) -> Path:
    """Write UTF-8 text atomically (see :func:`write_atomic`)."""
    data = text.encode("utf-8")
    return write_atomic(path, lambda f: f.write(data))
