r"""The global plan flown from the robot's own speed: a time scaling of its path.

When a local plan is refused, the loop flies the global plan ahead instead. The
robot is then rarely at the plan's speed (a local plan typically ends at rest at
its waypoint), and tracking the plan's own timing would make the controller catch
up at full force. The segment here keeps the plan's path and replaces its clock
``t`` by a progress ``s(t)`` whose rate ``r = ds/dt`` starts at the robot's speed
along the plan and ramps linearly to 1:

.. math::
    r(t) = \min(1, r_0 + \beta t), \quad p_{ref}(t) = p(s(t)), \quad
    v_{ref}(t) = r(t)\, v(s(t)),

so the reference acceleration ``r' v + r^2 a`` exceeds the plan's own by at most
``beta |v|``. With ``beta = a_ramp / v_top``, ``v_top`` the plan's top speed over
the segment (at most ``v_max``), that is at most ``a_ramp``, and a robot lagging a
slow plan catches up in ``v_top / a_ramp`` rather than ``v_max / a_ramp``. The
positions are the plan's: the path stays the collision-checked one.
"""

from __future__ import annotations

import numpy as np

from rattle6d.planning.global_plan import GlobalPlan


def progress_rate_start(gplan: GlobalPlan, t0_s: float, velocity_world_mps: np.ndarray) -> float:
    """``r_0``: the robot's speed along the plan's velocity at ``t0_s`` over the plan's speed."""
    n = len(velocity_world_mps)
    v_plan = gplan.state_at(t0_s)[n:]
    speed2 = float(v_plan @ v_plan)
    if speed2 < 1e-12:
        return 1.0
    return float(np.clip(np.dot(velocity_world_mps, v_plan) / speed2, 0.0, 1.0))


def retimed_segment(
    gplan: GlobalPlan,
    t0_s: float,
    velocity_world_mps: np.ndarray,
    steps: int,
    dt_s: float,
    ramp_accel_mps2: float,
    max_speed_mps: float,
) -> np.ndarray:
    """States ``[p, v]`` (steps + 1, 2 n) of the plan from ``t0_s``, retimed from the robot.

    Args:
        gplan: A solved global plan.
        t0_s: Plan time the segment starts at (the progress along the plan) [s].
        velocity_world_mps: The robot's velocity now (world frame).
        steps: Number of intervals.
        dt_s: Interval [s].
        ramp_accel_mps2: Bound on the acceleration the ramp adds [m/s^2].
        max_speed_mps: Speed bound of the plan [m/s]; the ramp uses the plan's own
            top speed over the segment when that is lower.

    Returns:
        The states at ``0, dt, ..., steps dt`` from now.
    """
    r0 = progress_rate_start(gplan, t0_s, np.asarray(velocity_world_mps, dtype=float))
    n = len(velocity_world_mps)
    t = dt_s * np.arange(steps + 1)
    # The progress never runs ahead of the clock, so these plan times cover the segment.
    v_ahead = np.array([gplan.state_at(t0_s + s)[n:] for s in t])
    top_mps = max(float(np.max(np.linalg.norm(v_ahead, axis=1))), 1e-3)
    beta = ramp_accel_mps2 / min(max_speed_mps, top_mps)
    t_full = (1.0 - r0) / beta  # when the rate reaches 1
    ramp = np.minimum(t, t_full)
    progress = r0 * ramp + 0.5 * beta * ramp**2 + np.maximum(t - t_full, 0.0)
    rate = np.minimum(1.0, r0 + beta * t)
    pv = np.array([gplan.state_at(t0_s + s) for s in progress])
    pv[:, n:] *= rate[:, None]
    return pv
