"""The plant: constrained forward dynamics of the open tree with its six loop closures, driven by a controller.

Two formulations of the same constrained dynamics, on the exact (helical) spindle model by default:

- ``formulation="reduced"`` (default): the closures are solved exactly, in closed form, at every evaluation
  (:mod:`hexapod_pin._kernels.tree`): the tree state follows from the platform's, ``v = S_P V + S_B V_B`` with
  ``K S_P = 0`` (the null-space, or embedding, method), and the platform accelerates by
  ``M A = J_p^T F - S_P^T rnea(q, v, c + S_B A_B)``, ``M = S_P^T crba(q) S_P``. One ``crba``, one ``rnea`` and
  two compiled calls per evaluation; the loop-closure error is round-off (no drift, nothing to stabilise).
- ``formulation="tree"``: :meth:`hexapod_pin.model.hexapod_model.HexapodModel.constrained_dynamics`, the tree's KKT
  system with the closure constraints, Baumgarte-stabilised, and the base accelerations prescribed exactly (a
  partitioned solve: with a fixed base this is what ``pin.constraintDynamics`` computes). Its closure error is the
  Baumgarte drift; kept as the independent check of the reduced one (a test compares their trajectories).

- Integrators at a fixed step: ``"rk4"`` and ``"euler"``, semi-implicit Euler (velocity first, then the pose
  with the new velocity). The reduced formulation integrates the platform's position, quaternion (renormalised)
  and twist in {I}; the tree formulation the embedded tree coordinates (``pin.integrate`` for Euler).
  Baumgarte gains are checked against the step: ``sqrt(Kp) dt > 0.5`` is refused.
- Servo moments act as ideal torque generators (the paper's assumption), optionally saturated.
- Each step checks for non-finite values (raises) and the stroke and U-joint limits; each control sample also
  checks the loop-closure error and the spherical-joint cone angles (which need the inverse kinematics). A limit
  is an event naming the leg and the limit (by default :class:`~hexapod_pin.errors.WorkspaceError` with the
  partial result attached). Each sample keeps an energy account: kinetic + potential energy against the work
  of the servos and of the base.
- The controller runs at its own rate; its output is held between samples (zero-order hold), optionally one
  sample late (a computation or measurement delay).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .._checks import as_non_negative, as_positive, as_scalar, as_vector, require_design, require_finite
from .._kernels.layout import BASE_SIZE
from .._kernels.plant_step import STATUS_LIMIT
from .._kernels.tree import (
    LEG_B,
    LEG_SPHERICAL,
    LEG_THETA1,
    LEG_THETA2,
)
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError, WorkspaceError
from ..kinematics.inverse import inverse_kinematics
from ..kinematics.workspace import limit_bounds
from ..model.arrays import real_array
from ..model.hexapod_model import HexapodModel
from ..model.tree import DEFAULT_SPINDLE
from ..rotations import (
    cardan_angles,
    cross,
    matrix_from_quaternion,
    quaternion_from_matrix,
    rotation_matrix,
)
from .reduced_dynamics import ReducedDynamics
from .trajectories import Motion

#: The plant's formulations of the constrained dynamics (see the module docstring).
FORMULATIONS = ("reduced", "tree")

#: Largest allowed ``sqrt(Kp) dt`` of the Baumgarte stabilisation (a run diverged at 1 with dt = 1e-3).
MAX_BAUMGARTE_STEP = 0.5
#: Default Baumgarte natural frequency [rad/s], a double pole: fixed, not scaled with the step, so that the
#: stabilisation term stays O(1) in the dynamics and RK4 keeps its fourth order (``sqrt(Kp) dt = 0.1`` at 1 ms).
BAUMGARTE_OMEGA = 100.0
#: Largest number of samples of one run (the records are held in memory).
MAX_SAMPLES = 100_000_000


class Plant:
    """The simulated hexapod.

    Args:
        design: the real hexapod.
        spindle: the plant's spindle model, ``"helical"`` (exact; the one default,
            :data:`~hexapod_pin.model.tree.DEFAULT_SPINDLE`), ``"mimic"`` (exact) or ``"armature"``.
        dt: integration step [s].
        integrator: ``"rk4"`` or ``"euler"`` (semi-implicit).
        formulation: ``"reduced"`` (closures solved exactly; default) or ``"tree"`` (KKT with Baumgarte).
        baumgarte: ``(Kp, Kd)`` [1/s^2, 1/s] of the tree formulation; default a double pole at
            :data:`BAUMGARTE_OMEGA`. The reduced formulation has no closure drift to stabilise and refuses gains.
        saturation: clip the servo moments at this magnitude [N m], finite and > 0; ``True`` for the motor's peak
            torque; ``None`` or ``False`` for none. Clipped samples are counted per leg (the run's events,
            ``info["saturation_clipped"]`` and :meth:`SimulationResult.metrics`'s ``"saturation"``).
        closure_tolerance: closure error [m], finite and > 0, above which a run stops (a sign of a failed
            integration).
    """

    def __init__(
        self,
        design: HexapodDesign,
        *,
        spindle: str = DEFAULT_SPINDLE,
        dt: float = 2.5e-4,
        integrator: str = "rk4",
        formulation: str = "reduced",
        baumgarte: tuple[float, float] | None = None,
        saturation: float | bool | None = None,
        closure_tolerance: float = 1e-4,
    ) -> None:
        require_design(design)
        self.design = design
        if not isinstance(formulation, str) or formulation not in FORMULATIONS:
            raise InputError(f"formulation: expected one of {FORMULATIONS}, got {formulation!r}")
        if formulation == "reduced" and baumgarte is not None:
            raise InputError(
                "baumgarte: the reduced formulation solves the closures exactly and has no drift to stabilise; "
                "use formulation='tree'"
            )
        self.formulation = formulation
        self.model = HexapodModel(design, spindle=spindle, moving_base=True)
        self.dt = as_positive(dt, "dt")
        if not isinstance(integrator, str) or integrator not in ("rk4", "euler"):
            raise InputError(f"integrator: expected 'rk4' or 'euler', got {integrator!r}")
        self.integrator = integrator
        self.baumgarte: tuple[float, float] | None = None  # the reduced formulation has no closure drift
        if formulation == "tree":
            if baumgarte is None:
                w = BAUMGARTE_OMEGA
                baumgarte = (w * w, 2.0 * w)
            kp, kd = (as_scalar(baumgarte[0], "baumgarte Kp"), as_scalar(baumgarte[1], "baumgarte Kd"))
            if kp < 0 or kd < 0:
                raise InputError(f"baumgarte: gains must be >= 0, got {baumgarte}")
            if math.sqrt(kp) * self.dt > MAX_BAUMGARTE_STEP:
                raise InputError(
                    f"baumgarte: sqrt(Kp) * dt = {math.sqrt(kp) * self.dt:.3g} > {MAX_BAUMGARTE_STEP}: "
                    "unstable with this step"
                )
            self.baumgarte = (kp, kd)
        if saturation is True:
            saturation = design.motor_torque_peak
        #: The clipping limit [N m], or ``None``.
        self.saturation = None if saturation is None or saturation is False else as_positive(saturation, "saturation")
        self.closure_tolerance = as_positive(closure_tolerance, "closure_tolerance")
        #: The limits' accepted ranges, with the package's one round-off allowance (:func:`limit_bounds`).
        self.limit_bounds = limit_bounds(design)
        m = self.model
        self._pq, self._pv = m.platform_q, m.platform_v
        self._bq, self._bv = m.base_q, m.base_v
        self._leg_q = m.leg_q.ravel()
        self._leg_v = m.leg_v.ravel()
        self._base_motion: Motion | None = None  # the motion tabulated by prepare_base, and its rows
        self.base_row_views: list[np.ndarray] = []
        if formulation == "reduced":
            self.reduced = ReducedDynamics(self.model)

    # ------------------------------------------------------------------ base and platform state
    def base_coordinates(self, base: Motion, t: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The base free-flyer's ``q`` (N, 7), ``v`` (N, 6) and ``a`` (N, 6) (Pinocchio, local) at times ``t``."""
        return base_coordinates(require_motion(base, "base").sample(t))

    def prepare_base(self, base: Motion, duration: float) -> None:
        """Tabulate the base motion on the half-step grid of the integrators (RK4's stage times), once per run:
        the rows of the reduced formulation, and the base free-flyer's coordinates for the tree formulation."""
        require_motion(base, "base")
        duration = as_non_negative(duration, "duration")
        if duration > MAX_SAMPLES * self.dt:
            raise InputError(f"duration: {duration} s is more than {MAX_SAMPLES} steps of {self.dt} s")
        n = round(duration / self.dt) + 2
        s = base.sample(np.arange(2 * n + 1) * (0.5 * self.dt))
        self._base_table = base_coordinates(s) if self.formulation == "tree" else None
        self._base_rows = base_rows(s)
        self.base_row_views = list(self._base_rows)
        self._base_motion = base

    def _base_index(self, base: Motion, t: float, ahead: int = 0) -> int | None:
        """Index of ``t`` in the base table (``ahead`` more half-steps must be in it too), ``None`` off its grid."""
        i = round(t / (0.5 * self.dt))
        on_grid = abs(i * 0.5 * self.dt - t) < 1e-9 * self.dt
        return i if self._base_motion is base and on_grid and i + ahead < len(self.base_row_views) else None

    def _base_at(self, base: Motion, t: float) -> np.ndarray:
        """The base row ``(24,)`` at ``t``: rotation, origin, twist and acceleration in {I} (tabulated on the grid)."""
        i = self._base_index(base, t)
        if i is not None:
            return self.base_row_views[i]  # the same object for the same time (the reduced step's cache key)
        return base_rows(base.sample(t))[0]

    def platform_state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The platform pose ``(6,)`` and twist ``[t_dot; omega]`` in {I} from a tree state ``q (nq,)``, ``v (nv,)``."""
        q, v = self._state(q, v)
        if self.formulation == "reduced":
            return self.reduced.platform_pose_twist(q, v)
        R = matrix_from_quaternion(q[self._pq + 3 : self._pq + 7])
        pose = np.concatenate([q[self._pq : self._pq + 3], cardan_angles(R)])
        twist = np.concatenate([R @ v[self._pv : self._pv + 3], R @ v[self._pv + 3 : self._pv + 6]])
        return pose, twist

    def _state(self, q: object, v: object) -> tuple[np.ndarray, np.ndarray]:
        """A tree state ``(q, v)`` checked (:func:`~hexapod_pin._checks.as_vector`; the arrays themselves when they
        are ``float64`` of the right shapes, so that the reduced step's identity cache still recognises them)."""
        return self.model.configuration_vector(q), as_vector(v, "v", self.model.nv)

    def leg_lengths(self, q: np.ndarray) -> np.ndarray:
        """Leg lengths ``(6,)`` [m] from the tree's stroke coordinates ``q (nq,)``."""
        q = self.model.configuration_vector(q)
        if self.formulation == "reduced" and self.reduced.is_last(q):
            return self.reduced.state.legs[:, 0].copy()
        c = q[self.model.leg_q[:, 2]]
        if self.model.spindle == "helical":
            return self.design.leg_length_min + self.design.pitch * c
        return c

    # ------------------------------------------------------------------ dynamics
    def acceleration(
        self, q: np.ndarray, v: np.ndarray, servo_moments: np.ndarray, base_a: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """Tree accelerations ``(nv,)`` and the power of servos and base [W] at one state."""
        tau = self.model.servo_torque_checked(servo_moments)
        a, _, tau_base = self.model.constrained_dynamics_checked(q, v, tau, base_a, self.baumgarte)
        power = float(tau @ v) + float(tau_base @ v[self._bv : self._bv + 6])
        return a, power

    def _qdot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Time derivative of the embedded coordinates (legs: ``v``; free-flyers: ``R v_lin`` and quaternion)."""
        qd = np.zeros_like(q)
        qd[self._leg_q] = v[self._leg_v]
        for iq, iv in ((self._pq, self._pv), (self._bq, self._bv)):
            x, y, z, w = q[iq + 3 : iq + 7].tolist()
            vx, vy, vz, ox, oy, oz = v[iv : iv + 6].tolist()
            # R v_lin with R the quaternion's rotation, written out (this is the integrators' inner loop)
            qd[iq : iq + 3] = (
                (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - z * w) * vy + 2 * (x * z + y * w) * vz,
                2 * (x * y + z * w) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - x * w) * vz,
                2 * (x * z - y * w) * vx + 2 * (y * z + x * w) * vy + (1 - 2 * (x * x + y * y)) * vz,
            )
            qd[iq + 3 : iq + 7] = 0.5 * np.array(
                [
                    w * ox + y * oz - z * oy,
                    w * oy + z * ox - x * oz,
                    w * oz + x * oy - y * ox,
                    -(x * ox + y * oy + z * oz),
                ]
            )
        return qd

    def _normalise(self, q: np.ndarray) -> None:
        s = slice(self._pq + 3, self._pq + 7)
        q[s] /= np.linalg.norm(q[s])

    def _set_base(self, q: np.ndarray, v: np.ndarray, base: Motion, t: float) -> np.ndarray:
        table = getattr(self, "_base_table", None)
        i = round(t / (0.5 * self.dt))
        if (
            table is not None
            and self._base_motion is base
            and i < table[0].shape[0]
            and abs(i * 0.5 * self.dt - t) < 1e-9 * self.dt
        ):
            qb, vb, ab = table[0][i], table[1][i], table[2][i]
        else:
            qb, vb, ab = (x[0] for x in self.base_coordinates(base, t))
        q[self._bq : self._bq + 7] = qb
        v[self._bv : self._bv + 6] = vb
        return ab

    def step(
        self, q: np.ndarray, v: np.ndarray, t: float, servo_moments: np.ndarray, base: Motion
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """One integration step from ``t``; returns the new ``q``, ``v`` and the work done over the step [J]."""
        q, v = self._state(q, v)
        t = as_scalar(t, "t")
        require_motion(base, "base")
        servo_moments = real_array(servo_moments, (6,), "servo_moments")  # the compiled step does not check bounds
        return self.step_checked(q, v, t, servo_moments, base)

    def step_checked(
        self, q: np.ndarray, v: np.ndarray, t: float, servo_moments: np.ndarray, base: Motion
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """:meth:`step` of checked arguments (the simulation loop: its state is checked finite every step, the
        controller's output every sample)."""
        if self.formulation == "reduced":
            i = self._base_index(base, t, ahead=2)
            if i is not None:
                b0, b1, b2 = self.base_row_views[i : i + 3]  # on the table's grid (the usual case)
            else:
                b0, b1, b2 = (self._base_at(base, t + c * self.dt) for c in (0.0, 0.5, 1.0))
            return self.reduced.step(q, v, t, servo_moments, b0, b1, b2, self.dt, self.integrator)
        dt = self.dt
        q, v = q.copy(), v.copy()
        if self.integrator == "euler":  # one evaluation per step; the work is first order like the scheme
            ab = self._set_base(q, v, base, t)
            a, p0 = self.acceleration(q, v, servo_moments, ab)
            v_new = v + dt * a
            q_new = pin.integrate(self.model.model, q, v_new * dt)
            self._set_base(q_new, v_new, base, t + dt)
            return q_new, v_new, dt * p0
        ks_q, ks_v, ps = [], [], []
        for c in (0.0, 0.5, 0.5, 1.0):
            if not ks_q:
                qs, vs = q, v
            else:
                qs = q + c * dt * ks_q[-1]
                vs = v + c * dt * ks_v[-1]
                self._normalise(qs)
            ab = self._set_base(qs, vs, base, t + c * dt)
            a, p = self.acceleration(qs, vs, servo_moments, ab)
            ks_q.append(self._qdot(qs, vs))
            ks_v.append(a)
            ps.append(p)
        q_new = q + dt / 6.0 * (ks_q[0] + 2 * ks_q[1] + 2 * ks_q[2] + ks_q[3])
        v_new = v + dt / 6.0 * (ks_v[0] + 2 * ks_v[1] + 2 * ks_v[2] + ks_v[3])
        self._normalise(q_new)
        self._set_base(q_new, v_new, base, t + dt)
        work = dt / 6.0 * (ps[0] + 2 * ps[1] + 2 * ps[2] + ps[3])
        return q_new, v_new, work

    def closure_error(self, q: np.ndarray) -> float:
        """The largest tip-anchor distance [m] of a tree configuration, by the tree's forward map of its joint
        coordinates (:meth:`HexapodModel.max_closure_error`, compiled; tested against Pinocchio's kinematics)."""
        return self.model.max_closure_error(q)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy of the tree [J] (:meth:`HexapodModel.mechanical_energy`)."""
        return self.model.mechanical_energy(q, v)

    def energy_function(self) -> Callable[[np.ndarray, np.ndarray], float]:
        """:meth:`energy` as one call for the simulation loop: Pinocchio's ``computeMechanicalEnergy`` bound to the
        model where it applies (it rejects mimic joints, whose models keep :meth:`energy`)."""
        if self.model.spindle == "mimic":
            return self.energy
        return functools.partial(pin.computeMechanicalEnergy, self.model.model, self.model.data)

    def check_joint_limits(self, q: np.ndarray) -> WorkspaceError | None:
        """The joint limits of a tree configuration (cheap: run after every step).

        Stroke and U-joint limits from the tree coordinates; for the state the reduced formulation's last step
        returned, also the spherical-joint cone angles (the kernel computed them with the state).
        """
        if self.formulation == "reduced" and self.reduced.is_last(q):
            return self._reduced_limits(q)
        d = self.design
        b = self.leg_lengths(q)
        u = q[self.model.leg_q[:, :2]]
        lo, hi, u_max, _ = self.limit_bounds
        if b.min() >= lo and b.max() <= hi and max(u.max(), -u.min()) <= u_max:
            return None
        return first_limit(d, b, u, None)

    def _reduced_limits(self, q: np.ndarray) -> WorkspaceError | None:
        """Every limit of the reduced step's last state, from its status and the kernel's per-leg values."""
        red = self.reduced
        if red.status != STATUS_LIMIT:
            return None
        legs = red.state.legs
        return first_limit(self.design, legs[:, LEG_B], legs[:, [LEG_THETA1, LEG_THETA2]], legs[:, LEG_SPHERICAL])

    def check_limits(self, q: np.ndarray, pose: np.ndarray, base_pose: np.ndarray) -> WorkspaceError | None:
        """A :class:`WorkspaceError` naming the leg and the limit if the state is beyond one, else ``None``.

        Args:
            q: the tree configuration ``(nq,)``; pose, base_pose: the platform's and the base's ``(6,)`` in {I}.
        """
        q = self.model.configuration_vector(q)
        pose, base_pose = as_vector(pose, "pose", 6), as_vector(base_pose, "base_pose", 6)
        if self.formulation == "reduced" and self.reduced.is_last(q):
            return self._reduced_limits(q)
        d = self.design
        joint = self.check_joint_limits(q)
        if joint is not None:
            return joint
        sph = inverse_kinematics(d, pose, base_pose).spherical_joint_angles
        if sph.max() <= self.limit_bounds[3]:
            return None
        return first_limit(d, self.leg_lengths(q), q[self.model.leg_q[:, :2]], sph)

    def initial_state(
        self, pose: np.ndarray, twist: np.ndarray, base: Motion, t: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tree ``(q, v)`` consistent with the closures for a platform pose and twist ``(6,)`` in {I} and the base at
        time ``t`` [s]."""
        pose, twist = as_vector(pose, "pose", 6), as_vector(twist, "twist", 6)
        s = require_motion(base, "base").sample(as_scalar(t, "t"))
        st = self.model.tree_state(pose, twist, np.zeros(6), s.pose, s.twist, s.acceleration)
        q, v = st.q[0], st.v[0]
        require_finite(q, "pose: the tree configuration")
        require_finite(v, "pose, twist: the tree velocity")
        return q, v


def require_motion(x: object, name: str) -> Motion:
    """``x`` if it is a :class:`~hexapod_pin.simulation.trajectories.Motion`, else :class:`InputTypeError` naming it."""
    if not isinstance(x, Motion):
        raise InputTypeError(f"{name}: expected a Motion (hexapod_pin.simulation.trajectories), got {type(x).__name__}")
    return x


def first_limit(d: HexapodDesign, b: np.ndarray, u: np.ndarray, sph: np.ndarray | None) -> WorkspaceError | None:
    """The first violated limit, stroke before U-joint before spherical joint, as a :class:`WorkspaceError`.

    ``b (6,)`` leg lengths [m], ``u (6, 2)`` U-joint angles [rad], ``sph (6,)`` cone angles [rad] or ``None``; each
    against its range with the shared round-off allowance (:func:`~hexapod_pin.kinematics.workspace.limit_bounds`).
    """
    lo, hi, u_max, s_max = limit_bounds(d)
    for i in range(6):
        if not lo <= b[i] <= hi:
            return WorkspaceError(i, "stroke", float(b[i]), d.leg_length_min, d.leg_length_max, unit="m")
    for i in range(6):
        j = int(np.argmax(np.abs(u[i])))
        if abs(u[i, j]) > u_max:
            return WorkspaceError(i, "u_joint", float(u[i, j]), -d.u_joint_limit, d.u_joint_limit, unit="rad")
    if sph is not None:
        for i in range(6):
            if sph[i] > s_max:
                return WorkspaceError(i, "spherical_joint", float(sph[i]), 0.0, d.spherical_joint_limit, unit="rad")
    return None


def base_coordinates(s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The base free-flyer's ``q`` (N, 7), ``v`` (N, 6) and ``a`` (N, 6) (Pinocchio, local) of a motion sample."""
    R = rotation_matrix(s.pose[:, 3:])
    Rt = np.swapaxes(R, -1, -2)
    q = np.concatenate([s.pose[:, :3], quaternion_from_matrix(R)], axis=-1)
    vl = np.einsum("nij,nj->ni", Rt, s.twist[:, :3])
    wl = np.einsum("nij,nj->ni", Rt, s.twist[:, 3:])
    al = np.einsum("nij,nj->ni", Rt, s.acceleration[:, :3]) - cross(wl, vl)
    a = np.concatenate([al, np.einsum("nij,nj->ni", Rt, s.acceleration[:, 3:])], axis=-1)
    return q, np.concatenate([vl, wl], axis=-1), a


def base_rows(s) -> np.ndarray:
    """Base rows ``(N, 24)`` ``[R_B (9, row-major), t_B, V_B, A_B]`` in {I} of a motion sample."""
    out = np.empty((s.pose.shape[0], BASE_SIZE))
    out[:, :9] = rotation_matrix(s.pose[:, 3:]).reshape(-1, 9)
    out[:, 9:12] = s.pose[:, :3]
    out[:, 12:18] = s.twist
    out[:, 18:24] = s.acceleration
    return out
