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

from .._checks import LIMIT_TOLERANCE, as_array, require_design, writable
from .._kernels.interference import leg_clearances_kernel
from ..design.hexapod import HexapodDesign
from ..errors import InputError, SingularityError, WorkspaceError
from ..states import accepts_states
from .interference import PARTNERS, joint_centres
from .inverse import (
    DC_B_MAX,
    DC_B_MIN,
    DC_C_MAX,
    DC_CLEAR_MIN,
    DC_EXCLUSION,
    DC_HALF_DIAMETER,
    DC_INV_L,
    DC_PLATES,
    DC_RADIUS,
    DC_S_LIMIT,
    DC_U_LIMIT,
    _poses,
    check_pose_array,
    design_constants,
    inverse_kinematics,
    leg_values,
    refuse_zero_length,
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


@accepts_states
def workspace_margins(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Margins of poses ``(..., 6)`` (optionally relative to a moved base) to every workspace limit.

    Raises:
        WorkspaceError: a leg of zero length (beyond the stroke; its joint angles are undefined).
    """
    p, z = _poses(design, pose, base_pose)
    batch = p.shape[:-1]
    f, i = _margins(design, p, z)
    inside = f[:, WM_MARGIN] >= -LIMIT_TOLERANCE
    if not batch:  # one pose: views of the rows (0-d arrays for the scalars)
        f, i = f[0], i[0]
        return _new(
            WorkspaceReport,
            b=f[_WM_B : _WM_B + 6],
            stroke_margin=f[_WM_STROKE : _WM_STROKE + 6],
            u_joint_margin=f[_WM_U : _WM_U + 6],
            spherical_joint_margin=f[_WM_S : _WM_S + 6],
            condition_number=f[_WM_COND, ...],
            leg_clearance=f[_WM_CLEAR : _WM_CLEAR + 6],
            clearance_partner=i[0:6],
            normalized=f[_WM_NORM : _WM_NORM + 6 * len(LIMITS)].reshape(len(LIMITS), 6),
            margin=f[WM_MARGIN, ...],
            limiting=i[6, ...],
            limiting_leg=i[7, ...],
            inside=inside[0, ...],
        )
    v6 = batch + (6,)
    return _new(
        WorkspaceReport,
        b=f[:, _WM_B : _WM_B + 6].reshape(v6),
        stroke_margin=f[:, _WM_STROKE : _WM_STROKE + 6].reshape(v6),
        u_joint_margin=f[:, _WM_U : _WM_U + 6].reshape(v6),
        spherical_joint_margin=f[:, _WM_S : _WM_S + 6].reshape(v6),
        condition_number=f[:, _WM_COND].reshape(batch),
        leg_clearance=f[:, _WM_CLEAR : _WM_CLEAR + 6].reshape(v6),
        clearance_partner=i[:, 0:6].reshape(v6),
        normalized=f[:, _WM_NORM : _WM_NORM + 6 * len(LIMITS)].reshape(batch + (len(LIMITS), 6)),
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
        b = f[:, _WM_B : _WM_B + 6].reshape(p.shape)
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
#: Layout of one pose's float row of :func:`margins_batch`: b, the stroke, U-joint and spherical margins, the
#: clearances (6 each), the normalised margins (5 x 6, :data:`LIMITS`' order), cond, the smallest margin.
_WM_B, _WM_STROKE, _WM_U, _WM_S, _WM_CLEAR, _WM_NORM, _WM_COND, WM_MARGIN, WM_SIZE = 0, 6, 12, 18, 24, 30, 60, 61, 62


@njit(cache=True)
def condition_number6(J, W) -> float:
    """The 2-norm condition number of ``J (6, 6)``: the ratio of its largest to its smallest singular value, by
    one-sided Jacobi rotations on a copy in ``W (6, 6)`` (accurate singular values to a few ulp relative; a few
    times faster than LAPACK's ``gesdd`` on a 6 x 6 through numba). ``sigma_max / tiny`` when singular."""
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
    for _sweep in range(60):
        rotated = False
        for p in range(5):
            for q in range(p + 1, 6):
                alpha = beta = gamma = 0.0
                for r in range(6):
                    alpha += W[r, p] * W[r, p]
                    beta += W[r, q] * W[r, q]
                    gamma += W[r, p] * W[r, q]
                if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.hypot(1.0, zeta))
                c_ = 1.0 / math.sqrt(1.0 + t * t)
                s_ = c_ * t
                for r in range(6):
                    wp, wq = W[r, p], W[r, q]
                    W[r, p] = c_ * wp - s_ * wq
                    W[r, q] = s_ * wp + c_ * wq
        if not rotated:
            break
    hi, lo = 0.0, math.inf
    for c in range(6):
        acc = 0.0
        for r in range(6):
            acc += W[r, c] * W[r, c]
        sv = math.sqrt(acc)
        hi, lo = max(hi, sv), min(lo, sv)
    return hi / max(lo, 2.2250738585072014e-308)


@njit(cache=True)
def condition_bound6(J, W) -> float:
    """An upper bound on the 2-norm condition number of ``J (6, 6)``, at most 6 times it: ``||J||_F ||J^-1||_F``
    (the inverse by Gauss-Jordan elimination with partial pivoting in ``W (6, 6)``, its columns left permuted: the
    Frobenius norm does not see it), inflated by ``1e-12`` relative for round-off; ``inf`` when singular."""
    nj = 0.0
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
            nj += J[r, c] * J[r, c]
    for c in range(6):
        p, big = c, abs(W[c, c])
        for r in range(c + 1, 6):
            if abs(W[r, c]) > big:
                p, big = r, abs(W[r, c])
        if not big > 0.0:
            return math.inf
        if p != c:
            for k in range(6):
                W[c, k], W[p, k] = W[p, k], W[c, k]
        inv = 1.0 / W[c, c]
        W[c, c] = 1.0
        for k in range(6):
            W[c, k] *= inv
        for r in range(6):
            if r != c:
                f = W[r, c]
                W[r, c] = 0.0
                for k in range(6):
                    W[r, k] -= f * W[c, k]
    ni = 0.0
    for r in range(6):
        for c in range(6):
            ni += W[r, c] * W[r, c]
    return math.sqrt(nj * ni) * (1.0 + 1e-12)


@njit(cache=True)
def margins_batch(pose, base_pose, dc, f, ints, gate) -> bool:
    """:func:`workspace_margins` per pose ``(N, 6)`` (``base_pose (N, 6)``, or ``(0, 6)`` for a base at rest at
    {I}), compiled, into ``f (N, WM_SIZE)`` and ``ints (N, 8)``: the clearance partners (6), the limiting
    constraint and its leg. The legs of :func:`~hexapod_pin.kinematics.inverse.leg_values` (the inverse kinematics'
    arithmetic), ``cond`` of the scaled ``J_p`` (:func:`condition_number6`), the clearances of
    :func:`~hexapod_pin._kernels.interference.leg_clearances_kernel` on the joint centres of
    :func:`~hexapod_pin.kinematics.interference.joint_centres` (the clearance functions' arithmetic). Returns whether a
    leg has zero length (its row is then incomplete: the caller raises).

    ``gate``: only the smallest margin's comparison with :data:`FAST_MARGIN_GUARD` is wanted (the hot paths' check):
    the condition margin is then that of :func:`condition_bound6` (a lower bound on the exact one) unless that
    bound is not past the guard, when the exact value is computed; the other values are unchanged."""
    has_base = base_pose.shape[0] > 0
    R, R_B, Rc, Rc_B = np.empty((3, 3)), np.eye(3), np.empty((3, 3)), np.empty((3, 3))
    r, rho, u, o, bvec, e = (
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty((6, 3)),
    )
    uc, oc = np.empty((6, 3)), np.empty((6, 3))
    th, sph, J, W = np.empty((6, 2)), np.empty(6), np.empty((6, 6)), np.empty((6, 6))
    partner = np.empty(6, dtype=np.int64)
    s1, s2, s3 = np.empty(3), np.empty(3), np.empty(3)
    zero_base = np.zeros(6)
    anchors, base_anchors = dc[0:18].reshape((6, 3)), dc[18:36].reshape((6, 3))
    plates = dc[DC_PLATES : DC_PLATES + 6].reshape((2, 3))
    b_min, b_max, u_limit, s_limit = dc[DC_B_MIN], dc[DC_B_MAX], dc[DC_U_LIMIT], dc[DC_S_LIMIT]
    inv_L, c_max, radius, exclusion = dc[DC_INV_L], dc[DC_C_MAX], dc[DC_RADIUS], dc[DC_EXCLUSION]
    clear_min, half_d = dc[DC_CLEAR_MIN], dc[DC_HALF_DIAMETER]
    half_stroke = 0.5 * (b_max - b_min)
    zero = False
    for k in range(pose.shape[0]):
        bp = base_pose[k] if has_base else zero_base
        row = f[k]
        b = row[_WM_B : _WM_B + 6]
        if leg_values(pose[k], bp, has_base, dc, R, R_B, r, rho, u, o, bvec, b, e, th, sph):
            zero = True
            continue
        joint_centres(pose[k], bp, anchors, base_anchors, Rc, Rc_B, uc, oc)
        clear = row[_WM_CLEAR : _WM_CLEAR + 6]
        leg_clearances_kernel(uc, oc, Rc_B, bp[:3], Rc, pose[k, :3], radius, exclusion, plates, clear, partner,
                              s1, s2, s3)  # fmt: skip
        for i in range(6):
            e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
            J[i, 0], J[i, 1], J[i, 2] = e0, e1, e2
            J[i, 3] = (r[i, 1] * e2 - r[i, 2] * e1) * inv_L
            J[i, 4] = (r[i, 2] * e0 - r[i, 0] * e2) * inv_L
            J[i, 5] = (r[i, 0] * e1 - r[i, 1] * e0) * inv_L
        cond = condition_bound6(J, W) if gate else c_max
        if not (c_max - cond) / (c_max - 1.0) > FAST_MARGIN_GUARD:  # not decisive (or no gate): the exact value
            cond = condition_number6(J, W)
        row[_WM_COND] = cond
        nc = (c_max - cond) / (c_max - 1.0)
        for i in range(6):
            stroke = min(b[i] - b_min, b_max - b[i])
            um = u_limit - max(abs(th[i, 0]), abs(th[i, 1]))
            sm = s_limit - sph[i]
            row[_WM_STROKE + i], row[_WM_U + i], row[_WM_S + i] = stroke, um, sm
            row[_WM_NORM + i] = stroke / half_stroke
            row[_WM_NORM + 6 + i] = um / u_limit
            row[_WM_NORM + 12 + i] = sm / s_limit
            row[_WM_NORM + 18 + i] = nc
            row[_WM_NORM + 24 + i] = (clear[i] - clear_min) / half_d
            ints[k, i] = partner[i]
        best, at = row[_WM_NORM], 0
        for j in range(1, 30):
            if row[_WM_NORM + j] < best:
                best, at = row[_WM_NORM + j], j
        row[WM_MARGIN] = best
        ints[k, 6] = at // 6
        ints[k, 7] = -1 if at // 6 == 3 else at % 6
    return zero


@accepts_states
def check_pose(design: HexapodDesign, pose: object, base_pose: object | None = None) -> WorkspaceReport:
    """Return the margins of poses ``(..., 6)``; raise :class:`WorkspaceError` at the first violation.

    The error names the leg (``None`` for the condition number), the limit, the value and the interval; for leg
    interference a :class:`LegInterferenceError` that also names the other leg or the plate.
    """
    rep = workspace_margins(design, pose, base_pose)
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
    if _smallest_margins(P, Z, design_constants(design), np.empty(n), True) > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:
        return
    check_pose(design, p, z)


def smallest_margins(design: HexapodDesign, pose: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
    """The smallest normalised margin (:attr:`WorkspaceReport.margin`) of poses ``(N, 6)`` with base poses
    ``(N, 6)`` in {I}, compiled; no input checks."""
    out = np.empty(pose.shape[0])
    P, Z = writable(np.ascontiguousarray(pose, dtype=float)), writable(np.ascontiguousarray(base_pose, dtype=float))
    _smallest_margins(P, Z, design_constants(design), out, False)
    return out


@njit(cache=True)
def _smallest_margins(pose, base_pose, dc, out, gate) -> float:
    """``out (N,)``: :func:`margins_batch`'s smallest margin per pose, one pose at a time (no other output), NaN
    for a pose with a leg of zero length; returns the smallest of them (NaN if any is: it fails every test).
    ``gate``: as :func:`margins_batch`'s (lower bounds, for the comparison with :data:`FAST_MARGIN_GUARD` only)."""
    f, ints = np.empty((1, WM_SIZE)), np.empty((1, 8), dtype=np.int64)
    worst = math.inf
    has_base = base_pose.shape[0] > 0
    for k in range(pose.shape[0]):
        zero = margins_batch(pose[k : k + 1], base_pose[k : k + 1] if has_base else base_pose, dc, f, ints, gate)
        out[k] = math.nan if zero else f[0, WM_MARGIN]
        if not out[k] >= worst:
            worst = out[k]
    return worst


__all__ = [
    "LIMITS",
    "LegInterferenceError",
    "WorkspaceMap",
    "WorkspaceReport",
    "check_leg_lengths",
    "check_pose",
    "check_pose_array",
    "condition_number6",
    "limit_bounds",
    "orientation_workspace",
    "position_workspace",
    "require_in_workspace",
    "require_in_workspace_checked",
    "smallest_margins",
    "workspace_margins",
]
