"""Rotations: Cardan x-y-z angles, their rate map, and SO(3) exponential, vectorised over batches.

Convention (paper, section 3): ``T_IM = Rx(alpha) @ Ry(beta) @ Rz(gamma)`` maps vectors from the
platform frame {M} to the inertial frame {I}. The angular velocity ``omega`` is expressed in {I} and is
related to the angle rates by ``omega = E(phi) @ phi_dot`` with
``E = [e_x, Rx(alpha) e_y, Rx(alpha) Ry(beta) e_z]``; ``det E = cos(beta)``, so the parameterisation is
singular at ``beta = +-90 deg`` (the paper's first kind of singularity).

All functions take a leading batch shape ``(...)``; angles in [rad].

The conversions (Cardan angles to and from rotations, quaternions to and from rotations, the exponential) are
thin checked wrappers of the package's one implementation of each formula, the compiled kernels of
:mod:`hexapod_pin._kernels.rotations` that the tree state, the plant, the controller and the forward kinematics
call too (one compiled loop over the batch: :func:`~hexapod_pin._kernels.rotations.convert_batch`). The numpy
formulas they replaced are the tests' oracles (``tests/rotations_oracle.py``).
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import as_array
from ._kernels.rotations import (
    TO_CARDAN,
    TO_EXP3,
    TO_QUATERNION,
    TO_ROTATION_FROM_CARDAN,
    TO_ROTATION_FROM_QUATERNION,
    convert_batch,
)
from .errors import InputError, SingularityError

#: |cos(beta)| below which the Cardan rate map is treated as singular; beta within ~1e-4 deg of +-90 deg.
CARDAN_SINGULAR_COS = 1e-6


def _convert(kind: int, x: np.ndarray, tail: tuple[int, ...], tail_out: tuple[int, ...]) -> tuple[np.ndarray, float]:
    """``convert_batch`` over the batch of ``x (..., *tail)``: the results ``(..., *tail_out)`` and its return."""
    batch = x.shape[: x.ndim - len(tail)]
    flat = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, math.prod(tail))
    if not flat.flags.writeable:  # one specialisation of the kernel: writable arrays only
        flat = flat.copy()
    out = np.empty((flat.shape[0], math.prod(tail_out)))
    worst = convert_batch(kind, flat, out)
    return out.reshape(batch + tail_out), worst


def _unchecked(x: object, name: str, tail: tuple[int, ...]) -> np.ndarray:
    """``x`` as a float array of trailing shape ``tail`` (an :class:`InputError` else); its values are not checked."""
    a = np.asarray(x, dtype=float)
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail) :] != tail:
        raise InputError(f"{name}: expected shape (..., {', '.join(map(str, tail))}), got {a.shape}")
    return a


def rotation_matrix(angles: np.ndarray) -> np.ndarray:
    """Rotation ``T_IM = Rx(alpha) Ry(beta) Rz(gamma)``.

    Args:
        angles: Cardan angles ``(alpha, beta, gamma)``, shape ``(..., 3)``, [rad].
    Returns:
        Rotation matrices, shape ``(..., 3, 3)``, mapping {M} coordinates to {I} coordinates.
    """
    a = as_array(angles, "angles", (3,))
    return _convert(TO_ROTATION_FROM_CARDAN, a, (3,), (3, 3))[0]


def cardan_angles(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_matrix`: angles with ``beta`` in [-pi/2, pi/2], shape ``(..., 3)`` [rad].

    Raises:
        SingularityError: at ``beta = +-90 deg`` where alpha and gamma are not separable.
    """
    R = as_array(R, "R", (3, 3))
    out, cb = _convert(TO_CARDAN, R, (3, 3), (3,))
    if cb < CARDAN_SINGULAR_COS:
        raise SingularityError("cardan", f"beta = +-90 deg (cos(beta) = {cb:.2e})")
    return out


