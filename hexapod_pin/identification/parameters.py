"""A rigid body's 10 inertial parameters, its pseudo-inertia, and the log-Cholesky map that keeps it physical.

Convention (Pinocchio's ``Inertia.toDynamicParameters``), in the body's own frame (for the payload: the platform
frame {M}, origin at the TCP):

    theta = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]      [kg, kg m, kg m^2]

where ``c`` is the centre of gravity and ``I = I_C + m (c^T c 1 - c c^T)`` the inertia about the frame's *origin*
(``I_C`` about the centre of gravity). The servo moments are linear in ``theta``
(:mod:`hexapod_pin.identification.regressor`).

Physical consistency: ``theta`` is the parameter set of some mass distribution with positive density if and only if
the pseudo-inertia

    J = [[Sigma, h], [h^T, m]],   Sigma = 1/2 tr(I) 1 - I  (the second moment of the mass),  h = m c

is positive definite (Wensing, Kim, Slotine 2018). It implies ``m > 0``, a positive definite ``I_C`` and the
strict triangle inequality of its principal moments, which :class:`~hexapod_pin.design.hexapod.RigidBody` requires.

Log-Cholesky parametrisation (Rucker, Wensing 2022): ``J = U U^T`` with

    U = exp(alpha) [[exp(d1), s12, s13, t1], [0, exp(d2), s23, t2], [0, 0, exp(d3), t3], [0, 0, 0, 1]],

``phi = [alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3]``: every real ``phi`` gives a positive definite ``J``, and
every positive definite ``J`` has exactly one ``phi`` (an unconstrained, smooth, one-to-one chart).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_array
from ..design.hexapod import RigidBody
from ..errors import InputError, InputTypeError

#: Names of the 10 parameters, in Pinocchio's order.
PARAMETER_NAMES = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
#: Units of the 10 parameters.
PARAMETER_UNITS = ("kg", "kg m", "kg m", "kg m", "kg m^2", "kg m^2", "kg m^2", "kg m^2", "kg m^2", "kg m^2")
#: Names of the 10 log-Cholesky coordinates.
LOG_CHOLESKY_NAMES = ("alpha", "d1", "d2", "d3", "s12", "s23", "s13", "t1", "t2", "t3")

# Index pairs of the 3 x 3 inertia entries in theta[4:]: I_xx, I_xy, I_yy, I_xz, I_yz, I_zz.
_I_ROWS = np.array([0, 0, 1, 0, 1, 2])
_I_COLS = np.array([0, 1, 1, 2, 2, 2])
_FLIP = np.eye(4)[::-1]


def _parameters(theta: object, name: str = "theta") -> np.ndarray:
    t = as_array(theta, name, (10,))
    if t.shape != (10,):
        raise InputError(f"{name}: expected shape (10,), got {t.shape}")
    return t


def parameters_from_body(body: RigidBody) -> np.ndarray:
    """The 10 parameters ``(10,)`` of ``body`` (its frame, inertia about the origin): see the module docstring."""
    if not isinstance(body, RigidBody):
        raise InputTypeError(f"body: expected a RigidBody, got {type(body).__name__}")
    return np.array(pin.Inertia(float(body.mass), body.com.copy(), body.inertia.copy()).toDynamicParameters())


def inertia_matrix(theta: object) -> np.ndarray:
    """The inertia about the frame's origin ``(3, 3)`` [kg m^2] of parameters ``(10,)``."""
    t = _parameters(theta)
    out = np.zeros((3, 3))
    out[_I_ROWS, _I_COLS] = t[4:]
    out[_I_COLS, _I_ROWS] = t[4:]
    return out


def pseudo_inertia(theta: object) -> np.ndarray:
    """The pseudo-inertia ``J (4, 4)`` of parameters ``(10,)``: positive definite iff they are physical."""
    t = _parameters(theta)
    inertia = inertia_matrix(t)
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = t[1:4]
    J[3, 3] = t[0]
    return J


def parameters_from_pseudo_inertia(J: object) -> np.ndarray:
    """The parameters ``(10,)`` of a symmetric pseudo-inertia ``(4, 4)`` (the inverse of :func:`pseudo_inertia`)."""
    J = as_array(J, "J", (4, 4))
    if J.shape != (4, 4):
        raise InputError(f"J: expected shape (4, 4), got {J.shape}")
    sigma = 0.5 * (J[:3, :3] + J[:3, :3].T)
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.concatenate([[J[3, 3]], J[:3, 3], inertia[_I_ROWS, _I_COLS]])


def is_physical(theta: object) -> bool:
    """Whether parameters ``(10,)`` have a positive definite pseudo-inertia (a Cholesky factorisation exists)."""
    try:
        np.linalg.cholesky(pseudo_inertia(theta))
    except np.linalg.LinAlgError:
        return False
    return True


