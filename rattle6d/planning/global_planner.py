"""Global planning of a scenario: build the kinodynamic planner, plan, replan."""

from __future__ import annotations

from collections.abc import Sequence

from rattle6d.collision.build import build_collision_world
from rattle6d.collision.robot_volume import CollisionPartLike
from rattle6d.collision.world import CollisionWorld
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.planning.kinorrt import KinoPlanner
from rattle6d.scenario.scenario import Scenario
from rattle6d.world.endpoints import Goal
from rattle6d.world.geometry import Obstacle


def scenario_parts(scenario: Scenario) -> tuple[CollisionPartLike, ...]:
    """Collision parts of the scenario's robot (URDF geometry placed by Pinocchio)."""
    from rattle6d.model.robot import load_robot

    return tuple(load_robot(scenario.robot).collision_parts)


def build_global_planner(
    scenario: Scenario,
    parts: Sequence[CollisionPartLike] | None = None,
    *,
    mass_kg: float | None = None,
    extra_obstacles: Sequence[Obstacle] = (),
) -> KinoPlanner:
    """Kinodynamic planner for a scenario.

    Args:
        scenario: The scenario.
        parts: Robot collision parts (default: loaded from the scenario's robot).
        mass_kg: Mass estimate (default: the estimator's initial guess, else the
            robot's true mass).
        extra_obstacles: Obstacles added to the scenario's world.

    Returns:
        The planner (the ``fixed`` policy holds the start attitude).
    """
    if parts is None:
        parts = scenario_parts(scenario)
    if mass_kg is None:
        mass_kg = scenario.initial_mass_kg
    if mass_kg is None:
        from rattle6d.model.robot import load_robot

        mass_kg = float(load_robot(scenario.robot).parameters.mass_kg)
    world = scenario.world
    if extra_obstacles:
        from dataclasses import replace

        world = replace(world, obstacles=world.obstacles + tuple(extra_obstacles))
    return KinoPlanner(
        world,
        parts,
        scenario.mode,
        scenario.limits,
        scenario.planner,
        mass_kg,
        rotation_from_quat_xyzw(scenario.start.attitude_quat_xyzw),
        z_plane_m=scenario.start.position_m[2],
    )


def scenario_collision_world(
    scenario: Scenario,
    parts: Sequence[CollisionPartLike] | None = None,
    *,
    margin_m: float | None = None,
) -> CollisionWorld:
    """The scenario's collision world (robot volume held at the start attitude).

    Its :meth:`~rattle6d.collision.world.CollisionWorld.clearance` with a rotation
    gives the signed distance of the exact robot parts at any pose (local planner).
    """
    return build_collision_world(
        scenario.world,
        scenario_parts(scenario) if parts is None else parts,
        scenario.mode,
        scenario.planner,
        margin_m=margin_m,
        rotation_world_body=rotation_from_quat_xyzw(scenario.start.attitude_quat_xyzw),
        z_plane_m=scenario.start.position_m[2],
    )


def plan_scenario(
    scenario: Scenario,
    *,
    seed: int | None = None,
    planner: str | None = None,
    time_limit_s: float | None = None,
    parts: Sequence[CollisionPartLike] | None = None,
) -> GlobalPlan:
    """Plan a scenario from its start state to its goal region.

    Args:
        scenario: The scenario.
        seed: OMPL seed (default: ``planner.seed``).
        planner: ``rrt``, ``kpiece`` or ``est`` (default: ``planner.planner``).
        time_limit_s: Solve budget [s] (default: ``planner.time_limit_s``).
        parts: Robot collision parts (default: loaded from the scenario).

    Returns:
        The plan (its ``status`` says whether it was solved).
    """
    kp = build_global_planner(scenario, parts)
    return kp.solve(
        scenario.start.position_m,
        scenario.start.velocity_mps,
        scenario.goal,
        seed=seed,
        planner=planner,
        time_limit_s=time_limit_s,
    )


def replan(
    planner: KinoPlanner,
    position_m: Sequence[float],
    velocity_mps: Sequence[float],
    goal: Goal,
    *,
    new_obstacles: Sequence[Obstacle] = (),
    mass_kg: float | None = None,
    seed: int | None = None,
    time_limit_s: float | None = None,
) -> GlobalPlan:
    """Replan from the current state in an updated world and with a new mass estimate.

    Args:
        planner: The planner used so far.
        position_m: Current CM0 position [m].
        velocity_mps: Current CM0 velocity [m/s].
        goal: Goal region.
        new_obstacles: Obstacles that appeared since.
        mass_kg: Updated mass estimate [kg] (default: unchanged).
        seed: OMPL seed.
        time_limit_s: Solve budget [s].

    Returns:
        The new plan.
    """
    if new_obstacles or mass_kg is not None:
        planner = planner.with_changes(extra_obstacles=new_obstacles, mass_kg=mass_kg)
    return planner.solve(position_m, velocity_mps, goal, seed=seed, time_limit_s=time_limit_s)
