"""The design search's measures: the position workspace on a grid, its conditioning, the paired drive and the
Pareto front (:mod:`hexapod_pin.sweeps.design_search` is the study and the command).

Workspace volume
    The constant-orientation workspace: the TCP positions at the design's home orientation (base at rest) where
    every limit of :func:`hexapod_pin.workspace.workspace_margins` holds: stroke, U-joint and spherical-joint
    angles, the scaled condition number of ``J_p`` and the legs' clearance (``min_leg_clearance``). A fixed grid
    of cubic cells of edge ``cell`` [m] covers a box that provably holds the whole workspace
    (:func:`workspace_box`); a cell counts when its centre is inside (the compiled margins,
    :func:`~hexapod_pin.workspace.smallest_margins`). The volume is the cells' count times ``cell^3`` over the
    connected part (6-neighbour cells) that holds the home position: the region the platform reaches without
    leaving the workspace. The error is a surface effect, O(cell); ``docs/sweeps.md`` gives it against finer grids.
Conditioning
    The mean of ``1 / cond`` (the scaled ``J_p``, :func:`~hexapod_pin.kinematics.scaled_jacobian`) over the cells
    of that region (every cell the same volume: the volume average).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import LIMIT_TOLERANCE
from ..design import HexapodDesign
from ..errors import InputError

#: The grid's default cell edge [m]: the reference workspace's volume within 0.04 % of the 5 mm grid's
#: (``docs/sweeps.md``; ``tests/test_design_search.py`` holds the 20 mm grid within 1 % of this one).
DEFAULT_CELL = 0.01
#: Largest grid of one design [cells]: a box this large means a cell far too small for the design.
MAX_CELLS = 4_000_000


def _cone_half_angles(design: HexapodDesign) -> tuple[float, float]:
    """The largest angle [rad] of a leg's direction from its U-joint's home axis (``|theta_1|, |theta_2| <=
    limit``: ``cos = cos(theta_1) cos(theta_2) >= cos^2(limit)``) and from its spherical joint's axis."""
    u = design.u_joint_limit * (1.0 + LIMIT_TOLERANCE)
    s = design.spherical_joint_limit * (1.0 + LIMIT_TOLERANCE)
    return math.acos(min(1.0, math.cos(u) ** 2)), s


