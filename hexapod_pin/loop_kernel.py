"""Compiled arithmetic of the real-time loops, on top of the tree-state kernel (:mod:`hexapod_pin.tree_kernel`).

- Platform-coordinate projections of the tree's terms (:mod:`hexapod_pin.dynamics`): ``M = S_P^T M_t S_P``,
  ``M_B``, ``G``, ``g`` and the servo forces ``F = J_p^-T (M A + M_B A_B + G + g)``; eq. (28)'s velocity terms of
  the platform alone (the reduced internal model).
- The controller's PD command (eq. 5) with the SE(3) pose error (a compiled ``log3``, checked against
  Pinocchio's) and its servo moments (:mod:`hexapod_pin.control`).
- The reduced plant's forward dynamics ``M A = J_p^T F - S_P^T h`` (a 6 x 6 Cholesky solve), the platform
  coordinates' rates, and its RK4 and semi-implicit Euler steps on one packed buffer ``rk``
  (:mod:`hexapod_pin.simulation`).

Each function here is a few microseconds of scalar or 6 x 6 arithmetic that numpy would spend in per-call
overhead; the Pinocchio calls (``crba``, ``rnea``) stay in Python between them. Nothing here checks inputs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .tree_kernel import (
    CI_SIZE,
    LEG_B,
    LEG_B_DOT,
    _cross,
    _views,
    cardan_from_rotation,
    closure_error,
    quaternion_to_rotation,
    rotation_from_cardan,
    tree_state_packed,
    within_limits,
    workspace_offsets,
)

# The reduced plant's RK4 buffer:
#   rk (float): x (7), V (6), xs (7), Vs (6), kx (4 x 7), kv (4 x 6), power (2), F (6), status (1): one step.
RK_X, RK_V, RK_XS, RK_VS, RK_KX, RK_KV, RK_POWER, RK_F, RK_STATUS, RK_SIZE = 0, 7, 13, 20, 26, 54, 78, 80, 86, 87
#: ``rk[RK_STATUS]`` after :func:`rk_end`: the end state is finite and within every limit, is not finite, or is
#: beyond a stroke, U-joint or spherical-joint limit.
STATUS_OK, STATUS_NON_FINITE, STATUS_LIMIT = 0.0, 1.0, 2.0


@njit(cache=True)
def project(S: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out (6,) = S^T x`` for ``S (nv, 6)``, ``x (nv,)``."""
    for c in range(6):
        acc = 0.0
        for j in range(S.shape[0]):
            acc += S[j, c] * x[j]
        out[c] = acc


@njit(cache=True)
def _pattern_offsets(ci):
    """Where ``ci``'s two compressed patterns (``S_P``'s columns, then ``S_B``'s) start, and the range
    ``[lo, hi)`` of the rows where ``S_P`` can be nonzero (:attr:`hexapod_pin.model.HexapodModel.mass_pattern`)."""
    nv = ci[42]
    o_p = CI_SIZE
    o_b = o_p + nv + 1 + ci[o_p + nv]
    o_rows = o_b + nv + 1 + ci[o_b + nv]
    return o_p, o_b, ci[o_rows], ci[o_rows + 1]


@njit(cache=True)
def mass_times(M_t, S, ci, which, p_rows, out) -> None:
    """``out (nv, 6) = M_t S`` for the tree's mass matrix ``M_t (nv, nv)``, over its nonzero pattern only: the
    compressed rows at the end of ``ci`` (:func:`hexapod_pin.model.mass_matrix_pattern`) restricted to the rows
    where ``S = S_P`` (``which = 0``: platform and legs) or ``S = S_B`` (``which = 1``: base and legs) can be
    nonzero; a fifth to a third of the entries. With ``p_rows`` only the rows where ``S_P`` can be nonzero are
    written (all that ``S_P^T M_t S`` needs); the others are left as they are."""
    o_p, o_b, lo, hi = _pattern_offsets(ci)
    starts = o_p if which == 0 else o_b
    columns = starts + ci[42] + 1
    if not p_rows:
        lo, hi = 0, ci[42]
    for i in range(lo, hi):
        o0 = o1 = o2 = o3 = o4 = o5 = 0.0
        for p in range(ci[starts + i], ci[starts + i + 1]):
            j = ci[columns + p]
            m = M_t[i, j]
            o0 += m * S[j, 0]
            o1 += m * S[j, 1]
            o2 += m * S[j, 2]
            o3 += m * S[j, 3]
            o4 += m * S[j, 4]
            o5 += m * S[j, 5]
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = o0, o1, o2, o3, o4, o5


