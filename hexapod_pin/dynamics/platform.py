"""Platform-coordinate dynamics from Pinocchio's CRBA and RNEA, projected through the loop closures.

With the tree velocities ``v = S_P V + S_B V_B`` and accelerations ``a = S_P A + S_B A_B + c``
(:meth:`hexapod_pin.model.hexapod_model.HexapodModel.tree_state`; ``c`` is the drift for ``A = A_B = 0``), the principle
of virtual power projects the tree's equations ``M_t a + h_t = tau + K^T lambda`` onto the platform twist with ``S_P^T``
(``K S_P = 0`` removes the closure forces, and the servo moments enter as ``S_P^T tau = J_p^T F``):

    J_p^T F = M(q, z) A + M_B(q, z) A_B + G(q, V, z, V_B) + g(q, z)            (paper, eqs. 2, 3, 7)

    M   = S_P^T M_t S_P                          mass matrix on A = [t_ddot; omega_dot] in {I}
    M_B = S_P^T M_t S_B                          coupling to the base acceleration A_B (eq. 2's "M z_ddot")
    G   = S_P^T (rnea(q, v, c) - rnea(q, 0, 0))  centrifugal, Coriolis and gyroscopic terms
    g   = S_P^T rnea(q, 0, 0)                    gravity

``F`` are the servo forces (the paper's ``F_servo``) and ``P F`` the servo (spindle) moments, ``P`` the pitch.
The paper's eq. (7) writes one ``M`` for both accelerations; here the two differ (the legs' inertia couples
differently to the base than to the platform), so ``M_B`` is kept separate.

All functions take batches ``(N, 6)`` (or single samples ``(6,)``): the tree states come from the compiled
closed-form kernel (:mod:`hexapod_pin._kernels.tree`) in one call; then each sample costs one ``crba`` (a Python
loop), the whole batch's ``rnea`` is one ``rneaInParallel`` call, and the projections and servo forces are compiled
(:mod:`hexapod_pin._kernels.projections`). With a moving base, gravity needs no call of its own (see
:func:`~hexapod_pin._kernels.projections.platform_terms`). :class:`SampleDynamics` is the single-sample path of the
real-time loops (controller, plant): no checks but shapes, reused buffers, one ``rnea`` for an inverse dynamics.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from .._checks import LIMIT_TOLERANCE, MAX_MAGNITUDE
from .._kernels.layout import CI_NQ, CI_NV
from .._kernels.linalg6 import lu_factor6, lu_solve6
from .._kernels.projections import platform_forces_batch, platform_terms, platform_terms_batch
from .._kernels.tree import _views, tree_state_poses
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError, SingularityError
from ..kinematics.inverse import design_constants, refuse_zero_length
from ..kinematics.margins import FAST_MARGIN_GUARD, WM_MARGIN, WM_SIZE, margins_batch
from ..kinematics.singularity import PARALLEL_SINGULAR_COND
from ..kinematics.workspace import check_pose, require_in_workspace_checked
from ..model.arrays import pose_batch
from ..model.hexapod_model import HexapodModel
from ..model.sample_state import SampleState
from ..states import accepts_states

#: Models built for designs passed directly (most recent last); a few, so that designs are not kept alive forever.
_MODELS: list[HexapodModel] = []
_MODELS_KEPT = 4
#: Samples per compiled projection in the batched path (their tree mass matrices stay in cache).
_CHUNK = 256
#: Batches from this size call Pinocchio's ``rneaInParallel`` on this many threads.
_PARALLEL_MIN, _THREADS = 16, min(2, os.cpu_count() or 1)


@dataclass(frozen=True)
class DynamicsResult:
    """Dynamics in platform coordinates for a batch ``(N,)`` (same fields as the Newton-Euler result).

    Attributes:
        F: servo forces ``(N, 6)`` [N]: ``J_p^T F = M A + M_B A_B + G + g``.
        servo_moments: spindle moments ``P F``, ``(N, 6)`` [N m].
        M: mass matrix ``(N, 6, 6)`` on ``[t_ddot; omega_dot]`` in {I} [kg, kg m, kg m^2].
        M_B: base-acceleration coupling ``(N, 6, 6)``.
        G: centrifugal, Coriolis and gyroscopic terms ``(N, 6)`` [N, N m].
        g: gravity terms ``(N, 6)`` [N, N m].
        J_p: platform Jacobian ``(N, 6, 6)``.
    """

    F: np.ndarray
    servo_moments: np.ndarray
    M: np.ndarray
    M_B: np.ndarray
    G: np.ndarray
    g: np.ndarray
    J_p: np.ndarray


def as_model(model: HexapodModel | HexapodDesign) -> HexapodModel:
    """``model`` itself, or the cached ``HexapodModel(design)`` (its defaults) of a design."""
    if isinstance(model, HexapodModel):
        return model
    if not isinstance(model, HexapodDesign):
        raise InputTypeError(f"model: expected a HexapodModel or a HexapodDesign, got {type(model).__name__}")
    for hm in _MODELS:
        if hm.design is model:
            return hm
    _MODELS.append(HexapodModel(model))
    del _MODELS[:-_MODELS_KEPT]
    return _MODELS[-1]


@accepts_states
def platform_dynamics(
    model: HexapodModel | HexapodDesign,
    pose: object,
    twist: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    *,
    check_workspace: bool = True,
) -> DynamicsResult:
    """``M, M_B, G, g, J_p`` at platform (and base) states; ``F`` is the force for zero accelerations."""
    hm = as_model(model)
    ss = _fast_state(hm, pose, twist, None, base_pose, base_twist, None, check_workspace)
    if ss is not None:
        return _result_1(hm, ss, None, None)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace)
    return _result(hm, st, None, None)


@dataclass(frozen=True)
class _States:
    """Compiled tree states of a batch with zero platform and base accelerations (see ``compiled_arrays``)."""

    q: np.ndarray
    v: np.ndarray
    c: np.ndarray
    S_P: np.ndarray
    S_B: np.ndarray
    J_p: np.ndarray


def _state(
    hm: HexapodModel,
    pose: object,
    twist: object,
    base_pose: object | None,
    base_twist: object | None,
    check_workspace: bool,
    p: np.ndarray | None = None,
) -> _States:
    """Validate the poses (workspace and singularity) and build the tree states with zero accelerations (``p``: the
    poses already checked by the caller, ``pose_batch(pose)``)."""
    p = pose_batch(pose, "pose") if p is None else p
    n = p.shape[0]
    V = pose_batch(twist, "twist", n)
    moving = base_pose is not None or base_twist is not None
    if moving and not hm.moving_base:
        raise InputError("base motion given to a fixed-base model: build it with moving_base=True")
    z = pose_batch(base_pose, "base_pose", n) if base_pose is not None else _zeros(n)
    Vb = pose_batch(base_twist, "base_twist", n) if base_twist is not None else _zeros(n)
    if n == 1:
        return _state_1(hm, p, V, z if base_pose is not None else None, Vb, check_workspace)
    if check_workspace:
        require_in_workspace_checked(hm.design, p, z if base_pose is not None else None)
    zero = _zeros(n)
    q, v, c, S_P, S_B, J_p, _, _ = hm.compiled_arrays(p, V, zero, z, Vb, zero)
    return _States(q, v, c, S_P, S_B, J_p)


def _state_1(
    hm: HexapodModel, p: np.ndarray, V: np.ndarray, z: np.ndarray | None, Vb: np.ndarray, check_workspace: bool
) -> _States:
    """:func:`_state` of one checked sample ``(1, 6)``: the workspace margin and the tree state in one compiled call
    (:func:`_single_tree`) into the model's single-call buffer; ``J_p`` and the tree state are views of it, valid
    until the next single call on this model (the callers copy what they return)."""
    ss = hm.single_call_state
    c = _contiguous
    zz = _ZERO_1 if z is None else z
    m = _single_tree(c(p[0]), c(V[0]), _ZERO_6, c(zz[0]), c(Vb[0]), _ZERO_6, z is not None, bool(check_workspace),
                     design_constants(hm.design), hm.cf, hm.ci, ss.ws)  # fmt: skip
    if not m > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:  # near or beyond a limit, or a leg of zero length
        if check_workspace:
            check_pose(hm.design, p, z)  # decides and names the limit (as require_in_workspace)
        b = ss.legs[:, 0]
        if not b.min() > 0.0:
            refuse_zero_length(b[None])  # its direction is undefined: the kernel's rows are NaN
    return _new(_States, q=ss.q[None], v=ss.v[None], c=ss.a[None], S_P=ss.S_P[None], S_B=ss.S_B[None],
                J_p=ss.J_p[None])  # fmt: skip


def _contiguous(x: np.ndarray) -> np.ndarray:
    """``x`` C-contiguous and writable (a copy if need be: see :func:`~hexapod_pin._checks.writable`)."""
    f = x.flags
    return x if f.c_contiguous and f.writeable else np.array(x, order="C")


@njit(cache=True)
def _single_tree(pose, twist, acc, base_pose, base_twist, base_acc, has_base, check, dc, cf, ci, ws) -> float:
    """One sample's values checked (every one finite and within ``MAX_MAGNITUDE``, else ``-inf`` is returned at
    once), its smallest workspace margin (``check``; :func:`~hexapod_pin.kinematics.workspace.margins_batch`, the values
    of :func:`~hexapod_pin.kinematics.workspace.workspace_margins`) and its tree state with zero accelerations into
    ``ws`` (:func:`~hexapod_pin._kernels.tree.tree_state_poses`). Returns the margin (``inf`` unchecked), NaN when a leg
    has zero length."""
    if _bad6(pose) or _bad6(twist) or _bad6(acc) or _bad6(base_pose) or _bad6(base_twist) or _bad6(base_acc):
        return -np.inf
    margin = np.inf
    if check:
        f, ints = np.empty((1, WM_SIZE)), np.empty((1, 8), dtype=np.int64)
        z = base_pose.reshape((1, 6)) if has_base else np.empty((0, 6))
        margin = np.nan if margins_batch(pose.reshape((1, 6)), z, dc, f, ints, check) else f[0, WM_MARGIN]
    zero = np.zeros(6)
    tree_state_poses(pose, twist, zero, base_pose, base_twist, zero, cf, ci, ws)
    _, _, _, _, _, _, _, legs = _views(ws, ci[CI_NQ], ci[CI_NV])
    for i in range(6):
        if not legs[i, 0] > 0.0:
            margin = np.nan
    return margin


@njit(cache=True)
def _bad6(x) -> bool:
    """Whether a value of ``x (6,)`` is NaN, infinite or beyond ``MAX_MAGNITUDE``."""
    for i in range(6):
        if not abs(x[i]) <= MAX_MAGNITUDE:
            return True
    return False


def _fast_state(
    hm: HexapodModel,
    pose: object,
    twist: object,
    acc: object | None,
    base_pose: object | None,
    base_twist: object | None,
    base_acc: object | None,
    check_workspace: bool,
) -> SampleState | None:
    """The single-sample state (the model's single-call buffer) when every input given is a contiguous ``float64``
    array ``(6,)`` or ``(1, 6)`` and the model takes the base motion given: one compiled call checks the values,
    the workspace and builds the tree state (:func:`_single_tree`). ``None`` for anything else, or for a bad value:
    the caller's checks, in their order, then name the problem. ``acc`` and ``base_acc`` are only checked (the
    tree state has zero accelerations)."""
    pose, twist = _one(pose), _one(twist)
    if pose is None or twist is None:
        return None
    z6 = _ZERO_6
    acc = z6 if acc is None else _one(acc)
    moving = base_pose is not None
    base_pose = z6 if base_pose is None else _one(base_pose)
    base_twist = z6 if base_twist is None else _one(base_twist)
    base_acc = z6 if base_acc is None else _one(base_acc)
    if acc is None or base_pose is None or base_twist is None or base_acc is None:
        return None
    if not hm.moving_base and not (base_pose is z6 and base_twist is z6 and base_acc is z6):
        return None
    ss = hm.single_call_state
    m = _single_tree(pose, twist, acc, base_pose, base_twist, base_acc, moving, bool(check_workspace),
                     design_constants(hm.design), hm.cf, hm.ci, ss.ws)  # fmt: skip
    if not m > FAST_MARGIN_GUARD - LIMIT_TOLERANCE:  # a bad value, near or beyond a limit, or a zero-length leg
        if m == -np.inf:
            return None
        if check_workspace:
            check_pose(hm.design, pose.reshape(1, 6), base_pose.reshape(1, 6) if moving else None)
        b = ss.legs[:, 0]
        if not b.min() > 0.0:
            refuse_zero_length(b[None])
    return ss


_F64 = np.dtype(np.float64)


def _one(x: object) -> np.ndarray | None:
    """``x`` as a ``(6,)`` view when it is a C-contiguous writable ``float64`` array ``(6,)`` or ``(1, 6)``, else
    ``None``."""
    if type(x) is not np.ndarray or x.dtype is not _F64 or x.size != 6:
        return None
    f = x.flags
    if not (f.c_contiguous and f.writeable):
        return None
    if x.ndim == 1:
        return x
    return x.reshape(6) if x.ndim == 2 and x.shape[1] == 6 else None


@njit(cache=True)
def _terms_forces_1(ws, ci, M_t, h_t, g_t, gravity, A, A_B, pitch, out) -> None:
    """:func:`_result`'s compiled calls for one sample of the single-call buffer ``ws``, into ``out (133,)``: ``M,
    M_B`` (36 each), a copy of ``J_p`` (36), ``G, g, F`` and the servo moments ``pitch F`` (6 each), the 1-norm
    condition number of ``J_p^T``. ``gravity (6,)``: the model's (``up = -gravity[:3]``, see
    :func:`~hexapod_pin._kernels.projections.platform_terms`)."""
    _, _, _, S_P, S_B, J_p, _, _ = _views(ws, ci[CI_NQ], ci[CI_NV])
    M, M_B, J = out[0:36].reshape((6, 6)), out[36:72].reshape((6, 6)), out[72:108].reshape((6, 6))
    G, g, F = out[108:114], out[114:120], out[120:126]
    up = np.empty(3)
    for i in range(3):
        up[i] = -gravity[i]
    platform_terms(S_P, S_B, M_t, h_t, g_t, up, ci, M, M_B, G, g)
    for i in range(6):  # element loops: an array assignment compiles numba's shape-error formatting
        for j in range(6):
            J[i, j] = J_p[i, j]
    cond = out[132:133]
    M3, MB3, J3 = M.reshape((1, 6, 6)), M_B.reshape((1, 6, 6)), J.reshape((1, 6, 6))
    G2, g2, F2 = G.reshape((1, 6)), g.reshape((1, 6)), F.reshape((1, 6))
    platform_forces_batch(M3, MB3, G2, g2, A.reshape((1, 6)), A_B.reshape((1, 6)), J3, F2, cond)
    for i in range(6):
        out[126 + i] = pitch * F[i]


def _zeros(n: int) -> np.ndarray:
    """Zeros ``(n, 6)`` (shared for single samples: never written)."""
    if n == 1:
        return _ZERO_1
    return np.zeros((n, 6))


_ZERO_1 = np.zeros((1, 6))  # never written: the compiled calls only read it


def _result(hm: HexapodModel, st: _States, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    m, d = hm.model, hm.data
    n, nv = st.q.shape[0], hm.nv
    if n == 1:
        ss = hm.single_call_state  # _state_1 filled it
        return _result_1(hm, ss, None if A is None else A.reshape(6), None if Ab is None else Ab.reshape(6))
    M, M_B = np.empty((n, 6, 6)), np.empty((n, 6, 6))
    G, g = np.empty((n, 6)), np.empty((n, 6))
    chunk = max(1, min(n, _CHUNK))  # the tree terms of a chunk of samples, then one compiled projection per chunk
    M_t = np.empty((chunk, nv, nv))
    up, shortcut = _gravity_shortcut(hm)
    g_t = np.empty((n, 0 if shortcut else nv))  # a moving base needs no gravity call (platform_terms)
    h_t = _rnea_batch(hm, st.q, st.v, st.c)
    crba, gravity, conv = pin.crba, pin.computeGeneralizedGravity, hm.crba_convention
    for k0 in range(0, n, chunk):
        k1 = min(n, k0 + chunk)
        Q = st.q[k0:k1]
        for j in range(k1 - k0):
            M_t[j] = crba(m, d, Q[j], conv)
            if not shortcut:
                g_t[k0 + j] = gravity(m, d, Q[j])
        platform_terms_batch(
            st.S_P[k0:k1], st.S_B[k0:k1], M_t[: k1 - k0], h_t[k0:k1], g_t[k0:k1], up, hm.ci,
            M[k0:k1], M_B[k0:k1], G[k0:k1], g[k0:k1],
        )  # fmt: skip
    J_p = st.J_p
    zero = np.zeros((n, 6))
    F, cond = np.empty((n, 6)), np.empty(n)
    platform_forces_batch(M, M_B, G, g, zero if A is None else A, zero if Ab is None else Ab, J_p, F, cond)
    _check_singular(cond, J_p)  # the workspace check (if asked for) bounds the scaled condition number much lower
    return DynamicsResult(F=F, servo_moments=hm.design.pitch * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


def _result_1(hm: HexapodModel, ss: SampleState, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    """:func:`_result` of one sample in the single-call buffer ``ss`` (:func:`_state_1`, :func:`_fast_state`;
    ``A``, ``Ab``: ``(6,)`` or ``None``): the same calls (``crba``, ``rnea``, the compiled projections and forces),
    without the batch's loops and chunks."""
    M_t, h_t, g_t, gravity = _tree_terms_1(hm, ss)
    out = np.empty(133)
    c = _contiguous
    _terms_forces_1(ss.ws, hm.ci, M_t, h_t, g_t, gravity, _ZERO_6 if A is None else c(A),
                    _ZERO_6 if Ab is None else c(Ab), hm.design.pitch, out)  # fmt: skip
    mats, vecs = out[:108].reshape(3, 1, 6, 6), out[108:132].reshape(4, 1, 6)
    if not 6.0 * out[132] < PARALLEL_SINGULAR_COND:
        _check_singular(out[132:133], mats[2])
    return _new(DynamicsResult, F=vecs[2], servo_moments=vecs[3], M=mats[0], M_B=mats[1], G=vecs[0], g=vecs[1],
                J_p=mats[2])  # fmt: skip


