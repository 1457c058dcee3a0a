"""The OMPL control setup of one kinodynamic solve (double integrator, Python callbacks)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ompl import base as ob
from ompl import control as oc
from ompl import util as ou

from rattle6d.planning.guide import CorridorSampler, Guide, rrt_goal_bias
from rattle6d.world.endpoints import Goal

if TYPE_CHECKING:
    from rattle6d.planning.kinorrt import KinoPlanner

#: OMPL control planners by name.
PLANNERS = {"rrt": oc.RRT, "kpiece": oc.KPIECE1, "est": oc.EST}


def build_simple_setup(
    planner: KinoPlanner,
    p0,
    v0,
    g0,
    goal: Goal,
    name: str,
    seed: int,
    guide: Guide | None = None,
):
    """OMPL ``SimpleSetup`` of one solve: spaces, validity, propagation, goal, planner.

    With a found ``guide`` (RRT only), a share ``guide_bias`` of the RRT's
    extension targets is drawn along its corridor (:mod:`rattle6d.planning.guide`).

    Returns:
        ``(setup, state space, [validity-check counter])``.
    """
    d, s, b = planner.dim, planner.settings, planner.bounds
    w = s.velocity_weight_s
    iw = 1.0 / w
    inv_m = 1.0 / b.mass_kg
    vmax2 = b.max_speed_mps**2
    world = planner.collision
    world.clear_cache()
    world.distance_queries = 0
    z0 = planner.z_plane_m
    counters = [0]
    is_free = world.is_free
    # Sweep margin r(v) = h/2 (v + a h) = c0 + c1 v (rattle6d.collision.edge).
    c1 = 0.5 * planner.step_s
    c0 = 0.5 * planner.accel_norm_mps2 * planner.step_s**2

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed)
    ou.setLogLevel(level)

    space = ob.RealVectorStateSpace(2 * d)
    sb = ob.RealVectorBounds(2 * d)
    lo = list(planner.region.min_m[:d]) + [-b.max_speed_mps * w] * d
    hi = list(planner.region.max_m[:d]) + [b.max_speed_mps * w] * d
    sb.low = lo
    sb.high = hi
    space.setBounds(sb)
    cspace = oc.RealVectorControlSpace(space, d)
    cb = ob.RealVectorBounds(d)
    cb.setLow(-b.force_bound_N)
    cb.setHigh(b.force_bound_N)
    cspace.setBounds(cb)
    ss = oc.SimpleSetup(cspace)

    if d == 2:

        def valid(st) -> bool:
            counters[0] += 1
            vx = st[2] * iw
            vy = st[3] * iw
            v2 = vx * vx + vy * vy
            if v2 > vmax2:
                return False
            return is_free(st[0], st[1], z0, c0 + c1 * math.sqrt(v2))

        def prop(st, c, t, r) -> None:
            ax = c[0] * inv_m
            ay = c[1] * inv_m
            vx = st[2] * iw
            vy = st[3] * iw
            h = 0.5 * t * t
            r[0] = st[0] + vx * t + ax * h
            r[1] = st[1] + vy * t + ay * h
            r[2] = (vx + ax * t) * w
            r[3] = (vy + ay * t) * w
    else:

        def valid(st) -> bool:
            counters[0] += 1
            vx = st[3] * iw
            vy = st[4] * iw
            vz = st[5] * iw
            v2 = vx * vx + vy * vy + vz * vz
            if v2 > vmax2:
                return False
            return is_free(st[0], st[1], st[2], c0 + c1 * math.sqrt(v2))

        def prop(st, c, t, r) -> None:
            ax = c[0] * inv_m
            ay = c[1] * inv_m
            az = c[2] * inv_m
            vx = st[3] * iw
            vy = st[4] * iw
            vz = st[5] * iw
            h = 0.5 * t * t
            r[0] = st[0] + vx * t + ax * h
            r[1] = st[1] + vy * t + ay * h
            r[2] = st[2] + vz * t + az * h
            r[3] = (vx + ax * t) * w
            r[4] = (vy + ay * t) * w
            r[5] = (vz + az * t) * w

    ss.setStateValidityChecker(valid)
    ss.setStatePropagator(prop)
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(planner.step_s)
    lo_steps = max(1, math.ceil(s.control_duration_s[0] / planner.step_s - 1e-9))
    hi_steps = max(lo_steps, math.floor(s.control_duration_s[1] / planner.step_s + 1e-9))
    si.setMinMaxControlDuration(lo_steps, hi_steps)

    start = space.allocState()
    for i in range(d):
        start[i] = p0[i]
        start[d + i] = v0[i] * w
    ss.setStartState(start)
    guided = name == "rrt" and guide is not None and guide.found
    bias, share = rrt_goal_bias(s.guide_bias, guided)
    sampler = CorridorSampler(guide if guided else None, g0, share, w, b.max_speed_mps, c1, seed)
    goal_region = _GoalRegion(
        si, d, g0, goal.tolerance_m, s.goal_velocity_tolerance_mps, w, sampler
    )
    ss.setGoal(goal_region)
    if name != "rrt":
        cells = [0.05 if d == 2 else 0.1] * d
        space.registerDefaultProjection(
            ob.RealVectorOrthogonalProjectionEvaluator(space, cells, list(range(d)))
        )
    algorithm = PLANNERS[name](si)
    if name == "rrt":
        algorithm.setGoalBias(bias)
    ss.setPlanner(algorithm)
    # Keep Python objects alive as long as the setup.
    ss._rattle_refs = (valid, prop, goal_region, start, space, cspace)  # type: ignore[attr-defined]
    return ss, space, counters


class _GoalRegion(ob.GoalSampleableRegion):
    """Goal: ``|p - g| < tol`` and ``|v| < tol_v`` (distance scaled to position units).

    Its samples (the RRT's goal-biased targets) come from a
    :class:`~rattle6d.planning.guide.CorridorSampler`: the goal centre at rest,
    or a corridor state.
    """

    def __init__(
        self,
        si,
        dim: int,
        goal_m: Sequence[float],
        tol_m: float,
        tol_v_mps: float,
        velocity_weight_s: float,
        sampler: CorridorSampler,
    ) -> None:
        super().__init__(si)
        self.sampler = sampler
        self.dim = dim
        self.g = list(goal_m)
        self.scale = tol_m / tol_v_mps / velocity_weight_s
        self.setThreshold(tol_m)

    def distanceGoal(self, st) -> float:
        d = self.dim
        dp = math.sqrt(sum((st[i] - self.g[i]) ** 2 for i in range(d)))
        dv = math.sqrt(sum(st[d + i] ** 2 for i in range(d))) * self.scale
        return max(dp, dv)

    def sampleGoal(self, st) -> None:
        self.sampler.sample(st)

    def maxSampleCount(self) -> int:
        return 1 << 30
