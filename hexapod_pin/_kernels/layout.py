"""The packed arrays the compiled kernels share, every offset named in one place.

A numba call costs about 85 ns per argument, so the real-time entry points take a model's constants packed into
two arrays (:func:`pack_constants`, called once per model by :class:`~hexapod_pin.model.hexapod_model.HexapodModel`)
and the time-varying base state in a third; the kernels read them through the offsets below, and nothing outside
``_kernels/`` indexes them.

- ``cf`` (float64, :data:`CF_SIZE`): the design's geometry.
- ``ci`` (int64, :data:`CI_SIZE` and then the mass-matrix pattern): the tree's coordinate indices and sizes.
- ``base`` (float64, :data:`BASE_SIZE`): the base's rotation, position, twist and acceleration, all in {I}.

- ``ws`` (float64, :func:`workspace_offsets`; :func:`workspace_layout` names its blocks for Python): one tree
  state, every output of the tree-state kernel: ``q (nq)``, ``v, a (nv)``, ``S_P, S_B (nv x 6)``, ``J_p, J_B
  (36)``, ``legs (6 x LEG_COLUMNS)``, ``R, R_B (9 each)``.

The plant's RK4 buffer ``rk`` is laid out by :mod:`hexapod_pin._kernels.plant_step`'s ``RK_*``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

# cf: the design's geometry
CF_PLATFORM_ANCHORS = 0  #: o_i in {M}, (6, 3) [m]
CF_BASE_ANCHORS = 18  #: u_i in {B}, (6, 3) [m]
CF_U_JOINT_ROTATIONS = 36  #: R_BU_i, the U-joints' mounting rotations in {B}, (6, 3, 3)
CF_SPHERICAL_AXES = 90  #: the spherical joints' cone axes in {M}, (6, 3)
CF_LEG_LENGTH_MIN = 108  #: b_min [m]
CF_STROKE_SCALE = 109  #: tree coordinate per metre of stroke (1 / P for the helical spindle, else 1)
CF_SIZE = 110

# ci: the tree's coordinates
CI_LEG_Q = 0  #: each leg's (theta1, theta2, stroke) entries of q, (6, 3)
CI_LEG_V = 18  #: the same in v, (6, 3)
CI_PLATFORM_Q = 36  #: the platform free-flyer's first entry of q
CI_PLATFORM_V = 37  #: ... and of v
CI_BASE_Q = 38  #: the base free-flyer's first entry of q (-1: a fixed base)
CI_BASE_V = 39  #: ... and of v
CI_HELICAL = 40  #: 1 for the helical spindle model
CI_NQ = 41  #: nq
CI_NV = 42  #: nv
CI_SIZE = 43  #: after it: the mass-matrix pattern (``hexapod_pin._kernels.projections.mass_times``)

# base: the base state
BASE_R = 0  #: R_B, (3, 3) row-major
BASE_T = 9  #: t_B [m]
BASE_V = 12  #: V_B = [t_dot; omega] (6,)
BASE_A = 18  #: A_B = [t_ddot; omega_dot] (6,)
BASE_SIZE = 24


@njit(cache=True, no_cfunc_wrapper=True)
def geometry(cf: np.ndarray) -> tuple:
    """Views of ``cf``: platform anchors ``(6, 3)``, base anchors ``(6, 3)``, U-joint rotations ``(6, 3, 3)``,
    spherical axes ``(6, 3)``, ``b_min`` and the stroke scale."""
    return (
        cf[CF_PLATFORM_ANCHORS:CF_BASE_ANCHORS].reshape((6, 3)),
        cf[CF_BASE_ANCHORS:CF_U_JOINT_ROTATIONS].reshape((6, 3)),
        cf[CF_U_JOINT_ROTATIONS:CF_SPHERICAL_AXES].reshape((6, 3, 3)),
        cf[CF_SPHERICAL_AXES:CF_LEG_LENGTH_MIN].reshape((6, 3)),
        cf[CF_LEG_LENGTH_MIN],
        cf[CF_STROKE_SCALE],
    )


@njit(cache=True, no_cfunc_wrapper=True)
def indices(ci: np.ndarray) -> tuple:
    """Of ``ci``: the helical flag, the legs' entries of ``q`` and ``v`` ``(6, 3)``, and the platform's and the
    base's first entries of ``q`` and ``v`` (``pq, pv, bq, bv``)."""
    return (
        ci[CI_HELICAL] != 0,
        ci[CI_LEG_Q:CI_LEG_V].reshape((6, 3)),
        ci[CI_LEG_V:CI_PLATFORM_Q].reshape((6, 3)),
        ci[CI_PLATFORM_Q],
        ci[CI_PLATFORM_V],
        ci[CI_BASE_Q],
        ci[CI_BASE_V],
    )


