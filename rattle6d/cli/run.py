"""``rattle6d run``: RATTLE end to end on one scenario, summary and output folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rattle6d.cli.args import nonnegative_int


def add_run_parser(sub) -> None:
    """Register ``run``."""
    p = sub.add_parser("run", help="run RATTLE end to end on a scenario")
    p.add_argument("scenario")
    p.add_argument("--seed", type=nonnegative_int, default=0)
    p.add_argument("--nominal", action="store_true", help="gamma = 0 everywhere (baseline)")
    p.add_argument("--out", type=Path, default=None, help="output folder (runs/<name>-<seed>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run_command)


class _ProgressBar:
    def __init__(self, total_s: float, stream=sys.stderr) -> None:
        self.total_s, self.stream, self._last = total_s, stream, -1.0

    def __call__(self, t_s: float, phase: str, estimate) -> None:
        if t_s - self._last < 1.0:
            return
        self._last = t_s
        frac = min(1.0, t_s / self.total_s)
        bar = "#" * int(30 * frac)
        est = " ".join(f"{k}={v[0]:.4g}" for k, v in estimate.as_dict().items())
        self.stream.write(f"\r[{bar:<30}] t={t_s:6.1f}s {phase:<5} {est}   ")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")


def run_command(args: argparse.Namespace) -> int:
    """Run, print a summary table, write the output folder; 0 when the goal is reached."""
    from rattle6d.loop import run
    from rattle6d.loop.result import default_out_dir
    from rattle6d.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    bar = None if args.quiet else _ProgressBar(scenario.run.time_limit_s)
    result = run(scenario, seed=args.seed, nominal=args.nominal, progress=bar)
    if bar is not None:
        bar.close()
    out = args.out or default_out_dir(scenario, args.seed, args.nominal)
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
