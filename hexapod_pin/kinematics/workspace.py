"""Workspace limits: stroke, U-joint and spherical-joint angles, the conditioning of ``J_p`` and leg interference.

:func:`workspace_margins` reports, for a batch of poses, the margin to every limit and which one limits;
:func:`check_pose` raises :class:`~hexapod_pin.errors.WorkspaceError` naming the leg and the limit;
:func:`position_workspace` and :func:`orientation_workspace` map a grid.

Normalised margins make the limits comparable: 1 at the middle of the allowed range (or at a perfectly
conditioned ``J_p``), 0 on the limit, negative beyond it. A pose counts as inside while every normalised margin is
``>= -LIMIT_TOLERANCE`` (:data:`~hexapod_pin._checks.LIMIT_TOLERANCE`, the round-off allowance shared by every
limit check of the package: :func:`limit_bounds` gives the same rule on the raw values).

Leg interference (:mod:`hexapod_pin.kinematics.interference`, ``docs/interference.md``): the clearance of each leg to
the other legs and to both plates [m], against ``design.min_leg_clearance``; its normalised margin is ``(clearance -
min_leg_clearance) / (leg_diameter / 2)`` (1 at one leg radius of clearance beyond the limit).

A pose with a leg of exactly zero length is beyond the stroke (every design has ``leg_length_min > 0``) and its
joint angles are undefined: :func:`workspace_margins` and :func:`check_pose` raise :class:`WorkspaceError` for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._checks import LIMIT_TOLERANCE, as_array, broadcast_batch, require_design
from .._kernels.interference import leg_clearances_kernel
from .._kernels.tree import rotation_from_cardan
from ..design.hexapod import HexapodDesign
from ..errors import InputError, SingularityError, WorkspaceError
from .interference import PARTNERS, clearances_batch, interference_constants
from .inverse import (
    base_points,
    check_pose_array,
    inverse_kinematics,
    legs_kernel,
    platform_jacobian,
    scaled_jacobian,
)

#: :func:`require_in_workspace` trusts the compiled margins this far inside the accepted region (they agree with
#: :func:`workspace_margins` to round-off, about 1e-15); closer to its edge the exact check decides.
FAST_MARGIN_GUARD = 1e-9

#: Names of the limits, in the order of the ``limiting`` codes.
LIMITS = ("stroke", "u_joint", "spherical_joint", "condition", "leg_clearance")


class LegInterferenceError(WorkspaceError):
    """A leg's clearance to another leg or a plate is below ``min_leg_clearance`` (``limit = "leg_clearance"``).

    Attributes:
        partner: what the leg interferes with: another leg 0..5, 6 the base plate, 7 the platform plate
            (:data:`~hexapod_pin.kinematics.interference.PARTNERS`); the other attributes as :class:`WorkspaceError`'s.
    """

    def __init__(self, leg: int, partner: int, value: float, lower: float, index: tuple[int, ...] | None) -> None:
        super().__init__(leg, "leg_clearance", value, lower, math.inf, index, "m")
        self.partner = partner
        self.args = (f"{self.args[0]} (against the {PARTNERS[partner]})",)

    def __reduce__(self) -> tuple:  # picklable (a Dask worker sends it back): rebuilt from its fields
        return (type(self), (self.leg, self.partner, self.value, self.lower, self.index))


@dataclass(frozen=True)
class WorkspaceReport:
    """Margins to each limit for a batch ``(...)`` of poses.

    Attributes:
        b: leg lengths ``(..., 6)`` [m].
        stroke_margin: ``min(b - b_min, b_max - b)``, ``(..., 6)`` [m].
        u_joint_margin: ``u_joint_limit - max(|theta1|, |theta2|)``, ``(..., 6)`` [rad].
        spherical_joint_margin: ``spherical_joint_limit - cone angle``, ``(..., 6)`` [rad].
        condition_number: scaled ``cond(J_p)``, ``(...)``.
        leg_clearance: each leg's clearance to the other legs and both plates, ``(..., 6)`` [m], negative when they
            interfere (:func:`~hexapod_pin.kinematics.interference.leg_clearances`).
        clearance_partner: what sets it, ``(..., 6)`` int (:data:`~hexapod_pin.kinematics.interference.PARTNERS`).
        normalized: normalised margins per limit (:data:`LIMITS`' order) and leg, ``(..., 5, 6)`` (the condition row
            repeated).
        margin: the smallest normalised margin, ``(...)``.
        limiting: index into :data:`LIMITS` of the limiting constraint, ``(...)`` int.
        limiting_leg: the leg of the limiting constraint, ``(...)`` int (``-1`` for the condition number).
        inside: all normalised margins ``>= -LIMIT_TOLERANCE``, ``(...)`` bool.
    """

    b: np.ndarray
    stroke_margin: np.ndarray
    u_joint_margin: np.ndarray
    spherical_joint_margin: np.ndarray
    condition_number: np.ndarray
    leg_clearance: np.ndarray
    clearance_partner: np.ndarray
    normalized: np.ndarray
    margin: np.ndarray
    limiting: np.ndarray
    limiting_leg: np.ndarray
    inside: np.ndarray

    def limiting_names(self) -> np.ndarray:
        """Names of the limiting constraints, ``(...)`` str."""
        return np.asarray(LIMITS)[self.limiting]


def workspace_margins(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Margins of poses ``(..., 6)`` (optionally relative to a moved base) to every workspace limit.

    Raises:
        WorkspaceError: a leg of zero length (beyond the stroke; its joint angles are undefined).
    """
    try:
        legs = inverse_kinematics(design, pose, base_pose)
    except SingularityError as err:
        leg = getattr(err, "leg", None)
        if leg is None:
            raise
        raise WorkspaceError(
            leg,
            "stroke",
            0.0,
            design.leg_length_min,
            design.leg_length_max,
            err.index,
            "m",  # type: ignore[attr-defined]
        ) from err
    b = legs.b
    stroke = np.minimum(b - design.leg_length_min, design.leg_length_max - b)
    u = design.u_joint_limit - np.max(np.abs(legs.u_joint_angles), axis=-1)
    s = design.spherical_joint_limit - legs.spherical_joint_angles
    Js = scaled_jacobian(design, platform_jacobian(design, pose, base_pose, legs=legs))
    sv = np.linalg.svd(Js, compute_uv=False)
    cond = sv[..., 0] / np.maximum(sv[..., -1], np.finfo(float).tiny)
    cmax = design.max_condition_number
    half_stroke = 0.5 * (design.leg_length_max - design.leg_length_min)
    clear, partner = _clearances(design, pose, base_pose, b.shape)
    norm = np.stack(
        [
            stroke / half_stroke,
            u / design.u_joint_limit,
            s / design.spherical_joint_limit,
            np.broadcast_to(((cmax - cond) / (cmax - 1.0))[..., None], b.shape),
            (clear - design.min_leg_clearance) / (0.5 * design.leg_diameter),
        ],
        axis=-2,
    )
    flat = norm.reshape(norm.shape[:-2] + (len(LIMITS) * 6,))
    k = np.argmin(flat, axis=-1)
    limiting, leg = np.divmod(k, 6)
    leg = np.where(limiting == 3, -1, leg)
    margin = np.take_along_axis(flat, k[..., None], axis=-1)[..., 0]
    return WorkspaceReport(
        b=b,
        stroke_margin=stroke,
        u_joint_margin=u,
        spherical_joint_margin=s,
        condition_number=cond,
        leg_clearance=clear,
        clearance_partner=partner,
        normalized=norm,
        margin=margin,
        limiting=limiting,
        limiting_leg=leg,
        inside=margin >= -LIMIT_TOLERANCE,
    )


