"""Compiled parameter homotopy for the 6-6 direct kinematics in Study coordinates (``docs/assembly_modes.md``).

The unknowns are the Study (soma) coordinates ``z = (e, g)`` in C^8, ``e`` the rotation quaternion and
``g = t e`` (quaternion product) carrying the translation. The system ``F(z; p) = 0`` has eight equations:

- legs ``k = 0..5``: ``(g + D_k e) . (g + D_k e) - s_k (e . e) = 0``, with ``D_k`` the 4 x 4 skew matrix of
  ``q -> q a_k - b_k q`` (``a_k`` the platform anchor in {M}, ``b_k`` the base anchor, pure quaternions) and
  ``s_k`` the squared leg length;
- the Study quadric ``g . e = 0`` (the translation quaternion ``g e*`` is pure);
- a fixed random complex affine patch ``c . z = 1`` (the equations are homogeneous in ``z``).

``.`` is the bilinear dot product (no conjugation), so everything is polynomial over C. A leg's parameters are
stored as 7 complex numbers ``(d, sigma, s)`` with ``d = a - b`` and ``sigma = a + b``: ``D e`` has the scalar
part ``-d . e_v`` and the vector part ``e_0 d - sigma x e_v``, linear in the parameters.

The tracker follows ``F(z; p(tau(t))) = 0`` from ``t = 0`` to ``t = 1`` along ``p = (1 - tau) p0 + tau p1`` with
the gamma trick ``tau(t) = gamma t / (1 + (gamma - 1) t)`` (an arc in the complex ``tau`` plane): a Pade
predictor (per component ``[ORDER - 1 / 1]``, from the Taylor coefficients of order :data:`ORDER` in ``tau``, all
from one LU), a Newton corrector, step control from the first correction, and a Newton endgame at ``t = 1``
(:func:`track_paths`). All arithmetic is complex128; the
8 x 8 systems use an LU with partial pivoting. The solver tracks with
:mod:`hexapod_pin._kernels.homotopy_newton_lanes` (this tracker with the Taylor coefficients, the predictor and the
corrector of all paths computed at once, vectorised over the paths); this one is the reference. The RK4 tracker of
the cross-check is in :mod:`hexapod_pin._kernels.homotopy_rk4`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Path outcomes of :func:`track_paths`.
TRACK_OK, TRACK_MIN_STEP, TRACK_MAX_STEPS, TRACK_DIVERGED = 0, 1, 2, 3

N = 8  # unknowns and equations
#: Fast-math flags of the predictor's Taylor coefficients: reassociation and contraction (FMA) only, no
#: assumption that values are finite (a path going to infinity must still show as one).
_FAST = {"contract", "reassoc", "nsz", "arcp"}


@njit(cache=True, no_cfunc_wrapper=True)
def _twice(x) -> complex:
    """``2 x`` for a complex ``x`` as ``x + x``: ``2.0 * x`` is a full complex product with ``2 + 0j`` (the zero
    terms cannot be dropped without assuming finite values); the same result for a finite ``x``."""
    return x + x


@njit(cache=True, no_cfunc_wrapper=True)
def _system(z, par, c, F, J) -> None:
    """``F(z; par)`` ``(8,)`` and its Jacobian ``J`` ``(8, 8)`` for leg parameters ``par (6, 7)`` and patch ``c``."""
    e0, e1, e2, e3 = z[0], z[1], z[2], z[3]
    ee = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3
    for k in range(6):
        d0, d1, d2 = par[k, 0], par[k, 1], par[k, 2]
        s0, s1, s2 = par[k, 3], par[k, 4], par[k, 5]
        s = par[k, 6]
        # v = g + D e
        v0 = z[4] - (d0 * e1 + d1 * e2 + d2 * e3)
        v1 = z[5] + e0 * d0 - (s1 * e3 - s2 * e2)
        v2 = z[6] + e0 * d1 - (s2 * e1 - s0 * e3)
        v3 = z[7] + e0 * d2 - (s0 * e2 - s1 * e1)
        F[k] = v0 * v0 + v1 * v1 + v2 * v2 + v3 * v3 - s * ee
        # dF/de = 2 D^T v - 2 s e, D^T v = (d . v_v, -v0 d + sigma x v_v)
        J[k, 0] = _twice(d0 * v1 + d1 * v2 + d2 * v3 - s * e0)
        J[k, 1] = _twice(-v0 * d0 + (s1 * v3 - s2 * v2) - s * e1)
        J[k, 2] = _twice(-v0 * d1 + (s2 * v1 - s0 * v3) - s * e2)
        J[k, 3] = _twice(-v0 * d2 + (s0 * v2 - s1 * v1) - s * e3)
        J[k, 4] = _twice(v0)
        J[k, 5] = _twice(v1)
        J[k, 6] = _twice(v2)
        J[k, 7] = _twice(v3)
    F[6] = z[0] * z[4] + z[1] * z[5] + z[2] * z[6] + z[3] * z[7]
    F[7] = -1.0
    for j in range(4):
        J[6, j] = z[4 + j]
        J[6, 4 + j] = z[j]
    for j in range(N):
        J[7, j] = c[j]
        F[7] += c[j] * z[j]


@njit(cache=True, no_cfunc_wrapper=True)
def _lu_solve(A, b, x) -> bool:
    """Solve ``A x = b`` (8 x 8 complex) by LU with partial pivoting; ``A`` and ``b`` are overwritten. False if
    a pivot is exactly zero."""
    n = N
    for k in range(n):
        p, best = k, abs(A[k, k].real) + abs(A[k, k].imag)
        for i in range(k + 1, n):
            m = abs(A[i, k].real) + abs(A[i, k].imag)
            if m > best:
                p, best = i, m
        if best == 0.0:
            return False
        if p != k:
            for j in range(k, n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def _norm(x) -> float:
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i].real * x[i].real + x[i].imag * x[i].imag
    return math.sqrt(s)


@njit(cache=True, no_cfunc_wrapper=True)
def _tau(t, gamma):
    """The gamma trick's ``tau(t)`` and ``dtau/dt``."""
    den = 1.0 + (gamma - 1.0) * t
    return gamma * t / den, gamma / (den * den)


