"""When the loop hands the filter's estimate to the planners and the controller.

The paper hands the estimate over every 16 s, which keeps transient estimates
and a rapidly changing model out of the planners and the controller. That
period assumes the prior is roughly right. When it is not (a payload five times
heavier than the guess), the filter finds out within seconds: a consistency
window fails and it re-opens its covariance
(:mod:`rattle6d.estimation.consistency`). Until the next hand-off, the
controller then steers with a model the data have rejected. On the granite
table, steering the 31 kg robot (its centre of mass 12 cm off CM0) with the
157 kg model, the controller traded the position for the attitude, and the
robot drifted into the table's edge at 10 s in 4 of 8 seeds.

So every second, the estimate is handed over early when the data reject the
mass in use: the estimated mass lies more than :data:`REJECTED_SIGMA` prior
standard deviations from it, and the data determine it better than the prior
did (its std below the prior's, as for the arm's payload,
:mod:`rattle6d.estimation.arm_modes`). The prior has then proved wrong, not
merely noisy. A guess five times too light does not even fail a consistency
window, yet the global plan made for it asks five times the acceleration the
robot has. The test is on the mass because the mass scales every force the
layers command and the global plan's timing, and because the data fix it first
(within about 2 s on the shipped scenarios). The CoM and the inertia take longer
to settle: on an ISS route, an early hand-off of an inertia estimate still 7 of
its own sigma off made the run collide.

A rejection hands over only when it holds at two checks in a row with the filter
locked at both: at most :data:`LOCKED_GATED_FRACTION` of the measurements of the
second past gated out. A filter that has lost lock (a third of an ISS route's
measurements gated for 20 s) produces transient estimates with small standard
deviations, and one of them, 4.3 kg against 15.3 kg, was once handed over.
"""

from __future__ import annotations

from rattle6d.estimation.estimate import Estimate

#: Distance, in prior standard deviations, beyond which the model in use counts as
#: rejected by the data (and a global plan made for its mass as made for another body).
REJECTED_SIGMA = 3.0
#: Period of the check of the mass in use against the data [s].
CHECK_PERIOD_S = 1.0
#: Largest share of a check period's measurements the filter may have gated out for
#: its estimate to count (a consistent filter gates about 0.3 %, the 99.9 % gate).
LOCKED_GATED_FRACTION = 0.05


class ModelHandoff:
    """The hand-off schedule: every period, and a check of the mass every second.

    Args:
        period_s: Regular hand-off period [s] (paper: 16 s).
        mass_std_kg: Prior standard deviation of the mass [kg]; none (the mass is
            not estimated): nothing is handed over early.
    """

    def __init__(self, period_s: float, mass_std_kg: float | None) -> None:
        self.period_s, self.mass_std_kg = period_s, mass_std_kg
        self.next_s = period_s
        self.next_check_s = CHECK_PERIOD_S
        self._rejected_before = False
        self._counts = (0, 0)  # (gated, valid) measurements at the last check

    @classmethod
    def of_run(cls, scenario, estimator) -> ModelHandoff:
        """The schedule of a run: its model-update period and its filter's mass prior."""
        return cls(scenario.run.model_update_period_s, estimator.prior_mass_std_kg)

    def due(self, t: float) -> str | None:
        """``"period"`` (hand over), ``"check"`` (hand over if :meth:`rejects`) or none."""
        if t >= self.next_s - 1e-9:
            self.next_s += self.period_s
            self.next_check_s = t + CHECK_PERIOD_S
            self._rejected_before = False  # a new model in use: its checks start again
            return "period"
        if self.mass_std_kg is not None and t >= self.next_check_s - 1e-9:
            self.next_check_s = t + CHECK_PERIOD_S
            return "check"
        return None

    def rejects(self, estimate: Estimate, mass_kg: float) -> bool:
        """The data reject ``mass_kg`` (the model's, or a plan's): see the module text."""
        if self.mass_std_kg is None:
            return False
        m, std = float(estimate.named[0]), float(estimate.named_std[0])
        return std < self.mass_std_kg and abs(m - mass_kg) > REJECTED_SIGMA * self.mass_std_kg

    def hands_over_early(self, estimate: Estimate, mass_kg: float, gated: int, valid: int) -> bool:
        """A check's verdict: the data rejected ``mass_kg`` here and at the check before.

        Args:
            estimate: The filter's estimate now.
            mass_kg: Mass of the model in use.
            gated: Measurements the filter has gated out so far.
            valid: Valid measurements so far (the share since the last check counts).
        """
        gated0, valid0 = self._counts
        self._counts = (gated, valid)
        locked = gated - gated0 <= LOCKED_GATED_FRACTION * max(valid - valid0, 1)
        verdict = locked and self.rejects(estimate, mass_kg)
        early, self._rejected_before = verdict and self._rejected_before, verdict
        if early:
            self._rejected_before = False  # the next model's checks start again
        return early
