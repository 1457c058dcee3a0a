"""Scenario sections -> each layer's own settings (one place for the mapping)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from rattle6d.estimation.adapters import matched_to_simulator
from rattle6d.estimation.settings import EkfSettings
from rattle6d.model.parameters import NAMES_6DOF, InertialParameters
from rattle6d.model.robot import Robot
from rattle6d.scenario import Scenario
from rattle6d.sim.settings import (
    ActuatorSettings,
    EnvironmentSettings,
    PayloadChange,
    SensorSettings,
    SimulatorSettings,
)


def simulator_settings(scenario: Scenario) -> SimulatorSettings:
    """Truth-simulator settings from the scenario's ``[simulator]`` and ``[limits]``."""
    s = scenario.simulator
    granite = scenario.mode == "granite"
    payload_changes = tuple(
        PayloadChange(ev.time_s, _spec_with_payload(scenario, ev.payload))
        for ev in s.payload_events
    )
    return SimulatorSettings(
        rate_hz=s.rate_hz,
        actuators=ActuatorSettings(
            force_limit_body_N=tuple(scenario.limits.force_body_N),
            torque_limit_body_Nm=tuple(scenario.limits.torque_body_Nm),
            time_constant_s=s.actuator_time_constant_s,
            force_noise_std_N=s.force_noise_std_N,
            torque_noise_std_Nm=s.torque_noise_std_Nm,
        ),
        sensors=SensorSettings(
            rate_hz=s.sensor_rate_hz,
            position_noise_std_m=s.position_noise_std_m,
            attitude_noise_std_rad=s.attitude_noise_std_rad,
            velocity_noise_std_mps=s.velocity_noise_std_mps,
            angular_rate_noise_std_radps=s.angular_rate_noise_std_radps,
            dropout_probability=s.dropout_probability,
        ),
        environment=EnvironmentSettings(
            coulomb_friction_N=s.friction_force_N if granite else 0.0,
            viscous_friction_Nspm=s.drag_coefficient_Nspm,
            disturbance_force_std_N=s.disturbance_force_std_N,
            disturbance_torque_std_Nm=s.disturbance_torque_std_Nm,
        ),
        payload_changes=payload_changes,
    )


def _spec_with_payload(scenario: Scenario, payload: str):
    """The scenario's robot with ``payload`` (an attachment file name, or "none")."""
    spec = scenario.robot
    if payload in ("", "none"):
        return replace(spec, payload=None,
                       attachments=tuple(a for i, a in enumerate(spec.attachments)
                                         if i != spec.payload))  # fmt: skip
    names = [a.name for a in spec.attachments]
    if payload in names:
        return replace(spec, payload=names.index(payload))
    path = spec.urdf.parent / payload
    own = tuple(a for i, a in enumerate(spec.attachments) if i != spec.payload)
    return replace(spec, attachments=(*own, path), payload=len(own))


def prior_parameters(scenario: Scenario, robot: Robot) -> InertialParameters:
    """The estimator's initial body: the scenario's guess over the robot's nominal values.

    Parameters the scenario does not name keep the value of the robot proper
    (no payload): what the robot knows of itself before the grasp.
    """
    named = robot.robot_parameters.named().copy()
    guess = scenario.estimator.initial_guess
    for i, name in enumerate(NAMES_6DOF):
        if name in guess:
            named[i] = float(guess[name])
    return InertialParameters.from_named(named)


def ekf_settings(scenario: Scenario, sim: SimulatorSettings) -> EkfSettings:
    """EKF settings: estimated set and prior from ``[estimator]``, noise matched to the sim."""
    est = scenario.estimator
    base = EkfSettings(
        estimated=tuple(est.parameters),
        prior_std={k: float(v) for k, v in est.prior_std.items()},
        random_walk_std={k: float(v) for k, v in est.process_noise_std.items()},
    )
    return matched_to_simulator(sim, base)


def start_state(scenario: Scenario) -> np.ndarray:
    """Initial truth state of CM0 in the dynamics layout of the scenario's mode."""
    st = scenario.start
    q = np.asarray(st.attitude_quat_xyzw, dtype=float)
    q = q / np.linalg.norm(q)
    rotation = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
    v_body = rotation.T @ np.asarray(st.velocity_mps, dtype=float)
    w_body = np.asarray(st.angular_velocity_body_radps, dtype=float)
    if scenario.mode == "granite":
        yaw = 2.0 * np.arctan2(q[2], q[3])
        return np.array([st.position_m[0], st.position_m[1], yaw, v_body[0], v_body[1], w_body[2]])
    return np.concatenate([np.asarray(st.position_m, dtype=float), q, v_body, w_body])
