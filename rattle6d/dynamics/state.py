"""Conversions between rattle6d state vectors and Pinocchio's ``(q, v)``, and pose helpers."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.model.mode import ModeSpec, mode_spec


def state_to_pin(mode: ModeSpec | str, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a state into Pinocchio's root ``(q, v)`` (free-flyer or planar)."""
    mode = mode_spec(mode)
    x = np.asarray(x, dtype=float)
    if mode.planar:
        yaw = x[2]
        return np.array([x[0], x[1], np.cos(yaw), np.sin(yaw)]), x[3:6].copy()
    return x[:7].copy(), x[7:13].copy()


def state_from_pin(mode: ModeSpec | str, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Build a state from Pinocchio's root ``(q, v)``."""
    mode = mode_spec(mode)
    if mode.planar:
        return np.array([q[0], q[1], np.arctan2(q[3], q[2]), v[0], v[1], v[2]])
    return np.concatenate([q[:7], v[:6]])


def rotation_from_quat_xyzw(q) -> np.ndarray:
    """Rotation matrix of a quaternion in Pinocchio's ``(x, y, z, w)`` order (normalised)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    return pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()


def quat_xyzw_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix."""
    q = pin.Quaternion(np.asarray(rotation, dtype=float))
    return np.array([q.x, q.y, q.z, q.w])


def rotation_world_body(mode: ModeSpec | str, x: np.ndarray) -> np.ndarray:
    """Attitude of the body frame as a 3x3 rotation (yaw about z in 3-DOF)."""
    mode = mode_spec(mode)
    if mode.planar:
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rotation_from_quat_xyzw(x[3:7])


def velocity_world(mode: ModeSpec | str, x: np.ndarray) -> np.ndarray:
    """Linear velocity of CM0 in the world frame (2 or 3 components)."""
    mode = mode_spec(mode)
    rot = rotation_world_body(mode, x)[: mode.n_lin, : mode.n_lin]
    return rot @ np.asarray(x, dtype=float)[mode.velocity]


def position3(mode: ModeSpec | str, x: np.ndarray, z_plane_m: float = 0.0) -> np.ndarray:
    """Position of CM0 in 3-D (the table plane height in 3-DOF) [m]."""
    mode = mode_spec(mode)
    p = np.asarray(x, dtype=float)[mode.position]
    return np.array([p[0], p[1], z_plane_m]) if mode.planar else p.copy()
