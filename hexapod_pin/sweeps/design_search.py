"""Design search: which geometries and drives beat the reference design on workspace, conditioning, isolation
and servo moment.

The study ``design_search`` measures one design (``docs/sweeps.md``, "Design search"):

- ``workspace_volume_m3``: the constant-orientation workspace at the home orientation under the stroke, joint,
  conditioning and leg-clearance limits, on a grid of cells of ``search.cell`` [m] (default 10 mm;
  :mod:`hexapod_pin.sweeps.search_metrics`), with ``boundary_share_<limit>``: what bounds it;
- ``inverse_condition_mean``: the mean ``1 / cond`` of the scaled ``J_p`` over that workspace;
- ``isolation_dB``: study 1 (``closed_loop_run``): the worse of alpha and beta, with every DOF's; a short run of
  ``study.duration`` (default 6 s) on ``study.rung`` (default rung 3: reduced model, one-sample delay), the same
  base noise for every design (``excitation.seed`` 1);
- ``servo_moment_peak_Nm``: the run's peak servo moment (and over the motor's peak torque).

A design whose home pose violates a limit (legs closer than ``min_leg_clearance`` at home) raises the workspace's
error, and an invalid one (a home leg beyond the stroke) a ``DesignError``: both are stored as failing cases.

``python -m hexapod_pin.sweeps.design_search --out DIR [--samples N | --grid N] [--serial | --scheduler ...]``
samples the base and platform radii, the pair angles, the height and the screw lead with its paired motor
(:func:`~hexapod_pin.sweeps.search_metrics.paired_drive`), case 0 being the reference design, runs them into
``DIR/design_search.zarr`` and writes, from the store alone (``--no-run`` redraws): ``design_search.json`` and
``.md``, the Pareto plot ``design_search.png`` and ``designs/<name>.toml``, every design that dominates the
reference (workspace volume, mean inverse condition and isolation up, peak servo moment down).
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_io import atomic_write, json_text, save_figure
from .builtin import RUN_PARAMETERS, _check_run, closed_loop_run, run_metrics
from .params import Param, SweepSpecError
from .registry import CaseContext, register_study
from .search_metrics import DEFAULT_CELL, grid_workspace, paired_drive, pareto_front

#: The limits of the workspace (``hexapod_pin.workspace.LIMITS``), for the boundary shares.
WORKSPACE_LIMITS = ("stroke", "u_joint", "spherical_joint", "condition", "leg_clearance")
#: The objectives and their sense: +1 the larger the better, -1 the smaller.
OBJECTIVES = {"workspace_volume_m3": 1, "inverse_condition_mean": 1, "isolation_dB": 1, "servo_moment_peak_Nm": -1}
OBJECTIVE_LABELS = {
    "workspace_volume_m3": "workspace volume [dm^3]",
    "inverse_condition_mean": "mean 1 / cond",
    "isolation_dB": "study 1 isolation [dB]",
    "servo_moment_peak_Nm": "peak servo moment [N m]",
}
METRICS = (
    *OBJECTIVES,
    "workspace_cells",
    "workspace_components",
    "workspace_cell_m",
    "inverse_condition_min",
    "home_condition_number",
    "home_clearance_min_m",
    *(f"boundary_share_{k}" for k in WORKSPACE_LIMITS),
    *(f"isolation_dB_{d}" for d in ("x", "y", "z", "alpha", "beta")),
    "servo_moment_rms_Nm",
    "servo_moment_peak_usage",
    "stopped_at_limit",
    "simulated_s",
)
#: The isolation run unless the case says otherwise.
DEFAULT_RUN = {"study.rung": "3 + one-sample delay", "study.duration": 6.0, "excitation.seed": 1}
PARAMETERS: dict[str, Param] = {**RUN_PARAMETERS, "search.cell": Param("float")}
#: The searched ranges of the command (SI units, angles in rad): the reference (0.50, 0.30, 20 deg, 20 deg,
#: 0.75 m, 32 mm) inside each.
RANGES: dict[str, tuple[float, float]] = {
    "anchors.base_radius": (0.40, 0.60),
    "anchors.platform_radius": (0.20, 0.40),
    "anchors.base_pair_angle": (math.radians(10.0), math.radians(40.0)),
    "anchors.platform_pair_angle": (math.radians(10.0), math.radians(40.0)),
    "anchors.height": (0.65, 0.85),
    "design.screw_lead": (0.010, 0.040),
}


def _check(params: Mapping[str, Any]) -> None:
    _check_run("noise")({k: v for k, v in params.items() if k != "search.cell"})
    v = params.get("search.cell")
    if v is not None and not v > 0:
        raise SweepSpecError(f"search.cell = {v!r}: must be > 0 [m]")


@register_study(
    "design_search",
    metrics=METRICS,
    parameters=PARAMETERS,
    check=_check,
    description="design search: workspace volume, mean 1/cond, study 1's isolation and peak servo moment",
)
def design_search(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """The design search's metrics of one design (see the module docstring)."""
    from ..kinematics import scaled_jacobian
    from ..workspace import check_pose

    design = context.design
    home = design.home_pose
    rep = check_pose(design, home)  # legs interfering at home: the case fails with the workspace's error
    ws = grid_workspace(design, params.get("search.cell", DEFAULT_CELL))
    out: dict[str, Any] = {
        "workspace_volume_m3": ws.volume,
        "workspace_cells": float(ws.region.sum()),
        "workspace_components": float(ws.components),
        "workspace_cell_m": ws.cell,
        "inverse_condition_mean": float(np.mean(ws.inverse_condition)) if ws.region.any() else math.nan,
        "inverse_condition_min": float(np.min(ws.inverse_condition)) if ws.region.any() else math.nan,
        "home_condition_number": float(np.linalg.cond(scaled_jacobian(design, _home_jacobian(design)))),
        "home_clearance_min_m": float(np.min(rep.leg_clearance)),
    }
    out |= {f"boundary_share_{k}": float(ws.boundary_share[i]) for i, k in enumerate(WORKSPACE_LIMITS)}
    run = {**DEFAULT_RUN, **{k: v for k, v in params.items() if k != "search.cell"}}
    m = run_metrics(*closed_loop_run("isolation", run, context))
    out |= {k: m[k] for k in METRICS if k in m}
    out["isolation_dB"] = min(m.get("isolation_dB_alpha", math.nan), m.get("isolation_dB_beta", math.nan))
    peak = m.get("servo_moment_peak_Nm", math.nan)
    out["servo_moment_peak_usage"] = peak / design.motor_torque_peak
    return out


