"""``rattle6d run``: RATTLE end to end on one scenario, summary and output folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from rattle6d.cli.args import add_scenario_argument, add_set_option, nonnegative_int
from rattle6d.cli.interrupt import Interrupts


def add_run_parser(sub) -> None:
    """Register ``run``."""
    p = sub.add_parser("run", help="run RATTLE end to end on a scenario")
    add_scenario_argument(p)
    p.add_argument("--seed", type=nonnegative_int, default=0)
    p.add_argument("--nominal", action="store_true", help="gamma = 0 everywhere (baseline)")
    p.add_argument("--out", type=Path, default=None, help="output folder (runs/<name>-<seed>)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    add_set_option(p)
    p.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    """Run, print a summary table, write the output folder; 0 when the goal is reached."""
    from rattle6d.files import output_folder
    from rattle6d.loop import run
    from rattle6d.loop.result import default_out_dir
    from rattle6d.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    out = output_folder(args.out or default_out_dir(scenario, args.seed, args.nominal))
    with Interrupts() as interrupts:
        from rattle6d.cli.progress import RunProgress

        bar = None if args.quiet else RunProgress(check=interrupts.check)
        if bar is not None:
            bar.setup(f"{scenario.name}: models, solvers, first global plan")
        result = run(scenario, seed=args.seed, nominal=args.nominal, progress=bar)
        if bar is not None:
            bar.close(result.reached_goal)
        interrupts.check()
        result.write(out)
    print_summary(result.summary)
    print(f"wrote {out}/ (summary.json, log.npz, estimates.png, trajectory.png, scene.html)")
    return 0 if result.reached_goal else 1


def print_summary(s: dict) -> None:
    """A short table of a run's summary."""
    rows = [
        ("status", s["status"]),
        ("time to goal [s]", _fmt(s["time_to_goal_s"])),
        ("fuel [N s]", _fmt(s["fuel_Ns"])),
        ("info-aware", s["info_aware"]),
        ("min clearance [m]", _fmt(s["min_clearance_m"])),
        (
            "real-time factor",
            f"{_fmt(s['real_time_factor'])} (loop), "
            f"{_fmt(s['real_time_factor_with_setup'])} (with "
            f"{_fmt(s['setup_s'])} s setup)",
        ),
        ("NMPC median / p95 [ms]", f"{_fmt(s['nmpc_ms']['median'])} / {_fmt(s['nmpc_ms']['p95'])}"),
        ("local plan median [ms]", _fmt(s["local_plan_ms"]["median"])),
        ("fallbacks", ", ".join(f"{k} {v}" for k, v in s["fallbacks"].items())),
    ]
    for name in s["theta_est"]:
        rows.append(
            (
                f"{name}  est / std / true",
                f"{_fmt(s['theta_est'][name])} / "
                f"{_fmt(s['theta_std'][name])} / {_fmt(s['theta_true'].get(name))}",
            )
        )
    width = max(len(r[0]) for r in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
