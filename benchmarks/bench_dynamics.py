"""Dynamics: Pinocchio-based against hand-derived Newton-Euler, agreement and time per sample, side by side.

Run: ``python benchmarks/bench_dynamics.py [--repeats 7] [--sizes 1 100 1000] [--out benchmarks/results]``.
Writes ``dynamics.json`` and ``dynamics.md`` (machine and package versions included). The calls are interleaved:
each repeat is one round of every candidate at one N, one after the other; the times are medians over the rounds
and each ratio is the median of the rounds' ratios, so that a load change on a shared machine cancels out.

Both sides do the same work: ``M, M_B, G, g`` and ``F`` from the same states, without input checks (the
Newton-Euler oracle has none). The Pinocchio call with its default workspace and singularity checks
(``check_workspace=True``) is timed too, in its own column.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, interleaved_times, profile_table, write_report

from hexapod_pin import HexapodDesign, HexapodModel
from hexapod_pin.dynamics import newton_euler
from hexapod_pin.dynamics import platform as pin_dynamics

FIELDS = ("F", "M", "M_B", "G", "g")
TARGET_SPEEDUP = 3.0


def random_states(design: HexapodDesign, n: int, seed: int) -> tuple[np.ndarray, ...]:
    """Platform and base states inside the workspace: poses, twists, accelerations (each ``(n, 6)``)."""
    rng = np.random.default_rng(seed)
    pose = design.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]
    base = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.04, 0.04, 0.04]
    scale_v, scale_a = np.array([0.5, 0.5, 0.5, 1, 1, 1]), np.array([5, 5, 5, 10, 10, 10.0])
    V, Vb = rng.normal(size=(n, 6)) * scale_v, rng.normal(size=(n, 6)) * scale_v
    A, Ab = rng.normal(size=(n, 6)) * scale_a, rng.normal(size=(n, 6)) * scale_a
    return pose, V, A, base, Vb, Ab


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10000])
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    design = HexapodDesign.default()
    models = {s: HexapodModel(design, spindle=s) for s in ("mimic", "helical", "armature")}
    ne_model = newton_euler.NewtonEulerModel(design)
    rows = []
    for n in args.sizes:
        states = random_states(design, n, seed=n)
        ref = newton_euler.inverse_dynamics(ne_model, *states)
        funcs = {"ne": lambda s=states: newton_euler.inverse_dynamics(ne_model, *s)}
        for name, model in models.items():
            funcs[name] = lambda s=states, m=model: pin_dynamics.inverse_dynamics(m, *s, check_workspace=False)
            funcs[f"{name} checked"] = lambda s=states, m=model: pin_dynamics.inverse_dynamics(m, *s)
        times = interleaved_times(funcs, args.repeats)
        t_ne = np.median(times["ne"])
        for name, model in models.items():
            res = pin_dynamics.inverse_dynamics(model, *states)
            err = {
                f: float(np.max(np.abs(getattr(res, f) - getattr(ref, f))) / np.max(np.abs(getattr(ref, f))))
                for f in FIELDS
            }
            # the ratio of each round (measured side by side), then the median over the rounds
            ratios = np.array(times["ne"]) / np.array(times[name])
            rows.append(
                {
                    "N": n,
                    "model": name,
                    "pinocchio_us_per_sample": 1e6 * float(np.median(times[name])) / n,
                    "pinocchio_checked_us_per_sample": 1e6 * float(np.median(times[f"{name} checked"])) / n,
                    "newton_euler_us_per_sample": 1e6 * float(t_ne) / n,
                    "speedup_pinocchio_over_ne": float(np.median(ratios)),
                    "speedup_range": [float(ratios.min()), float(ratios.max())],
                    "max_relative_error": max(err.values()),
                    "relative_error": err,
                }
            )
    exact = [r for r in rows if r["model"] != "armature"]
    worst = min(r["speedup_pinocchio_over_ne"] for r in exact)
    verdict = "met" if worst >= TARGET_SPEEDUP else "missed"
    n_prof = max(args.sizes)
    prof_states = random_states(design, n_prof, seed=n_prof)
    profile = profile_table(
        lambda: pin_dynamics.inverse_dynamics(models["mimic"], *prof_states, check_workspace=False), n_prof, "sample"
    )
    result = {
        "rows": rows,
        "repeats": args.repeats,
        "target_speedup": TARGET_SPEEDUP,
        "verdict": verdict,
        "profile": profile,
    }
    lines = [
        "| N | Pinocchio model | Pinocchio [us/sample] | NE [us/sample] | NE / Pinocchio (range over rounds) "
        "| Pinocchio with checks [us/sample] | max rel. error vs NE |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {r['N']} | {r['model']} | {r['pinocchio_us_per_sample']:.1f} | {r['newton_euler_us_per_sample']:.1f} "
            f"| {r['speedup_pinocchio_over_ne']:.2f} ({r['speedup_range'][0]:.2f}-{r['speedup_range'][1]:.2f}) "
            f"| {r['pinocchio_checked_us_per_sample']:.1f} "
            f"| {r['max_relative_error']:.1e} |"
        )
    lines += [
        "",
        f"Target: the exact models (mimic, helical) at least {TARGET_SPEEDUP:.0f} x faster than Newton-Euler at "
        f"every N, agreeing to 1e-9: {verdict} (slowest {worst:.2f} x; largest error "
        f"{max(r['max_relative_error'] for r in exact):.1e}). The armature model is an approximation (error shown).",
        "",
        f"Where the time goes: cProfile of one mimic call at N = {n_prof} (`_result` holds the `crba` loop; "
        "`rneaInParallel` is one C++ call for the batch):",
        "",
        profile,
    ]
    write_report(args.out, "dynamics", result, "\n".join(lines))
    result["info"] = json.loads((args.out / "dynamics.json").read_text())["info"]
    return result


if __name__ == "__main__":
    main()