@njit(cache=True)
def platform_transpose_times(S_P, X, ci, symmetric, out) -> None:
    """``out (6, 6) = S_P^T X`` over the rows where ``S_P`` can be nonzero (a range, from ``ci``); with
    ``symmetric`` (``X = M_t S_P``) the upper triangle, mirrored."""
    lo, hi = _pattern_offsets(ci)[2:]
    for r in range(6):
        for c in range(6):
            out[r, c] = 0.0
    for i in range(lo, hi):
        for r in range(6):
            s = S_P[i, r]
            if s != 0.0:
                for c in range(r if symmetric else 0, 6):
                    out[r, c] += s * X[i, c]
    if symmetric:
        for r in range(6):
            for c in range(r):
                out[r, c] = out[c, r]


@njit(cache=True)
def platform_terms(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g) -> None:
    """``M = S_P^T M_t S_P``, ``M_B = S_P^T M_t S_B``, ``g``, ``G = S_P^T h_t - g`` for one sample.

    ``h_t = rnea(q, v, c)`` (velocity terms and gravity at the drift acceleration ``c``). With a moving base
    (``g_t`` of length 0) gravity needs no tree call: it is the inertial force of the whole machine, platform and
    base, accelerated by ``up = -gravity`` (3,) in {I} (the equivalence principle; Pinocchio's gravity is exactly
    that acceleration of the root): ``g = (M + M_B) [up; 0]``. A fixed base has no such freedom (``S_B = 0``): then
    ``g = S_P^T g_t`` with ``g_t = computeGeneralizedGravity(q)``. ``ci``: the tree's constants with the mass
    matrix's pattern (:func:`mass_times`); only ``S_P``'s rows of ``M_t S_P`` and ``M_t S_B`` are formed.
    """
    nv = M_t.shape[0]
    MS = np.empty((nv, 6))
    mass_times(M_t, S_P, ci, 0, True, MS)
    platform_transpose_times(S_P, MS, ci, True, M)
    mass_times(M_t, S_B, ci, 1, True, MS)
    platform_transpose_times(S_P, MS, ci, False, M_B)
    if g_t.shape[0] == 0:
        for r in range(6):
            acc = 0.0
            for c in range(3):
                acc += (M[r, c] + M_B[r, c]) * up[c]
            g[r] = acc
    else:
        project(S_P, g_t, g)
    project(S_P, h_t, G)
    for r in range(6):
        G[r] -= g[r]