@njit(cache=True, no_cfunc_wrapper=True)
def _params(par0, dpar, tau, par) -> None:
    for k in range(6):
        for j in range(7):
            par[k, j] = par0[k, j] + tau * dpar[k, j]


@njit(cache=True, no_cfunc_wrapper=True)
def _newton_step(z, par, c, F, J, dz) -> bool:
    """One Newton step at fixed parameters: ``z <- z + dz``, ``J dz = -F``."""
    _system(z, par, c, F, J)
    for i in range(N):
        F[i] = -F[i]
    if not _lu_solve(J, F, dz):
        return False
    for i in range(N):
        z[i] += dz[i]
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def _recip(a) -> complex:
    """``1 / a`` for a nonzero complex ``a``, scaled against overflow (no call to the library division)."""
    s = abs(a.real) + abs(a.imag)
    ar, ai = a.real / s, a.imag / s
    r = 1.0 / (s * (ar * ar + ai * ai))
    return complex(ar * r, -ai * r)


@njit(cache=True, no_cfunc_wrapper=True)
def _lu_factor(A, piv) -> bool:
    """LU with partial pivoting of the 8 x 8 complex ``A`` in place, pivots in ``piv``; False if singular. The
    diagonal holds the reciprocals of ``U``'s pivots (:func:`_lu_apply` multiplies: no complex division there)."""
    n = N
    for k in range(n):
        p, best = k, abs(A[k, k].real) + abs(A[k, k].imag)
        for i in range(k + 1, n):
            m = abs(A[i, k].real) + abs(A[i, k].imag)
            if m > best:
                p, best = i, m
        piv[k] = p
        if best == 0.0:
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = _recip(A[k, k])
        A[k, k] = inv
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def _lu_apply(A, piv, b, x) -> None:
    """``x = A^{-1} b`` from :func:`_lu_factor`'s ``A, piv``; ``b`` is overwritten."""
    n = N
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= A[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc * A[i, i]


@njit(cache=True, no_cfunc_wrapper=True)
def _dmul(p, k, e0, e1, e2, e3):
    """``D e`` of leg ``k`` of the parameters ``p (6, 7)`` (the map ``q -> q a - b q``)."""
    d0, d1, d2, s0, s1, s2 = p[k, 0], p[k, 1], p[k, 2], p[k, 3], p[k, 4], p[k, 5]
    return (
        -(d0 * e1 + d1 * e2 + d2 * e3),
        e0 * d0 - (s1 * e3 - s2 * e2),
        e0 * d1 - (s2 * e1 - s0 * e3),
        e0 * d2 - (s0 * e2 - s1 * e1),
    )


#: Order of the Taylor predictor of :func:`track_paths`.
ORDER = 6


@njit(cache=True, fastmath=_FAST)
def _dot4(V, a, b, k) -> complex:
    """``V[a, k] . V[b, k]`` (bilinear) of the legs' ``(ORDER + 1, 6, 4)`` Taylor coefficients."""
    return V[a, k, 0] * V[b, k, 0] + V[a, k, 1] * V[b, k, 1] + V[a, k, 2] * V[b, k, 2] + V[a, k, 3] * V[b, k, 3]


@njit(cache=True, fastmath=_FAST)
def _edot(Z, a, b, off) -> complex:
    """``Z[a, off:off+4] . Z[b, 0:4]``: the bilinear product of a 4-block of ``Z[a]`` with ``E_b``."""
    return Z[a, off] * Z[b, 0] + Z[a, off + 1] * Z[b, 1] + Z[a, off + 2] * Z[b, 2] + Z[a, off + 3] * Z[b, 3]


@njit(cache=True, fastmath=_FAST)
def _taylor(Z, V, pc, dpar, LU, piv, rhs) -> None:
    """The Taylor coefficients ``Z[1..ORDER]`` of the path ``z(tau_c + delta)`` at ``Z[0]`` (a solution at the
    parameters ``pc``), each from ``F_z Z[j] = -r_j`` with the factorised ``F_z`` (``LU, piv``); ``V (ORDER + 1, 6,
    4)`` holds the legs' ``v_j = g_j + D_c e_j + dD e_{j-1}``. ``r_j`` is the order-``j`` coefficient of ``F`` without
    the ``Z[j]`` terms (``docs/assembly_modes.md``). The convolutions ``sum_i E_i . E_{j-i}`` are shared by the six
    legs, and the symmetric ones are summed over half their terms. The tracker runs :func:`_taylor_t`, the same
    recursion with the legs innermost (a test holds the two equal); this one is the reference."""
    for k in range(6):
        w = _dmul(pc, k, Z[0, 0], Z[0, 1], Z[0, 2], Z[0, 3])
        for m in range(4):
            V[0, k, m] = Z[0, 4 + m] + w[m]
    for j in range(1, ORDER + 1):
        # sum_{i=1}^{j-1} E_i . E_{j-i} and sum_{i=0}^{j-1} E_i . E_{j-1-i}, each symmetric
        ee1 = 0.0j
        lo, hi = 1, j - 1
        while lo < hi:
            ee1 += 2.0 * _edot(Z, lo, hi, 0)
            lo += 1
            hi -= 1
        if lo == hi:
            ee1 += _edot(Z, lo, lo, 0)
        ee2 = 0.0j
        lo, hi = 0, j - 1
        while lo < hi:
            ee2 += 2.0 * _edot(Z, lo, hi, 0)
            lo += 1
            hi -= 1
        if lo == hi:
            ee2 += _edot(Z, lo, lo, 0)
        for k in range(6):
            w = _dmul(dpar, k, Z[j - 1, 0], Z[j - 1, 1], Z[j - 1, 2], Z[j - 1, 3])
            acc = 2.0 * (V[0, k, 0] * w[0] + V[0, k, 1] * w[1] + V[0, k, 2] * w[2] + V[0, k, 3] * w[3])
            lo, hi = 1, j - 1
            while lo < hi:
                acc += 2.0 * _dot4(V, lo, hi, k)
                lo += 1
                hi -= 1
            if lo == hi:
                acc += _dot4(V, lo, lo, k)
            rhs[k] = pc[k, 6] * ee1 + dpar[k, 6] * ee2 - acc
            # keep dD e_{j-1} in V[j] for now; g_j + D_c e_j is added once Z[j] is known
            for m in range(4):
                V[j, k, m] = w[m]
        acc = 0.0j
        for i in range(1, j):
            acc += _edot(Z, i, j - i, 4)
        rhs[6] = -acc
        rhs[7] = 0.0
        _lu_apply(LU, piv, rhs, Z[j])
        for k in range(6):
            w = _dmul(pc, k, Z[j, 0], Z[j, 1], Z[j, 2], Z[j, 3])
            for m in range(4):
                V[j, k, m] += Z[j, 4 + m] + w[m]


@njit(cache=True, fastmath=_FAST)
def _taylor_t(Z, V, P, DP, LU, piv, rhs, acc) -> None:
    """:func:`_taylor` with the legs innermost, for the compiler to vectorise over them: the parameters transposed,
    ``P, DP (7, 6)`` (``pc.T``, ``dpar.T``), ``V (ORDER + 1, 4, 6)``, ``acc (6,)`` scratch. The same arithmetic."""
    e0, e1, e2, e3 = Z[0, 0], Z[0, 1], Z[0, 2], Z[0, 3]
    for k in range(6):
        V[0, 0, k] = Z[0, 4] - (P[0, k] * e1 + P[1, k] * e2 + P[2, k] * e3)
        V[0, 1, k] = Z[0, 5] + e0 * P[0, k] - (P[4, k] * e3 - P[5, k] * e2)
        V[0, 2, k] = Z[0, 6] + e0 * P[1, k] - (P[5, k] * e1 - P[3, k] * e3)
        V[0, 3, k] = Z[0, 7] + e0 * P[2, k] - (P[3, k] * e2 - P[4, k] * e1)
    for j in range(1, ORDER + 1):
        ee1 = 0.0j
        lo, hi = 1, j - 1
        while lo < hi:
            ee1 += 2.0 * _edot(Z, lo, hi, 0)
            lo += 1
            hi -= 1
        if lo == hi:
            ee1 += _edot(Z, lo, lo, 0)
        ee2 = 0.0j
        lo, hi = 0, j - 1
        while lo < hi:
            ee2 += 2.0 * _edot(Z, lo, hi, 0)
            lo += 1
            hi -= 1
        if lo == hi:
            ee2 += _edot(Z, lo, lo, 0)
        f0, f1, f2, f3 = Z[j - 1, 0], Z[j - 1, 1], Z[j - 1, 2], Z[j - 1, 3]
        for k in range(6):
            w0 = -(DP[0, k] * f1 + DP[1, k] * f2 + DP[2, k] * f3)
            w1 = f0 * DP[0, k] - (DP[4, k] * f3 - DP[5, k] * f2)
            w2 = f0 * DP[1, k] - (DP[5, k] * f1 - DP[3, k] * f3)
            w3 = f0 * DP[2, k] - (DP[3, k] * f2 - DP[4, k] * f1)
            acc[k] = 2.0 * (V[0, 0, k] * w0 + V[0, 1, k] * w1 + V[0, 2, k] * w2 + V[0, 3, k] * w3)
            V[j, 0, k] = w0
            V[j, 1, k] = w1
            V[j, 2, k] = w2
            V[j, 3, k] = w3
        lo, hi = 1, j - 1
        while lo < hi:
            for k in range(6):
                acc[k] += 2.0 * (V[lo, 0, k] * V[hi, 0, k] + V[lo, 1, k] * V[hi, 1, k] + V[lo, 2, k] * V[hi, 2, k]
                                 + V[lo, 3, k] * V[hi, 3, k])  # fmt: skip
            lo += 1
            hi -= 1
        if lo == hi:
            for k in range(6):
                acc[k] += (V[lo, 0, k] * V[lo, 0, k] + V[lo, 1, k] * V[lo, 1, k] + V[lo, 2, k] * V[lo, 2, k]
                           + V[lo, 3, k] * V[lo, 3, k])  # fmt: skip
        for k in range(6):
            rhs[k] = P[6, k] * ee1 + DP[6, k] * ee2 - acc[k]
        a = 0.0j
        for i in range(1, j):
            a += _edot(Z, i, j - i, 4)
        rhs[6] = -a
        rhs[7] = 0.0
        _lu_apply(LU, piv, rhs, Z[j])
        if j == ORDER:  # V[ORDER] is never read
            break
        e0, e1, e2, e3 = Z[j, 0], Z[j, 1], Z[j, 2], Z[j, 3]
        g0, g1, g2, g3 = Z[j, 4], Z[j, 5], Z[j, 6], Z[j, 7]
        for k in range(6):
            V[j, 0, k] += g0 - (P[0, k] * e1 + P[1, k] * e2 + P[2, k] * e3)
            V[j, 1, k] += g1 + e0 * P[0, k] - (P[4, k] * e3 - P[5, k] * e2)
            V[j, 2, k] += g2 + e0 * P[1, k] - (P[5, k] * e1 - P[3, k] * e3)
            V[j, 3, k] += g3 + e0 * P[2, k] - (P[3, k] * e2 - P[4, k] * e1)


@njit(cache=True, no_cfunc_wrapper=True)
def _pade(Z, delta, out) -> None:
    """The predictor: per component ``i``, the ``[ORDER - 1 / 1]`` Pade approximant of the Taylor polynomial
    ``sum_j Z[j, i] delta^j`` at ``delta``, ``sum_{j < ORDER - 1} Z_j delta^j + Z_{ORDER-1} delta^(ORDER-1) / (1 -
    (Z_ORDER / Z_{ORDER-1}) delta)``, into ``out (8,)``. It agrees with the Taylor polynomial to order ``ORDER`` and
    steps past a nearby pole; where ``Z_{ORDER-1, i}`` is 0 it is the Taylor polynomial. No complex division (the
    quotient is ``Z_{ORDER-1} m / (m - conj(Z_{ORDER-1}) Z_ORDER delta)``, ``m = |Z_{ORDER-1}|^2``)."""
    dd = 1.0 + 0.0j
    for _ in range(ORDER - 1):
        dd *= delta
    for i in range(N):
        acc = Z[ORDER - 2, i]
        for j in range(ORDER - 3, -1, -1):
            acc = acc * delta + Z[j, i]
        a, b = Z[ORDER - 1, i], Z[ORDER, i]
        m = a.real * a.real + a.imag * a.imag
        den = m - a.conjugate() * b * delta
        md = den.real * den.real + den.imag * den.imag
        if md > 0.0:
            out[i] = acc + a * dd * (m * den.conjugate() * (1.0 / md))
        else:
            out[i] = acc + (a + b * delta) * dd


@njit(cache=True, no_cfunc_wrapper=True)
def _correct(zp, pc, c, F, J, piv, rhs, dz, zn) -> float:
    """Newton's corrector at fixed parameters, at most three steps, in place on ``zp``. Returns the first
    correction (relative to ``zn``) if the iteration converged while contracting, else ``-1``: converged when a
    correction is below ``1e-13``, or below ``1e-9`` after the first, or when the second contracted quadratically
    so that the next would be below ``CORRECTOR_DONE`` (``d1^3 / d0^2``: a third LU saved). On return ``J, piv``
    hold the LU of the last Jacobian: at most one correction (``1e-6`` relative at the default step target) from
    the solution, close enough for the next Taylor predictor."""
    first, prev = 0.0, 0.0
    for it in range(3):
        _system(zp, pc, c, F, J)
        if not _lu_factor(J, piv):
            return -1.0
        for i in range(N):
            rhs[i] = -F[i]
        _lu_apply(J, piv, rhs, dz)
        for i in range(N):
            zp[i] += dz[i]
        nd = _norm(dz) / zn
        if it == 0:
            first = nd
            if nd > 1e-2:
                return -1.0
        elif nd > 0.3 * prev and nd > 1e-13:
            return -1.0
        if nd < 1e-9 and (it > 0 or nd < 1e-13):
            return first
        if it == 1 and nd * nd * nd < CORRECTOR_DONE * prev * prev:
            return first
        prev = nd
    return -1.0


#: The corrector stops after two steps when the third is predicted (quadratic convergence) below this.
CORRECTOR_DONE = 1e-12


@njit(cache=True, no_cfunc_wrapper=True)
def track_paths(starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps=1000, h_min=1e-9, target=1e-3):
    """Track ``starts (n, 8)``, solutions of ``F(z; par0) = 0``, to ``F(z; par1) = 0`` (``par (6, 7)`` complex).

    Predictor: the ``[ORDER - 1 / 1]`` Pade approximant (:func:`_pade`) of the Taylor series of order :data:`ORDER`
    of ``z(tau)`` at the current point, its coefficients from the corrector's last LU of ``F_z``
    (:func:`_taylor_t`). Corrector: Newton (:func:`_correct`). Step control:
    a step is accepted when the corrector converges while contracting; the next step is scaled by
    ``(target / first correction)^(1 / (ORDER + 1))`` within [0.5, 2]; a rejected step is halved. Writes the
    endpoints ``ends (n, 8)`` (Newton-polished at ``t = 1``), ``status (n,)`` (``TRACK_*``; ``TRACK_DIVERGED`` for a
    path going to infinity, :func:`_endgame`), the accepted and rejected steps ``steps, rejects (n,)``;
    ``gamma`` is the gamma trick's constant.
    """
    dpar = par1 - par0
    pc = np.empty((6, 7), dtype=np.complex128)
    F = np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    piv = np.empty(N, dtype=np.int64)
    Z = np.empty((ORDER + 1, N), dtype=np.complex128)
    V = np.empty((ORDER + 1, 4, 6), dtype=np.complex128)
    work = np.empty((3, N), dtype=np.complex128)
    zp, dz, rhs = work[0], work[1], work[2]
    pt, dpt = np.empty((7, 6), dtype=np.complex128), np.ascontiguousarray(dpar.T)
    acc6 = np.empty(6, dtype=np.complex128)
    for p in range(starts.shape[0]):
        z = Z[0]
        z[:] = starts[p]
        t, st, nacc = 0.0, TRACK_MAX_STEPS, 0
        nrej = 0
        tau_c = 0.0j
        _params(par0, dpar, tau_c, pc)
        zp[:] = z
        ok = _correct(zp, pc, c, F, J, piv, rhs, dz, 1.0 + _norm(z)) >= 0.0
        z[:] = zp
        h, grow = 0.0, 2.0
        fresh = True
        for _ in range(max_steps if ok else 0):
            if fresh:
                pt[:, :] = pc.T
                _taylor_t(Z, V, pt, dpt, J, piv, rhs, acc6)
                if h == 0.0:
                    rad = (target * (1.0 + _norm(z)) / max(_norm(Z[ORDER]), 1e-300)) ** (1.0 / ORDER)
                    h = min(0.1, rad / abs(_tau(0.0, gamma)[1]))
                fresh = False
            t1 = 1.0 if h >= 1.0 - t else t + h
            tau1 = 1.0 + 0.0j if t1 == 1.0 else _tau(t1, gamma)[0]
            _pade(Z, tau1 - tau_c, zp)
            if t1 == 1.0:
                pc[:, :] = par1
            else:
                _params(par0, dpar, tau1, pc)
            zn = 1.0 + _norm(zp)
            n1 = _correct(zp, pc, c, F, J, piv, rhs, dz, zn)
            if n1 >= 0.0:
                if zn > 1e8:
                    st = TRACK_DIVERGED
                    break
                z[:] = zp
                t, tau_c = t1, tau1
                nacc += 1
                fresh = True
                if t >= 1.0:
                    st = TRACK_OK
                    break
                h *= min(grow, max(0.5, 0.8 * (target / max(n1, 1e-300)) ** (1.0 / (ORDER + 1))))
                grow = 2.0
            else:
                nrej += 1
                grow = 1.0
                h *= 0.5
                if h < h_min:
                    st = TRACK_MIN_STEP
                    break
                _params(par0, dpar, tau_c, pc)
        _endgame(z, t, st, par1, c, F, J, dz, status, p)
        ends[p] = z
        steps[p] = nacc
        rejects[p] = nrej


#: An endpoint whose translation ``|g| |e| / |e . e|`` (normalised units) exceeds this is at infinity: on the
#: isotropic ``e . e = 0`` of the Study quadric, where no pose lies (a design with fewer than 40 finite solutions).
#: The paths themselves live in projective space with a random patch: ``e . e -> 0`` is no difficulty for them,
#: so they are not stopped there (a generic path can pass near it).
AT_INFINITY = 1e10


#: A path whose step size underflows at ``t > 0.9`` with a translation above this, where Newton does not converge,
#: is going to infinity too.
TOWARDS_INFINITY = 1e3


@njit(cache=True, no_cfunc_wrapper=True)
def _translation_size(z) -> float:
    """``|g| |e| / |e . e|``: the size of the translation of a Study point (``|t|`` for a real one)."""
    ee = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3]
    ne = math.sqrt(abs(z[0]) ** 2 + abs(z[1]) ** 2 + abs(z[2]) ** 2 + abs(z[3]) ** 2)
    ng = math.sqrt(abs(z[4]) ** 2 + abs(z[5]) ** 2 + abs(z[6]) ** 2 + abs(z[7]) ** 2)
    return ng * ne / max(abs(ee), 1e-300)


