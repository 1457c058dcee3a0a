"""Campaign throughput on 1 and 2 workers, overhead against direct runs, the solver cache's effect.

    OPENBLAS_NUM_THREADS=1 python tools/bench_campaign.py --seeds 8 --repeats 3

The workload is SCENARIO x seeds x (info, nominal). Each measurement:

* ``direct``: the runs one after the other in this process (``load_scenario`` +
  ``rattle6d.run``), with the solver cache on as a worker has it;
* ``campaign-1`` / ``campaign-2``: the same runs as a campaign on a LocalCluster of
  1 or 2 workers (modules imported in the workers first; the clock runs from the
  first submission to the last row, so cluster start and stop are reported apart);
* ``campaign-1-nocache``: 1 worker, every run building its own solvers.

Repeats alternate the variants so a change of the machine's load hits all of
them; the median and the spread (min..max) are printed and written to JSON with
the load average. Figures: throughput speed-up 2 vs 1 worker, overhead of a
campaign run against a direct run, setup per run with and without the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]


def campaign_plan(scenario: str, seeds: int, overrides: list[str]):
    from rattle6d.campaign import CampaignSpec, Mode, plan_campaign

    spec = CampaignSpec(
        "bench", (scenario,), tuple(range(seeds)), (Mode.INFO, Mode.NOMINAL), tuple(overrides)
    )
    return plan_campaign(spec)


def direct(plan) -> dict:
    """The campaign's runs one after the other in this process (solver cache on)."""
    import rattle6d
    from rattle6d.campaign.worker import warm_up
    from rattle6d.loop.solver_cache import LOCAL_PLANNERS, enable_planner_cache

    warm_up()
    LOCAL_PLANNERS.clear()
    enable_planner_cache()
    t0 = time.perf_counter()
    setup = []
    for task in plan.tasks:
        scenario = rattle6d.load_scenario(task.scenario, task.overrides)
        result = rattle6d.run(scenario, seed=task.seed, nominal=task.mode.nominal)
        setup.append(result.summary["setup_s"])
    wall = time.perf_counter() - t0
    LOCAL_PLANNERS.configure(0)
    LOCAL_PLANNERS.clear()
    return {"wall_s": wall, "runs": len(plan.tasks), "setup_s_mean": statistics.mean(setup)}


def campaign(plan, workers: int, solver_cache: bool = True) -> dict:
    """The runs as a campaign on a fresh LocalCluster of ``workers`` processes."""
    from rattle6d.campaign import run_campaign
    from rattle6d.campaign.worker import warm_up

    marks: dict = {}

    def start(counts, client):
        client.run(warm_up)  # imports in every worker, off the clock
        marks["t0"] = time.perf_counter()

    def row(r, counts):
        marks["t1"] = time.perf_counter()

    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as out:
        outcome = run_campaign(
            plan,
            out,
            workers=workers,
            fresh=True,
            on_start=start,
            progress=row,
            solver_cache=solver_cache,
        )
    total = time.perf_counter() - t_all
    rows = outcome.rows
    wall = marks["t1"] - marks["t0"]
    return {
        "wall_s": wall,
        "cluster_start_stop_s": total - wall,
        "runs": len(rows),
        "failed": outcome.failed,
        "setup_s_mean": statistics.mean(r["setup_s"] for r in rows if r.get("setup_s")),
        "task_s_mean": statistics.mean(r["task_s"] for r in rows),
        "run_wall_s_mean": statistics.mean(r["wall_time_s"] for r in rows if r.get("wall_time_s")),
        "cache_hits": sum(bool(r["solver_cache_hit"]) for r in rows),
        # share of the workers' time spent in runs, and the CPU the runs got in it
        "worker_busy_fraction": sum(r["task_s"] for r in rows) / (workers * wall),
        "worker_cpu_fraction": sum(r["task_cpu_s"] for r in rows) / (workers * wall),
        "cpu_s_per_run": statistics.mean(r["task_cpu_s"] for r in rows),
    }


