r"""Kinodynamic global planner on OMPL's control layer (RRT; KPIECE1 and EST for comparison).

The planner works on the translational double integrator of CM0: state
``[p, v]`` (4-D on the granite table, 6-D on the ISS), control = a world-frame
force ``F`` held for a whole edge, propagated in closed form
(:func:`~rattle6d.planning.global_plan.propagate`).

Force bound. The actuators bound the force per *body* axis. The global plan
fixes no attitude (the local planner rotates the robot to excite it), so the
planner uses a world-axis bound that is feasible at every attitude: each world
component is bounded by ``min_i F_i / sqrt(d)`` (``d`` = 2 or 3), whose box
lies inside the ball of radius ``min_i F_i``, itself inside the body box
whatever the rotation. It is further capped by the flight mode's acceleration
(``m a_max / sqrt(d)``) and scaled by ``planner.force_fraction``.

Validity. A state is valid when ``|v| <= v_max`` and the robot volume (see
:mod:`rattle6d.collision.robot_volume`), grown by the inflation margin, is
free by more than the speed-dependent sweep margin of
:mod:`rattle6d.collision.edge`. OMPL checks every propagation step, so the
check covers the continuous motion between steps: no thin wall can be
tunnelled. Velocities are stored multiplied by ``planner.velocity_weight_s``
so that OMPL's Euclidean metric weighs them against positions.

Guide and restarts. A chain of free balls from the start to the goal draws a
share of the RRT's extension targets along its corridor
(:mod:`rattle6d.planning.guide`), and the solve is a sequence of attempts
capped by work, alternately guided and plain, each with its own seed
(:mod:`rattle6d.planning.restarts`), within the one time limit.

Determinism: OMPL's seed is set before each attempt (the planner and its
samplers are created after it), an attempt stops on its count of validity
checks, and RRT stops at its first exact solution, so a given seed gives the
same plan as long as the time limit is not hit. The
solution is then shortcut and re-timed within the same time limit
(:mod:`rattle6d.planning.smoothing`, seeded the same way) and re-validated.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from ompl import util as ou

from rattle6d.collision.build import center_region
from rattle6d.collision.edge import (
    check_period_s,
    max_step_m,
    sweep_margin_m,
)
from rattle6d.collision.robot_volume import CollisionPartLike, robot_volume
from rattle6d.collision.world import CollisionWorld
from rattle6d.exceptions import PlanningError
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.planning.connectivity import provably_disconnected
from rattle6d.planning.global_plan import GlobalPlan, PlanStatus
from rattle6d.planning.global_settings import GlobalPlannerSettings
from rattle6d.planning.guide import Guide, corridor_guide
from rattle6d.planning.kinorrt_setup import PLANNERS
from rattle6d.planning.plan_validation import validate_plan
from rattle6d.planning.restarts import solve_with_restarts
from rattle6d.planning.smoothing import SmoothingStatus, smooth_plan
from rattle6d.world.endpoints import Goal
from rattle6d.world.geometry import Obstacle, World

ou.setLogLevel(ou.LogLevel.LOG_WARN)


@dataclass(frozen=True)
class TranslationalBounds:
    """Bounds of the translational double integrator the planner uses.

    Attributes:
        dim: 2 (granite) or 3 (ISS).
        mass_kg: Mass used for the plan [kg] (the current estimate).
        force_bound_N: Bound on each world-axis force component [N].
        max_speed_mps: Speed limit (norm) [m/s].
    """

    dim: int
    mass_kg: float
    force_bound_N: float
    max_speed_mps: float

    @property
    def accel_bound_mps2(self) -> float:
        """Bound on each world-axis acceleration component [m/s^2]."""
        return self.force_bound_N / self.mass_kg


def translational_bounds(
    limits: Limits, dim: int, mass_kg: float, force_fraction: float = 1.0
) -> TranslationalBounds:
    """Attitude-independent world-axis force bound (see the module docstring).

    Args:
        limits: Actuator and flight-mode limits.
        dim: 2 or 3.
        mass_kg: Mass estimate [kg].
        force_fraction: Fraction of the authority to use.

    Returns:
        The bounds.
    """
    if not mass_kg > 0.0:
        raise PlanningError(f"the mass estimate must be > 0 kg, got {mass_kg!r}")
    root = math.sqrt(dim)
    force = force_fraction * min(limits.force_body_N[:dim]) / root
    force = min(force, force_fraction * mass_kg * limits.accel_mps2 / root)
    return TranslationalBounds(dim, float(mass_kg), force, limits.velocity_mps)


class KinoPlanner:
    """Global planner for one world, robot volume, mass and settings.

    Args:
        world: Scenario world.
        parts: Robot collision parts (body frame, CM0).
        mode: The mode (translational dimension 2 or 3).
        limits: Actuator limits.
        settings: Planner settings.
        mass_kg: Mass estimate [kg].
        rotation_world_body: Attitude held by the ``fixed`` policy (default identity).
        z_plane_m: Height of CM0 in granite mode [m].
    """

    def __init__(
        self,
        world: World,
        parts: Sequence[CollisionPartLike],
        mode: ModeSpec | str,
        limits: Limits,
        settings: GlobalPlannerSettings,
        mass_kg: float,
        rotation_world_body: np.ndarray | None = None,
        z_plane_m: float = 0.0,
    ) -> None:
        self.mode = mode = mode_spec(mode)
        self.dim = mode.n_lin
        self.parts = tuple(parts)
        self.limits = limits
        self.settings = settings
        self.rotation_world_body = (
            None if rotation_world_body is None else np.asarray(rotation_world_body, dtype=float)
        )
        self.z_plane_m = float(z_plane_m)
        self.bounds = translational_bounds(limits, self.dim, mass_kg, settings.force_fraction)
        self.region = center_region(
            world, settings.bounds_min_m, settings.bounds_max_m, mode, self.z_plane_m
        )

        def volume(margin: float):
            return robot_volume(
                self.parts,
                mode,
                settings.attitude_policy,
                margin,  # type: ignore[arg-type]
                self.rotation_world_body,
            )

        #: World of the planner: the robot volume grown by the inflation margin.
        self.collision = CollisionWorld(
            world, volume(settings.inflation_margin_m), self.region, self.parts
        )
        self.step_m = max_step_m(self.collision.volume, settings.edge_resolution_m)
        #: Bound on the acceleration norm [m/s^2].
        self.accel_norm_mps2 = self.bounds.accel_bound_mps2 * math.sqrt(self.dim)
        self.step_s = check_period_s(self.step_m, self.bounds.max_speed_mps, self.accel_norm_mps2)
        #: Bare robot volume (clearance reports).
        self.bare = self.collision.with_volume(volume(0.0))

    # -- setup -------------------------------------------------------------------------
    def with_changes(
        self,
        *,
        extra_obstacles: Sequence[Obstacle] = (),
        mass_kg: float | None = None,
        settings: GlobalPlannerSettings | None = None,
    ) -> KinoPlanner:
        """A planner for an updated world (new obstacles), mass estimate or settings."""
        world = self.collision.world
        if extra_obstacles:
            world = replace(world, obstacles=world.obstacles + tuple(extra_obstacles))
        return KinoPlanner(
            world,
            self.parts,
            self.mode,
            self.limits,
            settings or self.settings,
            self.bounds.mass_kg if mass_kg is None else mass_kg,
            self.rotation_world_body,
            self.z_plane_m,
        )

    def state_error(self, position_m: Sequence[float], velocity_mps: Sequence[float]) -> str | None:
        """Why a state is not valid for this planner, or ``None``."""
        p = self._xyz(position_m)
        speed = math.sqrt(sum(float(v) ** 2 for v in velocity_mps[: self.dim]))
        if speed > self.bounds.max_speed_mps + 1e-12:
            return f"speed {speed:.4g} m/s exceeds the limit {self.bounds.max_speed_mps:g} m/s"
        if not self.collision.in_center_region(*p):
            return "CM0 is outside the planner bounds"
        d = self.collision.distance_m(*p)
        margin = sweep_margin_m(speed, self.accel_norm_mps2, self.step_s)
        if d <= margin:
            return (
                f"the robot volume (with its {self.settings.inflation_margin_m:g} m margin) "
                f"is not free there (signed distance {d:.3f} m, needs > {margin:.3f} m)"
            )
        return None

    def _xyz(self, p: Sequence[float]) -> tuple[float, float, float]:
        return (float(p[0]), float(p[1]), self.z_plane_m if self.dim == 2 else float(p[2]))

    # -- solve -------------------------------------------------------------------------
    def solve(
        self,
        start_position_m: Sequence[float],
        start_velocity_mps: Sequence[float],
        goal: Goal,
        *,
        seed: int | None = None,
        planner: str | None = None,
        time_limit_s: float | None = None,
    ) -> GlobalPlan:
        """Plan from a state to a goal region.

        Args:
            start_position_m: CM0 position [m] (2 or 3 components used).
            start_velocity_mps: CM0 velocity [m/s].
            goal: Goal region (velocity tolerance from the settings).
            seed: OMPL seed (default: settings).
            planner: ``rrt``, ``kpiece`` or ``est`` (default: settings).
            time_limit_s: Solve budget [s] (default: settings).

        Returns:
            The plan; failures are a status with a message, never an exception.
        """
        s = self.settings
        seed = s.seed if seed is None else int(seed)
        name = s.planner if planner is None else planner
        limit = s.time_limit_s if time_limit_s is None else float(time_limit_s)
        if name not in PLANNERS:
            raise PlanningError(f"planner must be one of {', '.join(PLANNERS)}, got {name!r}")
        if seed < 1:
            raise PlanningError(f"seed must be >= 1 (OMPL ignores 0), got {seed}")
        d = self.dim
        b = self.bounds
        base = dict(
            planner=name,
            seed=seed,
            mass_kg=b.mass_kg,
            force_bound_N=b.force_bound_N,
            waypoint_period_s=s.waypoint_period_s,
        )
        p0 = [float(x) for x in start_position_m[:d]]
        v0 = [float(x) for x in start_velocity_mps[:d]]
        g0 = [float(x) for x in goal.position_m[:d]]
        why = self.state_error([*p0, self.z_plane_m], v0)
        if why is not None:
            return GlobalPlan(
                PlanStatus.INVALID_START, f"start state refused: {why}", solve_time_s=0.0, **base
            )
        why = self.state_error([*g0, self.z_plane_m], [0.0] * d)
        if why is not None:
            return GlobalPlan(
                PlanStatus.INVALID_GOAL, f"goal refused: {why}", solve_time_s=0.0, **base
            )

        t0 = time.perf_counter()
        guide: Guide | None = None
        if name == "rrt" and s.guide_bias > 0.0:
            guide = corridor_guide(self, p0, g0)
        run = solve_with_restarts(self, p0, v0, g0, goal, name, seed, guide, t0 + limit)
        ss = run.setup
        solve_time = time.perf_counter() - t0
        extras = {
            **run.to_dict(),
            "distance_queries": self.collision.distance_queries,
            "step_s": self.step_s,
            "step_m": self.step_m,
        }
        if guide is not None:
            extras["guide"] = guide.to_dict()
        if not run.solved:
            if provably_disconnected(
                self.collision,
                [*p0, self.z_plane_m],
                [*g0, self.z_plane_m],
                d,
                cell_m=0.05 if d == 2 else 0.1,
            ):
                msg = "no path: the start is cut off from the goal (no free corridor joins them)"
            else:
                msg = f"no path found within the time limit of {limit:g} s"
            return GlobalPlan(
                PlanStatus.TIMEOUT, msg, solve_time_s=solve_time, extras=extras, **base
            )
        path = ss.getSolutionPath()
        w = s.velocity_weight_s
        states = np.array(
            [
                [st[i] for i in range(d)] + [st[d + i] / w for i in range(d)]
                for st in path.getStates()
            ]
        )
        controls = np.array([[c[i] for i in range(d)] for c in path.getControls()])
        durations = np.asarray(path.getControlDurations(), dtype=float)
        plan = GlobalPlan(
            PlanStatus.SOLVED,
            "solved",
            solve_time_s=solve_time,
            states=states,
            controls_N=controls,
            durations_s=durations,
            extras=extras,
            **base,
        )
        return self._post_process(plan, goal, t0 + limit)

    def _post_process(self, plan: GlobalPlan, goal: Goal, deadline_s: float) -> GlobalPlan:
        """Shortcut and re-time a raw plan (:mod:`~rattle6d.planning.smoothing`), re-validate.

        ``solve_time_s`` then counts the OMPL solve and the post-processing (they
        share the time limit); the raw plan is kept when no post-processed one
        passes :meth:`_finish`.
        """
        extras = {**plan.extras, "ompl_solve_time_s": plan.solve_time_s}
        if not self.settings.smoothing:
            return validate_plan(self, replace(plan, extras=extras), goal)
        smoothed, report = smooth_plan(plan, goal.position_m, self, deadline_s)
        total = plan.solve_time_s + report.time_s
        if smoothed is not None:
            done = validate_plan(
                self,
                replace(
                    smoothed, solve_time_s=total, extras={**extras, "smoothing": report.to_dict()}
                ),
                goal,
            )
            if done.solved:
                return done
            report = replace(
                report,
                status=SmoothingStatus.REJECTED,
                message=done.message,
                length_m=report.raw_length_m,
                duration_s=report.raw_duration_s,
            )
        return validate_plan(
            self,
            replace(plan, solve_time_s=total, extras={**extras, "smoothing": report.to_dict()}),
            goal,
        )
