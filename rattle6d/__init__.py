"""rattle6d: information-aware motion planning with online inertial-parameter learning.

RATTLE (Ekal, Albee et al.) for NASA's Astrobee free-flyer, ISS (6-DOF) and
granite table (3-DOF), on Pinocchio, CasADi, Coal and OMPL.

The public names load on first use, so ``import rattle6d`` (and the command line's
first response, or a Ctrl-C right after it starts) does not wait for Pinocchio,
CasADi and OMPL.
"""

from importlib import import_module

__version__ = "0.1.0"

_PUBLIC = {
    "InertialParameters": "rattle6d.model.parameters",
    "Rattle6dError": "rattle6d.exceptions",
    "Robot": "rattle6d.model.robot",
    "RobotSpec": "rattle6d.model.spec",
    "RunResult": "rattle6d.loop.result",
    "Scenario": "rattle6d.scenario.scenario",
    "load_robot": "rattle6d.model.robot",
    "load_scenario": "rattle6d.scenario.loader",
    "run": "rattle6d.loop.api",
    "shipped_scenarios": "rattle6d.resources",
}

__all__ = sorted([*_PUBLIC, "__version__"])


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'rattle6d' has no attribute {name!r}")
