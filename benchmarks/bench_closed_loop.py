"""Closed loop: simulated seconds per wall-clock second for the paper's studies 1 and 2 (1 kHz control).

Run: ``python benchmarks/bench_closed_loop.py [--duration 2] [--out DIR]``.
Target (issue): at least 10 x faster than real time.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _common import RESULTS, write_report

from hexapod_pin.studies import StudyConfig, run_study

TARGET_REAL_TIME_FACTOR = 10.0


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    rows = {}
    for study in ("isolation", "tracking"):
        config = StudyConfig(
            study=study, duration=args.duration, clamp_until=0.0, settle=0.0, model="reduced", delay_samples=1
        )
        t = time.perf_counter()
        run_study(config)
        wall = time.perf_counter() - t
        rows[study] = {
            "simulated_s": args.duration,
            "wall_s": wall,
            "real_time_factor": args.duration / wall,
            "plant_dt": config.dt,
            "rate": config.rate,
        }
    worst = min(r["real_time_factor"] for r in rows.values())
    verdict = "met" if worst >= TARGET_REAL_TIME_FACTOR else "missed"
    lines = [
        "| study | simulated [s] | wall [s] | simulated s per wall s |",
        "| --- | ---: | ---: | ---: |",
        *(
            f"| {k} | {r['simulated_s']:.1f} | {r['wall_s']:.1f} | {r['real_time_factor']:.2f} |"
            for k, r in rows.items()
        ),
        "",
        f"Target >= {TARGET_REAL_TIME_FACTOR:.0f} x real time: {verdict} ({worst:.2f} x, "
        f"{TARGET_REAL_TIME_FACTOR / worst:.0f} x short). Per 1 ms of simulated time: 4 RK4 steps of 4 tree-level "
        "constrained dynamics (about 70 us each), one controller step and the per-sample checks.",
    ]
    result = {"rows": rows, "target": TARGET_REAL_TIME_FACTOR, "verdict": verdict}
    write_report(args.out, "closed_loop", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
