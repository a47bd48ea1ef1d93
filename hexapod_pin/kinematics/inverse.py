"""Inverse kinematics (paper eqs. 1-2) and the platform Jacobian (eqs. 16-20), vectorised over batches.

Conventions (``docs/conventions.md``):

- A pose is ``q = (x, y, z, alpha, beta, gamma)``: the TCP position ``t`` in {I} [m] and the Cardan angles
  [rad] with ``T_IM = Rx(alpha) Ry(beta) Rz(gamma)``. A base pose uses the same form for {B} in {I}.
- A twist is ``[t_dot; omega]`` in {I}: the velocity of the TCP (or of the base origin) and the angular
  velocity, both in {I} [m/s, rad/s] (Pinocchio's [linear; angular] order).
- Leg i runs from the U-joint centre ``u_i`` (fixed to the base) to the spherical-joint centre ``o_i``
  (fixed to the platform): ``b_i = t + T_IM o_i - u_i`` (eq. 1, all in {I}), ``b_i = |b_i|`` (eq. 2).

Every function accepts a leading batch shape ``(...)`` on ``pose`` and ``base_pose`` (broadcast together; an
empty batch gives empty results). A leg of exactly zero length has no direction: its unit vector, joint angles
and Jacobian row are undefined, and the functions that need them raise
:class:`~hexapod_pin.errors.SingularityError` (``kind="serial"``, the leg named) instead of returning NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._checks import as_array, broadcast_batch, require_design
from .._kernels.tree import rotation_from_cardan
from ..design.hexapod import HexapodDesign
from ..errors import SingularityError
from ..rotations import angular_velocity_matrix, cross, rotation_matrix


@dataclass(frozen=True)
class LegKinematics:
    """Result of :func:`inverse_kinematics`; batch shape ``(...)`` of the poses, leg index ``i`` = 0..5.

    Attributes:
        b: leg lengths, ``(..., 6)`` [m].
        leg_vectors: ``b_i = o_i - u_i`` in {I}, ``(..., 6, 3)`` [m].
        unit_vectors: ``e_b,i = b_i / b_i`` in {I} (eq. 16), ``(..., 6, 3)``.
        base_points: ``u_i`` in {I}, ``(..., 6, 3)`` [m].
        platform_points: ``o_i`` in {I}, ``(..., 6, 3)`` [m].
        platform_arms: ``T_IM o_i``, from the TCP to ``o_i`` in {I}, ``(..., 6, 3)`` [m].
        base_arms: ``T_IB u_i``, from the base origin to ``u_i`` in {I}, ``(..., 6, 3)`` [m].
        u_joint_angles: ``(theta1, theta2)`` of each U-joint, ``(..., 6, 2)`` [rad]: the leg direction in
            the mounting frame {U_i} is ``Rx(theta1) Ry(theta2) e_z``.
        spherical_joint_angles: cone angle of each leg against its spherical joint's mounting axis,
            ``(..., 6)`` [rad].
        spindle_angles: ``(b_i - leg_length_min) / P``, ``(..., 6)`` [rad].
        R_IM: platform rotation, ``(..., 3, 3)``; R_IB: base rotation, ``(..., 3, 3)``.
    """

    b: np.ndarray
    leg_vectors: np.ndarray
    unit_vectors: np.ndarray
    base_points: np.ndarray
    platform_points: np.ndarray
    platform_arms: np.ndarray
    base_arms: np.ndarray
    u_joint_angles: np.ndarray
    spherical_joint_angles: np.ndarray
    spindle_angles: np.ndarray
    R_IM: np.ndarray
    R_IB: np.ndarray

    @property
    def J_p(self) -> np.ndarray:
        """The platform Jacobian of these samples, ``(..., 6, 6)`` (see :func:`platform_jacobian`)."""
        return _jacobian_rows(self.unit_vectors, self.platform_arms)

    @property
    def J_B(self) -> np.ndarray:
        """The base Jacobian of these samples, ``(..., 6, 6)`` (see :func:`base_jacobian`)."""
        return _jacobian_rows(self.unit_vectors, self.base_arms)


def check_pose_array(pose: object, name: str = "pose") -> np.ndarray:
    """Validate a pose array ``(..., 6)`` [m, rad]; raise :class:`~hexapod_pin.errors.InputError` if bad."""
    return as_array(pose, name, (6,))


def _poses(design: object, pose: object, base_pose: object | None) -> tuple[np.ndarray, np.ndarray | None]:
    require_design(design)
    p = check_pose_array(pose, "pose")
    if base_pose is None:
        return p, None
    z = check_pose_array(base_pose, "base_pose")
    shape = broadcast_batch(("pose", "base_pose"), (p, z)) + (6,)
    return np.broadcast_to(p, shape), np.broadcast_to(z, shape)


def refuse_zero_length(b: np.ndarray) -> None:
    """Raise :class:`SingularityError` (``kind="serial"``) if a leg of ``b (..., 6)`` [m] has zero length (its
    direction is undefined), naming the leg and the batch index; the error's ``leg`` and ``index`` attributes hold
    them. One reduction when every leg has a length."""
    if b.size == 0 or b.min() > 0.0:
        return
    pos = tuple(int(i) for i in np.argwhere(~(b > 0.0))[0])
    leg, index = pos[-1], (pos[:-1] if len(pos) > 1 else None)
    at = f" at batch index {index}" if index is not None else ""
    err = SingularityError(
        "serial", f"leg {leg} has zero length{at} (its anchors coincide): its direction is undefined"
    )
    err.leg, err.index = leg, index  # type: ignore[attr-defined]
    raise err


def inverse_kinematics(design: HexapodDesign, pose: object, base_pose: object | None = None) -> LegKinematics:
    """Leg lengths and joint angles for platform poses (eqs. 1-2).

    Args:
        design: the hexapod.
        pose: platform (TCP) pose in {I}, ``(..., 6)`` [m, rad].
        base_pose: pose of the base {B} in {I}, ``(..., 6)`` [m, rad]; ``None`` for a base at rest at {I}.
    Returns:
        :class:`LegKinematics` with leg lengths, unit vectors, U-joint, spherical-joint and spindle angles.

    This function computes and does not judge: use :func:`hexapod_pin.kinematics.workspace.check_pose` to enforce
    limits.
    """
    p, z = _poses(design, pose, base_pose)
    R_IM = rotation_matrix(p[..., 3:])
    r = np.einsum("...jk,ik->...ij", R_IM, design.platform_anchors)  # T_IM o_i, (..., 6, 3)
    o = p[..., None, :3] + r
    if z is None:
        R_IB = np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3))
        rho = np.broadcast_to(design.base_anchors, p.shape[:-1] + (6, 3))
        u = rho
    else:
        R_IB = rotation_matrix(z[..., 3:])
        rho = np.einsum("...jk,ik->...ij", R_IB, design.base_anchors)
        u = z[..., None, :3] + rho
    bvec = o - u
    b = np.linalg.norm(bvec, axis=-1)
    refuse_zero_length(b)
    e = bvec / b[..., None]

    # U-joint angles: the leg direction in the mounting frame {U_i}: e_U = R_BU^T R_IB^T e_I.
    e_B = np.einsum("...kj,...ik->...ij", R_IB, e)
    e_U = np.einsum("ikj,...ik->...ij", design.u_joint_rotations, e_B)
    theta1 = np.arctan2(-e_U[..., 1], e_U[..., 2])
    theta2 = np.arctan2(e_U[..., 0], np.hypot(e_U[..., 1], e_U[..., 2]))
    # Spherical joints: angle between the leg direction in {M} and the mounting axis.
    e_M = np.einsum("...kj,...ik->...ij", R_IM, e)
    n = design.spherical_joint_axes
    sph = np.arctan2(np.linalg.norm(cross(e_M, n), axis=-1), np.einsum("...ij,ij->...i", e_M, n))
    return LegKinematics(
        b=b,
        leg_vectors=bvec,
        unit_vectors=e,
        base_points=u,
        platform_points=o,
        platform_arms=r,
        base_arms=rho,
        u_joint_angles=np.stack([theta1, theta2], axis=-1),
        spherical_joint_angles=sph,
        spindle_angles=(b - design.leg_length_min) / design.pitch,
        R_IM=R_IM,
        R_IB=R_IB,
    )


def leg_lengths_and_jacobian(
    design: HexapodDesign, pose: object, base_pose: object | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Leg lengths ``b`` ``(..., 6)`` [m] and ``J_p`` ``(..., 6, 6)`` only: the lean path for throughput.

    The same values as :func:`inverse_kinematics` and :func:`platform_jacobian`, without the joint angles and
    the other outputs, compiled (:func:`legs_kernel`).
    """
    p, z = _poses(design, pose, base_pose)
    batch = p.shape[:-1]
    n = int(np.prod(batch, dtype=int))
    P = np.ascontiguousarray(p.reshape(n, 6))
    Z = np.zeros((0, 6)) if z is None else np.ascontiguousarray(z.reshape(n, 6))
    b, J = np.empty((n, 6)), np.empty((n, 6, 6))
    c = np.ascontiguousarray
    zero = _legs_batch(P, Z, c(design.platform_anchors, dtype=float), c(design.base_anchors, dtype=float), b, J)
    b = b.reshape(batch + (6,))
    if zero:
        refuse_zero_length(b)
    return b, J.reshape(batch + (6, 6))


