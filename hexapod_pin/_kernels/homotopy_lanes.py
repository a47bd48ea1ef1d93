"""The homotopy tracker with the Taylor coefficients of all paths in lanes (``docs/assembly_modes.md``).

:func:`track_paths` is :func:`hexapod_pin._kernels.homotopy.track_paths` (the same predictor, corrector, step
control and endgame, path by path) with the paths advanced in turns: in each turn every path that accepted its last
step gets its Taylor coefficients, all in one call (:func:`_taylor_lanes`), then every live path takes one step.
The recursion runs on split real and imaginary parts with the paths innermost, which the compiler vectorises (four
doubles per operation), where the complex arithmetic of one path at a time runs at the scalar rate. Three things
make it vectorise: one flat array per quantity (few aliasing checks), offsets that are compile-time constants
(:data:`LANES`, so that the parts of one array are provably apart) and unsigned indices (numba adds no
negative-index wraparound, which hides the access pattern). The arithmetic is that of
:func:`hexapod_pin._kernels.homotopy._taylor` in another order, so the coefficients agree to rounding (a test: to
1e-12) and the paths take the same steps (a test: the same step counts and endpoints to 1e-10). The solver tracks
with :mod:`hexapod_pin._kernels.homotopy_newton_lanes` (the corrector in lanes too, each path kept in its lane),
which uses :func:`_taylor_lanes`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .homotopy import (
    _FAST,
    ORDER,
    TRACK_DIVERGED,
    TRACK_MAX_STEPS,
    TRACK_MIN_STEP,
    TRACK_OK,
    N,
    _correct,
    _endgame,
    _norm,
    _pade,
    _params,
    _tau,
)

#: Lanes of :func:`_taylor_lanes` (a compile-time constant, so that the compiler sees the lane arrays' offsets as
#: constants and vectorises without aliasing checks between their parts); more paths are tracked in groups.
LANES = 40


@njit(cache=True, inline="always")
def _iz(j, m, c):
    """Offset of ``Z[j, m, c, :]`` in the flat lanes of an ``(ORDER + 1, 8, 2, LANES)`` array (and of ``LU[i, q, c]``
    in an ``(8, 8, 2, LANES)`` one); ``c`` is 0 for the real part, 1 for the imaginary part."""
    return np.uint64((j * 16 + m * 2 + c) * LANES)


@njit(cache=True, inline="always")
def _iv(j, m, k, c):
    """Offset of ``V[j, m, k, c, :]`` in ``(ORDER + 1, 4, 6, 2, LANES)``."""
    return np.uint64((j * 48 + m * 12 + k * 2 + c) * LANES)


@njit(cache=True, inline="always")
def _ip(q, k, c):
    """Offset of ``P[q, k, c, :]`` in ``(7, 6, 2, LANES)``."""
    return np.uint64((q * 12 + k * 2 + c) * LANES)


@njit(cache=True, inline="always")
def _iw(r, c):
    """Offset of row ``r``, part ``c`` of the scratch ``W (16, 2, LANES)``: rows 0, 1 the two ``E . E``
    convolutions, 2..9 the right-hand side, 10..15 the legs' sums."""
    return np.uint64((r * 2 + c) * LANES)


@njit(cache=True, inline="always")
def _cmul(ar, ai, br, bi):
    return ar * br - ai * bi, ar * bi + ai * br


