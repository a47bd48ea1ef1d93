"""Reference motions: platform references and base (lower platform) motions ``z(t)``, sampled with exact derivatives.

Every motion is a function of time ``t`` [s] that returns a pose ``q = (x, y, z, alpha, beta, gamma)``
(position [m] in {I}, Cardan angles [rad] with ``R = Rx(alpha) Ry(beta) Rz(gamma)``; ``docs/conventions.md``) and
its first two time derivatives, all analytic. :meth:`Motion.sample` also returns the twist
``V = [t_dot; omega]`` and the acceleration ``A = [t_ddot; omega_dot]``, both in {I}, with

    omega = E(phi) phi_dot,        omega_dot = E(phi) phi_ddot + E_dot(phi, phi_dot) phi_dot

(``hexapod_pin.rotations.angular_velocity_matrix`` and ``angular_velocity_matrix_dot``). The same forms serve a
platform reference and a base motion ``z(t)``: a base pose is the pose of {B} in {I}, its twist ``V_B``.

Motions:

- :class:`FixedPose`: a constant pose.
- :class:`Sinusoid`: a centre pose plus ``amplitude sin(2 pi f t + phase)`` on one coordinate.
- :class:`Circle`: the paper's reference ``q = [r sin(w t), r cos(w t), z_hat, 0, 0, 0]`` (plus a centre and a
  fixed orientation), optionally started from rest by a smooth time warp.
- :class:`~hexapod_pin.simulation.base_noise.BandLimitedNoise` (its own module): a seeded multisine with
  equal-amplitude lines at ``k / duration`` in ``[f_min, f_max]``, scaled to a requested peak: the paper's "noise
  between 0 Hz and 5 Hz"; there too, :func:`~hexapod_pin.simulation.base_noise.tilt_for_border_displacement`
  converts the paper's excitation quoted at the border of the lower platform (42 mm at 0.55 m) to a tilt angle.

All sampling is vectorised over the time samples; a scalar ``t`` gives ``N = 1`` rows.
"""

from __future__ import annotations

import operator
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from .._checks import as_array, as_non_negative, as_scalar
from ..errors import InputError
from ..rotations import angular_velocity_matrix, angular_velocity_matrix_dot

__all__ = [
    "Circle",
    "FixedPose",
    "Motion",
    "MotionSample",
    "Sinusoid",
]


# ----------------------------------------------------------------------------------------------------------------
# Samples and the motion interface
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MotionSample:
    """A motion sampled at ``N`` times; every array has ``N`` rows.

    Attributes:
        t: sample times, ``(N,)`` [s].
        pose: ``(x, y, z, alpha, beta, gamma)``, ``(N, 6)`` [m, rad]: position in {I} and Cardan angles.
        pose_rate: time derivative of ``pose``, ``(N, 6)`` [m/s, rad/s] (Cardan angle rates, not omega).
        pose_acceleration: second time derivative of ``pose``, ``(N, 6)`` [m/s^2, rad/s^2].
        twist: ``[t_dot; omega]``, ``(N, 6)`` [m/s, rad/s], omega the angular velocity in {I}.
        acceleration: ``[t_ddot; omega_dot]``, ``(N, 6)`` [m/s^2, rad/s^2], in {I}.
    """

    t: np.ndarray
    pose: np.ndarray
    pose_rate: np.ndarray
    pose_acceleration: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self) -> None:
        t = as_array(self.t, "t", ())
        if t.ndim != 1:
            raise InputError(f"t: expected shape (N,), got {t.shape}")
        object.__setattr__(self, "t", t)
        for name in ("pose", "pose_rate", "pose_acceleration", "twist", "acceleration"):
            a = as_array(getattr(self, name), name, (6,))
            if a.shape != (len(t), 6):
                raise InputError(f"{name}: expected shape ({len(t)}, 6), got {a.shape}")
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return len(self.t)