@njit(cache=True, no_cfunc_wrapper=True)
def base_state(base: np.ndarray) -> tuple:
    """Views of ``base``: ``R_B (3, 3)``, ``t_B``, ``V_B``, ``A_B``."""
    return base[BASE_R:BASE_T].reshape((3, 3)), base[BASE_T:BASE_V], base[BASE_V:BASE_A], base[BASE_A:BASE_SIZE]


#: Columns of the per-leg block ``legs`` of ``ws`` (``hexapod_pin._kernels.tree.LEG_*`` names them).
LEG_COLUMNS = 5


@njit(cache=True, no_cfunc_wrapper=True)
def workspace_offsets(nq: int, nv: int) -> tuple:
    """Start of each block of ``ws``: q, v, a, S_P, S_B, J_p, J_B, legs, R, R_B, and the total size."""
    o_v = nq
    o_a = o_v + nv
    o_sp = o_a + nv
    o_sb = o_sp + 6 * nv
    o_jp = o_sb + 6 * nv
    o_jb = o_jp + 36
    o_legs = o_jb + 36
    o_r = o_legs + 6 * LEG_COLUMNS
    o_rb = o_r + 9
    return 0, o_v, o_a, o_sp, o_sb, o_jp, o_jb, o_legs, o_r, o_rb, o_rb + 9


class WorkspaceLayout(NamedTuple):
    """Where each block of the workspace ``ws`` lies (slices into it), and its size."""

    q: slice
    v: slice
    a: slice
    S_P: slice
    S_B: slice
    J_p: slice
    J_B: slice
    legs: slice
    R: slice
    R_B: slice
    size: int


def workspace_layout(nq: int, nv: int) -> WorkspaceLayout:
    """The blocks of ``ws`` for a tree of ``nq`` coordinates and ``nv`` velocities."""
    o = workspace_offsets(nq, nv)
    return WorkspaceLayout(*(slice(o[k], o[k + 1]) for k in range(len(o) - 1)), size=o[-1])


class TreeConstants(NamedTuple):
    """A model's constants, unpacked, in the order of the batch kernels' arguments."""

    platform_anchors: np.ndarray  #: (6, 3) [m] in {M}
    base_anchors: np.ndarray  #: (6, 3) [m] in {B}
    u_joint_rotations: np.ndarray  #: (6, 3, 3)
    spherical_axes: np.ndarray  #: (6, 3)
    leg_length_min: float  #: [m]
    stroke_scale: float
    helical: bool
    leg_q: np.ndarray  #: (6, 3) int64
    leg_v: np.ndarray  #: (6, 3) int64
    platform_q: int
    platform_v: int
    base_q: int  #: -1 for a fixed base
    base_v: int  #: -1 for a fixed base


