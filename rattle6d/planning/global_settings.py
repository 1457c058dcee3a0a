"""Settings of the kinodynamic global planner (scenario section ``[global_planner]``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from rattle6d.exceptions import SettingsError
from rattle6d.settings import Settings, setting

PlannerName = Literal["rrt", "kpiece", "est"]
AttitudePolicy = Literal["fixed", "any"]


@dataclass(frozen=True)
class GlobalPlannerSettings(Settings):
    """Global (kinodynamic) planner settings.

    Attributes:
        planner: OMPL control planner (``rrt``, ``kpiece`` or ``est``).
        time_limit_s: Wall-time budget of one solve [s].
        waypoint_period_s: Spacing of the resampled waypoints [s] (authors: 2 s).
        seed: Seed of OMPL's random generator (> 0); a run adds its own seed.
        control_duration_s: Min and max duration of one constant-force edge [s].
        edge_resolution_m: Max travel between two checked states along an edge at
            the speed limit [m] (capped at half the robot's smallest half
            extent); it sets the propagation step.
        inflation_margin_m: Safety margin added around the robot volume [m].
        force_fraction: Fraction of the actuator authority the plan may use (0, 1].
        attitude_policy: ``fixed``: the robot keeps the start attitude, checked as
            the world-aligned bounding box of its parts; ``any``: checked as its
            rotation-invariant bounding sphere (ISS) / vertical cylinder (granite).
        goal_velocity_tolerance_mps: Largest speed accepted at the goal [m/s].
        velocity_weight_s: Weight of velocity against position in the planner's
            state metric [s] (velocities are stored multiplied by it).
        bounds_min_m: Lower corner of the box CM0 may visit [m] (none: the keep-in
            bounds).
        bounds_max_m: Upper corner of that box [m].
        smoothing: Post-process every solved plan (shortcut, then re-time it) within
            the same ``time_limit_s`` (:mod:`rattle6d.planning.smoothing`).
        shortcut_spacing_m: Arc length between two points of the raw path that the
            shortcut may join [m].
        shortcut_passes: Greedy shortcut passes (the later ones through points of
            the previous polyline).
        time_shortcut_iterations: Random pairs of states of the trajectory that the
            last stage tries to join by a faster steer.
        guide_bias: Share of the RRT's extension targets drawn along a chain of free
            balls from the start to the goal (:mod:`rattle6d.planning.guide`); 0
            draws them uniformly, as plain RRT.
        restart_validity_checks: Validity checks after which an RRT attempt gives up
            and the next starts with a new seed, alternately guided and plain
            (:mod:`rattle6d.planning.restarts`); 0: one attempt for the whole budget.
    """

    planner: PlannerName = setting("rrt", choices=("rrt", "kpiece", "est"))
    time_limit_s: float = setting(10.0, gt=0.0, le=3600.0)
    waypoint_period_s: float = setting(2.0, gt=0.0, le=600.0)
    seed: int = setting(1, ge=1, le=2**31 - 1)
    control_duration_s: tuple[float, float] = setting((1.0, 6.0), gt=0.0, le=600.0, length=(2,))
    edge_resolution_m: float = setting(0.08, gt=0.0, le=0.5)
    inflation_margin_m: float = setting(0.02, ge=0.0, le=1.0)
    force_fraction: float = setting(1.0, gt=0.0, le=1.0)
    attitude_policy: AttitudePolicy = setting("fixed", choices=("fixed", "any"))
    goal_velocity_tolerance_mps: float = setting(0.05, gt=0.0, le=10.0)
    velocity_weight_s: float = setting(5.0, gt=0.0, le=1000.0)
    bounds_min_m: tuple[float, float, float] | None = setting(None, nullable=True, length=(3,))
    bounds_max_m: tuple[float, float, float] | None = setting(None, nullable=True, length=(3,))
    smoothing: bool = setting(True)
    shortcut_spacing_m: float = setting(0.1, gt=0.0, le=10.0)
    shortcut_passes: int = setting(2, ge=1, le=10)
    time_shortcut_iterations: int = setting(30, ge=0, le=100000)
    guide_bias: float = setting(0.5, ge=0.0, le=0.9)
    restart_validity_checks: int = setting(150_000, ge=0, le=10**9)

    def check(self) -> None:
        """Edge durations ordered; bounds given together and ordered."""
        lo_s, hi_s = self.control_duration_s
        if hi_s < lo_s:
            raise SettingsError(
                "control_duration_s",
                "must be [min, max] with min <= max",
                list(self.control_duration_s),
            )
        lo, hi = self.bounds_min_m, self.bounds_max_m
        if (lo is None) != (hi is None):
            raise SettingsError("bounds_min_m", "and bounds_max_m must be given together")
        if (
            lo is not None
            and hi is not None
            and not all(b >= a for a, b in zip(lo, hi, strict=True))
        ):
            raise SettingsError(
                "bounds_max_m", "must not be below bounds_min_m on any axis", list(hi)
            )