def _inverse_1(hm: HexapodModel, ss: SampleState, A: np.ndarray, Ab: np.ndarray) -> DynamicsResult:
    """:func:`_result_1` of the fast path (:func:`_fast_state`): ``A``, ``Ab`` already checked C-contiguous
    writable ``(6,)``; the same calls, with the result's fields set in one step."""
    m, d = hm.model, hm.data
    q = ss.q
    gravity = m.gravity.vector  # read now (see _gravity_shortcut)
    M_t = pin.crba(m, d, q, hm.crba_convention)
    h_t = pin.rnea(m, d, q, ss.v, ss.a)
    if hm.moving_base and not (gravity[3] or gravity[4] or gravity[5]):
        g_t = _NO_GRAVITY_1  # a moving base needs no gravity call (platform_terms)
    else:
        g_t = pin.computeGeneralizedGravity(m, d, q)
    out = np.empty(133)
    _terms_forces_1(ss.ws, hm.ci, M_t, h_t, g_t, gravity, A, Ab, hm.design.pitch, out)
    mats, vecs = out[:108].reshape(3, 1, 6, 6), out[108:132].reshape(4, 1, 6)  # indexed (unpacking is slower)
    if not 6.0 * out[132] < PARALLEL_SINGULAR_COND:
        _check_singular(out[132:133], mats[2])
    obj = _OBJECT_NEW(DynamicsResult)
    _OBJECT_SETATTR(obj, "__dict__", {"F": vecs[2], "servo_moments": vecs[3], "M": mats[0], "M_B": mats[1],
                                      "G": vecs[0], "g": vecs[1], "J_p": mats[2]})  # fmt: skip
    return obj


