"""Hold OpenBLAS to one thread during a control step (and restore it afterwards).

The condensed QP's products are small (a 240 x 120 Gram matrix at N = 20): on a
machine whose cores are busy, OpenBLAS's thread pool makes them ~10x slower
(measured: RTI step 1 ms -> 9 ms with 2 threads on 2 busy cores). threadpoolctl is
not a dependency, so this module finds the OpenBLAS libraries already loaded into
the process (``/proc/self/maps``) and calls their ``*_set_num_threads`` through
ctypes: ~1 us per switch. Where none is found (another BLAS, another OS) it does
nothing.
"""

from __future__ import annotations

import ctypes
import os

_PREFIXES = ("scipy_openblas_", "openblas_")
_SUFFIXES = ("64_", "")


def _find_openblas() -> list[tuple[object, object]]:
    """``(set_num_threads, get_num_threads)`` of each OpenBLAS loaded in the process."""
    try:
        with open(f"/proc/{os.getpid()}/maps") as f:
            paths = sorted({line.split()[-1] for line in f if "openblas" in line.lower()})
    except OSError:
        return []
    found = []
    for path in paths:
        name = os.path.basename(path).lower()
        if "openblas" not in name or ".so" not in name:
            continue
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                setter = getattr(lib, f"{prefix}set_num_threads{suffix}", None)
                getter = getattr(lib, f"{prefix}get_num_threads{suffix}", None)
                if setter is not None and getter is not None:
                    setter.argtypes, setter.restype = [ctypes.c_int], None
                    getter.argtypes, getter.restype = [], ctypes.c_int
                    found.append((setter, getter))
                    break
            else:
                continue
            break
    return found


class SingleBlasThread:
    """Context manager: one OpenBLAS thread inside, the previous count restored after."""

    def __init__(self) -> None:
        import numpy  # noqa: F401  (numpy's OpenBLAS must be loaded before the search)

        self._libs = _find_openblas()

    @property
    def active(self) -> bool:
        """Whether an OpenBLAS was found to control."""
        return bool(self._libs)

    def __enter__(self) -> SingleBlasThread:
        self._previous = [get() for _, get in self._libs]
        for setter, _ in self._libs:
            setter(1)
        return self

    def __exit__(self, *exc) -> None:
        for (setter, _), n in zip(self._libs, self._previous, strict=True):
            setter(n)