def _clearances(design: HexapodDesign, pose: object, base_pose: object | None, shape: tuple[int, ...]):
    """The leg clearances and partners ``shape = (..., 6)`` of poses already checked by :func:`inverse_kinematics`."""
    p = np.asarray(pose, dtype=float)
    pf = np.ascontiguousarray(np.broadcast_to(p, shape).reshape(-1, 6))
    if base_pose is None:
        zf = np.zeros_like(pf)
    else:
        zf = np.ascontiguousarray(np.broadcast_to(np.asarray(base_pose, dtype=float), shape).reshape(-1, 6))
    c, k = np.empty(pf.shape), np.empty(pf.shape, dtype=np.int64)
    clearances_batch(design, pf, zf, c, k)
    return c.reshape(shape), k.reshape(shape)


def check_pose(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Return the margins of poses ``(..., 6)``; raise :class:`WorkspaceError` at the first violation.

    The error names the leg (``None`` for the condition number), the limit, the value and the interval; for leg
    interference a :class:`LegInterferenceError` that also names the other leg or the plate.
    """
    rep = workspace_margins(design, pose, base_pose)
    if np.all(rep.inside):
        return rep
    bad = np.argwhere(~np.asarray(rep.inside))
    idx = tuple(int(i) for i in bad[0]) if rep.inside.ndim else ()
    lim, leg = int(rep.limiting[idx]), int(rep.limiting_leg[idx])
    batch = idx if idx else None
    if lim == 0:
        v = float(rep.b[idx + (leg,)])
        raise WorkspaceError(leg, "stroke", v, design.leg_length_min, design.leg_length_max, batch, "m")
    if lim == 1:
        legs = inverse_kinematics(design, pose, base_pose)
        ang = legs.u_joint_angles[idx + (leg,)]
        v = float(ang[np.argmax(np.abs(ang))])
        raise WorkspaceError(leg, "u_joint", v, -design.u_joint_limit, design.u_joint_limit, batch, "rad")
    if lim == 2:
        v = float(design.spherical_joint_limit - rep.spherical_joint_margin[idx + (leg,)])
        raise WorkspaceError(leg, "spherical_joint", v, 0.0, design.spherical_joint_limit, batch, "rad")
    if lim == 4:
        v = float(rep.leg_clearance[idx + (leg,)])
        raise LegInterferenceError(leg, int(rep.clearance_partner[idx + (leg,)]), v, design.min_leg_clearance, batch)
    v = float(rep.condition_number[idx])
    raise WorkspaceError(None, "condition", v, 1.0, design.max_condition_number, batch)


def limit_bounds(design: HexapodDesign) -> tuple[float, float, float, float]:
    """The accepted ranges of the raw values, with the shared round-off allowance
    (:data:`~hexapod_pin._checks.LIMIT_TOLERANCE` of each range): the leg lengths ``[b_lo, b_hi]`` [m], the largest
    U-joint angle magnitude and cone angle [rad]. The same rule as :attr:`WorkspaceReport.inside`."""
    slack = LIMIT_TOLERANCE * 0.5 * (design.leg_length_max - design.leg_length_min)
    return (
        design.leg_length_min - slack,
        design.leg_length_max + slack,
        design.u_joint_limit * (1.0 + LIMIT_TOLERANCE),
        design.spherical_joint_limit * (1.0 + LIMIT_TOLERANCE),
    )


def check_leg_lengths(design: HexapodDesign, b: object) -> np.ndarray:
    """Validate leg lengths ``(..., 6)`` [m] against the stroke (with the shared tolerance, :func:`limit_bounds`);
    raise :class:`WorkspaceError` if outside."""
    require_design(design)
    b = as_array(b, "b", (6,))
    lo, hi, _, _ = limit_bounds(design)
    bad = (b < lo) | (b > hi)
    if np.any(bad):
        pos = tuple(int(i) for i in np.argwhere(bad)[0])
        batch = pos[:-1] if len(pos) > 1 else None
        raise WorkspaceError(pos[-1], "stroke", float(b[pos]), design.leg_length_min, design.leg_length_max, batch, "m")
    return b


@dataclass(frozen=True)
class WorkspaceMap:
    """A workspace map over a grid.

    Attributes:
        axes: the grid's coordinate vectors, a dict of name -> ``(n_k,)`` [m or rad].
        poses: the poses of the grid, ``(n_1, n_2, n_3, 6)`` [m, rad].
        report: the :class:`WorkspaceReport` of all grid points (batch shape ``(n_1, n_2, n_3)``).
    """

    axes: dict[str, np.ndarray]
    poses: np.ndarray
    report: WorkspaceReport

    @property
    def inside(self) -> np.ndarray:
        """Grid points inside every limit, ``(n_1, n_2, n_3)`` bool."""
        return self.report.inside

    @property
    def limiting(self) -> np.ndarray:
        """Index into :data:`LIMITS` of the limiting constraint at each grid point."""
        return self.report.limiting


def _grid(a: object, name: str) -> np.ndarray:
    v = np.atleast_1d(as_array(a, name, ()))
    if v.ndim != 1:
        raise InputError(f"{name}: expected a scalar or a 1-D grid, got shape {v.shape}")
    return v


def position_workspace(
    design: HexapodDesign,
    x: object,
    y: object,
    z: object,
    angles: object = (0.0, 0.0, 0.0),
    base_pose: object | None = None,
) -> WorkspaceMap:
    """Map the positions ``x`` x ``y`` x ``z`` [m] (1-D grids) at fixed Cardan ``angles`` (3,) [rad]."""
    xs, ys, zs = _grid(x, "x"), _grid(y, "y"), _grid(z, "z")
    ang = as_array(angles, "angles", (3,))
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    poses = np.concatenate([np.stack([X, Y, Z], axis=-1), np.broadcast_to(ang, X.shape + (3,))], axis=-1)
    return WorkspaceMap({"x": xs, "y": ys, "z": zs}, poses, workspace_margins(design, poses, base_pose))


def orientation_workspace(
    design: HexapodDesign,
    alpha: object,
    beta: object,
    gamma: object,
    position: object,
    base_pose: object | None = None,
) -> WorkspaceMap:
    """Map the orientations ``alpha`` x ``beta`` x ``gamma`` [rad] (1-D grids) at a fixed ``position`` (3,) [m]."""
    a, b, g = _grid(alpha, "alpha"), _grid(beta, "beta"), _grid(gamma, "gamma")
    t = as_array(position, "position", (3,))
    A, B, G = np.meshgrid(a, b, g, indexing="ij")
    poses = np.concatenate([np.broadcast_to(t, A.shape + (3,)), np.stack([A, B, G], axis=-1)], axis=-1)
    return WorkspaceMap({"alpha": a, "beta": b, "gamma": g}, poses, workspace_margins(design, poses, base_pose))


def require_in_workspace(design: HexapodDesign, pose: object, base_pose: object | None = None) -> None:
    """:func:`check_pose` without the report, for the hot paths (forward kinematics, dynamics): the smallest
    normalised margin of each pose from one compiled pass (:func:`_smallest_margins`); only a pose within
    :data:`FAST_MARGIN_GUARD` of a limit, or beyond one, goes through :func:`check_pose`, which decides and names
    the limit. The decisions are those of :func:`check_pose` (a test compares the margins over the workspace
    and beyond it)."""
    require_design(design)
    p = check_pose_array(pose, "pose")
    z = None if base_pose is None else check_pose_array(base_pose, "base_pose")
    shape = p.shape if z is None else broadcast_batch(("pose", "base_pose"), (p, z)) + (6,)
    pf = np.broadcast_to(p, shape).reshape(-1, 6)
    zf = np.zeros_like(pf) if z is None else np.broadcast_to(z, shape).reshape(-1, 6)
    if np.all(smallest_margins(design, pf, zf) > FAST_MARGIN_GUARD - LIMIT_TOLERANCE):
        return
    check_pose(design, pose, base_pose)


def smallest_margins(design: HexapodDesign, pose: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
    """The smallest normalised margin (:attr:`WorkspaceReport.margin`) of poses ``(N, 6)`` with base poses
    ``(N, 6)`` in {I}, compiled; no input checks."""
    out = np.empty(pose.shape[0])
    c = np.ascontiguousarray
    radius, exclusion, plates = interference_constants(design)
    _smallest_margins(
        c(pose, dtype=float), c(base_pose, dtype=float), c(design.platform_anchors, dtype=float),
        c(design.base_anchors, dtype=float), c(design.u_joint_rotations, dtype=float),
        c(design.spherical_joint_axes, dtype=float), float(design.leg_length_min), float(design.leg_length_max),
        float(design.u_joint_limit), float(design.spherical_joint_limit), 1.0 / design.characteristic_length,
        float(design.max_condition_number), radius, exclusion, plates, float(design.min_leg_clearance),
        2.0 / design.leg_diameter, out,
    )  # fmt: skip
    return out


@njit(cache=True)
def _smallest_margins(pose, base_pose, anchors, base_anchors, R_BU, axes, b_min, b_max, u_limit, s_limit, inv_L,
                      c_max, radius, exclusion, plates, clear_min, inv_r, out) -> None:  # fmt: skip
    """:func:`workspace_margins`'s ``margin`` per pose: the legs of :func:`~hexapod_pin.kinematics.inverse.legs_kernel`,
    the leg direction in {U_i} for the U-joint angles and in {M} for the cone angle (as :func:`inverse_kinematics`),
    the scaled ``cond(J_p)`` and the leg clearances (:func:`~hexapod_pin._kernels.interference.leg_clearances_kernel`,
    with ``o_i = u_i + b_i e_i``)."""
    half_stroke = 0.5 * (b_max - b_min)
    R, R_B, u = np.empty((3, 3)), np.empty((3, 3)), np.empty((6, 3))
    b, J = np.empty(6), np.empty((6, 6))
    o, clear, partner = np.empty((6, 3)), np.empty(6), np.empty(6, dtype=np.int64)
    s1, s2, s3 = np.empty(3), np.empty(3), np.empty(3)
    for k in range(pose.shape[0]):
        rotation_from_cardan(pose[k, 3:], R)
        base_points(base_pose[k], base_anchors, R_B, u)
        legs_kernel(R, pose[k, :3], u, anchors, b, J)
        for i in range(6):
            for r in range(3):
                o[i, r] = pose[k, r] + R[r, 0] * anchors[i, 0] + R[r, 1] * anchors[i, 1] + R[r, 2] * anchors[i, 2]
        leg_clearances_kernel(u, o, R_B, base_pose[k, :3], R, pose[k, :3], radius, exclusion, plates, clear,
                              partner, s1, s2, s3)  # fmt: skip
        worst = np.inf
        for i in range(6):
            worst = min(worst, (clear[i] - clear_min) * inv_r)
            e0, e1, e2 = J[i, 0], J[i, 1], J[i, 2]
            worst = min(worst, min(b[i] - b_min, b_max - b[i]) / half_stroke)
            # the direction in {B}, then in {U_i}
            f0 = R_B[0, 0] * e0 + R_B[1, 0] * e1 + R_B[2, 0] * e2
            f1 = R_B[0, 1] * e0 + R_B[1, 1] * e1 + R_B[2, 1] * e2
            f2 = R_B[0, 2] * e0 + R_B[1, 2] * e1 + R_B[2, 2] * e2
            g0 = R_BU[i, 0, 0] * f0 + R_BU[i, 1, 0] * f1 + R_BU[i, 2, 0] * f2
            g1 = R_BU[i, 0, 1] * f0 + R_BU[i, 1, 1] * f1 + R_BU[i, 2, 1] * f2
            g2 = R_BU[i, 0, 2] * f0 + R_BU[i, 1, 2] * f1 + R_BU[i, 2, 2] * f2
            th1 = math.atan2(-g1, g2)
            th2 = math.atan2(g0, math.hypot(g1, g2))
            worst = min(worst, (u_limit - max(abs(th1), abs(th2))) / u_limit)
            # the direction in {M} against the spherical joint's axis
            m0 = R[0, 0] * e0 + R[1, 0] * e1 + R[2, 0] * e2
            m1 = R[0, 1] * e0 + R[1, 1] * e1 + R[2, 1] * e2
            m2 = R[0, 2] * e0 + R[1, 2] * e1 + R[2, 2] * e2
            a = axes[i]
            c0, c1, c2 = m1 * a[2] - m2 * a[1], m2 * a[0] - m0 * a[2], m0 * a[1] - m1 * a[0]
            sph = math.atan2(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), m0 * a[0] + m1 * a[1] + m2 * a[2])
            worst = min(worst, (s_limit - sph) / s_limit)
            for j in range(3, 6):
                J[i, j] *= inv_L
        sv = np.linalg.svd(J)[1]
        cond = sv[0] / max(sv[-1], 2.2250738585072014e-308)
        out[k] = min(worst, (c_max - cond) / (c_max - 1.0))


__all__ = [
    "LIMITS",
    "LegInterferenceError",
    "WorkspaceMap",
    "WorkspaceReport",
    "check_leg_lengths",
    "check_pose",
    "check_pose_array",
    "limit_bounds",
    "orientation_workspace",
    "position_workspace",
    "require_in_workspace",
    "smallest_margins",
    "workspace_margins",
]
