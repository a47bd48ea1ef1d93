"""Which IMU buys how much: isolation and path error on rung 4e against the gyro and accelerometer noise densities.

Two parts, written to ``--out`` (``sweep.json``, ``sweep.png``):

- the floor from the estimator's own covariance on a grid of density factors (a decade either side of rung 4's
  0.004 deg/s/sqrt(Hz) and 25 ug/sqrt(Hz)): study 1's ``20 log10(clamped RMS / sigma_tilt)`` (the isolation if
  the tilt error were the only one) and study 2's ``sqrt(sigma_x^2 + sigma_y^2)`` (the platform's position in
  {I}); a few seconds per point;
- study 1 measured on rung 4e with the estimator tuned to those sensors, at the factors of ``--measure`` (one
  density changed, the other at rung 4's; a 15 s study each, minutes on a busy machine).

    python scripts/estimation_sensor_sweep.py --out out/estimation_sweep --measure 0.1 0.316
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from hexapod_pin.atomic_io import atomic_write, json_text, save_figure
from hexapod_pin.control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG
from hexapod_pin.design.hexapod import HexapodDesign
from hexapod_pin.design.reference import BASE_PLATE_RADIUS
from hexapod_pin.estimation import EstimatorSensors, StateEstimator
from hexapod_pin.studies.ladder import RUNGS, STUDY_DEFAULTS
from hexapod_pin.studies.paper import StudyConfig, base_motion, run_study

RUNG = "4e IMU + estimator"
GRID = [0.1, 0.215, 0.464, 1.0, 2.15, 4.64, 10.0]


def study_config(duration: float) -> StudyConfig:
    d = dict(STUDY_DEFAULTS["isolation"], study="isolation", **RUNGS[RUNG])
    d["duration"], d["clamp_until"] = duration, min(5.0, duration / 3)
    return StudyConfig(**d)


def clamped_rms(config: StudyConfig) -> float:
    """The clamped platform's alpha and beta RMS (the smaller): it rides rigidly on the base, so its rotation is
    the base's over the clamped samples."""
    t = np.arange(round(config.clamp_until * config.rate)) / config.rate
    pose = base_motion(config, BASE_PLATE_RADIUS).sample(t).pose
    return float(np.min(np.sqrt(np.mean(pose[:, 3:5] ** 2, axis=0))))


def floors(design: HexapodDesign, rate: float, clamped: float) -> list[dict]:
    rows = []
    for fg in GRID:
        for fa in GRID:
            est = StateEstimator(design, rate, gyro_density=GYRO_DENSITY_DEG * fg, accel_density=ACCEL_DENSITY_G * fa)
            s = est.error_std()
            tilt = float(np.max(s["pose"][3:5]))
            rows.append({"gyro_factor": fg, "accel_factor": fa, "sigma_tilt_rad": tilt,
                         "isolation_floor_dB": 20 * math.log10(clamped / tilt),
                         "path_rms_floor_mm": 1e3 * float(np.hypot(s["pose"][0], s["pose"][1]))})  # fmt: skip
    return rows


def measured(design: HexapodDesign, config: StudyConfig, factors: list[float]) -> list[dict]:
    rows = []
    for which in ("gyro", "accel"):
        for f in factors:
            kw = {"gyro_density": GYRO_DENSITY_DEG, "accel_density": ACCEL_DENSITY_G}
            kw[f"{which}_density"] *= f
            sensors = EstimatorSensors(design, config.rate, seed=config.seed + 1000, ahead=config.delay_samples,
                                       **kw)  # fmt: skip
            _, metrics = run_study(config, design, sensors=sensors)
            iso = metrics.get("isolation_dB", {})
            row = {"sensor": which, "factor": f, **kw, "alpha_dB": iso.get("alpha"), "beta_dB": iso.get("beta")}
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def plot(floor_rows: list[dict], runs: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.6))
    a1, a2 = fig.subplots(1, 2)
    g = np.array(GRID)
    iso = np.array([[r["isolation_floor_dB"] for r in floor_rows if r["gyro_factor"] == fg] for fg in GRID])
    cs = a1.contourf(g, g, iso.T, levels=np.arange(40, 86, 3), cmap="viridis")
    fig.colorbar(cs, ax=a1, label="study 1 floor [dB]")
    lines = a1.contour(g, g, iso.T, levels=[42, 59, 70], colors="w", linewidths=1.2)
    a1.clabel(lines, fmt="%d dB")
    a1.plot([1], [1], "r*", ms=12, label="rung 4's MEMS IMU")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("gyro density / 0.004 deg/s/sqrt(Hz)")
    a1.set_ylabel("accelerometer density / 25 ug/sqrt(Hz)")
    a1.set_title("Isolation floor (estimator covariance, tilt only)")
    a1.legend(loc="lower left", fontsize=8)
    for which, label, color, key in (("gyro", "gyro", "C0", "gyro_factor"), ("accel", "accelerometer", "C1",
                                                                              "accel_factor")):  # fmt: skip
        other = "accel_factor" if key == "gyro_factor" else "gyro_factor"
        r = [x for x in floor_rows if x[other] == 1.0]
        a2.semilogx([x[key] for x in r], [x["isolation_floor_dB"] for x in r], "--", color=color,
                    label=f"{label} density: covariance floor")  # fmt: skip
        m = sorted((x for x in runs if x["sensor"] == which), key=lambda x: x["factor"])
        if m:
            a2.semilogx([x["factor"] for x in m], [0.5 * (x["alpha_dB"] + x["beta_dB"]) for x in m], "o-",
                        color=color, label=f"{label} density: study 1 measured (alpha, beta mean)")  # fmt: skip
    for level in (42, 59, 70):
        a2.axhline(level, color="0.6", lw=0.8, ls=":")
    a2.set_xlabel("density / rung 4's (the other at rung 4's)")
    a2.set_ylabel("isolation [dB]")
    a2.set_title("Study 1 on rung 4e")
    a2.grid(alpha=0.3, which="both")
    a2.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out/estimation_sweep"))
    ap.add_argument("--duration", type=float, default=15.0, help="study 1's duration [s]")
    ap.add_argument("--measure", type=float, nargs="*", default=[0.1, 0.316], help="density factors to run")
    args = ap.parse_args()
    design = HexapodDesign.default()
    config = study_config(args.duration)
    clamped = clamped_rms(config)
    floor_rows = floors(design, config.rate, clamped)
    runs = measured(design, config, args.measure)
    args.out.mkdir(parents=True, exist_ok=True)
    summary = {"config": dataclasses.asdict(config), "clamped_rms_rad": clamped, "floors": floor_rows, "runs": runs}
    atomic_write(args.out / "sweep.json", json_text(summary))
    plot(floor_rows, runs, args.out / "sweep.png")
    print(f"wrote {args.out / 'sweep.json'}, {args.out / 'sweep.png'}")


if __name__ == "__main__":
    main()
