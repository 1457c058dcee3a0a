"""Settings of the truth simulator (scenario section ``[simulator]``).

Figures without a public source (noise levels, friction, servo bandwidth) are
stated assumptions, chosen small against the Astrobee actuator authority. The
actuators saturate at :class:`rattle6d.model.limits.Limits`.
"""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.exceptions import SettingsError
from rattle6d.model.spec import RobotSpec
from rattle6d.settings import Settings, setting


@dataclass(frozen=True)
class ActuatorSettings(Settings):
    """Actuator model: first-order lag and noise (saturation at the limits).

    Attributes:
        time_constant_s: First-order lag of the applied wrench [s] (0: none).
        multiplicative_noise_std: Relative noise on each applied axis (1-sigma).
        force_noise_std_N: Additive force noise per axis [N], white per internal step.
        torque_noise_std_Nm: Additive torque noise per axis [N m], white per internal step.
    """

    time_constant_s: float = setting(0.05, ge=0.0, le=10.0)
    multiplicative_noise_std: float = setting(0.0, ge=0.0, le=1.0)
    force_noise_std_N: float = setting(0.005, ge=0.0)
    torque_noise_std_Nm: float = setting(0.0005, ge=0.0)


@dataclass(frozen=True)
class SensorSettings(Settings):
    """Localization: pose and twist of CM0 with Gaussian noise, optional dropouts.

    Attributes:
        rate_hz: Measurement rate [Hz] (Astrobee: 62.5).
        position_noise_std_m: Position noise per axis [m].
        attitude_noise_std_rad: Attitude noise per axis (rotation vector) [rad].
        velocity_noise_std_mps: Body linear-velocity noise per axis [m/s].
        angular_rate_noise_std_radps: Body angular-rate noise per axis [rad/s].
        dropout_probability: Probability that a measurement is lost (delivered invalid).
        outages: Localization outages, each ``(start_s, duration_s)``: every sample in
            ``[start, start + duration)`` is lost (a real fault, not a random dropout).
    """

    rate_hz: float = setting(62.5, gt=0.0, le=10000.0)
    position_noise_std_m: float = setting(0.001, ge=0.0)
    attitude_noise_std_rad: float = setting(0.002, ge=0.0)
    velocity_noise_std_mps: float = setting(0.001, ge=0.0)
    angular_rate_noise_std_radps: float = setting(0.001, ge=0.0)
    dropout_probability: float = setting(0.0, ge=0.0, lt=1.0)
    outages: tuple[tuple[float, float], ...] = setting((), ge=0.0, le=86400.0)

    def check(self) -> None:
        """Each outage is a (start, duration) pair."""
        for i, outage in enumerate(self.outages):
            if len(outage) != 2:
                raise SettingsError(f"outages[{i}]", "must be [start_s, duration_s]", outage)


@dataclass(frozen=True)
class EnvironmentSettings(Settings):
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

    coulomb_friction_N: float = setting(0.0, ge=0.0)
    viscous_friction_Nspm: float = setting(0.0, ge=0.0)
    angular_friction_Nmsprad: float = setting(0.0, ge=0.0)
    disturbance_force_std_N: float = setting(0.0, ge=0.0)
    disturbance_torque_std_Nm: float = setting(0.0, ge=0.0)
    disturbance_correlation_s: float = setting(1.0, gt=0.0)


@dataclass(frozen=True)
class PayloadChange:
    """From ``time_s`` on, the truth body is the one ``spec`` builds (grasp/release/swap).

    The robot proper (everything but the payload) must stay the same, so the
    body frame CM0 does not move.

    Attributes:
        time_s: When [s].
        spec: The robot with its new payload (or none).
    """

    time_s: float
    spec: RobotSpec


@dataclass(frozen=True)
class SimulatorSettings(Settings):
    """Truth simulator.

    Attributes:
        rate_hz: Internal integration rate [Hz] (>= 250; a multiple of the sensor rate).
        arm_servo_frequency_hz: Bandwidth of the joint servo holding the arm at the
            grasp pose [Hz]; none locks the arm (infinite stiffness: the composite
            rigid body of ``pin.buildReducedModel``).
        arm_servo_damping_ratio: Damping ratio of that servo.
        actuators: Actuator lag and noise.
        sensors: Localization sensor.
        environment: Friction, drag and disturbances.
        payload_changes: Scripted payload changes (scenario key ``payload_events``).
    """

    rate_hz: float = setting(250.0, ge=250.0, le=10000.0)
    arm_servo_frequency_hz: float | None = setting(20.0, gt=0.0, nullable=True)
    arm_servo_damping_ratio: float = setting(0.7, gt=0.0, le=10.0)
    actuators: ActuatorSettings = setting(factory=ActuatorSettings)
    sensors: SensorSettings = setting(factory=SensorSettings)
    environment: EnvironmentSettings = setting(factory=EnvironmentSettings)
    payload_changes: tuple[PayloadChange, ...] = setting(())

    def check(self) -> None:
        """The sensor rate divides the internal rate; the servo is slower than it."""
        ratio = self.rate_hz / self.sensors.rate_hz
        if not (ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise SettingsError(
                "rate_hz",
                f"must be an integer multiple of the sensor rate ({self.sensors.rate_hz:g} Hz)",
                self.rate_hz,
            )
        freq = self.arm_servo_frequency_hz
        if freq is not None and not freq <= self.rate_hz / 10:
            raise SettingsError(
                "arm_servo_frequency_hz",
                f"must be <= rate_hz / 10 = {self.rate_hz / 10:g} Hz (or none: locked)",
                freq,
            )
        times = [c.time_s for c in self.payload_changes]
        if times != sorted(times):
            raise SettingsError("payload_changes", "must be in time order", times)

    @property
    def steps_per_sample(self) -> int:
        """Internal steps between two sensor samples."""
        return round(self.rate_hz / self.sensors.rate_hz)


#: Settings of an ideal plant: locked arm, no lag, no actuator noise, no environment.
IDEAL = SimulatorSettings(
    arm_servo_frequency_hz=None,
    actuators=ActuatorSettings(time_constant_s=0.0, force_noise_std_N=0.0, torque_noise_std_Nm=0.0),
)
