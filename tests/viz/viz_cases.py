"""Synthetic runs (fixed seed) on a granite and an ISS scenario, shared by the viz tests."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from rattle6d.model.mode import NAMES_6DOF
from rattle6d.scenario import parse_scenario
from rattle6d.viz.run_log import RunLog

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

GRANITE_OBSTACLES = [
    {
        "type": "box",
        "name": "crate",
        "center_m": [0.45, 0.1],
        "size_m": [0.2, 0.1],
        "rpy_rad": [0.0, 0.0, 0.7],
    },
    {"type": "cylinder", "name": "post", "center_m": [-0.5, 0.45], "radius_m": 0.08},
    {"type": "sphere", "name": "ball", "center_m": [0.5, -0.6, 0.0], "radius_m": 0.1},
    {
        "type": "ellipsoid",
        "name": "blob",
        "center_m": [-0.75, -0.05],
        "radii_m": [0.12, 0.05],
        "rpy_rad": [0.0, 0.0, 0.5],
    },
]


def granite_scenario():
    """The shipped granite_payload scenario with one obstacle of each kind and a keep-out."""
    path = SCENARIOS / "granite_payload.toml"
    data = tomllib.loads(path.read_text())
    data["world"]["obstacles"] = GRANITE_OBSTACLES
    data["world"]["keep_out"] = [{"min_m": [0.7, 0.7], "max_m": [1.0, 1.0]}]
    return parse_scenario(data, path)


def iss_scenario():
    """Cargo bag in the JPM: NASA zone files plus three posed obstacles."""
    data = {
        "mode": "iss",
        "name": "iss_viz_test",
        "robot": {"attachments": ["cargo_bag.urdf"], "payload": 0},
        "start": {"position_m": [10.9, -9.65, 4.8]},
        "goal": {"position_m": [10.9, -7.5, 4.9], "tolerance_m": 0.1},
        "world": {
            "zone_files": ["zones/iss_keepin.json", "zones/iss_keepout.json"],
            "obstacles": [
                {
                    "type": "box",
                    "name": "rack",
                    "center_m": [11.3, -8.6, 4.8],
                    "size_m": [0.3, 0.4, 0.5],
                    "rpy_rad": [0.3, 0.2, 0.6],
                },
                {
                    "type": "cylinder",
                    "name": "pipe",
                    "center_m": [10.5, -8.2, 4.8],
                    "radius_m": 0.06,
                    "length_m": 0.8,
                    "rpy_rad": [1.2, 0.0, 0.3],
                },
                {"type": "sphere", "name": "bag", "center_m": [10.6, -9.0, 5.2], "radius_m": 0.12},
            ],
        },
    }
    return parse_scenario(data, SCENARIOS / "iss_viz_test.toml")


def _quat_xyzw(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return np.column_stack([np.outer(np.sin(angle / 2), axis), np.cos(angle / 2)])


def make_log(
    scenario,
    robot,
    *,
    k: int = 301,
    duration_s: float = 60.0,
    seed: int = 0,
    swap_at_s: float | None = None,
    info_aware: bool = True,
) -> RunLog:
    """A plausible run: wiggly path start -> goal, converging estimates, dropouts."""
    rng = np.random.default_rng(seed)
    mode = scenario.mode.name
    t = np.linspace(0.0, duration_s, k)
    s = 3 * (t / duration_s) ** 2 - 2 * (t / duration_s) ** 3
    p0, p1 = np.asarray(scenario.start.position_m), np.asarray(scenario.goal.position_m)
    d = p1 - p0
    lateral = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d[:2])
    wiggle = 0.06 * np.sin(2 * np.pi * t / 15.0) * np.exp(-t / duration_s)
    pos = p0 + np.outer(s, d) + np.outer(wiggle, lateral)
    vel = np.gradient(pos, t, axis=0)
    if mode == "granite":
        yaw = 0.6 * np.sin(2 * np.pi * t / 30.0)
        c, sn = np.cos(yaw), np.sin(yaw)
        v_body = np.column_stack([c * vel[:, 0] + sn * vel[:, 1], -sn * vel[:, 0] + c * vel[:, 1]])
        x_true = np.column_stack([pos[:, :2], yaw, v_body, np.gradient(yaw, t)])
        names = ("m", "cx", "cy", "Izz")
        nu = 3
    else:
        angle = 0.8 * np.sin(2 * np.pi * t / 30.0)
        q = _quat_xyzw(np.array([0.2, 0.3, 1.0]), angle)
        x_true = np.column_stack([pos, q, vel, np.outer(np.gradient(angle, t), [0.2, 0.3, 1])])
        names = ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz")
        nu = 6
    x_meas = x_true + rng.normal(0.0, 2e-3, x_true.shape)
    x_meas[rng.random(k) < 0.1] = np.nan
    cols = [NAMES_6DOF.index(n) for n in names]
    truth = np.tile(robot.parameters.named()[cols], (k, 1))
    if swap_at_s is not None:
        truth[t >= swap_at_s] = robot.robot_parameters.named()[cols]
    prior = np.abs(truth[0]) * 0.2 + np.array([0.02 if n.startswith("c") else 0.0 for n in names])
    decay = np.exp(-t / (0.2 * duration_s))[:, None]
    std = prior * (0.15 + 0.85 * decay)
    est = truth + 0.8 * prior * decay + 0.3 * std * rng.normal(size=truth.shape)
    plan_idx = np.linspace(0, k - 1, 60).round().astype(int)
    global_plan = p0 + np.outer(s[plan_idx], d)
    n_local, horizon = 5, 41
    t0 = np.linspace(0.0, duration_s * 0.8, n_local)
    local = np.stack(
        [
            np.array(
                [np.interp(np.linspace(a, a + 12.0, horizon), t, pos[:, i]) for i in range(3)]
            ).T
            + 0.02 * np.sin(np.linspace(0, 3 * np.pi, horizon))[:, None] * lateral
            for a in t0
        ]
    )
    return RunLog(
        mode=mode,
        scenario_name=scenario.name,
        param_names=names,
        t_s=t,
        x_true=x_true,
        x_meas=x_meas,
        u_cmd=rng.normal(0.0, 0.1, (k, nu)),
        theta_true=truth,
        theta_est=est,
        theta_std=std,
        global_plan_positions=global_plan,
        global_waypoints=global_plan[::6],
        local_plans=local,
        local_plan_t0_s=t0,
        info_aware=info_aware,
        gamma=30.0 * np.exp(-t / 6.0) if info_aware else np.zeros(k),
    )
