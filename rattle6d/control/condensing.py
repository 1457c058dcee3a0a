r"""Dense condensing of the linearised tracking OCP into a box-constrained QP.

With the linearisation trajectory a rollout of the nominal inputs from the measured
state (so ``dx_0 = 0`` and the dynamics have no gaps), the tangent deviations obey
``dx_{k+1} = A_k dx_k + B_k du_k`` and the stacked ``dx_{1..N} = S du``. The
Gauss-Newton model of the tracking cost

.. math::
    \tfrac12 \sum_{k=1}^{N} \|r_k + E_k dx_k\|^2_{Q_k}
    + \tfrac12 \sum_{k=0}^{N-1} \|\bar u_k + du_k - u_{ref,k}\|^2_R

is ``1/2 du' H du + g' du + const`` with
``H = (E S)' Q (E S) + R`` and ``g = (E S)' Q r + R (u_bar - u_ref)``.
"""

from __future__ import annotations

import numpy as np


def prediction_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sensitivities ``S[k] = d dx_{k+1} / d du`` (N, ndx, N nu) of the rollout.

    Args:
        a: State Jacobians ``A_k`` (N, ndx, ndx).
        b: Input Jacobians ``B_k`` (N, ndx, nu).
    """
    n, ndx, nu = b.shape
    s = np.zeros((n, ndx, n * nu))
    for k in range(n):
        if k:
            s[k, :, : k * nu] = a[k] @ s[k - 1, :, : k * nu]
        s[k, :, k * nu : (k + 1) * nu] = b[k]
    return s


def condense(
    a: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    r: np.ndarray,
    q_sqrt: np.ndarray,
    r_diag: np.ndarray,
    du_ref: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Hessian and gradient of the condensed QP.

    Args:
        a: ``A_k`` (N, ndx, ndx).
        b: ``B_k`` (N, ndx, nu).
        e: Residual Jacobians ``E_k`` of stages 1..N (N, ndx, ndx).
        r: Residuals of stages 1..N (N, ndx).
        q_sqrt: Square roots of the state weights of stages 1..N (N, ndx).
        r_diag: Input weights tiled over the horizon (N nu,).
        du_ref: ``u_bar - u_ref`` flattened (N nu,).

    Returns:
        ``(H, g)`` of shapes (N nu, N nu) and (N nu,).
    """
    s = prediction_matrix(a, b)
    j = np.matmul(e, s) * q_sqrt[:, :, None]
    j = j.reshape(-1, s.shape[2])
    h = j.T @ j
    h[np.diag_indices_from(h)] += r_diag
    g = j.T @ (q_sqrt * r).ravel() + r_diag * du_ref
    return h, g


class Condenser:
    """:func:`condense` with preallocated buffers, for the control loop.

    The weights are folded into the residual Jacobians (``sqrt(Q_k) E_k``, a small
    array) before the product with the (reused, causal) prediction matrix, and the
    Hessian is one Gram product of the weighted stacked Jacobian.
    """

    def __init__(self, n: int, ndx: int, nu: int, q_sqrt: np.ndarray, r_diag: np.ndarray):
        self.q_sqrt = np.asarray(q_sqrt, dtype=float).reshape(n, ndx)
        self.r_diag = np.asarray(r_diag, dtype=float).reshape(n * nu)
        self._s = np.zeros((n, ndx, n * nu))
        self._j = np.zeros((n, ndx, n * nu))
        self._diag = np.arange(n * nu)

    @property
    def sensitivities(self) -> np.ndarray:
        """``S`` of the last call (N, ndx, N nu): see :func:`prediction_matrix`."""
        return self._s

    def __call__(self, a, b, e, r, du_ref) -> tuple[np.ndarray, np.ndarray]:
        """``(H, g)`` as :func:`condense` with this object's weights."""
        n, ndx, nu = b.shape
        s = self._s
        for k in range(n):
            if k:
                np.matmul(a[k], s[k - 1, :, : k * nu], out=s[k, :, : k * nu])
            s[k, :, k * nu : (k + 1) * nu] = b[k]
        ew = e * self.q_sqrt[:, :, None]
        np.matmul(ew, s, out=self._j)
        j = self._j.reshape(n * ndx, n * nu)
        h = j.T @ j
        h[self._diag, self._diag] += self.r_diag
        g = j.T @ (self.q_sqrt * r).ravel()
        g += self.r_diag * du_ref
        return h, g
