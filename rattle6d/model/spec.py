"""Typed description of which robot to build (what a scenario's [robot] holds)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rattle6d.model.mode import ISS, ModeSpec, mode_spec
from rattle6d.resources import urdf_dir

#: Folder of the shipped URDF files (package data of an installed rattle6d, else the
#: checkout's top-level ``urdf/``; see :mod:`rattle6d.resources`).
URDF_DIR = urdf_dir()


@dataclass(frozen=True)
class RobotSpec:
    """Which robot, attachments and arm pose make the composite body.

    Attributes:
        urdf: Robot description (Astrobee with its perching arm).
        attachments: URDF fragments rigidly fixed to a link or frame of the robot,
            in order (e.g. the granite carriage, then a payload).
        payload: Index into ``attachments`` of the payload (``None``: no payload).
            Everything but the payload belongs to the robot proper, whose centre
            of mass at the grasp configuration defines the body frame CM0.
        mode: ISS (free-flyer root, 6-DOF) or granite (planar root, 3-DOF).
        arm_configuration_rad: Grasp configuration of the arm joints by joint name;
            joints not named keep the default grasp pose of the URDF.
    """

    urdf: Path = URDF_DIR / "astrobee.urdf"
    attachments: tuple[Path, ...] = ()
    payload: int | None = None
    mode: ModeSpec = ISS
    arm_configuration_rad: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", mode_spec(self.mode))

    def __hash__(self) -> int:
        return hash(
            (
                self.urdf,
                self.attachments,
                self.payload,
                self.mode,
                tuple(sorted(self.arm_configuration_rad.items())),
            )
        )
