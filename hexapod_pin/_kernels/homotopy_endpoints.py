"""Compiled endpoint bookkeeping of the parameter homotopy (``docs/assembly_modes.md``, "Endpoints"): the checks of
one round of paths and the real solutions' polish, each one compiled call instead of many small array operations.

The rules are those of :mod:`hexapod_pin.kinematics.study_solver`, which calls these: an endpoint must solve the target
system; failed paths and every good path of a group that ended at one point are re-run; an endpoint is finite when
its translation is below :data:`homotopy_kernel.AT_INFINITY`; a solution is real when its projective
representative with largest entry 1 has imaginary parts below the real tolerance, and it is then polished by
Newton in real arithmetic on a real patch through it and mapped to ``(R, t)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .homotopy import (
    AT_INFINITY,
    TRACK_DIVERGED,
    TRACK_MAX_STEPS,
    TRACK_MIN_STEP,
    TRACK_OK,
    N,
    _norm,
    _system_f,
    polish,
)


@njit(cache=True, no_cfunc_wrapper=True)
def projective_key(z, out) -> None:
    """``z (n, 8)`` scaled by its first largest-modulus component, into ``out (n, 8)``: a canonical representative
    of each projective point (as ``study_solver._projective_key``)."""
    for i in range(z.shape[0]):
        k, best = 0, -1.0
        for j in range(N):
            m = z[i, j].real * z[i, j].real + z[i, j].imag * z[i, j].imag  # |z|^2: no hypot
            if m > best:
                k, best = j, m
        d = z[i, k]
        for j in range(N):
            out[i, j] = z[i, j] / d


@njit(cache=True, no_cfunc_wrapper=True)
def _same(key, a, b, tol) -> bool:
    """``max_j |key[a, j] - key[b, j]| <= tol`` (compared squared: no hypot)."""
    tt = tol * tol
    for j in range(N):
        d = key[a, j] - key[b, j]
        if d.real * d.real + d.imag * d.imag > tt:
            return False
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def check_round(ends, status, par, c, tol, redo, fin) -> tuple:
    """The checks of one round of tracked paths ``ends (n, 8)``, ``status (n,)`` (``TRACK_*``, updated in place):
    an endpoint marked ``TRACK_OK`` that does not solve the target system (``|F| > 1e-8 (1 + |z|)^2``) failed
    (``TRACK_MIN_STEP``); ``redo (n,)``: the failed paths (``TRACK_MIN_STEP``, ``TRACK_MAX_STEPS``) and every good
    path of a group that ended at one point (projectively within ``tol``); ``fin (n,)``: the good paths not to redo
    whose endpoint is finite. Returns the counts of paths to redo, gone to infinity (``TRACK_DIVERGED``) and good
    but not finite."""
    n = ends.shape[0]
    F = np.empty(N, dtype=np.complex128)
    key = np.empty((n, N), dtype=np.complex128)
    for i in range(n):
        if status[i] == TRACK_OK:
            _system_f(ends[i], par, c, F)
            zn = 1.0 + _norm(ends[i])
            if not _norm(F) <= 1e-8 * zn * zn:
                status[i] = TRACK_MIN_STEP
    projective_key(ends, key)
    n_redo = n_div = n_inf = 0
    for i in range(n):
        redo[i] = status[i] == TRACK_MIN_STEP or status[i] == TRACK_MAX_STEPS
        if status[i] == TRACK_OK and not redo[i]:
            for j in range(n):
                if j != i and status[j] == TRACK_OK and _same(key, i, j, tol):
                    redo[i] = True
                    break
        n_redo += redo[i]
        n_div += status[i] == TRACK_DIVERGED
        fin[i] = False
        if status[i] == TRACK_OK and not redo[i]:
            fin[i] = _finite(ends[i])
            n_inf += not fin[i]
    return n_redo, n_div, n_inf


@njit(cache=True, no_cfunc_wrapper=True)
def _finite(z) -> bool:
    """A finite pose: every entry finite and ``|e| |g| < AT_INFINITY |e . e|``."""
    for j in range(N):
        if not (math.isfinite(z[j].real) and math.isfinite(z[j].imag)):
            return False
    ee = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3]
    ne = math.sqrt(sum_sq(z, 0))
    ng = math.sqrt(sum_sq(z, 4))
    return ne * ng < AT_INFINITY * abs(ee)


@njit(cache=True, no_cfunc_wrapper=True)
def sum_sq(z, off) -> float:
    s = 0.0
    for j in range(off, off + 4):
        s += z[j].real * z[j].real + z[j].imag * z[j].imag
    return s


@njit(cache=True, no_cfunc_wrapper=True)
def real_solutions(zs, par, real_tol, real, R, t) -> int:
    """The real ones of the distinct solutions ``zs (M, 8)``: ``real (M,)`` bool; the first ``K`` rows of ``R (M, 3,
    3)`` and ``t (M, 3)`` (normalised units) get their rotations and translations after Newton in real arithmetic
    (at most four steps, on a real patch through each point). Returns ``K``."""
    K = 0
    key = np.empty((zs.shape[0], N), dtype=np.complex128)
    projective_key(zs, key)
    F = np.empty(N, dtype=np.complex128)
    zc = np.empty(N, dtype=np.complex128)
    cr = np.empty(N, dtype=np.complex128)
    for i in range(zs.shape[0]):
        worst = 0.0
        for j in range(N):
            worst = max(worst, abs(key[i, j].imag))
        real[i] = worst <= real_tol
        if not real[i]:
            continue
        ne = math.sqrt(key[i, 0].real ** 2 + key[i, 1].real ** 2 + key[i, 2].real ** 2 + key[i, 3].real ** 2)
        zz = 0.0
        for j in range(N):
            zc[j] = key[i, j].real / ne
            zz += zc[j].real * zc[j].real
        for j in range(N):
            cr[j] = zc[j] / zz
        polish(zc, par, cr, 4, F)
        _pose(zc, R[K], t[K])
        K += 1
    return K


@njit(cache=True, no_cfunc_wrapper=True)
def _pose(z, R, t) -> None:
    """Rotation ``R (3, 3)`` and translation ``t (3,)`` of real Study coordinates ``z (8,)`` (the real parts), as
    ``study_solver.pose_from_study``: ``R = ((w^2 - v.v) I + 2 v v^T + 2 w [v]x) / (e.e)``,
    ``t = vec(g e*) / (e.e)``."""
    w, v0, v1, v2 = z[0].real, z[1].real, z[2].real, z[3].real
    g0, g1, g2, g3 = z[4].real, z[5].real, z[6].real, z[7].real
    n = w * w + v0 * v0 + v1 * v1 + v2 * v2
    d = w * w - (v0 * v0 + v1 * v1 + v2 * v2)
    R[0, 0] = (d + 2.0 * v0 * v0) / n
    R[1, 1] = (d + 2.0 * v1 * v1) / n
    R[2, 2] = (d + 2.0 * v2 * v2) / n
    R[0, 1] = (2.0 * v0 * v1 - 2.0 * w * v2) / n
    R[1, 0] = (2.0 * v1 * v0 + 2.0 * w * v2) / n
    R[0, 2] = (2.0 * v0 * v2 + 2.0 * w * v1) / n
    R[2, 0] = (2.0 * v2 * v0 - 2.0 * w * v1) / n
    R[1, 2] = (2.0 * v1 * v2 - 2.0 * w * v0) / n
    R[2, 1] = (2.0 * v2 * v1 + 2.0 * w * v0) / n
    # g e* with e* = (w, -v): vector part -g0 v + w g_v - g_v x v
    t[0] = (-g0 * v0 + w * g1 - (g2 * v2 - g3 * v1)) / n
    t[1] = (-g0 * v1 + w * g2 - (g3 * v0 - g1 * v2)) / n
    t[2] = (-g0 * v2 + w * g3 - (g1 * v1 - g2 * v0)) / n
