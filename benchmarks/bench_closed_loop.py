"""Closed loop: simulated seconds per wall-clock second for the paper's studies 1 and 2 (1 kHz control).

Run: ``python benchmarks/bench_closed_loop.py [--duration 2] [--repeats 3] [--full] [--out DIR]``.
Target (issue): at least 10 x faster than real time.

Two measurements per study, with the studies' own settings (``hexapod_pin.studies.paper.StudyConfig``: eq. (7) with the
reduced internal model, one sample of delay, the plant's reduced formulation with RK4 at the control period):

- controlled: ``--duration`` seconds under control from the start (no clamped phase), the median of
  ``--repeats`` runs: the figure the target is about;
- full (``--full``): the paper's whole study as ``python -m hexapod_pin.studies`` runs it (study 1: 15 s, of
  which the first 5 s have the legs clamped and cost almost nothing; study 2: 15 s controlled), one run each.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from _common import RESULTS, profile_table, write_report

from hexapod_pin.studies.paper import StudyConfig, run_study

TARGET_REAL_TIME_FACTOR = 10.0


def _timed(config: StudyConfig) -> float:
    t = time.perf_counter()
    run_study(config)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="also time the paper's whole studies (15 s each)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    rows = {}
    for study in ("isolation", "tracking"):
        base = StudyConfig(study=study, delay_samples=1)
        config = StudyConfig(study=study, duration=args.duration, clamp_until=0.0, settle=0.0, delay_samples=1)
        _timed(StudyConfig(study=study, duration=0.05, clamp_until=0.0, settle=0.0))  # compile and warm up
        walls = [_timed(config) for _ in range(args.repeats)]
        wall = statistics.median(walls)
        rows[f"{study}, controlled"] = {
            "simulated_s": args.duration,
            "wall_s": wall,
            "wall_s_all": walls,
            "real_time_factor": args.duration / wall,
            "plant_dt": config.dt,
            "integrator": "rk4",
            "rate": config.rate,
            "model": config.model,
        }
        if args.full:
            wall = _timed(base)
            rows[f"{study}, whole study"] = {
                "simulated_s": base.duration,
                "wall_s": wall,
                "real_time_factor": base.duration / wall,
                "clamped_s": base.clamp_until if study == "isolation" else 0.0,
                "plant_dt": base.dt,
                "integrator": "rk4",
                "rate": base.rate,
                "model": base.model,
            }
    controlled = [r["real_time_factor"] for k, r in rows.items() if k.endswith("controlled")]
    worst = min(controlled)
    verdict = "met" if worst >= TARGET_REAL_TIME_FACTOR else "missed"
    lines = [
        "| study | simulated [s] | wall [s] | simulated s per wall s |",
        "| --- | ---: | ---: | ---: |",
        *(
            f"| {k} | {r['simulated_s']:.1f} | {r['wall_s']:.2f} | {r['real_time_factor']:.1f} |"
            for k, r in rows.items()
        ),
        "",
        f"Target >= {TARGET_REAL_TIME_FACTOR:.0f} x real time under control: {verdict} (slowest {worst:.1f} x; "
        f"medians of {args.repeats}). Per 1 ms: one RK4 step of the reduced plant (4 evaluations, each a compiled "
        "tree state, one crba, one rnea and a compiled 6 x 6 solve), one controller step (one rnea) and the "
        "per-sample checks and records.",
    ]
    cfg = StudyConfig(study="tracking", duration=args.duration, clamp_until=0.0, settle=0.0, delay_samples=1)
    samples = round(args.duration * cfg.rate)
    profile = profile_table(lambda: run_study(cfg), samples, "sample", top=14)
    lines += [
        "",
        f"Where the time goes: cProfile of study 2 under control ({args.duration:g} s; the plant's `step` holds its "
        "eight Pinocchio calls per RK4 step, the controller's `servo_moments` its `rnea`):",
        "",
        profile,
    ]
    result = {
        "rows": rows,
        "target": TARGET_REAL_TIME_FACTOR,
        "verdict": verdict,
        "repeats": args.repeats,
        "profile": profile,
    }
    write_report(args.out, "closed_loop", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
