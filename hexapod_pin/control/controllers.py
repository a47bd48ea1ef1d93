"""Controllers (paper, sections 5-6): ideal stabilisation (eq. 2), computed torque (eq. 6), and both (eq. 7).

Each controller runs at a fixed sample rate; the simulation holds its output between samples (zero-order
hold). It maps a :class:`Measurement` and a reference sample to the six servo (spindle) moments [N m].

Feedback linearisation: with the internal model's ``M, M_B, G, g, J_p`` the law

    F = J_p^-T (M (A_ref + K_D e_dot + K_P e) + M_B A_B + G + g),     servo moments = P F          (eq. 7)

turns the platform into six decoupled double integrators ``e_ddot + K_D e_dot + K_P e = 0`` when the model is
exact. The error ``e = [t_ref - t; log(R_ref R^T)]`` is taken on SE(3) (the rotation error is a rotation vector in
{I}, consistent with the twist ``[t_dot; omega]`` in {I}); ``e_dot = V_ref - V``. The gains come from pole
placement with a double real pole at ``-2 pi f_bw`` (critically damped, no overshoot): ``K_P = w^2``,
``K_D = 2 w``. Eq. (6) is the same law with the base terms dropped (the model assumes a base at rest at {I});
eq. (2) is the pure feedforward ``F = J_p^-T (M_B A_B + G + g)`` at the desired, still pose.

The internal model is set independently of the plant (:class:`InternalModel`): the full model, a reduced
real-time model (armature spindles and the legs' velocity-product terms dropped, as in the paper's section 7),
or a model with parameter errors (payload mass, centre of gravity, inertia).

A controller step never forms ``M``: the right-hand side ``M A_cmd + M_B A_B + G + g`` is one inverse dynamics
of the tree, ``S_P^T rnea(q, v, a)`` at the commanded acceleration
(:class:`~hexapod_pin.dynamics.platform.SampleDynamics`, the compiled tree state plus one ``rnea``), about 20 us per
step.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import as_array, as_positive, as_scalar, as_vectors, as_vectors_quick, require_finite, writable
from .._kernels.control import pd_command
from .._kernels.control import pose_error as pose_error_kernel
from .._kernels.projections import add_body_velocity_terms, servo_moments_from_tree
from .._kernels.rotations import rotation_from_cardan
from .._kernels.tree import tree_state_poses
from ..design.hexapod import MAX_NAME_LENGTH, HexapodDesign, RigidBody
from ..dynamics.platform import platform_dynamics
from ..dynamics.result import DynamicsResult
from ..dynamics.sample_dynamics import SampleDynamics
from ..errors import InputError, InputTypeError
from ..model.hexapod_model import HexapodModel
from ..model.tree import DEFAULT_SPINDLE
from ..states import accepts_states

#: The default control rate [Hz], usual for such drives.
DEFAULT_RATE = 1000.0
#: The default PD bandwidth [Hz]: the double pole at -2 pi 20 rad/s.
DEFAULT_BANDWIDTH = 20.0


@dataclass(frozen=True)
class PDGains:
    """Diagonal PD gains ``K_P`` [1/s^2] and ``K_D`` [1/s], shape ``(6,)`` each (a scalar is broadcast)."""

    K_P: np.ndarray
    K_D: np.ndarray

    def __post_init__(self) -> None:
        for name in ("K_P", "K_D"):
            k = as_array(getattr(self, name), name, ())  # numbers only, finite, within MAX_MAGNITUDE
            if k.shape not in ((), (6,)):
                raise InputError(f"{name}: expected a number or 6 numbers, got shape {k.shape}")
            if np.any(k < 0.0):
                raise InputError(f"{name}: expected values >= 0, got {k}")
            object.__setattr__(self, name, np.ascontiguousarray(np.broadcast_to(k, (6,)), dtype=float))

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles of ``s^2 + K_D s + K_P`` per DOF, ``(6, 2)`` complex [rad/s]: the one nearer zero
        first. Real roots by the cancellation-free pair ``r = -(K_D + sqrt(K_D^2 - 4 K_P)) / 2``, ``K_P / r``."""
        b, c = self.K_D, self.K_P
        disc = b * b - 4.0 * c  # finite: both gains are within MAX_MAGNITUDE
        out = np.empty((6, 2), dtype=complex)
        real = disc >= 0.0
        r = -(b + np.sqrt(np.where(real, disc, 0.0))) / 2.0
        with np.errstate(divide="ignore", invalid="ignore"):
            near = np.where(r != 0.0, c / r, 0.0)
        s = np.sqrt(np.where(real, 0.0, -disc)) / 2.0
        out[:, 0] = np.where(real, near, -b / 2.0 + 1j * s)
        out[:, 1] = np.where(real, r, -b / 2.0 - 1j * s)
        return out


