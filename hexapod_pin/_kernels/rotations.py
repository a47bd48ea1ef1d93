"""The rotation formulas, compiled once: Cardan angles, quaternions, the SO(3) exponential and logarithm.

The one implementation of each formula in the package. The kernels (the tree state, the plant's steps, the
controller's PD command, the forward kinematics' Newton step, the estimator's poses) call the scalar functions here;
the public, batched functions of :mod:`hexapod_pin.rotations` call :func:`convert_batch`, a loop over them. The
numpy formulas they replaced live in the tests as oracles (``tests/rotations_oracle.py``), Pinocchio's ``log3``
and ``exp3`` as the independent references. The one exception: the state estimator's attitudes keep Pinocchio's
``exp3`` and ``log3`` (:mod:`hexapod_pin.estimation.filter` says why).

Conventions (paper, section 3; :mod:`hexapod_pin.rotations`): Cardan x-y-z angles, ``R = Rx(alpha) Ry(beta)
Rz(gamma)``; quaternions in Pinocchio's order ``(x, y, z, w)``; rotation vectors ``theta`` with ``R = exp(theta^)``.

Outputs are written into caller-owned arrays; most scalar functions take an offset ``k`` into a flat array where
they read or write a vector, an ``int64`` (a literal offset from another kernel would be a specialisation of its
own). Nothing here checks inputs (the public wrappers do). Plain element loops only: an array assignment or
``np.dot`` compiles numba's shape-error formatting or BLAS.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, no_cfunc_wrapper=True)
def rotation_from_cardan(angles: np.ndarray, R: np.ndarray) -> None:
    """``R = Rx(alpha) Ry(beta) Rz(gamma)`` into ``R (3, 3)`` from ``angles[0:3] = (alpha, beta, gamma)`` [rad]."""
    ca, cb, cg = math.cos(angles[0]), math.cos(angles[1]), math.cos(angles[2])
    sa, sb, sg = math.sin(angles[0]), math.sin(angles[1]), math.sin(angles[2])
    R[0, 0] = cb * cg
    R[0, 1] = -cb * sg
    R[0, 2] = sb
    R[1, 0] = ca * sg + sa * sb * cg
    R[1, 1] = ca * cg - sa * sb * sg
    R[1, 2] = -sa * cb
    R[2, 0] = sa * sg - ca * sb * cg
    R[2, 1] = sa * cg + ca * sb * sg
    R[2, 2] = ca * cb


@njit(cache=True, no_cfunc_wrapper=True)
def cardan_from_rotation(R: np.ndarray, pose: np.ndarray) -> float:
    """The Cardan angles of ``R`` into ``pose[3:6]``, ``beta`` in [-pi/2, pi/2]; returns ``cos(beta)`` so that the
    caller can refuse the singularity at ``beta = +-90 deg`` (where alpha and gamma are not separable)."""
    cb = math.hypot(R[0, 0], R[0, 1])
    pose[3] = math.atan2(-R[1, 2], R[2, 2])
    pose[4] = math.atan2(R[0, 2], cb)
    pose[5] = math.atan2(-R[0, 1], R[0, 0])
    return cb


@njit(cache=True, no_cfunc_wrapper=True)
def quaternion_to_rotation(x: np.ndarray, k: int, R: np.ndarray) -> None:
    """``R (3, 3)`` of the unit quaternion ``x[k:k+4] = (qx, qy, qz, qw)``."""
    qx, qy, qz, qw = x[k], x[k + 1], x[k + 2], x[k + 3]
    R[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    R[0, 1] = 2.0 * (qx * qy - qz * qw)
    R[0, 2] = 2.0 * (qx * qz + qy * qw)
    R[1, 0] = 2.0 * (qx * qy + qz * qw)
    R[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    R[1, 2] = 2.0 * (qy * qz - qx * qw)
    R[2, 0] = 2.0 * (qx * qz - qy * qw)
    R[2, 1] = 2.0 * (qy * qz + qx * qw)
    R[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)


@njit(cache=True, no_cfunc_wrapper=True)
def quaternion_from_rotation(R: np.ndarray, out: np.ndarray, k: int) -> None:
    """Unit quaternion ``(x, y, z, w)`` of ``R`` into ``out[k:k+4]``, ``w >= 0``.

    Shepperd's method: the largest of ``w, x, y, z`` is computed from the trace and the diagonal, the others from
    off-diagonal sums, so no branch loses precision.
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + tr, 0.0))
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + 2.0 * R[0, 0] - tr, 0.0))
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + 2.0 * R[1, 1] - tr, 0.0))
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + 2.0 * R[2, 2] - tr, 0.0))
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        n = -n
    out[k], out[k + 1], out[k + 2], out[k + 3] = x / n, y / n, z / n, w / n


