r"""The arm-servo modes of the robot as the localization twist sees them.

The truth plant holds the arm at its grasp pose with a joint servo
(:mod:`rattle6d.sim.multibody`), so the arm, and the payload it holds, swing
relative to the robot body. Linearised about the grasp pose at rest (no
gravity, velocity products neglected), with the generalized mass matrix
:math:`M` split into root (b) and arm (a) blocks and the servo gains
:math:`K, D`,

.. math::
    M_{bb}\dot\nu_b + M_{ba}\ddot q = f, \qquad
    M_{ab}\dot\nu_b + M_{aa}\ddot q + D\dot q + K q = 0,

so the arm obeys :math:`S\ddot q + D\dot q + Kq = -M_{ab}M_{bb}^{-1}f` with
the free-base arm inertia :math:`S = M_{aa} - M_{ab}M_{bb}^{-1}M_{ba}`, and the
total momentum :math:`M_{bb}\nu + M_{ba}\dot q` obeys the rigid composite body's
dynamics (paper eq. (1)). The measured twist of the body is therefore the
composite body's twist plus the *flex twist* :math:`-M_{bb}^{-1}M_{ba}\dot q`;
on the Astrobee holding a 5 kg bag the coupled proximal / distal mode sits
near 3.5 Hz with a damping ratio near 0.12 (the per-joint servo bandwidth is
20 Hz), and its flex twist (about 1e-3 rad/s) exceeds the sensor noise. The EKF
carries :math:`x = [q, \dot q]` as states driven by the applied wrench (and
its noise) and measures :math:`y = \nu + C x + n`.

The arm and servo gains are the robot's own; the payload is what is known of
it (the filter decides: the estimate's once its mass is better determined than
the prior's): a composite body minus the robot proper, projected onto a
physical body (none below the robot proper's mass), hung on the link the
payload is attached to (the grasp frame's when the robot starts empty).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from rattle6d.model.mode import ModeSpec
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import Robot
from rattle6d.model.urdf_document import load_document

#: Payload mass below which the arm is taken as empty (relative to the robot proper).
EMPTY_PAYLOAD = 1e-3
#: Distinct intervals whose transitions :meth:`ArmModes.transition` keeps at once.
KNOWN_TRANSITIONS = 256
#: The robot's link payloads are mounted on (the shipped payloads' parent link).
GRASP_FRAME = "grasp_frame"


def _payload_joint(robot: Robot) -> int:
    """Joint of ``robot.full_model`` whose body carries the payload.

    The robot's payload's parent link; without a payload the grasp frame's
    (where a payload grasped later will hang), else the last joint.
    """
    model, spec = robot.full_model, robot.spec
    if spec.payload is not None:
        doc = load_document(spec.attachments[spec.payload], fragment=True)
        for link in doc.robot.links:
            if model.existFrame(link.name):
                return int(model.frames[model.getFrameId(link.name)].parentJoint)
    if model.existFrame(GRASP_FRAME):
        return int(model.frames[model.getFrameId(GRASP_FRAME)].parentJoint)
    return model.njoints - 1


class ArmModes:
    """Linear arm-servo modes in the EKF's state (see the module docstring).

    Args:
        robot: The robot (its arm, servo pose and CM0; its payload is removed).
        stiffness: Servo stiffness per arm joint [N m / rad] (the plant's gains).
        damping: Servo damping per arm joint [N m s / rad].
        actuator_period_s: Period at which the actuators apply a new wrench [s]
            (0: continuous).

    Attributes:
        size: Number of states (twice the arm joints).
        robot_mass_kg: Mass of the robot proper [kg].
        C: Flex twist at CM0 per state, ``(nv, size)``.
    """

    def __init__(self, robot: Robot, stiffness, damping, actuator_period_s: float):
        self.mode: ModeSpec = robot.mode
        model = robot.full_model.copy()
        self._model, self._data = model, model.createData()
        self._q = robot.q_grasp.copy()
        self._nb = model.joints[1].nv
        self.size = 2 * (model.nv - self._nb)
        self.period_s = float(actuator_period_s)
        self._k = np.diag(np.asarray(stiffness, dtype=float))
        self._d = np.diag(np.asarray(damping, dtype=float))
        self._robot_proper = robot.robot_parameters
        self.robot_mass_kg = robot.robot_parameters.mass_kg
        pin.forwardKinematics(model, self._data, self._q)
        self._joint = _payload_joint(robot)
        self._joint_from_cm0 = (
            self._data.oMi[self._joint].inverse() * self._data.oMi[1] * robot.placement_cm0_in_base
        )
        if robot.payload_parameters is not None:  # the robot proper: the payload taken off
            own = self._joint_from_cm0.act(robot.payload_parameters.to_pin_inertia())
            model.inertias[self._joint] = model.inertias[self._joint] - own
        self._proper_inertia = model.inertias[self._joint].copy()
        axes = list(self.mode.wrench_axes)
        motion = robot.placement_cm0_in_base.toActionMatrix()[np.ix_(axes, axes)]
        self._twist_to_cm0 = np.linalg.inv(motion)  # root twist -> CM0 twist
        self._wrench_to_root = self._twist_to_cm0.T  # CM0 wrench -> root force
        self.set_body(None)

    # ---- the payload --------------------------------------------------------------------
    def payload_of(self, body: InertialParameters | None) -> pin.Inertia:
        """Physical payload of an estimated composite body (at CM0, body axes)."""
        if body is None or body.mass_kg <= (1 + EMPTY_PAYLOAD) * self._robot_proper.mass_kg:
            return pin.Inertia.Zero()
        diff = body.to_pin_inertia() - self._robot_proper.to_pin_inertia()
        inertia = np.asarray(diff.inertia)
        sigma = 0.5 * np.trace(inertia) * np.eye(3) - inertia  # second moments about its CoM
        eig, vec = np.linalg.eigh(0.5 * (sigma + sigma.T))
        sigma = (vec * np.clip(eig, 0.0, None)) @ vec.T
        return pin.Inertia(diff.mass, np.asarray(diff.lever), np.trace(sigma) * np.eye(3) - sigma)

    def set_body(self, body: InertialParameters | None) -> None:
        """Rebuild the modes for the payload of ``body`` (none: the empty arm)."""
        payload = self._joint_from_cm0.act(self.payload_of(body))
        self._model.inertias[self._joint] = self._proper_inertia + payload
        mass = pin.crba(self._model, self._data, self._q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        nb = self._nb
        m_bb, m_ba = mass[:nb, :nb], mass[:nb, nb:]
        coupling = np.linalg.solve(m_bb, m_ba)  # M_bb^-1 M_ba
        s_inv = np.linalg.inv(mass[nb:, nb:] - m_ba.T @ coupling)
        na = self.size // 2
        self.A = np.block([[np.zeros((na, na)), np.eye(na)], [-s_inv @ self._k, -s_inv @ self._d]])
        force = -s_inv @ coupling.T @ self._wrench_to_root  # = -S^-1 M_ab M_bb^-1 f
        self.B = np.vstack([np.zeros((na, force.shape[1])), force])
        self.C = np.hstack([np.zeros((self.mode.nv, na)), -self._twist_to_cm0 @ coupling])
        self._blocks: dict = {}
        self._transitions: dict = {}

    # ---- discrete propagation -----------------------------------------------------------
    def steps(self, dt_s: float) -> tuple[int, float]:
        """Actuator updates in ``dt_s`` and their length (one step when continuous)."""
        if self.period_s <= 0:
            return 1, dt_s
        k = max(1, round(dt_s / self.period_s))
        return k, dt_s / k

    def blocks(self, k: int, h_s: float, decay: float):
        r"""Transition over ``k`` actuator steps of ``h_s`` with lag decay ``decay`` per step.

        Returns:
            ``(Phi^k, S1, S2, T)``: the flex states after the steps are
            ``Phi^k x + S1 s + S2 (l_0 - s)`` for the saturated command ``s`` and
            the lag state ``l_0`` (applied values ``l_j = s + (l_0 - s) decay^j``
            held over step j); ``T = [Phi^{k-1} Gamma ... Phi Gamma  Gamma]`` maps the
            steps' wrench noises, stacked, to the flex states.
        """
        key = (k, round(h_s, 12), round(decay, 12))
        if key not in self._blocks:
            n, m = self.B.shape
            aug = np.zeros((n + m, n + m))
            aug[:n, :n], aug[:n, n:] = self.A * h_s, self.B * h_s
            e = sla.expm(aug)
            phi, gamma = e[:n, :n], e[:n, n:]
            terms = [gamma]
            for _ in range(k - 1):
                terms.append(phi @ terms[-1])
            terms.reverse()  # terms[j - 1] = Phi^(k - j) Gamma
            s1 = sum(terms)
            s2 = sum(decay ** (j + 1) * t for j, t in enumerate(terms))
            stacked = np.concatenate(terms, axis=1)
            self._blocks[key] = (np.linalg.matrix_power(phi, k), s1, s2, stacked)
        return self._blocks[key]

    def transition(self, k: int, h_s: float, decay: float):
        """:meth:`blocks` as the compiled filter step takes them (cached).

        Returns:
            ``(Phi^k, S1, S2, W)``, with ``W @ wrench_var`` the
            :meth:`noise_covariance` of the steps, vectorised column-major.
        """
        found = self._transitions.get((k, h_s, decay))
        if found is None:
            if len(self._transitions) >= KNOWN_TRANSITIONS:
                self._transitions.clear()
            phi, s1, s2, stacked = self.blocks(k, h_s, decay)
            nf, nv = stacked.shape[0], self.B.shape[1]
            t = stacked.reshape(nf, k, nv)  # [flex state, step, wrench axis]
            w = np.einsum("ajc,bjc->bac", t, t).reshape(nf * nf, nv)  # column-major vec
            found = self._transitions[(k, h_s, decay)] = (phi, s1, s2, w)
        return found

    @staticmethod
    def noise_covariance(stacked: np.ndarray, wrench_var: np.ndarray) -> np.ndarray:
        """Covariance the steps' white wrench noise (per-step variance) adds to the states."""
        k = stacked.shape[1] // wrench_var.shape[0]
        return (stacked * np.tile(wrench_var, k)) @ stacked.T

    def stationary_covariance(self, wrench_var: np.ndarray) -> np.ndarray:
        """Covariance of the states under white actuator noise alone (one step per period)."""
        k, h = self.steps(self.period_s if self.period_s > 0 else 1e-3)
        phi, _, _, stacked = self.blocks(k, h, 0.0)
        q = self.noise_covariance(stacked, wrench_var)
        return sla.solve_discrete_lyapunov(phi, q)