@njit(cache=True)
def _legs_batch(pose, base_pose, anchors, base_anchors, b, J) -> bool:
    """:func:`leg_lengths_and_jacobian` over poses ``(N, 6)``; ``base_pose`` ``(N, 6)``, or ``(0, 6)`` for a base
    at rest at {I}. Returns whether a leg has zero length (:func:`legs_kernel` left its row zero)."""
    R, R_B, u = np.empty((3, 3)), np.eye(3), np.empty((6, 3))
    u[:, :] = base_anchors
    zero = False
    for k in range(pose.shape[0]):
        rotation_from_cardan(pose[k, 3:], R)
        if base_pose.shape[0] > 0:
            base_points(base_pose[k], base_anchors, R_B, u)
        legs_kernel(R, pose[k, :3], u, anchors, b[k], J[k])
        for i in range(6):
            if not b[k, i] > 0.0:
                zero = True
    return zero


@njit(cache=True)
def base_points(base_pose, base_anchors, R_B, u) -> None:
    """The base rotation ``R_B (3, 3)`` and the U-joint centres ``u (6, 3)`` in {I} of one base pose ``(6,)``
    (``base_anchors (6, 3)`` in {B}), compiled."""
    rotation_from_cardan(base_pose[3:], R_B)
    for i in range(6):
        for r in range(3):
            u[i, r] = base_pose[r] + R_B[r, 0] * base_anchors[i, 0] + R_B[r, 1] * base_anchors[i, 1]
            u[i, r] += R_B[r, 2] * base_anchors[i, 2]


