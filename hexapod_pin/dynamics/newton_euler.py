r"""Hand-derived Newton-Euler model of the hexapod (paper, section 4): an independent oracle.

This module imports only numpy, :mod:`hexapod_pin.design.hexapod` and the package's exceptions (nothing from Pinocchio
or the modules built on it), so that the Pinocchio-based dynamics can be checked against it.

Generalised coordinates and velocities
--------------------------------------
The independent velocities are the platform twist ``V = [t_dot; omega]`` in {I} (the paper's ``q_dot``). The
base moves with a prescribed twist ``V_B = [t_dot_B; omega_B]`` (velocity of the base origin, angular velocity,
both in {I}). All vectors below are in {I}; ``[a]x`` is the tilde (cross-product) matrix of eq. (18).

Leg kinematics (vector form)
----------------------------
For leg i (index dropped): ``r = T_IM o`` (TCP to upper joint), ``rho = T_IB u`` (base origin to U-joint),
``b e = t + r - (t_B + rho)``. The relative velocity of the upper joint centre with respect to the U-joint
centre is

    w = W_P V - W_B V_B,   W_P = [I, -[r]x],  W_B = [I, -[rho]x],

so ``b_dot = e . w`` (the rows of ``J_p`` and ``J_B``) and ``e_dot = (w - b_dot e) / b``.

The U-joint lets the lower support turn about its first axis ``a1`` (fixed to the base) and its second axis
``a2`` (fixed to the cross link), never about the cross link's normal ``n = a1 x a2``. With
``omega_L = e x e_dot + lambda e`` (any angular velocity that turns ``e`` correctly, plus a spin about ``e``),
the condition ``n . (omega_L - omega_B) = 0`` gives

    lambda = (n . omega_B - n . (e x e_dot)) / (n . e),
    omega_L = A_L w + B omega_B,   A_L = (I - e n^T / (n . e)) [e]x / b,   B = e n^T / (n . e).

(``n . e = cos(theta2)`` vanishes only at a U-joint singularity, far outside any joint limit.) The spindle turns
relative to the support at ``phi_dot = b_dot / P``: ``omega_S = omega_L + phi_dot e``.

Body Jacobians (eqs. 21-22) of the four kinds of body, ``x_dot = J_T V + J_TB V_B``, ``Omega = J_R V + J_RB V_B``,
with ``c`` the body's centre of gravity in its frame and ``R_L`` the support's rotation:

============  =============================================  ===========================================
body          J_T (platform twist)                           angular velocity
============  =============================================  ===========================================
platform      ``[I, -[T_IM s]x]``                            ``[0, I]``
support       ``-[R_L c]x A_L W_P``                          ``omega_L``
spindle       ``-[R_L c]x A_L W_P``                          ``omega_L + e (e . w) / P``
cylinder      ``W_P - [R_L c]x A_L W_P``                     ``omega_L``
============  =============================================  ===========================================

and for the base: support and spindle ``J_TB = W_B - [R_L c]x J_{omega_L,B}``, cylinder
``J_TB = -[R_L c]x J_{omega_L,B}``, ``J_{omega_L,B} = -A_L W_B + B [0, I]``.

Time derivatives (eqs. 23-24)
-----------------------------
Accelerations are ``x_ddot = J_T A + J_TB A_B + kappa`` with ``kappa = J_T_dot V + J_TB_dot V_B``, derived as
vectors (the drift with ``A = A_B = 0``):

- ``w_dot = W_P A - W_B A_B + omega x (omega x r) - omega_B x (omega_B x rho)``;
- ``b_ddot = e_dot . w + e . w_dot``, ``e_ddot = (w_dot - b_ddot e - 2 b_dot e_dot) / b``;
- the cross link turns with ``omega_X = omega_B + theta1_dot a1``, ``theta1_dot = a1 . (omega_L - omega_B)``,
  so ``n_dot = omega_X x n``; differentiating ``n . (omega_L - omega_B) = 0``:
  ``lambda_dot = (n_dot . (omega_B - omega_L) + n . omega_B_dot - n . (e x e_ddot) - lambda n . e_dot) / (n . e)``,
  ``omega_L_dot = e x e_ddot + lambda_dot e + lambda e_dot``;
- point accelerations: ``x_ddot = a_origin + omega_L_dot x (R_L c) + omega_L x (omega_L x R_L c)``;
- spindle: ``Omega_S_dot = omega_L_dot + (b_ddot / P) e + (b_dot / P) e_dot``.

Equations of motion (eqs. 25-28)
--------------------------------
With ``Theta`` each body's inertia about its centre of gravity in {I} (``R Theta_body R^T``; the spindle is
axisymmetric, so its spin angle does not enter) and gravity ``g_I = (0, 0, -g)``,

    sum_k J_T,k^T (m_k x_ddot_k - m_k g_I) + J_R,k^T (Theta_k Omega_dot_k + Omega_k x Theta_k Omega_k) = J_p^T F,

where the servo moments ``P F`` act between each spindle and its support (virtual power ``M_servo phi_dot``).
Collecting terms: ``J_p^T F = M A + M_B A_B + G + g`` with

    M   = sum J_T^T m J_T + J_R^T Theta J_R,            M_B = sum J_T^T m J_TB + J_R^T Theta J_RB,
    G   = sum J_T^T m kappa_T + J_R^T (Theta kappa_R + Omega x Theta Omega),
    g   = -sum J_T^T m g_I.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.hexapod import HexapodDesign, RigidBody
from ..errors import InputError, SingularityError
from ..states import accepts_states

#: Standard gravity [m/s^2] (the same value as :data:`hexapod_pin.model.hexapod_model.STANDARD_GRAVITY`).
STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class NewtonEulerModel:
    """The hand-derived model: a design and the magnitude of gravity along -z of {I} [m/s^2]."""

    design: HexapodDesign
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        try:
            g = float(self.gravity)
        except (TypeError, ValueError) as err:
            raise InputError(f"gravity: expected a number, got {self.gravity!r}") from err
        if not np.isfinite(g):
            raise InputError(f"gravity: non-finite value {g}")
        object.__setattr__(self, "gravity", g)


@dataclass(frozen=True)
class NewtonEulerResult:
    """Dynamics in platform coordinates for a batch ``(N,)``; the same fields as the Pinocchio-based result.

    Attributes:
        F: servo forces ``(N, 6)`` [N], ``J_p^T F = M A + M_B A_B + G + g``.
        servo_moments: spindle moments ``P F``, ``(N, 6)`` [N m].
        M: mass matrix ``(N, 6, 6)`` on ``[t_ddot; omega_dot]`` in {I} [kg, kg m, kg m^2].
        M_B: base-acceleration coupling ``(N, 6, 6)``.
        G: centrifugal and gyroscopic terms ``(N, 6)`` [N, N m].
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


