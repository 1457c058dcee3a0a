r"""The history the EKF keeps to relinearise its dynamics (iterated filtering).

The EKF linearises the twist dynamics in the parameters at its running
estimate. Early in a run that estimate is far from the truth while the
covariance is still wide, and the filter coordinates (log-mass, log-Cholesky
factors) are strongly nonlinear over the prior: the Jacobians it used then
were wrong, and an EKF never revisits them, so it ends confident and biased.
Keeping the commands and measurements since an anchor state, the filter can
run over them again with every step linearised at the newest estimate
:math:`\eta^*` (:math:`\nu_{k+1} = \phi(\nu_k, u_k, \eta^*) + G(\eta_k - \eta^*)`),
which is one Gauss-Newton step on the maximum a posteriori estimate over the
window (the iterated extended Kalman smoother); a few passes converge. A pass
is due when the estimate has moved by more than a threshold, in standard
deviations of the current covariance (or of the prior), from the point the
history was last linearised at (the "relinearisation threshold" of incremental
smoothing, Kaess et al., iSAM2): a bias of the linearisation matters in units
of the posterior, which shrinks as data come in. Between passes the running
filter is linearised at that same point (as all of the history is), so no step
is linearised at a different point from the others (the "first-estimates
Jacobian" remedy of EKF inconsistency, Huang et al.).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class FilterState:
    """Everything a pass restarts from.

    Attributes:
        z: State mean; P: its covariance.
        lag: Actuator lag state.
        time_s: Filter time [s].
        initialised: Whether the twist was initialised.
        rejections: Rejections in a row.
    """

    z: np.ndarray
    P: np.ndarray
    lag: np.ndarray
    time_s: float
    initialised: bool
    rejections: int

    def copy(self) -> FilterState:
        """A deep copy."""
        return FilterState(
            self.z.copy(),
            self.P.copy(),
            self.lag.copy(),
            self.time_s,
            self.initialised,
            self.rejections,
        )


class History:
    """Commands and measurements since an anchor state.

    Args:
        threshold: Move of the estimate, in prior standard deviations, that makes
            a pass due.
        window_s: Longest history kept [s].
        scale: Prior standard deviation of each filter coordinate.
    """

    def __init__(self, threshold: float, window_s: float, scale: np.ndarray) -> None:
        self.threshold, self.window_s = threshold, window_s
        self.scale = np.asarray(scale, dtype=float)
        self.anchor: FilterState | None = None
        self.ops: list[tuple[float, np.ndarray]] = []
        self.eta_lin = np.zeros_like(self.scale)
        self.cost = 0.0

    def restart(self, state: FilterState, eta: np.ndarray) -> None:
        """Commit everything so far: ``state`` is the new anchor, linearised at ``eta``."""
        self.anchor = state.copy()
        self.ops = []
        self.eta_lin = np.array(eta, dtype=float)
        self.cost = 0.0

    def add_prediction(self, dt_s: float, wrench: np.ndarray) -> None:
        """A prediction over ``dt_s`` under the (saturated) command ``wrench``."""
        self.ops.append((dt_s, wrench.copy()))

    def add_measurement(self, twist: np.ndarray, cost: float) -> None:
        """A measured twist and its share of the negative log-likelihood."""
        self.ops.append((0.0, twist.copy()))
        self.cost += cost

    def due(self, eta: np.ndarray, covariance: np.ndarray) -> bool:
        """The estimate moved far enough from the linearisation point for a pass.

        Far: by more than the threshold in standard deviations of the current
        covariance (Mahalanobis), or, while the covariance is still wide, of the prior.
        """
        step = eta - self.eta_lin
        if np.max(np.abs(step) / self.scale) > self.threshold:
            return True
        try:
            return bool(step @ np.linalg.solve(covariance, step) > self.threshold**2)
        except np.linalg.LinAlgError:
            return False

    def full(self, time_s: float) -> bool:
        """The history spans more than the window."""
        return self.anchor is not None and time_s - self.anchor.time_s > self.window_s