@njit(cache=True)
def legs_kernel(R, t, u, anchors, b, J) -> None:
    """Leg lengths ``b (6,)`` and ``J_p (6, 6)`` of one pose, compiled: the platform rotation ``R (3, 3)``, the TCP
    position ``t (3,)`` and the U-joint centres ``u (6, 3)`` in {I}; ``anchors (6, 3)`` in {M}. Row ``i`` of
    ``J_p`` is ``[e_i, (R o_i) x e_i]`` (eq. 20). The kernel of :func:`leg_lengths_and_jacobian` and of the
    forward kinematics' Newton steps. A leg of zero length gets ``b = 0`` and a zero row (no direction): the callers
    refuse it."""
    for i in range(6):
        ox, oy, oz = anchors[i, 0], anchors[i, 1], anchors[i, 2]
        rx = R[0, 0] * ox + R[0, 1] * oy + R[0, 2] * oz
        ry = R[1, 0] * ox + R[1, 1] * oy + R[1, 2] * oz
        rz = R[2, 0] * ox + R[2, 1] * oy + R[2, 2] * oz
        bx, by, bz = t[0] + rx - u[i, 0], t[1] + ry - u[i, 1], t[2] + rz - u[i, 2]
        bi = math.sqrt(bx * bx + by * by + bz * bz)
        if bi > 0.0:
            ex, ey, ez = bx / bi, by / bi, bz / bi
        else:
            ex = ey = ez = 0.0
        b[i] = bi
        J[i, 0], J[i, 1], J[i, 2] = ex, ey, ez
        J[i, 3], J[i, 4], J[i, 5] = ry * ez - rz * ey, rz * ex - rx * ez, rx * ey - ry * ex


