"""Measurement models for the controller: IMU noise with the filtering it needs, and a delay predictor.

The controller of eq. (7) needs full state feedback: the platform pose and twist, and the base pose, twist and
acceleration. The paper names the IMU's signal quality as the practical limit. :class:`ImuSensors` models a
realistic set-up with stated noise levels (white noise at the control rate, from noise densities):

============================  =====================================  =================================
signal                        source                                 noise (1-sigma per sample)
============================  =====================================  =================================
platform pose                 leg encoders + forward kinematics,     ``pose_noise`` (2 um, 4 urad)
                              base attitude from its IMU
platform twist                platform IMU gyro, fused velocity      gyro: ``ND_g sqrt(f_s / 2)``
base pose                     base IMU (attitude filter)             ``pose_noise``
base twist                    base IMU gyro                          ``ND_g sqrt(f_s / 2)``
base linear acceleration      base IMU accelerometer                 ``ND_a sqrt(f_s / 2)``
base angular acceleration     differentiated gyro, low-passed        see below
============================  =====================================  =================================

with a MEMS gyro of ``ND_g`` = 0.004 deg/s/sqrt(Hz) and an accelerometer of ``ND_a`` = 25 ug/sqrt(Hz) (the class
of the ADXRS290 / ADXL355 parts; tactical-grade IMUs are ten times better). At 1 kHz these give 1.6e-3 rad/s and
5.5e-3 m/s^2 per sample. Differentiating the gyro for the base's angular acceleration multiplies its noise by
``sqrt(2) f_s`` (2.2 rad/s^2 at 1 kHz, against about 20 rad/s^2 RMS of signal), so it is low-passed (second-order
Butterworth, ``accel_cutoff`` = 40 Hz by default: the filter's lag at 5 Hz is 10 deg); the linear velocity and
angular rate feedback are low-passed at ``rate_cutoff`` (200 Hz) against the gyro's white noise.

:class:`PredictiveSensors` compensates a computation delay of ``d`` samples by predicting the state ``d`` samples
ahead (base: second-order Taylor with the jerk from the last two accelerations; platform: the last measured
acceleration), so that the delayed command is computed for the time it is applied at.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import signal

from ._checks import as_array, as_count, as_non_negative, as_positive
from .constants import STANDARD_GRAVITY
from .control import Controller, Measurement
from .errors import InputError, InputTypeError
from .rotations import angular_velocity_matrix

#: Default noise densities: gyro [deg/s/sqrt(Hz)], accelerometer [g/sqrt(Hz)].
GYRO_DENSITY_DEG = 0.004
ACCEL_DENSITY_G = 25e-6


class _Lowpass:
    """A second-order Butterworth low-pass applied sample by sample to a vector signal."""

    def __init__(self, cutoff: float, rate: float) -> None:
        self.b, self.a = signal.butter(2, cutoff, fs=rate)
        self.zi = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.zi is None:  # start in steady state at the first sample
            self.zi = signal.lfilter_zi(self.b, self.a)[:, None] * x[None, :]
        y, self.zi = signal.lfilter(self.b, self.a, x[None, :], axis=0, zi=self.zi)
        return y[0]


class ImuSensors:
    """White noise at MEMS levels on every channel, plus the filters the controller needs (see the module doc).

    Args:
        rate: the control (sampling) rate [Hz].
        seed: the noise seed.
        gyro_density: [deg/s/sqrt(Hz)]; accel_density: [g/sqrt(Hz)].
        pose_noise: ``(position [m], angle [rad])`` noise of the pose estimates.
        accel_cutoff: cut-off of the base angular acceleration filter [Hz]; rate_cutoff: of the rate feedback [Hz].
    """

    def __init__(
        self,
        rate: float,
        seed: int = 0,
        *,
        gyro_density: float = GYRO_DENSITY_DEG,
        accel_density: float = ACCEL_DENSITY_G,
        pose_noise: tuple[float, float] = (2e-6, 4e-6),
        accel_cutoff: float = 40.0,
        rate_cutoff: float = 200.0,
    ) -> None:
        rate = as_positive(rate, "rate")
        seed = as_count(seed, "seed")
        gyro_density = as_non_negative(gyro_density, "gyro_density")
        accel_density = as_non_negative(accel_density, "accel_density")
        pose_noise = tuple(float(x) for x in as_array(pose_noise, "pose_noise", (2,)))
        if min(pose_noise) < 0.0:
            raise InputError(f"pose_noise: must be >= 0, got {pose_noise}")
        for name, cutoff in (("accel_cutoff", accel_cutoff), ("rate_cutoff", rate_cutoff)):
            if not as_positive(cutoff, name) < 0.5 * rate:
                raise InputError(f"{name}: must be below the Nyquist frequency {0.5 * rate:g} Hz, got {cutoff}")
        self.rate = rate
        self.rng = np.random.default_rng(seed)
        bw = math.sqrt(rate / 2.0)
        self.sigma_gyro = math.radians(gyro_density) * bw
        self.sigma_accel = accel_density * STANDARD_GRAVITY * bw
        self.sigma_velocity = self.sigma_accel / (2.0 * math.pi * rate_cutoff)  # a fused velocity estimate
        self.pose_noise = pose_noise
        self.accel_filter = _Lowpass(accel_cutoff, rate)
        self.rate_filter = _Lowpass(rate_cutoff, rate)
        self._last_gyro: np.ndarray | None = None

    def _pose(self, pose: np.ndarray) -> np.ndarray:
        n = self.rng.normal(size=6)
        return pose + n * np.repeat(self.pose_noise, 3)

    def __call__(self, m: Measurement) -> Measurement:
        sg, sv, sa = self.sigma_gyro, self.sigma_velocity, self.sigma_accel
        twist = m.twist + self.rng.normal(size=6) * np.array([sv, sv, sv, sg, sg, sg])
        base_twist = m.base_twist + self.rng.normal(size=6) * np.array([sv, sv, sv, sg, sg, sg])
        rates = self.rate_filter(np.concatenate([twist, base_twist]))
        gyro = base_twist[3:]
        if self._last_gyro is None:
            self._last_gyro = gyro - m.base_acceleration[3:] / self.rate  # no start-up spike
        omega_dot = self.accel_filter((gyro - self._last_gyro) * self.rate)
        self._last_gyro = gyro
        lin = m.base_acceleration[:3] + self.rng.normal(size=3) * sa
        return Measurement(
            t=m.t,
            pose=self._pose(m.pose),
            twist=rates[:6],
            base_pose=self._pose(m.base_pose),
            base_twist=rates[6:],
            base_acceleration=np.concatenate([lin, omega_dot]),
        )


class PredictiveSensors:
    """Predict the measured state ``delay_samples`` ahead, to compensate a computation delay.

    Args:
        controller: the controller (for its sample period).
        inner: the sensor model whose output is predicted (``None``: perfect).
        delay_samples: how far ahead [samples].
    """

    def __init__(self, controller: Controller, inner=None, delay_samples: int = 1) -> None:
        if not isinstance(controller, Controller):
            raise InputTypeError(f"controller: expected a Controller, got {type(controller).__name__}")
        if inner is not None and not callable(inner):
            raise InputTypeError(f"inner: expected a sensor model (callable) or None, got {type(inner).__name__}")
        self.T = controller.period * as_count(delay_samples, "delay_samples")
        self.inner = inner
        self._prev: Measurement | None = None

    def __call__(self, m: Measurement) -> Measurement:
        m = self.inner(m) if self.inner is not None else m
        prev, self._prev = self._prev, m
        if self.T == 0.0 or prev is None:
            return m
        h = m.t - prev.t
        T = self.T
        jerk = (m.base_acceleration - prev.base_acceleration) / h
        acc_p = (m.twist - prev.twist) / h  # the platform's acceleration over the last sample
        base_twist = m.base_twist + m.base_acceleration * T + 0.5 * jerk * T * T
        base_acc = m.base_acceleration + jerk * T
        base_pose = _advance(m.base_pose, m.base_twist, m.base_acceleration, T)
        twist = m.twist + acc_p * T
        pose = _advance(m.pose, m.twist, acc_p, T)
        return dataclasses.replace(
            m, t=m.t + T, pose=pose, twist=twist, base_pose=base_pose, base_twist=base_twist, base_acceleration=base_acc
        )


def _advance(pose: np.ndarray, twist: np.ndarray, acc: np.ndarray, T: float) -> np.ndarray:
    """Pose after ``T`` seconds at constant acceleration (Cardan rates from the twist; second order in ``T``)."""
    E = angular_velocity_matrix(pose[3:])
    rates = np.concatenate([twist[:3], np.linalg.solve(E, twist[3:])])
    accel = np.concatenate([acc[:3], np.linalg.solve(E, acc[3:])])
    return pose + rates * T + 0.5 * accel * T * T


__all__ = ["ACCEL_DENSITY_G", "GYRO_DENSITY_DEG", "ImuSensors", "PredictiveSensors"]
