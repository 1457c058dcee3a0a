r"""Cramér-Rao lower bound and estimator efficiency.

:math:`\mathrm{CRLB} = (F_{prior} + F)^{-1}` with ``F`` from :mod:`.fisher`; the
efficiency of an estimator on a run is :math:`\mathrm{tr}(P)/\mathrm{tr}(\mathrm{CRLB})`
(>= 1 for an unbiased estimator, 1 when efficient), overall and per parameter
(:math:`P_{ii} / \mathrm{CRLB}_{ii}`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rattle6d.exceptions import EstimationError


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
