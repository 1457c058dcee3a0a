"""Shortcut of a solved plan: rest-to-rest steers joining points of its path, farthest first.

The kinodynamic RRT's path wanders (random forces held for seconds). Its
positions, taken every ``spacing`` metres of travel (and the goal centre last),
are joined greedily: from the current vertex the farthest point that a
collision-free :func:`~rattle6d.planning.steer.steer` reaches, at rest, becomes
the next vertex (the last point first, then a binary search over the others).
A rest-to-rest steer is a straight segment, so the result is a polyline whose
corners lie on the original path; the first steer leaves the start state with
its own velocity, as a replan from a moving robot needs. Every steer is
checked by the same edge check and sweep margin as the planner's edges
(:class:`~rattle6d.planning.edge_checker.EdgeChecker`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from rattle6d.planning.edge_checker import EdgeChecker
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.planning.steer import Steer


@dataclass(frozen=True)
class Chain:
    """Vertices (states ``[p, v]``) joined by steers: ``steers[k]`` goes from vertex k to k + 1."""

    vertices: tuple[np.ndarray, ...]
    steers: tuple[Steer, ...]

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        return float(sum(s.duration_s for s in self.steers))


SteerFn = Callable[[np.ndarray, np.ndarray], Steer | None]


def dense_positions(plan: GlobalPlan, period_s: float) -> np.ndarray:
    """Positions of a plan at ``n = ceil(T / period_s) + 1`` equally spaced times, ``(n, dim)``.

    The same samples as the planner's length and clearance report, computed at once.
    """
    d = plan.dim
    n = max(2, math.ceil(plan.duration_s / period_s) + 1)
    t = np.linspace(0.0, plan.duration_s, n)
    times = plan.node_times_s
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(plan.durations_s) - 1)
    tau = (t - times[k])[:, None]
    x = plan.states[k]
    a = plan.controls_N[k] / plan.mass_kg
    return x[:, :d] + x[:, d:] * tau + 0.5 * a * tau * tau


def path_points(
    plan: GlobalPlan, spacing_m: float, goal_m: Sequence[float], period_s: float
) -> np.ndarray:
    """Positions along a plan every ``spacing_m`` of travel, its end, then the goal centre.

    Args:
        plan: A plan with states.
        spacing_m: Arc length between two points [m].
        goal_m: Goal centre (``dim`` components used).
        period_s: Time step of the dense sampling that measures the arc length [s].

    Returns:
        Points, shape ``(k, dim)``; the first is the plan's start.
    """
    dense = dense_positions(plan, period_s)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    picks = [0]
    for k in range(1, len(dense) - 1):
        if arc[k] - arc[picks[-1]] >= spacing_m:
            picks.append(k)
    picks.append(len(dense) - 1)
    pts = dense[picks]
    goal = np.asarray(goal_m[: plan.dim], dtype=float)
    if np.linalg.norm(pts[-1] - goal) > 1e-9:
        pts = np.vstack([pts, goal])
    return pts


def polyline_points(chain: Chain, spacing_m: float) -> np.ndarray:
    """Points along a chain's polyline (vertices and every ``spacing_m`` between them)."""
    d = len(chain.vertices[0]) // 2
    pts = [chain.vertices[0][:d]]
    for a, b in zip(chain.vertices[:-1], chain.vertices[1:], strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b[:d] - a[:d])) / spacing_m))
        pts.extend(a[:d] + (b[:d] - a[:d]) * (k / n) for k in range(1, n + 1))
    return np.array(pts)


def shortcut_polyline(
    start: np.ndarray,
    points: np.ndarray,
    steer_fn: SteerFn,
    checker: EdgeChecker,
    expired: Callable[[], bool],
) -> Chain | None:
    """Greedy farthest-reachable polyline through ``points`` (``None``: none found or no time).

    Args:
        start: Start state ``[p, v]`` (its position is ``points[0]``).
        points: Candidate vertices, shape ``(k, dim)``; the last one is the goal.
        steer_fn: ``(x0, x1) -> Steer | None``.
        checker: Edge checker of the planner's world.
        expired: Whether the planning time limit is reached.

    Returns:
        The chain from ``start`` to the last point, at rest there.
    """
    d = len(points[0])
    zero = np.zeros(d)
    vertices = [np.asarray(start, dtype=float)]
    steers: list[Steer] = []
    i = 0
    last = len(points) - 1

    def reach(j: int) -> Steer | None:
        target = np.concatenate([points[j], zero])
        s = steer_fn(vertices[-1], target)
        if s is None or not checker.chain_is_free(s.states, s.forces_N, s.durations_s):
            return None
        return s

    while i < last:
        if expired():
            return None
        found = (last, reach(last))
        if found[1] is None:
            found = (i, None)
            lo, hi = i + 1, last - 1
            while lo <= hi:
                if expired():
                    return None
                mid = (lo + hi + 1) // 2
                s = reach(mid)
                if s is None:
                    hi = mid - 1
                else:
                    found = (mid, s)
                    lo = mid + 1
        j, s = found
        if s is None:
            return None
        steers.append(s)
        vertices.append(np.concatenate([points[j], zero]))
        i = j
    return Chain(tuple(vertices), tuple(steers))