def _home_jacobian(design) -> np.ndarray:
    from ..kinematics import leg_lengths_and_jacobian

    return leg_lengths_and_jacobian(design, design.home_pose)[1]


# --------------------------------------------------------------------------------------------------- the spec
def search_cases(samples: int | None = None, grid: int | None = None, seed: int = 0) -> list[dict[str, Any]]:
    """The command's designs: case 0 the reference design, then ``samples`` seeded Latin-hypercube draws of
    :data:`RANGES` or the full grid of ``grid`` levels per range; each lead with its paired motor."""
    from .params import symmetric_parameters

    ref = symmetric_parameters(_reference())
    assert ref is not None
    first = {f"anchors.{k}": ref[k] for k in ("base_radius", "platform_radius", "base_pair_angle",
                                               "platform_pair_angle", "height")}  # fmt: skip
    rows = [{**first, "design.screw_lead": _reference().screw_lead}]
    names = list(RANGES)
    if grid is not None:
        levels = [np.linspace(lo, hi, grid) if grid > 1 else [0.5 * (lo + hi)] for lo, hi in RANGES.values()]
        rows += [dict(zip(names, map(float, combo), strict=True)) for combo in itertools.product(*levels)]
    else:
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(names), seed=np.random.default_rng([seed, 0xD5])).random(samples or 0)
        lo, hi = np.array([r[0] for r in RANGES.values()]), np.array([r[1] for r in RANGES.values()])
        rows += [dict(zip(names, map(float, lo + (hi - lo) * x), strict=True)) for x in u]
    return [{**r, **paired_drive(r["design.screw_lead"])} for r in rows]


