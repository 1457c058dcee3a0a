"""``rattle6d compare``: info-aware against nominal over seeds, the paper's table."""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from rattle6d.cli.args import add_set_option, nonnegative_int, positive_int


def add_compare_parser(sub) -> None:
    """Register ``compare``."""
    c = sub.add_parser("compare", help="info-aware vs nominal over several seeds")
    c.add_argument("scenario")
    c.add_argument("--seeds", type=positive_int, default=5)
    c.add_argument("--first-seed", type=nonnegative_int, default=0)
    c.add_argument("--jobs", type=positive_int, default=2)
    c.add_argument("--out", type=Path, default=None)
    add_set_option(c)
    c.set_defaults(func=compare_command)


def _one_run(job: tuple[str, tuple[str, ...], int, bool, str]) -> dict:
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from rattle6d.loop import run
    from rattle6d.scenario import load_scenario

    path, overrides, seed, nominal, out = job
    result = run(load_scenario(path, overrides), seed=seed, nominal=nominal)
    result.write(out, figures=False)
    return result.summary


def compare_command(args: argparse.Namespace) -> int:
    """K info-aware and K nominal runs in parallel processes, and the paper-style table.

    Returns:
        0 when every run reached its goal, else 1.
    """
    from tqdm import tqdm

    from rattle6d.files import output_folder, write_json_atomic
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import plot_comparison

    scenario = load_scenario(args.scenario, args.set)
    out = output_folder(args.out or Path("runs") / f"{scenario.name}-compare")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [
        (
            str(scenario.source),
            tuple(args.set),
            s,
            nominal,
            str(out / f"{'nominal' if nominal else 'info'}-{s}"),
        )
        for s in seeds
        for nominal in (False, True)
    ]
    summaries: list = [None] * len(jobs)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(_one_run, job): i for i, job in enumerate(jobs)}
        done = tqdm(total=len(jobs), unit="run", desc="compare", file=sys.stderr, disable=None)
        for future in as_completed(futures):
            summaries[futures[future]] = future.result()
            done.update()
        done.close()
    info = [s for s, j in zip(summaries, jobs, strict=True) if not j[3]]
    nominal = [s for s, j in zip(summaries, jobs, strict=True) if j[3]]
    table = comparison_table(info, nominal)
    write_json_atomic(
        out / "compare.json",
        {
            "scenario": scenario.name,
            "seeds": list(seeds),
            "table": table,
            "info_aware": info,
            "nominal": nominal,
        },
    )
    plot_comparison(info, nominal, out / "compare.png")
    print_comparison(table)
    print(f"wrote {out}/compare.json, compare.png")
    failed = [r for r in (*info, *nominal) if not r["reached_goal"]]
    if failed:
        print(f"{len(failed)} of {len(jobs)} runs did not reach the goal", file=sys.stderr)
    return 1 if failed else 0


def comparison_table(info: list[dict], nominal: list[dict]) -> dict:
    """% change of info-aware vs nominal (paper Table "hardware"): variance, error, time, fuel.

    The numbers are those of the comparison figure
    (:func:`rattle6d.viz.comparison.comparison_panels`): means over the runs that
    have a value, then ``100 (info - nominal) / nominal``.
    """
    from rattle6d.viz.comparison import comparison_panels, mean_of_finite

    panels = comparison_panels(info, nominal) if (info or nominal) else {}
    names = list(info[0]["theta_std"]) if info else []
    table: dict = {"parameters": {}}
    for n in names:
        err = panels[f"error/{n}"]
        table["parameters"][n] = {
            "variance_change_pct": panels[f"variance/{n}"]["change_pct"],
            "error_info": mean_of_finite(err["info"]),
            "error_nominal": mean_of_finite(err["nominal"]),
            "error_change_pct": err["change_pct"],
        }
    for key in ("time_to_goal_s", "fuel_Ns"):
        p = panels.get(key)
        table[key] = {
            "info": mean_of_finite(p["info"]) if p else float("nan"),
            "nominal": mean_of_finite(p["nominal"]) if p else float("nan"),
            "change_pct": p["change_pct"] if p else float("nan"),
        }
    table["reached"] = {
        "info": sum(r["reached_goal"] for r in info),
        "nominal": sum(r["reached_goal"] for r in nominal),
        "runs": len(info),
    }
    return table


def print_comparison(table: dict) -> None:
    """Print the comparison table."""
    print(f"{'parameter':<10} {'var change %':>13} {'err info':>11} {'err nominal':>12}")
    for n, row in table["parameters"].items():
        print(
            f"{n:<10} {row['variance_change_pct']:>13.1f} {row['error_info']:>11.4g} "
            f"{row['error_nominal']:>12.4g}"
        )
    for key in ("time_to_goal_s", "fuel_Ns"):
        r = table[key]
        print(
            f"{key:<14} info {r['info']:.4g}  nominal {r['nominal']:.4g}  "
            f"change {r['change_pct']:+.1f} %"
        )
    r = table["reached"]
    print(f"goal reached: info {r['info']}/{r['runs']}, nominal {r['nominal']}/{r['runs']}")
