"""The ``rattle6d plan SCENARIO`` subcommand: global plan, summary or JSON, exit code by outcome.

Exit codes: 0 solved, 1 not solved (no path in time, start cut off from the
goal), 2 bad input (scenario error, start or goal refused).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rattle6d.cli.args import add_scenario_argument, add_set_option, positive_float, positive_seed
from rattle6d.exceptions import Rattle6dError

_BAD_INPUT = ("invalid_start", "invalid_goal")


def add_plan_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``plan`` on an ``argparse`` subparsers object (sets ``func``)."""
    p = subparsers.add_parser(
        "plan",
        help="global kinodynamic plan of a scenario",
        description="Plan a scenario's global path (OMPL control planner) and print a summary.",
    )
    add_scenario_argument(p)
    p.add_argument(
        "--seed", type=positive_seed, default=None, help="OMPL seed (default: global_planner.seed)"
    )
    p.add_argument(
        "--planner",
        choices=("rrt", "kpiece", "est"),
        default=None,
        help="OMPL control planner (default: global_planner.planner)",
    )
    p.add_argument(
        "--time-limit",
        type=positive_float,
        default=None,
        metavar="S",
        help="solve budget in seconds (default: global_planner.time_limit_s)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE",
        help="write the full plan (edges and waypoints) as JSON",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_set_option(p)
    p.set_defaults(func=plan_command)
    return p


def plan_summary(plan) -> dict:
    """JSON-ready summary: solved, timings, duration, length, clearance, waypoints."""
    d = plan.to_dict()
    keys = (
        "solved",
        "status",
        "message",
        "planner",
        "seed",
        "solve_time_s",
        "duration_s",
        "path_length_m",
        "min_clearance_m",
        "mass_kg",
        "force_bound_N",
        "waypoint_period_s",
        "waypoint_times_s",
        "waypoints",
    )
    out = {k: d[k] for k in keys}
    if "smoothing" in plan.extras:
        out["smoothing"] = plan.extras["smoothing"]
    return out


def plan_command(args: argparse.Namespace) -> int:
    """Run ``rattle6d plan`` (0 solved, 1 not solved, 2 bad input)."""
    from rattle6d.files import write_json_atomic
    from rattle6d.loop.components import plan_scenario
    from rattle6d.scenario import load_scenario

    try:
        scenario = load_scenario(args.scenario, args.set)
        plan = plan_scenario(
            scenario, seed=args.seed, planner=args.planner, time_limit_s=args.time_limit
        )
        if args.out is not None:
            write_json_atomic(args.out, {"scenario": scenario.name, **plan.to_dict()})
    except Rattle6dError as err:
        print(f"rattle6d plan: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"rattle6d plan: cannot write {args.out}: {err.strerror or err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(plan_summary(plan), allow_nan=False))
    else:
        print(f"scenario        {scenario.name} ({scenario.mode})")
        print(f"planner         {plan.planner}, seed {plan.seed}")
        print(f"solved          {'yes' if plan.solved else 'no'} ({plan.message})")
        print(f"solve time      {plan.solve_time_s:.3f} s")
        if plan.solved:
            print(f"waypoints       {len(plan.waypoints)} (every {plan.waypoint_period_s:g} s)")
            print(f"duration        {plan.duration_s:.1f} s")
            print(f"path length     {plan.path_length_m:.3f} m")
            print(f"min clearance   {plan.min_clearance_m:.3f} m")
            sm = plan.extras.get("smoothing")
            if sm:
                print(
                    f"post-processing {sm['status']}: length {sm['raw_length_m']:.3f} -> "
                    f"{sm['length_m']:.3f} m, duration {sm['raw_duration_s']:.1f} -> "
                    f"{sm['duration_s']:.1f} s (OMPL {plan.extras['ompl_solve_time_s']:.3f} s"
                    f" + {sm['time_s']:.3f} s)"
                )
        if args.out is not None:
            print(f"written         {args.out}")
    if plan.solved:
        return 0
    if plan.status in _BAD_INPUT:
        if not args.json:
            print(f"rattle6d plan: {plan.message}", file=sys.stderr)
        return 2
    return 1
