"""The isolation envelope (issue 13, section 2): which part of the paper's "80 mm up to 5 Hz" a design covers.

One command runs both halves and writes the charts::

    python -m hexapod_pin.sweeps.envelope --out out/envelope            # screen + closed loop + charts
    python -m hexapod_pin.sweeps.envelope --out out/envelope --screen-only   # the screen alone, seconds

- the fast screen (:mod:`hexapod_pin.studies.envelope`) on a fine grid, displacement x frequency per base DOF;
- the closed loop (the registered study ``envelope``, :mod:`hexapod_pin.sweeps.builtin`) on a coarse grid, on the
  realistic rungs (reduced model + one-sample delay; + IMU noise), through the sweep engine into the Zarr store
  ``--store`` (default: ``OUT.zarr`` beside the output folder; a rerun computes only the missing cases);
- the output folder (written as a whole, :class:`~hexapod_pin.output_folder.OutputFolder`): a capability chart per DOF
  (``envelope_<dof>.png``), ``envelope.json`` (the answer, the capability per frequency, the closed-loop points
  beside the screen's usage at the same points), ``envelope.md`` (the tables) and ``screen.npz`` (the usages).

Exit status: 0 done, 2 a bad option or input (one line on stderr), 130 interrupted (the store keeps every finished
case: rerun to complete it).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._entry import ArgumentParser, run_entry
from ..atomic_io import atomic_write, json_text, save_npz
from ..design.hexapod import HexapodDesign
from ..errors import InputError
from ..output_folder import OutputFolder, check_replaceable
from ..studies.envelope import ENVELOPE_DOFS, LIMIT_LABELS, LIMITS, EnvelopeScreen, screen_envelope

#: The realistic rungs of the closed loop (:data:`hexapod_pin.studies.ladder.RUNGS`).
RUNGS = ("3 + one-sample delay", "4 + IMU noise")
#: The coarse closed-loop grid: displacements [m] and frequencies [Hz].
COARSE_DISPLACEMENTS = (0.005, 0.02, 0.05, 0.08, 0.12)
COARSE_FREQUENCIES = (0.5, 1.0, 2.0, 5.0, 10.0)
#: The fine screen grid: log-spaced displacements [m] and frequencies [Hz], and its default size.
FINE_RANGE = ((0.001, 0.12), (0.2, 10.0))
FINE_SIZE = (80, 80)
#: The paper's aim.
TARGET_DISPLACEMENT, TARGET_FREQUENCY = 0.080, 5.0


def closed_loop_spec(dofs: Sequence[str] = ENVELOPE_DOFS, displacements: Sequence[float] = COARSE_DISPLACEMENTS,
                     frequencies: Sequence[float] = COARSE_FREQUENCIES, rungs: Sequence[str] = RUNGS,
                     design: HexapodDesign | None = None):  # fmt: skip
    """The closed-loop sweep: the study ``envelope`` over rung x DOF x displacement x frequency (of ``design``,
    default the reference design)."""
    from .spec import SweepSpec

    axes = {
        "study.rung": list(rungs),
        "excitation.dof": list(dofs),
        "excitation.displacement": [float(d) for d in displacements],
        "excitation.frequency": [float(f) for f in frequencies],
    }
    kw = {"design": design} if design is not None else {}
    return SweepSpec.grid("envelope", axes, fixed={"excitation.seed": 1}, seed=0, name="isolation envelope", **kw)


def closed_loop_points(store: str | Path) -> list[dict[str, Any]]:
    """The closed-loop points of a store written by :func:`closed_loop_spec`'s sweep, one per DOF, displacement and
    frequency: ``dB`` {rung: isolation}, ``stopped`` (on any rung), and per rung its usage and the screen's."""
    from .store import to_dataframe

    df = to_dataframe(store)
    points: dict[tuple, dict[str, Any]] = {}
    for idx, row in df.iterrows():
        rung, dof, disp, freq = idx
        dof = dof if isinstance(dof, str) else ENVELOPE_DOFS[int(dof)]
        p = points.setdefault((dof, disp, freq), {"dof": dof, "displacement": float(disp), "frequency": float(freq),
                                                  "dB": {}, "stopped": False, "over": False,
                                                  "rungs": {}})  # fmt: skip
        if not bool(row["done"]) or row["error"]:
            p["rungs"][rung] = {"error": str(row["error"]) or "not computed"}
            continue
        stopped = bool(row["stopped_at_limit"])
        p["stopped"] |= stopped
        p["over"] = p.get("over", False) or not row["margin"] >= 0.0
        if math.isfinite(row["isolation_dB"]):
            p["dB"][rung] = float(row["isolation_dB"])
        p["rungs"][rung] = {
            "stopped": stopped,
            "isolation_dB": float(row["isolation_dB"]),
            "binding": LIMITS[int(row["binding"])] if math.isfinite(row["binding"]) else None,
            "screen_binding": LIMITS[int(row["screen_binding"])],
            "usage": {n: float(row[f"usage_{n}"]) for n in LIMITS},
            "screen_usage": {n: float(row[f"screen_usage_{n}"]) for n in LIMITS},
        }
    return list(points.values())


