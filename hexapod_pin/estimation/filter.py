"""The state estimator: a steady-state Kalman filter on the rig's readings, with SO(3) attitudes.

One step per control sample (:meth:`StateEstimator.step`):

1. predict: the linear model's ``x <- Phi x`` (:mod:`hexapod_pin.estimation.model`); each attitude is advanced on
   SO(3), ``R <- exp(dphi) R`` with ``dphi`` the model's rotation increment in {I};
2. correct: the 18 residuals of :data:`~hexapod_pin.estimation.model.MEASUREMENTS`, each formed exactly (the
   gyros and accelerometers rotated into {I} by the estimated attitudes, the encoders' relative pose by forward
   kinematics from the quantised leg lengths), times the steady-state gain ``K``; the attitudes are corrected
   multiplicatively, ``R <- exp(dtheta) R``.

The attitudes' ``exp`` and ``log`` are Pinocchio's (``pin.exp3``, ``pin.log3``), not the compiled ones of
:mod:`hexapod_pin._kernels.rotations` that the controller uses: the estimator's closed loop (1 um encoder
quantisation) carries a round-off difference up to micrometres, and with the compiled pair the ladder's rung 4e
gave a servo peak of 3.0527 N m instead of its recorded 3.0554 (``docs/control.md``; issue 12).

:meth:`StateEstimator.measurement` gives the controller its state, optionally predicted ``ahead`` samples (a
computation delay): the platform's pose and twist, the base's pose, twist and acceleration, all in {I}.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .._checks import as_count, as_non_negative, as_positive
from .._kernels.rotations import cardan_from_rotation
from ..control.controllers import Measurement
from ..control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG, STANDARD_GRAVITY
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError
from ..kinematics.inverse import platform_jacobian
from ..rotations import rotation_matrix
from .model import ORDER, ModelSettings, SteadyState, base_index, platform_index, steady_state
from .rig import ENCODER_RESOLUTION, EncoderPose, Readings

#: Steady-state filters already solved, by their settings (the Riccati equation takes a second or two).
_CACHE: dict[tuple, SteadyState] = {}


class StateEstimator:
    """The platform's and the base's state from two IMUs and the leg encoders (module doc).

    Args:
        design: the hexapod.
        rate: the control rate [Hz].
        gyro_density [deg/s/sqrt(Hz)], accel_density [g/sqrt(Hz)]: the IMUs' noise densities (rung 4's default).
        encoder_resolution: the leg encoders' resolution [m] (quantisation noise ``q / sqrt(12)`` per leg).
        cutoff: the base model's band edge [Hz]; order: its order (3..10); base_rms: its stationary RMS
            ``(position [m], rotation [rad])`` about the base's mean pose.
        platform_jerk: the platform's white-jerk densities ``(translation, rotation)`` [m/s^3/sqrt(Hz),
            rad/s^3/sqrt(Hz)].
    """

    def __init__(
        self,
        design: HexapodDesign,
        rate: float,
        *,
        gyro_density: float = GYRO_DENSITY_DEG,
        accel_density: float = ACCEL_DENSITY_G,
        encoder_resolution: float = ENCODER_RESOLUTION,
        cutoff: float = 6.0,
        order: int = ORDER,
        base_rms: tuple[float, float] = (1e-5, 0.03),
        platform_jerk: tuple[float, float] = (30.0, 100.0),
    ) -> None:
        if not isinstance(design, HexapodDesign):
            raise InputTypeError(f"design: expected a HexapodDesign, got {type(design).__name__}")
        rate = as_positive(rate, "rate")
        bw = math.sqrt(rate / 2.0)
        sg = math.radians(as_positive(gyro_density, "gyro_density")) * bw
        sa = as_positive(accel_density, "accel_density") * STANDARD_GRAVITY * bw
        q = as_non_negative(encoder_resolution, "encoder_resolution")
        cutoff = as_positive(cutoff, "cutoff")
        if not cutoff < 0.5 * rate:
            raise InputError(f"cutoff: must be below the Nyquist frequency {0.5 * rate:g} Hz, got {cutoff}")
        order = as_count(order, "order", 3, 10)
        base_rms = _pair(base_rms, "base_rms")
        platform_jerk = _pair(platform_jerk, "platform_jerk")
        self.design = design
        home = np.asarray(design.home_pose, dtype=float)
        J = platform_jacobian(design, home)
        Ji = np.linalg.inv(J)
        # Quantisation noise q^2/12 per leg, with a floor of 1 nm so that exact encoders keep R positive definite.
        enc = Ji @ Ji.T * max(q * q / 12.0, 1e-18)
        self.settings = ModelSettings(rate, cutoff, order, base_rms, platform_jerk, sg, sa, enc, home[:3].copy(),
                                      STANDARD_GRAVITY)  # fmt: skip
        key = (rate, cutoff, order, base_rms, platform_jerk, sg, sa, enc.tobytes(), home.tobytes())
        if key not in _CACHE:
            _CACHE[key] = steady_state(self.settings)
        self.filter: SteadyState = _CACHE[key]

        # The state's blocks as slices (derivative-major layout: a derivative's six coordinates are contiguous).
        def block(index, c, k):
            i = index(c, k, order)
            return slice(i, i + 3)

        self._BP, self._BV, self._BA = (block(base_index, 0, k) for k in range(3))
        self._BT, self._BW, self._BAL = (block(base_index, 3, k) for k in range(3))
        self._PP, self._PV, self._PA = (block(platform_index, 0, k) for k in range(3))
        self._PT, self._PW = (block(platform_index, 3, k) for k in range(2))
        self._Phi, self._K = self.filter.Phi, self.filter.K
        self._g = np.array([0.0, 0.0, -STANDARD_GRAVITY])
        self.rate = rate
        self.x = np.zeros(self.settings.n)
        self.R_B = np.eye(3)
        self.R_P = np.eye(3)
        self._encoders = EncoderPose(design, rotation_matrix(home[3:]), home[:3])
        self.t: float | None = None

    # ------------------------------------------------------------------ state
    def reset(self, m: Measurement) -> None:
        """Start from a known state (an alignment before the switch-on): ``m``'s poses, twists and base
        acceleration; the platform's acceleration and every jerk zero."""
        if not isinstance(m, Measurement):
            raise InputTypeError(f"m: expected a Measurement, got {type(m).__name__}")
        x = np.zeros(self.settings.n)
        x[self._BP], x[self._BV], x[self._BA] = m.base_pose[:3], m.base_twist[:3], m.base_acceleration[:3]
        x[self._BW], x[self._BAL] = m.base_twist[3:], m.base_acceleration[3:]
        x[self._PP], x[self._PV], x[self._PW] = m.pose[:3], m.twist[:3], m.twist[3:]
        self.R_B, self.R_P = rotation_matrix(m.base_pose[3:]), rotation_matrix(m.pose[3:])
        x[self._BT], x[self._PT] = pin.log3(self.R_B), pin.log3(self.R_P)
        self.x = x
        self.t = float(m.t)
        self._encoders = EncoderPose(self.design, self.R_B.T @ self.R_P, self.R_B.T @ (m.pose[:3] - m.base_pose[:3]))

    def _predict(self, x: np.ndarray, R_B: np.ndarray, R_P: np.ndarray):
        xn = self._Phi @ x
        R_B = pin.exp3(xn[self._BT] - x[self._BT]) @ R_B
        R_P = pin.exp3(xn[self._PT] - x[self._PT]) @ R_P
        xn[self._BT], xn[self._PT] = pin.log3(R_B), pin.log3(R_P)
        return xn, R_B, R_P

    def step(self, r: Readings) -> None:
        """Advance one sample and correct with the readings of the new sample.

        Raises:
            InputError: before :meth:`reset`, or if the leg lengths fit no pose near the last one.
            InputTypeError: if ``r`` is not :class:`Readings`.
        """
        if self.t is None:
            raise InputError("the estimator has no state yet: call reset(m) first")
        if type(r) is not Readings:
            raise InputTypeError(f"r: expected Readings, got {type(r).__name__}")
        x, R_B, R_P = self._predict(self.x, self.R_B, self.R_P)
        g = self._g
        R_rel, t_rel = self._encoders(r.leg_lengths)
        res = np.empty(18)
        res[0:3] = R_B @ r.base_gyro - x[self._BW]
        res[3:6] = R_B @ r.base_accel - (x[self._BA] - g)
        res[6:9] = R_P @ r.platform_gyro - x[self._PW]
        res[9:12] = R_P @ r.platform_accel - (x[self._PA] - g)
        res[12:15] = pin.log3(R_B @ R_rel @ R_P.T)
        res[15:18] = R_B @ t_rel - (x[self._PP] - x[self._BP])
        dx = self._K @ res
        x += dx
        R_B = pin.exp3(dx[self._BT]) @ R_B
        R_P = pin.exp3(dx[self._PT]) @ R_P
        x[self._BT], x[self._PT] = pin.log3(R_B), pin.log3(R_P)
        self.x, self.R_B, self.R_P = x, R_B, R_P
        self.t = float(r.t)

    def measurement(self, ahead: int = 0) -> Measurement:
        """The estimated state as the controller takes it, predicted ``ahead`` samples (model only)."""
        if self.t is None:
            raise InputError("the estimator has no state yet: call reset(m) first")
        ahead = as_count(ahead, "ahead")
        x, R_B, R_P = self.x, self.R_B, self.R_P
        for _ in range(ahead):
            x, R_B, R_P = self._predict(x, R_B, R_P)
        pose, base_pose = np.empty(6), np.empty(6)
        pose[:3], base_pose[:3] = x[self._PP], x[self._BP]
        cardan_from_rotation(R_P, pose)
        cardan_from_rotation(R_B, base_pose)
        return Measurement.unchecked(
            self.t + ahead / self.rate,
            pose,
            np.concatenate([x[self._PV], x[self._PW]]),
            base_pose,
            np.concatenate([x[self._BV], x[self._BW]]),
            np.concatenate([x[self._BA], x[self._BAL]]),
        )

    def error_std(self) -> dict[str, np.ndarray]:
        """The steady-state 1-sigma errors after an update (the filter's own covariance), per output ``(6,)``."""
        s = np.sqrt(np.diag(self.filter.P_post))
        return {
            name: np.concatenate([s[lin], s[rot]])
            for name, lin, rot in (
                ("pose", self._PP, self._PT),
                ("twist", self._PV, self._PW),
                ("base_pose", self._BP, self._BT),
                ("base_twist", self._BV, self._BW),
                ("base_acceleration", self._BA, self._BAL),
            )
        }


def _pair(x: object, name: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in x)  # type: ignore[union-attr]
    except (TypeError, ValueError) as err:
        raise InputError(f"{name}: expected two positive numbers, got {x!r:.60}") from err
    if not (a > 0.0 and b > 0.0 and math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{name}: expected two positive finite numbers, got {x!r:.60}")
    return a, b
