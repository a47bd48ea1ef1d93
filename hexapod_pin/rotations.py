"""Rotations: Cardan x-y-z angles, their rate map, and SO(3) exponential, vectorised over batches.

Convention (paper, section 3): ``T_IM = Rx(alpha) @ Ry(beta) @ Rz(gamma)`` maps vectors from the
platform frame {M} to the inertial frame {I}. The angular velocity ``omega`` is expressed in {I} and is
related to the angle rates by ``omega = E(phi) @ phi_dot`` with
``E = [e_x, Rx(alpha) e_y, Rx(alpha) Ry(beta) e_z]``; ``det E = cos(beta)``, so the parameterisation is
singular at ``beta = +-90 deg`` (the paper's first kind of singularity).

All functions take a leading batch shape ``(...)``; angles in [rad].
"""

from __future__ import annotations

import numpy as np

from ._checks import as_array
from .errors import SingularityError

#: |cos(beta)| below which the Cardan rate map is treated as singular; beta within ~1e-4 deg of +-90 deg.
CARDAN_SINGULAR_COS = 1e-6


def rotation_matrix(angles: np.ndarray) -> np.ndarray:
    """Rotation ``T_IM = Rx(alpha) Ry(beta) Rz(gamma)``.

    Args:
        angles: Cardan angles ``(alpha, beta, gamma)``, shape ``(..., 3)``, [rad].
    Returns:
        Rotation matrices, shape ``(..., 3, 3)``, mapping {M} coordinates to {I} coordinates.
    """
    a = as_array(angles, "angles", (3,))
    ca, cb, cg = np.cos(a[..., 0]), np.cos(a[..., 1]), np.cos(a[..., 2])
    sa, sb, sg = np.sin(a[..., 0]), np.sin(a[..., 1]), np.sin(a[..., 2])
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = cb * cg
    R[..., 0, 1] = -cb * sg
    R[..., 0, 2] = sb
    R[..., 1, 0] = ca * sg + sa * sb * cg
    R[..., 1, 1] = ca * cg - sa * sb * sg
    R[..., 1, 2] = -sa * cb
    R[..., 2, 0] = sa * sg - ca * sb * cg
    R[..., 2, 1] = sa * cg + ca * sb * sg
    R[..., 2, 2] = ca * cb
    return R


def cardan_angles(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_matrix`: angles with ``beta`` in [-pi/2, pi/2], shape ``(..., 3)`` [rad].

    Raises:
        SingularityError: at ``beta = +-90 deg`` where alpha and gamma are not separable.
    """
    R = as_array(R, "R", (3, 3))
    cb = np.hypot(R[..., 0, 0], R[..., 0, 1])
    if np.any(cb < CARDAN_SINGULAR_COS):
        raise SingularityError("cardan", f"beta = +-90 deg (cos(beta) = {float(np.min(cb)):.2e})")
    out = np.empty(R.shape[:-2] + (3,))
    out[..., 0] = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    out[..., 1] = np.arctan2(R[..., 0, 2], cb)
    out[..., 2] = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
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
    """Rodrigues' formula: rotation by the rotation vector ``theta`` [rad], shape ``(..., 3)`` -> ``(..., 3, 3)``."""
    theta = np.asarray(theta, dtype=float)
    angle = np.linalg.norm(theta, axis=-1)[..., None, None]
    K = skew(theta)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    # Taylor series below 1e-8 rad: sin(x)/x = 1 - x^2/6, (1 - cos x)/x^2 = 1/2 - x^2/24, exact in double.
    c1 = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    c2 = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + c1 * K + c2 * (K @ K)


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
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    d = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    k = np.argmax(d, axis=-1)
    q = np.empty((*R.shape[:-2], 4))  # (w, x, y, z) during the computation
    s = np.sqrt(np.maximum(1.0 + 2.0 * np.take_along_axis(d, k[..., None], -1)[..., 0] - tr, 0.0)) * 2.0
    r21, r12 = R[..., 2, 1], R[..., 1, 2]
    r02, r20 = R[..., 0, 2], R[..., 2, 0]
    r10, r01 = R[..., 1, 0], R[..., 0, 1]
    if np.all(k == 0):  # the usual case (rotations within 90 deg of identity): one branch, no masking
        q = np.stack([0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s], -1)
    else:
        cases = [
            np.stack([0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s], -1),
            np.stack([(r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s], -1),
            np.stack([(r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s], -1),
            np.stack([(r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s], -1),
        ]
        with np.errstate(invalid="ignore", divide="ignore"):
            for j, c in enumerate(cases):
                q = np.where((k == j)[..., None], c, q)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0.0, -q, q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def matrix_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` of unit quaternions ``(..., 4)`` in Pinocchio's ``(x, y, z, w)`` order."""
    x, y, z, w = (np.asarray(quat, dtype=float)[..., i] for i in range(4))
    R = np.empty(np.shape(x) + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R
