"""Actuator model: commanded body wrench -> applied (true) body wrench."""

from __future__ import annotations

import numpy as np

from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.sim.settings import ActuatorSettings


class Actuators:
    r"""Saturation, first-order lag and noise of the propulsion system.

    Per internal step :math:`\delta`:
    :math:`u_s = \mathrm{clip}(u_{cmd}, \pm u_{max})`,
    :math:`u_l \leftarrow u_s + (u_l - u_s) e^{-\delta/\tau}`,
    :math:`u = u_l (1 + \sigma_m \epsilon_1) + \sigma_a \epsilon_2`.
    """

    def __init__(
        self,
        settings: ActuatorSettings,
        limits: Limits,
        mode: ModeSpec | str,
        rng: np.random.Generator,
    ):
        mode = mode_spec(mode)
        self.settings = settings
        self.limits = limits.wrench_bound(mode)
        n = self.limits.shape[0]
        self.additive_std = mode.axis_values(
            settings.force_noise_std_N, settings.torque_noise_std_Nm
        )
        self.rng = rng
        self.lagged = np.zeros(n)
        self.applied = np.zeros(n)

    def reset(self) -> None:
        """Zero the lag state."""
        self.lagged[:] = 0.0
        self.applied[:] = 0.0

    def saturate(self, wrench_cmd: np.ndarray) -> np.ndarray:
        """Per-axis clipping at the limits."""
        return np.clip(wrench_cmd, -self.limits, self.limits)

    def step(self, wrench_cmd: np.ndarray, dt_s: float) -> np.ndarray:
        """Applied wrench held over the next internal step."""
        target = self.saturate(wrench_cmd)
        tau = self.settings.time_constant_s
        if tau > 0:
            self.lagged = target + (self.lagged - target) * np.exp(-dt_s / tau)
        else:
            self.lagged = target
        n = self.lagged.shape[0]
        mult = self.settings.multiplicative_noise_std
        noise_m = self.rng.standard_normal(n) * mult if mult > 0 else 0.0
        noise_a = self.rng.standard_normal(n) * self.additive_std
        self.applied = self.lagged * (1.0 + noise_m) + noise_a
        return self.applied
