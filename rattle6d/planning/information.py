r"""Optimal-experiment-design criteria on the posterior information of the parameters.

The local planner scores a trajectory by the Fisher information it collects
about the estimated parameters, combined with the estimator's prior information
(paper Sec. III-B, eq. (4)-(6)): :math:`M = F_{prior} + F`. Every criterion acts
on the *weighted posterior Cramer-Rao bound*

.. math:: C_W = W^{1/2} M^{-1} W^{1/2}, \qquad W = \mathrm{diag}(w) \succeq 0,

so per-parameter weights ``w`` focus the excitation on chosen parameters
(e.g. ``Izz``); a zero weight removes a parameter from the score while it is
still estimated (its information still enters ``M``).

* ``"A"`` (default, the paper's): :math:`\mathrm{tr}(C_W) = \mathrm{tr}(W M^{-1})`;
* ``"D"``: :math:`\log\det C_W` over the parameters with ``w > 0`` (all weights
  positive: :math:`-\log\det M + \sum \log w_i`);
* ``"E"``: :math:`\lambda_{max}(C_W)`; the symbolic version is the smooth
  Schatten-p upper bound :math:`\mathrm{tr}(C_W^p)^{1/p}` (``p = 8``).

``M`` can be indefinite at an infeasible NLP iterate (it is a decision
variable of the planner), so the inverse goes through an :math:`L D L^T`
factorisation whose pivots are softly clipped at ``pivot_floor`` instead of a
Cholesky factorisation (which gives NaN there; API_NOTES "Feasibility figures").
"""

from __future__ import annotations

from typing import Literal

import casadi as ca
import numpy as np

from rattle6d.exceptions import ParameterError

Criterion = Literal["A", "D", "E"]
CRITERIA: tuple[str, ...] = ("A", "D", "E")
#: Exponent of the Schatten-norm approximation of the largest eigenvalue.
SCHATTEN_P = 8
#: Default floor of the LDL^T pivots (information units of the parameters).
PIVOT_FLOOR = 1e-9


def check_criterion(criterion: str) -> Criterion:
    """Return ``criterion`` if it is known, else raise a ParameterError."""
    if criterion not in CRITERIA:
        raise ParameterError(f"unknown information criterion {criterion!r}; allowed: A, D, E")
    return criterion  # type: ignore[return-value]


def _soft_clip(d, bound, width):
    """Smooth ``max(d, bound)``: ``bound + (e + sqrt(e^2 + width^2)) / 2``, ``e = d - bound``.

    Within ``~width**2 / (4 e)`` of ``d`` once ``d - bound = e >> width``; written
    without cancellation for very negative ``d``, so it stays ``>= bound``.
    """
    e = d - bound
    r = ca.sqrt(e**2 + width**2)
    return bound + 0.5 * ca.if_else(e >= 0, e + r, width**2 / (r - e))


def ldl_expr(m, pivot_floor=PIVOT_FLOOR):
    r"""Unrolled modified :math:`M = L D L^T` of a symmetric matrix with clipped pivots.

    A Gill-Murray-Wright style modification, made smooth: pivot ``j`` is at least
    ``floor_j + theta_j^2 / (4 beta^2)`` with :math:`\theta_j^2 = \sum_{i>j} c_{ij}^2`
    (the column below the pivot) and :math:`\beta^2 = \sum_i |M_{ii}|`. For a
    positive-definite ``M`` the bound is below the true pivot (it is left
    unchanged up to the smoothing); for an indefinite one it keeps ``L`` bounded,
    so :math:`M^{-1}` stays finite and of moderate size.

    Args:
        m: Symmetric n x n CasADi matrix (SX or MX).
        pivot_floor: Pivots are replaced by a smooth ``max(d, bound)``; a scalar
            or an n-vector (symbolic allowed), e.g. a small fraction of the prior
            information's diagonal so that ``M^{-1}`` stays bounded by the prior.

    Returns:
        ``(L, d)``: unit lower-triangular ``L`` and the clipped pivots ``d`` (n).
    """
    n = m.shape[0]
    floor = pivot_floor * ca.DM.ones(n) if np.isscalar(pivot_floor) else pivot_floor
    beta2 = sum(ca.fabs(m[i, i]) for i in range(n)) + ca.sum1(floor)
    lower = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        dj = m[j, j] - sum(lower[j][k] ** 2 * d[k] for k in range(j))
        col = [
            m[i, j] - sum(lower[i][k] * lower[j][k] * d[k] for k in range(j))
            for i in range(j + 1, n)
        ]
        theta2 = sum(c**2 for c in col) if col else 0
        d[j] = _soft_clip(dj, floor[j] + theta2 / (4 * beta2), floor[j])
        for i, c in zip(range(j + 1, n), col, strict=True):
            lower[i][j] = c / d[j]
    rows = []
    for i in range(n):
        rows.append(ca.horzcat(*[lower[i][j] if j < i else (1 if j == i else 0) for j in range(n)]))
    return ca.vertcat(*rows), ca.vertcat(*d)