@njit(cache=True, no_cfunc_wrapper=True)
def _endgame(z, t, st, par1, c, F, J, dz, status, p) -> None:
    """Newton at the target parameters from a path's last point (at most six steps), and the path's outcome into
    ``status[p]``: a path whose step size underflowed after ``t = 0.9`` (an ill-conditioned endpoint, such as a
    far solution) is accepted if Newton converges there; else it goes to infinity if its translation exceeds
    :data:`TOWARDS_INFINITY`. A wrong acceptance shows as two paths at one point, which the caller re-runs."""
    for _ in range(6):
        if not _newton_step(z, par1, c, F, J, dz):
            break
        if _norm(dz) <= 1e-15 * (1.0 + _norm(z)):
            break
    if st == TRACK_MIN_STEP and t > 0.9:
        _system_f(z, par1, c, F)
        zn = 1.0 + _norm(z)
        if _norm(F) <= 1e-12 * zn * zn:
            st = TRACK_OK
        elif _translation_size(z) > TOWARDS_INFINITY:
            st = TRACK_DIVERGED
    status[p] = st


@njit(cache=True, no_cfunc_wrapper=True)
def _system_f(z, par, c, F) -> None:
    """``F(z; par)`` only (8,)."""
    e0, e1, e2, e3 = z[0], z[1], z[2], z[3]
    ee = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3
    for k in range(6):
        w = _dmul(par, k, e0, e1, e2, e3)
        v0, v1, v2, v3 = z[4] + w[0], z[5] + w[1], z[6] + w[2], z[7] + w[3]
        F[k] = v0 * v0 + v1 * v1 + v2 * v2 + v3 * v3 - par[k, 6] * ee
    F[6] = z[0] * z[4] + z[1] * z[5] + z[2] * z[6] + z[3] * z[7]
    acc = -1.0 + 0.0j
    for j in range(N):
        acc += c[j] * z[j]
    F[7] = acc


