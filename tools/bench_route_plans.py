"""Global plans of random ISS routes, without flying them: success, solve time, guide figures.

Draws ``--n`` routes (:func:`rattle6d.world.routes.random_routes`, seed ``--seed``)
on a base ISS scenario, builds each route's global planner as a run does
(:func:`rattle6d.loop.components.build_global_planner`, the prior mass) and plans
once from the start at rest with the seed the loop's first plan uses
(``--run-seed`` plus the scenario's ``global_planner.seed``). Prints a row per
route (status, plan time, OMPL time, guide time, RRT attempts) and the median
and spread of the times; writes everything to JSON.

    python tools/bench_route_plans.py [--n 30] [--seed 0] [--routes 10,15]
        [--run-seed 0] [--override global_planner.guide_bias=0 ...]
        [--out tools/out/bench_route_plans.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tools" / "out" / "bench_route_plans.json"


def main() -> int:
    sys.path.insert(0, str(ROOT / "tools"))
    from bench_iss_routes import _stats, parse_indices

    import rattle6d
    from rattle6d.loop.components import build_global_planner
    from rattle6d.world.routes import random_routes, route_scenario

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=30, help="routes drawn")
    parser.add_argument("--seed", type=int, default=0, help="seed of the routes")
    parser.add_argument("--routes", default=None, help="subset, e.g. 0-5,9")
    parser.add_argument("--run-seed", type=int, default=0, help="run seed (added to the planner's)")
    parser.add_argument("--base", default="iss_jpm_cargo", help="base ISS scenario")
    parser.add_argument("--override", nargs="*", default=[], help="section.key=value on the base")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()

    started = time.perf_counter()
    load_start = os.getloadavg()[0]
    base = rattle6d.load_scenario(args.base, overrides=args.override)
    drawn = random_routes(args.n, args.seed, base)
    routes = [drawn[i] for i in parse_indices(args.routes, args.n)]
    print(f"{len(routes)} routes of seed {args.seed} in {time.perf_counter() - started:.1f} s")
    rows = []
    for r in routes:
        s = route_scenario(base, r)
        kp = build_global_planner(s)
        t0 = time.perf_counter()
        plan = kp.solve(
            s.start.position_m,
            s.start.velocity_mps,
            s.goal,
            seed=args.run_seed + s.global_planner.seed,
        )
        wall = time.perf_counter() - t0
        guide = plan.extras.get("guide", {})
        row = {
            "route": r.name,
            "index": r.index,
            "modules": list(r.modules),
            "distance_m": r.distance_m,
            "status": plan.status.value,
            "message": plan.message,
            "solve_time_s": plan.solve_time_s,
            "ompl_solve_time_s": plan.extras.get("ompl_solve_time_s"),
            "wall_s": wall,
            "validity_checks": plan.extras.get("validity_checks"),
            "attempts": plan.extras.get("attempts"),
            "duration_s": plan.duration_s,
            "path_length_m": plan.path_length_m if plan.solved else None,
            "min_clearance_m": plan.min_clearance_m if plan.solved else None,
            "guide": guide,
        }
        rows.append(row)
        print(
            f"{r.name:<28} {' -> '.join(r.modules):<30} {row['status']:<8} "
            f"plan {plan.solve_time_s:6.2f} s  ompl {row['ompl_solve_time_s'] or 0:6.2f} s  "
            f"guide {guide.get('time_s', 0.0):5.2f} s  attempts {row['attempts'] or 1} "
            f"(last guided {plan.extras.get('guided', False)!s:<5})  "
            f"checks {row['validity_checks']}",
            flush=True,
        )
    solved = [x for x in rows if x["status"] == "solved"]
    doc = {
        "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "machine": f"{os.cpu_count()} cores shared with other jobs, "
        f"Python {platform.python_version()}",
        "load_average_1min": {"start": load_start, "end": os.getloadavg()[0]},
        "elapsed_s": time.perf_counter() - started,
        "rows": rows,
        "summary": {
            "routes": len(rows),
            "solved": len(solved),
            "statuses": {
                st: sum(x["status"] == st for x in rows) for st in {x["status"] for x in rows}
            },
            "solve_time_s": _stats(x["solve_time_s"] for x in rows),
            "solve_time_solved_s": _stats(x["solve_time_s"] for x in solved),
            "guide_time_s": _stats(x["guide"].get("time_s") for x in rows),
            "restarted": sum((x["attempts"] or 1) > 1 for x in rows),
            "attempts": _stats(x["attempts"] for x in rows),
        },
    }
    sm = doc["summary"]
    print(f"\nsolved {sm['solved']}/{sm['routes']} {sm['statuses']}, restarted {sm['restarted']}")
    for key in ("solve_time_s", "solve_time_solved_s", "guide_time_s", "attempts"):
        st = sm[key]
        if st is not None:
            print(
                f"  {key:<20} median {st['median']:.3g}  p5 {st['p5']:.3g}  p95 {st['p95']:.3g}  "
                f"[{st['min']:.3g}, {st['max']:.3g}]  n={st['n']}"
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
