"""Common shell of the tracking controllers: input checks, fallbacks, statistics.

A controller tracks a local plan sampled at its own ``dt``: every step takes the
measured state, the reference window ``x_ref`` (N + 1, nx) / ``u_ref`` (N, nu)
and the CURRENT parameter estimate ``theta`` (a runtime input: nothing is rebuilt
when it changes), and returns a :class:`~rattle6d.control.result.ControlStep`.
Subclasses implement :meth:`TrackingController._solve`; this class turns every
failure (non-finite or non-physical input, solver status, non-finite output, a
late step) into the fallback, never an exception into the loop.
"""

from __future__ import annotations

import abc
import time
from dataclasses import dataclass

import numpy as np

from rattle6d.control.blas_threads import SingleBlasThread
from rattle6d.control.fallback import braking_input, shift_sequence
from rattle6d.control.result import ControllerStats, ControlStatus, ControlStep
from rattle6d.control.settings import NmpcSettings
from rattle6d.control.tracking_model import TrackingModel
from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.exceptions import ControlInputError, ParameterError
from rattle6d.model.limits import Limits
from rattle6d.model.parameters import InertialParameters


@dataclass(frozen=True)
class Solution:
    """What a subclass's solve returns."""

    status: ControlStatus
    u_sequence: np.ndarray | None
    x_predicted: np.ndarray | None
    iterations: int


