"""Compiled exact distances for the leg-interference limit (:mod:`hexapod_pin.kinematics.interference`).

- :func:`segment_distance`: the distance between two segments, exact: the minimum of the squared distance (a
  convex quadratic in the two segment parameters) over the unit square is the stationary point of the two lines
  if it lies inside, else on an edge, where it is a point-to-segment distance. Parallel and degenerate
  (zero-length) segments need no special case: the edges hold the minimum then.
- :func:`segment_plate_distance`: the smallest signed distance from a segment to a solid disc (a capped
  cylinder): the exact signed distance function of the disc, minimised along the segment. The function is convex
  (the signed distance to a convex body is), so its minimum is bracketed by closed-form lower bounds and found by
  golden-section search when they do not already decide it.
- :func:`leg_clearances_kernel`: the clearance of every leg of one pose to the other legs and the two plates.

Units: metres; frames as stated per function.
"""

from __future__ import annotations

import math

from numba import njit

#: Golden-section iterations: the bracket shrinks to 0.618**60 ~ 3e-13 of the segment (sub-picometre for legs).
GOLDEN_ITERATIONS = 60
#: The two lines count as parallel when ``1 - cos^2`` of their angle is below this; the edges decide then.
PARALLEL_TOL = 1e-14

#: Partner codes of :func:`leg_clearances_kernel` beyond the legs 0..5.
BASE_PLATE, PLATFORM_PLATE = 6, 7


@njit(cache=True, no_cfunc_wrapper=True)
def _point_segment_sq(px, py, pz, ax, ay, az, dx, dy, dz, dd) -> float:
    """Squared distance from the point p to the segment a + t d, t in [0, 1] (``dd = d.d``)."""
    wx, wy, wz = px - ax, py - ay, pz - az
    t = 0.0
    if dd > 0.0:
        t = min(max((wx * dx + wy * dy + wz * dz) / dd, 0.0), 1.0)
    ex, ey, ez = wx - t * dx, wy - t * dy, wz - t * dz
    return ex * ex + ey * ey + ez * ez


@njit(cache=True, no_cfunc_wrapper=True)
def segment_distance(p1, q1, p2, q2) -> float:
    """Exact distance [m] between the segments ``[p1, q1]`` and ``[p2, q2]`` (each ``(3,)``, any common frame)."""
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    # the four edges of the unit square: an end point of one segment against the other segment
    best = _point_segment_sq(p1[0], p1[1], p1[2], p2[0], p2[1], p2[2], d2x, d2y, d2z, e)
    best = min(best, _point_segment_sq(q1[0], q1[1], q1[2], p2[0], p2[1], p2[2], d2x, d2y, d2z, e))
    best = min(best, _point_segment_sq(p2[0], p2[1], p2[2], p1[0], p1[1], p1[2], d1x, d1y, d1z, a))
    best = min(best, _point_segment_sq(q2[0], q2[1], q2[2], p1[0], p1[1], p1[2], d1x, d1y, d1z, a))
    # the stationary point of the two lines, if it is inside the square
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    if denom > PARALLEL_TOL * a * e:
        rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
        c = d1x * rx + d1y * ry + d1z * rz
        f = d2x * rx + d2y * ry + d2z * rz
        s = (b * f - c * e) / denom
        t = (a * f - b * c) / denom
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            ex = rx + s * d1x - t * d2x
            ey = ry + s * d1y - t * d2y
            ez = rz + s * d1z - t * d2z
            best = min(best, ex * ex + ey * ey + ez * ez)
    return math.sqrt(best)


@njit(cache=True, no_cfunc_wrapper=True)
def _disc_sdf(x, y, h, R, H) -> float:
    """Signed distance from (x, y, h) to the solid disc ``sqrt(x^2 + y^2) <= R, |h| <= H`` (negative inside)."""
    dr = math.sqrt(x * x + y * y) - R
    dh = abs(h) - H
    if dr > 0.0 or dh > 0.0:
        return math.hypot(max(dr, 0.0), max(dh, 0.0))
    return max(dr, dh)


@njit(cache=True, no_cfunc_wrapper=True)
def segment_plate_distance(a, b, R, H) -> float:
    """Smallest signed distance [m] from the segment ``[a, b]`` (each ``(3,)``, in the disc's frame: ``z`` along
    its axis from its mid-plane) to the solid disc of radius ``R`` and half-thickness ``H``; negative when the
    segment enters the disc (then minus the largest depth of the segment inside it)."""
    ax, ay, ah = a[0], a[1], a[2]
    dx, dy, dh = b[0] - ax, b[1] - ay, b[2] - ah
    # the closed-form minima of |h| and of the radius along the segment, and the lower bound they give
    if (ah <= 0.0 <= ah + dh or ah + dh <= 0.0 <= ah) and dh != 0.0:
        th = -ah / dh
    else:
        th = 0.0 if abs(ah) <= abs(ah + dh) else 1.0
    dd = dx * dx + dy * dy
    tr = 0.0
    if dd > 0.0:
        tr = min(max(-(ax * dx + ay * dy) / dd, 0.0), 1.0)
    lower = max(math.hypot(ax + tr * dx, ay + tr * dy) - R, abs(ah + th * dh) - H)
    best = min(
        _disc_sdf(ax + th * dx, ay + th * dy, ah + th * dh, R, H),
        _disc_sdf(ax + tr * dx, ay + tr * dy, ah + tr * dh, R, H),
    )
    if best <= lower:  # a point attains the lower bound: it is the minimum
        return best
    # golden-section search of the convex function on [0, 1]
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    lo, hi = 0.0, 1.0
    t1, t2 = hi - g, g
    f1 = _disc_sdf(ax + t1 * dx, ay + t1 * dy, ah + t1 * dh, R, H)
    f2 = _disc_sdf(ax + t2 * dx, ay + t2 * dy, ah + t2 * dh, R, H)
    for _ in range(GOLDEN_ITERATIONS):
        if f1 <= f2:
            hi, t2, f2 = t2, t1, f1
            t1 = hi - g * (hi - lo)
            f1 = _disc_sdf(ax + t1 * dx, ay + t1 * dy, ah + t1 * dh, R, H)
        else:
            lo, t1, f1 = t1, t2, f2
            t2 = lo + g * (hi - lo)
            f2 = _disc_sdf(ax + t2 * dx, ay + t2 * dy, ah + t2 * dh, R, H)
    for t in (0.0, 1.0):  # the ends, which the bracket approaches but never evaluates
        best = min(best, _disc_sdf(ax + t * dx, ay + t * dy, ah + t * dh, R, H))
    return min(best, f1, f2)


