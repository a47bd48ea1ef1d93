"""The estimator as a sensor model of :func:`~hexapod_pin.simulation.closed_loop.simulate`: true state in, estimate out.

:class:`EstimatorSensors` plugs in where :class:`~hexapod_pin.control.sensors.ImuSensors` does: each control sample it
turns the true :class:`~hexapod_pin.control.controllers.Measurement` into the rig's readings (:class:`RigSensors`), runs
one step of the :class:`StateEstimator` and hands the controller the estimate, predicted ``ahead`` samples to compensate
a computation delay. The estimator starts from the true state at its first sample (the alignment a rig does before the
switch-on, with the legs clamped).
"""

from __future__ import annotations

from .._checks import as_count
from ..control.controllers import Measurement
from ..control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG
from ..design.hexapod import HexapodDesign
from ..errors import InputTypeError
from .filter import StateEstimator
from .rig import ENCODER_RESOLUTION, RigSensors


class EstimatorSensors:
    """Rig readings plus the state estimator, as a ``Measurement -> Measurement`` sensor model.

    Args:
        design: the hexapod; rate: the control rate [Hz]; seed: the noise seed.
        ahead: predict the estimate this many samples ahead (the computation delay), >= 0.
        gyro_density [deg/s/sqrt(Hz)], accel_density [g/sqrt(Hz)], encoder_resolution [m]: the rig's sensors
            (the estimator is tuned to the same values).
        **estimator: further settings of :class:`StateEstimator` (``cutoff``, ``base_rms``, ``platform_jerk``).
    """

    def __init__(
        self,
        design: HexapodDesign,
        rate: float,
        seed: int = 0,
        *,
        ahead: int = 0,
        gyro_density: float = GYRO_DENSITY_DEG,
        accel_density: float = ACCEL_DENSITY_G,
        encoder_resolution: float = ENCODER_RESOLUTION,
        **estimator,
    ) -> None:
        if not isinstance(design, HexapodDesign):
            raise InputTypeError(f"design: expected a HexapodDesign, got {type(design).__name__}")
        self.ahead = as_count(ahead, "ahead")
        kw = dict(gyro_density=gyro_density, accel_density=accel_density, encoder_resolution=encoder_resolution)
        self.estimator = StateEstimator(design, rate, **kw, **estimator)
        self.rig = RigSensors(design, rate, seed, **kw)

    def __call__(self, m: Measurement) -> Measurement:
        if type(m) is not Measurement:
            raise InputTypeError(f"m: expected a Measurement, got {type(m).__name__}")
        readings = self.rig(m)
        est = self.estimator
        if est.t is None:
            est.reset(m)
        else:
            est.step(readings)
        return est.measurement(self.ahead)