class TrackingController(abc.ABC):
    """Base of the RTI and converged tracking NMPCs (same cost, constraints, interface).

    Attributes:
        dynamics: The prediction model.
        settings: :class:`NmpcSettings`.
        limits: Actuator limits (the input box).
        model: The shared :class:`TrackingModel` (stage Functions, built once).
        u_max: Symmetric input bound (nu,).
        stats: :class:`ControllerStats` since construction or :meth:`reset`.
        last_error: Message of the last exception a solver raised (turned into the
            ``SOLVER_FAILED`` fallback), or ``None``.
    """

    def __init__(
        self,
        dynamics: FreeFlyerDynamics,
        settings: NmpcSettings | None = None,
        limits: Limits | None = None,
        model: TrackingModel | None = None,
    ) -> None:
        self.dynamics = dynamics
        self.settings = settings or NmpcSettings()
        self.limits = limits or Limits()
        if model is not None and model.dynamics is not dynamics:
            raise ControlInputError("the TrackingModel was built on another dynamics object")
        self.model = model or TrackingModel(dynamics, compile=self.settings.compile)
        self.mode = dynamics.mode
        self.n = self.settings.horizon_steps
        self.u_max = self.limits.wrench_bound(self.mode)
        w = self.settings.weights
        q = w.state_diagonal(self.mode)
        self.q_stage = np.tile(q, (self.n, 1))
        self.q_stage[-1] *= w.terminal  # stages 1..N, the last one terminal
        self.r_diag = w.input_diagonal(self.mode)
        self._blas = SingleBlasThread() if self.settings.single_blas_thread else None
        if self._blas is not None and not self._blas.active:
            self._blas = None
        self._checked_theta: np.ndarray | None = None
        self._theta_ok = False
        self.last_error: str | None = None
        self.reset()

    # ---- public ---------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the warm start and the statistics."""
        self._plan: np.ndarray | None = None
        self._fallback_run = 0
        self.stats = ControllerStats()

    def step(self, x_measured, x_ref, u_ref, theta) -> ControlStep:
        """One control step.

        Args:
            x_measured: Measured state (nx,).
            x_ref: Reference states (N + 1, nx), sampled at ``settings.dt_s`` from now.
            u_ref: Reference inputs (N, nu).
            theta: Current parameter estimate, in ``dynamics.parametrisation``.

        Returns:
            The :class:`ControlStep`; a fallback when anything failed.

        Raises:
            ControlInputError: An array has the wrong shape (a programming error).
        """
        t0 = time.perf_counter()
        x0, x_ref, u_ref, theta = self._as_arrays(x_measured, x_ref, u_ref, theta)
        if not (
            np.isfinite(x0).all()
            and np.isfinite(x_ref).all()
            and np.isfinite(u_ref).all()
            and np.isfinite(theta).all()
        ):
            return self._fallback(ControlStatus.NON_FINITE_INPUT, x0, t0, 0)
        if not self._parameters_physical(theta):
            return self._fallback(ControlStatus.INVALID_PARAMETERS, x0, t0, 0)
        if not self.mode.planar:
            norm = np.linalg.norm(x0[3:7])
            if not norm > 1e-6:  # a zero quaternion is no attitude
                return self._fallback(ControlStatus.NON_FINITE_INPUT, x0, t0, 0)
            x0 = x0.copy()
            x0[3:7] /= norm
            if np.dot(x0[3:7], x_ref[0, 3:7]) < 0:  # into the reference's hemisphere
                x0[3:7] *= -1
        u_guess = shift_sequence(self._plan) if self._plan is not None else u_ref
        u_guess = np.clip(u_guess, -self.u_max, self.u_max)
        try:
            if self._blas is None:
                sol = self._solve(x0, x_ref, u_ref, theta, u_guess)
            else:
                with self._blas:
                    sol = self._solve(x0, x_ref, u_ref, theta, u_guess)
        except Exception as err:  # nothing may escape into the control loop
            self.last_error = f"{type(err).__name__}: {err}"
            sol = Solution(ControlStatus.SOLVER_FAILED, None, None, 0)
        if sol.status is not ControlStatus.SOLVED:
            return self._fallback(sol.status, x0, t0, sol.iterations)
        if not (np.isfinite(sol.u_sequence).all() and np.isfinite(sol.x_predicted).all()):
            return self._fallback(ControlStatus.NON_FINITE_OUTPUT, x0, t0, sol.iterations)
        u_seq = np.clip(sol.u_sequence, -self.u_max, self.u_max)
        if time.perf_counter() - t0 > self.settings.time_budget_s:
            return self._fallback(ControlStatus.LATE, x0, t0, sol.iterations)
        self._plan = u_seq
        self._fallback_run = 0
        return self._record(
            ControlStep(
                u_seq[0].copy(),
                ControlStatus.SOLVED,
                time.perf_counter() - t0,
                sol.iterations,
                None,
                u_seq,
                sol.x_predicted,
            )
        )

    # ---- subclass hook --------------------------------------------------------------
    @abc.abstractmethod
    def _solve(self, x0, x_ref, u_ref, theta, u_guess) -> Solution:
        """Solve the tracking OCP from ``x0`` with the warm start ``u_guess`` (N, nu)."""

    # ---- internals ------------------------------------------------------------------
    def _record(self, step: ControlStep) -> ControlStep:
        self.stats.record(step)
        return step

    def _fallback(self, status, x0, t0, iterations) -> ControlStep:
        self._fallback_run += 1
        s = self.settings
        if self._plan is not None and self._fallback_run <= s.max_shifted_fallback_steps:
            self._plan = shift_sequence(self._plan)
            kind = "shifted"
        else:
            u = braking_input(self.mode, x0, self.u_max, s.braking_speed_mps, s.braking_rate_radps)
            self._plan = np.tile(u, (self.n, 1))
            kind = "braking"
        return self._record(
            ControlStep(
                self._plan[0].copy(),
                status,
                time.perf_counter() - t0,
                iterations,
                kind,
                self._plan.copy(),
            )
        )

    def _as_arrays(self, x, x_ref, u_ref, theta):
        d = self.dynamics
        shapes = {
            "x_measured": (d.nx,),
            "x_ref": (self.n + 1, d.nx),
            "u_ref": (self.n, d.nu),
            "theta": (d.ntheta,),
        }
        out = []
        for (name, shape), value in zip(shapes.items(), (x, x_ref, u_ref, theta), strict=True):
            arr = np.asarray(value, dtype=float)
            if arr.shape != shape:
                raise ControlInputError(f"{name} must have shape {shape}, got {arr.shape}")
            out.append(arr)
        return out

    def _parameters_physical(self, theta: np.ndarray) -> bool:
        """Physical-consistency check, cached: only a changed ``theta`` is re-checked."""
        if self._checked_theta is not None and np.array_equal(theta, self._checked_theta):
            return self._theta_ok
        p = self.dynamics.parametrisation
        try:
            if self.mode.planar:
                m, izz = theta[0], theta[3]
                ok = m > 0 and (
                    izz > 0 if p == "named" else izz - (theta[1] ** 2 + theta[2] ** 2) / m > 0
                )
            elif p == "named":
                InertialParameters.from_named(theta)
                ok = True
            elif p == "pi":
                InertialParameters.from_dynamic_parameters(theta)
                ok = True
            else:  # log-Cholesky: every finite vector is a physical body
                ok = True
        except ParameterError:
            ok = False
        self._checked_theta, self._theta_ok = theta.copy(), bool(ok)
        return self._theta_ok
