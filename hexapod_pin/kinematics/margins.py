"""The compiled workspace margins (paper section 3): per pose, the stroke, U-joint, spherical-joint, conditioning
and leg-clearance margins in one pass, and the 6 x 6 condition number by one-sided Jacobi with its cheap upper bound.
No input checks: :mod:`hexapod_pin.kinematics.workspace` checks and reports."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernels.interference import leg_clearances_kernel
from .interference import joint_centres
from .inverse import (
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
    leg_values,
)

#: :func:`require_in_workspace` trusts the compiled margins this far inside the accepted region (they agree with
#: :func:`workspace_margins` to round-off, about 1e-15); closer to its edge the exact check decides.
FAST_MARGIN_GUARD = 1e-9


#: Layout of one pose's float row of :func:`margins_batch`: b, the stroke, U-joint and spherical margins, the
#: clearances (6 each), the normalised margins (5 x 6, :data:`LIMITS`' order), cond, the smallest margin.
_WM_B, _WM_STROKE, _WM_U, _WM_S, _WM_CLEAR, _WM_NORM, _WM_COND, WM_MARGIN, WM_SIZE = 0, 6, 12, 18, 24, 30, 60, 61, 62


@njit(cache=True, no_cfunc_wrapper=True)
def condition_number6(J, W) -> float:
    """The 2-norm condition number of ``J (6, 6)``: the ratio of its largest to its smallest singular value, by
    one-sided Jacobi rotations on a copy in ``W (6, 6)`` (accurate singular values to a few ulp relative; a few
    times faster than LAPACK's ``gesdd`` on a 6 x 6 through numba). ``sigma_max / tiny`` when singular."""
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
    for _sweep in range(60):
        rotated = False
        for p in range(5):
            for q in range(p + 1, 6):
                alpha = beta = gamma = 0.0
                for r in range(6):
                    alpha += W[r, p] * W[r, p]
                    beta += W[r, q] * W[r, q]
                    gamma += W[r, p] * W[r, q]
                if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.hypot(1.0, zeta))
                c_ = 1.0 / math.sqrt(1.0 + t * t)
                s_ = c_ * t
                for r in range(6):
                    wp, wq = W[r, p], W[r, q]
                    W[r, p] = c_ * wp - s_ * wq
                    W[r, q] = s_ * wp + c_ * wq
        if not rotated:
            break
    hi, lo = 0.0, math.inf
    for c in range(6):
        acc = 0.0
        for r in range(6):
            acc += W[r, c] * W[r, c]
        sv = math.sqrt(acc)
        hi, lo = max(hi, sv), min(lo, sv)
    return hi / max(lo, 2.2250738585072014e-308)


@njit(cache=True, no_cfunc_wrapper=True)
def condition_bound6(J, W) -> float:
    """An upper bound on the 2-norm condition number of ``J (6, 6)``, at most 6 times it: ``||J||_F ||J^-1||_F``
    (the inverse by Gauss-Jordan elimination with partial pivoting in ``W (6, 6)``, its columns left permuted: the
    Frobenius norm does not see it), inflated by ``1e-12`` relative for round-off; ``inf`` when singular."""
    nj = 0.0
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
            nj += J[r, c] * J[r, c]
    for c in range(6):
        p, big = c, abs(W[c, c])
        for r in range(c + 1, 6):
            if abs(W[r, c]) > big:
                p, big = r, abs(W[r, c])
        if not big > 0.0:
            return math.inf
        if p != c:
            for k in range(6):
                W[c, k], W[p, k] = W[p, k], W[c, k]
        inv = 1.0 / W[c, c]
        W[c, c] = 1.0
        for k in range(6):
            W[c, k] *= inv
        for r in range(6):
            if r != c:
                f = W[r, c]
                W[r, c] = 0.0
                for k in range(6):
                    W[r, k] -= f * W[c, k]
    ni = 0.0
    for r in range(6):
        for c in range(6):
            ni += W[r, c] * W[r, c]
    return math.sqrt(nj * ni) * (1.0 + 1e-12)