@njit(cache=True, inline="always")
def _dmul(P, k, Z, j, ln):
    """``D e`` of leg ``k`` in lane ``ln`` (parameters ``P``) for ``e = Z[j, 0:4]``, as four (re, im) pairs."""
    e0r, e0i, e1r, e1i = Z[_iz(j, 0, 0) + ln], Z[_iz(j, 0, 1) + ln], Z[_iz(j, 1, 0) + ln], Z[_iz(j, 1, 1) + ln]
    e2r, e2i, e3r, e3i = Z[_iz(j, 2, 0) + ln], Z[_iz(j, 2, 1) + ln], Z[_iz(j, 3, 0) + ln], Z[_iz(j, 3, 1) + ln]
    d0r, d0i, d1r, d1i, d2r, d2i = (
        P[_ip(0, k, 0) + ln],
        P[_ip(0, k, 1) + ln],
        P[_ip(1, k, 0) + ln],
        P[_ip(1, k, 1) + ln],
        P[_ip(2, k, 0) + ln],
        P[_ip(2, k, 1) + ln],
    )
    s0r, s0i, s1r, s1i, s2r, s2i = (
        P[_ip(3, k, 0) + ln],
        P[_ip(3, k, 1) + ln],
        P[_ip(4, k, 0) + ln],
        P[_ip(4, k, 1) + ln],
        P[_ip(5, k, 0) + ln],
        P[_ip(5, k, 1) + ln],
    )
    a = _cmul(d0r, d0i, e1r, e1i)
    b = _cmul(d1r, d1i, e2r, e2i)
    c = _cmul(d2r, d2i, e3r, e3i)
    w0r, w0i = -(a[0] + b[0] + c[0]), -(a[1] + b[1] + c[1])
    a = _cmul(e0r, e0i, d0r, d0i)
    b = _cmul(s1r, s1i, e3r, e3i)
    c = _cmul(s2r, s2i, e2r, e2i)
    w1r, w1i = a[0] - (b[0] - c[0]), a[1] - (b[1] - c[1])
    a = _cmul(e0r, e0i, d1r, d1i)
    b = _cmul(s2r, s2i, e1r, e1i)
    c = _cmul(s0r, s0i, e3r, e3i)
    w2r, w2i = a[0] - (b[0] - c[0]), a[1] - (b[1] - c[1])
    a = _cmul(e0r, e0i, d2r, d2i)
    b = _cmul(s0r, s0i, e2r, e2i)
    c = _cmul(s1r, s1i, e1r, e1i)
    w3r, w3i = a[0] - (b[0] - c[0]), a[1] - (b[1] - c[1])
    return w0r, w0i, w1r, w1i, w2r, w2i, w3r, w3i


@njit(cache=True, inline="always")
def _dot4z(Z, a, b, off, ln):
    """``Z[a, off:off+4] . Z[b, 0:4]`` (bilinear) in lane ``ln``."""
    sr, si = 0.0, 0.0
    for m in range(4):
        pr, pi = _cmul(
            Z[_iz(a, off + m, 0) + ln], Z[_iz(a, off + m, 1) + ln], Z[_iz(b, m, 0) + ln], Z[_iz(b, m, 1) + ln]
        )
        sr += pr
        si += pi
    return sr, si


@njit(cache=True, inline="always")
def _dot4v(V, a, b, k, ln):
    """``V[a, :, k] . V[b, :, k]`` (bilinear) in lane ``ln``."""
    sr, si = 0.0, 0.0
    for m in range(4):
        pr, pi = _cmul(
            V[_iv(a, m, k, 0) + ln], V[_iv(a, m, k, 1) + ln], V[_iv(b, m, k, 0) + ln], V[_iv(b, m, k, 1) + ln]
        )
        sr += pr
        si += pi
    return sr, si


@njit(cache=True, fastmath=_FAST)
def _sym_sum(Z, lo, hi, nl, W, row) -> None:
    """``out = sum_{i=lo}^{hi} E_i . E_{lo+hi-i}`` per lane, over half the terms (symmetric)."""
    nlu = np.uint64(nl)
    for ln in range(nlu):
        W[_iw(row, 0) + ln] = 0.0
        W[_iw(row, 1) + ln] = 0.0
    while lo <= hi:
        w = 2.0 if lo < hi else 1.0
        for ln in range(nlu):
            sr, si = _dot4z(Z, lo, hi, 0, ln)
            W[_iw(row, 0) + ln] += w * sr
            W[_iw(row, 1) + ln] += w * si
        lo += 1
        hi -= 1


