"""One error hierarchy for rattle6d.

Every error a user can meet derives from :class:`Rattle6dError`; its message
names what was wrong and what is allowed, on one line.
"""


class Rattle6dError(Exception):
    """Base class of every rattle6d error."""


class URDFError(Rattle6dError):
    """A robot or payload description is missing, malformed or non-physical."""


class ParameterError(Rattle6dError):
    """An inertial parameter set is non-physical or of the wrong shape."""


class ScenarioError(Rattle6dError):
    """A scenario file is malformed or asks for something impossible."""


class PlanningError(Rattle6dError):
    """A planner was asked for something it cannot do (bad start, goal, world)."""


class SolverError(Rattle6dError):
    """A numerical solver failed in a way that has no safe fallback."""


class EstimationError(Rattle6dError):
    """The estimator was configured or fed in a way it cannot handle."""
