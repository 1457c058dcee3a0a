r"""The RATTLE closed loop (paper Fig. "algo").

Global plan, info-aware local plans, NMPC tracking, truth simulation and
online parameter estimation.

Time line (all periods from the scenario): the NMPC runs every controller
period on the latest measurement and the estimate pushed at the last model
update; the truth simulator delivers measurements at the sensor rate, each fed
to the EKF with the command that was applied; a local plan is made every
replan period towards the global waypoint one local horizon ahead; the estimate
is pushed into planner and controller every model-update period, and into the
global planner on a replan (a scripted obstacle, or the plan becoming invalid).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rattle6d.control.rti import RtiController
from rattle6d.control.settings import nmpc_settings_from_scenario
from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import position3, rotation_world_body, velocity_world
from rattle6d.estimation.adapters import ekf_settings_from_scenario, prior_from_scenario
from rattle6d.estimation.ekf import Estimate, ParameterEkf
from rattle6d.loop.bridge import start_state
from rattle6d.loop.local_step import LocalStep
from rattle6d.loop.reference import tracking_reference
from rattle6d.model.robot import load_robot
from rattle6d.planning.global_planner import build_global_planner
from rattle6d.scenario import Scenario
from rattle6d.sim.adapters import simulator_settings_from_scenario
from rattle6d.sim.truth import TruthSimulator

Progress = Callable[[float, str, Estimate], None]

#: Distance from the global plan beyond which it counts as invalid and is replanned [m].
REPLAN_DEVIATION_M = 0.3


@dataclass
class LoopTrace:
    """Time series recorded at the controller rate, plus plans."""

    t_s: list[float] = field(default_factory=list)
    x_true: list[np.ndarray] = field(default_factory=list)
    x_meas: list[np.ndarray] = field(default_factory=list)
    u_cmd: list[np.ndarray] = field(default_factory=list)
    theta_true: list[np.ndarray] = field(default_factory=list)
    theta_est: list[np.ndarray] = field(default_factory=list)
    theta_std: list[np.ndarray] = field(default_factory=list)
    gamma: list[float] = field(default_factory=list)
    clearance_m: list[float] = field(default_factory=list)
    local_plans: list[np.ndarray] = field(default_factory=list)
    local_plan_t0_s: list[float] = field(default_factory=list)
    global_plans: list[np.ndarray] = field(default_factory=list)
    sensor_t_s: list[float] = field(default_factory=list)
    sensor_twist: list[np.ndarray] = field(default_factory=list)
    sensor_u: list[np.ndarray] = field(default_factory=list)


@dataclass
class LoopCounters:
    """What the loop had to fall back on, and how long each layer took."""

    local_plan_ms: list[float] = field(default_factory=list)
    nmpc_ms: list[float] = field(default_factory=list)
    local_fallbacks: int = 0
    nmpc_fallbacks: int = 0
    global_replans: int = 0
    global_failures: int = 0
    rejected_measurements: int = 0
    skipped_measurements: int = 0
    payload_changes: int = 0


@dataclass
class LoopOutcome:
    """Everything a run produced, before it is summarised."""

    status: str
    time_to_goal_s: float | None
    trace: LoopTrace
    counters: LoopCounters
    wall_time_s: float
    sim_time_s: float
    param_names: tuple[str, ...]
    estimate: Estimate
    global_plan: object
    robot: object
    truth_final: object
    crlb_efficiency: float
    nees: float = float("nan")
    setup_s: float = 0.0
    loop_s: float = 0.0


def run_loop(
    scenario: Scenario,
    seed: int = 0,
    nominal: bool = False,
    progress: Progress | None = None,
    inject: Callable[[str, float], bool] | None = None,
) -> LoopOutcome:
    """Run RATTLE on a scenario (see the module docstring for the time line).

    Args:
        scenario: The scenario.
        seed: Seed of the simulator noise and of the global planner.
        nominal: ``True`` runs with gamma = 0 everywhere (the comparison baseline).
        progress: Called every controller step with (time, phase, estimate).
        inject: Test hook: ``inject(what, t)`` returning True makes the named
            layer fail at that step (``"local"``, ``"nmpc"``, ``"measurement"``).

    Returns:
        The outcome; solver failures and bad measurements are counted, not raised.
    """
    wall0 = time.perf_counter()
    mode = scenario.mode
    robot = load_robot(scenario.robot)
    sim_settings = simulator_settings_from_scenario(
        scenario.simulator, scenario.limits, scenario.robot
    )
    truth = TruthSimulator(robot, sim_settings, seed=seed)
    x0 = start_state(scenario)
    truth.reset(x0)
    # what the robot knows of itself before the grasp fills what the guess leaves out
    prior = prior_from_scenario(scenario.estimator, robot.robot_parameters)
    ekf = ParameterEkf(
        mode, prior, ekf_settings_from_scenario(scenario.estimator, sim_settings, mode)
    )
    names = tuple(ekf.names)
    est_index = mode.parameter_indices(names)

    dynamics = FreeFlyerDynamics(mode, "named")
    gplanner = build_global_planner(scenario, robot.collision_parts, mass_kg=prior.mass_kg)
    dim = gplanner.dim
    gplan = gplanner.solve(
        x0[:dim], velocity_world(mode, x0), scenario.goal, seed=seed + scenario.planner.seed
    )
    counters = LoopCounters()
    trace = LoopTrace()
    if not gplan.solved:
        return _early_outcome(
            "no_global_plan", trace, counters, wall0, names, ekf, gplan, robot, truth
        )
    trace.global_plans.append(_positions3(gplan.waypoints[:, :dim], dim))
    local = LocalStep(scenario, dynamics, robot, nominal=nominal, global_planner=gplanner, ekf=ekf)
    controller = RtiController(
        dynamics, nmpc_settings_from_scenario(scenario.controller, scenario.limits)
    )
    ctrl_dt = 1.0 / scenario.controller.rate_hz
    lp = scenario.local_planner
    run = scenario.run
    theta_used = ekf.estimate().named.copy()
    next_model_update = run.model_update_period_s
    next_local = 0.0
    obstacle_events = sorted(run.obstacle_events, key=lambda e: e.time_s)
    goal_p = np.asarray(scenario.goal.position_m[:dim], dtype=float)
    status, t_goal = "timeout", None
    x_meas = truth.measure().state
    plan_t0, plan_states, plan_inputs = 0.0, None, None
    k = 0
    u = u_prev = np.zeros(dynamics.nu)
    setup_s = time.perf_counter() - wall0  # models, solvers and the first global plan
    while truth.time_s < run.time_limit_s - 1e-9:
        t = truth.time_s
        # -- world changes or an invalid plan: global replan with the latest estimate ----
        new_obstacles = []
        while obstacle_events and obstacle_events[0].time_s <= t + 1e-9:
            new_obstacles.append(obstacle_events.pop(0).obstacle)
        deviated = (
            t >= next_local - 1e-9 and local.deviation_m(gplan, truth.state) > REPLAN_DEVIATION_M
        )
        if new_obstacles or deviated:
            gplanner = gplanner.with_changes(
                extra_obstacles=tuple(new_obstacles),
                mass_kg=float(ekf.estimate().parameters.mass_kg),
            )
            counters.global_replans += 1
            x_now = truth.state
            new_plan = gplanner.solve(
                x_now[:dim],
                velocity_world(mode, x_now),
                scenario.goal,
                seed=seed + scenario.planner.seed + counters.global_replans,
            )
            if new_plan.solved:
                gplan = new_plan
                local.replace_global_planner(gplanner)
                trace.global_plans.append(_positions3(gplan.waypoints[:, :dim], dim))
                next_local = t  # replan locally on the new global plan now
            else:
                counters.global_failures += 1
                if new_obstacles:
                    local.replace_global_planner(gplanner)  # at least respect the new world
        # -- model update --------------------------------------------------------------
        if t >= next_model_update - 1e-9:
            theta_used = ekf.estimate().named.copy()
            next_model_update += run.model_update_period_s
        # -- local info-aware plan -------------------------------------------------------
        if t >= next_local - 1e-9:
            fail = inject is not None and inject("local", t)
            est = ekf.estimate()
            result = local.plan(
                t, _safe_state(mode, x_meas, truth.state), gplan, theta_used, est, fail=fail
            )
            counters.local_plan_ms.append(result.solve_ms)
            counters.local_fallbacks += int(result.fallback)
            plan_t0, plan_states, plan_inputs = t, result.states, result.inputs
            trace.local_plans.append(_positions3(result.states[:, :dim], dim))
            trace.local_plan_t0_s.append(t)
            next_local = t + lp.replan_period_s
        # -- NMPC ------------------------------------------------------------------------
        x_ref, u_ref = tracking_reference(
            dynamics, plan_states, plan_inputs, lp.dt_s, t - plan_t0, controller.n, ctrl_dt
        )
        x_ctrl = _safe_state(mode, x_meas, truth.state)
        if inject is not None and inject("nmpc", t):
            step = controller.step(x_ctrl, x_ref, u_ref, np.full_like(theta_used, np.nan))
        else:
            step = controller.step(x_ctrl, x_ref, u_ref, theta_used)
        u = np.asarray(step.u_body, dtype=float)
        counters.nmpc_ms.append(step.solve_time_s * 1e3)
        counters.nmpc_fallbacks += int(bool(step.fallback))
        # -- truth simulation and estimation ---------------------------------------------
        ekf.predict_to(t, u_prev)  # the previous command acted up to now
        n_events = len(truth.events)
        for m in truth.step(u, ctrl_dt):
            twist = m.twist_body if m.valid else None
            if inject is not None and inject("measurement", m.time_s) and twist is not None:
                twist = np.full_like(twist, np.nan)
            ekf.predict_to(m.time_s, u)
            report = ekf.update(twist)
            counters.rejected_measurements += int(report.status == "rejected")
            counters.skipped_measurements += int(report.status == "missing")
            if m.valid:
                x_meas = m.state
                trace.sensor_t_s.append(m.time_s)
                trace.sensor_twist.append(m.twist_body.copy())
                trace.sensor_u.append(u.copy())
        if len(truth.events) > n_events:
            # a scripted grasp / release / swap: the robot knows, learning starts again
            ekf.reinflate(scale=1.0)
            theta_used = ekf.estimate().named.copy()
            counters.payload_changes += 1
            next_local = truth.time_s
        u_prev = u
        k += 1
        est = ekf.estimate()
        gamma = local.gamma_at(t, est)
        _record(trace, truth, x_meas, u, est, est_index, gamma)
        if k % max(1, round(0.5 / ctrl_dt)) == 0 or k == 1:
            clearance = gplanner.bare.clearance(
                position3(mode, truth.state, gplanner.z_plane_m),
                rotation_world_body(mode, truth.state),
            ).distance_m
            trace.clearance_m.append(clearance)
            if clearance < 0:
                status = "collision"
                break
        x_true = truth.state
        if (
            np.linalg.norm(x_true[:dim] - goal_p) <= scenario.goal.tolerance_m
            and np.linalg.norm(velocity_world(mode, x_true)) <= 0.02
        ):
            status, t_goal = "reached", truth.time_s
            break
        if progress is not None:
            progress(truth.time_s, "info" if gamma > 0 else "track", est)
    loop_s = time.perf_counter() - wall0 - setup_s
    est = ekf.estimate()
    eff = _crlb_efficiency(ekf, prior, truth, trace)
    try:
        nees = float(ekf.nees(truth.parameters))
    except Exception:
        nees = float("nan")
    return LoopOutcome(
        status,
        t_goal,
        trace,
        counters,
        time.perf_counter() - wall0,
        truth.time_s,
        names,
        est,
        gplan,
        robot,
        truth,
        eff,
        nees,
        setup_s,
        loop_s,
    )


def _crlb_efficiency(ekf: ParameterEkf, prior, truth: TruthSimulator, trace: LoopTrace) -> float:
    """tr(P_final) / tr(posterior CRLB) along the executed trajectory (nan if unavailable).

    The bound runs the filter's Riccati recursion on the measured twists and the
    commands (Tichavsky's posterior CRLB, :func:`rattle6d.estimation.crlb.posterior_crlb`),
    so 1 means the filter extracts all the information its noise model allows.
    """
    from rattle6d.estimation.crlb import efficiency, posterior_crlb

    if len(trace.sensor_t_s) < 2 or truth.events:
        return float("nan")  # no data, or the truth changed: no single bound applies
    try:
        t = np.asarray(trace.sensor_t_s)
        bound = posterior_crlb(
            ekf.mode,
            prior,
            ekf.settings,
            np.asarray(trace.sensor_twist),
            np.asarray(trace.sensor_u)[1:],
            np.diff(t),
            truth.parameters,
        )
        return efficiency(ekf.estimate().covariance, bound, tuple(ekf.names)).total
    except Exception:
        return float("nan")


def _early_outcome(status, trace, counters, wall0, names, ekf, gplan, robot, truth):
    return LoopOutcome(
        status,
        None,
        trace,
        counters,
        time.perf_counter() - wall0,
        0.0,
        names,
        ekf.estimate(),
        gplan,
        robot,
        truth,
        float("nan"),
    )


def _record(trace: LoopTrace, truth, x_meas, u, est: Estimate, idx, gamma) -> None:
    trace.t_s.append(truth.time_s)
    trace.x_true.append(truth.state.copy())
    trace.x_meas.append(np.asarray(x_meas, dtype=float).copy())
    trace.u_cmd.append(u.copy())
    truth_named = truth.mode.named_vector(truth.parameters)
    trace.theta_true.append(truth_named[idx])
    trace.theta_est.append(est.named[idx])
    trace.theta_std.append(est.named_std[idx])
    trace.gamma.append(gamma)


def _safe_state(mode, x_meas: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """The measurement, or (before the first valid one) the known start state."""
    x = np.asarray(x_meas, dtype=float)
    return x if np.all(np.isfinite(x)) else np.asarray(fallback, dtype=float)


def _positions3(p: np.ndarray, dim: int) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    if dim == 3:
        return p.copy()
    return np.column_stack([p[:, 0], p[:, 1], np.zeros(len(p))])
