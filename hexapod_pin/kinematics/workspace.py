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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._checks import LIMIT_TOLERANCE, as_array, one_sample, require_design, writable
from .._kernels.layout import WM_B, WM_CLEAR, WM_COND, WM_MARGIN, WM_NORM, WM_S, WM_SIZE, WM_STROKE, WM_U
from .._kernels.margins import FAST_MARGIN_GUARD, margins_batch, smallest_margins_batch
from .._numbers import bounded_small
from .._row_results import RowFields, row_result
from ..design.hexapod import HexapodDesign
from ..errors import InputError, SingularityError, WorkspaceError
from ..states import accepts_states
from .interference import PARTNERS
from .inverse import (
    _poses,
    check_pose_array,
    design_constants,
    inverse_kinematics,
    refuse_zero_length,
)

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


class _OnePoseReport(RowFields, WorkspaceReport):
    """The :class:`WorkspaceReport` of one pose over the margins kernel's rows ``(f (WM_SIZE,), ints (8,))``: its
    fields are views of them (0-d for the scalars), made when first read (:mod:`hexapod_pin._row_results`)."""

    ROW_FIELDS: ClassVar[dict[str, Callable[[Any], Any]]] = {
        "b": lambda r: r[0][WM_B : WM_B + 6],
        "stroke_margin": lambda r: r[0][WM_STROKE : WM_STROKE + 6],
        "u_joint_margin": lambda r: r[0][WM_U : WM_U + 6],
        "spherical_joint_margin": lambda r: r[0][WM_S : WM_S + 6],
        "condition_number": lambda r: r[0][WM_COND, ...],
        "leg_clearance": lambda r: r[0][WM_CLEAR : WM_CLEAR + 6],
        "clearance_partner": lambda r: r[1][0:6],
        "normalized": lambda r: r[0][WM_NORM : WM_NORM + 6 * len(LIMITS)].reshape(len(LIMITS), 6),
        "margin": lambda r: r[0][WM_MARGIN, ...],
        "limiting": lambda r: r[1][6, ...],
        "limiting_leg": lambda r: r[1][7, ...],
        "inside": lambda r: np.asarray(r[0][WM_MARGIN] >= -LIMIT_TOLERANCE),
    }