_OBJECT_NEW, _OBJECT_SETATTR = object.__new__, object.__setattr__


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


@njit(cache=True)
def _forward_1(ws, ci, M_t, h_t, g_t, gravity, tau, A_B, moving, pitch, terms, out) -> bool:
    """:func:`forward_dynamics` of one sample of the single-call buffer ``ws``: :func:`_terms_forces_1` into
    ``terms (133,)`` (its condition number for the singular-``J_p`` check), then :func:`_accelerations` into
    ``out (1, 6)``; ``False`` if ``M`` is exactly singular."""
    _terms_forces_1(ws, ci, M_t, h_t, g_t, gravity, np.zeros(6), A_B, pitch, terms)  # not _ZERO_6: read-only here
    M, M_B, J = terms[0:36].reshape((1, 6, 6)), terms[36:72].reshape((1, 6, 6)), terms[72:108].reshape((1, 6, 6))
    G, g = terms[108:114].reshape((1, 6)), terms[114:120].reshape((1, 6))
    return _accelerations(M, M_B, G, g, J, tau.reshape((1, 6)), pitch, A_B.reshape((1, 6)), moving, out)


_NO_GRAVITY_1 = np.zeros(0)
_ZERO_6 = np.zeros(6)  # never written


def _new(cls: type, **fields: object) -> object:
    """An instance of the frozen dataclass ``cls`` with these fields (every one), without the generated
    ``__init__``'s one ``object.__setattr__`` per field."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _gravity_shortcut(hm: HexapodModel) -> tuple[np.ndarray, bool]:
    """``-gravity`` (3,) in {I}, read from the model now, and whether ``g = (M + M_B) [-gravity; 0]`` applies (a
    moving base and a purely linear gravity field)."""
    gx, gy, gz, ax, ay, az = hm.model.gravity.vector.tolist()
    return np.array([-gx, -gy, -gz]), hm.moving_base and not (ax or ay or az)


def _rnea_batch(hm: HexapodModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``rnea(q_k, v_k, a_k)`` for every sample, ``(N, nv)``: Pinocchio's ``rneaInParallel`` over a model pool
    (one C++ call for the batch, on up to two threads), a Python loop for tiny batches."""
    n = q.shape[0]
    if n < _PARALLEL_MIN:
        return np.array([pin.rnea(hm.model, hm.data, q[k], v[k], a[k]) for k in range(n)]).reshape(n, hm.nv)
    pool = hm.model_pool(_THREADS)
    tau = np.empty((hm.nv, n), order="F")
    pin.rneaInParallel(_THREADS, pool, np.asfortranarray(q.T), np.asfortranarray(v.T), np.asfortranarray(a.T), tau)
    return tau.T


