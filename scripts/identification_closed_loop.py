"""Closing the loop: study 1 (6 s) on rungs 1 and 3 with the exact payload, with the controller's payload mass 30 %
wrong, and with the payload identified from a simulated 20 s run put into the controller's internal model.

    python scripts/identification_closed_loop.py --out out/identification_closed_loop

The identification is the command's (``python -m hexapod_pin.identification``: optimised excitation, 0.5 % torque
noise, 17-bit encoders). The identified payload enters the controller as the design's payload of its internal
model (``InternalModel.full`` / ``.reduced`` of ``dataclasses.replace(design, payload=identified)``), passed to
``run_study(config, design, internal=...)``; the plant keeps the true payload. The 6 s runs are the ladder's
(``python -m hexapod_pin.studies ladder --duration 6``: 2 s clamped, 0.5 s settling). Writes ``closed_loop.json``
and ``closed_loop.md`` (through hexapod_pin.atomic_io).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from hexapod_pin.atomic_io import atomic_write, json_text
from hexapod_pin.control.controllers import InternalModel
from hexapod_pin.design.hexapod import HexapodDesign
from hexapod_pin.identification import payload_errors
from hexapod_pin.identification.procedure import run_identification
from hexapod_pin.output_folder import OutputFolder
from hexapod_pin.studies.paper import StudyConfig, run_study

RUNGS = {"1 ideal": {"model": "full"}, "3 + one-sample delay": {"model": "reduced", "delay_samples": 1}}
DOFS = ("x", "y", "z", "alpha", "beta")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out") / "identification_closed_loop")
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--mass-error", dest="mass_error", type=float, default=0.3)
    args = ap.parse_args()
    design = HexapodDesign.default()
    t0 = time.perf_counter()
    run = run_identification(design)
    identified = run.result.body
    print("identified:", identified, run.errors)
    ctrl_design = dataclasses.replace(design, payload=identified)
    rows = {}
    for rung, settings in RUNGS.items():
        base = {"study": "isolation", "duration": args.duration, "clamp_until": min(5.0, args.duration / 3)}
        cases = {
            "exact payload": (StudyConfig(**base, **settings), None),
            f"payload mass {100 * args.mass_error:+g} %": (
                StudyConfig(**base, **settings, payload_mass_error=args.mass_error),
                None,
            ),
            "identified payload": (StudyConfig(**base, **settings), _internal(ctrl_design, settings["model"])),
        }
        rows[rung] = {}
        for case, (config, internal) in cases.items():
            _, metrics = run_study(config, design, internal=internal)
            rows[rung][case] = {k: metrics["isolation_dB"].get(k) for k in DOFS}
            print(rung, case, rows[rung][case])
    lines = ["| rung | controller's payload | " + " | ".join(f"{d} [dB]" for d in DOFS) + " |"]
    lines.append("|---|---|" + "---|" * len(DOFS))
    for rung, cases in rows.items():
        for case, iso in cases.items():
            lines.append(f"| {rung} | {case} | " + " | ".join(f"{iso[d]:.1f}" for d in DOFS) + " |")
    worst = {
        rung: max(abs(cases["identified payload"][d] - cases["exact payload"][d]) for d in DOFS)
        for rung, cases in rows.items()
    }
    lines.append("")
    diffs = ", ".join(f"rung {r.split()[0]}: {w:.2f} dB" for r, w in worst.items())
    lines.append(f"Largest |identified - exact| over the DOF: {diffs}")
    summary = {
        "identified_payload": {
            "mass_kg": identified.mass,
            "com_m": identified.com,
            "inertia_kg_m2": identified.inertia,
        },
        "identification_errors": payload_errors(design.payload, identified),
        "isolation_dB": rows,
        "largest_difference_identified_vs_exact_dB": worst,
        "duration_s": args.duration,
        "wall_time_s": time.perf_counter() - t0,
    }
    with OutputFolder(args.out, "identification closed loop", config=vars(args) | {"out": str(args.out)}) as stage:
        atomic_write(stage.path / "closed_loop.json", json_text(summary))
        atomic_write(stage.path / "closed_loop.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


def _internal(design: HexapodDesign, model: str) -> InternalModel:
    return InternalModel.full(design) if model == "full" else InternalModel.reduced(design)


if __name__ == "__main__":
    main()
