"""Exact check of a local plan at its planned attitudes, with the global planner's margin.

The global planner checks one translational volume: with the ``fixed``
attitude policy the world-aligned box of the robot's parts at the *start*
attitude, grown by ``inflation_margin_m``. The information-aware local planner
rotates the robot away from that attitude (tens of degrees on the shipped
scenarios), which moves parts outside that box by more than the margin. This
check therefore takes the local plan's own attitudes: every planned state and
the motion between consecutive states must keep the exact parts free by the
same ``inflation_margin_m``, sampled at the planner's resolution
(:func:`~rattle6d.collision.pose_sweep.poses_are_free`). At the start attitude
it accepts what the planner's volume accepts (the box holds the parts).
"""

from __future__ import annotations

import numpy as np

from rattle6d.collision.pose_sweep import poses_are_free
from rattle6d.dynamics.state import rotation_world_body
from rattle6d.planning.kinorrt import KinoPlanner


def local_plan_is_free(planner: KinoPlanner, states: np.ndarray) -> bool:
    """Whether a local plan's states (full layout of the mode) are free by the planner's margin.

    Args:
        planner: The global planner (world, robot parts, margin, resolution).
        states: Planned states, shape ``(N + 1, nx)``: ``[x, y, yaw, ...]`` on the
            granite table, ``[p, q_xyzw, ...]`` on the ISS.

    Returns:
        Whether every state and the motion between consecutive states is free.
    """
    x = np.asarray(states, dtype=float)
    if planner.dim == 2:
        positions = np.column_stack([x[:, :2], np.full(len(x), planner.z_plane_m)])
    else:
        positions = x[:, :3]
    rotations = np.array([rotation_world_body(planner.mode, s) for s in x])  # type: ignore[arg-type]
    return poses_are_free(
        planner.collision, positions, rotations, planner.settings.inflation_margin_m, planner.step_m
    )