@njit(cache=True, no_cfunc_wrapper=True)
def _to_plate(p, R, t, zc, out) -> None:
    """``p`` in {I} to the plate frame (rotation ``R``, origin ``t`` in {I}), ``z`` from the plate's mid-plane."""
    x, y, z = p[0] - t[0], p[1] - t[1], p[2] - t[2]
    out[0] = R[0, 0] * x + R[1, 0] * y + R[2, 0] * z
    out[1] = R[0, 1] * x + R[1, 1] * y + R[2, 1] * z
    out[2] = R[0, 2] * x + R[1, 2] * y + R[2, 2] * z - zc


@njit(cache=True, no_cfunc_wrapper=True)
def leg_clearances_kernel(u, o, R_B, t_B, R_M, t_M, radius, exclusion, plates, c, k, a, bb, w) -> None:
    """The clearance ``c (6,)`` [m] of each leg of one pose and the partner ``k (6,)`` that sets it (a leg 0..5,
    :data:`BASE_PLATE` or :data:`PLATFORM_PLATE`).

    Args:
        u, o: the joint centres ``u_i`` and ``o_i`` in {I}, ``(6, 3)`` [m]; leg i is the capsule of ``radius``
            around ``[u_i, o_i]``.
        R_B, t_B: the base rotation and origin in {I}; R_M, t_M: the platform's.
        exclusion: against a plate, the leg's part within ``min(exclusion, b_i / 2)`` of its joint on that plate
            is left out (the joint's own region; ``docs/interference.md``) [m].
        plates: ``(2, 3)``: radius, lower and upper face ``z`` of the base plate in {B} and of the platform plate
            in {M} [m].
        a, bb, w: scratch ``(3,)`` arrays.
    """
    for i in range(6):
        c[i] = math.inf
        k[i] = -1
    for i in range(6):
        for j in range(i + 1, 6):
            d = segment_distance(u[i], o[i], u[j], o[j]) - 2.0 * radius
            if d < c[i]:
                c[i], k[i] = d, j
            if d < c[j]:
                c[j], k[j] = d, i
    for p in range(2):
        R, t = (R_B, t_B) if p == 0 else (R_M, t_M)
        Rp, zlo, zhi = plates[p, 0], plates[p, 1], plates[p, 2]
        H, zc = 0.5 * (zhi - zlo), 0.5 * (zhi + zlo)
        for i in range(6):
            ex, ey, ez = o[i, 0] - u[i, 0], o[i, 1] - u[i, 1], o[i, 2] - u[i, 2]
            b = math.sqrt(ex * ex + ey * ey + ez * ez)
            f = min(exclusion, 0.5 * b) / b if b > 0.0 else 0.0
            if p == 0:  # from the base joint's side: skip [u_i, u_i + f (o_i - u_i))
                for r in range(3):
                    w[r] = u[i, r] + f * (o[i, r] - u[i, r])
                _to_plate(w, R, t, zc, a)
                _to_plate(o[i], R, t, zc, bb)
            else:
                for r in range(3):
                    w[r] = o[i, r] - f * (o[i, r] - u[i, r])
                _to_plate(u[i], R, t, zc, a)
                _to_plate(w, R, t, zc, bb)
            d = segment_plate_distance(a, bb, Rp, H) - radius
            if d < c[i]:
                c[i], k[i] = d, BASE_PLATE + p


@njit(cache=True, no_cfunc_wrapper=True)
def joint_centres(t, t_B, anchors, base_anchors, R, R_B, u, o) -> None:
    """The joint centres ``u, o (6, 3)`` in {I} from the positions ``t, t_B`` (their first three entries: a pose
    does) and the rotations ``R, R_B`` of the platform and the base: ``o_i = t + R a_i``, ``u_i = t_B + R_B b_i``."""
    for i in range(6):
        for r in range(3):
            o[i, r] = t[r] + R[r, 0] * anchors[i, 0] + R[r, 1] * anchors[i, 1] + R[r, 2] * anchors[i, 2]
            u[i, r] = t_B[r] + R_B[r, 0] * base_anchors[i, 0] + R_B[r, 1] * base_anchors[i, 1]
            u[i, r] += R_B[r, 2] * base_anchors[i, 2]
