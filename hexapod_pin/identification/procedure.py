"""The whole identification procedure: excitation, run (simulated or measured), estimation, and its outputs.

:func:`run_identification` optimises the excitation, simulates the run on the true design (or takes a measured
record) and identifies the payload; :func:`write_identification` writes the folder (through
:class:`~hexapod_pin.output_folder.OutputFolder`): ``identification.json`` (the identified payload, its errors against
the truth when simulated, the excitation and the settings), ``design.toml`` (the design with the identified
payload, ready for ``--design``) and ``record.npz`` (the run's measurements, :meth:`IdentificationRecord.load`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

from .._checks import as_count, as_non_negative, as_positive, require_design
from ..atomic_io import atomic_write, json_text
from ..design.files import design_to_toml
from ..design.hexapod import HexapodDesign
from ..errors import InputError, InputTypeError
from ..output_folder import OutputFolder
from .estimation import IdentificationResult, identify, payload_errors
from .excitation import ExcitationResult, optimise_excitation
from .record import DEFAULT_ENCODER_COUNTS, DEFAULT_TORQUE_NOISE, IdentificationRecord, simulate_identification_run


@dataclass(frozen=True)
class IdentificationRun:
    """One run of the procedure.

    Attributes:
        design: the design with the identified payload; result: the estimation's :class:`IdentificationResult`;
        record: the measurements; excitation: the optimised excitation (``None`` for a measured record);
        errors: against the design's payload when the run was simulated (:func:`payload_errors`), else ``None``;
        settings: the arguments; wall_time_s: the procedure's wall time [s].
    """

    design: HexapodDesign
    result: IdentificationResult
    record: IdentificationRecord
    excitation: ExcitationResult | None
    errors: dict | None
    settings: dict
    wall_time_s: float


def run_identification(
    design: HexapodDesign,
    *,
    record: IdentificationRecord | None = None,
    duration: float = 20.0,
    rate: float = 1000.0,
    torque_noise: float = DEFAULT_TORQUE_NOISE,
    encoder_counts: int = DEFAULT_ENCODER_COUNTS,
    seed: int = 0,
    base_frequency: float = 0.5,
    harmonics: int = 5,
    maxiter: int = 40,
) -> IdentificationRun:
    """Identify ``design``'s payload.

    Without ``record`` the run is simulated on ``design`` (its payload is the truth, and the nominal payload of the
    excitation's torque limits): the excitation of :func:`optimise_excitation` (``base_frequency``, ``harmonics``,
    ``maxiter``, ``seed``), then :func:`simulate_identification_run` (``duration``, ``rate``, ``torque_noise``,
    ``encoder_counts``, ``seed``). With ``record`` (measured on a rig) only the estimation runs.
    """
    require_design(design)
    if record is not None and not isinstance(record, IdentificationRecord):
        raise InputTypeError(f"record: expected an IdentificationRecord or None, got {type(record).__name__}")
    t0 = time.perf_counter()
    settings = {"measured_record": record is not None}
    excitation = None
    if record is None:
        if design.payload is None:
            raise InputError("design: a simulated run needs the true payload in the design (it has none)")
        # The run's arguments checked before the excitation's optimisation (which takes a while).
        duration, rate = as_positive(duration, "duration"), as_positive(rate, "rate")
        torque_noise = as_non_negative(torque_noise, "torque_noise")
        encoder_counts = as_count(encoder_counts, "encoder_counts", 0, 2**40)
        excitation = optimise_excitation(
            design, base_frequency=base_frequency, harmonics=harmonics, seed=seed, maxiter=maxiter
        )
        record = simulate_identification_run(
            design,
            excitation.motion,
            duration=duration,
            rate=rate,
            torque_noise=torque_noise,
            encoder_counts=encoder_counts,
            seed=seed,
        )
        settings.update(
            duration=duration,
            rate=rate,
            torque_noise=torque_noise,
            encoder_counts=encoder_counts,
            seed=seed,
            base_frequency=base_frequency,
            harmonics=harmonics,
            maxiter=maxiter,
        )
    result = identify(design, record)
    errors = payload_errors(design.payload, result.body) if excitation is not None else None
    identified = dataclasses.replace(design, payload=result.body)
    return IdentificationRun(identified, result, record, excitation, errors, settings, time.perf_counter() - t0)


def summary(run: IdentificationRun) -> dict:
    """The run's figures as plain JSON values."""
    r, body = run.result, run.result.body
    out = {
        "identified_payload": {
            "mass_kg": body.mass,
            "com_m": body.com,
            "inertia_kg_m2": body.inertia,
            "theta": r.theta,
        },
        "theta_unconstrained": r.theta_unconstrained,
        "constraint_active": r.constraint_active,
        "residual_rms_Nm": r.residual_rms,
        "condition_number": r.condition_number,
        "samples": r.samples,
        "errors": run.errors,
        "settings": run.settings,
        "wall_time_s": run.wall_time_s,
    }
    if run.excitation is not None:
        ex = run.excitation
        out["excitation"] = {
            "base_frequency_hz": ex.motion.base_frequency,
            "center": ex.motion.center,
            "sin": ex.motion.sin,
            "cos": ex.motion.cos,
            "condition_number": ex.condition_number,
            "initial_condition_number": ex.initial_condition_number,
            "limits": ex.limits,
            "iterations": ex.iterations,
            "message": ex.message,
        }
    return out


def write_identification(run: IdentificationRun, out: str | Path) -> list[Path]:
    """Write the run's folder ``out`` as a whole (see the module docstring); return its files (manifest last)."""
    if not isinstance(run, IdentificationRun):
        raise InputTypeError(f"run: expected an IdentificationRun, got {type(run).__name__}")
    with OutputFolder(out, "identification", config=run.settings, status="complete") as stage:
        atomic_write(stage.path / "identification.json", json_text(summary(run)))
        atomic_write(stage.path / "design.toml", design_to_toml(run.design))
        run.record.save(stage.path / "record.npz")
    return stage.files


__all__ = ["IdentificationRun", "run_identification", "summary", "write_identification"]
