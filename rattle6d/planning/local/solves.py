r"""The built NLPs of one local planner and a single solve of one of them.

Every solve packs the same runtime parameters (start, waypoint, estimate,
scaled prior information, weights, gamma and, for the projected form, the
projection at a reference plan), starts from a dynamically consistent guess
and checks the returned plan against every constraint. A solve with an
iteration cap (RTI-like) is accepted when its inputs, re-simulated, meet every
constraint.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from rattle6d.deadline_worker import DeadlineWorker
from rattle6d.model.limits import Limits
from rattle6d.planning.local.model import InformationModel, vech_numpy
from rattle6d.planning.local.nlp import BuiltNlp, build_nlp, solver_options
from rattle6d.planning.local.outcome import LocalStatus, SolveOutcome
from rattle6d.planning.local.problem import LocalProblem
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.staged import CompiledNlp, compiled_nlp
from rattle6d.planning.local.strategy import SolveStrategy

#: Largest constraint violation accepted in a returned solution (scaled units).
FEASIBILITY_TOL = 1e-4


class NlpSet:
    """The NLPs of a planner, built once (capped ones on first use), and their solves.

    With ``settings.compile`` (and fatrop) each formulation's NLP comes from its
    compiled library (:mod:`rattle6d.planning.local.staged`), which every solver of
    that formulation shares; without a compiler or a writable cache, each solver is
    built in memory (:func:`~rattle6d.planning.local.nlp.build_nlp`).

    Args:
        model: Stage Functions of the planner.
        settings: Planner settings.
        strategy: Resolved strategy (formulation, information stages, caps).
        limits: Actuator and motion limits.
        constraints: World constraints.
    """

    def __init__(
        self,
        model: InformationModel,
        settings: LocalPlannerSettings,
        strategy: SolveStrategy,
        limits: Limits,
        constraints=(),
    ) -> None:
        self.model, self.settings, self.strategy = model, settings, strategy
        self.limits, self.constraints = limits, tuple(constraints)
        self._libraries: dict[str, CompiledNlp | None] = {}
        self._worker = DeadlineWorker()  # the solves' process, forked on the first one
        f = strategy.formulation
        self.cold = self._build(f, warm=False, max_iter=strategy.info_max_iter)
        self.warm = self._build(f, warm=True, max_iter=strategy.info_max_iter)
        # gamma = 0 solves (presolve, fallback, non-informative plans) skip the
        # information states entirely: same problem, far smaller stages.
        self.tracking = {w: self._build("tracking", warm=w) for w in (False, True)}
        self._capped: BuiltNlp | None = None
        self._cold_capped: BuiltNlp | None = None
        if strategy.warm_iteration_cap is not None:  # built now: no first-replan hiccup
            self.capped()
        if strategy.cold_iteration_cap is not None and not strategy.presolve_gamma_zero:
            self.cold_capped()
        x, u = ca.MX.sym("x", model.nx), ca.MX.sym("u", model.nu)
        e = ca.MX.sym("eta", model.neta)
        step = ca.Function("step_dt", [x, u, e], [model.step(x, u, e, settings.dt_s)])
        self._rollout_fn = step.mapaccum("rollout", settings.horizon_steps, [0], [0])
        self._worker.start()  # forked here (setup), not in the first replan

    @property
    def compiled(self) -> bool:
        """Whether the solvers run compiled stage Functions (else CasADi's VM)."""
        return all(lib is not None for lib in self._libraries.values()) and bool(self._libraries)

    def _library(self, formulation: str) -> CompiledNlp | None:
        if formulation not in self._libraries:
            lib = None
            if self.settings.compile and self.settings.solver == "fatrop":
                lib = compiled_nlp(
                    self.model,
                    self.settings,
                    self.strategy,
                    self.limits,
                    formulation,
                    self.constraints,
                )
            self._libraries[formulation] = lib
        return self._libraries[formulation]

    def _build(self, formulation: str, warm: bool, **kwargs) -> BuiltNlp:
        library = self._library(formulation)
        if library is not None:
            nlp = library.built(*solver_options(self.settings, formulation, warm, **kwargs))
        else:
            nlp = self._build_in_memory(formulation, warm, **kwargs)
        self._worker.register_function(nlp.solver)
        return nlp

    def _build_in_memory(self, formulation: str, warm: bool, **kwargs) -> BuiltNlp:
        return build_nlp(
            self.model,
            self.settings,
            self.strategy,
            self.limits,
            formulation,
            self.constraints,
            warm=warm,
            **kwargs,
        )

    def capped(self) -> BuiltNlp:
        """The warm solver capped at ``warm_iteration_cap`` (built on first use)."""
        if self._capped is None:
            self._capped = self._build(
                self.strategy.formulation, warm=True, max_iter=self.strategy.warm_iteration_cap
            )
        return self._capped

    def cold_capped(self) -> BuiltNlp:
        """The cold solver capped at ``cold_iteration_cap`` (built on first use)."""
        if self._cold_capped is None:
            self._cold_capped = self._build(
                self.strategy.formulation,
                warm=False,
                max_iter=self.strategy.cold_iteration_cap,
                mu_init=self.settings.cold_capped_mu_init,
            )
        return self._cold_capped

    # ---- one solve --------------------------------------------------------------------
    def solve(
        self,
        problem: LocalProblem,
        states: np.ndarray,
        inputs: np.ndarray,
        gamma: float,
        warm: bool,
        nlp: BuiltNlp | None = None,
        deadline: float | None = None,
    ) -> SolveOutcome:
        """Solve from the guess ``(states, inputs)`` with weight ``gamma``.

        Args:
            problem: The replan's checked inputs.
            states: Guess states (N+1, nx).
            inputs: Guess inputs (N, nu).
            gamma: Information weight (0: the tracking-only NLP).
            warm: Use the warm-start interior-point settings.
            nlp: A capped NLP to use instead (its iterate may be accepted re-simulated).
            deadline: ``time.perf_counter()`` by which the solve must be done; the
                solve runs where it can be abandoned (this set's
                :class:`~rattle6d.deadline_worker.DeadlineWorker`) and an abandoned one is
                a ``DEADLINE`` outcome. ``None``: in process.
        """
        t0 = time.perf_counter()
        tracking = gamma == 0.0
        capped = nlp is not None
        if nlp is None:
            nlp = self.tracking[warm] if tracking else (self.warm if warm else self.cold)
        projected = self.strategy.formulation == "projected" and not tracking
        proj = self.directions(problem, states, inputs) if projected else None
        p = self._parameters(problem, gamma, proj)
        w0 = self._pack(nlp, problem, states, inputs, proj)
        lbx, ubx = self._variable_bounds(nlp, problem)
        call = self._call(nlp, deadline, x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=nlp.lbg, ubg=nlp.ubg)
        if isinstance(call, SolveOutcome):
            return replace(call, gamma=gamma, wall_s=time.perf_counter() - t0)
        sol, stats = call
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        viol = float(np.max(np.r_[0.0, nlp.lbg - g, g - nlp.ubg])) if g.size else 0.0
        finite = bool(np.all(np.isfinite(w)))
        message = str(stats.get("return_status", ""))
        success = bool(stats.get("success", False))
        ok = success and finite and viol <= FEASIBILITY_TOL
        if ok:
            status = LocalStatus.SOLVED
        elif success and finite:
            status = LocalStatus.INFEASIBLE_SOLUTION
            message += f" (constraint violation {viol:.2e})"
        else:
            status = LocalStatus.SOLVER_FAILED
        states_out = np.array([w[idx[: self.model.nx]] for idx in nlp.z_index])
        inputs_out = np.array([w[idx] for idx in nlp.u_index])
        iterations = int(stats.get("iter_count", -1))
        if capped and not ok and finite:
            accepted = self._accept_capped(nlp, problem, inputs_out, proj, p)
            if accepted is not None:  # RTI-like: feasible after the capped iterations
                ok, status = True, LocalStatus.SOLVED
                states_out, inputs_out, viol = accepted
                message = f"capped at {iterations} iterations (re-simulated violation {viol:.1e})"
        return SolveOutcome(
            ok, status, message, states_out, inputs_out, iterations, gamma, time.perf_counter() - t0
        )

    def _call(self, nlp: BuiltNlp, deadline: float | None, **inputs):
        """``(outputs, stats)`` of one solver call, or the ``DEADLINE`` / ``ERROR`` outcome."""
        if deadline is None or not hasattr(os, "fork"):
            out = nlp.solver(**inputs)
            return {k: np.asarray(v) for k, v in out.items()}, nlp.solver.stats()
        n, model = self.settings.horizon_steps, self.model
        nan = (np.full((n + 1, model.nx), np.nan), np.full((n, model.nu), np.nan))
        remaining = deadline - time.perf_counter()
        if not remaining > 0:
            return SolveOutcome(False, LocalStatus.DEADLINE, "no time left", *nan, -1, 0.0)
        outcome = self._worker.call_function(nlp.solver, remaining, **inputs)
        if outcome.completed:
            return outcome.value.outputs, outcome.value.stats
        status = LocalStatus.DEADLINE if outcome.timed_out else LocalStatus.ERROR
        return SolveOutcome(False, status, outcome.message, *nan, -1, 0.0)

    def rollout(self, x_start: np.ndarray, inputs: np.ndarray, eta: np.ndarray) -> np.ndarray:
        """States of ``inputs`` applied from ``x_start`` (N+1, nx)."""
        x = np.asarray(self._rollout_fn(x_start, inputs.T, eta)).T
        return np.vstack([x_start[None, :], x])

    def directions(self, problem: LocalProblem, states, inputs) -> tuple[np.ndarray, np.ndarray]:
        r"""Projection at a reference plan: ``(D, mu)`` (projected form).

        :math:`M' = W^{-1/2} \bar M W^{-1/2} = V \mathrm{diag}(\mu) V^T`, keep the ``r``
        least-informed directions, ``D = W^{-1/2} V_r diag(mu_r)^{-1/2}`` (the
        accumulators are then relative gains); weights are floored at 1e-9 of the
        largest, so a zero weight gives a direction that barely counts.
        """
        _, info = self.model.rollout_information(
            states, inputs, problem.eta, self.settings.dt_s, self.strategy.info_steps
        )
        weights = problem.weights
        w = np.maximum(weights, 1e-9 * np.max(weights) + 1e-300)
        b_inv = 1.0 / np.sqrt(w)
        m_w = b_inv[:, None] * (problem.prior + info) * b_inv[None, :]
        mu, vec = np.linalg.eigh(0.5 * (m_w + m_w.T))
        order = np.argsort(mu)[: self.model.nr]
        mu_r = np.maximum(mu[order], 1e-12)
        return b_inv[:, None] * vec[:, order] / np.sqrt(mu_r)[None, :], mu_r

    # ---- internals ----------------------------------------------------------------------
    @staticmethod
    def _variable_bounds(nlp: BuiltNlp, problem: LocalProblem) -> tuple[np.ndarray, np.ndarray]:
        """The NLP's variable bounds with the replan's input bound on every input."""
        inputs = np.concatenate(nlp.u_index)
        bound = np.tile(problem.u_max, len(nlp.u_index))
        lbx, ubx = nlp.lbx.copy(), nlp.ubx.copy()
        lbx[inputs], ubx[inputs] = -bound, bound
        return lbx, ubx

    def _parameters(self, problem: LocalProblem, gamma: float, proj) -> np.ndarray:
        s = problem.scale
        prior_scaled = s[:, None] * problem.prior * s[None, :]
        floor = 1e-6 * np.diag(prior_scaled)
        parts = [
            problem.x_start,
            problem.waypoint,
            problem.eta,
            s,
            vech_numpy(prior_scaled),
            problem.weights * s**2,
            floor,
            [gamma],
        ]
        if proj is not None:
            parts += [proj[0].ravel(order="F"), proj[1]]
        return np.concatenate([np.atleast_1d(np.asarray(p, float)) for p in parts])

    def _pack(self, nlp: BuiltNlp, problem: LocalProblem, states, inputs, proj) -> np.ndarray:
        model, nx = self.model, self.model.nx
        w0 = np.zeros(nlp.nw)
        w0[np.concatenate([idx[:nx] for idx in nlp.z_index])] = np.ravel(states)
        w0[np.concatenate(nlp.u_index)] = np.ravel(np.clip(inputs, -problem.u_max, problem.u_max))
        if nlp.formulation == "tracking":
            return w0
        ni = self.strategy.info_steps
        sens, _ = model.rollout_information(states, inputs, problem.eta, self.settings.dt_s, ni)
        # accumulated information F_k = sum_{j <= k} S_j^T Sigma^-1 S_j (S_0 = 0)
        info = np.cumsum(np.einsum("kia,i,kib->kab", sens, model.info_weight, sens), axis=0)
        if nlp.formulation == "exact":
            s = problem.scale
            iu = np.triu_indices(model.neta)  # row-major upper triangle = vech order
            f_s = (s[:, None] * info * s[None, :])[:, iu[0], iu[1]]
            s_vec = (sens * s[None, None, :]).transpose(0, 2, 1).reshape(ni + 1, -1)
            rows = np.concatenate([s_vec, f_s], axis=1)
        else:
            dmat = proj[0]
            sd = (sens @ dmat).transpose(0, 2, 1).reshape(ni + 1, -1)  # vec (column-major)
            acc = np.einsum("ir,kij,jr->kr", dmat, info, dmat)  # diag(D^T F_k D)
            rows = np.concatenate([sd, acc], axis=1)
        w0[np.stack([idx[nx:] for idx in nlp.z_index[: ni + 1]])] = rows
        return w0

    def _accept_capped(self, nlp: BuiltNlp, problem: LocalProblem, inputs, proj, p):
        """A capped iterate's inputs, re-simulated; ``None`` unless every constraint holds."""
        inputs = np.clip(inputs, -problem.u_max, problem.u_max)
        states = self.rollout(problem.x_start, inputs, problem.eta)
        if not np.all(np.isfinite(states)):
            return None
        w = self._pack(nlp, problem, states, inputs, proj)
        g = np.asarray(nlp.constraint_fn(w, p)).ravel()
        viol = float(np.max(np.r_[0.0, nlp.lbg - g, g - nlp.ubg]))
        if not viol <= FEASIBILITY_TOL:
            return None
        return states, inputs, viol
