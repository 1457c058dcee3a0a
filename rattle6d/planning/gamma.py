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
from rattle6d.settings import Settings, setting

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

    ``law="authors"`` is the RATTLE authors' form instead, with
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


#: Settings that apply to each kind of schedule (others are refused in a scenario).
KIND_FIELDS: dict[str, tuple[str, ...]] = {
    "constant": (),
    "step": ("levels",),
    "exponential": ("time_constant_fraction", "cutoff"),
    "covariance": ("law", "rate", "off_ratio", "target_std_fraction", "target_scale"),
}


@dataclass(frozen=True)
class GammaSettings(Settings):
    """The information-weight schedule of the local planner (``[local_planner.gamma]``).

    Attributes:
        kind: ``constant``, ``step`` (levels per equal fraction of the plan),
            ``exponential`` (tau = fraction of the global plan, cut below ``cutoff``)
            or ``covariance`` (driven by the estimator's std, off at the target).
        gamma0: Initial (or constant) weight.
        levels: ``step``: multipliers of gamma0, one per equal fraction of the plan
            (authors: 1, 0.8, 0.4, 0).
        time_constant_fraction: ``exponential``: tau as a fraction of the global
            plan duration (paper: 1/10).
        cutoff: ``exponential``: gamma / gamma0 below which gamma is 0 (authors: 0.1;
            the paper gives none: 0).
        law: ``covariance``: ``authors`` (gamma0 exp(-rate sigma_target / sigma),
            off once sigma <= off_ratio sigma_target) or ``quadratic``
            (gamma0 (1 - r^2), r = sigma_target / sigma).
        rate: ``covariance``, authors' law: exponent factor.
        off_ratio: ``covariance``, authors' law: sigma / sigma_target at which gamma
            turns off.
        target_std_fraction: ``covariance``: the target std of each estimated
            parameter, as a fraction of its scale.
        target_scale: ``covariance``: what the fraction applies to: ``prior_std``
            (the prior's spread) or ``body`` (the prior guess's own scales: the mass,
            its radius of gyration for the CoM, its mean principal inertia for
            inertias; the summary's time to precision uses the same scales).
    """

    kind: GammaKind = setting("exponential", choices=GAMMA_KINDS)
    gamma0: float = setting(30.0, ge=0.0, le=1e9)
    levels: tuple[float, ...] = setting((1.0, 0.8, 0.4, 0.0), ge=0.0, length=tuple(range(1, 65)))
    time_constant_fraction: float = setting(0.1, gt=0.0, le=100.0)
    cutoff: float = setting(0.1, ge=0.0, lt=1.0)
    law: Literal["quadratic", "authors"] = setting("authors", choices=("quadratic", "authors"))
    rate: float = setting(5.0, gt=0.0, le=1000.0)
    off_ratio: float = setting(2.2, ge=1.0, le=1000.0)
    target_std_fraction: float = setting(0.1, gt=0.0, le=1.0)
    target_scale: Literal["prior_std", "body"] = setting("prior_std", choices=("prior_std", "body"))

    def allowed_keys(self) -> tuple[str, ...]:
        """Keys a scenario may give for this kind of schedule (the loader refuses others)."""
        return ("kind", "gamma0", *KIND_FIELDS[self.kind])


def build_gamma_schedule(
    settings: GammaSettings,
    horizon_s: float,
    prior_std: np.ndarray | None = None,
    body_scale: np.ndarray | None = None,
) -> GammaSchedule:
    """The schedule a :class:`GammaSettings` describes.

    Args:
        settings: The schedule settings.
        horizon_s: Duration of the global plan [s] (step, exponential).
        prior_std: ``covariance``: prior std of each estimated parameter (the target
            is ``target_std_fraction`` of it).
        body_scale: ``covariance`` with ``target_scale = "body"``: the prior guess's
            scale of each estimated parameter.

    Raises:
        ParameterError: A covariance schedule without the scale it needs.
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
    scale = prior_std if settings.target_scale == "prior_std" else body_scale
    if scale is None:
        what = "prior std" if settings.target_scale == "prior_std" else "body scale"
        raise ParameterError(f"gamma schedule 'covariance' needs the {what}")
    target = tuple(settings.target_std_fraction * np.asarray(scale, dtype=float))
    return CovarianceGamma(settings.gamma0, target, settings.law, settings.rate, settings.off_ratio)
