r"""Stage dynamics of the information-aware local planner, augmented with sensitivities.

The measurement is the body twist :math:`\nu_k` (velocity and angular rate) with
noise covariance :math:`\Sigma = \mathrm{diag}(\sigma^2)`. The body-frame twist
evolves independently of the pose, so its sensitivity to the parameters
:math:`S_k = \partial\nu_k / \partial\eta` obeys a closed recursion (the
velocity rows of the paper's eq. (5) are exact; no pose rows are needed):

.. math::
    S_{k+1} = A_k S_k + G_k, \quad S_0 = 0, \qquad
    F_{k+1} = F_k + S_{k+1}^T \Sigma^{-1} S_{k+1}, \quad F_0 = 0,

with :math:`A_k = \partial\phi/\partial\nu`, :math:`G_k = \partial\phi/\partial\eta`
of the twist step :math:`\phi` (RK4, or the cheaper explicit-Euler sensitivity
step ``A = I + dt df/dnu``, ``G = dt df/deta``). :math:`F_N` is the Fisher
information of the whole horizon (paper eq. (4)-(5)).

Two stage-state layouts (both stage-structured for fatrop):

* ``"exact"``: ``z = [x, vec S~, vech F~]`` in parameters scaled by a runtime
  ``s`` (``S~ = S diag(s)``, ``F~ = diag(s) F diag(s)``; with ``s`` the prior std
  the accumulator is the information relative to the prior, O(1..1e3)); the
  criterion of :math:`F_{prior} + F_N` is a cost on the last information stage;
* ``"projected"``: ``z = [x, vec(S D), a]`` with ``D = [d_1 .. d_r]`` (n x r) a
  runtime input and one scalar accumulator :math:`a_i = \sum_k
  \|\Sigma^{-1/2} S_k d_i\|^2` per direction. The directions diagonalise the
  weighted reference posterior :math:`M' = W^{-1/2} \bar M W^{-1/2} = V
  \mathrm{diag}(\mu) V^T` (``d_i = W^{-1/2} v_i``, computed at a reference plan and
  re-computed every replan); the criterion is evaluated on
  :math:`\mathrm{diag}(\mu + a)`, which has the exact value at the reference and
  the exact gradient along each direction, and keeps the saturation
  (diminishing returns) of the true criterion, unlike a linear surrogate.
  ``r`` directions (the least informed) cost ``r (nv + 1)`` stage states instead
  of ``n nv + n (n + 1) / 2``.
"""

from __future__ import annotations

from typing import Literal

import casadi as ca
import numpy as np

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics, renormalised, state_rate
from rattle6d.dynamics.integrators import rk4
from rattle6d.dynamics.twist import twist_rate_expr
from rattle6d.model.mode import ModeSpec

Formulation = Literal["exact", "projected"]
SensitivityStep = Literal["rk4", "euler"]


