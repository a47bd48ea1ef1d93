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
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from .._kernels.projections import (
    platform_forces_batch,
    platform_forward,
    platform_forward_batch,
    platform_mass,
    platform_mass_batch,
    platform_terms_batch,
)
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError
from ..kinematics.singularity import PARALLEL_SINGULAR_COND
from ..kinematics.workspace import require_in_workspace_checked
from ..model.arrays import pose_batch
from ..model.hexapod_model import HexapodModel
from ..states import accepts_states
from .result import (
    _ZERO_1,
    _ZERO_6,
    DynamicsResult,
    _check_singular,
    _contiguous,
    _gravity_shortcut,
    _States,
    _zeros,
)
from .single_call import _fast_state, _result_1, _state_1

#: Models built for designs passed directly (most recent last); a few, so that designs are not kept alive forever.
_MODELS: list[HexapodModel] = []
_MODELS_KEPT = 4
#: Samples per compiled projection in the batched path (their tree mass matrices stay in cache).
_CHUNK = 256
#: Batches from this size call Pinocchio's ``rneaInParallel`` on this many threads.
_PARALLEL_MIN, _THREADS = 16, min(2, os.cpu_count() or 1)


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
    fs = _fast_state(hm, pose, twist, None, base_pose, base_twist, None, check_workspace)
    if fs is not None:
        return _result_1(hm, fs.state, _ZERO_6, _ZERO_6)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace)
    return _result(hm, st, None, None)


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


