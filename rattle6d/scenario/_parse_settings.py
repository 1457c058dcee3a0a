"""Parsing of the settings sections (limits, planner, estimator, sim, ...) of a scenario."""

from __future__ import annotations

import math
from collections.abc import Callable

from rattle6d.scenario._table import Table, check_number
from rattle6d.scenario.settings import (
    DEFAULT_ESTIMATED,
    FLIGHT_MODES,
    PARAMETER_NAMES,
    ControllerSettings,
    EstimatorSettings,
    GammaSchedule,
    Limits,
    LocalPlannerSettings,
    ObstacleEvent,
    PayloadEvent,
    PlannerSettings,
    RunSettings,
    SimulatorSettings,
    TrackingWeights,
)

#: Authors' initial guess (albee/rattle-iros-2022, 3-DOF theta0) and defaults for the rest.
DEFAULT_GUESS = {
    "m": 10.0,
    "cx": 0.001,
    "cy": 0.001,
    "cz": 0.001,
    "Ixx": 0.1,
    "Iyy": 0.1,
    "Izz": 0.1,
    "Ixy": 0.0,
    "Ixz": 0.0,
    "Iyz": 0.0,
}
#: Prior std: m and Izz from the authors' P0 (20, 0.005 variances); CoM 5 cm; products 0.01.
DEFAULT_PRIOR_STD = {
    "m": math.sqrt(20.0),
    "cx": 0.05,
    "cy": 0.05,
    "cz": 0.05,
    "Ixx": math.sqrt(0.005),
    "Iyy": math.sqrt(0.005),
    "Izz": math.sqrt(0.005),
    "Ixy": 0.01,
    "Ixz": 0.01,
    "Iyz": 0.01,
}
#: Random walk std per update (authors: Q = 1e-8 I).
DEFAULT_PROCESS_STD = 1e-4
#: Authors' info weights.
DEFAULT_INFO_WEIGHTS = {
    "granite": {"m": 30.0, "Izz": 10.0, "cx": 3.0, "cy": 3.0},
    "iss": {"m": 50.0, "Ixx": 20.0, "Iyy": 20.0, "Izz": 20.0},
}
_GAMMA_PARAMS = {
    "constant": (),
    "step": ("levels",),
    "exponential": ("time_constant_fraction", "cutoff"),
    "covariance": ("rate", "off_ratio"),
}


def limits(t: Table) -> Limits:
    """``[limits]``: ``flight_mode`` sets the defaults of the motion limits."""
    mode = t.string("flight_mode", "nominal", choices=tuple(FLIGHT_MODES))
    fm = FLIGHT_MODES[mode]
    d = Limits()
    out = Limits(
        flight_mode=mode,
        velocity_mps=t.number("velocity_mps", fm.velocity_mps, gt=0.0),
        accel_mps2=t.number("accel_mps2", fm.accel_mps2, gt=0.0),
        angular_rate_radps=t.number("angular_rate_radps", fm.angular_rate_radps, gt=0.0),
        angular_accel_radps2=t.number("angular_accel_radps2", fm.angular_accel_radps2, gt=0.0),
        force_body_N=t.vector("force_body_N", list(d.force_body_N), gt=0.0),  # type: ignore[arg-type]
        torque_body_Nm=t.vector("torque_body_Nm", list(d.torque_body_Nm), gt=0.0),  # type: ignore[arg-type]
    )
    t.finish()
    return out