def _sector_box(axis: np.ndarray, half_angle: float, b_lo: float, b_hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Per coordinate, the range ``(lo (3,), hi (3,))`` of ``b e`` over lengths ``b in [b_lo, b_hi]`` and unit
    vectors ``e`` within ``half_angle`` of the unit ``axis``."""
    theta = np.arccos(np.clip(axis, -1.0, 1.0))  # the axis' angle from +x_k; from -x_k it is pi - theta
    e_max = np.where(theta <= half_angle, 1.0, np.cos(np.maximum(theta - half_angle, 0.0)))
    e_min = np.where(math.pi - theta <= half_angle, -1.0, np.cos(np.minimum(theta + half_angle, math.pi)))
    hi = np.where(e_max >= 0.0, b_hi * e_max, b_lo * e_max)
    lo = np.where(e_min <= 0.0, b_hi * e_min, b_lo * e_min)
    return lo, hi


def workspace_box(design: HexapodDesign) -> tuple[np.ndarray, np.ndarray]:
    """A box ``(lo (3,), hi (3,))`` [m] in {B} that holds every TCP position at the home orientation where the
    stroke and the joint limits hold (so the whole workspace): leg ``i``'s vector ``t + R p_i - u_i = b e`` has
    ``b`` in the stroke and ``e`` within the U-joint's cone about its home direction and within the spherical
    joint's cone about ``R a_i``; the box is the intersection of those sectors' boxes, shifted by
    ``u_i - R p_i``. Empty (``lo > hi`` somewhere) if no position is possible."""
    R = design.home_rotation
    slack = LIMIT_TOLERANCE * 0.5 * (design.leg_length_max - design.leg_length_min)
    b_lo, b_hi = design.leg_length_min - slack, design.leg_length_max + slack
    cone_u, cone_s = _cone_half_angles(design)
    lo, hi = np.full(3, -np.inf), np.full(3, np.inf)
    for i in range(6):
        c = design.base_anchors[i] - R @ design.platform_anchors[i]
        for axis, phi in ((design.u_joint_rotations[i][:, 2], cone_u), (R @ design.spherical_joint_axes[i], cone_s)):
            a, b = _sector_box(axis / np.linalg.norm(axis), phi, b_lo, b_hi)
            lo, hi = np.maximum(lo, c + a), np.minimum(hi, c + b)
    return lo, hi


@dataclass(frozen=True)
class GridWorkspace:
    """The constant-orientation workspace of a design on a grid (see the module docstring).

    Attributes:
        cell: the cell edge [m].
        axes: the cell centres' coordinates per axis, ``(n_x,), (n_y,), (n_z,)`` [m] in {B}.
        inside: every limit holds at the cell centre, ``(n_x, n_y, n_z)`` bool.
        region: the connected part of ``inside`` that holds the home position, ``(n_x, n_y, n_z)`` bool.
        components: the number of connected parts of ``inside``.
        inverse_condition: ``1 / cond`` of the scaled ``J_p`` at the region's cells, ``(n_region,)``.
        boundary_share: per limit of :data:`hexapod_pin.workspace.LIMITS`, the share of the cells just outside the
            region (its 6-neighbours) that this limit excludes, ``(5,)``: what bounds the workspace.
    """

    cell: float
    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    inside: np.ndarray
    region: np.ndarray
    components: int
    inverse_condition: np.ndarray
    boundary_share: np.ndarray

    @property
    def volume(self) -> float:
        """The region's volume [m^3]: its cells' count times ``cell^3``."""
        return float(self.region.sum()) * self.cell**3

    def positions(self, mask: np.ndarray) -> np.ndarray:
        """The centres of the cells of ``mask`` ``(n_x, n_y, n_z)``, ``(n, 3)`` [m] in {B}."""
        idx = np.nonzero(mask)
        return np.stack([self.axes[k][idx[k]] for k in range(3)], axis=-1)


def _grid_axes(lo: np.ndarray, hi: np.ndarray, cell: float) -> tuple[np.ndarray, ...]:
    """Cell centres covering ``[lo, hi]`` per axis, the cells centred on the box (one more cell each side)."""
    out = []
    for a, b in zip(lo, hi, strict=True):
        n = math.ceil((b - a) / cell) + 2
        mid = 0.5 * (a + b)
        out.append(mid + cell * (np.arange(n) - 0.5 * (n - 1)))
    return tuple(out)


def grid_workspace(design: HexapodDesign, cell: float = DEFAULT_CELL) -> GridWorkspace:
    """The workspace of ``design`` on cells of edge ``cell`` [m] (module docstring), batched and compiled.

    Raises:
        InputError: ``cell`` not a positive number, or a grid beyond :data:`MAX_CELLS` cells.
    """
    from scipy import ndimage

    from ..kinematics import leg_lengths_and_jacobian, scaled_jacobian
    from ..workspace import LIMITS, limit_bounds, smallest_margins, workspace_margins

    if isinstance(cell, bool) or not isinstance(cell, (int, float)) or not math.isfinite(cell) or cell <= 0:
        raise InputError(f"cell: expected a cell edge > 0 [m], got {cell!r:.60}")
    lo, hi = workspace_box(design)
    home = design.home_pose
    lo, hi = np.minimum(lo, home[:3]), np.maximum(hi, home[:3])  # an empty box still holds home (then nothing)
    axes = _grid_axes(lo, hi, float(cell))
    shape = tuple(a.size for a in axes)
    if math.prod(shape) > MAX_CELLS:
        raise InputError(f"cell = {cell}: the workspace box needs {math.prod(shape)} cells (> {MAX_CELLS})")
    X = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    poses = np.concatenate([X, np.broadcast_to(home[3:], X.shape)], axis=-1)
    # the stroke first (cheap, compiled), then every limit where the stroke holds (the same rule, limit_bounds)
    b, _ = leg_lengths_and_jacobian(design, poses)
    b_lo, b_hi, _, _ = limit_bounds(design)
    maybe = np.flatnonzero(np.all((b >= b_lo) & (b <= b_hi), axis=1))
    inside = np.zeros(poses.shape[0], dtype=bool)
    inside[maybe] = smallest_margins(design, poses[maybe], np.zeros((maybe.size, 6))) >= -LIMIT_TOLERANCE
    inside = inside.reshape(shape)
    labels, count = ndimage.label(inside)
    at = tuple(int(np.argmin(np.abs(axes[k] - home[k]))) for k in range(3))
    region = np.zeros(shape, dtype=bool)
    if count:
        lab = labels[at]
        if lab == 0:  # the home cell's centre is outside: the part of the nearest inside cell
            idx = np.argwhere(inside)
            lab = labels[tuple(idx[np.argmin(np.sum((idx - np.array(at)) ** 2, axis=1))])]
        region = labels == lab
    # Conditioning over the region, and what bounds it: the limiting constraint of the cells just outside
    idx = np.nonzero(region.reshape(-1))[0]
    inv_cond = np.empty(0)
    if idx.size:
        _, J = leg_lengths_and_jacobian(design, poses[idx])
        sv = np.linalg.svd(scaled_jacobian(design, J), compute_uv=False)
        inv_cond = sv[:, -1] / sv[:, 0]
    shell = (ndimage.binary_dilation(region) & ~inside).reshape(-1)
    share = np.zeros(len(LIMITS))
    if shell.any():
        rep = workspace_margins(design, poses[shell])
        share = np.bincount(rep.limiting, minlength=len(LIMITS)) / shell.sum()
    return GridWorkspace(float(cell), axes, inside, region, int(count), inv_cond, share)


# ------------------------------------------------------------------------------------------- the paired drive
#: The reference drive (``hexapod_pin.reference_design``): a 32 mm lead and the motor matched to it.
REFERENCE_LEAD = 0.032
#: The fastest rated speed of a servo motor of this class [rad/s] (6000 rpm).
MAX_RATED_SPEED = 6000.0 * math.pi / 30.0


def paired_drive(lead: float, reference: HexapodDesign | None = None) -> dict[str, float]:
    """The design fields of a ball screw of ``lead`` [m/rev] with its motor, as ``design.*`` overrides.

    The motor is the one of the reference's family that keeps the reference drive's leg ratings: its torques scale
    with the lead (the same leg force ``T / P``); its rated speed scales with ``1 / lead`` (the same leg speed
    ``P w``) up to :data:`MAX_RATED_SPEED`; its rotor inertia scales with its torque (the same flange, a stack
    length in proportion). The screw (32 mm diameter, the same mass) and the coupling stay: the spindle's axial
    inertia is theirs plus the rotor's. The reference lead gives the reference design's values.

    Raises:
        InputError: ``lead`` outside ``(0, 0.1]`` m/rev.
    """
    from ..reference_design import RATED_SPEED, ROTOR_INERTIA

    if isinstance(lead, bool) or not isinstance(lead, (int, float)) or not 0.0 < lead <= 0.1:
        raise InputError(f"lead: expected a ball-screw lead in (0, 0.1] m/rev, got {lead!r:.60}")
    ref = reference if reference is not None else HexapodDesign.default()
    k = lead / REFERENCE_LEAD
    screw_and_coupling = ref.spindle_inertia - ROTOR_INERTIA
    return {
        "design.screw_lead": float(lead),
        "design.motor_torque_continuous": ref.motor_torque_continuous * k,
        "design.motor_torque_peak": ref.motor_torque_peak * k,
        "design.motor_speed_max": min(RATED_SPEED / k, MAX_RATED_SPEED),
        "design.spindle.inertia[2][2]": screw_and_coupling + ROTOR_INERTIA * k,
    }


# ----------------------------------------------------------------------------------------------- Pareto front
def _as_objectives(values: object, name: str = "values") -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.ndim != 2 or v.shape[1] == 0:
        raise InputError(f"{name}: expected objectives of shape (n, m), got {v.shape}")
    return v


def dominated_by(values: object, other: object) -> np.ndarray:
    """Whether each row of ``values (n, m)`` is dominated by the point ``other (m,)``, all objectives to
    maximise: ``other >= row`` everywhere and ``>`` somewhere, ``(n,)`` bool (False where a value is NaN)."""
    v = _as_objectives(values)
    o = np.asarray(other, dtype=float)
    return np.all(o >= v, axis=1) & np.any(o > v, axis=1)


def dominates(values: object, other: object) -> np.ndarray:
    """Whether each row of ``values (n, m)`` dominates the point ``other (m,)`` (objectives to maximise), ``(n,)``
    bool (False where a value is NaN)."""
    v = _as_objectives(values)
    o = np.asarray(other, dtype=float)
    return np.all(v >= o, axis=1) & np.any(v > o, axis=1)


def pareto_front(values: object, block: int = 2_000_000) -> np.ndarray:
    """The non-dominated rows of ``values (n, m)``, every objective to maximise: ``(n,)`` bool. Rows with a NaN
    take no part (neither on the front nor dominating). Vectorised by blocks of rows against all rows (about
    ``block`` comparisons of ``m`` values at a time)."""
    v = _as_objectives(values)
    ok = np.all(np.isfinite(v), axis=1)
    w = v[ok]
    n = w.shape[0]
    front = np.zeros(n, dtype=bool)
    step = max(1, block // max(n, 1))
    for s in range(0, n, step):
        c = w[s : s + step, None, :]  # (k, 1, m) candidates against (1, n, m) all
        geq = np.all(w[None] >= c, axis=-1)
        gt = np.any(w[None] > c, axis=-1)
        front[s : s + step] = ~np.any(geq & gt, axis=1)
    out = np.zeros(v.shape[0], dtype=bool)
    out[np.flatnonzero(ok)] = front
    return out
