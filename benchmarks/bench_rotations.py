"""Rotations: the public conversions of ``hexapod_pin.rotations`` on batches of 1 and 1000, warm.

Run: ``python benchmarks/bench_rotations.py [--rounds 15] [--inner 200] [--baseline DIR] [--quick] [--out DIR]``.

Every round calls each function ``--inner`` times in a row and records the mean; the functions take turns round by
round (a load change on the shared machine hits them alike), and the figures are the medians of the rounds. With
``--baseline DIR`` (another copy of the package as ``DIR/hexapod_pin_before``, e.g. ``git archive <commit>
hexapod_pin | tar -x -C DIR && mv DIR/hexapod_pin DIR/hexapod_pin_before``) that copy's functions are timed in the
same rounds and the table gives the ratios (issue 12: the compiled wrappers must not be slower than the numpy
versions they replaced). ``--quick`` is a smoke run (figures meaningless).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import numpy as np
from _common import RESULTS, interleaved_times, write_report

import hexapod_pin.rotations as rotations

#: The timed functions.
NAMES = ("rotation_matrix", "cardan_angles", "quaternion_from_matrix", "matrix_from_quaternion", "exp_so3")


def inputs(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Each function's argument for a batch of ``n`` (``n = 1``: a single one, no batch axis)."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-1.0, 1.0, (n, 3))
    R = rotations.rotation_matrix(angles)
    args = {
        "rotation_matrix": angles,
        "cardan_angles": R,
        "quaternion_from_matrix": R,
        "matrix_from_quaternion": rotations.quaternion_from_matrix(R),
        "exp_so3": rng.normal(size=(n, 3)),
    }
    return {k: v[0] if n == 1 else v for k, v in args.items()}


def _loop(f, a: np.ndarray, inner: int):
    """``inner`` calls ``f(a)`` in a row, each result dropped (as a loop over samples would)."""

    def run() -> None:
        for _ in range(inner):
            f(a)

    return run


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--inner", type=int, default=200)
    ap.add_argument("--baseline", type=Path, default=None, help="a directory holding `hexapod_pin_before`")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    rounds, inner = (2, 2) if args.quick else (args.rounds, args.inner)
    before = None
    if args.baseline is not None:
        sys.path.insert(0, str(args.baseline))
        before = importlib.import_module("hexapod_pin_before.rotations")
    rows = []
    for n in (1, 1000):
        x = inputs(n)
        funcs = {}
        for name in NAMES:
            for label, module in (("after", rotations), ("before", before)):
                if module is not None:
                    funcs[f"{label}_{name}"] = _loop(getattr(module, name), x[name], inner)
        t = interleaved_times(funcs, rounds)
        for name in NAMES:
            row = {"function": name, "n": n, "after_us": 1e6 * float(np.median(t[f"after_{name}"])) / inner}
            if before is not None:
                row["before_us"] = 1e6 * float(np.median(t[f"before_{name}"])) / inner
                row["ratio"] = float(np.median(np.array(t[f"after_{name}"]) / np.array(t[f"before_{name}"])))
            rows.append(row)
    lines = [
        f"Warm calls, {rounds} rounds of {inner} calls each, the functions in turns; medians.",
        "",
        "| function | N | after [us] | before [us] | after / before |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        b = f"{r['before_us']:.2f} | {r['ratio']:.2f}" if "ratio" in r else "- | -"
        lines.append(f"| `{r['function']}` | {r['n']} | {r['after_us']:.2f} | {b} |")
    result = {"rounds": rounds, "inner": inner, "rows": rows}
    if before is not None:
        result["verdict"] = "met" if all(r["ratio"] <= 1.0 for r in rows) else "missed"
    write_report(args.out, "rotations", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