class Motion(ABC):
    """A pose as a function of time with analytic first and second derivatives.

    Subclasses implement :meth:`pose_derivatives`; :meth:`sample` validates ``t`` and adds the twist and the
    acceleration in {I}.
    """

    def sample(self, t: object) -> MotionSample:
        """Sample the motion.

        Args:
            t: a time [s] (scalar) or times ``(N,)`` [s], finite.
        Returns:
            A :class:`MotionSample` with ``N`` rows (``N = 1`` for a scalar ``t``).
        Raises:
            InputError: if ``t`` is not a finite scalar or 1-D array.
        """
        tt = _times(t)
        pose, rate, acc = self.pose_derivatives(tt)
        twist, acceleration = _twist_and_acceleration(pose, rate, acc)
        return MotionSample(tt, pose, rate, acc, twist, acceleration)

    @abstractmethod
    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pose, pose_rate, pose_acceleration)``, each ``(N, 6)``, at validated times ``t`` ``(N,)`` [s]."""


def _times(t: object) -> np.ndarray:
    """Validate times: a finite scalar or 1-D array -> ``(N,)`` float array [s]."""
    a = as_array(t, "t", ())
    if a.ndim > 1:
        raise InputError(f"t: expected a scalar or shape (N,), got {a.shape}")
    return np.atleast_1d(a).astype(float, copy=True)


def _twist_and_acceleration(
    pose: np.ndarray, pose_rate: np.ndarray, pose_acceleration: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Twist and acceleration in {I} from a pose and its two time derivatives.

    Args:
        pose, pose_rate, pose_acceleration: ``(..., 6)`` [m, rad], [m/s, rad/s], [m/s^2, rad/s^2].
    Returns:
        ``twist = [t_dot; E phi_dot]`` and ``acceleration = [t_ddot; E phi_ddot + E_dot phi_dot]``, each
        ``(..., 6)``, with ``E = E(phi)`` and ``E_dot = E_dot(phi, phi_dot)`` (:mod:`hexapod_pin.rotations`).
    """
    phi, phi_d, phi_dd = pose[..., 3:], pose_rate[..., 3:], pose_acceleration[..., 3:]
    E = angular_velocity_matrix(phi)
    E_dot = angular_velocity_matrix_dot(phi, phi_d)
    omega = np.einsum("...ij,...j->...i", E, phi_d)
    omega_dot = np.einsum("...ij,...j->...i", E, phi_dd) + np.einsum("...ij,...j->...i", E_dot, phi_d)
    twist = np.concatenate([pose_rate[..., :3], omega], axis=-1)
    acceleration = np.concatenate([pose_acceleration[..., :3], omega_dot], axis=-1)
    return twist, acceleration


# ----------------------------------------------------------------------------------------------------------------
# Validation helpers
# ----------------------------------------------------------------------------------------------------------------


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


def _pose6(x: object, name: str) -> np.ndarray:
    a = as_array(x, name, (6,))
    if a.shape != (6,):
        raise InputError(f"{name}: expected shape (6,), got {a.shape}")
    return _frozen(a)


def _dof_index(x: object, name: str) -> int:
    """An integer pose index 0..5 (``bool`` and non-integral numbers are refused)."""
    if isinstance(x, (bool, np.bool_)):
        raise InputError(f"{name}: expected an integer pose index 0..5, got {x!r}")
    try:
        i = operator.index(x)  # type: ignore[arg-type]
    except TypeError as e:
        raise InputError(f"{name}: expected an integer pose index 0..5, got {x!r}") from e
    if not 0 <= i <= 5:
        raise InputError(f"{name}: pose index must be in 0..5, got {i}")
    return int(i)


def _zeros_like_t(t: np.ndarray) -> np.ndarray:
    return np.zeros((len(t), 6))


# ----------------------------------------------------------------------------------------------------------------
# Motions
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FixedPose(Motion):
    """A constant pose; rates, twist and acceleration are zero.

    Attributes:
        pose: ``(6,)`` [m, rad].
    """

    pose: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", _pose6(self.pose, "pose"))

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.broadcast_to(self.pose, (len(t), 6)).copy(), _zeros_like_t(t), _zeros_like_t(t)


@dataclass(frozen=True, eq=False)
class Sinusoid(Motion):
    """``pose(t) = center + amplitude sin(2 pi frequency t + phase) e_dof``.

    Attributes:
        center: centre pose ``(6,)`` [m, rad].
        dof: the pose coordinate that moves, 0..5 (x, y, z, alpha, beta, gamma).
        amplitude: >= 0 [m for dof 0..2, rad for 3..5].
        frequency: >= 0 [Hz].
        phase: [rad].
    """

    center: np.ndarray
    dof: int
    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pose6(self.center, "center"))
        object.__setattr__(self, "dof", _dof_index(self.dof, "dof"))
        object.__setattr__(self, "amplitude", as_non_negative(self.amplitude, "amplitude"))
        object.__setattr__(self, "frequency", as_non_negative(self.frequency, "frequency"))
        object.__setattr__(self, "phase", as_scalar(self.phase, "phase"))

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2.0 * np.pi * self.frequency
        arg = w * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        pose = np.broadcast_to(self.center, (len(t), 6)).copy()
        rate, acc = _zeros_like_t(t), _zeros_like_t(t)
        pose[:, self.dof] += self.amplitude * s
        rate[:, self.dof] = self.amplitude * w * c
        acc[:, self.dof] = -self.amplitude * w * w * s
        return pose, rate, acc


