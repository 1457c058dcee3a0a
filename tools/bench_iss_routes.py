"""RATTLE on random ISS routes: start and goal in different modules, info-aware and nominal.

Draws ``--n`` routes (:func:`rattle6d.world.routes.random_routes`, seed ``--seed``)
on a base ISS scenario (``iss_jpm_cargo``: Astrobee with the cargo bag, NASA's
zones), runs the whole loop (``rattle6d.run``) on each in each mode, and prints a
row per run and a summary per mode: success rate, wall time per run, local-plan
deadline misses, rejected-measurement rate, final NEES against the chi-square
95 % band of the parameter count, real-time factor and time to goal. Every failed
run is listed with its route, seed, status and last events so it can be re-run
alone (``--routes i``).

    python tools/bench_iss_routes.py \
        [--n 30] [--seed 0] [--routes 0-5,9] [--modes info nominal] [--jobs 1] \
        [--run-seed 0] [--override run.time_limit_s=300 ...] \
        [--out tools/out/bench_iss_routes.json] [--keep]

``--keep`` also writes the JSON to ``tools/results/bench_iss_routes.json`` and prints
the README table (``--readme`` prints it from the stored JSON without running,
``--check`` compares it with the README).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: small products, busy cores

import argparse
import concurrent.futures
import contextlib
import json
import multiprocessing
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tools" / "out" / "bench_iss_routes.json"
RESULT = ROOT / "tools" / "results" / "bench_iss_routes.json"
BEGIN, END = "<!-- iss-routes:begin -->", "<!-- iss-routes:end -->"
MODES = {"info": False, "nominal": True}  # mode -> the ``nominal`` flag of rattle6d.run


def parse_indices(text: str | None, n: int) -> list[int]:
    """``"0-3,7"`` -> ``[0, 1, 2, 3, 7]`` (all of ``range(n)`` when ``None``)."""
    if text is None:
        return list(range(n))
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    bad = [i for i in out if not 0 <= i < n]
    if bad:
        raise SystemExit(f"--routes must name routes in 0..{n - 1}, got {bad}")
    return sorted(set(out))


def run_one(job: dict) -> dict:
    """One full run of one route in one mode (in this process or a worker)."""
    import rattle6d
    from rattle6d.world.routes import Route, route_scenario

    base = rattle6d.load_scenario(job["base"], overrides=job["overrides"])
    route = Route(
        **{
            k: tuple(v) if isinstance(v, list) else v
            for k, v in job["route"].items()
            if k not in ("name", "distance_m")
        }
    )
    plans: list[dict] = []
    t0 = time.perf_counter()
    with _recording_local_plans(plans):
        res = rattle6d.run(
            route_scenario(base, route), seed=job["run_seed"], nominal=job["nominal"]
        )
    wall = time.perf_counter() - t0
    s = res.summary
    ec = s["estimator_counters"]
    fb = s["fallbacks"]
    valid = ec.get("updates", 0) + ec.get("rejected_outliers", 0)
    p = len(s["theta_est"])
    lo, hi = chi2.ppf(0.025, p), chi2.ppf(0.975, p)
    nees = s["nees"]
    return {
        "route": route.name,
        "index": route.index,
        "mode": job["mode"],
        "run_seed": job["run_seed"],
        "distance_m": route.distance_m,
        "modules": list(route.modules),
        "status": s["status"],
        "reached": s["reached_goal"],
        "time_to_goal_s": s["time_to_goal_s"],
        "sim_time_s": s["sim_time_s"],
        "wall_s": wall,
        "setup_s": s["setup_s"],
        "global_plan_s": getattr(res.outcome.global_plan, "solve_time_s", None),
        "loop_s": s["loop_s"],
        "real_time_factor": s["real_time_factor"],
        "deadline_misses": fb["local_plan_deadline"],
        "local_fallbacks": fb["local_plan"],
        "nmpc_late": fb["nmpc_late"],
        "global_replans": fb["global_replans"],
        "rejected": fb["rejected_measurements"],
        "resynchronised": ec.get("resynchronised", 0),
        "valid_measurements": valid,
        "rejected_rate": fb["rejected_measurements"] / valid if valid else None,
        "nees": nees,
        "n_params": p,
        "nees_band": [float(lo), float(hi)],
        "nees_in_band": bool(nees is not None and lo <= nees <= hi),
        "local_plan_ms": s["local_plan_ms"],
        "min_clearance_m": s["min_clearance_m"],
        "fuel_Ns": s["fuel_Ns"],
        "events": s["events"],
        "local_plans": plans,
        "fallback_reasons": _count(p["status"] for p in plans if p["fallback"]),
    }


def _replaced(summary: dict, kind: str) -> int:
    """Local plans of a mode's runs that fell back to ``kind`` (a reason's ending)."""
    return sum(n for reason, n in summary["fallback_reasons"].items() if reason.endswith(kind))


def _count(values) -> dict:
    out: dict = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out


@contextlib.contextmanager
def _recording_local_plans(log: list):
    """Record what each local plan of the loop was (time, fresh or fallback and why, gamma).

    The loop counts fallbacks but not why; this wraps the loop's local-planning step
    (and the local planner, for its solver's message) for the run and restores them.
    """
    from rattle6d.loop.local_step import LocalStep
    from rattle6d.planning.local.planner import LocalPlanner

    step_plan, planner_plan = LocalStep.plan, LocalPlanner.plan
    last: list = []

    def planner_recording(self, *args, **kwargs):
        out = planner_plan(self, *args, **kwargs)
        last[:] = [out]
        return out

    def step_recording(self, t_s, *args, **kwargs):
        last.clear()
        result = step_plan(self, t_s, *args, **kwargs)
        plan = last[0] if last else None
        log.append(
            {
                "t_s": float(t_s),
                "fallback": bool(result.fallback),
                "status": result.status,
                "gamma": float(result.gamma),
                "solve_ms": float(result.solve_ms),
                "deadline_misses": int(result.deadline_misses),
                "planner_message": None if plan is None else plan.message,
                "planner_iterations": None if plan is None else int(plan.iterations),
            }
        )
        return result

    LocalStep.plan, LocalPlanner.plan = step_recording, planner_recording
    try:
        yield
    finally:
        LocalStep.plan, LocalPlanner.plan = step_plan, planner_plan


def _stats(values) -> dict | None:
    a = np.asarray([v for v in values if v is not None], dtype=float)
    if a.size == 0:
        return None
    return {
        "median": float(np.median(a)),
        "p5": float(np.percentile(a, 5)),
        "p95": float(np.percentile(a, 95)),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def summarise(rows: list[dict]) -> dict:
    """Figures of one mode's runs."""
    reached = [r for r in rows if r["reached"]]
    rej = sum(r["rejected"] for r in rows)
    valid = sum(r["valid_measurements"] for r in rows)
    return {
        "runs": len(rows),
        "reached": len(reached),
        "success_rate": len(reached) / len(rows) if rows else None,
        "statuses": {s: sum(r["status"] == s for r in rows) for s in {r["status"] for r in rows}},
        "wall_s": _stats(r["wall_s"] for r in rows),
        "setup_s": _stats(r["setup_s"] for r in rows),
        "global_plan_s": _stats(r.get("global_plan_s") for r in rows),
        "real_time_factor": _stats(r["real_time_factor"] for r in rows),
        "time_to_goal_s": _stats(r["time_to_goal_s"] for r in reached),
        "deadline_misses": sum(r["deadline_misses"] for r in rows),
        "runs_with_deadline_misses": sum(r["deadline_misses"] > 0 for r in rows),
        "local_fallbacks": sum(r["local_fallbacks"] for r in rows),
        "local_plans": sum(len(r["local_plans"]) for r in rows),
        "fallback_reasons": _count(
            p["status"] for r in rows for p in r["local_plans"] if p["fallback"]
        ),
        "nmpc_late": sum(r["nmpc_late"] for r in rows),
        "rejected_rate_pooled": rej / valid if valid else None,
        "rejected_rate": _stats(r["rejected_rate"] for r in rows),
        "nees": _stats(r["nees"] for r in rows),
        "nees_in_band_fraction": (
            sum(r["nees_in_band"] for r in rows) / len(rows) if rows else None
        ),
        "nees_band": rows[0]["nees_band"] if rows else None,
    }


def _row_text(r: dict) -> str:
    ttg = f"{r['time_to_goal_s']:6.1f}" if r["time_to_goal_s"] is not None else "     -"
    nees = f"{r['nees']:9.3g}" if r["nees"] is not None else "        -"
    rate = f"{100 * r['rejected_rate']:5.1f}" if r["rejected_rate"] is not None else "    -"
    return (
        f"{r['route']:<28} {r['mode']:<7} {r['status']:<15} {ttg} {r['wall_s']:6.1f} "
        f"{r['real_time_factor']:5.1f} {r['deadline_misses']:3d} {r['local_fallbacks']:3d} "
        f"{rate} {nees}"
    )


HEADER = (
    f"{'route':<28} {'mode':<7} {'status':<15} {'ttg s':>6} {'wall s':>6} "
    f"{'rtf':>5} {'ddl':>3} {'fbk':>3} {'rej %':>5} {'nees':>9}"
)


def _fmt(st: dict | None, key: str = "median", digits: str = ".3g") -> str:
    return "-" if st is None else format(st[key], digits)


def render(data: dict) -> str:
    """The README table of a stored benchmark."""
    a = data["args"]
    load = data.get("load_average_1min")
    shown = (
        ""
        if load is None
        else f", 1-min load average {load['start']:.1f} at the start, {load['end']:.1f} at the end"
    )
    lines = [
        f"`python tools/bench_iss_routes.py --n {a['n']} --seed {a['seed']}"
        + (f" --routes {a['routes']}" if a["routes"] else "")
        + f"` ({len(data['routes'])} routes x {len(a['modes'])} modes on {a['base']}, "
        f"run seed {a['run_seed']}, {data['machine']}{shown}):",
        "",
        "| | " + " | ".join(a["modes"]) + " |",
        "|---|" + "---|" * len(a["modes"]),
    ]
    s = [data["summary"][m] for m in a["modes"]]

    def row(label, cells):
        lines.append(f"| {label} | " + " | ".join(cells) + " |")

    row("goal reached", [f"{x['reached']}/{x['runs']}" for x in s])
    row(
        "wall time per run, median (p95) [s]",
        [f"{_fmt(x['wall_s'], digits='.1f')} ({_fmt(x['wall_s'], 'p95', '.1f')})" for x in s],
    )
    row(
        "setup, median [s] (of which the first global plan)",
        [
            f"{_fmt(x['setup_s'], digits='.1f')} ({_fmt(x.get('global_plan_s'), digits='.1f')})"
            for x in s
        ],
    )
    row(
        "real-time factor, median (p5-p95)",
        [
            f"{_fmt(rtf, digits='.1f')} ({_fmt(rtf, 'p5', '.1f')}-{_fmt(rtf, 'p95', '.1f')})"
            for rtf in (x["real_time_factor"] for x in s)
        ],
    )
    row(
        "time to goal, median (max) [s]",
        [
            f"{_fmt(x['time_to_goal_s'], digits='.1f')} ({_fmt(x['time_to_goal_s'], 'max', '.1f')})"
            for x in s
        ],
    )
    row(
        "local-plan deadline misses (runs with any)",
        [f"{x['deadline_misses']} ({x['runs_with_deadline_misses']})" for x in s],
    )
    row(
        "local plans replaced by the global segment (by the gamma = 0 plan)",
        [
            f"{_replaced(x, 'global segment')}/{x['local_plans']} ({_replaced(x, 'gamma_zero')})"
            for x in s
        ],
    )
    row(
        "rejected measurements (pooled)",
        [
            "-" if x["rejected_rate_pooled"] is None else f"{100 * x['rejected_rate_pooled']:.1f} %"
            for x in s
        ],
    )
    band = s[0]["nees_band"]
    row("final NEES, median", [_fmt(x["nees"]) for x in s])
    row(
        f"NEES inside the 95 % band [{band[0]:.2f}, {band[1]:.2f}]",
        [f"{100 * x['nees_in_band_fraction']:.0f} %" for x in s],
    )
    return "\n".join(lines)


def readme_block(text: str) -> str:
    """The routes table of a README text (between its markers)."""
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip()


def failures(rows: list[dict]) -> list[dict]:
    """What each failed run did: route, mode, seed, status, counters, last events."""
    return [
        {
            "route": r["route"],
            "index": r["index"],
            "mode": r["mode"],
            "run_seed": r["run_seed"],
            "status": r["status"],
            "sim_time_s": r["sim_time_s"],
            "deadline_misses": r["deadline_misses"],
            "local_fallbacks": r["local_fallbacks"],
            "global_replans": r["global_replans"],
            "last_events": r["events"][-5:],
        }
        for r in rows
        if not r["reached"]
    ]


def _document(args, routes, rows, started: float) -> dict:
    return {
        "args": {
            "n": args.n,
            "seed": args.seed,
            "routes": args.routes,
            "modes": args.modes,
            "run_seed": args.run_seed,
            "base": args.base,
            "overrides": args.override,
            "attitudes": args.attitudes,
            "jobs": args.jobs,
        },
        "machine": (
            f"{os.cpu_count()} cores shared with other jobs, Python {platform.python_version()}"
        ),
        "load_average_1min": {"start": args.load_start, "end": os.getloadavg()[0]},
        "elapsed_s": time.perf_counter() - started,
        "routes": [r.to_dict() for r in routes],
        "rows": rows,
        "summary": {m: summarise([r for r in rows if r["mode"] == m]) for m in args.modes},
        "failures": failures(rows),
    }


def _write(doc: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(path)


def print_summary(doc: dict) -> None:
    for mode, s in doc["summary"].items():
        print(f"\n{mode}: {s['reached']}/{s['runs']} reached {s['statuses']}")
        keys = ("wall_s", "setup_s", "global_plan_s", "real_time_factor", "time_to_goal_s", "nees")
        for key in keys:
            st = s[key]
            if st is not None:
                print(
                    f"  {key:<18} median {st['median']:.4g}  p5 {st['p5']:.4g}  "
                    f"p95 {st['p95']:.4g}  [{st['min']:.4g}, {st['max']:.4g}]  n={st['n']}"
                )
        pooled = s["rejected_rate_pooled"]
        print(
            f"  deadline misses {s['deadline_misses']} in {s['runs_with_deadline_misses']} runs, "
            f"local fallbacks {s['local_fallbacks']}/{s['local_plans']} "
            f"{s['fallback_reasons']}, NMPC late {s['nmpc_late']}, rejected "
            f"measurements {'-' if pooled is None else f'{100 * pooled:.1f} %'} pooled, NEES "
            f"inside {s['nees_band'][0]:.2f}..{s['nees_band'][1]:.2f}: "
            f"{100 * s['nees_in_band_fraction']:.0f} %"
        )
    for f in doc["failures"]:
        print(
            f"FAILED {f['route']} {f['mode']} run seed {f['run_seed']}: {f['status']} at "
            f"{f['sim_time_s']:.1f} s; last events {[e['event'] for e in f['last_events']]}"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=30, help="routes drawn")
    parser.add_argument("--seed", type=int, default=0, help="seed of the routes")
    parser.add_argument("--routes", default=None, help="subset to run, e.g. 0-5,9")
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=list(MODES))
    parser.add_argument("--run-seed", type=int, default=0, help="noise / planner seed of each run")
    parser.add_argument("--base", default="iss_jpm_cargo", help="base ISS scenario")
    parser.add_argument("--override", nargs="*", default=[], help="section.key=value on the base")
    parser.add_argument("--attitudes", default="yaw90", choices=("identity", "yaw90", "uniform"))
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes")
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--keep", action="store_true", help=f"also write {RESULT}")
    parser.add_argument("--readme", action="store_true", help="print the README table and exit")
    parser.add_argument("--check", action="store_true", help="README table == stored JSON?")
    args = parser.parse_args()
    if args.readme or args.check:
        table = render(json.loads(RESULT.read_text()))
        if args.readme:
            print(table)
            return 0
        ok = readme_block((ROOT / "README.md").read_text()) == table
        print("README table is up to date" if ok else f"README table differs from {RESULT}")
        return 0 if ok else 1

    import rattle6d
    from rattle6d.world.routes import random_routes

    started = time.perf_counter()
    args.load_start = os.getloadavg()[0]
    base = rattle6d.load_scenario(args.base, overrides=args.override)
    drawn = random_routes(args.n, args.seed, base, attitudes=args.attitudes)
    routes = [drawn[i] for i in parse_indices(args.routes, args.n)]
    print(f"{len(routes)} routes of seed {args.seed} in {time.perf_counter() - started:.1f} s")
    for r in routes:
        print(f"  {r.name:<28} {r.distance_m:5.2f} m  {' -> '.join(r.modules)}")
    jobs = [
        {
            "base": args.base,
            "overrides": args.override,
            "route": r.to_dict(),
            "mode": mode,
            "nominal": MODES[mode],
            "run_seed": args.run_seed,
        }
        for r in routes
        for mode in args.modes
    ]
    rows: list[dict] = []
    print(HEADER, flush=True)

    def done(row: dict) -> None:
        rows.append(row)
        print(_row_text(row), flush=True)
        _write(_document(args, routes, rows, started), args.out)

    if args.jobs <= 1:
        for job in jobs:
            done(run_one(job))
    else:
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(
            args.jobs, mp_context=ctx, max_tasks_per_child=1
        ) as pool:
            for fut in concurrent.futures.as_completed([pool.submit(run_one, j) for j in jobs]):
                done(fut.result())
    order = {(j["route"]["name"], j["mode"]): i for i, j in enumerate(jobs)}
    rows.sort(key=lambda r: order[(r["route"], r["mode"])])
    doc = _document(args, routes, rows, started)
    _write(doc, args.out)
    print_summary(doc)
    if args.keep:
        _write(doc, RESULT)
        print("\n" + render(doc))
    print(f"\nwrote {args.out}" + (f" and {RESULT}" if args.keep else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
