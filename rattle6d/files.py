"""Atomic file writes: nothing half-written survives an interruption or a crash.

A temporary file in the target's folder is written, flushed to disk and moved
over the target with ``os.replace``: a reader sees either the previous content
or the complete new one.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from rattle6d.exceptions import OutputError


def _file_mode() -> int:
    """Mode of a new file under the process umask (mkstemp would give 0600)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


def write_atomic(path: Path | str, write: Callable[[BinaryIO], None]) -> Path:
    """Write a file atomically.

    Args:
        path: Target file; its folder is created if missing.
        write: Callback filling the open binary temporary file.

    Returns:
        The target path.

    Raises:
        OutputError: The folder cannot be created or written to.
        Exception: Whatever ``write`` raises (the temporary file is removed first,
            the target is left untouched).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise OutputError(f"cannot write {path}: {err.strerror or err}") from None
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


def jsonable(value: Any) -> Any:
    """``value`` with numpy types, tuples and non-finite floats made JSON-ready (NaN -> null)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json_atomic(path: Path | str, payload: dict) -> Path:
    """Write a JSON object atomically (NaN / inf become ``null``)."""
    return write_text_atomic(path, json.dumps(jsonable(payload), indent=2, allow_nan=False) + "\n")
