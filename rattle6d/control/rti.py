r"""Real-time-iteration NMPC: one Gauss-Newton linearisation and one dense QP per step.

Each step solves the paper's problem (opt) with gamma = 0 over the short tracking
horizon (``NmpcControl`` of its Algorithm 1) by one SQP iteration (Diehl's RTI):

1. roll the warm-start inputs (the previous solution shifted) out from the measured
   state with ``dynamics.step`` and evaluate the tangent Jacobians and tracking
   residuals of all stages in ONE call of a Function built once
   (``stage.mapaccum(N)`` + ``residual.map(N)``, optionally compiled C);
2. condense into ``min 1/2 du' H du + g' du`` s.t. ``-u_max - u_bar <= du <= u_max -
   u_bar`` (:mod:`rattle6d.control.condensing`) and, per stage, the speed limit
   linearised along the predicted velocity and the bound on the force's moment about
   the estimated centre of mass (:mod:`rattle6d.control.inequality_rows`);
3. solve it with ProxQP's dense backend (box constraints, warm-started from the
   shifted box duals, iteration cap) and apply ``u_bar_0 + du_0``. ProxQP is its
   baseline build (:mod:`rattle6d.control.proxqp_build`): the AVX-512 one gives
   results that depend on where its factor storage sits in memory.

The parameters are an input of the Function (no rebuild when the estimate changes).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.control.condensing import Condenser
from rattle6d.control.controller import Solution, TrackingController
from rattle6d.control.inequality_rows import moment_rows, speed_rows
from rattle6d.control.proxqp_build import proxqp
from rattle6d.control.result import ControlStatus
from rattle6d.control.settings import NmpcSettings
from rattle6d.control.tracking_model import TrackingModel
from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.model.limits import Limits

_QP_STATUS = {
    proxqp.QPSolverOutput.PROXQP_SOLVED: ControlStatus.SOLVED,
    proxqp.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE: ControlStatus.INFEASIBLE,
}


class RtiController(TrackingController):
    """Tracking NMPC by real-time iteration with a condensed ProxQP.

    Attributes:
        linearise: ``(x0, U, theta, dt, X_ref) -> (X, A, B, r, E)`` over the horizon.
        qp: The ProxQP dense solver (one object for the controller's lifetime).
    """

    def __init__(
        self,
        dynamics: FreeFlyerDynamics,
        settings: NmpcSettings | None = None,
        limits: Limits | None = None,
        model: TrackingModel | None = None,
    ) -> None:
        super().__init__(dynamics, settings, limits, model)
        d, n = dynamics, self.n
        x0 = ca.MX.sym("x0", d.nx)
        u = ca.MX.sym("U", d.nu, n)
        theta = ca.MX.sym("theta", d.ntheta)
        dt = ca.MX.sym("dt")
        x_ref = ca.MX.sym("X_ref", d.nx, n + 1)
        rollout = self.model.stage.mapaccum("rollout", n, [0], [0])
        xs, a, b = rollout(x0, u, ca.repmat(theta, 1, n), ca.repmat(dt, 1, n))
        r, e = self.model.residual.map(n)(xs, x_ref[:, 1:])
        outs = [ca.densify(v) for v in (ca.horzcat(x0, xs), a, b, r, e)]
        self.linearise = ca.Function(
            "rti_linearise",
            [x0, u, theta, dt, x_ref],
            outs,
            ["x0", "U", "theta", "dt", "X_ref"],
            ["X", "A", "B", "r", "E"],
        )
        # Flat buffers bound once (C-contiguous 1-D: FunctionBuffer needs it).
        self._in = [
            np.zeros(d.nx),
            np.zeros(n * d.nu),
            np.zeros(d.ntheta),
            np.array([self.settings.dt_s]),
            np.zeros((n + 1) * d.nx),
        ]
        self._out = [
            np.zeros((n + 1) * d.nx),
            np.zeros(n * d.ndx * d.ndx),
            np.zeros(n * d.ndx * d.nu),
            np.zeros(n * d.ndx),
            np.zeros(n * d.ndx * d.ndx),
        ]
        self._buffer, self._eval = self.linearise.buffer()
        for i, arr in enumerate(self._in):
            self._buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self._out):
            self._buffer.set_res(i, memoryview(arr))
        self._q_sqrt = np.sqrt(self.q_stage)
        self._r_tiled = np.tile(self.r_diag, n)
        self.condenser = Condenser(n, d.ndx, d.nu, self._q_sqrt, self._r_tiled)
        nz = n * d.nu
        mode = dynamics.mode
        shift = mode.nx - mode.ndx  # the quaternion's extra coordinate precedes v
        self._v_state = mode.velocity
        self._v_tangent = slice(mode.velocity.start - shift, mode.velocity.stop - shift)
        self._n_speed = n if self.settings.speed_limit else 0
        share = self.settings.moment_torque_share
        self._n_moment = 0 if share is None else n * mode.n_ang
        self._torque_share = None if share is None else share * self.u_max[mode.n_lin :]
        self._com = [mode.parameter_names.index(c) for c in ("cx", "cy", "cz")[: mode.n_lin]]
        self._n_in = self._n_speed + self._n_moment
        self._dv_stage = 0.5 * self.limits.accel_mps2 * self.settings.dt_s
        self.qp = proxqp.dense.QP(nz, 0, self._n_in, True)
        self.qp.settings.max_iter = self.settings.max_qp_iterations
        self.qp.settings.max_iter_in = self.settings.max_qp_iterations
        self.qp.settings.eps_abs = self.settings.qp_eps_abs
        self.qp.settings.eps_rel = 0.0
        self.qp.settings.verbose = False
        self._qp_ready = False
        self._z = np.zeros(self._n_in + nz)

    def reset(self) -> None:
        """Forget the warm start (inputs and QP duals) and the statistics."""
        super().reset()
        if hasattr(self, "_z"):  # the base constructor resets before the QP exists
            self._z[:] = 0.0

    def linearisation(self, x0, u_guess, x_ref, theta):
        """Evaluate the horizon linearisation (numpy views of the bound buffers).

        Returns:
            ``(X (N+1, nx), A (N, ndx, ndx), B (N, ndx, nu), r (N, ndx), E (N, ndx, ndx))``
            with ``r``, ``E`` for stages 1..N.
        """
        d, n = self.dynamics, self.n
        self._in[0][:] = x0
        self._in[1][:] = np.ravel(u_guess)
        self._in[2][:] = theta
        self._in[4][:] = np.ravel(x_ref)
        self._eval()
        xs, a, b, r, e = self._out
        return (
            xs.reshape(n + 1, d.nx),
            a.reshape(n, d.ndx, d.ndx).transpose(0, 2, 1),
            b.reshape(n, d.nu, d.ndx).transpose(0, 2, 1),
            r.reshape(n, d.ndx),
            e.reshape(n, d.ndx, d.ndx).transpose(0, 2, 1),
        )

    def build_qp(self, x0, x_ref, u_ref, theta, u_guess):
        """The condensed QP ``(X, H, g, lb, ub, C, l, u)`` around the rollout of ``u_guess``.

        ``l <= C du <= u`` are the speed rows, then the moment rows
        (:mod:`rattle6d.control.inequality_rows`); ``None`` when both are off.
        """
        xs, a, b, r, e = self.linearisation(x0, u_guess, x_ref, theta)
        h, g = self.condenser(a, b, e, r, np.ravel(u_guess - u_ref))
        lb = np.ravel(-self.u_max - u_guess)
        ub = np.ravel(self.u_max - u_guess)
        rows, lower, upper = [], [], []
        if self._n_speed:
            c, u = speed_rows(
                xs[1:, self._v_state],
                self.condenser.sensitivities[:, self._v_tangent, :],
                self.limits.velocity_mps,
                float(np.linalg.norm(np.asarray(x0)[self._v_state])),
                self._dv_stage,
            )
            rows.append(c)
            lower.append(np.full(u.shape, -1e20))
            upper.append(u)
        if self._n_moment:
            com = np.asarray(theta, dtype=float)[self._com]
            c, low, u = moment_rows(self.mode, com, u_guess, self._torque_share)
            rows.append(c)
            lower.append(low)
            upper.append(u)
        if not rows:
            return xs, h, g, lb, ub, None, None, None
        return xs, h, g, lb, ub, np.vstack(rows), np.concatenate(lower), np.concatenate(upper)

    def _solve(self, x0, x_ref, u_ref, theta, u_guess) -> Solution:
        xs, h, g, lb, ub, c, lower, upper = self.build_qp(x0, x_ref, u_ref, theta, u_guess)
        if not (np.isfinite(h).all() and np.isfinite(g).all()):
            self._z[:] = 0.0
            return Solution(ControlStatus.NON_FINITE_OUTPUT, None, None, 0)
        qp = self.qp
        if not self._qp_ready:
            qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
            qp.init(h, g, None, None, c, lower, upper, l_box=lb, u_box=ub)
            self._qp_ready = True
        else:
            qp.update(
                H=h, g=g, C=c, l=lower, u=upper, l_box=lb, u_box=ub, update_preconditioner=False
            )
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
            qp.results.x[:] = 0.0  # the shifted solution is already in u_guess
            qp.results.z[:] = self._shifted_duals()
        qp.solve()
        info = qp.results.info
        status = _QP_STATUS.get(info.status, ControlStatus.SOLVER_FAILED)
        iterations = int(info.iter)
        if status is not ControlStatus.SOLVED:
            self._z[:] = 0.0
            return Solution(status, None, None, iterations)
        du = np.array(qp.results.x)
        self._z[:] = qp.results.z
        u_seq = u_guess + du.reshape(self.n, self.dynamics.nu)
        return Solution(ControlStatus.SOLVED, u_seq, xs.copy(), iterations)

    def _shifted_duals(self) -> np.ndarray:
        """The last solution's duals shifted by one stage, the last stage's repeated.

        Block by block: speed rows, moment rows, box.
        """
        n, parts, start = self.n, [], 0
        for per_stage in (self._n_speed // n, self._n_moment // n, self.dynamics.nu):
            block = self._z[start : start + n * per_stage]
            if per_stage:
                parts += [block[per_stage:], block[-per_stage:]]
            start += n * per_stage
        return np.concatenate(parts)

    def solve_converged(self, x0, x_ref, u_ref, theta, u_guess=None, max_iterations=50, tol=1e-10):
        """Iterate the Gauss-Newton SQP to convergence from one state (no shifting).

        A check of the RTI's fixed point (the same KKT point as the converged
        baseline), not a control step: it neither touches the warm start nor the stats.

        Returns:
            ``(u_sequence (N, nu), iterations)``.
        """
        x0, x_ref, u_ref, theta = self._as_arrays(x0, x_ref, u_ref, theta)
        u = np.clip(u_ref if u_guess is None else u_guess, -self.u_max, self.u_max)
        qp = proxqp.dense.QP(self.n * self.dynamics.nu, 0, self._n_in, True)
        qp.settings.eps_abs, qp.settings.eps_rel, qp.settings.max_iter = 1e-12, 0.0, 1000
        for it in range(1, max_iterations + 1):  # noqa: B007 (returned)
            _, h, g, lb, ub, c, lower, upper = self.build_qp(x0, x_ref, u_ref, theta, u)
            qp.init(h, g, None, None, c, lower, upper, l_box=lb, u_box=ub)
            qp.solve()
            du = np.array(qp.results.x).reshape(u.shape)
            u = u + du
            if np.max(np.abs(du)) < tol:
                break
        return u, it
