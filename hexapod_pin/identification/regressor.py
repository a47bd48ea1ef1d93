"""The payload regressor: the six servo moments are linear in the payload's 10 inertial parameters.

The payload is rigidly fixed to the platform, so it adds its inertia to the platform's free-flyer joint of the tree
(:mod:`hexapod_pin.model.hexapod_model`), and nothing else. For a tree state ``(q, v, a)`` Pinocchio's ``bodyRegressor``
gives the spatial force (in the platform frame {M}) that a body with parameters ``theta`` needs for its motion, gravity
included:

    f_M = Y_body(v_M, a_M - g_M) theta,      (6, 10)

with the platform's velocity ``v_M`` and acceleration ``a_M`` in its own frame and gravity ``g_M`` seen there
(``data.v`` and ``data.a_gf`` of the platform joint after ``rnea``; the same matrix as
``jointBodyRegressor``, which, like ``computeJointTorqueRegressor``, rejects the mimic model, and as the platform
joint's column block of ``computeJointTorqueRegressor`` on the helical model: a test checks both). On the tree's
generalised forces it acts on the platform free-flyer's six velocity rows only. The loop closures project the tree
forces onto the platform twist as in :mod:`hexapod_pin.dynamics.platform` (``J_p^T F = S_P^T tau``), so

    servo moments = P J_p^-T S_P^T tau = moments without payload + W theta,
    W = P J_p^-T S_P[platform rows]^T Y_body,                                     (6, 10) per sample

with ``P`` the screw pitch. ``theta`` is in the platform frame {M} (origin at the TCP), Pinocchio's order
(:mod:`hexapod_pin.identification.parameters`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from ..design.hexapod import MAX_NAME_LENGTH, HexapodDesign
from ..dynamics.platform import as_model, base_acceleration_batch, inverse_dynamics
from ..errors import InputError
from ..kinematics.workspace import require_in_workspace
from ..model.arrays import pose_batch
from ..model.hexapod_model import HexapodModel
from ..states import accepts_states
from .parameters import parameters_from_body


def payload_free(design: HexapodDesign) -> HexapodDesign:
    """``design`` without its payload (the known part of the machine)."""
    if not isinstance(design, HexapodDesign):
        raise InputError(f"design: expected a HexapodDesign, got {type(design).__name__}")
    if design.payload is None:
        return design
    suffix = " (no payload)"
    return dataclasses.replace(design, payload=None, name=design.name[: MAX_NAME_LENGTH - len(suffix)] + suffix)


@accepts_states
def payload_regressor(
    model: HexapodModel | HexapodDesign,
    pose: object,
    twist: object,
    acceleration: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    base_acceleration: object | None = None,
    *,
    check_workspace: bool = True,
) -> np.ndarray:
    """The servo moments per unit payload parameter, ``W (N, 6, 10)`` [N m per kg, kg m, kg m^2].

    ``inverse_dynamics(design with payload).servo_moments == inverse_dynamics(design without).servo_moments
    + W @ theta`` (a test checks it to 1e-10), ``theta`` the payload's parameters in {M}
    (:func:`~hexapod_pin.identification.parameters.parameters_from_body`). ``W`` depends on the machine's geometry
    and the motion only, not on any body's inertia.

    Args:
        model: a :class:`~hexapod_pin.model.hexapod_model.HexapodModel` (any spindle variant) or a design (its default
        model).
        pose, twist, acceleration: platform states ``(N, 6)`` in {I} (``[t_ddot; omega_dot]``), as
            :func:`~hexapod_pin.dynamics.platform.inverse_dynamics`.
        base_pose, base_twist, base_acceleration: the base's motion ``(N, 6)`` in {I}, ``None`` for a base at rest.
        check_workspace: raise :class:`~hexapod_pin.errors.WorkspaceError` for poses outside the workspace.
    """
    hm = as_model(model)
    p = pose_batch(pose, "pose")
    n = p.shape[0]
    V, A = pose_batch(twist, "twist", n), pose_batch(acceleration, "acceleration", n)
    if (base_pose is not None or base_twist is not None) and not hm.moving_base:
        raise InputError("base motion given to a fixed-base model: build it with moving_base=True")
    Ab = base_acceleration_batch(hm, base_acceleration, n)
    z = pose_batch(base_pose, "base_pose", n) if base_pose is not None else np.zeros((n, 6))
    Vb = pose_batch(base_twist, "base_twist", n) if base_twist is not None else np.zeros((n, 6))
    Ab = Ab if Ab is not None else np.zeros((n, 6))
    if check_workspace:
        require_in_workspace(hm.design, p, z if base_pose is not None else None)
    q, v, a, S_P, _, J_p, _, _ = hm.compiled_arrays(p, V, A, z, Vb, Ab)
    m, d = hm.model, hm.data
    jp, pv = hm.platform_joint, hm.platform_v
    Y = np.empty((n, 6, 10))
    for k in range(n):
        pin.rnea(m, d, q[k], v[k], a[k])  # fills the platform's v and a - g (a_gf) in its frame
        Y[k] = pin.bodyRegressor(d.v[jp], d.a_gf[jp])
    gen = np.einsum("nji,njk->nik", S_P[:, pv : pv + 6], Y)  # S_P^T tau: the tree force on the platform rows only
    W = hm.design.pitch * np.linalg.solve(np.swapaxes(J_p, -1, -2), gen)
    if not np.isfinite(W).all():
        raise InputError("pose, twist, acceleration: the regressor is not finite (a state too large)")
    return W


def payload_moments(
    model: HexapodModel | HexapodDesign,
    pose: object,
    twist: object,
    acceleration: object,
    base_pose: object | None = None,
    base_twist: object | None = None,
    base_acceleration: object | None = None,
    *,
    check_workspace: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """The regressor ``W (N, 6, 10)`` and the servo moments of the machine without its payload ``(N, 6)`` [N m].

    ``model``'s design is taken without its payload (:func:`payload_free`); a model (not a design) is used for the
    regressor and rebuilt without its payload (same spindle variant) for the moments.
    """
    hm = as_model(model)
    W = payload_regressor(
        hm, pose, twist, acceleration, base_pose, base_twist, base_acceleration, check_workspace=check_workspace
    )
    bare = payload_free(hm.design)
    bare_model = hm if bare is hm.design else _bare_model(hm, bare)
    M0 = inverse_dynamics(
        bare_model, pose, twist, acceleration, base_pose, base_twist, base_acceleration, check_workspace=False
    ).servo_moments
    return W, M0


#: Payload-free models of the models seen last (model, its payload-free twin); a few, most recent last.
_BARE: list[tuple[HexapodModel, HexapodModel]] = []


def _bare_model(hm: HexapodModel, bare: HexapodDesign) -> HexapodModel:
    for full, twin in _BARE:
        if full is hm:
            return twin
    twin = HexapodModel(bare, spindle=hm.spindle, moving_base=hm.moving_base, gravity=hm.gravity)
    _BARE.append((hm, twin))
    del _BARE[:-4]
    return twin


def design_parameters(design: HexapodDesign) -> np.ndarray:
    """The parameters ``(10,)`` of ``design``'s payload (zeros without one)."""
    return np.zeros(10) if design.payload is None else parameters_from_body(design.payload)


__all__ = ["design_parameters", "payload_free", "payload_moments", "payload_regressor"]
