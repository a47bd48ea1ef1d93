"""Numpy oracles of the rotation formulas, the twins of the compiled kernels (:mod:`hexapod_pin._kernels.rotations`):
the same formulas written with batched numpy, for the tests only.

The package computes each conversion once, compiled (the kernels, and :mod:`hexapod_pin.rotations`' public
functions that wrap them); these are the numpy versions :mod:`hexapod_pin.rotations` had before, kept to hold the
kernels against (Pinocchio's ``exp3``, ``log3`` and ``rpy`` are the independent references).
"""

from __future__ import annotations

import numpy as np

from hexapod_pin.rotations import CARDAN_SINGULAR_COS, skew


def rotation_matrix(angles) -> np.ndarray:
    """``R = Rx(alpha) Ry(beta) Rz(gamma)`` ``(..., 3, 3)`` of Cardan angles ``(..., 3)`` [rad]."""
    a = np.asarray(angles, dtype=float)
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


def cardan_angles(R) -> np.ndarray:
    """The Cardan angles ``(..., 3)`` of rotations ``(..., 3, 3)``, ``beta`` in [-pi/2, pi/2]; ``ValueError`` at
    ``beta = +-90 deg``."""
    R = np.asarray(R, dtype=float)
    cb = np.hypot(R[..., 0, 0], R[..., 0, 1])
    if np.any(cb < CARDAN_SINGULAR_COS):
        raise ValueError("cardan: beta = +-90 deg")
    out = np.empty(R.shape[:-2] + (3,))
    out[..., 0] = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    out[..., 1] = np.arctan2(R[..., 0, 2], cb)
    out[..., 2] = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return out


def exp_so3(theta) -> np.ndarray:
    """Rodrigues' formula ``(..., 3)`` -> ``(..., 3, 3)``, with the series below 1e-8 rad."""
    theta = np.asarray(theta, dtype=float)
    angle = np.linalg.norm(theta, axis=-1)[..., None, None]
    K = skew(theta)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    c1 = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    c2 = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + c1 * K + c2 * (K @ K)


def quaternion_from_matrix(R) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)``, ``w >= 0``, of rotations ``(..., 3, 3)`` (Shepperd's method, masked)."""
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    d = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    k = np.argmax(d, axis=-1)
    s = np.sqrt(np.maximum(1.0 + 2.0 * np.take_along_axis(d, k[..., None], -1)[..., 0] - tr, 0.0)) * 2.0
    r21, r12 = R[..., 2, 1], R[..., 1, 2]
    r02, r20 = R[..., 0, 2], R[..., 2, 0]
    r10, r01 = R[..., 1, 0], R[..., 0, 1]
    cases = [  # (w, x, y, z) for each largest component
        np.stack([0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s], -1),
        np.stack([(r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s], -1),
        np.stack([(r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s], -1),
        np.stack([(r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s], -1),
    ]
    q = cases[0]
    for j, c in enumerate(cases):
        q = np.where((k == j)[..., None], c, q)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0.0, -q, q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def matrix_from_quaternion(quat) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` of unit quaternions ``(..., 4)`` in ``(x, y, z, w)`` order."""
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
