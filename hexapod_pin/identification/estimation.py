"""Payload estimation: physically consistent least squares on the payload regressor.

With the regressor ``W`` and the moments of the machine without payload ``M_0``
(:func:`~hexapod_pin.identification.regressor.payload_moments`) at the measured states, the measured moments give
``y = M_measured - M_0 = W theta + noise``, stacked over the record (``6 N`` rows). The estimate minimises
``||W theta - y||^2`` over physical ``theta`` only: ``theta = theta(phi)`` through the log-Cholesky chart
(:mod:`hexapod_pin.identification.parameters`), solved by ``scipy.optimize.least_squares`` on the equivalent
10-row problem ``R theta(phi) - Q^T y`` (``W = Q R``, the same minimiser). The start is the unconstrained
solution; when it is physical it is the answer. Otherwise the fit starts from the nearest physical parameters and
runs on the chart within :func:`chart_bounds` (the physical set's boundary, a body without thickness, lies at
infinity in the chart: the fit keeps the body at least :data:`MIN_THICKNESS` thick along each axis).

The moment noise is taken white and equal on the six legs (ordinary least squares is then its maximum
likelihood); the states are taken as exact (the encoders' quantisation is small, see
:mod:`hexapod_pin.identification.record`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .._checks import require_design
from ..design.hexapod import MASS_RANGE, MAX_LENGTH, HexapodDesign, RigidBody
from ..errors import ConvergenceError, InputError, InputTypeError
from .excitation import parameter_scales, scaled_condition_number
from .parameters import (
    body_from_parameters,
    is_physical,
    log_cholesky_from_parameters,
    log_cholesky_jacobian,
    nearest_physical,
    parameters_from_body,
    parameters_from_log_cholesky,
)
from .record import IdentificationRecord
from .regressor import payload_moments

#: Smallest extent of the identified mass distribution along each axis [m] (see :func:`chart_bounds`): the
#: boundary of the physical set (a body with no thickness, a singular pseudo-inertia) lies at infinity in the
#: log-Cholesky chart, so the fit stops this close to it; any real payload is thicker.
MIN_THICKNESS = 1e-3
#: Cost evaluations of the constrained fit at most.
MAX_EVALUATIONS = 1000
#: Largest scaled regressor condition number (:func:`~.excitation.scaled_condition_number`) accepted: beyond it
#: the record does not excite all 10 parameters.
MAX_CONDITION_NUMBER = 1e6


def chart_bounds(thickness: float = MIN_THICKNESS) -> tuple[np.ndarray, np.ndarray]:
    """Bounds ``(10,)`` of the log-Cholesky coordinates in the constrained fit: the mass within
    :data:`~hexapod_pin.design.hexapod.MASS_RANGE` (``m = exp(2 alpha)``) and ``exp(d_i)`` (a length: the square root of
    a second moment of the mass per kilogram) within ``[thickness, MAX_LENGTH]``; the others free."""
    inf = np.inf
    lo = [0.5 * math.log(MASS_RANGE[0])] + [math.log(thickness)] * 3 + [-inf] * 6
    hi = [0.5 * math.log(MASS_RANGE[1])] + [math.log(MAX_LENGTH)] * 3 + [inf] * 6
    return np.array(lo), np.array(hi)


@dataclass(frozen=True)
class IdentificationResult:
    """The identified payload and how well the record determined it.

    Attributes:
        body: the payload as a :class:`~hexapod_pin.design.hexapod.RigidBody` in {M}.
        theta: its 10 parameters (Pinocchio's order, inertia about the TCP); theta_unconstrained: the ordinary
            least-squares solution (may be unphysical).
        constraint_active: whether the unconstrained solution was unphysical (the constraint changed it).
        converged: whether the constrained fit met scipy's tolerances within :data:`MAX_EVALUATIONS` (always true
            when the constraint is not active). Near the physical set's boundary the cost can be very flat: a fit
            that stops there is physical and no worse than its start, but the record determines it poorly.
        residual_rms: RMS of the moment residuals ``M_measured - M_0 - W theta`` [N m].
        condition_number: the stacked regressor's scaled condition number.
        samples: the record's length ``N``.
    """

    body: RigidBody
    theta: np.ndarray
    theta_unconstrained: np.ndarray
    constraint_active: bool
    converged: bool
    residual_rms: float
    condition_number: float
    samples: int


def identify(design: HexapodDesign, record: IdentificationRecord, *, name: str = "payload") -> IdentificationResult:
    """Identify the payload of ``design``'s machine from ``record`` (see the module docstring).

    ``design`` gives the known machine (legs, platform); its payload, if any, is ignored (not used as a prior).

    Raises:
        InputError: ``record`` is not an :class:`IdentificationRecord`, its base moves on a fixed-base model, its
            states are outside the workspace (:class:`~hexapod_pin.errors.WorkspaceError`), or it does not excite
            all 10 parameters (scaled condition number above :data:`MAX_CONDITION_NUMBER`).
    """
    require_design(design)
    if not isinstance(record, IdentificationRecord):
        raise InputTypeError(f"record: expected an IdentificationRecord, got {type(record).__name__}")
    base = (record.base_pose, record.base_twist, record.base_acceleration)
    W, M0 = payload_moments(design, record.pose, record.twist, record.acceleration, *base)
    A = W.reshape(-1, 10)
    y = (record.servo_moments - M0).ravel()
    cond = scaled_condition_number(A, parameter_scales(design))
    if not cond <= MAX_CONDITION_NUMBER:
        raise InputError(
            f"record: the motion does not excite all 10 payload parameters (scaled regressor condition number "
            f"{cond:.3g} > {MAX_CONDITION_NUMBER:g}); use an excitation (optimise_excitation)"
        )
    Q, R = np.linalg.qr(A)
    z = Q.T @ y
    theta_ls = np.linalg.solve(R, z)
    physical = is_physical(theta_ls)
    converged = True
    if physical:
        theta = theta_ls
    else:
        lower, upper = chart_bounds()
        phi0 = np.clip(log_cholesky_from_parameters(nearest_physical(theta_ls, 1e-6)), lower, upper)
        sol = least_squares(
            lambda phi: R @ parameters_from_log_cholesky(phi) - z,
            phi0,
            jac=lambda phi: R @ log_cholesky_jacobian(phi),
            bounds=(lower, upper),
            method="trf",
            max_nfev=MAX_EVALUATIONS,
        )
        if sol.status < 0:  # pragma: no cover - scipy's improper-input status: the arguments above are proper
            raise ConvergenceError(f"the constrained payload fit failed: {sol.message}", sol.nfev, math.nan)
        converged = sol.status > 0
        theta = parameters_from_log_cholesky(sol.x)
    residual = y - A @ theta
    return IdentificationResult(
        body=body_from_parameters(theta, name),
        theta=theta,
        theta_unconstrained=theta_ls,
        constraint_active=not physical,
        converged=converged,
        residual_rms=float(math.sqrt(np.mean(residual**2))),
        condition_number=cond,
        samples=len(record),
    )


def identify_payload(design: HexapodDesign, record: IdentificationRecord) -> RigidBody:
    """The payload identified from ``record`` as a :class:`~hexapod_pin.design.hexapod.RigidBody` in {M}
    (:func:`identify`'s ``body``); put it into a design with ``dataclasses.replace(design, payload=body)``."""
    return identify(design, record).body


def payload_errors(truth: RigidBody, estimate: RigidBody) -> dict:
    """Errors of ``estimate`` against ``truth``: ``mass_rel`` (relative), ``com_mm`` (distance of the centres of
    gravity [mm]), ``principal_inertia_rel`` (the sorted principal moments about the centre of gravity, relative,
    ``(3,)``), ``principal_inertia_rel_max`` and ``parameters_rel`` (``|theta - theta_true| / |theta_true|``)."""
    for k, b in (("truth", truth), ("estimate", estimate)):
        if not isinstance(b, RigidBody):
            raise InputTypeError(f"{k}: expected a RigidBody, got {type(b).__name__}")
    p_true, p_est = np.linalg.eigvalsh(truth.inertia), np.linalg.eigvalsh(estimate.inertia)
    rel = np.abs(p_est - p_true) / p_true
    t0, t1 = parameters_from_body(truth), parameters_from_body(estimate)
    return {
        "mass_rel": abs(estimate.mass - truth.mass) / truth.mass,
        "com_mm": 1e3 * float(np.linalg.norm(estimate.com - truth.com)),
        "principal_inertia_rel": rel.tolist(),
        "principal_inertia_rel_max": float(np.max(rel)),
        "parameters_rel": float(np.linalg.norm(t1 - t0) / np.linalg.norm(t0)),
    }


__all__ = ["MAX_CONDITION_NUMBER", "IdentificationResult", "identify", "identify_payload", "payload_errors"]
