r"""What the filter knows of its actuators: saturation, lag and noise, step by step.

The actuators (:mod:`rattle6d.sim.actuators`) apply a new wrench every
actuator period :math:`h`: the saturated command :math:`s` goes through the
first-order lag, :math:`l_j = s + (l_{j-1} - s)\,d` with :math:`d = e^{-h/\tau}`,
and :math:`l_j` plus fresh noise is held over step :math:`j`. Over :math:`k`
steps the mean applied wrench is therefore

.. math:: \bar u = s + (l_0 - s)\,\frac{d (1 - d^k)}{k (1 - d)},

which leads the continuous lag's mean by half a step (ignored, the ISS twist
prediction errs by up to 2e-4 rad/s after a command step). The noise is white per step, so its
mean over the :math:`k` steps has a :math:`k` times smaller variance. With no
period (continuous actuators) the continuous lag's mean is used and the
actuators add no noise of their own.
"""

from __future__ import annotations

import numpy as np

from rattle6d.estimation.settings import NoiseModel

#: Distinct intervals whose coefficients are kept (then the memo starts afresh).
KNOWN_INTERVALS = 256


class ActuatorModel:
    """The lag state and the per-interval quantities of the actuator model.

    Args:
        noise: The filter's noise model (period, time constant).
    """

    def __init__(self, noise: NoiseModel) -> None:
        self.period_s = noise.actuator_period_s
        self.tau_s = noise.actuator_time_constant_s
        self._known: dict[float, tuple] = {}

    def steps(self, dt_s: float) -> tuple[int, float]:
        """Actuator updates within ``dt_s`` and their length (one when continuous)."""
        if self.period_s <= 0:
            return 1, dt_s
        k = max(1, round(dt_s / self.period_s))
        return k, dt_s / k

    def decay(self, h_s: float) -> float:
        """Lag decay over one step of ``h_s``."""
        return float(np.exp(-h_s / self.tau_s)) if self.tau_s > 0 else 0.0

    def advance(self, lag: np.ndarray, target: np.ndarray, dt_s: float):
        """Mean applied wrench over ``dt_s`` and the lag state at its end.

        Returns:
            ``(mean wrench, new lag state, steps k, step length, decay per step)``.
        """
        coefficients = self._known.get(dt_s)
        if coefficients is None:  # the loop's few distinct intervals: computed once each
            if len(self._known) >= KNOWN_INTERVALS:
                self._known.clear()
            coefficients = self._known[dt_s] = self._coefficients(dt_s)
        k, h, d, mean_share, end_share = coefficients
        if self.tau_s <= 0:
            return target.copy(), target.copy(), k, h, d
        offset = lag - target
        return target + offset * mean_share, target + offset * end_share, k, h, d

    def _coefficients(self, dt_s: float):
        """``(k, h, decay, mean share, end share)`` of the lag offset over ``dt_s``."""
        k, h = self.steps(dt_s)
        d = self.decay(h)
        if self.tau_s <= 0:
            return k, h, d, 0.0, 0.0
        if self.period_s > 0:
            mean = d * (1.0 - d**k) / (k * (1.0 - d))
        else:
            mean = self.tau_s / dt_s * (1.0 - d)
        return k, h, d, mean, d**k
