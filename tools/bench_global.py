"""Benchmark of the global planner: the paper's Monte Carlo and the shipped room / ISS scenes.

The paper's C++ kino-RRT took 3.59 +/- 3.63 s for ~2 m plans at ~30 % obstacle
density (n = 50). This tool regenerates the clutter world with seeds
0 .. n-1, plans each once, plans the payload, room and both ISS scenarios with
several OMPL seeds, and prints per group: success rate; solve time without
the post-processing (the OMPL solve) and with it (what the planner returns);
path length over the reference shortest path of the inflated robot volume
(``tools/shortest_path.py``, one per world) and duration, before (the OMPL
plan) and after the post-processing; clearance; and how many returned plans
pass the independent re-validation of ``tests/planning/kinorrt_checks.py``
(own propagation, force and speed bounds, every robot part against every
obstacle with Coal, dense in travel). Everything goes to JSON.

    python tools/bench_global.py [--n 50] [--repeats 10] [--planner rrt]
                                 [--time-limit 10] [--no-check] [--no-reference]
                                 [--out tools/out/bench_global.json]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rattle6d.loop.components import build_global_planner, scenario_parts
from rattle6d.planning import PlanStatus
from rattle6d.scenario import load_scenario, with_clutter_seed

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "tests" / "planning"))
from kinorrt_checks import independent_check  # noqa: E402
from shortest_path import shortest_path  # noqa: E402

#: Grid of the reference shortest path [m].
REFERENCE_CELL_M = {2: 0.01, 3: 0.03}


def _stats(values: list[float]) -> dict:
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return {"n": 0}
    a = np.asarray(values, dtype=float)
    return {
        "n": len(a),
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "min": float(a.min()),
        "max": float(a.max()),
        "mean": float(a.mean()),
        "std": float(a.std()),
    }


def _reference(scenario, kp) -> dict:
    t0 = time.perf_counter()
    ref = shortest_path(
        kp.collision,
        scenario.start.position_m,
        scenario.goal.position_m,
        kp.dim,
        kp.z_plane_m,
        REFERENCE_CELL_M[kp.dim],
    )
    return {
        "length_m": ref.length_m,
        "grid_length_m": ref.grid_length_m,
        "time_s": time.perf_counter() - t0,
        "points": ref.points.tolist(),
    }


def _run(
    scenario, parts, seed: int, planner: str, time_limit: float, reference: dict | None, check: bool
) -> dict:
    # post-processing on whatever the scenario says: its report holds the raw plan's figures
    scenario = replace(scenario, global_planner=replace(scenario.global_planner, smoothing=True))
    t0 = time.perf_counter()
    kp = build_global_planner(scenario, parts)
    build_s = time.perf_counter() - t0
    plan = kp.solve(
        scenario.start.position_m,
        scenario.start.velocity_mps,
        scenario.goal,
        seed=seed,
        planner=planner,
        time_limit_s=time_limit,
    )
    wall = time.perf_counter() - t0
    sm = plan.extras.get("smoothing", {})
    ref = reference["length_m"] if reference else math.nan
    row = {
        "scenario": scenario.name,
        "seed": seed,
        "status": plan.status.value,
        "solved": plan.solved,
        "message": plan.message,
        "solve_time_s": plan.solve_time_s,
        "ompl_solve_time_s": plan.extras.get("ompl_solve_time_s", plan.solve_time_s),
        "smoothing_time_s": sm.get("time_s"),
        "smoothing_status": sm.get("status"),
        "build_time_s": build_s,
        "wall_time_s": wall,
        "raw_length_m": sm.get("raw_length_m"),
        "raw_duration_s": sm.get("raw_duration_s"),
        "path_length_m": plan.path_length_m if plan.solved else None,
        "duration_s": plan.duration_s,
        "min_clearance_m": plan.min_clearance_m if plan.solved else None,
        "reference_m": ref,
        "obstacles": len(scenario.world.obstacles),
        "straight_line_m": float(
            np.linalg.norm(np.subtract(scenario.goal.position_m, scenario.start.position_m))
        ),
    }
    if plan.solved and reference:
        row["ratio"] = plan.path_length_m / ref
        row["raw_ratio"] = (sm["raw_length_m"] / ref) if sm else row["ratio"]
    if check and plan.solved:
        try:
            independent_check(plan, scenario, parts)
            row["valid"] = True
        except AssertionError as err:
            row["valid"] = False
            row["invalid_reason"] = str(err).splitlines()[0]
    return row


def _summary(name: str, runs: list[dict]) -> dict:
    solved = [r for r in runs if r["solved"]]
    cut_off = [
        r for r in runs if r["status"] == PlanStatus.TIMEOUT.value and "cut off" in r["message"]
    ]
    statuses: dict[str, int] = {}
    for r in solved:
        key = r["smoothing_status"] or "off"
        statuses[key] = statuses.get(key, 0) + 1
    checked = [r for r in solved if "valid" in r]
    return {
        "name": name,
        "runs": len(runs),
        "solved": len(solved),
        "proven_cut_off": len(cut_off),
        "success_rate": len(solved) / len(runs) if runs else math.nan,
        "valid": sum(r["valid"] for r in checked),
        "checked": len(checked),
        "smoothing_status": statuses,
        "solve_time_s": _stats([r["solve_time_s"] for r in solved]),
        "ompl_solve_time_s": _stats([r["ompl_solve_time_s"] for r in solved]),
        "smoothing_time_s": _stats([r["smoothing_time_s"] for r in solved]),
        "solve_time_all_s": _stats([r["solve_time_s"] for r in runs]),
        "wall_time_s": _stats([r["wall_time_s"] for r in solved]),
        "raw_ratio": _stats([r.get("raw_ratio") for r in solved]),
        "ratio": _stats([r.get("ratio") for r in solved]),
        "raw_path_length_m": _stats([r["raw_length_m"] for r in solved]),
        "path_length_m": _stats([r["path_length_m"] for r in solved]),
        "raw_duration_s": _stats([r["raw_duration_s"] for r in solved]),
        "duration_s": _stats([r["duration_s"] for r in solved]),
        "min_clearance_m": _stats([r["min_clearance_m"] for r in solved]),
        "min_clearance_min_m": min((r["min_clearance_m"] for r in solved), default=math.nan),
        "straight_line_m": _stats([r["straight_line_m"] for r in runs]),
    }


def _print(s: dict) -> None:
    def med(key: str, fmt: str) -> str:
        st = s[key]
        return format(st["median"], fmt) if st.get("n") else "-"

    line = f"{s['name']:<17} solved {s['solved']:>2}/{s['runs']:<2}"
    if s["proven_cut_off"]:
        line += f" (proven cut off {s['proven_cut_off']})"
    if s["checked"]:
        line += f" valid {s['valid']}/{s['checked']}"
    print(line)
    if not s["solve_time_s"].get("n"):
        return
    t, o = s["solve_time_s"], s["ompl_solve_time_s"]
    print(
        f"  solve  without post-processing median {o['median']:.3f} s p95 {o['p95']:.3f} s"
        f" | with: median {t['median']:.3f} s p95 {t['p95']:.3f} s max {t['max']:.3f} s"
        f" (post-processing median {med('smoothing_time_s', '.4f')} s)"
    )
    if s["ratio"].get("n"):
        r0, r1 = s["raw_ratio"], s["ratio"]
        print(
            f"  length / shortest  before median {r0['median']:.3f} (max {r0['max']:.2f})"
            f" -> after median {r1['median']:.3f} p95 {r1['p95']:.3f} max {r1['max']:.3f}"
        )
    print(
        f"  length before {med('raw_path_length_m', '.2f')} m -> {med('path_length_m', '.2f')} m"
        f"   duration before {med('raw_duration_s', '.1f')} s ->"
        f" {med('duration_s', '.1f')} s (medians)"
        f"   clearance min {s['min_clearance_min_m']:.3f} m   {s['smoothing_status']}"
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=50, help="number of random clutter worlds")
    p.add_argument("--repeats", type=int, default=10, help="OMPL seeds per fixed scenario")
    p.add_argument("--planner", default="rrt", choices=("rrt", "kpiece", "est"))
    p.add_argument("--time-limit", type=float, default=10.0)
    p.add_argument("--no-check", action="store_true", help="skip the independent re-validation")
    p.add_argument("--no-reference", action="store_true", help="skip the shortest-path reference")
    p.add_argument("--out", type=Path, default=ROOT / "tools" / "out" / "bench_global.json")
    args = p.parse_args(argv)

    groups: dict[str, list[dict]] = {}
    references: dict[str, dict] = {}

    def reference(scenario, parts):
        if args.no_reference:
            return None
        if scenario.name not in references:
            references[scenario.name] = _reference(scenario, build_global_planner(scenario, parts))
        return references[scenario.name]

    clutter = load_scenario(SCENARIOS / "granite_clutter.toml")
    parts = scenario_parts(clutter)
    groups["granite_clutter"] = []
    for k in range(args.n):
        s = with_clutter_seed(clutter, k)
        groups["granite_clutter"].append(
            _run(
                s,
                parts,
                k + 1,
                args.planner,
                args.time_limit,
                reference(s, parts),
                not args.no_check,
            )
        )
    for name in ("granite_payload", "granite_room", "iss_jpm_cargo", "iss_node2_to_jpm"):
        s = load_scenario(SCENARIOS / f"{name}.toml")
        parts = scenario_parts(s)
        ref = reference(s, parts)
        groups[name] = [
            _run(s, parts, seed, args.planner, args.time_limit, ref, not args.no_check)
            for seed in range(1, args.repeats + 1)
        ]

    summaries = []
    print(
        f"global planner benchmark: planner {args.planner}, time limit {args.time_limit:g} s, "
        f"{platform.processor() or platform.machine()}, python {sys.version.split()[0]}"
    )
    for name, runs in groups.items():
        s = _summary(name, runs)
        _print(s)
        summaries.append(s)
    payload = {
        "planner": args.planner,
        "time_limit_s": args.time_limit,
        "paper_reference_s": {"mean": 3.59, "std": 3.63},
        "goal": {
            "median_s": 0.1,
            "p95_s": 0.5,
            "solved": "50/50",
            "post_processed": {
                "ratio_median": 1.2,
                "granite_solve_median_s": 0.05,
                "iss_solve_median_s": 0.2,
                "valid": "100 %",
            },
        },
        "references": references,
        "summaries": summaries,
        "runs": groups,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2, default=float) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
