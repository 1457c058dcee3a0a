r"""GlobalPlan: the typed result of the global planner (status, timings, edges, waypoints).

A plan is a chain of constant-force edges of the translational double
integrator; states are ``[p, v]`` (``p`` of 2 components on the granite table,
3 on the ISS), controls are world-frame forces [N]. Between nodes the motion is
the exact closed form

.. math::
    p(t) = p_k + v_k t + \tfrac12 a_k t^2, \quad v(t) = v_k + a_k t, \quad a_k = F_k / m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


class PlanStatus(StrEnum):
    """Outcome of a global planning query."""

    SOLVED = "solved"
    TIMEOUT = "timeout"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    INVALID_PLAN = "invalid_plan"


def propagate(state: np.ndarray, force_N: np.ndarray, mass_kg: float, t_s: float) -> np.ndarray:
    """Exact double-integrator motion under a constant force.

    Args:
        state: ``[p, v]`` at the start of the edge.
        force_N: World-frame force.
        mass_kg: Mass.
        t_s: Time into the edge [s].

    Returns:
        ``[p, v]`` at ``t_s``.
    """
    n = len(force_N)
    a = np.asarray(force_N, dtype=float) / mass_kg
    p, v = state[:n], state[n:]
    return np.concatenate([p + v * t_s + 0.5 * a * t_s * t_s, v + a * t_s])


@dataclass(frozen=True, eq=False)
class GlobalPlan:
    """A global plan (or the reason there is none).

    Attributes:
        status: Outcome.
        message: One line for the user.
        planner: OMPL planner used (``rrt``, ``kpiece``, ``est``).
        seed: Seed of OMPL's generator.
        solve_time_s: Wall time of the solve [s].
        mass_kg: Mass used to turn forces into accelerations [kg].
        force_bound_N: Bound on each world-axis force component [N].
        states: Nodes ``[p, v]``, shape ``(K, 2 d)`` (empty if not solved).
        controls_N: Force on each edge, world frame, shape ``(K - 1, d)``.
        durations_s: Duration of each edge, shape ``(K - 1,)``.
        waypoint_period_s: Period of the resampled waypoints [s].
        waypoint_times_s: Times of the waypoints, shape ``(M,)`` (last = duration).
        waypoints: States at those times, shape ``(M, 2 d)``.
        min_clearance_m: Smallest signed distance of the (uninflated) robot volume
            to any obstacle, keep-out or keep-in boundary along the plan [m].
        path_length_m: Length of the position path [m].
        extras: Planner statistics (distance queries, tree size...).
    """

    status: PlanStatus
    message: str
    planner: str
    seed: int
    solve_time_s: float
    mass_kg: float
    force_bound_N: float
    states: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    controls_N: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    durations_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    waypoint_period_s: float = 2.0
    waypoint_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    min_clearance_m: float = math.nan
    path_length_m: float = math.nan
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        """Whether a valid plan reaching the goal region was found."""
        return self.status is PlanStatus.SOLVED

    @property
    def dim(self) -> int:
        """Translational dimension (2 granite, 3 ISS)."""
        return self.states.shape[1] // 2 if self.states.size else 0

    @property
    def duration_s(self) -> float:
        """Total duration [s] (0 if not solved)."""
        return float(np.sum(self.durations_s)) if self.durations_s.size else 0.0

    @property
    def node_times_s(self) -> np.ndarray:
        """Time of each node, shape ``(K,)``."""
        return np.concatenate([[0.0], np.cumsum(self.durations_s)])

    def state_at(self, t_s: float) -> np.ndarray:
        """State ``[p, v]`` at time ``t_s`` (clamped to the plan), exact closed form."""
        if not self.states.size:
            raise ValueError(f"plan has no states (status {self.status.value})")
        times = self.node_times_s
        t = min(max(float(t_s), 0.0), times[-1])
        k = int(np.searchsorted(times, t, side="right") - 1)
        if k >= len(self.durations_s):
            return self.states[-1].copy()
        return propagate(self.states[k], self.controls_N[k], self.mass_kg, t - times[k])

    def sample(self, period_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Times ``0, period, 2 period, ...`` and the end, with the states there."""
        return resample(self, period_s)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary with the waypoints (and the edges)."""

        def finite(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "solved": self.solved,
            "status": self.status.value,
            "message": self.message,
            "planner": self.planner,
            "seed": self.seed,
            "solve_time_s": float(self.solve_time_s),
            "duration_s": self.duration_s,
            "path_length_m": finite(self.path_length_m),
            "min_clearance_m": finite(self.min_clearance_m),
            "mass_kg": float(self.mass_kg),
            "force_bound_N": float(self.force_bound_N),
            "waypoint_period_s": float(self.waypoint_period_s),
            "waypoint_times_s": self.waypoint_times_s.tolist(),
            "waypoints": self.waypoints.tolist(),
            "states": self.states.tolist(),
            "controls_N": self.controls_N.tolist(),
            "durations_s": self.durations_s.tolist(),
            "extras": self.extras,
        }


def resample(plan: GlobalPlan, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Waypoint times (every ``period_s`` plus the final time) and states of a plan."""
    total = plan.duration_s
    n = math.floor(total / period_s + 1e-9)
    times = [k * period_s for k in range(n + 1)]
    if total - times[-1] > 1e-9:
        times.append(total)
    t = np.asarray(times)
    return t, np.array([plan.state_at(x) for x in t])
