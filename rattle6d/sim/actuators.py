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
        return self.steps(wrench_cmd, dt_s, 1)[0]

    def steps(self, wrench_cmd: np.ndarray, dt_s: float, count: int) -> np.ndarray:
        """Applied wrenches of ``count`` internal steps under one command, (count, n).

        The same numbers as ``count`` calls of :meth:`step`: the noise of all steps is
        drawn at once, in the order those calls draw it (for each step the
        multiplicative noise, then the additive one).
        """
        target = self.saturate(wrench_cmd)
        n = target.shape[0]
        tau = self.settings.time_constant_s
        lagged = np.empty((count, n))
        if tau > 0:
            decay = np.exp(-dt_s / tau)
            lag = self.lagged
            for i in range(count):
                lag = target + (lag - target) * decay
                lagged[i] = lag
            self.lagged = lag
        else:
            lagged[:] = target
            self.lagged = target
        mult = self.settings.multiplicative_noise_std
        if mult > 0:
            draws = self.rng.standard_normal((count, 2, n))
            noise_m, noise_a = draws[:, 0] * mult, draws[:, 1] * self.additive_std
        else:
            noise_m, noise_a = 0.0, self.rng.standard_normal((count, n)) * self.additive_std
        applied = lagged * (1.0 + noise_m) + noise_a
        if count:
            self.applied = applied[-1].copy()
        return applied
