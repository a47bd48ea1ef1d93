"""``python -m hexapod_pin.estimation``: the state estimator's steady-state errors for given sensors, and a study on
them.

::

    python -m hexapod_pin.estimation [--design FILE.toml] [--rate HZ] [--gyro-density DEG_S_RTHZ]
                                     [--accel-density G_RTHZ] [--encoder-resolution M] [--json]
                                     [--study isolation|tracking --duration S --out DIR]

Prints the filter's own 1-sigma errors (its steady-state covariance after an update) of every output the
controller gets: the platform's pose and twist, the base's pose, twist and acceleration, in {I}, SI units. With
``--study``, runs study 1 or 2 on rung 4e ("4e IMU + estimator": reduced model, one-sample delay) with the
estimator tuned to these sensors, and prints its figures (``--out`` writes the run's folder).

Exit status: 0 done (1 for a study stopped early on a limit), 2 error (one line), 130 Ctrl-C.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._entry import EXIT_CHECK_FAILED, ArgumentParser, run_entry
from ..atomic_io import json_text
from ..control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG
from ..design.files import load_design
from ..design.hexapod import HexapodDesign
from .filter import StateEstimator
from .rig import ENCODER_RESOLUTION

RUNG = "4e IMU + estimator"
UNITS = {
    "pose": ("m", "rad"),
    "twist": ("m/s", "rad/s"),
    "base_pose": ("m", "rad"),
    "base_twist": ("m/s", "rad/s"),
    "base_acceleration": ("m/s^2", "rad/s^2"),
}


def build_parser() -> ArgumentParser:
    """The command's argument parser."""
    ap = ArgumentParser(prog="python -m hexapod_pin.estimation", description=__doc__.split("\n\n")[0])
    ap.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    ap.add_argument("--gyro-density", type=float, default=GYRO_DENSITY_DEG, help="[deg/s/sqrt(Hz)] (rung 4's)")
    ap.add_argument("--accel-density", type=float, default=ACCEL_DENSITY_G, help="[g/sqrt(Hz)] (rung 4's)")
    ap.add_argument("--encoder-resolution", type=float, default=ENCODER_RESOLUTION, help="leg encoders [m]")
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--study", choices=["isolation", "tracking"], help="also run study 1 or 2 on rung 4e")
    ap.add_argument("--duration", type=float, help="the study's duration [s] (default: the ladder's)")
    ap.add_argument("--seed", type=int, default=1, help="the noise seed of the study (default 1)")
    ap.add_argument("--out", type=Path, help="write the study's folder here")
    return ap


def steady_state_errors(estimator: StateEstimator) -> dict[str, dict[str, list[float]]]:
    """The filter's 1-sigma errors per output, split into the linear and the angular part (see :data:`UNITS`)."""
    out = {}
    for name, s in estimator.error_std().items():
        lin, ang = UNITS[name]
        out[name] = {f"linear_{lin}": s[:3].tolist(), f"angular_{ang}": s[3:].tolist()}
    return out


def _main(argv: Sequence[str] | None) -> int:
    a = build_parser().parse_args(argv)
    design = load_design(a.design) if a.design else HexapodDesign.default()
    sensors = dict(gyro_density=a.gyro_density, accel_density=a.accel_density, encoder_resolution=a.encoder_resolution)
    estimator = StateEstimator(design, a.rate, **sensors)
    report: dict = {"sensors": sensors, "rate_Hz": a.rate, "error_std": steady_state_errors(estimator)}
    code = 0
    if a.study:
        from ..studies.ladder import RUNGS, STUDY_DEFAULTS
        from ..studies.paper import StudyConfig, run_study, write_outputs
        from .sensors import EstimatorSensors

        settings = dict(STUDY_DEFAULTS[a.study], study=a.study, seed=a.seed, rate=a.rate, **RUNGS[RUNG])
        if a.duration is not None:
            settings["duration"] = a.duration
            settings["clamp_until"] = min(settings["clamp_until"], a.duration / 3) if settings["clamp_until"] else 0.0
            controlled = a.duration - settings["clamp_until"]
            settings["settle"] = min(StudyConfig.settle, 0.25 * controlled)  # a short run keeps statistics
        config = StudyConfig(**settings)
        rig = EstimatorSensors(design, a.rate, a.seed + 1000, ahead=config.delay_samples, **sensors)
        result, metrics = run_study(config, design, sensors=rig)
        if a.out is not None:
            write_outputs(result, metrics, a.out, f"{a.study}: {RUNG}")
        keep = ("isolation_dB", "induced_rms", "path_xy_max_mm", "path_xy_rms_mm", "servo_moment_peak_Nm", "stopped")
        report["study"] = {"config": dataclasses.asdict(config), **{k: metrics[k] for k in keep if k in metrics}}
        code = 0 if metrics.get("completed", True) else EXIT_CHECK_FAILED
    if a.json:
        print(json_text(report), end="")
    else:
        print(f"steady-state 1-sigma errors at {a.rate:g} Hz (gyro {a.gyro_density:g} deg/s/rtHz, "
              f"accelerometer {a.accel_density:g} g/rtHz, encoders {a.encoder_resolution:g} m):")  # fmt: skip
        for name, parts in report["error_std"].items():
            text = "; ".join(
                f"{k.split('_', 1)[1]} {np.array2string(np.array(v), precision=3)}" for k, v in parts.items()
            )
            print(f"  {name}: {text}")
        if "study" in report:
            s = report["study"]
            print(f"{a.study} on rung {RUNG}:")
            for k in ("isolation_dB", "path_xy_max_mm", "path_xy_rms_mm", "servo_moment_peak_Nm", "stopped"):
                if k in s:
                    print(f"  {k}: {s[k]}")
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    return run_entry(lambda: _main(argv))


if __name__ == "__main__":
    sys.exit(main())
