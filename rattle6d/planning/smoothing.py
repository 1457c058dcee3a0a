"""Post-processing of a solved global plan: shortcut, then re-time, inside the planning time limit.

The kinodynamic RRT holds random forces for seconds, so its plans wander (about
1.5 times the shortest path in 30 % clutter) and crawl. Two stages fix both;
each keeps a chain of constant-force edges inside the planner's world-axis
force bound and speed-norm limit, checked by the planner's edge check and
sweep margin, so the result is a :class:`~rattle6d.planning.global_plan.GlobalPlan`
like the raw one:

1. :func:`~rattle6d.planning.shortcut.shortcut_polyline`: rest-to-rest steers
   (straight segments) join points of the raw path, farthest first; a second
   pass joins points of that polyline. The robot would stop at every corner.
2. :func:`~rattle6d.planning.time_shortcut.shortcut_times`: the time
   re-parametrisation - stretches between two states of the trajectory are
   replaced by the time-optimal steer between those states (positions and
   velocities) when it is faster, so the robot flies through the corners at
   the speeds the force box and the speed limit allow.

Nothing here reads the clock except to stop at the planning deadline (the
OMPL solve and the post-processing share ``time_limit_s``): below it the result
depends on the seed only. When the deadline stops a stage the report says
``time_limit``; the planner keeps the best complete plan it has (the raw one
if the shortcut had not finished).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import TYPE_CHECKING, Any

import numpy as np

from rattle6d.planning.edge_checker import EdgeChecker
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.planning.shortcut import (
    Chain,
    dense_positions,
    path_points,
    polyline_points,
    shortcut_polyline,
)
from rattle6d.planning.steer import duration_lower_bound_s, steer
from rattle6d.planning.time_shortcut import Edges, shortcut_times

if TYPE_CHECKING:
    from rattle6d.planning.kinorrt import KinoPlanner


class SmoothingStatus(StrEnum):
    """Outcome of the post-processing of a plan."""

    SMOOTHED = "smoothed"
    #: Stopped by the planning time limit (the result then depends on wall time).
    TIME_LIMIT = "time_limit"
    #: No collision-free shortcut polyline was found: the raw plan is kept.
    NO_SHORTCUT = "no_shortcut"
    #: The post-processed plan failed the planner's re-validation: the raw plan is kept.
    REJECTED = "rejected"


@dataclass(frozen=True)
class SmoothingReport:
    """What the post-processing did.

    Attributes:
        status: Outcome.
        time_s: Wall time of the post-processing [s].
        raw_length_m: Path length of the OMPL plan [m].
        raw_duration_s: Duration of the OMPL plan [s].
        length_m: Path length of the returned plan [m].
        duration_s: Duration of the returned plan [s].
        shortcut_duration_s: Duration of the stop-at-every-corner polyline [s] (nan if none).
        vertices: Vertices of the polyline (start and goal included).
        steers_checked: Steers collision-checked.
        time_shortcuts: Time shortcuts accepted.
        message: Why the post-processed plan was rejected (empty otherwise).
    """

    status: SmoothingStatus
    time_s: float
    raw_length_m: float
    raw_duration_s: float
    length_m: float
    duration_s: float
    shortcut_duration_s: float = math.nan
    vertices: int = 0
    steers_checked: int = 0
    time_shortcuts: int = 0
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""

        def finite(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "status": self.status.value,
            "time_s": self.time_s,
            "raw_length_m": finite(self.raw_length_m),
            "raw_duration_s": finite(self.raw_duration_s),
            "length_m": finite(self.length_m),
            "duration_s": finite(self.duration_s),
            "shortcut_duration_s": finite(self.shortcut_duration_s),
            "vertices": self.vertices,
            "steers_checked": self.steers_checked,
            "time_shortcuts": self.time_shortcuts,
            "message": self.message,
        }


def sampled_length_m(plan: GlobalPlan, period_s: float) -> float:
    """Length of a plan's path from samples at most ``period_s`` apart [m] (as the planner does)."""
    p = dense_positions(plan, period_s)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def chain_plan(plan: GlobalPlan, chain: Chain) -> GlobalPlan:
    """The plan with its edges replaced by the chain's (nodes: each steer's, vertices exact)."""
    states = [chain.vertices[0]]
    forces, durations = [], []
    for steer_k, end in zip(chain.steers, chain.vertices[1:], strict=True):
        states.extend(steer_k.states[1:-1])
        states.append(end)
        forces.extend(steer_k.forces_N)
        durations.extend(steer_k.durations_s)
    return replace(
        plan, states=np.array(states), controls_N=np.array(forces), durations_s=np.array(durations)
    )