@njit(cache=True)
def platform_forces_batch(M, M_B, G, g, A, A_B, J_p, F, cond) -> None:
    """``F = J_p^-T (M A + M_B A_B + G + g)`` over a batch (``A``, ``A_B``: ``(N, 6)``, zeros when absent), and
    ``cond (N,)``: the 1-norm condition number of ``J_p^T`` from the same factorisation (``inf`` when singular).
    It bounds the 2-norm one, ``cond_2 <= 6 cond_1``, so that the caller needs an SVD only where it is large."""
    LU, e = np.empty((6, 6)), np.empty(6)
    piv = np.empty(6, dtype=np.int64)
    rhs, x = np.empty(6), np.empty(6)
    for k in range(M.shape[0]):
        for r in range(6):
            acc = G[k, r] + g[k, r]
            for c in range(6):
                acc += M[k, r, c] * A[k, c] + M_B[k, r, c] * A_B[k, c]
            rhs[r] = acc
            for c in range(6):
                LU[r, c] = J_p[k, c, r]
        if not _lu_factor6(LU, piv):
            cond[k] = np.inf
            for c in range(6):  # element loops: an array assignment compiles numba's shape-error formatting
                F[k, c] = np.nan
            continue
        _lu_solve6(LU, piv, rhs, x)
        for c in range(6):
            F[k, c] = x[c]
        norm_inv = 0.0  # the inverse's 1-norm, column by column
        for c in range(6):
            for r in range(6):
                e[r] = 1.0 if r == c else 0.0
            _lu_solve6(LU, piv, e, x)
            col = 0.0
            for r in range(6):
                col += abs(x[r])
            norm_inv = max(norm_inv, col)
        norm = 0.0  # the 1-norm of J_p^T: the largest row sum of J_p
        for r in range(6):
            row = 0.0
            for c in range(6):
                row += abs(J_p[k, r, c])
            norm = max(norm, row)
        cond[k] = norm * norm_inv


@njit(cache=True)
def platform_terms_batch(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g) -> None:
    """:func:`platform_terms` over a batch: every array gains a leading ``(N,)`` (``g_t`` is ``(N, 0)`` or
    ``(N, nv)``) except ``up`` and ``ci``."""
    for k in range(S_P.shape[0]):
        platform_terms(S_P[k], S_B[k], M_t[k], h_t[k], g_t[k], up, ci, M[k], M_B[k], G[k], g[k])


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
def reduced_acceleration(S_P, S_B, M_t, h_t, J_p, J_B, legs, F, V_B, ci, A, out) -> None:
    """Forward dynamics in platform coordinates for one sample, with the powers of the servos and of the base.

    ``M A = J_p^T F - S_P^T h_t`` with ``M = S_P^T M_t S_P`` and ``h_t = rnea(q, v, c + S_B A_B)`` (everything but
    the platform acceleration). Writes ``A (6,)`` ``[t_ddot; omega_dot]`` in {I} and ``out (2,)``: the servo power
    ``F . b_dot`` and the base power ``V_B . (S_B^T tau + J_B^T F)`` [W], where ``tau = h_t + M_t S_P A`` is the
    tree's generalised force and ``S_B^T tau + J_B^T F`` the base's share of it (what drives the prescribed base).
    ``ci``: the tree's constants with the mass matrix's pattern (:func:`mass_times`).
    """
    nv = M_t.shape[0]
    MS = np.empty((nv, 6))
    mass_times(M_t, S_P, ci, 0, False, MS)
    M = np.empty((6, 6))
    platform_transpose_times(S_P, MS, ci, True, M)
    rhs = np.empty(6)
    for r in range(6):
        acc = 0.0
        for i in range(6):
            acc += J_p[i, r] * F[i]
        for i in range(nv):
            acc -= S_P[i, r] * h_t[i]
        rhs[r] = acc
    _solve_spd6(M, rhs, A)
    p_servo = 0.0
    for i in range(6):
        p_servo += F[i] * legs[i, LEG_B_DOT]
    p_base = 0.0
    tau = np.empty(nv)
    for i in range(nv):
        acc = h_t[i]
        for c in range(6):
            acc += MS[i, c] * A[c]
        tau[i] = acc
    for r in range(6):
        acc = 0.0
        for i in range(nv):
            acc += S_B[i, r] * tau[i]
        for i in range(6):
            acc += J_B[i, r] * F[i]
        p_base += V_B[r] * acc
    out[0] = p_servo
    out[1] = p_base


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
def _lu_factor6(A: np.ndarray, piv: np.ndarray) -> bool:
    """LU factorisation of ``A (6, 6)`` in place with partial pivoting (row ``c`` swapped with ``piv[c]``);
    ``False`` if a pivot is exactly zero (singular)."""
    for c in range(6):
        p = c
        big = abs(A[c, c])
        for r in range(c + 1, 6):
            if abs(A[r, c]) > big:
                p, big = r, abs(A[r, c])
        piv[c] = p
        if big == 0.0:
            return False
        if p != c:
            for k in range(6):
                A[c, k], A[p, k] = A[p, k], A[c, k]
        for r in range(c + 1, 6):
            f = A[r, c] / A[c, c]
            A[r, c] = f
            for k in range(c + 1, 6):
                A[r, k] -= f * A[c, k]
    return True


