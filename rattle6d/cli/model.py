"""``rattle6d model``: the composite body (robot + arm + payload) a scenario builds."""

from __future__ import annotations

import argparse
import json

from rattle6d.cli.args import add_scenario_argument, add_set_option


def model_command(args: argparse.Namespace) -> int:
    """Print the composite body of a scenario's robot (``--json``: one JSON object)."""
    import numpy as np

    from rattle6d.model.robot import load_robot
    from rattle6d.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.set)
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


def add_model_parser(sub) -> None:
    """Register ``model``."""
    p = sub.add_parser("model", help="print the composite body's inertial parameters")
    add_scenario_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_set_option(p)
    p.set_defaults(func=model_command)
