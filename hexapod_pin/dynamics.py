"""Platform-coordinate dynamics from Pinocchio's CRBA and RNEA, projected through the loop closures.

With the tree velocities ``v = S_P V + S_B V_B`` and accelerations ``a = S_P A + S_B A_B + c``
(:meth:`hexapod_pin.model.HexapodModel.tree_state`; ``c`` is the drift for ``A = A_B = 0``), the principle of
virtual power projects the tree's equations ``M_t a + h_t = tau + K^T lambda`` onto the platform twist with
``S_P^T`` (``K S_P = 0`` removes the closure forces, and the servo moments enter as ``S_P^T tau = J_p^T F``):

    J_p^T F = M(q, z) A + M_B(q, z) A_B + G(q, V, z, V_B) + g(q, z)            (paper, eqs. 2, 3, 7)

    M   = S_P^T M_t S_P                          mass matrix on A = [t_ddot; omega_dot] in {I}
    M_B = S_P^T M_t S_B                          coupling to the base acceleration A_B (eq. 2's "M z_ddot")
    G   = S_P^T (rnea(q, v, c) - rnea(q, 0, 0))  centrifugal, Coriolis and gyroscopic terms
    g   = S_P^T rnea(q, 0, 0)                    gravity

``F`` are the servo forces (the paper's ``F_servo``) and ``P F`` the servo (spindle) moments, ``P`` the pitch.
The paper's eq. (7) writes one ``M`` for both accelerations; here the two differ (the legs' inertia couples
differently to the base than to the platform), so ``M_B`` is kept separate.

All functions take batches ``(N, 6)`` (or single samples ``(6,)``): the tree states come from the compiled
closed-form kernel (:mod:`hexapod_pin.tree_kernel`) in one call; then each sample costs one ``crba`` (a Python
loop), the whole batch's ``rnea`` is one ``rneaInParallel`` call, and the projections and servo forces are compiled
(:mod:`hexapod_pin.loop_kernel`). With a moving base, gravity needs no call of its own (see
:func:`~hexapod_pin.loop_kernel.platform_terms`). :class:`SampleDynamics` is the single-sample path of the
real-time loops (controller, plant): no checks but shapes, reused buffers, one ``rnea`` for an inverse dynamics.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .design import HexapodDesign
from .errors import InputError, InputTypeError, SingularityError
from .loop_kernel import platform_forces_batch, platform_terms, platform_terms_batch, project
from .model import HexapodModel, _batch
from .singularity import PARALLEL_SINGULAR_COND
from .workspace import require_in_workspace_checked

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


def _as_model(model: HexapodModel | HexapodDesign) -> HexapodModel:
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
    hm = _as_model(model)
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
    poses already checked by the caller, ``_batch(pose)``)."""
    p = _batch(pose, "pose") if p is None else p
    n = p.shape[0]
    V = _batch(twist, "twist", n)
    moving = base_pose is not None or base_twist is not None
    if moving and not hm.moving_base:
        raise InputError("base motion given to a fixed-base model: build it with moving_base=True")
    z = _batch(base_pose, "base_pose", n) if base_pose is not None else _zeros(n)
    Vb = _batch(base_twist, "base_twist", n) if base_twist is not None else _zeros(n)
    if check_workspace:
        require_in_workspace_checked(hm.design, p, z if base_pose is not None else None)
    zero = _zeros(n)
    q, v, c, S_P, S_B, J_p, _, _ = hm.compiled_arrays(p, V, zero, z, Vb, zero)
    return _States(q, v, c, S_P, S_B, J_p)


def _zeros(n: int) -> np.ndarray:
    """Zeros ``(n, 6)``, read-only (shared for single samples)."""
    if n == 1:
        return _ZERO_1
    z = np.zeros((n, 6))
    z.setflags(write=False)
    return z


_ZERO_1 = np.zeros((1, 6))
_ZERO_1.setflags(write=False)