@njit(cache=True, no_cfunc_wrapper=True)
def margins_batch(pose, base_pose, dc, f, ints, gate) -> bool:
    """:func:`workspace_margins` per pose ``(N, 6)`` (``base_pose (N, 6)``, or ``(0, 6)`` for a base at rest at
    {I}), compiled, into ``f (N, WM_SIZE)`` and ``ints (N, 8)``: the clearance partners (6), the limiting
    constraint and its leg. The legs of :func:`~hexapod_pin.kinematics.inverse.leg_values` (the inverse kinematics'
    arithmetic), ``cond`` of the scaled ``J_p`` (:func:`condition_number6`), the clearances of
    :func:`~hexapod_pin._kernels.interference.leg_clearances_kernel` on the joint centres of
    :func:`~hexapod_pin.kinematics.interference.joint_centres` (the clearance functions' arithmetic). Returns whether a
    leg has zero length (its row is then incomplete: the caller raises).

    ``gate``: only the smallest margin's comparison with :data:`FAST_MARGIN_GUARD` is wanted (the hot paths' check):
    the condition margin is then that of :func:`condition_bound6` (a lower bound on the exact one) unless that
    bound is not past the guard, when the exact value is computed; the other values are unchanged."""
    has_base = base_pose.shape[0] > 0
    R, R_B, Rc, Rc_B = np.empty((3, 3)), np.eye(3), np.empty((3, 3)), np.empty((3, 3))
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
    b_min, b_max, u_limit, s_limit = dc[DC_B_MIN], dc[DC_B_MAX], dc[DC_U_LIMIT], dc[DC_S_LIMIT]
    inv_L, c_max, radius, exclusion = dc[DC_INV_L], dc[DC_C_MAX], dc[DC_RADIUS], dc[DC_EXCLUSION]
    clear_min, half_d = dc[DC_CLEAR_MIN], dc[DC_HALF_DIAMETER]
    half_stroke = 0.5 * (b_max - b_min)
    zero = False
    for k in range(pose.shape[0]):
        bp = base_pose[k] if has_base else zero_base
        row = f[k]
        b = row[_WM_B : _WM_B + 6]
        if leg_values(pose[k], bp, has_base, dc, R, R_B, r, rho, u, o, bvec, b, e, th, sph):
            zero = True
            continue
        joint_centres(pose[k], bp, anchors, base_anchors, Rc, Rc_B, uc, oc)
        clear = row[_WM_CLEAR : _WM_CLEAR + 6]
        leg_clearances_kernel(uc, oc, Rc_B, bp[:3], Rc, pose[k, :3], radius, exclusion, plates, clear, partner,
                              s1, s2, s3)  # fmt: skip
        for i in range(6):
            e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
            J[i, 0], J[i, 1], J[i, 2] = e0, e1, e2
            J[i, 3] = (r[i, 1] * e2 - r[i, 2] * e1) * inv_L
            J[i, 4] = (r[i, 2] * e0 - r[i, 0] * e2) * inv_L
            J[i, 5] = (r[i, 0] * e1 - r[i, 1] * e0) * inv_L
        cond = condition_bound6(J, W) if gate else c_max
        if not (c_max - cond) / (c_max - 1.0) > FAST_MARGIN_GUARD:  # not decisive (or no gate): the exact value
            cond = condition_number6(J, W)
        row[_WM_COND] = cond
        nc = (c_max - cond) / (c_max - 1.0)
        for i in range(6):
            stroke = min(b[i] - b_min, b_max - b[i])
            um = u_limit - max(abs(th[i, 0]), abs(th[i, 1]))
            sm = s_limit - sph[i]
            row[_WM_STROKE + i], row[_WM_U + i], row[_WM_S + i] = stroke, um, sm
            row[_WM_NORM + i] = stroke / half_stroke
            row[_WM_NORM + 6 + i] = um / u_limit
            row[_WM_NORM + 12 + i] = sm / s_limit
            row[_WM_NORM + 18 + i] = nc
            row[_WM_NORM + 24 + i] = (clear[i] - clear_min) / half_d
            ints[k, i] = partner[i]
        best, at = row[_WM_NORM], 0
        for j in range(1, 30):
            if row[_WM_NORM + j] < best:
                best, at = row[_WM_NORM + j], j
        row[WM_MARGIN] = best
        ints[k, 6] = at // 6
        ints[k, 7] = -1 if at // 6 == 3 else at % 6
    return zero


@njit(cache=True, no_cfunc_wrapper=True)
def _smallest_margins(pose, base_pose, dc, out, gate) -> float:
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


__all__ = ["FAST_MARGIN_GUARD", "WM_MARGIN", "WM_SIZE", "condition_bound6", "condition_number6", "margins_batch"]