def _ramp_warp(t: np.ndarray, ramp_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time warp ``s(t)`` and its derivatives for a start from rest.

    ``s_dot`` is the quintic smoothstep ``10 u^3 - 15 u^4 + 6 u^5`` of ``u = t / ramp_time`` on
    ``[0, ramp_time]``, 0 before and 1 after; integrated analytically, ``s = T (5/2 u^4 - 3 u^5 + u^6)`` on the
    ramp, 0 before, ``t - T / 2`` after. The smoothstep's first two derivatives vanish at both ends, so ``s`` is
    C3: the warped reference has continuous velocity, acceleration and jerk. ``ramp_time = 0``: ``s = t``.
    """
    if ramp_time == 0.0:
        return t.copy(), np.ones_like(t), np.zeros_like(t)
    T = ramp_time
    u = np.clip(t / T, 0.0, 1.0)
    u2 = u * u
    s = T * u2 * u2 * (2.5 - 3.0 * u + u2)
    s_dot = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
    s_ddot = 30.0 * u2 * (1.0 - u) ** 2 / T
    after = t > T
    s = np.where(after, t - 0.5 * T, s)
    return s, s_dot, s_ddot


@dataclass(frozen=True, eq=False)
class Circle(Motion):
    """The paper's circular reference, ``q = [cx + r sin(w s), cy + r cos(w s), height, orientation]``.

    ``s = s(t)`` is a time warp: ``s = t`` without a ramp; with ``ramp_time = T > 0`` the path speed factor
    ``s_dot`` rises smoothly (quintic smoothstep, see :func:`_ramp_warp`) from 0 at ``t = 0`` to 1 at ``t = T``,
    and ``s = t - T/2`` after, so the reference starts at rest at ``(cx, cy + r)`` (zero velocity and
    acceleration) and reaches the angular speed ``w`` with continuous velocity, acceleration and jerk. With a
    ramp, the reference rests at the start point for ``t < 0``; without one, the circle extends to ``t < 0``.

    Attributes:
        radius: ``r`` >= 0 [m].
        angular_frequency: ``w`` [rad/s] (the paper's ``omega``; 2 pi / period). Its sign sets the direction:
            ``w > 0`` runs clockwise seen from above (+y towards +x), as the paper's ``(sin, cos)`` form.
        height: ``z_hat`` [m], the TCP height in {I}.
        center_xy: ``(cx, cy)`` [m].
        orientation: fixed Cardan angles ``(alpha, beta, gamma)`` [rad].
        ramp_time: ``T`` >= 0 [s].
    """

    radius: float
    angular_frequency: float
    height: float
    center_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ramp_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", as_non_negative(self.radius, "radius"))
        object.__setattr__(self, "angular_frequency", as_scalar(self.angular_frequency, "angular_frequency"))
        object.__setattr__(self, "height", as_scalar(self.height, "height"))
        c = as_array(self.center_xy, "center_xy", (2,))
        if c.shape != (2,):
            raise InputError(f"center_xy: expected shape (2,), got {c.shape}")
        o = as_array(self.orientation, "orientation", (3,))
        if o.shape != (3,):
            raise InputError(f"orientation: expected shape (3,), got {o.shape}")
        object.__setattr__(self, "center_xy", _frozen(c))
        object.__setattr__(self, "orientation", _frozen(o))
        object.__setattr__(self, "ramp_time", as_non_negative(self.ramp_time, "ramp_time"))

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, w = self.radius, self.angular_frequency
        s, s_dot, s_ddot = _ramp_warp(t, self.ramp_time)
        th, th_d, th_dd = w * s, w * s_dot, w * s_ddot
        sn, cs = np.sin(th), np.cos(th)
        pose, rate, acc = _zeros_like_t(t), _zeros_like_t(t), _zeros_like_t(t)
        pose[:, 0] = self.center_xy[0] + r * sn
        pose[:, 1] = self.center_xy[1] + r * cs
        pose[:, 2] = self.height
        pose[:, 3:] = self.orientation
        rate[:, 0] = r * cs * th_d
        rate[:, 1] = -r * sn * th_d
        acc[:, 0] = r * (cs * th_dd - sn * th_d * th_d)
        acc[:, 1] = -r * (sn * th_dd + cs * th_d * th_d)
        return pose, rate, acc