def vech_indices(n: int) -> list[tuple[int, int]]:
    """Upper-triangle index pairs ``(i, j), i <= j`` in row order."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def vech(mat) -> ca.SX:
    """Stack the upper triangle of a symmetric matrix (CasADi)."""
    return ca.vertcat(*[mat[i, j] for i, j in vech_indices(mat.shape[0])])


def unvech(vec, n: int):
    """Symmetric matrix from :func:`vech` (CasADi)."""
    rows = [[None] * n for _ in range(n)]
    for k, (i, j) in enumerate(vech_indices(n)):
        rows[i][j] = rows[j][i] = vec[k]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def vech_numpy(mat: np.ndarray) -> np.ndarray:
    """Numeric :func:`vech`."""
    return np.array([mat[i, j] for i, j in vech_indices(mat.shape[0])])


def unvech_numpy(vec: np.ndarray, n: int) -> np.ndarray:
    """Numeric :func:`unvech`."""
    out = np.zeros((n, n))
    for k, (i, j) in enumerate(vech_indices(n)):
        out[i, j] = out[j, i] = vec[k]
    return out


def state_rate_expr(mode: ModeSpec, x, u, named):
    """State derivative with the closed-form twist rate (same model as FreeFlyerDynamics.f).

    About 10x smaller an expression than the spatial-inertia solve, which matters
    for the planner's exact Hessians (the tests prove the two steps equal).
    """
    return state_rate(mode, x, lambda v: twist_rate_expr(mode, v, u, named))


def state_step_expr(mode: ModeSpec, x, u, named, dt, renormalise: bool = True):
    """RK4 step of :func:`state_rate_expr`, quaternion renormalised (as FreeFlyerDynamics).

    ``renormalise=False`` skips the final ``q / |q|`` (RK4 keeps ``|q|`` to
    O(dt^5 w^5), ~1e-9 over a plan): it removes a strongly non-convex term from
    the planner's Lagrangian (the attitude rates of the plan are small).
    """
    x_next = rk4(lambda z: state_rate_expr(mode, z, u, named), x, dt)
    return renormalised(mode, x_next) if renormalise else x_next


class InformationModel:
    """Stage Functions of the planner: plain and augmented steps, built once.

    Args:
        dynamics: Model with ``parametrisation="named"``.
        measurement_std: Twist noise std per component (nv), [m/s] and [rad/s].
        parameter_map: ``eta -> named`` CasADi Function (the estimator's
            coordinates); ``None``: ``eta`` are the named parameters.
        sensitivity: ``"rk4"`` (exact for the RK4 twist step) or ``"euler"``.
        directions: Number ``r`` of directions of the projected layout.

    Attributes:
        nx, nu, nv, neta, nvech: Sizes; ``velocity``: slice of the twist in ``x``.
        step: ``(x, u, eta, dt) -> x_next``.
        step_exact: ``(z, u, eta, dt, scale) -> z_next`` (``"exact"`` layout).
        step_projected: ``(z, u, eta, dt, D) -> z_next`` (``"projected"`` layout).
        sensitivity_step: ``(v, u, eta, dt, S) -> S_next`` numeric rollouts use.
        info_weight: ``Sigma^{-1}`` as a numpy vector.
    """

    def __init__(
        self,
        dynamics: FreeFlyerDynamics,
        measurement_std: np.ndarray,
        parameter_map: ca.Function | None = None,
        sensitivity: SensitivityStep = "rk4",
        directions: int | None = None,
    ) -> None:
        # (renormalise kept: the planner's step equals FreeFlyerDynamics.step)
        if dynamics.parametrisation != "named":
            raise ValueError("InformationModel needs FreeFlyerDynamics(..., 'named')")
        mode = dynamics.mode
        self.dynamics = dynamics
        self.mode = mode
        self.nx, self.nu = dynamics.nx, dynamics.nu
        self.velocity = mode.twist
        self.nv = self.velocity.stop - self.velocity.start
        self.neta = dynamics.ntheta if parameter_map is None else parameter_map.size1_in(0)
        self.nvech = self.neta * (self.neta + 1) // 2
        self.nr = self.neta if directions is None else int(directions)
        std = np.asarray(measurement_std, dtype=float).ravel()
        if std.shape != (self.nv,) or np.any(std <= 0):
            raise ValueError(f"measurement_std must be {self.nv} values > 0; got {std}")
        self.info_weight = 1.0 / std**2
        self._rollouts: dict[int, ca.Function] = {}
        self.nz_exact = self.nx + self.nv * self.neta + self.nvech
        self.nz_projected = self.nx + (self.nv + 1) * self.nr

        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        eta = ca.SX.sym("eta", self.neta)
        dt = ca.SX.sym("dt")
        named = eta if parameter_map is None else parameter_map(eta)
        v = ca.SX.sym("v", self.nv)

        def rate(vv):
            return twist_rate_expr(mode, vv, u, named)

        if sensitivity == "rk4":
            v_next = rk4(rate, v, dt)
            a_mat, g_mat = ca.jacobian(v_next, v), ca.jacobian(v_next, eta)
        elif sensitivity == "euler":
            r0 = rate(v)
            a_mat = ca.DM.eye(self.nv) + dt * ca.jacobian(r0, v)
            g_mat = dt * ca.jacobian(r0, eta)
        else:
            raise ValueError(f"unknown sensitivity step {sensitivity!r}; allowed: rk4, euler")
        s_sym = ca.SX.sym("S", self.nv, self.neta)
        s_next = a_mat @ s_sym + g_mat
        self.sensitivity_step = ca.Function(
            "sensitivity_step", [v, u, eta, dt, s_sym], [ca.densify(s_next)]
        )
        self.step = ca.Function("step", [x, u, eta, dt], [state_step_expr(mode, x, u, named, dt)])
        x_next = self.step(x, u, eta, dt)
        wgt = ca.DM(self.info_weight)

        # exact layout
        z = ca.SX.sym("z", self.nz_exact)
        s_k = ca.reshape(z[self.nx : self.nx + self.nv * self.neta], self.nv, self.neta)
        f_k = z[self.nx + self.nv * self.neta :]
        scale = ca.SX.sym("scale", self.neta)
        a_z = ca.substitute(a_mat, v, z[self.velocity])
        g_z = ca.substitute(g_mat, v, z[self.velocity])
        s_n = a_z @ s_k + g_z @ ca.diag(scale)
        f_n = f_k + vech(s_n.T @ (wgt * s_n))
        self.step_exact = ca.Function(
            "step_exact",
            [z, u, eta, dt, scale],
            [ca.vertcat(ca.substitute(x_next, x, z[: self.nx]), ca.vec(s_n), f_n)],
        )
        # projected layout: S D (nv x r) and one accumulator per direction
        zl = ca.SX.sym("z", self.nz_projected)
        dmat = ca.SX.sym("D", self.neta, self.nr)
        sd_k = ca.reshape(zl[self.nx : self.nx + self.nv * self.nr], self.nv, self.nr)
        acc_k = zl[self.nx + self.nv * self.nr :]
        a_l = ca.substitute(a_mat, v, zl[self.velocity])
        g_l = ca.substitute(g_mat, v, zl[self.velocity])
        sd_n = a_l @ sd_k + g_l @ dmat
        acc_n = acc_k + ca.sum1(wgt * sd_n**2).T
        self.step_projected = ca.Function(
            "step_projected",
            [zl, u, eta, dt, dmat],
            [ca.vertcat(ca.substitute(x_next, x, zl[: self.nx]), ca.vec(sd_n), acc_n)],
        )

    def rollout_information(
        self,
        states: np.ndarray,
        inputs: np.ndarray,
        eta: np.ndarray,
        dt_s: float,
        steps: int | None = None,
    ):
        """Sensitivities and Fisher information of a plan (numeric, this model).

        Args:
            states: (N+1, nx) planned states.
            inputs: (N, nu) planned inputs.
            eta: Parameters.
            dt_s: Stage length [s].
            steps: Information stages (default N).

        Returns:
            ``(S, F)``: sensitivities (steps+1, nv, neta) and information (neta, neta).
        """
        n = inputs.shape[0] if steps is None else steps
        nv, ne = self.nv, self.neta
        if n == 0:
            return np.zeros((1, nv, ne)), np.zeros((ne, ne))
        roll = self._rollouts.get(n)
        if roll is None:  # one mapaccum Function per length (a Python loop costs ~4 ms)
            s_acc = ca.MX.sym("S", nv * ne)
            v, u = ca.MX.sym("v", nv), ca.MX.sym("u", self.nu)
            eta_s, dt = ca.MX.sym("eta", ne), ca.MX.sym("dt")
            s_next = ca.vec(self.sensitivity_step(v, u, eta_s, dt, ca.reshape(s_acc, nv, ne)))
            one = ca.Function("sens", [s_acc, v, u, eta_s, dt], [s_next])
            roll = self._rollouts[n] = one.mapaccum("sens_rollout", n)
        sens = np.asarray(
            roll(np.zeros(nv * ne), states[:n, self.velocity].T, inputs[:n].T, eta, dt_s)
        )
        s_k = sens.T.reshape(n, ne, nv).transpose(0, 2, 1)  # column-major vec -> (n, nv, ne)
        info = np.einsum("kia,i,kib->ab", s_k, self.info_weight, s_k)
        return np.concatenate([np.zeros((1, nv, ne)), s_k]), info

    def dynamics_step(
        self, x: np.ndarray, u: np.ndarray, eta: np.ndarray, dt_s: float
    ) -> np.ndarray:
        """One numeric RK4 step of the state with parameters ``eta``."""
        return np.asarray(self.step(x, u, eta, dt_s)).ravel()
