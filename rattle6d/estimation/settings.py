"""Settings of the parameter EKF (scenario section ``[estimator]``) and its noise model.

:class:`EkfSettings` holds the filter's design choices (what to estimate, the
prior, the random walk, the gate); :class:`NoiseModel` what the filter assumes
about its sensor and actuators. The noise model has no defaults of its own:
the component factory derives it from the truth simulator's settings
(:func:`rattle6d.loop.components.filter_noise`), so the filter and the plant
it runs against cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rattle6d.exceptions import EstimationError, SettingsError
from rattle6d.model.mode import NAMES_6DOF, ModeSpec
from rattle6d.model.parameters import InertialParameters
from rattle6d.settings import Settings, setting

#: 6-DOF inertia entries estimated together (the Cholesky coordinates couple them).
INERTIA_GROUPS = (("Ixx", "Iyy", "Izz"), ("Ixy", "Ixz", "Iyz"))
#: Random-walk density of a parameter not named in ``random_walk_std``, as a
#: fraction of its prior std per sqrt(s).
RANDOM_WALK_FRACTION = 1e-4


@dataclass(frozen=True)
class EkfSettings(Settings):
    """Parameter EKF settings.

    Attributes:
        parameters: Named parameters to estimate; none: all of the mode
            (``m, cx, cy, Izz`` on the table, the 10 of ``NAMES_6DOF`` on the ISS).
            In 6-DOF the inertia entries go by groups (``Ixx, Iyy, Izz``;
            ``Ixy, Ixz, Iyz``).
        initial_guess: What the robot believes before learning, per named parameter
            (inertia about the CoM) [kg, m, kg m^2]; parameters not named keep the
            values of the robot proper (its own body, without the payload).
        prior_std: Prior standard deviation per estimated parameter (SI units); missing
            ones: 30 % of m and of each principal moment, 5 cm on the CoM offsets,
            10 % of the largest moment on the products of inertia.
        random_walk_std: Random-walk density per estimated parameter
            [unit / sqrt(s)]; missing ones: 1e-4 times the prior std.
        chi2_gate: Innovation NIS above which a twist measurement is rejected; none:
            the 99.9 % quantile of chi-square with the twist size.
        max_consecutive_rejections: After this many rejections in a row the next
            measurement is accepted by re-synchronising the twist (never the
            parameters).
        twist_noise_density: Extra twist process noise for effects the filter does
            not model (friction, drag, disturbances), linear and angular
            [m/s/sqrt(s), rad/s/sqrt(s)].
        relinearisation_threshold: When the estimate has moved by more than this
            many standard deviations (Mahalanobis, in the current covariance; or in
            some coordinate's prior standard deviation) from the point the kept
            history was linearised at, the history is filtered again linearised at
            the estimate (Gauss-Newton); none: never (a plain EKF).
        relinearisation_iterations: Most passes over the history per relinearisation.
        relinearisation_window_s: History kept for relinearisation [s]; when it is
            full it is committed (the filter goes on from its current state).
        consistency_window_s: Window of the innovation consistency test [s]: when
            the NIS summed over it (rejected measurements included) exceeds its
            chi-square quantile, the parameter covariance is re-opened as after a
            payload change, by the default prior std (see ``prior_std``) taken at
            the current estimate; none: no test.
        consistency_false_alarm: Probability that a consistent filter fails one
            window of the test.
        reinflation_growth: A failed window re-opens the covariance by this many
            times the reference one (wide: the prior has proved wrong, so it must
            not keep the estimate near it); the third failed window in a row
            restarts the parameters from the prior body (the estimate is lost).
        plausible_mass_factor: The loop hands an estimate to the planners and the
            controller only if its mass lies within this factor of the initial
            guess's (either way) with a std below the mass itself; otherwise they
            keep the last plausible estimate (counted as ``implausible_estimates``);
            none: any finite estimate.
        compile: Run the filter's prediction and correction compiled with gcc
            (kept in the solver store; the same bits as CasADi's virtual machine,
            which is used without a compiler).
    """

    parameters: tuple[str, ...] | None = setting(None, choices=NAMES_6DOF, nullable=True)
    initial_guess: dict[str, float] = setting(factory=dict, keys=NAMES_6DOF)
    prior_std: dict[str, float] = setting(factory=dict, keys=NAMES_6DOF, gt=0.0)
    random_walk_std: dict[str, float] = setting(factory=dict, keys=NAMES_6DOF, ge=0.0)
    chi2_gate: float | None = setting(None, gt=0.0, nullable=True, finite=False)
    max_consecutive_rejections: int = setting(25, ge=1, le=100000)
    twist_noise_density: tuple[float, float] = setting((2e-5, 2e-5), ge=0.0, length=(2,))
    relinearisation_threshold: float | None = setting(3.0, gt=0.0, nullable=True)
    relinearisation_iterations: int = setting(2, ge=1, le=50)
    relinearisation_window_s: float = setting(10.0, gt=0.0, le=600.0)
    consistency_window_s: float | None = setting(1.0, gt=0.0, nullable=True)
    consistency_false_alarm: float = setting(1e-6, gt=0.0, lt=0.5)
    reinflation_growth: float = setting(10.0, ge=1.0, le=1e6)
    plausible_mass_factor: float | None = setting(10.0, gt=1.0, nullable=True)
    compile: bool = setting(True)

    def check(self) -> None:
        """Distinct parameters; positive guesses of mass and principal moments."""
        if self.parameters is not None:
            if not self.parameters:
                raise SettingsError("parameters", "must name at least one parameter", [])
            if len(set(self.parameters)) != len(self.parameters):
                raise SettingsError("parameters", "must be distinct", list(self.parameters))
        for name in ("m", "Ixx", "Iyy", "Izz"):
            if name in self.initial_guess and not self.initial_guess[name] > 0:
                raise SettingsError(
                    f"initial_guess.{name}", "must be > 0", self.initial_guess[name]
                )

    def check_mode(self, mode: ModeSpec) -> None:
        """Refuse what the mode cannot estimate (raises :class:`SettingsError`).

        Estimated parameters must belong to the mode, 6-DOF inertia entries go by
        groups, and priors / random walks name estimated parameters only.
        """
        names = self.parameters or mode.default_estimated
        for i, n in enumerate(names):
            if n not in mode.parameter_names:
                allowed = ", ".join(mode.parameter_names)
                raise SettingsError(f"parameters[{i}]", f"must be one of {allowed}", n)
        if not mode.planar:
            for group in INERTIA_GROUPS:
                hit = set(names).intersection(group)
                if hit and len(hit) != 3:
                    raise SettingsError(
                        "parameters",
                        f"must hold all or none of {', '.join(group)} (6-DOF inertia groups)",
                        list(names),
                    )
        for key in ("prior_std", "random_walk_std"):
            for n in getattr(self, key):
                if n not in names:
                    raise SettingsError(
                        f"{key}.{n}", f"is not estimated (estimated: {', '.join(names)})"
                    )

    def initial_body(self, nominal: InertialParameters) -> InertialParameters:
        """The filter's initial body: :attr:`initial_guess` over ``nominal``'s values.

        Raises:
            ParameterError: The guess is not a physical body (e.g. triangle inequality).
        """
        named = dict(zip(NAMES_6DOF, nominal.named(), strict=True))
        named.update({k: float(v) for k, v in self.initial_guess.items()})
        return InertialParameters.from_named(np.array([named[n] for n in NAMES_6DOF]))


@dataclass(frozen=True)
class NoiseModel(Settings):
    """What the filter assumes about its sensor and actuators (no defaults).

    Attributes:
        twist_std: Twist measurement noise per axis, linear [m/s] and angular [rad/s].
        wrench_std: Additive noise of the applied wrench per axis, force [N] and
            torque [N m].
        multiplicative_std: Relative noise of the applied wrench.
        actuator_period_s: Period at which the actuators apply a new wrench, held
            with fresh noise over the period [s] (the simulator's internal step); 0:
            continuous actuators without noise of their own.
        actuator_time_constant_s: Known first-order lag of the actuators [s], updated
            once per actuator period; the filter runs the command through it (0: none).
        wrench_limit: Known per-axis saturation of the command (the mode's wrench
            layout), or none; the filter clips the command as the actuators do.
    """

    twist_std: tuple[float, float] = setting(gt=0.0, length=(2,))
    wrench_std: tuple[float, float] = setting(ge=0.0, length=(2,))
    multiplicative_std: float = setting(ge=0.0)
    actuator_period_s: float = setting(ge=0.0)
    actuator_time_constant_s: float = setting(ge=0.0)
    wrench_limit: tuple[float, ...] | None = setting(gt=0.0, nullable=True)


def default_prior_std(prior: InertialParameters, names: tuple[str, ...]) -> dict[str, float]:
    """Default prior std per named parameter (see :attr:`EkfSettings.prior_std`)."""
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
    for key in (*settings.prior_std, *settings.random_walk_std):
        if key not in names:
            raise EstimationError(
                f"estimator: '{key}' has a prior or random walk but is not estimated "
                f"(estimated: {', '.join(names)})"
            )
    prior_std = np.array([settings.prior_std.get(n, defaults[n]) for n in names], dtype=float)
    walk = np.array(
        [
            settings.random_walk_std.get(n, RANDOM_WALK_FRACTION * s)
            for n, s in zip(names, prior_std, strict=True)
        ],
        dtype=float,
    )
    return prior_std, walk
