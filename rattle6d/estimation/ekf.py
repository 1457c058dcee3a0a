r"""Online EKF on the composite body's inertial parameters (paper, "Online Parameter Estimation").

Design (why this measurement model). The filter state is the body twist *and*
the parameters, :math:`z = [\nu, \eta]`, with the random-walk parameter model
:math:`\eta_{k+1} = \eta_k + w_\eta` and the discrete rigid-body dynamics
:math:`\nu_{k+1} = \phi(\nu_k, u_k, \eta_k) + w_\nu`
(:mod:`~rattle6d.estimation.twist_model`, RK4, paper eq. (1)); the measurement
is the localization twist, :math:`y_k = \nu_k + n_k`, which is linear. This is
the "symbolic dynamics Jacobians" option, chosen over the regressor
form :math:`w = Y(\nu, \dot\nu)\pi` because the latter needs accelerations,
i.e. differences of noisy twists: the regressor then holds noise
(errors-in-variables, a biased estimate) and consecutive equations share noise
(correlated residuals, an over-confident covariance). Filtering the twist as a
state avoids both: the noise enters only where it is, and actuator noise is
process noise :math:`Q_\nu = B \Sigma_u B^T \tau_c / \Delta t` on the twist.

Physical consistency. :math:`\eta` are the unconstrained coordinates of
:mod:`~rattle6d.estimation.coordinates` (log-mass, CoM, Cholesky factor of the
CoM second moments; planar: log m, cx, cy, log Izz): every value is a real body,
so no reset is ever needed.

Robustness. A missing or non-finite measurement skips the update; an innovation
with NIS above the chi-square gate is rejected and counted (after
``max_consecutive_rejections`` in a row the twist alone is re-synchronised to
the measurement); the covariance is updated in Joseph form, symmetrised, and
repaired by eigenvalue clipping if it stops being positive definite. Nothing
here raises in the loop; :meth:`ParameterEkf.reinflate` re-opens the parameter
covariance when the payload is known to have changed.

Loop usage (the command may change between two samples: predict in pieces)::

    for m in sim.step(wrench_cmd, 0.1):
        ekf.predict_to(m.time_s, wrench_cmd)
        ekf.update(m.twist_body if m.valid else None)
    ekf.predict_to(sim.time_s, wrench_cmd)   # up to the next command change
    estimate = ekf.estimate()                # parameters, std, counters
"""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2

from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.estimate import EkfCounters, Estimate, UpdateReport
from rattle6d.estimation.settings import EkfSettings, NoiseModel, resolved_std
from rattle6d.estimation.twist_model import TwistModel
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.model.parameters import InertialParameters

#: Updates between two full positive-definiteness checks (Cholesky) of P.
FULL_CHECK_EVERY = 16
#: Smallest eigenvalue kept when a covariance is repaired (relative to the largest).
REPAIR_FLOOR = 1e-14


