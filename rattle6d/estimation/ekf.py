r"""Online EKF on the composite body's inertial parameters (paper, "Online Parameter Estimation").

Design (why this measurement model). The filter state is the body twist, the
parameters and (with a flexible arm) the arm-servo modes,
:math:`z = [\nu, \eta, x]`, with the random-walk parameter model
:math:`\eta_{k+1} = \eta_k + w_\eta`, the discrete rigid-body dynamics of the
composite body :math:`\nu_{k+1} = \phi(\nu_k, \bar u_k, \eta_k) + w_\nu`
(:mod:`~rattle6d.estimation.twist_model`, RK4, paper eq. (1)) under the mean
applied wrench (:mod:`~rattle6d.estimation.actuation`), and the linear arm modes
:math:`x_{k+1} = \Phi x_k + \dots` driven by the same wrench
(:mod:`~rattle6d.estimation.arm_modes`); the measurement is the localization
twist of the robot body, :math:`y_k = \nu_k + C x_k + n_k`, which is linear. This
is the "symbolic dynamics Jacobians" option, chosen over the regressor form
:math:`w = Y(\nu, \dot\nu)\pi` because the latter needs accelerations, i.e.
differences of noisy twists: the regressor then holds noise (errors-in-variables,
a biased estimate) and consecutive equations share noise (correlated residuals,
an over-confident covariance). Actuator noise, white per actuator period, is
process noise on the twist and the modes jointly.

Physical consistency. :math:`\eta` are the unconstrained coordinates of
:mod:`~rattle6d.estimation.coordinates` (log-mass, CoM, Cholesky factor of the
CoM second moments; planar: log m, cx, cy, log Izz): every value is a real body,
so no reset is ever needed.

Consistency. The coordinates are strongly nonlinear over a wide prior, so the
filter keeps its recent history and filters it again linearised at the newest
estimate when the estimate has moved far (:mod:`~rattle6d.estimation.relinearisation`);
a windowed NIS test (:mod:`~rattle6d.estimation.consistency`) re-opens the
parameter covariance, as a payload change does, when the innovations stay too
large for the covariance (a wrong, over-confident prior).

Robustness. A missing or non-finite measurement skips the update; an innovation
with NIS above the chi-square gate is rejected and counted (after
``max_consecutive_rejections`` in a row the twist alone is re-synchronised to
the measurement); the covariance update is symmetric by construction and
repaired by eigenvalue clipping if it stops being positive definite. Both steps
run compiled (:mod:`~rattle6d.estimation.filter_steps`). Nothing here raises in
the loop.

Loop usage (the command may change between two samples: predict in pieces)::

    for m in sim.step(wrench_cmd, 0.1):
        ekf.predict_to(m.time_s, wrench_cmd)
        ekf.update(m.twist_body if m.valid else None)
    ekf.predict_to(sim.time_s, wrench_cmd)   # up to the next command change
    estimate = ekf.estimate()                # parameters, std, counters
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rattle6d.estimation.arm_modes import ArmModes
from rattle6d.estimation.consistency import NisWindow
from rattle6d.estimation.ekf_core import EkfCore
from rattle6d.estimation.estimate import EkfCounters, Estimate, UpdateReport
from rattle6d.estimation.relinearisation import History
from rattle6d.estimation.settings import EkfSettings, NoiseModel, default_prior_std
from rattle6d.model.mode import ModeSpec
from rattle6d.model.parameters import InertialParameters

__all__ = ["EkfCounters", "Estimate", "ParameterEkf", "UpdateReport"]

#: Failed consistency windows in a row after which the parameters restart from the prior.
LOST_AFTER = 3
#: A relinearisation has converged when its last pass moved the estimate by less
#: than this Mahalanobis distance squared (a tenth of a standard deviation).
CONVERGED = 1e-2
#: Without the consistency test, the arm modes follow the estimate this often [s]
#: (with it, after every consistent window).
ARM_FOLLOW_S = 1.0


class ParameterEkf(EkfCore):
    """EKF on ``[twist, eta, arm modes]``; see the module docstring for the model.

    Args:
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec` or its name).
        prior: Initial estimate of the body (also holds the parameters not estimated).
        settings: Filter settings.
        noise: What the filter assumes about its sensor and actuators.
        arm: The arm-servo modes, or none (a rigid body).
        plausible: Whether an estimate is a body the robot can be (the loop's test,
            :mod:`rattle6d.loop.model_guard`); a relinearisation pass or a re-filtered
            window that ends outside it is not kept. None: every estimate is.
    """

    def __init__(
        self,
        mode: ModeSpec | str,
        prior: InertialParameters,
        settings: EkfSettings,
        noise: NoiseModel,
        arm: ArmModes | None = None,
        plausible: Callable[[Estimate], bool] | None = None,
    ):
        self._history, self._window, self._checkpoint = None, None, None
        self.plausible = plausible
        super().__init__(mode, prior, settings, noise, arm)
        s = settings
        if s.relinearisation_threshold is not None:
            self._history = History(
                s.relinearisation_threshold,
                s.relinearisation_window_s,
                np.sqrt(np.diag(self.prior_covariance)),
            )
        if s.consistency_window_s is not None:
            self._window = NisWindow(
                s.consistency_window_s, self.nv, s.consistency_false_alarm, self.gate
            )
        self.reset(prior)

    def reset(self, prior: InertialParameters | None = None, time_s: float = 0.0) -> None:
        """Restart from a prior body (default: the construction prior); twist unknown."""
        self.reset_state(prior, time_s)
        self._failed_windows = 0
        self._arm_due_s = self.time_s + ARM_FOLLOW_S
        self._restart_history()

    def _restart_history(self) -> None:
        if self._history is not None:
            self._history.restart(self._state(), self.eta)
        self._new_window()

    def _new_window(self) -> None:
        """A consistency window starts now; remember the state (where its data begins)."""
        if self._window is not None:
            self._window.clear(self.time_s)
        ops = len(self._history.ops) if self._history is not None else 0
        self._checkpoint = (self._state(), ops)

    # ---- filter ----------------------------------------------------------------------------
    def predict(self, wrench_body: np.ndarray, dt_s: float) -> bool:
        """Propagate over ``dt_s`` under the commanded body wrench at CM0.

        Returns:
            False (and nothing changes but the clock) for a bad wrench or step.
        """
        wrench = np.asarray(wrench_body, dtype=float).ravel()
        if (
            wrench.shape[0] != self.nv
            or not math.isfinite(wrench.sum())  # (a sum is finite iff every entry is)
            or not (math.isfinite(dt_s) and dt_s > 0)
        ):
            self.counters.refused_predictions += 1
            return False
        if self._limit is not None:
            wrench = np.minimum(np.maximum(wrench, -self._limit), self._limit)
        if self._history is None:
            return self.propagate(wrench, dt_s)
        self._history.add_prediction(dt_s, wrench)
        return self.propagate(wrench, dt_s, self._history.eta_lin)

    def predict_to(self, time_s: float, wrench_body: np.ndarray) -> bool:
        """Propagate up to ``time_s`` under ``wrench_body`` (no-op if already there)."""
        dt = float(time_s) - self.time_s
        if dt <= 1e-12:
            return True
        return self.predict(wrench_body, dt)

    def update(self, twist_body: np.ndarray | None) -> UpdateReport:
        """Fuse one measured body twist (``None`` or non-finite: skipped)."""
        nv = self.nv
        y = None if twist_body is None else np.asarray(twist_body, dtype=float).ravel()
        if y is None or y.shape[0] != nv or not math.isfinite(y.sum()):
            self.counters.skipped_missing += 1
            return self._report("missing", np.full(nv, np.nan), float("nan"))
        report = self.correct(y)
        if self._history is not None:
            self._history.add_measurement(y, self._cost(report))
        self._monitor(report)
        return report

    def step(self, wrench_body, dt_s: float, twist_body) -> UpdateReport:
        """``predict`` then ``update``."""
        self.predict(wrench_body, dt_s)
        return self.update(twist_body)

    def reinflate(self, scale: float = 1.0, prior: InertialParameters | None = None) -> None:
        """Re-open the parameter covariance after a known payload change.

        Args:
            scale: Adds ``scale`` times the prior covariance to the parameter block.
            prior: If given, the estimate jumps to this body as well.
        """
        self._reopen(scale, prior)
        if prior is not None:
            self._arm_prior = self.eta.copy()
        self._follow_payload()  # the payload changed: the arm carries what is known now
        self.counters.reinflations += 1

    def _reopen(
        self, scale: float, prior: InertialParameters | None = None, reference: bool = False
    ) -> None:
        """Add ``scale`` times the prior covariance (or the reference one) to the parameters.

        The reference covariance is the default prior std (30 % of the mass and
        principal moments, 5 cm on the CoM, 10 % of the largest moment on the
        products) at the current estimate: what is left when the prior proved
        wrong is the estimate's order of magnitude, not the prior's spread.
        """
        e = self._eta
        if prior is not None:
            self.z[e] = self.coordinates.from_parameters(prior)
            self.P[e, :] = 0.0
            self.P[:, e] = 0.0
            self.P[e, e] = self.prior_covariance * scale
        elif reference:
            self.P[e, e] += self._reference_covariance() * scale
        else:
            self.P[e, e] += self.prior_covariance * scale
        self._restart_history()

    def _reference_covariance(self) -> np.ndarray:
        """The default prior std at the estimate, in filter coordinates (or the prior's)."""
        c, eta = self.coordinates, self.eta
        std = default_prior_std(c.to_parameters(eta), self.names)
        jac = c.named_jacobian(eta)[list(c.index), :]
        try:
            jinv = np.linalg.inv(jac)
        except np.linalg.LinAlgError:
            return self.prior_covariance
        ref = (jinv * np.array([std[n] for n in self.names]) ** 2) @ jinv.T
        return ref if np.all(np.isfinite(ref)) else self.prior_covariance

    # ---- consistency -------------------------------------------------------------------------
    def _monitor(self, report: UpdateReport) -> None:
        """Windowed NIS test, then relinearisation of the history when due."""
        if self._window is not None and report.status != "initialised":
            failed = self._window.add(self.time_s, report.nis)
            if failed:
                growth = self.settings.reinflation_growth
                self._failed_windows += 1
                self.counters.consistency_reinflations += 1
                self._reopen_window(growth)
            elif failed is not None:
                self._failed_windows = 0
                self._follow_payload()  # a consistent window: the arm follows the estimate
                self._new_window()
        elif self._window is None and self.time_s >= self._arm_due_s:  # no windows: every second
            self._arm_due_s = self.time_s + ARM_FOLLOW_S
            self._follow_payload()
        hist = self._history
        if hist is None or not self.initialised:
            return
        if hist.due(self.eta, self.parameter_covariance):
            self._relinearise()
        if hist.full(self.time_s):
            self._restart_history()

    def _reopen_window(self, scale: float) -> None:
        """Re-open the covariance where the failed window began and filter its data again.

        The previous window passed, so the filter was consistent at the start of
        this one: a wrong prior or an unannounced payload change shows up there.
        The arm modes may be wrong as well (a wrong prior's payload): the window
        is filtered with the arm as it was and with the empty arm, and the one
        with the lower cost is kept. Without the history (relinearisation off)
        the covariance is re-opened now.
        """
        hist, (state, start) = self._history, self._checkpoint
        if hist is None or start > len(hist.ops):
            self._reopen(scale, reference=True)
            return
        ops, counters, report = hist.ops[start:], self.counters, self.last_report
        self._restore(state)
        if self._failed_windows >= LOST_AFTER:  # the estimate is lost: from the prior again
            self.z[self._eta] = self._prior_eta
        self._reopen(scale, reference=True)  # the history restarts here
        anchor = self._state()
        candidates = [self._arm_eta]
        if self.arm is not None and self._arm_eta is not None:
            candidates.append(None)  # the empty arm
        best = None
        for arm_eta in candidates:
            self._restore(anchor)
            hist.restart(anchor, self.eta)
            if self.arm is not None:
                self._set_arm(arm_eta)
            self.counters = EkfCounters()
            for dt_s, item in ops:
                if dt_s > 0:  # linearised as it goes: the anchor's estimate proved wrong
                    hist.add_prediction(dt_s, item)
                    self.propagate(item, dt_s)
                else:
                    hist.add_measurement(item, self._cost(self.correct(item)))
            counters.repaired_covariance += self.counters.repaired_covariance
            rank = (not self._is_plausible(), hist.cost)  # plausible first, then cheaper
            if best is None or rank < best[0]:
                best = (rank, arm_eta, self._state(), list(hist.ops))
        (_, cost), arm_eta, final, kept = best
        if self.arm is not None:
            self._set_arm(arm_eta)
        hist.restart(anchor, anchor.z[self._eta])
        hist.ops, hist.cost = kept, cost
        self._restore(final)
        self.counters, self.last_report = counters, report
        self._new_window()

    def _relinearise(self) -> None:
        """Filter the history again linearised at the estimate (Gauss-Newton passes).

        A pass is undone if it raises the history's negative log-likelihood
        (summed NIS, each at most the gate, plus log det S) by more than three
        standard deviations of a chi-square sum of the history's size: a step that
        diverges on bad data is undone, while the running filter's lower cost (it
        adapts its linearisation point as it goes) does not block the passes.
        A pass from a plausible body to an implausible one is undone as well; one
        back to a plausible body is kept whatever its cost.
        """
        hist, counters, report = self._history, self.counters, self.last_report
        best, best_cost, best_arm = self._state(), hist.cost, self._arm_eta
        best_ok = self._is_plausible()
        self.counters = EkfCounters()  # the passes' own counts are not the run's
        for _ in range(self.settings.relinearisation_iterations):
            eta_lin = self.eta.copy()
            self._follow_payload()  # the estimate's payload, or the prior's
            self._restore(hist.anchor)
            cost, start, checkpoint = 0.0, self._checkpoint[1], self._checkpoint
            for i, (dt_s, item) in enumerate(hist.ops):
                if i == start:
                    checkpoint = (self._state(), start)
                if dt_s > 0:
                    self.propagate(item, dt_s, eta_lin)
                else:
                    cost += self._cost(self.correct(item))
            if start >= len(hist.ops):
                checkpoint = (self._state(), start)
            if not (np.isfinite(cost) and np.all(np.isfinite(self.P))):
                break
            ok = self._is_plausible()
            if best_ok and not ok:  # diverged into a body the robot cannot be
                break
            worse = cost - best_cost > 3.0 * np.sqrt(2.0 * self.nv * len(hist.ops))
            if worse and (ok == best_ok):  # back to a plausible body is never worse
                break
            best, best_cost, best_arm, best_ok = self._state(), cost, self._arm_eta, ok
            self._checkpoint = checkpoint
            step = self.eta - eta_lin
            if step @ np.linalg.solve(self.parameter_covariance, step) < CONVERGED:
                break
        self._restore(best)
        if self.arm is not None and best_arm is not self._arm_eta:
            self._set_arm(best_arm)
        counters.repaired_covariance += self.counters.repaired_covariance
        self.counters, self.last_report = counters, report
        self.counters.relinearisations += 1
        hist.cost, hist.eta_lin = best_cost, self.eta.copy()

    def _is_plausible(self) -> bool:
        return self.plausible is None or bool(self.plausible(self.estimate()))

    def _cost(self, report: UpdateReport) -> float:
        """One measurement's share of the negative log-likelihood (NIS at most the gate)."""
        if report.status == "initialised":
            return 0.0
        return min(report.nis, self.gate) + self._logdet
