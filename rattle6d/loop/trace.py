"""What a run records: time series, counters, and the outcome before it is summarised."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rattle6d.estimation.ekf import Estimate
from rattle6d.model.robot import Robot
from rattle6d.planning.global_plan import GlobalPlan
from rattle6d.sim.truth import TruthSimulator


@dataclass
class LoopTrace:
    """Time series recorded at the controller rate, plus plans and the sensor stream."""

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
    local_deadline_misses: int = 0
    nmpc_fallbacks: int = 0
    nmpc_late: int = 0
    global_replans: int = 0
    global_failures: int = 0
    rejected_measurements: int = 0
    skipped_measurements: int = 0
    payload_changes: int = 0
    early_model_updates: int = 0
    implausible_estimates: int = 0
    sensor_outages: int = 0
    hold_s: float = 0.0
    max_stale_s: float = 0.0
    events: list[tuple[float, str]] = field(default_factory=list)


@dataclass
class LoopOutcome:
    """Everything a run produced, before it is summarised.

    Attributes:
        status: ``reached``, ``timeout``, ``collision`` or ``no_global_plan``.
        time_to_goal_s: Simulated time at which the goal was reached (or None).
        trace: Recorded time series.
        counters: Fallbacks, replans, rejections, timings.
        wall_time_s: Wall time of the whole run [s].
        sim_time_s: Simulated time at the end [s].
        param_names: Estimated parameters.
        estimate: Final estimate.
        global_plan: The global plan last followed.
        robot: The robot the run started with.
        truth: The truth simulator at the end.
        crlb_efficiency: tr(P) / tr(posterior CRLB) at the end (NaN if unavailable).
        nees: NEES of the final estimate (NaN if unavailable).
        setup_s: Wall time before the first control step [s].
        loop_s: Wall time of the closed loop [s].
    """

    status: str
    time_to_goal_s: float | None
    trace: LoopTrace
    counters: LoopCounters
    wall_time_s: float
    sim_time_s: float
    param_names: tuple[str, ...]
    estimate: Estimate
    global_plan: GlobalPlan
    robot: Robot
    truth: TruthSimulator
    crlb_efficiency: float
    nees: float = float("nan")
    setup_s: float = 0.0
    loop_s: float = 0.0