def leg_lengths(design: HexapodDesign, pose: object, base_pose: object | None = None) -> np.ndarray:
    """Leg lengths ``b``, ``(..., 6)`` [m] (eqs. 1-2); see :func:`inverse_kinematics`."""
    return inverse_kinematics(design, pose, base_pose).b


def _jacobian_rows(e: np.ndarray, arms: np.ndarray) -> np.ndarray:
    return np.concatenate([e, cross(arms, e)], axis=-1)


def platform_jacobian(
    design: HexapodDesign, pose: object, base_pose: object | None = None, *, legs: LegKinematics | None = None
) -> np.ndarray:
    """The platform Jacobian ``J_p`` of eq. (20): ``b_dot = J_p @ [t_dot; omega]`` (base at rest).

    Row i is ``[e_i^T, ((T_IM o_i) x e_i)^T]``, which equals eq. (20)'s
    ``(1/b_i) [(t - u_i + T_IM o_i)^T, (o~_i (t - u_i))^T]``.

    Args:
        pose, base_pose: as in :func:`inverse_kinematics`.
        legs: a precomputed :class:`LegKinematics` for the same poses, to skip the IK.
    Returns:
        ``J_p``, ``(..., 6, 6)``; columns 0-2 [m/m], columns 3-5 [m/rad]; twist in {I}.
    """
    return (legs if legs is not None else inverse_kinematics(design, pose, base_pose)).J_p


def base_jacobian(
    design: HexapodDesign, pose: object, base_pose: object | None = None, *, legs: LegKinematics | None = None
) -> np.ndarray:
    """``J_B`` with ``b_dot = J_p @ V_p - J_B @ V_B`` for a moving base.

    ``V_B = [velocity of the base origin; omega_B]`` in {I}. Row i is ``[e_i^T, ((T_IB u_i) x e_i)^T]``.
    Returns ``(..., 6, 6)``.
    """
    return (legs if legs is not None else inverse_kinematics(design, pose, base_pose)).J_B


def scaled_jacobian(design: HexapodDesign, J_p: np.ndarray) -> np.ndarray:
    """Dimensionless ``J_p diag(1, 1, 1, 1/L, 1/L, 1/L)`` with ``L`` the design's characteristic length."""
    scale = np.array([1.0, 1.0, 1.0, *(3 * [1.0 / design.characteristic_length])])
    return J_p * scale


def leg_velocities(
    design: HexapodDesign,
    pose: object,
    twist: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
) -> np.ndarray:
    """Leg length rates ``b_dot``, ``(..., 6)`` [m/s], from the platform twist (and the base twist).

    Args:
        twist: platform twist ``[t_dot; omega]`` in {I}, ``(..., 6)`` [m/s, rad/s].
        base_twist: base twist ``[velocity of the base origin; omega_B]`` in {I}, ``(..., 6)``, or ``None``.
    """
    V = as_array(twist, "twist", (6,))
    Vb = None if base_twist is None else as_array(base_twist, "base_twist", (6,))
    names, arrays = ["pose", "twist"], [check_pose_array(pose), V]
    for n, a in (("base_pose", base_pose), ("base_twist", Vb)):
        if a is not None:
            names.append(n)
            arrays.append(check_pose_array(a, n))
    broadcast_batch(tuple(names), tuple(arrays))
    k = inverse_kinematics(design, pose, base_pose)
    bd = np.einsum("...ij,...j->...i", k.J_p, V)
    if Vb is not None:
        bd = bd - np.einsum("...ij,...j->...i", k.J_B, Vb)
    return bd


def twist_from_pose_rate(pose: object, pose_rate: object) -> np.ndarray:
    """Twist ``[t_dot; omega]`` in {I} from the pose rate ``(x_dot, ..., gamma_dot)``; ``(..., 6)``."""
    p = check_pose_array(pose)
    pd = as_array(pose_rate, "pose_rate", (6,))
    broadcast_batch(("pose", "pose_rate"), (p, pd))
    E = angular_velocity_matrix(p[..., 3:])
    return np.concatenate([pd[..., :3], np.einsum("...ij,...j->...i", E, pd[..., 3:])], axis=-1)
