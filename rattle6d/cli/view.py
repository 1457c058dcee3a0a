"""``rattle6d view``: serve a run's replay live in meshcat."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rattle6d.cli.interrupt import Interrupts
from rattle6d.exceptions import ScenarioError


def add_view_parser(sub) -> None:
    """Register ``view``."""
    v = sub.add_parser("view", help="serve a run's replay live in meshcat")
    v.add_argument("run_dir", type=Path)
    v.add_argument("--scenario", default=None, help="scenario name or file (default: the run's)")
    v.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to serve on (default 127.0.0.1: this machine only; 0.0.0.0: every "
        "interface, the replay is then visible to anyone who can reach the machine)",
    )
    v.set_defaults(func=view_command)


def run_scenario(run_dir: Path):
    """The scenario a run folder was made from (its ``summary.json`` records it)."""
    from rattle6d.scenario import load_scenario

    summary_path = run_dir / "summary.json"
    try:
        summary = json.loads(summary_path.read_text())
    except FileNotFoundError:
        raise ScenarioError(
            f"{run_dir}: no summary.json here; give --scenario NAME_OR_FILE"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ScenarioError(f"{summary_path}: not a run summary ({err})") from None
    if not isinstance(summary, dict):
        raise ScenarioError(f"{summary_path}: not a run summary (not a JSON object)")
    file, name = summary.get("scenario_file"), summary.get("scenario")
    overrides = summary.get("overrides") or []
    if isinstance(file, str) and Path(file).is_file():
        return load_scenario(file, overrides)
    if isinstance(name, str) and name:
        return load_scenario(name, overrides)
    raise ScenarioError(f"{summary_path}: names no scenario; give --scenario NAME_OR_FILE")


def view_command(args: argparse.Namespace) -> int:
    """Serve a run folder's replay until Ctrl-C (on 127.0.0.1 unless ``--host``)."""
    from rattle6d.model.robot import load_robot
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import serve_forever, serve_replay

    if not (args.run_dir / "log.npz").is_file():
        raise ScenarioError(
            f"{args.run_dir}: no log.npz here; give a folder written by 'rattle6d run'"
        )
    scenario = run_scenario(args.run_dir) if args.scenario is None else load_scenario(args.scenario)
    server = serve_replay(args.run_dir, scenario, load_robot(scenario.robot), host=args.host)
    print("Ctrl-C to stop")
    serve_forever(server)  # until Ctrl-C, the normal way to stop serving
    Interrupts.handled()
    return 0
