"""Same inputs, same NMPC commands, bit for bit, wherever the solver's buffers sit.

The results of ProxQP's AVX-512 build depend on the address of its LDLT factor
storage mod 32, and that address depends on the process's allocation history
(see :mod:`rattle6d.control.proxqp_build`). These tests run one fixed closed-loop
sequence of RTI steps (warm-started QPs with active input bounds)

* on many controllers built in one process between spacer allocations, so their
  solvers' storage lands at different heap offsets, and
* in fresh processes whose allocator places every heap block at a forced offset
  mod 64 (an ``LD_PRELOAD`` allocator compiled here: offsets 0 and 16 are the two
  classes the AVX-512 build tells apart),

and compare every command and predicted input sequence bitwise.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from nmpc_helpers import LIMITS, STIFF, biased, rest_state, rest_to_rest_reference, theta_of, window

from rattle6d.control import NmpcSettings, RtiController, proxqp_build
from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.model.parameters import InertialParameters

SETTINGS = NmpcSettings(time_budget_s=10.0, weights=STIFF)  # no wall-time dependence in tests
PEAK = {"iss": np.r_[0.12, -0.08, 0.05, 0.008, 0.01, -0.012], "granite": np.r_[0.12, -0.08, 0.01]}
PLANT = InertialParameters(20.0, np.r_[0.01, -0.02, 0.0], np.diag([0.3, 0.35, 0.4]))
STEPS = 40
HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

#: Allocator placing every malloc/calloc/realloc block at $HEAP_OFFSET (mod 64).
SHIM_C = r"""
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
extern void *__libc_malloc(size_t);
extern void __libc_free(void *);
static long offset = -1;
static void *place(size_t n, size_t align, size_t off) {
  char *p = __libc_malloc(n + align + off + 32);
  if (!p) return NULL;
  uintptr_t q = ((uintptr_t)p + 32 + align - 1) / align * align + off;
  ((void **)q)[-1] = p;
  ((size_t *)q)[-2] = n;
  return (void *)q;
}
static size_t forced(void) {
  if (offset < 0) { const char *s = getenv("HEAP_OFFSET"); offset = s ? atol(s) % 64 : 0; }
  return (size_t)offset;
}
void *malloc(size_t n) { return place(n, 64, forced()); }
void free(void *q) { if (q) __libc_free(((void **)q)[-1]); }
void *calloc(size_t a, size_t b) {
  void *q = place(a * b, 64, forced());
  if (q) memset(q, 0, a * b);
  return q;
}
void *realloc(void *q, size_t n) {
  if (!q) return malloc(n);
  size_t old = ((size_t *)q)[-2];
  void *r = malloc(n);
  if (r) { memcpy(r, q, old < n ? old : n); free(q); }
  return r;
}
static size_t pow2(size_t a) { size_t b = 64; while (b < a) b *= 2; return b; }
int posix_memalign(void **r, size_t a, size_t n) {
  *r = place(n, pow2(a), 0);
  return *r ? 0 : ENOMEM;
}
void *aligned_alloc(size_t a, size_t n) { return place(n, pow2(a), 0); }
void *memalign(size_t a, size_t n) { return place(n, pow2(a), 0); }
void *valloc(size_t n) { return place(n, 4096, 0); }
void *pvalloc(size_t n) { return place((n + 4095) & ~(size_t)4095, 4096, 0); }
size_t malloc_usable_size(void *q) { return q ? ((size_t *)q)[-2] : 0; }
"""

CHILD = """
import sys
sys.path[:0] = [{here!r}]
from test_nmpc_determinism import closed_loop
print(closed_loop({mode!r})[0])
"""


def closed_loop(mode: str, controller: RtiController | None = None) -> tuple[str, np.ndarray]:
    """A fixed closed loop of RTI steps: SHA-256 of its commands and plans, and the commands.

    The plant is the prediction model with :data:`PLANT`'s parameters, the
    controller's estimate 20 % off (mass, CoM, inertia); the reference is a
    rest-to-rest move at the input bounds, started 3 cm off: warm-started QPs with
    active bounds.
    """
    if controller is None:
        controller = RtiController(FreeFlyerDynamics(mode, "named"), SETTINGS, LIMITS)
    dyn, n = controller.dynamics, controller.n
    theta_plant, theta = theta_of(mode, PLANT), theta_of(mode, biased(PLANT))
    x_ref, u_ref = rest_to_rest_reference(
        dyn, theta, rest_state(mode), PEAK[mode], SETTINGS.dt_s, STEPS, STEPS + n
    )
    offset = np.zeros(dyn.ndx)
    offset[0] = 0.03
    x = dyn.integrate(x_ref[0], offset)
    digest, commands = hashlib.sha256(), []
    for k in range(STEPS):
        step = controller.step(x, *window(x_ref, u_ref, k, n), theta)
        assert step.ok, step.status
        digest.update(step.u_body.tobytes())
        digest.update(step.u_sequence.tobytes())
        commands.append(step.u_body)
        x = dyn.step_numeric(x, step.u_body, theta_plant, SETTINGS.dt_s)
    return digest.hexdigest(), np.array(commands)


def test_rattle6d_loads_the_address_independent_proxqp_build():
    assert proxqp_build.DETERMINISTIC, f"proxsuite build in use: {proxqp_build.BUILD}"


def test_sequence_reaches_the_input_bounds(dynamics, tracking_models):
    ctl = RtiController(dynamics["granite"], SETTINGS, LIMITS, tracking_models["granite"])
    _, commands = closed_loop("granite", ctl)
    assert np.all(np.abs(commands) <= ctl.u_max + 1e-12)
    assert np.any(np.abs(commands) > 0.999 * ctl.u_max)


@pytest.mark.parametrize(("mode", "count"), [("granite", 16), ("iss", 6)])
def test_controllers_at_different_heap_offsets_agree_bitwise(
    mode, count, dynamics, tracking_models
):
    spacers, controllers = [], []
    for j in range(count):  # a QP's factor storage is allocated when it is constructed
        spacers.append(np.empty(4096 + 16 * j, dtype=np.uint8))
        controllers.append(RtiController(dynamics[mode], SETTINGS, LIMITS, tracking_models[mode]))
    digests = [closed_loop(mode, ctl)[0] for ctl in controllers]
    assert len(set(digests)) == 1, digests


@pytest.mark.skipif(
    not sys.platform.startswith("linux") or shutil.which("gcc") is None,
    reason="needs Linux (glibc) and gcc for the LD_PRELOAD allocator",
)
def test_fresh_processes_at_forced_heap_offsets_agree_bitwise(tmp_path):
    source, shim = tmp_path / "heap_offset.c", tmp_path / "heap_offset.so"
    source.write_text(SHIM_C)
    gcc = ["gcc", "-O2", "-shared", "-fPIC", str(source), "-o", str(shim)]
    subprocess.run(gcc, check=True, capture_output=True)
    code = CHILD.format(here=str(HERE), mode="granite")
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    children = []
    for offset in (0, 16):  # the two classes (mod 32) of the AVX-512 build
        env = dict(os.environ, LD_PRELOAD=str(shim), HEAP_OFFSET=str(offset), PYTHONPATH=path)
        env["OPENBLAS_NUM_THREADS"] = "1"
        children.append(
            subprocess.Popen(
                [sys.executable, "-c", code],
                env=env,
                cwd=ROOT,
                text=True,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
            )
        )
    digests = []
    for child in children:
        out, err = child.communicate(timeout=300)
        assert child.returncode == 0, err[-2000:]
        digests.append(out.split()[-1])
    assert digests == [closed_loop("granite")[0]] * 2
