r"""Time to precision: when each parameter's standard deviation reaches a target and stays.

The targets scale with the body itself, so one fraction serves every payload: the
mass by the mass, the CoM offsets by the radius of gyration
:math:`\sqrt{\mathrm{tr}(I)/(n\,m)}` (the length over which a CoM error matters
as much as an inertia error), and every inertia entry by the mean principal
inertia (``n`` principal moments estimated; 1 on the granite table).
"""

from __future__ import annotations

import math

import numpy as np

_COM = ("cx", "cy", "cz")
_PRINCIPAL = ("Ixx", "Iyy", "Izz")


def body_scales(theta: dict[str, float], names: tuple[str, ...]) -> dict[str, float]:
    """Scale of each named parameter of a body [SI].

    Args:
        theta: The body's parameters by name (``m`` and at least one principal moment).
        names: Parameters to give a scale.

    Returns:
        Name -> scale: the mass, the radius of gyration (CoM), the mean principal
        inertia (inertia entries).
    """
    mass = abs(theta["m"])
    principal = [abs(theta[n]) for n in _PRINCIPAL if n in theta]
    inertia = sum(principal) / len(principal)
    gyration_m = math.sqrt(inertia / mass)
    return {n: mass if n == "m" else gyration_m if n in _COM else inertia for n in names}


def precision_targets(theta_true: dict[str, float], fraction: float) -> dict[str, float]:
    """Standard-deviation target per estimated parameter [SI].

    Args:
        theta_true: The true parameters by name (``m`` and at least one principal
            moment among them).
        fraction: Target as a fraction of each parameter's scale, > 0.

    Returns:
        Name -> target standard deviation, for every name in ``theta_true``.
    """
    scale = body_scales(theta_true, tuple(theta_true))
    return {n: fraction * s for n, s in scale.items()}


def time_to_precision(
    t_s: np.ndarray, std: np.ndarray, names: tuple[str, ...], targets: dict[str, float]
) -> dict[str, float | None]:
    """First time after which each standard deviation stays at or below its target.

    Args:
        t_s: Sample times [s], shape (k,).
        std: Standard deviations at those times, shape (k, len(names)).
        names: Parameter names of the columns.
        targets: Name -> target standard deviation.

    Returns:
        Name -> time [s], or ``None`` when the target is not held at the end.
    """
    out: dict[str, float | None] = {}
    for j, name in enumerate(names):
        above = np.flatnonzero(~(std[:, j] <= targets[name]))  # NaN counts as above
        if len(t_s) == 0 or (len(above) and above[-1] == len(t_s) - 1):
            out[name] = None
        else:
            out[name] = float(t_s[above[-1] + 1]) if len(above) else float(t_s[0])
    return out
