"""ProxQP from proxsuite's baseline (SSE2) build: bit-identical results in every process.

The proxsuite wheel ships three builds of the same solver (baseline x86-64, AVX2,
AVX-512) and its package loader picks the widest the CPU supports. The AVX-512
build's dense solver is not a function of its inputs alone: the storage of its
LDLT factor (``dense.Ldlt``, allocated once, when the ``QP`` is constructed) is
requested with 16-byte alignment only, the results depend on its address mod 32
(the vectorised loops split the columns into packets by address), and where the
allocator places that block depends on everything the process allocated before
(argv and environment sizes, the run's history). Measured on
the granite NMPC's QPs (60 variables, warm-started from the shifted duals): the
same QP sequence in fresh processes gives two results, 1e-16 apart in ``x``,
split exactly by the factor's address mod 32; forcing every heap block of the
process to one offset mod 64 (an ``LD_PRELOAD`` allocator) makes offsets 0 and
32 agree and 16 and 48 agree. The closed loop grows the difference into two
distinct runs. The baseline build's 16-byte packets need no more than the
alignment every allocation has, so its results do not depend on the addresses
(and it measured as fast on these QP sizes: ~0.1 ms per warm solve).

This module makes ``import proxsuite`` load the baseline build by answering
"no" to the loader's AVX-512 / AVX2 checks for the duration of the first import.
One build only can live in a process (a second one aborts it: its types are
already registered), so when proxsuite was imported before rattle6d with
another build, that build is kept and :data:`DETERMINISTIC` is ``False``.
"""

from __future__ import annotations

import sys
import types
import warnings

#: Name of proxsuite's baseline (no AVX) extension module.
BASELINE_BUILD = "proxsuite_pywrap"


def _import_baseline():
    """``(proxqp, build_name)``, importing proxsuite with its baseline build if first."""
    key = "proxsuite.instructionset"
    if "proxsuite" not in sys.modules and key not in sys.modules:
        # The package's loader runs ``from . import instructionset`` and asks
        # ``has_AVX512F()`` / ``has_AVX2()``: a stand-in answers no, then goes.
        stand_in = types.ModuleType(key)
        stand_in.has_AVX512F = stand_in.has_AVX2 = lambda: False
        sys.modules[key] = stand_in
        try:
            import proxsuite
        finally:
            if sys.modules.get(key) is stand_in:
                del sys.modules[key]
    import proxsuite

    build = proxsuite.proxqp.__name__.split(".")[-2]
    return proxsuite.proxqp, build


proxqp, BUILD = _import_baseline()
#: Whether ProxQP's results are independent of where its buffers sit in memory.
DETERMINISTIC = BUILD == BASELINE_BUILD
if not DETERMINISTIC:
    warnings.warn(
        f"proxsuite was imported before rattle6d with its {BUILD!r} build (rattle6d needs "
        f"{BASELINE_BUILD!r}): NMPC results may differ in the last bits between processes; "
        "import rattle6d before proxsuite",
        RuntimeWarning,
        stacklevel=2,
    )