@njit(cache=True, fastmath=_FAST)
def _taylor_lanes(Z, V, P, P0, DP, T, LU, perm, nl, W) -> None:
    """The Taylor coefficients ``Z[1..ORDER]`` of the paths in the lanes ``0..nl-1`` at once, the lanes innermost
    and each complex number as its real and imaginary parts (the axis before the lanes; one array per quantity, so
    that the compiler needs few aliasing checks to vectorise): ``Z (ORDER + 1, 8, 2, L)`` with ``Z[0]`` the current
    points, ``V (ORDER + 1, 4, 6, 2, L)`` the legs' ``v_j``, ``P, DP (7, 6, 2, L)`` the transposed parameters and
    their difference, ``LU (8, 8, 2, L)`` the factors of :func:`homotopy._lu_factor` with the row permutation
    ``perm (8, L)`` (row ``k`` of the factors is equation ``perm[k]``), ``W (16, 2, L)`` scratch. The recursion of
    :func:`homotopy._taylor_t`. ``P`` is computed here, ``P0 + tau DP`` with each lane's ``tau`` in ``T (2, L)``
    from the start parameters ``P0``."""
    nlu = np.uint64(nl)
    for q in range(7):
        for k in range(6):
            for ln in range(nlu):
                a, b = _cmul(T[ln], T[LANES + ln], DP[_ip(q, k, 0) + ln], DP[_ip(q, k, 1) + ln])
                P[_ip(q, k, 0) + ln] = P0[_ip(q, k, 0) + ln] + a
                P[_ip(q, k, 1) + ln] = P0[_ip(q, k, 1) + ln] + b
    for k in range(6):
        for ln in range(nlu):
            w = _dmul(P, k, Z, 0, ln)
            V[_iv(0, 0, k, 0) + ln] = Z[_iz(0, 4, 0) + ln] + w[0]
            V[_iv(0, 0, k, 1) + ln] = Z[_iz(0, 4, 1) + ln] + w[1]
            V[_iv(0, 1, k, 0) + ln] = Z[_iz(0, 5, 0) + ln] + w[2]
            V[_iv(0, 1, k, 1) + ln] = Z[_iz(0, 5, 1) + ln] + w[3]
            V[_iv(0, 2, k, 0) + ln] = Z[_iz(0, 6, 0) + ln] + w[4]
            V[_iv(0, 2, k, 1) + ln] = Z[_iz(0, 6, 1) + ln] + w[5]
            V[_iv(0, 3, k, 0) + ln] = Z[_iz(0, 7, 0) + ln] + w[6]
            V[_iv(0, 3, k, 1) + ln] = Z[_iz(0, 7, 1) + ln] + w[7]
    for j in range(1, ORDER + 1):
        _sym_sum(Z, 1, j - 1, nl, W, 0)
        _sym_sum(Z, 0, j - 1, nl, W, 1)
        for k in range(6):
            for ln in range(nlu):
                w = _dmul(DP, k, Z, j - 1, ln)
                a0 = _cmul(V[_iv(0, 0, k, 0) + ln], V[_iv(0, 0, k, 1) + ln], w[0], w[1])
                a1 = _cmul(V[_iv(0, 1, k, 0) + ln], V[_iv(0, 1, k, 1) + ln], w[2], w[3])
                a2 = _cmul(V[_iv(0, 2, k, 0) + ln], V[_iv(0, 2, k, 1) + ln], w[4], w[5])
                a3 = _cmul(V[_iv(0, 3, k, 0) + ln], V[_iv(0, 3, k, 1) + ln], w[6], w[7])
                W[_iw(10 + k, 0) + ln] = 2.0 * (a0[0] + a1[0] + a2[0] + a3[0])
                W[_iw(10 + k, 1) + ln] = 2.0 * (a0[1] + a1[1] + a2[1] + a3[1])
                V[_iv(j, 0, k, 0) + ln] = w[0]
                V[_iv(j, 0, k, 1) + ln] = w[1]
                V[_iv(j, 1, k, 0) + ln] = w[2]
                V[_iv(j, 1, k, 1) + ln] = w[3]
                V[_iv(j, 2, k, 0) + ln] = w[4]
                V[_iv(j, 2, k, 1) + ln] = w[5]
                V[_iv(j, 3, k, 0) + ln] = w[6]
                V[_iv(j, 3, k, 1) + ln] = w[7]
        lo, hi = 1, j - 1
        while lo <= hi:
            wt = 2.0 if lo < hi else 1.0
            for k in range(6):
                for ln in range(nlu):
                    sr, si = _dot4v(V, lo, hi, k, ln)
                    W[_iw(10 + k, 0) + ln] += wt * sr
                    W[_iw(10 + k, 1) + ln] += wt * si
            lo += 1
            hi -= 1
        for k in range(6):
            for ln in range(nlu):
                ar, ai = _cmul(P[_ip(6, k, 0) + ln], P[_ip(6, k, 1) + ln], W[_iw(0, 0) + ln], W[_iw(0, 1) + ln])
                br, bi = _cmul(DP[_ip(6, k, 0) + ln], DP[_ip(6, k, 1) + ln], W[_iw(1, 0) + ln], W[_iw(1, 1) + ln])
                W[_iw(2 + k, 0) + ln] = ar + br - W[_iw(10 + k, 0) + ln]
                W[_iw(2 + k, 1) + ln] = ai + bi - W[_iw(10 + k, 1) + ln]
        for ln in range(nlu):
            W[_iw(8, 0) + ln] = 0.0
            W[_iw(8, 1) + ln] = 0.0
            W[_iw(9, 0) + ln] = 0.0
            W[_iw(9, 1) + ln] = 0.0
        for i in range(1, j):
            for ln in range(nlu):
                sr, si = _dot4z(Z, i, j - i, 4, ln)
                W[_iw(8, 0) + ln] -= sr
                W[_iw(8, 1) + ln] -= si
        # x = LU^{-1} rhs: the permutation, then the two triangular solves (U's diagonal holds reciprocals)
        for ln in range(nlu):
            for k in range(N):
                Z[_iz(j, k, 0) + ln] = W[_iw(2 + perm[np.uint64(k * LANES) + ln], 0) + ln]
                Z[_iz(j, k, 1) + ln] = W[_iw(2 + perm[np.uint64(k * LANES) + ln], 1) + ln]
        for i in range(1, N):
            for q in range(i):
                for ln in range(nlu):
                    pr, pi = _cmul(
                        LU[_iz(i, q, 0) + ln], LU[_iz(i, q, 1) + ln], Z[_iz(j, q, 0) + ln], Z[_iz(j, q, 1) + ln]
                    )
                    Z[_iz(j, i, 0) + ln] -= pr
                    Z[_iz(j, i, 1) + ln] -= pi
        for i in range(N - 1, -1, -1):
            for q in range(i + 1, N):
                for ln in range(nlu):
                    pr, pi = _cmul(
                        LU[_iz(i, q, 0) + ln], LU[_iz(i, q, 1) + ln], Z[_iz(j, q, 0) + ln], Z[_iz(j, q, 1) + ln]
                    )
                    Z[_iz(j, i, 0) + ln] -= pr
                    Z[_iz(j, i, 1) + ln] -= pi
            for ln in range(nlu):
                xr, xi = _cmul(Z[_iz(j, i, 0) + ln], Z[_iz(j, i, 1) + ln], LU[_iz(i, i, 0) + ln], LU[_iz(i, i, 1) + ln])
                Z[_iz(j, i, 0) + ln] = xr
                Z[_iz(j, i, 1) + ln] = xi
        if j == ORDER:  # V[ORDER] is never read
            break
        for k in range(6):
            for ln in range(nlu):
                w = _dmul(P, k, Z, j, ln)
                V[_iv(j, 0, k, 0) + ln] += Z[_iz(j, 4, 0) + ln] + w[0]
                V[_iv(j, 0, k, 1) + ln] += Z[_iz(j, 4, 1) + ln] + w[1]
                V[_iv(j, 1, k, 0) + ln] += Z[_iz(j, 5, 0) + ln] + w[2]
                V[_iv(j, 1, k, 1) + ln] += Z[_iz(j, 5, 1) + ln] + w[3]
                V[_iv(j, 2, k, 0) + ln] += Z[_iz(j, 6, 0) + ln] + w[4]
                V[_iv(j, 2, k, 1) + ln] += Z[_iz(j, 6, 1) + ln] + w[5]
                V[_iv(j, 3, k, 0) + ln] += Z[_iz(j, 7, 0) + ln] + w[6]
                V[_iv(j, 3, k, 1) + ln] += Z[_iz(j, 7, 1) + ln] + w[7]


