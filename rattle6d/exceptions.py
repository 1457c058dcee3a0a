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


class SettingsError(Rattle6dError):
    """A setting is outside its allowed range.

    Attributes:
        key: Dotted name of the setting (relative to its settings object).
        what: What is allowed, e.g. ``"must be > 0"``.
        value: The value given.
    """

    _NO_VALUE = object()

    def __init__(self, key: str, what: str, value: object = _NO_VALUE) -> None:
        self.key, self.what, self.value = key, what, value
        got = "" if value is self._NO_VALUE else f", got {value!r}"
        super().__init__(f"{key} {what}{got}")


class ControlInputError(Rattle6dError):
    """A controller was called with arrays of the wrong shape."""


class VizError(Rattle6dError):
    """A visualisation input (run log, results, output path) is unusable."""


class OutputError(Rattle6dError):
    """An output file or folder cannot be written."""


class DeadlineError(Rattle6dError):
    """A wall-time budget was not a positive number of seconds, or the platform cannot fork."""