def planner(t: Table, mode: str) -> PlannerSettings:
    """``[planner]``: global planner."""
    d = PlannerSettings()
    dur = t.vector("control_duration_s", list(d.control_duration_s), lengths=(2,), gt=0.0)
    if dur[1] < dur[0]:
        raise t.error("control_duration_s", "must be [min, max] with min <= max", list(dur))
    lengths = (2, 3) if mode == "granite" else (3,)
    lo = t.vector("bounds_min_m", lengths=lengths) if t.has("bounds_min_m") else None
    hi = t.vector("bounds_max_m", lengths=lengths) if t.has("bounds_max_m") else None
    if (lo is None) != (hi is None):
        raise t.error("bounds_min_m", "and bounds_max_m must be given together")
    if lo is not None and hi is not None:
        if len(lo) != len(hi) or not all(b > a for a, b in zip(lo, hi, strict=False)):
            raise t.error("bounds_max_m", "must be above bounds_min_m on every axis", list(hi))
        if mode == "granite":
            lo = (lo[0], lo[1], 0.0)
            hi = (hi[0], hi[1], 0.0)
    out = PlannerSettings(
        planner=t.string("planner", d.planner, choices=("rrt", "kpiece", "est")),  # type: ignore[arg-type]
        time_limit_s=t.number("time_limit_s", d.time_limit_s, gt=0.0),
        waypoint_period_s=t.number("waypoint_period_s", d.waypoint_period_s, gt=0.0),
        seed=t.integer("seed", d.seed, ge=1),
        control_duration_s=dur,  # type: ignore[arg-type]
        edge_resolution_m=t.number("edge_resolution_m", d.edge_resolution_m, gt=0.0, le=0.5),
        inflation_margin_m=t.number("inflation_margin_m", d.inflation_margin_m, ge=0.0),
        force_fraction=t.number("force_fraction", d.force_fraction, gt=0.0, le=1.0),
        attitude_policy=t.string(
            "attitude_policy",
            d.attitude_policy,  # type: ignore[arg-type]
            choices=("fixed", "any"),
        ),
        goal_velocity_tolerance_mps=t.number(
            "goal_velocity_tolerance_mps", d.goal_velocity_tolerance_mps, gt=0.0
        ),
        velocity_weight_s=t.number("velocity_weight_s", d.velocity_weight_s, gt=0.0),
        bounds_min_m=lo,  # type: ignore[arg-type]
        bounds_max_m=hi,  # type: ignore[arg-type]
    )
    t.finish()
    return out


def _named(
    t: Table, key: str, allowed: tuple[str, ...], defaults: dict[str, float], *, positive: bool
) -> dict[str, float]:
    raw = t.raw(key, {})
    if not isinstance(raw, dict):
        raise t.error(key, f"must be a table of parameter = value ({', '.join(allowed)})", raw)
    out = dict(defaults)
    for name, value in raw.items():
        if name not in allowed:
            raise t.error(
                f"{key}.{name}", f"is not a parameter here (allowed: {', '.join(allowed)})"
            )
        out[name] = check_number(
            value,
            lambda what, n=name, v=value: t.error(f"{key}.{n}", what, v),
            gt=0.0 if positive else None,
        )
    return out


def estimator(t: Table, mode: str) -> EstimatorSettings:
    """``[estimator]``: estimated parameters, initial guess, prior, noise, gate."""
    params = t.raw("parameters", list(DEFAULT_ESTIMATED[mode]))
    if (
        not isinstance(params, list)
        or not params
        or not all(p in PARAMETER_NAMES for p in params)
        or len(set(params)) != len(params)
    ):
        raise t.error(
            "parameters",
            f"must be a list of distinct names among {', '.join(PARAMETER_NAMES)}",
            params,
        )
    params = tuple(params)
    guess = _named(
        t, "initial_guess", PARAMETER_NAMES, {p: DEFAULT_GUESS[p] for p in params}, positive=False
    )
    for p in ("m", "Ixx", "Iyy", "Izz"):
        if p in guess and guess[p] <= 0.0:
            raise t.error(f"initial_guess.{p}", "must be > 0", guess[p])
    out = EstimatorSettings(
        parameters=params,
        initial_guess=guess,
        prior_std=_named(
            t, "prior_std", params, {p: DEFAULT_PRIOR_STD[p] for p in params}, positive=True
        ),
        process_noise_std=_named(
            t,
            "process_noise_std",
            params,
            dict.fromkeys(params, DEFAULT_PROCESS_STD),
            positive=True,
        ),
        chi2_gate=t.number("chi2_gate", EstimatorSettings().chi2_gate, gt=0.0),
        batch_size=t.integer("batch_size", EstimatorSettings().batch_size, ge=1),
    )
    t.finish()
    return out


def _weights(t: Table) -> TrackingWeights:
    d = TrackingWeights()
    out = TrackingWeights(**{f: t.number(f, getattr(d, f), ge=0.0) for f in d.__dataclass_fields__})
    t.finish()
    return out


def _gamma(t: Table) -> GammaSchedule:
    d = GammaSchedule()
    kind = t.string("kind", d.kind, choices=tuple(_GAMMA_PARAMS))
    p = t.table("params")
    allowed = _GAMMA_PARAMS[kind]
    for key in p.data:
        if key not in allowed:
            raise p.error(
                key,
                f"is not a parameter of a {kind!r} schedule (allowed: "
                f"{', '.join(allowed) or 'none'})",
            )
    levels = p.vector("levels", list(d.levels), lengths=range(1, 65), ge=0.0)
    out = GammaSchedule(
        kind=kind,  # type: ignore[arg-type]
        gamma0=t.number("gamma0", d.gamma0, ge=0.0),
        levels=levels,
        time_constant_fraction=p.number("time_constant_fraction", d.time_constant_fraction, gt=0.0),
        cutoff=p.number("cutoff", d.cutoff, ge=0.0, lt=1.0),
        rate=p.number("rate", d.rate, gt=0.0),
        off_ratio=p.number("off_ratio", d.off_ratio, ge=1.0),
    )
    p.finish()
    t.finish()
    return out


