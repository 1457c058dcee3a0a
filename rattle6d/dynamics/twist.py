r"""Closed-form body-twist dynamics about the CoM (paper eq. (1), twist block).

The body-frame twist of a free rigid body (no gravity) evolves independently of
the pose:

.. math::
    \dot\omega = I_{CM}^{-1}\big(\tau_O - c\times f - \omega\times I_{CM}\omega\big),\quad
    a_O = f/m - \dot\omega\times c - \omega\times(\omega\times c),\quad
    \dot v = a_O - \omega\times v,

with the wrench :math:`(f, \tau_O)` at CM0 and the CoM offset :math:`c`; in 3-DOF
its restriction to ``vx, vy, wz``. About 10x cheaper than a symbolic 6x6 solve;
the tests prove it equal to :class:`~rattle6d.dynamics.FreeFlyerDynamics`.
"""

from __future__ import annotations

import casadi as ca

from rattle6d.model.mode import ModeSpec, mode_spec


def _inverse3(mat):
    """Explicit inverse of a symbolic 3x3 matrix (adjugate / determinant)."""
    a = [[mat[i, j] for j in range(3)] for i in range(3)]
    cof = [
        [
            a[(i + 1) % 3][(j + 1) % 3] * a[(i + 2) % 3][(j + 2) % 3]
            - a[(i + 1) % 3][(j + 2) % 3] * a[(i + 2) % 3][(j + 1) % 3]
            for j in range(3)
        ]
        for i in range(3)
    ]
    det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2]
    return ca.vertcat(*(ca.horzcat(*(cof[j][i] / det for j in range(3))) for i in range(3)))


def twist_rate_expr(mode: ModeSpec | str, v, u, named):
    """Body-frame twist derivative from named parameters (CasADi expression).

    Args:
        mode: 6-DOF (``v = (v_body, w_body)``, ``u = (f_body, tau_body)`` at CM0,
            ``named`` = ``NAMES_6DOF``) or 3-DOF (``(vx, vy, wz)``, ``(fx, fy, tz)``,
            ``named`` = ``[m, cx, cy, Izz]``).
        v: Body twist at CM0.
        u: Body wrench at CM0.
        named: Named parameters (inertia about the CoM).
    """
    mode = mode_spec(mode)
    if mode.planar:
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
