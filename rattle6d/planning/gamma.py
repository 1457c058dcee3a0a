r"""Schedules of the information weight :math:`\gamma` (paper eq. (6), Sec. IV-A).

``GetInfoWeight(k)`` of the paper's Algorithm 1: each schedule maps the time
since the start of the global plan (and, for the covariance-driven one, the
estimator's current parameter covariance) to the weight of the information
term of the local planner. All schedules share one small interface,
``schedule(time_s, covariance=None) -> float``, so the loop can swap them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from rattle6d.exceptions import ParameterError

GammaKind = Literal["constant", "step", "exponential", "covariance"]
GAMMA_KINDS: tuple[str, ...] = ("constant", "step", "exponential", "covariance")


class GammaSchedule(Protocol):
    """Information weight as a function of time and parameter covariance."""

    def __call__(self, time_s: float, covariance: np.ndarray | None = None) -> float:
        r"""Weight :math:`\gamma \ge 0` at ``time_s`` [s] since the global plan's start."""
        ...


def _check_nonnegative(name: str, value: float) -> float:
    if not math.isfinite(value) or value < 0:
        raise ParameterError(f"{name} must be a finite number >= 0; got {value}")
    return float(value)


def _check_positive(name: str, value: float) -> float:
    if not math.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} must be a finite number > 0; got {value}")
    return float(value)


@dataclass(frozen=True)
class ConstantGamma:
    r""":math:`\gamma(t) = \gamma_0`.

    Attributes:
        gamma0: The weight (>= 0; 0 gives the non-informative planner).
    """

    gamma0: float

    def __post_init__(self) -> None:
        _check_nonnegative("gamma0", self.gamma0)

    def __call__(self, time_s: float, covariance: np.ndarray | None = None) -> float:
        """Return ``gamma0``."""
        return self.gamma0


@dataclass(frozen=True)
class StepGamma:
    r"""Piecewise-constant weight by fractions of the global horizon.

    Defaults to the authors' schedule: :math:`\gamma_0 \times (1, 0.8, 0.4, 0)`
    over the four quarters of the global plan; after the horizon the last level holds.

    Attributes:
        gamma0: Weight scale (>= 0).
        horizon_s: Duration of the global plan [s] (> 0).
        levels: Relative levels of the equal-length segments.
    """

    gamma0: float
    horizon_s: float
    levels: tuple[float, ...] = (1.0, 0.8, 0.4, 0.0)

    def __post_init__(self) -> None:
        _check_nonnegative("gamma0", self.gamma0)
        _check_positive("horizon_s", self.horizon_s)
        if not self.levels:
            raise ParameterError("StepGamma.levels must hold at least one level")
        for level in self.levels:
            _check_nonnegative("StepGamma level", level)

    def __call__(self, time_s: float, covariance: np.ndarray | None = None) -> float:
        """Level of the segment holding ``time_s`` (first one before t = 0)."""
        n = len(self.levels)
        index = math.floor(max(time_s, 0.0) / self.horizon_s * n)
        return self.gamma0 * self.levels[min(index, n - 1)]


@dataclass(frozen=True)
class ExponentialGamma:
    r""":math:`\gamma(t) = \gamma_0 e^{-t / \tau}` with :math:`\tau = f\, T_{global}`.

    The paper used :math:`f = 1/10` (Sec. IV-A); the authors' code ``f = 1/8``
    with a cut to zero below 0.1 of :math:`\gamma_0` (``cutoff``).

    Attributes:
        gamma0: Initial weight (>= 0).
        horizon_s: Duration of the global plan ``T_global`` [s] (> 0).
        time_constant_fraction: ``f`` (> 0).
        cutoff: Relative level below which the weight is 0 (0 = never cut).
    """

    gamma0: float
    horizon_s: float
    time_constant_fraction: float = 0.1
    cutoff: float = 0.0

    def __post_init__(self) -> None:
        _check_nonnegative("gamma0", self.gamma0)
        _check_positive("horizon_s", self.horizon_s)
        _check_positive("time_constant_fraction", self.time_constant_fraction)
        _check_nonnegative("cutoff", self.cutoff)

    @property
    def time_constant_s(self) -> float:
        r""":math:`\tau` [s]."""
        return self.time_constant_fraction * self.horizon_s

    def __call__(self, time_s: float, covariance: np.ndarray | None = None) -> float:
        """Decayed weight at ``time_s`` (``gamma0`` before t = 0)."""
        relative = math.exp(-max(time_s, 0.0) / self.time_constant_s)
        return 0.0 if relative < self.cutoff else self.gamma0 * relative


