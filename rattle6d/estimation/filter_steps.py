r"""The EKF's prediction and correction, each one compiled CasADi Function.

A step of the filter is some thirty small matrix operations on a state of at
most 28 (twist, ten coordinates, twelve arm-mode states); run one by one from
Python, their call overhead costs several times their arithmetic. Here each step is a
single SX Function, structure-aware (the transition matrix's identity and zero
blocks, the measurement matrix ``[I 0 C]``), compiled once per machine and kept
in the solver store (:mod:`rattle6d.solver_store`, keyed by this module and the
twist model's expressions, so a hit builds no graph at all), and fed through
CasADi's zero-copy buffers.

Prediction (paper eq. (1) linearised, with the arm modes of
:mod:`~rattle6d.estimation.arm_modes`):

.. math::
    \nu^+ = \phi(\nu, \bar u, \eta_l) + G(\eta - \eta_l),\quad
    x^+ = \Phi x + S_1 s + S_2 (l_0 - s),\quad
    P^+ = F P F^\top + Q,

with :math:`F = [[A, G, 0], [0, I, 0], [0, 0, \Phi]]` and :math:`Q` the actuator
noise through :math:`B` and :math:`S_1` (per actuator step), the extra twist
noise density and the parameters' random walk. Correction, for
:math:`y = \nu + C x + n`, from the Cholesky factor of the innovation
covariance, :math:`S = H P H^\top + R = L L^\top`:

.. math::
    M = P H^\top L^{-\top},\quad e = L^{-1}(y - H z),\quad
    z^+ = z + M e,\quad P^+ = P - M M^\top,

which is :math:`K = P H^\top S^{-1}`, :math:`P^+ = P - K S K^\top` (equal to the
Joseph form for this optimal gain) at a fifth of the Joseph form's operations,
with the NIS :math:`e^\top e` and :math:`\log\det S = 2 \sum \log L_{ii}`. Both
covariances are computed on one triangle and mirrored, so they are symmetric
to the bit. A covariance that is not positive definite gives a non-finite NIS
(the square root of a negative pivot), which the caller repairs; the caller
also checks the result's diagonal every update and its Cholesky factor every
few.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca

from rattle6d.estimation.twist_model import TwistModel
from rattle6d.solver_store import discard, stored_library

__all__ = ["FilterSteps"]


def _cholesky_lower(s: ca.SX) -> ca.SX:
    """Lower Cholesky factor of a small symmetric SX matrix, unrolled."""
    n = s.shape[0]
    low = ca.SX.zeros(n, n)
    for j in range(n):
        pivot = s[j, j] - sum((low[j, k] ** 2 for k in range(j)), ca.SX(0))
        low[j, j] = ca.sqrt(pivot)
        for i in range(j + 1, n):
            acc = s[i, j] - sum((low[i, k] * low[j, k] for k in range(j)), ca.SX(0))
            low[i, j] = acc / low[j, j]
    return low


def _lower_inverse(low: ca.SX) -> ca.SX:
    """Inverse of a lower-triangular SX matrix by forward substitution."""
    n = low.shape[0]
    inv = ca.SX.zeros(n, n)
    for c in range(n):
        inv[c, c] = 1.0 / low[c, c]
        for i in range(c + 1, n):
            acc = sum((low[i, k] * inv[k, c] for k in range(c, i)), ca.SX(0))
            inv[i, c] = -acc / low[i, i]
    return inv


def _symmetric(m: ca.SX) -> ca.SX:
    return 0.5 * (m + m.T)


def _lower_plus(x: ca.SX, y: ca.SX, z: ca.SX) -> ca.SX:
    """``z + x y`` for a symmetric result, computed on the lower triangle and mirrored."""
    low = ca.Sparsity.lower(z.shape[0])
    return ca.tril2symm(ca.mac(x, y, ca.project(ca.densify(z), low)))


class FilterSteps:
    """Compiled prediction and correction of the EKF for one state layout.

    Args:
        model: The twist model (its symbolic Jacobians are inlined).
        nf: Number of arm-mode states (0: a rigid body).
        compile: Load both Functions compiled from the solver store (compiled on a
            miss); without a compiler, or if the build fails, they run on CasADi's
            virtual machine (same bits).

    Attributes:
        predict_fn: ``(z, P, u, eta_lin, dt, k, wvar, walk, density[, s, l0 - s,
            Phi, S1, S2, W]) -> (z+, P+, check)``; ``u`` the mean applied wrench,
            ``k`` the actuator steps in ``dt``, ``wvar`` the per-step wrench
            variance, ``walk`` the random-walk rate of ``eta``, ``density`` the
            twist noise density (variances), ``Phi, S1, S2, W`` those of
            :meth:`ArmModes.transition <rattle6d.estimation.arm_modes.ArmModes.transition>`;
            ``check`` is finite exactly when ``nu+`` and ``G`` are.
        correct_fn: ``(z, P, y, C, rvar, eta_prior) -> (innovation, NIS,
            log det S, z+, P+, check, max |eta+ - eta_prior|)``; ``check`` is
            finite exactly when ``z+`` is.
        compiled: Whether the Functions run compiled.
    """

    def __init__(self, model: TwistModel, nf: int, compile: bool = True):
        self.nv, self.np_, self.nf = model.nv, model.np_, nf
        self.n = self.nv + self.np_ + nf
        self._model = model
        self.compiled = False
        if compile and self._load_compiled():
            return
        self.predict_fn, self.correct_fn = self._functions()

    def _functions(self) -> list[ca.Function]:
        return [self._prediction(self._model), self._correction()]

    def _load_compiled(self) -> bool:
        """Both Functions from the solver store; False when it cannot serve them."""
        model = self._model
        h = hashlib.sha256(Path(__file__).read_bytes())  # how the steps are assembled
        h.update(repr((self.nv, self.np_, self.nf)).encode())
        h.update(model.jacobians_fn.serialize().encode())
        name = f"ekf_{model.mode.name}_{self.np_}_{self.nf}"
        path = stored_library(name, h.digest(), self._source)
        if path is None:
            return False
        try:
            self.predict_fn = ca.external("ekf_predict", str(path))
            self.correct_fn = ca.external("ekf_correct", str(path))
        except RuntimeError:
            discard(path)
            return False
        self.compiled = True
        return True

    def _source(self) -> str:
        gen = ca.CodeGenerator("ekf_steps.c", {"with_header": False})
        for f in self._functions():
            gen.add(f)
        return gen.dump()

    def _prediction(self, model: TwistModel) -> ca.Function:
        nv, np_, nf, n = self.nv, self.np_, self.nf, self.n
        p = nv + np_
        z, cov = ca.SX.sym("z", n), ca.SX.sym("P", n, n)
        u, lin = ca.SX.sym("u", nv), ca.SX.sym("eta_lin", np_)
        dt, k = ca.SX.sym("dt"), ca.SX.sym("k")
        wvar, density = ca.SX.sym("wvar", nv), ca.SX.sym("density", nv)
        walk = ca.SX.sym("walk", np_, np_)
        v_next, a, b, g = model.jacobians_fn(z[:nv], u, lin, dt)
        b = b / k  # one actuator step's share
        bw = b @ ca.diag(wvar)
        f = ca.SX(n, n)
        f[:nv, :nv], f[:nv, nv:p] = a, g
        for i in range(nv, p):
            f[i, i] = 1.0
        q = ca.SX(n, n)
        q[:nv, :nv] = bw @ b.T * k + ca.diag(density * dt)
        q[nv:p, nv:p] = walk * dt
        z_next = ca.vertcat(v_next + g @ (z[nv:p] - lin), z[nv:p])
        inputs = [z, cov, u, lin, dt, k, wvar, walk, density]
        if nf:
            s, lag_off = ca.SX.sym("s", nv), ca.SX.sym("lag_off", nv)
            phi, s1, s2 = ca.SX.sym("Phi", nf, nf), ca.SX.sym("S1", nf, nv), ca.SX.sym("S2", nf, nv)
            w = ca.SX.sym("W", nf * nf, nv)
            f[p:, p:] = phi
            q[:nv, p:] = bw @ s1.T
            q[p:, :nv] = (bw @ s1.T).T
            q[p:, p:] = ca.reshape(w @ wvar, nf, nf)
            z_next = ca.vertcat(z_next, phi @ z[p:] + s1 @ s + s2 @ lag_off)
            inputs += [s, lag_off, phi, s1, s2, w]
        cov_next = _lower_plus(f @ cov, f.T, q)
        check = ca.sum1(v_next) + ca.sum1(ca.vec(g))
        return ca.Function("ekf_predict", inputs, [z_next, cov_next, check], {"cse": True})

    def _correction(self) -> ca.Function:
        nv, np_, nf, n = self.nv, self.np_, self.nf, self.n
        p = nv + np_
        z, cov, y = ca.SX.sym("z", n), ca.SX.sym("P", n, n), ca.SX.sym("y", nv)
        c, rvar, prior = ca.SX.sym("C", nv, nf), ca.SX.sym("rvar", nv), ca.SX.sym("eta_prior", np_)
        h = ca.SX(nv, n)
        for i in range(nv):
            h[i, i] = 1.0
        if nf:
            h[:, p:] = c
        innov = y - h @ z
        ph = cov @ h.T
        s = _symmetric(h @ ph) + ca.diag(rvar)
        low = _cholesky_lower(s)
        white = _lower_inverse(low)  # S^-1 = white^T white
        e = white @ innov  # whitened innovation
        nis = ca.dot(e, e)
        logdet = 2.0 * ca.sum1(ca.log(ca.diag(low)))
        m = ph @ white.T  # K = m white, K S K^T = K H P = m m^T
        z_new = z + m @ e
        cov_new = _lower_plus(-m, m.T, cov)
        offset = ca.fabs(z_new[nv:p] - prior)
        largest = offset[0]
        for i in range(1, np_):
            largest = ca.fmax(largest, offset[i])
        outputs = [innov, nis, logdet, z_new, cov_new, ca.sum1(z_new), largest]
        return ca.Function("ekf_correct", [z, cov, y, c, rvar, prior], outputs, {"cse": True})
