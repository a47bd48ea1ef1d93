"""The ladder of imperfections, the numerical floor and the control-rate sweep for the two studies.

Each rung adds one effect to the one before (paper conditions otherwise: 0-5 Hz base noise about alpha and beta,
42 mm at the border, PD bandwidth 20 Hz, 1 kHz control):

1. ``ideal``: full (exact) controller model, perfect sensing, zero-order hold only;
2. ``reduced``: the paper's reduced real-time model (armature spindles, legs' velocity terms dropped);
3. ``+ delay``: a one-sample computation delay;
4. ``+ IMU noise``: MEMS gyro and accelerometer noise with the filtering the controller needs;
5. ``+ saturation``: servo moments clipped at the motor's peak torque.

Beyond the paper: ``+ prediction`` predicts the state one sample ahead to compensate the delay (rungs 3 and 4
with it); ``4e`` replaces rung 4's filtered signals by the state estimator of :mod:`hexapod_pin.estimation` on
the same IMUs plus the leg encoders (its model predicts the sample ahead). Variations: the paper's comparison
cases (perfect model, +10 % payload mass, measurement noise).

``python -m hexapod_pin.studies ladder --out out/ladder`` writes ``ladder.json``, ``ladder.md`` (the table) and
every run's folder; ``python -m hexapod_pin.studies rates --out out/rates`` the rate sweep with its plot. The
folder is written as a whole, with its manifest (see :class:`~hexapod_pin.output_folder.OutputFolder`): it appears
when every run is done, and an interrupted ladder leaves the previous one as it was.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ..atomic_io import atomic_write, json_text, save_figure
from ..design.hexapod import HexapodDesign
from ..output_folder import OutputFolder
from .paper import PAPER, StudyConfig, run_study, write_outputs

RUNGS: dict[str, dict] = {
    "1 ideal": {"model": "full"},
    "2 reduced model": {"model": "reduced"},
    "3 + one-sample delay": {"model": "reduced", "delay_samples": 1},
    "4 + IMU noise": {"model": "reduced", "delay_samples": 1, "sensors": "imu"},
    "5 + saturation": {"model": "reduced", "delay_samples": 1, "sensors": "imu", "saturation": True},
    "3p delay + prediction": {"model": "reduced", "delay_samples": 1, "predict": True},
    "4p IMU noise + prediction": {"model": "reduced", "delay_samples": 1, "sensors": "imu", "predict": True},
    "4e IMU + estimator": {"model": "reduced", "delay_samples": 1, "sensors": "estimator", "predict": True},
    "v +10 % payload mass (rung 3)": {"model": "reduced", "delay_samples": 1, "payload_mass_error": 0.1},
}

STUDY_DEFAULTS = {
    "isolation": {"duration": 15.0, "clamp_until": 5.0},
    "tracking": {"duration": 10.0, "clamp_until": 0.0},
}


def _run_one(args: tuple) -> tuple[str, str, dict]:
    name, study, config_dict, design, out = args
    config = StudyConfig(**config_dict)
    result, metrics = run_study(config, design)
    write_outputs(result, metrics, out, f"{study}: {name}")
    return name, study, metrics


def _configs(rungs: dict[str, dict], duration: float | None, seed: int | None) -> list[tuple[str, str, dict]]:
    jobs = []
    for name, settings in rungs.items():
        for study, defaults in STUDY_DEFAULTS.items():
            d = dict(defaults, study=study, **settings)
            if duration is not None:
                d["duration"] = duration
                d["clamp_until"] = min(d["clamp_until"], duration / 3) if d["clamp_until"] else 0.0
            if seed is not None:
                d["seed"] = seed
            jobs.append((name, study, dataclasses.asdict(StudyConfig(**d))))
    return jobs


def _command(study: str, c: dict) -> str:
    parts = [f"python -m hexapod_pin.studies {study}", f"--model {c['model']}"]
    defaults = dataclasses.asdict(StudyConfig(study=study))
    for key, flag in (
        ("delay_samples", "--delay-samples"),
        ("sensors", "--sensors"),
        ("payload_mass_error", "--payload-mass-error"),
        ("rate", "--rate"),
        ("duration", "--duration"),
        ("seed", "--seed"),
    ):
        if c[key] != defaults[key]:  # the command's own defaults: study 2's 10 s is --duration 10.0
            parts.append(f"{flag} {c[key]}")
    for key, flag in (("predict", "--predict"), ("saturation", "--saturation")):
        if c[key]:
            parts.append(flag)
    return " ".join(parts)


def run_ladder(
    design: HexapodDesign,
    out: Path,
    *,
    duration: float | None = None,
    seed: int | None = None,
    verbose: bool = True,
    jobs: int = 2,
    rungs: dict[str, dict] | None = None,
) -> dict:
    """Run every rung of both studies (in ``jobs`` processes), the numerical floor check, and write the tables."""
    rungs = rungs if rungs is not None else RUNGS
    configs = _configs(rungs, duration, seed)
    results: dict[str, dict[str, dict]] = {}
    settings = {"duration": duration, "seed": seed, "rungs": rungs}
    with OutputFolder(out, "ladder", config=settings) as stage:
        work = [(n, s, c, design, stage.path / _slug(n) / s) for n, s, c in configs]
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for name, study, metrics in pool.map(_run_one, work):
                results.setdefault(name, {})[study] = metrics
                if verbose:
                    print(f"{name:32s} {study:9s} {_brief(study, metrics)}", flush=True)
        floor = numerical_floor(design, duration=duration, seed=seed)
        summary = {"rungs": results, "numerical_floor": floor, "paper": PAPER}
        summary["commands"] = {n: {s: _command(s, c) for nn, s, c in configs if nn == n} for n in rungs}
        atomic_write(stage.path / "ladder.json", json_text(summary))
        atomic_write(stage.path / "ladder.md", ladder_table(summary))
    if verbose:
        print(ladder_table(summary))
    return summary


def _slug(name: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in name).strip("_").lower()


def _brief(study: str, m: dict) -> str:
    if m.get("events"):
        return f"stopped: {m['events'][0]}"
    if study == "isolation":
        iso = m.get("isolation_dB", {})
        return f"alpha {iso.get('alpha', float('nan')):.1f} dB, beta {iso.get('beta', float('nan')):.1f} dB"
    return (
        f"path max {m.get('path_xy_max_mm', float('nan')):.3f} mm, rms {m.get('path_xy_rms_mm', float('nan')):.3f} mm"
    )


def ladder_table(summary: dict) -> str:
    """The ladder as a markdown table, the paper's figures in the first row."""
    p = summary["paper"]
    rows = [
        "| rung | alpha [dB] | beta [dB] | gamma induced [deg rms] | xy max [mm] | xy rms [mm] | z max [mm] "
        "| rot. max [deg] | rot. rms [deg] | servo peak [N m] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        f"| paper (Gewald 2006) | {p['isolation_dB_alpha_beta'][0]:.0f} to {p['isolation_dB_alpha_beta'][1]:.0f} "
        f"| 42 to 59 | small | {p['path_xy_max_mm']} | < {p['path_xy_rms_mm']} | {p['vertical_max_mm']} "
        f"| {p['rotation_max_deg']} | < {p['rotation_rms_deg']} | - |",
    ]
    for name, studies in summary["rungs"].items():
        iso, trk = studies.get("isolation", {}), studies.get("tracking", {})
        a = iso.get("isolation_dB", {})
        cells = [
            name,
            _f(a.get("alpha"), 1),
            _f(a.get("beta"), 1),
            _f(iso.get("induced_rms", {}).get("gamma_deg"), 5, sci=True),
            _f(trk.get("path_xy_max_mm"), 3),
            _f(trk.get("path_xy_rms_mm"), 3),
            _f(trk.get("vertical_max_mm"), 4),
            _f(trk.get("rotation_max_deg"), 4),
            _f(trk.get("rotation_rms_deg"), 5),
            _f(max(iso.get("servo_moment_peak_Nm", 0.0), trk.get("servo_moment_peak_Nm", 0.0)), 2),
        ]
        if iso.get("events") or trk.get("events"):
            cells[0] += " (stopped: " + "; ".join(iso.get("events", []) + trk.get("events", [])) + ")"
        rows.append("| " + " | ".join(cells) + " |")
    fl = summary.get("numerical_floor")
    if fl:
        rows.append("")
        rows.append(
            f"Numerical floor (rung 1, plant step halved): integration error {fl['integration_error_rms']:.2e} "
            f"against the smallest reported platform motion {fl['smallest_motion_rms']:.2e} (RMS, SI): "
            f"{fl['margin_dB']:.1f} dB below."
        )
    return "\n".join(rows) + "\n"


