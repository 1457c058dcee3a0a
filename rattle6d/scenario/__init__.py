"""Scenario layer: TOML schema (frozen, validated types), NASA zone files, clutter generation."""

from rattle6d.scenario.loader import load_scenario, parse_scenario, with_clutter_seed
from rattle6d.scenario.scenario import Scenario
from rattle6d.scenario.settings import (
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
from rattle6d.world.endpoints import Goal, StartState
from rattle6d.world.geometry import (
    AlignedBox,
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    Obstacle,
    RandomObstacles,
    SphereObstacle,
    World,
)
from rattle6d.world.zones import ZoneFile, load_zone_file

__all__ = [
    "FLIGHT_MODES",
    "PARAMETER_NAMES",
    "AlignedBox",
    "BoxObstacle",
    "ControllerSettings",
    "CylinderObstacle",
    "EllipsoidObstacle",
    "EstimatorSettings",
    "GammaSchedule",
    "Goal",
    "Limits",
    "LocalPlannerSettings",
    "Obstacle",
    "ObstacleEvent",
    "PayloadEvent",
    "PlannerSettings",
    "RandomObstacles",
    "RunSettings",
    "Scenario",
    "SimulatorSettings",
    "SphereObstacle",
    "StartState",
    "TrackingWeights",
    "World",
    "ZoneFile",
    "load_scenario",
    "load_zone_file",
    "parse_scenario",
    "with_clutter_seed",
]
