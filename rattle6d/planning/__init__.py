"""Planning layer: kinodynamic global planner (OMPL), information-aware local planner, gamma.

The global planner is re-exported here; the local planner lives in
:mod:`rattle6d.planning.local`, the information criteria in
:mod:`rattle6d.planning.information` and the gamma schedules in
:mod:`rattle6d.planning.gamma`.
"""

from rattle6d.planning.global_plan import GlobalPlan, PlanStatus, propagate, resample
from rattle6d.planning.global_settings import GlobalPlannerSettings
from rattle6d.planning.kinorrt import KinoPlanner, TranslationalBounds, translational_bounds

__all__ = [
    "GlobalPlan",
    "GlobalPlannerSettings",
    "KinoPlanner",
    "PlanStatus",
    "TranslationalBounds",
    "propagate",
    "resample",
    "translational_bounds",
]