def _f(x: float | None, digits: int, sci: bool = False) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits - 2}e}" if sci else f"{x:.{digits}f}"


def numerical_floor(design: HexapodDesign, *, duration: float | None = None, seed: int | None = None) -> dict:
    """Rung 1 of study 1 at the default plant step and at half of it: the integration error against the motion.

    The integration error is the RMS difference of the controlled platform pose between the two runs; the
    smallest reported motion is the smallest controlled RMS deviation over the DOFs (the same SI units).
    """
    base = dict(STUDY_DEFAULTS["isolation"], study="isolation", model="full")
    if duration is not None:
        base["duration"], base["clamp_until"] = duration, duration / 3
    if seed is not None:
        base["seed"] = seed
    c1 = StudyConfig(**base)
    c2 = dataclasses.replace(c1, plant_dt=c1.dt / 2)
    r1, _ = run_study(c1, design)
    r2, _ = run_study(c2, design)
    on = r1.controlled & (r1.t >= r1.t[np.argmax(r1.controlled)] + c1.settle)
    err = np.sqrt(np.mean((r1.pose[on] - r2.pose[on]) ** 2, axis=0))
    dev = np.sqrt(np.mean(r1.deviation()[on] ** 2, axis=0))
    rot, lin = slice(3, 6), slice(0, 3)
    # Compare like with like: angles with angles, lengths with lengths; report the worse of the two margins.
    margins = [20 * np.log10(np.min(dev[s]) / np.max(err[s])) for s in (lin, rot)]
    k = int(np.argmin(margins))
    s = (lin, rot)[k]
    return {
        "dt": c1.dt,
        "integration_error_rms": float(np.max(err[s])),
        "smallest_motion_rms": float(np.min(dev[s])),
        "margin_dB": float(margins[k]),
        "per_dof_error_rms": err.tolist(),
        "per_dof_motion_rms": dev.tolist(),
    }


