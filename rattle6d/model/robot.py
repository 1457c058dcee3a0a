"""Astrobee + arm + attachments from URDF into Pinocchio, and the composite body.

The arm is locked at its grasp configuration and the payload attached, so the
system is one rigid body (``pin.buildReducedModel``). Its body frame is CM0,
the centre of mass of the robot proper (everything but the payload) at the
grasp configuration, as in the paper's Sec. II-A; the root joint is a
free-flyer (ISS, 6-DOF) or a planar joint (granite table, 3-DOF).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import coal
import numpy as np
import pinocchio as pin

from rattle6d.exceptions import URDFError
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.spec import RobotSpec
from rattle6d.model.urdf_document import compose, load_document

#: Arm joints locked for grasping, with their default grasp angles [rad].
DEFAULT_GRASP_RAD: dict[str, float] = {
    "arm_proximal_joint": 0.0,
    "arm_distal_joint": 0.0,
    "gripper_left_proximal_joint": 0.5,
    "gripper_left_distal_joint": -0.9,
    "gripper_right_proximal_joint": -0.5,
    "gripper_right_distal_joint": 0.9,
}


def root_joint(mode: ModeSpec) -> pin.JointModel:
    """Planar root for the 3-DOF mode, free-flyer root for the 6-DOF one."""
    return pin.JointModelPlanar() if mode_spec(mode).planar else pin.JointModelFreeFlyer()


def rigid_body_model(mode: ModeSpec, parameters: InertialParameters) -> pin.Model:
    """A one-body Pinocchio model (root joint at CM0) carrying ``parameters``."""
    model = pin.Model()
    model.name = f"composite_{mode_spec(mode).name}"
    jid = model.addJoint(0, root_joint(mode), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(jid, parameters.to_pin_inertia(), pin.SE3.Identity())
    model.addBodyFrame("cm0", jid, pin.SE3.Identity(), 0)
    model.gravity = pin.Motion.Zero()
    return model


@dataclass(frozen=True)
class CollisionPart:
    """One primitive collision shape of the composite body.

    Attributes:
        name: Geometry name (from the URDF collision element or link).
        geometry: Coal shape (``coal.Box``, ``coal.Cylinder``, ``coal.Sphere``).
        placement_in_body: 4x4 homogeneous transform of the shape in the body frame (CM0).
    """

    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


class Robot:
    """The robot as Pinocchio sees it: full multibody model and composite body.

    Attributes:
        spec: What was built.
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec`).
        xml: The composed URDF (robot + attachments) as a string.
        full_model: Multibody model with the root joint, gravity off, and an
            operational frame ``cm0``.
        full_collision: Collision geometry of ``full_model``.
        q_grasp: Configuration of ``full_model`` at the grasp pose (root at identity).
        arm_joint_ids: Joints locked for the composite body.
        placement_cm0_in_base: Pose of CM0 in the root link frame (``body``).
        parameters: True inertial parameters of the composite (robot + payload) at CM0.
        robot_parameters: The robot proper (no payload) at CM0: its CoM is zero.
        model: One-body model of the composite (root joint at CM0).
        collision_parts: Collision shapes of the composite in the body frame.
    """

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.mode: ModeSpec = mode_spec(spec.mode)
        root = root_joint(self.mode)
        robot_doc = load_document(spec.urdf)
        fragments = [(p, load_document(p, fragment=True)) for p in spec.attachments]
        self.xml = compose(robot_doc, fragments)
        own = [f for i, f in enumerate(fragments) if i != spec.payload]
        self._robot_only_xml = compose(robot_doc, own) if spec.payload is not None else self.xml

        try:
            self.full_model = pin.buildModelFromXML(self.xml, root)
        except ValueError as err:  # urdfdom refused what the checks above let through
            files = ", ".join(str(p) for p in (spec.urdf, *spec.attachments))
            raise URDFError(f"{files}: Pinocchio cannot build the robot ({err})") from None
        self.full_model.gravity = pin.Motion.Zero()
        self.full_collision = pin.buildGeomFromUrdfString(
            self.full_model, self.xml, pin.GeometryType.COLLISION
        )
        self.q_grasp = self._grasp_configuration(self.full_model, spec)
        # every joint but the universe and the root is locked at the grasp pose
        self.arm_joint_ids = list(range(2, self.full_model.njoints))

        base_inertia = self._composite_inertia(self.full_model, self.q_grasp)
        robot_model = pin.buildModelFromXML(self._robot_only_xml, root)
        robot_inertia = self._composite_inertia(
            robot_model, self._grasp_configuration(robot_model, spec)
        )
        self.placement_cm0_in_base = pin.SE3(np.eye(3), robot_inertia.lever.copy())
        base_in_cm0 = self.placement_cm0_in_base.inverse()
        self.parameters = InertialParameters.from_pin_inertia(base_in_cm0.act(base_inertia))
        self.robot_parameters = InertialParameters.from_pin_inertia(base_in_cm0.act(robot_inertia))
        self.model = rigid_body_model(self.mode, self.parameters)
        self.full_model.addFrame(
            pin.Frame("cm0", 1, 0, self.placement_cm0_in_base, pin.FrameType.OP_FRAME)
        )

        _, rgeom = pin.buildReducedModel(
            self.full_model, self.full_collision, self.arm_joint_ids, self.q_grasp
        )
        self.collision_parts = tuple(
            CollisionPart(go.name, go.geometry, (base_in_cm0 * go.placement).homogeneous.copy())
            for go in rgeom.geometryObjects
        )

    # ------------------------------------------------------------------------------
    def frame_id(self, name: str) -> int:
        """Index of a frame of ``full_model``; unknown names raise :class:`URDFError`."""
        if not self.full_model.existFrame(name):
            known = ", ".join(f.name for f in self.full_model.frames)
            raise URDFError(f"{self.spec.urdf}: unknown frame '{name}'; known frames: {known}")
        return self.full_model.getFrameId(name)

    @cached_property
    def payload_parameters(self) -> InertialParameters | None:
        """The payload alone, expressed in the body frame at CM0 (None without payload)."""
        if self.spec.payload is None:
            return None
        delta = self.parameters.to_pin_inertia() - self.robot_parameters.to_pin_inertia()
        return InertialParameters.from_pin_inertia(delta)

    @cached_property
    def collision_corners_in_body(self) -> np.ndarray:
        """Corners of every collision part's local bounding box in the body frame, (8 P, 3)."""
        return np.vstack(
            [
                _local_aabb_corners(part.geometry) @ part.placement_in_body[:3, :3].T
                + part.placement_in_body[:3, 3]
                for part in self.collision_parts
            ]
        )

    @cached_property
    def bounding_radius_m(self) -> float:
        """Radius of the smallest CM0-centred sphere holding every collision part."""
        return float(np.linalg.norm(self.collision_corners_in_body, axis=1).max())

    # ------------------------------------------------------------------------------
    @staticmethod
    def _grasp_configuration(model: pin.Model, spec: RobotSpec) -> np.ndarray:
        angles = dict(DEFAULT_GRASP_RAD)
        for name, value in spec.arm_configuration_rad.items():
            if name not in angles:
                raise URDFError(
                    f"{spec.urdf}: unknown arm joint '{name}'; allowed: {', '.join(angles)}"
                )
            angles[name] = float(value)
        q = pin.neutral(model)
        for name, value in angles.items():
            if not model.existJointName(name):
                raise URDFError(f"{spec.urdf}: arm joint '{name}' missing from the URDF")
            jid = model.getJointId(name)
            iq = model.idx_qs[jid]
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise URDFError(
                    f"{spec.urdf}: grasp angle of '{name}' must be in [{lo:g}, {hi:g}] rad, "
                    f"got {value:g}"
                )
            q[model.idx_qs[jid]] = value
        return q

    @staticmethod
    def _composite_inertia(model: pin.Model, q: np.ndarray) -> pin.Inertia:
        reduced = pin.buildReducedModel(model, list(range(2, model.njoints)), q)
        return reduced.inertias[1].copy()


def load_robot(spec: RobotSpec) -> Robot:
    """Build the :class:`Robot` a spec describes (URDF errors raise :class:`URDFError`)."""
    return Robot(spec)


def _local_aabb_corners(geometry: coal.CollisionGeometry) -> np.ndarray:
    geometry.computeLocalAABB()
    aabb = geometry.aabb_local
    lo, hi = np.asarray(aabb.min_), np.asarray(aabb.max_)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
