"""The compiled tree-state kernel: platform and base states to the tree's ``(q, v, a)`` and velocity maps.

This is the closed-form loop-closure solution of :meth:`hexapod_pin.model.HexapodModel.tree_state`
(``method="kinematic"``, whose docstring and :meth:`~hexapod_pin.model.HexapodModel._leg_rows` derive it), written
leg by leg in scalar arithmetic and compiled with numba, for the single-sample loops of the controller and the
plant (a few microseconds instead of about a millisecond of small numpy operations). The same formulas, one
implementation per speed; ``tests/test_tree_kernel.py`` checks this kernel against the numpy path and against
Pinocchio's constraint solve (``method="constraints"``) to 1e-12.

Per leg ``i`` (all vectors in {I}): ``r = R o_i``, ``rho = R_B u_i``, ``b e = t + r - t_B - rho``; the U-joint
angles from ``e`` in the mounting frame; ``w = v + omega x r - v_B - omega_B x rho``, ``b_dot = e . w``,
``s = e_dot - omega_B x e``, ``theta2_dot = x_L . s``, ``theta1_dot = -(y_L . s) / cos(theta2)``; the rows of the
velocity maps ``S_P``, ``S_B`` and the drift ``c`` (the tree acceleration for ``A = A_B = 0``).

Outputs are written into caller-owned arrays (no allocation per call). Nothing here checks limits or values:
the callers do (:mod:`hexapod_pin.workspace`, the plant's checks).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Columns of the per-leg output ``legs``: length [m], U-joint angles [rad], spherical cone angle [rad], b_dot [m/s].
LEG_B, LEG_THETA1, LEG_THETA2, LEG_SPHERICAL, LEG_B_DOT = range(5)
LEG_COLUMNS = 5


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def rotation_from_cardan(angles: np.ndarray, R: np.ndarray) -> None:
    """``R = Rx(alpha) Ry(beta) Rz(gamma)`` into ``R`` ``(3, 3)`` (as :func:`hexapod_pin.rotations.rotation_matrix`)."""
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


@njit(cache=True)
def _quaternion(R: np.ndarray, out: np.ndarray, k: int) -> None:
    """Unit quaternion ``(x, y, z, w)`` of ``R`` into ``out[k:k+4]``, ``w >= 0`` (Shepperd's method)."""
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


@njit(cache=True)
def _free_flyer(R, t, V, A, iq, iv, q, v, a, S) -> None:
    """A free-flyer's ``q``, local ``v``, ``a`` and its rows ``S[iv:iv+6] = diag(R^T, R^T)``."""
    q[iq], q[iq + 1], q[iq + 2] = t[0], t[1], t[2]
    _quaternion(R, q, iq + 3)
    for i in range(3):
        vl = R[0, i] * V[0] + R[1, i] * V[1] + R[2, i] * V[2]
        wl = R[0, i] * V[3] + R[1, i] * V[4] + R[2, i] * V[5]
        v[iv + i], v[iv + 3 + i] = vl, wl
        a[iv + i] = R[0, i] * A[0] + R[1, i] * A[1] + R[2, i] * A[2]
        a[iv + 3 + i] = R[0, i] * A[3] + R[1, i] * A[4] + R[2, i] * A[5]
        for j in range(3):
            S[iv + i, j] = R[j, i]
            S[iv + 3 + i, 3 + j] = R[j, i]
    # Pinocchio's free-flyer acceleration is the spatial one: a_lin = R^T t_ddot - (R^T omega) x (R^T t_dot).
    c0, c1, c2 = _cross(v[iv + 3], v[iv + 4], v[iv + 5], v[iv], v[iv + 1], v[iv + 2])
    a[iv] -= c0
    a[iv + 1] -= c1
    a[iv + 2] -= c2


@njit(cache=True)
def tree_state(
    R: np.ndarray,
    t: np.ndarray,
    V: np.ndarray,
    A: np.ndarray,
    R_B: np.ndarray,
    t_B: np.ndarray,
    V_B: np.ndarray,
    A_B: np.ndarray,
    platform_anchors: np.ndarray,
    base_anchors: np.ndarray,
    R_BU: np.ndarray,
    spherical_axes: np.ndarray,
    leg_length_min: float,
    stroke_scale: float,
    helical: bool,
    leg_q: np.ndarray,
    leg_v: np.ndarray,
    pq: int,
    pv: int,
    bq: int,
    bv: int,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    S_P: np.ndarray,
    S_B: np.ndarray,
    J_p: np.ndarray,
    J_B: np.ndarray,
    legs: np.ndarray,
) -> None:
    """One sample: fill ``q (nq,)``, ``v, a (nv,)``, ``S_P, S_B (nv, 6)``, ``J_p, J_B (6, 6)``, ``legs (6, 5)``.

    Inputs in {I}: platform rotation ``R (3, 3)``, TCP position ``t (3,)``, twist ``V = [t_dot; omega]`` and
    acceleration ``A`` ``(6,)``; the same for the base (``R_B``, ``t_B``, ``V_B``, ``A_B``). ``bq = bv = -1`` for a
    fixed base (the base inputs must then be the identity and zeros). ``S_P`` and ``S_B`` must be zero outside the
    rows written here (the caller allocates them zeroed once; the written rows are the same every call).
    """
    _free_flyer(R, t, V, A, pq, pv, q, v, a, S_P)
    if bq >= 0:
        _free_flyer(R_B, t_B, V_B, A_B, bq, bv, q, v, a, S_B)
    R_IU = np.empty((3, 3))
    vx, vy, vz, wx, wy, wz = V[0], V[1], V[2], V[3], V[4], V[5]
    vbx, vby, vbz, wbx, wby, wbz = V_B[0], V_B[1], V_B[2], V_B[3], V_B[4], V_B[5]
    for i in range(6):
        ox, oy, oz = platform_anchors[i, 0], platform_anchors[i, 1], platform_anchors[i, 2]
        rx = R[0, 0] * ox + R[0, 1] * oy + R[0, 2] * oz
        ry = R[1, 0] * ox + R[1, 1] * oy + R[1, 2] * oz
        rz = R[2, 0] * ox + R[2, 1] * oy + R[2, 2] * oz
        ux, uy, uz = base_anchors[i, 0], base_anchors[i, 1], base_anchors[i, 2]
        hx = R_B[0, 0] * ux + R_B[0, 1] * uy + R_B[0, 2] * uz
        hy = R_B[1, 0] * ux + R_B[1, 1] * uy + R_B[1, 2] * uz
        hz = R_B[2, 0] * ux + R_B[2, 1] * uy + R_B[2, 2] * uz
        bx, by, bz = t[0] + rx - t_B[0] - hx, t[1] + ry - t_B[1] - hy, t[2] + rz - t_B[2] - hz
        b = math.sqrt(bx * bx + by * by + bz * bz)
        ex, ey, ez = bx / b, by / b, bz / b
        # R_IU = R_B R_BU_i and the leg direction in {U_i}.
        U = R_IU  # scratch (3, 3), no allocation per leg
        for r_ in range(3):
            for c_ in range(3):
                U[r_, c_] = R_B[r_, 0] * R_BU[i, 0, c_] + R_B[r_, 1] * R_BU[i, 1, c_] + R_B[r_, 2] * R_BU[i, 2, c_]
        eu0 = U[0, 0] * ex + U[1, 0] * ey + U[2, 0] * ez
        eu1 = U[0, 1] * ex + U[1, 1] * ey + U[2, 1] * ez
        eu2 = U[0, 2] * ex + U[1, 2] * ey + U[2, 2] * ez
        th1 = math.atan2(-eu1, eu2)
        th2 = math.atan2(eu0, math.hypot(eu1, eu2))
        # Spherical joint: the leg direction in {M} against the mounting axis.
        em0 = R[0, 0] * ex + R[1, 0] * ey + R[2, 0] * ez
        em1 = R[0, 1] * ex + R[1, 1] * ey + R[2, 1] * ez
        em2 = R[0, 2] * ex + R[1, 2] * ey + R[2, 2] * ez
        n0, n1, n2 = spherical_axes[i, 0], spherical_axes[i, 1], spherical_axes[i, 2]
        k0, k1, k2 = _cross(em0, em1, em2, n0, n1, n2)
        sph = math.atan2(math.sqrt(k0 * k0 + k1 * k1 + k2 * k2), em0 * n0 + em1 * n1 + em2 * n2)
        c1, s1, c2, s2 = math.cos(th1), math.sin(th1), math.cos(th2), math.sin(th2)
        # x_L = R_IU (c2, s1 s2, -c1 s2), y_L = R_IU (0, c1, s1), a1 = R_IU e_x.
        xlx = U[0, 0] * c2 + U[0, 1] * s1 * s2 - U[0, 2] * c1 * s2
        xly = U[1, 0] * c2 + U[1, 1] * s1 * s2 - U[1, 2] * c1 * s2
        xlz = U[2, 0] * c2 + U[2, 1] * s1 * s2 - U[2, 2] * c1 * s2
        ylx = U[0, 1] * c1 + U[0, 2] * s1
        yly = U[1, 1] * c1 + U[1, 2] * s1
        ylz = U[2, 1] * c1 + U[2, 2] * s1
        a1x, a1y, a1z = U[0, 0], U[1, 0], U[2, 0]
        # Velocities: w = v + omega x r - v_B - omega_B x rho.
        p0, p1, p2 = _cross(wx, wy, wz, rx, ry, rz)
        h0, h1, h2 = _cross(wbx, wby, wbz, hx, hy, hz)
        w0, w1, w2 = vx + p0 - vbx - h0, vy + p1 - vby - h1, vz + p2 - vbz - h2
        bd = ex * w0 + ey * w1 + ez * w2
        ed0, ed1, ed2 = (w0 - bd * ex) / b, (w1 - bd * ey) / b, (w2 - bd * ez) / b
        k0, k1, k2 = _cross(wbx, wby, wbz, ex, ey, ez)
        sv0, sv1, sv2 = ed0 - k0, ed1 - k1, ed2 - k2
        t2d = xlx * sv0 + xly * sv1 + xlz * sv2
        t1d = -(ylx * sv0 + yly * sv1 + ylz * sv2) / c2
        # Drift with A = A_B = 0.
        p0, p1, p2 = _cross(wx, wy, wz, p0, p1, p2)
        h0, h1, h2 = _cross(wbx, wby, wbz, h0, h1, h2)
        wd0, wd1, wd2 = p0 - h0, p1 - h1, p2 - h2
        bdd = ed0 * w0 + ed1 * w1 + ed2 * w2 + ex * wd0 + ey * wd1 + ez * wd2
        edd0 = (wd0 - bdd * ex - 2.0 * bd * ed0) / b
        edd1 = (wd1 - bdd * ey - 2.0 * bd * ed1) / b
        edd2 = (wd2 - bdd * ez - 2.0 * bd * ed2) / b
        k0, k1, k2 = _cross(wbx, wby, wbz, ed0, ed1, ed2)
        sd0, sd1, sd2 = edd0 - k0, edd1 - k1, edd2 - k2
        olx, oly, olz = wbx + t1d * a1x + t2d * ylx, wby + t1d * a1y + t2d * yly, wbz + t1d * a1z + t2d * ylz
        k0, k1, k2 = _cross(olx, oly, olz, xlx, xly, xlz)
        t2dd = k0 * sv0 + k1 * sv1 + k2 * sv2 + xlx * sd0 + xly * sd1 + xlz * sd2
        k0, k1, k2 = _cross(olx, oly, olz, ylx, yly, ylz)
        t1dd = -(k0 * sv0 + k1 * sv1 + k2 * sv2 + ylx * sd0 + yly * sd1 + ylz * sd2) / c2 + t1d * t2d * s2 / c2
        # Rows of S_P: theta1 = -[y_L, r x y_L] / (b c2), theta2 = [x_L, r x x_L] / b, b = [e, r x e].
        j1, j2, j3 = leg_v[i, 0], leg_v[i, 1], leg_v[i, 2]
        ry0, ry1, ry2 = _cross(rx, ry, rz, ylx, yly, ylz)
        rx0, rx1, rx2 = _cross(rx, ry, rz, xlx, xly, xlz)
        re0, re1, re2 = _cross(rx, ry, rz, ex, ey, ez)
        f1, f2 = -1.0 / (b * c2), 1.0 / b
        S_P[j1, 0], S_P[j1, 1], S_P[j1, 2] = f1 * ylx, f1 * yly, f1 * ylz
        S_P[j1, 3], S_P[j1, 4], S_P[j1, 5] = f1 * ry0, f1 * ry1, f1 * ry2
        S_P[j2, 0], S_P[j2, 1], S_P[j2, 2] = f2 * xlx, f2 * xly, f2 * xlz
        S_P[j2, 3], S_P[j2, 4], S_P[j2, 5] = f2 * rx0, f2 * rx1, f2 * rx2
        S_P[j3, 0], S_P[j3, 1], S_P[j3, 2] = stroke_scale * ex, stroke_scale * ey, stroke_scale * ez
        S_P[j3, 3], S_P[j3, 4], S_P[j3, 5] = stroke_scale * re0, stroke_scale * re1, stroke_scale * re2
        J_p[i, 0], J_p[i, 1], J_p[i, 2], J_p[i, 3], J_p[i, 4], J_p[i, 5] = ex, ey, ez, re0, re1, re2
        he0, he1, he2 = _cross(hx, hy, hz, ex, ey, ez)
        J_B[i, 0], J_B[i, 1], J_B[i, 2], J_B[i, 3], J_B[i, 4], J_B[i, 5] = ex, ey, ez, he0, he1, he2
        if bq >= 0:
            # Rows of S_B: theta1 = ([y_L, rho x y_L] / b - [0, x_L]) / c2,
            # theta2 = -[x_L, rho x x_L] / b - [0, y_L], b = -[e, rho x e].
            hy0, hy1, hy2 = _cross(hx, hy, hz, ylx, yly, ylz)
            hx0, hx1, hx2 = _cross(hx, hy, hz, xlx, xly, xlz)
            g1 = 1.0 / (b * c2)
            S_B[j1, 0], S_B[j1, 1], S_B[j1, 2] = g1 * ylx, g1 * yly, g1 * ylz
            S_B[j1, 3] = g1 * hy0 - xlx / c2
            S_B[j1, 4] = g1 * hy1 - xly / c2
            S_B[j1, 5] = g1 * hy2 - xlz / c2
            S_B[j2, 0], S_B[j2, 1], S_B[j2, 2] = -f2 * xlx, -f2 * xly, -f2 * xlz
            S_B[j2, 3], S_B[j2, 4], S_B[j2, 5] = -f2 * hx0 - ylx, -f2 * hx1 - yly, -f2 * hx2 - ylz
            S_B[j3, 0], S_B[j3, 1], S_B[j3, 2] = -stroke_scale * ex, -stroke_scale * ey, -stroke_scale * ez
            S_B[j3, 3], S_B[j3, 4], S_B[j3, 5] = -stroke_scale * he0, -stroke_scale * he1, -stroke_scale * he2
        # Configuration, velocity and acceleration of the leg joints.
        q[leg_q[i, 0]], q[leg_q[i, 1]] = th1, th2
        q[leg_q[i, 2]] = (b - leg_length_min) * stroke_scale if helical else b
        v[j1], v[j2], v[j3] = t1d, t2d, bd * stroke_scale
        a[j1], a[j2], a[j3] = t1dd, t2dd, bdd * stroke_scale
        for j in (j1, j2, j3):
            acc = 0.0
            for c in range(6):
                acc += S_P[j, c] * A[c]
                if bq >= 0:
                    acc += S_B[j, c] * A_B[c]
            a[j] += acc
        legs[i, 0], legs[i, 1], legs[i, 2], legs[i, 3], legs[i, 4] = b, th1, th2, sph, bd


@njit(cache=True)
def tree_state_batch(
    R, t, V, A, R_B, t_B, V_B, A_B, platform_anchors, base_anchors, R_BU, spherical_axes, leg_length_min,
    stroke_scale, helical, leg_q, leg_v, pq, pv, bq, bv, q, v, a, S_P, S_B, J_p, J_B, legs,
) -> None:  # fmt: skip
    """:func:`tree_state` over a batch: every array argument gains a leading ``(N,)`` except the design's."""
    for k in range(R.shape[0]):
        tree_state(
            R[k], t[k], V[k], A[k], R_B[k], t_B[k], V_B[k], A_B[k], platform_anchors, base_anchors, R_BU,
            spherical_axes, leg_length_min, stroke_scale, helical, leg_q, leg_v, pq, pv, bq, bv,
            q[k], v[k], a[k], S_P[k], S_B[k], J_p[k], J_B[k], legs[k],
        )  # fmt: skip


@njit(cache=True)
def project(S: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out (6,) = S^T x`` for ``S (nv, 6)``, ``x (nv,)``."""
    for c in range(6):
        acc = 0.0
        for j in range(S.shape[0]):
            acc += S[j, c] * x[j]
        out[c] = acc


@njit(cache=True)
def platform_terms(S_P, S_B, M_t, h_t, g_t, gravity, M, M_B, G, g) -> None:
    """``M = S_P^T M_t S_P``, ``M_B = S_P^T M_t S_B``, ``g``, ``G = S_P^T h_t - g`` for one sample.

    ``h_t = rnea(q, v, c)`` (velocity terms and gravity at the drift acceleration ``c``). With a moving base
    (``g_t`` of length 0) gravity needs no tree call: it is the inertial force of the whole machine, platform and
    base, accelerated upwards by ``gravity`` (the equivalence principle; Pinocchio's gravity is exactly that
    acceleration of the root): ``g = (M + M_B) [0, 0, gravity, 0, 0, 0]``. A fixed base has no such freedom
    (``S_B = 0``): then ``g = S_P^T g_t`` with ``g_t = computeGeneralizedGravity(q)``.
    """
    S_Pt = S_P.T
    M[:, :] = np.dot(S_Pt, np.dot(M_t, S_P))
    M_B[:, :] = np.dot(S_Pt, np.dot(M_t, S_B))
    if g_t.shape[0] == 0:
        for r in range(6):
            g[r] = gravity * (M[r, 2] + M_B[r, 2])
    else:
        g[:] = np.dot(S_Pt, g_t)
    G[:] = np.dot(S_Pt, h_t) - g


@njit(cache=True)
def platform_terms_batch(S_P, S_B, M_t, h_t, g_t, gravity, M, M_B, G, g) -> None:
    """:func:`platform_terms` over a batch: every array gains a leading ``(N,)`` (``g_t`` is ``(N, 0)`` or
    ``(N, nv)``)."""
    for k in range(S_P.shape[0]):
        platform_terms(S_P[k], S_B[k], M_t[k], h_t[k], g_t[k], gravity, M[k], M_B[k], G[k], g[k])


@njit(cache=True)
def add_body_velocity_terms(R, com, theta_O, mass, twist, out) -> None:
    """``out += [m w x (w x s); w x (Theta w)]`` for one rigid body about its frame origin (eq. 28's velocity terms).

    ``R (3, 3)``: body rotation; ``com (3,)``, ``theta_O (3, 3)``: centre of gravity and inertia about the origin in
    the body frame; ``twist (6,)``: ``[t_dot; omega]`` in {I}; ``out (6,)`` in {I}: ``s = R com``,
    ``Theta = R theta_O R^T``.
    """
    wx, wy, wz = twist[3], twist[4], twist[5]
    sx = R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2]
    sy = R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2]
    sz = R[2, 0] * com[0] + R[2, 1] * com[1] + R[2, 2] * com[2]
    c0, c1, c2 = _cross(wx, wy, wz, sx, sy, sz)
    c0, c1, c2 = _cross(wx, wy, wz, c0, c1, c2)
    out[0] += mass * c0
    out[1] += mass * c1
    out[2] += mass * c2
    # Theta w = R theta_O R^T w
    m0 = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
    m1 = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
    m2 = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz
    n0 = theta_O[0, 0] * m0 + theta_O[0, 1] * m1 + theta_O[0, 2] * m2
    n1 = theta_O[1, 0] * m0 + theta_O[1, 1] * m1 + theta_O[1, 2] * m2
    n2 = theta_O[2, 0] * m0 + theta_O[2, 1] * m1 + theta_O[2, 2] * m2
    hx = R[0, 0] * n0 + R[0, 1] * n1 + R[0, 2] * n2
    hy = R[1, 0] * n0 + R[1, 1] * n1 + R[1, 2] * n2
    hz = R[2, 0] * n0 + R[2, 1] * n1 + R[2, 2] * n2
    c0, c1, c2 = _cross(wx, wy, wz, hx, hy, hz)
    out[3] += c0
    out[4] += c1
    out[5] += c2


__all__ = [
    "LEG_COLUMNS",
    "add_body_velocity_terms",
    "platform_terms",
    "platform_terms_batch",
    "project",
    "rotation_from_cardan",
    "tree_state",
    "tree_state_batch",
]
