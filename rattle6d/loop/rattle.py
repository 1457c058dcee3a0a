r"""The RATTLE closed loop (paper Fig. "algo"): the timeline over the built components.

Time line (all periods from the scenario): the NMPC runs every control period
on the latest measurement and the estimate pushed at the last model update;
the truth simulator delivers measurements at the sensor rate, each fed to the
EKF with the command that was applied; a local plan is made every replan
period towards the global waypoint one local horizon ahead; the estimate is
pushed into planner and controller every model-update period, and into the
global planner on a replan (a scripted obstacle, or the robot leaving the plan).

Localization loss: the loop's state is the latest measurement, propagated with
the prediction model and the applied commands while none arrives. Once it is
older than ``run.stale_measurement_s`` the robot is held: no new local plans,
the controller tracks a rest state at the predicted stopping point; the first
measurement afterwards ends the hold and triggers a local replan.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial

import numpy as np

from rattle6d.control.result import ControlStatus
from rattle6d.dynamics.state import position3, rotation_world_body, velocity_world
from rattle6d.estimation.ekf import Estimate
from rattle6d.loop.components import Components, build_components, build_local_planner
from rattle6d.loop.consistency import crlb_efficiency, final_nees
from rattle6d.loop.excitation import excitation_plan
from rattle6d.loop.local_step import LocalStep
from rattle6d.loop.model_guard import ModelGuard
from rattle6d.loop.model_handoff import ModelHandoff
from rattle6d.loop.reference import stopping_state, tracking_reference
from rattle6d.loop.trace import LoopCounters, LoopOutcome, LoopTrace
from rattle6d.scenario.scenario import Scenario

Progress = Callable[[float, float, str, Estimate], None]
Inject = Callable[[str, float], bool]


class RattleLoop:
    """One run of the loop over its components.

    Args:
        components: The layers (:func:`rattle6d.loop.components.build_components`).
        seed: The run's seed (offsets the global planner's seed).
        nominal: ``True`` runs with gamma = 0 everywhere (the comparison baseline).
        progress: Called every control step with (time, planned end time, phase,
            estimate); the planned end is the global plan's, updated on replans.
        inject: Test hook: ``inject(what, t)`` returning True makes the named layer
            fail at that step (``"local"``, ``"nmpc"``, ``"measurement"``).
    """

    def __init__(
        self,
        components: Components,
        seed: int = 0,
        nominal: bool = False,
        progress: Progress | None = None,
        inject: Inject | None = None,
    ) -> None:
        c = self.c = components
        self.scenario = s = c.scenario
        self.mode = s.mode
        self.seed = seed
        self.nominal = nominal
        self.progress = progress
        self.inject = inject
        self.trace = LoopTrace()
        self.counters = LoopCounters()
        self.gplanner = c.global_planner
        self.est_index = self.mode.parameter_indices(c.estimator.names)
        self.prior = c.estimator.coordinates.reference
        self.guard = ModelGuard.of_run(c, s.estimator.plausible_mass_factor)
        self.theta_used = self.guard.last.named.copy()
        first = c.simulator.measure()
        self.x_meas = first.state
        self.x_est = first.state if first.valid else c.simulator.state.copy()
        self.last_valid_s = 0.0
        self.hold_ref: np.ndarray | None = None
        self.gplan = None
        self.local: LocalStep | None = None
        self.plan_t0 = 0.0
        self.plan_coast_s = 0.0  # how long the reference coasts past the plan's end
        self.plan_states = self.plan_inputs = None
        self.next_local = 0.0
        self.handoff = ModelHandoff.of_run(s, c.estimator)
        self.replan_for_mass = False  # the global plan's mass proved wrong
        self.obstacle_events = list(s.run.obstacle_events)

    # ---- the run ---------------------------------------------------------------------------
    def run(self, wall0: float) -> LoopOutcome:
        """Plan globally, then step until the goal, a collision or the time limit."""
        c, s, n = self.c, self.scenario, self.mode.n_lin
        x0 = c.simulator.state
        self.gplan = self.gplanner.solve(
            x0[:n], velocity_world(self.mode, x0), s.goal, seed=self.seed + s.global_planner.seed
        )
        if not self.gplan.solved:
            return self._outcome("no_global_plan", None, wall0, time.perf_counter() - wall0)
        self.trace.global_plans.append(self._positions3(self.gplan.waypoints[:, :n]))
        self.planned_end_s = self.gplan.duration_s
        build = partial(build_local_planner, s, c.robot)  # of a global planner
        self.local = LocalStep(s, self.gplanner, c.estimator, build, nominal=self.nominal)
        if s.run.excitation.duration_s > 0:
            self._excite_first(x0)
        setup_s = time.perf_counter() - wall0  # models, solvers and the first global plan
        status, t_goal = "timeout", None
        k = 0
        u_prev = np.zeros(c.dynamics.nu)
        ctrl_dt = s.controller.period_s
        clearance_every = max(1, round(s.run.clearance_check_period_s / ctrl_dt))
        while c.simulator.time_s < s.run.time_limit_s - 1e-9:
            t = c.simulator.time_s
            why = self.handoff.due(t)
            if why is not None:
                self._hand_over(t, why)
            self._world_changes(t)
            self._check_staleness(t)
            if t >= self.next_local - 1e-9 and self.hold_ref is None:
                self._local_plan(t)
            u = self._control(t, ctrl_dt)
            self._simulate_and_estimate(t, u, u_prev, ctrl_dt)
            u_prev = u
            k += 1
            est = c.estimator.estimate()
            gamma = self.local.gamma_at(t, est)
            self._record(u, est, gamma)
            if (k % clearance_every == 0 or k == 1) and self._clearance() < 0:
                status = "collision"
                break
            if self._at_goal():
                status, t_goal = "reached", c.simulator.time_s
                break
            if self.progress is not None:
                phase = self._phase(c.simulator.time_s, gamma)
                self.progress(c.simulator.time_s, self.planned_end_s, phase, est)
        return self._outcome(status, t_goal, wall0, setup_s)

    # ---- phases -------------------------------------------------------------------------------
    def _hand_over(self, t: float, why: str) -> None:
        """The estimate to the planners and the controller (:mod:`.model_handoff`)."""
        est = self.c.estimator.estimate()
        if why == "check":  # early only if the data reject the model's mass
            gated, valid = self.counters.rejected_measurements, len(self.trace.sensor_t_s)
            if not (
                self.handoff.hands_over_early(est, self.theta_used[0], gated, valid)
                and self.guard.admits(est)
            ):
                return
            self.counters.early_model_updates += 1
            what = f"{self.theta_used[0]:.4g} kg, estimate {est.named[0]:.4g} kg"
            self.counters.events.append((t, f"model handed over early: mass rejected ({what})"))
            self.next_local = t  # and a local plan with it
        est = self.guard(est)
        self.theta_used = est.named.copy()
        # a global plan made for another body is replanned (next, in _world_changes)
        self.replan_for_mass = self.handoff.rejects(est, self.gplan.mass_kg)

    def _world_changes(self, t: float) -> None:
        """Global replan (with the estimate): new obstacle, robot off the plan, wrong mass."""
        c, s, n = self.c, self.scenario, self.mode.n_lin
        new_obstacles = []
        while self.obstacle_events and self.obstacle_events[0].time_s <= t + 1e-9:
            new_obstacles.append(self.obstacle_events.pop(0).obstacle)
        deviated = (
            t >= self.next_local - 1e-9
            and self.local.deviation_m(self.gplan, c.simulator.state) > s.run.replan_deviation_m
        )
        if not (new_obstacles or deviated or self.replan_for_mass):
            return
        self.replan_for_mass = False
        self.gplanner = self.gplanner.with_changes(
            extra_obstacles=tuple(new_obstacles),
            mass_kg=float(self.guard(c.estimator.estimate()).parameters.mass_kg),
        )
        self.counters.global_replans += 1
        x_now = c.simulator.state
        new_plan = self.gplanner.solve(
            x_now[:n],
            velocity_world(self.mode, x_now),
            s.goal,
            seed=self.seed + s.global_planner.seed + self.counters.global_replans,
        )
        if new_plan.solved:
            self.gplan = new_plan
            self.planned_end_s = t + new_plan.duration_s
            self.local.replace_global_planner(self.gplanner)
            self.trace.global_plans.append(self._positions3(new_plan.waypoints[:, :n]))
            self.next_local = t  # replan locally on the new global plan now
        else:
            self.counters.global_failures += 1
            self.counters.events.append((t, f"global replan failed: {new_plan.message}"))
            if new_obstacles:
                self.local.replace_global_planner(self.gplanner)  # respect the new world

    def _local_plan(self, t: float) -> None:
        c = self.c
        fail = self.inject is not None and self.inject("local", t)
        est = self.guard(c.estimator.estimate())  # the last plausible estimate
        result = self.local.plan(t, self.x_est, self.gplan, self.theta_used, est, fail=fail)
        self.counters.local_plan_ms.append(result.solve_ms)
        self.counters.local_fallbacks += int(result.fallback)
        if result.deadline_misses:
            self.counters.local_deadline_misses += result.deadline_misses
            self.counters.events.append(
                (t, f"local plan abandoned at its deadline ({result.status})")
            )
        self.plan_t0, self.plan_states, self.plan_inputs = t, result.states, result.inputs
        self.plan_coast_s = c.controller.n * c.controller.settings.dt_s * result.ends_moving
        self.trace.local_plans.append(self._positions3(result.states[:, : self.mode.n_lin]))
        self.trace.local_plan_t0_s.append(t)
        self.next_local = t + self.scenario.local_planner.replan_period_s

    def _phase(self, t: float, gamma: float) -> str:
        if self.hold_ref is not None:
            return "hold"
        if t < self.scenario.run.excitation.duration_s:
            return "excite"
        return "info" if gamma > 0 else "track"

    def _excite_first(self, x0: np.ndarray) -> None:
        """The identification manoeuvre as the first plan; the transfer starts at its end."""
        c, s = self.c, self.scenario
        states, inputs, duration_s = excitation_plan(
            s, c.dynamics, self.gplanner, x0, self.theta_used
        )
        self.plan_t0, self.plan_states, self.plan_inputs = 0.0, states, inputs
        self.trace.local_plans.append(self._positions3(states[:, : self.mode.n_lin]))
        self.trace.local_plan_t0_s.append(0.0)
        self.next_local = duration_s
        self.planned_end_s += duration_s

    def _check_staleness(self, t: float) -> None:
        """Enter the hold when localization is stale, leave it when it is back."""
        c, counters = self.c, self.counters
        stale_s = t - self.last_valid_s
        counters.max_stale_s = max(counters.max_stale_s, stale_s)
        if stale_s > self.scenario.run.stale_measurement_s:
            if self.hold_ref is None:
                counters.sensor_outages += 1
                counters.events.append((t, "hold: localization stale"))
                self.hold_ref = stopping_state(
                    self.mode, self.x_est, self.theta_used[0], self.scenario.limits
                )
            counters.hold_s += c.controller.settings.period_s
        elif self.hold_ref is not None:
            counters.events.append((t, "resume: localization back"))
            self.hold_ref = None
            self.next_local = t  # a fresh local plan from the measured state

    def _control(self, t: float, ctrl_dt: float) -> np.ndarray:
        c = self.c
        if self.hold_ref is not None:
            x_ref = np.tile(self.hold_ref, (c.controller.n + 1, 1))
            u_ref = np.zeros((c.controller.n, c.dynamics.nu))
        else:
            x_ref, u_ref = tracking_reference(
                c.dynamics,
                self.plan_states,
                self.plan_inputs,
                self.scenario.local_planner.dt_s,
                t - self.plan_t0,
                c.controller.n,
                c.controller.settings.dt_s,
                self.plan_coast_s,
            )
        theta = self.theta_used
        if self.inject is not None and self.inject("nmpc", t):
            theta = np.full_like(theta, np.nan)
        step = c.controller.step(self.x_est, x_ref, u_ref, theta)
        self.counters.nmpc_ms.append(step.solve_time_s * 1e3)
        self.counters.nmpc_fallbacks += int(bool(step.fallback))
        if step.status is ControlStatus.LATE:
            self.counters.nmpc_late += 1
            self.counters.events.append((t, f"NMPC step late ({step.solve_time_s * 1e3:.0f} ms)"))
        return np.asarray(step.u_body, dtype=float)

    def _simulate_and_estimate(self, t: float, u, u_prev, ctrl_dt: float) -> None:
        c, tr = self.c, self.trace
        ekf, truth = c.estimator, c.simulator
        ekf.predict_to(t, u_prev)  # the previous command acted up to now
        n_events = len(truth.events)
        fresh = False
        for m in truth.step(u, ctrl_dt):
            twist = m.twist_body if m.valid else None
            if (
                self.inject is not None
                and self.inject("measurement", m.time_s)
                and twist is not None
            ):
                twist = np.full_like(twist, np.nan)
            ekf.predict_to(m.time_s, u)
            report = ekf.update(twist)
            self.counters.rejected_measurements += int(report.status == "rejected")
            self.counters.skipped_measurements += int(report.status == "missing")
            if m.valid:
                self.x_meas = m.state
                self.last_valid_s, fresh = m.time_s, True
                tr.sensor_t_s.append(m.time_s)
                tr.sensor_twist.append(m.twist_body.copy())
                tr.sensor_u.append(u.copy())
        if fresh:
            self.x_est = np.asarray(self.x_meas, dtype=float)
        else:  # no localization this period: propagate with the model and the command
            self.x_est = c.dynamics.step_numeric(self.x_est, u, self.theta_used, ctrl_dt)
        if len(truth.events) > n_events:
            # a scripted grasp / release / swap: the robot knows, learning starts again
            ekf.reinflate(scale=1.0)
            self.theta_used = self.guard(ekf.estimate()).named.copy()
            self.counters.payload_changes += 1
            self.next_local = truth.time_s

    def _record(self, u: np.ndarray, est: Estimate, gamma: float) -> None:
        tr, truth, idx = self.trace, self.c.simulator, self.est_index
        tr.t_s.append(truth.time_s)
        tr.x_true.append(truth.state.copy())
        tr.x_meas.append(np.asarray(self.x_meas, dtype=float).copy())
        tr.u_cmd.append(u.copy())
        tr.theta_true.append(self.mode.named_vector(truth.parameters)[idx])
        tr.theta_est.append(est.named[idx])
        tr.theta_std.append(est.named_std[idx])
        tr.gamma.append(gamma)

    def _clearance(self) -> float:
        truth, gp = self.c.simulator, self.gplanner
        clearance = gp.bare.clearance(
            position3(self.mode, truth.state, gp.z_plane_m),
            rotation_world_body(self.mode, truth.state),
        ).distance_m
        self.trace.clearance_m.append(clearance)
        return clearance

    def _at_goal(self) -> bool:
        s, x = self.scenario, self.c.simulator.state
        n = self.mode.n_lin
        goal_p = np.asarray(s.goal.position_m[:n], dtype=float)
        return bool(
            np.linalg.norm(x[:n] - goal_p) <= s.goal.tolerance_m
            and np.linalg.norm(velocity_world(self.mode, x)) <= s.run.goal_speed_tolerance_mps
        )

    # ---- helpers ------------------------------------------------------------------------------
    def _positions3(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return p.copy() if p.shape[1] == 3 else np.column_stack([p, np.zeros(len(p))])

    def _outcome(self, status, t_goal, wall0: float, setup_s: float) -> LoopOutcome:
        c = self.c
        loop_s = time.perf_counter() - wall0 - setup_s
        eff = nees = float("nan")
        self.counters.implausible_estimates = self.guard.refused
        if status != "no_global_plan":
            eff = crlb_efficiency(c.estimator, c.simulator, self.trace, self.prior)
            nees = final_nees(c.estimator, c.simulator)
        return LoopOutcome(
            status,
            t_goal,
            self.trace,
            self.counters,
            time.perf_counter() - wall0,
            c.simulator.time_s,
            tuple(c.estimator.names),
            c.estimator.estimate(),
            self.gplan,
            c.robot,
            c.simulator,
            eff,
            nees,
            setup_s,
            loop_s,
        )


def run_loop(
    scenario: Scenario,
    seed: int = 0,
    nominal: bool = False,
    progress: Progress | None = None,
    inject: Inject | None = None,
) -> LoopOutcome:
    """Build the components of ``scenario`` and run RATTLE on them.

    Args:
        scenario: The scenario.
        seed: Seed of the simulator noise and of the global planner.
        nominal: ``True`` runs with gamma = 0 everywhere (the comparison baseline).
        progress: Called every control step with (time, planned end, phase, estimate).
        inject: Test hook making a layer fail (see :class:`RattleLoop`).

    Returns:
        The outcome; solver failures and bad measurements are counted, not raised.
    """
    wall0 = time.perf_counter()
    components = build_components(scenario, seed)
    return RattleLoop(components, seed, nominal, progress, inject).run(wall0)
