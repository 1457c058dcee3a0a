"""Settings of the information-aware local planner (scenario section ``[local_planner]``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rattle6d.dynamics.tracking_weights import TrackingWeights, authors_weights
from rattle6d.exceptions import SettingsError
from rattle6d.model.mode import NAMES_6DOF, ModeSpec
from rattle6d.planning.gamma import GammaSettings
from rattle6d.settings import Settings, setting

SolverName = Literal["fatrop", "ipopt"]

#: Floors of the prior std used to normalise the information weights (named parameters).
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
class LocalPlannerSettings(Settings):
    """Everything the local planner is built with (paper eq. (6)).

    Attributes:
        dt_s: Stage length [s] (authors: 0.3 s).
        horizon_steps: Number of stages N (authors: 40, i.e. 12 s).
        replan_period_s: Time between two local plans in the loop [s] (paper: 12 s).
        weights: Tracking weights on the error to the waypoint (Q, R, terminal).
        gamma: Schedule of the information weight.
        criterion: ``A`` (trace), ``D`` (log det) or ``E`` (max eigenvalue) of the
            weighted CRLB.
        info_weights: Relative weight per named parameter in the information term,
            multiplied by ``1 / max(std_prior, std_floor)^2``; parameters not named
            weigh 0. None: the RATTLE authors' weights (table: m 30, Izz 10, cx 3,
            cy 3; ISS: m 50, Ixx 20, Iyy 20, Izz 20).
        std_floor: Floor of the prior std in that normalisation, per named parameter.
        formulation: ``exact`` (full information accumulator as a stage state),
            ``projected`` (criterion on the reference posterior's weighted eigenbasis,
            one accumulator per direction, re-computed each replan) or ``auto``
            (exact in 3-DOF, projected in 6-DOF).
        info_horizon_steps: Stages that collect information (none: N for the exact
            form, N / 2 for the projected one, measured faster and more informative
            in 6-DOF).
        directions: Projected form: number of directions kept (none: 3, the measured
            compromise in 6-DOF; capped at the number of parameters).
        reference_passes: Projected form: solves per replan, each re-projecting at
            the previous pass's plan.
        sensitivity: Sensitivity step, ``rk4`` (exact) or ``euler`` (cheaper).
        terminal_position_tol_m: Terminal region half-width, position [m].
        terminal_velocity_tol_mps: Terminal region half-width, velocity [m/s].
        terminal_attitude_tol_rad: Terminal region, attitude error [rad].
        terminal_angular_rate_tol_radps: Terminal region half-width, rate [rad/s].
        solver: ``fatrop`` or ``ipopt``.
        max_iter: Iteration cap of one solve.
        info_max_iter: Iteration cap of an informative solve (gamma > 0); one that
            does not converge within it gives way to the gamma = 0 plan. None: 100
            on the projected form (6-DOF: converged informative solves took 16-83
            iterations on the shipped scenarios and two random routes, 165 in one of
            16; failing ones ran to the 200 cap at 4-12 ms each), the plain
            ``max_iter`` on the exact one (3-DOF solves converge in up to ~200).
        tol: Solver tolerance.
        mu_init: Initial barrier of cold solves.
        bound_push: Interior-point bound push of cold solves.
        warm_mu_init: Initial barrier of warm starts (small values keep the iterate
            near the shifted plan; measured on 3-DOF: 0.1 / 1e-2 cold and 1e-3 / 1e-4
            warm gave the fewest iterations).
        warm_bound_push: Bound push of warm starts.
        warm_iteration_cap: Warm starts with gamma > 0: iteration cap of a first,
            RTI-like solve, kept when the inputs' re-simulated trajectory meets every
            constraint, else the uncapped solve continues from it. None: no cap (the
            loop makes one plan per replan period and runs converged solves; capped
            ones gave about 15 % less information).
        cold_capped_passes: Cold starts with the gamma = 0 presolve and a warm cap:
            up to this many capped solves in a row instead of one full solve (none:
            7 on the projected form, 0 on the exact one).
        cold_start_gamma_zero: Cold start: solve with gamma = 0 first and start the
            informative solve from it (none: on for the projected form, off for the
            exact one, as measured).
        cold_iteration_cap: Cold starts with gamma > 0 and no presolve: iteration cap
            of a first capped solve (0: off). The information of the capped iterate
            is not monotone in the cap (3-DOF ratio to gamma = 0: cap 14 -> 1.39,
            18 -> 0.67, 20 -> 0.60, full 0.525): re-measure with
            ``tools/bench_local.py`` before setting it.
        cold_capped_mu_init: Initial barrier of that capped cold solve.
        expand: Expand the NLP to SX before solving (faster evaluations).
        compile: Generate C for the NLP stage by stage, compile it with gcc once per
            machine and load fatrop's solvers from it (:mod:`rattle6d.solver_store`:
            setup ~0.1 s instead of seconds, solves ~3x faster); without gcc or a
            writable cache, or with ipopt, the NLP is built in memory (same problem,
            CasADi's virtual machine; solutions agree to rounding).
        time_budget_fraction: Wall-time budget of one replan, as a fraction of
            ``replan_period_s``: every solve runs where it can be abandoned
            (:mod:`rattle6d.deadline`) and a replan out of time returns its fallback.
            A safety net for a solver that hangs (fatrop has no time limit of its
            own); normal solves stay far below it, so it never changes a result on a
            merely slow machine.
    """

    dt_s: float = setting(0.3, gt=0.0, le=60.0)
    horizon_steps: int = setting(40, ge=2, le=500)
    replan_period_s: float = setting(12.0, gt=0.0, le=3600.0)
    weights: TrackingWeights = setting(factory=authors_weights)
    gamma: GammaSettings = setting(factory=GammaSettings)
    criterion: Literal["A", "D", "E"] = setting("A", choices=("A", "D", "E"))
    info_weights: dict[str, float] | None = setting(None, keys=NAMES_6DOF, ge=0.0, nullable=True)
    std_floor: dict[str, float] = setting(
        factory=lambda: dict(DEFAULT_STD_FLOOR), keys=NAMES_6DOF, gt=0.0
    )
    formulation: Literal["exact", "projected", "auto"] = setting(
        "auto", choices=("exact", "projected", "auto")
    )
    info_horizon_steps: int | None = setting(None, ge=1, le=500, nullable=True)
    directions: int | None = setting(None, ge=1, le=10, nullable=True)
    reference_passes: int = setting(1, ge=1, le=20)
    sensitivity: Literal["rk4", "euler"] = setting("euler", choices=("rk4", "euler"))
    terminal_position_tol_m: float = setting(0.05, gt=0.0)
    terminal_velocity_tol_mps: float = setting(0.02, gt=0.0)
    terminal_attitude_tol_rad: float = setting(0.1, gt=0.0, le=np.pi)
    terminal_angular_rate_tol_radps: float = setting(0.02, gt=0.0)
    solver: SolverName = setting("fatrop", choices=("fatrop", "ipopt"))
    max_iter: int = setting(200, ge=1, le=100000)
    info_max_iter: int | None = setting(None, ge=1, nullable=True)
    tol: float = setting(1e-6, gt=0.0, le=1.0)
    mu_init: float = setting(0.1, gt=0.0)
    bound_push: float = setting(1e-2, gt=0.0, lt=0.5)
    warm_mu_init: float = setting(1e-3, gt=0.0)
    warm_bound_push: float = setting(1e-4, gt=0.0, lt=0.5)
    warm_iteration_cap: int | None = setting(None, ge=1, nullable=True)
    cold_capped_passes: int | None = setting(None, ge=0, le=100, nullable=True)
    cold_start_gamma_zero: bool | None = setting(None, nullable=True)
    cold_iteration_cap: int = setting(0, ge=0)
    cold_capped_mu_init: float = setting(0.01, gt=0.0)
    expand: bool = setting(True)
    compile: bool = setting(True)
    time_budget_fraction: float = setting(0.5, gt=0.0, le=1.0)

    @property
    def time_budget_s(self) -> float:
        """Wall-time budget of one replan [s]."""
        return self.time_budget_fraction * self.replan_period_s

    def check(self) -> None:
        """Caps within the iteration limit; information stages within the horizon."""
        ni = self.info_horizon_steps
        if ni is not None and ni > self.horizon_steps:
            raise SettingsError(
                "info_horizon_steps", f"must be <= horizon_steps = {self.horizon_steps}", ni
            )
        for key in ("warm_iteration_cap", "cold_iteration_cap", "info_max_iter"):
            cap = getattr(self, key)
            if cap is not None and cap > self.max_iter:
                raise SettingsError(key, f"must be <= max_iter = {self.max_iter}", cap)

    def relative_weights(self, mode: ModeSpec) -> np.ndarray:
        """Relative information weight of each of the mode's named parameters."""
        given = (
            self.info_weights if self.info_weights is not None else dict(mode.default_info_weights)
        )
        return np.array([float(given.get(n, 0.0)) for n in mode.parameter_names])

    def std_floor_of(self, names) -> np.ndarray:
        """Std floor per named parameter (1e-3 for a name without one)."""
        return np.array([self.std_floor.get(n, 1e-3) for n in names], dtype=float)
