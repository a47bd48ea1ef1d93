"""The control laws (paper sections 5-6: ideal stabilisation, computed torque, the combined law), gains, the internal
model and the sensors.

The names of the former module ``hexapod_pin.control`` are importable from here as before.
"""

from .controllers import (  # noqa: F401  (the former module's names)
    DEFAULT_BANDWIDTH,
    DEFAULT_RATE,
    ComputedTorque,
    Controller,
    IdealStabilization,
    InternalModel,
    Measurement,
    PDGains,
    Reference,
    StabilizationTracking,
    pd_gains,
    perturbed_payload,
    pose_error,
)
