"""Benchmark of the global planner: the paper's Monte Carlo and the shipped room / ISS scenes.

The paper's C++ kino-RRT took 3.59 +/- 3.63 s for ~2 m plans at ~30 % obstacle
density (n = 50). This tool regenerates the clutter world with seeds
0 .. n-1, plans each once, plans the room and both ISS scenarios with several
OMPL seeds, prints success rate, solve time median / p95 / max, path length and
clearance, and writes everything to JSON.

    python tools/bench_global.py [--n 50] [--repeats 10] [--planner rrt]
                                 [--time-limit 10] [--out bench_global.json]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rattle6d.loop.components import build_global_planner
from rattle6d.planning import PlanStatus
from rattle6d.scenario import load_scenario, with_clutter_seed

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def _stats(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    a = np.asarray(values, dtype=float)
    return {
        "n": len(a),
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": float(a.max()),
        "mean": float(a.mean()),
        "std": float(a.std()),
    }


def _run(scenario, seed: int, planner: str, time_limit: float) -> dict:
    t0 = time.perf_counter()
    kp = build_global_planner(scenario)
    build_s = time.perf_counter() - t0
    plan = kp.solve(
        scenario.start.position_m,
        scenario.start.velocity_mps,
        scenario.goal,
        seed=seed,
        planner=planner,
        time_limit_s=time_limit,
    )
    return {
        "scenario": scenario.name,
        "seed": seed,
        "status": plan.status.value,
        "solved": plan.solved,
        "message": plan.message,
        "solve_time_s": plan.solve_time_s,
        "build_time_s": build_s,
        "wall_time_s": time.perf_counter() - t0,
        "path_length_m": plan.path_length_m if plan.solved else None,
        "min_clearance_m": plan.min_clearance_m if plan.solved else None,
        "duration_s": plan.duration_s,
        "obstacles": len(scenario.world.obstacles),
        "straight_line_m": float(
            np.linalg.norm(np.subtract(scenario.goal.position_m, scenario.start.position_m))
        ),
    }


def _summary(name: str, runs: list[dict]) -> dict:
    solved = [r for r in runs if r["solved"]]
    cut_off = [
        r for r in runs if r["status"] == PlanStatus.TIMEOUT.value and "cut off" in r["message"]
    ]
    return {
        "name": name,
        "runs": len(runs),
        "solved": len(solved),
        "proven_cut_off": len(cut_off),
        "success_rate": len(solved) / len(runs) if runs else math.nan,
        "solve_time_s": _stats([r["solve_time_s"] for r in solved]),
        "solve_time_all_s": _stats([r["solve_time_s"] for r in runs]),
        "wall_time_s": _stats([r["wall_time_s"] for r in solved]),
        "path_length_m": _stats([r["path_length_m"] for r in solved]),
        "min_clearance_m": _stats([r["min_clearance_m"] for r in solved]),
        "straight_line_m": _stats([r["straight_line_m"] for r in runs]),
    }


def _print(s: dict) -> None:
    t, length = s["solve_time_s"], s["path_length_m"]
    line = f"{s['name']:<18} solved {s['solved']:>2}/{s['runs']:<2}"
    if s["proven_cut_off"]:
        line += f" (proven cut off {s['proven_cut_off']})"
    if t.get("n"):
        line += (
            f"  solve median {t['median']:.3f} s p95 {t['p95']:.3f} s max {t['max']:.3f} s"
            f"  length median {length['median']:.2f} m"
            f"  clearance min {s['min_clearance_min_m']:.3f} m"
        )
    print(line)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=50, help="number of random clutter worlds")
    p.add_argument("--repeats", type=int, default=10, help="OMPL seeds per fixed scenario")
    p.add_argument("--planner", default="rrt", choices=("rrt", "kpiece", "est"))
    p.add_argument("--time-limit", type=float, default=10.0)
    p.add_argument("--out", type=Path, default=Path("bench_global.json"))
    args = p.parse_args(argv)

    groups: dict[str, list[dict]] = {}
    clutter = load_scenario(SCENARIOS / "granite_clutter.toml")
    groups["granite_clutter"] = [
        _run(with_clutter_seed(clutter, k), k + 1, args.planner, args.time_limit)
        for k in range(args.n)
    ]
    for name in ("granite_payload", "granite_room", "iss_jpm_cargo", "iss_node2_to_jpm"):
        s = load_scenario(SCENARIOS / f"{name}.toml")
        groups[name] = [
            _run(s, seed, args.planner, args.time_limit) for seed in range(1, args.repeats + 1)
        ]

    summaries = []
    print(
        f"global planner benchmark: planner {args.planner}, time limit {args.time_limit:g} s, "
        f"{platform.processor() or platform.machine()}, python {sys.version.split()[0]}"
    )
    for name, runs in groups.items():
        s = _summary(name, runs)
        clear = [r["min_clearance_m"] for r in runs if r["solved"]]
        s["min_clearance_min_m"] = min(clear) if clear else math.nan
        _print(s)
        summaries.append(s)
    payload = {
        "planner": args.planner,
        "time_limit_s": args.time_limit,
        "paper_reference_s": {"mean": 3.59, "std": 3.63},
        "goal": {"median_s": 0.1, "p95_s": 0.5, "solved": "50/50"},
        "summaries": summaries,
        "runs": groups,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2, default=float) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
