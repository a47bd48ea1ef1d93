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
def platform_forces_batch(M, M_B, G, g, A, A_B, J_p, F) -> None:
    """``F = J_p^-T (M A + M_B A_B + G + g)`` over a batch (``A``, ``A_B``: ``(N, 6)``, zeros when absent)."""
    for k in range(M.shape[0]):
        rhs = np.dot(M[k], A[k]) + np.dot(M_B[k], A_B[k]) + G[k] + g[k]
        F[k] = np.linalg.solve(J_p[k].T.copy(), rhs)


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


@njit(cache=True)
def _solve_spd6(M, b, x) -> None:
    """``x = M^-1 b`` for a symmetric positive definite ``M (6, 6)`` (Cholesky, no allocation but the factor)."""
    L = np.zeros((6, 6))
    for j in range(6):
        acc = M[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        L[j, j] = math.sqrt(acc)
        for i in range(j + 1, 6):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    for i in range(6):  # L y = b
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(5, -1, -1):  # L^T x = y
        acc = x[i]
        for k in range(i + 1, 6):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@njit(cache=True)
def reduced_acceleration(S_P, S_B, M_t, h_t, J_p, J_B, legs, F, V_B, A, out) -> None:
    """Forward dynamics in platform coordinates for one sample, with the powers of the servos and of the base.

    ``M A = J_p^T F - S_P^T h_t`` with ``M = S_P^T M_t S_P`` and ``h_t = rnea(q, v, c + S_B A_B)`` (everything but
    the platform acceleration). Writes ``A (6,)`` ``[t_ddot; omega_dot]`` in {I} and ``out (2,)``: the servo power
    ``F . b_dot`` and the base power ``V_B . (S_B^T tau + J_B^T F)`` [W], where ``tau = h_t + M_t S_P A`` is the
    tree's generalised force and ``S_B^T tau + J_B^T F`` the base's share of it (what drives the prescribed base).
    """
    S_Pt = S_P.T
    MS = np.dot(M_t, S_P)
    M = np.dot(S_Pt, MS)
    rhs = np.dot(J_p.T, F) - np.dot(S_Pt, h_t)
    _solve_spd6(M, rhs, A)
    p_servo = 0.0
    for i in range(6):
        p_servo += F[i] * legs[i, LEG_B_DOT]
    tau = h_t + np.dot(MS, A)
    f_B = np.dot(S_B.T, tau) + np.dot(J_B.T, F)
    out[0] = p_servo
    out[1] = np.dot(V_B, f_B)


@njit(cache=True)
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


@njit(cache=True)
def platform_rate(x: np.ndarray, V: np.ndarray, out: np.ndarray) -> None:
    """Rate of the platform coordinates ``x = [t (3), quaternion (4)]`` for the twist ``V`` in {I}: ``out (7,)``.

    ``t_dot = V[:3]``; the quaternion's rate for an angular velocity ``omega`` in {I} is ``1/2 [omega; 0] (x) q``.
    """
    qx, qy, qz, qw = x[3], x[4], x[5], x[6]
    ox, oy, oz = V[3], V[4], V[5]
    out[0], out[1], out[2] = V[0], V[1], V[2]
    out[3] = 0.5 * (ox * qw + oy * qz - oz * qy)
    out[4] = 0.5 * (oy * qw + oz * qx - ox * qz)
    out[5] = 0.5 * (oz * qw + ox * qy - oy * qx)
    out[6] = -0.5 * (ox * qx + oy * qy + oz * qz)


@njit(cache=True)
def advance_pose(x: np.ndarray, V: np.ndarray, dt: float, out: np.ndarray) -> None:
    """``out = [t + dt V[:3], exp(dt omega) q]``: one exact rotation step for a constant angular velocity in {I}."""
    ox, oy, oz = V[3] * dt, V[4] * dt, V[5] * dt
    th = math.sqrt(ox * ox + oy * oy + oz * oz)
    if th < 1e-8:
        c, s = 1.0 - th * th / 8.0, 0.5 - th * th / 48.0
    else:
        c, s = math.cos(0.5 * th), math.sin(0.5 * th) / th
    ex, ey, ez, ew = s * ox, s * oy, s * oz, c  # the step's rotation, applied on the left ({I} side)
    qx, qy, qz, qw = x[3], x[4], x[5], x[6]
    out[0], out[1], out[2] = x[0] + dt * V[0], x[1] + dt * V[1], x[2] + dt * V[2]
    out[3] = ew * qx + ex * qw + ey * qz - ez * qy
    out[4] = ew * qy + ey * qw + ez * qx - ex * qz
    out[5] = ew * qz + ez * qw + ex * qy - ey * qx
    out[6] = ew * qw - ex * qx - ey * qy - ez * qz
    n = math.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2 + out[6] ** 2)
    for i in range(3, 7):
        out[i] /= n


