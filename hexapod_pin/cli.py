"""The ``hexapod-pin`` command line: URDF, kinematics, workspace plots, the studies, the viewer and benchmarks.

Every subcommand reads the reference design unless ``--design FILE.toml`` names another. Errors print one line
(no traceback) and exit with status 2; ``ik --check`` outside the workspace and a study that stops early on a
limit exit with 1; Ctrl-C exits with 130 (one line); a closed output pipe (``| head``) ends quietly (141). JSON
output is strict (no ``NaN`` or ``Infinity``). Every file is written atomically (``docs/files.md``).
``main(argv)`` can be called from Python.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ._entry import PROG, ArgumentParser, run_entry
from .atomic_io import save_figure
from .design import HexapodDesign
from .design_io import load_design
from .errors import HexapodError, InputError

#: Largest ``--resolution`` of a workspace map: 1001 x 1001 points (about 1.7 kB per point at the peak: 1.7 GB).
MAX_RESOLUTION = 1001


def _design(args: argparse.Namespace) -> HexapodDesign:
    return load_design(args.design) if getattr(args, "design", None) else HexapodDesign.default()


def _pose(values: Sequence[float], degrees: bool) -> np.ndarray:
    p = np.array(values, dtype=float)
    if degrees:
        p[3:] = np.radians(p[3:])
    return p


def _fmt(a: np.ndarray, name: str = "result") -> list:
    a = np.asarray(a, dtype=float).ravel()
    if not np.isfinite(a).all():
        raise InputError(f"{name}: not finite ({a.tolist()}): the input is far beyond the hexapod's reach")
    return [float(f"{x:.10g}") for x in a]


def _finite_or_text(x: float) -> float | str:
    """A number for JSON: ``"Infinity"`` spelt out (a singular pose's condition number), never a bare token."""
    return x if math.isfinite(x) else ("NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity"))


def _print_json(obj: dict) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def cmd_urdf(args: argparse.Namespace) -> int:
    from .urdf import write_urdf

    path = write_urdf(_design(args), args.output, moving_base=args.moving_base)
    print(f"wrote {path}")
    return 0


def cmd_ik(args: argparse.Namespace) -> int:
    from .kinematics import inverse_kinematics
    from .workspace import workspace_margins

    d = _design(args)
    pose = _pose(args.pose, args.deg)
    base = _pose(args.base_pose, args.deg) if args.base_pose else None
    with np.errstate(over="ignore", invalid="ignore"):  # a pose beyond any reach overflows: refused below
        k = inverse_kinematics(d, pose, base)
        rep = workspace_margins(d, pose, base)
    if not np.isfinite(k.b).all():
        where = f"pose {list(args.pose)}" + (f" on the base pose {list(args.base_pose)}" if args.base_pose else "")
        raise InputError(f"pose: {where} is far beyond the hexapod's reach (its leg lengths overflow)")
    out = {
        "leg_lengths_m": _fmt(k.b, "leg lengths"),
        "u_joint_angles_deg": _fmt(np.degrees(k.u_joint_angles), "U-joint angles"),
        "spherical_joint_angles_deg": _fmt(np.degrees(k.spherical_joint_angles), "spherical-joint angles"),
        "spindle_angles_rad": _fmt(k.spindle_angles, "spindle angles"),
        "condition_number": _finite_or_text(float(rep.condition_number)),
        "inside_workspace": bool(rep.inside),
        "limiting": f"{rep.limiting_names()} (leg {int(rep.limiting_leg)})",
        "normalised_margin": _fmt([rep.margin], "normalised margin")[0],
    }
    _print_json(out)
    return 0 if rep.inside or not args.check else 1


def cmd_fk(args: argparse.Namespace) -> int:
    from .forward_kinematics import forward_kinematics

    d = _design(args)
    base = _pose(args.base_pose, args.deg) if args.base_pose else None
    if args.all:
        return _fk_all(args, d, base)
    guess = _pose(args.guess, args.deg) if args.guess else d.home_pose
    fk = forward_kinematics(d, np.array(args.b, dtype=float), guess, base, allow_mode_change=args.allow_mode_change)
    pose = fk.pose.copy()
    unit = "deg" if args.deg else "rad"
    if args.deg:
        pose[3:] = np.degrees(pose[3:])
    _print_json(
        {f"pose_m_{unit}": _fmt(pose, "pose"), "iterations": int(fk.iterations), "residual_m": float(fk.residual)}
    )
    return 0


