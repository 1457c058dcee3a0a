r"""Smooth world constraints of the local planner, in planner coordinates.

Each object maps a position ``p`` (2-vector on the granite table, 3-vector on
the ISS; same frame as the state's position) to a residual ``c(p)`` that is
``>= 0`` when ``p`` is allowed (paper eq. (6), :math:`x \in \mathcal{X}_{free}`).
The loop builds them from the scenario world (inflating shapes by the robot's
bounding radius); the planner does not depend on the collision module.

Residuals are smooth (polynomial) so they enter the NLP as ordinary
inequalities; they are normalised to be dimensionless and O(1) near the surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np

from rattle6d.exceptions import PlanningError


class PositionConstraint(Protocol):
    """A smooth constraint ``c(p) >= 0`` on the planned position."""

    dim: int

    def expr(self, p):
        """Residual as a CasADi expression of the position ``p``."""
        ...

    def value(self, p: np.ndarray) -> float:
        """Residual at a numeric position (>= 0: allowed)."""
        ...


def _vec(name: str, values, dim: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=float).ravel()
    if arr.size not in (2, 3) or (dim is not None and arr.size != dim):
        raise PlanningError(f"{name} must have {dim or '2 or 3'} entries; got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise PlanningError(f"{name} must be finite; got {arr}")
    return arr


def _rotation(rotation, dim: int) -> np.ndarray:
    if rotation is None:
        return np.eye(dim)
    r = np.asarray(rotation, dtype=float)
    if r.shape != (dim, dim) or not np.allclose(r.T @ r, np.eye(dim), atol=1e-8):
        raise PlanningError(f"rotation must be a {dim}x{dim} rotation matrix")
    return r


def _numeric(constraint, p: np.ndarray) -> float:
    sym = ca.SX.sym("p", constraint.dim)
    return float(ca.Function("c", [sym], [constraint.expr(sym)])(np.asarray(p, dtype=float)))


@dataclass(frozen=True)
class EllipsoidKeepOut:
    r"""Keep out of an ellipsoid: :math:`c = \|R^T (p - p_c) / r\|^2 - 1 \ge 0`.

    Attributes:
        center_m: Centre in planner coordinates [m] (2 or 3 entries).
        radii_m: Semi-axes along the ellipsoid's own axes [m] (> 0, already inflated).
        rotation: Axes of the ellipsoid in planner coordinates (columns), default identity.
    """

    center_m: np.ndarray
    radii_m: np.ndarray
    rotation: np.ndarray | None = None
    dim: int = field(init=False)

    def __post_init__(self) -> None:
        center = _vec("EllipsoidKeepOut.center_m", self.center_m)
        radii = _vec("EllipsoidKeepOut.radii_m", self.radii_m, center.size)
        if np.any(radii <= 0):
            raise PlanningError(f"EllipsoidKeepOut.radii_m must be > 0; got {radii}")
        object.__setattr__(self, "center_m", center)
        object.__setattr__(self, "radii_m", radii)
        object.__setattr__(self, "rotation", _rotation(self.rotation, center.size))
        object.__setattr__(self, "dim", center.size)

    def expr(self, p):
        """Residual (CasADi)."""
        local = ca.DM(self.rotation.T) @ (p - ca.DM(self.center_m))
        return ca.sumsqr(local / ca.DM(self.radii_m)) - 1

    def value(self, p: np.ndarray) -> float:
        """Residual (numpy)."""
        local = self.rotation.T @ (np.asarray(p, dtype=float) - self.center_m)
        return float(np.sum((local / self.radii_m) ** 2) - 1)


def sphere_keep_out(center_m, radius_m: float) -> EllipsoidKeepOut:
    """Keep out of a sphere (a disc in 2-D) of ``radius_m`` (already inflated)."""
    center = _vec("sphere centre", center_m)
    return EllipsoidKeepOut(center, np.full(center.size, float(radius_m)))


@dataclass(frozen=True)
class CylinderKeepOut:
    r"""Keep out of a finite cylinder, smoothed as a super-ellipsoid (order ``2k``).

    .. math:: c = (\rho^2 / r^2)^k + (z / h)^{2k} - 1 \ge 0,

    with :math:`\rho` the distance from the axis and ``z`` the coordinate along
    it from the centre; ``k = 3`` encloses the cylinder within ~6 % of ``r``
    near its rims. In 2-D (the granite table, axis vertical) it is a disc.

    Attributes:
        center_m: Centre [m]; radius_m: radius [m]; half_length_m: half height [m].
        axis: Unit axis in planner coordinates (3-D only), default z.
        order: ``k``.
    """

    center_m: np.ndarray
    radius_m: float
    half_length_m: float = 1.0
    axis: np.ndarray | None = None
    order: int = 3
    dim: int = field(init=False)

    def __post_init__(self) -> None:
        center = _vec("CylinderKeepOut.center_m", self.center_m)
        if not (self.radius_m > 0 and self.half_length_m > 0):
            raise PlanningError("CylinderKeepOut radius_m and half_length_m must be > 0")
        axis = np.array([0.0, 0.0, 1.0]) if self.axis is None else np.asarray(self.axis, float)
        object.__setattr__(self, "center_m", center)
        object.__setattr__(self, "axis", axis / np.linalg.norm(axis))
        object.__setattr__(self, "dim", center.size)

    def expr(self, p):
        """Residual (CasADi)."""
        d = p - ca.DM(self.center_m)
        if self.dim == 2:
            return ca.sumsqr(d) / self.radius_m**2 - 1
        axis = ca.DM(self.axis)
        z = ca.dot(d, axis)
        rho2 = ca.sumsqr(d) - z**2
        k = self.order
        return (rho2 / self.radius_m**2) ** k + (z / self.half_length_m) ** (2 * k) - 1

    def value(self, p: np.ndarray) -> float:
        """Residual (numpy)."""
        return _numeric(self, p)


@dataclass(frozen=True)
class BoxKeepIn:
    r"""Stay inside an axis-aligned box: one linear residual per face, stacked.

    .. math:: c = [(p - p_{lo}) / s;\ (p_{hi} - p) / s] \ge 0,\quad s = 1\,\text{m}.

    Attributes:
        lower_m: Lower corner [m] (shrink it by the robot radius before).
        upper_m: Upper corner [m].
    """

    lower_m: np.ndarray
    upper_m: np.ndarray
    dim: int = field(init=False)

    def __post_init__(self) -> None:
        lo = _vec("BoxKeepIn.lower_m", self.lower_m)
        hi = _vec("BoxKeepIn.upper_m", self.upper_m, lo.size)
        if np.any(hi <= lo):
            raise PlanningError(f"BoxKeepIn needs upper > lower; got {lo} .. {hi}")
        object.__setattr__(self, "lower_m", lo)
        object.__setattr__(self, "upper_m", hi)
        object.__setattr__(self, "dim", lo.size)

    def expr(self, p):
        """Residuals (CasADi column of ``2 dim``)."""
        return ca.vertcat(p - ca.DM(self.lower_m), ca.DM(self.upper_m) - p)

    def value(self, p: np.ndarray) -> float:
        """Smallest residual (numpy)."""
        p = np.asarray(p, dtype=float)
        return float(np.min(np.concatenate([p - self.lower_m, self.upper_m - p])))


@dataclass(frozen=True)
class BoxKeepOut:
    r"""Keep out of an axis-aligned box, smoothed as a super-ellipsoid of order ``2k``.

    .. math:: c = \sum_i ((p_i - c_i) / h_i)^{2k} - 1 \ge 0,

    which encloses the box with the half sizes ``h`` scaled by ``dim^{1/(2k)}``
    (``k = 4``: +9 % in 2-D, +15 % in 3-D at the corners, exact at face centres).
    The half sizes are grown by that factor so the box is always contained.

    Attributes:
        lower_m, upper_m: Opposite corners [m] (already inflated).
        order: ``k``.
    """

    lower_m: np.ndarray
    upper_m: np.ndarray
    order: int = 4
    dim: int = field(init=False)

    def __post_init__(self) -> None:
        lo = _vec("BoxKeepOut.lower_m", self.lower_m)
        hi = _vec("BoxKeepOut.upper_m", self.upper_m, lo.size)
        object.__setattr__(self, "lower_m", np.minimum(lo, hi))
        object.__setattr__(self, "upper_m", np.maximum(lo, hi))
        object.__setattr__(self, "dim", lo.size)

    def expr(self, p):
        """Residual (CasADi)."""
        center = 0.5 * (self.lower_m + self.upper_m)
        half = 0.5 * (self.upper_m - self.lower_m) * self.dim ** (1 / (2 * self.order))
        return ca.sum1(((p - ca.DM(center)) / ca.DM(half)) ** (2 * self.order)) - 1

    def value(self, p: np.ndarray) -> float:
        """Residual (numpy)."""
        return _numeric(self, p)


def constraint_residuals(constraints, p: np.ndarray) -> np.ndarray:
    """Smallest residual of each constraint at a numeric position."""
    return np.array([c.value(p) for c in constraints])
