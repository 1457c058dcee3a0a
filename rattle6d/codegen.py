"""Compile CasADi Functions to a shared library once, cached on disk.

The C source is generated at build time; its hash (with the compiler flags and
CasADi's version) names the library in the cache directory
(``$RATTLE6D_CACHE_DIR`` or ``~/.cache/rattle6d``), so a machine compiles each
distinct Function set once (~4 s) and every later build just loads it. Without
``gcc`` the caller keeps the CasADi virtual-machine Functions.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import warnings
from pathlib import Path

import casadi as ca

from rattle6d.solver_store import cache_root, compile_library, compiler_available

#: Flags: no -ffast-math, so NaN and inf propagate and are caught by the caller, and
#: no fused multiply-adds (``-ffp-contract=off``), so the compiled Functions compute
#: the same bits as CasADi's virtual machine: a run does not depend on whether the
#: machine has a compiler, nor on its instruction set.
CFLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Directory holding compiled Function libraries."""
    return cache_root() / "codegen"


def compile_functions(name: str, functions: list[ca.Function]) -> dict[str, ca.Function]:
    """Compiled (external) versions of ``functions``, keyed by Function name.

    Args:
        name: Prefix of the library file.
        functions: CasADi Functions to generate together.

    Returns:
        ``{f.name(): external Function}``.

    Raises:
        RuntimeError: gcc failed (the caller falls back to the VM Functions).
        OSError: No cache directory could be written.
    """
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for f in functions:
        gen.add(f)
    source = gen.dump()
    key = hashlib.sha256((source + " ".join(CFLAGS) + ca.__version__).encode()).hexdigest()[:16]
    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:  # read-only home: a per-user temporary cache instead
        directory = Path(tempfile.gettempdir()) / f"rattle6d-codegen-{os.getuid()}"
        directory.mkdir(parents=True, exist_ok=True)
    library = directory / f"{name}_{key}.so"
    if not library.exists():
        compile_library(source, library, CFLAGS)  # atomic: never half a file
    return {f.name(): ca.external(f.name(), str(library)) for f in functions}


def compiled_or_vm(name: str, functions: list[ca.Function]) -> tuple[list[ca.Function], bool]:
    """``functions`` compiled (:func:`compile_functions`) when gcc is there, else as given.

    A failed build warns once and keeps the virtual-machine Functions (same bits).

    Returns:
        ``(functions in the given order, whether they are compiled)``.
    """
    if not compiler_available():
        return list(functions), False
    try:
        lib = compile_functions(name, functions)
    except (RuntimeError, OSError) as err:
        warnings.warn(f"{err}; using the CasADi VM", RuntimeWarning, stacklevel=3)
        return list(functions), False
    return [lib[f.name()] for f in functions], True
