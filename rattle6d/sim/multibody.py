r"""Pinocchio multibody plant of the robot: root joint, arm held by a joint servo.

The root is a free-flyer (ISS) or planar joint (granite); the arm joints are
held at the grasp configuration by a stiff PD servo

.. math:: \tau_j = -K_j (q_j - q_{grasp,j}) - D_j \dot q_j, \quad
    K_j = \omega^2 \bar M_j,\ D_j = 2\zeta\omega \bar M_j,

with :math:`\bar M_j = 1 / (M^{-1})_{jj}` the joint's effective inertia with a
free base, so the arm is not perfectly rigid (the planner's single-body model
is an approximation). With the servo "locked" the arm is merged into the root
(``pin.buildReducedModel``), the exact composite body. Forward dynamics
``pin.aba``; RK4 on the manifold (``pin.integrate``) at a fixed step.

Conversions to rattle6d's state at CM0 (:mod:`rattle6d.dynamics.free_flyer`):
the root link frame and CM0 are two frames of the same body, offset by
``robot.placement_cm0_in_base``, so twists and accelerations map by its adjoint.

The step runs as one Function (:mod:`.articulated`, the same algorithm and
conventions in CasADi, compiled); a model with a joint it does not write keeps
the numpy RK4 on ``pin.aba``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.model.mode import ModeSpec
from rattle6d.model.robot import Robot
from rattle6d.sim import articulated


def _embed6(mode: ModeSpec, vec: np.ndarray) -> np.ndarray:
    """A mode's twist / wrench as the spatial 6-vector (zeros off the plane)."""
    out = np.zeros(6)
    out[list(mode.wrench_axes)] = vec
    return out


def _restrict(mode: ModeSpec, vec6: np.ndarray) -> np.ndarray:
    return vec6[list(mode.wrench_axes)]


