"""Localization sensor: noisy pose and twist of CM0 at a fixed rate, with dropouts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.sim.settings import SensorSettings


@dataclass(frozen=True, eq=False)
class Measurement:
    """One localization sample.

    Attributes:
        time_s: Sample time [s].
        state: Measured state of CM0 in rattle6d's layout (``[p_world, q_xyzw, v_body,
            w_body]`` or ``[x, y, yaw, vx_body, vy_body, wz]``); NaN when lost.
        valid: False when the sample was dropped (then ``state`` is all NaN).
        twist_slice: Where the body twist sits in ``state``.
    """

    time_s: float
    state: np.ndarray
    valid: bool
    twist_slice: slice

    @property
    def twist_body(self) -> np.ndarray:
        """Measured body twist at CM0 (``[v, w]`` or ``[vx, vy, wz]``)."""
        return self.state[self.twist_slice]


class LocalizationSensor:
    """Adds Gaussian noise to the true CM0 state; drops samples at random."""

    def __init__(self, settings: SensorSettings, mode: ModeSpec | str, rng: np.random.Generator):
        mode = mode_spec(mode)
        self.settings = settings
        self.mode = mode
        self.rng = rng
        # A separate stream for dropouts, so that turning them on keeps the noise draws.
        self.dropout_rng = np.random.default_rng(rng.integers(2**63))
        self.twist_slice = mode.twist
        self.twist_std = mode.axis_values(
            settings.velocity_noise_std_mps, settings.angular_rate_noise_std_radps
        )

    def measure(self, time_s: float, x_true: np.ndarray) -> Measurement:
        """A sample of the true state ``x_true``."""
        s = self.settings
        lost = s.dropout_probability > 0 and self.dropout_rng.random() < s.dropout_probability
        lost = lost or any(start <= time_s < start + length for start, length in s.outages)
        x = np.array(x_true, dtype=float)
        if self.mode.planar:
            x[0:2] += s.position_noise_std_m * self.rng.standard_normal(2)
            x[2] += s.attitude_noise_std_rad * self.rng.standard_normal()
        else:
            x[0:3] += s.position_noise_std_m * self.rng.standard_normal(3)
            dtheta = s.attitude_noise_std_rad * self.rng.standard_normal(3)
            quat = pin.Quaternion(x[6], x[3], x[4], x[5]) * pin.Quaternion(pin.exp3(dtheta))
            quat.normalize()
            x[3:7] = quat.coeffs()
        x[self.twist_slice] += self.twist_std * self.rng.standard_normal(self.twist_std.shape[0])
        if lost:
            x[:] = np.nan
        return Measurement(float(time_s), x, not lost, self.twist_slice)
