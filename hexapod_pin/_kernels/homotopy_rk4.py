"""The cross-check's independent tracker: RK4 on ``dz/dt = -F_z^{-1} F_t`` for the system of
:mod:`hexapod_pin._kernels.homotopy` (same formulation, another predictor, corrector and step control)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .homotopy import (
    TRACK_DIVERGED,
    TRACK_MAX_STEPS,
    TRACK_MIN_STEP,
    TRACK_OK,
    N,
    _endgame,
    _lu_solve,
    _newton_step,
    _norm,
    _params,
    _system,
    _tau,
)


@njit(cache=True, no_cfunc_wrapper=True)
def _system_t(z, par, dpar, dtau, Ft) -> None:
    """``dF/dt = dF/dp . dpar * dtau/dt`` ``(8,)`` at ``z`` for parameters ``par (6, 7)``."""
    e0, e1, e2, e3 = z[0], z[1], z[2], z[3]
    ee = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3
    for k in range(6):
        d0, d1, d2 = par[k, 0], par[k, 1], par[k, 2]
        s0, s1, s2 = par[k, 3], par[k, 4], par[k, 5]
        v0 = z[4] - (d0 * e1 + d1 * e2 + d2 * e3)
        v1 = z[5] + e0 * d0 - (s1 * e3 - s2 * e2)
        v2 = z[6] + e0 * d1 - (s2 * e1 - s0 * e3)
        v3 = z[7] + e0 * d2 - (s0 * e2 - s1 * e1)
        d0, d1, d2 = dpar[k, 0], dpar[k, 1], dpar[k, 2]
        s0, s1, s2 = dpar[k, 3], dpar[k, 4], dpar[k, 5]
        w0 = -(d0 * e1 + d1 * e2 + d2 * e3)
        w1 = e0 * d0 - (s1 * e3 - s2 * e2)
        w2 = e0 * d1 - (s2 * e1 - s0 * e3)
        w3 = e0 * d2 - (s0 * e2 - s1 * e1)
        Ft[k] = (2.0 * (v0 * w0 + v1 * w1 + v2 * w2 + v3 * w3) - dpar[k, 6] * ee) * dtau
    Ft[6] = 0.0
    Ft[7] = 0.0


@njit(cache=True, no_cfunc_wrapper=True)
def _velocity(z, t, par0, dpar, gamma, c, par, F, J, Ft, out) -> bool:
    """``dz/dt = -F_z^{-1} F_t`` at ``(z, t)`` into ``out``."""
    tau, dtau = _tau(t, gamma)
    _params(par0, dpar, tau, par)
    _system(z, par, c, F, J)
    _system_t(z, par, dpar, dtau, Ft)
    for i in range(N):
        Ft[i] = -Ft[i]
    return _lu_solve(J, Ft, out)


@njit(cache=True, no_cfunc_wrapper=True)
def track_paths_rk4(
    starts, par0, par1, c, gamma, ends, status, steps, rejects, max_steps=2000, h_min=1e-10, tol_pred=1e-3
):
    """The independent tracker of the cross-check: RK4 predictor on ``dz/dt``, three Newton corrector steps.

    Track ``starts (n, 8)``, solutions of ``F(z; par0) = 0``, to ``F(z; par1) = 0`` (``par (6, 7)`` complex).

    Writes the endpoints ``ends (n, 8)`` (polished at ``t = 1``), ``status (n,)`` (``TRACK_*``) and the number
    of accepted steps ``steps (n,)``. ``gamma`` is the gamma trick's complex constant (1 for a straight line).
    """
    dpar = par1 - par0
    par = np.empty((6, 7), dtype=np.complex128)
    F, Ft = np.empty(N, dtype=np.complex128), np.empty(N, dtype=np.complex128)
    J = np.empty((N, N), dtype=np.complex128)
    work = np.empty((8, N), dtype=np.complex128)
    k1, k2, k3, k4, z, zp, zt, dz = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[7]
    for p in range(starts.shape[0]):
        z[:] = starts[p]
        t, h = 0.0, 0.05
        st, nacc = TRACK_MAX_STEPS, 0
        rejects[p] = 0
        for _ in range(max_steps):
            if t >= 1.0:
                st = TRACK_OK
                break
            h = min(h, 1.0 - t)
            ok = _velocity(z, t, par0, dpar, gamma, c, par, F, J, Ft, k1)
            if ok:
                for i in range(N):
                    zt[i] = z[i] + 0.5 * h * k1[i]
                ok = _velocity(zt, t + 0.5 * h, par0, dpar, gamma, c, par, F, J, Ft, k2)
            if ok:
                for i in range(N):
                    zt[i] = z[i] + 0.5 * h * k2[i]
                ok = _velocity(zt, t + 0.5 * h, par0, dpar, gamma, c, par, F, J, Ft, k3)
            if ok:
                for i in range(N):
                    zt[i] = z[i] + h * k3[i]
                ok = _velocity(zt, t + h, par0, dpar, gamma, c, par, F, J, Ft, k4)
            accepted = False
            err = 1.0
            if ok:
                for i in range(N):
                    zp[i] = z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                t1 = t + h
                tau, _ = _tau(t1, gamma)
                _params(par0, dpar, tau, par)
                scale = 1.0 + _norm(zp)
                prev = 0.0
                for it in range(3):
                    if not _newton_step(zp, par, c, F, J, dz):
                        break
                    nd = _norm(dz) / scale
                    if it == 0:
                        err = nd
                        if nd > 1e-2:
                            break
                    elif nd > 0.25 * prev:
                        break
                    if nd < 1e-9:
                        accepted = True
                        break
                    prev = nd
            if accepted:
                if _norm(zp) > 1e8:
                    st = TRACK_DIVERGED
                    break
                z[:] = zp
                t = t + h
                nacc += 1
                fac = 0.9 * (tol_pred / max(err, 1e-300)) ** 0.2
                h *= min(2.0, max(0.5, fac))
            else:
                rejects[p] += 1
                h *= 0.5
                if h < h_min:
                    st = TRACK_MIN_STEP
                    break
        if t >= 1.0:
            st = TRACK_OK
        _endgame(z, t, st, par1, c, F, J, dz, status, p)
        ends[p] = z
        steps[p] = nacc