def _fk_all(args: argparse.Namespace, d: HexapodDesign, base: np.ndarray | None) -> int:
    """``fk --all``: every real assembly mode of the leg lengths (no limit applied; the flags report them)."""
    from .assembly_modes import assembly_modes

    if args.allow_mode_change:
        raise InputError("--allow-mode-change: has no effect with --all (every assembly mode is listed)")
    guess = _pose(args.guess, args.deg) if args.guess else None
    m = assembly_modes(d, np.array(args.b, dtype=float), base, guess=guess)
    unit = "deg" if args.deg else "rad"
    solutions = []
    for k in range(m.count):
        pose = m.poses[k].copy()
        if args.deg:
            pose[3:] = np.degrees(pose[3:])
        s = {
            f"pose_m_{unit}": _fmt(pose, "pose"),
            "residual_m": float(m.residual[k]),
            "in_stroke": bool(m.in_stroke[k]),
            "in_joint_limits": bool(m.in_joint_limits[k]),
            "well_conditioned": bool(m.well_conditioned[k]),
            "inside_workspace": bool(m.inside[k]),
            "det_J_sign": int(m.det_sign[k]),
            "condition_number": _finite_or_text(float(m.condition_number[k])),
        }
        if m.distance is not None:
            s["distance_from_guess_m"] = _fmt([m.distance[k]], "distance")[0]
        solutions.append(s)
    out = {
        "real_solutions": m.count,
        "complex_solutions": m.n_complex,
        "paths_to_infinity": m.n_infinite,
        "paths_failed": m.paths_failed,
        "sorted_by": "distance_from_guess_m" if guess is not None else "z (descending)",
        "solutions": solutions,
    }
    if m.note:
        out["note"] = m.note
    _print_json(out)
    return 0


