"""The one Runge-Kutta step every layer integrates with (symbolic or numeric)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def rk4(rate: Callable[[T], T], x: T, dt) -> T:
    r"""One classical fourth-order Runge-Kutta step of :math:`\dot x = r(x)`.

    Works on CasADi expressions and numpy arrays alike; inputs held constant over
    the step are closed over by ``rate``.

    Args:
        rate: :math:`r(x)`.
        x: State at the start of the step.
        dt: Step length [s].

    Returns:
        The state after ``dt``.
    """
    k1 = rate(x)
    k2 = rate(x + dt / 2 * k1)
    k3 = rate(x + dt / 2 * k2)
    k4 = rate(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