def smooth_plan(
    plan: GlobalPlan, goal_m: Sequence[float], planner: KinoPlanner, deadline_s: float
) -> tuple[GlobalPlan | None, SmoothingReport]:
    """Shortcut and re-time a solved plan (see the module docstring).

    Args:
        plan: Solved raw plan (its edges satisfy the dynamics and bounds).
        goal_m: Goal centre (the last vertex).
        planner: The planner (world, bounds, check period, settings).
        deadline_s: ``time.perf_counter()`` value at which to stop.

    Returns:
        The post-processed plan (``None`` when there is none) and the report.
    """
    t0 = time.perf_counter()
    s, b = planner.settings, planner.bounds
    period = planner.step_s * (1 + 1e-9)
    checker = EdgeChecker(
        planner.collision,
        planner.dim,
        planner.z_plane_m,
        b.mass_kg,
        period,
        planner.accel_norm_mps2,
    )
    hit = [False]

    def expired() -> bool:
        if time.perf_counter() > deadline_s:
            hit[0] = True
        return hit[0]

    def steer_fn(x0: np.ndarray, x1: np.ndarray):
        return steer(x0, x1, b.accel_bound_mps2, b.max_speed_mps, b.mass_kg)

    raw_length = sampled_length_m(plan, planner.step_s)
    raw = dict(raw_length_m=raw_length, raw_duration_s=plan.duration_s)

    def report(status: SmoothingStatus, out: GlobalPlan | None, **kw) -> SmoothingReport:
        length = raw_length if out is None else sampled_length_m(out, planner.step_s)
        duration = plan.duration_s if out is None else out.duration_s
        return SmoothingReport(
            status,
            time.perf_counter() - t0,
            length_m=length,
            duration_s=duration,
            steers_checked=checker.checks,
            **raw,
            **kw,
        )

    points = path_points(plan, s.shortcut_spacing_m, goal_m, planner.step_s)
    chain = shortcut_polyline(plan.states[0], points, steer_fn, checker, expired)
    if chain is None:
        status = SmoothingStatus.TIME_LIMIT if hit[0] else SmoothingStatus.NO_SHORTCUT
        return None, report(status, None)
    for _ in range(s.shortcut_passes - 1):
        # again through points of the polyline itself: each new segment cuts a corner
        again = shortcut_polyline(
            plan.states[0], polyline_points(chain, s.shortcut_spacing_m), steer_fn, checker, expired
        )
        if again is None or again.duration_s >= chain.duration_s - 1e-9:
            break
        chain = again
    corner_stop = chain.duration_s
    out = chain_plan(plan, chain)
    fast, accepted, _ = shortcut_times(
        Edges(out.states, out.controls_N, out.durations_s),
        steer_fn,
        lambda x0, x1: duration_lower_bound_s(x0, x1, b.accel_bound_mps2, b.max_speed_mps),
        checker,
        b.mass_kg,
        s.time_shortcut_iterations,
        plan.seed,
        expired,
    )
    out = replace(out, states=fast.states, controls_N=fast.forces_N, durations_s=fast.durations_s)
    status = SmoothingStatus.TIME_LIMIT if hit[0] else SmoothingStatus.SMOOTHED
    return out, report(
        status,
        out,
        shortcut_duration_s=corner_stop,
        vertices=len(chain.vertices),
        time_shortcuts=accepted,
    )