@njit(cache=True, no_cfunc_wrapper=True)
def polish(z, par, c, iters, F_out) -> float:
    """Newton on ``F(z; par) = 0`` for ``iters`` steps at most, in place on ``z (8,)``; returns ``|F|`` after."""
    F = np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    dz = np.empty(N, dtype=np.complex128)
    for _ in range(iters):
        if not _newton_step(z, par, c, F, J, dz):
            break
        if _norm(dz) <= 1e-15 * (1.0 + _norm(z)):
            break
    _system(z, par, c, F, J)
    F_out[:] = F
    return _norm(F)


@njit(cache=True, no_cfunc_wrapper=True)
def jacobian(z, par, c, J) -> None:
    """The Jacobian ``F_z`` ``(8, 8)`` at ``z``."""
    F = np.empty(N, dtype=np.complex128)
    _system(z, par, c, F, J)


@njit(cache=True, no_cfunc_wrapper=True)
def residual_norms(ends, status, par, c, out) -> None:
    """``|F(z; par)|`` ``out (n,)`` at the endpoints ``ends (n, 8)`` whose ``status`` is ``TRACK_OK`` (else 0)."""
    F = np.empty(N, dtype=np.complex128)
    for i in range(ends.shape[0]):
        out[i] = 0.0
        if status[i] == TRACK_OK:
            _system_f(ends[i], par, c, F)
            out[i] = _norm(F)


