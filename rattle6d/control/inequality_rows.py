r"""Linear inequality rows ``l <= C du <= u`` of the condensed NMPC QP.

Two families, each one block of rows per stage:

- **speed**: the speed limit linearised along the predicted velocity ``v_k``,
  ``n_k' (v_k + S_k du) <= v_max`` with ``n_k = v_k / |v_k|`` (the state bound of the
  paper's problem (opt));
- **moment**: the torque that keeps a body force from turning the robot. With the
  centre of mass at ``c`` from CM0 (body frame), a force ``f`` at CM0 accelerates
  the robot without rotating it only with the torque ``c x f`` beside it (Newton-
  Euler about CM0 at rest: ``tau = I_O dw + m c x a``, ``f = m a``). Bounding
  ``|(c x f_k)_i| <= rho tau_max,i`` keeps the share ``1 - rho`` of each torque
  bound for the attitude however hard the force is pushed; without it a saturated
  force takes the whole torque bound and the attitude is lost.
"""

from __future__ import annotations

import numpy as np

from rattle6d.model.mode import ModeSpec


def speed_rows(
    v_pred: np.ndarray, s_vel: np.ndarray, v_max: float, v0: float, dv_per_stage: float
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``C du <= u`` of the linearised speed limit of every stage.

    Args:
        v_pred: Predicted velocities of stages 1..N at ``du = 0`` (N, n).
        s_vel: Their sensitivities to the stacked input deviation (N, n, N nu).
        v_max: Speed limit [m/s].
        v0: Speed now [m/s].
        dv_per_stage: Speed the acceleration limit removes per stage [m/s].

    Returns:
        ``(C (N, N nu), u (N,))``; a stage whose predicted velocity is ~0 gets a zero
        row (the limit holds with margin there). A stage the robot cannot have
        slowed down by (already faster than the limit) is bounded by the speed it can
        reach instead, so the QP stays feasible.
    """
    speed = np.linalg.norm(v_pred, axis=1)
    direction = np.divide(
        v_pred, speed[:, None], out=np.zeros_like(v_pred), where=speed[:, None] > 1e-9
    )
    c = np.einsum("kn,knz->kz", direction, s_vel)
    stages = np.arange(1, speed.size + 1)
    bound = np.maximum(v_max, v0 - stages * dv_per_stage)
    return c, bound - speed


def moment_matrix(mode: ModeSpec, com_body_m: np.ndarray) -> np.ndarray:
    """``M`` with ``M f = (c x f)`` on the mode's torque axes (n_ang, n_lin).

    Args:
        mode: The mode (its wrench axes: ``fx, fy, tau_z`` on granite).
        com_body_m: Centre of mass from CM0 in the body frame [m] (2 or 3 components).
    """
    c = np.zeros(3)
    c[: len(com_body_m)] = com_body_m
    skew = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    axes = np.asarray(mode.wrench_axes)
    return skew[np.ix_(axes[mode.n_lin :] - 3, axes[: mode.n_lin])]


def moment_rows(
    mode: ModeSpec,
    com_body_m: np.ndarray,
    u_bar: np.ndarray,
    torque_share_Nm: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``l <= C du <= u`` bounding the force's moment about the CoM at every stage.

    Args:
        mode: The mode.
        com_body_m: Centre of mass from CM0 (body frame) [m].
        u_bar: Inputs the QP deviates from (N, nu).
        torque_share_Nm: Bound on each torque axis's share ``rho tau_max`` (n_ang,).

    Returns:
        ``(C (N n_ang, N nu), l, u)``. ``du = -u_bar`` (no force) satisfies them, so
        the QP stays feasible.
    """
    n, nu = u_bar.shape
    m = moment_matrix(mode, com_body_m)
    n_ang = m.shape[0]
    c = np.zeros((n, n_ang, n, nu))
    stages = np.arange(n)
    c[stages, :, stages, : mode.n_lin] = m
    moment = u_bar[:, : mode.n_lin] @ m.T
    c = c.reshape(n * n_ang, n * nu)
    return c, np.ravel(-torque_share_Nm - moment), np.ravel(torque_share_Nm - moment)
