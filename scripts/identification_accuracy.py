"""Payload identification errors against the truth, as a function of the torque noise and of the run's length.

One optimised excitation (the command's defaults), one simulated 20 s run at 1 kHz with 17-bit encoders, then for
each torque-noise level and seed the noise is drawn and the first 2, 5, 10 and 20 s are identified. The table
gives the worst case over the seeds of the mass error [%], the centre-of-gravity error [mm] and the largest
principal-inertia error [%].

    python scripts/identification_accuracy.py --out out/identification_accuracy

writes ``accuracy.json`` and ``accuracy.md`` into the folder (through hexapod_pin.atomic_io).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from hexapod_pin.atomic_io import atomic_write, json_text
from hexapod_pin.design.hexapod import HexapodDesign
from hexapod_pin.identification import identify, optimise_excitation, payload_errors, simulate_identification_run
from hexapod_pin.output_folder import OutputFolder

NOISE_LEVELS = (0.0025, 0.005, 0.01, 0.02)
LENGTHS_S = (2.0, 5.0, 10.0, 20.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out") / "identification_accuracy")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--maxiter", type=int, default=40)
    args = ap.parse_args()
    design = HexapodDesign.default()
    t0 = time.perf_counter()
    ex = optimise_excitation(design, maxiter=args.maxiter)
    print(f"excitation: cond {ex.initial_condition_number:.2f} -> {ex.condition_number:.2f}, limits {ex.limits}")
    clean = simulate_identification_run(design, ex.motion, duration=max(LENGTHS_S), torque_noise=0.0)
    rows = []
    for noise in NOISE_LEVELS:
        for length in LENGTHS_S:
            worst = {"mass_pct": 0.0, "com_mm": 0.0, "inertia_pct": 0.0}
            for seed in range(args.seeds):
                rng = np.random.default_rng(1000 + seed)
                sigma = noise * design.motor_torque_continuous
                noisy = dataclasses.replace(
                    clean, servo_moments=clean.servo_moments + rng.normal(0.0, sigma, clean.servo_moments.shape)
                )
                e = payload_errors(design.payload, identify(design, noisy.head(length)).body)
                worst["mass_pct"] = max(worst["mass_pct"], 100.0 * e["mass_rel"])
                worst["com_mm"] = max(worst["com_mm"], e["com_mm"])
                worst["inertia_pct"] = max(worst["inertia_pct"], 100.0 * e["principal_inertia_rel_max"])
            rows.append({"torque_noise": noise, "length_s": length, **worst})
            print(rows[-1])
    table = [
        "| torque noise (of 3.2 N m) | run [s] | mass error [%] | CoG error [mm] | principal inertia error [%] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        table.append(
            f"| {100 * r['torque_noise']:.2f} % | {r['length_s']:g} | {r['mass_pct']:.3f} | {r['com_mm']:.3f} | "
            f"{r['inertia_pct']:.2f} |"
        )
    summary = {
        "excitation": {
            "condition_number": ex.condition_number,
            "initial_condition_number": ex.initial_condition_number,
            "limits": ex.limits,
            "base_frequency_hz": ex.motion.base_frequency,
            "harmonics": ex.motion.harmonics,
        },
        "seeds": args.seeds,
        "encoder_counts_per_rev": 2**17,
        "rows": rows,
        "wall_time_s": time.perf_counter() - t0,
    }
    with OutputFolder(args.out, "identification accuracy", config=vars(args) | {"out": str(args.out)}) as stage:
        atomic_write(stage.path / "accuracy.json", json_text(summary))
        atomic_write(stage.path / "accuracy.md", "\n".join(table) + "\n")
    print("\n".join(table))


if __name__ == "__main__":
    main()
