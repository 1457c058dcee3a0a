r"""Continuous and discrete dynamics of the composite free-flyer as CasADi Functions.

Built once per (mode, parametrisation); the parameters ``theta`` are a Function
input, so one built object serves every parameter value (model/data split).

State and input layouts (body frame at CM0):

* ``"iss"`` (6-DOF): ``x = [p_world (3), q_xyzw (4), v_body (3), w_body (3)]`` — the
  same as Pinocchio's free-flyer ``(q, v)``; ``u = [f_body (3), tau_body (3)]``.
* ``"granite"`` (3-DOF): ``x = [x, y, yaw, vx_body, vy_body, wz]`` (the planar
  joint's ``v``), ``u = [fx_body, fy_body, tau_z]``.

Tangent-space perturbations ``dx`` (used by the EKF, FIM and NMPC) are
``[dp_world, dtheta_body, dv, dw]`` (12) for ``"iss"`` and plain differences for
``"granite"``; :meth:`FreeFlyerDynamics.integrate` applies one,
``q (+) dtheta = q * normalize([dtheta / 2, 1])``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rattle6d.dynamics import rigid_body as rb
from rattle6d.model.parameters import Parametrisation, to_pi_expr
from rattle6d.model.spec import Mode

NX = {"iss": 13, "granite": 6}
NDX = {"iss": 12, "granite": 6}
NU = {"iss": 6, "granite": 3}


def quaternion_multiply(a, b):
    """Hamilton product of two quaternions in ``(x, y, z, w)`` order."""
    av, aw, bv, bw = a[0:3], a[3], b[0:3], b[3]
    return ca.vertcat(aw * bv + bw * av + ca.cross(av, bv), aw * bw - ca.dot(av, bv))


@dataclass(frozen=True)
class Layout:
    """Index ranges of a state vector."""

    position: slice
    attitude: slice
    velocity: slice
    angular_velocity: slice


LAYOUT = {
    "iss": Layout(slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13)),
    "granite": Layout(slice(0, 2), slice(2, 3), slice(3, 5), slice(5, 6)),
}


class FreeFlyerDynamics:
    r"""CasADi model of the composite body for one mode and parametrisation.

    Attributes:
        mode: ``"iss"`` or ``"granite"``.
        parametrisation: How ``theta`` is given: ``"pi"`` (Pinocchio's dynamic
            parameters; the 4-vector ``[m, m cx, m cy, Izz_O]`` in 3-DOF),
            ``"named"`` (``[m, cx, cy, Izz]`` in 3-DOF, all 10 in 6-DOF) or
            ``"log_cholesky"`` (6-DOF only).
        nx, ndx, nu, ntheta: Sizes of state, tangent, input and parameters.
        f: ``f(x, u, theta) -> x_dot`` (paper eq. (1), noise-free).
        step: ``step(x, u, theta, dt) -> x_next``, RK4, quaternion renormalised.
        step_jacobians: ``(x, u, theta, dt) -> (A, B, G)`` = d step / d (x, u, theta)
            in the embedding coordinates.
        step_tangent_jacobians: Same in tangent coordinates: ``A`` (ndx x ndx),
            ``B`` (ndx x nu), ``G`` (ndx x ntheta), with perturbations applied by
            :meth:`integrate` at ``x`` and measured by :meth:`difference` at
            ``x_next``.
        inverse_dynamics: ``(v, a, theta) -> wrench`` in the body frame.
        regressor: ``(v, a) -> Y`` with ``wrench = Y pi`` (6x10 or 3x4), = Pinocchio's.
        integrate_fn / difference_fn: Manifold ``x (+) dx`` and ``x1 (-) x0`` Functions.
    """

    def __init__(self, mode: Mode, parametrisation: Parametrisation = "pi") -> None:
        if mode not in NX:
            raise ValueError(f"unknown mode {mode!r}; allowed: 'iss', 'granite'")
        if mode == "granite" and parametrisation == "log_cholesky":
            raise ValueError("the 3-DOF model takes parametrisation 'pi' or 'named'")
        self.mode = mode
        self.parametrisation = parametrisation
        self.nx, self.ndx, self.nu = NX[mode], NDX[mode], NU[mode]
        self.ntheta = 4 if mode == "granite" else 10
        self.layout = LAYOUT[mode]

        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        theta = ca.SX.sym("theta", self.ntheta)
        dt = ca.SX.sym("dt")
        dx = ca.SX.sym("dx", self.ndx)
        pi_ = to_pi_expr(theta, parametrisation)
        nv = 6 if mode == "iss" else 3
        v = ca.SX.sym("v", nv)
        a = ca.SX.sym("a", nv)

        self.f = ca.Function("f", [x, u, theta], [self._xdot(x, u, pi_)], ["x", "u", "theta"],
                             ["x_dot"])  # fmt: skip
        x_next = self._rk4(x, u, theta, dt)
        self.step = ca.Function("step", [x, u, theta, dt], [x_next],
                                ["x", "u", "theta", "dt"], ["x_next"])  # fmt: skip
        self.step_jacobians = ca.Function(
            "step_jacobians", [x, u, theta, dt],
            [ca.densify(ca.jacobian(x_next, w)) for w in (x, u, theta)],
            ["x", "u", "theta", "dt"], ["A", "B", "G"],
        )  # fmt: skip
        x_int = self._integrate(x, dx)
        self.integrate_fn = ca.Function("integrate", [x, dx], [x_int], ["x", "dx"], ["x_plus"])
        x1 = ca.SX.sym("x1", self.nx)
        self.difference_fn = ca.Function(
            "difference", [x, x1], [self._difference(x, x1)], ["x0", "x1"], ["dx"]
        )
        # Tangent Jacobians: perturb x by dx, measure the result at step(x) with (-).
        x_ref_next = ca.SX.sym("x_ref_next", self.nx)
        pert = self._difference(x_ref_next, self._rk4(x_int, u, theta, dt))
        zero = ca.DM.zeros(self.ndx)
        jac = [ca.substitute(ca.jacobian(pert, w), dx, zero) for w in (dx, u, theta)]
        jac = [ca.substitute(j, x_ref_next, x_next) for j in jac]
        self.step_tangent_jacobians = ca.Function(
            "step_tangent_jacobians", [x, u, theta, dt], [ca.densify(j) for j in jac],
            ["x", "u", "theta", "dt"], ["A", "B", "G"],
        )  # fmt: skip
        if mode == "iss":
            wrench = rb.inverse_dynamics(v, a, pi_)
            reg = rb.body_regressor(v, a)
        else:
            wrench = rb.planar_inverse_dynamics(v, a, pi_)
            reg = rb.planar_body_regressor(v, a)
        self.inverse_dynamics = ca.Function("inverse_dynamics", [v, a, theta], [wrench],
                                            ["v", "a", "theta"], ["wrench"])  # fmt: skip
        self.regressor = ca.Function("regressor", [v, a], [ca.densify(reg)], ["v", "a"], ["Y"])

    # ---- symbolic building blocks ---------------------------------------------------
    def _xdot(self, x, u, pi_):
        if self.mode == "iss":
            q, v = x[3:7], x[7:13]
            qn = q / ca.norm_2(q)
            p_dot = rb.quaternion_to_rotation(qn) @ v[0:3]
            return ca.vertcat(p_dot, rb.quaternion_rate(q, v[3:6]), rb.forward_dynamics(v, u, pi_))
        yaw, v3 = x[2], x[3:6]
        c, s = ca.cos(yaw), ca.sin(yaw)
        p_dot = ca.vertcat(c * v3[0] - s * v3[1], s * v3[0] + c * v3[1])
        return ca.vertcat(p_dot, v3[2], rb.planar_forward_dynamics(v3, u, pi_))

    def _rk4(self, x, u, theta, dt):
        pi_ = to_pi_expr(theta, self.parametrisation)
        k1 = self._xdot(x, u, pi_)
        k2 = self._xdot(x + dt / 2 * k1, u, pi_)
        k3 = self._xdot(x + dt / 2 * k2, u, pi_)
        k4 = self._xdot(x + dt * k3, u, pi_)
        x_next = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if self.mode == "iss":
            q = x_next[3:7]
            x_next = ca.vertcat(x_next[0:3], q / ca.norm_2(q), x_next[7:13])
        return x_next

    def _integrate(self, x, dx):
        if self.mode == "granite":
            return x + dx
        dq = ca.vertcat(dx[3:6] / 2, 1)
        q = quaternion_multiply(x[3:7], dq / ca.norm_2(dq))
        return ca.vertcat(x[0:3] + dx[0:3], q, x[7:13] + dx[6:12])

    def _difference(self, x0, x1):
        if self.mode == "granite":
            return x1 - x0
        q0, q1 = x0[3:7], x1[3:7]
        q0_inv = ca.vertcat(-q0[0:3], q0[3])
        rel = quaternion_multiply(q0_inv, q1)
        sign = ca.if_else(rel[3] >= 0, 1, -1)
        # Inverse of the (+) map: dtheta = 2 vec / w (exact inverse, no log singularity).
        dtheta = 2 * sign * rel[0:3] / (sign * rel[3])
        return ca.vertcat(x1[0:3] - x0[0:3], dtheta, x1[7:13] - x0[7:13])

    # ---- numeric conveniences ---------------------------------------------------------
    def integrate(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """``x (+) dx`` as a numpy array."""
        return np.asarray(self.integrate_fn(x, dx)).ravel()

    def difference(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        """Tangent ``dx`` with ``x0 (+) dx = x1`` as a numpy array."""
        return np.asarray(self.difference_fn(x0, x1)).ravel()

    def step_numeric(self, x, u, theta, dt: float) -> np.ndarray:
        """One RK4 step as a numpy array."""
        return np.asarray(self.step(x, u, theta, dt)).ravel()