@njit(cache=True)
def cardan_from_rotation(R: np.ndarray, pose: np.ndarray) -> float:
    """Cardan angles of ``R`` into ``pose[3:6]`` (as :func:`hexapod_pin.rotations.cardan_angles`); returns
    ``cos(beta)`` so that the caller can refuse the singularity at ``beta = +-90 deg``."""
    cb = math.hypot(R[0, 0], R[0, 1])
    pose[3] = math.atan2(-R[1, 2], R[2, 2])
    pose[4] = math.atan2(R[0, 2], cb)
    pose[5] = math.atan2(-R[0, 1], R[0, 0])
    return cb


@njit(cache=True)
def servo_moments(J_p: np.ndarray, rhs: np.ndarray, pitch: float) -> np.ndarray:
    """``P J_p^-T rhs`` ``(6,)``: the spindle moments [N m] for the platform force ``rhs = J_p^T F``."""
    return pitch * np.linalg.solve(J_p.T.copy(), rhs)


@njit(cache=True)
def closure_error(
    q, platform_anchors, base_anchors, R_BU, leg_length_min, stroke_scale, helical, leg_q, pq, bq
) -> float:
    """The largest tip-anchor distance [m] of a tree configuration ``q`` by the tree's own forward kinematics.

    The tip of leg ``i`` is ``t_B + R_B (u_i + R_BU_i Rx(theta1) Ry(theta2) [0, 0, b])`` (the U-joint, then the
    stroke along the leg axis; ``b = b_min + P phi`` for the helical coordinate), the anchor ``t + R o_i``; the
    base is at {I} when ``bq < 0``. This is the forward map of the joint coordinates, independent of the
    closed-form inverse that produced them (a test checks it against Pinocchio's forward kinematics).
    """
    R = np.empty((3, 3))
    R_B = np.eye(3)
    quaternion_to_rotation(q, pq + 3, R)
    tBx, tBy, tBz = 0.0, 0.0, 0.0
    if bq >= 0:
        quaternion_to_rotation(q, bq + 3, R_B)
        tBx, tBy, tBz = q[bq], q[bq + 1], q[bq + 2]
    worst = 0.0
    for i in range(6):
        th1, th2 = q[leg_q[i, 0]], q[leg_q[i, 1]]
        c = q[leg_q[i, 2]]
        b = leg_length_min + c / stroke_scale if helical else c
        c1, s1, c2, s2 = math.cos(th1), math.sin(th1), math.cos(th2), math.sin(th2)
        # Rx(th1) Ry(th2) e_z = (s2, -s1 c2, c1 c2)
        lx, ly, lz = b * s2, -b * s1 * c2, b * c1 * c2
        px = base_anchors[i, 0] + R_BU[i, 0, 0] * lx + R_BU[i, 0, 1] * ly + R_BU[i, 0, 2] * lz
        py = base_anchors[i, 1] + R_BU[i, 1, 0] * lx + R_BU[i, 1, 1] * ly + R_BU[i, 1, 2] * lz
        pz = base_anchors[i, 2] + R_BU[i, 2, 0] * lx + R_BU[i, 2, 1] * ly + R_BU[i, 2, 2] * lz
        ox, oy, oz = platform_anchors[i, 0], platform_anchors[i, 1], platform_anchors[i, 2]
        dx = tBx + R_B[0, 0] * px + R_B[0, 1] * py + R_B[0, 2] * pz - q[pq] - R[0, 0] * ox - R[0, 1] * oy - R[0, 2] * oz
        dy = (
            tBy
            + R_B[1, 0] * px
            + R_B[1, 1] * py
            + R_B[1, 2] * pz
            - q[pq + 1]
            - R[1, 0] * ox
            - R[1, 1] * oy
            - R[1, 2] * oz
        )
        dz = (
            tBz
            + R_B[2, 0] * px
            + R_B[2, 1] * py
            + R_B[2, 2] * pz
            - q[pq + 2]
            - R[2, 0] * ox
            - R[2, 1] * oy
            - R[2, 2] * oz
        )
        worst = max(worst, math.sqrt(dx * dx + dy * dy + dz * dz))
    return worst


