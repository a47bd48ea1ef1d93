"""Dynamics: Pinocchio-based against hand-derived Newton-Euler, agreement and time per sample, side by side.

Run: ``python benchmarks/bench_dynamics.py [--repeats 7] [--sizes 1 100 1000] [--out benchmarks/results]``.
Writes ``dynamics.json`` and ``dynamics.md`` (machine and package versions included). Times are medians of the
repeats, measured in the same process one after the other, so their ratio is meaningful on a noisy machine.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import hexapod_pin
from hexapod_pin import HexapodDesign, HexapodModel, newton_euler
from hexapod_pin import dynamics as pin_dynamics

FIELDS = ("F", "M", "M_B", "G", "g")


def random_states(design: HexapodDesign, n: int, seed: int) -> tuple[np.ndarray, ...]:
    """Platform and base states inside the workspace: poses, twists, accelerations (each ``(n, 6)``)."""
    rng = np.random.default_rng(seed)
    pose = design.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]
    base = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.04, 0.04, 0.04]
    scale_v, scale_a = np.array([0.5, 0.5, 0.5, 1, 1, 1]), np.array([5, 5, 5, 10, 10, 10.0])
    V, Vb = rng.normal(size=(n, 6)) * scale_v, rng.normal(size=(n, 6)) * scale_v
    A, Ab = rng.normal(size=(n, 6)) * scale_a, rng.normal(size=(n, 6)) * scale_a
    return pose, V, A, base, Vb, Ab


def median_time(f, repeats: int) -> float:
    f()  # warm up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10000])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = ap.parse_args(argv)
    design = HexapodDesign.default()
    models = {s: HexapodModel(design, spindle=s) for s in ("mimic", "helical", "armature")}
    ne_model = newton_euler.NewtonEulerModel(design)
    rows = []
    for n in args.sizes:
        states = random_states(design, n, seed=n)
        ref = newton_euler.inverse_dynamics(ne_model, *states)
        t_ne = median_time(lambda s=states: newton_euler.inverse_dynamics(ne_model, *s), args.repeats)
        for name, model in models.items():
            res = pin_dynamics.inverse_dynamics(model, *states)
            err = {
                f: float(np.max(np.abs(getattr(res, f) - getattr(ref, f))) / np.max(np.abs(getattr(ref, f))))
                for f in FIELDS
            }
            t_pin = median_time(lambda s=states, m=model: pin_dynamics.inverse_dynamics(m, *s), args.repeats)
            rows.append(
                {
                    "N": n,
                    "model": name,
                    "pinocchio_us_per_sample": 1e6 * t_pin / n,
                    "newton_euler_us_per_sample": 1e6 * t_ne / n,
                    "speedup_pinocchio_over_ne": t_ne / t_pin,
                    "max_relative_error": max(err.values()),
                    "relative_error": err,
                }
            )
    info = {
        "machine": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "hexapod_pin": hexapod_pin.__version__ if hasattr(hexapod_pin, "__version__") else "dev",
        "repeats": args.repeats,
    }
    result = {"info": info, "rows": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "dynamics.json").write_text(json.dumps(result, indent=2))
    lines = [
        "| N | Pinocchio model | Pinocchio [us/sample] | Newton-Euler [us/sample] | NE / Pinocchio "
        "| max rel. error vs NE |",
        "| ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {r['N']} | {r['model']} | {r['pinocchio_us_per_sample']:.1f} | {r['newton_euler_us_per_sample']:.1f} "
            f"| {r['speedup_pinocchio_over_ne']:.2f} | {r['max_relative_error']:.1e} |"
        )
    lines.append("")
    lines.append(
        f"{info['machine']}, Python {info['python']}, numpy {info['numpy']}, pinocchio {info['pinocchio']}; "
        f"medians of {args.repeats} repeats."
    )
    text = "\n".join(lines) + "\n"
    (args.out / "dynamics.md").write_text(text)
    print(text)
    return result


if __name__ == "__main__":
    main()
