"""The compiled tree-state kernel: platform and base states to the tree's ``(q, v, a)`` and velocity maps.

This is the closed-form loop-closure solution of :meth:`hexapod_pin.model.hexapod_model.HexapodModel.tree_state`
(``method="compiled"``, its default), written leg by leg in scalar arithmetic and compiled with numba: the one
implementation of the formula, used by the batch and the single-sample loops of the controller and the plant.
``tests/test_tree_kernel.py`` and ``tests/test_tree_state.py`` hold it against Pinocchio's constraint solve
(``method="constraints"``) and against a numpy oracle of the same closed form (``tests/tree_state_oracle.py``) to
1e-11.

Per leg ``i`` (all vectors in {I}): ``r = R o_i``, ``rho = R_B u_i``, ``b e = t + r - t_B - rho``; the U-joint
angles from ``e`` in the mounting frame; ``w = v + omega x r - v_B - omega_B x rho``, ``b_dot = e . w``,
``s = e_dot - omega_B x e``, ``theta2_dot = x_L . s``, ``theta1_dot = -(y_L . s) / cos(theta2)``; the rows of the
velocity maps ``S_P``, ``S_B`` and the drift ``c`` (the tree acceleration for ``A = A_B = 0``). With the support
frame ``R_L = R_IB R_BU Rx(theta1) Ry(theta2)`` (axes ``x_L, y_L``, ``z_L = e``) the U-joint turns the leg by
``theta1_dot a1 + theta2_dot y_L`` relative to the base, ``a1 = c2 x_L + s2 e`` in the support frame, which gives
the rates above; differentiating with ``A = A_B = 0``: ``s_dot = e_ddot - omega_B x e_dot``,
``x_L_dot = omega_L x x_L`` (the same for ``y_L``) and
``theta1_ddot = -(y_L_dot . s + y_L . s_dot) / c2 + theta1_dot theta2_dot tan(theta2)``.

Also here: the tree's own forward map of the joint coordinates (:func:`closure_error`), the limit test on the
kernel's per-leg values (:func:`within_limits`), and the packed entry points of the real-time loops
(:func:`tree_state_poses`, :func:`tree_state_packed`); the rotation and quaternion conversions are
:mod:`hexapod_pin._kernels.rotations`.
:mod:`hexapod_pin._kernels.projections`, :mod:`~hexapod_pin._kernels.control` and
:mod:`~hexapod_pin._kernels.plant_step` build the controller's and the plant's compiled steps on them.

Outputs are written into caller-owned arrays (only small scratch arrays are allocated). Nothing here checks
limits or values: the callers do (:mod:`hexapod_pin.kinematics.workspace`, the plant's checks).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import (
    BASE_SIZE,
    CF_SIZE,
    CI_NQ,
    CI_NV,
    CI_SIZE,
    LEG_COLUMNS,
    geometry,
    indices,
    workspace_offsets,
)
from .legs import cone_angle, u_joint_angles
from .rotations import quaternion_from_rotation, quaternion_to_rotation, rotation_from_cardan

#: Columns of the per-leg output ``legs``: length [m], U-joint angles [rad], spherical cone angle [rad], b_dot [m/s].
LEG_B, LEG_THETA1, LEG_THETA2, LEG_SPHERICAL, LEG_B_DOT = range(5)


@njit(cache=True, no_cfunc_wrapper=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, no_cfunc_wrapper=True)
def _free_flyer(R, t, V, A, iq, iv, q, v, a, S) -> None:
    """A free-flyer's ``q``, local ``v``, ``a`` and its rows ``S[iv:iv+6] = diag(R^T, R^T)``."""
    q[iq], q[iq + 1], q[iq + 2] = t[0], t[1], t[2]
    quaternion_from_rotation(R, q, iq + 3)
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


