"""Compiled platform-coordinate projections of the tree's terms (:mod:`hexapod_pin.dynamics.platform`):
``M = S_P^T M_t S_P``, ``M_B``, ``G``, ``g``, the servo forces ``F = J_p^-T (M A + M_B A_B + G + g)``, eq. (28)'s
velocity terms of the platform alone (the reduced internal model) and the servo moments from the tree's
``rnea``. A few microseconds of scalar arithmetic each; nothing here checks inputs."""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import CI_NQ, CI_NV, CI_SIZE
from .linalg6 import lu_factor6, lu_solve6, solve_transposed6
from .tree import (
    _cross,
    _views,
    workspace_offsets,
)


@njit(cache=True, no_cfunc_wrapper=True)
def project(S: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out (6,) = S^T x`` for ``S (nv, 6)``, ``x (nv,)``."""
    for c in range(6):
        acc = 0.0
        for j in range(S.shape[0]):
            acc += S[j, c] * x[j]
        out[c] = acc


@njit(cache=True, no_cfunc_wrapper=True)
def _pattern_offsets(ci):
    """Where ``ci``'s two compressed patterns (``S_P``'s columns, then ``S_B``'s) start, and the range
    ``[lo, hi)`` of the rows where ``S_P`` can be nonzero
    (:attr:`hexapod_pin.model.hexapod_model.HexapodModel.mass_pattern`)."""
    nv = ci[CI_NV]
    o_p = CI_SIZE
    o_b = o_p + nv + 1 + ci[o_p + nv]
    o_rows = o_b + nv + 1 + ci[o_b + nv]
    return o_p, o_b, ci[o_rows], ci[o_rows + 1]


@njit(cache=True, no_cfunc_wrapper=True)
def mass_times(M_t, S, ci, which, p_rows, out) -> None:
    """``out (nv, 6) = M_t S`` for the tree's mass matrix ``M_t (nv, nv)``, over its nonzero pattern only: the
    compressed rows at the end of ``ci`` (:func:`hexapod_pin.model.tree.mass_matrix_pattern`) restricted to the
    rows where ``S = S_P`` (``which = 0``: platform and legs) or ``S = S_B`` (``which = 1``: base and legs) can be
    nonzero; a fifth to a third of the entries. With ``p_rows`` only the rows where ``S_P`` can be nonzero are written
    (all that ``S_P^T M_t S`` needs); the others are left as they are."""
    o_p, o_b, lo, hi = _pattern_offsets(ci)
    starts = o_p if which == 0 else o_b
    columns = starts + ci[CI_NV] + 1
    if not p_rows:
        lo, hi = 0, ci[CI_NV]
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


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
def platform_mass(S_P, M_t, ci, M) -> None:
    """The platform mass matrix ``M (6, 6) = S_P^T M_t S_P`` of one sample from the tree's ``M_t = crba(q)``
    ``(nv, nv)``, over its nonzero pattern (:func:`mass_times`, :func:`platform_transpose_times`; ``ci``: the tree's
    constants)."""
    MS = np.empty((M_t.shape[0], 6))
    mass_times(M_t, S_P, ci, 0, True, MS)
    platform_transpose_times(S_P, MS, ci, True, M)


@njit(cache=True, no_cfunc_wrapper=True)
def platform_mass_batch(S_P, M_t, ci, M) -> None:
    """:func:`platform_mass` over a batch: ``S_P (N, nv, 6)``, ``M_t (N, nv, nv)``, ``M (N, 6, 6)``."""
    for k in range(S_P.shape[0]):
        platform_mass(S_P[k], M_t[k], ci, M[k])


@njit(cache=True, no_cfunc_wrapper=True)
def platform_terms(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g) -> None:
    """``M = S_P^T M_t S_P``, ``M_B = S_P^T M_t S_B``, ``g``, ``G = S_P^T h_t - g`` for one sample.

    ``h_t = rnea(q, v, c)`` (velocity terms and gravity at the drift acceleration ``c``). With a moving base
    (``g_t`` of length 0) gravity needs no tree call: it is the inertial force of the whole machine, platform and
    base, accelerated by ``up = -gravity`` (3,) in {I} (the equivalence principle; Pinocchio's gravity is exactly
    that acceleration of the root): ``g = (M + M_B) [up; 0]``. A fixed base has no such freedom (``S_B = 0``): then
    ``g = S_P^T g_t`` with ``g_t = computeGeneralizedGravity(q)``. ``ci``: the tree's constants with the mass
    matrix's pattern (:func:`mass_times`); only ``S_P``'s rows of ``M_t S_P`` and ``M_t S_B`` are formed.
    """
    platform_mass(S_P, M_t, ci, M)
    MS = np.empty((M_t.shape[0], 6))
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


@njit(cache=True, no_cfunc_wrapper=True)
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
        if not lu_factor6(LU, piv):
            cond[k] = np.inf
            for c in range(6):  # element loops: an array assignment compiles numba's shape-error formatting
                F[k, c] = np.nan
            continue
        lu_solve6(LU, piv, rhs, x)
        for c in range(6):
            F[k, c] = x[c]
        cond[k] = cond1_from_lu(J_p[k], LU, piv, e, x)


@njit(cache=True, no_cfunc_wrapper=True)
def cond1_from_lu(J, LU, piv, e, x) -> float:
    """The 1-norm condition number of ``J^T`` for ``J (6, 6)``, from the LU of ``J^T`` (:func:`lu_factor6`'s ``LU``
    and ``piv``): the inverse's 1-norm column by column, times the largest row sum of ``J``. ``e, x``: scratch
    ``(6,)``."""
    norm_inv = 0.0
    for c in range(6):
        for r in range(6):
            e[r] = 1.0 if r == c else 0.0
        lu_solve6(LU, piv, e, x)
        col = 0.0
        for r in range(6):
            col += abs(x[r])
        norm_inv = max(norm_inv, col)
    norm = 0.0
    for r in range(6):
        row = 0.0
        for c in range(6):
            row += abs(J[r, c])
        norm = max(norm, row)
    return norm * norm_inv


@njit(cache=True, no_cfunc_wrapper=True)
def platform_forward(S_P, S_B, M_t, h_t, J_p, tau, pitch, A_B, moving, ci, out, check_cond) -> float:
    """The forward dynamics of one sample: ``out (6,) = M^-1 (J_p^T tau / pitch - S_P^T h_t - M_B A_B)`` with
    ``M = S_P^T M_t S_P`` and ``M_B A_B = S_P^T M_t S_B A_B`` (only when ``moving``), from the tree's
    ``M_t = crba(q)`` and ``h_t = rnea(q, v, c)`` alone: ``S_P^T h_t = G + g`` (:func:`platform_terms`), so that
    neither ``G`` and ``g`` apart nor a gravity call is needed.

    Returns the 1-norm condition number of ``J_p^T`` (:func:`cond1_from_lu`; ``inf`` when singular) for the
    caller's singular-``J_p`` check (``1.0`` without ``check_cond``: the caller knows a bound), or ``-1.0`` when
    ``M`` is exactly singular (``out`` is then not written)."""
    nv = M_t.shape[0]
    lo, hi = _pattern_offsets(ci)[2:]
    MS = np.empty((nv, 6))
    LU, piv = np.empty((6, 6)), np.empty(6, dtype=np.int64)
    rhs, e, x = np.empty(6), np.empty(6), np.empty(6)
    cond = 1.0
    if check_cond:
        for i in range(6):
            for j in range(6):
                LU[i, j] = J_p[j, i]
        cond = cond1_from_lu(J_p, LU, piv, e, x) if lu_factor6(LU, piv) else np.inf
    project(S_P, h_t, rhs)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += J_p[j, i] * (tau[j] / pitch)
        rhs[i] = acc - rhs[i]
    if moving:  # - S_P^T (M_t S_B) A_B
        mass_times(M_t, S_B, ci, 1, True, MS)
        for i in range(lo, hi):
            w = 0.0
            for c in range(6):
                w += MS[i, c] * A_B[c]
            for r in range(6):
                rhs[r] -= S_P[i, r] * w
    platform_mass(S_P, M_t, ci, LU)  # M, factorised in place
    if not lu_factor6(LU, piv):
        return -1.0
    lu_solve6(LU, piv, rhs, x)
    for i in range(6):
        out[i] = x[i]
    return cond


@njit(cache=True, no_cfunc_wrapper=True)
def platform_forward_batch(S_P, S_B, M_t, h_t, J_p, tau, pitch, A_B, moving, ci, out, cond) -> bool:
    """:func:`platform_forward` over a batch: every array gains a leading ``(N,)`` (``A_B`` unread unless
    ``moving``) except ``ci``; ``cond (N,)``. ``False`` if an ``M`` is exactly singular (``out`` incomplete)."""
    for k in range(S_P.shape[0]):
        c = platform_forward(S_P[k], S_B[k], M_t[k], h_t[k], J_p[k], tau[k], pitch, A_B[k if moving else 0], moving,
                             ci, out[k], True)  # fmt: skip
        if c < 0.0:
            return False
        cond[k] = c
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def platform_terms_batch(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g) -> None:
    """:func:`platform_terms` over a batch: every array gains a leading ``(N,)`` (``g_t`` is ``(N, 0)`` or
    ``(N, nv)``) except ``up`` and ``ci``."""
    for k in range(S_P.shape[0]):
        platform_terms(S_P[k], S_B[k], M_t[k], h_t[k], g_t[k], up, ci, M[k], M_B[k], G[k], g[k])


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
def servo_moments_from_tree(ws, ci, tau, body, twist, platform_only, pitch, out) -> None:
    """The controllers' spindle moments ``out (6,) = P J_p^-T S_P^T tau`` [N m] from the tree's generalised force
    ``tau = rnea(q, v, a)`` at the tree state in ``ws`` (:func:`~hexapod_pin._kernels.tree.tree_state_poses`).

    With ``platform_only`` the tree state was taken at zero velocities, and eq. (28)'s velocity terms of the
    platform alone are added (:func:`add_body_velocity_terms`, the reduced model): ``body (13,)`` is its mass, its
    centre of gravity (3,) and its inertia about the TCP (9, row-major) in {M}, ``twist (6,)`` its twist in {I}.
    """
    _, _, _, S_P, _, J_p, _, _ = _views(ws, ci[CI_NQ], ci[CI_NV])
    o_r = workspace_offsets(ci[CI_NQ], ci[CI_NV])[8]
    rhs = np.empty(6)
    project(S_P, tau, rhs)
    if platform_only:
        add_body_velocity_terms(ws[o_r : o_r + 9].reshape((3, 3)), body[1:4], body[4:13].reshape((3, 3)), body[0],
                                twist, rhs)  # fmt: skip
    solve_transposed6(J_p, rhs, out)
    for i in range(6):
        out[i] *= pitch
