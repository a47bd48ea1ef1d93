"""Workspace limits: stroke, U-joint and spherical-joint angles, and the conditioning of ``J_p``.

:func:`workspace_margins` reports, for a batch of poses, the margin to every limit and which one limits;
:func:`check_pose` raises :class:`~hexapod_pin.errors.WorkspaceError` naming the leg and the limit;
:func:`position_workspace` and :func:`orientation_workspace` map a grid.

Normalised margins make the limits comparable: 1 at the middle of the allowed range (or at a perfectly
conditioned ``J_p``), 0 on the limit, negative beyond it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_array
from .design import HexapodDesign
from .errors import InputError, WorkspaceError
from .kinematics import check_pose_array, inverse_kinematics, platform_jacobian, scaled_jacobian

#: Names of the limits, in the order of the ``limiting`` codes.
LIMITS = ("stroke", "u_joint", "spherical_joint", "condition")


@dataclass(frozen=True)
class WorkspaceReport:
    """Margins to each limit for a batch ``(...)`` of poses.

    Attributes:
        b: leg lengths ``(..., 6)`` [m].
        stroke_margin: ``min(b - b_min, b_max - b)``, ``(..., 6)`` [m].
        u_joint_margin: ``u_joint_limit - max(|theta1|, |theta2|)``, ``(..., 6)`` [rad].
        spherical_joint_margin: ``spherical_joint_limit - cone angle``, ``(..., 6)`` [rad].
        condition_number: scaled ``cond(J_p)``, ``(...)``.
        normalized: normalised margins per limit and leg, ``(..., 4, 6)`` (the condition row repeated).
        margin: the smallest normalised margin, ``(...)``.
        limiting: index into :data:`LIMITS` of the limiting constraint, ``(...)`` int.
        limiting_leg: the leg of the limiting constraint, ``(...)`` int (``-1`` for the condition number).
        inside: all margins >= 0, ``(...)`` bool.
    """

    b: np.ndarray
    stroke_margin: np.ndarray
    u_joint_margin: np.ndarray
    spherical_joint_margin: np.ndarray
    condition_number: np.ndarray
    normalized: np.ndarray
    margin: np.ndarray
    limiting: np.ndarray
    limiting_leg: np.ndarray
    inside: np.ndarray

    def limiting_names(self) -> np.ndarray:
        """Names of the limiting constraints, ``(...)`` str."""
        return np.asarray(LIMITS)[self.limiting]


def workspace_margins(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Margins of poses ``(..., 6)`` (optionally relative to a moved base) to every workspace limit."""
    legs = inverse_kinematics(design, pose, base_pose)
    b = legs.b
    stroke = np.minimum(b - design.leg_length_min, design.leg_length_max - b)
    u = design.u_joint_limit - np.max(np.abs(legs.u_joint_angles), axis=-1)
    s = design.spherical_joint_limit - legs.spherical_joint_angles
    Js = scaled_jacobian(design, platform_jacobian(design, pose, base_pose, legs=legs))
    sv = np.linalg.svd(Js, compute_uv=False)
    cond = sv[..., 0] / np.maximum(sv[..., -1], np.finfo(float).tiny)
    cmax = design.max_condition_number
    half_stroke = 0.5 * (design.leg_length_max - design.leg_length_min)
    norm = np.stack(
        [
            stroke / half_stroke,
            u / design.u_joint_limit,
            s / design.spherical_joint_limit,
            np.broadcast_to(((cmax - cond) / (cmax - 1.0))[..., None], b.shape),
        ],
        axis=-2,
    )
    flat = norm.reshape(norm.shape[:-2] + (-1,))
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
        normalized=norm,
        margin=margin,
        limiting=limiting,
        limiting_leg=leg,
        inside=margin >= 0.0,
    )


def check_pose(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Return the margins of poses ``(..., 6)``; raise :class:`WorkspaceError` at the first violation.

    The error names the leg (``None`` for the condition number), the limit, the value and the interval.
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
    v = float(rep.condition_number[idx])
    raise WorkspaceError(None, "condition", v, 1.0, design.max_condition_number, batch)


def check_leg_lengths(design: HexapodDesign, b: object) -> np.ndarray:
    """Validate leg lengths ``(..., 6)`` [m] against the stroke; raise :class:`WorkspaceError` if outside."""
    b = as_array(b, "b", (6,))
    bad = (b < design.leg_length_min) | (b > design.leg_length_max)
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


__all__ = [
    "LIMITS",
    "WorkspaceMap",
    "WorkspaceReport",
    "check_leg_lengths",
    "check_pose",
    "check_pose_array",
    "orientation_workspace",
    "position_workspace",
    "workspace_margins",
]