@njit(cache=True)
def rk4_stage(x, V, kx, kv, h, xs, Vs) -> None:
    """An RK4 stage state: ``xs = x + h kx`` (quaternion renormalised), ``Vs = V + h kv``."""
    for i in range(7):
        xs[i] = x[i] + h * kx[i]
    n = math.sqrt(xs[3] ** 2 + xs[4] ** 2 + xs[5] ** 2 + xs[6] ** 2)
    for i in range(3, 7):
        xs[i] /= n
    for i in range(6):
        Vs[i] = V[i] + h * kv[i]


@njit(cache=True)
def rk4_combine(x, V, kx, kv, dt, x1, V1) -> None:
    """``x1 = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`` (quaternion renormalised), the same for ``V1``; ``kx (4, 7)``,
    ``kv (4, 6)``."""
    h = dt / 6.0
    for i in range(7):
        x1[i] = x[i] + h * (kx[0, i] + 2.0 * kx[1, i] + 2.0 * kx[2, i] + kx[3, i])
    n = math.sqrt(x1[3] ** 2 + x1[4] ** 2 + x1[5] ** 2 + x1[6] ** 2)
    for i in range(3, 7):
        x1[i] /= n
    for i in range(6):
        V1[i] = V[i] + h * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])


@njit(cache=True)
def within_limits(legs, b_min, b_max, u_limit, spherical_limit) -> bool:
    """Whether every leg of the kernel's ``legs (6, 5)`` is inside its stroke, U-joint and spherical limits."""
    for i in range(6):
        b = legs[i, LEG_B]
        if b < b_min or b > b_max:
            return False
        if abs(legs[i, LEG_THETA1]) > u_limit or abs(legs[i, LEG_THETA2]) > u_limit:
            return False
        if legs[i, LEG_SPHERICAL] > spherical_limit:
            return False
    return True


# ---------------------------------------------------------------------------------------------- packed entry points
# A numba call costs about 85 ns per argument; the real-time loops call the kernel a few times per step, so their
# entry points take the design and tree constants packed into two arrays and every output in one workspace:
#   cf (float): platform anchors (18), base anchors (18), R_BU (54), spherical axes (18), b_min, stroke scale;
#   ci (int):   leg_q (18), leg_v (18), pq, pv, bq, bv, helical, nq, nv;
#   ws (float): q (nq), v, a (nv), S_P, S_B (nv x 6), J_p, J_B (36), legs (30), R, R_B (9 each);
#   base (float, 24): R_B (9, row-major), t_B (3), V_B (6), A_B (6), all in {I};
#   rk (float): x (7), V (6), xs (7), Vs (6), kx (4 x 7), kv (4 x 6), power (2), F (6): an RK4 step's state.
CF_SIZE, CI_SIZE, BASE_SIZE = 110, 43, 24
RK_X, RK_V, RK_XS, RK_VS, RK_KX, RK_KV, RK_POWER, RK_F, RK_SIZE = 0, 7, 13, 20, 26, 54, 78, 80, 86


@njit(cache=True)
def workspace_offsets(nq: int, nv: int) -> tuple:
    """Start of each block of ``ws``: q, v, a, S_P, S_B, J_p, J_B, legs, R, R_B, and the total size."""
    o_v = nq
    o_a = o_v + nv
    o_sp = o_a + nv
    o_sb = o_sp + 6 * nv
    o_jp = o_sb + 6 * nv
    o_jb = o_jp + 36
    o_legs = o_jb + 36
    o_r = o_legs + 6 * LEG_COLUMNS
    o_rb = o_r + 9
    return 0, o_v, o_a, o_sp, o_sb, o_jp, o_jb, o_legs, o_r, o_rb, o_rb + 9


