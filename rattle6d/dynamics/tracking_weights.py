"""Diagonal weights of a tracking cost, by state and input group (tangent-space errors)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.settings import Settings, setting


@dataclass(frozen=True)
class TrackingWeights(Settings):
    """Weights of the squared tracking errors (each layer gives its own default).

    Attributes:
        position: Position error weight [1/m^2].
        attitude: Attitude error weight (tangent vector, yaw in 3-DOF) [1/rad^2].
        velocity: Body-velocity error weight [s^2/m^2].
        angular_velocity: Body angular-rate error weight [s^2/rad^2].
        force: Force input weight [1/N^2].
        torque: Torque input weight [1/(N m)^2].
        terminal: Multiplier of the state weights at the last stage.
    """

    position: float = setting(ge=0.0)
    attitude: float = setting(ge=0.0)
    velocity: float = setting(ge=0.0)
    angular_velocity: float = setting(ge=0.0)
    force: float = setting(ge=0.0)
    torque: float = setting(ge=0.0)
    terminal: float = setting(ge=0.0)

    def state_diagonal(self, mode: ModeSpec | str) -> np.ndarray:
        """Diagonal of Q in the tangent layout of ``mode`` (12 or 6 entries)."""
        mode = mode_spec(mode)
        return np.concatenate(
            [
                mode.axis_values(self.position, self.attitude),
                mode.axis_values(self.velocity, self.angular_velocity),
            ]
        )

    def input_diagonal(self, mode: ModeSpec | str) -> np.ndarray:
        """Diagonal of R in the input layout of ``mode`` (6 or 3 entries)."""
        return mode_spec(mode).axis_values(self.force, self.torque)
