"""A numpy oracle of the tree state's closed-form leg kinematics, the twin of the compiled kernel
(:mod:`hexapod_pin._kernels.tree`): the same formulas written with batched numpy, for the tests only.

The package computes the tree state once, compiled (``HexapodModel.tree_state``, ``method="compiled"``); this
oracle and Pinocchio's closure constraints (``method="constraints"``) are the two independent paths it is held
against.
"""

from __future__ import annotations

import numpy as np

from hexapod_pin import HexapodModel
from hexapod_pin.kinematics.inverse import LegKinematics, inverse_kinematics
from hexapod_pin.model.arrays import free_flyer_rows
from hexapod_pin.model.hexapod_model import TreeState
from hexapod_pin.rotations import cross, skew


def tree_state_numpy(model: HexapodModel, p, V, A, z=None, Vb=None, Ab=None) -> TreeState:
    """The tree state of platform states ``p, V, A (N, 6)`` and base states (``None``: at rest), in numpy."""
    n = p.shape[0]
    z = np.zeros((n, 6)) if z is None else z
    Vb = np.zeros((n, 6)) if Vb is None else Vb
    Ab = np.zeros((n, 6)) if Ab is None else Ab
    legs = inverse_kinematics(model.design, p, z if model.moving_base else None)
    q = model.configuration(p, z if model.moving_base else None)
    S_P, S_B, a = np.zeros((n, model.nv, 6)), np.zeros((n, model.nv, 6)), np.zeros((n, model.nv))
    free_flyer_rows(np.swapaxes(legs.R_IM, -1, -2), V, A, model.platform_v, S_P, a)
    if model.moving_base:
        free_flyer_rows(np.swapaxes(legs.R_IB, -1, -2), Vb, Ab, model.base_v, S_B, a)
    leg_rows(model, legs, V, Vb, S_P, S_B, a)
    v = np.einsum("nij,nj->ni", S_P, V) + np.einsum("nij,nj->ni", S_B, Vb)
    lv = model.leg_v.ravel()
    a[:, lv] += np.einsum("nij,nj->ni", S_P[:, lv], A) + np.einsum("nij,nj->ni", S_B[:, lv], Ab)
    return TreeState(q=q, v=v, a=a, S_P=S_P, S_B=S_B, legs=legs)


def leg_rows(
    model: HexapodModel,
    legs: LegKinematics,
    V: np.ndarray,
    Vb: np.ndarray,
    S_P: np.ndarray,
    S_B: np.ndarray,
    a: np.ndarray,
) -> None:
    """Fill the leg rows of ``S_P``, ``S_B`` and the leg drift accelerations of ``a`` (in place), in closed form.

    With the support frame ``R_L = R_IB R_BU Rx(theta1) Ry(theta2)`` (axes ``x_L, y_L``, ``z_L = e``), the upper
    joint's velocity relative to the U-joint centre ``w = W_P V - W_B V_B`` (``W = [I, -[arm]x]``) and
    ``s = e_dot - omega_B x e`` (the leg direction's rate relative to the base):

        b_dot = e . w,   theta2_dot = x_L . s,   theta1_dot = -(y_L . s) / cos(theta2),

    because the U-joint turns the leg by ``theta1_dot a1 + theta2_dot y_L`` relative to the base, and
    ``a1 = c2 x_L + s2 e`` in the support frame. Differentiating with ``A = A_B = 0`` gives the drift:
    ``s_dot = e_ddot - omega_B x e_dot``, ``x_L_dot = omega_L x x_L`` (same for ``y_L``), and
    ``theta1_ddot = -(y_L_dot . s + y_L . s_dot) / c2 + theta1_dot theta2_dot tan(theta2)``.
    """
    n = V.shape[0]
    e, b = legs.unit_vectors, legs.b
    r, rho = legs.platform_arms, legs.base_arms
    th1, th2 = legs.u_joint_angles[..., 0], legs.u_joint_angles[..., 1]
    c1, s1, c2, s2 = np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2)
    R_IU = np.einsum("nij,kjl->nkil", legs.R_IB, model.design.u_joint_rotations)  # (n, 6, 3, 3)
    a1 = R_IU[..., 0]
    # x_L = R_IU Rx(th1) Ry(th2) e_x, y_L = R_IU Rx(th1) e_y.
    x_U = np.stack([c2, s1 * s2, -c1 * s2], axis=-1)
    y_U = np.stack([np.zeros_like(th1), c1, s1], axis=-1)
    x_L = np.einsum("nkij,nkj->nki", R_IU, x_U)
    y_L = np.einsum("nkij,nkj->nki", R_IU, y_U)
    I3 = np.broadcast_to(np.eye(3), (n, 6, 3, 3))
    W_P = np.concatenate([I3, -skew(r)], axis=-1)
    W_B = np.concatenate([I3, -skew(rho)], axis=-1)
    w = np.einsum("nkij,nj->nki", W_P, V) - np.einsum("nkij,nj->nki", W_B, Vb)
    om, omB = V[:, None, 3:], Vb[:, None, 3:]
    bd = np.sum(e * w, axis=-1)
    ed = (w - bd[..., None] * e) / b[..., None]
    sv = ed - cross(omB, e)
    t2d = np.sum(x_L * sv, axis=-1)
    t1d = -np.sum(y_L * sv, axis=-1) / c2
    zero3 = np.zeros((n, 6, 3))
    rows_P = np.stack(
        [
            -np.einsum("nki,nkij->nkj", y_L, W_P) / (b * c2)[..., None],
            np.einsum("nki,nkij->nkj", x_L, W_P) / b[..., None],
            np.einsum("nki,nkij->nkj", e, W_P),
        ],
        axis=2,
    )  # (n, 6 legs, 3 joints, 6)
    rows_B = np.stack(
        [
            (np.einsum("nki,nkij->nkj", y_L, W_B) / b[..., None] - np.concatenate([zero3, x_L], -1)) / c2[..., None],
            -np.einsum("nki,nkij->nkj", x_L, W_B) / b[..., None] - np.concatenate([zero3, y_L], -1),
            -np.einsum("nki,nkij->nkj", e, W_B),
        ],
        axis=2,
    )
    # Drift: w_dot, b_ddot, e_ddot, s_dot with A = A_B = 0.
    wd = cross(om, cross(om, r)) - cross(omB, cross(omB, rho))
    bdd = np.sum(ed * w, axis=-1) + np.sum(e * wd, axis=-1)
    edd = (wd - bdd[..., None] * e - 2.0 * bd[..., None] * ed) / b[..., None]
    sd = edd - cross(omB, ed)
    om_L = omB + t1d[..., None] * a1 + t2d[..., None] * y_L
    t2dd = np.sum(cross(om_L, x_L) * sv, axis=-1) + np.sum(x_L * sd, axis=-1)
    t1dd = -(np.sum(cross(om_L, y_L) * sv, axis=-1) + np.sum(y_L * sd, axis=-1)) / c2 + t1d * t2d * s2 / c2
    drift = np.stack([t1dd, t2dd, bdd], axis=-1)  # (n, 6, 3)
    scale = np.array([1.0, 1.0, model.stroke_scale])
    lv = model.leg_v  # (6, 3)
    S_P[:, lv] = rows_P * scale[None, None, :, None]
    if model.moving_base:  # a fixed base has no velocity to map (its twist is zero by construction)
        S_B[:, lv] = rows_B * scale[None, None, :, None]
    a[:, lv] = drift * scale
