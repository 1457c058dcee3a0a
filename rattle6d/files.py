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


_RENAME_EXCHANGE = 2  # renameat2 flag (Linux >= 3.15)
_AT_FDCWD = -100


def _renameat2():
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn


def output_folder(out_dir: Path | str) -> Path:
    """Check before any work that ``out_dir`` can become a folder of results.

    Returns:
        The folder path (it need not exist yet).

    Raises:
        OutputError: It names a file, or its parent cannot be created or written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file; give a folder (it is created if missing)")
    parent = out.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = Path(tempfile.mkdtemp(prefix=f".{out.name}.check.", dir=parent))
        probe.rmdir()
    except OSError as err:
        raise OutputError(f"cannot write results in {parent}: {err.strerror or err}") from None
    return out


def write_folder_atomic(out_dir: Path | str, fill: Callable[[Path], None]) -> Path:
    """Make ``out_dir`` hold exactly what ``fill(tmp_dir)`` writes, or leave it as it was.

    The files are written into a fresh sibling folder, then the two folders are
    swapped in one step (``renameat2(RENAME_EXCHANGE)``; without it, two renames
    with Ctrl-C held off between them) and the previous content is removed. An
    interruption at any moment leaves either the earlier run intact or the new one
    complete, never a mixture.

    Raises:
        OutputError: The folder cannot be written.
    """
    import shutil
    import signal

    out = output_folder(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.resolve().parent))
    try:
        fill(tmp)
        for f in tmp.iterdir():  # the files' data is on disk before the swap
            if f.is_file():
                with open(f, "rb") as handle:
                    os.fsync(handle.fileno())
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            swapped = False
            if out.exists():
                fn = _renameat2()
                if (
                    fn is not None
                    and fn(_AT_FDCWD, bytes(tmp), _AT_FDCWD, bytes(out), _RENAME_EXCHANGE) == 0
                ):
                    swapped = True  # tmp now holds the earlier run
                else:
                    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=tmp.parent))
                    old.rmdir()
                    os.rename(out, old)
                    os.rename(tmp, out)
                    tmp = old
                    swapped = True
            if not swapped:
                os.rename(tmp, out)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
    except OSError as err:
        raise OutputError(f"cannot write {out}: {err.strerror or err}") from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return out
