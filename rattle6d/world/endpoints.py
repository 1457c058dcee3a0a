"""Start state and goal region of a motion (what the planners connect)."""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.world.geometry import Vec3


@dataclass(frozen=True)
class StartState:
    """Initial state of the robot's body frame (CM0) in the world.

    Attributes:
        position_m: Position of CM0 [m] (z = 0 on the granite table).
        velocity_mps: Linear velocity of CM0 in the world frame [m/s].
        attitude_quat_xyzw: Attitude of the body frame (unit quaternion x, y, z, w).
        angular_velocity_body_radps: Angular velocity in the body frame [rad/s].
    """

    position_m: Vec3
    velocity_mps: Vec3 = (0.0, 0.0, 0.0)
    attitude_quat_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    angular_velocity_body_radps: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Goal:
    """Goal region of CM0.

    The global planner plans translation only: it uses the position and its
    tolerance (and the planner's goal speed tolerance); the attitude is for the
    local planner and the controller.

    Attributes:
        position_m: Goal position [m].
        tolerance_m: Accepted distance to it [m].
        attitude_quat_xyzw: Goal attitude, or ``None`` (any).
        attitude_tolerance_rad: Accepted attitude error [rad].
    """

    position_m: Vec3
    tolerance_m: float = 0.1
    attitude_quat_xyzw: tuple[float, float, float, float] | None = None
    attitude_tolerance_rad: float = 0.1