def stats(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="granite_short")
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--out", default=str(ROOT / "tools" / "out" / "bench_campaign.json"))
    args = parser.parse_args()
    plan = campaign_plan(args.scenario, args.seeds, args.set)
    variants = {
        "direct": lambda: direct(plan),
        "campaign-1": lambda: campaign(plan, 1),
        "campaign-2": lambda: campaign(plan, 2),
        "campaign-1-nocache": lambda: campaign(plan, 1, solver_cache=False),
    }
    results: dict[str, list[dict]] = {k: [] for k in variants}
    for rep in range(args.repeats):
        for name, fn in variants.items():
            load = os.getloadavg()[0]
            r = fn()
            r["load_before"] = load
            results[name].append(r)
            print(
                f"[{rep + 1}/{args.repeats}] {name:>20}: {r['wall_s']:6.1f} s for "
                f"{r['runs']} runs, setup {r['setup_s_mean']:.3f} s/run, load {load:.1f}",
                flush=True,
            )
    walls = {k: [r["wall_s"] for r in v] for k, v in results.items()}
    speedups = [a / b for a, b in zip(walls["campaign-1"], walls["campaign-2"], strict=True)]
    overheads = [
        100 * (c - d) / d for c, d in zip(walls["campaign-1"], walls["direct"], strict=True)
    ]
    in_worker = [
        100 * (r["task_s_mean"] - r["run_wall_s_mean"]) / r["run_wall_s_mean"]
        for r in results["campaign-1"]
    ]
    cache_gain = [
        n / c for n, c in zip(walls["campaign-1-nocache"], walls["campaign-1"], strict=True)
    ]
    campaigns = [k for k in variants if k != "direct"]
    summary = {
        "scenario": args.scenario,
        "overrides": args.set,
        "runs": len(plan.tasks),
        "cpus": os.cpu_count(),
        "wall_s": {k: stats(v) for k, v in walls.items()},
        "runs_per_min": {k: stats([60 * len(plan.tasks) / w for w in v]) for k, v in walls.items()},
        "speedup_2_vs_1_worker": stats(speedups),
        "overhead_campaign_vs_direct_pct": stats(overheads),
        "overhead_in_worker_pct": stats(in_worker),
        "setup_s_per_run": {k: stats([r["setup_s_mean"] for r in v]) for k, v in results.items()},
        "throughput_gain_of_solver_cache": stats(cache_gain),
        "worker_busy_fraction": {
            k: stats([r["worker_busy_fraction"] for r in results[k]]) for k in campaigns
        },
        "worker_cpu_fraction": {
            k: stats([r["worker_cpu_fraction"] for r in results[k]]) for k in campaigns
        },
        "cpu_s_per_run": {k: stats([r["cpu_s_per_run"] for r in results[k]]) for k in campaigns},
        "load_average_1min": stats([r["load_before"] for v in results.values() for r in v]),
        "cluster_start_stop_s": stats(
            [r["cluster_start_stop_s"] for k in variants if k != "direct" for r in results[k]]
        ),
        "raw": results,
    }
    print(f"\n{len(plan.tasks)} runs of {args.scenario}; median (min..max) over {args.repeats}")
    for key in (
        "speedup_2_vs_1_worker",
        "overhead_campaign_vs_direct_pct",
        "overhead_in_worker_pct",
        "throughput_gain_of_solver_cache",
        "cluster_start_stop_s",
    ):
        s = summary[key]
        print(f"  {key:>34}: {s['median']:.3f} ({s['min']:.3f}..{s['max']:.3f})")
    for k, s in summary["setup_s_per_run"].items():
        print(f"  {'setup per run ' + k:>34}: {s['median']:.3f} s ({s['min']:.3f}..{s['max']:.3f})")
    for key in ("worker_busy_fraction", "worker_cpu_fraction", "cpu_s_per_run"):
        for k, s in summary[key].items():
            print(f"  {key + ' ' + k:>34}: {s['median']:.3f} ({s['min']:.3f}..{s['max']:.3f})")
    s = summary["load_average_1min"]
    print(f"  {'load average (1 min)':>34}: {s['median']:.1f} ({s['min']:.1f}..{s['max']:.1f})")
    for k, s in summary["runs_per_min"].items():
        print(f"  {'runs/min ' + k:>34}: {s['median']:.1f} ({s['min']:.1f}..{s['max']:.1f})")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(summary, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
