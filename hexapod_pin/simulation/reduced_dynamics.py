"""The reduced formulation of the plant (``hexapod_pin.simulation.plant``): the loop closures solved in closed form at
every evaluation, the platform integrated in {I}; buffers reused across steps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._kernels.plant_step import (
    RK_SIZE,
    RK_STATUS,
    RK_V,
    RK_X,
    RK_XS,
    rk_begin,
    rk_end,
    rk_observe,
    rk_pose_twist,
    rk_rates,
    tree_state_rk,
)
from .._kernels.rotations import cardan_from_rotation, quaternion_to_rotation
from ..kinematics.workspace import limit_bounds
from ..model.hexapod_model import HexapodModel
from ..rotations import (
    CARDAN_SINGULAR_COS,
    cardan_angles,
)


class ReducedDynamics:
    """The reduced formulation's evaluations and steps (see the module docstring); buffers reused across steps.

    Each evaluation is four calls: the compiled tree state at the stage state, ``crba``, ``rnea`` and the compiled
    rates (platform acceleration, quaternion rate, the next stage state), on packed buffers
    (:mod:`hexapod_pin._kernels.plant_step`: ``rk`` holds the step's state and stages, ``ws`` the tree state).
    """

    def __init__(self, model: HexapodModel) -> None:
        self.model = model
        self.state = model.sample_state()
        self._m, self._d = model.model, model.data
        self._conv = model.crba_convention
        self.cf, self.ci = model.cf, model.ci
        self._pq, self._pv = model.platform_q, model.platform_v
        self.pitch = float(model.design.pitch)
        d = model.design
        #: The limits each step's end state is checked against (:func:`~hexapod_pin._kernels.plant_step.rk_end`).
        self.limits = np.array(limit_bounds(d), float)  # the shared round-off allowance included
        self._R = np.eye(3)
        self.rk = np.zeros(RK_SIZE)
        self._last: tuple | None = None  # (q, v, base row): the tree state returned by the last step, its base
        self.cache_hits = 0  # steps that continued from the last one's end state (a diagnostic for the tests)

    def is_last(self, q: np.ndarray) -> bool:
        """Whether ``q`` is the tree state returned by the last step (whose kernel outputs are in ``state``)."""
        return self._last is not None and self._last[0] is q

    def is_last_state(self, q: np.ndarray, v: np.ndarray) -> bool:
        """Whether ``(q, v)`` is the state the last step returned (``rk`` holds its platform coordinates)."""
        last = self._last
        return last is not None and last[0] is q and last[1] is v

    @property
    def status(self) -> float:
        """The last step's end-state status (``_kernels.plant_step.STATUS_*``: finite and within every limit, or
        not)."""
        return self.rk[RK_STATUS]

    def platform_pose_twist(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose ``(6,)`` (Cardan) and twist ``(6,)`` in {I} of a tree state."""
        out = np.empty(12)
        if self.is_last_state(q, v):  # rk holds this very state: one compiled call
            cb = rk_pose_twist(self.rk, self._R, out)
        else:
            x, V = self.platform(q, v)
            quaternion_to_rotation(x, 3, self._R)
            out[:3], out[6:] = x[:3], V
            cb = cardan_from_rotation(self._R, out)
        if cb < CARDAN_SINGULAR_COS:
            cardan_angles(self._R)  # raises the SingularityError with its message
        return out[:6], out[6:]

    def observe(self, k: int, pose: np.ndarray, twist: np.ndarray, b: np.ndarray, closure: np.ndarray) -> None:
        """Row ``k`` of the records (pose, twist, leg lengths, closure error) for the state the last step returned,
        in one compiled call (:func:`~hexapod_pin._kernels.plant_step.rk_observe`)."""
        if rk_observe(self.rk, self.state.ws, self.cf, self.ci, self._R, k, pose, twist, b, closure) < (
            CARDAN_SINGULAR_COS
        ):
            cardan_angles(self._R)  # raises the SingularityError with its message

    def platform(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``x = [t, quaternion] (7,)`` and the twist ``V`` in {I} of a tree state."""
        if self.is_last_state(q, v):
            return q[self._pq : self._pq + 7], self.rk[RK_V:RK_XS].copy()
        x = q[self._pq : self._pq + 7].copy()
        quaternion_to_rotation(x, 3, self._R)
        pv = self._pv
        V = np.concatenate([self._R @ v[pv : pv + 3], self._R @ v[pv + 3 : pv + 6]])
        return x, V

    def step(self, q, v, t, servo_moments, base0, base_half, base1, dt, integrator):
        """One step from the tree state ``(q, v)``; returns the new tree state (read-only arrays) and the work [J].

        ``base0``, ``base_half``, ``base1``: the base rows ``(24,)`` at ``t``, ``t + dt/2`` and ``t + dt``. When
        ``(q, v)`` are the arrays the last step returned, its end state (twist, tree state) is reused. The end
        state's status (finite, within the limits) is in :attr:`status` afterwards.
        """
        rk, st, cf, ci = self.rk, self.state, self.cf, self.ci
        ws = st.ws
        last = self._last
        self._last = None  # rk and ws change below: valid again only at the end
        if last is not None and last[0] is q and last[1] is v and last[2] is base0:
            self.cache_hits += 1  # rk's x, V and the workspace's tree state are this state already
        else:
            x, V = self.platform(q, v)
            rk[RK_X:RK_V] = x
            rk[RK_V:RK_XS] = V
            tree_state_rk(rk, RK_X, base0, cf, ci, ws)
        rk_begin(rk, servo_moments, self.pitch)
        m, d, tq, tv, ta = self._m, self._d, st.q, st.v, st.a
        crba, rnea, conv = pin.crba, pin.rnea, self._conv
        # Each stage: the rates at the stage state, then the next stage state and its tree state (one compiled call)
        rk4 = integrator == "rk4"
        if rk4:
            h = 0.5 * dt
            rk_rates(rk, 0, h, crba(m, d, tq, conv), rnea(m, d, tq, tv, ta), base0, base_half, cf, ci, ws)
            rk_rates(rk, 1, h, crba(m, d, tq, conv), rnea(m, d, tq, tv, ta), base_half, base_half, cf, ci, ws)
            rk_rates(rk, 2, dt, crba(m, d, tq, conv), rnea(m, d, tq, tv, ta), base_half, base1, cf, ci, ws)
            rk_rates(rk, 3, -1.0, crba(m, d, tq, conv), rnea(m, d, tq, tv, ta), base1, base1, cf, ci, ws)
        else:
            rk_rates(rk, 0, -1.0, crba(m, d, tq, conv), rnea(m, d, tq, tv, ta), base0, base0, cf, ci, ws)
        work = rk_end(rk, dt, rk4, base1, cf, ci, ws, self.limits)
        q1, v1 = tq.copy(), tv.copy()
        q1.flags.writeable = v1.flags.writeable = False  # the identity cache above relies on them staying as they are
        self._last = (q1, v1, base1)
        return q1, v1, work