@njit(cache=True, no_cfunc_wrapper=True)
def lane_arrays(par0, dpar):
    """The flat lane arrays of :func:`_taylor_lanes` (``Z, V, P, P0, DP, T, LU, perm, W``), ``P0`` and ``DP``
    filled from the start parameters ``par0 (6, 7)`` and the difference ``dpar`` in every lane."""
    Zl = np.empty((ORDER + 1) * N * 2 * LANES)
    Vl = np.empty((ORDER + 1) * 4 * 6 * 2 * LANES)
    Pl, P0l, DPl = np.empty(7 * 6 * 2 * LANES), np.empty(7 * 6 * 2 * LANES), np.empty(7 * 6 * 2 * LANES)
    for q in range(7):
        for k in range(6):
            for ln in range(LANES):
                P0l[_ip(q, k, 0) + ln] = par0[k, q].real
                P0l[_ip(q, k, 1) + ln] = par0[k, q].imag
                DPl[_ip(q, k, 0) + ln] = dpar[k, q].real
                DPl[_ip(q, k, 1) + ln] = dpar[k, q].imag
    LUl = np.empty(N * N * 2 * LANES)
    perm = np.empty(N * LANES, dtype=np.int64)
    W = np.empty(16 * 2 * LANES)
    Tl = np.empty(2 * LANES)
    return Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, W


