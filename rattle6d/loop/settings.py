"""Settings of the RATTLE loop (scenario section ``[run]``)."""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.exceptions import SettingsError
from rattle6d.loop.excitation import ExcitationSettings
from rattle6d.settings import Settings, setting
from rattle6d.world.geometry import Obstacle

#: Longest simulated run a scenario may ask for [s] (a day).
MAX_RUN_S = 86400.0


@dataclass(frozen=True)
class ObstacleEvent:
    """An obstacle appearing during a run (it triggers a global replan).

    Attributes:
        time_s: When [s].
        obstacle: The new obstacle.
    """

    time_s: float
    obstacle: Obstacle


@dataclass(frozen=True)
class RunSettings(Settings):
    """The RATTLE loop.

    Attributes:
        time_limit_s: Simulated time budget [s]; the run stops there (status timeout).
        model_update_period_s: Period of the estimate hand-off to the local planner
            and the controller [s] (paper: 16 s). Every second in between, it is
            handed over early (with a local replan) if the data reject the model's
            mass: the estimate is more than 3 prior std from it and better
            determined than the prior; at any hand-off, a mass the data reject
            that way for the global plan replans it
            (:mod:`rattle6d.loop.model_handoff`).
        replan_deviation_m: Distance from the rest of the global plan beyond which it
            counts as invalid and is replanned [m].
        goal_speed_tolerance_mps: Largest speed at which the goal counts as reached
            [m/s] (position: the goal's tolerance).
        clearance_check_period_s: Period of the exact clearance check of the true
            robot against the world [s] (a negative clearance ends the run).
        stale_measurement_s: Localization older than this puts the robot in hold [s]:
            no new local plans, the state is propagated from the last measurement with
            the applied commands, and the controller brings the robot to rest; the
            loop resumes (with a new local plan) when measurements return.
        precision_fraction: Target standard deviation of each parameter, as a
            fraction of its scale (mass; radius of gyration for the CoM; mean
            principal inertia for the inertia), for the summary's time to precision.
        excitation: An identification manoeuvre around the start before the
            transfer (off by default; the classical alternative to RATTLE).
        obstacle_events: Obstacles scripted to appear.
    """

    time_limit_s: float = setting(300.0, gt=0.0, le=MAX_RUN_S)
    model_update_period_s: float = setting(16.0, gt=0.0, le=MAX_RUN_S)
    replan_deviation_m: float = setting(0.3, gt=0.0, le=100.0)
    goal_speed_tolerance_mps: float = setting(0.02, gt=0.0, le=10.0)
    clearance_check_period_s: float = setting(0.5, gt=0.0, le=60.0)
    stale_measurement_s: float = setting(0.5, gt=0.0, le=60.0)
    precision_fraction: float = setting(0.01, gt=0.0, le=1.0)
    excitation: ExcitationSettings = setting(factory=ExcitationSettings)
    obstacle_events: tuple[ObstacleEvent, ...] = setting(())

    def check(self) -> None:
        """Events in time order."""
        times = [e.time_s for e in self.obstacle_events]
        if times != sorted(times):
            raise SettingsError("obstacle_events", "must be in time order", times)
