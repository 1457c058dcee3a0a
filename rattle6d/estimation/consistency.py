r"""Windowed innovation consistency test of the EKF.

A consistent filter's normalised innovations squared (NIS) are independent
chi-square variables with the twist size as degrees of freedom, so their sum
over a window of :math:`N` measurements is :math:`\chi^2(N n_v)`. The window
fails when the sum exceeds the quantile :math:`1 - \alpha`; each measurement
adds at most the gate (a single outlier, rejected and harmless, cannot fail a
window, while a run of rejections does), which only lowers the sum, so a
consistent filter fails a window with probability at most :math:`\alpha`.
Windows do not overlap, so the tests are independent.
"""

from __future__ import annotations

from scipy.stats import chi2


class NisWindow:
    """Non-overlapping windows of NIS with a chi-square test at the end of each.

    Args:
        window_s: Window length [s].
        dof: Degrees of freedom of one NIS (the twist size).
        false_alarm: Probability that a consistent filter fails a window.
        cap: Largest contribution of one measurement (the gate).
    """

    def __init__(self, window_s: float, dof: int, false_alarm: float, cap: float) -> None:
        self.window_s, self.dof, self.false_alarm, self.cap = window_s, dof, false_alarm, cap
        self._quantiles: dict[int, float] = {}
        self.clear(0.0)

    def clear(self, time_s: float) -> None:
        """Start a new window at ``time_s``."""
        self.start_s, self.total, self.count = float(time_s), 0.0, 0

    def threshold(self, count: int) -> float:
        """Quantile the sum of ``count`` NIS must stay below."""
        if count not in self._quantiles:
            self._quantiles[count] = float(chi2.ppf(1.0 - self.false_alarm, count * self.dof))
        return self._quantiles[count]

    def add(self, time_s: float, nis: float) -> bool | None:
        """Add one measurement's NIS.

        Returns:
            None while the window runs; at its end True if it failed, False if it
            passed (a new window then starts).
        """
        self.total += min(float(nis), self.cap)
        self.count += 1
        if time_s - self.start_s < self.window_s - 1e-9:
            return None
        failed = self.total > self.threshold(self.count)
        self.clear(time_s)
        return failed
