"""External forces on the robot: table friction (granite), drag and disturbances (ISS)."""

from __future__ import annotations

import numpy as np

from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.sim.settings import EnvironmentSettings

#: Velocity below which Coulomb friction is smoothed (tanh-like) [m/s].
COULOMB_SMOOTHING_MPS = 1e-3


class Environment:
    """Body wrench at CM0 from the environment, for one internal step."""

    def __init__(
        self, settings: EnvironmentSettings, mode: ModeSpec | str, rng: np.random.Generator
    ):
        mode = mode_spec(mode)
        self.settings = settings
        self.mode = mode
        self.rng = rng
        self.nv = mode.nv
        self.disturbance = np.zeros(self.nv)
        self.disturbance_std = mode.axis_values(
            settings.disturbance_force_std_N, settings.disturbance_torque_std_Nm
        )

    @property
    def active(self) -> bool:
        """Whether any force acts: friction, drag or a disturbance.

        An inactive environment's :meth:`wrench` is exactly ``+0.0`` in every
        component (``-0 * v - 0 * v / |v| + 0``), so adding it changes nothing but
        the sign of a zero; the simulator then adds ``0.0`` instead of calling it.
        """
        s = self.settings
        return bool(
            s.coulomb_friction_N
            or s.viscous_friction_Nspm
            or s.angular_friction_Nmsprad
            or np.any(self.disturbance_std > 0)
        )

    def reset(self) -> None:
        """Draw the disturbance from its stationary distribution."""
        if np.any(self.disturbance_std > 0):
            self.disturbance = self.rng.standard_normal(self.nv) * self.disturbance_std
        else:
            self.disturbance = np.zeros(self.nv)

    def wrench(self, twist_body: np.ndarray, dt_s: float) -> np.ndarray:
        """Friction/drag opposing the twist plus the Gauss-Markov disturbance."""
        s = self.settings
        n_lin = self.mode.n_lin
        lin = twist_body[:n_lin]
        ang = twist_body[n_lin:]
        speed = np.sqrt(lin @ lin + COULOMB_SMOOTHING_MPS**2)
        force = -s.viscous_friction_Nspm * lin - s.coulomb_friction_N * lin / speed
        torque = -s.angular_friction_Nmsprad * ang
        if np.any(self.disturbance_std > 0):
            decay = np.exp(-dt_s / s.disturbance_correlation_s)
            self.disturbance = self.disturbance * decay + self.disturbance_std * np.sqrt(
                1.0 - decay**2
            ) * self.rng.standard_normal(self.nv)
        return np.concatenate([force, torque]) + self.disturbance
