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

All functions take batches ``(N, 6)`` (or single samples ``(6,)``) and loop over samples only for the
Pinocchio calls; the linear algebra is batched in numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .design import HexapodDesign
from .errors import InputError, SingularityError
from .model import HexapodModel, TreeState, _batch
from .singularity import PARALLEL_SINGULAR_COND
from .workspace import check_pose

#: Models built for designs passed directly (most recent last); a few, so that designs are not kept alive forever.
_MODELS: list[HexapodModel] = []
_MODELS_KEPT = 4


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
    for hm in _MODELS:
        if hm.design is model:
            return hm
    _MODELS.append(HexapodModel(model))
    del _MODELS[:-_MODELS_KEPT]
    return _MODELS[-1]


def _terms(model: HexapodModel, st: TreeState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tree mass matrices, gravity and velocity terms per sample: ``(N, nv, nv)``, ``(N, nv)``, ``(N, nv)``."""
    m, d = model.model, model.data
    n, nv = st.q.shape[0], model.nv
    M_t = np.empty((n, nv, nv))
    g_t = np.empty((n, nv))
    h_t = np.empty((n, nv))
    zero = np.zeros(nv)
    for k in range(n):
        M_t[k] = pin.crba(m, d, st.q[k])
        g_t[k] = pin.rnea(m, d, st.q[k], zero, zero)
        h_t[k] = pin.rnea(m, d, st.q[k], st.v[k], st.a[k])
    return M_t, g_t, h_t - g_t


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


def _state(
    hm: HexapodModel,
    pose: object,
    twist: object,
    base_pose: object | None,
    base_twist: object | None,
    check_workspace: bool,
) -> TreeState:
    """Validate the poses (workspace and singularity) and build the tree state with zero accelerations."""
    if check_workspace:
        check_pose(hm.design, pose, base_pose)
    return hm.tree_state(pose, twist, np.zeros(6), base_pose, base_twist, None)


def _result(hm: HexapodModel, st: TreeState, A: np.ndarray | None, Ab: np.ndarray | None) -> DynamicsResult:
    M_t, g_t, G_t = _terms(hm, st)
    SPt = np.swapaxes(st.S_P, -1, -2)
    M = SPt @ M_t @ st.S_P
    M_B = SPt @ M_t @ st.S_B
    G = np.einsum("nij,nj->ni", SPt, G_t)
    g = np.einsum("nij,nj->ni", SPt, g_t)
    J_p = st.legs.J_p
    rhs = G + g
    if A is not None:
        rhs = rhs + np.einsum("nij,nj->ni", M, A)
    if Ab is not None:
        rhs = rhs + np.einsum("nij,nj->ni", M_B, Ab)
    F = _solve_transposed(hm.design, J_p, rhs)
    return DynamicsResult(F=F, servo_moments=hm.design.pitch * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


def _solve_transposed(design: HexapodDesign, J_p: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    cond = np.linalg.cond(J_p)
    if np.any(~(cond < PARALLEL_SINGULAR_COND)):
        k = int(np.argmax(~(cond < PARALLEL_SINGULAR_COND)))
        raise SingularityError("parallel", f"J_p is singular at sample {k} (cond = {cond[k]:.3g})", float(cond[k]))
    return np.linalg.solve(np.swapaxes(J_p, -1, -2), rhs[..., None])[..., 0]


def mass_matrix(
    model: HexapodModel | HexapodDesign, pose: object, base_pose: object | None = None, *, check_workspace: bool = True
) -> np.ndarray:
    """The platform mass matrix ``M(q, z)``, ``(N, 6, 6)``."""
    hm = _as_model(model)
    st = _state(hm, pose, np.zeros(6), base_pose, None, check_workspace)
    m, d = hm.model, hm.data
    M_t = np.stack([pin.crba(m, d, q) for q in st.q])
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
    n = _batch(pose, "pose").shape[0]
    A = _batch(acceleration, "acceleration", n)
    Ab = _base_acceleration(hm, base_acceleration, n)
    st = _state(hm, pose, twist, base_pose, base_twist, check_workspace)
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
