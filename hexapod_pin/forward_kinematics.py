"""Direct kinematics by Newton iteration (paper eq. 4), done on SE(3) and vectorised over batches.

Eq. (4) as printed adds ``J_p^{-1} (b - H(q))`` to the pose ``q``, but ``J_p`` maps the twist
``[t_dot; omega]`` (angular velocity in {I}), not the Cardan angle rates. Here each Newton step solves
``J_p [dt; dtheta] = b - H(x)`` and updates ``t += dt`` and ``T_IM = exp(dtheta^) T_IM``: a rotation update
on SO(3) in {I}, which converges quadratically and is free of the Cardan singularity. The Cardan angles are
read off only at the end.

Assembly mode. The sign of ``det J_p`` separates the assembly modes on either side of a parallel
singularity. The iteration refuses (``AssemblyModeError``) any iterate whose sign differs from the guess's, a
step across a singularity, and, when ``check_workspace`` is on, a converged pose outside the design's
workspace (a far guess can reach another solution without crossing ``det J_p = 0``). Pass
``allow_mode_change=True`` to accept any solution of the leg lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_array
from .design import HexapodDesign
from .errors import AssemblyModeError, ConvergenceError, SingularityError, WorkspaceError
from .kinematics import check_pose_array, legs_from_transform, scaled_jacobian
from .rotations import cardan_angles, exp_so3, rotation_matrix
from .singularity import PARALLEL_SINGULAR_COND
from .workspace import check_leg_lengths, check_pose

#: Default residual tolerance on the leg lengths [m]; about 1e4 ulp of a 1 m leg, far below any sensor.
FK_TOLERANCE = 1e-12
#: Default iteration cap; Newton needs <= 8 from the home pose and <= 3 from a warm start.
FK_MAX_ITERATIONS = 30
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
    """

    pose: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    det_J: np.ndarray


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
) -> ForwardKinematicsResult:
    """Platform poses from leg lengths by Newton iteration on SE(3).

    Args:
        design: the hexapod.
        b: leg lengths ``(..., 6)`` [m].
        guess: initial platform poses in {I}, ``(..., 6)`` [m, rad] (broadcast against ``b``); the previous
            sample of a trajectory is a good one.
        base_pose: pose of the base {B} in {I}, ``(..., 6)``, or ``None`` for a base at rest.
        tol: residual tolerance on the leg lengths [m]; max_iter: iteration cap.
        allow_mode_change: accept solutions in another assembly mode than the guess's.
        check_workspace: require ``b`` within the stroke and the solution inside the workspace.
    Raises:
        InputError: non-finite values or wrong shapes.
        WorkspaceError: ``b`` outside the stroke (with ``check_workspace``).
        SingularityError: a singular ``J_p`` at the guess or an iterate.
        AssemblyModeError: the iteration would change the assembly mode or leave the workspace.
        ConvergenceError: the tolerance was not reached within ``max_iter`` (no solution for ``b``, or a poor guess).
    """
    b = as_array(b, "b", (6,))
    g = check_pose_array(guess, "guess")
    if check_workspace:
        check_leg_lengths(design, b)
    shape = np.broadcast_shapes(b.shape, g.shape)
    if base_pose is not None:
        z = check_pose_array(base_pose, "base_pose")
        shape = np.broadcast_shapes(shape, z.shape)
    batch = shape[:-1]
    n = int(np.prod(batch, dtype=int))
    bf = np.broadcast_to(b, shape).reshape(n, 6)
    gf = np.broadcast_to(g, shape).reshape(n, 6)
    if base_pose is None:
        u = np.broadcast_to(design.base_anchors, (n, 6, 3))
    else:
        zf = np.broadcast_to(z, shape).reshape(n, 6)
        R_IB = rotation_matrix(zf[:, 3:])
        u = zf[:, None, :3] + np.einsum("njk,ik->nij", R_IB, design.base_anchors)

    t = gf[:, :3].copy()
    R = rotation_matrix(gf[:, 3:])
    iters = np.zeros(n, dtype=int)
    sign0 = None
    active = np.ones(n, dtype=bool)
    for k in range(max_iter + 1):
        bl, J = legs_from_transform(design, R, t, u)
        r = bf - bl
        res = np.max(np.abs(r), axis=-1)
        det = np.linalg.det(scaled_jacobian(design, J))
        if sign0 is None:
            sign0 = np.sign(det)
            _check_conditioning(design, J, np.arange(n), batch, "the guess")
        elif not allow_mode_change and np.any(np.sign(det) != sign0):
            i = int(np.argmax(np.sign(det) != sign0))
            raise AssemblyModeError(
                f"Newton iteration {k} crossed a parallel singularity (det J_p changed sign from "
                f"{sign0[i]:+.0f} to {np.sign(det[i]):+.0f}){_at(i, batch)}: the guess is in another assembly "
                "mode or too far; pass allow_mode_change=True to accept any solution"
            )
        active = res > tol
        if not np.any(active) or k == max_iter:
            break
        idx = np.flatnonzero(active)
        _check_conditioning(design, J[idx], idx, batch, f"iteration {k}")
        step = np.linalg.solve(J[idx], r[idx][..., None])[..., 0]
        dt, dth = step[:, :3], step[:, 3:]
        s = np.minimum(
            1.0,
            np.minimum(
                MAX_TRANSLATION_STEP / np.maximum(np.linalg.norm(dt, axis=-1), 1e-300),
                MAX_ROTATION_STEP / np.maximum(np.linalg.norm(dth, axis=-1), 1e-300),
            ),
        )[:, None]
        t[idx] += s * dt
        R[idx] = exp_so3(s * dth) @ R[idx]
        iters[idx] += 1
    if np.any(active):
        i = int(np.argmax(np.where(active, res, -1.0)))
        raise ConvergenceError(
            f"forward kinematics did not reach tol = {tol:.1e} m{_at(i, batch)}: the leg lengths may have no "
            "solution near the guess",
            int(iters[i]),
            float(res[i]),
        )
    angles = cardan_angles(R)
    # Unwrap alpha and gamma to the branch nearest the guess (continuity along trajectories).
    for j in (0, 2):
        angles[:, j] += 2.0 * np.pi * np.round((gf[:, 3 + j] - angles[:, j]) / (2.0 * np.pi))
    pose = np.concatenate([t, angles], axis=-1)
    out = ForwardKinematicsResult(
        pose=pose.reshape(shape),
        iterations=iters.reshape(batch),
        residual=res.reshape(batch),
        det_J=det.reshape(batch),
    )
    if check_workspace and not allow_mode_change:
        try:
            check_pose(design, out.pose, base_pose)
        except WorkspaceError as err:
            raise AssemblyModeError(
                f"forward kinematics converged to a pose outside the workspace ({err}): another assembly "
                "mode, or leg lengths the design cannot reach; pass allow_mode_change=True to accept it"
            ) from err
    return out


def _at(i: int, batch: tuple[int, ...]) -> str:
    return f" at batch index {tuple(int(j) for j in np.unravel_index(i, batch))}" if batch else ""


def _check_conditioning(
    design: HexapodDesign, J: np.ndarray, idx: np.ndarray, batch: tuple[int, ...], where: str
) -> None:
    cond = np.linalg.cond(scaled_jacobian(design, J))
    bad = ~(cond < PARALLEL_SINGULAR_COND)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise SingularityError(
            "parallel",
            f"J_p is singular at {where}{_at(int(idx[i]), batch)} (scaled cond = {cond[i]:.3g})",
            condition_number=float(cond[i]),
        )