def local_planner(t: Table, mode: str, est: EstimatorSettings) -> LocalPlannerSettings:
    """``[local_planner]``: info-aware OCP settings."""
    d = LocalPlannerSettings()
    defaults = {k: v for k, v in DEFAULT_INFO_WEIGHTS[mode].items() if k in est.parameters}
    out = LocalPlannerSettings(
        dt_s=t.number("dt_s", d.dt_s, gt=0.0),
        horizon_steps=t.integer("horizon_steps", d.horizon_steps, ge=1),
        replan_period_s=t.number("replan_period_s", d.replan_period_s, gt=0.0),
        weights=_weights(t.table("weights")),
        gamma=_gamma(t.table("gamma")),
        info_criterion=t.string("info_criterion", d.info_criterion, choices=("A", "D", "E")),  # type: ignore[arg-type]
        info_weights=_named(t, "info_weights", est.parameters, defaults, positive=False),
    )
    for k, v in out.info_weights.items():
        if v < 0.0:
            raise t.error(f"info_weights.{k}", "must be >= 0", v)
    t.finish()
    return out


def controller(t: Table) -> ControllerSettings:
    """``[controller]``: tracking NMPC settings."""
    d = ControllerSettings()
    out = ControllerSettings(
        rate_hz=t.number("rate_hz", d.rate_hz, gt=0.0),
        horizon_steps=t.integer("horizon_steps", d.horizon_steps, ge=1),
        dt_s=t.number("dt_s", d.dt_s, gt=0.0),
        weights=_weights(t.table("weights")),
    )
    t.finish()
    return out


def simulator(t: Table, resolve: Callable[[Table, str], object]) -> SimulatorSettings:
    """``[simulator]``: truth simulator settings."""
    d = SimulatorSettings()
    kw: dict[str, object] = {}
    kw["rate_hz"] = t.number("rate_hz", d.rate_hz, ge=250.0)
    kw["sensor_rate_hz"] = t.number("sensor_rate_hz", d.sensor_rate_hz, gt=0.0, le=kw["rate_hz"])  # type: ignore[arg-type]
    for f in (
        "position_noise_std_m",
        "attitude_noise_std_rad",
        "velocity_noise_std_mps",
        "angular_rate_noise_std_radps",
        "accel_noise_std_mps2",
        "actuator_time_constant_s",
        "force_noise_std_N",
        "torque_noise_std_Nm",
        "friction_force_N",
        "drag_coefficient_Nspm",
        "disturbance_force_std_N",
        "disturbance_torque_std_Nm",
    ):
        kw[f] = t.number(f, getattr(d, f), ge=0.0)
    kw["dropout_probability"] = t.number(
        "dropout_probability", d.dropout_probability, ge=0.0, lt=1.0
    )
    kw["seed"] = t.integer("seed", d.seed, ge=0)
    events = []
    for e in t.tables("payload_events"):
        time_s = e.number("time_s", ge=0.0)
        name = e.string("payload")
        if name:
            resolve(e, "payload")
        events.append(PayloadEvent(time_s, name))
        e.finish()
    kw["payload_events"] = tuple(sorted(events, key=lambda ev: ev.time_s))
    out = SimulatorSettings(**kw)  # type: ignore[arg-type]
    t.finish()
    return out


def run(t: Table, obstacle: Callable[[Table], object]) -> RunSettings:
    """``[run]``: loop settings and scripted obstacles."""
    d = RunSettings()
    events = []
    for e in t.tables("obstacle_events"):
        events.append(
            ObstacleEvent(e.number("time_s", ge=0.0), obstacle(e.table("obstacle", required=True)))
        )  # type: ignore[arg-type]
        e.finish()
    out = RunSettings(
        time_limit_s=t.number("time_limit_s", d.time_limit_s, gt=0.0),
        model_update_period_s=t.number("model_update_period_s", d.model_update_period_s, gt=0.0),
        obstacle_events=tuple(sorted(events, key=lambda ev: ev.time_s)),
    )
    t.finish()
    return out
