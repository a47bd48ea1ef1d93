"""The controller's compiled arithmetic (:mod:`hexapod_pin.control.controllers`): the PD command (eq. 5) with the
SE(3) pose error, through a compiled ``log3`` checked against Pinocchio's. Nothing here checks inputs."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .tree import (
    rotation_from_cardan,
)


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
def pd_command(ref_pose, ref_twist, ref_acc, pose, twist, K_P, K_D, out) -> None:
    """``out = A_ref + K_D (V_ref - V) + K_P e`` (eq. 5), ``e = [t_ref - t; log(R_ref R^T)]`` in {I}."""
    R_ref, R = np.empty((3, 3)), np.empty((3, 3))
    rotation_from_cardan(ref_pose[3:], R_ref)
    rotation_from_cardan(pose[3:], R)
    e = np.empty(6)
    for i in range(3):
        e[i] = ref_pose[i] - pose[i]
    E = np.empty((3, 3))  # R_ref R^T by plain loops (numba's np.dot costs seconds to compile)
    for i in range(3):
        for j in range(3):
            E[i, j] = R_ref[i, 0] * R[j, 0] + R_ref[i, 1] * R[j, 1] + R_ref[i, 2] * R[j, 2]
    log3(E, e, 3)
    for i in range(6):
        out[i] = ref_acc[i] + K_D[i] * (ref_twist[i] - twist[i]) + K_P[i] * e[i]
