r"""Unconstrained coordinates of the inertial parameters in which the EKF filters.

Every real vector ``eta`` of these coordinates is a physical rigid body, so the
estimate can never leave the set of real bodies (positive mass, inertia about the
CoM positive definite, triangle inequality) and the filter never needs a reset
(the RATTLE authors' estimator reset it on bad values).

6-DOF (``mode="iss"``): the full coordinate vector is

.. math::
    \xi = [\log m,\ c_x, c_y, c_z,\ d_1, d_2, d_3,\ l_{21}, l_{31}, l_{32}], \qquad
    \Sigma_{CM} = L L^T,\ L = \begin{bmatrix} e^{d_1} & 0 & 0 \\ l_{21} & e^{d_2} & 0 \\
    l_{31} & l_{32} & e^{d_3} \end{bmatrix},\qquad I_{CM} = \mathrm{tr}(\Sigma_{CM}) I_3 -
    \Sigma_{CM},

with :math:`\Sigma_{CM}` the second-moment (covariance) matrix of the mass
distribution about the CoM. :math:`\Sigma_{CM} \succ 0` is exactly "positive
definite inertia obeying the (strict) triangle inequality", so together with
:math:`m = e^{\xi_0} > 0` this is the same set of bodies as the log-Cholesky
parametrisation of the pseudo-inertia (Rucker & Wensing 2022), but split by
physical meaning so that a *subset* can be estimated: ``m`` <-> ``log m``,
``cx, cy, cz`` <-> ``c``, the principal triple ``Ixx, Iyy, Izz`` <->
``d1, d2, d3`` and the products ``Ixy, Ixz, Iyz`` <-> ``l21, l31, l32``
(inertia entries come in these two groups; others are held at the reference).

3-DOF (``mode="granite"``): :math:`\xi = [\log m, c_x, c_y, \log I_{zz}]`; any
``Izz > 0`` is the planar restriction of some real body.

Non-estimated coordinates are held at the reference body's values (the prior).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.model.parameters import InertialParameters, named_to_pi_expr

#: Coordinate names, 6-DOF and 3-DOF (same order as the named parameters they stand for).
COORDINATE_NAMES_6DOF = ("log_m", "cx", "cy", "cz", "d1", "d2", "d3", "l21", "l31", "l32")
COORDINATE_NAMES_3DOF = ("log_m", "cx", "cy", "log_Izz")
_INERTIA_GROUPS = (("Ixx", "Iyy", "Izz"), ("Ixy", "Ixz", "Iyz"))


def _named_from_xi_expr(mode: ModeSpec, xi):
    """Named parameters (``NAMES_6DOF`` or ``NAMES_3DOF``) from full coordinates."""
    if mode.planar:
        return ca.vertcat(ca.exp(xi[0]), xi[1], xi[2], ca.exp(xi[3]))
    low = ca.vertcat(
        ca.horzcat(ca.exp(xi[4]), 0, 0),
        ca.horzcat(xi[7], ca.exp(xi[5]), 0),
        ca.horzcat(xi[8], xi[9], ca.exp(xi[6])),
    )
    sigma = low @ low.T
    inertia = ca.trace(sigma) * ca.DM.eye(3) - sigma
    return ca.vertcat(
        ca.exp(xi[0]),
        xi[1],
        xi[2],
        xi[3],
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    )


def _xi_from_named(mode: ModeSpec, named: np.ndarray) -> np.ndarray:
    if mode.planar:
        return np.array([np.log(named[0]), named[1], named[2], np.log(named[3])])
    ixx, iyy, izz, ixy, ixz, iyz = named[4:]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    sigma = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    low = np.linalg.cholesky(sigma)
    return np.array(
        [np.log(named[0]), *named[1:4], *np.log(np.diag(low)), low[1, 0], low[2, 0], low[2, 1]]
    )


class ParameterCoordinates:
    """Map between the filter's coordinates ``eta`` (a subset of ``xi``) and bodies.

    Args:
        mode: 6-DOF (10 named parameters) or 3-DOF (``m, cx, cy, Izz``).
        estimated: Names of the estimated parameters (subset of the mode's named
            set; in 6-DOF the inertia entries go by groups ``Ixx, Iyy, Izz`` and
            ``Ixy, Ixz, Iyz``).
        reference: Body that fixes the coordinates not estimated (usually the prior).

    Attributes:
        names: Estimated named parameters, in the mode's canonical order.
        coordinate_names: Names of the entries of ``eta``.
        size: Length of ``eta``.
        named_names: Names of the full named vector (``NAMES_6DOF`` / ``NAMES_3DOF``).
        to_named_fn: CasADi ``eta -> named`` (full named vector of the mode).
        named_jacobian_fn: CasADi ``eta -> d named / d eta``.
    """

    def __init__(
        self, mode: ModeSpec | str, estimated: Sequence[str], reference: InertialParameters
    ):
        mode = mode_spec(mode)
        self.mode = mode
        self.named_names = mode.parameter_names
        unknown = [n for n in estimated if n not in self.named_names]
        if unknown:
            raise EstimationError(
                f"cannot estimate {unknown} in mode {mode.name!r}; "
                f"allowed: {', '.join(self.named_names)}"
            )
        if not estimated:
            raise EstimationError("estimated parameter list is empty; name at least one")
        chosen = set(estimated)
        if not mode.planar:
            for group in _INERTIA_GROUPS:
                hit = chosen.intersection(group)
                if hit and len(hit) != 3:
                    raise EstimationError(
                        f"6-DOF inertia entries are estimated by groups {group}; got only "
                        f"{sorted(hit)} (estimate all three or none)"
                    )
        self.index = tuple(i for i, n in enumerate(self.named_names) if n in chosen)
        self.names = tuple(self.named_names[i] for i in self.index)
        names = COORDINATE_NAMES_3DOF if mode.planar else COORDINATE_NAMES_6DOF
        self.coordinate_names = tuple(names[i] for i in self.index)
        self.size = len(self.index)
        self.reference = reference
        self._xi_ref = _xi_from_named(mode, self._named_of(reference))

        eta = ca.SX.sym("eta", self.size)
        named = _named_from_xi_expr(mode, self._xi_expr(eta))
        self.to_named_fn = ca.Function("eta_to_named", [eta], [named], ["eta"], ["named"])
        jac = ca.densify(ca.jacobian(named, eta))
        self.named_jacobian_fn = ca.Function("eta_to_named_jacobian", [eta], [jac], ["eta"], ["J"])
        both = ca.Function("eta_to_named_and_jacobian", [eta], [named, jac.T])  # J^T: column-major
        self._eta_in = np.zeros(self.size)
        self._named_out = np.zeros(len(self.named_names))
        self._jac_out = np.zeros((len(self.named_names), self.size))
        self._both = both.buffer()
        self._both[0].set_arg(0, memoryview(self._eta_in))
        self._both[0].set_res(0, memoryview(self._named_out))
        self._both[0].set_res(1, memoryview(self._jac_out))

    # ---- symbolic ---------------------------------------------------------------------
    def _xi_expr(self, eta):
        entries = [float(v) for v in self._xi_ref]
        for k, i in enumerate(self.index):
            entries[i] = eta[k]
        return ca.vertcat(*entries)

    def to_pi_expr(self, eta):
        """Pinocchio parameters (10-vector, or planar 4-vector) of ``eta`` (CasADi)."""
        return named_to_pi_expr(_named_from_xi_expr(self.mode, self._xi_expr(eta)))

    # ---- numeric ------------------------------------------------------------------------
    def _named_of(self, body: InertialParameters) -> np.ndarray:
        return self.mode.named_vector(body)

    def from_parameters(self, body: InertialParameters) -> np.ndarray:
        """Coordinates ``eta`` of a body (its non-estimated entries are ignored)."""
        return _xi_from_named(self.mode, self._named_of(body))[list(self.index)]

    def to_named(self, eta: np.ndarray) -> np.ndarray:
        """Full named vector of the mode (``NAMES_6DOF`` or ``NAMES_3DOF``)."""
        return np.asarray(self.to_named_fn(eta)).ravel()

    def named_and_jacobian(self, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`to_named` and :meth:`named_jacobian` in one call, through a buffer."""
        self._eta_in[:] = eta
        self._both[1]()
        return self._named_out.copy(), self._jac_out.copy()

    def named_jacobian(self, eta: np.ndarray) -> np.ndarray:
        """``d named / d eta`` (rows: the mode's named vector, columns: ``eta``)."""
        return np.asarray(self.named_jacobian_fn(eta))

    def to_parameters(self, eta: np.ndarray) -> InertialParameters:
        """The body of ``eta``.

        3-DOF: the out-of-plane inertia is unobservable, so the 3-D body is built
        from second moments about the CoM: ``Sxx + Syy = Izz`` split in the
        reference's ratio, ``Szz`` from the reference, no products of inertia
        (a real body for every ``Izz > 0``); ``cz`` from the reference.
        """
        named = self.to_named(eta)
        if not self.mode.planar:
            return InertialParameters.from_named(named)
        ref = self.reference.inertia_com_kgm2
        sigma_ref = 0.5 * np.trace(ref) - np.diag(ref)
        sigma_ref = np.clip(sigma_ref, 1e-12, None)
        share = sigma_ref[0] / (sigma_ref[0] + sigma_ref[1])
        sigma = np.array([share * named[3], (1 - share) * named[3], sigma_ref[2]])
        inertia = np.diag(sigma.sum() - sigma)
        com = np.array([named[1], named[2], self.reference.com_body_m[2]])
        return InertialParameters(named[0], com, inertia)

    def covariance_from_named_std(self, body: InertialParameters, std: Sequence[float]):
        """Coordinates covariance equivalent (to first order) to per-parameter std.

        Args:
            body: Linearisation point.
            std: Standard deviation of each estimated named parameter (``self.names``).

        Returns:
            ``J^{-1} diag(std^2) J^{-T}`` with ``J = d named_subset / d eta``.
        """
        std = np.asarray(std, dtype=float).ravel()
        if std.shape[0] != self.size or not np.all(np.isfinite(std)) or np.any(std < 0):
            raise EstimationError(
                f"need {self.size} finite standard deviations >= 0 for {self.names}, got {std}"
            )
        jac = self.named_jacobian(self.from_parameters(body))[list(self.index), :]
        jinv = np.linalg.inv(jac)
        return jinv @ np.diag(std**2) @ jinv.T

    def named_covariance(self, eta: np.ndarray, cov_eta: np.ndarray) -> np.ndarray:
        """Delta-method covariance of the full named vector: ``J P J^T``."""
        jac = self.named_jacobian(eta)
        return jac @ cov_eta @ jac.T
