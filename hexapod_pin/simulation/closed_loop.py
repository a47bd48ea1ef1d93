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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._checks import as_count, as_non_negative, as_positive, as_scalar, as_vector, require_design, require_finite
from .._kernels.loop import (
    RK_SIZE,
    RK_STATUS,
    RK_V,
    RK_X,
    RK_XS,
    STATUS_LIMIT,
    STATUS_NON_FINITE,
    STATUS_OK,
    rk_begin,
    rk_end,
    rk_observe,
    rk_pose_twist,
    rk_rates,
    tree_state_rk,
)
from .._kernels.tree import (
    BASE_SIZE,
    LEG_B,
    LEG_SPHERICAL,
    LEG_THETA1,
    LEG_THETA2,
    cardan_from_rotation,
    quaternion_to_rotation,
)
from ..control.controllers import Controller, Measurement, Reference
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError, SimulationError, WorkspaceError
from ..kinematics.inverse import inverse_kinematics
from ..kinematics.workspace import limit_bounds
from ..model.hexapod_model import HexapodModel, _real
from ..rotations import (
    CARDAN_SINGULAR_COS,
    cardan_angles,
    cross,
    matrix_from_quaternion,
    quaternion_from_matrix,
    rotation_matrix,
)
from .trajectories import FixedPose, Motion

#: The plant's formulations of the constrained dynamics (see the module docstring).
FORMULATIONS = ("reduced", "tree")

#: Largest allowed ``sqrt(Kp) dt`` of the Baumgarte stabilisation (a run diverged at 1 with dt = 1e-3).
MAX_BAUMGARTE_STEP = 0.5
#: Default Baumgarte natural frequency [rad/s], a double pole: fixed, not scaled with the step, so that the
#: stabilisation term stays O(1) in the dynamics and RK4 keeps its fourth order (``sqrt(Kp) dt = 0.1`` at 1 ms).
BAUMGARTE_OMEGA = 100.0


