"""One sample of the platform dynamics, compiled (:mod:`hexapod_pin.dynamics.single_call`): the checks, the
workspace gate and the tree state in one call (:func:`single_sample_state`), and after Pinocchio's ``crba`` and
``rnea`` the projections and the servo forces in another (:func:`single_sample_terms`), into one result row laid out
by ``_kernels/layout.py``'s ``SD_*``. The forward dynamics' accelerations need no row:
:func:`~hexapod_pin._kernels.projections.platform_forward`."""

from __future__ import annotations

import numpy as np
from numba import njit

from .._numbers import MAX_MAGNITUDE
from .layout import (
    CI_NQ,
    CI_NV,
    SD_COND,
    SD_F,
    SD_G,
    SD_J_P,
    SD_M,
    SD_M_B,
    SD_MOMENTS,
    SD_g,
)
from .margins import tree_gate_margin
from .projections import platform_forces_batch, platform_terms
from .tree import LEG_B, _views, tree_state_poses


@njit(cache=True, no_cfunc_wrapper=True)
def single_sample_state(pose, twist, acc, base_pose, base_twist, base_acc, check, dc, cf, ci, ws) -> float:
    """One sample's values checked (every one finite and within ``MAX_MAGNITUDE``, else ``-inf`` is returned at
    once), its tree state with zero accelerations into ``ws`` (:func:`~hexapod_pin._kernels.tree.tree_state_poses`)
    and, with ``check``, the workspace gate's smallest margin from that state
    (:func:`~hexapod_pin._kernels.margins.tree_gate_margin`). Returns the margin (``inf`` unchecked), NaN when a leg
    has zero length. A base at rest is given as zeros."""
    if _bad6(pose) or _bad6(twist) or _bad6(acc) or _bad6(base_pose) or _bad6(base_twist) or _bad6(base_acc):
        return -np.inf
    zero = np.zeros(6)
    tree_state_poses(pose, twist, zero, base_pose, base_twist, zero, cf, ci, ws)
    if check:
        return tree_gate_margin(pose, base_pose, dc, ws, ci)
    _, _, _, _, _, _, _, legs = _views(ws, ci[CI_NQ], ci[CI_NV])
    for i in range(6):
        if not legs[i, LEG_B] > 0.0:
            return np.nan
    return np.inf


@njit(cache=True, no_cfunc_wrapper=True)
def _bad6(x) -> bool:
    """Whether a value of ``x (6,)`` is NaN, infinite or beyond ``MAX_MAGNITUDE``."""
    for i in range(6):
        if not abs(x[i]) <= MAX_MAGNITUDE:
            return True
    return False


@njit(cache=True, no_cfunc_wrapper=True)
def single_sample_terms(ws, ci, M_t, h_t, g_t, gravity, A, A_B, pitch, out) -> None:
    """The platform dynamics' compiled calls (:func:`hexapod_pin.dynamics.platform.inverse_dynamics`) for one sample of
    the single-call buffer ``ws``, into ``out (SD_SIZE,)``: ``M, M_B`` (36 each), a copy of ``J_p`` (36), ``G, g, F``
    and the servo moments ``pitch F`` (6 each), the 1-norm condition number of ``J_p^T``. ``gravity (6,)``: the model's
    (``up = -gravity[:3]``, see :func:`~hexapod_pin._kernels.projections.platform_terms`)."""
    _, _, _, S_P, S_B, J_p, _, _ = _views(ws, ci[CI_NQ], ci[CI_NV])
    M, M_B = out[SD_M : SD_M + 36].reshape((6, 6)), out[SD_M_B : SD_M_B + 36].reshape((6, 6))
    J = out[SD_J_P : SD_J_P + 36].reshape((6, 6))
    G, g, F = out[SD_G : SD_G + 6], out[SD_g : SD_g + 6], out[SD_F : SD_F + 6]
    up = np.empty(3)
    for i in range(3):
        up[i] = -gravity[i]
    platform_terms(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g)
    for i in range(6):  # element loops: an array assignment compiles numba's shape-error formatting
        for j in range(6):
            J[i, j] = J_p[i, j]
    cond = out[SD_COND : SD_COND + 1]
    M3, MB3, J3 = M.reshape((1, 6, 6)), M_B.reshape((1, 6, 6)), J.reshape((1, 6, 6))
    G2, g2, F2 = G.reshape((1, 6)), g.reshape((1, 6)), F.reshape((1, 6))
    platform_forces_batch(M3, MB3, G2, g2, A.reshape((1, 6)), A_B.reshape((1, 6)), J3, F2, cond)
    for i in range(6):
        out[SD_MOMENTS + i] = pitch * F[i]
