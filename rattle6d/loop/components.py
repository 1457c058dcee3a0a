"""The one way to build the layers of a run from a scenario.

The loop, every benchmark in ``tools/`` and the tests that exercise "the loop's"
layers build them here, from the scenario's own settings objects, so what is
measured is what runs. Each builder takes exactly the settings its layer owns
(plus the robot's limits); nothing is copied or re-defaulted on the way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rattle6d.collision.build import build_collision_world
from rattle6d.collision.pose_sweep import reach_of_parts_m
from rattle6d.collision.robot_volume import CollisionPartLike
from rattle6d.collision.world import CollisionWorld
from rattle6d.control.rti import RtiController
from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.estimation.arm_modes import ArmModes
from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.estimation.settings import NoiseModel
from rattle6d.loop.model_guard import ModelGuard
from rattle6d.loop.solver_cache import LOCAL_PLANNERS
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import Robot, load_robot
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.planning.kinorrt import KinoPlanner
from rattle6d.planning.local.planner import LocalPlanner
from rattle6d.scenario.scenario import Scenario
from rattle6d.sim.multibody import MultibodyPlant
from rattle6d.sim.settings import SimulatorSettings
from rattle6d.sim.truth import TruthSimulator
from rattle6d.world.geometry import Obstacle

#: Smallest twist noise the filter assumes [m/s, rad/s] (a noiseless sensor is ideal, a
#: filter with zero measurement noise is singular).
MIN_TWIST_STD = 1e-6


def filter_noise(sim: SimulatorSettings, limits: Limits, mode: ModeSpec) -> NoiseModel:
    """The estimator's noise model: what the truth simulator's sensor and actuators do.

    Twist noise, additive and multiplicative wrench noise (white per simulator
    step, the actuators' period), the actuator lag (updated once per step) and the
    saturation are taken as they are; the arm servo is modelled by
    :func:`arm_modes`; the filter models no friction, drag or disturbance (its
    extra twist process noise stands for them).
    """
    a, s = sim.actuators, sim.sensors
    return NoiseModel(
        twist_std=(
            max(s.velocity_noise_std_mps, MIN_TWIST_STD),
            max(s.angular_rate_noise_std_radps, MIN_TWIST_STD),
        ),
        wrench_std=(a.force_noise_std_N, a.torque_noise_std_Nm),
        multiplicative_std=a.multiplicative_noise_std,
        actuator_period_s=1.0 / sim.rate_hz,
        actuator_time_constant_s=a.time_constant_s,
        wrench_limit=tuple(float(v) for v in limits.wrench_bound(mode)),
    )


def prior_body(scenario: Scenario, robot: Robot) -> InertialParameters:
    """The estimator's initial body: the guess over what the robot knows of itself."""
    return scenario.estimator.initial_body(robot.robot_parameters)


def build_simulator(scenario: Scenario, robot: Robot, seed: int) -> TruthSimulator:
    """The truth simulator of a run, reset to the scenario's start state."""
    truth = TruthSimulator(robot, scenario.simulator, scenario.limits, seed=seed)
    truth.reset(start_state(scenario))
    return truth


def arm_modes(sim: SimulatorSettings, robot: Robot, noise: NoiseModel) -> ArmModes | None:
    """The arm-servo modes the estimator carries: the plant's servo on the robot's arm.

    None when the simulator locks the arm or the robot has no arm joints. The
    servo gains are the plant's own (:class:`~rattle6d.sim.multibody.MultibodyPlant`);
    the payload is left to the estimate.
    """
    if sim.arm_servo_frequency_hz is None or robot.full_model.nv == robot.mode.nv:
        return None
    plant = MultibodyPlant(robot, sim.arm_servo_frequency_hz, sim.arm_servo_damping_ratio)
    return ArmModes(robot, plant.stiffness, plant.damping, noise.actuator_period_s)


def build_estimator(scenario: Scenario, robot: Robot) -> ParameterEkf:
    """The parameter EKF of a run (with the arm modes of the plant it runs against).

    Its relinearisation keeps only plausible bodies, by the loop's own test.
    """
    noise = filter_noise(scenario.simulator, scenario.limits, scenario.mode)
    arm = arm_modes(scenario.simulator, robot, noise)
    prior = prior_body(scenario, robot)
    reach = reach_of_parts_m(robot.collision_parts)
    guard = ModelGuard(None, prior, scenario.estimator.plausible_mass_factor, reach)
    return ParameterEkf(
        scenario.mode, prior, scenario.estimator, noise, arm=arm, plausible=guard.admits
    )


def build_controller(scenario: Scenario, dynamics: FreeFlyerDynamics) -> RtiController:
    """The tracking NMPC of a run (on the shared prediction model)."""
    return RtiController(dynamics, scenario.controller, scenario.limits)


def scenario_parts(scenario: Scenario) -> tuple[CollisionPartLike, ...]:
    """Collision parts of the scenario's robot (URDF geometry placed by Pinocchio)."""
    return tuple(load_robot(scenario.robot).collision_parts)


def build_global_planner(
    scenario: Scenario,
    parts: Sequence[CollisionPartLike] | None = None,
    *,
    mass_kg: float | None = None,
    extra_obstacles: Sequence[Obstacle] = (),
) -> KinoPlanner:
    """The kinodynamic global planner of a scenario.

    Args:
        scenario: The scenario.
        parts: Robot collision parts (default: loaded from the scenario's robot).
        mass_kg: Mass estimate (default: the estimator's initial body's mass).
        extra_obstacles: Obstacles added to the scenario's world.
    """
    if parts is None or mass_kg is None:
        robot = load_robot(scenario.robot)
        parts = robot.collision_parts if parts is None else parts
        mass_kg = prior_body(scenario, robot).mass_kg if mass_kg is None else mass_kg
    world = scenario.world
    if extra_obstacles:
        world = replace(world, obstacles=world.obstacles + tuple(extra_obstacles))
    return KinoPlanner(
        world,
        parts,
        scenario.mode,
        scenario.limits,
        scenario.global_planner,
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
    gives the signed distance of the exact robot parts at any pose.
    """
    gp = scenario.global_planner
    return build_collision_world(
        scenario.world,
        scenario_parts(scenario) if parts is None else parts,
        scenario.mode,
        margin_m=gp.inflation_margin_m if margin_m is None else margin_m,
        policy=gp.attitude_policy,
        bounds_min_m=gp.bounds_min_m,
        bounds_max_m=gp.bounds_max_m,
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
    """Plan a scenario from its start state to its goal region (what ``rattle6d plan`` does).

    Args:
        scenario: The scenario.
        seed: OMPL seed (default: ``global_planner.seed``).
        planner: ``rrt``, ``kpiece`` or ``est`` (default: ``global_planner.planner``).
        time_limit_s: Solve budget [s] (default: ``global_planner.time_limit_s``).
        parts: Robot collision parts (default: loaded from the scenario).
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


def build_local_planner(
    scenario: Scenario, robot: Robot, global_planner: KinoPlanner
) -> LocalPlanner:
    """The information-aware local planner of a run in the global planner's world.

    Its smooth world constraints come from the global planner's world and region
    (:mod:`rattle6d.loop.world_constraints`); the information assumes the twist
    noise of the estimator's noise model. Where the process keeps built planners
    (:func:`rattle6d.loop.solver_cache.enable_planner_cache`), one built for the
    same settings, limits, noise and world is reused.
    """
    from rattle6d.loop.world_constraints import inflation_radius_m, local_constraints

    mode = scenario.mode
    noise = filter_noise(scenario.simulator, scenario.limits, mode)
    cons = local_constraints(
        global_planner.collision.world,
        global_planner.region,
        mode.n_lin,
        inflation_radius_m(robot, mode.n_lin),
    )
    return LOCAL_PLANNERS.planner(
        scenario.local_planner,
        mode,
        scenario.limits,
        noise.twist_std,
        cons,
        lambda: LocalPlanner(scenario.local_planner, mode, scenario.limits, noise.twist_std, cons),
    )


def start_state(scenario: Scenario) -> np.ndarray:
    """Initial truth state of CM0 in the dynamics layout of the scenario's mode."""
    st = scenario.start
    q = np.asarray(st.attitude_quat_xyzw, dtype=float)
    q = q / np.linalg.norm(q)
    rotation = rotation_from_quat_xyzw(q)
    v_body = rotation.T @ np.asarray(st.velocity_mps, dtype=float)
    w_body = np.asarray(st.angular_velocity_body_radps, dtype=float)
    if scenario.mode.planar:
        yaw = 2.0 * np.arctan2(q[2], q[3])
        return np.array([st.position_m[0], st.position_m[1], yaw, v_body[0], v_body[1], w_body[2]])
    return np.concatenate([np.asarray(st.position_m, dtype=float), q, v_body, w_body])


@dataclass
class Components:
    """The layers of one run, built from one scenario.

    Attributes:
        scenario: The scenario.
        robot: Pinocchio models and the true composite body.
        dynamics: The shared prediction model (named parameters).
        simulator: The truth simulator, at the start state.
        estimator: The parameter EKF.
        controller: The tracking NMPC.
        global_planner: The kinodynamic planner (initial mass: the estimator's prior).
    """

    scenario: Scenario
    robot: Robot
    dynamics: FreeFlyerDynamics
    simulator: TruthSimulator
    estimator: ParameterEkf
    controller: RtiController
    global_planner: KinoPlanner


def build_components(scenario: Scenario, seed: int = 0) -> Components:
    """Every layer of a run of ``scenario`` with noise seed ``seed``."""
    robot = load_robot(scenario.robot)
    dynamics = FreeFlyerDynamics(scenario.mode, "named")
    estimator = build_estimator(scenario, robot)
    return Components(
        scenario=scenario,
        robot=robot,
        dynamics=dynamics,
        simulator=build_simulator(scenario, robot, seed),
        estimator=estimator,
        controller=build_controller(scenario, dynamics),
        global_planner=build_global_planner(
            scenario, robot.collision_parts, mass_kg=prior_body(scenario, robot).mass_kg
        ),
    )
