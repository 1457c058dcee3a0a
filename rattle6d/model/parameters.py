r"""Inertial parameters of the composite body in the conventions rattle6d uses.

Three views of one rigid body, all in the body frame at CM0 (the robot's own
centre of mass, before the payload):

* **named** (the paper's form, Sec. II-A): ``m``, CoM offset ``c = (cx, cy, cz)``
  from CM0 and the inertia tensor *about the CoM*;
* **pi** (Pinocchio's ``Inertia.toDynamicParameters``):
  ``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` with the inertia
  *about the frame origin* CM0. The body wrench is linear in it, ``w = Y(v, a) pi``;
* **log-Cholesky** (Rucker & Wensing 2022, ``pin.LogCholeskyParameters``): any
  real 10-vector maps to a physically consistent body, so an estimator working
  in it can never produce a non-physical one.

The 3-DOF granite model uses the subset ``{m, cx, cy, Izz}`` (named) and
``[m, m cx, m cy, Izz_O]`` (pi), indices :data:`PI_PLANAR_INDEX` of the 10-vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np
import pinocchio as pin

from rattle6d.exceptions import ParameterError
from rattle6d.model.mode import NAMES_6DOF

#: Names of Pinocchio's dynamic parameters (inertia about the origin CM0).
NAMES_PI = ("m", "mcx", "mcy", "mcz", "Ixx_O", "Ixy_O", "Iyy_O", "Ixz_O", "Iyz_O", "Izz_O")
#: Indices of the planar subset [m, m cx, m cy, Izz_O] in the 10-vector pi.
PI_PLANAR_INDEX = (0, 1, 2, 9)
#: Names of the log-Cholesky parameters, in Pinocchio's order.
NAMES_LOG_CHOLESKY = ("alpha", "d1", "d2", "d3", "s12", "s23", "s13", "t1", "t2", "t3")

Parametrisation = Literal["pi", "named", "log_cholesky"]


def _skew(v):
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0)
    )


def _sym_inertia(ixx, iyy, izz, ixy, ixz, iyz):
    return ca.vertcat(
        ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz)
    )


def _pi_from_m_h_inertia_origin(m, h, inertia_origin):
    return ca.vertcat(
        m,
        h[0],
        h[1],
        h[2],
        inertia_origin[0, 0],
        inertia_origin[0, 1],
        inertia_origin[1, 1],
        inertia_origin[0, 2],
        inertia_origin[1, 2],
        inertia_origin[2, 2],
    )


def named_to_pi_expr(theta):
    r"""Map named parameters to Pinocchio's (CasADi expression).

    .. math:: I_O = I_{CM} - m [c]_\times [c]_\times, \quad h = m c

    Args:
        theta: 10-vector ``NAMES_6DOF`` or 4-vector ``NAMES_3DOF``.

    Returns:
        The 10-vector (or the planar 4-vector) ``pi``.
    """
    if theta.shape[0] == 4:
        m, cx, cy, izz = theta[0], theta[1], theta[2], theta[3]
        return ca.vertcat(m, m * cx, m * cy, izz + m * (cx**2 + cy**2))
    m, c = theta[0], theta[1:4]
    inertia_com = _sym_inertia(theta[4], theta[5], theta[6], theta[7], theta[8], theta[9])
    sc = _skew(c)
    return _pi_from_m_h_inertia_origin(m, m * c, inertia_com - m * (sc @ sc))


def pi_to_named_expr(pi_):
    """Inverse of :func:`named_to_pi_expr` (valid for m > 0)."""
    if pi_.shape[0] == 4:
        m = pi_[0]
        cx, cy = pi_[1] / m, pi_[2] / m
        return ca.vertcat(m, cx, cy, pi_[3] - m * (cx**2 + cy**2))
    m = pi_[0]
    c = pi_[1:4] / m
    inertia_origin = _sym_inertia(pi_[4], pi_[6], pi_[9], pi_[5], pi_[7], pi_[8])
    sc = _skew(c)
    i_cm = inertia_origin + m * (sc @ sc)
    return ca.vertcat(m, c, i_cm[0, 0], i_cm[1, 1], i_cm[2, 2], i_cm[0, 1], i_cm[0, 2], i_cm[1, 2])


def log_cholesky_to_pi_expr(eta):
    r"""Map log-Cholesky parameters to Pinocchio's (CasADi expression).

    The pseudo-inertia :math:`J = U U^T` with
    :math:`U = e^{\alpha} [[e^{d_1}, s_{12}, s_{13}, t_1], [0, e^{d_2}, s_{23}, t_2],
    [0, 0, e^{d_3}, t_3], [0, 0, 0, 1]]` is positive definite for every real
    ``eta``, hence a physical body; :math:`J = [[\Sigma, h], [h^T, m]]`,
    :math:`I_O = \mathrm{tr}(\Sigma) I_3 - \Sigma`. Same order as
    ``pin.LogCholeskyParameters``.
    """
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = (eta[i] for i in range(10))
    e = ca.exp(alpha)
    u = e * ca.vertcat(
        ca.horzcat(ca.exp(d1), s12, s13, t1),
        ca.horzcat(0, ca.exp(d2), s23, t2),
        ca.horzcat(0, 0, ca.exp(d3), t3),
        ca.horzcat(0, 0, 0, 1),
    )
    j = u @ u.T
    sigma = j[0:3, 0:3]
    return _pi_from_m_h_inertia_origin(j[3, 3], j[0:3, 3], ca.trace(sigma) * ca.DM.eye(3) - sigma)


def _numeric(fn_expr, n_in: int) -> ca.Function:
    x = ca.SX.sym("x", n_in)
    return ca.Function(fn_expr.__name__.removesuffix("_expr"), [x], [fn_expr(x)])


_NAMED_TO_PI = {n: _numeric(named_to_pi_expr, n) for n in (4, 10)}
_PI_TO_NAMED = {n: _numeric(pi_to_named_expr, n) for n in (4, 10)}
_LOG_CHOLESKY_TO_PI = _numeric(log_cholesky_to_pi_expr, 10)


def to_pi_expr(theta, parametrisation: Parametrisation):
    """Pinocchio parameters from ``theta`` in the given parametrisation (CasADi)."""
    if parametrisation == "pi":
        return theta
    if parametrisation == "named":
        return named_to_pi_expr(theta)
    if parametrisation == "log_cholesky":
        return log_cholesky_to_pi_expr(theta)
    raise ParameterError(
        f"unknown parametrisation {parametrisation!r}; allowed: pi, named, log_cholesky"
    )


@dataclass(frozen=True, eq=False)
class InertialParameters:
    """A physical rigid body: mass, CoM offset from CM0, inertia about the CoM.

    Attributes:
        mass_kg: Mass m [kg], > 0.
        com_body_m: CoM offset c from CM0 in the body frame [m], shape (3,).
        inertia_com_kgm2: Inertia tensor about the CoM in body axes [kg m^2], (3, 3),
            symmetric positive definite and obeying the triangle inequality.
    """

    mass_kg: float
    com_body_m: np.ndarray
    inertia_com_kgm2: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_kg", float(self.mass_kg))
        com = np.array(self.com_body_m, dtype=float).reshape(3)
        inertia = np.array(self.inertia_com_kgm2, dtype=float).reshape(3, 3)
        com.setflags(write=False)
        inertia.setflags(write=False)
        object.__setattr__(self, "com_body_m", com)
        object.__setattr__(self, "inertia_com_kgm2", inertia)
        check_physical(self.mass_kg, inertia, where="inertial parameters")

    # ---- constructors -------------------------------------------------------------
    @classmethod
    def from_pin_inertia(cls, inertia: pin.Inertia) -> InertialParameters:
        """From a ``pin.Inertia`` expressed in the body frame at CM0."""
        return cls(inertia.mass, inertia.lever.copy(), inertia.inertia.copy())

    @classmethod
    def from_dynamic_parameters(cls, pi_: np.ndarray) -> InertialParameters:
        """From Pinocchio's 10 dynamic parameters (inertia about CM0)."""
        pi_ = _as_vector(pi_, 10, "dynamic parameters")
        if not pi_[0] > 0:
            raise ParameterError(f"dynamic parameters: mass must be > 0, got {pi_[0]:g}")
        return cls.from_pin_inertia(pin.Inertia.FromDynamicParameters(pi_))

    @classmethod
    def from_named(cls, theta: np.ndarray) -> InertialParameters:
        """From the named 10-vector ``NAMES_6DOF``."""
        theta = _as_vector(theta, 10, "named parameters")
        ixx, iyy, izz, ixy, ixz, iyz = theta[4:]
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return cls(theta[0], theta[1:4], inertia)

    @classmethod
    def from_log_cholesky(cls, eta: np.ndarray) -> InertialParameters:
        """From log-Cholesky parameters (always a physical body)."""
        eta = _as_vector(eta, 10, "log-Cholesky parameters")
        return cls.from_dynamic_parameters(np.asarray(_LOG_CHOLESKY_TO_PI(eta)).ravel())

    # ---- views --------------------------------------------------------------------
    def to_pin_inertia(self) -> pin.Inertia:
        """As a ``pin.Inertia`` in the body frame at CM0."""
        return pin.Inertia(self.mass_kg, self.com_body_m.copy(), self.inertia_com_kgm2.copy())

    def dynamic_parameters(self) -> np.ndarray:
        """Pinocchio's 10-vector ``[m, m c, I_O]`` (inertia about CM0)."""
        return self.to_pin_inertia().toDynamicParameters()

    def named(self) -> np.ndarray:
        """The named 10-vector in the order :data:`NAMES_6DOF`."""
        i = self.inertia_com_kgm2
        return np.array(
            [self.mass_kg, *self.com_body_m, i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        )

    def planar(self) -> np.ndarray:
        """The 3-DOF named subset ``[m, cx, cy, Izz]`` (Izz about the CoM)."""
        return self.named()[[0, 1, 2, 6]]

    def planar_dynamic_parameters(self) -> np.ndarray:
        """The 3-DOF Pinocchio subset ``[m, m cx, m cy, Izz_O]``."""
        return self.dynamic_parameters()[list(PI_PLANAR_INDEX)]

    def as_dict(self) -> dict[str, float]:
        """Named parameters keyed by :data:`NAMES_6DOF` (SI units)."""
        return dict(zip(NAMES_6DOF, map(float, self.named()), strict=True))

    def log_cholesky(self) -> np.ndarray:
        r"""Log-Cholesky parameters ``eta`` with ``log_cholesky_to_pi(eta) == pi``.

        Factor the pseudo-inertia :math:`J = U U^T` (U upper triangular) by a
        Cholesky factorisation of the index-reversed matrix.
        """
        pseudo = self.to_pin_inertia().toPseudoInertia().toMatrix()
        rev = pseudo[::-1, ::-1]
        lower = np.linalg.cholesky(rev)
        u = lower[::-1, ::-1]
        alpha = np.log(u[3, 3])
        un = u / u[3, 3]
        return np.array(
            [
                alpha,
                np.log(un[0, 0]),
                np.log(un[1, 1]),
                np.log(un[2, 2]),
                un[0, 1],
                un[1, 2],
                un[0, 2],
                un[0, 3],
                un[1, 3],
                un[2, 3],
            ]
        )

    def expressed(self, parametrisation: Parametrisation, planar: bool = False) -> np.ndarray:
        """This body as the vector a dynamics Function of that parametrisation takes."""
        if planar:
            if parametrisation == "pi":
                return self.planar_dynamic_parameters()
            if parametrisation == "named":
                return self.planar()
            raise ParameterError(
                f"the 3-DOF model takes parametrisation 'pi' or 'named', got {parametrisation!r}"
            )
        return {
            "pi": self.dynamic_parameters,
            "named": self.named,
            "log_cholesky": self.log_cholesky,
        }[parametrisation]()

    def combined(self, other: InertialParameters) -> InertialParameters:
        """The rigid composite of two bodies given in the same frame."""
        return InertialParameters.from_pin_inertia(self.to_pin_inertia() + other.to_pin_inertia())

    def __repr__(self) -> str:
        d = self.as_dict()
        return "InertialParameters(" + ", ".join(f"{k}={v:.6g}" for k, v in d.items()) + ")"


def pi_to_named(pi_: np.ndarray) -> np.ndarray:
    """Named parameters from Pinocchio's (10 -> 10, or planar 4 -> 4); m must be > 0."""
    pi_ = np.asarray(pi_, dtype=float).ravel()
    if pi_.shape[0] not in (4, 10):
        raise ParameterError(f"dynamic parameters must have 4 or 10 entries, got {pi_.shape[0]}")
    return np.asarray(_PI_TO_NAMED[pi_.shape[0]](pi_)).ravel()


def named_to_pi(theta: np.ndarray) -> np.ndarray:
    """Pinocchio parameters from named ones (10 -> 10, or planar 4 -> 4)."""
    theta = np.asarray(theta, dtype=float).ravel()
    if theta.shape[0] not in (4, 10):
        raise ParameterError(f"named parameters must have 4 or 10 entries, got {theta.shape[0]}")
    return np.asarray(_NAMED_TO_PI[theta.shape[0]](theta)).ravel()


def check_physical(mass_kg: float, inertia_com_kgm2: np.ndarray, where: str) -> None:
    """Raise :class:`ParameterError` unless (m, I_CM) is a real rigid body.

    Args:
        mass_kg: Mass; must be finite and > 0.
        inertia_com_kgm2: Inertia about the CoM; symmetric, positive definite, and
            its principal moments obey the triangle inequality ``I1 + I2 >= I3``.
        where: Name of what is checked, for the message (file and element).
    """
    inertia = np.asarray(inertia_com_kgm2, dtype=float)
    if not np.isfinite(mass_kg) or not np.all(np.isfinite(inertia)):
        raise ParameterError(f"{where}: mass and inertia must be finite")
    if not mass_kg > 0:
        raise ParameterError(f"{where}: mass must be > 0 kg, got {mass_kg:g}")
    if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        raise ParameterError(f"{where}: inertia tensor must be symmetric")
    eig = np.linalg.eigvalsh(inertia)
    if not eig[0] > 0:
        raise ParameterError(
            f"{where}: inertia about the CoM must be positive definite, "
            f"got principal moments {np.array2string(eig, precision=6)} kg m^2"
        )
    tol = 1e-9 * eig[2]
    if eig[0] + eig[1] < eig[2] - tol:
        raise ParameterError(
            f"{where}: principal moments {np.array2string(eig, precision=6)} kg m^2 violate "
            "the triangle inequality I1 + I2 >= I3"
        )


def _as_vector(x, n: int, what: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).ravel()
    if arr.shape[0] != n:
        raise ParameterError(f"{what} must have {n} entries, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{what} must be finite, got {arr}")
    return arr
