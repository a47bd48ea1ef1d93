"""One sample of the platform dynamics, validated once and computed once (issue 12): the checks, the workspace gate
and the tree state in one compiled call, then Pinocchio's ``crba`` and ``rnea`` and one compiled projection; the
same values as the batched path of :mod:`hexapod_pin.dynamics.platform` (bit for bit for the forward dynamics)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple

import numpy as np
import pinocchio as pin

from .._checks import LIMIT_TOLERANCE, one_sample
from .._kernels.layout import SD_COND, SD_FIELDS, SD_G, SD_J_P, SD_SIZE
from .._kernels.margins import FAST_MARGIN_GUARD
from .._kernels.single_sample import single_sample_state, single_sample_terms
from .._row_results import RowFields, row_result
from ..kinematics.inverse import design_constants, refuse_zero_length
from ..kinematics.singularity import PARALLEL_SINGULAR_COND
from ..kinematics.workspace import check_pose
from ..model.hexapod_model import HexapodModel
from ..model.sample_state import SampleState
from .result import (
    _ZERO_1,
    _ZERO_6,
    DynamicsResult,
    _check_singular,
    _contiguous,
    _new,
    _States,
)


def _state_1(
    hm: HexapodModel, p: np.ndarray, V: np.ndarray, z: np.ndarray | None, Vb: np.ndarray, check_workspace: bool
) -> _States:
    """:func:`_state` of one checked sample ``(1, 6)``: the workspace margin and the tree state in one compiled call
    (:func:`~hexapod_pin._kernels.single_sample.single_sample_state`) into the model's single-call buffer; ``J_p`` and
    the tree state are views of it, valid until the next single call on this model (the callers copy what they
    return)."""
    ss = hm.single_call_state
    c = _contiguous
    zz = _ZERO_1 if z is None else z
    m = single_sample_state(c(p[0]), c(V[0]), _ZERO_6, c(zz[0]), c(Vb[0]), _ZERO_6, bool(check_workspace),
                            design_constants(hm.design), hm.cf, hm.ci, ss.ws)  # fmt: skip
    if not m > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:  # near or beyond a limit, or a leg of zero length
        if check_workspace:
            check_pose(hm.design, p, z)  # decides and names the limit (as require_in_workspace)
        b = ss.legs[:, 0]
        if not b.min() > 0.0:
            refuse_zero_length(b[None])  # its direction is undefined: the kernel's rows are NaN
    return _new(_States, q=ss.q[None], v=ss.v[None], c=ss.a[None], S_P=ss.S_P[None], S_B=ss.S_B[None],
                J_p=ss.J_p[None])  # fmt: skip


def _fast_state(
    hm: HexapodModel,
    pose: object,
    twist: object,
    acc: object | None,
    base_pose: object | None,
    base_twist: object | None,
    base_acc: object | None,
    check_workspace: bool,
) -> FastSample | None:
    """The single-sample state (the model's single-call buffer), with ``acc`` and ``base_acc`` as checked ``(6,)``
    arrays (zeros when absent), when every input given is a contiguous ``float64``
    array ``(6,)`` or ``(1, 6)`` (:func:`~hexapod_pin._checks.one_sample`; a read-only one is copied) and the model
    takes the base motion given: one compiled call checks the values, the workspace and builds the tree state
    (:func:`~hexapod_pin._kernels.single_sample.single_sample_state`). ``None`` for anything else, or for a bad
    value: the caller's checks, in their order, then name the problem. ``acc`` and ``base_acc`` are only checked (the
    tree state has zero accelerations)."""
    pose, twist = one_sample(pose), one_sample(twist)
    if pose is None or twist is None:
        return None
    z6 = _ZERO_6
    acc = z6 if acc is None else one_sample(acc)
    moving = base_pose is not None
    base_pose = z6 if base_pose is None else one_sample(base_pose)
    base_twist = z6 if base_twist is None else one_sample(base_twist)
    base_acc = z6 if base_acc is None else one_sample(base_acc)
    if acc is None or base_pose is None or base_twist is None or base_acc is None:
        return None
    if not hm.moving_base and not (base_pose is z6 and base_twist is z6 and base_acc is z6):
        return None
    ss = hm.single_call_state
    m = single_sample_state(pose, twist, acc, base_pose, base_twist, base_acc, bool(check_workspace),
                            design_constants(hm.design), hm.cf, hm.ci, ss.ws)  # fmt: skip
    if not m > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:  # a bad value, near or beyond a limit, or a zero-length leg
        if m == -np.inf:
            return None
        if check_workspace:
            check_pose(hm.design, pose.reshape(1, 6), base_pose.reshape(1, 6) if moving else None)
        b = ss.legs[:, 0]
        if not b.min() > 0.0:
            refuse_zero_length(b[None])
    return FastSample(ss, acc, base_acc)


class FastSample(NamedTuple):
    """:func:`_fast_state`'s result: the single-call buffer and the checked accelerations ``(6,)`` (C-contiguous,
    writable; zeros when absent) that the callers pass on to the compiled calls."""

    state: SampleState
    acc: np.ndarray
    base_acc: np.ndarray


def _result_1(hm: HexapodModel, ss: SampleState, A: np.ndarray, Ab: np.ndarray) -> DynamicsResult:
    """:func:`_result` of one sample in the single-call buffer ``ss`` (:func:`_state_1`, :func:`_fast_state`;
    ``A``, ``Ab``: C-contiguous writable ``(6,)``, zeros when absent): the same calls (``crba``, ``rnea``, the
    compiled projections and forces), without the batch's loops and chunks; the single-sample inverse and platform
    dynamics' one path; the result's fields are views of the row, made when first read."""
    M_t, h_t, g_t, gravity = _tree_terms_1(hm, ss)
    sd = np.empty(SD_SIZE)
    single_sample_terms(ss.ws, hm.ci, M_t, h_t, g_t, gravity, A, Ab, hm.design.pitch, sd)
    if not 6.0 * sd[SD_COND] < PARALLEL_SINGULAR_COND:
        _check_singular(sd[SD_COND:SD_SIZE], sd[SD_J_P:SD_G].reshape(1, 6, 6))
    return row_result(_OneSampleResult, sd)  # type: ignore[return-value]


def _block(part: slice, shape: tuple[int, ...]) -> Callable[[np.ndarray], np.ndarray]:
    """The view of a row's block ``part`` with ``shape``."""
    return lambda sd: sd[part].reshape(shape)