def angular_velocity_matrix(angles: np.ndarray) -> np.ndarray:
    """``E(phi)`` with ``omega_I = E @ phi_dot``, shape ``(..., 3, 3)``; omega in {I} [rad/s]."""
    a = as_array(angles, "angles", (3,))
    ca, cb = np.cos(a[..., 0]), np.cos(a[..., 1])
    sa, sb = np.sin(a[..., 0]), np.sin(a[..., 1])
    E = np.zeros(a.shape[:-1] + (3, 3))
    E[..., 0, 0] = 1.0
    E[..., 1, 1] = ca
    E[..., 2, 1] = sa
    E[..., 0, 2] = sb
    E[..., 1, 2] = -sa * cb
    E[..., 2, 2] = ca * cb
    return E


def angular_velocity_matrix_dot(angles: np.ndarray, angle_rates: np.ndarray) -> np.ndarray:
    """Time derivative of ``E(phi)`` along ``phi_dot``, shape ``(..., 3, 3)`` [1/s]."""
    a = as_array(angles, "angles", (3,))
    r = as_array(angle_rates, "angle_rates", (3,))
    ca, cb = np.cos(a[..., 0]), np.cos(a[..., 1])
    sa, sb = np.sin(a[..., 0]), np.sin(a[..., 1])
    da, db = r[..., 0], r[..., 1]
    Ed = np.zeros(np.broadcast_shapes(a.shape, r.shape)[:-1] + (3, 3))
    Ed[..., 1, 1] = -sa * da
    Ed[..., 2, 1] = ca * da
    Ed[..., 0, 2] = cb * db
    Ed[..., 1, 2] = -ca * cb * da + sa * sb * db
    Ed[..., 2, 2] = -sa * cb * da - ca * sb * db
    return Ed


def angle_rates_to_omega(angles: np.ndarray, angle_rates: np.ndarray) -> np.ndarray:
    """Angular velocity in {I}, shape ``(..., 3)`` [rad/s], from Cardan angle rates [rad/s]."""
    r = as_array(angle_rates, "angle_rates", (3,))
    return np.einsum("...ij,...j->...i", angular_velocity_matrix(angles), r)


def omega_to_angle_rates(angles: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Cardan angle rates, shape ``(..., 3)`` [rad/s], from the angular velocity in {I} [rad/s].

    Raises:
        SingularityError: at ``beta = +-90 deg``.
    """
    a = as_array(angles, "angles", (3,))
    w = as_array(omega, "omega", (3,))
    cb = np.cos(a[..., 1])
    if np.any(np.abs(cb) < CARDAN_SINGULAR_COS):
        raise SingularityError("cardan", f"beta = +-90 deg (cos(beta) = {float(np.min(np.abs(cb))):.2e})")
    E = angular_velocity_matrix(a)
    return np.linalg.solve(E, w[..., None])[..., 0]


def skew(v: np.ndarray) -> np.ndarray:
    """The paper's tilde tensor: ``skew(a) @ b == cross(a, b)``; shape ``(..., 3)`` -> ``(..., 3, 3)``."""
    v = np.asarray(v, dtype=float)
    S = np.zeros(v.shape + (3,))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def exp_so3(theta: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: rotation by the rotation vector ``theta`` [rad], shape ``(..., 3)`` -> ``(..., 3, 3)``.

    Below 1e-8 rad the series ``sin(x)/x = 1 - x^2/6``, ``(1 - cos x)/x^2 = 1/2 - x^2/24`` (exact in double).
    """
    return _convert(TO_EXP3, _unchecked(theta, "theta", (3,)), (3,), (3, 3))[0]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (size 3) with broadcasting; faster than ``np.cross`` on small batches."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)`` (Pinocchio's order) of rotations ``(..., 3, 3)``, with ``w >= 0``.

    Shepperd's method: the largest of ``w, x, y, z`` is computed from the trace, the others from off-diagonal
    sums, so no branch loses precision.
    """
    return _convert(TO_QUATERNION, _unchecked(R, "R", (3, 3)), (3, 3), (4,))[0]


def matrix_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` of unit quaternions ``(..., 4)`` in Pinocchio's ``(x, y, z, w)`` order."""
    return _convert(TO_ROTATION_FROM_QUATERNION, _unchecked(quat, "quat", (4,)), (4,), (3, 3))[0]
