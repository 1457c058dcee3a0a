"""A stage-structured NLP on which fatrop never returns (tests and tools/ of deadlines).

A double integrator in fatrop's stage order (``w = [x0, u0, x1, ..., xN]``, gaps
``x_{k+1} - F(x_k, u_k)``), |u| <= 0.01, from x = (0.1, 0.1) asked to end at
``target``. The terminal constraint carries ``1e-9 |m|``, ``m = max(nan_from - x_N, 0)``,
written as a 2-norm, whose derivative is 0/0 = NaN (the value stays finite) once
``x_N >= nan_from``. One built solver, three inputs (``p = [target, nan_from]``):

* ``FEASIBLE``: reachable target, NaN region out of reach: converges in ~10 iterations.
* ``STUCK_IN_ITERATION_0``: NaN KKT matrix at the start: fatrop's inertia correction of
  iteration 0 never ends.
* ``STUCK_IN_RESTORATION``: unreachable target: fatrop stalls after three iterations
  and enters restoration, whose first step lands in the NaN region; the restoration
  phase's next search direction never comes (iteration log ends at ``4r``).
* ``STUCK_AFTER_RESTORATION``: the same, the NaN region further out: restoration
  returns at ``5r`` and the normal phase's search direction never comes.
"""

from __future__ import annotations

import ctypes
import os
import sys

import casadi as ca
import numpy as np

FEASIBLE = {"target": 0.7, "nan_from": 1e3}
STUCK_IN_ITERATION_0 = {"target": 10.0, "nan_from": 0.0}
STUCK_IN_RESTORATION = {"target": 10.0, "nan_from": 0.11}
STUCK_AFTER_RESTORATION = {"target": 10.0, "nan_from": 5.0}


def stage_ocp(n: int = 20) -> tuple[dict, dict]:
    """The NLP (``x``, ``p``, ``f``, ``g``) and its bounds (``lbx``, ``ubx``, ``lbg``, ``ubg``)."""
    dt, u_max = 0.3, 0.01
    p = ca.SX.sym("p", 2)
    xs = [ca.SX.sym(f"x{k}", 2) for k in range(n + 1)]
    us = [ca.SX.sym(f"u{k}") for k in range(n)]
    w, lbx, ubx = [], [], []
    for k in range(n + 1):
        w.append(xs[k])
        lbx += [-np.inf, -np.inf]
        ubx += [np.inf, np.inf]
        if k < n:
            w.append(us[k])
            lbx.append(-u_max)
            ubx.append(u_max)
    g, cost = [], 0
    for k in range(n + 1):
        x = xs[k]
        if k < n:
            g.append(xs[k + 1] - ca.vertcat(x[0] + dt * x[1], x[1] + dt * us[k]))
            cost += us[k] ** 2
        if k == 0:
            g.append(x - 0.1)
        if k == n:
            m = ca.fmax(p[1] - x[0], 0)
            g.append(x[0] - p[0] + 1e-9 * ca.norm_2(ca.vertcat(m, m)))
    g = ca.vertcat(*g)
    nlp = {"x": ca.vertcat(*w), "p": p, "f": cost, "g": g}
    zeros = np.zeros(g.shape[0])
    return nlp, {"lbx": np.array(lbx), "ubx": np.array(ubx), "lbg": zeros, "ubg": zeros}


def fatrop_solver(nlp: dict, name: str = "stuck", print_level: int = 0, **fatrop_options):
    """fatrop on ``nlp`` with stage-structure detection (every constraint an equality)."""
    opts = {
        "structure_detection": "auto",
        "equality": [True] * nlp["g"].shape[0],
        "print_time": False,
        "fatrop": {"print_level": print_level, "max_iter": 50, **fatrop_options},
    }
    return ca.nlpsol(name, "fatrop", nlp, opts)


def solver_inputs(bounds: dict, case: dict) -> dict:
    """Keyword inputs of the solver for one of the cases."""
    return {"x0": 0.1, "p": [case["target"], case["nan_from"]], **bounds}


def logged_solve(solver, inputs: dict, log_path: str) -> dict:
    """Solve with all output sent, line-buffered, to ``log_path`` (for a forked child).

    CasADi prints fatrop's iteration log through Python's ``sys.stdout``, C code
    through fd 1 and 2: all go to the file, line by line, so the rows written before
    the child is killed survive. Returns the solver's stats.
    """
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    libc = ctypes.CDLL(None)
    libc.setvbuf(ctypes.c_void_p.in_dll(libc, "stdout"), None, 1, 0)  # _IOLBF
    sys.stdout = sys.stderr = open(fd, "w", buffering=1, closefd=False)
    solver(**inputs)
    return dict(solver.stats())


def iteration_rows(log: str) -> list[str]:
    """The iteration labels of a fatrop log (``"3"``; ``"4r"`` in restoration)."""
    rows = [line.split()[0] for line in log.splitlines() if line.strip()]
    return [r for r in rows if r.rstrip("r").isdigit()]