def run_rate_sweep(
    design: HexapodDesign,
    out: Path,
    *,
    duration: float | None = None,
    seed: int | None = None,
    verbose: bool = True,
    rates: tuple[float, ...] = (500.0, 1000.0, 2000.0, 5000.0),
    jobs: int = 2,
) -> dict:
    """Study 1 at several control rates, on the ideal rung and on the realistic rung 3 (reduced + delay)."""
    rows = {}
    settings = {"ideal": {"model": "full"}, "reduced + delay": {"model": "reduced", "delay_samples": 1}}
    with OutputFolder(out, "rates", config={"duration": duration, "seed": seed, "rates": list(rates)}) as stage:
        table = _rate_sweep(design, stage.path, rows, settings, duration, seed, verbose, rates, jobs)
    if verbose:
        print("\n".join(table))
    return rows


def _rate_sweep(design, out, rows, settings, duration, seed, verbose, rates, jobs) -> list[str]:
    work = []
    for label, s in settings.items():
        for rate in rates:
            d = dict(STUDY_DEFAULTS["isolation"], study="isolation", rate=rate, **s)
            if duration is not None:
                d["duration"], d["clamp_until"] = duration, duration / 3
            if seed is not None:
                d["seed"] = seed
            work.append(
                (
                    f"{label} @ {rate:g} Hz",
                    "isolation",
                    dataclasses.asdict(StudyConfig(**d)),
                    design,
                    out / _slug(f"{label} {rate:g}"),
                )
            )
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for name, _, metrics in pool.map(_run_one, work):
            rows[name] = metrics
            if verbose:
                print(f"{name:28s} {_brief('isolation', metrics)}", flush=True)
    atomic_write(out / "rates.json", json_text(rows))
    table = [
        "| setting | rate [Hz] | alpha [dB] | beta [dB] | gamma induced [deg rms] |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for name, m in rows.items():
        label, rate = name.split(" @ ")
        iso = m.get("isolation_dB", {})
        table.append(
            f"| {label} | {rate.replace(' Hz', '')} | {_f(iso.get('alpha'), 1)} | {_f(iso.get('beta'), 1)} "
            f"| {_f(m.get('induced_rms', {}).get('gamma_deg'), 5, sci=True)} |"
        )
    atomic_write(out / "rates.md", "\n".join(table) + "\n")
    _plot_rates(rows, out / "rates.png")
    return table


def _plot_rates(rows: dict, path: Path) -> None:
    from matplotlib.figure import Figure  # no pyplot: no backend switch, safe inside notebooks

    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    groups: dict[str, list[tuple[float, float, float]]] = {}
    for name, m in rows.items():
        label, rate = name.split(" @ ")
        iso = m.get("isolation_dB", {})
        groups.setdefault(label, []).append(
            (float(rate.replace(" Hz", "")), iso.get("alpha", np.nan), iso.get("beta", np.nan))
        )
    for label, pts in groups.items():
        pts.sort()
        r = [p[0] for p in pts]
        ax.semilogx(r, [p[1] for p in pts], "o-", label=f"{label}: alpha")
        ax.semilogx(r, [p[2] for p in pts], "s--", label=f"{label}: beta")
    ax.axhspan(42, 59, color="0.85", label="paper: 42-59 dB")
    ax.set_xlabel("control rate [Hz]")
    ax.set_ylabel("isolation [dB]")
    ax.set_title("Study 1: isolation against the control rate")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
