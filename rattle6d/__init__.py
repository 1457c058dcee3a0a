"""rattle6d: information-aware motion planning with online inertial-parameter learning.

RATTLE (Ekal, Albee et al.) for NASA's Astrobee free-flyer, ISS (6-DOF) and
granite table (3-DOF), on Pinocchio, CasADi, Coal and OMPL.
"""

from rattle6d.exceptions import Rattle6dError
from rattle6d.loop import RunResult, run
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import Robot, load_robot
from rattle6d.model.spec import RobotSpec
from rattle6d.scenario import Scenario, load_scenario

__version__ = "0.1.0"

__all__ = [
    "InertialParameters",
    "Rattle6dError",
    "Robot",
    "RobotSpec",
    "RunResult",
    "Scenario",
    "__version__",
    "load_robot",
    "load_scenario",
    "run",
]