def pd_gains(bandwidth_hz: float | np.ndarray = DEFAULT_BANDWIDTH) -> PDGains:
    """Gains with a double real pole at ``-2 pi bandwidth_hz`` per DOF (critically damped, no overshoot).

    Args:
        bandwidth_hz: scalar or ``(6,)`` [Hz], > 0.
    """
    f = as_array(bandwidth_hz, "bandwidth_hz", ())
    if f.shape not in ((), (6,)):
        raise InputError(f"bandwidth_hz: expected a number or 6 numbers, got shape {f.shape}")
    f = np.broadcast_to(f, (6,)).copy()
    if np.any(f <= 0):
        raise InputError(f"bandwidth_hz: expected positive finite values, got {bandwidth_hz!r}")
    w = 2.0 * math.pi * f
    return PDGains(K_P=w**2, K_D=2.0 * w)


@dataclass(frozen=True)
class Measurement:
    """What the controller sees at a sample time; all in {I}.

    Attributes:
        t: time [s]; pose, twist: the platform's ``(6,)``; base_pose, base_twist, base_acceleration: the base's
        ``(6,)`` (``[t_ddot; omega_dot]``).
    """

    t: float
    pose: np.ndarray
    twist: np.ndarray
    base_pose: np.ndarray
    base_twist: np.ndarray
    base_acceleration: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "t", as_scalar(self.t, "measurement.t"))
        names = ("pose", "twist", "base_pose", "base_twist", "base_acceleration")
        values = as_vectors(tuple(f"measurement.{n}" for n in names), tuple(getattr(self, n) for n in names))
        for n, v in zip(names, values, strict=True):
            object.__setattr__(self, n, v)

    @classmethod
    def unchecked(
        cls,
        t: float,
        pose: np.ndarray,
        twist: np.ndarray,
        base_pose: np.ndarray,
        base_twist: np.ndarray,
        base_acceleration: np.ndarray,
    ) -> Measurement:
        """Build from ``float64`` arrays ``(6,)`` known to be finite, without the checks (the simulation loop)."""
        m = object.__new__(cls)
        m.__dict__.update(
            t=t, pose=pose, twist=twist, base_pose=base_pose, base_twist=base_twist, base_acceleration=base_acceleration
        )
        return m


@dataclass(frozen=True)
class Reference:
    """A reference sample: platform pose, twist and acceleration ``(6,)`` in {I}."""

    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self) -> None:
        names = ("pose", "twist", "acceleration")
        values = as_vectors(tuple(f"reference.{n}" for n in names), tuple(getattr(self, n) for n in names))
        for n, v in zip(names, values, strict=True):
            object.__setattr__(self, n, v)

    @classmethod
    def unchecked(cls, pose: np.ndarray, twist: np.ndarray, acceleration: np.ndarray) -> Reference:
        """Build from ``float64`` arrays ``(6,)`` known to be finite, without the checks (the simulation loop)."""
        r = object.__new__(cls)
        r.__dict__.update(pose=pose, twist=twist, acceleration=acceleration)
        return r