class ParameterEkf:
    """EKF on ``[twist, eta]``; see the module docstring for the model.

    Args:
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec` or its name).
        prior: Initial estimate of the body (also holds the parameters not estimated).
        settings: Filter settings.
        noise: What the filter assumes about its sensor and actuators.
    """

    def __init__(
        self,
        mode: ModeSpec | str,
        prior: InertialParameters,
        settings: EkfSettings,
        noise: NoiseModel,
    ):
        mode = mode_spec(mode)
        self.settings = s = settings
        self.noise = n = noise
        estimated = s.parameters or mode.default_estimated
        self.coordinates = ParameterCoordinates(mode, estimated, prior)
        self.model = TwistModel(self.coordinates)
        self.mode = mode
        self.nv, self.np_ = self.model.nv, self.coordinates.size
        self.n = self.nv + self.np_
        self.names = self.coordinates.names
        prior_std, walk = resolved_std(s, prior, self.names)
        self.prior_covariance = self.coordinates.covariance_from_named_std(prior, prior_std)
        self.walk_rate = self.coordinates.covariance_from_named_std(prior, walk)
        self.meas_var = mode.axis_values(*n.twist_std) ** 2
        self.R = np.diag(self.meas_var)
        self.wrench_var = mode.axis_values(*n.wrench_std) ** 2
        self.twist_density_var = mode.axis_values(*s.twist_noise_density) ** 2
        self.gate = s.chi2_gate if s.chi2_gate is not None else float(chi2.ppf(0.999, self.nv))
        self._prior_eta = self.coordinates.from_parameters(prior)
        self._limit = None
        if n.wrench_limit is not None:
            self._limit = np.asarray(n.wrench_limit, dtype=float).ravel()
            if self._limit.shape[0] != self.nv or np.any(~(self._limit > 0)):
                raise EstimationError(
                    f"EKF wrench_limit must hold {self.nv} positive bounds, got {n.wrench_limit}"
                )
        self._setup_buffers()
        self.reset(prior)

    def _setup_buffers(self) -> None:
        nv, np_ = self.nv, self.np_
        self._in = [np.zeros(nv), np.zeros(nv), np.zeros(np_), np.zeros(1)]
        self._out = [np.zeros(nv), np.zeros(nv * nv), np.zeros(nv * nv), np.zeros(nv * np_)]
        self._f = np.eye(self.nv + np_)  # transition matrix, blocks rewritten each step
        self._ikh = np.eye(self.nv + np_)  # I - K H, first nv columns rewritten each update
        self._checks = 0
        self._buf, self._eval = self.model.jacobians_fn.buffer()
        for k, a in enumerate(self._in):
            self._buf.set_arg(k, memoryview(a))
        for k, a in enumerate(self._out):
            self._buf.set_res(k, memoryview(a))

    # ---- state ---------------------------------------------------------------------------
    def reset(self, prior: InertialParameters | None = None, time_s: float = 0.0) -> None:
        """Restart from a prior body (default: the construction prior); twist unknown."""
        eta = self._prior_eta if prior is None else self.coordinates.from_parameters(prior)
        self.z = np.concatenate([np.zeros(self.nv), eta])
        self.P = np.zeros((self.n, self.n))
        self.P[: self.nv, : self.nv] = self.R
        self.P[self.nv :, self.nv :] = self.prior_covariance
        self.time_s = float(time_s)
        self.initialised = False
        self.counters = EkfCounters()
        self._u_lag = np.zeros(self.nv)
        self._rejections = 0
        nan = np.full(self.nv, np.nan)
        self.last_report = UpdateReport("missing", nan, float("nan"), self.gate)

    @property
    def eta(self) -> np.ndarray:
        """Parameter coordinates."""
        return self.z[self.nv :]

    @property
    def twist(self) -> np.ndarray:
        """Filtered body twist."""
        return self.z[: self.nv]

    @property
    def parameter_covariance(self) -> np.ndarray:
        """Covariance of ``eta``."""
        return self.P[self.nv :, self.nv :]

    # ---- filter ----------------------------------------------------------------------------
    def _lagged_wrench(self, wrench: np.ndarray, dt_s: float) -> np.ndarray:
        """Mean over the step of the command through the known first-order lag."""
        tau = self.noise.actuator_time_constant_s
        if tau <= 0:
            self._u_lag = wrench.copy()
            return wrench
        decay = np.exp(-dt_s / tau)
        mean = wrench + (self._u_lag - wrench) * tau / dt_s * (1.0 - decay)
        self._u_lag = wrench + (self._u_lag - wrench) * decay
        return mean

    def predict(self, wrench_body: np.ndarray, dt_s: float) -> bool:
        """Propagate over ``dt_s`` under the commanded body wrench at CM0.

        Returns:
            False (and nothing changes but the clock) for a bad wrench or step.
        """
        wrench = np.asarray(wrench_body, dtype=float).ravel()
        if (
            wrench.shape[0] != self.nv
            or not np.all(np.isfinite(wrench))
            or not (np.isfinite(dt_s) and dt_s > 0)
        ):
            self.counters.refused_predictions += 1
            return False
        self.time_s += dt_s
        if self._limit is not None:
            wrench = np.clip(wrench, -self._limit, self._limit)
        u = self._lagged_wrench(wrench, dt_s)
        if not self.initialised:
            return True
        nv = self.nv
        self._in[0][:] = self.z[:nv]
        self._in[1][:] = u
        self._in[2][:] = self.z[nv:]
        self._in[3][0] = dt_s
        self._eval()
        v_next = self._out[0]
        if not np.all(np.isfinite(v_next)) or not np.all(np.isfinite(self._out[3])):
            self.counters.refused_predictions += 1
            return False
        a = self._out[1].reshape(nv, nv, order="F")
        b = self._out[2].reshape(nv, nv, order="F")
        g = self._out[3].reshape(nv, self.np_, order="F")
        f = self._f
        f[:nv, :nv] = a
        f[:nv, nv:] = g
        n = self.noise
        wvar = self.wrench_var + (n.multiplicative_std * u) ** 2
        corr = min(1.0, n.wrench_correlation_s / dt_s) if n.wrench_correlation_s else 0
        q = np.zeros((self.n, self.n))
        q[:nv, :nv] = (b * wvar) @ b.T * corr + np.diag(self.twist_density_var * dt_s)
        q[nv:, nv:] = self.walk_rate * dt_s
        self.z[:nv] = v_next
        self.P = f @ self.P @ f.T + q
        self.counters.predictions += 1
        return True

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
        if y is None or y.shape[0] != nv or not np.all(np.isfinite(y)):
            self.counters.skipped_missing += 1
            return self._report("missing", np.full(nv, np.nan), float("nan"))
        if not self.initialised:
            self.z[:nv] = y
            self.P[:nv, :] = 0.0
            self.P[:, :nv] = 0.0
            self.P[:nv, :nv] = self.R
            self.initialised = True
            return self._report("initialised", np.zeros(nv), 0.0)
        if not np.all(np.isfinite(self.P)):
            self._repair()
        innov = y - self.z[:nv]
        s_inv = np.linalg.inv(self.P[:nv, :nv] + self.R)  # 6x6 or 3x3, PD as P is
        nis = float(innov @ s_inv @ innov)
        if not (np.isfinite(nis) and nis >= 0):
            self._repair()
            s_inv = np.linalg.inv(self.P[:nv, :nv] + self.R)
            nis = float(innov @ s_inv @ innov)
        if nis > self.gate:
            self._rejections += 1
            self.counters.rejected_outliers += 1
            if self._rejections <= self.settings.max_consecutive_rejections:
                return self._report("rejected", innov, nis)
            self._resynchronise(y)
            return self._report("resynchronised", innov, nis)
        self._rejections = 0
        gain = self.P[:, :nv] @ s_inv  # K = P H^T S^-1 with H = [I 0]
        z_new = self.z + gain @ innov
        if not np.all(np.isfinite(z_new)):
            self.counters.rejected_outliers += 1
            return self._report("rejected", innov, nis)
        self.z = z_new
        ikh = self._ikh
        ikh[:, :nv] = -gain
        ikh[np.arange(nv), np.arange(nv)] += 1.0
        self.P = ikh @ self.P @ ikh.T + (gain * self.meas_var) @ gain.T  # Joseph form
        self._symmetrise_and_check()
        self.counters.updates += 1
        return self._report("updated", innov, nis)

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
        nv = self.nv
        if prior is not None:
            self.z[nv:] = self.coordinates.from_parameters(prior)
            self.P[nv:, :] = 0.0
            self.P[:, nv:] = 0.0
            self.P[nv:, nv:] = self.prior_covariance * scale
        else:
            self.P[nv:, nv:] += self.prior_covariance * scale
        self.counters.reinflations += 1

    # ---- outputs -----------------------------------------------------------------------------
    def estimate(self) -> Estimate:
        """The current estimate with delta-method std in named units."""
        eta = self.eta.copy()
        cov = self.parameter_covariance.copy()
        named = self.coordinates.to_named(eta)
        named_cov = self.coordinates.named_covariance(eta, cov)
        std = np.sqrt(np.clip(np.diag(named_cov), 0.0, None))
        counters = EkfCounters(**vars(self.counters))
        return Estimate(
            self.time_s,
            self.names,
            eta,
            cov,
            self.coordinates.to_parameters(eta),
            named,
            std,
            counters,
        )

    def nees(self, truth: InertialParameters) -> float:
        """Normalised estimation error squared of the parameters in filter coordinates."""
        err = self.coordinates.from_parameters(truth) - self.eta
        return float(err @ np.linalg.solve(self.parameter_covariance, err))

    # ---- internals -----------------------------------------------------------------------
    def _report(self, status: str, innov: np.ndarray, nis: float) -> UpdateReport:
        self.last_report = UpdateReport(status, innov, nis, self.gate)
        return self.last_report

    def _resynchronise(self, y: np.ndarray) -> None:
        nv = self.nv
        self.z[:nv] = y
        self.P[:nv, :] = 0.0
        self.P[:, :nv] = 0.0
        self.P[:nv, :nv] = self.R
        self._rejections = 0
        self.counters.resynchronised += 1

    def _symmetrise_and_check(self) -> None:
        """Symmetrise; check the diagonal every update and a full Cholesky every few."""
        self.P = 0.5 * (self.P + self.P.T)
        self._checks += 1
        diag = np.diag(self.P)
        if not (np.all(np.isfinite(diag)) and np.all(diag > 0)):
            self._repair()
            return
        if self._checks % FULL_CHECK_EVERY == 0:
            try:
                np.linalg.cholesky(self.P)
            except np.linalg.LinAlgError:
                self._repair()

    def _repair(self) -> None:
        """Nearest symmetric positive-definite matrix by eigenvalue clipping."""
        p = self.P
        if not np.all(np.isfinite(p)):
            p = np.zeros((self.n, self.n))
            p[: self.nv, : self.nv] = self.R
            p[self.nv :, self.nv :] = self.prior_covariance
        p = 0.5 * (p + p.T)
        eig, vec = np.linalg.eigh(p)
        floor = max(REPAIR_FLOOR * max(eig.max(), 0.0), 1e-300)
        self.P = (vec * np.clip(eig, floor, None)) @ vec.T
        self.P = 0.5 * (self.P + self.P.T)
        self.counters.repaired_covariance += 1
