"""Build EKF settings from other layers' settings (simulator, scenario sections)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rattle6d.estimation.settings import EkfSettings
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import NAMES_6DOF
from rattle6d.model.parameters import InertialParameters
from rattle6d.sim.actuators import wrench_limits
from rattle6d.sim.settings import SimulatorSettings


def matched_to_simulator(
    sim: SimulatorSettings, base: EkfSettings | None = None, mode: str | None = None
) -> EkfSettings:
    """EKF settings whose noise and actuator model are the simulator's nominal ones.

    Args:
        sim: The truth simulator's settings (sensor noise, actuator noise, lag, limits).
        base: Settings to start from (estimated set, priors, gate).
        mode: ``"iss"`` or ``"granite"``: with it the filter also knows the actuator
            saturation (the wrench layout differs per mode); without it
            ``base.wrench_limit`` is kept.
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
        wrench_limit=(
            base.wrench_limit if mode is None else tuple(float(v) for v in wrench_limits(a, mode))
        ),
    )


def prior_from_scenario(section, nominal: InertialParameters) -> InertialParameters:
    """The estimator's initial body: ``initial_guess`` over the robot's nominal values.

    Args:
        section: ``rattle6d.scenario.settings.EstimatorSettings``.
        nominal: Body that fills the parameters the guess does not name.
    """
    named = dict(zip(NAMES_6DOF, nominal.named(), strict=True))
    for key, value in section.initial_guess.items():
        if key not in named:
            raise EstimationError(
                f"estimator.initial_guess: unknown parameter '{key}'; "
                f"allowed: {', '.join(NAMES_6DOF)}"
            )
        named[key] = float(value)
    return InertialParameters.from_named(np.array([named[n] for n in NAMES_6DOF]))


def ekf_settings_from_scenario(section, simulator: SimulatorSettings, mode: str) -> EkfSettings:
    """Map ``scenario.estimator`` onto :class:`EkfSettings`, noise model from the simulator.

    The scenario's ``process_noise_std`` is per update (at the sensor rate); the
    EKF takes a density per sqrt(s). ``batch_size`` does not apply: this filter
    is sequential (one update per measurement).

    Args:
        section: ``rattle6d.scenario.settings.EstimatorSettings``.
        simulator: The simulator settings in use (e.g. from
            :func:`rattle6d.sim.adapters.simulator_settings_from_scenario`).
        mode: ``"iss"`` or ``"granite"``.
    """
    rate = simulator.sensors.rate_hz
    walk = {k: float(v) * np.sqrt(rate) for k, v in section.process_noise_std.items()}
    base = EkfSettings(
        estimated=tuple(section.parameters),
        prior_std={k: float(v) for k, v in section.prior_std.items()},
        random_walk_std=walk,
        chi2_gate=float(section.chi2_gate) if np.isfinite(section.chi2_gate) else 1e300,
    )
    return matched_to_simulator(simulator, base, mode=mode)
