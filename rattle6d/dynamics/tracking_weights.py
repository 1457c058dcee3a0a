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


def authors_weights() -> TrackingWeights:
    """The RATTLE authors' tracking weights (W_x 10 / 1 / 5 / 1, W_u 1, W_N 100 W_x).

    W_x: position, attitude, velocity, angular rate. The default of both the local
    planner's tracking term and the NMPC. On the closed loop
    (``tools/sweep_nmpc_weights.py``, ``tools/results/nmpc_weights.json``) they
    track the local plan on ``granite_payload`` (seeds 0-2, info-aware and nominal)
    to 13.7 mm RMS with 9.9 N s of fuel, against 12.0 mm / 11.9 N s 3x stiffer,
    12.4 mm / 14.0 N s 10x and 29.9 mm / 20.3 N s at 1e4 / 1e3 (a stiff NMPC
    chases the 5 mm/s twist noise); on ``iss_jpm_cargo`` 5.0 mm / 19.3 N s against
    24.5 mm / 36.5 N s at 1e4 / 1e3.
    """
    return TrackingWeights(
        position=10.0,
        attitude=1.0,
        velocity=5.0,
        angular_velocity=1.0,
        force=1.0,
        torque=1.0,
        terminal=100.0,
    )
