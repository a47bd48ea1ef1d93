"""Run every benchmark and collect the tables in one report: ``python benchmarks/run_all.py [--quick]``.

Writes each benchmark's JSON and markdown, and ``report.md`` with all tables, into ``--out``
(default ``benchmarks/results``). ``--quick`` runs tiny sizes (a smoke run, figures meaningless).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import RESULTS  # noqa: E402

from hexapod_pin.atomic_io import atomic_write  # noqa: E402

QUICK = {
    "bench_dynamics": ["--sizes", "1", "4", "--repeats", "1"],
    "bench_kinematics": ["--sizes", "1", "8", "--repeats", "1"],
    "bench_control": ["--repeats", "3"],
    "bench_closed_loop": ["--duration", "0.05", "--repeats", "1"],
    "bench_plant_mujoco": ["--quick"],
    "bench_throughput": ["--quick"],
    "bench_single_call": ["--quick"],
    "bench_rotations": ["--quick"],
}
#: Options of the full run (the default sizes otherwise).
FULL = {"bench_closed_loop": ["--full"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    sections = []
    for name, quick_args in QUICK.items():
        if not (HERE / f"{name}.py").exists():
            continue
        module = importlib.import_module(name)
        extra = quick_args if args.quick else FULL.get(name, [])
        try:
            module.main([*extra, "--out", str(args.out)])
        except ImportError as err:  # MuJoCo is optional
            sections.append(f"## {name}\n\nskipped: {err}\n")
            continue
        md = args.out / f"{name.removeprefix('bench_')}.md"
        sections.append(f"## {name}\n\n{md.read_text() if md.exists() else ''}")
    atomic_write(args.out / "report.md", "# hexapod_pin benchmarks\n\n" + "\n".join(sections))
    print(f"wrote {args.out / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
