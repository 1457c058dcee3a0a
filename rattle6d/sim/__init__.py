"""Truth simulator: Pinocchio multibody plant, actuators, environment, localization."""

from rattle6d.sim.sensors import Measurement
from rattle6d.sim.settings import (
    IDEAL,
    ActuatorSettings,
    EnvironmentSettings,
    PayloadChange,
    SensorSettings,
    SimulatorSettings,
)
from rattle6d.sim.truth import PayloadChangeRecord, TruthSimulator

__all__ = [
    "IDEAL",
    "ActuatorSettings",
    "EnvironmentSettings",
    "Measurement",
    "PayloadChange",
    "PayloadChangeRecord",
    "SensorSettings",
    "SimulatorSettings",
    "TruthSimulator",
]
