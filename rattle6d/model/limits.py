"""Actuator and motion limits of the robot: one definition for every layer.

The actuators saturate at the force and torque bounds (the truth simulator)
and the NMPC keeps its inputs inside them. The planners also keep the flight
mode's acceleration: the global planner in its attitude-independent force
bound, the local planner per body axis. The motion
limits default to an Astrobee flight mode (NASA flight software,
``gnc.config``); the force and torque bounds to those of NASA's own MPC.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.settings import Settings, setting


@dataclass(frozen=True)
class FlightMode:
    """Astrobee flight-mode limits.

    Attributes:
        velocity_mps: Linear speed limit [m/s].
        accel_mps2: Linear acceleration limit [m/s^2].
        angular_rate_radps: Angular rate limit [rad/s].
    """

    velocity_mps: float
    accel_mps2: float
    angular_rate_radps: float


#: NASA Astrobee flight modes (speed, acceleration, angular rate).
FLIGHT_MODES: dict[str, FlightMode] = {
    "nominal": FlightMode(0.2, 0.0175, 0.1745),
    "difficult": FlightMode(0.4, 0.02, 0.5236),
    "quiet": FlightMode(0.02, 0.002, 0.0174),
    "precision": FlightMode(0.02, 0.01, 0.1745),
}
_NOMINAL = FLIGHT_MODES["nominal"]


@dataclass(frozen=True)
class Limits(Settings):
    """Actuator and motion limits (scenario section ``[limits]``).

    Attributes:
        flight_mode: Astrobee flight mode whose speed, acceleration and rate limits are
            the defaults of the three fields below (``nominal``, ``difficult``,
            ``quiet``, ``precision``).
        velocity_mps: Speed limit (norm of the linear velocity) [m/s].
        accel_mps2: Linear acceleration limit of the global plan [m/s^2].
        angular_rate_radps: Angular rate limit (norm) [rad/s].
        force_body_N: Force bound per body axis (symmetric) [N]; NASA MPC bounds.
        torque_body_Nm: Torque bound per body axis (symmetric) [N m]; NASA MPC bounds.
    """

    flight_mode: str = setting("nominal", choices=tuple(FLIGHT_MODES))
    velocity_mps: float = setting(_NOMINAL.velocity_mps, gt=0.0)
    accel_mps2: float = setting(_NOMINAL.accel_mps2, gt=0.0)
    angular_rate_radps: float = setting(_NOMINAL.angular_rate_radps, gt=0.0)
    force_body_N: tuple[float, float, float] = setting((0.85, 0.41, 0.41), gt=0.0, length=(3,))
    torque_body_Nm: tuple[float, float, float] = setting((0.085, 0.041, 0.041), gt=0.0, length=(3,))

    @classmethod
    def for_flight_mode(cls, name: str) -> Limits:
        """The limits of a flight mode (force and torque bounds at their defaults)."""
        base = cls()
        fm = FLIGHT_MODES[name]
        return replace(
            base,
            flight_mode=name,
            velocity_mps=fm.velocity_mps,
            accel_mps2=fm.accel_mps2,
            angular_rate_radps=fm.angular_rate_radps,
        )

    def wrench_bound(self, mode: ModeSpec | str) -> np.ndarray:
        """Symmetric per-axis bound of the mode's wrench vector (``-u_max <= u <= u_max``)."""
        return mode_spec(mode).wrench(self.force_body_N, self.torque_body_Nm)

    def planned_wrench_bound(self, mode: ModeSpec | str, mass_kg: float) -> np.ndarray:
        """The wrench bound a plan keeps: each force axis also within ``mass * accel_mps2``.

        Astrobee's planners keep the flight mode's acceleration and leave the
        rest of the actuators' authority to the controller. Per body axis, the
        box holds every force of norm ``mass * accel_mps2``, so it admits what the
        global planner plans (see :func:`~rattle6d.planning.kinorrt.translational_bounds`).
        """
        force = np.minimum(self.force_body_N, float(mass_kg) * self.accel_mps2)
        return mode_spec(mode).wrench(force, self.torque_body_Nm)
