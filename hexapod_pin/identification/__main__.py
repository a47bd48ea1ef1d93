"""``python -m hexapod_pin.identification``: identify the payload from servo moments.

Without ``--record`` the run is simulated on the design (its payload is the truth): an excitation optimised for
the regressor's condition number, a run with motor-current noise and encoder quantisation, then the physically
consistent least squares. With ``--record FILE.npz`` (arrays ``t``, ``pose``, ``twist``, ``acceleration``,
``servo_moments`` and optionally ``base_pose``, ``base_twist``, ``base_acceleration``; see
``IdentificationRecord``) only the estimation runs. The folder ``--out`` gets ``identification.json``,
``design.toml`` (the design with the identified payload) and ``record.npz``.

Exit status: 0 done, 2 error (one line on stderr), 130 Ctrl-C.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from .._entry import ArgumentParser, run_entry
from ..atomic_io import json_text
from ..design.files import load_design
from ..design.hexapod import HexapodDesign
from ..output_folder import check_replaceable
from .procedure import run_identification, write_identification
from .record import DEFAULT_ENCODER_COUNTS, DEFAULT_TORQUE_NOISE, IdentificationRecord


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    return run_entry(lambda: _main(argv))


def build_parser() -> ArgumentParser:
    """The command's argument parser (also for ``hexapod-pin identify``)."""
    ap = ArgumentParser(
        prog="python -m hexapod_pin.identification",
        description=__doc__.split("\n\n")[0],
        epilog="Exit status: 0 done, 2 error, 130 Ctrl-C.",
    )
    ap.add_argument("--out", type=Path, default=Path("out") / "identification", help="output folder")
    ap.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
    ap.add_argument("--record", type=Path, help="a measured record (.npz) instead of a simulated run")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated run [s] (default 20)")
    ap.add_argument("--rate", type=float, default=1000.0, help="sample rate of the run [Hz] (default 1000)")
    ap.add_argument(
        "--torque-noise",
        dest="torque_noise",
        type=float,
        default=DEFAULT_TORQUE_NOISE,
        help="moment noise, 1-sigma, over the rated torque (default 0.005)",
    )
    ap.add_argument(
        "--encoder-counts",
        dest="encoder_counts",
        type=int,
        default=DEFAULT_ENCODER_COUNTS,
        help="encoder counts per spindle revolution, 0 for exact states (default 2^17)",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of the excitation's start and of the noise")
    ap.add_argument("--base-frequency", dest="base_frequency", type=float, default=0.5, help="f_0 [Hz]")
    ap.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics per DOF (default 5)")
    ap.add_argument("--maxiter", type=int, default=40, help="SLSQP iterations of the excitation (default 40)")
    ap.add_argument("--quiet", action="store_true", help="print only the output files")
    return ap


def _main(argv: Sequence[str] | None) -> int:
    args = build_parser().parse_args(argv)
    design = load_design(args.design) if args.design else HexapodDesign.default()
    check_replaceable(args.out)  # before the run: a folder of foreign files is refused now, not after a minute
    record = IdentificationRecord.load(args.record) if args.record else None
    run = run_identification(
        design,
        record=record,
        duration=args.duration,
        rate=args.rate,
        torque_noise=args.torque_noise,
        encoder_counts=args.encoder_counts,
        seed=args.seed,
        base_frequency=args.base_frequency,
        harmonics=args.harmonics,
        maxiter=args.maxiter,
    )
    files = write_identification(run, args.out)
    if not args.quiet:
        body = run.result.body
        brief = {
            "mass_kg": body.mass,
            "com_m": body.com,
            "inertia_kg_m2": body.inertia,
            "condition_number": run.result.condition_number,
            "residual_rms_Nm": run.result.residual_rms,
            "errors": run.errors,
        }
        print(json_text(brief), end="")
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
