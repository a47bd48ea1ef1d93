"""The compiled workspace margins (paper section 3): per pose, the stroke, U-joint, spherical-joint, conditioning
and leg-clearance margins in one pass (the row's layout: ``_kernels/layout.py``'s ``WM_*``), with the condition
numbers of :mod:`~hexapod_pin._kernels.linalg6`. No input checks: :mod:`hexapod_pin.kinematics.workspace` checks
and reports."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .interference import joint_centres, leg_clearances_kernel
from .inverse import leg_values
from .layout import (
    CI_NQ,
    CI_NV,
    DC_B_MAX,
    DC_B_MIN,
    DC_BASE_ANCHORS,
    DC_C_MAX,
    DC_CLEAR_MIN,
    DC_EXCLUSION,
    DC_HALF_DIAMETER,
    DC_INV_L,
    DC_PLATES,
    DC_PLATFORM_ANCHORS,
    DC_RADIUS,
    DC_S_LIMIT,
    DC_U_JOINT_ROTATIONS,
    DC_U_LIMIT,
    WM_B,
    WM_CLEAR,
    WM_COND,
    WM_MARGIN,
    WM_NORM,
    WM_S,
    WM_SIZE,
    WM_STROKE,
    WM_U,
)
from .linalg6 import condition_bound6, condition_number6
from .tree import LEG_B, LEG_SPHERICAL, LEG_THETA1, LEG_THETA2, _views, workspace_offsets

#: :func:`require_in_workspace` trusts the compiled margins this far inside the accepted region (they agree with
#: :func:`workspace_margins` to round-off, about 1e-15); closer to its edge the exact check decides.
FAST_MARGIN_GUARD = 1e-9


@njit(cache=True, no_cfunc_wrapper=True)
def margins_batch(pose, base_pose, dc, f, ints, gate) -> bool:
    """:func:`workspace_margins` per pose ``(N, 6)`` (``base_pose (N, 6)``, or ``(0, 6)`` for a base at rest at
    {I}), compiled, into ``f (N, WM_SIZE)`` and ``ints (N, 8)``: the clearance partners (6), the limiting
    constraint and its leg. The legs of :func:`~hexapod_pin._kernels.inverse.leg_values` (the inverse kinematics'
    arithmetic), ``cond`` of the scaled ``J_p`` (:func:`condition_number6`), the clearances of
    :func:`~hexapod_pin._kernels.interference.leg_clearances_kernel` on the joint centres of
    :func:`~hexapod_pin._kernels.interference.joint_centres` (the clearance functions' arithmetic). Returns whether a
    leg has zero length (its row is then incomplete: the caller raises).

    ``gate``: only the smallest margin's comparison with :data:`FAST_MARGIN_GUARD` is wanted (the hot paths' check):
    the condition margin is then that of :func:`condition_bound6` (a lower bound on the exact one) unless that
    bound is not past the guard, when the exact value is computed; the other values are unchanged."""
    has_base = base_pose.shape[0] > 0
    R, R_B = np.empty((3, 3)), np.eye(3)
    r, rho, u, o, bvec, e = (
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
    )
    uc, oc = np.empty((6, 3)), np.empty((6, 3))
    th, sph, J, W = np.empty((6, 2)), np.empty(6), np.empty((6, 6)), np.empty((6, 6))
    partner = np.empty(6, dtype=np.int64)
    s1, s2, s3 = np.empty(3), np.empty(3), np.empty(3)
    zero_base = np.zeros(6)
    anchors = dc[DC_PLATFORM_ANCHORS:DC_BASE_ANCHORS].reshape((6, 3))
    base_anchors = dc[DC_BASE_ANCHORS:DC_U_JOINT_ROTATIONS].reshape((6, 3))
    plates = dc[DC_PLATES : DC_PLATES + 6].reshape((2, 3))
    inv_L, c_max, radius, exclusion = dc[DC_INV_L], dc[DC_C_MAX], dc[DC_RADIUS], dc[DC_EXCLUSION]
    zero = False
    for k in range(pose.shape[0]):
        bp = base_pose[k] if has_base else zero_base
        row = f[k]
        b = row[WM_B : WM_B + 6]
        if leg_values(pose[k], bp, has_base, dc, R, R_B, r, rho, u, o, bvec, b, e, th, sph):
            zero = True
            continue
        joint_centres(pose[k], bp, anchors, base_anchors, R, R_B, uc, oc)
        clear = row[WM_CLEAR : WM_CLEAR + 6]
        leg_clearances_kernel(uc, oc, R_B, bp[:3], R, pose[k, :3], radius, exclusion, plates, clear, partner,
                              s1, s2, s3)  # fmt: skip
        for i in range(6):
            e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
            J[i, 0], J[i, 1], J[i, 2] = e0, e1, e2
            J[i, 3] = (r[i, 1] * e2 - r[i, 2] * e1) * inv_L
            J[i, 4] = (r[i, 2] * e0 - r[i, 0] * e2) * inv_L
            J[i, 5] = (r[i, 0] * e1 - r[i, 1] * e0) * inv_L
        cond = _condition(J, W, c_max, gate)
        row[WM_COND] = cond
        nc = (c_max - cond) / (c_max - 1.0)
        for i in range(6):
            stroke, um, sm, n_stroke, n_u, n_s, n_clear = _leg_margins(b[i], th[i, 0], th[i, 1], sph[i], clear[i], dc)
            row[WM_STROKE + i], row[WM_U + i], row[WM_S + i] = stroke, um, sm
            row[WM_NORM + i] = n_stroke
            row[WM_NORM + 6 + i] = n_u
            row[WM_NORM + 12 + i] = n_s
            row[WM_NORM + 18 + i] = nc
            row[WM_NORM + 24 + i] = n_clear
            ints[k, i] = partner[i]
        best, at = row[WM_NORM], 0
        for j in range(1, 30):
            if row[WM_NORM + j] < best:
                best, at = row[WM_NORM + j], j
        row[WM_MARGIN] = best
        ints[k, 6] = at // 6
        ints[k, 7] = -1 if at // 6 == 3 else at % 6
    return zero


@njit(cache=True, no_cfunc_wrapper=True, inline="always")
def _condition(J, W, c_max, gate) -> float:
    """The scaled ``J``'s condition number for the margins: with ``gate``, :func:`condition_bound6` (an upper bound)
    when its margin is past :data:`FAST_MARGIN_GUARD`, else (and without ``gate``) the exact
    :func:`condition_number6` (``W``: scratch ``(6, 6)``)."""
    cond = condition_bound6(J, W) if gate else c_max
    if not (c_max - cond) / (c_max - 1.0) > FAST_MARGIN_GUARD:  # not decisive (or no gate): the exact value
        cond = condition_number6(J, W)
    return cond


@njit(cache=True, no_cfunc_wrapper=True, inline="always")
def _leg_margins(b, th1, th2, sph, clear, dc):
    """One leg's margins from its length ``b`` [m], U-joint angles ``th1, th2``, cone angle ``sph`` [rad] and
    clearance ``clear`` [m]: the stroke, U-joint and spherical-joint margins and the normalised stroke, U-joint,
    spherical-joint and clearance margins (:mod:`hexapod_pin.kinematics.workspace`'s definitions)."""
    b_min, b_max, u_limit, s_limit = dc[DC_B_MIN], dc[DC_B_MAX], dc[DC_U_LIMIT], dc[DC_S_LIMIT]
    stroke = min(b - b_min, b_max - b)
    um = u_limit - max(abs(th1), abs(th2))
    sm = s_limit - sph
    return (stroke, um, sm, stroke / (0.5 * (b_max - b_min)), um / u_limit, sm / s_limit,
            (clear - dc[DC_CLEAR_MIN]) / dc[DC_HALF_DIAMETER])  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def tree_gate_margin(pose, base_pose, dc, ws, ci) -> float:
    """The hot paths' workspace gate of one sample (:func:`margins_batch` with ``gate``: its smallest margin, for the
    comparison with :data:`FAST_MARGIN_GUARD` only) from the sample's tree state in ``ws``
    (:func:`~hexapod_pin._kernels.tree.tree_state_poses` of ``pose`` and ``base_pose (6,)``, zeros for a base at
    rest): the legs' lengths and joint angles and ``J_p`` as the tree state computed them, the joint centres from its
    rotations; no second inverse kinematics. NaN when a leg has zero length."""
    nq, nv = ci[CI_NQ], ci[CI_NV]
    _, _, _, _, _, J_p, _, legs = _views(ws, nq, nv)
    o_r, o_rb = workspace_offsets(nq, nv)[8:10]
    R, R_B = ws[o_r : o_r + 9].reshape((3, 3)), ws[o_rb : o_rb + 9].reshape((3, 3))
    for i in range(6):
        if not legs[i, LEG_B] > 0.0:
            return np.nan
    u, o, J, W = np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 6)), np.empty((6, 6))
    clear, partner = np.empty(6), np.empty(6, dtype=np.int64)
    s1, s2, s3 = np.empty(3), np.empty(3), np.empty(3)
    anchors = dc[DC_PLATFORM_ANCHORS:DC_BASE_ANCHORS].reshape((6, 3))
    base_anchors = dc[DC_BASE_ANCHORS:DC_U_JOINT_ROTATIONS].reshape((6, 3))
    joint_centres(pose, base_pose, anchors, base_anchors, R, R_B, u, o)
    leg_clearances_kernel(u, o, R_B, base_pose[:3], R, pose[:3], dc[DC_RADIUS], dc[DC_EXCLUSION],
                          dc[DC_PLATES : DC_PLATES + 6].reshape((2, 3)), clear, partner, s1, s2, s3)  # fmt: skip
    inv_L, c_max = dc[DC_INV_L], dc[DC_C_MAX]
    for i in range(6):
        for j in range(3):
            J[i, j], J[i, 3 + j] = J_p[i, j], J_p[i, 3 + j] * inv_L
    worst = (c_max - _condition(J, W, c_max, True)) / (c_max - 1.0)
    for i in range(6):
        m = _leg_margins(legs[i, LEG_B], legs[i, LEG_THETA1], legs[i, LEG_THETA2], legs[i, LEG_SPHERICAL], clear[i],
                         dc)  # fmt: skip
        worst = min(worst, m[3], m[4], m[5], m[6])
    return worst


@njit(cache=True, no_cfunc_wrapper=True)
def smallest_margins_batch(pose, base_pose, dc, out, gate) -> float:
    """``out (N,)``: :func:`margins_batch`'s smallest margin per pose, one pose at a time (no other output), NaN
    for a pose with a leg of zero length; returns the smallest of them (NaN if any is: it fails every test).
    ``gate``: as :func:`margins_batch`'s (lower bounds, for the comparison with :data:`FAST_MARGIN_GUARD` only)."""
    f, ints = np.empty((1, WM_SIZE)), np.empty((1, 8), dtype=np.int64)
    worst = math.inf
    has_base = base_pose.shape[0] > 0
    for k in range(pose.shape[0]):
        zero = margins_batch(pose[k : k + 1], base_pose[k : k + 1] if has_base else base_pose, dc, f, ints, gate)
        out[k] = math.nan if zero else f[0, WM_MARGIN]
        if not out[k] >= worst:
            worst = out[k]
    return worst


__all__ = ["FAST_MARGIN_GUARD", "margins_batch", "smallest_margins_batch", "tree_gate_margin"]
