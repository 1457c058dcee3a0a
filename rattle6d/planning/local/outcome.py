"""Typed results of the local planner: one solve, and the plan handed to the loop."""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np


class LocalStatus(StrEnum):
    """How the optimiser's part of a replan ended."""

    SOLVED = "solved"
    SOLVER_FAILED = "solver_failed"
    INFEASIBLE_SOLUTION = "infeasible_solution"
    INVALID_INPUT = "invalid_input"
    DEADLINE = "deadline"
    ERROR = "error"


class Fallback(StrEnum):
    """What a replan returned instead of the optimiser's informative plan."""

    GAMMA_ZERO = "gamma_zero"
    SHIFTED_PREVIOUS = "shifted_previous"
    BRAKING = "braking"
    HOLD = "hold"


@dataclass(frozen=True, eq=False)
class SolveOutcome:
    """One solver call.

    Attributes:
        ok: A plan that meets every constraint (to the feasibility tolerance).
        status: The solve's status.
        message: The solver's return status, or why the plan was refused.
        states: Iterate states (N+1, nx); inputs: iterate inputs (N, nu).
        iterations: Solver iterations (-1 if unknown).
        gamma: Information weight of the solve.
        wall_s: Wall time of the call [s].
    """

    ok: bool
    status: LocalStatus
    message: str
    states: np.ndarray
    inputs: np.ndarray
    iterations: int
    gamma: float
    wall_s: float = 0.0

    @property
    def finite(self) -> bool:
        """Whether the iterate is finite (worth continuing from)."""
        return bool(np.all(np.isfinite(self.states)) and np.all(np.isfinite(self.inputs)))

    def with_iterations(self, iterations: int) -> SolveOutcome:
        """The same outcome counting ``iterations`` in all."""
        return replace(self, iterations=iterations)


@dataclass(frozen=True, eq=False)
class LocalPlan:
    r"""Result of one local replan.

    Attributes:
        status: :class:`LocalStatus` of the optimiser's part (``solved`` when it
            produced the plan).
        success: The optimiser's own informative plan was returned (no fallback).
        states: Planned states (N+1, nx); inputs: planned inputs (N, nu).
        dt_s: Stage length [s].
        solve_time_s: Wall time of the call [s] (all solves and fallbacks).
        iterations: Optimiser iterations of the returned solve (0 for a rollout).
        information: Fisher information of the plan (planner model, info stages).
        criterion: :math:`\phi(F_{prior} + F)` of the plan (NaN if not computable).
        gamma: Information weight used.
        fallback_used: ``None`` or the :class:`Fallback` returned.
        solver: Solver name; formulation: ``exact`` / ``projected``.
        message: The solver's return status or the reason of the fallback.
        deadline_misses: Solves abandoned at their wall-time budget in this replan.
    """

    status: LocalStatus
    success: bool
    states: np.ndarray
    inputs: np.ndarray
    dt_s: float
    solve_time_s: float
    iterations: int
    information: np.ndarray
    criterion: float
    gamma: float
    fallback_used: Fallback | None
    solver: str
    formulation: str
    message: str = ""
    deadline_misses: int = 0