@njit(cache=True)
def _lu_solve6(LU: np.ndarray, piv: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """``x = A^-1 b`` from :func:`_lu_factor6`'s ``LU`` and ``piv``."""
    for r in range(6):
        x[r] = b[r]
    for c in range(6):  # the row interchanges first (the multipliers moved with their rows), then L y = P b
        p = piv[c]
        if p != c:
            x[c], x[p] = x[p], x[c]
    for c in range(6):
        for r in range(c + 1, 6):
            x[r] -= LU[r, c] * x[c]
    for r in range(5, -1, -1):
        acc = x[r]
        for k in range(r + 1, 6):
            acc -= LU[r, k] * x[k]
        x[r] = acc / LU[r, r]


@njit(cache=True)
def solve_transposed6(J: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """``x (6,) = J^-T b`` for ``J (6, 6)``: Gaussian elimination with partial pivoting on a copy of ``J^T``.

    Raises ``ZeroDivisionError`` naming the singular Jacobian when a pivot is exactly zero (the callers keep
    ``J_p`` away from singularity: the workspace checks, the plant's limits).
    """
    A = np.empty((6, 6))
    for r in range(6):
        for c in range(6):
            A[r, c] = J[c, r]
    piv = np.empty(6, dtype=np.int64)
    if not _lu_factor6(A, piv):
        raise ZeroDivisionError("the platform Jacobian J_p is singular: no servo forces balance this state")
    _lu_solve6(A, piv, b, x)


@njit(cache=True)
def servo_moments_from_tree(ws, ci, tau, body, twist, platform_only, pitch, out) -> None:
    """The controllers' spindle moments ``out (6,) = P J_p^-T S_P^T tau`` [N m] from the tree's generalised force
    ``tau = rnea(q, v, a)`` at the tree state in ``ws`` (:func:`~hexapod_pin.tree_kernel.tree_state_poses`).

    With ``platform_only`` the tree state was taken at zero velocities, and eq. (28)'s velocity terms of the
    platform alone are added (:func:`add_body_velocity_terms`, the reduced model): ``body (13,)`` is its mass, its
    centre of gravity (3,) and its inertia about the TCP (9, row-major) in {M}, ``twist (6,)`` its twist in {I}.
    """
    _, _, _, S_P, _, J_p, _, _ = _views(ws, ci[41], ci[42])
    o_r = workspace_offsets(ci[41], ci[42])[8]
    rhs = np.empty(6)
    project(S_P, tau, rhs)
    if platform_only:
        add_body_velocity_terms(ws[o_r : o_r + 9].reshape((3, 3)), body[1:4], body[4:13].reshape((3, 3)), body[0],
                                twist, rhs)  # fmt: skip
    solve_transposed6(J_p, rhs, out)
    for i in range(6):
        out[i] *= pitch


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
def tree_state_rk(rk, at, base, cf, ci, ws) -> None:
    """:func:`tree_state` at an RK4 state of ``rk`` (``at = RK_X`` or ``RK_XS``; its twist follows it), with zero
    platform acceleration (``a`` is the drift plus ``S_B A_B``) and the base from ``base (24,)``."""
    _, _, _, _, _, _, _, _, o_r, _, _ = workspace_offsets(ci[41], ci[42])
    R = ws[o_r : o_r + 9].reshape((3, 3))
    quaternion_to_rotation(rk, at + 3, R)
    tree_state_packed(
        R, rk[at:at + 3], rk[at + 7:at + 13], np.zeros(6), base[0:9].reshape((3, 3)), base[9:12], base[12:18],
        base[18:24], cf, ci, ws,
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
    reduced_acceleration(S_P, S_B, M_t, h_t, J_p, J_B, legs, rk[RK_F:RK_STATUS], base[12:18], ci, kv, power)
    rk[RK_POWER] = power[0] + power[1]
    if i == 0:
        rk[RK_POWER + 1] = 0.0
    rk[RK_POWER + 1] += (2.0 if i == 1 or i == 2 else 1.0) * rk[RK_POWER]
    platform_rate(xs, Vs, kx)
    if h_next >= 0.0:
        rk4_stage(rk[RK_X:RK_V], rk[RK_V:RK_XS], kx, kv, h_next, xs, Vs)
        tree_state_rk(rk, np.int64(RK_XS), next_base, cf, ci, ws)  # int64, not a literal: one specialisation


@njit(cache=True)
def rk_begin(rk, servo_moments, pitch) -> None:
    """Start a step from ``rk``'s state ``x, V``: the servo forces ``F = servo_moments / pitch`` and the first
    stage state ``xs, Vs = x, V`` (whose tree state the caller has put in the workspace)."""
    for i in range(6):
        rk[RK_F + i] = servo_moments[i] / pitch
    for i in range(13):
        rk[RK_XS + i] = rk[RK_X + i]


@njit(cache=True)
def rk_end(rk, dt, rk4, base, cf, ci, ws, limits) -> float:
    """End a step: ``x, V`` advanced (RK4 combination if ``rk4``, else semi-implicit Euler from stage 0), the tree
    state at the new ``x, V`` and ``base`` into ``ws``; returns the work of servos and base over the step [J]
    (the RK4-weighted stage powers accumulated by :func:`rk_rates` in ``rk``'s power slots).

    ``rk[RK_STATUS]`` receives the end state's status: :data:`STATUS_NON_FINITE` if ``x``, ``V`` or the tree's
    ``q, v`` hold a NaN or an infinity, else :data:`STATUS_LIMIT` if a leg is beyond ``limits (4,)`` (stroke
    ``b_min, b_max`` [m], U-joint and spherical-joint limits [rad]; :func:`within_limits`), else :data:`STATUS_OK`.
    """
    if rk4:
        rk_finish(rk, dt)
        work = dt / 6.0 * rk[RK_POWER + 1]
    else:
        rk_euler(rk, dt)
        work = dt * rk[RK_POWER + 1]
    tree_state_rk(rk, np.int64(RK_X), base, cf, ci, ws)  # int64, not a literal: one specialisation
    acc = work
    for i in range(13):
        acc += rk[RK_X + i]
    for i in range(ci[41] + ci[42]):  # q and v lead the workspace
        acc += ws[i]
    if not math.isfinite(acc):
        rk[RK_STATUS] = STATUS_NON_FINITE
    else:
        legs = _views(ws, ci[41], ci[42])[7]
        ok = within_limits(legs, limits[0], limits[1], limits[2], limits[3])
        rk[RK_STATUS] = STATUS_OK if ok else STATUS_LIMIT
    return work


@njit(cache=True)
def rk_observe(rk, ws, cf, ci, R, k, pose, twist, b, closure) -> float:
    """What a control sample records of ``rk``'s state, into row ``k`` of the records: the platform ``pose (K, 6)``
    (Cardan) and ``twist (K, 6)`` in {I}, the leg lengths ``b (K, 6)`` [m] and the loop-closure error
    ``closure (K,)`` [m] of the tree state in ``ws`` (:func:`closure_error`, the tree's forward map). ``R (3, 3)``
    receives the rotation. Returns ``cos(beta)`` (the caller refuses the Cardan singularity)."""
    quaternion_to_rotation(rk, RK_X + 3, R)
    p = pose[k]
    for i in range(3):
        p[i] = rk[RK_X + i]
    cb = cardan_from_rotation(R, p)
    for i in range(6):
        twist[k, i] = rk[RK_V + i]
    nq, nv = ci[41], ci[42]
    legs = _views(ws, nq, nv)[7]
    for i in range(6):
        b[k, i] = legs[i, LEG_B]
    closure[k] = closure_error(
        ws[0:nq], cf[0:18].reshape((6, 3)), cf[18:36].reshape((6, 3)), cf[36:90].reshape((6, 3, 3)), cf[108],
        cf[109], ci[40] != 0, ci[0:18].reshape((6, 3)), ci[36], ci[38],
    )  # fmt: skip
    return cb


@njit(cache=True)
def rk_finish(rk, dt) -> None:
    """``x, V`` of ``rk`` advanced by the RK4 combination of its four stages."""
    x1, V1 = np.empty(7), np.empty(6)
    rk4_combine(rk[RK_X:RK_V], rk[RK_V:RK_XS], rk[RK_KX:RK_KV].reshape((4, 7)), rk[RK_KV:RK_POWER].reshape((4, 6)),
                dt, x1, V1)  # fmt: skip
    for i in range(7):  # element loops: an array assignment compiles numba's shape-error formatting
        rk[RK_X + i] = x1[i]
    for i in range(6):
        rk[RK_V + i] = V1[i]


@njit(cache=True)
def rk_euler(rk, dt) -> None:
    """Semi-implicit Euler from ``rk``'s stage 0: ``V += dt A``, then the pose with the new twist."""
    V = rk[RK_V:RK_XS]
    for i in range(6):
        V[i] += dt * rk[RK_KV + i]
    x1 = np.empty(7)
    advance_pose(rk[RK_X:RK_V], V, dt, x1)
    for i in range(7):  # an element loop: an array assignment compiles numba's shape-error formatting
        rk[RK_X + i] = x1[i]


@njit(cache=True)
def rk_pose_twist(rk, R, out) -> float:
    """The platform pose (Cardan angles) and twist of ``rk``'s state into ``out (12,)``; ``R (3, 3)`` receives the
    rotation. Returns ``cos(beta)`` (the caller refuses the Cardan singularity)."""
    quaternion_to_rotation(rk, RK_X + 3, R)
    for i in range(3):
        out[i] = rk[RK_X + i]
    cb = cardan_from_rotation(R, out)
    for i in range(6):
        out[6 + i] = rk[RK_V + i]
    return cb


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
            th = -th  # the axis' sign (th * -a_i equals -th * a_i exactly)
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
    E = np.empty((3, 3))  # R_ref R^T by plain loops (numba's np.dot costs seconds to compile)
    for i in range(3):
        for j in range(3):
            E[i, j] = R_ref[i, 0] * R[j, 0] + R_ref[i, 1] * R[j, 1] + R_ref[i, 2] * R[j, 2]
    log3(E, e, 3)
    for i in range(6):
        out[i] = ref_acc[i] + K_D[i] * (ref_twist[i] - twist[i]) + K_P[i] * e[i]


__all__ = [
    "RK_F",
    "RK_KV",
    "RK_KX",
    "RK_POWER",
    "RK_SIZE",
    "RK_STATUS",
    "RK_V",
    "RK_VS",
    "RK_X",
    "RK_XS",
    "STATUS_LIMIT",
    "STATUS_NON_FINITE",
    "STATUS_OK",
    "add_body_velocity_terms",
    "advance_pose",
    "log3",
    "mass_times",
    "pd_command",
    "platform_forces_batch",
    "platform_rate",
    "platform_terms",
    "platform_terms_batch",
    "platform_transpose_times",
    "project",
    "reduced_acceleration",
    "rk4_combine",
    "rk4_stage",
    "rk_begin",
    "rk_end",
    "rk_euler",
    "rk_finish",
    "rk_observe",
    "rk_pose_twist",
    "rk_rates",
    "servo_moments_from_tree",
    "solve_transposed6",
    "tree_state_rk",
]
