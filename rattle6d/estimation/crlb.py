r"""Cramér-Rao lower bound and estimator efficiency.

:math:`\mathrm{CRLB} = (F_{prior} + F)^{-1}` with ``F`` from :mod:`.fisher`; the
efficiency of an estimator on a run is :math:`\mathrm{tr}(P)/\mathrm{tr}(\mathrm{CRLB})`
(>= 1 for an unbiased estimator, 1 when efficient), overall and per parameter
(:math:`P_{ii} / \mathrm{CRLB}_{ii}`).

Two bounds: :func:`crlb` inverts the sensor-noise-only FIM of :mod:`.fisher`
(the paper's, what the planner maximises: no process noise, so it is the
tighter, optimistic one), and :func:`posterior_crlb` includes the actuator
noise and the random walk (the bound an EKF on the real plant can reach).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rattle6d.estimation.settings import EkfSettings, NoiseModel
from rattle6d.exceptions import EstimationError
from rattle6d.model.parameters import InertialParameters


def crlb(information: np.ndarray) -> np.ndarray:
    """Inverse of a Fisher information matrix (symmetric positive definite).

    Raises:
        EstimationError: If the information is singular or not positive definite
            (a parameter is not observable: add prior information).
    """
    info = np.asarray(information, dtype=float)
    info = 0.5 * (info + info.T)
    try:
        chol = np.linalg.cholesky(info)
    except np.linalg.LinAlgError:
        eig = np.linalg.eigvalsh(info)
        raise EstimationError(
            f"Fisher information is not positive definite (smallest eigenvalue {eig[0]:.3g}); "
            "some parameter is unobservable: add prior information"
        ) from None
    inv_l = np.linalg.inv(chol)
    return inv_l.T @ inv_l


@dataclass(frozen=True)
class Efficiency:
    """Estimator covariance against the CRLB.

    Attributes:
        total: ``tr(P) / tr(CRLB)``.
        per_parameter: ``P_ii / CRLB_ii``.
        names: Parameter (coordinate) names, for display.
    """

    total: float
    per_parameter: np.ndarray
    names: tuple[str, ...]

    def as_dict(self) -> dict[str, float]:
        """Per-parameter ratios keyed by name plus ``"total"``."""
        out = {n: float(r) for n, r in zip(self.names, self.per_parameter, strict=True)}
        out["total"] = self.total
        return out


def efficiency(covariance: np.ndarray, bound: np.ndarray, names: tuple[str, ...]) -> Efficiency:
    """Efficiency of a covariance ``P`` against a bound, both in the same coordinates."""
    p, b = np.asarray(covariance, dtype=float), np.asarray(bound, dtype=float)
    if p.shape != b.shape or p.shape[0] != len(names):
        raise EstimationError(f"covariance {p.shape} and bound {b.shape} must match {len(names)}")
    return Efficiency(float(np.trace(p) / np.trace(b)), np.diag(p) / np.diag(b), tuple(names))


def posterior_crlb(
    mode: str,
    prior: InertialParameters,
    settings: EkfSettings,
    noise: NoiseModel,
    twists: np.ndarray,
    wrenches: np.ndarray,
    dts: np.ndarray,
    truth: InertialParameters,
) -> np.ndarray:
    r"""Posterior CRLB of the parameters with the filter's process noise (Tichavsky 1998).

    For additive Gaussian noise the posterior information obeys the Riccati
    recursion of the EKF with its Jacobians evaluated at the *true* states,
    :math:`P^-_{k+1} = F_k P_k F_k^T + Q_k`,
    :math:`P_{k+1} = ((P^-_{k+1})^{-1} + H^T R^{-1} H)^{-1}`, which is what this
    runs (the EKF's own predict/update on the truth, with zero innovations). Unlike
    :func:`crlb` of the sensor-only FIM, it accounts for the actuator noise and
    random walk, so ``tr(P) / tr(PCRLB)`` close to 1 means an efficient filter.

    Args:
        mode: The mode.
        prior: The filter's prior body (its covariance is the prior information).
        settings: The filter's settings.
        noise: The filter's noise model.
        twists: ``(N+1) x nv`` true twists at the measurement times.
        wrenches: ``N x nu`` commands held over each interval.
        dts: ``N`` intervals [s].
        truth: The true body.

    Returns:
        The bound on the covariance of ``eta`` (``p x p``).
    """
    from rattle6d.estimation.ekf_core import EkfCore

    ekf = EkfCore(mode, prior, settings, noise)  # rigid body: no arm modes
    eta_true = ekf.coordinates.from_parameters(truth)
    twists = np.asarray(twists, dtype=float)
    limit = None if noise.wrench_limit is None else np.asarray(noise.wrench_limit, dtype=float)
    ekf.correct(twists[0])
    for k, (u, dt) in enumerate(zip(np.asarray(wrenches, dtype=float), dts, strict=True)):
        ekf.z[: ekf.nv] = twists[k]
        ekf.z[ekf.nv :] = eta_true
        ekf.propagate(u if limit is None else np.clip(u, -limit, limit), float(dt))
        ekf.correct(ekf.twist.copy())  # zero innovation: covariance update only
    return ekf.parameter_covariance.copy()
