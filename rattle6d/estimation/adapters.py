"""Build EKF settings from other layers' settings (simulator, scenario sections)."""

from __future__ import annotations

from dataclasses import replace

from rattle6d.estimation.settings import EkfSettings
from rattle6d.sim.actuators import wrench_limits
from rattle6d.sim.settings import SimulatorSettings


def matched_to_simulator(
    sim: SimulatorSettings, mode: str, base: EkfSettings | None = None
) -> EkfSettings:
    """EKF settings whose noise and actuator model are the simulator's nominal ones.

    Args:
        sim: The truth simulator's settings (sensor noise, actuator noise, lag, limits).
        mode: ``"iss"`` or ``"granite"`` (for the wrench layout of the limits).
        base: Settings to start from (estimated set, priors, gate).
    """
    base = base or EkfSettings()
    a, s = sim.actuators, sim.sensors
    return replace(
        base,
        velocity_noise_std_mps=s.velocity_noise_std_mps,
        angular_rate_noise_std_radps=s.angular_rate_noise_std_radps,
        force_noise_std_N=a.force_noise_std_N,
        torque_noise_std_Nm=a.torque_noise_std_Nm,
        multiplicative_noise_std=a.multiplicative_noise_std,
        wrench_noise_correlation_s=1.0 / sim.rate_hz,
        actuator_time_constant_s=a.time_constant_s,
        wrench_limit=tuple(float(v) for v in wrench_limits(a, mode)),
    )
