"""Transmissibility from base motion to platform motion per DOF, controlled and clamped (0.1-20 Hz).

Method: a periodic multisine (equal-amplitude lines at every multiple of ``1 / period`` between ``f_min`` and
``f_max``, random phases) drives one base DOF at a time with a small amplitude (linear regime). After a settling
time the run covers one full period; the FFT of the platform's deviation and of the base motion at the excited
lines gives ``H_jj(f) = Y_j(f) / U_j(f)``, the transmissibility of DOF j. This is the sine-sweep measurement done
for all frequencies at once (no leakage: the record is exactly one period). The clamped system (legs locked) is
measured the same way, from its rigid-body motion.

``python -m hexapod_pin.studies.frequency_response --out out/transmissibility`` writes ``transmissibility.json`` and
``transmissibility.png``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .._entry import ArgumentParser, run_entry
from ..atomic_io import atomic_write, json_text, save_figure
from ..design.hexapod import HexapodDesign
from ..output_folder import OutputFolder, check_replaceable
from .paper import StudyConfig, run_study

DOF_NAMES = ("x", "y", "z", "alpha", "beta", "gamma")
#: Excitation amplitudes (peak) per DOF: [m, m, m, rad, rad, rad], small enough for a linear response.
AMPLITUDES = (1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3)


def _excitation_config(
    base: StudyConfig, dof: int, period: float, settle: float, f_min: float, f_max: float, clamped: bool
) -> dict:
    return dataclasses.asdict(
        dataclasses.replace(
            base,
            study="isolation",
            duration=settle + period,
            clamp_until=settle + period + 1.0 if clamped else 0.0,
            settle=0.0,
            f_max=f_max,
        )
    ) | {"_dof": dof, "_period": period, "_f_min": f_min, "_settle": settle}


def _run(job: dict) -> tuple[int, bool, np.ndarray, np.ndarray]:
    from ..simulation.base_noise import BandLimitedNoise

    job = dict(job)
    dof, period, f_min = job.pop("_dof"), job.pop("_period"), job.pop("_f_min")
    job.pop("_settle")
    clamped = job["clamp_until"] > job["duration"]
    config = StudyConfig(**job)
    noise = BandLimitedNoise(
        [dof], AMPLITUDES[dof], duration=period, seed=config.seed + dof, f_max=config.f_max, f_min=f_min
    )
    result, _ = run_study(config, base=noise)
    rate = config.rate
    n = round(period * rate)
    y = result.deviation()[-n - 1 : -1, dof]
    u = result.base_pose[-n - 1 : -1, dof]
    Y, U = np.fft.rfft(y), np.fft.rfft(u)
    k = np.rint(noise.frequencies * period).astype(int)
    return dof, clamped, noise.frequencies, Y[k] / U[k]


def transmissibility(
    design: HexapodDesign | None = None,
    *,
    config: StudyConfig | None = None,
    period: float = 10.0,
    settle: float = 1.0,
    f_min: float = 0.1,
    f_max: float = 20.0,
    dofs: Sequence[int] = range(6),
    jobs: int = 2,
) -> dict:
    """Transmissibility per DOF, controlled and clamped.

    Args:
        config: the controller settings (default: the realistic rung, reduced model with a one-sample delay).
        period: the multisine period = the analysed record [s] (frequency resolution ``1 / period``).
        settle: simulated time before the analysed record [s].
    Returns:
        ``{"frequencies": (K,), "controlled": {dof: complex (K,)}, "clamped": {...}}``.
    """
    if design is not None and design != HexapodDesign.default():
        raise NotImplementedError("the frequency response runs on the reference design")
    base = config if config is not None else StudyConfig(model="reduced", delay_samples=1)
    work = [
        _excitation_config(base, dof, period, settle, f_min, f_max, clamped)
        for dof in dofs
        for clamped in (False, True)
    ]
    out: dict = {"controlled": {}, "clamped": {}, "config": dataclasses.asdict(base), "period": period}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for dof, clamped, f, H in pool.map(_run, work):
            out["frequencies"] = f
            out["clamped" if clamped else "controlled"][DOF_NAMES[dof]] = H
    return out


def plot(result: dict, path: Path) -> Path:
    from matplotlib.figure import Figure  # no pyplot: no backend switch, safe inside notebooks

    f = result["frequencies"]
    fig = Figure(figsize=(12, 6.5))
    axes = fig.subplots(2, 3, sharex=True)
    for ax, name in zip(axes.ravel(), DOF_NAMES, strict=True):
        for key, style in (("clamped", "k--"), ("controlled", "-")):
            if name in result[key]:
                ax.semilogx(f, 20 * np.log10(np.abs(result[key][name])), style, lw=0.9, label=key)
        ax.set_title(name)
        ax.grid(alpha=0.3, which="both")
        ax.set_ylabel("|T| [dB]")
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    for ax in axes.ravel():  # the legend on the first panel that has curves (only measured DOFs have them)
        if ax.lines:
            ax.legend()
            break
    fig.suptitle("Transmissibility base -> platform per DOF (controlled: reduced model, one-sample delay, 1 kHz)")
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.studies.frequency_response [--out DIR] [options]``; returns the exit status."""
    return run_entry(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = ArgumentParser(prog="python -m hexapod_pin.studies.frequency_response", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/transmissibility"))
    ap.add_argument("--period", type=float, default=10.0)
    ap.add_argument("--f-min", type=float, default=0.1)
    ap.add_argument("--f-max", type=float, default=20.0)
    ap.add_argument("--model", choices=["full", "reduced"], default="reduced")
    ap.add_argument("--delay-samples", type=int, default=1)
    args = ap.parse_args(argv)
    check_replaceable(args.out)
    res = transmissibility(
        config=StudyConfig(model=args.model, delay_samples=args.delay_samples),
        period=args.period,
        f_min=args.f_min,
        f_max=args.f_max,
    )
    serial = {
        "frequencies": res["frequencies"].tolist(),
        "config": res["config"],
        "period": res["period"],
        **{
            key: {
                k: {"magnitude_dB": (20 * np.log10(np.abs(v))).tolist(), "phase_deg": np.degrees(np.angle(v)).tolist()}
                for k, v in res[key].items()
            }
            for key in ("controlled", "clamped")
        },
    }
    with OutputFolder(args.out, "transmissibility", config=serial["config"]) as stage:
        atomic_write(stage.path / "transmissibility.json", json_text(serial))
        plot(res, stage.path / "transmissibility.png")
    for name in DOF_NAMES:
        c = 20 * np.log10(np.abs(res["controlled"][name]))
        print(f"{name:6s} controlled: {c.min():7.1f} .. {c.max():7.1f} dB")
    print("wrote " + ", ".join(str(f) for f in stage.files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
