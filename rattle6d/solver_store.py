"""Compiled solver libraries, built once per machine and kept on disk.

A library is named by a key the caller derives from everything its generated C
depends on (the problem's expressions, its structure, the builder's own source);
the store adds CasADi's version, the compiler flags and its own format version.
The C source is only generated on a miss, so a hit costs a file check and a
``dlopen``.

* **Where.** ``$RATTLE6D_CACHE_DIR/solvers`` or ``~/.cache/rattle6d/solvers``.
* **Safe with concurrent builders.** A per-key lock file (``flock``) lets one
  process compile while the others wait for its result; the library is written in
  a temporary directory and renamed into place (``os.replace``), so no reader ever
  sees half a file, even without the lock (e.g. on a file system without locks).
* **Checked on load.** Every library embeds its key; a file that is no shared
  object or carries another key is removed and rebuilt, and so is one the caller
  fails to load (:func:`discard`).
* **Falls back.** No ``gcc``, an unwritable cache or a failed compile return
  ``None``: the caller keeps its in-memory build (same problem, CasADi's VM).

Flags: ``-Og`` compiles the very large straight-line functions CasADi generates
about 5x faster than ``-O1`` and runs them as fast (measured on the 6-DOF
planner's stage Hessian); ``-ffp-contract=off`` forbids fused multiply-adds, so
the compiled code computes the same bits as CasADi's virtual machine on the same
Functions, at any optimisation level.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import casadi as ca

#: Compiler flags of every stored library (part of every key).
CFLAGS = ("-Og", "-ffp-contract=off", "-fPIC", "-shared")
#: Version of the store's layout (part of every key).
STORE_VERSION = "1"
_MARKER = b"rattle6d-store-key:"
_ELF = b"\x7fELF"


def cache_root() -> Path:
    """The project's cache: ``$RATTLE6D_CACHE_DIR``, else ``~/.cache/rattle6d``."""
    root = os.environ.get("RATTLE6D_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "rattle6d"


def store_dir() -> Path:
    """Directory of the stored libraries."""
    return cache_root() / "solvers"


def compiler_available() -> bool:
    """Whether ``gcc`` is on the PATH."""
    return shutil.which("gcc") is not None


def library_key(material: bytes) -> str:
    """The key of a library built from ``material`` with this CasADi and these flags."""
    h = hashlib.sha256()
    for part in (STORE_VERSION.encode(), ca.__version__.encode(), " ".join(CFLAGS).encode()):
        h.update(part + b"\0")
    h.update(material)
    return h.hexdigest()[:24]


def stored_library(name: str, material: bytes, generate: Callable[[], str]) -> Path | None:
    """Path of the compiled library for ``material``, building it on a miss.

    Args:
        name: File-name prefix (letters, digits, ``_``).
        material: Everything the generated code depends on, as bytes.
        generate: Returns the library's C source (called on a miss only).

    Returns:
        The library's path, or ``None`` when it cannot be had here (no compiler,
        unwritable cache, failed compile); the caller then builds in memory.
    """
    if not compiler_available():
        return None
    key = library_key(material)
    directory = store_dir()
    path = directory / f"{name}_{key}.so"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        if _valid(path, key):
            return path
        with _locked(directory / f"{name}_{key}.lock"):
            if _valid(path, key):  # another process built it while we waited
                return path
            _build(path, key, generate())
    except OSError as err:
        warnings.warn(f"solver store unusable ({err}); building in memory", stacklevel=2)
        return None
    except RuntimeError as err:
        warnings.warn(f"{err}; building in memory", stacklevel=2)
        return None
    return path if _valid(path, key) else None


def discard(path: Path) -> None:
    """Remove a stored library the caller could not load (the next call rebuilds it)."""
    with contextlib.suppress(OSError):
        path.unlink()


def _valid(path: Path, key: str) -> bool:
    """The file is a shared object carrying ``key``; a bad file is removed.

    Read, not loaded: a process that ``dlopen``-ed a path keeps that mapping for the
    path's name, so a library must not be loaded before it is known to be good.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return False
    ok = data.startswith(_ELF) and (_MARKER + key.encode() + b"\0") in data
    if not ok:
        discard(path)
    return ok


@contextlib.contextmanager
def _locked(lock_path: Path) -> Iterator[None]:
    fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        with contextlib.suppress(OSError):  # no locks here: the rename still keeps it safe
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def compile_library(
    source: str, library: Path, cflags: tuple[str, ...], prefix: str | None = None
) -> None:
    """Compile C ``source`` with gcc and rename the shared object to ``library``.

    The build happens in a temporary directory beside ``library`` and ends with
    an atomic rename, so a reader sees the old file or the whole new one.

    Raises:
        RuntimeError: gcc failed (its first words of complaint in the message).
    """
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=prefix) as tmp:
        c_file = Path(tmp) / "lib.c"
        c_file.write_text(source)
        out = Path(tmp) / "lib.so"
        run = subprocess.run(
            ["gcc", *cflags, str(c_file), "-o", str(out), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if run.returncode != 0:
            raise RuntimeError(f"gcc failed on {library.name}: {run.stderr.strip()[:300]}")
        os.replace(out, library)


def _build(path: Path, key: str, source: str) -> None:
    """Compile ``source`` (with its key getter) and rename the library into place."""
    marker = (_MARKER + key.encode()).decode()
    source += f'\n__attribute__((used)) const char rattle6d_store_key[] = "{marker}";\n'
    compile_library(source, path, CFLAGS, prefix=".build-")