@accepts_states
def workspace_margins(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Margins of poses ``(..., 6)`` (optionally relative to a moved base) to every workspace limit.

    Raises:
        WorkspaceError: a leg of zero length (beyond the stroke; its joint angles are undefined).
    """
    return _workspace_margins(design, pose, base_pose)


def _workspace_margins(design: HexapodDesign, pose: object, base_pose: object | None) -> WorkspaceReport:
    """:func:`workspace_margins` (of arrays: :func:`check_pose` calls it past its own state handling)."""
    p, z = _poses(design, pose, base_pose)
    batch = p.shape[:-1]
    f, i = _margins(design, p, z)
    if not batch:  # one pose: the report's fields are views of the kernel's rows, made when read
        return row_result(_OnePoseReport, (f[0], i[0]))  # type: ignore[return-value]
    inside = f[:, WM_MARGIN] >= -LIMIT_TOLERANCE
    v6 = batch + (6,)
    return _new(
        WorkspaceReport,
        b=f[:, WM_B : WM_B + 6].reshape(v6),
        stroke_margin=f[:, WM_STROKE : WM_STROKE + 6].reshape(v6),
        u_joint_margin=f[:, WM_U : WM_U + 6].reshape(v6),
        spherical_joint_margin=f[:, WM_S : WM_S + 6].reshape(v6),
        condition_number=f[:, WM_COND].reshape(batch),
        leg_clearance=f[:, WM_CLEAR : WM_CLEAR + 6].reshape(v6),
        clearance_partner=i[:, 0:6].reshape(v6),
        normalized=f[:, WM_NORM : WM_NORM + 6 * len(LIMITS)].reshape(batch + (len(LIMITS), 6)),
        margin=f[:, WM_MARGIN].reshape(batch),
        limiting=i[:, 6].reshape(batch),
        limiting_leg=i[:, 7].reshape(batch),
        inside=inside.reshape(batch),
    )


def _new(cls: type, **fields: object) -> object:
    """An instance of the frozen dataclass ``cls`` with these fields (every one of them), without the generated
    ``__init__``'s one ``object.__setattr__`` per field (a few microseconds of a single call)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _margins(design: HexapodDesign, p: np.ndarray, z: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The compiled margins (:func:`margins_batch`) of checked poses ``p (..., 6)`` and base poses ``z`` of the
    same shape (or ``None``): ``(N, WM_SIZE)`` floats and ``(N, 8)`` ints.

    Raises:
        WorkspaceError: a leg of zero length (beyond the stroke; its joint angles are undefined).
    """
    n = math.prod(p.shape[:-1])
    P = writable(np.ascontiguousarray(p.reshape(n, 6), dtype=float))
    Z = _NO_BASE if z is None else writable(np.ascontiguousarray(z.reshape(n, 6), dtype=float))
    f, i = np.empty((n, WM_SIZE)), np.empty((n, 8), dtype=np.int64)
    if margins_batch(P, Z, design_constants(design), f, i, False):
        b = f[:, WM_B : WM_B + 6].reshape(p.shape)
        try:
            refuse_zero_length(b)
        except SingularityError as err:
            raise WorkspaceError(
                err.leg,
                "stroke",
                0.0,
                design.leg_length_min,
                design.leg_length_max,
                err.index,
                "m",  # type: ignore[attr-defined]
            ) from err
    return f, i


_NO_BASE = np.zeros((0, 6))  # writable, as every kernel input (see _checks.writable); it has no element to write


@accepts_states
def check_pose(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Return the margins of poses ``(..., 6)``; raise :class:`WorkspaceError` at the first violation.

    The error names the leg (``None`` for the condition number), the limit, the value and the interval; for leg
    interference a :class:`LegInterferenceError` that also names the other leg or the plate.
    """
    one = _one_pose_inside(design, pose, base_pose)
    if one is not None:
        return one
    rep = _workspace_margins(design, pose, base_pose)
    if rep.inside.all():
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


def _one_pose_inside(design: object, pose: object, base_pose: object | None) -> WorkspaceReport | None:
    """:func:`check_pose` of one pose ``(6,)`` (and base pose ``(6,)``, or ``None``), each a C-contiguous
    ``float64`` array of admissible values, when it is inside: the margins in one compiled call, the report over its
    rows. ``None`` for anything else (another input, a pose outside, a leg of zero length): the full path then checks
    the inputs and names the problem."""
    if not isinstance(design, HexapodDesign):
        return None
    p = one_sample(pose)  # a pose (1, 6) keeps its batch axis: the full path
    if p is None or pose.ndim != 1 or not bounded_small(p):  # type: ignore[union-attr]
        return None
    z = _NO_BASE
    if base_pose is not None:
        zb = one_sample(base_pose)
        if zb is None or base_pose.ndim != 1 or not bounded_small(zb):  # type: ignore[union-attr]
            return None
        z = zb.reshape(1, 6)
    f, i = np.empty((1, WM_SIZE)), np.empty((1, 8), dtype=np.int64)
    if margins_batch(p.reshape(1, 6), z, design_constants(design), f, i, False):
        return None
    if not f[0, WM_MARGIN] >= -LIMIT_TOLERANCE:
        return None
    return row_result(_OnePoseReport, (f[0], i[0]))  # type: ignore[return-value]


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
    check_leg_lengths_checked(design, b)
    return b


def check_leg_lengths_checked(design: HexapodDesign, b: np.ndarray) -> None:
    """:func:`check_leg_lengths` of checked leg lengths ``b (..., 6)``: the public functions' single validation
    passes them on."""
    lo, hi, _, _ = limit_bounds(design)
    if b.size <= 6:  # one pose: Python floats (two reductions cost more than the six comparisons)
        if all(lo <= x <= hi for x in b.ravel().tolist()):
            return
    bad = (b < lo) | (b > hi)
    if np.any(bad):
        pos = tuple(int(i) for i in np.argwhere(bad)[0])
        batch = pos[:-1] if len(pos) > 1 else None
        raise WorkspaceError(pos[-1], "stroke", float(b[pos]), design.leg_length_min, design.leg_length_max, batch, "m")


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
    normalised margin of each pose from one compiled pass (:func:`margins_batch`, the same values as
    :func:`workspace_margins`); only when a pose is beyond a limit (or within :data:`FAST_MARGIN_GUARD` of one)
    does :func:`check_pose` decide and name the limit."""
    p, z = _poses(design, pose, base_pose)
    require_in_workspace_checked(design, p, z)


def require_in_workspace_checked(design: HexapodDesign, p: np.ndarray, z: np.ndarray | None) -> None:
    """:func:`require_in_workspace` of checked poses ``p (..., 6)`` and base poses ``z`` of the same shape (or
    ``None``): the public functions' single validation passes them on."""
    n = math.prod(p.shape[:-1])
    P = writable(np.ascontiguousarray(p.reshape(n, 6), dtype=float))
    Z = _NO_BASE if z is None else writable(np.ascontiguousarray(z.reshape(n, 6), dtype=float))
    if smallest_margins_batch(P, Z, design_constants(design), np.empty(n), True) > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:
        return
    check_pose(design, p, z)


def smallest_margins(design: HexapodDesign, pose: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
    """The smallest normalised margin (:attr:`WorkspaceReport.margin`) of poses ``(N, 6)`` with base poses
    ``(N, 6)`` in {I}, compiled; no input checks."""
    out = np.empty(pose.shape[0])
    P, Z = writable(np.ascontiguousarray(pose, dtype=float)), writable(np.ascontiguousarray(base_pose, dtype=float))
    smallest_margins_batch(P, Z, design_constants(design), out, False)
    return out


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
    "require_in_workspace_checked",
    "smallest_margins",
    "workspace_margins",
]