def perturbed_payload(
    design: HexapodDesign,
    mass_factor: float = 1.0,
    com_offset: object = (0.0, 0.0, 0.0),
    inertia_factor: float = 1.0,
) -> HexapodDesign:
    """The design with a mis-estimated payload: mass and inertia scaled, centre of gravity shifted [m] in {M}."""
    p = design.payload
    if p is None:
        raise InputError("the design has no payload to perturb")
    body = RigidBody(
        p.mass * as_scalar(mass_factor, "mass_factor"),
        p.com + as_array(com_offset, "com_offset", (3,)),
        p.inertia * as_scalar(inertia_factor, "inertia_factor"),
        name="payload",
    )
    suffix = " (payload perturbed)"  # the label shortened so that a name of the longest length stays valid
    return dataclasses.replace(design, payload=body, name=design.name[: MAX_NAME_LENGTH - len(suffix)] + suffix)


class InternalModel:
    """The controller's model of the hexapod, independent of the plant.

    Args:
        design: the design the controller believes in (may differ from the plant's).
        spindle: ``"helical"`` (exact; the default), ``"mimic"`` (exact) or ``"armature"`` (reduced); see
            :mod:`hexapod_pin.model.hexapod_model`.
        leg_velocity_terms: keep the legs' centrifugal/Coriolis/gyroscopic terms in ``G``; ``False`` keeps only
            the platform's own (eq. 28's ``m (w x w x s)`` and ``w x Theta w``), as the paper's reduced model.
    """

    def __init__(
        self, design: HexapodDesign, *, spindle: str = DEFAULT_SPINDLE, leg_velocity_terms: bool = True
    ) -> None:
        self.design = design
        self.model = HexapodModel(design, spindle=spindle, moving_base=True)
        if not isinstance(leg_velocity_terms, (bool, np.bool_)):
            raise InputTypeError(f"leg_velocity_terms: expected a bool, got {leg_velocity_terms!r:.60}")
        self.leg_velocity_terms = bool(leg_velocity_terms)
        self._platform = design.platform_with_payload
        self.sample_dynamics = SampleDynamics(self.model)
        self._m, self._d = self.model.model, self.model.data
        self._zero6 = np.zeros(6)
        # The platform's own velocity terms (reduced model): mass, centre of gravity and inertia about the TCP in {M}.
        body = self._platform
        self._com_M = np.asarray(body.com, dtype=float)
        self._theta_M = np.asarray(body.inertia_about_origin(), dtype=float)
        self._mass = float(body.mass)
        #: The same packed for the compiled servo moments: mass, centre of gravity (3,), inertia (9,).
        self.packed_body = np.concatenate([[self._mass], self._com_M, self._theta_M.ravel()])
        self.pitch = float(design.pitch)

    @classmethod
    def full(cls, design: HexapodDesign) -> InternalModel:
        """The exact model (the default helical spindles, every velocity term)."""
        return cls(design)

    @classmethod
    def reduced(cls, design: HexapodDesign) -> InternalModel:
        """The paper's reduced real-time model: armature spindles, the legs' velocity-product terms dropped."""
        return cls(design, spindle="armature", leg_velocity_terms=False)

    @property
    def name(self) -> str:
        kind = "full" if self.model.spindle != "armature" and self.leg_velocity_terms else "reduced"
        return f"{kind} ({self.design.name})"

    def terms(
        self, pose: np.ndarray, twist: np.ndarray, base_pose: np.ndarray | None, base_twist: np.ndarray | None
    ) -> DynamicsResult:
        """``M, M_B, G, g, J_p`` at one state (batch of 1)."""
        res = platform_dynamics(self.model, pose, twist, base_pose, base_twist, check_workspace=False)
        if self.leg_velocity_terms:
            return res
        G = self._platform_velocity_terms(np.atleast_2d(pose), np.atleast_2d(twist))
        return dataclasses.replace(res, G=G)

    def generalized_force(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``M A + M_B A_B + G + g`` ``(6,)`` and ``J_p`` ``(6, 6)`` at one state (arrays ``(6,)`` in {I}).

        Both outputs are this model's buffers, overwritten by the next call: copy them to keep them.

        The reduced model keeps only the platform's own velocity terms in ``G``: the tree is evaluated at zero
        velocities (no leg velocity terms, no drift) and eq. (28)'s platform terms are added.
        """
        sd = self.sample_dynamics
        if self.leg_velocity_terms:
            rhs = sd.generalized_force(pose, twist, acceleration, base_pose, base_twist, base_acceleration)
        else:
            z = self._zero6
            base_twist = None if base_twist is None else _vector(base_twist, "base_twist")  # checked, then unused
            rhs = sd.generalized_force(pose, z, acceleration, base_pose, None if base_pose is None else z,
                                       base_acceleration)  # fmt: skip
            add_body_velocity_terms(sd.state.R, self._com_M, self._theta_M, self._mass, _vector(twist, "twist"), rhs)
        require_finite(rhs, _STATE_NAMES + ": the generalised force")
        return rhs, sd.state.J_p

    @accepts_states
    def servo_moments(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> np.ndarray:
        """Spindle moments ``P J_p^-T (M A + M_B A_B + G + g)`` ``(6,)`` [N m], a new array: what the controllers
        apply, as :meth:`generalized_force` then the solve, in two compiled calls around one ``rnea``.

        Inputs are arrays ``(6,)`` in {I}, checked in one pass (:func:`~hexapod_pin._checks.as_vectors`, about
        2 us; the controllers, whose :class:`Measurement` and :class:`Reference` are checked, skip it); a missing
        base pose, twist or acceleration is the base at rest at {I}.

        Raises:
            InputError: naming the argument (type, shape, NaN, infinity, magnitude), or the state when the moments
                are not finite.
        """
        z = self._zero6
        bp, bt = z if base_pose is None else base_pose, z if base_twist is None else base_twist
        values = (pose, twist, acceleration, bp, bt, z if base_acceleration is None else base_acceleration)
        return self.servo_moments_checked(*as_vectors_quick(_STATE_NAMES_6, values))

    def servo_moments_checked(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`servo_moments` of checked ``float64`` arrays ``(6,)`` (the controllers); the output is checked."""
        st, z = self.sample_dynamics.state, self._zero6
        pose = writable(pose)  # a reference's read-only pose: one kernel specialisation (see _checks.writable)
        base_pose = z if base_pose is None else base_pose
        base_acceleration = z if base_acceleration is None else base_acceleration
        if self.leg_velocity_terms:
            base_twist = z if base_twist is None else base_twist
            tree_state_poses(pose, twist, acceleration, base_pose, base_twist, base_acceleration, st.cf, st.ci,
                             st.ws)  # fmt: skip
        else:  # the tree at rest: no leg velocity terms, no drift; the platform's own are added by the kernel
            tree_state_poses(pose, z, acceleration, base_pose, z, base_acceleration, st.cf, st.ci, st.ws)
        tau = pin.rnea(self._m, self._d, st.q, st.v, st.a)
        out = np.empty(6)
        servo_moments_from_tree(
            st.ws, st.ci, tau, self.packed_body, twist, not self.leg_velocity_terms, self.pitch, out
        )
        if not math.isfinite(out @ out) and not np.isfinite(out).all():  # the dot first: cheaper, exact if finite
            raise InputError(f"{_STATE_NAMES}: the servo moments are not finite (the state is too large): {out}")
        return out

    def _platform_velocity_terms(self, pose: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """Eq. (28)'s velocity terms of the platform alone: ``[m w x (w x s); w x (Theta_O w)]`` in {I}, ``(N, 6)``
        (:func:`~hexapod_pin._kernels.projections.add_body_velocity_terms` per sample)."""
        pose = np.ascontiguousarray(pose, dtype=float)
        twist = np.ascontiguousarray(twist, dtype=float)
        G = np.zeros((pose.shape[0], 6))
        R = np.empty((3, 3))
        for k in range(pose.shape[0]):
            rotation_from_cardan(pose[k, 3:], R)
            add_body_velocity_terms(R, self._com_M, self._theta_M, self._mass, twist[k], G[k])
        return G


_STATE_NAMES_6 = ("pose", "twist", "acceleration", "base_pose", "base_twist", "base_acceleration")
_STATE_NAMES = ", ".join(_STATE_NAMES_6)


def _vector(x: object, name: str) -> np.ndarray:
    return as_vectors((name,), (x,))[0]


def pose_error(reference_pose: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """``[t_ref - t; log(R_ref R^T)]`` ``(6,)``: position error and rotation vector in {I} [m, rad].

    The controller's own formula (:func:`hexapod_pin._kernels.control.pose_error`, the one :meth:`Controller.update`
    compiles into its PD command); its ``log3`` is accurate up to pi (a test holds it against Pinocchio's).
    """
    ref, p = as_vectors(("reference_pose", "pose"), (reference_pose, pose))
    e = np.empty(6)
    pose_error_kernel(writable(np.ascontiguousarray(ref)), writable(np.ascontiguousarray(p)), e)
    return e


class Controller:
    """Base class: a fixed sample rate and :meth:`update` returning servo moments ``(6,)`` [N m]."""

    name = "controller"

    def __init__(self, model: InternalModel, rate: float = DEFAULT_RATE) -> None:
        if not isinstance(model, InternalModel):
            raise InputTypeError(f"model: expected an InternalModel, got {type(model).__name__}")
        self.internal = model
        self._zero6 = np.zeros(6)
        self.rate = as_positive(rate, "rate")

    @property
    def period(self) -> float:
        """Sample period [s]."""
        return 1.0 / self.rate

    def update(self, m: Measurement, ref: Reference) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class IdealStabilization(Controller):
    """Eq. (2): feedforward only, ``F = J_p^-T (M_B A_B + G + g)`` at the desired pose, platform still."""

    name = "ideal stabilisation (eq. 2)"

    def update(self, m: Measurement, ref: Reference) -> np.ndarray:
        z = self._zero6
        return self.internal.servo_moments_checked(ref.pose, z, z, m.base_pose, m.base_twist, m.base_acceleration)


class ComputedTorque(Controller):
    """Eq. (6): ``F = J_p^-T (M (A_ref + K_D e_dot + K_P e) + G + g)``, the base assumed at rest."""

    name = "computed torque (eq. 6)"

    def __init__(self, model: InternalModel, gains: PDGains | None = None, rate: float = DEFAULT_RATE) -> None:
        super().__init__(model, rate)
        if gains is not None and not isinstance(gains, PDGains):
            raise InputTypeError(f"gains: expected PDGains (pd_gains) or None, got {type(gains).__name__}")
        self.gains = gains if gains is not None else pd_gains()
        self._command = np.zeros(6)

    def command(self, m: Measurement, ref: Reference) -> np.ndarray:
        """The new control variable ``v = A_ref + K_D e_dot + K_P e`` (eq. 5), ``(6,)``, with the error of
        :func:`pose_error` (compiled: :func:`hexapod_pin._kernels.control.pd_command`; reused buffer)."""
        g = self.gains
        pd_command(ref.pose, ref.twist, ref.acceleration, m.pose, m.twist, g.K_P, g.K_D, self._command)
        return self._command

    def update(self, m: Measurement, ref: Reference) -> np.ndarray:
        return self.internal.servo_moments_checked(m.pose, m.twist, self.command(m, ref))


class StabilizationTracking(ComputedTorque):
    """Eq. (7): computed torque with the base feedforward, ``+ M_B A_B`` and ``G, g`` at the moving base."""

    name = "stabilisation and tracking (eq. 7)"

    def update(self, m: Measurement, ref: Reference) -> np.ndarray:
        return self.internal.servo_moments_checked(
            m.pose, m.twist, self.command(m, ref), m.base_pose, m.base_twist, m.base_acceleration
        )


__all__ = [
    "DEFAULT_BANDWIDTH",
    "DEFAULT_RATE",
    "ComputedTorque",
    "Controller",
    "IdealStabilization",
    "InternalModel",
    "Measurement",
    "PDGains",
    "Reference",
    "StabilizationTracking",
    "pd_gains",
    "perturbed_payload",
    "pose_error",
]
