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
import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from .._checks import as_array, broadcast_batch, check_pose_array, require_design, writable
from .._kernels.inverse import leg_values
from .._kernels.layout import DC_B_MIN, DC_PITCH, DC_SIZE
from .._kernels.rotations import rotation_from_cardan
from ..design.hexapod import HexapodDesign
from ..errors import SingularityError
from ..rotations import angular_velocity_matrix, cross
from ..states import accepts_states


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


@accepts_states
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
    return _inverse_kinematics(design, p, z)


def _inverse_kinematics(design: HexapodDesign, p: np.ndarray, z: np.ndarray | None) -> LegKinematics:
    """:func:`inverse_kinematics` of checked poses ``p (..., 6)`` and base poses ``z`` of the same shape (or
    ``None``), in one compiled pass (:func:`leg_values`)."""
    batch = p.shape[:-1]
    n = math.prod(batch)
    P = p.reshape(n, 6)
    if P.dtype != np.float64 or not P.flags.c_contiguous:
        P = np.ascontiguousarray(P, dtype=float)
    if z is None:
        Z = _NO_BASE
    else:
        Z = z.reshape(n, 6)
        if Z.dtype != np.float64 or not Z.flags.c_contiguous:
            Z = np.ascontiguousarray(Z, dtype=float)
    buf = np.empty((n, _IK_SIZE))
    zero = _ik_batch(writable(P), writable(Z), design_constants(design), buf)
    if zero:
        refuse_zero_length(buf[:, _IK_B : _IK_B + 6].reshape(batch + (6,)))
    v3, v6 = batch + (6, 3), batch + (6,)
    obj = object.__new__(LegKinematics)  # the frozen dataclass without its __init__'s per-field __setattr__
    obj.__dict__.update(
        b=buf[:, _IK_B : _IK_B + 6].reshape(v6),
        leg_vectors=buf[:, _IK_BVEC : _IK_BVEC + 18].reshape(v3),
        unit_vectors=buf[:, _IK_E : _IK_E + 18].reshape(v3),
        base_points=buf[:, _IK_U : _IK_U + 18].reshape(v3),
        platform_points=buf[:, _IK_O : _IK_O + 18].reshape(v3),
        platform_arms=buf[:, _IK_R : _IK_R + 18].reshape(v3),
        base_arms=buf[:, _IK_RHO : _IK_RHO + 18].reshape(v3),
        u_joint_angles=buf[:, _IK_TH : _IK_TH + 12].reshape(batch + (6, 2)),
        spherical_joint_angles=buf[:, _IK_SPH : _IK_SPH + 6].reshape(v6),
        spindle_angles=buf[:, _IK_PHI : _IK_PHI + 6].reshape(v6),
        R_IM=buf[:, _IK_RM : _IK_RM + 9].reshape(batch + (3, 3)),
        R_IB=buf[:, _IK_RB : _IK_RB + 9].reshape(batch + (3, 3)),
    )
    return obj


_NO_BASE = np.zeros((0, 6))  # writable, as every kernel input (see _checks.writable); it has no element to write
#: Layout of one pose's row of :func:`_ik_batch`'s output: b (6), spindle angles (6), leg vectors, unit vectors,
#: U-joint centres, platform joint centres, platform arms, base arms (18 each, legs x xyz), U-joint angles (12,
#: legs x 2), cone angles (6), R_IM, R_IB (9 each, row-major).
_IK_B, _IK_PHI, _IK_BVEC, _IK_E, _IK_U, _IK_O, _IK_R, _IK_RHO = 0, 6, 12, 30, 48, 66, 84, 102
_IK_TH, _IK_SPH, _IK_RM, _IK_RB, _IK_SIZE = 120, 132, 138, 147, 156

_DESIGN_CONSTANTS: dict = {}


def design_constants(design: HexapodDesign) -> np.ndarray:
    """The design's constants packed for the compiled kernels (``DC_*`` offsets; read-only), computed once per
    design object (designs are immutable)."""
    hit = _DESIGN_CONSTANTS.get(id(design))
    if hit is not None and hit[0]() is design:
        return hit[1]
    from .interference import interference_constants  # interference imports _checks, not this module

    radius, exclusion, plates = interference_constants(design)
    c = np.concatenate(
        [
            np.asarray(design.platform_anchors, dtype=float).ravel(),
            np.asarray(design.base_anchors, dtype=float).ravel(),
            np.asarray(design.u_joint_rotations, dtype=float).ravel(),
            np.asarray(design.spherical_joint_axes, dtype=float).ravel(),
            [design.leg_length_min, design.leg_length_max, design.u_joint_limit, design.spherical_joint_limit],
            [1.0 / design.characteristic_length, design.max_condition_number, radius, exclusion],
            np.asarray(plates, dtype=float).ravel(),
            [design.min_leg_clearance, 0.5 * design.leg_diameter, design.pitch],
        ]
    ).astype(float)
    assert c.shape == (DC_SIZE,)
    c.setflags(write=False)
    if len(_DESIGN_CONSTANTS) >= 256:  # designs made in a loop (a sweep): keep the cache small
        _DESIGN_CONSTANTS.clear()
    _DESIGN_CONSTANTS[id(design)] = (weakref.ref(design), c)
    return c


