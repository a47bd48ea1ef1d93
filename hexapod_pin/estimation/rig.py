"""What a rig measures: two IMUs (gyro and accelerometer in the body frame) and the leg encoders.

:class:`RigSensors` turns the simulation's true :class:`~hexapod_pin.control.controllers.Measurement` into
:class:`Readings`, the raw signals a rig has at a control sample:

- the base IMU at the base's origin {B}: ``gyro = R_B^T w_B + n_g`` [rad/s] and
  ``accel = R_B^T (a_B - g) + n_a`` [m/s^2] (specific force; ``g = [0, 0, -g0]`` in {I});
- the platform IMU at the platform's origin (the TCP) {M}, the same on the platform; its accelerometer is a
  delta-velocity output, the mean specific force over the last sample (the simulation hands over the platform's
  twist, not its acceleration: the mean is the difference of two twists over the period);
- the six leg encoders: the leg lengths rounded to ``encoder_resolution`` [m].

The noise is white at the control rate from the noise densities (one-sided, as a data sheet gives them):
``sigma = density sqrt(rate / 2)``, rung 4's levels by default (:mod:`hexapod_pin.control.sensors`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import as_count, as_non_negative, as_positive, as_scalar, as_vectors
from .._kernels.linalg6 import lu_factor6, lu_solve6
from .._kernels.rotations import rotation_from_cardan
from ..control.controllers import Measurement
from ..control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG, STANDARD_GRAVITY
from ..design.hexapod import HexapodDesign
from ..errors import InputError
from ..kinematics.inverse import base_points, legs_kernel

#: Default leg encoder resolution [m]: 1 um (e.g. a 4096-count motor encoder on a 4 mm-pitch spindle).
ENCODER_RESOLUTION = 1e-6


@dataclass(frozen=True)
class Readings:
    """The raw signals at one sample: gyros [rad/s] and accelerometers [m/s^2] ``(3,)`` in their body frames,
    leg lengths ``(6,)`` [m] as the encoders give them, time ``t`` [s]."""

    t: float
    base_gyro: np.ndarray
    base_accel: np.ndarray
    platform_gyro: np.ndarray
    platform_accel: np.ndarray
    leg_lengths: np.ndarray

    def __post_init__(self) -> None:
        names = ("base_gyro", "base_accel", "platform_gyro", "platform_accel")
        values = as_vectors(tuple(f"readings.{n}" for n in names), tuple(getattr(self, n) for n in names), 3)
        for n, v in zip(names, values, strict=True):
            object.__setattr__(self, n, v)
        object.__setattr__(self, "leg_lengths", as_vectors(("readings.leg_lengths",), (self.leg_lengths,))[0])
        object.__setattr__(self, "t", as_scalar(self.t, "readings.t"))

    @classmethod
    def unchecked(cls, t: float, base_gyro, base_accel, platform_gyro, platform_accel, leg_lengths) -> Readings:
        """Build from finite ``float64`` arrays known to have the shapes, without the checks (the sensor loop)."""
        r = object.__new__(cls)
        r.__dict__.update(t=t, base_gyro=base_gyro, base_accel=base_accel, platform_gyro=platform_gyro,
                          platform_accel=platform_accel, leg_lengths=leg_lengths)  # fmt: skip
        return r


class RigSensors:
    """Synthesise :class:`Readings` from the true state (module doc).

    Args:
        design: the hexapod (for the leg lengths).
        rate: the control rate [Hz]; seed: the noise seed.
        gyro_density [deg/s/sqrt(Hz)], accel_density [g/sqrt(Hz)]: the IMUs' white-noise densities.
        encoder_resolution: [m], >= 0 (0: exact leg lengths).
    """

    def __init__(
        self,
        design: HexapodDesign,
        rate: float,
        seed: int = 0,
        *,
        gyro_density: float = GYRO_DENSITY_DEG,
        accel_density: float = ACCEL_DENSITY_G,
        encoder_resolution: float = ENCODER_RESOLUTION,
    ) -> None:
        self.design = design
        self.rate = as_positive(rate, "rate")
        self.rng = np.random.default_rng(as_count(seed, "seed"))
        bw = math.sqrt(self.rate / 2.0)
        self.sigma_gyro = math.radians(as_non_negative(gyro_density, "gyro_density")) * bw
        self.sigma_accel = as_non_negative(accel_density, "accel_density") * STANDARD_GRAVITY * bw
        self.encoder_resolution = as_non_negative(encoder_resolution, "encoder_resolution")
        self.gravity = np.array([0.0, 0.0, -STANDARD_GRAVITY])
        self._last: Measurement | None = None
        self._base_anchors = np.ascontiguousarray(design.base_anchors, dtype=float)
        self._anchors = np.ascontiguousarray(design.platform_anchors, dtype=float)
        self._u, self._J = np.empty((6, 3)), np.empty((6, 6))

    def __call__(self, m: Measurement) -> Readings:
        R_B, R_P, b = np.empty((3, 3)), np.empty((3, 3)), np.empty(6)
        base_points(m.base_pose, self._base_anchors, R_B, self._u)  # compiled: R_B and the U-joints in {I}
        rotation_from_cardan(m.pose[3:], R_P)
        legs_kernel(R_P, m.pose[:3], self._u, self._anchors, b, self._J)
        prev, self._last = self._last, m
        a_P = np.zeros(3) if prev is None or m.t <= prev.t else (m.twist[:3] - prev.twist[:3]) / (m.t - prev.t)
        n = self.rng.normal(size=12)
        sg, sa = self.sigma_gyro, self.sigma_accel
        q = self.encoder_resolution
        if q > 0.0:
            b = np.round(b / q) * q
        return Readings.unchecked(
            t=m.t,
            base_gyro=R_B.T @ m.base_twist[3:] + sg * n[:3],
            base_accel=R_B.T @ (m.base_acceleration[:3] - self.gravity) + sa * n[3:6],
            platform_gyro=R_P.T @ m.twist[3:] + sg * n[6:9],
            platform_accel=R_P.T @ (a_P - self.gravity) + sa * n[9:],
            leg_lengths=b,
        )


class EncoderPose:
    """The platform's pose in {B} from measured leg lengths: Newton steps on SE(3) from the last solution
    (compiled legs and ``J_p``; two steps reach round-off from the motion of one sample).

    Args:
        design: the hexapod; R, t: the starting rotation ``(3, 3)`` and position ``(3,)`` in {B}.
    """

    def __init__(self, design: HexapodDesign, R: np.ndarray, t: np.ndarray, steps: int = 2) -> None:
        self._u = np.ascontiguousarray(design.base_anchors, dtype=float)
        self._anchors = np.ascontiguousarray(design.platform_anchors, dtype=float)
        self.R, self.t = np.array(R, dtype=float), np.array(t, dtype=float)
        self.steps = steps
        self._b, self._J, self._d = np.empty(6), np.empty((6, 6)), np.empty(6)
        self._piv = np.empty(6, dtype=np.int64)

    def __call__(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(R, t)`` of the platform in {B} for the leg lengths ``b (6,)`` [m] (the object's state, updated)."""
        R, t = self.R, self.t
        for _ in range(self.steps):
            legs_kernel(R, t, self._u, self._anchors, self._b, self._J)
            d = self._d
            if lu_factor6(self._J, self._piv):  # compiled, in place (J is rebuilt each step)
                lu_solve6(self._J, self._piv, b - self._b, d)
            else:
                d[:] = np.nan
            if not math.isfinite(d @ d) or d @ d > 1e-2:  # a jump of 0.1 m or rad in a sample: no pose near
                raise InputError(f"leg_lengths: no platform pose near the last one fits {b.tolist()}")
            t = t + d[:3]
            R = pin.exp3(d[3:]) @ R  # Pinocchio's exp3, as the filter's (see hexapod_pin.estimation.filter)
        self.R, self.t = R, t
        return R, t
