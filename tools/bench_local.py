"""Benchmark of the information-aware local planner the loop runs.

For each scenario the planner is built by the component factory
(``rattle6d.loop.components``) exactly as ``rattle6d run`` builds it, and fed
what the loop feeds it: the start state, the global waypoint one horizon ahead,
the estimator's prior information and the scheduled gamma. Cold solves (no
previous plan) and warm replans (from 3 stages along the previous plan, the
estimate perturbed) are timed, with gamma = 0 and with the scenario's initial
gamma; the information outcome is the planner's A-criterion of the plan, as a
ratio to gamma = 0. Prints median / p95 and writes JSON.

    python tools/bench_local.py [--scenarios granite_payload iss_jpm_cargo]
        [--repeats 5] [--set local_planner.warm_iteration_cap=4 ...]
        [--out tools/out/bench_local.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: busy 2-core machines

import argparse
import json
import time
from pathlib import Path

import numpy as np

from rattle6d.dynamics.state import velocity_world
from rattle6d.loop.components import build_components, build_local_planner
from rattle6d.loop.local_step import LocalStep
from rattle6d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _stats(values):
    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def bench_scenario(name: str, repeats: int, overrides: list[str]) -> dict:
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml", overrides)
    c = build_components(scenario)
    mode, n = scenario.mode, scenario.mode.n_lin
    x0 = c.simulator.state
    gplan = c.global_planner.solve(
        x0[:n], velocity_world(mode, x0), scenario.goal, seed=scenario.global_planner.seed
    )
    if not gplan.solved:
        raise SystemExit(f"{name}: no global plan ({gplan.message})")
    t0 = time.perf_counter()
    step = LocalStep(
        scenario,
        c.global_planner,
        c.estimator,
        lambda gp: build_local_planner(scenario, c.robot, gp),
    )
    build_s = time.perf_counter() - t0
    planner = step.planner
    est = c.estimator.estimate()
    (states, _), prior, gamma0 = step.planner_inputs(0.0, x0, gplan, est)
    waypoint = states[-1]
    out = {
        "scenario": name,
        "mode": mode.name,
        "build_s": build_s,
        "formulation": planner.formulation,
        "overrides": overrides,
    }
    criteria = {}
    rng = np.random.default_rng(0)
    for gamma in (0.0, gamma0):
        cold_t, cold_it, cold_ok = [], [], 0
        plan = None
        for _ in range(repeats):
            planner.reset()
            plan = planner.plan(x0, waypoint, est.named, prior, gamma)
            cold_t.append(plan.solve_time_s)
            cold_it.append(plan.iterations)
            cold_ok += plan.success
        criteria[gamma] = plan.criterion
        warm_t, warm_it, warm_ok = [], [], 0
        named = est.named.copy()
        for _ in range(repeats):
            x_now = plan.states[3].copy()
            x_now[mode.twist] += rng.normal(scale=1e-4, size=mode.nv)
            named = named * (1 + 0.003 * rng.normal(size=named.size))
            plan = planner.plan(x_now, waypoint, named, prior, gamma)
            warm_t.append(plan.solve_time_s)
            warm_it.append(plan.iterations)
            warm_ok += plan.success
        key = f"gamma_{gamma:g}"
        out[key] = {
            "cold_ms": _stats(np.array(cold_t) * 1e3),
            "cold_iterations": _stats(cold_it),
            "cold_success": cold_ok / repeats,
            "warm_ms": _stats(np.array(warm_t) * 1e3),
            "warm_iterations": _stats(warm_it),
            "warm_success": warm_ok / repeats,
            "criterion": criteria[gamma],
        }
        print(
            f"{name:18s} gamma={gamma:<6g} cold {np.median(cold_t) * 1e3:7.1f} ms "
            f"(p95 {np.percentile(cold_t, 95) * 1e3:7.1f}, it {np.median(cold_it):4.0f}, "
            f"ok {cold_ok}/{repeats})  warm {np.median(warm_t) * 1e3:7.1f} ms "
            f"(p95 {np.percentile(warm_t, 95) * 1e3:7.1f}, it {np.median(warm_it):4.0f}, "
            f"ok {warm_ok}/{repeats})  criterion {criteria[gamma]:.4g}",
            flush=True,
        )
    out["criterion_ratio"] = criteria[gamma0] / criteria[0.0] if gamma0 > 0 else 1.0
    print(
        f"{name:18s} information: criterion gamma>0 / gamma=0 = {out['criterion_ratio']:.3f} "
        f"(planner build {build_s:.1f} s)",
        flush=True,
    )
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["granite_payload", "iss_jpm_cargo"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", nargs="*", default=[], help="scenario overrides section.key=value")
    ap.add_argument("--out", default="tools/out/bench_local.json")
    args = ap.parse_args()
    results = [bench_scenario(name, args.repeats, args.set) for name in args.scenarios]
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
