"""The ``rattle6d`` command: ``model``, ``plan``, ``run``, ``compare``, ``view``.

Every subcommand prints one clear line on bad input (exit code 2), never a
traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from rattle6d.exceptions import Rattle6dError
from rattle6d.loop.run_cli import add_run_parsers
from rattle6d.planning.plan_cli import add_plan_parser


def _model_command(args: argparse.Namespace) -> int:
    from rattle6d.model.robot import load_robot
    from rattle6d.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    robot = load_robot(scenario.robot)
    body = robot.parameters
    if args.json:
        print(json.dumps(model_summary(robot)))
        return 0
    np.set_printoptions(precision=6, suppress=True)
    print(
        f"scenario        {scenario.name} ({scenario.mode.name}, "
        f"{'3-DOF planar' if robot.mode.planar else '6-DOF free-flyer'} root)"
    )
    print(
        f"composite body  robot {robot.robot_parameters.mass_kg:.4f} kg"
        + (
            f" + payload {robot.payload_parameters.mass_kg:.4f} kg"
            if robot.payload_parameters is not None
            else ""
        )
    )
    print(f"mass            {body.mass_kg:.6f} kg")
    print(f"CoM from CM0    {body.com_body_m} m (body frame)")
    print("inertia at CoM  [kg m^2]")
    for row in body.inertia_com_kgm2:
        print(f"                {row}")
    print(f"pi (Pinocchio)  {body.dynamic_parameters()}")
    print("                [m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] about CM0")
    return 0


def model_summary(robot) -> dict:
    """JSON-ready composite-body parameters of a robot."""
    body = robot.parameters
    return {
        "mode": robot.mode.name,
        "mass": body.mass_kg,
        "com": [float(c) for c in body.com_body_m],
        "inertia_com": [[float(v) for v in row] for row in body.inertia_com_kgm2],
        "dynamic_parameters": [float(v) for v in body.dynamic_parameters()],
        "named": body.as_dict(),
    }


def _add_model_parser(sub) -> None:
    p = sub.add_parser("model", help="print the composite body's inertial parameters")
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_model_command)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rattle6d`` command."""
    parser = argparse.ArgumentParser(
        prog="rattle6d",
        description="RATTLE information-aware motion planning for Astrobee (ISS and granite).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    add_run_parsers(sub)
    add_plan_parser(sub)
    _add_model_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rattle6d`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except Rattle6dError as err:
        print(f"rattle6d {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rattle6d {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