@dataclass
class SimulationResult:
    """A recorded run, sampled at the controller's rate; all vectors in {I}.

    Attributes:
        t: ``(K,)`` [s]; pose, twist: the platform's ``(K, 6)``; reference: the reference pose ``(K, 6)``;
        base_pose, base_twist, base_acceleration: ``(K, 6)``; leg_lengths: ``(K, 6)`` [m];
        servo_moments: the applied (held, saturated) moments ``(K, 6)`` [N m]; closure_error: the largest
        tip-anchor distance ``(K,)`` [m]; energy: kinetic + potential ``(K,)`` [J]; work: servo plus base work
        since the start ``(K,)`` [J]; controlled: ``(K,)`` bool (False while the legs are clamped);
        events: what stopped or marked the run; info: settings.
    """

    t: np.ndarray
    pose: np.ndarray
    twist: np.ndarray
    reference: np.ndarray
    base_pose: np.ndarray
    base_twist: np.ndarray
    base_acceleration: np.ndarray
    leg_lengths: np.ndarray
    servo_moments: np.ndarray
    closure_error: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    controlled: np.ndarray
    events: list[str] = field(default_factory=list)
    info: dict = field(default_factory=dict)

    _ARRAYS = (
        "t",
        "pose",
        "twist",
        "reference",
        "base_pose",
        "base_twist",
        "base_acceleration",
        "leg_lengths",
        "servo_moments",
        "closure_error",
        "energy",
        "work",
        "controlled",
    )

    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (arrays, plus events and info as JSON), atomically; ``.npz`` is appended to a name
        without it (as numpy does). Returns the path written."""
        from .result_io import save_result

        return save_result(self, path)

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Load a result written by :meth:`save`.

        Raises:
            ResultFileError: naming the file if it is missing, truncated, foreign (other arrays, pickles, wrong
                shapes or types) or stale against its folder's ``manifest.json``.
        """
        from .result_io import load_result

        return cls(**load_result(path))

    def deviation(self) -> np.ndarray:
        """Platform pose minus reference, ``(K, 6)`` [m, rad] (angles as Cardan differences)."""
        d = self.pose - self.reference
        d[:, 3:] = (d[:, 3:] + math.pi) % (2 * math.pi) - math.pi
        return d

    def metrics(self, settle: float = 0.0) -> dict:
        """RMS and peak deviation per DOF, clamped and controlled, and the isolation in dB per DOF.

        With a saturating plant, ``"saturation"``: ``limit_Nm``, ``clipped_samples_per_leg`` (6 ints: the applied
        moments clipped over the controlled samples), ``clipped_samples`` (their sum) and ``clipped_fraction`` (of
        the ``6 x`` controlled samples).

        Args:
            settle: time [s] after the control switches on that is left out of the controlled statistics.
        """
        settle = as_non_negative(settle, "settle")
        dev = self.deviation()
        names = ("x", "y", "z", "alpha", "beta", "gamma")
        out: dict = {"events": list(self.events)}
        on = self.controlled.copy()
        if on.any():
            t_on = self.t[np.argmax(on)]
            on &= self.t >= t_on + settle
        off = ~self.controlled
        for key, mask in (("clamped", off), ("controlled", on)):
            if mask.any():
                out[key] = {
                    "rms": dict(zip(names, np.sqrt(np.mean(dev[mask] ** 2, axis=0)).tolist(), strict=True)),
                    "peak": dict(zip(names, np.max(np.abs(dev[mask]), axis=0).tolist(), strict=True)),
                    "samples": int(mask.sum()),
                }
        if off.any() and on.any():
            # Only where the clamped platform moved: a DOF the base does not excite has no isolation figure
            # (its controlled RMS is reported as induced motion instead).
            rms_off = np.sqrt(np.mean(dev[off] ** 2, axis=0))
            rms_on = np.sqrt(np.mean(dev[on] ** 2, axis=0))
            moved = rms_off > 1e-12 * max(1.0, float(np.max(rms_off)))
            out["isolation_dB"] = {
                n: float(20 * np.log10(a / b)) for n, a, b, ok in zip(names, rms_off, rms_on, moved, strict=True) if ok
            }
        if on.any():
            xy = np.hypot(dev[on, 0], dev[on, 1])
            out["path_xy_max"] = float(xy.max())
            out["path_xy_rms"] = float(np.sqrt(np.mean(xy**2)))
            out["servo_moment_peak"] = float(np.max(np.abs(self.servo_moments[on])))
            out["servo_moment_rms"] = float(np.sqrt(np.mean(self.servo_moments[on] ** 2)))
        clipped = self.info.get("saturation_clipped")
        if self.info.get("saturation") is not None and clipped is not None:
            total = 6 * int(np.count_nonzero(self.controlled))
            out["saturation"] = {
                "limit_Nm": float(self.info["saturation"]),
                "clipped_samples_per_leg": [int(c) for c in clipped],
                "clipped_samples": int(sum(clipped)),
                "clipped_fraction": float(sum(clipped) / total) if total else 0.0,
            }
        out["closure_error_max"] = float(np.max(self.closure_error))
        e = self.energy - self.energy[0] - self.work
        out["energy_account_residual_max"] = float(np.max(np.abs(e)))
        return out