def _result(hm: HexapodModel, st: _States, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    m, d = hm.model, hm.data
    n, nv = st.q.shape[0], hm.nv
    if n == 1:
        return _result_1(hm, st, A, Ab)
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
            st.S_P[k0:k1], st.S_B[k0:k1], M_t[: k1 - k0], h_t[k0:k1], g_t[k0:k1], up, hm._ci,
            M[k0:k1], M_B[k0:k1], G[k0:k1], g[k0:k1],
        )  # fmt: skip
    J_p = st.J_p
    zero = np.zeros((n, 6))
    F, cond = np.empty((n, 6)), np.empty(n)
    platform_forces_batch(M, M_B, G, g, zero if A is None else A, zero if Ab is None else Ab, J_p, F, cond)
    _check_singular(cond, J_p)  # the workspace check (if asked for) bounds the scaled condition number much lower
    return DynamicsResult(F=F, servo_moments=hm.design.pitch * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


def _result_1(hm: HexapodModel, st: _States, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    """:func:`_result` of one sample: the same calls, without the batch's loops and chunks."""
    m, d = hm.model, hm.data
    q = st.q[0]
    M, M_B = np.empty((1, 6, 6)), np.empty((1, 6, 6))
    G, g = np.empty((1, 6)), np.empty((1, 6))
    up, shortcut = _gravity_shortcut(hm)
    M_t = pin.crba(m, d, q, hm.crba_convention)[None]
    h_t = pin.rnea(m, d, q, st.v[0], st.c[0])[None]
    g_t = _NO_GRAVITY if shortcut else pin.computeGeneralizedGravity(m, d, q)[None]
    platform_terms_batch(st.S_P, st.S_B, M_t, h_t, g_t, up, hm._ci, M, M_B, G, g)
    F, cond = np.empty((1, 6)), np.empty(1)
    J_p = st.J_p
    platform_forces_batch(M, M_B, G, g, _ZERO_1 if A is None else A, _ZERO_1 if Ab is None else Ab, J_p, F, cond)
    if not 6.0 * cond[0] < PARALLEL_SINGULAR_COND:
        _check_singular(cond, J_p)
    return _new(DynamicsResult, F=F, servo_moments=hm.design.pitch * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


_NO_GRAVITY = np.zeros((1, 0))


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
    pool = getattr(hm, "_model_pool", None)
    gravity = hm.model.gravity.vector.copy()
    if pool is None or not np.array_equal(hm._model_pool_gravity, gravity):  # the pool holds copies of the model
        pool = hm._model_pool = pin.ModelPool(hm.model, _THREADS)
        hm._model_pool_gravity = gravity
    tau = np.empty((hm.nv, n), order="F")
    pin.rneaInParallel(_THREADS, pool, np.asfortranarray(q.T), np.asfortranarray(v.T), np.asfortranarray(a.T), tau)
    return tau.T


def _check_singular(cond_1: np.ndarray, J_p: np.ndarray) -> None:
    """Refuse a batch whose ``J_p`` ``(N, 6, 6)`` is (near-)singular, naming the first sample: 2-norm condition
    number at or above :data:`~hexapod_pin.singularity.PARALLEL_SINGULAR_COND`.

    ``cond_1 (N,)`` is the 1-norm condition number of ``J_p^T`` from the forces' LU
    (:func:`~hexapod_pin.loop_kernel.platform_forces_batch`). Since ``cond_2 <= 6 cond_1`` for 6 x 6 matrices, a
    sample with ``6 cond_1`` below the threshold is accepted as it is; only the others need the SVD.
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


def mass_matrix(
    model: HexapodModel | HexapodDesign, pose: object, base_pose: object | None = None, *, check_workspace: bool = True
) -> np.ndarray:
    """The platform mass matrix ``M(q, z)``, ``(N, 6, 6)``."""
    hm = _as_model(model)
    st = _state(hm, pose, np.zeros(6), base_pose, None, check_workspace)
    m, d = hm.model, hm.data
    M_t = np.array([pin.crba(m, d, q, hm.crba_convention) for q in st.q]).reshape(-1, hm.nv, hm.nv)
    return np.swapaxes(st.S_P, -1, -2) @ M_t @ st.S_P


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
        model: a :class:`~hexapod_pin.model.HexapodModel` (or a design: its mimic model, cached).
        pose: platform poses in {I} ``(N, 6)`` [m, rad]; twist ``[t_dot; omega]`` and acceleration
            ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``.
        base_pose, base_twist, base_acceleration: the base's motion in {I}, or ``None`` for a base at rest.
        check_workspace: raise :class:`~hexapod_pin.errors.WorkspaceError` for poses outside the workspace.
    Returns:
        :class:`DynamicsResult` with ``F``, ``servo_moments`` and the terms ``M, M_B, G, g, J_p``.
    Raises:
        InputError, WorkspaceError, SingularityError.
    """
    hm = _as_model(model)
    p = _batch(pose, "pose")
    n = p.shape[0]
    A = _batch(acceleration, "acceleration", n)
    Ab = _base_acceleration(hm, base_acceleration, n)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace, p)
    return _result(hm, st, A, Ab)


def _base_acceleration(hm: HexapodModel, base_acceleration: object | None, n: int) -> np.ndarray | None:
    if base_acceleration is None:
        return None
    if not hm.moving_base:
        raise InputError("base_acceleration given to a fixed-base model: build it with moving_base=True")
    return _batch(base_acceleration, "base_acceleration", n)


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
    hm = _as_model(model)
    res = platform_dynamics(hm, pose, twist, base_pose, base_twist, check_workspace=check_workspace)
    n = res.M.shape[0]
    tau = _batch(servo_moments, "servo_moments", n)
    rhs = np.einsum("nji,nj->ni", res.J_p, tau / hm.design.pitch) - res.G - res.g
    Ab = _base_acceleration(hm, base_acceleration, n)
    if Ab is not None:
        rhs = rhs - np.einsum("nij,nj->ni", res.M_B, Ab)
    return np.linalg.solve(res.M, rhs[..., None])[..., 0]


class SampleDynamics:
    """The platform-coordinate dynamics of one sample at a time, for real-time loops (controller, plant).

    The compiled tree state (:class:`~hexapod_pin.model.SampleState`) plus Pinocchio: an inverse dynamics is one
    ``rnea``, ``J_p^T F = S_P^T rnea(q, v, S_P A + S_B A_B + c)`` (the same equation as :func:`inverse_dynamics`,
    whose terms are that ``rnea`` split by linearity); the terms ``M, M_B, G, g`` add one ``crba`` and two ``rnea``.
    Inputs are arrays ``(6,)`` in {I}, checked by the tree state (:meth:`~hexapod_pin.model.SampleState.update_pose`).
    The returned arrays are owned by this object and overwritten by the next call; copy them to keep them.

    Args:
        model: the Pinocchio model (any spindle variant, fixed or moving base).
    """

    def __init__(self, model: HexapodModel) -> None:
        self.model = model
        self.state = model.sample_state()
        self._m, self._d = model.model, model.data
        self._zero6 = np.zeros(6)
        self._no_gravity = np.zeros(0)
        self._rhs = np.zeros(6)
        self.M, self.M_B = np.zeros((6, 6)), np.zeros((6, 6))
        self.G, self.g = np.zeros(6), np.zeros(6)

    def generalized_force(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> np.ndarray:
        """``J_p^T F = M A + M_B A_B + G + g``, ``(6,)`` [N, N m] on ``[t_ddot; omega_dot]`` in {I}."""
        st = self.state.update_pose(pose, twist, acceleration, base_pose, base_twist, base_acceleration)
        tau = pin.rnea(self._m, self._d, st.q, st.v, st.a)
        project(st.S_P, tau, self._rhs)
        return self._rhs

    def inverse_dynamics(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> np.ndarray:
        """Servo forces ``F`` ``(6,)`` [N] (the spindle moments are ``P F``) for one platform and base state."""
        rhs = self.generalized_force(pose, twist, acceleration, base_pose, base_twist, base_acceleration)
        return np.linalg.solve(self.state.J_p.T, rhs)

    def terms(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``M, M_B (6, 6)``, ``G, g (6,)`` at one state (``J_p`` is ``self.state.J_p`` afterwards)."""
        z6 = self._zero6
        self.state.update_pose(pose, twist, z6, base_pose, base_twist, z6)
        return self._terms_at_state()

    def _terms_at_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        st, m, d = self.state, self._m, self._d
        M_t = pin.crba(m, d, st.q, self.model.crba_convention)
        h_t = pin.rnea(m, d, st.q, st.v, st.a)
        up, shortcut = _gravity_shortcut(self.model)
        g_t = self._no_gravity if shortcut else pin.computeGeneralizedGravity(m, d, st.q)
        platform_terms(st.S_P, st.S_B, M_t, h_t, g_t, up, self.model._ci, self.M, self.M_B, self.G, self.g)
        return self.M, self.M_B, self.G, self.g
