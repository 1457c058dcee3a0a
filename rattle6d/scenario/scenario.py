"""The Scenario: one validated, frozen description of a RATTLE run (any mode).

It holds each layer's own settings object, exactly as that layer takes it; the
component factory (:mod:`rattle6d.loop.components`) hands them on unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rattle6d.control.settings import NmpcSettings
from rattle6d.estimation.settings import EkfSettings
from rattle6d.loop.settings import RunSettings
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec
from rattle6d.model.spec import RobotSpec
from rattle6d.planning.global_settings import GlobalPlannerSettings
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.sim.settings import SimulatorSettings
from rattle6d.world.endpoints import Goal, StartState
from rattle6d.world.geometry import World

#: Scenario sections that are a layer's settings, with the class each is read into.
SECTIONS: dict[str, type] = {
    "limits": Limits,
    "global_planner": GlobalPlannerSettings,
    "local_planner": LocalPlannerSettings,
    "controller": NmpcSettings,
    "estimator": EkfSettings,
    "simulator": SimulatorSettings,
    "run": RunSettings,
}


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario file.

    Attributes:
        name: Scenario name (default: the file stem).
        mode: The mode (:class:`~rattle6d.model.mode.ModeSpec`).
        robot: Robot, attachments and payload (URDF paths absolute).
        start: Start state.
        goal: Goal region.
        world: Keep-in / keep-out zones and obstacles.
        limits: Actuator and motion limits.
        global_planner: Global planner settings.
        local_planner: Local planner settings.
        controller: Tracking NMPC settings.
        estimator: Parameter EKF settings.
        simulator: Truth simulator settings.
        run: Loop settings.
        description: Free text.
        source: File it was read from (``None`` if built in code).
        overrides: ``section.key=value`` edits applied to the file when it was read.
    """

    name: str
    mode: ModeSpec
    robot: RobotSpec
    start: StartState
    goal: Goal
    world: World
    limits: Limits = field(default_factory=Limits)
    global_planner: GlobalPlannerSettings = field(default_factory=GlobalPlannerSettings)
    local_planner: LocalPlannerSettings = field(default_factory=LocalPlannerSettings)
    controller: NmpcSettings = field(default_factory=NmpcSettings)
    estimator: EkfSettings = field(default_factory=EkfSettings)
    simulator: SimulatorSettings = field(default_factory=SimulatorSettings)
    run: RunSettings = field(default_factory=RunSettings)
    description: str = ""
    source: Path | None = None
    overrides: tuple[str, ...] = ()

    @property
    def translational_dim(self) -> int:
        """Number of translational degrees of freedom planned (2 granite, 3 ISS)."""
        return self.mode.n_lin

    @property
    def initial_mass_kg(self) -> float | None:
        """The estimator's initial mass guess, if the scenario gives one [kg]."""
        return self.estimator.initial_guess.get("m")