def _reference():
    from ..design import HexapodDesign

    return HexapodDesign.default()


def search_spec(samples: int | None = 200, grid: int | None = None, seed: int = 0, **fixed: Any):
    """The sweep spec of the command (:func:`search_cases`), ``fixed`` adding study parameters
    (``"study.duration"``, ``"search.cell"``...)."""
    from .spec import SweepSpec

    return SweepSpec.explicit("design_search", search_cases(samples, grid, seed), fixed={**DEFAULT_RUN, **fixed},
                              seed=seed, name="design search")  # fmt: skip


# ---------------------------------------------------------------------------------------- from the store alone
def _has_error(ds) -> np.ndarray:
    return np.array([bool(str(e)) for e in ds["error"].values], dtype=bool)


def objectives(ds) -> tuple[np.ndarray, np.ndarray]:
    """``(values (n, 4), feasible (n,))``: the objectives of :data:`OBJECTIVES` per case, signed so that larger is
    better; feasible: done, no error, the isolation run completed, every objective finite."""
    v = np.stack([np.asarray(ds[k].values, dtype=float) * s for k, s in OBJECTIVES.items()], axis=1)
    ok = np.asarray(ds["done"].values, dtype=bool) & ~_has_error(ds)
    ok &= np.asarray(ds["stopped_at_limit"].values, dtype=float) == 0.0
    ok &= np.all(np.isfinite(v), axis=1)
    return v, ok


def case_design(ds, index: int):
    """The design of case ``index``, rebuilt from the store (its base design and the case's parameters); checked
    against the stored design hash."""
    from ..design_io import design_from_dict
    from .cases import split
    from .params import apply_design
    from .spec import design_hash, tomllib

    spec = json.loads(ds.attrs["spec"])
    base = design_from_dict(tomllib.loads(ds.attrs["base_design"]), "the store's base design")
    overrides, _ = split({**spec["fixed"], **spec["cases"][index]})
    d = apply_design(base, overrides)
    if design_hash(d) != str(ds["design_hash"].values[index]):
        raise SweepSpecError(f"case {index}: the rebuilt design differs from the one computed (design hash)")
    return d.replace(name=f"design_search_{index}")


def summarize(ds) -> dict[str, Any]:
    """The search's summary from its store: counts, the reference (case 0), the Pareto front and the designs that
    dominate the reference, each with its parameters and metrics, and the versions."""
    from .search_metrics import dominates

    v, ok = objectives(ds)
    spec = json.loads(ds.attrs["spec"])
    done = np.asarray(ds["done"].values, dtype=bool)
    front = pareto_front(np.where(ok[:, None], v, np.nan))
    better = ok & dominates(np.where(ok[:, None], v, np.nan), v[0]) if ok[0] else np.zeros(len(ok), dtype=bool)

    def row(i: int) -> dict[str, Any]:
        m = {k: float(ds[k].values[i]) for k in METRICS}
        return {"case": i, "parameters": spec["cases"][i], "metrics": m, "on_front": bool(front[i])}

    errors = [str(e) for e in ds["error"].values if str(e)]
    kinds: dict[str, int] = {}
    for e in errors:
        kinds[e.split(":")[0]] = kinds.get(e.split(":")[0], 0) + 1
    return {
        "cases": int(done.size), "done": int(done.sum()), "failed": len(errors), "failures": kinds,
        "stopped": int(np.nansum(np.asarray(ds["stopped_at_limit"].values, dtype=float))),
        "feasible": int(ok.sum()), "front": [int(i) for i in np.flatnonzero(front)],
        "reference": row(0) if done[0] else None, "dominating": [row(int(i)) for i in np.flatnonzero(better)],
        "fixed": spec["fixed"], "spec_hash": ds.attrs["spec_hash"], "versions": _versions(ds),
    }  # fmt: skip


