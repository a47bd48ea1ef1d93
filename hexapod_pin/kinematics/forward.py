"""Direct kinematics by Newton iteration (paper eq. 4), done on SE(3) and vectorised over batches.

Eq. (4) as printed adds ``J_p^{-1} (b - H(q))`` to the pose ``q``, but ``J_p`` maps the twist
``[t_dot; omega]`` (angular velocity in {I}), not the Cardan angle rates. Here each Newton step solves
``J_p [dt; dtheta] = b - H(x)`` and updates ``t += dt`` and ``T_IM = exp(dtheta^) T_IM``: a rotation update
on SO(3) in {I}, which converges quadratically and is free of the Cardan singularity. The Cardan angles are
read off only at the end.

Assembly mode. The sign of ``det J_p`` separates the assembly modes on either side of a parallel
singularity. The iteration refuses (``AssemblyModeError``) a solution reached across a singularity (an iterate
whose sign differs from the guess's) and, when ``check_workspace`` is on, a converged pose outside the design's
workspace (a far guess can reach another solution without crossing ``det J_p = 0``). Pass
``allow_mode_change=True`` to accept any solution of the leg lengths. An iteration that crosses ``det J_p = 0`` and
then finds no solution (leg lengths no pose has) raises ``ConvergenceError``: there is no other mode to allow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from .._checks import as_array_quick, as_count, as_positive, broadcast_batch, require_design
from .._kernels.layout import DC_BASE_ANCHORS, DC_INV_L, DC_PLATFORM_ANCHORS
from .._kernels.linalg6 import condition_number6, lu_factor6, lu_solve6
from .._kernels.rotations import cardan_from_rotation, rotate, rotation_from_cardan
from ..design.hexapod import HexapodDesign
from ..errors import AssemblyModeError, ConvergenceError, InputError, SingularityError, WorkspaceError
from ..rotations import CARDAN_SINGULAR_COS, cardan_angles, rotation_matrix
from .assembly_modes import nearest_other_mode
from .inverse import design_constants, legs_kernel
from .singularity import PARALLEL_SINGULAR_COND
from .workspace import check_leg_lengths_checked, require_in_workspace_checked

#: Default residual tolerance on the leg lengths [m]; about 1e4 ulp of a 1 m leg, far below any sensor.
FK_TOLERANCE = 1e-12
#: Default iteration cap; Newton needs <= 8 from the home pose and <= 3 from a warm start.
FK_MAX_ITERATIONS = 30
#: Largest accepted ``max_iter``: Newton converges in a handful of steps or not at all.
FK_MAX_ITERATIONS_LIMIT = 10_000
#: Largest rotation [rad] and translation [m] of one Newton step (damping for far guesses only).
MAX_ROTATION_STEP = 0.3
MAX_TRANSLATION_STEP = 0.2


@dataclass(frozen=True)
class ForwardKinematicsResult:
    """Result of :func:`forward_kinematics` for a batch ``(...)``.

    Attributes:
        pose: platform poses in {I}, ``(..., 6)`` [m, rad]; ``alpha`` and ``gamma`` unwrapped to the guess.
        iterations: Newton steps taken per sample, ``(...)`` int.
        residual: ``max_i |b_i - H_i(pose)|``, ``(...)`` [m].
        det_J: determinant of the scaled ``J_p`` at the solution, ``(...)``.
        other_mode_distance: with ``report_modes=True``, per pose the SE(3) distance (``sqrt(|dt|^2 + (L theta)^2)``,
            :func:`~hexapod_pin.kinematics.assembly_modes.se3_distance`) to the nearest *other* real assembly mode for
            the same leg lengths, ``(...)`` [m], ``inf`` where there is none; else ``None``.
        other_mode_pose: with ``report_modes=True``, that mode's pose in {I}, ``(..., 6)`` [m, rad]; NaN where there
            is none (``other_mode_distance`` is ``inf`` there); else ``None``.
    """

    pose: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    det_J: np.ndarray
    other_mode_distance: np.ndarray | None = None
    other_mode_pose: np.ndarray | None = None


def forward_kinematics(
    design: HexapodDesign,
    b: object,
    guess: object,
    base_pose: object | None = None,
    *,
    tol: float = FK_TOLERANCE,
    max_iter: int = FK_MAX_ITERATIONS,
    allow_mode_change: bool = False,
    check_workspace: bool = True,
    report_modes: bool = False,
) -> ForwardKinematicsResult:
    """Platform poses from leg lengths by Newton iteration on SE(3).

    Args:
        design: the hexapod.
        b: leg lengths ``(..., 6)`` [m].
        guess: initial platform poses in {I}, ``(..., 6)`` [m, rad] (broadcast against ``b``); the previous
            sample of a trajectory is a good one.
        base_pose: pose of the base {B} in {I}, ``(..., 6)``, or ``None`` for a base at rest.
        tol: residual tolerance on the leg lengths [m], finite and > 0; max_iter: iteration cap, an integer in
            ``[0, FK_MAX_ITERATIONS_LIMIT]``.
        allow_mode_change: accept solutions in another assembly mode than the guess's.
        check_workspace: require ``b`` within the stroke and the solution inside the workspace.
        report_modes: also find every real assembly mode of each pose's leg lengths
            (:func:`~hexapod_pin.kinematics.assembly_modes.assembly_modes`, one call per pose of the batch, milliseconds
            each)
            and report the nearest other one: ``other_mode_distance`` and ``other_mode_pose``. Off: no cost.
    Raises:
        InputError: non-finite values, wrong shapes or types, batch shapes that do not broadcast, a bad ``tol``,
            ``max_iter`` or ``report_modes`` (not a bool).
        WorkspaceError: ``b`` outside the stroke (with ``check_workspace``).
        SingularityError: a singular ``J_p`` at the guess or an iterate.
        AssemblyModeError: the iteration would change the assembly mode or leave the workspace; with
            ``report_modes``, a returned pose that is none of the real modes to 1e-6 m (a ``tol`` too loose).
        ConvergenceError: the tolerance was not reached within ``max_iter`` (no solution for ``b``, or a poor guess).
    """
    require_design(design)
    b = as_array_quick(b, "b", _S6)
    g = as_array_quick(guess, "guess", _S6)
    tol = as_positive(tol, "tol")
    max_iter = as_count(max_iter, "max_iter", 0, FK_MAX_ITERATIONS_LIMIT)
    if not isinstance(report_modes, (bool, np.bool_)):
        raise InputError(f"report_modes: expected True or False, got {report_modes!r}")
    if base_pose is None:
        batch = b.shape[:-1] if b.shape == g.shape else broadcast_batch(("b", "guess"), (b, g))
    else:
        z = as_array_quick(base_pose, "base_pose", _S6)
        batch = broadcast_batch(("b", "guess", "base_pose"), (b, g, z))
    if check_workspace:
        check_leg_lengths_checked(design, b)
    shape = batch + (6,)
    n = math.prod(batch)
    bf = _flat(b, shape, n)
    gf = _flat(g, shape, n)
    if base_pose is None:
        u = _base_anchors(design)
        zf = None
    else:
        zf = _flat(z, shape, n)
        R_IB = rotation_matrix(zf[:, 3:])
        u = np.ascontiguousarray(zf[:, None, :3] + np.einsum("njk,ik->nij", R_IB, design.base_anchors), dtype=float)
    R, pose, cb = np.empty((n, 3, 3)), np.empty((n, 6)), np.empty(n)
    iters, res, det = np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n)
    status, at, cond = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n)
    outcome = _newton(
        bf, gf, u, design_constants(design), float(tol), int(max_iter), bool(allow_mode_change), PARALLEL_SINGULAR_COND,
        MAX_TRANSLATION_STEP, MAX_ROTATION_STEP, CARDAN_SINGULAR_COS, R, pose, cb, iters, res, det, status, at, cond,
    )  # fmt: skip
    if outcome & _ANY_FAILURE:
        _raise_failures(status, at, cond, det, iters, res, tol, batch)
    if outcome & _ANY_CARDAN:
        cardan_angles(R[cb < CARDAN_SINGULAR_COS])  # raises the SingularityError with its message
    out = _new(
        ForwardKinematicsResult,
        pose=pose.reshape(shape),
        iterations=iters.reshape(batch),
        residual=res.reshape(batch),
        det_J=det.reshape(batch),
        other_mode_distance=None,
        other_mode_pose=None,
    )
    if check_workspace and not allow_mode_change:
        try:
            require_in_workspace_checked(design, out.pose, None if zf is None else zf.reshape(shape))
        except WorkspaceError as err:
            raise AssemblyModeError(
                f"forward kinematics converged to a pose outside the workspace ({err}): another assembly "
                "mode, or leg lengths the design cannot reach; pass allow_mode_change=True to accept it"
            ) from err
    if report_modes:
        dist, other = _other_modes(design, bf, pose, None if base_pose is None else zf, batch)
        out = replace(out, other_mode_distance=dist.reshape(batch), other_mode_pose=other.reshape(shape))
    return out


_S6 = (6,)
_F64 = np.dtype(np.float64)


def _flat(x: np.ndarray, shape: tuple[int, ...], n: int) -> np.ndarray:
    """``x`` broadcast to ``shape`` as a contiguous ``float64`` array ``(n, 6)`` (``x`` itself when it is one)."""
    if x.shape != shape:
        x = np.broadcast_to(x, shape)
    x = x.reshape(n, 6)
    return x if x.flags.c_contiguous and x.dtype == _F64 else np.ascontiguousarray(x, dtype=float)


def _base_anchors(design: HexapodDesign) -> np.ndarray:
    """The U-joint centres of a base at rest at {I}, ``(1, 6, 3)`` (the kernel's ``u`` for every sample)."""
    return design_constants(design)[18:36].reshape(1, 6, 3)


def _new(cls: type, **fields: object) -> object:
    """An instance of the frozen dataclass ``cls`` with these fields (every one), without the generated
    ``__init__``'s one ``object.__setattr__`` per field."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _other_modes(
    design: HexapodDesign, b: np.ndarray, pose: np.ndarray, base: np.ndarray | None, batch: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Distance ``(n,)`` [m] and pose ``(n, 6)`` of the nearest other real mode of each solution ``pose (n, 6)``
    for the leg lengths ``b (n, 6)`` (``inf`` and NaN where there is none)."""
    n = len(b)
    dist, other = np.full(n, np.inf), np.full((n, 6), np.nan)
    for k in range(n):
        try:
            d, p = nearest_other_mode(design, b[k], pose[k], None if base is None else base[k])
        except AssemblyModeError as err:
            raise AssemblyModeError(f"report_modes{_at(k, batch)}: the forward kinematics' {err}; tighten tol") from err
        if p is not None:
            dist[k], other[k] = d, p
    return dist, other


def _at(i: int, batch: tuple[int, ...]) -> str:
    return f" at batch index {tuple(int(j) for j in np.unravel_index(i, batch))}" if batch else ""


#: Per-sample outcomes of :func:`_newton`.
_CONVERGED, _SINGULAR, _MODE_CHANGE, _NOT_CONVERGED, _ZERO_LENGTH = 0, 1, 2, 3, 4
#: Bits of :func:`_newton`'s return value: a sample did not converge; a solution at the Cardan singularity.
_ANY_FAILURE, _ANY_CARDAN = 1, 2


def _raise_failures(status, at, cond, det, iters, res, tol, batch) -> None:
    """The error of the first failure in iteration order (as a batch iterating in lockstep meets it): a mode
    change before a singular ``J_p`` within one iteration, then the lowest batch index; a sample that did not
    converge only when nothing else failed (the one with the largest residual)."""
    zero = np.flatnonzero(status == _ZERO_LENGTH)
    if zero.size:
        i = int(zero[np.argmin(at[zero])])
        where = "the guess" if at[i] == 0 else f"iteration {at[i]}"
        raise SingularityError(
            "serial", f"leg {int(cond[i])} has zero length at {where}{_at(i, batch)}: its direction is undefined"
        )
    failed = np.flatnonzero((status == _SINGULAR) | (status == _MODE_CHANGE))
    if failed.size:
        i = int(failed[np.lexsort((failed, status[failed] == _SINGULAR, at[failed]))[0]])
        if status[i] == _MODE_CHANGE:
            raise AssemblyModeError(
                f"Newton iteration {at[i]} crossed a parallel singularity (det J_p changed sign from {cond[i]:+.0f} "
                f"to {np.sign(det[i]):+.0f}){_at(i, batch)}: the guess is in another assembly mode or too far; pass "
                "allow_mode_change=True to accept any solution"
            )
        where = "the guess" if at[i] == 0 else f"iteration {at[i]}"
        raise SingularityError(
            "parallel",
            f"J_p is singular at {where}{_at(i, batch)} (scaled cond = {cond[i]:.3g})",
            condition_number=float(cond[i]),
        )
    if np.any(status == _NOT_CONVERGED):
        i = int(np.argmax(np.where(status == _NOT_CONVERGED, res, -1.0)))
        crossed = " (the iteration crossed det J_p = 0 on the way)" if at[i] > 0 else ""
        raise ConvergenceError(
            f"forward kinematics did not reach tol = {tol:.1e} m{_at(i, batch)}: the leg lengths may have no "
            f"solution near the guess{crossed}",
            int(iters[i]),
            float(res[i]),
        )


@njit(cache=True, no_cfunc_wrapper=True)
def _newton(b, guess, u, dc, tol, max_iter, allow_mode_change, singular_cond, max_trans, max_rot, cardan_cos,
            R, pose, cb, iters, res, det, status, at, cond) -> int:  # fmt: skip
    """The Newton iteration of :func:`forward_kinematics` per sample, compiled.

    ``b (N, 6)``; ``guess (N, 6)``: the guesses; ``u (N, 6, 3)`` (or ``(1, 6, 3)`` for all): the U-joint centres in
    {I}; ``dc``: the design's constants (:func:`~hexapod_pin.kinematics.inverse.design_constants`: the anchors in {M},
    the Jacobian's angular scaling ``1 / L``). Writes the solutions' rotations ``R (N, 3, 3)`` and poses ``pose (N, 6)``
    (Cardan, alpha and gamma unwrapped to the guess's branch: continuity along trajectories) with ``cb (N,)`` =
    cos(beta) (the caller refuses the Cardan singularity), and per sample the iterations, the residual, ``det`` of the
    scaled ``J_p``, the outcome ``status`` (``_CONVERGED``, ``_SINGULAR``, ``_MODE_CHANGE``, ``_NOT_CONVERGED``,
    ``_ZERO_LENGTH``), the iteration ``at`` which it failed and ``cond``: the scaled condition number there
    (``_SINGULAR``), the guess's sign of ``det`` (``_MODE_CHANGE``) or the leg (``_ZERO_LENGTH``).

    An iterate across ``det J_p = 0`` (without ``allow_mode_change``) does not stop the iteration at once: it goes
    on to tell a solution in another assembly mode (``_MODE_CHANGE``, ``at`` the crossing) from leg lengths without
    a solution (``_NOT_CONVERGED``, ``at`` the crossing; a singular iterate after the crossing counts as this too).
    """
    bl, J, Js, LU = np.empty(6), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
    r, step, piv, W = np.empty(6), np.empty(6), np.empty(6, dtype=np.int64), np.empty((6, 6))
    anchors, inv_L = dc[DC_PLATFORM_ANCHORS:DC_BASE_ANCHORS].reshape((6, 3)), dc[DC_INV_L]
    t = pose[:, :3]
    outcome = 0
    for k in range(b.shape[0]):
        uk = u[0] if u.shape[0] == 1 else u[k]
        rotation_from_cardan(guess[k, 3:], R[k])
        for i in range(3):
            t[k, i] = guess[k, i]
        sign0 = 0.0
        crossed = -1  # the iteration that crossed det J_p = 0 (without allow_mode_change), or -1
        status[k] = _NOT_CONVERGED
        for it in range(max_iter + 1):
            legs_kernel(R[k], t[k], uk, anchors, bl, J)
            worst = 0.0
            zero = -1
            for i in range(6):
                r[i] = b[k, i] - bl[i]
                worst = max(worst, abs(r[i]))
                if not bl[i] > 0.0:
                    zero = i
            res[k] = worst
            if zero >= 0:  # no direction, no Jacobian row
                status[k], at[k], cond[k] = _ZERO_LENGTH, it, zero
                break
            for i in range(6):
                for j in range(6):
                    Js[i, j] = J[i, j] * (inv_L if j >= 3 else 1.0)
                    LU[i, j] = Js[i, j]
            d = 0.0
            if lu_factor6(LU, piv):
                d = 1.0
                for i in range(6):
                    d *= LU[i, i] * (-1.0 if piv[i] != i else 1.0)
            det[k] = d
            sign = 1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0)
            if it == 0:
                sign0 = sign
            elif not allow_mode_change and crossed < 0 and sign != sign0:
                crossed = it  # go on: a solution there is another mode's, no solution a convergence failure
            if it == 0:  # the guess, every sample
                c = condition_number6(Js, W)
                if not c < singular_cond:
                    status[k], at[k], cond[k] = _SINGULAR, it, c
                    break
            if worst <= tol:
                status[k] = _CONVERGED
                break
            if it == max_iter:
                break
            if it > 0:  # every iterate about to take a step (the guess was checked above)
                c = condition_number6(Js, W)
                if not c < singular_cond:
                    status[k], at[k], cond[k] = _SINGULAR, it, c
                    break
            for i in range(6):
                for j in range(6):
                    LU[i, j] = J[i, j]
            lu_factor6(LU, piv)
            lu_solve6(LU, piv, r, step)
            nt = math.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2)
            nr = math.sqrt(step[3] ** 2 + step[4] ** 2 + step[5] ** 2)
            s = min(1.0, max_trans / max(nt, 1e-300), max_rot / max(nr, 1e-300))
            for i in range(3):
                t[k, i] += s * step[i]
                step[3 + i] *= s
            rotate(step[3:], R[k])
            iters[k] += 1
        if crossed >= 0 and status[k] != _ZERO_LENGTH:
            if status[k] == _CONVERGED:
                status[k], at[k], cond[k] = _MODE_CHANGE, crossed, sign0  # cond holds the guess's sign here
            else:
                status[k], at[k] = _NOT_CONVERGED, crossed
        cb[k] = cardan_from_rotation(R[k], pose[k])
        for j in (3, 5):
            pose[k, j] += 2.0 * np.pi * np.round((guess[k, j] - pose[k, j]) / (2.0 * np.pi))
        if status[k] != _CONVERGED:
            outcome |= _ANY_FAILURE
        if cb[k] < cardan_cos:
            outcome |= _ANY_CARDAN
    return outcome
