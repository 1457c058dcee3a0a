"""How the local planner solves, resolved from its settings and the mode."""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.model.mode import ModeSpec
from rattle6d.planning.local.settings import LocalPlannerSettings

#: Directions of the projected form when the settings name none (measured in 6-DOF).
DEFAULT_DIRECTIONS = 3
#: Capped passes after the cold presolve of the projected form when the settings name
#: none (6-DOF measured: cold 1.06 -> 0.69 s, tr(W CRLB) ratio 0.063 -> 0.070).
DEFAULT_PROJECTED_CAPPED_PASSES = 7
#: Iteration cap of informative solves of the projected form when the settings name
#: none (6-DOF measured: converged solves took 16-83 iterations in 15 of 16, failing
#: ones ran to the 200 cap, up to 1.5 s; on 11 random routes whose local-plan p95
#: was 0.8-4.0 s it is now 0.41-0.54 s, and 0.31-0.75 s with a cap of 60).
DEFAULT_PROJECTED_INFO_MAX_ITER = 100


@dataclass(frozen=True)
class SolveStrategy:
    """The resolved choices of one planner.

    Attributes:
        formulation: ``exact`` or ``projected``.
        info_steps: Stages that collect information.
        directions: Directions of the projected form (the parameter count otherwise).
        presolve_gamma_zero: A cold informative solve starts from a gamma = 0 solve.
        cold_capped_passes: Capped passes after that presolve (0: one full solve).
        cold_iteration_cap: Cap of a first cold informative solve (None: none).
        warm_iteration_cap: Cap of a first warm informative solve (None: none).
        info_max_iter: Iteration cap of a full informative solve.
    """

    formulation: str
    info_steps: int
    directions: int
    presolve_gamma_zero: bool
    cold_capped_passes: int
    cold_iteration_cap: int | None
    warm_iteration_cap: int | None
    info_max_iter: int


def resolve_strategy(
    settings: LocalPlannerSettings, mode: ModeSpec, n_parameters: int
) -> SolveStrategy:
    """The strategy of a planner with these settings in this mode."""
    s = settings
    formulation = s.formulation
    if formulation == "auto":
        formulation = "exact" if mode.planar else "projected"
    projected = formulation == "projected"
    if s.info_horizon_steps is not None:
        info_steps = s.info_horizon_steps
    else:
        info_steps = max(1, s.horizon_steps // 2) if projected else s.horizon_steps
    directions = min(DEFAULT_DIRECTIONS if s.directions is None else s.directions, n_parameters)
    presolve = projected if s.cold_start_gamma_zero is None else bool(s.cold_start_gamma_zero)
    if s.cold_capped_passes is not None:
        passes = s.cold_capped_passes
    else:
        passes = DEFAULT_PROJECTED_CAPPED_PASSES if projected else 0
    info_max_iter = s.max_iter
    if s.info_max_iter is not None:
        info_max_iter = s.info_max_iter
    elif projected:
        info_max_iter = min(DEFAULT_PROJECTED_INFO_MAX_ITER, s.max_iter)
    return SolveStrategy(
        formulation=formulation,
        info_steps=info_steps,
        directions=directions if projected else n_parameters,
        presolve_gamma_zero=presolve,
        cold_capped_passes=passes,
        cold_iteration_cap=s.cold_iteration_cap or None,
        warm_iteration_cap=s.warm_iteration_cap,
        info_max_iter=info_max_iter,
    )
