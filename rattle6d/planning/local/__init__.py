"""The information-aware local planner (paper Sec. III-B): settings, problem, solves, outcome."""

from rattle6d.planning.local.outcome import Fallback, LocalPlan, LocalStatus, SolveOutcome
from rattle6d.planning.local.planner import LocalPlanner
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.strategy import SolveStrategy, resolve_strategy

__all__ = [
    "Fallback",
    "LocalPlan",
    "LocalPlanner",
    "LocalPlannerSettings",
    "LocalStatus",
    "SolveOutcome",
    "SolveStrategy",
    "resolve_strategy",
]