def _versions(ds) -> dict[str, str]:
    import importlib.metadata as md

    out = {"hexapod_pin (store)": str(ds.attrs.get("hexapod_pin_version", "?"))}
    for name in ("numpy", "scipy", "numba", "pin", "dask", "xarray", "zarr"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            continue
    return out


def summary_markdown(s: Mapping[str, Any]) -> str:
    """The summary as Markdown: the counts, then the reference and the dominating designs."""
    deg = math.degrees
    failures = ", ".join(f"{k} {n}" for k, n in s["failures"].items()) or "none"
    lines = [
        f"{s['done']} of {s['cases']} designs done: {s['failed']} failed ({failures}), {s['stopped']} isolation runs "
        f"stopped at a limit, {s['feasible']} feasible; {len(s['front'])} on the Pareto front; "
        f"{len(s['dominating'])} dominate the reference (case 0).",
        "",
        "| case | r_B [m] | r_P [m] | pair B [deg] | pair P [deg] | height [m] | lead [mm] | volume [dm^3] "
        "| mean 1/cond | isolation [dB] | peak moment [N m] | / motor peak |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in [s["reference"], *s["dominating"]] if s["reference"] else []:
        p, m = r["parameters"], r["metrics"]
        lines.append(
            f"| {r['case']} | {p['anchors.base_radius']:.3f} | {p['anchors.platform_radius']:.3f} | "
            f"{deg(p['anchors.base_pair_angle']):.1f} | {deg(p['anchors.platform_pair_angle']):.1f} | "
            f"{p['anchors.height']:.3f} | {1e3 * p['design.screw_lead']:.1f} | {1e3 * m['workspace_volume_m3']:.1f} | "
            f"{m['inverse_condition_mean']:.4f} | {m['isolation_dB']:.2f} | {m['servo_moment_peak_Nm']:.3f} | "
            f"{m['servo_moment_peak_usage']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def plot_pareto(ds, path: str | Path) -> Path:
    """Every pair of the four objectives: the feasible designs, the Pareto front, those that dominate the
    reference and the reference itself; drawn from the store alone."""
    from matplotlib.figure import Figure

    from .search_metrics import dominates

    v, ok = objectives(ds)
    w = np.where(ok[:, None], v, np.nan)
    front = pareto_front(w)
    better = dominates(w, v[0]) if ok[0] else np.zeros(len(ok), dtype=bool)
    names = list(OBJECTIVES)
    shown = v * np.array(list(OBJECTIVES.values()))  # back to the metrics' own signs
    shown[:, 0] *= 1e3  # dm^3
    fig = Figure(figsize=(13, 8))
    axes = fig.subplots(2, 3).ravel()
    for ax, (a, b) in zip(axes, itertools.combinations(range(4), 2), strict=True):
        ax.scatter(shown[ok, a], shown[ok, b], s=10, c="0.75", label="feasible designs")
        ax.scatter(shown[front, a], shown[front, b], s=18, c="tab:blue", label="Pareto front")
        ax.scatter(shown[better, a], shown[better, b], s=40, facecolors="none", edgecolors="tab:red", lw=1.4,
                   label="dominate the reference")  # fmt: skip
        if ok[0]:
            ax.scatter(shown[0, a], shown[0, b], s=140, marker="*", c="k", label="reference", zorder=4)
        ax.set_xlabel(OBJECTIVE_LABELS[names[a]])
        ax.set_ylabel(OBJECTIVE_LABELS[names[b]])
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(f"Design search: {int(ok.sum())} feasible of {ok.size} designs, {int(front.sum())} on the "
                 f"Pareto front, {int(better.sum())} dominate the reference")  # fmt: skip
    fig.tight_layout()
    return save_figure(fig, path)


def write_outputs(store: str | Path, out: str | Path) -> dict[str, Any]:
    """The summary (JSON, Markdown), the Pareto plot and the dominating designs' files, from the store alone."""
    from ..design_io import save_design
    from .store import open_results

    out = Path(out)
    ds = open_results(store)
    summary = summarize(ds)
    files = []
    for r in summary["dominating"]:
        d = case_design(ds, r["case"])
        files.append(save_design(d, out / "designs" / f"{d.name}.toml"))
        r["file"] = f"designs/{d.name}.toml"
    atomic_write(out / "design_search.json", json_text(summary))
    atomic_write(out / "design_search.md", summary_markdown(summary))
    plot_pareto(ds, out / "design_search.png")
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.sweeps.design_search``: see the module docstring; returns the exit status."""
    from .._entry import ArgumentParser, run_entry

    def body() -> int:
        from .engine import run_sweep

        ap = ArgumentParser(prog="python -m hexapod_pin.sweeps.design_search", description=__doc__.split("\n")[0])
        ap.add_argument("--out", type=Path, required=True, help="output folder (store, tables, plot, designs)")
        size = ap.add_mutually_exclusive_group()
        size.add_argument("--samples", type=int, help="Latin-hypercube designs besides the reference (default 200)")
        size.add_argument("--grid", type=int, help="a full grid of N levels per parameter instead (N^6 designs)")
        ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
        ap.add_argument("--cell", type=float, default=DEFAULT_CELL, help=f"workspace grid cell [m] ({DEFAULT_CELL})")
        ap.add_argument("--rung", default=DEFAULT_RUN["study.rung"], help="study 1's ladder rung")
        ap.add_argument("--isolation-duration", type=float, default=DEFAULT_RUN["study.duration"],
                        help=f"study 1's duration [s] (default {DEFAULT_RUN['study.duration']})")  # fmt: skip
        where = ap.add_mutually_exclusive_group()
        where.add_argument("--scheduler", help="a Dask scheduler's address (default: a local cluster)")
        where.add_argument("--serial", action="store_true", help="run in this process")
        ap.add_argument("--workers", type=int, help="worker processes of the local cluster")
        ap.add_argument("--no-run", action="store_true", help="only redraw the outputs from DIR/design_search.zarr")
        ap.add_argument("--quiet", action="store_true", help="no progress bar")
        a = ap.parse_args(argv)
        if a.samples is not None and a.samples < 0:
            ap.error(f"--samples: must be >= 0, got {a.samples}")
        if a.grid is not None and not 1 <= a.grid <= 6:
            ap.error(f"--grid: expected 1 to 6 levels per parameter, got {a.grid}")
        if not (math.isfinite(a.cell) and a.cell > 0):
            ap.error(f"--cell: expected a cell edge > 0 [m], got {a.cell}")
        if not (math.isfinite(a.isolation_duration) and a.isolation_duration > 0):
            ap.error(f"--isolation-duration: must be > 0 [s], got {a.isolation_duration}")
        store = a.out / "design_search.zarr"
        if not a.no_run:
            samples = 200 if a.samples is None and a.grid is None else a.samples
            spec = search_spec(samples, a.grid, a.seed, **{"study.rung": a.rung, "study.duration":
                               a.isolation_duration, "search.cell": a.cell})  # fmt: skip
            a.out.mkdir(parents=True, exist_ok=True)
            run_sweep(spec, store, scheduler=a.scheduler, serial=a.serial, workers=a.workers, progress=not a.quiet)
        summary = write_outputs(store, a.out)
        print(summary_markdown(summary), end="")
        return 0

    return run_entry(body)


if __name__ == "__main__":
    sys.exit(main())