def _check_singular(cond_1: np.ndarray, J_p: np.ndarray) -> None:
    """Refuse a batch whose ``J_p`` ``(N, 6, 6)`` is (near-)singular, naming the first sample: 2-norm condition
    number at or above :data:`~hexapod_pin.kinematics.singularity.PARALLEL_SINGULAR_COND`.

    ``cond_1 (N,)`` is the 1-norm condition number of ``J_p^T`` from the forces' LU
    (:func:`~hexapod_pin._kernels.projections.platform_forces_batch`). Since ``cond_2 <= 6 cond_1`` for 6 x 6 matrices,
    a sample with ``6 cond_1`` below the threshold is accepted as it is; only the others need the SVD.
    """
    doubt = np.flatnonzero(~(6.0 * cond_1 < PARALLEL_SINGULAR_COND))
    if doubt.size == 0:
        return
    cond = np.linalg.cond(J_p[doubt])
    bad = ~(cond < PARALLEL_SINGULAR_COND)
    if np.any(bad):
        i = int(np.argmax(bad))
        k = int(doubt[i])
        raise SingularityError("parallel", f"J_p is singular at sample {k} (cond = {cond[i]:.3g})", float(cond[i]))


@accepts_states
def mass_matrix(
    model: HexapodModel | HexapodDesign, pose: object, base_pose: object | None = None, *, check_workspace: bool = True
) -> np.ndarray:
    """The platform mass matrix ``M(q, z)``, ``(N, 6, 6)``."""
    hm = as_model(model)
    ss = _fast_state(hm, pose, _ZERO_6, None, base_pose, None, None, check_workspace)
    m, d = hm.model, hm.data
    if ss is not None:
        S_P = ss.S_P[None]
        return np.swapaxes(S_P, -1, -2) @ pin.crba(m, d, ss.q, hm.crba_convention)[None] @ S_P
    st = _state(hm, pose, _ZERO_6, base_pose, None, check_workspace)
    if st.q.shape[0] == 1:
        M_t = pin.crba(m, d, st.q[0], hm.crba_convention)[None]
    else:
        M_t = np.array([pin.crba(m, d, q, hm.crba_convention) for q in st.q]).reshape(-1, hm.nv, hm.nv)
    return np.swapaxes(st.S_P, -1, -2) @ M_t @ st.S_P


