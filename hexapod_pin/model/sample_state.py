"""One tree state at a time, overwritten in place by the compiled kernel: the real-time loops' view of the model."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._kernels.layout import workspace_layout
from .._kernels.tree import (
    LEG_COLUMNS,
    tree_state_poses,
)
from .._kernels.tree import tree_state as _tree_state_kernel
from .arrays import EYE3, SHAPE_3, SHAPE_6, SHAPE_33, real_array

if TYPE_CHECKING:  # the model builds its sample state; the annotation only names it
    from .hexapod_model import HexapodModel


class SampleState:
    """One tree state, overwritten in place by the compiled kernel (:mod:`hexapod_pin._kernels.tree`).

    The real-time loops (controller, plant) call :meth:`update_pose` once per evaluation: the inputs checked
    (types, shapes, finite values), the outputs written into the same buffers, a few microseconds. All vectors
    in {I}; after an update:

    Attributes:
        q ``(nq,)``, v, a ``(nv,)``: the tree state (Pinocchio conventions).
        S_P, S_B: ``(nv, 6)``, ``v = S_P V + S_B V_B``.
        J_p, J_B: ``(6, 6)`` platform and base Jacobians (``b_dot = J_p V - J_B V_B``).
        legs: ``(6, 5)`` per leg: length [m], U-joint angles theta1, theta2 [rad], spherical cone angle [rad],
            length rate [m/s] (columns ``tree_kernel.LEG_*``).
        R, R_B: ``(3, 3)`` platform and base rotations of the last :meth:`update_pose`.
    """

    def __init__(self, model: HexapodModel) -> None:
        nv = model.nv
        self.model = model
        w = workspace_layout(model.nq, nv)
        #: Every output in one buffer (the kernel's workspace); the attributes are views into it.
        self.ws = np.zeros(w.size)
        ws = self.ws
        self.q, self.v, self.a = ws[w.q], ws[w.v], ws[w.a]
        self.S_P, self.S_B = ws[w.S_P].reshape(nv, 6), ws[w.S_B].reshape(nv, 6)
        self.J_p, self.J_B = ws[w.J_p].reshape(6, 6), ws[w.J_B].reshape(6, 6)
        self.legs = ws[w.legs].reshape(6, LEG_COLUMNS)
        self.R, self.R_B = ws[w.R].reshape(3, 3), ws[w.R_B].reshape(3, 3)
        self.R[:], self.R_B[:] = np.eye(3), np.eye(3)
        self._zero6, self._zero3 = np.zeros(6), np.zeros(3)
        self._constants = model.kernel_constants
        self.cf, self.ci = model.cf, model.ci
        self._moving = model.moving_base

    def update(
        self,
        R: np.ndarray,
        t: np.ndarray,
        V: np.ndarray,
        A: np.ndarray,
        R_B: np.ndarray | None = None,
        t_B: np.ndarray | None = None,
        V_B: np.ndarray | None = None,
        A_B: np.ndarray | None = None,
    ) -> SampleState:
        """Fill the state from the platform rotation ``R (3, 3)``, TCP position ``t (3,)``, twist and acceleration
        ``(6,)`` in {I}, and the base's (``None``: at rest at {I}; a fixed-base model ignores them).

        Checked: real numbers of these shapes, finite and within ``MAX_MAGNITUDE`` (:func:`real_array`; the compiled
        kernel does not check bounds), else :class:`InputError` naming the argument.
        """
        z6, z3 = self._zero6, self._zero3
        R, t = real_array(R, SHAPE_33, "R"), real_array(t, SHAPE_3, "t")
        V, A = real_array(V, SHAPE_6, "V"), real_array(A, SHAPE_6, "A")
        if self._moving:
            R_B = EYE3 if R_B is None else real_array(R_B, SHAPE_33, "R_B")
            t_B = z3 if t_B is None else real_array(t_B, SHAPE_3, "t_B")
            V_B = z6 if V_B is None else real_array(V_B, SHAPE_6, "V_B")
            A_B = z6 if A_B is None else real_array(A_B, SHAPE_6, "A_B")
        else:
            R_B, t_B, V_B, A_B = EYE3, z3, z6, z6
        _tree_state_kernel(
            R, t, V, A, R_B, t_B, V_B, A_B, *self._constants,
            self.q, self.v, self.a, self.S_P, self.S_B, self.J_p, self.J_B, self.legs,
        )  # fmt: skip
        return self

    def update_pose(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> SampleState:
        """:meth:`update` from Cardan poses ``(6,)`` [m, rad], checked as :meth:`update` (NaN is an InputError).

        A missing base pose, twist or acceleration is that of a base at rest at {I} (each on its own); a fixed-base
        model ignores all three.
        """
        z6 = self._zero6
        pose, twist = real_array(pose, SHAPE_6, "pose"), real_array(twist, SHAPE_6, "twist")
        acceleration = real_array(acceleration, SHAPE_6, "acceleration")
        if self._moving:
            base_pose = z6 if base_pose is None else real_array(base_pose, SHAPE_6, "base_pose")
            base_twist = z6 if base_twist is None else real_array(base_twist, SHAPE_6, "base_twist")
            base_acceleration = (
                z6 if base_acceleration is None else real_array(base_acceleration, SHAPE_6, "base_acceleration")
            )
        else:
            base_pose = base_twist = base_acceleration = z6
        tree_state_poses(pose, twist, acceleration, base_pose, base_twist, base_acceleration, self.cf, self.ci,
                         self.ws)  # fmt: skip
        return self
