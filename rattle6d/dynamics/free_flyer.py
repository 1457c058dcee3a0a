r"""Continuous and discrete dynamics of the composite free-flyer as CasADi Functions.

Built once per (mode, parametrisation); the parameters ``theta`` are a Function
input, so one built object serves every parameter value (model/data split).

State and input layouts are those of :mod:`rattle6d.model.mode`.

Tangent-space perturbations ``dx`` (used by the EKF, FIM and NMPC) are
``[dp_world, dtheta_body, dv, dw]`` (12) in 6-DOF and plain differences in 3-DOF;
:meth:`FreeFlyerDynamics.integrate` applies one,
``q (+) dtheta = q * normalize([dtheta / 2, 1])``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.dynamics import rigid_body as rb
from rattle6d.dynamics.integrators import rk4
from rattle6d.exceptions import ParameterError
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.model.parameters import Parametrisation, to_pi_expr

#: The Functions a FreeFlyerDynamics holds, shared by every instance of one (mode, parametrisation).
_FUNCTIONS = (
    "f",
    "step",
    "step_jacobians",
    "integrate_fn",
    "difference_fn",
    "step_tangent_jacobians",
    "inverse_dynamics",
    "regressor",
)
_BUILT: dict[tuple[str, str], dict[str, ca.Function]] = {}


def quaternion_multiply(a, b):
    """Hamilton product of two quaternions in ``(x, y, z, w)`` order."""
    av, aw, bv, bw = a[0:3], a[3], b[0:3], b[3]
    return ca.vertcat(aw * bv + bw * av + ca.cross(av, bv), aw * bw - ca.dot(av, bv))


class FreeFlyerDynamics:
    r"""CasADi model of the composite body for one mode and parametrisation.

    Attributes:
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec`).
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

    def __init__(self, mode: ModeSpec | str, parametrisation: Parametrisation = "pi") -> None:
        mode = mode_spec(mode)
        if mode.planar and parametrisation == "log_cholesky":
            raise ParameterError("the 3-DOF model takes parametrisation 'pi' or 'named'")
        self.mode = mode
        self.parametrisation = parametrisation
        self.nx, self.ndx, self.nu = mode.nx, mode.ndx, mode.nu
        self.ntheta = mode.ntheta
        key = (repr(mode), parametrisation)
        if key not in _BUILT:  # the Functions are immutable: built once per process
            self._build()
            _BUILT[key] = {name: getattr(self, name) for name in _FUNCTIONS}
        for name, fn in _BUILT[key].items():
            setattr(self, name, fn)

    def _build(self) -> None:
        mode, parametrisation = self.mode, self.parametrisation
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        theta = ca.SX.sym("theta", self.ntheta)
        dt = ca.SX.sym("dt")
        dx = ca.SX.sym("dx", self.ndx)
        pi_ = to_pi_expr(theta, parametrisation)
        v = ca.SX.sym("v", mode.nv)
        a = ca.SX.sym("a", mode.nv)

        self.f = ca.Function(
            "f", [x, u, theta], [self._xdot(x, u, pi_)], ["x", "u", "theta"], ["x_dot"]
        )
        x_next = self._rk4(x, u, theta, dt)
        self.step = ca.Function(
            "step", [x, u, theta, dt], [x_next], ["x", "u", "theta", "dt"], ["x_next"]
        )
        self.step_jacobians = ca.Function(
            "step_jacobians",
            [x, u, theta, dt],
            [ca.densify(ca.jacobian(x_next, w)) for w in (x, u, theta)],
            ["x", "u", "theta", "dt"],
            ["A", "B", "G"],
        )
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
            "step_tangent_jacobians",
            [x, u, theta, dt],
            [ca.densify(j) for j in jac],
            ["x", "u", "theta", "dt"],
            ["A", "B", "G"],
        )
        if mode.planar:
            wrench = rb.planar_inverse_dynamics(v, a, pi_)
            reg = rb.planar_body_regressor(v, a)
        else:
            wrench = rb.inverse_dynamics(v, a, pi_)
            reg = rb.body_regressor(v, a)
        self.inverse_dynamics = ca.Function(
            "inverse_dynamics", [v, a, theta], [wrench], ["v", "a", "theta"], ["wrench"]
        )
        self.regressor = ca.Function("regressor", [v, a], [ca.densify(reg)], ["v", "a"], ["Y"])

    # ---- symbolic building blocks ---------------------------------------------------
    def _xdot(self, x, u, pi_):
        forward = rb.planar_forward_dynamics if self.mode.planar else rb.forward_dynamics
        return state_rate(self.mode, x, lambda v: forward(v, u, pi_))

    def _rk4(self, x, u, theta, dt):
        pi_ = to_pi_expr(theta, self.parametrisation)
        return renormalised(self.mode, rk4(lambda z: self._xdot(z, u, pi_), x, dt))

    def _integrate(self, x, dx):
        if self.mode.planar:
            return x + dx
        dq = ca.vertcat(dx[3:6] / 2, 1)
        q = quaternion_multiply(x[3:7], dq / ca.norm_2(dq))
        return ca.vertcat(x[0:3] + dx[0:3], q, x[7:13] + dx[6:12])

    def _difference(self, x0, x1):
        if self.mode.planar:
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


def state_rate(mode: ModeSpec | str, x, twist_rate):
    r"""Symbolic :math:`\dot x` (paper eq. (1)) from the pose kinematics and a twist rate.

    Args:
        mode: The mode (state layout).
        x: State.
        twist_rate: ``v -> v_dot``, the body-twist dynamics at the current input.

    The pose follows the body twist: quaternion rate in 6-DOF, yaw rate in 3-DOF.
    """
    mode = mode_spec(mode)
    v = x[mode.twist]
    if mode.planar:
        c, s = ca.cos(x[2]), ca.sin(x[2])
        p_dot = ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1])
        return ca.vertcat(p_dot, v[2], twist_rate(v))
    q = x[3:7]
    p_dot = rb.quaternion_to_rotation(q / ca.norm_2(q)) @ v[0:3]
    return ca.vertcat(p_dot, rb.quaternion_rate(q, v[3:6]), twist_rate(v))


def renormalised(mode: ModeSpec | str, x):
    """The state with its quaternion renormalised (unchanged in 3-DOF)."""
    mode = mode_spec(mode)
    if mode.planar:
        return x
    q = x[3:7]
    return ca.vertcat(x[0:3], q / ca.norm_2(q), x[7:13])