@dataclass(frozen=True)
class CovarianceGamma:
    r"""Weight driven by the estimator's precision, off once the target is reached.

    With :math:`r = \min_i \sigma^{target}_i / \sigma_i` over the targeted
    parameters (the least converged one drives),

    .. math::
        \gamma = \gamma_0 (1 - r^2) \text{ for } r < 1, \qquad
        \gamma = 0 \text{ for } r \ge 1.

    It falls continuously as the standard deviations approach the targets and
    is exactly zero once every targeted parameter is at or below its target.

    ``law="authors"`` is the RATTLE authors' form instead (FACTS.md), with
    ``target_std`` as :math:`\sigma_{floor}` and the least converged parameter
    driving: :math:`\gamma = \gamma_0 e^{-\mathrm{rate}\, \sigma_{floor} / \sigma}`,
    0 once :math:`\sigma \le \mathrm{off\_ratio}\, \sigma_{floor}`.

    Attributes:
        gamma0: Weight far from the target (>= 0).
        target_std: Target standard deviation per parameter (estimator order);
            ``inf`` or ``nan`` marks a parameter that is not targeted.
        law: ``"quadratic"`` (above) or ``"authors"``.
        rate, off_ratio: Parameters of the authors' law.
    """

    gamma0: float
    target_std: tuple[float, ...]
    law: Literal["quadratic", "authors"] = "quadratic"
    rate: float = 5.0
    off_ratio: float = 2.2

    def __post_init__(self) -> None:
        _check_nonnegative("gamma0", self.gamma0)
        target = np.asarray(self.target_std, dtype=float)
        targeted = np.isfinite(target)
        if target.ndim != 1 or not targeted.any() or np.any(target[targeted] <= 0):
            raise ParameterError(
                "CovarianceGamma.target_std needs positive targets (inf/nan = not targeted), "
                f"at least one finite; got {self.target_std}"
            )

    def __call__(self, time_s: float, covariance: np.ndarray | None = None) -> float:
        """Weight for the current parameter covariance (matrix, or vector of variances).

        A covariance with non-finite or negative variances gives 0 (no excitation
        on a broken estimate).
        """
        if covariance is None:
            raise ParameterError("CovarianceGamma needs the parameter covariance; got None")
        cov = np.asarray(covariance, dtype=float)
        variance = np.diag(cov) if cov.ndim == 2 else cov.ravel()
        target = np.asarray(self.target_std, dtype=float)
        if self.law not in ("quadratic", "authors"):
            raise ParameterError(f"CovarianceGamma.law {self.law!r}; allowed: quadratic, authors")
        if variance.shape != target.shape:
            raise ParameterError(
                f"covariance has {variance.size} parameters, target_std {target.size}"
            )
        targeted = np.isfinite(target)
        var = variance[targeted]
        if not np.all(np.isfinite(var)) or np.any(var < 0):
            return 0.0
        ratio = float(np.min(target[targeted] / np.sqrt(np.maximum(var, 1e-300))))
        if self.law == "authors":
            if ratio >= 1.0 / self.off_ratio:
                return 0.0
            return self.gamma0 * math.exp(-self.rate * ratio)
        return 0.0 if ratio >= 1.0 else self.gamma0 * (1.0 - ratio**2)


def build_gamma_schedule(
    kind: str,
    gamma0: float,
    horizon_s: float | None = None,
    time_constant_fraction: float = 0.1,
    target_std: tuple[float, ...] | None = None,
) -> GammaSchedule:
    """Make a schedule by name (``constant``, ``step``, ``exponential``, ``covariance``).

    Raises:
        ParameterError: Unknown kind or a missing/invalid argument for it.
    """
    if kind == "constant":
        return ConstantGamma(gamma0)
    if kind in ("step", "exponential"):
        if horizon_s is None:
            raise ParameterError(f"gamma schedule {kind!r} needs the global horizon_s")
        if kind == "step":
            return StepGamma(gamma0, horizon_s)
        return ExponentialGamma(gamma0, horizon_s, time_constant_fraction)
    if kind == "covariance":
        if target_std is None:
            raise ParameterError("gamma schedule 'covariance' needs target_std")
        return CovarianceGamma(gamma0, tuple(target_std))
    raise ParameterError(f"unknown gamma schedule {kind!r}; allowed: {', '.join(GAMMA_KINDS)}")


def schedule_from_scenario(
    settings, horizon_s: float, target_std: tuple[float, ...] | None = None
) -> GammaSchedule:
    """Schedule from the scenario's ``[local_planner.gamma]`` section.

    Args:
        settings: ``rattle6d.scenario.settings.GammaSchedule`` (kind, gamma0, levels,
            time_constant_fraction, cutoff, rate, off_ratio).
        horizon_s: Duration of the global plan [s].
        target_std: ``covariance``: the precision floor per estimated parameter.
    """
    kind = settings.kind
    if kind == "constant":
        return ConstantGamma(settings.gamma0)
    if kind == "step":
        return StepGamma(settings.gamma0, horizon_s, tuple(settings.levels))
    if kind == "exponential":
        return ExponentialGamma(
            settings.gamma0, horizon_s, settings.time_constant_fraction, settings.cutoff
        )
    if kind == "covariance":
        if target_std is None:
            raise ParameterError("gamma schedule 'covariance' needs target_std")
        return CovarianceGamma(
            settings.gamma0, tuple(target_std), "authors", settings.rate, settings.off_ratio
        )
    raise ParameterError(f"unknown gamma schedule {kind!r}; allowed: {', '.join(GAMMA_KINDS)}")