@accepts_states
def inverse_dynamics(
    model: HexapodModel | HexapodDesign,
    pose: object,
    twist: object,
    acceleration: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    base_acceleration: object | None = None,
    *,
    check_workspace: bool = True,
) -> DynamicsResult:
    """Servo forces and moments for platform states ``(N, 6)`` and a prescribed base motion.

    Args:
        model: a :class:`~hexapod_pin.model.hexapod_model.HexapodModel` (or a design: its mimic model, cached).
        pose: platform poses in {I} ``(N, 6)`` [m, rad]; twist ``[t_dot; omega]`` and acceleration
            ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``.
        base_pose, base_twist, base_acceleration: the base's motion in {I}, or ``None`` for a base at rest.
        check_workspace: raise :class:`~hexapod_pin.errors.WorkspaceError` for poses outside the workspace.
    Returns:
        :class:`DynamicsResult` with ``F``, ``servo_moments`` and the terms ``M, M_B, G, g, J_p``.
    Raises:
        InputError, WorkspaceError, SingularityError.
    """
    hm = as_model(model)
    ss = _fast_state(hm, pose, twist, acceleration, base_pose, base_twist, base_acceleration, check_workspace)
    if ss is not None:
        Ab = None if base_acceleration is None else base_acceleration.reshape(6)  # type: ignore[union-attr]
        return _inverse_1(hm, ss, acceleration.reshape(6), _ZERO_6 if Ab is None else Ab)  # type: ignore[union-attr]
    p = pose_batch(pose, "pose")
    n = p.shape[0]
    A = pose_batch(acceleration, "acceleration", n)
    Ab = base_acceleration_batch(hm, base_acceleration, n)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace, p)
    return _result(hm, st, A, Ab)