@njit(cache=True, no_cfunc_wrapper=True)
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
        bb = b if b > 0.0 else math.nan  # a zero-length leg has no direction: NaN rows (the callers refuse b = 0)
        ex, ey, ez = bx / bb, by / bb, bz / bb
        # R_IU = R_B R_BU_i and the leg direction in {U_i}.
        U = R_IU  # scratch (3, 3), no allocation per leg
        for r_ in range(3):
            for c_ in range(3):
                U[r_, c_] = R_B[r_, 0] * R_BU[i, 0, c_] + R_B[r_, 1] * R_BU[i, 1, c_] + R_B[r_, 2] * R_BU[i, 2, c_]
        eu0 = U[0, 0] * ex + U[1, 0] * ey + U[2, 0] * ez
        eu1 = U[0, 1] * ex + U[1, 1] * ey + U[2, 1] * ez
        eu2 = U[0, 2] * ex + U[1, 2] * ey + U[2, 2] * ez
        th1, th2, r12 = u_joint_angles(eu0, eu1, eu2)
        # cos and sin of both angles from the direction itself (no trigonometric call); where it does not define
        # them (theta2 = +-90 deg, or a non-finite direction: NaN fails the test) the functions of atan2's angles
        if r12 > 0.0:
            n12 = math.hypot(eu0, r12)
            c1, s1, c2, s2 = eu2 / r12, -eu1 / r12, r12 / n12, eu0 / n12
        else:
            c1, s1, c2, s2 = math.cos(th1), math.sin(th1), math.cos(th2), math.sin(th2)
        # Spherical joint: the leg direction in {M} against the mounting axis.
        em0 = R[0, 0] * ex + R[1, 0] * ey + R[2, 0] * ez
        em1 = R[0, 1] * ex + R[1, 1] * ey + R[2, 1] * ez
        em2 = R[0, 2] * ex + R[1, 2] * ey + R[2, 2] * ez
        sph = cone_angle(em0, em1, em2, spherical_axes[i, 0], spherical_axes[i, 1], spherical_axes[i, 2])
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
        ed0, ed1, ed2 = (w0 - bd * ex) / bb, (w1 - bd * ey) / bb, (w2 - bd * ez) / bb
        k0, k1, k2 = _cross(wbx, wby, wbz, ex, ey, ez)
        sv0, sv1, sv2 = ed0 - k0, ed1 - k1, ed2 - k2
        t2d = xlx * sv0 + xly * sv1 + xlz * sv2
        t1d = -(ylx * sv0 + yly * sv1 + ylz * sv2) / c2
        # Drift with A = A_B = 0.
        p0, p1, p2 = _cross(wx, wy, wz, p0, p1, p2)
        h0, h1, h2 = _cross(wbx, wby, wbz, h0, h1, h2)
        wd0, wd1, wd2 = p0 - h0, p1 - h1, p2 - h2
        bdd = ed0 * w0 + ed1 * w1 + ed2 * w2 + ex * wd0 + ey * wd1 + ez * wd2
        edd0 = (wd0 - bdd * ex - 2.0 * bd * ed0) / bb
        edd1 = (wd1 - bdd * ey - 2.0 * bd * ed1) / bb
        edd2 = (wd2 - bdd * ez - 2.0 * bd * ed2) / bb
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
        f1, f2 = -1.0 / (bb * c2), 1.0 / bb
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
            g1 = 1.0 / (bb * c2)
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


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
def tree_state_cardan_batch(pose, V, A, base_pose, V_B, A_B, cf, ci, q, v, a, S_P, S_B, J_p, J_B, legs) -> bool:
    """:func:`tree_state` over a batch of Cardan poses ``(N, 6)`` of the platform and the base (the rotations
    from :func:`rotation_from_cardan`), the constants packed in ``cf``, ``ci`` (see below); every output gains a
    leading ``(N,)``. The batched paths' one compiled call
    (:meth:`hexapod_pin.model.hexapod_model.HexapodModel.compiled_arrays`). Returns whether a leg has zero length (its
    rows are NaN: the caller refuses it)."""
    zero = False
    R, R_B = np.empty((3, 3)), np.empty((3, 3))
    anchors, base_anchors, R_BU, axes, b_min, scale = geometry(cf)
    helical, leg_q, leg_v, pq, pv, bq, bv = indices(ci)
    for k in range(pose.shape[0]):
        rotation_from_cardan(pose[k, 3:], R)
        rotation_from_cardan(base_pose[k, 3:], R_B)
        tree_state(
            R, pose[k, :3], V[k], A[k], R_B, base_pose[k, :3], V_B[k], A_B[k], anchors, base_anchors, R_BU, axes,
            b_min, scale, helical, leg_q, leg_v, pq, pv, bq, bv,
            q[k], v[k], a[k], S_P[k], S_B[k], J_p[k], J_B[k], legs[k],
        )  # fmt: skip
        for i in range(6):
            if not legs[k, i, 0] > 0.0:
                zero = True
    return zero