def _result(hm: HexapodModel, st: _States, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    m, d = hm.model, hm.data
    n, nv = st.q.shape[0], hm.nv
    if n == 1:
        ss = hm.single_call_state  # _state_1 filled it
        c = _contiguous
        return _result_1(hm, ss, _ZERO_6 if A is None else c(A.reshape(6)), _ZERO_6 if Ab is None else c(Ab.reshape(6)))
    M, M_B = np.empty((n, 6, 6)), np.empty((n, 6, 6))
    G, g = np.empty((n, 6)), np.empty((n, 6))
    up, shortcut = _gravity_shortcut(hm)
    g_t = np.empty((n, 0 if shortcut else nv))  # a moving base needs no gravity call (platform_terms)
    h_t = _rnea_batch(hm, st.q, st.v, st.c)
    for s, M_t in _crba_chunks(hm, st.q):
        if not shortcut:
            for k in range(s.start, s.stop):
                g_t[k] = pin.computeGeneralizedGravity(m, d, st.q[k])
        platform_terms_batch(st.S_P[s], st.S_B[s], M_t, h_t[s], g_t[s], up, hm.ci, M[s], M_B[s], G[s], g[s])
    J_p = st.J_p
    zero = np.zeros((n, 6))
    F, cond = np.empty((n, 6)), np.empty(n)
    platform_forces_batch(M, M_B, G, g, zero if A is None else A, zero if Ab is None else Ab, J_p, F, cond)
    _check_singular(cond, J_p)  # the workspace check (if asked for) bounds the scaled condition number much lower
    return DynamicsResult(F=F, servo_moments=hm.design.pitch * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


def _crba_chunks(hm: HexapodModel, q: np.ndarray) -> Iterator[tuple[slice, np.ndarray]]:
    """The tree's mass matrices ``crba(q_k)`` (in the model's faster convention) chunk by chunk of at most
    :data:`_CHUNK` samples: ``(s, M_t)`` with ``M_t (len(s), nv, nv)`` those of ``q[s]``, one buffer reused (a
    chunk's compiled projection reads it before the next)."""
    m, d, conv = hm.model, hm.data, hm.crba_convention
    n = q.shape[0]
    M_t = np.empty((max(1, min(n, _CHUNK)), hm.nv, hm.nv))
    for k0 in range(0, n, _CHUNK):
        s = slice(k0, min(n, k0 + _CHUNK))
        for j, k in enumerate(range(s.start, s.stop)):
            M_t[j] = pin.crba(m, d, q[k], conv)
        yield s, M_t[: s.stop - s.start]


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


@accepts_states
def mass_matrix(
    model: HexapodModel | HexapodDesign, pose: object, base_pose: object | None = None, *, check_workspace: bool = True
) -> np.ndarray:
    """The platform mass matrix ``M(q, z)``, ``(N, 6, 6)``."""
    hm = as_model(model)
    fs = _fast_state(hm, pose, _ZERO_6, None, base_pose, None, None, check_workspace)
    if fs is not None:
        ss, M = fs.state, np.empty((1, 6, 6))
        platform_mass(ss.S_P, pin.crba(hm.model, hm.data, ss.q, hm.crba_convention), hm.ci, M[0])
        return M
    st = _state(hm, pose, _ZERO_6, base_pose, None, check_workspace)
    M = np.empty((st.q.shape[0], 6, 6))
    for s, M_t in _crba_chunks(hm, st.q):  # crba for a chunk of samples, then one compiled projection
        platform_mass_batch(st.S_P[s], M_t, hm.ci, M[s])
    return M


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
        model: a :class:`~hexapod_pin.model.hexapod_model.HexapodModel` (or a design: its default model, cached).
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
    fs = _fast_state(hm, pose, twist, acceleration, base_pose, base_twist, base_acceleration, check_workspace)
    if fs is not None:
        return _result_1(hm, *fs)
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
    fs = _fast_state(hm, pose, twist, servo_moments, base_pose, base_twist, base_acceleration, check_workspace)
    if fs is not None:  # one sample, every value checked (the moments and the base acceleration too)
        ss, tau, Ab = fs
        m, d = hm.model, hm.data
        M_t, h_t = pin.crba(m, d, ss.q, hm.crba_convention), pin.rnea(m, d, ss.q, ss.v, ss.a)
        moving = base_acceleration is not None
        out = np.empty((1, 6))
        # the workspace check bounds cond_2(J_p) (HexapodModel.workspace_cond_bound): then no singular-J_p check
        check_cond = not (check_workspace and hm.workspace_cond_bound < PARALLEL_SINGULAR_COND)
        cond = platform_forward(ss.S_P, ss.S_B, M_t, h_t, ss.J_p, tau, hm.design.pitch, Ab, moving, hm.ci, out[0],
                                check_cond)  # fmt: skip
        if not 6.0 * cond < PARALLEL_SINGULAR_COND:
            _check_singular(np.array([cond]), ss.J_p[None])
        if cond > 0.0:
            return out
    p = pose_batch(pose, "pose")
    n = p.shape[0]
    tau = pose_batch(servo_moments, "servo_moments", n)  # every input checked before the workspace
    Ab = base_acceleration_batch(hm, base_acceleration, n)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace, p)
    out, cond = np.empty((n, 6)), np.empty(n)
    if _forward_batch(hm, st, _contiguous(tau), None if Ab is None else _contiguous(Ab), out, cond):
        _check_singular(cond, st.J_p)
        return out
    res = _result(hm, st, None, None)  # an exactly singular M (after the singular-J_p check): numpy says so
    rhs = np.einsum("nji,nj->ni", res.J_p, tau / hm.design.pitch) - res.G - res.g
    if Ab is not None:
        rhs = rhs - np.einsum("nij,nj->ni", res.M_B, Ab)
    return np.linalg.solve(res.M, rhs[..., None])[..., 0]


def _forward_batch(
    hm: HexapodModel, st: _States, tau: np.ndarray, Ab: np.ndarray | None, out: np.ndarray, cond: np.ndarray
) -> bool:
    """The forward dynamics of a batch of tree states into ``out (N, 6)`` and ``cond (N,)``
    (:func:`~hexapod_pin._kernels.projections.platform_forward_batch`): ``rnea`` for the batch, then ``crba`` and
    one compiled call per chunk of samples. ``False`` if an ``M`` is exactly singular."""
    h_t = _rnea_batch(hm, st.q, st.v, st.c)
    for s, M_t in _crba_chunks(hm, st.q):
        if not platform_forward_batch(st.S_P[s], st.S_B[s], M_t, h_t[s], st.J_p[s], tau[s],
                                      hm.design.pitch, _ZERO_1 if Ab is None else Ab[s], Ab is not None, hm.ci,
                                      out[s], cond[s]):  # fmt: skip
            return False
    return True