@njit(cache=True, no_cfunc_wrapper=True)
def to_lanes(i, z, J, piv, tau, Zl, LUl, perm, Tl) -> None:
    """Lane ``i`` from a path's point ``z (8,)`` at ``tau`` (its parameters ``par0 + tau dpar``), the factors
    ``J, piv`` of :func:`homotopy._lu_factor` (the row swaps as one permutation)."""
    for m in range(N):
        Zl[_iz(0, m, 0) + i] = z[m].real
        Zl[_iz(0, m, 1) + i] = z[m].imag
        perm[m * LANES + i] = m
        for q in range(N):
            LUl[_iz(m, q, 0) + i] = J[m, q].real
            LUl[_iz(m, q, 1) + i] = J[m, q].imag
    for m in range(N):
        r = piv[m]
        perm[m * LANES + i], perm[r * LANES + i] = perm[r * LANES + i], perm[m * LANES + i]
    Tl[i] = tau.real
    Tl[LANES + i] = tau.imag


@njit(cache=True, no_cfunc_wrapper=True)
def from_lanes(i, Zl, Z) -> None:
    """The Taylor coefficients ``Z[1..ORDER]`` ``(ORDER + 1, 8)`` of lane ``i``."""
    for j in range(1, ORDER + 1):
        for m in range(N):
            Z[j, m] = complex(Zl[_iz(j, m, 0) + i], Zl[_iz(j, m, 1) + i])


