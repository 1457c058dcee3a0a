r"""The two modes of the robot as data: sizes, state slices, parameter names.

The 3-DOF granite mode is the planar reduction of the 6-DOF ISS mode (paper
Sec. II-A): same body, a planar root joint, the parameter subset
:math:`\{m, c_x, c_y, I_{zz}\}`. Everything that differs between the two is a
field of :class:`ModeSpec`; code asks the spec (``mode.nx``, ``mode.twist``,
``mode.wrench_axes``) instead of testing a mode name, and branches only on
``mode.planar`` where the mathematics differ (yaw angle versus quaternion).

State layouts (body frame at CM0):

* ISS: ``x = [p_world (3), q_xyzw (4), v_body (3), w_body (3)]`` (Pinocchio's
  free-flyer ``(q, v)``), input ``u = [f_body (3), tau_body (3)]``;
* granite: ``x = [x, y, yaw, vx_body, vy_body, wz]`` (the planar joint's ``v``),
  input ``u = [fx_body, fy_body, tau_z]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rattle6d.exceptions import ParameterError

ModeName = Literal["granite", "iss"]

#: Names of the 6-DOF parameter set (paper's form; inertia about the CoM).
NAMES_6DOF = ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
#: Names of the 3-DOF parameter set (paper's theta = {m, cx, cy, Izz}).
NAMES_3DOF = ("m", "cx", "cy", "Izz")


@dataclass(frozen=True, eq=False)
class ModeSpec:
    """Everything that distinguishes the 3-DOF and the 6-DOF mode.

    Attributes:
        name: ``"granite"`` (3-DOF table) or ``"iss"`` (6-DOF free flight).
        planar: Whether the root joint is planar (yaw angle, no quaternion).
        nx: State size; ndx: tangent size; nu: input (wrench) size.
        n_lin: Translational degrees of freedom (2 or 3).
        n_ang: Rotational degrees of freedom (1 or 3).
        position, attitude, velocity, angular_velocity: Slices of the state.
        twist: Slice of the body twist ``[v_body, w_body]`` in the state.
        wrench_axes: Indices of the mode's wrench in the 6-vector ``[f (3), tau (3)]``.
        parameter_names: Named parameters of the mode (inertia about the CoM).
        moments: Slice of the diagonal moments of inertia in the named vector.
        default_info_weights: Relative information weights per parameter of the RATTLE
            authors' implementation (parameters not named weigh 0).
    """

    name: ModeName
    planar: bool
    nx: int
    ndx: int
    nu: int
    n_lin: int
    n_ang: int
    position: slice
    attitude: slice
    velocity: slice
    angular_velocity: slice
    twist: slice
    wrench_axes: tuple[int, ...]
    parameter_names: tuple[str, ...]
    moments: slice
    default_info_weights: tuple[tuple[str, float], ...]

    @property
    def nv(self) -> int:
        """Size of the body twist (= of the wrench)."""
        return self.n_lin + self.n_ang

    @property
    def default_estimated(self) -> tuple[str, ...]:
        """Parameters estimated when a scenario names none: all of the mode's."""
        return self.parameter_names

    @property
    def ntheta(self) -> int:
        """Number of named parameters of the mode (4 or 10)."""
        return len(self.parameter_names)

    def wrench(self, force_body: np.ndarray, torque_body: np.ndarray) -> np.ndarray:
        """The mode's wrench vector from 3-D force and torque (fx, fy, tau_z on granite)."""
        full = np.concatenate([np.asarray(force_body, float), np.asarray(torque_body, float)])
        return full[list(self.wrench_axes)]

    def axis_values(self, linear: float, angular: float) -> np.ndarray:
        """A per-axis vector of the twist / wrench layout: ``linear`` then ``angular``."""
        return np.array([linear] * self.n_lin + [angular] * self.n_ang, dtype=float)

    def parameter_indices(self, names) -> list[int]:
        """Indices of ``names`` in :attr:`parameter_names`."""
        index = {n: i for i, n in enumerate(self.parameter_names)}
        unknown = [n for n in names if n not in index]
        if unknown:
            raise ParameterError(
                f"parameters {unknown} do not exist in the {self.name} mode; allowed: "
                f"{', '.join(self.parameter_names)}"
            )
        return [index[n] for n in names]

    def named_vector(self, body) -> np.ndarray:
        """The mode's named parameter vector of an ``InertialParameters`` body."""
        return body.planar() if self.planar else body.named()

    def __repr__(self) -> str:
        return f"ModeSpec({self.name!r})"

    def __str__(self) -> str:
        return self.name

    def __reduce__(self):
        # the two specs are singletons: unpickling (worker processes) must give them back
        return mode_spec, (self.name,)


GRANITE = ModeSpec(
    name="granite",
    planar=True,
    nx=6,
    ndx=6,
    nu=3,
    n_lin=2,
    n_ang=1,
    position=slice(0, 2),
    attitude=slice(2, 3),
    velocity=slice(3, 5),
    angular_velocity=slice(5, 6),
    twist=slice(3, 6),
    wrench_axes=(0, 1, 5),
    parameter_names=NAMES_3DOF,
    moments=slice(3, 4),
    default_info_weights=(("m", 30.0), ("cx", 3.0), ("cy", 3.0), ("Izz", 10.0)),
)

ISS = ModeSpec(
    name="iss",
    planar=False,
    nx=13,
    ndx=12,
    nu=6,
    n_lin=3,
    n_ang=3,
    position=slice(0, 3),
    attitude=slice(3, 7),
    velocity=slice(7, 10),
    angular_velocity=slice(10, 13),
    twist=slice(7, 13),
    wrench_axes=(0, 1, 2, 3, 4, 5),
    parameter_names=NAMES_6DOF,
    moments=slice(4, 7),
    default_info_weights=(("m", 50.0), ("Ixx", 20.0), ("Iyy", 20.0), ("Izz", 20.0)),
)

#: The modes by name.
MODES: dict[str, ModeSpec] = {"granite": GRANITE, "iss": ISS}


def mode_spec(mode: str | ModeSpec) -> ModeSpec:
    """The :class:`ModeSpec` of a mode given by name or spec.

    Raises:
        ParameterError: Unknown mode name.
    """
    if isinstance(mode, ModeSpec):
        return mode
    try:
        return MODES[mode]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown mode {mode!r}; allowed: {', '.join(MODES)}") from None
