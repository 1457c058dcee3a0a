"""Sampling a local plan into the NMPC's reference window."""

from __future__ import annotations

import numpy as np

from rattle6d.dynamics import FreeFlyerDynamics


def tracking_reference(
    dynamics: FreeFlyerDynamics,
    states: np.ndarray,
    inputs: np.ndarray,
    plan_dt_s: float,
    t_in_plan_s: float,
    n: int,
    ctrl_dt_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference ``(x_ref (n+1, nx), u_ref (n, nu))`` from now, at the controller's step.

    States are interpolated linearly between plan nodes (quaternion renormalised,
    kept in one hemisphere); inputs are held over each plan stage; past the end
    of the plan the last state is held at rest with zero input.
    """
    times = t_in_plan_s + ctrl_dt_s * np.arange(n + 1)
    pos = times / plan_dt_s
    last = len(states) - 1
    k = np.clip(np.floor(pos).astype(int), 0, last)
    k1 = np.minimum(k + 1, last)
    w = np.clip(pos - k, 0.0, 1.0)[:, None]
    x_ref = (1 - w) * states[k] + w * states[k1]
    if not dynamics.mode.planar:
        q = x_ref[:, 3:7]
        q /= np.linalg.norm(q, axis=1, keepdims=True)
    beyond = pos >= last
    if np.any(beyond):
        rest = states[last].copy()
        rest[dynamics.mode.twist] = 0.0
        x_ref[beyond] = rest
    ku = np.floor(pos[:-1]).astype(int)
    u_ref = np.zeros((n, dynamics.nu))
    inside = ku < len(inputs)
    u_ref[inside] = inputs[ku[inside]]
    return x_ref, u_ref
