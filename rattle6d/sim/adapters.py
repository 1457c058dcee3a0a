"""Build :class:`SimulatorSettings` from a scenario's ``[simulator]`` and ``[limits]``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from rattle6d.exceptions import ScenarioError
from rattle6d.model.spec import URDF_DIR, RobotSpec
from rattle6d.sim.settings import (
    ActuatorSettings,
    EnvironmentSettings,
    PayloadChange,
    SensorSettings,
    SimulatorSettings,
)


def _payload_spec(spec: RobotSpec, urdf: str, time_s: float) -> RobotSpec:
    """The spec after a payload event: ``urdf`` replaces the payload ('' releases it)."""
    if spec.payload is None and urdf:
        return replace(
            spec,
            attachments=(*spec.attachments, _resolve(urdf, time_s)),
            payload=len(spec.attachments),
        )
    own = tuple(p for i, p in enumerate(spec.attachments) if i != spec.payload)
    if not urdf:
        return replace(spec, attachments=own, payload=None)
    return replace(spec, attachments=(*own, _resolve(urdf, time_s)), payload=len(own))


def _resolve(urdf: str, time_s: float) -> Path:
    path = Path(urdf)
    path = path if path.is_absolute() or path.exists() else URDF_DIR / path
    if not path.exists():
        raise ScenarioError(
            f"simulator.payload_events at {time_s:g} s: payload URDF '{urdf}' not found "
            f"(absolute, relative to the working directory, or in {URDF_DIR})"
        )
    return path


def simulator_settings_from_scenario(section, limits, robot: RobotSpec) -> SimulatorSettings:
    """Map ``scenario.simulator`` (and ``scenario.limits``) onto the simulator's settings.

    Args:
        section: ``rattle6d.scenario.settings.SimulatorSettings``.
        limits: ``rattle6d.scenario.settings.Limits`` (actuator bounds).
        robot: The scenario's robot spec (payload events are relative to it).
    """
    granite = robot.mode.planar
    changes = []
    spec = robot
    for event in sorted(section.payload_events, key=lambda e: e.time_s):
        spec = _payload_spec(spec, event.payload, event.time_s)
        changes.append(PayloadChange(event.time_s, spec))
    return SimulatorSettings(
        rate_hz=section.rate_hz,
        actuators=ActuatorSettings(
            force_limit_body_N=tuple(limits.force_body_N),
            torque_limit_body_Nm=tuple(limits.torque_body_Nm),
            time_constant_s=section.actuator_time_constant_s,
            force_noise_std_N=section.force_noise_std_N,
            torque_noise_std_Nm=section.torque_noise_std_Nm,
        ),
        sensors=SensorSettings(
            rate_hz=section.sensor_rate_hz,
            position_noise_std_m=section.position_noise_std_m,
            attitude_noise_std_rad=section.attitude_noise_std_rad,
            velocity_noise_std_mps=section.velocity_noise_std_mps,
            angular_rate_noise_std_radps=section.angular_rate_noise_std_radps,
            dropout_probability=section.dropout_probability,
        ),
        environment=EnvironmentSettings(
            coulomb_friction_N=section.friction_force_N if granite else 0.0,
            viscous_friction_Nspm=section.drag_coefficient_Nspm,
            disturbance_force_std_N=section.disturbance_force_std_N,
            disturbance_torque_std_Nm=section.disturbance_torque_std_Nm,
        ),
        payload_changes=tuple(changes),
    )
