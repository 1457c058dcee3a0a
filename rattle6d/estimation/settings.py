"""Settings of the parameter EKF (frozen dataclass) and defaults.

Measurement and wrench noise default to the truth simulator's defaults
(:mod:`rattle6d.sim.settings`), so a filter built with defaults matches the
default sensor model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import NAMES_3DOF, NAMES_6DOF
from rattle6d.model.parameters import InertialParameters

#: Parameters estimated when the settings name none.
DEFAULT_ESTIMATED = {"granite": NAMES_3DOF, "iss": NAMES_6DOF}


@dataclass(frozen=True)
class EkfSettings:
    """Parameter EKF settings.

    Attributes:
        estimated: Named parameters to estimate (``None``: all of the mode, i.e.
            ``m, cx, cy, Izz`` on granite, the 10 of ``NAMES_6DOF`` on the ISS).
        prior_std: Prior standard deviation per named parameter (SI units);
            missing ones default by :func:`default_prior_std`.
        random_walk_std: Random-walk density per named parameter [unit / sqrt(s)];
            missing ones default to ``1e-4`` times the prior std.
        velocity_noise_std_mps: Twist measurement noise, linear [m/s].
        angular_rate_noise_std_radps: Twist measurement noise, angular [rad/s].
        force_noise_std_N: Additive noise of the applied force per axis [N].
        torque_noise_std_Nm: Additive noise of the applied torque per axis [N m].
        multiplicative_noise_std: Relative noise of the applied wrench.
        wrench_noise_correlation_s: Correlation time of the wrench noise [s] (the
            simulator's internal step for white noise per step).
        twist_noise_density: Extra twist process noise (unmodelled effects: friction,
            arm flexibility), linear [m/s/sqrt(s)] and angular [rad/s/sqrt(s)].
        actuator_time_constant_s: Known first-order lag of the actuators [s]; the
            filter runs the command through it (0: none).
        wrench_limit: Known per-axis saturation of the command (length nu), or
            ``None``; the filter clips the command like the actuators do.
        chi2_gate: Innovation NIS above which a measurement is rejected
            (``None``: the 99.9 % quantile of chi-square with the twist size).
        max_consecutive_rejections: After this many rejections in a row the next
            measurement is accepted by re-synchronising the twist (never the
            parameters).
    """

    estimated: tuple[str, ...] | None = None
    prior_std: dict[str, float] = field(default_factory=dict)
    random_walk_std: dict[str, float] = field(default_factory=dict)
    velocity_noise_std_mps: float = 0.001
    angular_rate_noise_std_radps: float = 0.001
    force_noise_std_N: float = 0.005
    torque_noise_std_Nm: float = 0.0005
    multiplicative_noise_std: float = 0.0
    wrench_noise_correlation_s: float = 1.0 / 250.0
    twist_noise_density: tuple[float, float] = (2e-5, 2e-5)
    actuator_time_constant_s: float = 0.05
    wrench_limit: tuple[float, ...] | None = None
    chi2_gate: float | None = None
    max_consecutive_rejections: int = 25

    def __post_init__(self) -> None:
        for name in ("velocity_noise_std_mps", "angular_rate_noise_std_radps"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise EstimationError(f"EKF {name} must be finite and > 0, got {value}")
        for name in (
            "force_noise_std_N",
            "torque_noise_std_Nm",
            "multiplicative_noise_std",
            "wrench_noise_correlation_s",
            "actuator_time_constant_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise EstimationError(f"EKF {name} must be finite and >= 0, got {value}")
        if self.chi2_gate is not None and not self.chi2_gate > 0:
            raise EstimationError(f"EKF chi2_gate must be > 0 or None, got {self.chi2_gate}")


def default_prior_std(prior: InertialParameters, names: tuple[str, ...]) -> dict[str, float]:
    """Default prior std per named parameter.

    30 % of m and of each principal moment, 5 cm on the CoM offsets, 10 % of the
    largest moment on the products of inertia.
    """
    named = dict(zip(NAMES_6DOF, prior.named(), strict=True))
    i_max = max(named["Ixx"], named["Iyy"], named["Izz"])
    out = {}
    for n in names:
        if n == "m" or n in ("Ixx", "Iyy", "Izz"):
            out[n] = 0.3 * abs(named[n])
        elif n in ("cx", "cy", "cz"):
            out[n] = 0.05
        else:
            out[n] = 0.1 * i_max
    return out


def resolved_std(settings: EkfSettings, prior: InertialParameters, names: tuple[str, ...]):
    """Prior std and random-walk density vectors for ``names`` (defaults filled in)."""
    defaults = default_prior_std(prior, names)
    unknown = [n for n in (*settings.prior_std, *settings.random_walk_std) if n not in NAMES_6DOF]
    if unknown:
        raise EstimationError(f"unknown parameter names {unknown}; allowed: {NAMES_6DOF}")
    prior_std = np.array([settings.prior_std.get(n, defaults[n]) for n in names], dtype=float)
    walk = np.array(
        [settings.random_walk_std.get(n, 1e-4 * s) for n, s in zip(names, prior_std, strict=True)],
        dtype=float,
    )
    for what, vec in (("prior_std", prior_std), ("random_walk_std", walk)):
        if (
            not np.all(np.isfinite(vec))
            or np.any(vec < 0)
            or (what == "prior_std" and np.any(vec <= 0))
        ):
            raise EstimationError(f"EKF {what} must be finite and positive, got {vec}")
    return prior_std, walk
