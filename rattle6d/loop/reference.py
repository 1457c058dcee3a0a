"""Sampling a local plan into the NMPC's reference window."""

from __future__ import annotations

import numpy as np

from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import velocity_world
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec


def tracking_reference(
    dynamics: FreeFlyerDynamics,
    states: np.ndarray,
    inputs: np.ndarray,
    plan_dt_s: float,
    t_in_plan_s: float,
    n: int,
    ctrl_dt_s: float,
    coast_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference ``(x_ref (n+1, nx), u_ref (n, nu))`` from now, at the controller's step.

    States are interpolated linearly between plan nodes (quaternion renormalised,
    kept in one hemisphere); inputs are held over each plan stage. Past the end of
    the plan the reference coasts for ``coast_s`` at the last state's velocity, at
    its attitude and without rotation or input (free flight: no gravity, no drag),
    then rests where the coast ends. A plan that ends on its way (the next one
    takes over there) is then not braked in the controller's last horizon; one
    ending at the goal takes ``coast_s = 0``: rest at its last state.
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
        mode = dynamics.mode
        end = states[last]
        tau = np.clip(times[beyond] - last * plan_dt_s, 0.0, coast_s)
        ext = np.tile(end, (int(beyond.sum()), 1))
        ext[:, mode.position] += tau[:, None] * velocity_world(mode, end)
        ext[:, mode.angular_velocity] = 0.0
        ext[tau >= coast_s, mode.velocity] = 0.0  # at rest once the coast is over
        x_ref[beyond] = ext
    ku = np.floor(pos[:-1]).astype(int)
    u_ref = np.zeros((n, dynamics.nu))
    inside = ku < len(inputs)
    u_ref[inside] = inputs[ku[inside]]
    return x_ref, u_ref


def stopping_state(mode: ModeSpec, x: np.ndarray, mass_kg: float, limits: Limits) -> np.ndarray:
    """Rest state where braking at 80 % of the force authority from ``x`` ends (the hold)."""
    v_world = velocity_world(mode, x)
    speed = float(np.linalg.norm(v_world))
    accel = 0.8 * min(limits.force_body_N[: mode.n_lin]) / float(mass_kg)
    rest = np.array(x, dtype=float)
    if speed > 0:
        rest[mode.position] += v_world * speed / (2 * accel)
    rest[mode.twist] = 0.0
    return rest
