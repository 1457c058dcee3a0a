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