def inverse_expr(m, pivot_floor: float = PIVOT_FLOOR):
    r"""Safe symbolic inverse :math:`M^{-1} = L^{-T} D^{-1} L^{-1}` (clipped pivots)."""
    n = m.shape[0]
    lower, d = ldl_expr(m, pivot_floor)
    # X = L^{-1} by forward substitution (unit lower triangular).
    x = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            if j > i:
                x[i][j] = 0
            elif j == i:
                x[i][j] = 1
            else:
                x[i][j] = -sum(lower[i, k] * x[k][j] for k in range(j, i))
    xm = ca.vertcat(*[ca.horzcat(*row) for row in x])
    return xm.T @ ca.diag(1 / d) @ xm


def criterion_expr(m, weights, criterion: Criterion = "A", pivot_floor: float = PIVOT_FLOOR):
    """Symbolic criterion of the posterior information ``m`` (lower is better).

    Args:
        m: Posterior information :math:`F_{prior} + F` (n x n, CasADi).
        weights: Per-parameter weights ``w >= 0`` (n, CasADi or numpy).
        criterion: ``"A"``, ``"D"`` or ``"E"`` (module docstring).
        pivot_floor: LDL^T pivot floor (scalar or n-vector, see :func:`ldl_expr`).

    Returns:
        Scalar CasADi expression.
    """
    check_criterion(criterion)
    m = 0.5 * (m + m.T)
    m_inv = inverse_expr(m, pivot_floor)
    sw = ca.sqrt(weights)
    c_w = (sw @ sw.T) * m_inv
    if criterion == "A":
        return ca.trace(c_w)
    if criterion == "D":
        # Parameters with zero weight get a unit diagonal: log det over the rest.
        off = 1 - ca.sign(weights)
        _, d = ldl_expr(c_w + ca.diag(off), 1e-300)
        return ca.sum1(ca.log(d))
    # E: Schatten-p norm >= lambda_max, squared repeatedly (p = 8), on C_W / tr(C_W)
    # whose eigenvalues lie in [0, 1] (no overflow).
    scale = ca.trace(c_w) + 1e-300
    p = c_w / scale
    for _ in range(3):
        p = p @ p
    return scale * ca.trace(p) ** (1.0 / SCHATTEN_P)


def _as_weights(weights, n: int) -> np.ndarray:
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float).ravel()
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ParameterError(f"information weights must be {n} finite values >= 0; got {w}")
    return w


def weighted_crlb(information: np.ndarray, weights=None) -> np.ndarray:
    r"""Weighted posterior Cramer-Rao bound :math:`W^{1/2} M^{-1} W^{1/2}` (numpy).

    Raises:
        ParameterError: If ``information`` is not symmetric positive definite.
    """
    m = np.asarray(information, dtype=float)
    n = m.shape[0]
    w = _as_weights(weights, n)
    m = 0.5 * (m + m.T)
    try:
        chol = np.linalg.cholesky(m)
    except np.linalg.LinAlgError as err:
        raise ParameterError("posterior information is not positive definite") from err
    inv_chol = np.linalg.solve(chol, np.eye(n))
    m_inv = inv_chol.T @ inv_chol
    sw = np.sqrt(w)
    return sw[:, None] * m_inv * sw[None, :]


def criterion_value(information: np.ndarray, weights=None, criterion: str = "A") -> float:
    """Exact numeric criterion of a positive-definite posterior information matrix.

    Args:
        information: :math:`F_{prior} + F` (n x n).
        weights: Per-parameter weights (default all ones).
        criterion: ``"A"`` (trace), ``"D"`` (log det over ``w > 0``) or ``"E"``
            (largest eigenvalue) of the weighted CRLB.

    Returns:
        The criterion value (lower is better).
    """
    check_criterion(criterion)
    c_w = weighted_crlb(information, weights)
    w = _as_weights(weights, c_w.shape[0])
    if criterion == "A":
        return float(np.trace(c_w))
    if criterion == "D":
        keep = w > 0
        sign, logdet = np.linalg.slogdet(c_w[np.ix_(keep, keep)])
        return float(logdet) if sign > 0 else float("-inf")
    return float(np.linalg.eigvalsh(c_w)[-1])


def build_criterion_function(n: int, criterion: Criterion = "A") -> ca.Function:
    """CasADi Function ``(M, w, floor) -> (phi, dphi/dM)`` (built once).

    ``floor`` is the n-vector of LDL^T pivot floors. The gradient (symmetric,
    negative semidefinite for a positive-definite ``M``) linearises the
    criterion around a reference plan (the planner's surrogate formulation).
    """
    m = ca.SX.sym("M", n, n)
    w = ca.SX.sym("w", n)
    floor = ca.SX.sym("floor", n)
    phi = criterion_expr(m, w, criterion, floor)
    grad = ca.reshape(ca.jacobian(phi, ca.vec(m)), n, n)
    return ca.Function(
        f"criterion_{criterion}",
        [m, w, floor],
        [phi, 0.5 * (grad + grad.T)],
        ["M", "w", "floor"],
        ["phi", "dphi_dM"],
    )
