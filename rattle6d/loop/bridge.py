"""Scenario -> the loop's initial truth state (the layers' own adapters map the rest)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.scenario import Scenario


def start_state(scenario: Scenario) -> np.ndarray:
    """Initial truth state of CM0 in the dynamics layout of the scenario's mode."""
    st = scenario.start
    q = np.asarray(st.attitude_quat_xyzw, dtype=float)
    q = q / np.linalg.norm(q)
    rotation = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
    v_body = rotation.T @ np.asarray(st.velocity_mps, dtype=float)
    w_body = np.asarray(st.angular_velocity_body_radps, dtype=float)
    if scenario.mode.planar:
        yaw = 2.0 * np.arctan2(q[2], q[3])
        return np.array([st.position_m[0], st.position_m[1], yaw, v_body[0], v_body[1], w_body[2]])
    return np.concatenate([np.asarray(st.position_m, dtype=float), q, v_body, w_body])
