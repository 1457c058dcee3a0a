"""Safe fallbacks of the tracking controller: shifted previous inputs, then braking."""

from __future__ import annotations

import numpy as np

from rattle6d.model.mode import ModeSpec, mode_spec


def shift_sequence(u_sequence: np.ndarray) -> np.ndarray:
    """Drop the first input of a sequence (N, nu) and repeat the last one."""
    return np.concatenate([u_sequence[1:], u_sequence[-1:]], axis=0)


def braking_input(
    mode: ModeSpec | str,
    x: np.ndarray,
    u_max: np.ndarray,
    speed_sat_mps: float,
    rate_sat_radps: float,
) -> np.ndarray:
    r"""Input opposing the body velocity and angular rate, within the box.

    .. math:: f_i = -f_{max,i}\,\mathrm{sat}(v_i / v_s), \qquad
        \tau_i = -\tau_{max,i}\,\mathrm{sat}(\omega_i / \omega_s)

    A proportional band of ``v_s`` / ``omega_s`` around rest, saturated outside it:
    it needs no parameter estimate (so it works when the estimate is NaN). A
    non-finite state gives zero input.

    Args:
        mode: The mode (state layout).
        x: Measured state.
        u_max: Symmetric input bound (nu,).
        speed_sat_mps: Speed at which the force saturates [m/s].
        rate_sat_radps: Angular rate at which the torque saturates [rad/s].

    Returns:
        The body-frame input (nu,).
    """
    mode = mode_spec(mode)
    x = np.asarray(x, dtype=float)
    nu = u_max.shape[0]
    if x.shape != (mode.nx,) or not np.all(np.isfinite(x)):
        return np.zeros(nu)
    v = x[mode.velocity]
    w = x[mode.angular_velocity]
    n_lin = v.shape[0]
    force = -u_max[:n_lin] * np.clip(v / speed_sat_mps, -1.0, 1.0)
    torque = -u_max[n_lin:] * np.clip(w / rate_sat_radps, -1.0, 1.0)
    return np.concatenate([force, torque])
