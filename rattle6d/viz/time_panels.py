"""Time panels of a 6-DOF (ISS) run: altitude z(t) and attitude roll / pitch / yaw (t).

The top view projects an ISS run onto the x-y plane; these panels give the two
things it hides: the height of CM0 and the attitude of the body frame, as
Z-Y-X (yaw-pitch-roll) Euler angles of the world-from-body rotation, unwrapped
over time.
"""

from __future__ import annotations

import numpy as np

from rattle6d.viz.footprint import body_poses
from rattle6d.viz.run_log import RunLog

PATH_COLOR = "tab:blue"
MEASURED_COLOR = "0.55"
GOAL_COLOR = "black"
#: Colours of roll, pitch and yaw.
ANGLE_COLORS = ("tab:red", "tab:green", "tab:blue")
ANGLE_NAMES = ("roll", "pitch", "yaw")


def rpy_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] with ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Args:
        rotation: Rotations, shape (K, 3, 3) or (3, 3).

    Returns:
        Angles, shape (K, 3) (pitch in [-pi/2, pi/2]).
    """
    r = np.asarray(rotation, dtype=float).reshape(-1, 3, 3)
    roll = np.arctan2(r[:, 2, 1], r[:, 2, 2])
    pitch = np.arcsin(np.clip(-r[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[:, 1, 0], r[:, 0, 0])
    return np.column_stack([roll, pitch, yaw])


def attitude_rpy_deg(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    """Times and unwrapped roll / pitch / yaw [deg] of the finite truth samples of an ISS run."""
    valid = log.valid_rows
    t = log.t_s[valid]
    if not len(t):
        return t, np.zeros((0, 3))
    rpy = rpy_from_rotation(body_poses("iss", log.x_true[valid])[:, :3, :3])
    return t, np.degrees(np.unwrap(rpy, axis=0))


def draw_altitude(ax, log: RunLog, scenario) -> None:
    """Height of CM0 over time: truth, measurements, goal height with its tolerance.

    Args:
        ax: Matplotlib axis.
        log: An ISS run.
        scenario: The scenario run (goal).
    """
    valid = log.valid_rows
    meas = np.isfinite(log.x_meas[:, 2])
    ax.plot(
        log.t_s[meas],
        log.x_meas[meas, 2],
        ".",
        color=MEASURED_COLOR,
        ms=2.0,
        label="measured",
        zorder=2,
    )
    ax.plot(
        log.t_s[valid], log.x_true[valid, 2], color=PATH_COLOR, lw=1.6, label="executed", zorder=3
    )
    goal = scenario.goal
    z_goal = goal.position_m[2]
    ax.axhline(z_goal, color=GOAL_COLOR, ls="--", lw=1.0, label="goal", zorder=1)
    ax.axhspan(
        z_goal - goal.tolerance_m,
        z_goal + goal.tolerance_m,
        color="0.88",
        zorder=0,
        label="goal tolerance",
    )
    ax.set_ylabel("z [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)


def draw_attitude(ax, log: RunLog, scenario) -> None:
    """Roll, pitch and yaw of the body frame over time; the goal attitude dotted, if set.

    Args:
        ax: Matplotlib axis.
        log: An ISS run.
        scenario: The scenario run (goal attitude).
    """
    t, rpy = attitude_rpy_deg(log)
    goal_q = scenario.goal.attitude_quat_xyzw
    goal = None
    if goal_q is not None:
        x_goal = np.r_[scenario.goal.position_m, goal_q]
        goal = np.degrees(rpy_from_rotation(body_poses("iss", x_goal)[:, :3, :3])[0])
    for i, (name, color) in enumerate(zip(ANGLE_NAMES, ANGLE_COLORS, strict=True)):
        ax.plot(t, rpy[:, i], color=color, lw=1.4, label=name)
        if goal is not None:
            shift = 360.0 * np.round((rpy[-1, i] - goal[i]) / 360.0) if len(t) else 0.0
            ax.axhline(goal[i] + shift, color=color, ls=":", lw=1.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("attitude [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        borderaxespad=0.0,
        title="Z-Y-X Euler" + (", goal dotted" if goal is not None else ""),
        title_fontsize=8,
    )
