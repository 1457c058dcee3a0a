"""``rattle6d compare``: info-aware against nominal over seeds, the paper's table.

A two-mode campaign (:mod:`rattle6d.campaign`) on a Dask LocalCluster (``--jobs``
workers) or a cluster (``--scheduler``); its rows also go to ``OUT/runs.parquet``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rattle6d.cli.args import add_set_option, nonnegative_int, positive_int, scheduler_address


def add_compare_parser(sub) -> None:
    """Register ``compare``."""
    c = sub.add_parser("compare", help="info-aware vs nominal over several seeds")
    c.add_argument("scenario")
    c.add_argument("--seeds", type=positive_int, default=5)
    c.add_argument("--first-seed", type=nonnegative_int, default=0)
    c.add_argument("--jobs", type=positive_int, default=2, help="local Dask workers")
    c.add_argument("--scheduler", type=scheduler_address, default=None, metavar="tcp://HOST:PORT")
    c.add_argument("--resume", action="store_true", help="keep the runs OUT already holds")
    c.add_argument("--out", type=Path, default=None)
    add_set_option(c)
    c.set_defaults(func=compare_command)


def compare_command(args: argparse.Namespace) -> int:
    """K info-aware and K nominal runs on Dask workers, and the paper-style table.

    Writes ``compare.json`` (``scenario``, ``seeds``, ``table``, ``info_aware``,
    ``nominal``: the runs' summaries in seed order), ``compare.png``, the runs'
    folders ``info-<seed>`` / ``nominal-<seed>`` and ``runs.parquet``.

    Returns:
        0 when every run reached its goal, else 1.
    """
    from rattle6d.campaign import CampaignSpec, Mode, plan_campaign, run_campaign, summary_of
    from rattle6d.campaign.spec import resolve_scenario
    from rattle6d.cli.campaign_progress import CampaignProgress
    from rattle6d.files import output_folder, write_json_atomic
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import plot_comparison

    scenario = load_scenario(args.scenario, args.set)
    out = output_folder(args.out or Path("runs") / f"{scenario.name}-compare")
    seeds = tuple(range(args.first_seed, args.first_seed + args.seeds))
    spec = CampaignSpec(
        name=f"{scenario.name}-compare",
        scenarios=(resolve_scenario(args.scenario),),
        seeds=seeds,
        modes=(Mode.INFO, Mode.NOMINAL),
        overrides=tuple(args.set),
    )
    plan = plan_campaign(
        spec, check=False, log_root=out, log_name=lambda t: f"{t.mode.value}-{t.seed}"
    )
    where = args.scheduler or f"LocalCluster, {args.jobs} workers"
    progress = CampaignProgress("compare", where)
    try:
        outcome = run_campaign(
            plan,
            out,
            scheduler=args.scheduler,
            workers=args.jobs,
            fresh=not args.resume,
            progress=progress,
            on_start=progress.start,
        )
    finally:
        progress.close()
    runs = {mode: [r for r in outcome.rows if r["mode"] == mode.value] for mode in Mode}
    info = [s for r in runs[Mode.INFO] if (s := summary_of(r)) is not None]
    nominal = [s for r in runs[Mode.NOMINAL] if (s := summary_of(r)) is not None]
    broken = [r for r in outcome.rows if summary_of(r) is None]
    table = comparison_table(info, nominal)
    write_json_atomic(
        out / "compare.json",
        {
            "scenario": scenario.name,
            "seeds": list(seeds),
            "table": table,
            "info_aware": info,
            "nominal": nominal,
            "failed_runs": [{k: r[k] for k in ("seed", "mode", "status", "error")} for r in broken],
        },
    )
    if info or nominal:
        plot_comparison(info, nominal, out / "compare.png")
    print_comparison(table)
    print(f"wrote {out}/compare.json, compare.png, runs.parquet")
    failed = [s for s in (*info, *nominal) if not s["reached_goal"]]
    if broken:
        print(f"{len(broken)} of {len(plan.tasks)} runs failed", file=sys.stderr)
    if failed:
        print(f"{len(failed)} of {len(plan.tasks)} runs did not reach the goal", file=sys.stderr)
    return 1 if failed or broken else 0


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
