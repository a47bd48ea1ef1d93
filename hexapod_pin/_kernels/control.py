"""The controller's compiled arithmetic (:mod:`hexapod_pin.control.controllers`): the PD command (eq. 5) with the
SE(3) pose error, through the compiled ``log3`` of :mod:`hexapod_pin._kernels.rotations` (a test checks it against
Pinocchio's). Nothing here checks inputs."""

from __future__ import annotations

import numpy as np
from numba import njit

from .rotations import log3, rotation_from_cardan


@njit(cache=True, no_cfunc_wrapper=True)
def pose_error(ref_pose, pose, e) -> None:
    """``e (6,) = [t_ref - t; log(R_ref R^T)]`` in {I} [m, rad]: the SE(3) pose error of two Cardan poses."""
    R_ref, R = np.empty((3, 3)), np.empty((3, 3))
    rotation_from_cardan(ref_pose[3:], R_ref)
    rotation_from_cardan(pose[3:], R)
    for i in range(3):
        e[i] = ref_pose[i] - pose[i]
    E = np.empty((3, 3))  # R_ref R^T by plain loops (numba's np.dot costs seconds to compile)
    for i in range(3):
        for j in range(3):
            E[i, j] = R_ref[i, 0] * R[j, 0] + R_ref[i, 1] * R[j, 1] + R_ref[i, 2] * R[j, 2]
    log3(E, e, 3)


@njit(cache=True, no_cfunc_wrapper=True)
def pd_command(ref_pose, ref_twist, ref_acc, pose, twist, K_P, K_D, out) -> None:
    """``out = A_ref + K_D (V_ref - V) + K_P e`` (eq. 5), ``e`` the pose error (:func:`pose_error`)."""
    e = np.empty(6)
    pose_error(ref_pose, pose, e)
    for i in range(6):
        out[i] = ref_acc[i] + K_D[i] * (ref_twist[i] - twist[i]) + K_P[i] * e[i]
