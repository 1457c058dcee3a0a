r"""Symbolic rigid-body dynamics of the composite body, in CasADi.

Written from Pinocchio's conventions (the PyPI wheel has no CasADi bindings) and
proven equal to ``pin.aba`` / ``pin.rnea`` / ``pin.bodyRegressor`` by the tests.
Spatial vectors are Pinocchio's: motion ``(v, w)``, force ``(f, tau)``, both in the
body frame at CM0. With the dynamic parameters ``pi`` (see
:mod:`rattle6d.model.parameters`) the Newton-Euler equation of the paper's
Sec. II-A reads

.. math::
    w_{body} = \mathcal{I}(\pi)\, a + v \times^* \mathcal{I}(\pi)\, v = Y(v, a)\, \pi,
    \qquad \mathcal{I}(\pi) = \begin{bmatrix} m I_3 & -[h]_\times \\ [h]_\times & I_O
    \end{bmatrix},\ h = m c.

The 3-DOF model is the restriction to planar motion ``v = (vx, vy, 0, 0, 0, wz)``
of the same equations (rows fx, fy, tz; parameters ``[m, m cx, m cy, Izz_O]``),
which is the paper's 3-DOF form (Sec. II-A).
"""

from __future__ import annotations

import casadi as ca

from rattle6d.model.parameters import PI_PLANAR_INDEX

#: Rows / columns of a 6-vector kept by the planar restriction (vx, vy, wz).
PLANAR_AXES = (0, 1, 5)


def skew(v):
    """Cross-product matrix ``[v]_x`` of a 3-vector."""
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0)
    )


def spatial_inertia(pi_):
    """6x6 spatial inertia about CM0 from Pinocchio's 10 dynamic parameters."""
    m, h = pi_[0], pi_[1:4]
    inertia_origin = ca.vertcat(
        ca.horzcat(pi_[4], pi_[5], pi_[7]),
        ca.horzcat(pi_[5], pi_[6], pi_[8]),
        ca.horzcat(pi_[7], pi_[8], pi_[9]),
    )
    sh = skew(h)
    return ca.vertcat(ca.horzcat(m * ca.DM.eye(3), -sh), ca.horzcat(sh, inertia_origin))


def cross_force(v, force):
    r"""Spatial cross product :math:`v \times^* f` (motion acting on force)."""
    lin, ang = v[0:3], v[3:6]
    f, tau = force[0:3], force[3:6]
    return ca.vertcat(ca.cross(ang, f), ca.cross(ang, tau) + ca.cross(lin, f))


def inverse_dynamics(v, a, pi_):
    r"""Body wrench :math:`\mathcal{I} a + v \times^* \mathcal{I} v` (= ``pin.rnea``)."""
    inertia = spatial_inertia(pi_)
    return inertia @ a + cross_force(v, inertia @ v)


def forward_dynamics(v, wrench, pi_):
    r"""Body spatial acceleration :math:`\mathcal{I}^{-1}(w - v \times^* \mathcal{I} v)`."""
    inertia = spatial_inertia(pi_)
    return ca.solve(inertia, wrench - cross_force(v, inertia @ v))


def body_regressor(v, a):
    """6x10 regressor ``Y(v, a)`` with ``inverse_dynamics(v, a, pi) = Y pi``."""
    pi_ = ca.SX.sym("pi", 10)
    return ca.substitute(ca.jacobian(inverse_dynamics(v, a, pi_), pi_), pi_, ca.DM.zeros(10))


def embed_planar_parameters(pi_planar):
    """10-vector pi from the planar ``[m, m cx, m cy, Izz_O]`` (others zero)."""
    entries = [0] * 10
    for k, idx in enumerate(PI_PLANAR_INDEX):
        entries[idx] = pi_planar[k]
    return ca.vertcat(*entries)


def embed_planar_motion(v3):
    """6-vector ``(vx, vy, 0, 0, 0, wz)`` from a planar ``(vx, vy, wz)``."""
    return ca.vertcat(v3[0], v3[1], 0, 0, 0, v3[2])


def planar_inverse_dynamics(v3, a3, pi_planar):
    """Planar wrench ``(fx, fy, tz)``: rows of the 6-DOF one for planar motion."""
    w = inverse_dynamics(
        embed_planar_motion(v3), embed_planar_motion(a3), embed_planar_parameters(pi_planar)
    )
    return ca.vertcat(*(w[i] for i in PLANAR_AXES))


def planar_forward_dynamics(v3, wrench3, pi_planar):
    """Planar acceleration ``(vx', vy', wz')`` of the body frame velocities."""
    pi_ = embed_planar_parameters(pi_planar)
    v6 = embed_planar_motion(v3)
    inertia = spatial_inertia(pi_)
    bias = cross_force(v6, inertia @ v6)
    rows = list(PLANAR_AXES)
    inertia3 = inertia[rows, rows]
    return ca.solve(inertia3, wrench3 - bias[rows])


def planar_body_regressor(v3, a3):
    """3x4 restriction of the body regressor to planar motion and parameters."""
    y = body_regressor(embed_planar_motion(v3), embed_planar_motion(a3))
    return y[list(PLANAR_AXES), list(PI_PLANAR_INDEX)]


def quaternion_to_rotation(q):
    """Rotation matrix from a unit quaternion in Pinocchio's ``(x, y, z, w)`` order."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def quaternion_rate(q, omega_body):
    r"""Time derivative :math:`\dot q = \tfrac12 q \otimes (\omega, 0)` (xyzw order)."""
    qv, qw = q[0:3], q[3]
    return 0.5 * ca.vertcat(qw * omega_body + ca.cross(qv, omega_body), -ca.dot(qv, omega_body))
