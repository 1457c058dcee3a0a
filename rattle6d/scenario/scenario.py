"""The Scenario: one validated, frozen description of a RATTLE run (any mode)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rattle6d.model.mode import ModeSpec
from rattle6d.model.spec import RobotSpec
from rattle6d.scenario.settings import (
    ControllerSettings,
    EstimatorSettings,
    Limits,
    LocalPlannerSettings,
    PlannerSettings,
    RunSettings,
    SimulatorSettings,
)
from rattle6d.world.endpoints import Goal, StartState
from rattle6d.world.geometry import World


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario file.

    Attributes:
        name: Scenario name (default: the file stem).
        mode: ``granite`` (3-DOF table) or ``iss`` (6-DOF).
        robot: Robot, attachments and payload.
        start: Start state.
        goal: Goal region.
        world: Keep-in / keep-out zones and obstacles.
        limits: Actuator and motion limits.
        planner: Global planner settings.
        local_planner: Local planner settings.
        controller: Controller settings.
        estimator: Estimator settings.
        simulator: Simulator settings.
        run: Loop settings.
        description: Free text.
        source: File it was read from (``None`` if built in code).
    """

    name: str
    mode: ModeSpec
    robot: RobotSpec
    start: StartState
    goal: Goal
    world: World
    limits: Limits = field(default_factory=Limits)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    local_planner: LocalPlannerSettings = field(default_factory=LocalPlannerSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    simulator: SimulatorSettings = field(default_factory=SimulatorSettings)
    run: RunSettings = field(default_factory=RunSettings)
    description: str = ""
    source: Path | None = None

    @property
    def translational_dim(self) -> int:
        """Number of translational degrees of freedom planned (2 granite, 3 ISS)."""
        return self.mode.n_lin

    @property
    def initial_mass_kg(self) -> float | None:
        """The estimator's initial mass guess, if the scenario gives one [kg]."""
        return self.estimator.initial_guess.get("m")
