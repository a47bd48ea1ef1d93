"""Hexapod designs: geometry, leg data, drive data and the inertial data of the paper's 19 bodies.

Frames (see ``docs/conventions.md``):

- {B}: the base (lower platform). It coincides with the inertial frame {I} when the base is at rest.
- {M}: the moving platform, origin at the tool centre point (TCP).
- {L_i}: the lower support of leg i, after both U-joint rotations: origin at the U-joint centre ``u_i``,
  ``z`` along the leg from ``u_i`` towards ``o_i``. At the design's home pose {L_i} equals the U-joint's
  mounting frame {U_i} (:attr:`HexapodDesign.u_joint_rotations`).
- {S_i}: the spindle, {L_i} rotated about ``z`` by the spindle angle.
- {C_i}: the cylinder, {L_i} translated along ``z`` by the leg length ``b_i``: its origin is the upper
  (spherical) joint centre, the loop-closure point.

This module depends on numpy only, so that the hand-derived Newton-Euler reference can use it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .._kernels.rotations import rotation_from_cardan
from ..errors import DesignError
from ._values import _array, _positive, _real, _shown

# The bodies' names stay importable from here (they lived in this module before hexapod_pin.design.bodies).
from .bodies import (  # noqa: F401
    INERTIA_RTOL,
    MASS_RANGE,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_NAME_LENGTH,
    RigidBody,
    box_inertia,
    check_name,
    cylinder_inertia,
    merge_bodies,
)
from .reference import reference_parameters

#: Two anchors closer than this [m] are one point: the design would be degenerate.
MIN_ANCHOR_DISTANCE = 1e-4
#: Accepted ball-screw leads [m/rev]: real ones are 1e-4 to 0.1; beyond these bounds the pitch's powers (the
#: reflected mass ``C / P^2``, the helical joint's ``1 / P``) under- or overflow.
SCREW_LEAD_RANGE = (1e-6, 10.0)


@dataclass(frozen=True, eq=False)
class HexapodDesign:
    """Everything that defines one hexapod: geometry, limits, drives and the 19 bodies' inertial data.

    Attributes:
        base_anchors: lower (U-joint) centres ``u_i`` in {B}, shape ``(6, 3)`` [m].
        platform_anchors: upper (spherical) joint centres ``o_i`` in {M}, shape ``(6, 3)`` [m].
        home_pose: the platform pose ``(x, y, z, alpha, beta, gamma)`` relative to {B} at which the joints
            sit at their neutral angles, shape ``(6,)`` [m, rad]. It defines the joints' mounting axes.
        leg_length_min, leg_length_max: the stroke, as limits of the leg length ``b_i = |o_i - u_i|`` [m].
        u_joint_limit: largest allowed magnitude of each of the two U-joint angles [rad].
        spherical_joint_limit: largest allowed cone angle of the leg relative to the spherical joint's
            mounting axis [rad].
        screw_lead: ball-screw lead, stroke per spindle revolution [m/rev]; the pitch is ``P = lead / 2 pi``.
        support: lower support with motor stator, in {L_i}.
        spindle: ball-screw spindle with motor rotor and coupling, in {S_i}; it spins about ``z``, so its centre
            of gravity must lie on the axis and its inertia be axisymmetric. ``C = spindle.inertia[2, 2]``.
        cylinder: cylinder with ball-screw nut, in {C_i} (origin at the upper joint centre).
        platform: the upper platform, in {M}.
        payload: the payload fixed to the platform, in {M}; its ``com`` is the paper's offset ``s``; ``None`` for an
            empty platform.
        motor_torque_continuous, motor_torque_peak: the servo motor's rated torques [N m] (direct drive).
        motor_speed_max: the motor's rated speed [rad/s]; the leg speed limit is ``P * motor_speed_max``.
        max_condition_number: largest allowed scaled condition number of ``J_p`` in the workspace.
        leg_diameter: outer diameter of a leg [m], in ``(0, MAX_LENGTH]``: each leg is a capsule of this diameter
            between its joint centres (``docs/interference.md``). Default: the reference design's 70 mm tube.
        min_leg_clearance: smallest allowed clearance between two legs and between a leg and a plate [m], in
            ``[0, MAX_LENGTH]`` (``hexapod_pin.kinematics.interference``). Default: the reference design's 5 mm.
        name: a label (see :func:`check_name`: a ``str`` of at most 256 characters, no control characters but
            tab and line breaks).
    """

    base_anchors: np.ndarray
    platform_anchors: np.ndarray
    home_pose: np.ndarray
    leg_length_min: float
    leg_length_max: float
    u_joint_limit: float
    spherical_joint_limit: float
    screw_lead: float
    support: RigidBody
    spindle: RigidBody
    cylinder: RigidBody
    platform: RigidBody
    payload: RigidBody | None
    motor_torque_continuous: float
    motor_torque_peak: float
    motor_speed_max: float
    max_condition_number: float
    leg_diameter: float = 0.07
    min_leg_clearance: float = 0.005
    name: str = "custom"

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("name", check_name("name", self.name))
        set_("base_anchors", _array("base_anchors", self.base_anchors, (6, 3), MAX_LENGTH))
        set_("platform_anchors", _array("platform_anchors", self.platform_anchors, (6, 3), MAX_LENGTH))
        set_("home_pose", _array("home_pose", self.home_pose, (6,)))
        if float(np.max(np.abs(self.home_pose[:3]))) > MAX_LENGTH:
            raise DesignError("home_pose", self.home_pose.tolist(), f"the position must be within +-{MAX_LENGTH:g} m")
        for k in (
            "leg_length_min",
            "leg_length_max",
            "u_joint_limit",
            "spherical_joint_limit",
            "screw_lead",
            "motor_torque_continuous",
            "motor_torque_peak",
            "motor_speed_max",
            "max_condition_number",
        ):
            set_(k, _positive(k, getattr(self, k), MAX_LENGTH if k.startswith("leg_length") else None))
        set_("leg_diameter", _positive("leg_diameter", self.leg_diameter, MAX_LENGTH))
        set_("min_leg_clearance", _real("min_leg_clearance", self.min_leg_clearance, MAX_LENGTH))
        if self.min_leg_clearance < 0.0:
            raise DesignError("min_leg_clearance", self.min_leg_clearance, "must be >= 0")
        for k in ("support", "spindle", "cylinder", "platform", "payload"):
            body = getattr(self, k)
            if k == "payload" and body is None:
                continue
            if not isinstance(body, RigidBody):
                raise DesignError(k, body, "expected a RigidBody")
            set_(k, body.with_name(k))
        self._validate()

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        if self.leg_length_min >= self.leg_length_max:
            raise DesignError(
                "leg_length_max", self.leg_length_max, f"must exceed leg_length_min = {self.leg_length_min}"
            )
        for k in ("u_joint_limit", "spherical_joint_limit"):
            if getattr(self, k) >= math.pi / 2:
                raise DesignError(k, getattr(self, k), "must be below pi/2 rad")
        if self.motor_torque_peak < self.motor_torque_continuous:
            raise DesignError(
                "motor_torque_peak",
                self.motor_torque_peak,
                f"must be >= motor_torque_continuous = {self.motor_torque_continuous}",
            )
        lo, hi = SCREW_LEAD_RANGE
        if not lo <= self.screw_lead <= hi:
            raise DesignError("screw_lead", self.screw_lead, f"must be in [{lo:g}, {hi:g}] m/rev")
        if self.max_condition_number <= 1.0:
            raise DesignError("max_condition_number", self.max_condition_number, "must be > 1")
        if abs(self.home_pose[4]) > math.radians(80):
            raise DesignError("home_pose", self.home_pose.tolist(), "beta too close to the Cardan singularity")
        for k in ("base_anchors", "platform_anchors"):
            a = getattr(self, k)
            d = np.linalg.norm(a[:, None, :] - a[None, :, :], axis=-1) + np.eye(6)
            if np.min(d) < MIN_ANCHOR_DISTANCE:
                i, j = np.unravel_index(np.argmin(d), d.shape)
                raise DesignError(k, a.tolist(), f"anchors {i} and {j} coincide (distance {d[i, j]:.3g} m)")
            if np.linalg.matrix_rank(a - a.mean(axis=0), tol=MIN_ANCHOR_DISTANCE) < 2:
                raise DesignError(k, a.tolist(), "anchors are collinear")
        sp = self.spindle
        scale = float(np.max(np.abs(sp.inertia)))
        off = np.abs(sp.inertia - np.diag(np.diag(sp.inertia)))
        if (
            np.max(np.abs(sp.com[:2])) > 1e-12
            or np.max(off) > INERTIA_RTOL * scale
            or abs(sp.inertia[0, 0] - sp.inertia[1, 1]) > INERTIA_RTOL * scale
        ):
            raise DesignError(
                "spindle",
                {"com": sp.com.tolist(), "inertia": sp.inertia.tolist()},
                "a spinning spindle must have its centre of gravity on z and an inertia axisymmetric about z",
            )
        b_home = self.home_leg_lengths
        for i, b in enumerate(b_home):
            if not self.leg_length_min < b < self.leg_length_max:
                raise DesignError(
                    "home_pose",
                    self.home_pose.tolist(),
                    f"leg {i} length {b:.6g} m at home is outside the stroke "
                    f"[{self.leg_length_min}, {self.leg_length_max}] m",
                )
        J = self._home_jacobian()
        cond = np.linalg.cond(J)
        if not cond < self.max_condition_number:
            raise DesignError(
                "base_anchors/platform_anchors",
                float(cond),
                f"the home pose is singular or ill-conditioned: scaled cond(J_p) = {cond:.3g} "
                f">= max_condition_number = {self.max_condition_number}",
            )

    # ------------------------------------------------------------------ derived data
    @property
    def pitch(self) -> float:
        """Ball-screw pitch ``P``: stroke per spindle radian [m/rad]."""
        return self.screw_lead / (2.0 * math.pi)

    @property
    def spindle_inertia(self) -> float:
        """The paper's ``C``: spindle axial inertia with motor rotor [kg m^2]."""
        return float(self.spindle.inertia[2, 2])

    @property
    def reflected_mass(self) -> float:
        """``C / P^2``: the spindle inertia reflected into the leg's axial direction [kg]."""
        return self.spindle_inertia / self.pitch**2

    @cached_property
    def characteristic_length(self) -> float:
        """Length that makes ``J_p`` dimensionless: mean distance of the platform anchors from the TCP [m].

        The scaled Jacobian ``J_p @ diag(1, 1, 1, 1/L, 1/L, 1/L)`` maps [m/s, m/s] to [m/s]; its condition
        number is the design's singularity measure.
        """
        return float(np.mean(np.linalg.norm(self.platform_anchors, axis=1)))

    @cached_property
    def home_rotation(self) -> np.ndarray:
        """``R_BM`` at the home pose, shape ``(3, 3)``."""
        R = np.empty((3, 3))
        rotation_from_cardan(np.array(self.home_pose[3:], dtype=float), R)  # the package's one Cardan formula
        R.setflags(write=False)
        return R

    @cached_property
    def home_leg_vectors(self) -> np.ndarray:
        """Leg vectors ``o_i - u_i`` at the home pose, in {B}, shape ``(6, 3)`` [m]."""
        d = self.home_pose[:3] + self.platform_anchors @ self.home_rotation.T - self.base_anchors
        d.setflags(write=False)
        return d

    @property
    def home_leg_lengths(self) -> np.ndarray:
        """Leg lengths at the home pose, shape ``(6,)`` [m]."""
        return np.linalg.norm(self.home_leg_vectors, axis=1)

    @cached_property
    def u_joint_rotations(self) -> np.ndarray:
        """Mounting frames {U_i} of the U-joints, ``R_BU_i``, shape ``(6, 3, 3)``.

        ``z`` is the leg direction at the home pose; ``x``, the first U-joint axis (fixed to the base), is
        horizontal in {B} (perpendicular to ``z`` and to the base ``z``; tangential if the leg is vertical);
        ``y = z x x`` is the second axis at zero angles. The leg direction in {U_i} for U-joint angles
        ``(theta1, theta2)`` is ``Rx(theta1) Ry(theta2) e_z``.
        """
        R = np.empty((6, 3, 3))
        for i, d in enumerate(self.home_leg_vectors):
            z = d / np.linalg.norm(d)
            x = np.cross([0.0, 0.0, 1.0], z)
            if np.linalg.norm(x) < 1e-9:
                x = np.cross([0.0, 0.0, 1.0], self.base_anchors[i])
                if np.linalg.norm(x) < 1e-9:
                    x = np.array([1.0, 0.0, 0.0])
            x = x / np.linalg.norm(x)
            y = np.cross(z, x)
            R[i] = np.column_stack([x, y, z])
        R.setflags(write=False)
        return R

    @cached_property
    def spherical_joint_axes(self) -> np.ndarray:
        """Mounting axes of the spherical joints in {M}: the leg directions at home, shape ``(6, 3)``."""
        d = self.home_leg_vectors @ self.home_rotation
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        d.setflags(write=False)
        return d

    def _home_jacobian(self) -> np.ndarray:
        e = self.home_leg_vectors / self.home_leg_lengths[:, None]
        r = self.platform_anchors @ self.home_rotation.T
        return np.hstack([e, np.cross(r, e) / self.characteristic_length])

    @property
    def platform_with_payload(self) -> RigidBody:
        """The platform and the payload as one rigid body in {M} (the paper's platform with its offset ``s``)."""
        if self.payload is None:
            return self.platform
        return merge_bodies(self.platform, self.payload, "platform+payload")

    @property
    def body_count(self) -> int:
        """The paper's 19 bodies: 6 supports, 6 spindles, 6 cylinders and the platform (payload fixed to it)."""
        return 19

    @property
    def moving_mass(self) -> float:
        """Mass of all 19 bodies plus the payload [kg]."""
        legs = 6 * (self.support.mass + self.spindle.mass + self.cylinder.mass)
        return legs + self.platform.mass + (self.payload.mass if self.payload is not None else 0.0)

    # ------------------------------------------------------------------ comparison and editing
    def replace(self, **changes: Any) -> HexapodDesign:
        """A copy with some fields changed (validated again).

        Raises:
            DesignError: naming the changed field(s); when a change makes a consequence invalid (the home pose
                outside a new stroke), the message says which change and what it broke.
        """
        try:
            return dataclasses.replace(self, **changes)
        except DesignError as e:
            if not changes or re.search(rf"(?<!\w)({'|'.join(map(re.escape, changes))})(?!\w)", str(e)):
                raise
            change = ", ".join(f"{k} = {_shown(v, 60)}" for k, v in changes.items())
            raise DesignError(e.field, e.value, f"{e.reason} (after the change {change})") from e

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HexapodDesign):
            return NotImplemented
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ constructors
    @classmethod
    def symmetric(
        cls,
        *,
        base_radius: float,
        platform_radius: float,
        base_pair_angle: float,
        platform_pair_angle: float,
        height: float,
        base_anchor_z: float = 0.0,
        platform_anchor_z: float = 0.0,
        **data: Any,
    ) -> HexapodDesign:
        """The usual symmetric 6-6 layout.

        Base anchor pairs are centred at 0, 120 and 240 deg about the base ``z``; platform anchor pairs at
        60, 180 and 300 deg. Within a pair the anchors are ``*_pair_angle`` [rad] apart. The two legs of a base
        pair go to the two neighbouring platform pairs. The home pose is ``(0, 0, height, 0, 0, 0)``.

        Args:
            base_radius, platform_radius: anchor circle radii [m], > 0 and <= :data:`MAX_LENGTH`.
            base_pair_angle, platform_pair_angle: angular separation within an anchor pair [rad], in
                ``(0, 2 pi / 3]``.
            height: TCP height above {B} at home [m], > 0 and <= :data:`MAX_LENGTH`.
            base_anchor_z, platform_anchor_z: anchor heights in {B} and {M} [m], within +-:data:`MAX_LENGTH`.
            data: the other fields of :class:`HexapodDesign`.

        Raises:
            DesignError: naming the first argument that is not a number in its range, or the field of the
                resulting design that is invalid.
        """
        lengths = {"base_radius": base_radius, "platform_radius": platform_radius, "height": height}
        r_b, r_p, h = (_positive(k, v, MAX_LENGTH) for k, v in lengths.items())
        angles = {"base_pair_angle": base_pair_angle, "platform_pair_angle": platform_pair_angle}
        a_b, a_p = (_positive(k, v, 2.0 * math.pi / 3.0) for k, v in angles.items())
        z_b, z_p = (
            _real(k, v, MAX_LENGTH)
            for k, v in (("base_anchor_z", base_anchor_z), ("platform_anchor_z", platform_anchor_z))
        )
        base, plat = np.empty((6, 3)), np.empty((6, 3))
        for k in range(3):
            c = 2.0 * math.pi * k / 3.0
            for j, s in enumerate((-1.0, 1.0)):
                gb = c + s * a_b / 2.0
                gp = c + s * (math.pi / 3.0 - a_p / 2.0)
                base[2 * k + j] = (r_b * math.cos(gb), r_b * math.sin(gb), z_b)
                plat[2 * k + j] = (r_p * math.cos(gp), r_p * math.sin(gp), z_p)
        try:
            return cls(
                base_anchors=base, platform_anchors=plat, home_pose=np.array([0.0, 0.0, h, 0.0, 0.0, 0.0]), **data
            )
        except DesignError as e:
            if e.field not in ("base_anchors", "platform_anchors", "home_pose", "base_anchors/platform_anchors"):
                raise
            layout = {**lengths, **angles, "base_anchor_z": base_anchor_z, "platform_anchor_z": platform_anchor_z}
            shown = ", ".join(f"{k} = {v:g}" for k, v in zip(layout, (r_b, r_p, h, a_b, a_p, z_b, z_p), strict=True))
            raise DesignError(e.field, e.value, f"{e.reason} (the symmetric layout of {shown})") from e

    @classmethod
    def default(cls) -> HexapodDesign:
        """The reference design, modelled on the paper's test rig (see :mod:`hexapod_pin.design.reference`)."""
        return cls.symmetric(**reference_parameters())
