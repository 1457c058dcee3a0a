"""The loop's local-planning step: waypoint selection, gamma, solve, fallback."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.estimation.ekf import Estimate
from rattle6d.model.robot import Robot
from rattle6d.planning.gamma import schedule_from_scenario
from rattle6d.scenario import Scenario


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
    """

    states: np.ndarray
    inputs: np.ndarray
    solve_ms: float
    fallback: bool
    status: str
    gamma: float


class LocalStep:
    """Makes the local plans of a run (paper Fig. "algo", ``LocalInfoPlan``).

    Args:
        scenario: The scenario (local planner, limits, world).
        dynamics: The shared prediction model (named parametrisation).
        robot: The robot (collision geometry for the smooth world constraints).
        nominal: Gamma = 0 throughout.
    """

    def __init__(
        self,
        scenario: Scenario,
        dynamics: FreeFlyerDynamics,
        robot: Robot,
        nominal: bool = False,
        global_planner=None,
        ekf=None,
    ) -> None:
        self.scenario = scenario
        self.dynamics = dynamics
        self.robot = robot
        self.nominal = nominal
        self.settings = scenario.local_planner
        self.n = self.settings.horizon_steps
        self.dt = self.settings.dt_s
        self.mode = scenario.mode
        self.dim = self.mode.n_lin
        self._progress_s = 0.0
        self._schedule = None
        self._schedule_horizon = None
        self._attitude0 = _start_attitude(scenario)
        self._gplanner = global_planner
        self._ekf = ekf
        self._planner = self._build_planner() if global_planner is not None else None
        self._est_index = self.mode.parameter_indices(ekf.names) if ekf is not None else []
        self.rejected_unsafe = 0

    def replace_global_planner(self, global_planner) -> None:
        """A new world (e.g. an obstacle appeared): new constraints, progress restarts.

        The smooth world constraints are part of the built NLP, so this is the one
        event that rebuilds the local planner; parameters, prior, waypoint and
        gamma never do.
        """
        self._gplanner = global_planner
        self._progress_s = 0.0
        self._planner = self._build_planner()

    def _build_planner(self):
        """The info-aware planner, built once (its solver takes everything at run time)."""
        from rattle6d.loop.world_constraints import inflation_radius_m, local_constraints
        from rattle6d.planning.local import LocalPlanner
        from rattle6d.planning.local_settings import config_from_scenario

        sim = self.scenario.simulator
        config = config_from_scenario(
            self.scenario,
            measurement_std=(sim.velocity_noise_std_mps, sim.angular_rate_noise_std_radps),
            # one plan per replan period (12 s) leaves time for converged solves; the
            # iteration-capped (RTI-like) ones gave ~15 % less information, and a capped
            # cold iterate is not guaranteed to beat gamma = 0 (LocalPlannerConfig)
            warm_iteration_cap=None,
            cold_iteration_cap=0,
        )
        gp = self._gplanner
        cons = local_constraints(
            self.scenario.world, gp.region, self.dim, inflation_radius_m(self.robot, self.dim)
        )
        return LocalPlanner(config, cons)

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
        target = None
        if self.settings.gamma.kind == "covariance":
            # precision floor: a tenth of the prior std of each estimated parameter
            prior = self.scenario.estimator.prior_std
            target = tuple(0.1 * float(prior[n]) for n in self._ekf.names)
        self._schedule = schedule_from_scenario(self.settings.gamma, horizon_s, target)
        self._schedule_horizon = horizon_s

    # ---- planning ------------------------------------------------------------------------
    def plan(
        self,
        t_s: float,
        x_now: np.ndarray,
        gplan,
        theta: np.ndarray,
        estimate: Estimate,
        fail: bool = False,
    ) -> LocalResult:
        """Local plan from ``x_now`` towards the global waypoint one horizon ahead."""
        self._ensure_schedule(max(gplan.duration_s, 1e-6))
        gamma = self.gamma_at(t_s, estimate)
        self._advance_progress(gplan, x_now)
        t0 = time.perf_counter()
        segment = self._global_segment(gplan)
        if fail or self._planner is None:
            why = "injected failure" if fail else "no local planner"
            return LocalResult(*segment, (time.perf_counter() - t0) * 1e3, True, why, gamma)
        waypoint = segment[0][-1]
        plan = self._planner.plan(
            x_now, waypoint, estimate.named, self._prior_information(estimate), gamma
        )
        ms = (time.perf_counter() - t0) * 1e3
        if plan.fallback_used not in (None, "gamma_zero"):
            # the planner's own fallbacks (shifted previous plan, braking, hold) would stall
            # the robot; the global segment is dynamically feasible and collision checked
            return LocalResult(*segment, ms, True, f"{plan.status}: global segment", gamma)
        if not self._is_free(plan.states):
            self.rejected_unsafe += 1
            return LocalResult(*segment, ms, True, "unsafe plan: global segment", gamma)
        return LocalResult(
            plan.states,
            plan.inputs,
            ms,
            not plan.success,
            plan.fallback_used or plan.status,
            plan.gamma,
        )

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

    def _is_free(self, states: np.ndarray) -> bool:
        from rattle6d.loop.world_constraints import plan_is_free

        gp = self._gplanner
        return plan_is_free(gp.collision, states[:, : self.dim], self.dim, gp.z_plane_m, gp.step_m)

    def deviation_m(self, gplan, x_now: np.ndarray) -> float:
        """Distance of the robot from the rest of the global plan [m]."""
        times, states = gplan.sample(0.5)
        ahead = states[times >= self._progress_s - 1e-9, : self.dim]
        if not len(ahead):
            return 0.0
        return float(np.min(np.linalg.norm(ahead - x_now[: self.dim], axis=1)))

    def _advance_progress(self, gplan, x_now: np.ndarray) -> None:
        """Move the progress time to the waypoint nearest the robot (never backwards)."""
        times = gplan.waypoint_times_s
        pts = gplan.waypoints[:, : self.dim]
        ahead = times >= self._progress_s - 1e-9
        if not np.any(ahead):
            return
        d = np.linalg.norm(pts[ahead] - x_now[: self.dim], axis=1)
        self._progress_s = max(self._progress_s, float(times[ahead][int(np.argmin(d))]))

    def _global_segment(self, gplan) -> tuple[np.ndarray, np.ndarray]:
        """The global plan from the progress time, in the full state layout."""
        ts = self._progress_s + self.dt * np.arange(self.n + 1)
        pv = np.array([gplan.state_at(t) for t in ts])
        mass = gplan.mass_kg
        acc = np.diff(pv[:, self.dim :], axis=0) / self.dt
        return self._full_states(pv), self._body_inputs(mass * acc)

    def _full_states(self, pv: np.ndarray) -> np.ndarray:
        rot = self._attitude0
        p, v = pv[:, : self.dim], pv[:, self.dim :]
        if self.mode.planar:
            yaw = np.arctan2(rot[1, 0], rot[0, 0])
            vb = v @ rot[:2, :2]
            return np.column_stack([p, np.full(len(p), yaw), vb, np.zeros(len(p))])
        q = _quat_from_rotation(rot)
        vb = v @ rot
        return np.column_stack([p, np.tile(q, (len(p), 1)), vb, np.zeros((len(p), 3))])

    def _body_inputs(self, force_world: np.ndarray) -> np.ndarray:
        rot = self._attitude0
        if self.mode.planar:
            fb = force_world @ rot[:2, :2]
            return np.column_stack([fb, np.zeros(len(fb))])
        return np.column_stack([force_world @ rot, np.zeros((len(force_world), 3))])

    def crlb_efficiency(self, ekf, trace) -> float:
        """tr(P_final) / tr(CRLB) along the executed trajectory (not available here)."""
        return float("nan")


def _start_attitude(scenario: Scenario) -> np.ndarray:
    return rotation_from_quat_xyzw(scenario.start.attitude_quat_xyzw)


def _quat_from_rotation(rot: np.ndarray) -> np.ndarray:
    q = pin.Quaternion(rot)
    return np.array([q.x, q.y, q.z, q.w])
