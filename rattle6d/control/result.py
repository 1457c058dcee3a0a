"""Result and statistics types of the tracking controllers."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Literal

import numpy as np


class ControlStatus(StrEnum):
    """Outcome of one controller step; anything but ``SOLVED`` used the fallback."""

    SOLVED = "solved"
    NON_FINITE_INPUT = "non_finite_input"  # NaN / inf in state, reference or parameters
    INVALID_PARAMETERS = "invalid_parameters"  # finite but non-physical parameters
    SOLVER_FAILED = "solver_failed"  # QP / NLP status not solved (iteration cap, ...)
    INFEASIBLE = "infeasible"  # the solver reported (local) infeasibility
    NON_FINITE_OUTPUT = "non_finite_output"  # linearisation or solution not finite
    LATE = "late"  # the step took longer than the time budget


FallbackKind = Literal["shifted", "braking"]


@dataclass(frozen=True)
class ControlStep:
    """One controller step.

    Attributes:
        u_body: Command to apply now, body-frame force / torque at CM0 (nu,).
        status: :class:`ControlStatus` of the step.
        solve_time_s: Wall time of the whole step [s].
        qp_iterations: QP (RTI) or NLP (baseline) iterations; 0 on an early fallback.
        fallback: ``None`` when solved, else ``"shifted"`` (previous input sequence
            shifted) or ``"braking"`` (the braking law).
        u_sequence: Input sequence now in force (N, nu); its first row is ``u_body``.
        x_predicted: Predicted states (N + 1, nx) when solved, else ``None``: the RTI's
            linearisation rollout (the warm-start inputs from the measured state), or the
            converged baseline's optimal states.
    """

    u_body: np.ndarray
    status: ControlStatus
    solve_time_s: float
    qp_iterations: int
    fallback: FallbackKind | None
    u_sequence: np.ndarray
    x_predicted: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        """True when the step was solved (no fallback)."""
        return self.status is ControlStatus.SOLVED


@dataclass
class ControllerStats:
    """Running statistics of a controller.

    Attributes:
        steps: Steps taken.
        fallbacks: Steps served by a fallback.
        by_status: Count of steps per :class:`ControlStatus` value.
        solve_times_s: Wall time of every step [s].
        iterations: Solver iterations of every step.
    """

    steps: int = 0
    fallbacks: int = 0
    by_status: Counter = field(default_factory=Counter)
    solve_times_s: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)

    def record(self, step: ControlStep) -> None:
        """Add one step."""
        self.steps += 1
        self.fallbacks += step.fallback is not None
        self.by_status[step.status.value] += 1
        self.solve_times_s.append(step.solve_time_s)
        self.iterations.append(step.qp_iterations)

    def percentile_s(self, q: float) -> float:
        """Percentile ``q`` (0..100) of the step times [s] (NaN before any step)."""
        return float(np.percentile(self.solve_times_s, q)) if self.solve_times_s else float("nan")