@njit(cache=True, no_cfunc_wrapper=True)
def _ik_batch(pose, base_pose, dc, out) -> bool:
    """:func:`leg_values` over poses ``(N, 6)`` (``base_pose (N, 6)``, or ``(0, 6)`` for a base at rest at {I})
    into the rows of ``out (N, _IK_SIZE)``; returns whether a leg has zero length."""
    has_base = base_pose.shape[0] > 0
    zero = False
    b_min, pitch = dc[DC_B_MIN], dc[DC_PITCH]
    for k in range(pose.shape[0]):
        row = out[k]
        R, R_B = row[_IK_RM : _IK_RM + 9].reshape((3, 3)), row[_IK_RB : _IK_RB + 9].reshape((3, 3))
        if not has_base:
            for i in range(3):
                for j in range(3):
                    R_B[i, j] = 1.0 if i == j else 0.0
        bk = row[_IK_B : _IK_B + 6]
        z = leg_values(
            pose[k], base_pose[k] if has_base else pose[k], has_base, dc, R, R_B,
            row[_IK_R : _IK_R + 18].reshape((6, 3)), row[_IK_RHO : _IK_RHO + 18].reshape((6, 3)),
            row[_IK_U : _IK_U + 18].reshape((6, 3)), row[_IK_O : _IK_O + 18].reshape((6, 3)),
            row[_IK_BVEC : _IK_BVEC + 18].reshape((6, 3)), bk, row[_IK_E : _IK_E + 18].reshape((6, 3)),
            row[_IK_TH : _IK_TH + 12].reshape((6, 2)), row[_IK_SPH : _IK_SPH + 6],
        )  # fmt: skip
        zero = zero or z
        for i in range(6):
            row[_IK_PHI + i] = (bk[i] - b_min) / pitch
    return zero


class LegLengthsJacobian(NamedTuple):
    """:func:`leg_lengths_and_jacobian`'s result: named fields, and it unpacks as ``b, J_p = ...``."""

    b: np.ndarray  #: leg lengths ``(..., 6)`` [m]
    J_p: np.ndarray  #: the platform Jacobian ``(..., 6, 6)``, ``b_dot = J_p [t_dot; omega]`` (twist in {I})


@accepts_states
def leg_lengths_and_jacobian(
    design: HexapodDesign, pose: object, base_pose: object | None = None
) -> LegLengthsJacobian:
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
    return LegLengthsJacobian(b, J.reshape(batch + (6, 6)))


@njit(cache=True, no_cfunc_wrapper=True)
def _legs_batch(pose, base_pose, anchors, base_anchors, b, J) -> bool:
    """:func:`leg_lengths_and_jacobian` over poses ``(N, 6)``; ``base_pose`` ``(N, 6)``, or ``(0, 6)`` for a base
    at rest at {I}. Returns whether a leg has zero length (:func:`legs_kernel` left its row zero)."""
    R, R_B, u = np.empty((3, 3)), np.eye(3), np.empty((6, 3))
    for i in range(6):  # element loops: an array assignment compiles numba's shape-error formatting
        for r in range(3):
            u[i, r] = base_anchors[i, r]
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


@njit(cache=True, no_cfunc_wrapper=True)
def base_points(base_pose, base_anchors, R_B, u) -> None:
    """The base rotation ``R_B (3, 3)`` and the U-joint centres ``u (6, 3)`` in {I} of one base pose ``(6,)``
    (``base_anchors (6, 3)`` in {B}), compiled."""
    rotation_from_cardan(base_pose[3:], R_B)
    for i in range(6):
        for r in range(3):
            u[i, r] = base_pose[r] + R_B[r, 0] * base_anchors[i, 0] + R_B[r, 1] * base_anchors[i, 1]
            u[i, r] += R_B[r, 2] * base_anchors[i, 2]


@njit(cache=True, no_cfunc_wrapper=True)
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


@accepts_states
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


@accepts_states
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


@accepts_states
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
