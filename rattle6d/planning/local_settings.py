"""Settings of the information-aware local planner (frozen), and their scenario adapter."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from rattle6d.exceptions import ParameterError, PlanningError
from rattle6d.model.mode import mode_spec
from rattle6d.planning.information import check_criterion

SolverName = Literal["fatrop", "ipopt"]
#: Floors of the prior std used to normalise the information weights (named params).
DEFAULT_STD_FLOOR = {
    "m": 0.1,
    "cx": 0.005,
    "cy": 0.005,
    "cz": 0.005,
    "Ixx": 0.005,
    "Iyy": 0.005,
    "Izz": 0.005,
    "Ixy": 0.002,
    "Ixz": 0.002,
    "Iyz": 0.002,
}


@dataclass(frozen=True)
class LocalPlannerConfig:
    """Everything the local planner is built with (paper eq. (6); FACTS.md figures).

    Attributes:
        mode: ``"granite"`` (3-DOF) or ``"iss"`` (6-DOF).
        dt_s: Stage length [s] (authors: 0.3 s).
        horizon_steps: Number of stages N (authors: 40, i.e. 12 s).
        info_horizon_steps: Stages that collect information (``None``: N for the
            exact form, N / 2 for the projected one, measured faster and more
            informative on 6-DOF); the information states exist only on those stages.
        formulation: ``"exact"`` (full information accumulator as a stage state),
            ``"projected"`` (criterion on the reference posterior's weighted eigenbasis,
            one accumulator per direction, re-computed each replan; see
            :mod:`rattle6d.planning.local_model`), or ``"auto"`` (exact on 3-DOF,
            projected on 6-DOF).
        directions: Projected form: number of directions kept (``None``: 3, the
            measured compromise on 6-DOF; capped at the number of parameters).
        reference_passes: Projected form: solves per replan, each re-projecting at
            the previous pass's plan.
        sensitivity: Sensitivity step, ``"rk4"`` (exact) or ``"euler"`` (cheaper).
        criterion: ``"A"``, ``"D"`` or ``"E"`` (:mod:`rattle6d.planning.information`).
        relative_weights: Per-parameter weight of the criterion (estimator order),
            multiplied by ``1 / max(std_prior, std_floor)^2`` (``None``: ones).
        std_floor: Floor of the prior std in that normalisation (``None``: defaults
            for named parameters, 1e-3 otherwise).
        measurement_std: Twist measurement noise std, linear [m/s] and angular [rad/s].
        position_weight, attitude_weight, velocity_weight, angular_velocity_weight:
            Diagonal of Q (per component) on the error to the waypoint.
        force_weight, torque_weight: Diagonal of R [1/N^2], [1/(N m)^2].
        terminal_weight: Multiplier of Q at the last stage.
        force_max_N: Per-axis force bound [N] (2 or 3 values).
        torque_max_Nm: Per-axis torque bound [N m] (1 or 3 values).
        velocity_max_mps: Speed bound (norm) [m/s]; angular_rate_max_radps: likewise.
        terminal_position_tol_m, terminal_velocity_tol_mps, terminal_attitude_tol_rad,
        terminal_angular_rate_tol_radps: Terminal region half-widths (per axis).
        solver: ``"fatrop"`` or ``"ipopt"``.
        max_iter: Iteration cap of one solve; tol: solver tolerance.
        mu_init, bound_push: Interior-point start of cold solves.
        warm_mu_init, warm_bound_push: Same for warm starts (small values keep the
            iterate near the shifted plan). Measured on the 3-DOF problem: 0.1 / 1e-2
            cold and 1e-3 / 1e-4 warm gave the fewest iterations; a second solver is
            built for warm starts.
        warm_iteration_cap: Receding-horizon warm starts with gamma > 0 (a previous
            plan exists): iteration cap of a first, RTI-like solve. Its plan is kept
            when the inputs' re-simulated trajectory meets every constraint
            (violation <= the planner's feasibility tolerance), else the uncapped
            solve continues from it. ``None``: no cap.
        cold_capped_passes: Cold starts with the gamma = 0 presolve: instead of one
            full informative solve, up to this many capped solves in a row (each
            re-projecting the criterion at the previous one, each kept only when
            feasible as above; the last feasible one is the plan). ``None``: 7 on the
            projected form (6-DOF measured: cold 1.06 -> 0.69 s, tr(W CRLB) ratio to
            gamma = 0 0.063 -> 0.070), off on the exact one (3-DOF loses
            information); ``0``: one full solve.
        cold_start_gamma_zero: Cold start: solve with gamma = 0 first (tracking-only
            NLP) and start the informative solve from it (the information term is
            non-convex). ``None``: on for the projected form (6-DOF cold 3.2 -> 1.1 s),
            off for the exact one (3-DOF: no gain).
        cold_iteration_cap: Cold starts with gamma > 0 and no gamma = 0 presolve:
            iteration cap of a first, capped informative solve (own solver, started
            with ``cold_capped_mu_init``). Its plan is kept when the inputs'
            re-simulated trajectory meets every constraint, as for
            ``warm_iteration_cap``; else the full solve continues from it. ``None``:
            20 on the exact form (3-DOF measured: cold 110 -> ~55 ms, tr(W CRLB) ratio
            to gamma = 0 0.525 -> ~0.6; the last iterations of the full solve only
            polish the optimum), off on the projected one; ``0``: off. The
            information of the capped iterate is not monotone in the cap (3-DOF
            ratio: cap 14 -> 1.39, 18 -> 0.67, 20 -> 0.60, 22 -> 0.55, full 0.525):
            re-measure with ``tools/bench_local.py`` before changing it.
        cold_capped_mu_init: Initial barrier of that capped cold solve (measured on
            3-DOF: 0.01 gains more information in 20 iterations than 0.1).
        expand: Expand the NLP to SX before solving (faster evaluations).
    """

    mode: str = "granite"
    dt_s: float = 0.3
    horizon_steps: int = 40
    info_horizon_steps: int | None = None
    formulation: Literal["exact", "projected", "auto"] = "auto"
    directions: int | None = None
    reference_passes: int = 1
    sensitivity: Literal["rk4", "euler"] = "euler"
    criterion: str = "A"
    relative_weights: tuple[float, ...] | None = None
    std_floor: tuple[float, ...] | None = None
    measurement_std: tuple[float, float] = (0.002, 0.002)
    position_weight: float = 10.0
    attitude_weight: float = 1.0
    velocity_weight: float = 5.0
    angular_velocity_weight: float = 1.0
    force_weight: float = 1.0
    torque_weight: float = 1.0
    terminal_weight: float = 100.0
    force_max_N: tuple[float, ...] = (0.4, 0.4, 0.4)
    torque_max_Nm: tuple[float, ...] = (0.04, 0.04, 0.04)
    velocity_max_mps: float = 0.2
    angular_rate_max_radps: float = 0.1745
    terminal_position_tol_m: float = 0.05
    terminal_velocity_tol_mps: float = 0.02
    terminal_attitude_tol_rad: float = 0.1
    terminal_angular_rate_tol_radps: float = 0.02
    solver: SolverName = "fatrop"
    max_iter: int = 200
    tol: float = 1e-6
    mu_init: float = 0.1
    bound_push: float = 1e-2
    warm_mu_init: float = 1e-3
    warm_bound_push: float = 1e-4
    warm_iteration_cap: int | None = 4
    cold_capped_passes: int | None = None
    cold_start_gamma_zero: bool | None = None
    cold_iteration_cap: int | None = None
    cold_capped_mu_init: float = 0.01
    expand: bool = True

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "mode", mode_spec(self.mode))
        except ParameterError as err:
            raise PlanningError(str(err)) from None
        if not (self.dt_s > 0 and self.horizon_steps >= 2):
            raise PlanningError("local planner needs dt_s > 0 and horizon_steps >= 2")
        ni = self.info_horizon_steps
        if ni is not None and not 1 <= ni <= self.horizon_steps:
            raise PlanningError(f"info_horizon_steps must be in 1..{self.horizon_steps}; got {ni}")
        cap = self.warm_iteration_cap
        if cap is not None and not 1 <= cap <= self.max_iter:
            raise PlanningError(f"warm_iteration_cap must be in 1..{self.max_iter}; got {cap}")
        if self.cold_capped_passes is not None and self.cold_capped_passes < 0:
            raise PlanningError(f"cold_capped_passes must be >= 0; got {self.cold_capped_passes}")
        ccap = self.cold_iteration_cap
        if ccap is not None and not 0 <= ccap <= self.max_iter:
            raise PlanningError(f"cold_iteration_cap must be in 0..{self.max_iter}; got {ccap}")
        if not self.cold_capped_mu_init > 0:
            raise PlanningError(f"cold_capped_mu_init must be > 0; got {self.cold_capped_mu_init}")
        if self.formulation not in ("exact", "projected", "auto"):
            raise PlanningError(
                f"formulation {self.formulation!r}; allowed: exact, projected, auto"
            )
        if self.solver not in ("fatrop", "ipopt"):
            raise PlanningError(f"local planner solver {self.solver!r}; allowed: fatrop, ipopt")
        try:
            check_criterion(self.criterion)
        except ParameterError as err:
            raise PlanningError(str(err)) from None
        for name in (
            "velocity_max_mps",
            "angular_rate_max_radps",
            "terminal_position_tol_m",
            "terminal_velocity_tol_mps",
            "terminal_attitude_tol_rad",
            "terminal_angular_rate_tol_radps",
        ):
            if not getattr(self, name) > 0:
                raise PlanningError(f"{name} must be > 0; got {getattr(self, name)}")
        if any(not f > 0 for f in (*self.force_max_N, *self.torque_max_Nm)):
            raise PlanningError("force_max_N and torque_max_Nm must be > 0")

    @property
    def resolved_formulation(self) -> str:
        """``exact`` or ``projected`` (``auto`` resolved by mode)."""
        if self.formulation != "auto":
            return self.formulation
        return "exact" if self.mode.planar else "projected"

    def resolved_directions(self, n_parameters: int) -> int:
        """Directions of the projected form for ``n_parameters`` estimated parameters."""
        return min(3 if self.directions is None else int(self.directions), n_parameters)

    @property
    def info_steps(self) -> int:
        """Number of information stages."""
        if self.info_horizon_steps is not None:
            return self.info_horizon_steps
        if self.resolved_formulation == "projected":
            return max(1, self.horizon_steps // 2)
        return self.horizon_steps

    @property
    def presolve_gamma_zero(self) -> bool:
        """Whether a cold informative solve starts from a gamma = 0 solve."""
        if self.cold_start_gamma_zero is not None:
            return bool(self.cold_start_gamma_zero)
        return self.resolved_formulation == "projected"

    @property
    def resolved_cold_capped_passes(self) -> int:
        """Capped informative passes after the cold presolve (0: one full solve)."""
        if self.cold_capped_passes is not None:
            return int(self.cold_capped_passes)
        return 7 if self.resolved_formulation == "projected" else 0

    @property
    def resolved_cold_iteration_cap(self) -> int | None:
        """Iteration cap of the first cold informative solve (``None``: no capped solve)."""
        if self.cold_iteration_cap is not None:
            return int(self.cold_iteration_cap) or None
        return 20 if self.resolved_formulation == "exact" else None

    def force_bounds(self) -> np.ndarray:
        """Per-axis force bound as a vector of the mode's size (2 or 3)."""
        n = self.mode.n_lin
        return np.broadcast_to(np.asarray(self.force_max_N, float)[:n], (n,)).copy()

    def torque_bounds(self) -> np.ndarray:
        """Per-axis torque bound (1 value on granite: tau_z, else 3)."""
        t = np.asarray(self.torque_max_Nm, float)
        return t[-1:].copy() if self.mode.planar else np.broadcast_to(t, (3,)).copy()

    def default_std_floor(self, names: tuple[str, ...] | None) -> np.ndarray:
        """Std floor per estimated parameter (named defaults or 1e-3)."""
        if self.std_floor is not None:
            return np.asarray(self.std_floor, dtype=float)
        names = names or self.mode.parameter_names
        return np.array([DEFAULT_STD_FLOOR.get(n, 1e-3) for n in names])


def config_from_scenario(scenario: Any, **overrides: Any) -> LocalPlannerConfig:
    """Build the planner's config from a parsed ``rattle6d.scenario.Scenario``.

    Reads ``scenario.mode``, ``scenario.local_planner`` (dt, N, weights, criterion,
    per-parameter info weights by name) and ``scenario.limits`` (actuator and
    velocity limits). Keyword ``overrides`` replace any field afterwards.
    """
    lp, lim = scenario.local_planner, scenario.limits
    w = lp.weights
    names = scenario.mode.parameter_names
    rel = None
    if lp.info_weights:
        unknown = set(lp.info_weights) - set(names)
        if unknown:
            raise PlanningError(
                f"local_planner.info_weights has unknown parameters {sorted(unknown)}; "
                f"allowed: {', '.join(names)}"
            )
        rel = tuple(float(lp.info_weights.get(n, 0.0)) for n in names)
    fields: dict[str, Any] = {
        "mode": scenario.mode,
        "dt_s": lp.dt_s,
        "horizon_steps": lp.horizon_steps,
        "criterion": lp.info_criterion,
        "relative_weights": rel,
        "position_weight": w.position,
        "velocity_weight": w.velocity,
        "attitude_weight": w.attitude,
        "angular_velocity_weight": w.angular_velocity,
        "force_weight": w.force,
        "torque_weight": w.torque,
        "terminal_weight": w.terminal,
        "force_max_N": tuple(lim.force_body_N),
        "torque_max_Nm": tuple(lim.torque_body_Nm),
        "velocity_max_mps": lim.velocity_mps,
        "angular_rate_max_radps": lim.angular_rate_radps,
    }
    fields.update(overrides)
    return LocalPlannerConfig(**fields)