class _OneSampleResult(RowFields, DynamicsResult):
    """The :class:`DynamicsResult` of one sample over its compiled row ``sd (SD_SIZE,)``: its fields are views of it
    with the batch axis of one (``_kernels/layout.py``'s ``SD_FIELDS``), made when first read
    (:mod:`hexapod_pin._row_results`)."""

    ROW_FIELDS: ClassVar[dict[str, Callable[[Any], Any]]] = {name: _block(*spec) for name, spec in SD_FIELDS.items()}


def _tree_terms_1(hm: HexapodModel, ss: SampleState) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio's calls for one sample of the single-call buffer ``ss``: ``M_t = crba(q)``, ``h_t = rnea(q, v,
    c)``, ``g_t`` (empty with a moving base and a linear gravity field, see
    :func:`~hexapod_pin._kernels.projections.platform_terms`) and the model's gravity vector, read now."""
    m, d = hm.model, hm.data
    q = ss.q
    gravity = m.gravity.vector  # read now (see _gravity_shortcut)
    M_t = pin.crba(m, d, q, hm.crba_convention)
    h_t = pin.rnea(m, d, q, ss.v, ss.a)
    if hm.moving_base and not (gravity[3] or gravity[4] or gravity[5]):
        return M_t, h_t, _NO_GRAVITY_1, gravity  # a moving base needs no gravity call (platform_terms)
    return M_t, h_t, pin.computeGeneralizedGravity(m, d, q), gravity


_NO_GRAVITY_1 = np.zeros(0)
