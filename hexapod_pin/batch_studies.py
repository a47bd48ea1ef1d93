"""Study runs in lockstep batches: :func:`hexapod_pin.studies.run_study` for many cases of one design at once.

The cases of a batch share the design, the plant and the controller's internal model, and every setting of the
run except the excitation (the base noise's seed, amplitude and band, or a sinusoid of its own), the sensors'
seed and the PD bandwidth: :func:`batch_key` says which configurations may share a batch.
:func:`run_study_batch` steps them together (:func:`hexapod_pin.batch_simulation.simulate_batch`) and reruns
alone, with :func:`~hexapod_pin.studies.run_study`, every case that dropped out of the batch (a run that stops
on a limit, for example): each returned ``(result, metrics)`` equals ``run_study``'s for that case, bit for bit,
but for the wall-clock entries (``wall_time_s``, ``real_time_factor``: the batch's wall time shared equally among
its cases).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence

import numpy as np

from .batch_simulation import DropOut, simulate_batch
from .control import InternalModel, StabilizationTracking, pd_gains
from .design import HexapodDesign
from .errors import InputError
from .simulation import Plant, SimulationResult
from .studies import StudyConfig, base_motion, run_study, study_internal_model, study_metrics, study_sensors
from .trajectories import Circle, FixedPose, Motion


def batch_key(config: StudyConfig) -> StudyConfig:
    """The settings a batch shares: ``config`` with the excitation's and the sensors' seed, amplitude and band
    and the PD bandwidth set to their defaults (two configurations with equal keys may run in one batch)."""
    return dataclasses.replace(config, seed=1, border_displacement=0.042, f_max=5.0, bandwidth=20.0)


def run_study_batch(
    configs: Sequence[StudyConfig],
    design: HexapodDesign | None = None,
    bases: Sequence[Motion | None] | None = None,
    *,
    plant: Plant | None = None,
    internal: InternalModel | None = None,
    errors: str = "raise",
) -> list[tuple[SimulationResult, dict] | Exception]:
    """:func:`~hexapod_pin.studies.run_study` of each configuration (with ``bases[i]`` replacing the studies' base
    noise when given), in one lockstep batch; ``plant`` and ``internal`` as ``run_study``'s, shared by the batch.
    With ``errors="return"`` a case whose rerun alone raises gets its exception in its place (the others are
    kept); with ``"raise"`` it is raised.

    Raises:
        InputError: if the configurations do not share a :func:`batch_key`, or the sequences' lengths differ.
    """
    from .reference_design import BASE_PLATE_RADIUS

    configs = list(configs)
    if errors not in ("raise", "return"):
        raise InputError(f"errors: expected 'raise' or 'return', got {errors!r:.40}")
    if not configs or any(not isinstance(c, StudyConfig) for c in configs):
        raise InputError("configs: expected a non-empty sequence of StudyConfig")
    key = batch_key(configs[0])
    if any(batch_key(c) != key for c in configs):
        raise InputError("configs: the cases of a batch differ only in their excitation and seeds (batch_key)")
    bases = [None] * len(configs) if bases is None else list(bases)
    if len(bases) != len(configs):
        raise InputError(f"bases: expected {len(configs)} entries (one per case), got {len(bases)}")
    c0 = configs[0]
    design = design if design is not None else HexapodDesign.default()
    internal = internal if internal is not None else study_internal_model(design, c0)
    plant = plant if plant is not None else Plant(design, dt=c0.dt, saturation=True if c0.saturation else None)
    z_hat = float(design.home_pose[2])
    if c0.study == "isolation":
        reference: Motion = FixedPose(np.array([0.0, 0.0, z_hat, 0.0, 0.0, 0.0]))
        clamp = c0.clamp_until
    else:
        reference = Circle(c0.circle_radius, 2 * math.pi / c0.circle_period, z_hat, ramp_time=c0.circle_ramp)
        clamp = 0.0
    controllers = [StabilizationTracking(internal, pd_gains(c.bandwidth), rate=c.rate) for c in configs]
    sensors = [study_sensors(design, c, k) for c, k in zip(configs, controllers, strict=True)]
    bases = [b if b is not None else base_motion(c, BASE_PLATE_RADIUS) for c, b in zip(configs, bases, strict=True)]
    t0 = time.perf_counter()
    results = simulate_batch(plant, controllers, duration=c0.duration, references=[reference] * len(configs),
                             bases=bases, sensors=sensors, clamp_until=clamp, delay_samples=c0.delay_samples,
                             reference_lead=c0.delay_samples / c0.rate if c0.predict else 0.0)  # fmt: skip
    wall = (time.perf_counter() - t0) / len(configs)
    out = []
    for config, base, result in zip(configs, bases, results, strict=True):
        if isinstance(result, DropOut):  # alone, from the start: the single run's result, error or event
            try:
                out.append(run_study(config, design, base=base, plant=plant, internal=internal))
            except Exception as e:
                if errors == "raise":
                    raise
                out.append(e)
            continue
        metrics = study_metrics(result, config)
        metrics["config"] = dataclasses.asdict(config)
        metrics["simulated_time_s"] = float(result.t[-1])
        metrics["wall_time_s"] = wall
        metrics["real_time_factor"] = float(result.t[-1]) / wall if wall > 0 else math.inf
        result.info["config"] = dataclasses.asdict(config)
        out.append((result, metrics))
    return out


__all__ = ["batch_key", "run_study_batch"]
