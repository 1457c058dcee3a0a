r"""Discrete twist dynamics of the composite body in the filter's coordinates.

The body-frame twist of a free rigid body (no gravity: ISS, or the granite table
that carries it) evolves independently of the pose, so the EKF and the FIM need
only the twist block of the discrete dynamics (paper eq. (1)). It is written here
in closed form about the CoM, which is ~10x cheaper than a symbolic 6x6 solve
(the tests prove it equal to :class:`~rattle6d.dynamics.FreeFlyerDynamics`):

.. math::
    \dot\omega = I_{CM}^{-1}\big(\tau_O - c\times f - \omega\times I_{CM}\omega\big),\quad
    a_O = f/m - \dot\omega\times c - \omega\times(\omega\times c),\quad
    \dot v = a_O - \omega\times v,

(FACTS.md "Dynamics"; planar: the restriction to ``vx, vy, wz``), integrated by
RK4 over one step:

.. math:: \nu_{k+1} = \phi(\nu_k, u_k, \eta, \Delta t), \quad
    A = \partial\phi/\partial\nu,\ B = \partial\phi/\partial u,\ G = \partial\phi/\partial\eta.

Everything is one CasADi Function built once; ``eta`` and ``dt`` are inputs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.estimation.coordinates import ParameterCoordinates


def _inverse3(mat):
    """Explicit inverse of a symbolic 3x3 matrix (adjugate / determinant)."""
    a = [[mat[i, j] for j in range(3)] for i in range(3)]
    cof = [[a[(i + 1) % 3][(j + 1) % 3] * a[(i + 2) % 3][(j + 2) % 3]
            - a[(i + 1) % 3][(j + 2) % 3] * a[(i + 2) % 3][(j + 1) % 3] for j in range(3)]
           for i in range(3)]  # fmt: skip
    det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2]
    return ca.vertcat(*(ca.horzcat(*(cof[j][i] / det for j in range(3))) for i in range(3)))


def twist_rate_expr(mode: str, v, u, named):
    """Body-frame twist derivative from named parameters (CasADi expression).

    Args:
        mode: ``"iss"`` (``v = (v_body, w_body)``, ``u = (f_body, tau_body)`` at CM0,
            ``named`` = ``NAMES_6DOF``) or ``"granite"`` (``(vx, vy, wz)``,
            ``(fx, fy, tz)``, ``named`` = ``[m, cx, cy, Izz]``).
        v: Body twist at CM0.
        u: Body wrench at CM0.
        named: Named parameters (inertia about the CoM).
    """
    if mode == "granite":
        m, cx, cy, izz = named[0], named[1], named[2], named[3]
        fx, fy, tz = u[0], u[1], u[2]
        w = v[2]
        wdot = (tz - (cx * fy - cy * fx)) / izz
        ax = fx / m + wdot * cy + w**2 * cx
        ay = fy / m - wdot * cx + w**2 * cy
        return ca.vertcat(ax + w * v[1], ay - w * v[0], wdot)
    m, c = named[0], named[1:4]
    ixx, iyy, izz, ixy, ixz, iyz = (named[i] for i in range(4, 10))
    inertia = ca.vertcat(
        ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz)
    )
    lin, w = v[0:3], v[3:6]
    f, tau = u[0:3], u[3:6]
    wdot = _inverse3(inertia) @ (tau - ca.cross(c, f) - ca.cross(w, inertia @ w))
    a_origin = f / m - ca.cross(wdot, c) - ca.cross(w, ca.cross(w, c))
    return ca.vertcat(a_origin - ca.cross(w, lin), wdot)


class TwistModel:
    """Symbolic twist step and its Jacobians for one coordinate system.

    Args:
        coordinates: The filter's parameter coordinates (mode and estimated subset).

    Attributes:
        nv: Twist size (6 or 3); ``nu``: wrench size; ``np_``: number of coordinates.
        rate_fn: ``(v, u, eta) -> v_dot``.
        step_fn: ``(v, u, eta, dt) -> v_next`` (RK4).
        jacobians_fn: ``(v, u, eta, dt) -> (v_next, A, B, G)``.
    """

    def __init__(self, coordinates: ParameterCoordinates):
        mode = coordinates.mode
        self.coordinates = coordinates
        self.mode = mode
        self.nv = self.nu = 6 if mode == "iss" else 3
        self.np_ = coordinates.size
        v = ca.SX.sym("v", self.nv)
        u = ca.SX.sym("u", self.nu)
        eta = ca.SX.sym("eta", self.np_)
        dt = ca.SX.sym("dt")
        named = coordinates.to_named_fn(eta)
        self.rate_fn = ca.Function("twist_rate", [v, u, eta],
                                   [twist_rate_expr(mode, v, u, named)])  # fmt: skip

        def rate(vv):
            return twist_rate_expr(mode, vv, u, named)

        k1 = rate(v)
        k2 = rate(v + dt / 2 * k1)
        k3 = rate(v + dt / 2 * k2)
        k4 = rate(v + dt * k3)
        v_next = v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.step_fn = ca.Function("twist_step", [v, u, eta, dt], [v_next],
                                   ["v", "u", "eta", "dt"], ["v_next"])  # fmt: skip
        # One Jacobian w.r.t. the stacked inputs, split afterwards: ~40 % fewer
        # operations than three separate ones (shared sweeps), plus CSE.
        jac = ca.jacobian(v_next, ca.vertcat(v, u, eta))
        nv, nu = self.nv, self.nu
        blocks = [jac[:, :nv], jac[:, nv : nv + nu], jac[:, nv + nu :]]
        self.jacobians_fn = ca.Function(
            "twist_step_jacobians", [v, u, eta, dt], [v_next] + [ca.densify(b) for b in blocks],
            ["v", "u", "eta", "dt"], ["v_next", "A", "B", "G"], {"cse": True},
        )  # fmt: skip

    def step(self, v: np.ndarray, u: np.ndarray, eta: np.ndarray, dt_s: float) -> np.ndarray:
        """Numeric twist step."""
        return np.asarray(self.step_fn(v, u, eta, dt_s)).ravel()

    def jacobians(self, v, u, eta, dt_s: float):
        """Numeric ``(v_next, A, B, G)`` as numpy arrays."""
        out = self.jacobians_fn(v, u, eta, dt_s)
        return (np.asarray(out[0]).ravel(), *(np.asarray(o) for o in out[1:]))