def _factor(phi: np.ndarray) -> np.ndarray:
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = phi
    U = np.array(
        [
            [np.exp(d1), s12, s13, t1],
            [0.0, np.exp(d2), s23, t2],
            [0.0, 0.0, np.exp(d3), t3],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    return np.exp(alpha) * U


def parameters_from_log_cholesky(phi: object) -> np.ndarray:
    """The physical parameters ``(10,)`` of log-Cholesky coordinates ``phi (10,)`` (any real values)."""
    phi = as_array(phi, "phi", (10,))
    if phi.shape != (10,):
        raise InputError(f"phi: expected shape (10,), got {phi.shape}")
    if np.max(np.abs(phi[:4])) > 300.0:  # exp() would overflow, or underflow to a singular pseudo-inertia
        raise InputError(f"phi: the exponents alpha, d1..d3 must lie in [-300, 300], got {phi[:4]}")
    U = _factor(phi)
    return parameters_from_pseudo_inertia(U @ U.T)


#: The entry of ``U`` each log-Cholesky coordinate sets (``alpha`` scales all of ``U``).
_ENTRIES = ((0, 0), (0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))


def log_cholesky_jacobian(phi: object) -> np.ndarray:
    """``d theta / d phi`` ``(10, 10)`` at log-Cholesky coordinates ``phi (10,)``: with ``J = U U^T``,
    ``dJ = dU U^T + U dU^T`` and ``theta`` linear in ``J``."""
    phi = as_array(phi, "phi", (10,))
    if phi.shape != (10,):
        raise InputError(f"phi: expected shape (10,), got {phi.shape}")
    U = _factor(phi)
    scale = np.exp(phi[0])
    out = np.empty((10, 10))
    for k, (i, j) in enumerate(_ENTRIES):
        if k == 0:
            dU = U
        else:
            dU = np.zeros((4, 4))
            dU[i, j] = scale * (np.exp(phi[k]) if k < 4 else 1.0)
        out[:, k] = parameters_from_pseudo_inertia(dU @ U.T + U @ dU.T)
    return out


def log_cholesky_from_parameters(theta: object) -> np.ndarray:
    """The log-Cholesky coordinates ``(10,)`` of physical parameters ``(10,)``.

    Raises:
        InputError: the parameters are not physical (their pseudo-inertia is not positive definite).
    """
    J = pseudo_inertia(theta)
    try:
        L = np.linalg.cholesky(_FLIP @ J @ _FLIP)  # J = U U^T with U = F L F upper triangular
    except np.linalg.LinAlgError as err:
        raise InputError(
            f"theta: not physical, its pseudo-inertia is not positive definite: {np.asarray(theta)}"
        ) from err
    U = _FLIP @ L @ _FLIP
    scale = U[3, 3]
    V = U / scale
    return np.array(
        [
            np.log(scale),
            np.log(V[0, 0]),
            np.log(V[1, 1]),
            np.log(V[2, 2]),
            V[0, 1],
            V[1, 2],
            V[0, 2],
            V[0, 3],
            V[1, 3],
            V[2, 3],
        ]
    )


def nearest_physical(theta: object, floor: float = 1e-9) -> np.ndarray:
    """Physical parameters near ``theta``: its pseudo-inertia with eigenvalues raised to at least ``floor`` times
    its largest (a starting point for the consistent fit when a least-squares solution is not physical)."""
    J = pseudo_inertia(theta)
    w, Q = np.linalg.eigh(J)
    top = max(float(np.max(np.abs(w))), np.finfo(float).tiny)
    w = np.maximum(w, floor * top)
    return parameters_from_pseudo_inertia((Q * w) @ Q.T)


def body_from_parameters(theta: object, name: str = "payload") -> RigidBody:
    """The :class:`~hexapod_pin.design.hexapod.RigidBody` (centre of gravity, inertia about it) of parameters ``(10,)``.

    Raises:
        InputError: the parameters are not physical (pseudo-inertia not positive definite).
        DesignError: the body is outside the ranges a design accepts (mass, size).
    """
    t = _parameters(theta)
    if not is_physical(t):
        raise InputError(f"theta: not physical, its pseudo-inertia is not positive definite: {t}")
    inertia = pin.Inertia.FromDynamicParameters(t)
    return RigidBody(float(inertia.mass), np.array(inertia.lever), np.array(inertia.inertia), name=name)


__all__ = [
    "LOG_CHOLESKY_NAMES",
    "PARAMETER_NAMES",
    "PARAMETER_UNITS",
    "body_from_parameters",
    "inertia_matrix",
    "is_physical",
    "log_cholesky_from_parameters",
    "log_cholesky_jacobian",
    "nearest_physical",
    "parameters_from_body",
    "parameters_from_log_cholesky",
    "parameters_from_pseudo_inertia",
    "pseudo_inertia",
]
