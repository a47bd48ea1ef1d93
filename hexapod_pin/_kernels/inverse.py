"""The inverse kinematics of one pose, compiled (paper eqs. 1-2): the legs' arms, joint centres, vectors,
lengths, directions and joint angles (:mod:`~hexapod_pin._kernels.legs`), for the batched inverse kinematics
(:mod:`hexapod_pin.kinematics.inverse`) and the workspace margins (:mod:`~hexapod_pin._kernels.margins`)."""

from __future__ import annotations

import math

from numba import njit

from .layout import DC_BASE_ANCHORS, DC_PLATFORM_ANCHORS, DC_SPHERICAL_AXES, DC_U_JOINT_ROTATIONS
from .legs import cone_angle, u_joint_angles
from .rotations import rotation_from_cardan


@njit(cache=True, no_cfunc_wrapper=True)
def leg_values(pose, base_pose, has_base, dc, R, R_B, r, rho, u, o, bvec, b, e, th, sph) -> bool:
    """:func:`~hexapod_pin.kinematics.inverse.inverse_kinematics` of one pose ``(6,)`` (and base pose ``(6,)`` when
    ``has_base``), compiled: ``R, R_B (3, 3)``; per leg ``(6, 3)``: the arms ``r = R o_i`` and ``rho = R_B u_i``, the
    joint centres ``u``, ``o`` and ``bvec = o - u`` in {I}; ``b (6,)``, ``e (6, 3)``, ``th (6, 2)`` (U-joint angles),
    ``sph (6,)``. ``dc``: :func:`~hexapod_pin.kinematics.inverse.design_constants`. Returns whether a leg has zero
    length (its direction and angles are NaN)."""
    rotation_from_cardan(pose[3:], R)
    if has_base:
        rotation_from_cardan(base_pose[3:], R_B)
    zero = False
    for i in range(6):
        for k in range(3):
            j = DC_PLATFORM_ANCHORS + 3 * i
            r[i, k] = R[k, 0] * dc[j] + R[k, 1] * dc[j + 1] + R[k, 2] * dc[j + 2]
            o[i, k] = pose[k] + r[i, k]
            if has_base:
                j = DC_BASE_ANCHORS + 3 * i
                rho[i, k] = R_B[k, 0] * dc[j] + R_B[k, 1] * dc[j + 1] + R_B[k, 2] * dc[j + 2]
                u[i, k] = base_pose[k] + rho[i, k]
            else:
                rho[i, k] = dc[DC_BASE_ANCHORS + 3 * i + k]
                u[i, k] = rho[i, k]
            bvec[i, k] = o[i, k] - u[i, k]
        bi = math.sqrt(bvec[i, 0] * bvec[i, 0] + bvec[i, 1] * bvec[i, 1] + bvec[i, 2] * bvec[i, 2])
        b[i] = bi
        if not bi > 0.0:
            zero = True
            bi = math.nan
        e0, e1, e2 = bvec[i, 0] / bi, bvec[i, 1] / bi, bvec[i, 2] / bi
        e[i, 0], e[i, 1], e[i, 2] = e0, e1, e2
        # the direction in {B} (R_B^T e), then in the mounting frame {U_i} (R_BU^T e_B)
        if has_base:
            f0 = R_B[0, 0] * e0 + R_B[1, 0] * e1 + R_B[2, 0] * e2
            f1 = R_B[0, 1] * e0 + R_B[1, 1] * e1 + R_B[2, 1] * e2
            f2 = R_B[0, 2] * e0 + R_B[1, 2] * e1 + R_B[2, 2] * e2
        else:
            f0, f1, f2 = e0, e1, e2
        j = DC_U_JOINT_ROTATIONS + 9 * i  # R_BU[i] row-major
        g0 = dc[j] * f0 + dc[j + 3] * f1 + dc[j + 6] * f2
        g1 = dc[j + 1] * f0 + dc[j + 4] * f1 + dc[j + 7] * f2
        g2 = dc[j + 2] * f0 + dc[j + 5] * f1 + dc[j + 8] * f2
        th[i, 0], th[i, 1] = u_joint_angles(g0, g1, g2)[:2]
        # the direction in {M} (R^T e) against the spherical joint's mounting axis
        m0 = R[0, 0] * e0 + R[1, 0] * e1 + R[2, 0] * e2
        m1 = R[0, 1] * e0 + R[1, 1] * e1 + R[2, 1] * e2
        m2 = R[0, 2] * e0 + R[1, 2] * e1 + R[2, 2] * e2
        j = DC_SPHERICAL_AXES + 3 * i
        a0, a1, a2 = dc[j], dc[j + 1], dc[j + 2]
        sph[i] = cone_angle(m0, m1, m2, a0, a1, a2)
    return zero