class MultibodyPlant:
    """Forward dynamics and integration of the full model.

    Args:
        robot: The robot (full model, grasp configuration, CM0 placement).
        servo_frequency_hz: Servo bandwidth, or ``None`` to lock the arm.
        damping_ratio: Servo damping ratio.
    """

    def __init__(self, robot: Robot, servo_frequency_hz: float | None, damping_ratio: float):
        self.robot = robot
        self.mode = robot.mode
        self.locked = servo_frequency_hz is None
        full = robot.full_model
        if self.locked:
            self.model = pin.buildReducedModel(full, list(robot.arm_joint_ids), robot.q_grasp)
            self.q_ref = pin.neutral(self.model)
        else:
            self.model = full.copy()
            self.q_ref = robot.q_grasp.copy()
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.nq_root = full.joints[1].nq
        self.nv_root = full.joints[1].nv
        self.nv_arm = self.model.nv - self.nv_root
        self.placement = robot.placement_cm0_in_base
        self.stiffness = np.zeros(self.nv_arm)
        self.damping = np.zeros(self.nv_arm)
        if not self.locked and self.nv_arm:
            mass = pin.crba(self.model, self.data, self.q_ref)
            mass = np.triu(mass) + np.triu(mass, 1).T
            inv_diag = np.diag(np.linalg.inv(mass))[self.nv_root :]
            eff = 1.0 / inv_diag
            omega = 2 * np.pi * servo_frequency_hz
            self.stiffness = omega**2 * eff
            self.damping = 2 * damping_ratio * omega * eff
        self._tau = np.zeros(self.model.nv)
        self._q_ref_arm = self.q_ref[self.nq_root :].copy()
        self._neg_stiffness = -self.stiffness
        self._twist_axes = list(self.mode.wrench_axes)
        axes = self._twist_axes  # a CM0 wrench acts on the root by the dual adjoint
        self._cm0_to_root = self.placement.toDualActionMatrix()[np.ix_(axes, axes)].copy()
        self._buffers = None  # the step Function's, bound on the first step

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_buffers": None}  # bound again on the next step

    def prepare_step(self) -> None:
        """Load (or build) the step Function and bind it to arrays written in place.

        Done by the first :meth:`step` otherwise; a simulator does it up front,
        so no build lands inside a run.
        """
        if self._buffers is not None:
            return
        if not articulated.supported(self.model):
            self._buffers = False
            return
        fn = articulated.StepFunction(self.model, self.nq_root, self.nv_root).function
        ins = [np.zeros(self.model.nq), np.zeros(self.model.nv), np.zeros(self.nv_root)]
        ins += [np.zeros(1), articulated.StepFunction.parameters(self.model)]
        ins += [self._neg_stiffness.copy(), self.damping.copy(), self._q_ref_arm.copy()]
        outs = [np.zeros(self.model.nq), np.zeros(self.model.nv)]
        buf, run = fn.buffer()
        for k, arr in enumerate(ins):
            buf.set_arg(k, memoryview(arr))
        for k, arr in enumerate(outs):
            buf.set_res(k, memoryview(arr))
        self._buffers = (buf, run, ins, outs)  # the buffer must outlive its runs

    # ---- dynamics -------------------------------------------------------------------
    def root_force_from_cm0(self, wrench_cm0: np.ndarray) -> np.ndarray:
        """Root generalized force of a body wrench given at CM0 in body axes.

        A stack of wrenches ``(k, nv)`` gives the stack of forces.
        """
        return np.asarray(wrench_cm0, dtype=float) @ self._cm0_to_root.T

    def acceleration(self, q: np.ndarray, v: np.ndarray, root_force: np.ndarray) -> np.ndarray:
        """``pin.aba`` with the root force and the arm servo torques."""
        tau = self._tau
        nv_root = self.nv_root
        tau[:nv_root] = root_force
        if self.nv_arm:
            dq = q[self.nq_root :] - self._q_ref_arm
            tau[nv_root:] = self._neg_stiffness * dq - self.damping * v[nv_root:]
        return pin.aba(self.model, self.data, q, v, tau)

    def step(self, q, v, root_force, dt_s: float):
        """One RK4 step on the manifold with the root force held constant."""
        if self._buffers is None:
            self.prepare_step()
        if not self._buffers:
            return self.step_numpy(q, v, root_force, dt_s)
        _, run, ins, outs = self._buffers
        ins[0][:], ins[1][:], ins[2][:], ins[3][0] = q, v, root_force, dt_s
        run()
        return outs[0].copy(), outs[1].copy()

    def step_numpy(self, q, v, root_force, dt_s: float):
        """:meth:`step` in numpy on ``pin.aba`` and ``pin.integrate`` (any joint)."""
        model, acc, integrate = self.model, self.acceleration, pin.integrate
        half = 0.5 * dt_s  # the products below group as (0.5 * dt_s) * a
        a1 = acc(q, v, root_force)
        v2 = v + half * a1
        a2 = acc(integrate(model, q, half * v), v2, root_force)
        v3 = v + half * a2
        a3 = acc(integrate(model, q, half * v2), v3, root_force)
        v4 = v + dt_s * a3
        a4 = acc(integrate(model, q, dt_s * v3), v4, root_force)
        sixth = dt_s / 6
        q_next = integrate(model, q, sixth * (v + 2 * v2 + 2 * v3 + v4))
        v_next = v + sixth * (a1 + 2 * a2 + 2 * a3 + a4)
        return q_next, v_next

    def cm0_twist(self, v: np.ndarray) -> np.ndarray:
        """Body twist of CM0 (the twist part of :meth:`cm0_state`, same numbers)."""
        twist = self.placement.actInv(pin.Motion(_embed6(self.mode, v[: self.nv_root])))
        return twist.vector[self._twist_axes]

    # ---- CM0 state conversions -----------------------------------------------------------
    def _root_pose(self, q: np.ndarray) -> pin.SE3:
        if not self.mode.planar:
            return pin.XYZQUATToSE3(q[:7])
        c, s = q[2], q[3]
        rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        return pin.SE3(rot, np.array([q[0], q[1], 0.0]))

    def cm0_state(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """rattle6d state of CM0 (``[p, q_xyzw, v, w]`` or ``[x, y, yaw, vx, vy, wz]``)."""
        pose = self._root_pose(q) * self.placement
        twist = self.placement.actInv(pin.Motion(_embed6(self.mode, v[: self.nv_root])))
        if not self.mode.planar:
            return np.concatenate([pin.SE3ToXYZQUAT(pose), twist.vector])
        rot = pose.rotation
        yaw = np.arctan2(rot[1, 0], rot[0, 0])
        t = pose.translation
        return np.array([t[0], t[1], yaw, twist.linear[0], twist.linear[1], twist.angular[2]])

    def cm0_acceleration(self, a_root: np.ndarray) -> np.ndarray:
        """Body spatial acceleration of CM0 from the root's (same rigid body)."""
        acc = self.placement.actInv(pin.Motion(_embed6(self.mode, a_root[: self.nv_root])))
        return _restrict(self.mode, acc.vector)

    def from_cm0_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full ``(q, v)`` with CM0 at state ``x``, arm at the grasp pose and at rest."""
        x = np.asarray(x, dtype=float)
        if self.mode.planar:
            c, s = np.cos(x[2]), np.sin(x[2])
            rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
            pose_cm0 = pin.SE3(rot, np.array([x[0], x[1], 0.0]))
        else:
            xyzquat = x[:7].copy()
            xyzquat[3:] /= np.linalg.norm(xyzquat[3:])
            pose_cm0 = pin.XYZQUATToSE3(xyzquat)
        twist_cm0 = _embed6(self.mode, x[self.mode.twist])
        root_pose = pose_cm0 * self.placement.inverse()
        root_twist = _restrict(self.mode, self.placement.act(pin.Motion(twist_cm0)).vector)
        q = self.q_ref.copy()
        v = np.zeros(self.model.nv)
        if self.mode.planar:
            yaw = np.arctan2(root_pose.rotation[1, 0], root_pose.rotation[0, 0])
            q[:4] = [root_pose.translation[0], root_pose.translation[1], np.cos(yaw), np.sin(yaw)]
        else:
            q[:7] = pin.SE3ToXYZQUAT(root_pose)
        v[: self.nv_root] = root_twist
        return q, v
