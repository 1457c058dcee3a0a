"""What bounds a fatrop / ipopt solve from inside the solver (CasADi 3.8 wheel), measured.

On the NLP of ``tests/deadline_problems.py`` (a fatrop-structured double integrator):

1. fatrop's option surface: CasADi-level options, and which time limits it accepts.
2. An infeasible input (restoration phase, no NaN): fatrop's ``max_iter`` sweep (the
   restoration iterations count towards it), whether fatrop calls CasADi's
   ``iteration_callback``; ipopt's callback (called in restoration too, a non-zero
   return stops it), ``max_wall_time`` and ``max_cpu_time``.
3. The NaN inputs: fatrop never returns (run under ``rattle6d.deadline``, its
   iteration log captured), ipopt stops at once.
4. Ctrl-C: what a SIGINT during a solve does in process (fatrop, ipopt), and during
   fatrop's endless loop.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=$PWD /work/venv/bin/python tools/probe_solver_limits.py \
        [--out tools/out/probe_solver_limits.json]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

import casadi as ca

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from deadline_problems import (  # noqa: E402
    FEASIBLE,
    STUCK_AFTER_RESTORATION,
    STUCK_IN_ITERATION_0,
    STUCK_IN_RESTORATION,
    fatrop_solver,
    iteration_rows,
    logged_solve,
    solver_inputs,
    stage_ocp,
)

from rattle6d import deadline as dl  # noqa: E402

INFEASIBLE = {"target": 10.0, "nan_from": 1e3}  # restoration, no NaN


class CountingCallback(ca.Callback):
    """An nlpsol ``iteration_callback``: counts calls, asks to stop at call ``stop_at``."""

    def __init__(self, nx: int, ng: int, np_: int, stop_at: int | None = None):
        ca.Callback.__init__(self)
        self.sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "p": np_, "lam_p": np_}
        self.calls, self.stop_at = 0, stop_at
        self.construct("counting_callback", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        return ca.Sparsity.scalar() if name == "f" else ca.Sparsity.dense(self.sizes[name])

    def eval(self, arg):
        self.calls += 1
        return [int(self.stop_at is not None and self.calls >= self.stop_at)]


def _ipopt(nlp, callback=None, **options):
    opts = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", **options}}
    if callback is not None:
        opts["iteration_callback"] = callback
    return ca.nlpsol("ipopt_probe", "ipopt", nlp, opts)


def option_surface(nlp, bounds) -> dict:
    out = {"casadi_level": sorted(ca.nlpsol_options("fatrop"))}
    for name, value in [("max_wall_time", 0.1), ("max_cpu_time", 0.1), ("max_resto_iter", 5)]:
        try:
            fatrop_solver(nlp, **{name: value})(**solver_inputs(bounds, FEASIBLE))
            out[name] = "accepted"
        except RuntimeError as err:
            out[name] = "rejected: " + str(err).strip().splitlines()[-1].split(": ", 1)[-1]
    return out


def restoration(nlp, bounds) -> dict:
    inputs = solver_inputs(bounds, INFEASIBLE)
    nx, ng = nlp["x"].shape[0], nlp["g"].shape[0]
    out = {"fatrop_max_iter": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for cap in (3, 6, 10, 50):
            log = os.path.join(tmp, "fatrop.log")
            got = dl.run_with_deadline(
                logged_solve, 30.0, fatrop_solver(nlp, print_level=5, max_iter=cap), inputs, log
            )
            rows = iteration_rows(Path(log).read_text())
            out["fatrop_max_iter"][cap] = {
                "iter_count": got.value["iter_count"],
                "success": got.value["success"],
                "restoration_iterations": sum(r.endswith("r") for r in rows),
                "last_rows": rows[-3:],
            }
    callback = CountingCallback(nx, ng, 2)
    opts = {"structure_detection": "auto", "equality": [True] * ng, "print_time": False}
    opts |= {"iteration_callback": callback, "fatrop": {"print_level": 0, "max_iter": 50}}
    solver = ca.nlpsol("fatrop_cb", "fatrop", nlp, opts)
    solver(**inputs)
    out["fatrop_iteration_callback"] = {
        "calls": callback.calls,
        "iter_count": solver.stats()["iter_count"],
    }
    ipopt = {}
    for stop_at in (None, 5, 20):
        callback = CountingCallback(nx, ng, 2, stop_at)
        solver = _ipopt(nlp, callback, max_iter=3000)
        solver(**inputs)
        st = solver.stats()
        ipopt[f"callback_stop_at_{stop_at}"] = {
            "calls": callback.calls,
            "iter_count": st["iter_count"],
            "status": st["return_status"],
        }
    for option in ("max_wall_time", "max_cpu_time"):
        solver = _ipopt(nlp, max_iter=100000, **{option: 1e-3})
        solver(**inputs)
        ipopt[option] = {
            "status": solver.stats()["return_status"],
            "iter_count": solver.stats()["iter_count"],
        }
    out["ipopt"] = ipopt
    return out


def nan_cases(nlp, bounds) -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        cases = [
            ("iteration_0", STUCK_IN_ITERATION_0),
            ("in_restoration", STUCK_IN_RESTORATION),
            ("after_restoration", STUCK_AFTER_RESTORATION),
        ]
        for label, case in cases:
            for cap in (1, 50):
                log = os.path.join(tmp, "fatrop.log")
                solver = fatrop_solver(nlp, print_level=5, max_iter=cap)
                got = dl.run_with_deadline(
                    logged_solve, 3.0, solver, solver_inputs(bounds, case), log
                )
                rows = iteration_rows(Path(log).read_text())
                out[f"fatrop_{label}_max_iter_{cap}"] = {
                    "status": got.status.value,
                    "elapsed_s": got.elapsed_s,
                    "iteration_rows_before_the_hang": rows,
                }
            solver = _ipopt(nlp, max_iter=3000)
            t0 = time.perf_counter()
            got = dl.call_function(solver, 30.0, **solver_inputs(bounds, case))
            out[f"ipopt_{label}"] = {
                "status": got.value.stats["return_status"],
                "elapsed_s": time.perf_counter() - t0,
            }
    return out


def _interrupted(solve, after_s: float) -> dict:
    timer = threading.Timer(after_s, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.perf_counter()
    try:
        stats = solve()
        result = {"raised": False, "stats": stats}
    except KeyboardInterrupt:
        result = {"raised": True}
    timer.join()
    return {**result, "returned_after_s": time.perf_counter() - t0, "sigint_at_s": after_s}


def ctrl_c() -> dict:
    nlp, bounds = stage_ocp(n=6000)  # long enough to be interrupted (~1 s)
    inputs = solver_inputs(bounds, FEASIBLE)
    out = {}
    for name, solver in [("fatrop", fatrop_solver(nlp)), ("ipopt", _ipopt(nlp))]:
        t0 = time.perf_counter()
        solver(**inputs)
        full = time.perf_counter() - t0

        def solve(solver=solver):
            solver(**inputs)
            st = solver.stats()
            return {"success": st["success"], "status": str(st["return_status"])}

        out[name] = {"uninterrupted_s": full, "plain": _interrupted(solve, full / 3)}
        out[name]["interrupt_guard"] = _interrupted(
            lambda s=solve: dl.run_with_deadline(s, None).value, full / 3
        )
    stuck_nlp, stuck_bounds = stage_ocp()
    stuck = fatrop_solver(stuck_nlp)

    def stuck_in_child():  # default SIGINT handling restored, then Ctrl-C at 0.3 s
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        os.dup2(os.open(os.devnull, os.O_WRONLY), 2)
        return _interrupted(
            lambda: stuck(**solver_inputs(stuck_bounds, STUCK_IN_ITERATION_0)) and None, 0.3
        )

    got = dl.run_with_deadline(stuck_in_child, 3.0)
    out["fatrop_stuck_sigint_at_0.3_s"] = {"status_after_3_s": got.status.value}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "tools" / "out" / "probe_solver_limits.json"))
    args = parser.parse_args()
    nlp, bounds = stage_ocp()
    report = {"casadi": ca.__version__}
    probes = [("options", option_surface), ("restoration", restoration), ("nan", nan_cases)]
    for name, probe in probes:
        report[name] = probe(nlp, bounds)
        print(name, json.dumps(report[name], indent=1, default=str))
    report["ctrl_c"] = ctrl_c()
    print("ctrl_c", json.dumps(report["ctrl_c"], indent=1, default=str))
    dl.wait_for_children(30.0)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2, default=str))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
