"""Benchmark of the information-aware local planner (issue #5).

3-DOF (granite) and 6-DOF (ISS), N = 40 at 0.3 s, each solver, gamma = 0 and
gamma > 0, cold (no previous plan) and warm (receding horizon: shifted previous
plan, new start 3 stages along it, parameters updated by 1 %, waypoint moved).
Prints median / p95 wall time and iterations, and the information outcome
(weighted A-criterion of the posterior CRLB, #4's FIM code on the planned
twists) against gamma = 0; writes JSON.

    /work/venv/bin/python tools/bench_local.py [--modes granite iss] [--solvers fatrop ipopt]
        [--repeats 5] [--out tools/out/bench_local.json] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

try:  # optional: keep BLAS single-threaded on a shared 2-core machine
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - not installed in every venv
    from contextlib import nullcontext

    def threadpool_limits(_n):
        return nullcontext()


from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.fisher import FisherModel, fisher_information
from rattle6d.model.mode import NAMES_3DOF, NAMES_6DOF
from rattle6d.model.parameters import InertialParameters
from rattle6d.planning.information import criterion_value
from rattle6d.planning.local import LocalPlanner
from rattle6d.planning.local_constraints import BoxKeepIn, sphere_keep_out
from rattle6d.planning.local_settings import LocalPlannerConfig

TWIST_STD = (0.002, 0.002)
CASES = {
    "granite": {
        "body": InertialParameters(31.368, [0.0, -0.1147, 0.0], np.diag([0.9, 0.9, 0.9818])),
        "names": NAMES_3DOF,
        "std": [0.1, 0.02, 0.02, 0.2],
        "x0": np.zeros(6),
        "offset": np.array([0.3, 0.2, 0.0, 0.0, 0.0, 0.0]),
        "constraints": lambda: [
            sphere_keep_out([0.15, 0.1], 0.04),
            BoxKeepIn([-2.0, -2.0], [2.0, 2.0]),
        ],
        "gamma": 1000.0,
    },
    "iss": {
        "body": InertialParameters(
            15.27,
            [0.01, -0.02, 0.03],
            [[0.30, 0.01, -0.01], [0.01, 0.35, 0.005], [-0.01, 0.005, 0.32]],
        ),
        "names": NAMES_6DOF,
        "std": [0.1, 0.02, 0.02, 0.02, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05],
        "x0": np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)],
        "offset": np.r_[0.3, 0.2, 0.1, 0, 0, 0, 0, np.zeros(6)],
        "constraints": lambda: [sphere_keep_out([0.15, 0.1, 0.05], 0.04)],
        "gamma": 100.0,
    },
}


def _stats(values):
    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def _waypoint(x, offset):
    w = x + offset
    w[7:] = 0.0 if x.size == 13 else w[7:]
    if x.size == 13:
        w[3:7] = x[3:7] / np.linalg.norm(x[3:7])
    else:
        w[3:6] = 0.0
    return w


def bench_case(mode, solver, repeats, overrides):
    case = CASES[mode]
    coords = ParameterCoordinates(mode, case["names"], case["body"])
    eta = coords.from_parameters(case["body"])
    std = np.asarray(case["std"])
    prior, w = np.diag(1 / std**2), 1 / std**2
    cfg = LocalPlannerConfig(mode=mode, solver=solver, measurement_std=TWIST_STD, **overrides)
    t0 = time.perf_counter()
    planner = LocalPlanner(cfg, case["constraints"](), parameter_map=coords.to_named_fn)
    build_s = time.perf_counter() - t0
    fisher = FisherModel(coords, TWIST_STD)
    nv = 6 if mode == "iss" else 3
    tw = slice(7, 13) if mode == "iss" else slice(3, 6)
    out = {
        "mode": mode,
        "solver": solver,
        "build_s": build_s,
        "formulation": planner.formulation,
        "stage_states": (
            planner.model.nz_exact if planner.formulation == "exact" else planner.model.nz_projected
        ),
        "config": overrides,
    }
    criteria = {}
    for gamma in (0.0, case["gamma"]):
        key = f"gamma_{gamma:g}"
        cold_t, cold_it, ok = [], [], 0
        x0 = case["x0"]
        xg = _waypoint(x0, case["offset"])
        plan = None
        for _ in range(repeats):
            plan = planner.plan(x0, xg, eta, prior, gamma, weights=w, warm_start=False)
            cold_t.append(plan.solve_time_s)
            cold_it.append(plan.iterations)
            ok += plan.success
        f = fisher_information(fisher, plan.states[:, tw].T, plan.inputs.T, eta, plan.dt_s)
        criteria[gamma] = criterion_value(prior + f, w, "A")
        effort = float(np.sum(plan.inputs**2))
        warm_t, warm_it, warm_ok = [], [], 0
        rng = np.random.default_rng(0)
        eta_k = eta.copy()
        for _ in range(repeats):
            x_now = plan.states[3].copy()
            x_now[tw] += rng.normal(scale=1e-4, size=nv)
            eta_k = eta_k + 0.01 * np.abs(eta_k).clip(1e-3) * rng.normal(size=eta.size) * 0.3
            plan = planner.plan(
                x_now, _waypoint(x_now, case["offset"]), eta_k, prior, gamma, weights=w
            )
            warm_t.append(plan.solve_time_s)
            warm_it.append(plan.iterations)
            warm_ok += plan.success
        out[key] = {
            "cold_ms": _stats(np.array(cold_t) * 1e3),
            "cold_iterations": _stats(cold_it),
            "cold_success": ok / repeats,
            "warm_ms": _stats(np.array(warm_t) * 1e3),
            "warm_iterations": _stats(warm_it),
            "warm_success": warm_ok / repeats,
            "criterion_A": criteria[gamma],
            "input_effort": effort,
        }
        print(
            f"{mode:7s} {solver:6s} gamma={gamma:<6g} cold {np.median(cold_t) * 1e3:7.1f} ms "
            f"(p95 {np.percentile(cold_t, 95) * 1e3:7.1f}, it {np.median(cold_it):4.0f}, "
            f"ok {ok}/{repeats})  warm {np.median(warm_t) * 1e3:7.1f} ms "
            f"(p95 {np.percentile(warm_t, 95) * 1e3:7.1f}, it {np.median(warm_it):4.0f}, "
            f"ok {warm_ok}/{repeats})  tr(W CRLB) {criteria[gamma]:.4g}",
            flush=True,
        )
    out["criterion_ratio"] = criteria[case["gamma"]] / criteria[0.0]
    print(
        f"{mode:7s} {solver:6s} info gain: tr(W CRLB) gamma>0 / gamma=0 = "
        f"{out['criterion_ratio']:.3f} (build {build_s:.1f} s)",
        flush=True,
    )
    return out


def _parse_overrides(items):
    out = {}
    for item in items or []:
        key, value = item.split("=", 1)
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                continue
        out[key] = None if value == "None" else value
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", nargs="+", default=["granite", "iss"])
    ap.add_argument("--solvers", nargs="+", default=["fatrop", "ipopt"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default="tools/out/bench_local.json")
    ap.add_argument("--set", nargs="*", help="LocalPlannerConfig overrides key=value")
    args = ap.parse_args()
    overrides = _parse_overrides(args.set)
    results = []
    with threadpool_limits(1):
        for mode in args.modes:
            for solver in args.solvers:
                results.append(bench_case(mode, solver, args.repeats, overrides))
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
