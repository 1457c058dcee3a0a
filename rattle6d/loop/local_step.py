"""The loop's local-planning step: waypoint selection, gamma, solve, checks, fallback."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rattle6d.dynamics.state import (
    quat_xyzw_from_rotation,
    rotation_from_quat_xyzw,
    velocity_world,
)
from rattle6d.estimation.ekf import Estimate, ParameterEkf
from rattle6d.loop.precision import body_scales
from rattle6d.planning.gamma import GammaSchedule, build_gamma_schedule
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.planning.kinorrt import KinoPlanner
from rattle6d.planning.local.outcome import Fallback
from rattle6d.planning.local.planner import LocalPlanner
from rattle6d.planning.local_plan_check import local_plan_is_free
from rattle6d.planning.retiming import retimed_segment
from rattle6d.scenario.scenario import Scenario


@dataclass(frozen=True)
class LocalResult:
    """A local plan as the loop uses it.

    Attributes:
        states: (N + 1, nx) planned states at the local planner's step.
        inputs: (N, nu) planned body wrenches.
        solve_ms: Wall time of the solve [ms].
        fallback: The plan is a fallback (global plan segment), not a fresh solve.
        status: Solver status text.
        gamma: Information weight used.
        deadline_misses: Solves abandoned at the replan's wall-time budget.
        ends_moving: The plan ends on its way (its waypoint is not the global plan's
            end): the controller's reference coasts past its end.
    """

    states: np.ndarray
    inputs: np.ndarray
    solve_ms: float
    fallback: bool
    status: str
    gamma: float
    deadline_misses: int = 0
    ends_moving: bool = False


class LocalStep:
    """Makes the local plans of a run (paper Fig. "algo", ``LocalInfoPlan``).

    Args:
        scenario: The scenario (local planner settings, start attitude).
        global_planner: The global planner (world, region, exact collision checks).
        estimator: The run's EKF (its names and covariance).
        build_planner: ``global_planner -> LocalPlanner``: the component factory's
            builder (called again when the world changes).
        nominal: Gamma = 0 throughout.
    """

    def __init__(
        self,
        scenario: Scenario,
        global_planner: KinoPlanner,
        estimator: ParameterEkf,
        build_planner: Callable[[KinoPlanner], LocalPlanner],
        nominal: bool = False,
    ) -> None:
        self.settings = scenario.local_planner
        self.mode = scenario.mode
        self.nominal = nominal
        self.n = self.settings.horizon_steps
        self.dt = self.settings.dt_s
        self._attitude0 = rotation_from_quat_xyzw(scenario.start.attitude_quat_xyzw)
        self._ekf = estimator
        self._est_index = self.mode.parameter_indices(estimator.names)
        self._build = build_planner
        self._gplanner = global_planner
        self.planner = build_planner(global_planner)
        self._progress_s = 0.0
        self._schedule: GammaSchedule | None = None
        self._schedule_horizon: float | None = None
        self.rejected_unsafe = 0

    def replace_global_planner(self, global_planner: KinoPlanner) -> None:
        """A new world (e.g. an obstacle appeared): new constraints, progress restarts.

        The smooth world constraints are part of the built NLP, so this is the one
        event that rebuilds the local planner; parameters, prior, waypoint and
        gamma never do.
        """
        self._gplanner = global_planner
        self._progress_s = 0.0
        self.planner = self._build(global_planner)

    # ---- gamma ---------------------------------------------------------------------------
    def gamma_at(self, t_s: float, estimate: Estimate) -> float:
        """Information weight at time ``t_s`` (0 in nominal mode)."""
        if self.nominal or self._schedule is None:
            return 0.0
        cov = None
        if self.settings.gamma.kind == "covariance":
            cov = self._named_covariance(estimate)[np.ix_(self._est_index, self._est_index)]
        return float(self._schedule(t_s, cov))

    def _ensure_schedule(self, horizon_s: float) -> None:
        if self._schedule is not None and self._schedule_horizon == horizon_s:
            return
        prior_std = np.sqrt(np.diag(self._named_covariance_prior()))[self._est_index]
        guess = self._ekf.coordinates.reference.as_dict()
        scale = body_scales({n: guess[n] for n in self.mode.parameter_names}, self._ekf.names)
        self._schedule = build_gamma_schedule(
            self.settings.gamma, horizon_s, prior_std, np.array(list(scale.values()))
        )
        self._schedule_horizon = horizon_s

    # ---- planning ------------------------------------------------------------------------
    def plan(
        self,
        t_s: float,
        x_now: np.ndarray,
        gplan: GlobalPlan,
        theta: np.ndarray,
        estimate: Estimate,
        fail: bool = False,
    ) -> LocalResult:
        """Local plan from ``x_now`` towards the global waypoint one horizon ahead.

        The waypoint ends the global path ahead retimed from the robot's speed
        (:meth:`segment_ahead`), so it is reachable within the flight mode's
        acceleration however far the robot lags the plan's own clock; the same
        segment is the fallback when the plan is refused.
        """
        t0 = time.perf_counter()
        segment, prior_information, gamma = self.planner_inputs(t_s, x_now, gplan, estimate)
        waypoint = segment[0][-1]
        n = self.mode.n_lin
        moving = bool(np.linalg.norm(waypoint[:n] - gplan.state_at(gplan.duration_s)[:n]) > 1e-9)
        if fail:
            ms = (time.perf_counter() - t0) * 1e3
            return LocalResult(*segment, ms, True, "injected", gamma, 0, moving)
        plan = self.planner.plan(x_now, waypoint, estimate.named, prior_information, gamma)
        ms = (time.perf_counter() - t0) * 1e3
        if plan.fallback_used not in (None, Fallback.GAMMA_ZERO):
            # the planner's own fallbacks (shifted previous plan, braking, hold) would stall
            # the robot; the global path is collision checked, retimed to be flyable
            why = f"{plan.status.value}: global segment"
            return LocalResult(*segment, ms, True, why, gamma, plan.deadline_misses, moving)
        if not self._is_free(plan.states):
            self.rejected_unsafe += 1
            why = "unsafe plan: global segment"
            return LocalResult(*segment, ms, True, why, gamma, plan.deadline_misses, moving)
        status = plan.fallback_used.value if plan.fallback_used else plan.status.value
        return LocalResult(
            plan.states,
            plan.inputs,
            ms,
            not plan.success,
            status,
            plan.gamma,
            plan.deadline_misses,
            moving,
        )

    def planner_inputs(self, t_s: float, x_now: np.ndarray, gplan: GlobalPlan, estimate: Estimate):
        """What the loop hands the local planner at ``t_s``.

        Returns:
            ``((states, inputs) of the global segment ahead, retimed from the robot's
            speed, prior information, gamma)``; the waypoint is the segment's last state.
        """
        self._ensure_schedule(max(gplan.duration_s, 1e-6))
        gamma = self.gamma_at(t_s, estimate)
        self._advance_progress(gplan, x_now)
        segment = self.segment_ahead(gplan, x_now)
        return segment, self._prior_information(estimate), gamma

    def _prior_information(self, estimate: Estimate) -> np.ndarray:
        """Estimator information over the planner's full named set (paper eq. (5) prior).

        Parameters the filter does not estimate count as known (tiny variance).
        """
        cov = self._named_covariance(estimate)
        known = np.diag(cov) <= 0.0
        cov = cov + np.diag(np.where(known, 1e-12, 1e-15 * np.abs(np.diag(cov)).max()))
        return np.linalg.inv(cov)

    def _named_covariance(self, estimate: Estimate) -> np.ndarray:
        """Covariance of the mode's full named vector (delta method, symmetrised)."""
        cov = self._ekf.coordinates.named_covariance(estimate.coordinates, estimate.covariance)
        return 0.5 * (cov + cov.T)

    def _named_covariance_prior(self) -> np.ndarray:
        ekf = self._ekf
        eta0 = ekf.coordinates.from_parameters(ekf.coordinates.reference)
        cov = ekf.coordinates.named_covariance(eta0, ekf.prior_covariance)
        return 0.5 * (cov + cov.T)

    def _is_free(self, states: np.ndarray) -> bool:
        """The exact parts at the planned attitudes, the planner's margin, motion covered."""
        return local_plan_is_free(self._gplanner, states)

    def deviation_m(self, gplan: GlobalPlan, x_now: np.ndarray) -> float:
        """Distance of the robot from the rest of the global plan [m]."""
        n = self.mode.n_lin
        times, states = gplan.sample(0.5)
        ahead = states[times >= self._progress_s - 1e-9, :n]
        if not len(ahead):
            return 0.0
        return float(np.min(np.linalg.norm(ahead - x_now[:n], axis=1)))

    def _advance_progress(self, gplan: GlobalPlan, x_now: np.ndarray) -> None:
        """Move the progress time to the waypoint nearest the robot (never backwards)."""
        n = self.mode.n_lin
        times = gplan.waypoint_times_s
        pts = gplan.waypoints[:, :n]
        ahead = times >= self._progress_s - 1e-9
        if not np.any(ahead):
            return
        d = np.linalg.norm(pts[ahead] - x_now[:n], axis=1)
        self._progress_s = max(self._progress_s, float(times[ahead][int(np.argmin(d))]))

    def segment_ahead(self, gplan: GlobalPlan, x_now: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The global path from the progress time, retimed from the robot's speed.

        The ramp adds at most half the global planner's acceleration bound
        (:mod:`rattle6d.planning.retiming`).
        """
        bounds = self._gplanner.bounds
        pv = retimed_segment(
            gplan,
            self._progress_s,
            velocity_world(self.mode, x_now),
            self.n,
            self.dt,
            0.5 * self._gplanner.accel_norm_mps2,
            bounds.max_speed_mps,
        )
        return self._segment(gplan, pv)

    def _segment(self, gplan: GlobalPlan, pv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self.mode.n_lin
        acc = np.diff(pv[:, n:], axis=0) / self.dt
        return self._full_states(pv), self._body_inputs(gplan.mass_kg * acc)

    def _full_states(self, pv: np.ndarray) -> np.ndarray:
        rot, n = self._attitude0, self.mode.n_lin
        p, v = pv[:, :n], pv[:, n:]
        vb = v @ rot[:n, :n]
        if self.mode.planar:
            yaw = np.arctan2(rot[1, 0], rot[0, 0])
            return np.column_stack([p, np.full(len(p), yaw), vb, np.zeros(len(p))])
        q = quat_xyzw_from_rotation(rot)
        return np.column_stack([p, np.tile(q, (len(p), 1)), vb, np.zeros((len(p), 3))])

    def _body_inputs(self, force_world: np.ndarray) -> np.ndarray:
        rot, n = self._attitude0, self.mode.n_lin
        fb = force_world @ rot[:n, :n]
        return np.column_stack([fb, np.zeros((len(fb), self.mode.n_ang))])