def base_acceleration_batch(hm: HexapodModel, base_acceleration: object | None, n: int) -> np.ndarray | None:
    """Base accelerations ``(n, 6)`` checked, or ``None``; refused for a fixed-base model."""
    if base_acceleration is None:
        return None
    if not hm.moving_base:
        raise InputError("base_acceleration given to a fixed-base model: build it with moving_base=True")
    return pose_batch(base_acceleration, "base_acceleration", n)


@accepts_states
def forward_dynamics(
    model: HexapodModel | HexapodDesign,
    pose: object,
    twist: object,
    servo_moments: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    base_acceleration: object | None = None,
    *,
    check_workspace: bool = True,
) -> np.ndarray:
    """Platform accelerations ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``, from servo moments ``(N, 6)`` [N m].

    ``A = M^-1 (J_p^T F - M_B A_B - G - g)`` with ``F = servo_moments / P``.
    """
    hm = as_model(model)
    ss = _fast_state(hm, pose, twist, servo_moments, base_pose, base_twist, base_acceleration, check_workspace)
    if ss is not None:  # one sample, every value checked (the moments and the base acceleration too)
        M_t, h_t, g_t, gravity = _tree_terms_1(hm, ss)
        terms, out = np.empty(133), np.empty((1, 6))
        moving = base_acceleration is not None
        Ab = base_acceleration.reshape(6) if moving else _ZERO_6  # type: ignore[union-attr]
        solved = _forward_1(ss.ws, hm.ci, M_t, h_t, g_t, gravity, servo_moments.reshape(6), Ab, moving,  # type: ignore[union-attr]
                            hm.design.pitch, terms, out)  # fmt: skip
        if not 6.0 * terms[132] < PARALLEL_SINGULAR_COND:
            _check_singular(terms[132:133], terms[72:108].reshape(1, 6, 6))
        if solved:
            return out
    p = pose_batch(pose, "pose")
    n = p.shape[0]
    tau = pose_batch(servo_moments, "servo_moments", n)  # every input checked before the workspace
    Ab = base_acceleration_batch(hm, base_acceleration, n)
    res = _result(hm, _state(hm, pose, twist, base_pose, base_twist, check_workspace, p), None, None)
    out = np.empty((n, 6))
    c = _contiguous
    if _accelerations(res.M, res.M_B, res.G, res.g, res.J_p, c(tau), hm.design.pitch,
                      _ZERO_1 if Ab is None else c(Ab), Ab is not None, out):  # fmt: skip
        return out
    rhs = np.einsum("nji,nj->ni", res.J_p, tau / hm.design.pitch) - res.G - res.g  # a singular M: numpy says so
    if Ab is not None:
        rhs = rhs - np.einsum("nij,nj->ni", res.M_B, Ab)
    return np.linalg.solve(res.M, rhs[..., None])[..., 0]


@njit(cache=True)
def _accelerations(M, M_B, G, g, J_p, tau, pitch, A_B, moving, out) -> bool:
    """``out (N, 6) = M^-1 (J_p^T tau / pitch - G - g - M_B A_B)`` per sample (``A_B`` only when ``moving``), by
    a pivoted LU; ``False`` if an ``M`` is exactly singular (then ``out`` is incomplete)."""
    LU, rhs, piv = np.empty((6, 6)), np.empty(6), np.empty(6, dtype=np.int64)
    for k in range(M.shape[0]):
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += J_p[k, j, i] * (tau[k, j] / pitch)
            acc = acc - G[k, i] - g[k, i]
            if moving:
                mb = 0.0
                for j in range(6):
                    mb += M_B[k, i, j] * A_B[k, j]
                acc -= mb
            rhs[i] = acc
            for j in range(6):
                LU[i, j] = M[k, i, j]
        if not lu_factor6(LU, piv):
            return False
        lu_solve6(LU, piv, rhs, out[k])
    return True
