r"""Information-aware local planner of RATTLE (paper Sec. III-B, eq. (6)).

Receding-horizon trajectory optimisation from the current state to a global
waypoint on the current parameter estimate:

.. math::
    \min_{u}\ \sum_{k<N} \|x_k \ominus x_g\|_Q^2 + \|u_k\|_R^2
    + w_N \|x_N \ominus x_g\|_Q^2 + \gamma\, \phi\big(F_{prior} + F(x, u)\big)

subject to the discrete dynamics, input bounds, speed and angular-rate limits,
smooth world constraints (:mod:`rattle6d.planning.local.constraints`) and a
terminal region, with :math:`F` the Fisher information of the whole estimated
parameter set over the horizon and :math:`\phi` an A/D/E criterion
(:mod:`rattle6d.planning.information`). The solvers are built once per planner
(:class:`~rattle6d.planning.local.solves.NlpSet`); the start, waypoint,
parameters, prior information, weights and gamma are runtime inputs. ``plan``
never raises: a failure returns a :class:`LocalPlan` with its status and the
best fallback (a gamma = 0 solve, the shifted previous plan, or a braking plan).

Informative solves start RTI-like where configured: warm starts run up to
``WARM_CAPPED_ATTEMPTS`` capped solves, cold starts one solve capped at
``cold_iteration_cap``; a capped iterate is kept only when its inputs,
re-simulated, meet every constraint, else the full solve continues.

Informative solves are bounded by ``info_max_iter`` iterations, and in wall time
by :data:`INFORMATIVE_BUDGET_SHARE` of the replan's budget: fatrop's restoration
phase does not count towards its iteration cap and can run for minutes, and the
gamma = 0 plan that replaces an abandoned informative solve needs the rest.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.planning.information import build_criterion_function, criterion_value
from rattle6d.planning.local.guess import pd_rollout, pd_rollout_function, shifted
from rattle6d.planning.local.model import InformationModel
from rattle6d.planning.local.outcome import Fallback, LocalPlan, LocalStatus, SolveOutcome
from rattle6d.planning.local.problem import InvalidProblem, LocalProblem, local_problem
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.solves import NlpSet
from rattle6d.planning.local.strategy import resolve_strategy

#: Capped warm solves tried in a row before the uncapped one (measured on 3-DOF: a
#: second one rescues the odd replan after a capped cold start, 68 -> ~35 ms).
WARM_CAPPED_ATTEMPTS = 2
#: Share of a replan's wall-time budget an informative solve may use (the rest is the
#: gamma = 0 fallback's). Converged informative solves take well under 1 s, so the
#: share only ends a solve that would not return at all.
INFORMATIVE_BUDGET_SHARE = 0.5


class LocalPlanner:
    """Information-aware local planner with its solvers built once (model/data split).

    Args:
        settings: Planner settings.
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec` or its name).
        limits: Actuator and motion limits (input box, speed, angular rate).
        measurement_std: Twist measurement noise the information assumes, linear
            [m/s] and angular [rad/s].
        constraints: World constraints in planner coordinates.
        parameter_map: ``eta -> named`` CasADi Function when the estimator works in
            other coordinates; ``None``: ``eta`` are the mode's named parameters.
    """

    def __init__(
        self,
        settings: LocalPlannerSettings,
        mode: ModeSpec | str,
        limits: Limits,
        measurement_std: tuple[float, float],
        constraints=(),
        parameter_map: ca.Function | None = None,
    ) -> None:
        mode = mode_spec(mode)
        self.settings = settings
        self.mode = mode
        self.limits = limits
        self.dynamics = FreeFlyerDynamics(mode, "named")
        n_eta = self.dynamics.ntheta if parameter_map is None else parameter_map.size1_in(0)
        self.strategy = resolve_strategy(settings, mode, n_eta)
        self.formulation = self.strategy.formulation
        std = mode.axis_values(*measurement_std)
        self.model = InformationModel(
            self.dynamics, std, parameter_map, settings.sensitivity, self.strategy.directions
        )
        self.parameter_map = parameter_map
        self.neta = self.model.neta
        if parameter_map is None:
            self.std_floor = settings.std_floor_of(mode.parameter_names)
            self.relative_weights = settings.relative_weights(mode)
        else:
            self.std_floor = np.full(self.neta, 1e-3)
            self.relative_weights = np.ones(self.neta)
        self.nlps = NlpSet(self.model, settings, self.strategy, limits, constraints)
        self.criterion_fn = build_criterion_function(self.neta, settings.criterion)
        self.u_max = limits.wrench_bound(mode)  # the actuators'; a plan keeps input_bound
        n, dt = settings.horizon_steps, settings.dt_s
        self._pd_cold_fn = pd_rollout_function(self.model, dt, n, 0.8 * n * dt)
        self._previous: LocalPlan | None = None
        self._last_eta: np.ndarray | None = None
        self._deadline: float | None = None
        self._info_deadline: float | None = None
        self._misses = 0

    # ---- public -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the previous plan (the next call is a cold start)."""
        self._previous = None

    def input_bound(self, mass_kg: float) -> np.ndarray:
        """Input bound of a plan for the estimated mass (the flight mode's acceleration)."""
        return self.limits.planned_wrench_bound(self.mode, mass_kg)

    def information_weights(self, prior_information: np.ndarray) -> np.ndarray:
        """Default criterion weights ``relative / max(std_prior, std_floor)^2``."""
        std = np.sqrt(np.diag(np.linalg.inv(prior_information)))
        return self.relative_weights / np.maximum(std, self.std_floor) ** 2

    def plan(
        self,
        x_start,
        waypoint,
        parameters,
        prior_information,
        gamma: float,
        weights=None,
        warm_start: bool = True,
    ) -> LocalPlan:
        """Plan from ``x_start`` to the waypoint state; never raises.

        Args:
            x_start: Current state (nx).
            waypoint: Target state (nx): position, attitude, velocity, rate.
            parameters: Current estimate ``eta``.
            prior_information: Estimator's information (inverse covariance), neta^2.
            gamma: Information weight (>= 0).
            weights: Criterion weights per parameter (default
                :meth:`information_weights`).
            warm_start: Start from the shifted previous plan when there is one.

        Returns:
            The plan (with its status and fallback, see :class:`LocalPlan`).
        """
        t0 = time.perf_counter()
        self._deadline = t0 + self.settings.time_budget_s
        self._info_deadline = t0 + INFORMATIVE_BUDGET_SHARE * self.settings.time_budget_s
        self._misses = 0
        try:
            problem = local_problem(
                self.mode,
                x_start,
                waypoint,
                parameters,
                prior_information,
                gamma,
                weights,
                named_of=self._named,
                default_weights=self.information_weights,
                std_floor=self.std_floor,
                input_bound=self.input_bound,
            )
        except InvalidProblem as err:
            g = float(gamma) if np.isfinite(gamma) else 0.0
            x = np.asarray(x_start, float).ravel()
            return self._fallback(x, LocalStatus.INVALID_INPUT, str(err), t0, g)
        self._last_eta = problem.eta
        try:
            return self._plan_checked(problem, warm_start, t0)
        except Exception as err:  # never into the loop
            message = f"{type(err).__name__}: {err}"
            return self._fallback(problem.x_start, LocalStatus.ERROR, message, t0, problem.gamma)

    # ---- strategy -----------------------------------------------------------------------
    def _plan_checked(self, problem: LocalProblem, warm_start: bool, t0: float) -> LocalPlan:
        strategy, nlps, gamma = self.strategy, self.nlps, problem.gamma
        presolved = None
        if warm_start and self._previous is not None:
            prev = self._previous
            states, inputs, _ = shifted(prev.states, prev.inputs, problem.x_start, self.model)
            warm = True
            attempts = WARM_CAPPED_ATTEMPTS if strategy.warm_iteration_cap is not None else 0
            spent = 0
            for _ in range(attempts if gamma > 0 else 0):  # each from the last iterate
                sol = self._solve(problem, states, inputs, gamma, warm=True, nlp=nlps.capped())
                spent += max(sol.iterations, 0)
                if sol.ok:
                    return self._keep(problem, sol.with_iterations(spent), None, t0)
                if not sol.finite:
                    break
                states, inputs = sol.states, sol.inputs
        else:
            warm = False
            x_pd, u_pd = self._pd_cold_fn(
                problem.x_start, problem.waypoint, problem.named, problem.eta, problem.u_max
            )
            states = np.vstack([problem.x_start[None, :], np.asarray(x_pd).T])
            inputs = np.asarray(u_pd).T
            if strategy.presolve_gamma_zero and gamma > 0:
                sol = self._solve(problem, states, inputs, 0.0, warm=False)
                if sol.ok:
                    states, inputs, warm, presolved = sol.states, sol.inputs, True, sol
                    best = self._capped_passes(problem, states, inputs)
                    if best is not None:
                        best = best.with_iterations(best.iterations + sol.iterations)
                        return self._keep(problem, best, None, t0)
            elif gamma > 0 and strategy.cold_iteration_cap is not None:
                # RTI-like cold start: the capped iterate, re-simulated, when feasible
                sol = self._solve(
                    problem, states, inputs, gamma, warm=False, nlp=nlps.cold_capped()
                )
                if sol.ok:
                    return self._keep(problem, sol, None, t0)
                if sol.finite:
                    states, inputs, warm = sol.states, sol.inputs, True
        sol = self._solve(problem, states, inputs, gamma, warm)
        passes = self.settings.reference_passes if self.formulation == "projected" else 1
        for _ in range(passes - 1):
            if not sol.ok:
                break
            sol = self._solve(problem, sol.states, sol.inputs, gamma, warm=True)
        if sol.ok:
            return self._keep(problem, sol, None, t0)
        if gamma > 0 and presolved is not None:  # the gamma = 0 plan is at hand
            return self._keep(problem, presolved, Fallback.GAMMA_ZERO, t0, sol)
        if gamma > 0:
            retry = self._solve(problem, states, inputs, 0.0, warm=warm)
            if retry.ok:
                return self._keep(problem, retry, Fallback.GAMMA_ZERO, t0, sol)
        return self._fallback(problem.x_start, sol.status, sol.message, t0, gamma, problem)

    def _solve(self, problem, states, inputs, gamma, warm, nlp=None) -> SolveOutcome:
        """One solve, abandoned at the replan's deadline, or its share of it (counted)."""
        deadline = self._deadline if gamma == 0 else self._info_deadline
        sol = self.nlps.solve(problem, states, inputs, gamma, warm, nlp, deadline=deadline)
        self._misses += sol.status is LocalStatus.DEADLINE and sol.message != "no time left"
        return sol

    def _capped_passes(self, problem: LocalProblem, states, inputs) -> SolveOutcome | None:
        """Up to ``cold_capped_passes`` capped warm solves in a row; the last good one."""
        passes = self.strategy.cold_capped_passes
        if not passes or self.strategy.warm_iteration_cap is None:
            return None
        best, total = None, 0
        for _ in range(passes):
            sol = self._solve(
                problem, states, inputs, problem.gamma, warm=True, nlp=self.nlps.capped()
            )
            total += max(sol.iterations, 0)
            if not sol.ok:
                break
            best, states, inputs = sol, sol.states, sol.inputs
        return None if best is None else best.with_iterations(total)

    # ---- results ------------------------------------------------------------------------
    def _named(self, eta: np.ndarray) -> np.ndarray:
        if self.parameter_map is None:
            return eta
        return np.asarray(self.parameter_map(eta)).ravel()

    def _evaluate(self, problem: LocalProblem | None, states, inputs) -> tuple[np.ndarray, float]:
        if problem is None:
            return np.full((self.neta, self.neta), np.nan), float("nan")
        _, info = self.model.rollout_information(
            states, inputs, problem.eta, self.settings.dt_s, self.strategy.info_steps
        )
        try:
            value = criterion_value(problem.prior + info, problem.weights, self.settings.criterion)
        except Exception:
            value = float("nan")
        return info, value

    def _keep(
        self,
        problem: LocalProblem,
        sol: SolveOutcome,
        fallback: Fallback | None,
        t0: float,
        failed: SolveOutcome | None = None,
    ) -> LocalPlan:
        """The plan of a successful solve (remembered for the next warm start)."""
        info, value = self._evaluate(problem, sol.states, sol.inputs)
        plan = LocalPlan(
            status=sol.status if failed is None else failed.status,
            success=fallback is None,
            states=sol.states,
            inputs=sol.inputs,
            dt_s=self.settings.dt_s,
            solve_time_s=time.perf_counter() - t0,
            iterations=sol.iterations,
            information=info,
            criterion=value,
            gamma=sol.gamma,
            fallback_used=fallback,
            solver=self.settings.solver,
            formulation=self.formulation,
            message=sol.message if failed is None else failed.message,
            deadline_misses=self._misses,
        )
        self._previous = plan
        return plan

    def _fallback(self, x_start, status, message, t0, gamma, problem=None) -> LocalPlan:
        """Shifted previous plan, else a braking rollout, else holding the start state."""
        n, dt = self.settings.horizon_steps, self.settings.dt_s
        prev = self._previous
        x_ok = x_start.shape == (self.model.nx,) and np.all(np.isfinite(x_start))
        if prev is not None:
            x0 = x_start if x_ok else prev.states[0]
            states, inputs, _ = shifted(prev.states, prev.inputs, x0, self.model)
            states[0] = prev.states[min(_closest(prev.states, x0, self.model), n)]
            kind = Fallback.SHIFTED_PREVIOUS
        elif x_ok and self._last_eta is not None:
            eta, named = self._last_eta, self._named(self._last_eta)
            bound = self.input_bound(named[0])
            states, inputs = pd_rollout(self.model, x_start, None, named, eta, bound, dt, n, 1.0)
            kind = Fallback.BRAKING
        else:
            x0 = x_start if x_ok else np.zeros(self.model.nx)
            states, inputs = np.repeat(x0[None, :], n + 1, axis=0), np.zeros((n, self.model.nu))
            kind = Fallback.HOLD
        info, value = self._evaluate(problem, states, inputs)
        return LocalPlan(
            status=status,
            success=False,
            states=states,
            inputs=inputs,
            dt_s=dt,
            solve_time_s=time.perf_counter() - t0,
            iterations=0,
            information=info,
            criterion=value,
            gamma=gamma,
            fallback_used=kind,
            solver=self.settings.solver,
            formulation=self.formulation,
            message=message,
            deadline_misses=self._misses,
        )


def _closest(states: np.ndarray, x: np.ndarray, model: InformationModel) -> int:
    return int(np.argmin([np.linalg.norm(model.dynamics.difference(s, x)) for s in states]))