def agreement(points: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How the screen and the closed loop agree over the runs that completed, per rung: on feasibility (every
    usage <= 1 in both, or a usage > 1 in both), on the binding limit (the most used), and the largest relative
    difference of each limit's usage, ``|closed loop - screen| / screen``."""
    out: dict[str, Any] = {}
    for p in points:
        for rung, r in p["rungs"].items():
            if "usage" not in r or r["stopped"]:
                continue
            a = out.setdefault(rung, {"runs": 0, "same_feasibility": 0, "same_binding": 0,
                                      "max_relative_difference": dict.fromkeys(LIMITS, 0.0)})  # fmt: skip
            a["runs"] += 1
            cl, sc = r["usage"], r["screen_usage"]
            a["same_feasibility"] += (max(cl.values()) <= 1.0) == (max(sc.values()) <= 1.0)
            a["same_binding"] += r["binding"] == r["screen_binding"]
            for n in LIMITS:
                diff = abs(cl[n] - sc[n]) / sc[n] if sc[n] > 0 else abs(cl[n])
                a["max_relative_difference"][n] = max(a["max_relative_difference"][n], diff)
    return out


def answer(design: HexapodDesign, dof: str, *, phases: int = 128) -> dict[str, Any]:
    """The paper's question for one DOF: the largest displacement at 5 Hz and the highest frequency at 80 mm (on
    fine 1-D screens up to 0.12 m and 10 Hz; ``inf`` beyond), each with the limit that sets it."""
    at5 = screen_envelope(design, dof, np.geomspace(1e-3, 0.12, 100), [TARGET_FREQUENCY], phases=phases)
    cap, first = at5.capability()
    freqs = np.geomspace(0.05, 10.0, 400)
    at80 = screen_envelope(design, dof, [TARGET_DISPLACEMENT], freqs, phases=phases).limits
    over = ~at80.within[0]
    if not over.any():
        f_max, bind80 = math.inf, None
    else:
        j = int(np.argmax(over))
        bind80 = LIMITS[int(at80.binding[0, j])]
        u = np.max(at80.usage[0], axis=-1)
        if j == 0:
            f_max = 0.0
        else:  # log-log interpolation of the largest usage's crossing of 1
            x0, x1, y0, y1 = np.log(freqs[j - 1]), np.log(freqs[j]), np.log(u[j - 1]), np.log(u[j])
            f_max = math.exp(x0 + (x1 - x0) * (0.0 - y0) / (y1 - y0)) if y1 > y0 else float(freqs[j])
    return {
        "displacement_at_5Hz_mm": float(cap[0]) * 1e3,
        "binding_at_5Hz": LIMITS[int(first[0])] if first[0] >= 0 else None,
        "frequency_at_80mm_Hz": f_max,
        "binding_at_80mm": bind80,
        "covers_80mm_at_5Hz": bool(cap[0] >= TARGET_DISPLACEMENT),
    }


def _mm(x: float) -> str:
    return f">= {120:.0f}" if math.isinf(x) else f"{x:.0f}"


def report_markdown(answers: dict[str, dict], points: Sequence[dict], agree: dict[str, Any]) -> str:
    """The tables of ``envelope.md``: the answer per DOF, the closed-loop points, the agreement."""
    lines = ["# Isolation envelope", "", "| base DOF | at 5 Hz: largest amplitude [mm] | binds | at 80 mm: highest "
             "frequency [Hz] | binds |", "|---|---|---|---|---|"]  # fmt: skip
    for dof, a in answers.items():
        f80 = a["frequency_at_80mm_Hz"]
        f80s = ">= 10" if math.isinf(f80) else f"{f80:.2f}"
        lines.append(f"| {dof} | {_mm(a['displacement_at_5Hz_mm'])} | {LIMIT_LABELS.get(a['binding_at_5Hz'], '-')} "
                     f"| {f80s} | {LIMIT_LABELS.get(a['binding_at_80mm'], '-')} |")  # fmt: skip
    if points:
        lines += ["", "Amplitudes of tilts are at the base plate's border. Closed loop against the screen (the most "
                  "used limit and its usage):", "", "| DOF | mm | Hz | rung | dB | closed loop | screen |",
                  "|---|---|---|---|---|---|---|"]  # fmt: skip
        for p in points:
            for rung, r in p["rungs"].items():
                if "usage" not in r:
                    lines.append(f"| {p['dof']} | {p['displacement'] * 1e3:.0f} | {p['frequency']:g} | {rung} | "
                                 f"error | {r['error'][:60]} | |")  # fmt: skip
                    continue
                cl = "stopped on a limit" if r["stopped"] else f"{r['binding']} {r['usage'][r['binding']]:.3f}"
                sb = r["screen_binding"]
                lines.append(f"| {p['dof']} | {p['displacement'] * 1e3:.0f} | {p['frequency']:g} | {rung} | "
                             f"{r['isolation_dB']:.1f} | {cl} | {sb} {r['screen_usage'][sb]:.3f} |")  # fmt: skip
        lines += ["", "| rung | completed runs | same feasibility | same binding limit | largest relative usage "
                  "difference (limit) |", "|---|---|---|---|---|"]  # fmt: skip
        for rung, a in agree.items():
            d = a["max_relative_difference"]
            worst = max(d, key=d.get)
            lines.append(f"| {rung} | {a['runs']} | {a['same_feasibility']} | {a['same_binding']} | "
                         f"{100 * d[worst]:.1f} % ({worst}) |")  # fmt: skip
    return "\n".join(lines) + "\n"


def write_envelope(out: str | Path, screens: dict[str, EnvelopeScreen], answers: dict[str, dict],
                   points: Sequence[dict], info: dict[str, Any]) -> list[Path]:  # fmt: skip
    """Write the output folder ``out`` as a whole (the charts, ``envelope.json``, ``envelope.md``, ``screen.npz``);
    return its files."""
    from .envelope_chart import save_chart

    agree = agreement(points)
    summary = {**info, "answer": answers, "agreement": agree, "closed_loop": list(points), "limits": list(LIMITS)}
    summary["capability"] = {}
    for dof, s in screens.items():
        cap, first = s.capability()
        summary["capability"][dof] = {
            "frequency_Hz": s.frequency.tolist(),
            "displacement_mm": (cap * 1e3).tolist(),
            "binding": [LIMITS[i] if i >= 0 else None for i in first],
        }
    design_name = info.get("design", "")
    with OutputFolder(out, "envelope", config=info) as stage:
        for dof, s in screens.items():
            a = answers[dof]
            f80 = a["frequency_at_80mm_Hz"]
            title = (f"isolation envelope of the {design_name} design, base {dof}"
                     f"{' (amplitude at the border of the base plate)' if dof in ('alpha', 'beta') else ''}\n"
                     f"at 5 Hz up to {_mm(a['displacement_at_5Hz_mm'])} mm "
                     f"({LIMIT_LABELS.get(a['binding_at_5Hz'], 'nothing')} binds); 80 mm up to "
                     f"{'>= 10' if math.isinf(f80) else f'{f80:.2f}'} Hz "
                     f"({LIMIT_LABELS.get(a['binding_at_80mm'], 'nothing')} binds)\ncolour: the screen's margin; "
                     f"dots: closed-loop isolation [dB] ({' / '.join(info.get('rungs', []))})")  # fmt: skip
            save_chart(stage.path / f"envelope_{dof}.png", s, [p for p in points if p["dof"] == dof], title)
        atomic_write(stage.path / "envelope.json", json_text(summary))
        atomic_write(stage.path / "envelope.md", report_markdown(answers, points, agree))
        arrays = {f"{d}_usage": s.limits.usage for d, s in screens.items()}
        first = next(iter(screens.values()))
        save_npz(stage.path / "screen.npz", displacement_m=first.displacement, frequency_Hz=first.frequency,
                 limits=np.array(LIMITS), **arrays)  # fmt: skip
    return stage.files


def _floats(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} {text!r}: expected numbers separated by commas") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise InputError(f"{name} {text!r}: expected positive numbers separated by commas")
    return values


def _size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and 2 <= int(p) <= 2000 for p in parts):
        raise InputError(f"--fine {text!r}: expected AxF, two counts 2..2000 (displacements x frequencies)")
    return int(parts[0]), int(parts[1])


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.sweeps.envelope --out DIR [options]``; returns the exit status."""
    return run_entry(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    from ..design.files import load_design

    ap = ArgumentParser(prog="python -m hexapod_pin.sweeps.envelope", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="the output folder (replaced as a whole)")
    ap.add_argument("--store", type=Path, help="the closed loop's Zarr store (default: OUT.zarr)")
    ap.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
    ap.add_argument("--dofs", default=",".join(ENVELOPE_DOFS), help="base DOFs, comma-separated (x,y,z,alpha,beta)")
    ap.add_argument("--fine", default="x".join(map(str, FINE_SIZE)), help="the screen's grid AxF (default 80x80)")
    ap.add_argument("--phases", type=int, default=128, help="the screen's samples per period")
    ap.add_argument("--displacements", default=",".join(f"{1e3 * d:g}" for d in COARSE_DISPLACEMENTS),
                    help="the closed loop's amplitudes [mm], comma-separated")  # fmt: skip
    ap.add_argument("--frequencies", default=",".join(f"{f:g}" for f in COARSE_FREQUENCIES),
                    help="the closed loop's frequencies [Hz], comma-separated")  # fmt: skip
    ap.add_argument("--rung", action="append", help="a closed-loop rung by name (repeatable; default: 3 and 4)")
    ap.add_argument("--screen-only", action="store_true", help="no closed loop: the screen and its charts only")
    ap.add_argument("--no-run", action="store_true", help="draw from the store as it is (compute nothing)")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="a Dask scheduler's address (default: a local cluster)")
    where.add_argument("--serial", action="store_true", help="run the closed loop in this process")
    ap.add_argument("--workers", type=int, help="worker processes of the local cluster")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    dofs = tuple(d.strip() for d in args.dofs.split(",") if d.strip())
    bad = [d for d in dofs if d not in ENVELOPE_DOFS]
    if bad or not dofs:
        raise InputError(f"--dofs {args.dofs!r}: expected some of {', '.join(ENVELOPE_DOFS)}")
    na, nf = _size(args.fine)
    coarse_d = [d * 1e-3 for d in _floats(args.displacements, "--displacements")]
    coarse_f = _floats(args.frequencies, "--frequencies")
    rungs = tuple(args.rung) if args.rung else RUNGS
    from ..studies.ladder import RUNGS as LADDER

    unknown = [r for r in rungs if r not in LADDER]
    if unknown:
        raise InputError(f"--rung {unknown[0]!r}: unknown (rungs: {', '.join(LADDER)})")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be >= 1")
    check_replaceable(Path(args.out).resolve())  # a folder of foreign files is refused now, not after the sweep
    design = load_design(args.design) if args.design else HexapodDesign.default()
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, flush=True))
    t0, c0 = time.perf_counter(), time.process_time()
    (d0, d1), (f0, f1) = FINE_RANGE
    disp, freq = np.geomspace(d0, d1, na), np.geomspace(f0, f1, nf)
    screens = {d: screen_envelope(design, d, disp, freq, phases=args.phases) for d in dofs}
    answers = {d: answer(design, d, phases=args.phases) for d in dofs}
    t_screen, c_screen = time.perf_counter() - t0, time.process_time() - c0
    say(f"screen: {len(dofs)} DOF x {na} x {nf} points (and the 1-D answers) in {t_screen:.1f} s "
        f"({c_screen:.1f} s CPU)")  # fmt: skip
    info: dict[str, Any] = {"design": design.name, "fine_grid": [na, nf], "phases": args.phases,
                            "screen_wall_time_s": t_screen, "screen_cpu_time_s": c_screen,
                            "rungs": list(rungs)}  # fmt: skip
    points: list[dict] = []
    if not args.screen_only:
        store = args.store if args.store is not None else args.out.with_name(args.out.name + ".zarr")
        spec = closed_loop_spec(dofs, coarse_d, coarse_f, rungs, design)
        if not args.no_run:
            from .engine import run_sweep

            s = run_sweep(spec, store, scheduler=args.scheduler, serial=args.serial, workers=args.workers,
                          progress=not args.quiet)  # fmt: skip
            say(f"closed loop: {s.computed} cases computed ({s.failed} failed) in {s.wall_time_s:.0f} s, "
                f"{s.already_done} already done; store {store}")  # fmt: skip
        points = closed_loop_points(store)
        info |= {"store": str(store), "coarse_displacements_m": coarse_d, "coarse_frequencies_Hz": coarse_f}
    files = write_envelope(args.out, screens, answers, points, info)
    if not args.quiet:
        sys.stdout.write(report_markdown(answers, [], {}))
        print("wrote " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
