r"""The truth simulator that stands in for the robot.

Per internal step (``settings.rate_hz``): the commanded body wrench at CM0 goes
through the actuator model (:mod:`~rattle6d.sim.actuators`), the environment
adds friction / drag / disturbances (:mod:`~rattle6d.sim.environment`), and the
full multibody model (:mod:`~rattle6d.sim.multibody`) advances by RK4 on the
manifold. Every sensor period the localization sensor
(:mod:`~rattle6d.sim.sensors`) delivers a :class:`Measurement`. Scripted
payload changes switch the truth body at their time. All noise streams are
seeded from one seed, so a run is reproducible bit for bit.

Usage::

    sim = TruthSimulator(robot, SimulatorSettings(), Limits(), seed=1)
    sim.reset(x0)
    measurements = sim.step(wrench_cmd_body, duration_s=0.1)
    sim.state, sim.parameters, sim.events
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rattle6d.exceptions import ScenarioError
from rattle6d.model.limits import Limits
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import Robot, load_robot
from rattle6d.sim.actuators import Actuators
from rattle6d.sim.environment import Environment
from rattle6d.sim.multibody import MultibodyPlant
from rattle6d.sim.sensors import LocalizationSensor, Measurement
from rattle6d.sim.settings import SimulatorSettings


@dataclass(frozen=True)
class PayloadChangeRecord:
    """A payload change that happened: when, and the truth body afterwards."""

    time_s: float
    parameters: InertialParameters


@dataclass
class SimulatorStats:
    """Counters of what the simulator had to fix in its input."""

    invalid_commands: int = 0
    saturated_steps: int = 0
    steps: int = 0


class TruthSimulator:
    """High-fidelity stand-in for the robot.

    Args:
        robot: The robot at the start of the run (its payload attached).
        settings: Simulator settings.
        limits: Actuator limits (the wrench saturates there).
        seed: Seed of every noise source (actuators, environment, sensor).
    """

    def __init__(
        self,
        robot: Robot,
        settings: SimulatorSettings | None = None,
        limits: Limits | None = None,
        seed: int = 0,
    ):
        self.settings = settings or SimulatorSettings()
        self.limits = limits or Limits()
        self.mode = robot.mode
        self.dt_s = 1.0 / self.settings.rate_hz
        self._robots = [robot]
        self._change_steps: list[int] = []
        for change in sorted(self.settings.payload_changes, key=lambda c: c.time_s):
            if change.spec.mode != robot.mode:
                raise ScenarioError(
                    f"payload change at {change.time_s:g} s: mode {change.spec.mode.name!r} "
                    f"differs from the robot's {robot.mode.name!r}"
                )
            new = load_robot(change.spec)
            offset = new.placement_cm0_in_base.translation - robot.placement_cm0_in_base.translation
            if np.linalg.norm(offset) > 1e-9:
                raise ScenarioError(
                    f"payload change at {change.time_s:g} s changes the robot proper (CM0 moves "
                    f"by {np.linalg.norm(offset):.3g} m); only the payload may change"
                )
            self._robots.append(new)
            self._change_steps.append(round(change.time_s / self.dt_s))
        freq, zeta = self.settings.arm_servo_frequency_hz, self.settings.arm_servo_damping_ratio
        self._plants = [MultibodyPlant(r, freq, zeta) for r in self._robots]
        for plant in self._plants:
            plant.prepare_step()
        seeds = np.random.SeedSequence(seed).spawn(3)
        self.actuators = Actuators(
            self.settings.actuators, self.limits, self.mode, np.random.default_rng(seeds[0])
        )
        self.environment = Environment(
            self.settings.environment, self.mode, np.random.default_rng(seeds[1])
        )
        self.sensor = LocalizationSensor(
            self.settings.sensors, self.mode, np.random.default_rng(seeds[2])
        )
        self.stats = SimulatorStats()
        self.events: list[PayloadChangeRecord] = []
        self._stage = 0
        self._k = 0
        self._q, self._v = self._plants[0].from_cm0_state(self._rest_state())
        self._wrench = np.zeros(self._plants[0].nv_root)

    def _rest_state(self) -> np.ndarray:
        x = np.zeros(self.mode.nx)
        if not self.mode.planar:
            x[6] = 1.0  # identity quaternion
        return x

    # ---- public interface ---------------------------------------------------------------
    def reset(self, x0: np.ndarray, time_s: float = 0.0) -> None:
        """Place CM0 at state ``x0`` (arm at the grasp pose, at rest) at ``time_s``."""
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.shape[0] != self.mode.nx or not np.all(np.isfinite(x0)):
            raise ScenarioError(
                f"initial state must be {self.mode.nx} finite numbers for mode "
                f"{self.mode.name!r}, got {x0}"
            )
        self._k = round(time_s / self.dt_s)
        self._stage = sum(1 for k in self._change_steps if k <= self._k)
        self._q, self._v = self.plant.from_cm0_state(x0)
        self.actuators.reset()
        self.environment.reset()
        self.events = []
        self.stats = SimulatorStats()

    @property
    def plant(self) -> MultibodyPlant:
        """The multibody plant of the current payload."""
        return self._plants[self._stage]

    @property
    def robot(self) -> Robot:
        """The current robot (payload changes switch it)."""
        return self._robots[self._stage]

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return self._k * self.dt_s

    @property
    def state(self) -> np.ndarray:
        """True state of CM0 in rattle6d's layout."""
        return self.plant.cm0_state(self._q, self._v)

    @property
    def parameters(self) -> InertialParameters:
        """True composite inertial parameters at CM0 (arm at the grasp pose)."""
        return self.robot.parameters

    @property
    def applied_wrench_body(self) -> np.ndarray:
        """Wrench the actuators applied over the last internal step (CM0, body axes)."""
        return self.actuators.applied.copy()

    @property
    def arm_deflection_rad(self) -> np.ndarray:
        """Arm joint deflections from the grasp pose (empty when locked)."""
        p = self.plant
        return self._q[p.nq_root :] - p.q_ref[p.nq_root :]

    def step(self, wrench_cmd_body: np.ndarray, duration_s: float) -> list[Measurement]:
        """Apply a body wrench command at CM0 for ``duration_s``; return the samples taken.

        A non-finite or wrongly sized command is replaced by zero (counted in
        ``stats.invalid_commands``); the duration is rounded to whole internal steps.
        """
        cmd = np.asarray(wrench_cmd_body, dtype=float).ravel()
        nu = self.actuators.limits.shape[0]
        if cmd.shape[0] != nu or not np.all(np.isfinite(cmd)):
            self.stats.invalid_commands += 1
            cmd = np.zeros(nu)
        if not np.isfinite(duration_s) or duration_s < 0:
            raise ScenarioError(f"step duration must be finite and >= 0 s, got {duration_s}")
        if np.any(np.abs(cmd) > self.actuators.limits):
            self.stats.saturated_steps += 1
        n_steps = round(duration_s / self.dt_s)
        per_sample = self.settings.steps_per_sample
        dt = self.dt_s
        applied = self.actuators.steps(cmd, dt, n_steps)  # the command is held: noise at once
        environment = self.environment if self.environment.active else None
        stats = self.stats
        out: list[Measurement] = []
        forces, stage = None, None  # the root forces of the applied wrenches, per plant
        for i in range(n_steps):
            plant = self._plants[self._stage]
            if environment is None:
                if stage != self._stage:
                    forces, stage = plant.root_force_from_cm0(applied), self._stage
                root_force = forces[i]
            else:
                wrench = applied[i] + environment.wrench(plant.cm0_twist(self._v), dt)
                root_force = plant.root_force_from_cm0(wrench)
            self._q, self._v = plant.step(self._q, self._v, root_force, dt)
            self._k += 1
            stats.steps += 1
            if self._stage < len(self._change_steps) and self._k >= self._change_steps[self._stage]:
                self._switch_payload()
            if self._k % per_sample == 0:
                out.append(self.sensor.measure(self.time_s, self.state))
        return out

    def measure(self) -> Measurement:
        """A sample right now (e.g. to initialise an estimator)."""
        return self.sensor.measure(self.time_s, self.state)

    # ---- internals ------------------------------------------------------------------------
    def _switch_payload(self) -> None:
        old = self.plant
        self._stage += 1
        new = self.plant
        q, v = new.from_cm0_state(old.cm0_state(self._q, self._v))
        if new.model.nq == old.model.nq:  # keep the arm's state when the models match
            q[old.nq_root :] = self._q[old.nq_root :]
            v[old.nv_root :] = self._v[old.nv_root :]
        self._q, self._v = q, v
        self.events.append(PayloadChangeRecord(self.time_s, self.robot.parameters))