@njit(cache=True, no_cfunc_wrapper=True)
def same_points(key, tol, out) -> None:
    """``out (n, n)`` bool: ``max_j |key[a, j] - key[b, j]| <= tol`` for the points ``key (n, 8)``."""
    n = key.shape[0]
    for a in range(n):
        out[a, a] = True
        for b in range(a + 1, n):
            ok = True
            for j in range(key.shape[1]):
                if abs(key[a, j] - key[b, j]) > tol:
                    ok = False
                    break
            out[a, b] = ok
            out[b, a] = ok


@njit(cache=True, no_cfunc_wrapper=True)
def _cabs(a) -> float:
    """``|a|`` as ``sqrt(re^2 + im^2)`` (the library's ``hypot`` is several times slower; no overflow here)."""
    return math.sqrt(a.real * a.real + a.imag * a.imag)


@njit(cache=True, no_cfunc_wrapper=True)
def reciprocal_conditions(z, par, c, out) -> None:
    """Reciprocal 1-norm condition numbers ``1 / (|F_z|_1 |F_z^-1|_1)`` ``out (n,)`` at the points ``z (n, 8)`` (0
    where ``F_z`` is singular); within a factor 8 of the 2-norm one."""
    F = np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    piv = np.empty(N, dtype=np.int64)
    e = np.empty(N, dtype=np.complex128)
    x = np.empty(N, dtype=np.complex128)
    for i in range(z.shape[0]):
        _system(z[i], par, c, F, J)
        na = 0.0
        for j in range(N):
            s = 0.0
            for k in range(N):
                s += _cabs(J[k, j])
            na = max(na, s)
        out[i] = 0.0
        if na == 0.0 or not _lu_factor(J, piv):
            continue
        ni = 0.0
        for j in range(N):
            for k in range(N):
                e[k] = 1.0 if k == j else 0.0
            _lu_apply(J, piv, e, x)
            s = 0.0
            for k in range(N):
                s += _cabs(x[k])
            ni = max(ni, s)
        out[i] = 1.0 / (na * ni) if ni > 0.0 and math.isfinite(ni) else 0.0
