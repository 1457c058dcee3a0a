"""Robot model layer: URDF -> Pinocchio, composite body, inertial parameters."""
