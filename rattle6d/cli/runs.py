"""``rattle6d scenarios``, ``plot`` and ``export``: the catalogue and saved runs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rattle6d.exceptions import ScenarioError


def add_runs_parsers(sub) -> None:
    """Register ``scenarios``, ``plot`` and ``export``."""
    s = sub.add_parser("scenarios", help="list the shipped scenarios")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=scenarios_command)
    p = sub.add_parser("plot", help="re-plot a saved run (estimates and trajectory)")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--format", choices=("pdf", "svg", "png"), default="pdf")
    p.add_argument("--out", type=Path, default=None, help="folder (default: the run folder)")
    p.set_defaults(func=plot_command)
    e = sub.add_parser("export", help="write a saved run's time series as a table")
    e.add_argument("run_dir", type=Path)
    e.add_argument("--format", choices=("csv", "parquet"), default="csv")
    e.add_argument("--out", type=Path, default=None, help="file (default: RUN_DIR/run.<fmt>)")
    e.set_defaults(func=export_command)


def scenarios_command(args: argparse.Namespace) -> int:
    """List the shipped scenarios with their one-line descriptions."""
    from rattle6d.resources import shipped_scenarios

    items = shipped_scenarios()
    if args.json:
        print(json.dumps(dict(items)))
        return 0
    width = max(len(name) for name, _ in items)
    for name, description in items:
        print(f"{name:<{width}}  {description}")
    return 0


def _log(run_dir: Path):
    from rattle6d.viz import RunLog

    path = run_dir / "log.npz"
    if not path.is_file():
        raise ScenarioError(f"{run_dir}: no log.npz here; give a folder written by 'rattle6d run'")
    return RunLog.load_npz(path)


def plot_command(args: argparse.Namespace) -> int:
    """Write estimates.<fmt> and trajectory.<fmt> of a saved run."""
    from rattle6d.cli.view import run_scenario
    from rattle6d.model.robot import load_robot
    from rattle6d.viz import plot_estimates, plot_trajectory

    log = _log(args.run_dir)
    scenario = run_scenario(args.run_dir)
    out = args.out or args.run_dir
    a = plot_estimates(log, out / f"estimates.{args.format}")
    b = plot_trajectory(
        log, scenario, load_robot(scenario.robot), out / f"trajectory.{args.format}"
    )
    print(f"wrote {a} and {b}")
    return 0


def export_command(args: argparse.Namespace) -> int:
    """Write the run's time series (units in the column names) as CSV or Parquet."""
    from rattle6d.viz.table import write_table

    log = _log(args.run_dir)
    path = write_table(log, args.out or args.run_dir / f"run.{args.format}", args.format)
    print(f"wrote {path}")
    return 0