@njit(cache=True, no_cfunc_wrapper=True)
def track_paths(starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps=1000, h_min=1e-9, target=1e-3):
    """:func:`hexapod_pin._kernels.homotopy.track_paths` (the same arguments and results) with the Taylor
    coefficients of up to :data:`LANES` paths at a time in lanes (:func:`_taylor_lanes`), the paths advanced in
    turns."""
    for lo in range(0, starts.shape[0], LANES):
        hi = min(lo + LANES, starts.shape[0])
        _track_group(starts[lo:hi], par0, par1, c, gamma, ends[lo:hi], status[lo:hi], steps[lo:hi], rejects[lo:hi],
                     max_steps, h_min, target)  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def _track_group(starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps, h_min, target) -> None:
    """:func:`track_paths` for at most :data:`LANES` paths."""
    n = starts.shape[0]
    dpar = par1 - par0
    Zs = np.empty((n, ORDER + 1, N), dtype=np.complex128)
    Js = np.empty((n, N, N), dtype=np.complex128)
    pivs = np.empty((n, N), dtype=np.int64)
    pc = np.empty((6, 7), dtype=np.complex128)
    F = np.empty(N, dtype=np.complex128)
    work = np.empty((3, N), dtype=np.complex128)
    zp, dz, rhs = work[0], work[1], work[2]
    t = np.zeros(n)
    h = np.zeros(n)
    grow = np.full(n, 2.0)
    tau_c = np.zeros(n, dtype=np.complex128)
    live = np.zeros(n, dtype=np.bool_)
    fresh = np.ones(n, dtype=np.bool_)
    turns = np.zeros(n, dtype=np.int64)
    Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, W = lane_arrays(par0, dpar)
    idx = np.empty(n, dtype=np.int64)
    for p in range(n):
        status[p] = TRACK_MAX_STEPS
        steps[p] = 0
        rejects[p] = 0
        _params(par0, dpar, 0.0j, pc)
        zp[:] = starts[p]
        live[p] = _correct(zp, pc, c, F, Js[p], pivs[p], rhs, dz, 1.0 + _norm(zp)) >= 0.0 and max_steps > 0
        Zs[p, 0] = zp
    while True:
        nl = 0
        for p in range(n):
            if live[p] and fresh[p]:
                idx[nl] = p
                nl += 1
        for i in range(nl):
            p = idx[i]
            to_lanes(i, Zs[p, 0], Js[p], pivs[p], tau_c[p], Zl, LUl, perm, Tl)
        if nl > 0:
            _taylor_lanes(Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, nl, W)
        for i in range(nl):
            p = idx[i]
            from_lanes(i, Zl, Zs[p])
            fresh[p] = False
            if h[p] == 0.0:
                rad = (target * (1.0 + _norm(Zs[p, 0])) / max(_norm(Zs[p, ORDER]), 1e-300)) ** (1.0 / ORDER)
                h[p] = min(0.1, rad / abs(_tau(0.0, gamma)[1]))
        more = False
        for p in range(n):
            if not live[p]:
                continue
            Z = Zs[p]
            t1 = 1.0 if h[p] >= 1.0 - t[p] else t[p] + h[p]
            tau1 = 1.0 + 0.0j if t1 == 1.0 else _tau(t1, gamma)[0]
            _pade(Z, tau1 - tau_c[p], zp)
            if t1 == 1.0:
                pc[:, :] = par1
            else:
                _params(par0, dpar, tau1, pc)
            zn = 1.0 + _norm(zp)
            n1 = _correct(zp, pc, c, F, Js[p], pivs[p], rhs, dz, zn)
            if n1 >= 0.0:
                if zn > 1e8:
                    status[p] = TRACK_DIVERGED
                    live[p] = False
                    continue
                Z[0] = zp
                t[p], tau_c[p] = t1, tau1
                steps[p] += 1
                fresh[p] = True
                if t1 >= 1.0:
                    status[p] = TRACK_OK
                    live[p] = False
                    continue
                h[p] *= min(grow[p], max(0.5, 0.8 * (target / max(n1, 1e-300)) ** (1.0 / (ORDER + 1))))
                grow[p] = 2.0
            else:
                rejects[p] += 1
                grow[p] = 1.0
                h[p] *= 0.5
                if h[p] < h_min:
                    status[p] = TRACK_MIN_STEP
                    live[p] = False
                    continue
            turns[p] += 1
            if turns[p] >= max_steps:
                live[p] = False
                continue
            more = True
        if not more:
            break
    for p in range(n):
        z = Zs[p, 0]
        _endgame(z, t[p], status[p], par1, c, F, Js[p], dz, status, p)
        ends[p] = z
