"""The reduced plant's compiled step (:mod:`hexapod_pin.simulation.reduced_dynamics`): the forward dynamics
``M A = J_p^T F - S_P^T h`` (a 6 x 6 Cholesky solve), the platform coordinates' rates, and the RK4 and
semi-implicit Euler steps on one packed buffer ``rk`` (its layout: ``RK_*`` below). Nothing here checks inputs."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import (
    BASE_A,
    BASE_V,
    CI_NQ,
    CI_NV,
    base_state,
    geometry,
    indices,
)
from .linalg6 import solve_spd6
from .projections import mass_times, platform_transpose_times
from .rotations import cardan_from_rotation, quaternion_to_rotation
from .tree import (
    LEG_B,
    LEG_B_DOT,
    _views,
    closure_error,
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


@njit(cache=True, no_cfunc_wrapper=True)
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
    solve_spd6(M, rhs, A)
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


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
def rk4_stage(x, V, kx, kv, h, xs, Vs) -> None:
    """An RK4 stage state: ``xs = x + h kx`` (quaternion renormalised), ``Vs = V + h kv``."""
    for i in range(7):
        xs[i] = x[i] + h * kx[i]
    n = math.sqrt(xs[3] ** 2 + xs[4] ** 2 + xs[5] ** 2 + xs[6] ** 2)
    for i in range(3, 7):
        xs[i] /= n
    for i in range(6):
        Vs[i] = V[i] + h * kv[i]


@njit(cache=True, no_cfunc_wrapper=True)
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


@njit(cache=True, no_cfunc_wrapper=True)
def tree_state_rk(rk, at, base, cf, ci, ws) -> None:
    """:func:`tree_state` at an RK4 state of ``rk`` (``at = RK_X`` or ``RK_XS``; its twist follows it), with zero
    platform acceleration (``a`` is the drift plus ``S_B A_B``) and the base from ``base (24,)``."""
    _, _, _, _, _, _, _, _, o_r, _, _ = workspace_offsets(ci[CI_NQ], ci[CI_NV])
    R = ws[o_r : o_r + 9].reshape((3, 3))
    quaternion_to_rotation(rk, at + 3, R)
    R_B, t_B, V_B, A_B = base_state(base)
    tree_state_packed(R, rk[at:at + 3], rk[at + 7:at + 13], np.zeros(6), R_B, t_B, V_B, A_B, cf, ci, ws)  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def rk_rates(rk, i, h_next, M_t, h_t, base, next_base, cf, ci, ws) -> None:
    """Stage ``i``'s rates from the tree terms at ``rk``'s stage state: ``kv[i] = A``, ``kx[i]`` the platform
    coordinates' rate; the stage's power of servos and base into ``rk[RK_POWER]`` and its RK4 weight (1, 2, 2, 1)
    times it added to ``rk[RK_POWER + 1]`` (reset at stage 0); then, if ``h_next >= 0``, the next stage state
    ``xs, Vs = x + h_next kx[i], V + h_next kv[i]`` and its tree state at ``next_base`` (into ``ws``)."""
    _, _, _, S_P, S_B, J_p, J_B, legs = _views(ws, ci[CI_NQ], ci[CI_NV])
    kx = rk[RK_KX + 7 * i : RK_KX + 7 * i + 7]
    kv = rk[RK_KV + 6 * i : RK_KV + 6 * i + 6]
    xs, Vs = rk[RK_XS:RK_VS], rk[RK_VS:RK_KX]
    power = np.empty(2)
    reduced_acceleration(S_P, S_B, M_t, h_t, J_p, J_B, legs, rk[RK_F:RK_STATUS], base[BASE_V:BASE_A], ci, kv, power)
    rk[RK_POWER] = power[0] + power[1]
    if i == 0:
        rk[RK_POWER + 1] = 0.0
    rk[RK_POWER + 1] += (2.0 if i == 1 or i == 2 else 1.0) * rk[RK_POWER]
    platform_rate(xs, Vs, kx)
    if h_next >= 0.0:
        rk4_stage(rk[RK_X:RK_V], rk[RK_V:RK_XS], kx, kv, h_next, xs, Vs)
        tree_state_rk(rk, np.int64(RK_XS), next_base, cf, ci, ws)  # int64, not a literal: one specialisation


@njit(cache=True, no_cfunc_wrapper=True)
def rk_begin(rk, servo_moments, pitch) -> None:
    """Start a step from ``rk``'s state ``x, V``: the servo forces ``F = servo_moments / pitch`` and the first
    stage state ``xs, Vs = x, V`` (whose tree state the caller has put in the workspace)."""
    for i in range(6):
        rk[RK_F + i] = servo_moments[i] / pitch
    for i in range(13):
        rk[RK_XS + i] = rk[RK_X + i]


@njit(cache=True, no_cfunc_wrapper=True)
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
    for i in range(ci[CI_NQ] + ci[CI_NV]):  # q and v lead the workspace
        acc += ws[i]
    if not math.isfinite(acc):
        rk[RK_STATUS] = STATUS_NON_FINITE
    else:
        legs = _views(ws, ci[CI_NQ], ci[CI_NV])[7]
        ok = within_limits(legs, limits[0], limits[1], limits[2], limits[3])
        rk[RK_STATUS] = STATUS_OK if ok else STATUS_LIMIT
    return work


@njit(cache=True, no_cfunc_wrapper=True)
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
    nq, nv = ci[CI_NQ], ci[CI_NV]
    legs = _views(ws, nq, nv)[7]
    for i in range(6):
        b[k, i] = legs[i, LEG_B]
    o, u, R_BU, _, b_min, scale = geometry(cf)
    helical, leg_q, _, pq, _, bq, _ = indices(ci)
    closure[k] = closure_error(ws[0:nq], o, u, R_BU, b_min, scale, helical, leg_q, pq, bq)
    return cb


@njit(cache=True, no_cfunc_wrapper=True)
def rk_finish(rk, dt) -> None:
    """``x, V`` of ``rk`` advanced by the RK4 combination of its four stages."""
    x1, V1 = np.empty(7), np.empty(6)
    rk4_combine(rk[RK_X:RK_V], rk[RK_V:RK_XS], rk[RK_KX:RK_KV].reshape((4, 7)), rk[RK_KV:RK_POWER].reshape((4, 6)),
                dt, x1, V1)  # fmt: skip
    for i in range(7):  # element loops: an array assignment compiles numba's shape-error formatting
        rk[RK_X + i] = x1[i]
    for i in range(6):
        rk[RK_V + i] = V1[i]


@njit(cache=True, no_cfunc_wrapper=True)
def rk_euler(rk, dt) -> None:
    """Semi-implicit Euler from ``rk``'s stage 0: ``V += dt A``, then the pose with the new twist."""
    V = rk[RK_V:RK_XS]
    for i in range(6):
        V[i] += dt * rk[RK_KV + i]
    x1 = np.empty(7)
    advance_pose(rk[RK_X:RK_V], V, dt, x1)
    for i in range(7):  # an element loop: an array assignment compiles numba's shape-error formatting
        rk[RK_X + i] = x1[i]


@njit(cache=True, no_cfunc_wrapper=True)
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
