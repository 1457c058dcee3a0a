"""Settings sections of a scenario: limits, planner, local planner, controller, estimator, sim, run.

Frozen dataclasses with the defaults of ``FACTS.md`` (NASA Astrobee flight
software, the RATTLE paper and the authors' implementation). Parsing and
validation are in :mod:`rattle6d.scenario.loader`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from rattle6d.world.geometry import Obstacle

#: Names of the inertial parameters a scenario may refer to (inertia about the CoM).
PARAMETER_NAMES = ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")

#: Parameters estimated by default in each mode.
DEFAULT_ESTIMATED = {
    "granite": ("m", "cx", "cy", "Izz"),
    "iss": ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz"),
}


@dataclass(frozen=True)
class FlightMode:
    """Astrobee flight-mode limits (``astrobee/config/mobility/gnc.config``).

    Attributes:
        velocity_mps: Linear speed limit [m/s].
        accel_mps2: Linear acceleration limit [m/s^2].
        angular_rate_radps: Angular rate limit [rad/s].
        angular_accel_radps2: Angular acceleration limit [rad/s^2].
    """

    velocity_mps: float
    accel_mps2: float
    angular_rate_radps: float
    angular_accel_radps2: float


FLIGHT_MODES: dict[str, FlightMode] = {
    "nominal": FlightMode(0.2, 0.0175, 0.1745, 0.1745),
    "difficult": FlightMode(0.4, 0.02, 0.5236, 0.25),
    "quiet": FlightMode(0.02, 0.002, 0.0174, 0.0174),
    "precision": FlightMode(0.02, 0.01, 0.1745, 0.1745),
}


@dataclass(frozen=True)
class Limits:
    """Actuator and motion limits.

    Attributes:
        flight_mode: Astrobee flight mode whose figures are the defaults.
        velocity_mps: Speed limit (norm of the linear velocity) [m/s].
        accel_mps2: Linear acceleration limit [m/s^2].
        angular_rate_radps: Angular rate limit (norm) [rad/s].
        angular_accel_radps2: Angular acceleration limit [rad/s^2].
        force_body_N: Force bound per body axis (symmetric) [N]; NASA MPC bounds.
        torque_body_Nm: Torque bound per body axis (symmetric) [N m].
    """

    flight_mode: str = "nominal"
    velocity_mps: float = 0.2
    accel_mps2: float = 0.0175
    angular_rate_radps: float = 0.1745
    angular_accel_radps2: float = 0.1745
    force_body_N: tuple[float, float, float] = (0.85, 0.41, 0.41)
    torque_body_Nm: tuple[float, float, float] = (0.085, 0.041, 0.041)


PlannerName = Literal["rrt", "kpiece", "est"]
AttitudePolicy = Literal["fixed", "any"]


@dataclass(frozen=True)
class PlannerSettings:
    """Global (kinodynamic) planner settings.

    Attributes:
        planner: OMPL control planner (``rrt``, ``kpiece`` or ``est``).
        time_limit_s: Wall-time budget of one solve [s].
        waypoint_period_s: Spacing of the resampled waypoints [s] (authors: 2 s).
        seed: Seed of OMPL's random generator (> 0).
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
        bounds_min_m: Lower corner of the position bounds (default: keep-in bounds).
        bounds_max_m: Upper corner of the position bounds.
    """

    planner: PlannerName = "rrt"
    time_limit_s: float = 10.0
    waypoint_period_s: float = 2.0
    seed: int = 1
    control_duration_s: tuple[float, float] = (1.0, 6.0)
    edge_resolution_m: float = 0.08
    inflation_margin_m: float = 0.02
    force_fraction: float = 1.0
    attitude_policy: AttitudePolicy = "fixed"
    goal_velocity_tolerance_mps: float = 0.05
    velocity_weight_s: float = 5.0
    bounds_min_m: tuple[float, float, float] | None = None
    bounds_max_m: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class GammaSchedule:
    """Schedule of the information weight gamma of the local planner.

    Attributes:
        kind: ``constant``, ``step`` (levels per equal fraction of the plan),
            ``exponential`` (tau = fraction of the horizon, cut below ``cutoff``),
            ``covariance`` (gamma0 exp(-rate sigma_floor / sigma), off once
            sigma <= off_ratio sigma_floor).
        gamma0: Initial weight.
        levels: ``step``: multipliers of gamma0, one per equal fraction of the plan.
        time_constant_fraction: ``exponential``: tau as a fraction of the global
            plan duration (paper: 1/10).
        cutoff: ``exponential``: gamma/gamma0 below which gamma is set to 0.
        rate: ``covariance``: exponent factor.
        off_ratio: ``covariance``: sigma / sigma_floor at which gamma turns off.
    """

    kind: Literal["constant", "step", "exponential", "covariance"] = "exponential"
    gamma0: float = 30.0
    levels: tuple[float, ...] = (1.0, 0.8, 0.4, 0.0)
    time_constant_fraction: float = 0.1
    cutoff: float = 0.1
    rate: float = 5.0
    off_ratio: float = 2.2


@dataclass(frozen=True)
class TrackingWeights:
    """Diagonal weights of a tracking cost, by state / input group.

    Attributes:
        position: Position error weight.
        velocity: Velocity error weight.
        attitude: Attitude error weight.
        angular_velocity: Angular velocity error weight.
        force: Force input weight.
        torque: Torque input weight.
        terminal: Multiplier of the state weights at the last stage.
    """

    position: float = 10.0
    velocity: float = 5.0
    attitude: float = 1.0
    angular_velocity: float = 1.0
    force: float = 1.0
    torque: float = 1.0
    terminal: float = 100.0


@dataclass(frozen=True)
class LocalPlannerSettings:
    """Information-aware local planner (issue #5).

    Attributes:
        dt_s: Stage length [s].
        horizon_steps: Number of stages N.
        replan_period_s: Time between replans [s].
        weights: Tracking weights (Q, R, terminal).
        gamma: Information-weight schedule.
        info_criterion: ``A`` (trace), ``D`` (log det) or ``E`` (max eigenvalue) of
            the weighted CRLB.
        info_weights: Weight per parameter in the information term.
    """

    dt_s: float = 0.3
    horizon_steps: int = 40
    replan_period_s: float = 12.0
    weights: TrackingWeights = field(default_factory=TrackingWeights)
    gamma: GammaSchedule = field(default_factory=GammaSchedule)
    info_criterion: Literal["A", "D", "E"] = "A"
    info_weights: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ControllerSettings:
    """Tracking NMPC (issue #6).

    Attributes:
        rate_hz: Control rate [Hz].
        horizon_steps: Number of stages N.
        dt_s: Stage length [s].
        weights: Tracking weights.
    """

    rate_hz: float = 10.0
    horizon_steps: int = 20
    dt_s: float = 0.1
    weights: TrackingWeights = field(default_factory=TrackingWeights)


@dataclass(frozen=True)
class EstimatorSettings:
    """Parameter estimator (EKF on the inertial parameters, random walk).

    Attributes:
        parameters: Names of the estimated parameters (subset of PARAMETER_NAMES).
        initial_guess: Initial estimate of every named parameter (inertia about
            the CoM) [kg, m, kg m^2]; parameters not named keep the robot's
            nominal value.
        prior_std: Prior standard deviation per estimated parameter.
        process_noise_std: Random-walk standard deviation per parameter per update.
        chi2_gate: Innovation chi-square threshold above which a measurement is
            rejected (``inf``: no gating).
        batch_size: Measurements per batch update (authors: 30).
    """

    parameters: tuple[str, ...] = DEFAULT_ESTIMATED["granite"]
    initial_guess: dict[str, float] = field(default_factory=dict)
    prior_std: dict[str, float] = field(default_factory=dict)
    process_noise_std: dict[str, float] = field(default_factory=dict)
    chi2_gate: float = 16.27
    batch_size: int = 30


@dataclass(frozen=True)
class PayloadEvent:
    """A payload grasped or released during a run.

    Attributes:
        time_s: When [s].
        payload: URDF file of the new payload, or ``""`` to release it.
    """

    time_s: float
    payload: str


@dataclass(frozen=True)
class SimulatorSettings:
    """Truth simulator (issue #4).

    Attributes:
        rate_hz: Internal integration rate [Hz] (>= 250).
        sensor_rate_hz: Measurement rate [Hz] (Astrobee PMC / EKF: 62.5).
        position_noise_std_m: Pose measurement noise, position [m].
        attitude_noise_std_rad: Pose measurement noise, attitude [rad].
        velocity_noise_std_mps: Twist measurement noise, linear [m/s].
        angular_rate_noise_std_radps: Twist measurement noise, angular [rad/s].
        accel_noise_std_mps2: Accelerometer noise [m/s^2].
        actuator_time_constant_s: First-order lag of the wrench [s].
        force_noise_std_N: Actuator force noise [N].
        torque_noise_std_Nm: Actuator torque noise [N m].
        friction_force_N: Coulomb friction force (granite air bearing) [N].
        drag_coefficient_Nspm: Viscous drag [N s/m].
        disturbance_force_std_N: Random disturbance force [N].
        disturbance_torque_std_Nm: Random disturbance torque [N m].
        dropout_probability: Probability that a measurement is lost.
        seed: Seed of the simulator's noise.
        payload_events: Payload changes during the run.
    """

    rate_hz: float = 250.0
    sensor_rate_hz: float = 62.5
    position_noise_std_m: float = 0.001
    attitude_noise_std_rad: float = 0.002
    velocity_noise_std_mps: float = 0.001
    angular_rate_noise_std_radps: float = 0.001
    accel_noise_std_mps2: float = 0.002
    actuator_time_constant_s: float = 0.05
    force_noise_std_N: float = 0.005
    torque_noise_std_Nm: float = 0.0005
    friction_force_N: float = 0.0
    drag_coefficient_Nspm: float = 0.0
    disturbance_force_std_N: float = 0.0
    disturbance_torque_std_Nm: float = 0.0
    dropout_probability: float = 0.0
    seed: int = 0
    payload_events: tuple[PayloadEvent, ...] = ()


@dataclass(frozen=True)
class ObstacleEvent:
    """An obstacle appearing during a run (triggers a global replan).

    Attributes:
        time_s: When [s].
        obstacle: The new obstacle.
    """

    time_s: float
    obstacle: Obstacle


@dataclass(frozen=True)
class RunSettings:
    """The RATTLE loop (issue #7).

    Attributes:
        time_limit_s: Simulated time budget [s].
        model_update_period_s: Period of estimate hand-off to planner/controller [s].
        obstacle_events: Obstacles scripted to appear.
    """

    time_limit_s: float = 300.0
    model_update_period_s: float = 16.0
    obstacle_events: tuple[ObstacleEvent, ...] = ()
