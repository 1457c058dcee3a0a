"""Conversions between rattle6d state vectors and Pinocchio's ``(q, v)``."""

from __future__ import annotations

import numpy as np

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