@njit(cache=True, no_cfunc_wrapper=True)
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
    tB = np.zeros(3)
    if bq >= 0:
        quaternion_to_rotation(q, bq + 3, R_B)
        for r in range(3):  # an element loop: an array assignment compiles numba's shape-error formatting
            tB[r] = q[bq + r]
    p = np.empty(3)
    worst = 0.0
    for i in range(6):
        th1, th2 = q[leg_q[i, 0]], q[leg_q[i, 1]]
        c = q[leg_q[i, 2]]
        b = leg_length_min + c / stroke_scale if helical else c
        c1, s1, c2, s2 = math.cos(th1), math.sin(th1), math.cos(th2), math.sin(th2)
        # Rx(th1) Ry(th2) e_z = (s2, -s1 c2, c1 c2)
        lx, ly, lz = b * s2, -b * s1 * c2, b * c1 * c2
        for r in range(3):  # the tip in {B}: u_i + R_BU_i l
            p[r] = base_anchors[i, r] + R_BU[i, r, 0] * lx + R_BU[i, r, 1] * ly + R_BU[i, r, 2] * lz
        err2 = 0.0
        for r in range(3):  # tip in {I} minus anchor in {I}
            tip = tB[r] + R_B[r, 0] * p[0] + R_B[r, 1] * p[1] + R_B[r, 2] * p[2]
            anchor = q[pq + r] + R[r, 0] * platform_anchors[i, 0] + R[r, 1] * platform_anchors[i, 1]
            anchor += R[r, 2] * platform_anchors[i, 2]
            err2 += (tip - anchor) ** 2
        worst = max(worst, math.sqrt(err2))
    return worst


@njit(cache=True, no_cfunc_wrapper=True)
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
# The real-time entry points take a model's constants packed (``cf``, ``ci``: :mod:`hexapod_pin._kernels.layout`)
# and write every output into one workspace:
#   ws (float): q (nq), v, a (nv), S_P, S_B (nv x 6), J_p, J_B (36), legs (30), R, R_B (9 each);


@njit(cache=True, no_cfunc_wrapper=True)
def tree_state_packed(R, t, V, A, R_B, t_B, V_B, A_B, cf, ci, ws) -> None:
    """:func:`tree_state` with the constants packed in ``cf``, ``ci`` and every output in ``ws``."""
    q, v, a, S_P, S_B, J_p, J_B, legs = _views(ws, ci[CI_NQ], ci[CI_NV])
    o, u, R_BU, axes, b_min, scale = geometry(cf)
    helical, leg_q, leg_v, pq, pv, bq, bv = indices(ci)
    tree_state(
        R, t, V, A, R_B, t_B, V_B, A_B, o, u, R_BU, axes, b_min, scale, helical, leg_q, leg_v, pq, pv, bq, bv,
        q, v, a, S_P, S_B, J_p, J_B, legs,
    )  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def tree_state_poses(pose, V, A, base_pose, V_B, A_B, cf, ci, ws) -> None:
    """:func:`tree_state` from Cardan poses ``(6,)`` of the platform and the base (``ws`` also keeps R, R_B)."""
    _, _, _, _, _, _, _, _, o_r, o_rb, _ = workspace_offsets(ci[CI_NQ], ci[CI_NV])
    R = ws[o_r : o_r + 9].reshape((3, 3))
    R_B = ws[o_rb : o_rb + 9].reshape((3, 3))
    rotation_from_cardan(pose[3:], R)
    rotation_from_cardan(base_pose[3:], R_B)
    tree_state_packed(R, pose[:3], V, A, R_B, base_pose[:3], V_B, A_B, cf, ci, ws)


@njit(cache=True, no_cfunc_wrapper=True)
def _views(ws, nq, nv):
    o_q, o_v, o_a, o_sp, o_sb, o_jp, o_jb, o_legs, o_r, _, _ = workspace_offsets(nq, nv)
    return (
        ws[o_q:o_v], ws[o_v:o_a], ws[o_a:o_sp], ws[o_sp:o_sb].reshape((nv, 6)), ws[o_sb:o_jp].reshape((nv, 6)),
        ws[o_jp:o_jb].reshape((6, 6)), ws[o_jb:o_legs].reshape((6, 6)), ws[o_legs:o_r].reshape((6, LEG_COLUMNS)),
    )  # fmt: skip


__all__ = [
    "BASE_SIZE",
    "CF_SIZE",
    "CI_SIZE",
    "LEG_B",
    "LEG_B_DOT",
    "LEG_COLUMNS",
    "LEG_SPHERICAL",
    "LEG_THETA1",
    "LEG_THETA2",
    "closure_error",
    "tree_state",
    "tree_state_batch",
    "tree_state_cardan_batch",
    "tree_state_packed",
    "tree_state_poses",
    "within_limits",
    "workspace_offsets",
]
