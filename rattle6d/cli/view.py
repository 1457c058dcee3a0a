"""``rattle6d view``: serve a run's replay live in meshcat."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rattle6d.exceptions import ScenarioError


def add_view_parser(sub) -> None:
    """Register ``view``."""
    v = sub.add_parser("view", help="serve a run's replay live in meshcat")
    v.add_argument("run_dir", type=Path)
    v.add_argument("--scenario", default=None, help="scenario file (default: from summary)")
    v.set_defaults(func=view_command)


def view_command(args: argparse.Namespace) -> int:
    """Serve a run folder's replay on localhost until Ctrl-C."""
    from rattle6d.model.robot import load_robot
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import serve_forever, serve_replay

    summary_path = args.run_dir / "summary.json"
    if not (args.run_dir / "log.npz").is_file():
        raise ScenarioError(
            f"{args.run_dir}: no log.npz here; give a folder written by 'rattle6d run'"
        )
    scenario_path = args.scenario
    if scenario_path is None:
        summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
        scenario_path = summary.get("scenario_file") or Path("scenarios") / (
            f"{summary.get('scenario', '')}.toml"
        )
    scenario = load_scenario(scenario_path)
    server = serve_replay(args.run_dir, scenario, load_robot(scenario.robot))
    print("Ctrl-C to stop")
    serve_forever(server)
    return 0
