"""The platform dynamics of one sample at a time (paper section 4), for the real-time loops: :class:`SampleDynamics`,
the compiled tree state plus one ``rnea`` for an inverse dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._kernels.projections import platform_terms, project
from ..model.hexapod_model import HexapodModel
from .result import _gravity_shortcut


class SampleDynamics:
    """The platform-coordinate dynamics of one sample at a time, for real-time loops (controller, plant).

    The compiled tree state (:class:`~hexapod_pin.model.hexapod_model.SampleState`) plus Pinocchio: an inverse dynamics
    is one ``rnea``, ``J_p^T F = S_P^T rnea(q, v, S_P A + S_B A_B + c)`` (the same equation as :func:`inverse_dynamics`,
    whose terms are that ``rnea`` split by linearity); the terms ``M, M_B, G, g`` add one ``crba`` and two ``rnea``.
    Inputs are arrays ``(6,)`` in {I}, checked by the tree state
    (:meth:`~hexapod_pin.model.hexapod_model.SampleState.update_pose`). The returned arrays are owned by this object and
    overwritten by the next call; copy them to keep them.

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
        platform_terms(st.S_P, st.S_B, M_t, h_t, g_t, up, self.model.ci, self.M, self.M_B, self.G, self.g)
        return self.M, self.M_B, self.G, self.g