@njit(cache=True, no_cfunc_wrapper=True)
def log3(R: np.ndarray, out: np.ndarray, k: int) -> None:
    """The rotation vector of ``R`` into ``out[k:k+3]`` (as ``pin.log3``; a test compares them up to pi).

    ``theta = atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)``; ``w = theta / (2 sin theta) vee(R - R^T)``, with the
    series near 0 and, near pi, the axis from the symmetric part ``(R + R^T) / 2 - cos(theta) I =
    (1 - cos(theta)) a a^T`` (its largest diagonal entry) and the sign from ``vee(R - R^T)``.
    """
    vx, vy, vz = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    s = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    th = math.atan2(s, c)
    if th < 1e-4:
        f = 0.5 * (1.0 + th * th / 6.0)
        out[k], out[k + 1], out[k + 2] = f * vx, f * vy, f * vz
    elif th < math.pi - 1e-3:
        f = 0.5 * th / s
        out[k], out[k + 1], out[k + 2] = f * vx, f * vy, f * vz
    else:
        d = 1.0 - c
        j = 0
        if R[1, 1] > R[j, j]:
            j = 1
        if R[2, 2] > R[j, j]:
            j = 2
        ajj = math.sqrt(max((R[j, j] - c) / d, 0.0))
        a = np.empty(3)
        for i in range(3):
            a[i] = ajj if i == j else 0.5 * (R[i, j] + R[j, i]) / (d * ajj)
        if a[0] * vx + a[1] * vy + a[2] * vz < 0.0:
            th = -th  # the axis' sign (th * -a_i equals -th * a_i exactly)
        out[k], out[k + 1], out[k + 2] = th * a[0], th * a[1], th * a[2]


@njit(cache=True, no_cfunc_wrapper=True)
def exp3(theta: np.ndarray, E: np.ndarray) -> None:
    """Rodrigues' formula: ``E = exp(theta^) = I + c1 K + c2 K^2`` ``(3, 3)``, ``K = theta^``, for the rotation
    vector ``theta[0:3]`` [rad]; below 1e-8 rad the series ``c1 = 1 - x^2/6``, ``c2 = 1/2 - x^2/24`` (exact in
    double)."""
    angle = math.sqrt(theta[0] ** 2 + theta[1] ** 2 + theta[2] ** 2)
    if angle < 1e-8:
        c1, c2 = 1.0 - angle**2 / 6.0, 0.5 - angle**2 / 24.0
    else:
        c1, c2 = math.sin(angle) / angle, (1.0 - math.cos(angle)) / angle**2
    K = np.empty((3, 3))
    K[0, 0], K[0, 1], K[0, 2] = 0.0, -theta[2], theta[1]
    K[1, 0], K[1, 1], K[1, 2] = theta[2], 0.0, -theta[0]
    K[2, 0], K[2, 1], K[2, 2] = -theta[1], theta[0], 0.0
    for i in range(3):
        for j in range(3):
            kk = K[i, 0] * K[0, j] + K[i, 1] * K[1, j] + K[i, 2] * K[2, j]
            E[i, j] = ((1.0 if i == j else 0.0) + c1 * K[i, j]) + c2 * kk


@njit(cache=True, no_cfunc_wrapper=True)
def rotate(theta: np.ndarray, R: np.ndarray) -> None:
    """``R <- exp(theta^) R`` in place (:func:`exp3`): a rotation-vector update on the {I} side."""
    E, P = np.empty((3, 3)), np.empty((3, 3))
    exp3(theta, E)
    for j in range(3):
        r0, r1, r2 = R[0, j], R[1, j], R[2, j]
        for i in range(3):
            P[i, j] = E[i, 0] * r0 + E[i, 1] * r1 + E[i, 2] * r2
    for i in range(3):
        for j in range(3):
            R[i, j] = P[i, j]


#: What :func:`convert_batch` computes, row by row: ``x (N, m)`` to ``out (N, n)``.
TO_ROTATION_FROM_CARDAN = 0  # angles (N, 3) -> R (N, 9), row-major
TO_CARDAN = 1  # R (N, 9) -> angles (N, 3); returns the smallest cos(beta)
TO_QUATERNION = 2  # R (N, 9) -> (x, y, z, w) (N, 4)
TO_ROTATION_FROM_QUATERNION = 3  # (x, y, z, w) (N, 4) -> R (N, 9)
TO_EXP3 = 4  # rotation vectors (N, 3) -> R (N, 9)


@njit(cache=True, no_cfunc_wrapper=True)
def convert_batch(kind: int, x: np.ndarray, out: np.ndarray) -> float:
    """One conversion ``kind`` (``TO_*``) per row of ``x (N, m)`` into ``out (N, n)`` (rotations as rows of 9,
    row-major). Returns the smallest ``cos(beta)`` for ``TO_CARDAN`` (``inf`` for an empty batch), else 0."""
    R, pose = np.empty((3, 3)), np.empty(6)
    zero = np.int64(0)  # the offsets' one type (not a literal): the scalar kernels' specialisations are shared
    worst = np.inf
    for k in range(x.shape[0]):
        if kind == TO_ROTATION_FROM_CARDAN or kind == TO_EXP3 or kind == TO_ROTATION_FROM_QUATERNION:
            if kind == TO_ROTATION_FROM_CARDAN:
                rotation_from_cardan(x[k], R)
            elif kind == TO_EXP3:
                exp3(x[k], R)
            else:
                quaternion_to_rotation(x[k], zero, R)
            for i in range(3):
                for j in range(3):
                    out[k, 3 * i + j] = R[i, j]
        else:
            for i in range(3):
                for j in range(3):
                    R[i, j] = x[k, 3 * i + j]
            if kind == TO_CARDAN:
                worst = min(worst, cardan_from_rotation(R, pose))
                for i in range(3):
                    out[k, i] = pose[3 + i]
            else:
                quaternion_from_rotation(R, out[k], zero)
    return worst if kind == TO_CARDAN else 0.0


__all__ = [
    "TO_CARDAN",
    "TO_EXP3",
    "TO_QUATERNION",
    "TO_ROTATION_FROM_CARDAN",
    "TO_ROTATION_FROM_QUATERNION",
    "cardan_from_rotation",
    "convert_batch",
    "exp3",
    "log3",
    "quaternion_from_rotation",
    "quaternion_to_rotation",
    "rotate",
    "rotation_from_cardan",
]