@njit(cache=True)
def _packed_call(R, t, V, A, R_B, t_B, V_B, A_B, cf, ci, ws) -> None:
    tree_state(
        R, t, V, A, R_B, t_B, V_B, A_B, cf[0:18].reshape((6, 3)), cf[18:36].reshape((6, 3)),
        cf[36:90].reshape((6, 3, 3)), cf[90:108].reshape((6, 3)), cf[108], cf[109], ci[40] != 0,
        ci[0:18].reshape((6, 3)), ci[18:36].reshape((6, 3)), ci[36], ci[37], ci[38], ci[39],
        *_views(ws, ci[41], ci[42]),
    )  # fmt: skip


@njit(cache=True)
def tree_state_poses(pose, V, A, base_pose, V_B, A_B, cf, ci, ws) -> None:
    """:func:`tree_state` from Cardan poses ``(6,)`` of the platform and the base (``ws`` also keeps R, R_B)."""
    _, _, _, _, _, _, _, _, o_r, o_rb, _ = workspace_offsets(ci[41], ci[42])
    R = ws[o_r : o_r + 9].reshape((3, 3))
    R_B = ws[o_rb : o_rb + 9].reshape((3, 3))
    rotation_from_cardan(pose[3:], R)
    rotation_from_cardan(base_pose[3:], R_B)
    _packed_call(R, pose[:3], V, A, R_B, base_pose[:3], V_B, A_B, cf, ci, ws)


@njit(cache=True)
def tree_state_rk(rk, at, base, cf, ci, ws) -> None:
    """:func:`tree_state` at an RK4 state of ``rk`` (``at = RK_X`` or ``RK_XS``; its twist follows it), with zero
    platform acceleration (``a`` is the drift plus ``S_B A_B``) and the base from ``base (24,)``."""
    _, _, _, _, _, _, _, _, o_r, _, _ = workspace_offsets(ci[41], ci[42])
    R = ws[o_r : o_r + 9].reshape((3, 3))
    quaternion_to_rotation(rk, at + 3, R)
    _packed_call(
        R, rk[at:at + 3], rk[at + 7:at + 13], np.zeros(6), base[0:9].reshape((3, 3)), base[9:12], base[12:18],
        base[18:24], cf, ci, ws,
    )  # fmt: skip


@njit(cache=True)
def _views(ws, nq, nv):
    o_q, o_v, o_a, o_sp, o_sb, o_jp, o_jb, o_legs, o_r, _, _ = workspace_offsets(nq, nv)
    return (
        ws[o_q:o_v], ws[o_v:o_a], ws[o_a:o_sp], ws[o_sp:o_sb].reshape((nv, 6)), ws[o_sb:o_jp].reshape((nv, 6)),
        ws[o_jp:o_jb].reshape((6, 6)), ws[o_jb:o_legs].reshape((6, 6)), ws[o_legs:o_r].reshape((6, LEG_COLUMNS)),
    )  # fmt: skip


@njit(cache=True)
def rk_rates(rk, i, h_next, M_t, h_t, base, next_base, cf, ci, ws) -> None:
    """Stage ``i``'s rates from the tree terms at ``rk``'s stage state: ``kv[i] = A``, ``kx[i]`` the platform
    coordinates' rate; the stage's power of servos and base into ``rk[RK_POWER]`` and its RK4 weight (1, 2, 2, 1)
    times it added to ``rk[RK_POWER + 1]`` (reset at stage 0); then, if ``h_next >= 0``, the next stage state
    ``xs, Vs = x + h_next kx[i], V + h_next kv[i]`` and its tree state at ``next_base`` (into ``ws``)."""
    _, _, _, S_P, S_B, J_p, J_B, legs = _views(ws, ci[41], ci[42])
    kx = rk[RK_KX + 7 * i : RK_KX + 7 * i + 7]
    kv = rk[RK_KV + 6 * i : RK_KV + 6 * i + 6]
    xs, Vs = rk[RK_XS:RK_VS], rk[RK_VS:RK_KX]
    power = np.empty(2)
    reduced_acceleration(S_P, S_B, M_t, h_t, J_p, J_B, legs, rk[RK_F:RK_SIZE], base[12:18], kv, power)
    rk[RK_POWER] = power[0] + power[1]
    if i == 0:
        rk[RK_POWER + 1] = 0.0
    rk[RK_POWER + 1] += (2.0 if i == 1 or i == 2 else 1.0) * rk[RK_POWER]
    platform_rate(xs, Vs, kx)
    if h_next >= 0.0:
        rk4_stage(rk[RK_X:RK_V], rk[RK_V:RK_XS], kx, kv, h_next, xs, Vs)
        tree_state_rk(rk, RK_XS, next_base, cf, ci, ws)