def _rot(angles: np.ndarray) -> np.ndarray:
    """``Rx(a) Ry(b) Rz(c)`` for angles ``(N, 3)``: written out again here to stay independent."""
    a, b, c = angles[:, 0], angles[:, 1], angles[:, 2]
    one, zero = np.ones_like(a), np.zeros_like(a)
    Rx = np.stack([one, zero, zero, zero, np.cos(a), -np.sin(a), zero, np.sin(a), np.cos(a)], -1).reshape(-1, 3, 3)
    Ry = np.stack([np.cos(b), zero, np.sin(b), zero, one, zero, -np.sin(b), zero, np.cos(b)], -1).reshape(-1, 3, 3)
    Rz = np.stack([np.cos(c), -np.sin(c), zero, np.sin(c), np.cos(c), zero, zero, zero, one], -1).reshape(-1, 3, 3)
    return Rx @ Ry @ Rz


def _tilde(v: np.ndarray) -> np.ndarray:
    """The tilde tensor of eq. (18), ``(..., 3) -> (..., 3, 3)``."""
    T = np.zeros((*v.shape, 3))
    T[..., 0, 1], T[..., 0, 2], T[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    T[..., 1, 0], T[..., 2, 0], T[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return T


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def _mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", A, x)


def _batch(x: object, n: int | None, name: str) -> np.ndarray:
    try:
        a = np.atleast_2d(np.asarray(x, dtype=float))
    except (TypeError, ValueError) as err:
        raise InputError(f"{name}: expected numbers of shape (6,) or (N, 6), got {x!r}") from err
    if a.ndim != 2 or a.shape[1] != 6:
        raise InputError(f"{name}: expected shape (6,) or (N, 6), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name}: non-finite values")
    if n is not None and a.shape[0] != n:
        if a.shape[0] != 1:
            raise InputError(f"{name}: expected {n} samples, got {a.shape[0]}")
        a = np.repeat(a, n, axis=0)
    return a


def _body_terms(
    body: RigidBody,
    R: np.ndarray,
    J_T: np.ndarray,
    J_TB: np.ndarray,
    J_R: np.ndarray,
    J_RB: np.ndarray,
    kappa_T: np.ndarray,
    kappa_R: np.ndarray,
    Omega: np.ndarray,
    g_I: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Contributions of one kind of body (batched over samples and legs) to M, M_B, G and g."""
    m = body.mass
    Theta = R @ body.inertia @ np.swapaxes(R, -1, -2)
    JTt, JRt = np.swapaxes(J_T, -1, -2), np.swapaxes(J_R, -1, -2)
    M = m * JTt @ J_T + JRt @ Theta @ J_R
    M_B = m * JTt @ J_TB + JRt @ Theta @ J_RB
    G = m * _mv(JTt, kappa_T) + _mv(JRt, _mv(Theta, kappa_R) + np.cross(Omega, _mv(Theta, Omega)))
    g = -m * _mv(JTt, np.broadcast_to(g_I, kappa_T.shape))
    return M, M_B, G, g


def _as_model(model: NewtonEulerModel | HexapodDesign) -> NewtonEulerModel:
    return NewtonEulerModel(model) if isinstance(model, HexapodDesign) else model


def platform_dynamics(
    model: NewtonEulerModel | HexapodDesign,
    pose: object,
    twist: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
) -> NewtonEulerResult:
    """``M, M_B, G, g, J_p`` at platform states ``(N, 6)`` (and base states); ``F`` for zero accelerations."""
    return inverse_dynamics(model, pose, twist, np.zeros(6), base_pose, base_twist, None)


@accepts_states
def inverse_dynamics(
    model: NewtonEulerModel | HexapodDesign,
    pose: object,
    twist: object,
    acceleration: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    base_acceleration: object | None = None,
) -> NewtonEulerResult:
    """Servo forces and moments for platform trajectories with a moving base, by eqs. (21)-(28).

    Args:
        model: a :class:`NewtonEulerModel` (or a design, with standard gravity).
        pose: platform poses ``(N, 6)`` in {I} [m, rad]; twist ``[t_dot; omega]`` and acceleration
            ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``.
        base_pose, base_twist, base_acceleration: the base {B}'s motion, or ``None`` for a base at rest.
    Returns:
        :class:`NewtonEulerResult`.
    """
    ne = _as_model(model)
    d = ne.design
    p = _batch(pose, None, "pose")
    n = p.shape[0]
    V = _batch(twist, n, "twist")
    A = _batch(acceleration, n, "acceleration")
    z = _batch(np.zeros(6) if base_pose is None else base_pose, n, "base_pose")
    Vb = _batch(np.zeros(6) if base_twist is None else base_twist, n, "base_twist")
    Ab = _batch(np.zeros(6) if base_acceleration is None else base_acceleration, n, "base_acceleration")
    g_I = np.array([0.0, 0.0, -ne.gravity])
    P = d.pitch
    I3 = np.eye(3)

    # ---- platform and base kinematics, (N, ...) and legs (N, 6, ...)
    R_P, R_B = _rot(p[:, 3:]), _rot(z[:, 3:])
    om, omB = V[:, 3:], Vb[:, 3:]
    r = np.einsum("nij,kj->nki", R_P, d.platform_anchors)
    rho = np.einsum("nij,kj->nki", R_B, d.base_anchors)
    bvec = p[:, None, :3] + r - z[:, None, :3] - rho
    b = np.linalg.norm(bvec, axis=-1)
    e = bvec / b[..., None]
    W_P = np.concatenate([np.broadcast_to(I3, (n, 6, 3, 3)), -_tilde(r)], axis=-1)  # (N, 6, 3, 6)
    W_B = np.concatenate([np.broadcast_to(I3, (n, 6, 3, 3)), -_tilde(rho)], axis=-1)
    w = _mv(W_P, V[:, None]) - _mv(W_B, Vb[:, None])
    bd = _dot(e, w)
    ed = (w - bd[..., None] * e) / b[..., None]

    # ---- U-joint: first axis a1 (base-fixed), cross-link normal n
    R_BU = np.einsum("nij,kjl->nkil", R_B, d.u_joint_rotations)  # (N, 6, 3, 3)
    e_U = np.einsum("nkji,nkj->nki", R_BU, e)
    th1 = np.arctan2(-e_U[..., 1], e_U[..., 2])
    th2 = np.arctan2(e_U[..., 0], np.hypot(e_U[..., 1], e_U[..., 2]))
    a1 = R_BU[..., 0]
    n_vec = _mv(R_BU, np.stack([np.zeros_like(th1), -np.sin(th1), np.cos(th1)], -1))
    c2, s2, c1, s1 = np.cos(th2), np.sin(th2), np.cos(th1), np.sin(th1)
    zero = np.zeros_like(th1)
    RxRy = np.stack([c2, zero, s2, s1 * s2, c1, -s1 * c2, -c1 * s2, s1, c1 * c2], axis=-1).reshape(*th1.shape, 3, 3)
    R_L = R_BU @ RxRy
    ne_ = _dot(n_vec, e)
    exed = np.cross(e, ed)
    lam = (_dot(n_vec, omB[:, None]) - _dot(n_vec, exed)) / ne_
    om_L = exed + lam[..., None] * e
    proj = I3 - e[..., :, None] * n_vec[..., None, :] / ne_[..., None, None]
    A_L = proj @ _tilde(e) / b[..., None, None]
    Bm = e[..., :, None] * n_vec[..., None, :] / ne_[..., None, None]
    J_wL = A_L @ W_P  # (N, 6, 3, 6)
    J_wL_B = -A_L @ W_B + np.concatenate([np.zeros((n, 6, 3, 3)), Bm], axis=-1)
    J_b = np.einsum("nki,nkij->nkj", e, W_P)  # rows of J_p
    J_b_B = -np.einsum("nki,nkij->nkj", e, W_B)

    # ---- the drift of the leg accelerations (A = A_B = 0): the J_dot V products
    u_acc0 = np.cross(omB[:, None], np.cross(omB[:, None], rho))  # U-joint centre
    tip_acc0 = np.cross(om[:, None], np.cross(om[:, None], r))  # upper joint centre
    wd0 = tip_acc0 - u_acc0
    bdd0 = _dot(ed, w) + _dot(e, wd0)
    edd0 = (wd0 - bdd0[..., None] * e - 2.0 * bd[..., None] * ed) / b[..., None]
    th1d = _dot(a1, om_L - omB[:, None])
    n_dot = np.cross(omB[:, None] + th1d[..., None] * a1, n_vec)
    lamd0 = (_dot(n_dot, omB[:, None] - om_L) - _dot(n_vec, np.cross(e, edd0)) - lam * _dot(n_vec, ed)) / ne_
    om_Ld0 = np.cross(e, edd0) + lamd0[..., None] * e + lam[..., None] * ed

    # ---- the four kinds of body
    M = np.zeros((n, 6, 6))
    M_B = np.zeros((n, 6, 6))
    G = np.zeros((n, 6))
    g = np.zeros((n, 6))
    for body, kind in ((d.support, "support"), (d.spindle, "spindle"), (d.cylinder, "cylinder")):
        Rc = _mv(R_L, np.broadcast_to(body.com, (n, 6, 3)))
        T_Rc = _tilde(Rc)
        if kind == "cylinder":
            J_T = W_P - T_Rc @ J_wL
            J_TB = -T_Rc @ J_wL_B
            origin0 = tip_acc0
        else:
            J_T = -T_Rc @ J_wL
            J_TB = W_B - T_Rc @ J_wL_B
            origin0 = u_acc0
        kT = origin0 + np.cross(om_Ld0, Rc) + np.cross(om_L, np.cross(om_L, Rc))
        if kind == "spindle":
            J_R = J_wL + e[..., :, None] * J_b[..., None, :] / P
            J_RB = J_wL_B + e[..., :, None] * J_b_B[..., None, :] / P
            Om = om_L + (bd / P)[..., None] * e
            kR = om_Ld0 + (bdd0 / P)[..., None] * e + (bd / P)[..., None] * ed
        else:
            J_R, J_RB, Om, kR = J_wL, J_wL_B, om_L, om_Ld0
        m_, mb_, G_, g_ = _body_terms(body, R_L, J_T, J_TB, J_R, J_RB, kT, kR, Om, g_I)
        M += m_.sum(1)
        M_B += mb_.sum(1)
        G += G_.sum(1)
        g += g_.sum(1)

    # Platform with payload: x = t + T_IM s, Omega = omega (eq. 28); base terms vanish.
    plat = d.platform_with_payload
    s_I = _mv(R_P, np.broadcast_to(plat.com, (n, 3)))
    J_T = np.concatenate([np.broadcast_to(I3, (n, 3, 3)), -_tilde(s_I)], axis=-1)
    J_R = np.concatenate([np.zeros((n, 3, 3)), np.broadcast_to(I3, (n, 3, 3))], axis=-1)
    kT = np.cross(om, np.cross(om, s_I))
    m_, mb_, G_, g_ = _body_terms(
        plat, R_P, J_T, np.zeros((n, 3, 6)), J_R, np.zeros((n, 3, 6)), kT, np.zeros((n, 3)), om, g_I
    )
    M += m_
    G += G_
    g += g_

    J_p = J_b
    rhs = _mv(M, A) + _mv(M_B, Ab) + G + g
    cond = np.linalg.cond(J_p)
    if np.any(~(cond < 1e8)):  # the same threshold as hexapod_pin.kinematics.singularity.PARALLEL_SINGULAR_COND
        k = int(np.argmax(~(cond < 1e8)))
        raise SingularityError("parallel", f"J_p is singular at sample {k} (cond = {cond[k]:.3g})", float(cond[k]))
    F = np.linalg.solve(np.swapaxes(J_p, -1, -2), rhs[..., None])[..., 0]
    return NewtonEulerResult(F=F, servo_moments=P * F, M=M, M_B=M_B, G=G, g=g, J_p=J_p)


__all__ = ["STANDARD_GRAVITY", "NewtonEulerModel", "NewtonEulerResult", "inverse_dynamics", "platform_dynamics"]
