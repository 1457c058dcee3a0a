"""Benchmark of the truth simulator's plant step: the compiled Function against numpy.

The simulator is built by the component factory from a scenario (default
``iss_jpm_cargo``: free-flyer root, the arm held by its 20 Hz servo, 13 / 12
coordinates), exactly as ``rattle6d run`` builds it. From its start state the
plant is stepped under a random held root force, once with the step it runs
(:mod:`rattle6d.sim.articulated`, compiled) and once with the numpy RK4 on
``pin.aba``, interleaved in blocks so both see the same machine load; prints the
time per step (median and spread over the blocks), the largest difference of the
two trajectories, and writes JSON.

    python tools/bench_truth.py [--scenario iss_jpm_cargo] [--steps 2000] [--blocks 15]
        [--out tools/out/bench_truth.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: small products

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from rattle6d.loop.components import build_simulator
from rattle6d.model.robot import load_robot
from rattle6d.scenario import load_scenario
from rattle6d.sim.articulated import StepFunction

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="iss_jpm_cargo")
    ap.add_argument("--steps", type=int, default=2000, help="steps per block")
    ap.add_argument("--blocks", type=int, default=15)
    ap.add_argument("--out", type=Path, default=ROOT / "tools" / "out" / "bench_truth.json")
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    sim = build_simulator(scenario, load_robot(scenario.robot), seed=0)
    plant, dt = sim.plant, sim.dt_s
    compiled = StepFunction(plant.model, plant.nq_root, plant.nv_root).compiled
    rng = np.random.default_rng(0)
    force = 0.2 * rng.normal(size=plant.nv_root)
    per_step = {"function": [], "numpy": []}
    states = {}
    for _ in range(args.blocks):
        for name, step in (("function", plant.step), ("numpy", plant.step_numpy)):
            q, v = sim._q.copy(), sim._v.copy()
            t0 = time.perf_counter()
            for _ in range(args.steps):
                q, v = step(q, v, force, dt)
            per_step[name].append((time.perf_counter() - t0) / args.steps * 1e6)
            states[name] = np.r_[q, v]
    diff = float(np.max(np.abs(states["function"] - states["numpy"])))
    stats = {
        name: {
            "median_us": float(np.median(t)),
            "p5_us": float(np.percentile(t, 5)),
            "p95_us": float(np.percentile(t, 95)),
        }
        for name, t in per_step.items()
    }
    for name, st in stats.items():
        print(
            f"{name:8s} {st['median_us']:7.2f} us/step "
            f"(p5 {st['p5_us']:.2f}, p95 {st['p95_us']:.2f})"
        )
    print(
        f"compiled: {compiled}; {args.steps} steps of {dt * 1e3:g} ms, max |difference| {diff:.2e}"
    )
    report = {
        "scenario": args.scenario,
        "nq": plant.model.nq,
        "nv": plant.model.nv,
        "dt_s": dt,
        "steps_per_block": args.steps,
        "blocks": args.blocks,
        "compiled": compiled,
        "per_step": stats,
        "max_difference": diff,
        "machine": platform.platform(),
        "load_average_1min": os.getloadavg()[0],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=2))
    tmp.replace(args.out)  # never half a file
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