@njit(cache=True)
def rk_end(rk, dt, rk4, base, cf, ci, ws) -> float:
    """End a step: ``x, V`` advanced (RK4 combination if ``rk4``, else semi-implicit Euler from stage 0), the tree
    state at the new ``x, V`` and ``base`` into ``ws``; returns the work of servos and base over the step [J]
    (the RK4-weighted stage powers accumulated by :func:`rk_rates` in ``rk``'s power slots)."""
    if rk4:
        rk_finish(rk, dt)
        work = dt / 6.0 * rk[RK_POWER + 1]
    else:
        rk_euler(rk, dt)
        work = dt * rk[RK_POWER + 1]
    tree_state_rk(rk, RK_X, base, cf, ci, ws)
    return work


@njit(cache=True)
def rk_finish(rk, dt) -> None:
    """``x, V`` of ``rk`` advanced by the RK4 combination of its four stages."""
    x1, V1 = np.empty(7), np.empty(6)
    rk4_combine(rk[RK_X:RK_V], rk[RK_V:RK_XS], rk[RK_KX:RK_KV].reshape((4, 7)), rk[RK_KV:RK_POWER].reshape((4, 6)),
                dt, x1, V1)  # fmt: skip
    rk[RK_X:RK_V] = x1
    rk[RK_V:RK_XS] = V1


@njit(cache=True)
def rk_euler(rk, dt) -> None:
    """Semi-implicit Euler from ``rk``'s stage 0: ``V += dt A``, then the pose with the new twist."""
    V = rk[RK_V:RK_XS]
    for i in range(6):
        V[i] += dt * rk[RK_KV + i]
    x1 = np.empty(7)
    advance_pose(rk[RK_X:RK_V], V, dt, x1)
    rk[RK_X:RK_V] = x1


@njit(cache=True)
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
            a = -a
        out[k], out[k + 1], out[k + 2] = th * a[0], th * a[1], th * a[2]


@njit(cache=True)
def pd_command(ref_pose, ref_twist, ref_acc, pose, twist, K_P, K_D, out) -> None:
    """``out = A_ref + K_D (V_ref - V) + K_P e`` (eq. 5), ``e = [t_ref - t; log(R_ref R^T)]`` in {I}."""
    R_ref, R = np.empty((3, 3)), np.empty((3, 3))
    rotation_from_cardan(ref_pose[3:], R_ref)
    rotation_from_cardan(pose[3:], R)
    e = np.empty(6)
    for i in range(3):
        e[i] = ref_pose[i] - pose[i]
    log3(np.dot(R_ref, R.T), e, 3)
    for i in range(6):
        out[i] = ref_acc[i] + K_D[i] * (ref_twist[i] - twist[i]) + K_P[i] * e[i]


__all__ = [
    "LEG_COLUMNS",
    "add_body_velocity_terms",
    "advance_pose",
    "cardan_from_rotation",
    "closure_error",
    "log3",
    "pd_command",
    "platform_forces_batch",
    "platform_rate",
    "platform_terms",
    "platform_terms_batch",
    "project",
    "quaternion_to_rotation",
    "reduced_acceleration",
    "rk4_combine",
    "rk4_stage",
    "rk_end",
    "rk_euler",
    "rk_finish",
    "rk_rates",
    "rotation_from_cardan",
    "servo_moments",
    "tree_state",
    "tree_state_batch",
    "tree_state_poses",
    "tree_state_rk",
    "within_limits",
    "workspace_offsets",
]
