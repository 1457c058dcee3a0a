r"""Fully converged tracking NMPC (CasADi + ipopt): the baseline of the RTI controller.

Same cost, constraints and interface as :class:`~rattle6d.control.rti.RtiController`:
multiple shooting on ``dynamics.step`` (states and inputs stage-ordered
``[x_0, u_0, x_1, ..., x_N]``), ``x_0`` fixed to the measurement, input box as
variable bounds, the bound on the force's moment about the centre of mass
(:mod:`~rattle6d.control.inequality_rows`) as constraints, the tracking residual
of :mod:`~rattle6d.control.tracking_model`.
The NLP is built once with the measurement, reference and parameters as its
parameter vector; each step is warm-started from the rollout of the shifted
previous inputs and the shifted previous multipliers, and solved to ipopt's
tolerance with the exact Hessian.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.control.controller import Solution, TrackingController
from rattle6d.control.result import ControlStatus
from rattle6d.control.settings import NmpcSettings
from rattle6d.control.tracking_model import TrackingModel
from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.model.limits import Limits

_INFEASIBLE = {"Infeasible_Problem_Detected", "Restoration_Failed"}


class IpoptController(TrackingController):
    """Tracking NMPC solved to convergence by ipopt at every step.

    Attributes:
        solver: The ``nlpsol`` (built once).
        rollout: ``(x0, U, theta, dt) -> X`` used for the initial guess.
    """

    def __init__(
        self,
        dynamics: FreeFlyerDynamics,
        settings: NmpcSettings | None = None,
        limits: Limits | None = None,
        model: TrackingModel | None = None,
        tol: float = 1e-8,
        max_iter: int = 200,
    ) -> None:
        super().__init__(dynamics, settings, limits, model)
        d, n = dynamics, self.n
        nx, nu = d.nx, d.nu
        xs = [ca.SX.sym(f"x{k}", nx) for k in range(n + 1)]
        us = [ca.SX.sym(f"u{k}", nu) for k in range(n)]
        x_meas = ca.SX.sym("x_meas", nx)
        x_ref = ca.SX.sym("x_ref", nx, n + 1)
        u_ref = ca.SX.sym("u_ref", nu, n)
        theta = ca.SX.sym("theta", d.ntheta)
        dt = self.settings.dt_s
        cost = 0
        gaps = [xs[0] - x_meas]
        for k in range(n):
            du = us[k] - u_ref[:, k]
            cost += 0.5 * ca.sum1(ca.DM(self.r_diag) * du**2)
            gaps.append(xs[k + 1] - d.step(xs[k], us[k], theta, dt))
            r = self.model.residual_sx(xs[k + 1], x_ref[:, k + 1])
            cost += 0.5 * ca.sum1(ca.DM(self.q_stage[k]) * r**2)
        w = []
        for k in range(n):
            w += [xs[k], us[k]]
        w.append(xs[n])
        moments = self._moments(theta, us)
        p = ca.vertcat(x_meas, ca.vec(x_ref), ca.vec(u_ref), theta)
        nlp = {"x": ca.vertcat(*w), "p": p, "f": cost, "g": ca.vertcat(*gaps, *moments)}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.sb": "yes",
            "ipopt.tol": tol,
            "ipopt.max_iter": max_iter,
            "error_on_fail": False,
            "ipopt.warm_start_init_point": "yes",
            "ipopt.warm_start_bound_push": 1e-9,
            "ipopt.warm_start_mult_bound_push": 1e-9,
            "ipopt.mu_init": 1e-4,
        }
        self.solver = ca.nlpsol("tracking_ipopt", "ipopt", nlp, opts)
        self._nw = n * (nx + nu) + nx
        self._ng = (n + 1) * nx
        share = self.settings.moment_torque_share
        bound = np.tile(share * self.u_max[d.mode.n_lin :], n) if moments else np.zeros(0)
        self._lbg = np.concatenate([np.zeros(self._ng), -bound])
        self._ubg = np.concatenate([np.zeros(self._ng), bound])
        lb = np.full(self._nw, -np.inf)
        ub = np.full(self._nw, np.inf)
        for k in range(n):
            i = k * (nx + nu) + nx
            lb[i : i + nu], ub[i : i + nu] = -self.u_max, self.u_max
        self._lbx, self._ubx = lb, ub
        x0s, us_ = ca.MX.sym("x0", nx), ca.MX.sym("U", nu, n)
        th, dts = ca.MX.sym("theta", d.ntheta), ca.MX.sym("dt")
        acc = d.step.mapaccum("acc", n, [0], [0])
        self.rollout = ca.Function(
            "rollout",
            [x0s, us_, th, dts],
            [ca.horzcat(x0s, acc(x0s, us_, ca.repmat(th, 1, n), ca.repmat(dts, 1, n)))],
        )
        self._lam_g: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None

    def _moments(self, theta, us) -> list:
        """Per stage, the force's moment about the centre of mass on the torque axes."""
        mode = self.dynamics.mode
        if self.settings.moment_torque_share is None:
            return []
        com = [theta[mode.parameter_names.index(c)] for c in ("cx", "cy", "cz")[: mode.n_lin]]
        c3 = ca.vertcat(*com, *[0] * (3 - mode.n_lin))
        axes = mode.wrench_axes
        rows = [a - 3 for a in axes[mode.n_lin :]]
        out = []
        for u in us:
            f3 = ca.vertcat(*[u[i] for i in range(mode.n_lin)], *[0] * (3 - mode.n_lin))
            out.append(ca.cross(c3, f3)[rows])
        return out

    def reset(self) -> None:
        """Forget the warm start (primal and dual) and the statistics."""
        super().reset()
        self._lam_g = self._lam_x = None

    def _pack(self, x_traj: np.ndarray, u_seq: np.ndarray) -> np.ndarray:
        blocks = np.concatenate([x_traj[:-1], u_seq], axis=1).ravel()
        return np.concatenate([blocks, x_traj[-1]])

    def _unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nx, nu, n = self.dynamics.nx, self.dynamics.nu, self.n
        blocks = w[: n * (nx + nu)].reshape(n, nx + nu)
        x_traj = np.vstack([blocks[:, :nx], w[n * (nx + nu) :][None, :]])
        return x_traj, blocks[:, nx:]

    def _solve(self, x0, x_ref, u_ref, theta, u_guess) -> Solution:
        d, n = self.dynamics, self.n
        x_guess = np.asarray(self.rollout(x0, u_guess.T, theta, self.settings.dt_s)).T
        if not np.isfinite(x_guess).all():
            return Solution(ControlStatus.NON_FINITE_OUTPUT, None, None, 0)
        p = np.concatenate([x0, x_ref.ravel(), u_ref.ravel(), theta])
        args = {
            "x0": self._pack(x_guess, u_guess),
            "p": p,
            "lbx": self._lbx,
            "ubx": self._ubx,
            "lbg": self._lbg,
            "ubg": self._ubg,
        }
        if self._lam_g is not None:
            lam_g = self._lam_g[: self._ng].reshape(n + 1, d.nx)
            lam_m = self._lam_g[self._ng :].reshape(n, -1)
            args["lam_g0"] = np.concatenate(
                [
                    np.vstack([lam_g[1:], lam_g[-1:]]).ravel(),
                    np.vstack([lam_m[1:], lam_m[-1:]]).ravel(),
                ]
            )
            lam_x = self._lam_x
            blocks = lam_x[: n * (d.nx + d.nu)].reshape(n, -1)
            shifted = np.vstack([blocks[1:], blocks[-1:]]).ravel()
            args["lam_x0"] = np.concatenate([shifted, lam_x[n * (d.nx + d.nu) :]])
        out = self.solver(**args)
        stats = self.solver.stats()
        iterations = int(stats.get("iter_count", 0))
        if not stats.get("success", False):
            self._lam_g = self._lam_x = None
            status = (
                ControlStatus.INFEASIBLE
                if stats.get("return_status") in _INFEASIBLE
                else ControlStatus.SOLVER_FAILED
            )
            return Solution(status, None, None, iterations)
        self._lam_g = np.asarray(out["lam_g"]).ravel()
        self._lam_x = np.asarray(out["lam_x"]).ravel()
        x_traj, u_seq = self._unpack(np.asarray(out["x"]).ravel())
        return Solution(ControlStatus.SOLVED, u_seq, x_traj, iterations)
