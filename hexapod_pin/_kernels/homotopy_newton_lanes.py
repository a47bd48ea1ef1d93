"""The homotopy tracker with the corrector in lanes too (``docs/assembly_modes.md``, the fifth speed round).

:func:`track_paths` is :func:`hexapod_pin._kernels.homotopy_lanes.track_paths` with every path kept in its own lane
for the whole tracking (lane ``p`` is path ``p``: nothing is packed in and out) and the corrector run in the lanes
as well: per Newton iteration, the 8 x 8 systems of all lanes (:func:`_system_lanes`), their LUs with partial
pivoting per lane and the solves (:func:`_newton_lanes`, on the system augmented with its right-hand side), all on
split real and imaginary parts with the lanes innermost (vectorised like :func:`homotopy_lanes._taylor_lanes`).
The row swaps, which differ per lane, are done lane by lane. Each lane's iteration stops as
:func:`homotopy._correct`'s would (the same tests); its point and its LU are kept from the iteration where it
stopped (masked), and the Taylor coefficients of the next turn come from that LU. The Pade predictor runs in the
lanes too (:func:`_pade_lanes`); the step control and the endgame are those of :func:`homotopy.track_paths`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .homotopy import (
    CORRECTOR_DONE,
    ORDER,
    TRACK_DIVERGED,
    TRACK_MAX_STEPS,
    TRACK_MIN_STEP,
    TRACK_OK,
    N,
    _endgame,
    _lu_apply,
    _lu_factor,
    _norm,
    _system,
    _tau,
)
from .homotopy_lanes import LANES, _cmul, _ip, _iz, _taylor_lanes, lane_arrays, to_lanes

_NP = "numpy"  # no division-by-zero checks (a singular lane is flagged, not raised)


@njit(cache=True, inline="always")
def _ia(i, j, c):
    """Offset of ``A[i, j, c, :]`` in the augmented systems ``(8, 9, 2, LANES)`` (column 8 the right-hand side)."""
    return np.uint64(((i * 9 + j) * 2 + c) * LANES)


@njit(cache=True, error_model=_NP)
def _params_lanes(P0, DP, T, P, nl) -> None:
    """``P = P0 + tau DP`` per lane, ``tau`` in ``T (2, L)``."""
    nlu = np.uint64(nl)
    for q in range(7):
        for k in range(6):
            for ln in range(nlu):
                a, b = _cmul(T[ln], T[LANES + ln], DP[_ip(q, k, 0) + ln], DP[_ip(q, k, 1) + ln])
                P[_ip(q, k, 0) + ln] = P0[_ip(q, k, 0) + ln] + a
                P[_ip(q, k, 1) + ln] = P0[_ip(q, k, 1) + ln] + b


@njit(cache=True, error_model=_NP)
def _system_lanes(Zp, P, c, A, nl) -> None:
    """The systems of :func:`homotopy._system` in the lanes: ``A[:, :8]`` the Jacobian, ``A[:, 8]`` ``-F``, at the
    points ``Zp (8, 2, L)`` and the parameters ``P (7, 6, 2, L)`` (transposed), patch ``c (8,)``."""
    nlu = np.uint64(nl)
    for k in range(6):
        for ln in range(nlu):
            e0r, e0i = Zp[_iz(0, 0, 0) + ln], Zp[_iz(0, 0, 1) + ln]
            e1r, e1i = Zp[_iz(0, 1, 0) + ln], Zp[_iz(0, 1, 1) + ln]
            e2r, e2i = Zp[_iz(0, 2, 0) + ln], Zp[_iz(0, 2, 1) + ln]
            e3r, e3i = Zp[_iz(0, 3, 0) + ln], Zp[_iz(0, 3, 1) + ln]
            d0r, d0i, d1r, d1i = P[_ip(0, k, 0) + ln], P[_ip(0, k, 1) + ln], P[_ip(1, k, 0) + ln], P[_ip(1, k, 1) + ln]
            d2r, d2i, s0r, s0i = P[_ip(2, k, 0) + ln], P[_ip(2, k, 1) + ln], P[_ip(3, k, 0) + ln], P[_ip(3, k, 1) + ln]
            s1r, s1i, s2r, s2i = P[_ip(4, k, 0) + ln], P[_ip(4, k, 1) + ln], P[_ip(5, k, 0) + ln], P[_ip(5, k, 1) + ln]
            sr, si = P[_ip(6, k, 0) + ln], P[_ip(6, k, 1) + ln]
            # v = g + D e, in homotopy._system's order of operations
            a0, a1, a2 = _cmul(d0r, d0i, e1r, e1i), _cmul(d1r, d1i, e2r, e2i), _cmul(d2r, d2i, e3r, e3i)
            v0r = Zp[_iz(0, 4, 0) + ln] - (a0[0] + a1[0] + a2[0])
            v0i = Zp[_iz(0, 4, 1) + ln] - (a0[1] + a1[1] + a2[1])
            a0, a1, a2 = _cmul(e0r, e0i, d0r, d0i), _cmul(s1r, s1i, e3r, e3i), _cmul(s2r, s2i, e2r, e2i)
            v1r = Zp[_iz(0, 5, 0) + ln] + a0[0] - (a1[0] - a2[0])
            v1i = Zp[_iz(0, 5, 1) + ln] + a0[1] - (a1[1] - a2[1])
            a0, a1, a2 = _cmul(e0r, e0i, d1r, d1i), _cmul(s2r, s2i, e1r, e1i), _cmul(s0r, s0i, e3r, e3i)
            v2r = Zp[_iz(0, 6, 0) + ln] + a0[0] - (a1[0] - a2[0])
            v2i = Zp[_iz(0, 6, 1) + ln] + a0[1] - (a1[1] - a2[1])
            a0, a1, a2 = _cmul(e0r, e0i, d2r, d2i), _cmul(s0r, s0i, e2r, e2i), _cmul(s1r, s1i, e1r, e1i)
            v3r = Zp[_iz(0, 7, 0) + ln] + a0[0] - (a1[0] - a2[0])
            v3i = Zp[_iz(0, 7, 1) + ln] + a0[1] - (a1[1] - a2[1])
            # ee = e . e, F = v . v - s ee
            a0, a1 = _cmul(e0r, e0i, e0r, e0i), _cmul(e1r, e1i, e1r, e1i)
            a2, a3 = _cmul(e2r, e2i, e2r, e2i), _cmul(e3r, e3i, e3r, e3i)
            eer, eei = a0[0] + a1[0] + a2[0] + a3[0], a0[1] + a1[1] + a2[1] + a3[1]
            a0, a1 = _cmul(v0r, v0i, v0r, v0i), _cmul(v1r, v1i, v1r, v1i)
            a2, a3 = _cmul(v2r, v2i, v2r, v2i), _cmul(v3r, v3i, v3r, v3i)
            b0 = _cmul(sr, si, eer, eei)
            A[_ia(k, 8, 0) + ln] = -(a0[0] + a1[0] + a2[0] + a3[0] - b0[0])
            A[_ia(k, 8, 1) + ln] = -(a0[1] + a1[1] + a2[1] + a3[1] - b0[1])
            # dF/de = 2 D^T v - 2 s e, D^T v = (d . v_v, -v0 d + sigma x v_v); dF/dg = 2 v
            a0, a1, a2 = _cmul(d0r, d0i, v1r, v1i), _cmul(d1r, d1i, v2r, v2i), _cmul(d2r, d2i, v3r, v3i)
            b0 = _cmul(sr, si, e0r, e0i)
            xr, xi = a0[0] + a1[0] + a2[0] - b0[0], a0[1] + a1[1] + a2[1] - b0[1]
            A[_ia(k, 0, 0) + ln], A[_ia(k, 0, 1) + ln] = xr + xr, xi + xi
            a0, a1, a2 = _cmul(v0r, v0i, d0r, d0i), _cmul(s1r, s1i, v3r, v3i), _cmul(s2r, s2i, v2r, v2i)
            b0 = _cmul(sr, si, e1r, e1i)
            xr, xi = -a0[0] + (a1[0] - a2[0]) - b0[0], -a0[1] + (a1[1] - a2[1]) - b0[1]
            A[_ia(k, 1, 0) + ln], A[_ia(k, 1, 1) + ln] = xr + xr, xi + xi
            a0, a1, a2 = _cmul(v0r, v0i, d1r, d1i), _cmul(s2r, s2i, v1r, v1i), _cmul(s0r, s0i, v3r, v3i)
            b0 = _cmul(sr, si, e2r, e2i)
            xr, xi = -a0[0] + (a1[0] - a2[0]) - b0[0], -a0[1] + (a1[1] - a2[1]) - b0[1]
            A[_ia(k, 2, 0) + ln], A[_ia(k, 2, 1) + ln] = xr + xr, xi + xi
            a0, a1, a2 = _cmul(v0r, v0i, d2r, d2i), _cmul(s0r, s0i, v2r, v2i), _cmul(s1r, s1i, v1r, v1i)
            b0 = _cmul(sr, si, e3r, e3i)
            xr, xi = -a0[0] + (a1[0] - a2[0]) - b0[0], -a0[1] + (a1[1] - a2[1]) - b0[1]
            A[_ia(k, 3, 0) + ln], A[_ia(k, 3, 1) + ln] = xr + xr, xi + xi
            A[_ia(k, 4, 0) + ln], A[_ia(k, 4, 1) + ln] = v0r + v0r, v0i + v0i
            A[_ia(k, 5, 0) + ln], A[_ia(k, 5, 1) + ln] = v1r + v1r, v1i + v1i
            A[_ia(k, 6, 0) + ln], A[_ia(k, 6, 1) + ln] = v2r + v2r, v2i + v2i
            A[_ia(k, 7, 0) + ln], A[_ia(k, 7, 1) + ln] = v3r + v3r, v3i + v3i
    for ln in range(nlu):
        fr, fi = 0.0, 0.0
        gr, gi = -1.0, 0.0
        for j in range(4):
            er, ei = Zp[_iz(0, j, 0) + ln], Zp[_iz(0, j, 1) + ln]
            hr, hi = Zp[_iz(0, 4 + j, 0) + ln], Zp[_iz(0, 4 + j, 1) + ln]
            A[_ia(6, j, 0) + ln], A[_ia(6, j, 1) + ln] = hr, hi
            A[_ia(6, 4 + j, 0) + ln], A[_ia(6, 4 + j, 1) + ln] = er, ei
            pr, pi = _cmul(er, ei, hr, hi)
            fr, fi = fr + pr, fi + pi
        for j in range(N):
            A[_ia(7, j, 0) + ln], A[_ia(7, j, 1) + ln] = c[j].real, c[j].imag
            pr, pi = _cmul(c[j].real, c[j].imag, Zp[_iz(0, j, 0) + ln], Zp[_iz(0, j, 1) + ln])
            gr, gi = gr + pr, gi + pi
        A[_ia(6, 8, 0) + ln], A[_ia(6, 8, 1) + ln] = -fr, -fi
        A[_ia(7, 8, 0) + ln], A[_ia(7, 8, 1) + ln] = -gr, -gi


@njit(cache=True, error_model=_NP)
def _newton_lanes(A, perm, dz, nl, best, piv, bad) -> None:
    """LU with partial pivoting of the augmented systems ``A (8, 9, 2, L)`` in every lane (as
    :func:`homotopy._lu_factor`: reciprocal pivots on the diagonal, the rows swapped, ``perm (8, L)`` the rows'
    equations) and the Newton corrections ``dz (8, 2, L)``; ``bad (L,)`` is set to 1 in a lane with a zero pivot.
    ``best, piv (L,)`` scratch."""
    nlu = np.uint64(nl)
    for ln in range(nlu):
        bad[ln] = 0.0
    for m in range(N):
        for ln in range(nlu):
            perm[np.uint64(m * LANES) + ln] = m
    for k in range(N):
        for ln in range(nlu):
            best[ln] = abs(A[_ia(k, k, 0) + ln]) + abs(A[_ia(k, k, 1) + ln])
            piv[ln] = k
        for i in range(k + 1, N):
            for ln in range(nlu):
                m = abs(A[_ia(i, k, 0) + ln]) + abs(A[_ia(i, k, 1) + ln])
                if m > best[ln]:
                    best[ln] = m
                    piv[ln] = i
        for ln in range(nlu):
            p = piv[ln]
            if p != k:  # this lane's row swap
                for j in range(N + 1):
                    for c in range(2):
                        a, b = _ia(k, j, c) + ln, _ia(p, j, c) + ln
                        A[a], A[b] = A[b], A[a]
                a, b = np.uint64(k * LANES) + ln, np.uint64(p * LANES) + ln
                perm[a], perm[b] = perm[b], perm[a]
        for ln in range(nlu):
            ar, ai = A[_ia(k, k, 0) + ln], A[_ia(k, k, 1) + ln]
            s = abs(ar) + abs(ai)
            bad[ln] = 1.0 if s == 0.0 else bad[ln]
            ar, ai = ar / s, ai / s
            r = 1.0 / (s * (ar * ar + ai * ai))
            A[_ia(k, k, 0) + ln], A[_ia(k, k, 1) + ln] = ar * r, -ai * r
        for i in range(k + 1, N):
            for ln in range(nlu):
                fr, fi = _cmul(A[_ia(i, k, 0) + ln], A[_ia(i, k, 1) + ln], A[_ia(k, k, 0) + ln], A[_ia(k, k, 1) + ln])
                A[_ia(i, k, 0) + ln], A[_ia(i, k, 1) + ln] = fr, fi
            for j in range(k + 1, N + 1):
                for ln in range(nlu):
                    fr, fi = A[_ia(i, k, 0) + ln], A[_ia(i, k, 1) + ln]
                    pr, pi = _cmul(fr, fi, A[_ia(k, j, 0) + ln], A[_ia(k, j, 1) + ln])
                    A[_ia(i, j, 0) + ln] -= pr
                    A[_ia(i, j, 1) + ln] -= pi
    for i in range(N - 1, -1, -1):
        for q in range(i + 1, N):
            for ln in range(nlu):
                pr, pi = _cmul(A[_ia(i, q, 0) + ln], A[_ia(i, q, 1) + ln], dz[_iz(0, q, 0) + ln], dz[_iz(0, q, 1) + ln])
                A[_ia(i, 8, 0) + ln] -= pr
                A[_ia(i, 8, 1) + ln] -= pi
        for ln in range(nlu):
            xr, xi = _cmul(A[_ia(i, 8, 0) + ln], A[_ia(i, 8, 1) + ln], A[_ia(i, i, 0) + ln], A[_ia(i, i, 1) + ln])
            dz[_iz(0, i, 0) + ln], dz[_iz(0, i, 1) + ln] = xr, xi


@njit(cache=True, error_model=_NP)
def _pade_lanes(Z, D, Zp, zn, nl) -> None:
    """:func:`homotopy._pade` in the lanes: ``Zp (8, 2, L)`` from the Taylor coefficients ``Z`` at the steps
    ``D (2, L)``; ``zn (L,)`` ``1 + |Zp|``."""
    nlu = np.uint64(nl)
    for ln in range(nlu):
        zn[ln] = 0.0
    for i in range(N):
        for ln in range(nlu):
            dr, di = D[ln], D[LANES + ln]
            ddr, ddi = 1.0, 0.0
            for _ in range(ORDER - 1):
                ddr, ddi = _cmul(ddr, ddi, dr, di)
            accr, acci = Z[_iz(ORDER - 2, i, 0) + ln], Z[_iz(ORDER - 2, i, 1) + ln]
            for j in range(ORDER - 3, -1, -1):
                accr, acci = _cmul(accr, acci, dr, di)
                accr, acci = accr + Z[_iz(j, i, 0) + ln], acci + Z[_iz(j, i, 1) + ln]
            ar, ai = Z[_iz(ORDER - 1, i, 0) + ln], Z[_iz(ORDER - 1, i, 1) + ln]
            br, bi = Z[_iz(ORDER, i, 0) + ln], Z[_iz(ORDER, i, 1) + ln]
            m = ar * ar + ai * ai
            cr, ci = _cmul(ar, -ai, br, bi)
            cr, ci = _cmul(cr, ci, dr, di)
            denr, deni = m - cr, -ci
            md = denr * denr + deni * deni
            if md > 0.0:
                q = 1.0 / md
                xr, xi = _cmul(ar, ai, ddr, ddi)
                pr, pi = _cmul(xr, xi, m * denr * q, -(m * deni) * q)
            else:  # the Taylor polynomial: (a + b delta) dd
                xr, xi = _cmul(br, bi, dr, di)
                pr, pi = _cmul(ar + xr, ai + xi, ddr, ddi)
            zr, zi = accr + pr, acci + pi
            Zp[_iz(0, i, 0) + ln], Zp[_iz(0, i, 1) + ln] = zr, zi
            zn[ln] += zr * zr + zi * zi
    for ln in range(nlu):
        zn[ln] = 1.0 + math.sqrt(zn[ln])


@njit(cache=True, error_model=_NP)
def _commit(src, dst, n_src, n_dst, mask, nl) -> None:
    """``dst[r, :] = src[r, :]`` in the lanes where ``mask`` is set, for the rows ``r < n_dst`` of the
    lane arrays ``src (n_src, L)`` and ``dst (n_dst, L)`` with ``n_src`` rows' offsets (rows of 18 numbers per
    matrix row in ``A``, 16 in ``LU``): row ``r`` of ``dst`` is row ``(r // 16) * 18 + r % 16`` of ``src`` if
    ``n_src != n_dst``."""
    nlu = np.uint64(nl)
    for r in range(n_dst):
        rs = r if n_src == n_dst else (r // 16) * 18 + r % 16
        a, b = np.uint64(rs * LANES), np.uint64(r * LANES)
        for ln in range(nlu):
            dst[b + ln] = src[a + ln] if mask[ln] > 0.0 else dst[b + ln]


@njit(cache=True, error_model=_NP)
def _commit_int(src, dst, rows, mask, nl) -> None:
    nlu = np.uint64(nl)
    for r in range(rows):
        a = np.uint64(r * LANES)
        for ln in range(nlu):
            dst[a + ln] = src[a + ln] if mask[ln] > 0.0 else dst[a + ln]


@njit(cache=True, error_model=_NP)
def _correct_lanes(Zp, P, c, zn, live, A, permw, dz, LUl, perm, res, act, first, prev, nd, commit, best, piv, bad, nl):
    """:func:`homotopy._correct` in every lane where ``live`` is set, in place on ``Zp (8, 2, L)`` (``zn (L,)`` the
    predicted points' ``1 + |z|``): ``res (L,)`` the first correction where the lane's iteration converged, else
    -1. The LU of a lane's last iteration goes to ``LUl, perm`` (the Taylor coefficients') where it converged."""
    nlu = np.uint64(nl)
    for ln in range(nlu):
        res[ln] = -1.0
        act[ln] = live[ln]
        first[ln] = 0.0
        prev[ln] = 0.0
    for it in range(2):
        _system_lanes(Zp, P, c, A, nl)
        _newton_lanes(A, permw, dz, nl, best, piv, bad)
        for ln in range(nlu):
            nd[ln] = 0.0
            act[ln] = 0.0 if bad[ln] > 0.0 else act[ln]
        for m in range(N):
            for ci in range(2):
                o = _iz(0, m, ci)
                for ln in range(nlu):
                    x = dz[o + ln]
                    nd[ln] += x * x
                    Zp[o + ln] = Zp[o + ln] + x if act[ln] > 0.0 else Zp[o + ln]
        more, done = False, False
        for ln in range(nlu):
            commit[ln] = 0.0
            if act[ln] == 0.0:
                continue
            d = math.sqrt(nd[ln]) / zn[ln]
            act[ln] = 0.0
            if it == 0:
                first[ln] = d
                if d > 1e-2:
                    continue
            elif d > 0.3 * prev[ln] and d > 1e-13:
                continue
            if (d < 1e-9 and (it > 0 or d < 1e-13)) or (it == 1 and d * d * d < CORRECTOR_DONE * prev[ln] * prev[ln]):
                res[ln] = first[ln]
                commit[ln] = 1.0
                done = True
                continue
            prev[ln] = d
            act[ln] = 1.0
            more = True
        if done:
            _commit(A, LUl, 8 * 18, 8 * 16, commit, nl)
            _commit_int(permw, perm, N, commit, nl)
        if not more:
            return
    # the third iteration, which few lanes need, lane by lane
    for ln in range(nlu):
        if act[ln] > 0.0:
            _third(ln, Zp, P, c, zn, LUl, perm, res, first, prev)


@njit(cache=True, no_cfunc_wrapper=True)
def _third(ln, Zp, P, c, zn, LUl, perm, res, first, prev) -> None:
    """The third iteration of :func:`homotopy._correct` in lane ``ln`` (scalar)."""
    z = np.empty(N, dtype=np.complex128)
    pc = np.empty((6, 7), dtype=np.complex128)
    F = np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    piv = np.empty(N, dtype=np.int64)
    rhs = np.empty(N, dtype=np.complex128)
    dz = np.empty(N, dtype=np.complex128)
    for m in range(N):
        z[m] = complex(Zp[_iz(0, m, 0) + ln], Zp[_iz(0, m, 1) + ln])
    for q in range(7):
        for k in range(6):
            pc[k, q] = complex(P[_ip(q, k, 0) + ln], P[_ip(q, k, 1) + ln])
    _system(z, pc, c, F, J)
    if not _lu_factor(J, piv):
        return
    for i in range(N):
        rhs[i] = -F[i]
    _lu_apply(J, piv, rhs, dz)
    for m in range(N):
        z[m] += dz[m]
        Zp[_iz(0, m, 0) + ln], Zp[_iz(0, m, 1) + ln] = z[m].real, z[m].imag
    d = _norm(dz) / zn[ln]
    if d > 0.3 * prev[ln] and d > 1e-13:
        return
    if d < 1e-9:
        res[ln] = first[ln]
        to_lanes(ln, z, J, piv, 0.0j, Zp, LUl, perm, np.empty(2 * LANES))


@njit(cache=True, no_cfunc_wrapper=True)
def track_paths(starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps=1000, h_min=1e-9, target=1e-3):
    """:func:`hexapod_pin._kernels.homotopy.track_paths` (the same arguments and results) with up to
    :data:`LANES` paths at a time, each in its own lane, the Taylor coefficients, the predictor and the corrector
    in the lanes, the paths advanced in turns."""
    for lo in range(0, starts.shape[0], LANES):
        hi = min(lo + LANES, starts.shape[0])
        _track_group(starts[lo:hi], par0, par1, c, gamma, ends[lo:hi], status[lo:hi], steps[lo:hi], rejects[lo:hi],
                     max_steps, h_min, target)  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def _finish(ln, pid, Zl, t, st, par1, c, ends, status) -> None:
    """The endgame (:func:`homotopy._endgame`) of the path in lane ``ln``, its endpoint and status."""
    F = np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    dz = np.empty(N, dtype=np.complex128)
    z = np.empty(N, dtype=np.complex128)
    for m in range(N):
        z[m] = complex(Zl[_iz(0, m, 0) + ln], Zl[_iz(0, m, 1) + ln])
    _endgame(z, t, st, par1, c, F, J, dz, status, pid)
    ends[pid] = z


@njit(cache=True, no_cfunc_wrapper=True)
def _move(a, b, Zl, LUl, perm, Tl) -> None:
    """Lane ``a``'s point, LU, permutation and ``tau`` into lane ``b``."""
    for r in range(N * 2):
        Zl[np.uint64(r * LANES + b)] = Zl[np.uint64(r * LANES + a)]
    for r in range(N * N * 2):
        LUl[np.uint64(r * LANES + b)] = LUl[np.uint64(r * LANES + a)]
    for r in range(N):
        perm[np.uint64(r * LANES + b)] = perm[np.uint64(r * LANES + a)]
    Tl[b], Tl[LANES + b] = Tl[a], Tl[LANES + a]


@njit(cache=True, no_cfunc_wrapper=True)
def _track_group(starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps, h_min, target) -> None:
    """:func:`track_paths` for at most :data:`LANES` paths. The live paths are kept in the lanes ``0..nl-1``: a
    finished path's lane takes the last live lane's path."""
    n = starts.shape[0]
    dpar = par1 - par0
    Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, W = lane_arrays(par0, dpar)
    Zp, dz = np.zeros(N * 2 * LANES), np.zeros(N * 2 * LANES)
    A = np.zeros(N * (N + 1) * 2 * LANES)
    P1 = np.zeros(7 * 6 * 2 * LANES)
    permw = np.zeros(N * LANES, dtype=np.int64)
    sc = np.zeros((12, LANES))
    zn, live, res, act, first, prev, nd, commit, best, bad = (sc[0], sc[1], sc[2], sc[3], sc[4], sc[5], sc[6],
                                                              sc[7], sc[8], sc[9])  # fmt: skip
    D = np.zeros(2 * LANES)
    T1 = np.zeros(2 * LANES)
    piv = np.zeros(LANES, dtype=np.int64)
    # per lane (the path in the lane is pid[lane])
    pid = np.arange(n)
    t = np.zeros(n)
    h = np.zeros(n)
    grow = np.full(n, 2.0)
    tau_c = np.zeros(n, dtype=np.complex128)
    last = np.zeros(n, dtype=np.bool_)
    turns = np.zeros(n, dtype=np.int64)
    nacc = np.zeros(n, dtype=np.int64)
    nrej = np.zeros(n, dtype=np.int64)
    st = np.full(n, TRACK_MAX_STEPS)
    Zl[:] = 0.0
    LUl[:] = 0.0
    perm[:] = 0
    Tl[:] = 0.0
    for p in range(n):
        s = 0.0
        for m in range(N):
            Zp[_iz(0, m, 0) + p], Zp[_iz(0, m, 1) + p] = starts[p, m].real, starts[p, m].imag
            s += starts[p, m].real ** 2 + starts[p, m].imag ** 2
        zn[p] = 1.0 + math.sqrt(s)
        live[p] = 1.0
    _params_lanes(P0l, DPl, T1, P1, n)
    _correct_lanes(Zp, P1, c, zn, live, A, permw, dz, LUl, perm, res, act, first, prev, nd, commit, best, piv, bad,
                   n)  # fmt: skip
    Zl[: N * 2 * LANES] = Zp
    for p in range(n):
        live[p] = 1.0 if res[p] >= 0.0 and max_steps > 0 else 0.0
    nl = n
    while True:
        # compaction: the finished paths' endgames, their lanes to the last live lanes' paths
        ln = 0
        while ln < nl:
            if live[ln] > 0.0:
                ln += 1
                continue
            _finish(ln, pid[ln], Zl, t[ln], st[ln], par1, c, ends, status)
            steps[pid[ln]], rejects[pid[ln]] = nacc[ln], nrej[ln]
            nl -= 1
            if ln < nl:
                b = nl
                _move(b, ln, Zl, LUl, perm, Tl)
                live[ln], live[b] = live[b], 0.0
                pid[ln], t[ln], h[ln], grow[ln], tau_c[ln] = pid[b], t[b], h[b], grow[b], tau_c[b]
                turns[ln], nacc[ln], nrej[ln], st[ln] = turns[b], nacc[b], nrej[b], st[b]
        if nl == 0:
            break
        _taylor_lanes(Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, nl, W)
        for p in range(nl):
            if h[p] == 0.0:
                s0, s6 = 0.0, 0.0
                for m in range(N):
                    s0 += Zl[_iz(0, m, 0) + p] ** 2 + Zl[_iz(0, m, 1) + p] ** 2
                    s6 += Zl[_iz(ORDER, m, 0) + p] ** 2 + Zl[_iz(ORDER, m, 1) + p] ** 2
                rad = (target * (1.0 + math.sqrt(s0)) / max(math.sqrt(s6), 1e-300)) ** (1.0 / ORDER)
                h[p] = min(0.1, rad / abs(_tau(0.0, gamma)[1]))
            t1 = 1.0 if h[p] >= 1.0 - t[p] else t[p] + h[p]
            last[p] = t1 == 1.0
            tau1 = 1.0 + 0.0j if t1 == 1.0 else _tau(t1, gamma)[0]
            dl = tau1 - tau_c[p]
            D[p], D[LANES + p] = dl.real, dl.imag
            T1[p], T1[LANES + p] = tau1.real, tau1.imag
        _pade_lanes(Zl, D, Zp, zn, nl)
        _params_lanes(P0l, DPl, T1, P1, nl)
        for p in range(nl):
            if last[p]:
                for q in range(7):
                    for k in range(6):
                        P1[_ip(q, k, 0) + p], P1[_ip(q, k, 1) + p] = par1[k, q].real, par1[k, q].imag
        _correct_lanes(Zp, P1, c, zn, live, A, permw, dz, LUl, perm, res, act, first, prev, nd, commit, best, piv,
                       bad, nl)  # fmt: skip
        for p in range(nl):
            commit[p] = 0.0
            n1 = res[p]
            if n1 >= 0.0:
                if zn[p] > 1e8:
                    st[p] = TRACK_DIVERGED
                    live[p] = 0.0
                    continue
                commit[p] = 1.0
                t[p] = 1.0 if last[p] else t[p] + h[p]
                tau_c[p] = complex(T1[p], T1[LANES + p])
                Tl[p], Tl[LANES + p] = T1[p], T1[LANES + p]
                nacc[p] += 1
                if last[p]:
                    st[p] = TRACK_OK
                    live[p] = 0.0
                    continue
                h[p] *= min(grow[p], max(0.5, 0.8 * (target / max(n1, 1e-300)) ** (1.0 / (ORDER + 1))))
                grow[p] = 2.0
            else:
                nrej[p] += 1
                grow[p] = 1.0
                h[p] *= 0.5
                if h[p] < h_min:
                    st[p] = TRACK_MIN_STEP
                    live[p] = 0.0
                    continue
            turns[p] += 1
            if turns[p] >= max_steps:
                live[p] = 0.0
        _commit(Zp, Zl, N * 2, N * 2, commit, nl)
