r"""A system-identification manoeuvre before the transfer: the classical alternative to RATTLE.

For ``duration_s`` the robot tracks, around its start, one windowed sinusoid per
axis, :math:`\delta_i(t) = A_i\, w(t) \sin(2\pi f_i t + \varphi_i)` with
:math:`w(t) = \sin^2(\pi t / T)`, so it leaves the start and comes back to it at
rest. Each axis has its own frequency (incommensurate, so every parameter is
excited: the coupled rotation and translation about CM0 carry the CoM, paper Sec. II), and its
amplitude is the largest the actuators allow at ``force_fraction`` of their bound
with the prior's parameters, capped by ``max_offset_m`` and ``max_angle_rad``.
The transfer (global and local plans) starts at the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.exceptions import ScenarioError
from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec
from rattle6d.planning.local_plan_check import local_plan_is_free
from rattle6d.settings import Settings, setting

#: Frequency multipliers of the axes over the base frequency (linear, then angular).
_LINEAR_MULTIPLIERS = (1.0, 1.37, 1.74)
_ANGULAR_MULTIPLIERS = (1.19, 1.56, 1.93)
_FD_STEP_S = 1e-4  # central differences of the closed-form reference


@dataclass(frozen=True)
class ExcitationSettings(Settings):
    """The identification manoeuvre (scenario section ``[run.excitation]``).

    Attributes:
        duration_s: Length of the manoeuvre [s]; 0: none (RATTLE proper).
        base_frequency_hz: Frequency of the first linear axis [Hz]; the others are
            1.37 and 1.74 times it, the rotations 1.19, 1.56 and 1.93 times.
        force_fraction: Share of the force and torque bounds the sinusoids may use
            at the prior's mass and inertia.
        max_offset_m: Largest excursion from the start per axis [m].
        max_angle_rad: Largest rotation from the start attitude per body axis [rad].
        seed: Seed of the phases.
    """

    duration_s: float = setting(0.0, ge=0.0, le=3600.0)
    base_frequency_hz: float = setting(0.05, gt=0.0, le=2.0)
    force_fraction: float = setting(0.5, gt=0.0, le=1.0)
    max_offset_m: float = setting(0.1, ge=0.0, le=1.0)
    max_angle_rad: float = setting(0.5, ge=0.0, le=math.pi / 2)
    seed: int = setting(0, ge=0)


class ExcitationReference:
    """The manoeuvre as a function of time and as a sampled plan.

    Args:
        settings: The manoeuvre.
        mode: The mode (state layout).
        limits: Force and torque bounds.
        start_state: The start state (full layout; its twist is ignored: the
            manoeuvre starts and ends at rest).
        theta_prior: Named parameters of the prior (mass and inertia set the amplitudes).
    """

    def __init__(
        self,
        settings: ExcitationSettings,
        mode: ModeSpec,
        limits: Limits,
        start_state: np.ndarray,
        theta_prior: np.ndarray,
    ) -> None:
        self.settings = settings
        self.mode = mode
        self.duration_s = settings.duration_s
        x0 = np.asarray(start_state, dtype=float)
        self.p0 = x0[mode.position].copy()
        if mode.planar:
            self.rotation0 = Rotation.from_euler("z", x0[mode.attitude][0])
        else:
            self.rotation0 = Rotation.from_matrix(rotation_from_quat_xyzw(x0[mode.attitude]))
        rng = np.random.default_rng(settings.seed)
        self.phases = rng.uniform(0.0, 2 * math.pi, mode.nv)
        base = settings.base_frequency_hz
        angular_axes = (2,) if mode.planar else (0, 1, 2)
        self.angular_axes = angular_axes
        self.freq_hz = np.array(
            [base * m for m in _LINEAR_MULTIPLIERS[: mode.n_lin]]
            + [base * _ANGULAR_MULTIPLIERS[i] for i in angular_axes]
        )
        mass = float(theta_prior[0])
        named = dict(zip(mode.parameter_names, theta_prior, strict=True))
        inertia = [named[("Ixx", "Iyy", "Izz")[i]] for i in angular_axes]
        omega2 = (2 * math.pi * self.freq_hz) ** 2
        force = np.asarray(limits.force_body_N[: mode.n_lin], dtype=float)
        torque = np.asarray([limits.torque_body_Nm[i] for i in angular_axes], dtype=float)
        frac = settings.force_fraction
        # the weakest axis bounds every linear one: the body turns under the motion
        lin = frac * force.min() / mass / omega2[: mode.n_lin]
        ang = frac * torque / np.asarray(inertia) / omega2[mode.n_lin :]
        self.amplitude = np.concatenate(
            [np.minimum(lin, settings.max_offset_m), np.minimum(ang, settings.max_angle_rad)]
        )

    def offsets(self, t_s: float) -> np.ndarray:
        """Excursion per axis at ``t_s``: position [m] then rotation vector [rad]."""
        t = min(max(t_s, 0.0), self.duration_s)
        window = math.sin(math.pi * t / self.duration_s) ** 2
        return self.amplitude * window * np.sin(2 * math.pi * self.freq_hz * t + self.phases)

    def _pose(self, t_s: float) -> tuple[np.ndarray, Rotation]:
        d = self.offsets(t_s)
        n = self.mode.n_lin
        rotvec = np.zeros(3)
        rotvec[list(self.angular_axes)] = d[n:]
        return self.p0 + d[:n], self.rotation0 * Rotation.from_rotvec(rotvec)

    def twist_body(self, t_s: float) -> np.ndarray:
        """Body twist ``[v_body, w_body]`` of the mode at ``t_s`` (central differences)."""
        h = _FD_STEP_S
        (p_a, r_a), (p_b, r_b), (_, r) = self._pose(t_s - h), self._pose(t_s + h), self._pose(t_s)
        v_world = (p_b - p_a) / (2 * h)
        w_body = (r_a.inv() * r_b).as_rotvec() / (2 * h)
        n = self.mode.n_lin
        v_body = r.as_matrix()[:n, :n].T @ v_world
        return np.concatenate([v_body, w_body[list(self.angular_axes)]])

    def state(self, t_s: float) -> np.ndarray:
        """Full state of the mode at ``t_s``."""
        p, r = self._pose(t_s)
        if self.mode.planar:
            attitude = np.array([r.as_euler("zyx")[0]])
        else:
            attitude = r.as_quat()  # x, y, z, w
        return np.concatenate([p, attitude, self.twist_body(t_s)])

    def plan(
        self, dynamics: FreeFlyerDynamics, theta: np.ndarray, dt_s: float, bound: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """States at ``k dt`` up to the end and the prior model's wrench between them.

        The amplitudes are first set per axis from the mass and the inertia alone;
        the coupling through the CoM offset (paper Sec. II) adds torque, so they are
        then scaled together until the peak feed-forward is ``force_fraction`` of
        ``bound`` on its most loaded axis.

        Args:
            dynamics: The prediction model (named parameters).
            theta: Named parameters of the feed-forward.
            dt_s: Sample period [s].
            bound: Wrench bound per axis of the mode.

        Returns:
            ``(states (K + 1, nx), inputs (K, nu))``, the last state at rest at the start.
        """
        k = math.ceil(self.duration_s / dt_s - 1e-9)
        times = np.minimum(dt_s * np.arange(k + 1), self.duration_s)
        for _ in range(4):
            inputs = self._feed_forward(dynamics, theta, times[:-1] + 0.5 * dt_s)
            load = float(np.max(np.abs(inputs) / np.asarray(bound, dtype=float)))
            if load <= self.settings.force_fraction * (1 + 1e-3):
                break
            self.amplitude = self.amplitude * (self.settings.force_fraction / load)
        states = np.array([self.state(t) for t in times])
        return states, inputs

    def _feed_forward(self, dynamics: FreeFlyerDynamics, theta, times) -> np.ndarray:
        h = _FD_STEP_S
        inputs = np.empty((len(times), dynamics.nu))
        for i, t in enumerate(times):
            accel = (self.twist_body(t + h) - self.twist_body(t - h)) / (2 * h)
            wrench = dynamics.inverse_dynamics(self.twist_body(t), accel, theta)
            inputs[i] = np.asarray(wrench, dtype=float).ravel()
        return inputs


def excitation_plan(scenario, dynamics: FreeFlyerDynamics, gplanner, x0: np.ndarray, theta):
    """The scenario's manoeuvre from ``x0`` as a plan, checked against the world.

    Returns:
        ``(states, inputs, duration_s)`` at the local planner's step.

    Raises:
        ScenarioError: The manoeuvre leaves free space.
    """
    s = scenario
    ref = ExcitationReference(s.run.excitation, s.mode, s.limits, x0, theta)
    bound = s.limits.wrench_bound(s.mode)
    states, inputs = ref.plan(dynamics, theta, s.local_planner.dt_s, bound)
    if not local_plan_is_free(gplanner, states):
        raise ScenarioError(
            "run.excitation: the manoeuvre around the start leaves free space "
            f"(peak offsets {np.round(ref.amplitude, 3).tolist()} m / rad); "
            "lower max_offset_m or max_angle_rad"
        )
    return states, inputs, ref.duration_s
