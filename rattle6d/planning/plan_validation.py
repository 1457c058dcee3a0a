"""Re-validation of a global plan against the planner's own limits and world."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from rattle6d.collision.edge import is_motion_free
from rattle6d.collision.world import position_is_free_exact
from rattle6d.planning.global_plan import GlobalPlan, PlanStatus, propagate, resample
from rattle6d.world.endpoints import Goal

if TYPE_CHECKING:
    from rattle6d.planning.kinorrt import KinoPlanner


def validate_plan(planner: KinoPlanner, plan: GlobalPlan, goal: Goal) -> GlobalPlan:
    """Check a plan node by node and edge by edge, resample waypoints, measure it.

    Returns:
        The plan with waypoints, length and clearance, or with status
        ``INVALID_PLAN`` and the first violation.
    """
    d, b = planner.dim, planner.bounds
    states, controls, durations = plan.states, plan.controls_N, plan.durations_s

    def fail(msg: str) -> GlobalPlan:
        return replace(plan, status=PlanStatus.INVALID_PLAN, message=msg)

    for k in range(len(durations)):
        if np.any(np.abs(controls[k]) > b.force_bound_N * (1 + 1e-9)):
            return fail(f"edge {k}: force {controls[k].tolist()} beyond the bound")
        end = propagate(states[k], controls[k], b.mass_kg, durations[k])
        if not np.allclose(end, states[k + 1], atol=1e-7):
            return fail(f"edge {k}: node {k + 1} does not follow the dynamics")
    for k, st in enumerate(states):
        if np.linalg.norm(st[d:]) > b.max_speed_mps + 1e-9:
            return fail(f"node {k}: speed beyond the limit")
    times = plan.node_times_s
    for k in range(len(durations)):

        def at(t: float, k: int = k) -> tuple[tuple[float, float, float], float]:
            x = propagate(states[k], controls[k], b.mass_kg, t)
            return planner._xyz(x[:d]), float(np.linalg.norm(x[d:]))

        if not is_motion_free(
            planner.collision,
            at,
            float(durations[k]),
            planner.step_s * (1 + 1e-9),
            planner.accel_norm_mps2,
        ):
            return fail(f"edge {k} (t = {times[k]:.1f} s) is not collision-free")
    goal_err = float(np.linalg.norm(states[-1][:d] - np.asarray(goal.position_m[:d])))
    if (
        goal_err >= goal.tolerance_m
        or np.linalg.norm(states[-1][d:]) >= planner.settings.goal_velocity_tolerance_mps
    ):
        return fail("the last state is not in the goal region")
    wp_times, wps = resample(plan, planner.settings.waypoint_period_s)
    for t, st in zip(wp_times, wps, strict=True):
        if np.linalg.norm(st[d:]) > b.max_speed_mps + 1e-9 or not position_is_free_exact(
            planner.collision, planner._xyz(st[:d])
        ):
            return fail(f"waypoint at t = {t:.1f} s is not valid")
    # Dense samples (one per step_m of travel) for length and clearance.
    n = max(2, math.ceil(plan.duration_s / planner.step_s) + 1)
    ts = np.linspace(0.0, plan.duration_s, n)
    pts = np.array([plan.state_at(t)[:d] for t in ts])
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    clearance = min(planner.bare.distance_m(*planner._xyz(p)) for p in pts)
    return replace(
        plan,
        waypoint_times_s=wp_times,
        waypoints=wps,
        path_length_m=length,
        min_clearance_m=float(clearance),
    )
