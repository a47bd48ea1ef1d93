"""The tree's dynamics with its six loop closures (paper section 4): the KKT system, partitioned for a prescribed
base motion, Baumgarte-stabilised."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_non_negative, as_vector, require_finite
from ..errors import InputError, InputTypeError


class ConstrainedDynamics:
    """The loop-closure constrained dynamics of :class:`~hexapod_pin.model.hexapod_model.HexapodModel` (a base
    class of it): the tree's KKT system with the closures, Baumgarte-stabilised, and the closures' residual,
    Jacobian and acceleration from Pinocchio's frames."""

    def constrained_dynamics(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau: np.ndarray,
        base_acceleration: np.ndarray | None = None,
        baumgarte: tuple[float, float] = (0.0, 0.0),
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tree accelerations ``a`` ``(nv,)``, closure forces ``(18,)`` [N] and base forces for one state, exactly.

        Solves ``M_t a + h = tau + K^T lambda``, ``K a = -gamma - Kd K v - Kp e`` (Baumgarte gains
        ``(Kp, Kd)`` [1/s^2, 1/s] on the closure error ``e`` in {I}) with Pinocchio's KKT solver
        (``pin.forwardDynamics`` with the constraint Jacobian and drift). With a moving base the base acceleration is
        prescribed exactly by six more constraint rows ``a_base = base_acceleration``; their multipliers are the
        generalised force that drives the base.
        ``lambda`` is the force the cylinder tip receives from the platform, in {I}. The third output is the
        generalised force ``(6,)`` that drives the prescribed base (empty for a fixed base): the base's power is
        its dot product with the base velocity.

        Args:
            q, v, tau: tree configuration ``(nq,)``, velocity and generalised force ``(nv,)``.
            base_acceleration: the base free-flyer's Pinocchio acceleration ``(6,)`` (local frame), moving base only.
            baumgarte: ``(Kp, Kd)``, finite and >= 0.

        Raises:
            InputError: naming the argument (type, shape, NaN, infinity, magnitude), or the state when the
                accelerations overflow.
        """
        q, v, tau = self.configuration_vector(q), as_vector(v, "v", self.nv), as_vector(tau, "tau", self.nv)
        if base_acceleration is not None:
            if not self.moving_base:
                raise InputError("base_acceleration given to a fixed-base model: build it with moving_base=True")
            base_acceleration = as_vector(base_acceleration, "base_acceleration", 6)
        if not isinstance(baumgarte, (tuple, list)) or len(baumgarte) != 2:
            raise InputTypeError(f"baumgarte: expected a pair (Kp, Kd), got {baumgarte!r:.80}")
        gains = (as_non_negative(baumgarte[0], "baumgarte Kp"), as_non_negative(baumgarte[1], "baumgarte Kd"))
        out = self.constrained_dynamics_checked(q, v, tau, base_acceleration, gains)
        require_finite(out[0], "q, v, tau: the accelerations")
        require_finite(out[1], "q, v, tau: the closure forces")
        require_finite(out[2], "q, v, tau: the base forces")
        return out

    def constrained_dynamics_checked(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau: np.ndarray,
        base_acceleration: np.ndarray | None,
        baumgarte: tuple[float, float],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`constrained_dynamics` on validated ``float64`` inputs (the plant's integrators)."""
        m, d = self.model, self.data
        nv = self.nv
        ab = self._zero6 if base_acceleration is None else base_acceleration
        if self.spindle == "mimic":  # Pinocchio's KKT solver rejects mimic joints: the dense partitioned solve
            return self._partitioned_dynamics(q, v, tau, ab, baumgarte)
        pin.computeAllTerms(m, d, q, v)  # crba, the bias forces, the joint Jacobians (used below and by the KKT)
        K = self._closure_jacobian()
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))  # the closure points' acceleration at a = 0: the drift
        gamma = self._closure_drift(K, v, baumgarte)
        J, drift = self._kkt_jacobian, self._kkt_drift
        J[:18] = K
        drift[:18] = gamma
        if self.moving_base:  # the prescribed base: six more rows, a_base = base_acceleration
            drift[18:] = -ab
        a = pin.forwardDynamics(m, d, tau, J, drift).copy()  # J a = -drift, M a + h = tau + J^T lambda
        lam_all = d.lambda_c
        return a, lam_all[:18].copy(), lam_all[18:].copy()

    def _closure_drift(self, K: np.ndarray, v: np.ndarray, baumgarte: tuple[float, float]) -> np.ndarray:
        """``gamma + Kd K v + Kp e`` after a forward kinematics at zero acceleration."""
        gamma = self._closure_acceleration()
        kp, kd = baumgarte
        if kp or kd:
            gamma = gamma + kd * (K @ v) + kp * self._closure_vector()
        return gamma

    def _partitioned_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, ab: np.ndarray, baumgarte: tuple[float, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same KKT system solved densely with the base rows moved to the right-hand side (any spindle model)."""
        m, d = self.model, self.data
        nv = self.nv
        M_t = pin.crba(m, d, q)
        h = pin.rnea(m, d, q, v, np.zeros(nv))
        pin.computeJointJacobians(m, d, q)
        K = self._closure_jacobian()
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))
        gamma = self._closure_drift(K, v, baumgarte)
        ab = ab if self.moving_base else np.zeros(0)
        kn, fr = self._known_slice, self._free_slice  # the base's velocities come first in the tree
        nf = self.nv - (6 if self.moving_base else 0)
        K_f = K[:, fr]
        kkt = np.zeros((nf + 18, nf + 18))
        kkt[:nf, :nf] = M_t[fr, fr]
        kkt[:nf, nf:] = -K_f.T
        kkt[nf:, :nf] = K_f
        rhs = np.concatenate([tau[fr] - h[fr] - M_t[fr, kn] @ ab, -gamma - K[:, kn] @ ab])
        sol = np.linalg.solve(kkt, rhs)
        a = np.empty(nv)
        a[fr] = sol[:nf]
        a[kn] = ab
        lam = sol[nf:]
        tau_base = M_t[kn] @ a + h[kn] - tau[kn] - K[:, kn].T @ lam
        return a, lam, tau_base

    def _closure_vector(self) -> np.ndarray:
        """Tip minus anchor positions in {I}, ``(18,)`` [m], from the joint placements of the last kinematics."""
        d = self.data
        P = d.oMi[self.platform_joint]
        tips = np.array([d.oMi[j].translation for j in self._stroke_joints])
        return (tips - self.design.platform_anchors @ P.rotation.T - P.translation).ravel()

    def _closure_jacobian(self) -> np.ndarray:
        m, d = self.model, self.data
        K = np.empty((18, self.nv))
        for i in range(6):
            Jt = pin.getFrameJacobian(m, d, int(self.tip_frames[i]), pin.LOCAL_WORLD_ALIGNED)
            Ja = pin.getFrameJacobian(m, d, int(self.anchor_frames[i]), pin.LOCAL_WORLD_ALIGNED)
            K[3 * i : 3 * i + 3] = Jt[:3] - Ja[:3]
        return K

    def _closure_acceleration(self) -> np.ndarray:
        m, d = self.model, self.data
        out = np.empty(18)
        for i in range(6):
            at = pin.getFrameClassicalAcceleration(m, d, int(self.tip_frames[i]), pin.LOCAL_WORLD_ALIGNED).linear
            aa = pin.getFrameClassicalAcceleration(m, d, int(self.anchor_frames[i]), pin.LOCAL_WORLD_ALIGNED).linear
            out[3 * i : 3 * i + 3] = at - aa
        return out
