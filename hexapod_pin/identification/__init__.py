"""Payload identification from servo moments (issue 15, part 1): the regressor, the excitation, the estimation.

- :mod:`.parameters`: the payload's 10 inertial parameters (Pinocchio's order, in {M}), the pseudo-inertia and
  the log-Cholesky chart that keeps them physical.
- :mod:`.regressor`: the servo moments are ``M_0 + W theta``: ``W`` from Pinocchio's ``bodyRegressor``,
  projected through the loop closures as :mod:`hexapod_pin.dynamics.platform` projects the tree forces.
- :mod:`.excitation`: a Fourier-series platform motion optimised for the regressor's condition number within
  the workspace, speed and torque limits.
- :mod:`.record`: the measurements of a run (:class:`IdentificationRecord`) and a simulated run with motor-current
  noise and encoder quantisation.
- :mod:`.estimation`: the physically consistent least squares, :func:`identify_payload`.

``python -m hexapod_pin.identification --out DIR`` runs the whole procedure (``docs/identification.md``).
"""

from .estimation import IdentificationResult, identify, identify_payload, payload_errors
from .excitation import ExcitationResult, FourierExcitation, excitation_limits, optimise_excitation
from .parameters import (
    PARAMETER_NAMES,
    body_from_parameters,
    is_physical,
    log_cholesky_from_parameters,
    log_cholesky_jacobian,
    parameters_from_body,
    parameters_from_log_cholesky,
    pseudo_inertia,
)
from .record import IdentificationRecord, simulate_identification_run
from .regressor import payload_free, payload_moments, payload_regressor

__all__ = [
    "PARAMETER_NAMES",
    "ExcitationResult",
    "FourierExcitation",
    "IdentificationRecord",
    "IdentificationResult",
    "body_from_parameters",
    "excitation_limits",
    "identify",
    "identify_payload",
    "is_physical",
    "log_cholesky_from_parameters",
    "log_cholesky_jacobian",
    "optimise_excitation",
    "parameters_from_body",
    "parameters_from_log_cholesky",
    "payload_errors",
    "payload_free",
    "payload_moments",
    "payload_regressor",
    "pseudo_inertia",
    "simulate_identification_run",
]
