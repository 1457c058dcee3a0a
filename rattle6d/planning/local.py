r"""Information-aware local planner of RATTLE (paper Sec. III-B, eq. (6)).

Receding-horizon trajectory optimisation from the current state to a global
waypoint on the current parameter estimate:

.. math::
    \min_{u}\ \sum_{k<N} \|x_k \ominus x_g\|_Q^2 + \|u_k\|_R^2
    + w_N \|x_N \ominus x_g\|_Q^2 + \gamma\, \phi\big(F_{prior} + F(x, u)\big)

subject to the discrete dynamics, input bounds, speed and angular-rate limits,
smooth world constraints (:mod:`rattle6d.planning.local_constraints`) and a
terminal region, with :math:`F` the Fisher information of the whole estimated
parameter set over the horizon and :math:`\phi` an A/D/E criterion
(:mod:`rattle6d.planning.information`). One solver is built per planner; the
start, waypoint, parameters, prior information, weights and gamma are runtime
inputs. ``plan`` never raises: a failure returns a :class:`LocalPlan` with its
status and the best fallback (a gamma = 0 solve, the shifted previous plan, or
a braking plan).

Informative solves start RTI-like where measured worthwhile: warm starts run up
to ``WARM_CAPPED_ATTEMPTS`` capped solves, cold starts of the exact form one
solve capped at ``cold_iteration_cap``; a capped iterate is kept only when its
inputs, re-simulated, meet every constraint, else the full solve continues.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.planning.information import build_criterion_function, criterion_value
from rattle6d.planning.local_guess import pd_rollout, pd_rollout_function, shifted
from rattle6d.planning.local_model import InformationModel, vech_numpy
from rattle6d.planning.local_nlp import BuiltNlp, build_nlp
from rattle6d.planning.local_settings import LocalPlannerConfig

#: Largest constraint violation accepted in a returned solution (scaled units).
FEASIBILITY_TOL = 1e-4
#: Capped warm solves tried in a row before the uncapped one (measured on 3-DOF: a
#: second one rescues the odd replan after a capped cold start, 68 -> ~35 ms).
WARM_CAPPED_ATTEMPTS = 2


@dataclass(frozen=True)
class LocalPlan:
    r"""Result of one local replan.

    Attributes:
        status: ``"solved"``, or why the solve failed: ``"solver_failed"``,
            ``"infeasible_solution"``, ``"invalid_input"``, ``"error"``.
        success: The optimiser's own plan was returned (no fallback).
        states: Planned states (N+1, nx); inputs: planned inputs (N, nu).
        dt_s: Stage length [s].
        solve_time_s: Wall time of the call [s] (all solves and fallbacks).
        iterations: Optimiser iterations of the returned solve (0 for a rollout).
        information: Fisher information of the plan (planner model, info stages).
        criterion: :math:`\\phi(F_{prior} + F)` of the plan (NaN if not computable).
        gamma: Information weight used.
        fallback_used: ``None``, ``"gamma_zero"``, ``"shifted_previous"``, ``"braking"``
            or ``"hold"``.
        solver: Solver name; formulation: ``exact`` / ``linearised``.
        message: The solver's return status or the reason of the fallback.
    """

    status: str
    success: bool
    states: np.ndarray
    inputs: np.ndarray
    dt_s: float
    solve_time_s: float
    iterations: int
    information: np.ndarray
    criterion: float
    gamma: float
    fallback_used: str | None
    solver: str
    formulation: str
    message: str = ""


class _InvalidInput(Exception):
    pass


class LocalPlanner:
    """Information-aware local planner with one built solver (model/data split).

    Args:
        config: Settings (mode, horizon, weights, limits, solver, formulation).
        constraints: World constraints in planner coordinates.
        parameter_map: ``eta -> named`` CasADi Function when the estimator works in
            other coordinates (e.g. ``rattle6d.estimation`` coordinates); ``None``:
            ``eta`` are the named parameters (``NAMES_3DOF`` / ``NAMES_6DOF``).
        parameter_names: Names of ``eta`` (for the default std floors).
    """

    def __init__(
        self,
        config: LocalPlannerConfig,
        constraints=(),
        parameter_map: ca.Function | None = None,
        parameter_names: tuple[str, ...] | None = None,
    ) -> None:
        self.config = config
        self.constraints = tuple(constraints)
        self.dynamics = FreeFlyerDynamics(config.mode, "named")
        std = config.mode.axis_values(*config.measurement_std)
        self.formulation = config.resolved_formulation
        n_eta = self.dynamics.ntheta if parameter_map is None else parameter_map.size1_in(0)
        self.model = InformationModel(
            self.dynamics, std, parameter_map, config.sensitivity, config.resolved_directions(n_eta)
        )
        self.parameter_map = parameter_map
        self.neta = self.model.neta
        named_floor = parameter_map is None or config.std_floor is not None
        self.std_floor = (
            config.default_std_floor(parameter_names) if named_floor else np.full(self.neta, 1e-3)
        )
        self.relative_weights = (
            np.ones(self.neta)
            if config.relative_weights is None
            else np.asarray(config.relative_weights, float)
        )
        if self.std_floor.shape != (self.neta,) or self.relative_weights.shape != (self.neta,):
            raise ValueError(f"std_floor and relative_weights need {self.neta} entries")
        self.nlp: BuiltNlp = build_nlp(self.model, config, self.formulation, self.constraints)
        self.nlp_warm: BuiltNlp = build_nlp(
            self.model, config, self.formulation, self.constraints, warm=True
        )
        # gamma = 0 solves (presolve, fallback, non-informative plans) skip the
        # information states entirely: same problem, far smaller stages.
        self.nlp_tracking = {
            warm: build_nlp(self.model, config, "tracking", self.constraints, warm=warm)
            for warm in (False, True)
        }
        self.criterion_fn = build_criterion_function(self.neta, config.criterion)
        self.u_max = np.r_[config.force_bounds(), config.torque_bounds()]
        self._previous: LocalPlan | None = None
        self._nlp_capped: BuiltNlp | None = None
        self._nlp_cold_capped: BuiltNlp | None = None
        x_sym, u_sym = ca.MX.sym("x", self.model.nx), ca.MX.sym("u", self.model.nu)
        e_sym = ca.MX.sym("eta", self.neta)
        step = ca.Function(
            "step_dt", [x_sym, u_sym, e_sym], [self.model.step(x_sym, u_sym, e_sym, config.dt_s)]
        )
        self._rollout_fn = step.mapaccum("rollout", config.horizon_steps, [0], [0])
        n, dt = config.horizon_steps, config.dt_s
        self._pd_cold_fn = pd_rollout_function(self.model, self.u_max, dt, n, 0.8 * n * dt)
        if config.warm_iteration_cap is not None:  # built now: no first-replan hiccup
            self._capped_nlp()
        if config.resolved_cold_iteration_cap is not None and not config.presolve_gamma_zero:
            self._cold_capped_nlp()
        self._last_eta: np.ndarray | None = None

    # ---- public -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the previous plan (the next call is a cold start)."""
        self._previous = None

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
        try:
            data = self._check(x_start, waypoint, parameters, prior_information, gamma, weights)
        except _InvalidInput as err:
            return self._fallback(
                np.asarray(x_start, float),
                "invalid_input",
                str(err),
                t0,
                float(gamma) if np.isfinite(gamma) else 0.0,
            )
        try:
            return self._plan_checked(data, warm_start, t0)
        except Exception as err:  # never into the loop
            return self._fallback(
                data["x_start"], "error", f"{type(err).__name__}: {err}", t0, data["gamma"]
            )

    # ---- internals --------------------------------------------------------------------
    def _check(self, x_start, waypoint, parameters, prior_information, gamma, weights) -> dict:
        nx, ne = self.model.nx, self.neta
        x_start = np.asarray(x_start, dtype=float).ravel()
        waypoint = np.asarray(waypoint, dtype=float).ravel()
        eta = np.asarray(parameters, dtype=float).ravel()
        prior = np.asarray(prior_information, dtype=float)
        if x_start.shape != (nx,) or not np.all(np.isfinite(x_start)):
            raise _InvalidInput(f"x_start must be {nx} finite values")
        if waypoint.shape != (nx,) or not np.all(np.isfinite(waypoint)):
            raise _InvalidInput(f"waypoint must be {nx} finite values")
        if eta.shape != (ne,) or not np.all(np.isfinite(eta)):
            raise _InvalidInput(f"parameters must be {ne} finite values; got {eta}")
        named = self._named(eta)
        if not (named[0] > 0 and np.all(np.isfinite(named))):
            raise _InvalidInput(f"parameters are not a physical body: {named}")
        if prior.shape != (ne, ne) or not np.all(np.isfinite(prior)):
            raise _InvalidInput(f"prior_information must be a finite {ne}x{ne} matrix")
        prior = 0.5 * (prior + prior.T)
        try:
            np.linalg.cholesky(prior)
        except np.linalg.LinAlgError:
            raise _InvalidInput("prior_information is not positive definite") from None
        if not (np.isfinite(gamma) and gamma >= 0):
            raise _InvalidInput(f"gamma must be finite and >= 0; got {gamma}")
        if not self.config.mode.planar:
            waypoint = waypoint.copy()
            waypoint[3:7] /= np.linalg.norm(waypoint[3:7])
            if waypoint[3:7] @ x_start[3:7] < 0:  # same hemisphere as the start
                waypoint[3:7] *= -1
        w = self.information_weights(prior) if weights is None else np.asarray(weights, float)
        if w.shape != (ne,) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise _InvalidInput(f"weights must be {ne} finite values >= 0")
        std = np.sqrt(np.diag(np.linalg.inv(prior)))
        scale = np.maximum(std, self.std_floor)
        self._last_eta = eta
        return {
            "x_start": x_start,
            "waypoint": waypoint,
            "eta": eta,
            "named": named,
            "prior": prior,
            "gamma": float(gamma),
            "weights": w,
            "scale": scale,
        }

    def _named(self, eta: np.ndarray) -> np.ndarray:
        if self.parameter_map is None:
            return eta
        return np.asarray(self.parameter_map(eta)).ravel()

    def _plan_checked(self, data: dict, warm_start: bool, t0: float) -> LocalPlan:
        cfg = self.config
        if warm_start and self._previous is not None:
            prev = self._previous
            states, inputs, _ = shifted(prev.states, prev.inputs, data["x_start"], self.model)
            warm = True
            # up to WARM_CAPPED_ATTEMPTS capped solves, each from the last iterate
            attempts = WARM_CAPPED_ATTEMPTS if cfg.warm_iteration_cap is not None else 0
            spent = 0
            for _ in range(attempts if data["gamma"] > 0 else 0):
                sol = self._solve(
                    data, states, inputs, data["gamma"], warm=True, nlp=self._capped_nlp()
                )
                spent += max(sol["iterations"], 0)
                if sol["ok"]:
                    plan = self._result(data, {**sol, "iterations": spent}, "solved", None, t0)
                    self._previous = plan
                    return plan
                if not (np.all(np.isfinite(sol["inputs"])) and np.all(np.isfinite(sol["states"]))):
                    break
                states, inputs = sol["states"], sol["inputs"]  # continue from it
        else:
            warm = False
            x_pd, u_pd = self._pd_cold_fn(
                data["x_start"], data["waypoint"], data["named"], data["eta"]
            )
            states = np.vstack([data["x_start"][None, :], np.asarray(x_pd).T])
            inputs = np.asarray(u_pd).T
            if cfg.presolve_gamma_zero and data["gamma"] > 0:
                sol = self._solve(data, states, inputs, gamma=0.0, warm=False)
                if sol["ok"]:
                    states, inputs, warm = sol["states"], sol["inputs"], True
                    best = self._capped_passes(
                        data, states, inputs, cfg.resolved_cold_capped_passes
                    )
                    if best is not None:
                        best["iterations"] += sol["iterations"]
                        plan = self._result(data, best, "solved", None, t0)
                        self._previous = plan
                        return plan
            elif data["gamma"] > 0 and cfg.resolved_cold_iteration_cap is not None:
                # RTI-like cold start: the capped iterate, re-simulated, when feasible
                sol = self._solve(
                    data, states, inputs, data["gamma"], warm=False, nlp=self._cold_capped_nlp()
                )
                if sol["ok"]:
                    plan = self._result(data, sol, "solved", None, t0)
                    self._previous = plan
                    return plan
                if np.all(np.isfinite(sol["inputs"])) and np.all(np.isfinite(sol["states"])):
                    states, inputs, warm = sol["states"], sol["inputs"], True
        sol = self._solve(data, states, inputs, data["gamma"], warm)
        passes = cfg.reference_passes if self.formulation == "projected" else 1
        for _ in range(passes - 1):
            if not sol["ok"]:
                break
            sol = self._solve(data, sol["states"], sol["inputs"], data["gamma"], warm=True)
        if sol["ok"]:
            plan = self._result(data, sol, "solved", None, t0)
            self._previous = plan
            return plan
        status = sol["status"]
        if data["gamma"] > 0:
            retry = self._solve(data, states, inputs, gamma=0.0, warm=warm)
            if retry["ok"]:
                plan = self._result(data, retry, status, "gamma_zero", t0, sol["message"])
                self._previous = plan
                return plan
        return self._fallback(data["x_start"], status, sol["message"], t0, data["gamma"], data)

    def _parameters(self, data: dict, gamma: float, proj) -> np.ndarray:
        s = data["scale"]
        prior_scaled = s[:, None] * data["prior"] * s[None, :]
        floor = 1e-6 * np.diag(prior_scaled)
        parts = [
            data["x_start"],
            data["waypoint"],
            data["eta"],
            s,
            vech_numpy(prior_scaled),
            data["weights"] * s**2,
            floor,
            [gamma],
        ]
        if proj is not None:
            parts += [proj[0].ravel(order="F"), proj[1]]
        return np.concatenate([np.atleast_1d(np.asarray(p, float)) for p in parts])

    def _directions(self, data: dict, states, inputs) -> tuple[np.ndarray, np.ndarray]:
        r"""Projection at a reference plan: ``(D, mu)`` (projected form).

        :math:`M' = W^{-1/2} \bar M W^{-1/2} = V \mathrm{diag}(\mu) V^T`, keep the ``r``
        least-informed directions, ``D = W^{-1/2} V_r diag(mu_r)^{-1/2}`` (the
        accumulators are then relative gains); weights are floored at 1e-9 of the
        largest, so a zero weight gives a direction that barely counts.
        """
        _, info = self.model.rollout_information(
            states, inputs, data["eta"], self.config.dt_s, self.config.info_steps
        )
        w = np.maximum(data["weights"], 1e-9 * np.max(data["weights"]) + 1e-300)
        b_inv = 1.0 / np.sqrt(w)
        m_w = b_inv[:, None] * (data["prior"] + info) * b_inv[None, :]
        mu, vec = np.linalg.eigh(0.5 * (m_w + m_w.T))
        order = np.argsort(mu)[: self.model.nr]
        mu_r = np.maximum(mu[order], 1e-12)
        # d_i = W^{-1/2} v_i / sqrt(mu_i): the accumulators are relative gains a_i / mu_i.
        return b_inv[:, None] * vec[:, order] / np.sqrt(mu_r)[None, :], mu_r

    def _pack(self, nlp: BuiltNlp, data: dict, states, inputs, proj) -> np.ndarray:
        model, cfg, nx = self.model, self.config, self.model.nx
        w0 = np.zeros(nlp.nw)
        w0[np.concatenate([idx[:nx] for idx in nlp.z_index])] = np.ravel(states)
        w0[np.concatenate(nlp.u_index)] = np.ravel(np.clip(inputs, -self.u_max, self.u_max))
        if nlp.formulation == "tracking":
            return w0
        ni = cfg.info_steps
        sens, _ = model.rollout_information(states, inputs, data["eta"], cfg.dt_s, ni)
        # accumulated information F_k = sum_{j <= k} S_j^T Sigma^-1 S_j (S_0 = 0)
        info = np.cumsum(np.einsum("kia,i,kib->kab", sens, model.info_weight, sens), axis=0)
        if self.formulation == "exact":
            s = data["scale"]
            iu = np.triu_indices(self.neta)  # row-major upper triangle = vech order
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

    def _capped_passes(self, data: dict, states, inputs, passes: int | None) -> dict | None:
        """Up to ``passes`` capped warm solves in a row (each re-projects); last good one."""
        best, total = None, 0
        if not passes or self.config.warm_iteration_cap is None:
            return None
        for _ in range(passes):
            sol = self._solve(
                data, states, inputs, data["gamma"], warm=True, nlp=self._capped_nlp()
            )
            total += max(sol["iterations"], 0)
            if not sol["ok"]:
                break
            best, states, inputs = sol, sol["states"], sol["inputs"]
        if best is not None:
            best = {**best, "iterations": total}
        return best

    def _capped_nlp(self) -> BuiltNlp:
        """The warm solver capped at ``warm_iteration_cap`` (built on first use)."""
        if self._nlp_capped is None:
            self._nlp_capped = build_nlp(
                self.model,
                self.config,
                self.formulation,
                self.constraints,
                warm=True,
                max_iter=self.config.warm_iteration_cap,
            )
        return self._nlp_capped

    def _cold_capped_nlp(self) -> BuiltNlp:
        """The cold solver capped at ``resolved_cold_iteration_cap`` (built on first use)."""
        if self._nlp_cold_capped is None:
            cfg = self.config
            self._nlp_cold_capped = build_nlp(
                self.model,
                cfg,
                self.formulation,
                self.constraints,
                warm=False,
                max_iter=cfg.resolved_cold_iteration_cap,
                mu_init=cfg.cold_capped_mu_init,
            )
        return self._nlp_cold_capped

    def _rollout(self, x_start: np.ndarray, inputs: np.ndarray, eta: np.ndarray) -> np.ndarray:
        x = np.asarray(self._rollout_fn(x_start, inputs.T, eta)).T
        return np.vstack([x_start[None, :], x])

    def _accept_capped(self, nlp: BuiltNlp, data: dict, inputs, proj, p) -> dict | None:
        """A capped iterate's inputs, re-simulated; ``None`` unless every constraint holds."""
        inputs = np.clip(inputs, -self.u_max, self.u_max)
        states = self._rollout(data["x_start"], inputs, data["eta"])
        if not np.all(np.isfinite(states)):
            return None
        w = self._pack(nlp, data, states, inputs, proj)
        g = np.asarray(nlp.constraint_fn(w, p)).ravel()
        viol = float(np.max(np.r_[0.0, nlp.lbg - g, g - nlp.ubg]))
        if not viol <= FEASIBILITY_TOL:
            return None
        return {"states": states, "inputs": inputs, "violation": viol}

    def _solve(
        self, data: dict, states, inputs, gamma: float, warm: bool, nlp: BuiltNlp | None = None
    ) -> dict:
        tracking = gamma == 0.0
        capped = nlp is not None
        if nlp is None:
            nlp = self.nlp_tracking[warm] if tracking else (self.nlp_warm if warm else self.nlp)
        proj = (
            self._directions(data, states, inputs)
            if self.formulation == "projected" and not tracking
            else None
        )
        p = self._parameters(data, gamma, proj)
        w0 = self._pack(nlp, data, states, inputs, proj)
        sol = nlp.solver(x0=w0, p=p, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
        stats = nlp.solver.stats()
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        viol = float(np.max(np.r_[0.0, nlp.lbg - g, g - nlp.ubg])) if g.size else 0.0
        finite = bool(np.all(np.isfinite(w)))
        message = str(stats.get("return_status", ""))
        ok = bool(stats.get("success", False)) and finite and viol <= FEASIBILITY_TOL
        if ok:
            status = "solved"
        elif stats.get("success", False) and finite:
            status = "infeasible_solution"
            message += f" (constraint violation {viol:.2e})"
        else:
            status = "solver_failed"
        states_out = np.array([w[idx[: self.model.nx]] for idx in nlp.z_index])
        inputs_out = np.array([w[idx] for idx in nlp.u_index])
        if capped and not ok and finite:
            accepted = self._accept_capped(nlp, data, inputs_out, proj, p)
            if accepted is not None:  # RTI-like: feasible after the capped iterations
                ok, status = True, "solved"
                states_out, inputs_out = accepted["states"], accepted["inputs"]
                message = (
                    f"capped at {nlp.solver.stats().get('iter_count', -1)} iterations "
                    f"(re-simulated violation {accepted['violation']:.1e})"
                )
        return {
            "ok": ok,
            "status": status,
            "message": message,
            "states": states_out,
            "inputs": inputs_out,
            "iterations": int(stats.get("iter_count", -1)),
            "gamma": gamma,
        }

    def _evaluate(self, data: dict | None, states, inputs) -> tuple[np.ndarray, float]:
        if data is None:
            return np.full((self.neta, self.neta), np.nan), float("nan")
        _, info = self.model.rollout_information(
            states, inputs, data["eta"], self.config.dt_s, self.config.info_steps
        )
        try:
            value = criterion_value(data["prior"] + info, data["weights"], self.config.criterion)
        except Exception:
            value = float("nan")
        return info, value

    def _result(self, data, sol, status, fallback, t0, message=None) -> LocalPlan:
        info, value = self._evaluate(data, sol["states"], sol["inputs"])
        return LocalPlan(
            status=status,
            success=fallback is None,
            states=sol["states"],
            inputs=sol["inputs"],
            dt_s=self.config.dt_s,
            solve_time_s=time.perf_counter() - t0,
            iterations=sol["iterations"],
            information=info,
            criterion=value,
            gamma=sol["gamma"],
            fallback_used=fallback,
            solver=self.config.solver,
            formulation=self.formulation,
            message=sol["message"] if message is None else message,
        )

    def _fallback(self, x_start, status, message, t0, gamma, data=None) -> LocalPlan:
        """Shifted previous plan, else a braking rollout, else holding the start state."""
        cfg, n = self.config, self.config.horizon_steps
        prev = self._previous
        x_ok = x_start.shape == (self.model.nx,) and np.all(np.isfinite(x_start))
        if prev is not None:
            x0 = x_start if x_ok else prev.states[0]
            states, inputs, _ = shifted(prev.states, prev.inputs, x0, self.model)
            states[0] = prev.states[min(_closest(prev.states, x0, self.model), n)]
            kind = "shifted_previous"
        elif x_ok and self._last_eta is not None:
            eta = self._last_eta
            states, inputs = pd_rollout(
                self.model, x_start, None, self._named(eta), eta, self.u_max, cfg.dt_s, n, 1.0
            )
            kind = "braking"
        else:
            x0 = x_start if x_ok else np.zeros(self.model.nx)
            states, inputs = np.repeat(x0[None, :], n + 1, axis=0), np.zeros((n, self.model.nu))
            kind = "hold"
        info, value = self._evaluate(data, states, inputs)
        return LocalPlan(
            status=status,
            success=False,
            states=states,
            inputs=inputs,
            dt_s=cfg.dt_s,
            solve_time_s=time.perf_counter() - t0,
            iterations=0,
            information=info,
            criterion=value,
            gamma=gamma,
            fallback_used=kind,
            solver=cfg.solver,
            formulation=self.formulation,
            message=message,
        )


def _closest(states: np.ndarray, x: np.ndarray, model: InformationModel) -> int:
    return int(np.argmin([np.linalg.norm(model.dynamics.difference(s, x)) for s in states]))
