"""One prediction and one correction of the parameter EKF (the filter's arithmetic).

:class:`EkfCore` holds the state ``z = [twist, eta, arm modes]`` and its
covariance and does the two steps the model of :mod:`rattle6d.estimation.ekf`
prescribes; :class:`~rattle6d.estimation.ekf.ParameterEkf` adds input checks,
the history for relinearisation and the consistency test on top. The posterior
CRLB (:mod:`~rattle6d.estimation.crlb`) runs the core along the truth.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2

from rattle6d.estimation.actuation import ActuatorModel
from rattle6d.estimation.arm_modes import ArmModes
from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.estimate import EkfCounters, Estimate, UpdateReport
from rattle6d.estimation.filter_steps import FilterSteps
from rattle6d.estimation.relinearisation import FilterState
from rattle6d.estimation.settings import EkfSettings, NoiseModel, resolved_std
from rattle6d.estimation.twist_model import TwistModel
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.model.parameters import InertialParameters

#: Updates between two full positive-definiteness checks (Cholesky) of P.
FULL_CHECK_EVERY = 16
#: Smallest eigenvalue kept when a covariance is repaired (relative to the largest).
REPAIR_FLOOR = 1e-14
#: An update taking a parameter coordinate further than this from the prior's is
#: projected back onto the bound (a numerical guard: e^12 is a factor 1.6e5 on a
#: mass or a moment).
ETA_BOUND = 12.0


class EkfCore:
    """State, covariance, prediction and correction of the parameter EKF.

    Args:
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec` or its name).
        prior: Initial estimate of the body (also holds the parameters not estimated).
        settings: Filter settings.
        noise: What the filter assumes about its sensor and actuators.
        arm: The arm-servo modes, or none (a rigid body).
    """

    def __init__(
        self,
        mode: ModeSpec | str,
        prior: InertialParameters,
        settings: EkfSettings,
        noise: NoiseModel,
        arm: ArmModes | None = None,
    ):
        mode = mode_spec(mode)
        self.settings = s = settings
        self.noise = n = noise
        estimated = s.parameters or mode.default_estimated
        self.coordinates = ParameterCoordinates(mode, estimated, prior)
        self.model = TwistModel(self.coordinates)
        self.mode = mode
        self.arm = arm
        self.actuators = ActuatorModel(n)
        self.nv, self.np_ = self.model.nv, self.coordinates.size
        self.nf = arm.size if arm is not None else 0
        self.n = self.nv + self.np_ + self.nf
        self._eta = slice(self.nv, self.nv + self.np_)
        self.names = self.coordinates.names
        prior_std, walk = resolved_std(s, prior, self.names)
        #: Prior std of the mass [kg]; none when the mass is not estimated.
        self.prior_mass_std_kg = (
            float(prior_std[self.names.index("m")]) if "m" in self.names else None
        )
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
        self._arm_eta, self._arm_set, self._logdet = None, False, 0.0
        self.steps = FilterSteps(self.model, self.nf, compile=s.compile)
        self._setup_buffers()
        self.reset_state(prior)

    def _setup_buffers(self) -> None:
        """Bind the compiled steps' inputs and outputs to arrays written in place."""
        nv, np_, nf, n = self.nv, self.np_, self.nf, self.n
        self._h = np.zeros((nv, n))  # measurement matrix [I 0 C]
        self._h[:, :nv] = np.eye(nv)
        self._checks = 0
        zeros = np.zeros
        # CasADi reads matrices column-major: a matrix goes in as its transpose
        # (P and the random walk are symmetric)
        self._pin = [zeros(n), zeros((n, n)), zeros(nv), zeros(np_), zeros(1), zeros(1)]
        self._pin += [zeros(nv), self.walk_rate.copy(), self.twist_density_var.copy()]
        if nf:
            shapes = [nv, nv, (nf, nf), (nv, nf), (nv, nf), (nv, nf * nf)]
            self._pin += [zeros(sh) for sh in shapes]
        self._pout = [zeros(n), zeros((n, n)), zeros(1)]
        self._cin = [zeros(n), zeros((n, n)), zeros(nv), zeros((nf, nv))]
        self._cin += [self.meas_var.copy(), self._prior_eta.copy()]
        self._cout = [zeros(nv), zeros(1), zeros(1), zeros(n), zeros((n, n)), zeros(1), zeros(1)]
        self._arm_blocks = None
        self._predict, self._correct = None, None
        for fn, ins, outs, attr in (
            (self.steps.predict_fn, self._pin, self._pout, "_predict"),
            (self.steps.correct_fn, self._cin, self._cout, "_correct"),
        ):
            buf, run = fn.buffer()
            for k, arr in enumerate(ins):
                buf.set_arg(k, memoryview(arr))
            for k, arr in enumerate(outs):
                buf.set_res(k, memoryview(arr))
            setattr(self, attr, (buf, run))  # the buffer must outlive its runs

    # ---- state ---------------------------------------------------------------------------
    def reset_state(self, prior: InertialParameters | None = None, time_s: float = 0.0) -> None:
        """Restart from a prior body (default: the construction prior); twist unknown."""
        eta = self._prior_eta if prior is None else self.coordinates.from_parameters(prior)
        self.z = np.concatenate([np.zeros(self.nv), eta, np.zeros(self.nf)])
        self.P = np.zeros((self.n, self.n))
        self.P[: self.nv, : self.nv] = self.R
        self.P[self._eta, self._eta] = self.prior_covariance
        self._arm_prior = eta  # the payload the arm carries until the data know better
        if self.arm is not None:  # arm at rest at the grasp pose, up to the actuator noise
            self._set_arm(eta)
            flex = slice(self.nv + self.np_, self.n)
            self.P[flex, flex] = self.arm.stationary_covariance(self.wrench_var)
        self.time_s = float(time_s)
        self.initialised = False
        self.counters = EkfCounters()
        self._lag = np.zeros(self.nv)
        self._rejections = 0
        nan = np.full(self.nv, np.nan)
        self.last_report = UpdateReport("missing", nan, float("nan"), self.gate)

    @property
    def eta(self) -> np.ndarray:
        """Parameter coordinates."""
        return self.z[self._eta]

    @property
    def twist(self) -> np.ndarray:
        """Filtered body twist (of the composite body: the arm modes excluded)."""
        return self.z[: self.nv]

    @property
    def parameter_covariance(self) -> np.ndarray:
        """Covariance of ``eta``."""
        return self.P[self._eta, self._eta]

    def _set_arm(self, eta: np.ndarray | None) -> None:
        """Arm modes for the payload of ``eta`` (none: the empty arm)."""
        if eta is None and self._arm_eta is None and self._arm_set:
            return
        self.arm.set_body(None if eta is None else self.coordinates.to_parameters(eta))
        self._h[:, self.nv + self.np_ :] = self.arm.C
        self._cin[3][:] = self.arm.C.T
        self._arm_blocks = None  # new modes, new transition
        self._arm_eta, self._arm_set = eta, True

    def _arm_body(self) -> np.ndarray:
        """Coordinates whose payload the arm modes carry: what is known of it.

        The estimate's when its mass is better determined than the prior's (or
        the mass is not estimated), else the prior's; :meth:`ArmModes.payload_of`
        makes either a physical payload (none when the mass is below the robot
        proper's). A payload from a wide estimate, the difference of two close
        bodies, can be far off: the prior is the better guess until the data
        have said more than it.
        """
        if self.prior_mass_std_kg is None:
            return self.eta.copy()
        i = self.nv + self.names.index("m")
        std = np.exp(self.z[i]) * np.sqrt(max(self.P[i, i], 0.0))
        return self.eta.copy() if std < self.prior_mass_std_kg else self._arm_prior

    def _follow_payload(self) -> None:
        """Rebuild the arm modes for :meth:`_arm_body` (no-op without an arm or if unchanged)."""
        if self.arm is None:
            return
        eta = self._arm_body()
        if self._arm_eta is not None and np.array_equal(eta, self._arm_eta):
            return
        self._set_arm(eta)

    def _state(self) -> FilterState:
        return FilterState(
            self.z, self.P, self._lag, self.time_s, self.initialised, self._rejections
        ).copy()

    def _restore(self, st: FilterState) -> None:
        st = st.copy()
        self.z, self.P, self._lag, self.time_s = st.z, st.P, st.lag, st.time_s
        self.initialised, self._rejections = st.initialised, st.rejections

    # ---- the two steps -----------------------------------------------------------------
    def propagate(self, wrench: np.ndarray, dt_s: float, eta_lin: np.ndarray | None = None) -> bool:
        """One prediction under the saturated command ``wrench`` (:mod:`.filter_steps`).

        Args:
            wrench: Commanded body wrench at CM0, already saturated.
            dt_s: Step [s] (> 0).
            eta_lin: Where the parameters are linearised (none: the estimate).

        Returns:
            False when the dynamics are not finite there (the clock still runs).
        """
        self.time_s += dt_s
        lag0 = self._lag
        u, self._lag, k, h, decay = self.actuators.advance(lag0, wrench, dt_s)
        if not self.initialised:
            return True
        a = self._pin
        a[0][:] = self.z
        a[1][:] = self.P
        a[2][:] = u
        a[3][:] = self.z[self._eta] if eta_lin is None else eta_lin
        a[4][0], a[5][0] = dt_s, k
        if self.actuators.period_s > 0:
            np.multiply(u, self.noise.multiplicative_std, out=a[6])
            a[6] *= a[6]
            a[6] += self.wrench_var
        else:  # continuous actuators: no noise of their own
            a[6][:] = 0.0
        if self.arm is not None:
            a[9][:] = wrench
            np.subtract(lag0, wrench, out=a[10])
            blocks = self.arm.transition(k, h, decay)
            if blocks is not self._arm_blocks:
                for dst, src in zip(a[11:], blocks, strict=True):
                    dst[:] = src.T
                self._arm_blocks = blocks
        self._predict[1]()
        z, cov, check = self._pout
        if not math.isfinite(check[0]):
            self.counters.refused_predictions += 1
            return False
        self.z = z.copy()
        self.P = cov.copy()
        self.counters.predictions += 1
        return True

    def correct(self, y: np.ndarray) -> UpdateReport:
        """One measurement update with a finite measured twist ``y`` (gated)."""
        nv = self.nv
        if not self.initialised:
            self._resynchronise(y, count=False)
            self.initialised = True
            return self._report("initialised", np.zeros(nv), 0.0)
        if not math.isfinite(self.P.sum()):
            self._repair()
        innov, nis, logdet, z_new, cov_new, check, largest = self._corrected(y)
        if not (math.isfinite(nis) and nis >= 0):  # P not positive definite
            self._repair()
            innov, nis, logdet, z_new, cov_new, check, largest = self._corrected(y)
        innov = innov.copy()
        if not (math.isfinite(nis) and nis >= 0):  # nothing sensible left: keep the state
            self.counters.rejected_outliers += 1
            return self._report("rejected", innov, float("inf"))
        self._logdet = logdet
        if nis > self.gate:
            self._rejections += 1
            self.counters.rejected_outliers += 1
            if self._rejections <= self.settings.max_consecutive_rejections:
                return self._report("rejected", innov, nis)
            self._resynchronise(y)
            return self._report("resynchronised", innov, nis)
        self._rejections = 0
        if not math.isfinite(check):
            self.counters.rejected_outliers += 1
            return self._report("rejected", innov, nis)
        z_new = z_new.copy()
        if largest > ETA_BOUND:
            # projected onto the bound, the covariance updated all the same: refusing
            # the update would keep a wide covariance, and every later gain, as it is
            offset = z_new[self._eta] - self._prior_eta
            z_new[self._eta] = self._prior_eta + np.clip(offset, -ETA_BOUND, ETA_BOUND)
            self.counters.bounded_updates += 1
        self.z = z_new
        self.P = cov_new.copy()  # symmetric to the bit
        self._check_covariance()
        self.counters.updates += 1
        return self._report("updated", innov, nis)

    def _corrected(self, y: np.ndarray):
        """The compiled correction at the current state: its outputs, scalars as floats."""
        a = self._cin
        a[0][:] = self.z
        a[1][:] = self.P
        a[2][:] = y
        self._correct[1]()
        innov, nis, logdet, z_new, cov_new, check, largest = self._cout
        scalars = float(nis[0]), float(logdet[0])
        return innov, *scalars, z_new, cov_new, float(check[0]), float(largest[0])

    # ---- outputs -----------------------------------------------------------------------------
    def estimate(self) -> Estimate:
        """The current estimate with delta-method std in named units."""
        eta = self.eta.copy()
        cov = self.parameter_covariance.copy()
        named, jac = self.coordinates.named_and_jacobian(eta)
        var = np.einsum("ij,jk,ik->i", jac, cov, jac)  # diag(J P J^T), the delta method
        return Estimate(
            time_s=self.time_s,
            names=self.names,
            coordinates=eta,
            covariance=cov,
            named=named,
            named_std=np.sqrt(np.clip(var, 0.0, None)),
            counters=EkfCounters(**vars(self.counters)),
            body_of=self.coordinates.to_parameters,
        )

    def nees(self, truth: InertialParameters) -> float:
        """Normalised estimation error squared of the parameters in filter coordinates."""
        err = self.coordinates.from_parameters(truth) - self.eta
        return float(err @ np.linalg.solve(self.parameter_covariance, err))

    # ---- internals -----------------------------------------------------------------------
    def _report(self, status: str, innov: np.ndarray, nis: float) -> UpdateReport:
        self.last_report = UpdateReport(status, innov, nis, self.gate)
        return self.last_report

    def _resynchronise(self, y: np.ndarray, count: bool = True) -> None:
        """The twist from the measurement (less the arm's share); its covariance is R."""
        nv = self.nv
        self.z[:nv] = y - self._h[:, nv + self.np_ :] @ self.z[nv + self.np_ :]
        self.P[:nv, :] = 0.0
        self.P[:, :nv] = 0.0
        self.P[:nv, :nv] = self.R
        self._rejections = 0
        self.counters.resynchronised += int(count)

    def _check_covariance(self) -> None:
        """Check the diagonal every update and a full Cholesky every few."""
        self._checks += 1
        diag = self.P.diagonal()
        if not (diag.min() > 0 and math.isfinite(diag.sum())):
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
            p[self._eta, self._eta] = self.prior_covariance
            p[self.nv + self.np_ :, self.nv + self.np_ :] = np.eye(self.nf) * REPAIR_FLOOR
        p = 0.5 * (p + p.T)
        eig, vec = np.linalg.eigh(p)
        floor = max(REPAIR_FLOOR * max(eig.max(), 0.0), 1e-300)
        self.P = (vec * np.clip(eig, floor, None)) @ vec.T
        self.P = 0.5 * (self.P + self.P.T)
        self.counters.repaired_covariance += 1
