r"""Restarts of the kinodynamic RRT: attempts capped by work, each with its own seed.

The RRT's solve time on the ISS routes is heavy-tailed: with a given seed it
either finds a plan within about 10^5 validity checks or wanders for far more
(a tree grown into the wrong module, or past a hatch too fast to turn). The
classical remedy is a restart: each attempt is stopped after
``restart_validity_checks`` checks and the next one starts afresh with the next
seed, until the shared wall-time budget ``time_limit_s`` runs out. Attempts
alternate between the corridor guide (:mod:`rattle6d.planning.guide`) and the
plain uniform RRT, so neither a misleading corridor nor a poor uniform seed can
sink a query.

Determinism: an attempt stops on its work count, never on the clock (the clock
only ends the whole query), and attempt ``k`` draws from
:func:`attempt_seed` ``(seed, k)``; the plan depends on the seed alone as long
as it is found within the budget.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from ompl import base as ob

from rattle6d.planning.guide import Guide
from rattle6d.planning.kinorrt_setup import build_simple_setup

if TYPE_CHECKING:
    from rattle6d.planning.kinorrt import KinoPlanner
    from rattle6d.world.endpoints import Goal


def attempt_seed(seed: int, attempt: int) -> int:
    """OMPL seed of attempt ``attempt`` (``seed`` itself for the first), in ``[1, 2^31 - 1]``."""
    if attempt == 0:
        return int(seed)
    state = np.random.SeedSequence([int(seed), int(attempt)]).generate_state(1)[0]
    return 1 + int(state) % (2**31 - 2)


@dataclass
class Attempts:
    """Outcome of the attempts of one query.

    Attributes:
        setup: The OMPL setup of the last attempt (its solution path when solved).
        solved: Whether that attempt found an exact solution.
        attempts: Attempts run.
        guided: Whether the last attempt used the corridor guide.
        seed: Seed of the last attempt.
        validity_checks: Validity checks of all attempts.
    """

    setup: Any
    solved: bool
    attempts: int
    guided: bool
    seed: int
    validity_checks: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready figures."""
        return {
            "attempts": self.attempts,
            "guided": self.guided,
            "attempt_seed": self.seed,
            "validity_checks": self.validity_checks,
        }


def solve_with_restarts(
    planner: KinoPlanner,
    p0: list[float],
    v0: list[float],
    g0: list[float],
    goal: Goal,
    name: str,
    seed: int,
    guide: Guide | None,
    deadline_s: float,
) -> Attempts:
    """Attempts until one solves or ``time.perf_counter()`` passes ``deadline_s``.

    Args:
        planner: The planner (settings: ``restart_validity_checks``, 0 for one attempt).
        p0: Start position (``dim`` components) [m].
        v0: Start velocity [m/s].
        g0: Goal centre [m].
        goal: Goal region.
        name: OMPL planner name.
        seed: Seed of the query.
        guide: The corridor (``None`` or not found: every attempt is plain).
        deadline_s: End of the budget (``time.perf_counter()`` value).

    Returns:
        The last attempt's setup and the figures.
    """
    cap = planner.settings.restart_validity_checks
    guided_ok = guide is not None and guide.found
    checks = 0
    attempt = 0
    while True:
        k_seed = attempt_seed(seed, attempt)
        use_guide = guided_ok and attempt % 2 == 0
        ss, _space, counters = build_simple_setup(
            planner, p0, v0, g0, goal, name, k_seed, guide if use_guide else None
        )
        remaining = deadline_s - time.perf_counter()
        clock = ob.timedPlannerTerminationCondition(max(remaining, 1e-3))
        if cap > 0:
            work = ob.PlannerTerminationCondition(lambda c=counters: c[0] >= cap)
            ss.solve(ob.plannerOrTerminationCondition(clock, work))
        else:
            ss.solve(clock)
        checks += counters[0]
        attempt += 1
        solved = bool(ss.haveExactSolutionPath())
        if solved or cap <= 0 or time.perf_counter() >= deadline_s:
            return Attempts(ss, solved, attempt, use_guide, k_seed, checks)
