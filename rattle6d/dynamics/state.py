"""Conversions between rattle6d state vectors and Pinocchio's ``(q, v)``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.model.spec import Mode


def state_to_pin(mode: Mode, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a state into Pinocchio's root ``(q, v)`` (free-flyer or planar)."""
    x = np.asarray(x, dtype=float)
    if mode == "iss":
        return x[:7].copy(), x[7:13].copy()
    yaw = x[2]
    return np.array([x[0], x[1], np.cos(yaw), np.sin(yaw)]), x[3:6].copy()


def state_from_pin(mode: Mode, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Build a state from Pinocchio's root ``(q, v)``."""
    if mode == "iss":
        return np.concatenate([q[:7], v[:6]])
    return np.array([q[0], q[1], np.arctan2(q[3], q[2]), v[0], v[1], v[2]])


def rotation_from_quat_xyzw(q) -> np.ndarray:
    """Rotation matrix of a quaternion in Pinocchio's ``(x, y, z, w)`` order (normalised)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    return pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()


def rotation_world_body(mode: Mode, x: np.ndarray) -> np.ndarray:
    """Attitude of the body frame as a 3x3 rotation (yaw about z in 3-DOF)."""
    if mode == "granite":
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rotation_from_quat_xyzw(x[3:7])


def velocity_world(mode: Mode, x: np.ndarray) -> np.ndarray:
    """Linear velocity of CM0 in the world frame (2 or 3 components)."""
    if mode == "granite":
        return rotation_world_body(mode, x)[:2, :2] @ x[3:5]
    return rotation_world_body(mode, x) @ x[7:10]