def pack_constants(c: TreeConstants, nq: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """``cf (CF_SIZE,)`` and ``ci (CI_SIZE,)`` of the constants ``c`` and the tree's sizes."""
    cf = np.empty(CF_SIZE)
    cf[CF_PLATFORM_ANCHORS:CF_BASE_ANCHORS] = c.platform_anchors.ravel()
    cf[CF_BASE_ANCHORS:CF_U_JOINT_ROTATIONS] = c.base_anchors.ravel()
    cf[CF_U_JOINT_ROTATIONS:CF_SPHERICAL_AXES] = c.u_joint_rotations.ravel()
    cf[CF_SPHERICAL_AXES:CF_LEG_LENGTH_MIN] = c.spherical_axes.ravel()
    cf[CF_LEG_LENGTH_MIN], cf[CF_STROKE_SCALE] = c.leg_length_min, c.stroke_scale
    ci = np.empty(CI_SIZE, dtype=np.int64)
    ci[CI_LEG_Q:CI_LEG_V] = c.leg_q.ravel()
    ci[CI_LEG_V:CI_PLATFORM_Q] = c.leg_v.ravel()
    ci[CI_PLATFORM_Q], ci[CI_PLATFORM_V], ci[CI_BASE_Q], ci[CI_BASE_V] = c.platform_q, c.platform_v, c.base_q, c.base_v
    ci[CI_HELICAL], ci[CI_NQ], ci[CI_NV] = int(c.helical), nq, nv
    return cf, ci


# dc: the kinematics' packed design constants (:func:`hexapod_pin.kinematics.inverse.design_constants`), float:
# platform anchors (18), base anchors (18), R_BU (54), spherical axes (18), then the scalars at these offsets.
DC_PLATFORM_ANCHORS, DC_BASE_ANCHORS, DC_U_JOINT_ROTATIONS, DC_SPHERICAL_AXES = 0, 18, 36, 90  # (6, 3), (6, 3, 3)
DC_B_MIN, DC_B_MAX, DC_U_LIMIT, DC_S_LIMIT, DC_INV_L, DC_C_MAX = 108, 109, 110, 111, 112, 113
DC_RADIUS, DC_EXCLUSION, DC_PLATES, DC_CLEAR_MIN, DC_HALF_DIAMETER, DC_PITCH = 114, 115, 116, 122, 123, 124
DC_SIZE = 125

# One pose's float row of the workspace margins (hexapod_pin._kernels.margins.margins_batch): b, the stroke,
# U-joint and spherical margins, the clearances (6 each), the normalised margins (5 x 6, in
# hexapod_pin.kinematics.workspace.LIMITS' order), cond, the smallest margin.
WM_B, WM_STROKE, WM_U, WM_S, WM_CLEAR, WM_NORM, WM_COND, WM_MARGIN, WM_SIZE = 0, 6, 12, 18, 24, 30, 60, 61, 62

# The single-sample dynamics' result row (hexapod_pin._kernels.single_sample): M, M_B, a copy of J_p (6 x 6 each),
# G, g, F, the servo moments (6 each), the 1-norm condition number of J_p^T.
SD_M, SD_M_B, SD_J_P, SD_G, SD_g, SD_F, SD_MOMENTS, SD_COND, SD_SIZE = 0, 36, 72, 108, 114, 120, 126, 132, 133
#: For Python: the row's blocks by the :class:`~hexapod_pin.dynamics.result.DynamicsResult` field each holds, as
#: ``(slice, shape)`` with a batch axis of one.
SD_FIELDS = {
    "F": (slice(SD_F, SD_F + 6), (1, 6)),
    "servo_moments": (slice(SD_MOMENTS, SD_MOMENTS + 6), (1, 6)),
    "M": (slice(SD_M, SD_M + 36), (1, 6, 6)),
    "M_B": (slice(SD_M_B, SD_M_B + 36), (1, 6, 6)),
    "G": (slice(SD_G, SD_G + 6), (1, 6)),
    "g": (slice(SD_g, SD_g + 6), (1, 6)),
    "J_p": (slice(SD_J_P, SD_J_P + 36), (1, 6, 6)),
}
