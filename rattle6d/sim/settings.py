"""Settings of the truth simulator (frozen dataclasses, defaults from FACTS.md).

Figures without a public source (noise levels, friction, servo bandwidth) are
stated assumptions, chosen small against the Astrobee actuator authority.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from rattle6d.exceptions import ScenarioError
from rattle6d.model.spec import RobotSpec


@dataclass(frozen=True)
class ActuatorSettings:
    """Actuator model: per-axis saturation, first-order lag, noise.

    Attributes:
        force_limit_body_N: Force bound per body axis (symmetric) [N]; NASA MPC bounds.
        torque_limit_body_Nm: Torque bound per body axis (symmetric) [N m].
        time_constant_s: First-order lag of the applied wrench [s] (0: none).
        multiplicative_noise_std: Relative noise on each applied axis (1-sigma).
        force_noise_std_N: Additive force noise per axis [N], white per internal step.
        torque_noise_std_Nm: Additive torque noise per axis [N m], white per internal step.
    """

    force_limit_body_N: tuple[float, float, float] = (0.85, 0.41, 0.41)
    torque_limit_body_Nm: tuple[float, float, float] = (0.085, 0.041, 0.041)
    time_constant_s: float = 0.05
    multiplicative_noise_std: float = 0.0
    force_noise_std_N: float = 0.005
    torque_noise_std_Nm: float = 0.0005


@dataclass(frozen=True)
class SensorSettings:
    """Localization: pose and twist of CM0 with Gaussian noise, optional dropouts.

    Attributes:
        rate_hz: Measurement rate [Hz] (Astrobee: 62.5).
        position_noise_std_m: Position noise per axis [m].
        attitude_noise_std_rad: Attitude noise per axis (rotation vector) [rad].
        velocity_noise_std_mps: Body linear-velocity noise per axis [m/s].
        angular_rate_noise_std_radps: Body angular-rate noise per axis [rad/s].
        dropout_probability: Probability that a measurement is lost (delivered invalid).
    """

    rate_hz: float = 62.5
    position_noise_std_m: float = 0.001
    attitude_noise_std_rad: float = 0.002
    velocity_noise_std_mps: float = 0.001
    angular_rate_noise_std_radps: float = 0.001
    dropout_probability: float = 0.0


@dataclass(frozen=True)
class EnvironmentSettings:
    """External forces at CM0 (body frame).

    Attributes:
        coulomb_friction_N: Granite air-bearing Coulomb friction (smoothed) [N].
        viscous_friction_Nspm: Viscous friction / drag on the linear velocity [N s/m].
        angular_friction_Nmsprad: Viscous friction on the angular rate [N m s/rad].
        disturbance_force_std_N: Random disturbance force, stationary std per axis [N].
        disturbance_torque_std_Nm: Random disturbance torque, stationary std [N m].
        disturbance_correlation_s: Correlation time of the disturbances
            (first-order Gauss-Markov) [s].
    """

    coulomb_friction_N: float = 0.0
    viscous_friction_Nspm: float = 0.0
    angular_friction_Nmsprad: float = 0.0
    disturbance_force_std_N: float = 0.0
    disturbance_torque_std_Nm: float = 0.0
    disturbance_correlation_s: float = 1.0


@dataclass(frozen=True)
class PayloadChange:
    """From ``time_s`` on, the truth body is the one ``spec`` builds (grasp/release/swap).

    The robot proper (everything but the payload) must stay the same, so the
    body frame CM0 does not move.
    """

    time_s: float
    spec: RobotSpec


@dataclass(frozen=True)
class SimulatorSettings:
    """Truth simulator.

    Attributes:
        rate_hz: Internal integration rate [Hz] (>= 250; a multiple of the sensor rate).
        arm_servo_frequency_hz: Bandwidth of the joint servo holding the arm at the
            grasp pose [Hz]; ``None`` locks the arm (infinite stiffness: the
            composite rigid body of ``pin.buildReducedModel``).
        arm_servo_damping_ratio: Damping ratio of that servo.
        actuators, sensors, environment: Sub-models.
        payload_changes: Scripted payload changes.
    """

    rate_hz: float = 250.0
    arm_servo_frequency_hz: float | None = 20.0
    arm_servo_damping_ratio: float = 0.7
    actuators: ActuatorSettings = field(default_factory=ActuatorSettings)
    sensors: SensorSettings = field(default_factory=SensorSettings)
    environment: EnvironmentSettings = field(default_factory=EnvironmentSettings)
    payload_changes: tuple[PayloadChange, ...] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz >= 250.0):
            raise ScenarioError(f"simulator rate_hz must be >= 250 Hz, got {self.rate_hz:g}")
        ratio = self.rate_hz / self.sensors.rate_hz if self.sensors.rate_hz > 0 else 0.0
        if not (ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise ScenarioError(
                f"simulator rate_hz ({self.rate_hz:g}) must be an integer multiple of the "
                f"sensor rate ({self.sensors.rate_hz:g} Hz)"
            )
        freq = self.arm_servo_frequency_hz
        if freq is not None and not (0 < freq <= self.rate_hz / 10):
            raise ScenarioError(
                f"arm_servo_frequency_hz must be in (0, rate_hz / 10 = {self.rate_hz / 10:g}] "
                f"Hz or None (locked), got {freq:g}"
            )
        if not 0 <= self.sensors.dropout_probability < 1:
            raise ScenarioError(
                "sensors.dropout_probability must be in [0, 1), got "
                f"{self.sensors.dropout_probability:g}"
            )
        if self.actuators.time_constant_s < 0:
            raise ScenarioError(
                f"actuators.time_constant_s must be >= 0, got {self.actuators.time_constant_s:g}"
            )

    @property
    def steps_per_sample(self) -> int:
        """Internal steps between two sensor samples."""
        return round(self.rate_hz / self.sensors.rate_hz)


#: Settings of an ideal plant: locked arm, no lag, no actuator noise, no environment.
IDEAL = SimulatorSettings(
    arm_servo_frequency_hz=None,
    actuators=ActuatorSettings(time_constant_s=0.0, force_noise_std_N=0.0, torque_noise_std_Nm=0.0),
)
