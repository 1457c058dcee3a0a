"""Benchmark of the tracking NMPC the loop runs: RTI (ProxQP) vs ipopt fully converged.

The controller, its settings and limits and the truth simulator are built by the
component factory from a scenario (default ``iss_jpm_cargo``: 6-DOF cargo robot,
N = 20, dt = 0.1 s; arm servo, actuator lag, sensor noise), exactly as
``rattle6d run`` builds them; the controller gets a 20 % parameter error (mass
-20 %, CoM x0.8, inertia +20 %). The two
controllers run side by side, interleaved step by step, each on its own simulator
with the same seed, so both see the same machine load; then the RTI runs once more
alone (no ipopt between its steps evicting its data from the caches). Prints wall
and CPU (thread) time per step, median / p99, the tracking errors, and writes JSON.

    python tools/bench_nmpc.py --steps 300 [--scenario iss_jpm_cargo]
        [--set controller.horizon_steps=20 ...] [--out tools/out/bench_nmpc.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: small products, busy cores

import argparse
import json
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rattle6d.control import RtiController
from rattle6d.control.condensing import condense
from rattle6d.control.converged import IpoptController
from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.loop.components import build_controller, build_simulator
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import load_robot
from rattle6d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

try:  # optional: threadpoolctl limits BLAS threads even if numpy was imported before
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover
    threadpool_limits = None


def reference(dyn, theta, x0, n_total, dt):
    """Smooth consistent reference: sinusoidal body wrench rolled out on the estimate."""
    t = np.arange(n_total) * dt
    peak = np.r_[0.10, 0.08, 0.06, 0.008, 0.008, 0.01]
    phase = np.r_[0.0, 1.0, 2.0, 0.5, 1.5, 2.5]
    u = peak * np.sin(2 * np.pi * t[:, None] / 12.0 + phase)
    xs = [x0]
    for k in range(n_total):
        xs.append(dyn.step_numeric(xs[-1], u[k], theta, dt))
    return np.array(xs), u


def summary(times_s):
    t = 1e3 * np.asarray(times_s)
    return {
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "p99_ms": float(np.percentile(t, 99)),
        "max_ms": float(t.max()),
        "min_ms": float(t.min()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--scenario", default="iss_jpm_cargo")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--set", nargs="*", default=[], help="overrides section.key=value")
    parser.add_argument("--out", default="tools/out/bench_nmpc.json")
    args = parser.parse_args()

    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.toml", args.set)
    if scenario.mode.planar:
        raise SystemExit("the NMPC benchmark runs a 6-DOF scenario")
    robot = load_robot(scenario.robot)
    truth = robot.parameters
    estimate = InertialParameters(
        truth.mass_kg * 0.8, truth.com_body_m * 0.8, truth.inertia_com_kgm2 * 1.2
    )
    theta = estimate.named()
    dyn = FreeFlyerDynamics(scenario.mode, "named")
    settings = scenario.controller
    t0 = time.perf_counter()
    rti = build_controller(scenario, dyn)  # the loop's controller
    t_model = time.perf_counter() - t0
    model = rti.model
    baseline_settings = replace(settings, time_budget_s=10.0)
    ipopt = IpoptController(dyn, baseline_settings, scenario.limits, model)
    n = settings.horizon_steps
    x0 = np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)]
    x_ref, u_ref = reference(dyn, theta, x0, args.steps + n, settings.dt_s)
    start = dyn.integrate(x0, np.r_[0.03, -0.02, 0.01, 0.1, -0.05, 0.05, np.zeros(6)])
    runs = {}
    for name, ctl in (("rti", rti), ("ipopt", ipopt)):
        sim = build_simulator(scenario, robot, args.seed)
        sim.reset(start)
        runs[name] = {
            "ctl": ctl,
            "sim": sim,
            "meas": sim.measure().state,
            "err": [],
            "u": [],
            "inputs": [],
            "cpu": [],
        }

    limiter = threadpool_limits(limits=1) if threadpool_limits else None
    for k in range(args.steps):
        xw, uw = x_ref[k : k + n + 1], u_ref[k : k + n]
        for run in runs.values():
            run["inputs"].append(run["meas"].copy())
            c0 = time.thread_time()
            step = run["ctl"].step(run["meas"], xw, uw, theta)
            run["cpu"].append(time.thread_time() - c0)
            run["u"].append(step.u_body)
            run["meas"] = run["sim"].step(step.u_body, settings.dt_s)[-1].state
            r = np.asarray(model.residual(run["sim"].state, x_ref[k + 1])[0]).ravel()
            run["err"].append(r)

    # RTI alone (no ipopt between its steps to evict its data from the caches).
    alone = RtiController(dyn, settings, scenario.limits, model)
    sim = build_simulator(scenario, robot, args.seed)
    sim.reset(start)
    meas, cpu_alone = sim.measure().state, []
    for k in range(args.steps):
        c0 = time.thread_time()
        step = alone.step(meas, x_ref[k : k + n + 1], u_ref[k : k + n], theta)
        cpu_alone.append(time.thread_time() - c0)
        meas = sim.step(step.u_body, settings.dt_s)[-1].state

    # Same-state comparison: the converged solution from states the RTI loop visited,
    # against the first input the RTI applied there (every 10th step, after 10 steps).
    same_state = []
    probe = IpoptController(dyn, baseline_settings, scenario.limits, model)
    for k in range(10, args.steps, 10):
        probe.reset()
        xk = runs["rti"]["inputs"][k]
        ref = probe.step(xk, x_ref[k : k + n + 1], u_ref[k : k + n], theta)
        if ref.ok:
            same_state.append(np.max(np.abs(ref.u_body - runs["rti"]["u"][k]) / rti.u_max))

    # Breakdown of the RTI step, replayed on the recorded states (same warm-start shape).
    parts = {"linearise": [], "condense": []}
    for k in range(0, args.steps, 3):
        xw, uw = x_ref[k : k + n + 1], u_ref[k : k + n]
        xk = runs["rti"]["inputs"][k]
        t1 = time.perf_counter()
        _, a, b, r, e = rti.linearisation(xk, uw, xw, theta)
        t2 = time.perf_counter()
        condense(a, b, e, r, rti._q_sqrt, rti._r_tiled, np.zeros(n * dyn.nu))
        t3 = time.perf_counter()
        parts["linearise"].append(t2 - t1)
        parts["condense"].append(t3 - t2)
    if limiter is not None:
        limiter.unregister()

    result = {
        "machine": {
            "python": platform.python_version(),
            "cpu_count": os.cpu_count(),
            "load_avg_1min": os.getloadavg()[0],
            "blas_threads_limited": "threadpoolctl"
            if threadpool_limits
            else "OPENBLAS_NUM_THREADS=1",
        },
        "problem": {
            "scenario": args.scenario,
            "overrides": args.set,
            "mode": scenario.mode.name,
            "horizon": n,
            "dt_s": settings.dt_s,
            "steps": args.steps,
            "parameter_error": 0.2,
            "compiled": model.compiled,
            "model_build_s": t_model,
            "plant": "rattle6d.sim.TruthSimulator (the scenario's simulator settings)",
        },
    }
    for name, run in runs.items():
        ctl = run["ctl"]
        err = np.array(run["err"])
        settle = min(40, args.steps // 2)
        pos = np.linalg.norm(err[settle:, 0:3], axis=1)
        att = np.linalg.norm(err[settle:, 3:6], axis=1)
        u = np.array(run["u"])
        result[name] = {
            **summary(ctl.stats.solve_times_s),
            "cpu_time": summary(run["cpu"]),
            "iterations_median": float(np.median(ctl.stats.iterations)),
            "iterations_max": int(np.max(ctl.stats.iterations)),
            "fallbacks": ctl.stats.fallbacks,
            "by_status": dict(ctl.stats.by_status),
            "position_error_rms_m": float(np.sqrt(np.mean(pos**2))),
            "position_error_max_m": float(pos.max()),
            "attitude_error_rms_rad": float(np.sqrt(np.mean(att**2))),
            "attitude_error_max_rad": float(att.max()),
            "max_input_over_limit": float(np.max(np.abs(u) / ctl.u_max)),
        }
    result["rti_alone"] = {
        **summary(alone.stats.solve_times_s),
        "cpu_time": summary(cpu_alone),
        "fallbacks": alone.stats.fallbacks,
    }
    result["rti_breakdown"] = {key: summary(v) for key, v in parts.items() if v}
    result["speedup_median"] = result["ipopt"]["median_ms"] / result["rti"]["median_ms"]
    result["speedup_p99"] = result["ipopt"]["p99_ms"] / result["rti"]["p99_ms"]
    du = np.abs(np.array(runs["rti"]["u"]) - np.array(runs["ipopt"]["u"])) / rti.u_max
    result["max_input_difference_over_limit"] = float(np.max(du))
    result["median_input_difference_over_limit"] = float(np.median(np.max(du, axis=1)))
    result["max_input_difference_over_limit_after_10_steps"] = float(np.max(du[10:]))
    result["first_step_input_difference_over_limit"] = float(np.max(du[0]))
    result["same_state_input_difference_over_limit"] = {
        "max": float(np.max(same_state)),
        "median": float(np.median(same_state)),
        "states": len(same_state),
    }

    for name in ("rti", "ipopt"):
        r = result[name]
        print(
            f"{name:6s} wall median {r['median_ms']:7.3f} ms  p99 {r['p99_ms']:7.3f} ms  "
            f"(cpu median {r['cpu_time']['median_ms']:.3f} p99 {r['cpu_time']['p99_ms']:.3f})  "
            f"max {r['max_ms']:7.2f} ms  it {r['iterations_median']:.0f}  "
            f"fallbacks {r['fallbacks']}  pos rms {1e3 * r['position_error_rms_m']:.2f} mm  "
            f"att rms {1e3 * r['attitude_error_rms_rad']:.2f} mrad"
        )
    r = result["rti_alone"]
    print(
        f"rti alone wall median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms  "
        f"(cpu median {r['cpu_time']['median_ms']:.3f} p99 {r['cpu_time']['p99_ms']:.3f})"
    )
    ss = result["same_state_input_difference_over_limit"]
    print(
        f"same state: |u0_rti - u0_ipopt| / u_max median {ss['median']:.2e} max {ss['max']:.2e}"
        f" over {ss['states']} states of the RTI loop"
    )
    for key, v in result["rti_breakdown"].items():
        print(f"  rti {key:10s} median {v['median_ms']:.3f} ms  p99 {v['p99_ms']:.3f} ms")
    print(
        f"speedup median {result['speedup_median']:.1f}x  p99 {result['speedup_p99']:.1f}x  "
        f"|u_rti - u_ipopt| / u_max max {result['max_input_difference_over_limit']:.2e} "
        f"median {result['median_input_difference_over_limit']:.2e} "
        f"(first step {result['first_step_input_difference_over_limit']:.2e}, max after 10 "
        f"steps {result['max_input_difference_over_limit_after_10_steps']:.2e})  "
        f"(load {result['machine']['load_avg_1min']:.2f})"
    )
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
