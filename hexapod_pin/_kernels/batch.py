"""Compiled loops of the lockstep batch simulator (:mod:`hexapod_pin.simulation.batch`) over ``(B, ...)`` arrays.

Each function applies one kernel of the single-case loop (:mod:`hexapod_pin._kernels.plant_step`,
:mod:`hexapod_pin._kernels.tree`) to every active case of a batch, in one compiled call: the same functions on the
same numbers in the same order, so that every case's arithmetic is the single-case run's, bit for bit (a test
holds the batch equal to :func:`hexapod_pin.simulation.closed_loop.simulate` case by case). What the batch saves is the
per-call cost (the dispatcher's argument checks, a few microseconds per call), paid once per batch.

Shapes: ``active (A,)`` int64 indices of the cases still in the batch; ``rk (B, RK_SIZE)``; ``ws (B, W)`` the
cases' tree workspaces; ``table (B, R, 24)`` the cases' base rows on the half-step grid; records ``(B, K, 6)``.
Nothing here checks inputs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .control import pd_command
from .plant_step import RK_STATUS, RK_X, STATUS_OK, rk_begin, rk_end, rk_observe, rk_rates, tree_state_rk
from .projections import servo_moments_from_tree
from .tree import tree_state_poses


@njit(cache=True, no_cfunc_wrapper=True)
def begin_batch(active, rk, servo_moments, pitch) -> None:
    """:func:`~hexapod_pin._kernels.plant_step.rk_begin` per case (``servo_moments (B, 6)`` [N m])."""
    for b in active:
        rk_begin(rk[b], servo_moments[b], pitch)


@njit(cache=True, no_cfunc_wrapper=True)
def rates_batch(active, rk, i, h_next, M_t, h_t, table, row, next_row, cf, ci, ws) -> None:
    """:func:`~hexapod_pin._kernels.plant_step.rk_rates` of stage ``i`` per case: ``M_t (B, nv, nv)``, ``h_t (B, nv)``
    the tree terms, the stage's base at ``table[b, row]`` and the next stage's at ``table[b, next_row]``."""
    for b in active:
        rk_rates(rk[b], i, h_next, M_t[b], h_t[b], table[b, row], table[b, next_row], cf, ci, ws[b])


@njit(cache=True, no_cfunc_wrapper=True)
def gather_batch(active, ws, nq, nv, q, v, a) -> None:
    """Each active case's tree state ``q, v, a`` from its workspace into the rows of ``q (B, nq)``, ``v, a (B, nv)``
    (the columns of the Fortran-ordered arrays Pinocchio's ``rneaInParallel`` takes)."""
    for b in active:
        for i in range(nq):
            q[b, i] = ws[b, i]
        for i in range(nv):
            v[b, i] = ws[b, nq + i]
            a[b, i] = ws[b, nq + nv + i]


@njit(cache=True, no_cfunc_wrapper=True)
def end_batch(active, rk, dt, rk4, table, row, cf, ci, ws, limits, work) -> int:
    """:func:`~hexapod_pin._kernels.plant_step.rk_end` per case, the end base at ``table[b, row]``; its work [J] into
    ``work (B,)``. Returns how many active cases ended the step with a status other than ``STATUS_OK``."""
    bad = 0
    for b in active:
        work[b] = rk_end(rk[b], dt, rk4, table[b, row], cf, ci, ws[b], limits)
        if rk[b, RK_STATUS] != STATUS_OK:
            bad += 1
    return bad


@njit(cache=True, no_cfunc_wrapper=True)
def start_batch(active, rk, table, row, cf, ci, ws) -> None:
    """The tree state of each case's ``rk`` state ``x, V`` at its base ``table[b, row]`` (a run's first step)."""
    for b in active:
        tree_state_rk(rk[b], np.int64(RK_X), table[b, row], cf, ci, ws[b])  # int64: one specialisation


@njit(cache=True, no_cfunc_wrapper=True)
def observe_batch(active, rk, ws, cf, ci, k, pose, twist, legs, closure, cb) -> None:
    """:func:`~hexapod_pin._kernels.plant_step.rk_observe` per case into row ``k`` of its records; ``cos(beta)`` into
    ``cb (B,)``."""
    R = np.empty((3, 3))
    for b in active:
        cb[b] = rk_observe(rk[b], ws[b], cf, ci, R, k, pose[b], twist[b], legs[b], closure[b])


@njit(cache=True, no_cfunc_wrapper=True)
def command_batch(active, k, ref_pose, ref_twist, ref_acc, pose, twist, base_pose, base_twist, base_acc, K_P, K_D,
                  full, cf, ci, ws, cmd) -> None:  # fmt: skip
    """The first half of :class:`~hexapod_pin.control.controllers.StabilizationTracking`'s update per case at sample
    ``k``: the PD command ``cmd (B, 6)`` (eq. 5, the cases' gains ``K_P``, ``K_D`` ``(B, 6)``) and the internal model's
    tree state at it in ``ws (B, W)`` (the full model's at the measured twists, the reduced one's at rest)."""
    z = np.zeros(6)
    for b in active:
        pd_command(ref_pose[b, k], ref_twist[b, k], ref_acc[b, k], pose[b, k], twist[b, k], K_P[b], K_D[b], cmd[b])
        if full:
            tree_state_poses(pose[b, k], twist[b, k], cmd[b], base_pose[b, k], base_twist[b, k], base_acc[b, k], cf,
                             ci, ws[b])  # fmt: skip
        else:
            tree_state_poses(pose[b, k], z, cmd[b], base_pose[b, k], z, base_acc[b, k], cf, ci, ws[b])


@njit(cache=True, no_cfunc_wrapper=True)
def moments_batch(active, k, ws, ci, tau, body, twist, platform_only, pitch, out) -> int:
    """The second half: the servo moments ``out (B, 6)`` [N m] from ``tau (B, nv)`` (the internal model's
    ``rnea``); returns how many active cases got a non-finite moment."""
    bad = 0
    for b in active:
        servo_moments_from_tree(ws[b], ci, tau[b], body, twist[b, k], platform_only, pitch, out[b])
        for i in range(6):
            if not np.isfinite(out[b, i]):
                bad += 1
                break
    return bad


__all__ = ["begin_batch", "command_batch", "end_batch", "gather_batch", "moments_batch", "observe_batch", "rates_batch",
           "start_batch"]  # fmt: skip
