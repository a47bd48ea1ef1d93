"""Monte Carlo robustness: how much isolation survives real payload, manufacturing and sensor errors.

The study ``robustness`` runs, per case, study 1 (isolation) and study 2 (tracking) on rung 4 of the ladder
(reduced model, one-sample delay, MEMS IMU noise; ``study.rung`` and ``study.*`` change it) with three kinds of
error:

- the **controller's payload model** is wrong: mass by the relative ``robust.payload_mass_error``, centre of
  gravity by ``robust.payload_com_error_x``/``_y``/``_z`` [m] in {M}, inertia by the relative
  ``robust.payload_inertia_error`` (the plant keeps the true payload);
- the **plant's anchors** are off by a normal error of ``robust.anchor_tolerance`` [m] (1-sigma, each coordinate
  of each of the 12 anchors, drawn from the case's seed), while the controller keeps the nominal anchors;
- the **noise**: the base noise and the IMU noise come from the case's own seed.

``python -m hexapod_pin.sweeps.robustness --out DIR [--samples 200] [--serial | --scheduler tcp://...]`` draws
the seeded sample (:data:`DEFAULT_DISTRIBUTIONS`), runs it on the sweep engine into ``DIR/robustness.zarr``
(rerun: only what is missing), and writes ``DIR/robustness.json`` and ``.md`` (median, 5th and 95th percentiles
and the worst case of study 1's isolation and study 2's path error) and ``DIR/robustness.png``. See
``docs/sweeps.md``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_io import atomic_write, json_text, save_figure
from .builtin import RUN_PARAMETERS, run_metrics, run_parameter_check, study_config
from .params import Param
from .registry import CaseContext, register_study

#: The rung the cases run on unless ``study.rung`` says otherwise.
DEFAULT_RUNG = "4 + IMU noise"
#: The sample of the command, with its reasons: a payload weighed and measured on a bench (mass to 3 %, centre
#: of gravity to 5 mm, inertia to 10 %), anchors jig-bored to 0.2 mm (1-sigma per coordinate; ISO 2768-m
#: allows +-0.8 mm over 0.4-1 m), and every case its own noise.
DEFAULT_DISTRIBUTIONS: dict[str, dict[str, list[float]]] = {
    "robust.payload_mass_error": {"normal": [0.0, 0.03]},
    "robust.payload_com_error_x": {"normal": [0.0, 0.005]},
    "robust.payload_com_error_y": {"normal": [0.0, 0.005]},
    "robust.payload_com_error_z": {"normal": [0.0, 0.005]},
    "robust.payload_inertia_error": {"normal": [0.0, 0.10]},
}
DEFAULT_ANCHOR_TOLERANCE = 2e-4
#: Study 1's and study 2's metrics stored per case (paper units: dB, mm, N m).
ISOLATION_METRICS = ("isolation_dB_alpha", "isolation_dB_beta", "isolation_dB_x", "isolation_dB_y", "isolation_dB_z")
TRACKING_METRICS = ("path_xy_rms_mm", "path_xy_max_mm", "vertical_max_mm")
METRICS = (
    *ISOLATION_METRICS,
    "isolation_servo_moment_peak_Nm",
    "isolation_stopped_at_limit",
    *TRACKING_METRICS,
    "tracking_servo_moment_peak_Nm",
    "tracking_stopped_at_limit",
    "anchor_error_max_m",
)
PARAMETERS: dict[str, Param] = {
    **{k: v for k, v in RUN_PARAMETERS.items() if k.startswith("study.")},
    "robust.payload_mass_error": Param("float"),
    "robust.payload_com_error_x": Param("float"),
    "robust.payload_com_error_y": Param("float"),
    "robust.payload_com_error_z": Param("float"),
    "robust.payload_inertia_error": Param("float"),
    "robust.anchor_tolerance": Param("float"),
    "robust.isolation_duration": Param("float"),
    "robust.tracking_duration": Param("float"),
}


def _check(params: Mapping[str, Any]) -> None:
    from .params import SweepSpecError

    run_parameter_check("noise")({k: v for k, v in params.items() if k.startswith("study.")})
    for k in ("robust.anchor_tolerance", "robust.isolation_duration", "robust.tracking_duration"):
        v = params.get(k)
        if v is not None and not (v >= 0 if k == "robust.anchor_tolerance" else v > 0):
            raise SweepSpecError(f"{k} = {v!r}: must be {'>= 0' if k == 'robust.anchor_tolerance' else '> 0'}")
    for k in ("robust.payload_mass_error", "robust.payload_inertia_error"):
        v = params.get(k)
        if v is not None and not v > -1.0:
            raise SweepSpecError(f"{k} = {v!r}: a relative error must be > -1 (the model's value stays positive)")


def perturbed_anchors(design, tolerance: float, seed: int):
    """The design with every anchor coordinate displaced by a seeded normal error of ``tolerance`` [m]
    (1-sigma); returns ``(design, largest displacement [m])``."""
    rng = np.random.default_rng([seed, 0xA7C4])
    db = rng.normal(0.0, tolerance, (6, 3))
    dp = rng.normal(0.0, tolerance, (6, 3))
    moved = design.replace(
        base_anchors=design.base_anchors + db, platform_anchors=design.platform_anchors + dp, name=design.name
    )
    return moved, float(max(np.abs(db).max(), np.abs(dp).max()))


@register_study(
    "robustness",
    metrics=METRICS,
    parameters=PARAMETERS,
    check=_check,
    description="Monte Carlo robustness: studies 1 and 2 with payload-model, anchor and noise errors",
)
def robustness(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """Study 1 and study 2 of one case (see the module docstring)."""
    from ..control.controllers import InternalModel, perturbed_payload
    from ..simulation.plant import Plant
    from ..studies.paper import run_study

    nominal = context.design
    plant_design, moved = perturbed_anchors(nominal, params.get("robust.anchor_tolerance", 0.0), context.seed)
    model_design = perturbed_payload(
        nominal,
        1.0 + params.get("robust.payload_mass_error", 0.0),
        [params.get(f"robust.payload_com_error_{a}", 0.0) for a in "xyz"],
        1.0 + params.get("robust.payload_inertia_error", 0.0),
    )
    out: dict[str, Any] = {"anchor_error_max_m": moved}
    built: dict[tuple, Any] = {}  # the plant and the internal model, built once per case for both studies
    for study, metrics in (("isolation", ISOLATION_METRICS), ("tracking", TRACKING_METRICS)):
        p = {k: v for k, v in params.items() if k.startswith("study.")}
        p.setdefault("study.rung", DEFAULT_RUNG)
        p.setdefault("study.duration", params.get(f"robust.{study}_duration", 15.0 if study == "isolation" else 10.0))
        config = study_config(study, p, context.seed)
        if ("internal", config.model) not in built:
            make = InternalModel.full if config.model == "full" else InternalModel.reduced
            built["internal", config.model] = make(model_design)
        saturation = True if config.saturation else None
        if ("plant", config.dt, saturation) not in built:
            built["plant", config.dt, saturation] = Plant(plant_design, dt=config.dt, saturation=saturation)
        internal, plant = built["internal", config.model], built["plant", config.dt, saturation]
        result, run = run_study(config, nominal, plant=plant, internal=internal)
        m = run_metrics(result, config, run)
        out |= {k: m[k] for k in metrics if k in m}
        out[f"{study}_servo_moment_peak_Nm"] = m.get("servo_moment_peak_Nm", math.nan)
        out[f"{study}_stopped_at_limit"] = m["stopped_at_limit"]
    return out


def monte_carlo_spec(samples: int = 200, seed: int = 0, **fixed: Any):
    """The sweep spec of the command: ``samples`` seeded draws of :data:`DEFAULT_DISTRIBUTIONS`, the anchors at
    :data:`DEFAULT_ANCHOR_TOLERANCE`; ``fixed`` adds or overrides fixed parameters (``"study.rung"``...)."""
    from .spec import SweepSpec

    fixed = {"robust.anchor_tolerance": DEFAULT_ANCHOR_TOLERANCE, **fixed}
    return SweepSpec.monte_carlo(
        "robustness", DEFAULT_DISTRIBUTIONS, samples, fixed=fixed, seed=seed, name="Monte Carlo robustness"
    )


def _has_error(ds) -> np.ndarray:
    """Per case: whether the store holds an error for it (bool, the case shape)."""
    errors = ds["error"].values
    return np.array([bool(str(e)) for e in errors.ravel()], dtype=bool).reshape(errors.shape)


def summarize(ds) -> dict[str, Any]:
    """Median, 5th and 95th percentiles and the worst case of each metric over the done cases of a store's
    Dataset (worst: the lowest isolation, the largest path error), and the case counts."""
    done = np.asarray(ds["done"].values, dtype=bool)
    failed = done & _has_error(ds)
    ok = done & ~failed
    out: dict[str, Any] = {"cases": int(done.size), "done": int(done.sum()), "failed": int(failed.sum())}
    for k in ("isolation_stopped_at_limit", "tracking_stopped_at_limit"):
        out[k.replace("_at_limit", "")] = int(np.nansum(np.asarray(ds[k].values)[ok]))
    stats = {}
    for k in (*ISOLATION_METRICS, *TRACKING_METRICS, "isolation_servo_moment_peak_Nm", "tracking_servo_moment_peak_Nm"):
        v = np.asarray(ds[k].values, dtype=float)[ok]
        v = v[np.isfinite(v)]
        if v.size == 0:
            continue
        worst = float(v.min()) if k.startswith("isolation_dB") else float(v.max())
        p5, p50, p95 = (float(x) for x in np.percentile(v, [5.0, 50.0, 95.0]))
        stats[k] = {"n": int(v.size), "median": p50, "p5": p5, "p95": p95, "worst": worst}
    out["metrics"] = stats
    return out


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """The summary as a Markdown table."""
    lines = [
        f"{summary['done']} of {summary['cases']} cases done, {summary['failed']} failed; runs stopped at a limit: "
        f"{summary['isolation_stopped']} (study 1), {summary['tracking_stopped']} (study 2).",
        "",
        "| metric | median | 5 % | 95 % | worst |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for k, s in summary["metrics"].items():
        lines.append(f"| {k} | {s['median']:.4g} | {s['p5']:.4g} | {s['p95']:.4g} | {s['worst']:.4g} |")
    return "\n".join(lines) + "\n"


def plot_distributions(ds, path: str | Path) -> Path:
    """Histograms of study 1's alpha and beta isolation and study 2's RMS path error, with their percentiles."""
    from matplotlib.figure import Figure

    done = np.asarray(ds["done"].values, dtype=bool) & ~_has_error(ds)
    fig = Figure(figsize=(12, 3.6))
    axes = fig.subplots(1, 3)
    for ax, (k, label) in zip(
        axes,
        (
            ("isolation_dB_alpha", "study 1: isolation alpha [dB]"),
            ("isolation_dB_beta", "study 1: isolation beta [dB]"),
            ("path_xy_rms_mm", "study 2: RMS path error [mm]"),
        ),
        strict=True,
    ):
        v = np.asarray(ds[k].values, dtype=float)[done]
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=max(5, min(30, v.size // 5)), color="tab:blue", alpha=0.8)
            for q, style in ((5, ":"), (50, "-"), (95, ":")):
                ax.axvline(np.percentile(v, q), color="k", ls=style, lw=1)
        ax.set_xlabel(label)
        ax.set_ylabel("cases")
    fig.suptitle(f"Monte Carlo robustness, {int(done.sum())} cases (lines: 5 %, median, 95 %)")
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.sweeps.robustness``: see the module docstring; returns the exit status."""
    from .._entry import ArgumentParser, run_entry

    def body() -> int:
        from .engine import run_sweep
        from .store import open_results

        ap = ArgumentParser(prog="python -m hexapod_pin.sweeps.robustness", description=__doc__.split("\n")[0])
        ap.add_argument("--out", type=Path, required=True, help="output folder (the store, table and plot)")
        ap.add_argument("--samples", type=int, default=200, help="Monte Carlo samples (default 200)")
        ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
        ap.add_argument("--rung", default=DEFAULT_RUNG, help=f"the ladder rung (default {DEFAULT_RUNG!r})")
        ap.add_argument("--isolation-duration", type=float, default=15.0, help="study 1's duration [s]")
        ap.add_argument("--tracking-duration", type=float, default=10.0, help="study 2's duration [s]")
        where = ap.add_mutually_exclusive_group()
        where.add_argument("--scheduler", help="a Dask scheduler's address (default: a local cluster)")
        where.add_argument("--serial", action="store_true", help="run in this process")
        ap.add_argument("--workers", type=int, help="worker processes of the local cluster")
        ap.add_argument("--quiet", action="store_true", help="no progress bar")
        a = ap.parse_args(argv)
        if a.samples < 1:
            ap.error(f"--samples: must be >= 1, got {a.samples}")
        spec = monte_carlo_spec(
            a.samples,
            a.seed,
            **{
                "study.rung": a.rung,
                "robust.isolation_duration": a.isolation_duration,
                "robust.tracking_duration": a.tracking_duration,
            },
        )
        store = a.out / "robustness.zarr"
        a.out.mkdir(parents=True, exist_ok=True)
        run_sweep(spec, store, scheduler=a.scheduler, serial=a.serial, workers=a.workers, progress=not a.quiet)
        ds = open_results(store)
        summary = summarize(ds)
        atomic_write(a.out / "robustness.json", json_text(summary))
        atomic_write(a.out / "robustness.md", summary_markdown(summary))
        plot_distributions(ds, a.out / "robustness.png")
        print(summary_markdown(summary), end="")
        return 0

    return run_entry(body)


if __name__ == "__main__":
    sys.exit(main())
