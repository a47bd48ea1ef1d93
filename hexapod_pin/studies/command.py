"""``python -m hexapod_pin.studies`` and ``hexapod-pin simulate``: one study, the ladder or the rate sweep.

The command sits above both :mod:`hexapod_pin.studies.paper` (one study's set-up and metrics) and
:mod:`hexapod_pin.studies.ladder` (every rung side by side), so that neither imports the other's layer.

Exit status: 0 when the run completed, 1 when it stopped early on a limit (its outputs are written; the metrics'
``stopped`` says when, which leg and why), 2 for an error (one line on stderr), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path

from tqdm import tqdm

from .._entry import EXIT_CHECK_FAILED, ArgumentParser, run_entry, say
from ..atomic_io import json_text
from ..design.files import load_design
from ..design.hexapod import HexapodDesign
from ..output_folder import check_replaceable
from .ladder import run_ladder, run_rate_sweep
from .paper import SENSORS, StudyConfig, run_study, write_outputs


def _progress_bar(label: str) -> tuple[Callable[[float], None], tqdm]:
    """A tqdm bar in per cent of the simulated time, and the callback :func:`run_study` reports fractions to."""
    bar = tqdm(total=100, desc=label, unit="%", bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def report(fraction: float) -> None:
        done = int(100 * min(max(fraction, 0.0), 1.0))
        if done > bar.n:
            bar.update(done - bar.n)

    return report, bar


def _config_from_args(args: argparse.Namespace, study: str) -> StudyConfig:
    kw = {
        k: getattr(args, k)
        for k in (
            "duration",
            "seed",
            "rate",
            "bandwidth",
            "model",
            "payload_mass_error",
            "delay_samples",
            "sensors",
            "predict",
            "saturation",
            "plant_dt",
        )
        if getattr(args, k, None) is not None
    }
    if args.clamp_until is not None:
        kw["clamp_until"] = args.clamp_until
    elif "duration" in kw and kw["duration"] <= StudyConfig.clamp_until:
        kw["clamp_until"] = kw["duration"] / 3.0  # a short run keeps the clamped third for the reference RMS
    if "duration" in kw:
        controlled = kw["duration"] - (kw.get("clamp_until", StudyConfig.clamp_until) if study == "isolation" else 0)
        kw["settle"] = min(StudyConfig.settle, 0.25 * controlled)
    return StudyConfig(study=study, **kw)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.studies {isolation,tracking,ladder,rates} --out DIR [options]``; returns the exit
    status (0 done, 1 stopped early on a limit, 2 error, 130 interrupted)."""
    return run_entry(lambda: run_command(argv))


def build_parser() -> ArgumentParser:
    """The command's argument parser (the ladder's recorded commands are checked against it)."""
    ap = ArgumentParser(
        prog="python -m hexapod_pin.studies",
        description=__doc__.split("\n\n")[0],
        epilog="Exit status: 0 done, 1 the run stopped early on a limit (outputs written), 2 error, 130 Ctrl-C.",
    )
    ap.add_argument("study", choices=["isolation", "tracking", "ladder", "rates"])
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: out/<study>)")
    ap.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
    ap.add_argument("--duration", type=float, help="simulated time [s]")
    ap.add_argument("--clamp-until", dest="clamp_until", type=float, help="legs clamped until [s] (study 1)")
    ap.add_argument("--seed", type=int, help="noise seed")
    ap.add_argument("--rate", type=float, help="control rate [Hz]")
    ap.add_argument("--bandwidth", type=float, help="PD bandwidth [Hz]")
    ap.add_argument("--plant-dt", dest="plant_dt", type=float, help="plant step [s]")
    ap.add_argument("--model", choices=["full", "reduced"], help="controller model")
    ap.add_argument("--payload-mass-error", dest="payload_mass_error", type=float, help="e.g. 0.1 for +10 %%")
    ap.add_argument("--delay-samples", dest="delay_samples", type=int, help="computation delay [samples]")
    ap.add_argument("--sensors", choices=list(SENSORS))
    ap.add_argument("--predict", action="store_true", default=None, help="one-sample-ahead prediction")
    ap.add_argument("--saturation", action="store_true", default=None, help="clip at the motor's peak torque")
    ap.add_argument("--quiet", action="store_true")
    return ap


def run_command(argv: Sequence[str] | None) -> int:
    """The command itself, without :func:`main`'s handling of Ctrl-C and package errors (the ``hexapod-pin``
    subcommands call it inside their own)."""
    args = build_parser().parse_args(argv)
    design = load_design(args.design) if args.design else HexapodDesign.default()
    out = args.out or Path("out") / args.study
    check_replaceable(out)  # before the run: a folder of foreign files is refused now, not after minutes
    if args.study in ("ladder", "rates"):
        runner = run_ladder if args.study == "ladder" else run_rate_sweep
        summary = runner(design, out, duration=args.duration, seed=args.seed, verbose=not args.quiet)
        runs = summary["rungs"] if args.study == "ladder" else {"": summary}
        stopped = [
            f"{name} {study}".strip()
            for name, studies in runs.items()
            for study, m in studies.items()
            if isinstance(m, dict) and m.get("stopped")
        ]
        if stopped:
            say(f"{len(stopped)} run(s) stopped early on a limit: {', '.join(stopped)}")
            return EXIT_CHECK_FAILED
        return 0
    config = _config_from_args(args, args.study)
    if args.quiet:
        result, metrics = run_study(config, design)
    else:
        progress, bar = _progress_bar(args.study)
        try:
            result, metrics = run_study(config, design, progress)
        finally:
            bar.close()
    files = write_outputs(result, metrics, out, args.study)
    summary = {k: v for k, v in metrics.items() if k not in ("raw", "config")}
    print(json_text(summary), end="")
    print("wrote " + ", ".join(str(f) for f in files))
    stop = metrics.get("stopped")
    if stop:
        say(f"stopped early: {stop['message']} ({config.duration:g} s asked for)")
        return EXIT_CHECK_FAILED
    return 0