class Plant:
    """The simulated hexapod.

    Args:
        design: the real hexapod.
        spindle: the plant's spindle model, ``"helical"`` (exact; default), ``"mimic"`` (exact) or ``"armature"``.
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
        spindle: str = "helical",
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
        self._base_row_views: list[np.ndarray] = []
        if formulation == "reduced":
            self._reduced = _ReducedDynamics(self.model)

    # ------------------------------------------------------------------ base and platform state
    def base_coordinates(self, base: Motion, t: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The base free-flyer's ``q`` (N, 7), ``v`` (N, 6) and ``a`` (N, 6) (Pinocchio, local) at times ``t``."""
        return _base_coordinates(_motion(base, "base").sample(t))

    def prepare_base(self, base: Motion, duration: float) -> None:
        """Tabulate the base motion on the half-step grid of the integrators (RK4's stage times), once per run:
        the rows of the reduced formulation, and the base free-flyer's coordinates for the tree formulation."""
        _motion(base, "base")
        duration = as_non_negative(duration, "duration")
        if duration > MAX_SAMPLES * self.dt:
            raise InputError(f"duration: {duration} s is more than {MAX_SAMPLES} steps of {self.dt} s")
        n = round(duration / self.dt) + 2
        s = base.sample(np.arange(2 * n + 1) * (0.5 * self.dt))
        self._base_table = _base_coordinates(s) if self.formulation == "tree" else None
        self._base_rows = _base_rows(s)
        self._base_row_views = list(self._base_rows)
        self._base_motion = base

    def _base_index(self, base: Motion, t: float, ahead: int = 0) -> int | None:
        """Index of ``t`` in the base table (``ahead`` more half-steps must be in it too), ``None`` off its grid."""
        i = round(t / (0.5 * self.dt))
        on_grid = abs(i * 0.5 * self.dt - t) < 1e-9 * self.dt
        return i if self._base_motion is base and on_grid and i + ahead < len(self._base_row_views) else None

    def _base_at(self, base: Motion, t: float) -> np.ndarray:
        """The base row ``(24,)`` at ``t``: rotation, origin, twist and acceleration in {I} (tabulated on the grid)."""
        i = self._base_index(base, t)
        if i is not None:
            return self._base_row_views[i]  # the same object for the same time (the reduced step's cache key)
        return _base_rows(base.sample(t))[0]

    def platform_state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The platform pose ``(6,)`` and twist ``[t_dot; omega]`` in {I} from a tree state ``q (nq,)``, ``v (nv,)``."""
        q, v = self._state(q, v)
        if self.formulation == "reduced":
            return self._reduced.platform_pose_twist(q, v)
        R = matrix_from_quaternion(q[self._pq + 3 : self._pq + 7])
        pose = np.concatenate([q[self._pq : self._pq + 3], cardan_angles(R)])
        twist = np.concatenate([R @ v[self._pv : self._pv + 3], R @ v[self._pv + 3 : self._pv + 6]])
        return pose, twist

    def _state(self, q: object, v: object) -> tuple[np.ndarray, np.ndarray]:
        """A tree state ``(q, v)`` checked (:func:`~hexapod_pin._checks.as_vector`; the arrays themselves when they
        are ``float64`` of the right shapes, so that the reduced step's identity cache still recognises them)."""
        return self.model._configuration_vector(q), as_vector(v, "v", self.model.nv)

    def leg_lengths(self, q: np.ndarray) -> np.ndarray:
        """Leg lengths ``(6,)`` [m] from the tree's stroke coordinates ``q (nq,)``."""
        q = self.model._configuration_vector(q)
        if self.formulation == "reduced" and self._reduced.is_last(q):
            return self._reduced.state.legs[:, 0].copy()
        c = q[self.model.leg_q[:, 2]]
        if self.model.spindle == "helical":
            return self.design.leg_length_min + self.design.pitch * c
        return c

    # ------------------------------------------------------------------ dynamics
    def acceleration(
        self, q: np.ndarray, v: np.ndarray, servo_moments: np.ndarray, base_a: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """Tree accelerations ``(nv,)`` and the power of servos and base [W] at one state."""
        tau = self.model._servo_torque_1(servo_moments)
        a, _, tau_base = self.model._constrained_dynamics(q, v, tau, base_a, self.baumgarte)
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
        _motion(base, "base")
        servo_moments = _real(servo_moments, (6,), "servo_moments")  # the compiled step does not check bounds
        return self._step(q, v, t, servo_moments, base)

    def _step(
        self, q: np.ndarray, v: np.ndarray, t: float, servo_moments: np.ndarray, base: Motion
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """:meth:`step` of checked arguments (the simulation loop: its state is checked finite every step, the
        controller's output every sample)."""
        if self.formulation == "reduced":
            i = self._base_index(base, t, ahead=2)
            if i is not None:
                b0, b1, b2 = self._base_row_views[i : i + 3]  # on the table's grid (the usual case)
            else:
                b0, b1, b2 = (self._base_at(base, t + c * self.dt) for c in (0.0, 0.5, 1.0))
            return self._reduced.step(q, v, t, servo_moments, b0, b1, b2, self.dt, self.integrator)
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
        if self.formulation == "reduced" and self._reduced.is_last(q):
            return self._reduced_limits(q)
        d = self.design
        b = self.leg_lengths(q)
        u = q[self.model.leg_q[:, :2]]
        lo, hi, u_max, _ = self.limit_bounds
        if b.min() >= lo and b.max() <= hi and max(u.max(), -u.min()) <= u_max:
            return None
        return _first_limit(d, b, u, None)

    def _reduced_limits(self, q: np.ndarray) -> WorkspaceError | None:
        """Every limit of the reduced step's last state, from its status and the kernel's per-leg values."""
        red = self._reduced
        if red.status != STATUS_LIMIT:
            return None
        legs = red.state.legs
        return _first_limit(self.design, legs[:, LEG_B], legs[:, [LEG_THETA1, LEG_THETA2]], legs[:, LEG_SPHERICAL])

    def check_limits(self, q: np.ndarray, pose: np.ndarray, base_pose: np.ndarray) -> WorkspaceError | None:
        """A :class:`WorkspaceError` naming the leg and the limit if the state is beyond one, else ``None``.

        Args:
            q: the tree configuration ``(nq,)``; pose, base_pose: the platform's and the base's ``(6,)`` in {I}.
        """
        q = self.model._configuration_vector(q)
        pose, base_pose = as_vector(pose, "pose", 6), as_vector(base_pose, "base_pose", 6)
        if self.formulation == "reduced" and self._reduced.is_last(q):
            return self._reduced_limits(q)
        d = self.design
        joint = self.check_joint_limits(q)
        if joint is not None:
            return joint
        sph = inverse_kinematics(d, pose, base_pose).spherical_joint_angles
        if sph.max() <= self.limit_bounds[3]:
            return None
        return _first_limit(d, self.leg_lengths(q), q[self.model.leg_q[:, :2]], sph)

    def initial_state(
        self, pose: np.ndarray, twist: np.ndarray, base: Motion, t: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tree ``(q, v)`` consistent with the closures for a platform pose and twist ``(6,)`` in {I} and the base at
        time ``t`` [s]."""
        pose, twist = as_vector(pose, "pose", 6), as_vector(twist, "twist", 6)
        s = _motion(base, "base").sample(as_scalar(t, "t"))
        st = self.model.tree_state(pose, twist, np.zeros(6), s.pose, s.twist, s.acceleration)
        q, v = st.q[0], st.v[0]
        require_finite(q, "pose: the tree configuration")
        require_finite(v, "pose, twist: the tree velocity")
        return q, v


def _motion(x: object, name: str) -> Motion:
    """``x`` if it is a :class:`~hexapod_pin.simulation.trajectories.Motion`, else :class:`InputTypeError` naming it."""
    if not isinstance(x, Motion):
        raise InputTypeError(f"{name}: expected a Motion (hexapod_pin.simulation.trajectories), got {type(x).__name__}")
    return x


def _first_limit(d: HexapodDesign, b: np.ndarray, u: np.ndarray, sph: np.ndarray | None) -> WorkspaceError | None:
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


def _base_coordinates(s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The base free-flyer's ``q`` (N, 7), ``v`` (N, 6) and ``a`` (N, 6) (Pinocchio, local) of a motion sample."""
    R = rotation_matrix(s.pose[:, 3:])
    Rt = np.swapaxes(R, -1, -2)
    q = np.concatenate([s.pose[:, :3], quaternion_from_matrix(R)], axis=-1)
    vl = np.einsum("nij,nj->ni", Rt, s.twist[:, :3])
    wl = np.einsum("nij,nj->ni", Rt, s.twist[:, 3:])
    al = np.einsum("nij,nj->ni", Rt, s.acceleration[:, :3]) - cross(wl, vl)
    a = np.concatenate([al, np.einsum("nij,nj->ni", Rt, s.acceleration[:, 3:])], axis=-1)
    return q, np.concatenate([vl, wl], axis=-1), a


def _base_rows(s) -> np.ndarray:
    """Base rows ``(N, 24)`` ``[R_B (9, row-major), t_B, V_B, A_B]`` in {I} of a motion sample."""
    out = np.empty((s.pose.shape[0], BASE_SIZE))
    out[:, :9] = rotation_matrix(s.pose[:, 3:]).reshape(-1, 9)
    out[:, 9:12] = s.pose[:, :3]
    out[:, 12:18] = s.twist
    out[:, 18:24] = s.acceleration
    return out


class _ReducedDynamics:
    """The reduced formulation's evaluations and steps (see the module docstring); buffers reused across steps.

    Each evaluation is four calls: the compiled tree state at the stage state, ``crba``, ``rnea`` and the compiled
    rates (platform acceleration, quaternion rate, the next stage state), on packed buffers
    (:mod:`hexapod_pin._kernels.loop`: ``rk`` holds the step's state and stages, ``ws`` the tree state).
    """

    def __init__(self, model: HexapodModel) -> None:
        self.model = model
        self.state = model.sample_state()
        self._m, self._d = model.model, model.data
        self._conv = model.crba_convention
        self._cf, self._ci = model._cf, model._ci
        self._pq, self._pv = model.platform_q, model.platform_v
        self._pitch = float(model.design.pitch)
        d = model.design
        #: The limits each step's end state is checked against (:func:`~hexapod_pin._kernels.loop.rk_end`).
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
        """The last step's end-state status (``loop_kernel.STATUS_*``: finite and within every limit, or not)."""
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
        in one compiled call (:func:`~hexapod_pin._kernels.loop.rk_observe`)."""
        if rk_observe(self.rk, self.state.ws, self._cf, self._ci, self._R, k, pose, twist, b, closure) < (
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
        rk, st, cf, ci = self.rk, self.state, self._cf, self._ci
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
        rk_begin(rk, servo_moments, self._pitch)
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


def _rigid_follow(base_pose: np.ndarray, base_twist: np.ndarray, relative: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """Platform poses and twists ``(..., 6)`` when the legs are clamped: a rigid body moving with the base
    (base poses and twists ``(..., 6)`` in {I}; ``relative``: the platform's pose in {B})."""
    R_B = rotation_matrix(base_pose[..., 3:])
    t_B = base_pose[..., :3]
    R = R_B @ relative.rotation
    t = t_B + R_B @ relative.translation
    w_B = base_twist[..., 3:]
    v = base_twist[..., :3] + cross(w_B, t - t_B)
    return np.concatenate([t, cardan_angles(R)], axis=-1), np.concatenate([v, w_B], axis=-1)


def simulate(
    plant: Plant,
    controller: Controller | None,
    *,
    duration: float,
    reference: Motion | None = None,
    base: Motion | None = None,
    clamp_until: float = 0.0,
    delay_samples: int = 0,
    sensors: Callable[[Measurement], Measurement] | None = None,
    on_limit: str = "raise",
    progress: Callable[[float], None] | None = None,
    reference_lead: float = 0.0,
) -> SimulationResult:
    """Run the closed loop from ``t = 0`` for ``duration`` seconds.

    Args:
        plant: the simulated hexapod.
        controller: the controller (its ``rate`` sets the sampling); ``None`` applies zero moments at 1 kHz.
        duration: [s].
        reference: the platform reference (default: the design's home pose, still).
        base: the prescribed base motion (default: at rest at {I}).
        clamp_until: the legs are clamped (the platform moves rigidly with the base, at the reference's
            initial pose relative to the base) until this time [s]; then the controller takes over.
        delay_samples: apply each output this many samples late (computation or measurement delay).
        sensors: a function turning the true :class:`Measurement` into the measured one (noise, filters).
        on_limit: ``"raise"`` (``WorkspaceError`` with ``.result``) or ``"stop"`` (return with an event).
        progress: called with the fraction done, now and then.
        reference_lead: give the controller the reference this far ahead [s] (with a delay predictor).

    The reference and the base are sampled on the control grid once, vectorised, before the loop. Every argument is
    checked once, here (:class:`~hexapod_pin.errors.InputError` naming it); the controller's output is checked
    each sample before the delay and the saturation: a non-finite one raises :class:`SimulationError` whatever the
    saturation, a non-numeric one :class:`~hexapod_pin.errors.InputTypeError`.
    """
    _check_run(plant, controller, reference, base, sensors, progress)
    duration = as_positive(duration, "duration")
    clamp_until = as_non_negative(clamp_until, "clamp_until")
    delay_samples = as_count(delay_samples, "delay_samples", 0, MAX_DELAY_SAMPLES)
    reference_lead = as_scalar(reference_lead, "reference_lead")
    reference = reference if reference is not None else FixedPose(plant.design.home_pose)
    base = base if base is not None else FixedPose(np.zeros(6))
    rate = controller.rate if controller is not None else 1000.0
    Tc = 1.0 / rate
    n_sub = max(1, round(Tc / plant.dt))
    if abs(n_sub * plant.dt - Tc) > 1e-12 * Tc:
        raise InputError(f"the plant step {plant.dt} s must divide the control period {Tc} s")
    if not isinstance(on_limit, str) or on_limit not in ("raise", "stop"):
        raise InputError(f"on_limit: expected 'raise' or 'stop', got {on_limit!r}")
    n = round(duration * rate)
    if n > MAX_SAMPLES:
        raise InputError(f"duration: {duration} s at {rate} Hz is {n} samples, more than {MAX_SAMPLES} in one run")
    plant.prepare_base(base, max(duration, n * Tc))  # the steps run: n samples of n_sub steps
    t_rec = np.arange(n + 1) * Tc
    bs = base.sample(t_rec)
    rs = reference.sample(t_rec)
    rl = rs if reference_lead == 0.0 else reference.sample(t_rec + reference_lead)
    rec = {k: np.zeros((n + 1, 6)) for k in ("pose", "twist", "b", "u")}
    rec["reference"], rec["base_pose"] = rs.pose.copy(), bs.pose.copy()
    rec["base_twist"], rec["base_acc"] = bs.twist.copy(), bs.acceleration.copy()
    closure = np.zeros(n + 1)
    energy = np.zeros(n + 1)
    work = np.zeros(n + 1)
    controlled = np.zeros(n + 1, dtype=bool)
    events: list[str] = []

    relative = pin.SE3(rotation_matrix(rs.pose[0, 3:]), rs.pose[0, :3].copy())  # clamped pose in {B}
    q = v = None
    pending = [np.zeros(6)] * delay_samples
    stop_error: Exception | None = None
    W = 0.0
    last = n
    # The loop's arrays and methods bound once (the loop runs a thousand times per simulated second).
    b_pose, b_twist, b_acc = bs.pose, bs.twist, bs.acceleration
    r_pose, r_twist, r_acc = rl.pose, rl.twist, rl.acceleration
    pose_rec, twist_rec, u_rec, b_rec = rec["pose"], rec["twist"], rec["u"], rec["b"]
    platform_state, leg_lengths, closure_error = plant.platform_state, plant.leg_lengths, plant.closure_error
    plant_energy, check_limits = plant.energy_function(), plant.check_limits
    update = controller.update if controller is not None else None
    saturation = plant.saturation
    clipped = np.zeros(6, dtype=np.int64)  # samples clipped per leg by the saturation
    zero6 = np.zeros(6)
    progress_every = max(1, n // 100)
    # The clamped phase, vectorised: the platform rides rigidly on the base (poses, twists, leg lengths).
    n_clamped = int(np.count_nonzero(t_rec < clamp_until))
    if n_clamped:
        pose_rec[:n_clamped], twist_rec[:n_clamped] = _rigid_follow(b_pose[:n_clamped], b_twist[:n_clamped], relative)
        b_rec[:n_clamped] = inverse_kinematics(plant.design, pose_rec[:n_clamped], b_pose[:n_clamped]).b
        if progress is not None and n > 0:
            progress(min(n_clamped, n) / n)
    # The reduced plant's fast path: each step checks its end state in the compiled code (rk_end's status), and
    # a sample records the state the last step returned in one compiled call (rk_observe).
    red = plant._reduced if plant.formulation == "reduced" else None
    dt, integrator = plant.dt, plant.integrator
    if red is not None:
        red_step, base_rows = red.step, plant._base_row_views
        last_row = len(base_rows) - 1
    for k in range(n_clamped, n + 1):
        t = k * Tc
        if q is None:
            if clamp_until > 0.0:
                pose0, twist0 = _rigid_follow(b_pose[k], b_twist[k], relative)
            else:
                pose0, twist0 = r_pose[k], r_twist[k]
            q, v = plant.initial_state(pose0, twist0, base, t)
        observed = red is not None and red.is_last_state(q, v)
        if observed:
            red.observe(k, pose_rec, twist_rec, b_rec, closure)
        else:
            pose_rec[k], twist_rec[k] = platform_state(q, v)
            b_rec[k], closure[k] = leg_lengths(q), closure_error(q)
        pose, twist = pose_rec[k], twist_rec[k]
        pose.flags.writeable = twist.flags.writeable = False  # the controller sees the records: read only
        # Built unchecked: the plant's state is checked finite every step, the motions' samples on creation.
        true = Measurement.unchecked(t, pose, twist, b_pose[k], b_twist[k], b_acc[k])
        meas = sensors(true) if sensors is not None else true
        ref = Reference.unchecked(r_pose[k], r_twist[k], r_acc[k])
        u = update(meas, ref) if update is not None else zero6
        # The controller's output, checked as it comes (before the delay and the saturation).
        if type(u) is not np.ndarray or u.dtype != np.float64:
            u = _controller_output(u, t)
        if u.shape != (6,):
            res = _result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
            raise SimulationError(f"the controller returned servo moments of shape {u.shape}, expected (6,)", res)
        if not math.isfinite(u @ u) and not np.isfinite(u).all():  # the dot first: cheaper, exact when finite
            u_rec[k], controlled[k] = u, True
            res = _result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
            raise SimulationError(f"the controller returned non-finite servo moments at t = {t:.6f} s: {u}", res)
        if delay_samples:
            pending.append(u.copy())  # a copy: a controller may reuse its output buffer
            u = pending.pop(0)
        if saturation is not None:
            over = np.abs(u) > saturation
            if over.any():
                clipped += over
                u = np.clip(u, -saturation, saturation)
        u_rec[k] = u
        controlled[k] = True
        energy[k], work[k] = plant_energy(q, v), W
        if observed and red.rk[RK_STATUS] == STATUS_OK:  # the compiled end of the last step checked every limit
            limit = None
        else:
            limit = check_limits(q, pose, b_pose[k])
        if limit is None and closure[k] > plant.closure_tolerance:
            limit = SimulationError(f"loop-closure error {closure[k]:.3e} m > {plant.closure_tolerance:.1e} m")
        if limit is not None:
            events.append(f"t = {t:.4f} s: {limit}")
            stop_error = limit
            last = k
            break
        if k == n:
            break
        for j in range(n_sub):
            i = 2 * (k * n_sub + j)
            if red is not None and i + 2 <= last_row:  # the reduced step on the base table's rows (its grid)
                q, v, dW = red_step(q, v, t + j * dt, u, *base_rows[i : i + 3], dt, integrator)
            else:
                q, v, dW = plant._step(q, v, t + j * dt, u, base)
            W += dW
            if red is not None:  # the compiled end-of-step check
                status = red.rk[RK_STATUS]
                if status == STATUS_OK:
                    continue
                finite = status != STATUS_NON_FINITE
            else:
                finite = math.isfinite(float(q @ q) + float(v @ v))
            t_step = t + (j + 1) * dt
            if not finite:
                res = _result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
                raise SimulationError(f"non-finite state at t = {t_step:.6f} s", res)
            limit = plant.check_joint_limits(q)  # every step; the closure and cone angles per sample
            if limit is not None:  # record the violating state as a last, off-grid sample, then stop
                last = k + 1
                t_rec[last] = t_step
                bs2, rs2 = base.sample(t_step), reference.sample(t_step)
                pose2, twist2 = plant.platform_state(q, v)
                rec["pose"][last], rec["twist"][last], rec["reference"][last] = pose2, twist2, rs2.pose[0]
                rec["base_pose"][last], rec["base_twist"][last] = bs2.pose[0], bs2.twist[0]
                rec["base_acc"][last], rec["u"][last] = bs2.acceleration[0], u
                rec["b"][last], closure[last] = plant.leg_lengths(q), plant.closure_error(q)
                energy[last], work[last], controlled[last] = plant.energy(q, v), W, True
                events.append(f"t = {t_step:.4f} s: {limit}")
                stop_error = limit
                break
        if stop_error is not None:
            break
        if progress is not None and k % progress_every == 0:
            progress(k / n)
    if not controlled.any():
        energy[:] = 0.0
    else:
        first = int(np.argmax(controlled))
        energy[:first] = energy[first]
    if saturation is not None:
        total = 6 * int(np.count_nonzero(controlled))
        events.append(
            f"saturation: {int(clipped.sum())} of {total} servo moments clipped at {saturation:g} N m; "
            f"per leg {clipped.tolist()}"
        )
    res = _result(rec, t_rec, closure, energy, work, controlled, events, last, plant, controller, clipped)
    if stop_error is not None and on_limit == "raise":
        stop_error.args = (f"the run stopped at t = {res.t[-1]:.4f} s: {stop_error}",)
        stop_error.result = res  # type: ignore[attr-defined]
        raise stop_error
    return res


#: Largest ``delay_samples`` and number of samples of one run (the records are held in memory).
MAX_DELAY_SAMPLES = 10_000
MAX_SAMPLES = 100_000_000


def _check_run(plant: object, controller: object, reference: object, base: object, sensors: object,
               progress: object) -> None:  # fmt: skip
    """The types of :func:`simulate`'s objects (:class:`~hexapod_pin.errors.InputTypeError` naming the argument)."""
    if not isinstance(plant, Plant):
        raise InputTypeError(f"plant: expected a Plant, got {type(plant).__name__}")
    if controller is not None and not (callable(getattr(controller, "update", None)) and hasattr(controller, "rate")):
        kind = type(controller).__name__
        raise InputTypeError(f"controller: expected a Controller (update, rate) or None, got {kind}")
    for name, x in (("reference", reference), ("base", base)):
        if x is not None and not isinstance(x, Motion):
            raise InputTypeError(
                f"{name}: expected a Motion (hexapod_pin.simulation.trajectories) or None, got {type(x).__name__!r}"
            )
    for name, x in (("sensors", sensors), ("progress", progress)):
        if x is not None and not callable(x):
            raise InputTypeError(f"{name}: expected a callable or None, got {type(x).__name__}")


def _controller_output(u: object, t: float) -> np.ndarray:
    """The controller's output ``u`` as a float array (any shape; the loop checks it), or
    :class:`~hexapod_pin.errors.InputTypeError` naming it if it is not numeric."""
    try:
        if isinstance(u, (str, bytes)) or u is None:
            raise TypeError
        a = np.asarray(u)
        if a.dtype.kind not in "biufO":
            raise TypeError
        return a.astype(float)
    except (TypeError, ValueError) as err:
        raise InputTypeError(
            f"controller output at t = {t:.6f} s: expected servo moments, 6 numbers [N m], got {u!r:.80}"
        ) from err


def _result(
    rec, t_rec, closure, energy, work, controlled, events, last, plant, controller, clipped
) -> SimulationResult:
    k = last + 1
    info = {
        "dt": plant.dt,
        "integrator": plant.integrator,
        "plant_spindle": plant.model.spindle,
        "formulation": plant.formulation,
        "baumgarte": list(plant.baumgarte) if plant.formulation == "tree" else None,
        "saturation": plant.saturation,
        "saturation_clipped": None if plant.saturation is None else [int(c) for c in clipped],
        "controller": None if controller is None else controller.name,
        "controller_model": None if controller is None else controller.internal.name,
        "rate": None if controller is None else controller.rate,
    }
    return SimulationResult(
        t=t_rec[:k],
        pose=rec["pose"][:k],
        twist=rec["twist"][:k],
        reference=rec["reference"][:k],
        base_pose=rec["base_pose"][:k],
        base_twist=rec["base_twist"][:k],
        base_acceleration=rec["base_acc"][:k],
        leg_lengths=rec["b"][:k],
        servo_moments=rec["u"][:k],
        closure_error=closure[:k],
        energy=energy[:k],
        work=work[:k],
        controlled=controlled[:k],
        events=list(events),
        info=info,
    )


__all__ = ["Plant", "SimulationError", "SimulationResult", "simulate"]
