"""Planning layer: global kinodynamic planner (OMPL), local info-aware planner, gamma schedules.

The global-planning API is re-exported here; the local planner's modules
(``information``, ``gamma``, ...) are imported from their own modules.
"""

from rattle6d.planning.global_plan import GlobalPlan, PlanStatus, propagate, resample
from rattle6d.planning.global_planner import (
    build_global_planner,
    plan_scenario,
    replan,
    rotation_from_quat_xyzw,
    scenario_collision_world,
    scenario_parts,
)
from rattle6d.planning.kinorrt import KinoPlanner, TranslationalBounds, translational_bounds

__all__ = [
    "GlobalPlan",
    "KinoPlanner",
    "PlanStatus",
    "TranslationalBounds",
    "build_global_planner",
    "plan_scenario",
    "propagate",
    "replan",
    "resample",
    "rotation_from_quat_xyzw",
    "scenario_collision_world",
    "scenario_parts",
    "translational_bounds",
]
