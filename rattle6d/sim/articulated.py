r"""The plant's RK4 step as one CasADi Function, built from the Pinocchio model.

Featherstone's articulated-body algorithm (*Rigid Body Dynamics Algorithms*,
2008, Table 7.1) and the joints' Lie-group integration, written in CasADi SX
on the Pinocchio model's own data (joint placements, link inertias in the joint
frames, joint types and axes) and in its conventions: spatial vectors linear part
first, a free-flyer's or planar joint's velocity in its own frame, ``integrate``
as :math:`q \oplus v` (:math:`M_0 \exp(v)` on SE(3) or SE(2)). It computes what
``pin.aba`` and ``pin.integrate`` compute (to 1e-12 in the tests), so Pinocchio
stays the source of the robot; compiled once per robot into the solver store, a
truth step is one call instead of four ``pin.aba`` and the RK4 algebra in numpy.

Joints handled: free-flyer and planar roots, revolute and prismatic joints
(axis-aligned or not). A model with any other joint keeps the numpy step.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from rattle6d.dynamics.rigid_body import quaternion_to_rotation, skew, spatial_inertia
from rattle6d.solver_store import discard, stored_library

__all__ = ["StepFunction", "supported"]

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")
_ROOTS = ("JointModelFreeFlyer", "JointModelPlanar")


def supported(model: pin.Model) -> bool:
    """Whether every joint of ``model`` is one this module writes in CasADi."""
    kinds = [j.shortname() for j in model.joints[1:]]
    return all(k in _REVOLUTE + _PRISMATIC or (k in _ROOTS and i == 0) for i, k in enumerate(kinds))


def _motion_cross(v: ca.SX) -> ca.SX:
    """``v x`` on motions (6x6), linear part first."""
    wx, vx = skew(v[3:]), skew(v[:3])
    return ca.vertcat(ca.horzcat(wx, vx), ca.horzcat(ca.SX.zeros(3, 3), wx))


def _force_cross(v: ca.SX) -> ca.SX:
    """``v x*`` on forces (6x6): minus the transpose of the motion cross."""
    return -_motion_cross(v).T


def _inverse_action(rot, trans) -> ca.SX:
    """Matrix of ``M.actInv`` on motions for ``M = (rot, trans)``: parent to child."""
    rt = rot.T
    return ca.vertcat(ca.horzcat(rt, -rt @ skew(trans)), ca.horzcat(ca.SX.zeros(3, 3), rt))


def _rotation(axis: np.ndarray, cos, sin) -> ca.SX:
    k = ca.DM(np.outer(axis, axis))
    return cos * ca.DM.eye(3) + sin * ca.DM(pin.skew(axis)) + (1 - cos) * k


def _spd_solve(d: ca.SX, b: ca.SX) -> ca.SX:
    """``d^-1 b`` for a small symmetric positive definite ``d`` (unrolled Cholesky)."""
    n = d.shape[0]
    low = ca.SX.zeros(n, n)
    for j in range(n):
        low[j, j] = ca.sqrt(d[j, j] - sum((low[j, k] ** 2 for k in range(j)), ca.SX(0)))
        for i in range(j + 1, n):
            acc = d[i, j] - sum((low[i, k] * low[j, k] for k in range(j)), ca.SX(0))
            low[i, j] = acc / low[j, j]
    y = ca.SX.zeros(n, 1)
    for i in range(n):
        y[i] = (b[i] - sum((low[i, k] * y[k] for k in range(i)), ca.SX(0))) / low[i, i]
    x = ca.SX.zeros(n, 1)
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((low[k, i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / low[i, i]
    return x


class _Joint:
    """One joint's kind, axis, motion subspace and fixed placement."""

    def __init__(self, model: pin.Model, i: int):
        joint = model.joints[i]
        self.kind = joint.shortname()
        self.iq, self.iv, self.nq, self.nv = joint.idx_q, joint.idx_v, joint.nq, joint.nv
        self.parent = model.parents[i]
        placement = model.jointPlacements[i]
        self.rot_p, self.trans_p = placement.rotation.copy(), placement.translation.copy()
        data = joint.createData()
        joint.calc(data, pin.neutral(model))
        self.subspace = np.array(data.S, dtype=float).reshape(6, -1)  # constant for these joints
        self.axis = np.zeros(3)
        if self.kind in _REVOLUTE:
            self.axis = self.subspace[3:, 0]
        elif self.kind in _PRISMATIC:
            self.axis = self.subspace[:3, 0]

    def transform(self, q: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Joint motion ``(R, p)`` of the joint's frame in its placement frame."""
        qi = q[self.iq : self.iq + self.nq]
        if self.kind == "JointModelFreeFlyer":
            return quaternion_to_rotation(qi[3:7]), qi[:3]
        if self.kind == "JointModelPlanar":
            c, s = qi[2], qi[3]
            rot = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
            return rot, ca.vertcat(qi[0], qi[1], 0)
        if self.kind in _REVOLUTE:
            return _rotation(self.axis, ca.cos(qi[0]), ca.sin(qi[0])), ca.SX.zeros(3, 1)
        return ca.SX(ca.DM.eye(3)), ca.DM(self.axis) * qi[0]

    def placement(self, q: ca.SX) -> tuple[ca.SX, ca.SX]:
        """``(R, p)`` of the joint's frame in its parent's (placement times motion)."""
        rot_j, trans_j = self.transform(q)
        rot_p = ca.DM(self.rot_p)
        return rot_p @ rot_j, ca.DM(self.trans_p) + rot_p @ trans_j


def _joints(model: pin.Model) -> list[_Joint]:
    return [_Joint(model, i) for i in range(1, model.njoints)]


def aba(joints: list[_Joint], nv: int, q: ca.SX, v: ca.SX, tau: ca.SX, params: ca.SX) -> ca.SX:
    """Joint accelerations of the tree (no gravity), as ``pin.aba``.

    Args:
        joints: The tree's joints in Pinocchio's order.
        nv: Size of ``v``.
        q: Configuration.
        v: Velocity.
        tau: Joint forces.
        params: The links' dynamic parameters, ten per joint (``pin.Inertia.toDynamicParameters``).
    """
    n = len(joints)
    x_inv, vel, bias, ia, pa, sub = [], [], [], [], [], []
    for k, j in enumerate(joints):
        rot, trans = j.placement(q)
        xi = _inverse_action(rot, trans)
        s = ca.DM(j.subspace)
        v_joint = s @ v[j.iv : j.iv + j.nv]
        if j.parent == 0:
            vi, ci = v_joint, ca.SX.zeros(6, 1)  # the root's parent is at rest
        else:
            vi = xi @ vel[j.parent - 1] + v_joint
            ci = _motion_cross(vi) @ v_joint
        inertia = spatial_inertia(params[10 * k : 10 * k + 10])
        x_inv.append(xi)
        vel.append(vi)
        bias.append(ci)
        ia.append(inertia)
        pa.append(_force_cross(vi) @ (inertia @ vi))
        sub.append(s)
    u_, d_, uu = [None] * n, [None] * n, [None] * n
    for k in reversed(range(n)):
        j, s = joints[k], sub[k]
        u_[k] = ia[k] @ s
        d_[k] = s.T @ u_[k]
        uu[k] = tau[j.iv : j.iv + j.nv] - s.T @ pa[k]
        if j.parent > 0:
            gain = u_[k] / d_[k]  # one degree of freedom: D is a scalar
            ia_a = ia[k] - gain @ u_[k].T
            pa_a = pa[k] + ia_a @ bias[k] + gain * uu[k]
            p = j.parent - 1
            ia[p] = ia[p] + x_inv[k].T @ ia_a @ x_inv[k]
            pa[p] = pa[p] + x_inv[k].T @ pa_a
    acc, out = [None] * n, ca.SX.zeros(nv, 1)
    for k, j in enumerate(joints):
        a_in = bias[k] if j.parent == 0 else x_inv[k] @ acc[j.parent - 1] + bias[k]
        rhs = uu[k] - u_[k].T @ a_in
        qdd = _spd_solve(d_[k], rhs) if j.nv > 1 else rhs / d_[k]
        out[j.iv : j.iv + j.nv] = qdd
        acc[k] = a_in + sub[k] @ qdd
    return out


def _small(theta2, exact, taylor):
    return ca.if_else(theta2 < 1e-8, taylor, exact)


def integrate(joints: list[_Joint], q: ca.SX, dv: ca.SX) -> ca.SX:
    """``q ⊕ dv`` joint by joint, as ``pin.integrate``."""
    out = []
    for j in joints:
        qi, vi = q[j.iq : j.iq + j.nq], dv[j.iv : j.iv + j.nv]
        if j.kind == "JointModelFreeFlyer":
            out.append(_integrate_se3(qi, vi))
        elif j.kind == "JointModelPlanar":
            out.append(_integrate_se2(qi, vi))
        else:
            out.append(qi + vi)
    return ca.vertcat(*out)


def _integrate_se3(qi: ca.SX, vi: ca.SX) -> ca.SX:
    w, lin = vi[3:], vi[:3]
    t2 = ca.dot(w, w)
    th = ca.sqrt(ca.if_else(t2 < 1e-8, 1.0, t2))  # safe in the branch not taken
    half_sinc = _small(t2, ca.sin(0.5 * th) / th, 0.5 - t2 / 48)
    c1 = _small(t2, (1 - ca.cos(th)) / t2, 0.5 - t2 / 24)
    c2 = _small(t2, (th - ca.sin(th)) / (t2 * th), 1.0 / 6 - t2 / 120)
    wx = skew(w)
    trans = lin + c1 * (wx @ lin) + c2 * (wx @ (wx @ lin))
    rot0 = quaternion_to_rotation(qi[3:7])
    p_next = qi[:3] + rot0 @ trans
    e = ca.vertcat(half_sinc * w, ca.cos(0.5 * ca.sqrt(t2)))
    x0, y0, z0, w0 = qi[3], qi[4], qi[5], qi[6]
    x1, y1, z1, w1 = e[0], e[1], e[2], e[3]
    quat = ca.vertcat(
        w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
        w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
        w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
        w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
    )
    return ca.vertcat(p_next, quat / ca.norm_2(quat))


def _integrate_se2(qi: ca.SX, vi: ca.SX) -> ca.SX:
    w = vi[2]
    t2 = w * w
    ws = ca.if_else(t2 < 1e-8, 1.0, w)
    sinc = _small(t2, ca.sin(ws) / ws, 1 - t2 / 6)
    cosc = _small(t2, (1 - ca.cos(ws)) / ws, w / 2 - w * t2 / 24)
    tx = sinc * vi[0] - cosc * vi[1]
    ty = cosc * vi[0] + sinc * vi[1]
    c0, s0 = qi[2], qi[3]
    cw, sw = ca.cos(w), ca.sin(w)
    c1, s1 = c0 * cw - s0 * sw, s0 * cw + c0 * sw
    norm = ca.sqrt(c1 * c1 + s1 * s1)
    return ca.vertcat(qi[0] + c0 * tx - s0 * ty, qi[1] + s0 * tx + c0 * ty, c1 / norm, s1 / norm)


def _rk4(joints: list[_Joint], nq: int, nv: int, nq_root: int, nv_root: int) -> ca.Function:
    """The plant's RK4 step, the servo's PD inside (see :class:`StepFunction`)."""
    q, v = ca.SX.sym("q", nq), ca.SX.sym("v", nv)
    force, dt = ca.SX.sym("f", nv_root), ca.SX.sym("dt")
    params = ca.SX.sym("params", 10 * len(joints))
    neg_stiffness, damping = ca.SX.sym("neg_k", nv - nv_root), ca.SX.sym("d", nv - nv_root)
    q_ref_arm = ca.SX.sym("q_ref_arm", nq - nq_root)

    def acc(qs, vs):
        tau = force
        if nv > nv_root:
            servo = neg_stiffness * (qs[nq_root:] - q_ref_arm) - damping * vs[nv_root:]
            tau = ca.vertcat(force, servo)
        return aba(joints, nv, qs, vs, tau, params)

    half = 0.5 * dt
    a1 = acc(q, v)
    v2 = v + half * a1
    a2 = acc(integrate(joints, q, half * v), v2)
    v3 = v + half * a2
    a3 = acc(integrate(joints, q, half * v2), v3)
    v4 = v + dt * a3
    a4 = acc(integrate(joints, q, dt * v3), v4)
    sixth = dt / 6
    q_next = integrate(joints, q, sixth * (v + 2 * v2 + 2 * v3 + v4))
    v_next = v + sixth * (a1 + 2 * a2 + 2 * a3 + a4)
    inputs = [q, v, force, dt, params, neg_stiffness, damping, q_ref_arm]
    return ca.Function("plant_rk4", inputs, [q_next, v_next])


class StepFunction:
    """The RK4 step of a tree of joints, compiled from the solver store when it can be.

    The links' inertias, the servo gains and its set point are inputs, so one
    library serves every payload of a robot: only the joints (kinds, axes,
    placements) are built in.

    Args:
        model: The plant's Pinocchio model (gravity ignored: zero in space, and
            normal to the motion on the level table).
        nq_root, nv_root: Sizes of the root joint.

    Attributes:
        function: ``(q, v, root force, dt, params, -K, D, q_ref_arm) -> (q+, v+)``:
            ``params`` the links' dynamic parameters (:meth:`parameters`), the arm
            torques ``-K (q_arm - q_ref_arm) - D v_arm``.
        compiled: Whether it runs compiled (else on CasADi's virtual machine,
            same bits).
    """

    def __init__(self, model: pin.Model, nq_root: int, nv_root: int):
        self._model = model
        self._sizes = (model.nq, model.nv, nq_root, nv_root)
        self.compiled = False
        name = f"plant_{model.nq}_{model.nv}"
        path = stored_library(name, self._material(), self._source)
        if path is not None:
            try:
                self.function = ca.external("plant_rk4", str(path))
                self.compiled = True
                return
            except RuntimeError:
                discard(path)
        self.function = self._build()

    @staticmethod
    def parameters(model: pin.Model) -> np.ndarray:
        """The ``params`` input of ``model``: its links' dynamic parameters."""
        return np.concatenate(
            [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
        )

    def _build(self) -> ca.Function:
        return _rk4(_joints(self._model), *self._sizes)

    def _material(self) -> bytes:
        h = hashlib.sha256(Path(__file__).read_bytes())  # how the step is written
        h.update(repr(self._sizes).encode())
        for j in _joints(self._model):
            h.update(f"{j.kind}|{j.iq}|{j.iv}|{j.parent}".encode())
            for arr in (j.rot_p, j.trans_p, j.subspace):
                h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
        return h.digest()

    def _source(self) -> str:
        gen = ca.CodeGenerator("plant_rk4.c", {"with_header": False})
        gen.add(self._build())
        return gen.dump()