def cmd_workspace(args: argparse.Namespace) -> int:
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure  # no pyplot: no backend switch, safe inside notebooks

    from .workspace import LIMITS, orientation_workspace, position_workspace

    n = args.resolution
    if not 2 <= n <= MAX_RESOLUTION:  # before anything is allocated: n**2 poses with their margins
        raise InputError(f"--resolution: expected 2 to {MAX_RESOLUTION} points per axis, got {n}")
    for name in ("span", "span_deg", "gamma", "z"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise InputError(f"--{name.replace('_', '-')}: expected a finite number, got {value}")
    if not (args.span > 0 and args.span_deg > 0):
        raise InputError(f"--span, --span-deg: expected > 0, got {args.span} and {args.span_deg}")
    d = _design(args)
    if args.kind == "position":
        span = args.span
        xs = np.linspace(-span, span, n)
        z = d.home_pose[2] if args.z is None else args.z
        m = position_workspace(d, xs, xs, z, np.radians(args.angles))
        lim, inside, extent = m.limiting[:, :, 0], m.inside[:, :, 0], [-span, span, -span, span]
        labels = ("x [m]", "y [m]", f"position workspace at z = {z:.3f} m, angles {args.angles} deg")
    else:
        span = math.radians(args.span_deg)
        a = np.linspace(-span, span, n)
        m = orientation_workspace(
            d, a, a, math.radians(args.gamma), d.home_pose[:3] if args.z is None else [0, 0, args.z]
        )
        lim, inside = m.limiting[:, :, 0], m.inside[:, :, 0]
        extent = [-args.span_deg, args.span_deg, -args.span_deg, args.span_deg]
        labels = ("alpha [deg]", "beta [deg]", f"orientation workspace at gamma = {args.gamma} deg")
    code = np.where(inside, lim, len(LIMITS))
    cmap = ListedColormap(["#4c72b0", "#55a868", "#c44e52", "#8172b2", "#dd8452", "#dddddd"])  # LIMITS, outside
    fig = Figure(figsize=(6.5, 5.5))
    ax = fig.subplots()
    im = ax.imshow(code.T, origin="lower", extent=extent, cmap=cmap, vmin=-0.5, vmax=len(LIMITS) + 0.5)
    cb = fig.colorbar(im, ticks=range(len(LIMITS) + 1))
    cb.ax.set_yticklabels([*LIMITS, "outside"])
    cb.set_label("limiting constraint (nearest limit inside)")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(labels[2], fontsize=9)
    fig.tight_layout()
    save_figure(fig, args.output)
    print(f"wrote {args.output} ({int(inside.sum())} of {inside.size} grid points inside)")
    return 0


def cmd_simulate(args: argparse.Namespace, rest: list[str]) -> int:
    from .study_command import _main as studies_main

    argv = [args.study, *rest]
    if args.design:
        argv += ["--design", str(args.design)]
    return studies_main(argv)  # its own errors end as ours: one line, the same exit statuses


def _read_result(path: Path):
    """A study's result for ``--result``: its ``data.npz`` (or the study folder), checked against the folder's
    manifest (every file it lists present and unchanged) before it is read."""
    from .atomic_io import check_folder
    from .simulation import SimulationResult

    if path.is_dir():
        path = path / "data.npz"
    check_folder(path.parent)
    return SimulationResult.load(path)


def cmd_view(args: argparse.Namespace) -> int:
    try:
        from .viewer import HexapodViewer
    except ImportError as err:  # pragma: no cover - meshcat is a dependency
        raise HexapodError(f"the viewer needs meshcat: {err}") from err
    d = _design(args)
    result = _read_result(args.result) if args.result else None  # before the viewer's server starts
    viewer = HexapodViewer(d)
    print(f"meshcat viewer at {viewer.url}")
    pose = _pose(args.pose, args.deg) if args.pose else d.home_pose
    viewer.show_pose(pose)
    viewer.draw_tcp_frame(pose)
    if args.html:
        path = viewer.export_html(args.html, result=result)
        print(f"wrote {path}")
        viewer.close()
        return 0
    if result is not None:
        viewer.animate(result)
    if not args.no_wait:  # pragma: no cover - interactive
        print("serving; press Ctrl-C to stop")
        try:
            import time

            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    viewer.close()
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    import importlib.util

    script = Path(__file__).resolve().parent.parent / "benchmarks" / "run_all.py"
    if not script.exists():
        raise HexapodError(f"the benchmarks live in the source tree: {script} not found")
    spec = importlib.util.spec_from_file_location("run_all", script)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module.main(["--out", str(args.out), *(["--quick"] if args.quick else [])])


#: Subcommands that are commands of their own (``python -m MODULE``): ``hexapod-pin NAME ARGS`` runs ``MODULE ARGS``.
PASSTHROUGH = {
    "identify": "hexapod_pin.identification.__main__",
    "estimate": "hexapod_pin.estimation.__main__",
    "frequency-response": "hexapod_pin.frequency_response",
    "envelope": "hexapod_pin.sweeps.envelope",
    "robustness": "hexapod_pin.sweeps.robustness",
    "design-search": "hexapod_pin.sweeps.design_search",
}
PASSTHROUGH_HELP = {
    "identify": "identify the payload from servo moments (a simulated run, or --record FILE.npz)",
    "estimate": "the state estimator's steady-state errors for given IMUs, and a study on them (rung 4e)",
    "frequency-response": "the transmissibility per DOF, controlled and clamped",
    "envelope": "the isolation envelope: amplitude against frequency per DOF, and what binds first",
    "robustness": "Monte Carlo robustness of studies 1 and 2 to payload, anchor and noise errors",
    "design-search": "the design search: workspace, conditioning, isolation and servo moment; the Pareto front",
}


def build_parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(prog=PROG, description="Kinematics, dynamics and control of Gough-Stewart platforms.")
    sub = ap.add_subparsers(dest="command", required=True)

    def with_design(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
        p.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
        return p

    p = with_design(sub.add_parser("urdf", help="write the URDF of a design"))
    p.add_argument("-o", "--output", type=Path, default=Path("hexapod.urdf"))
    p.add_argument("--moving-base", action="store_true", help="a floating base joint")

    for name, helptext in (("ik", "inverse kinematics of a pose"), ("fk", "forward kinematics of leg lengths")):
        p = with_design(sub.add_parser(name, help=helptext))
        if name == "ik":
            p.add_argument("pose", type=float, nargs=6, help="x y z [m] alpha beta gamma [rad, or deg with --deg]")
            p.add_argument("--check", action="store_true", help="exit 1 if the pose is outside the workspace")
        else:
            p.add_argument("b", type=float, nargs=6, help="leg lengths [m]")
            p.add_argument(
                "--guess", type=float, nargs=6, help="initial pose (default: home); with --all, sorts by distance"
            )
            p.add_argument("--allow-mode-change", action="store_true")
            p.add_argument(
                "--all",
                action="store_true",
                help="every real assembly mode (all solutions, with flags and the complex count), as JSON",
            )
        p.add_argument("--base-pose", type=float, nargs=6, help="pose of the base in {I}")
        p.add_argument("--deg", action="store_true", help="angles in degrees")

    p = with_design(sub.add_parser("workspace", help="plot a workspace map"))
    p.add_argument("-o", "--output", type=Path, default=Path("workspace.png"))
    p.add_argument("--kind", choices=["position", "orientation"], default="position")
    p.add_argument("--z", type=float, help="height of the slice [m] (default: home)")
    p.add_argument("--angles", type=float, nargs=3, default=[0.0, 0.0, 0.0], help="orientation [deg] (position map)")
    p.add_argument("--gamma", type=float, default=0.0, help="gamma [deg] (orientation map)")
    p.add_argument("--span", type=float, default=0.3, help="half width of the position map [m]")
    p.add_argument("--span-deg", type=float, default=30.0, help="half width of the orientation map [deg]")
    p.add_argument("--resolution", type=int, default=121, help=f"points per axis (2 to {MAX_RESOLUTION})")

    p = with_design(sub.add_parser("simulate", help="run a study: isolation, tracking, ladder or rates"))
    p.add_argument("study", choices=["isolation", "tracking", "ladder", "rates"])

    p = with_design(sub.add_parser("view", help="serve the 3D viewer (or export it as HTML)"))
    p.add_argument("--pose", type=float, nargs=6, help="platform pose to show")
    p.add_argument("--deg", action="store_true")
    p.add_argument("--result", type=Path, help="a study's data.npz (or its folder) to animate")
    p.add_argument("--html", type=Path, help="export a self-contained HTML page instead of serving")
    p.add_argument("--no-wait", action="store_true", help="do not keep serving")

    p = sub.add_parser(
        "sweep",
        add_help=False,
        help="run a sweep spec into a Zarr store, or plot, export or show a store (see docs/sweeps.md)",
    )
    p.add_argument("args", nargs=argparse.REMAINDER, help="SPEC --out STORE [...] | plot | export | show | studies")

    for name, help_text in PASSTHROUGH_HELP.items():  # commands of their own, their options passed on
        p = sub.add_parser(name, add_help=False, help=help_text)
        p.add_argument("args", nargs=argparse.REMAINDER, help=f"the options of {PASSTHROUGH[name]} (--help)")

    p = sub.add_parser("bench", help="run the benchmarks")
    p.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    p.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hexapod-pin``; returns the exit status (0; 1 for a failed check or a study stopped early on a limit;
    2 for an error, printed as one line; 130 for Ctrl-C; 141 when the output pipe closed)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    return run_entry(lambda: _main(argv))


def _main(argv: list[str]) -> int:
    if argv and argv[0] in PASSTHROUGH:  # before argparse, which would take the command's options as its own
        import importlib

        return importlib.import_module(PASSTHROUGH[argv[0]]).main(argv[1:])
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if rest and args.command != "simulate":
        parser.error(f"unrecognised arguments: {' '.join(rest)}")
    if args.command == "simulate":
        return cmd_simulate(args, rest)
    if args.command == "sweep":
        from .sweeps.cli import main as sweeps_main  # Dask and xarray load only for a sweep

        return sweeps_main(args.args or ["--help"])

    return {
        "urdf": cmd_urdf,
        "ik": cmd_ik,
        "fk": cmd_fk,
        "workspace": cmd_workspace,
        "view": cmd_view,
        "bench": cmd_bench,
    }[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
