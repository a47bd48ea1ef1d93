"""The leg's joint angles from its direction (paper section 3): the one implementation of the formula, compiled, for
the inverse kinematics (:func:`~hexapod_pin._kernels.inverse.leg_values`, and through it the workspace margins)
and the tree state (:func:`~hexapod_pin._kernels.tree.tree_state`).

Leg ``i`` points along ``e`` (unit, in {I}) from its U-joint to its spherical joint. The U-joint's mounting frame
{U_i} is ``R_IU = R_IB R_BU_i`` in {I}; in it the direction is ``e_U = R_IU^T e = Rx(theta1) Ry(theta2) e_z``, so
``theta1 = atan2(-e_U,y, e_U,z)`` and ``theta2 = atan2(e_U,x, hypot(e_U,y, e_U,z))``. The spherical joint's cone
angle is the angle between the direction in {M}, ``e_M = R^T e``, and the joint's mounting axis ``n_i`` in {M}.
Scalars in, scalars out: the callers hold the frames in their own layouts."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, no_cfunc_wrapper=True)
def u_joint_angles(eu0, eu1, eu2):
    """``theta1, theta2`` [rad] of a U-joint whose leg points along ``e_U = (eu0, eu1, eu2)`` (unit) in its mounting
    frame, and ``hypot(eu1, eu2) = |cos theta2|``, from which callers take the angles' cosines and sines."""
    r12 = math.hypot(eu1, eu2)
    return math.atan2(-eu1, eu2), math.atan2(eu0, r12), r12


@njit(cache=True, no_cfunc_wrapper=True)
def cone_angle(em0, em1, em2, n0, n1, n2) -> float:
    """The spherical joint's cone angle [rad]: between the leg direction ``e_M = (em0, em1, em2)`` (unit) and the
    joint's mounting axis ``n = (n0, n1, n2)``, both in {M}: ``atan2(|e_M x n|, e_M . n)``."""
    k0, k1, k2 = em1 * n2 - em2 * n1, em2 * n0 - em0 * n2, em0 * n1 - em1 * n0
    return math.atan2(math.sqrt(k0 * k0 + k1 * k1 + k2 * k2), em0 * n0 + em1 * n1 + em2 * n2)
