"""Sweep engine figures: per-case overhead (serial), model reuse on a worker, 1 vs 2 workers on study 1.

Run ``python benchmarks/bench_sweeps.py [--cases 8] [--duration 1.0]``; prints one JSON document.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path


def overhead(tmp: Path, n: int = 200) -> dict:
    """Per-case cost of the engine (serial, store writes included) against calling the study directly."""
    from hexapod_pin.sweeps import SweepSpec, run_sweep
    from hexapod_pin.sweeps.engine import prepare
    from hexapod_pin.sweeps.registry import CaseContext

    spec = SweepSpec.monte_carlo("kinematics", {"pose.z": {"uniform": [0.7, 0.8]}}, n, seed=1)
    study, _, tasks, _ = prepare(spec)
    study.function(tasks[0][1], CaseContext(*tasks[0][:1], tasks[0][4], tasks[0][2], tasks[0][3]))  # warm up
    t0 = time.perf_counter()
    for i, own, design, dh, seed in tasks:
        study.function(own, CaseContext(i, seed, design, dh))
    direct = (time.perf_counter() - t0) / n
    warm = SweepSpec.monte_carlo("kinematics", {"pose.z": {"uniform": [0.7, 0.8]}}, 2, seed=2)
    run_sweep(warm, tmp / "warm.zarr", serial=True, progress=False)  # the imports (xarray, zarr, tqdm)
    t0 = time.perf_counter()
    run_sweep(spec, tmp / "overhead.zarr", serial=True, progress=False)
    engine = (time.perf_counter() - t0) / n
    # a slow study's cases are written one at a time: the cost of writing one case
    from hexapod_pin.sweeps.engine import run_case
    from hexapod_pin.sweeps.store import ResultStore

    rs = ResultStore(tmp / "overhead.zarr")
    rec = run_case(study.function, study.metrics, dict(study.arrays), *tasks[0])
    t0 = time.perf_counter()
    for _ in range(20):
        rs.write_cases([rec], 1)
    one = (time.perf_counter() - t0) / 20
    return {
        "cases": n,
        "direct_ms": 1e3 * direct,
        "engine_ms": 1e3 * engine,
        "overhead_ms": 1e3 * (engine - direct),
        "write_one_case_ms": 1e3 * one,
    }


def model_reuse() -> dict:
    """Building the plant and the reduced internal model of one design (what the worker cache saves per case)."""
    from hexapod_pin import HexapodDesign
    from hexapod_pin.control.controllers import InternalModel
    from hexapod_pin.simulation.plant import Plant

    d = HexapodDesign.default()
    Plant(d, dt=1e-3)
    InternalModel.reduced(d)
    t0 = time.perf_counter()
    for _ in range(5):
        Plant(d, dt=1e-3)
        InternalModel.reduced(d)
    return {"plant_and_internal_model_build_ms": 1e3 * (time.perf_counter() - t0) / 5}


def workers(tmp: Path, n_workers: int, cases: int, duration: float) -> dict:
    """Study 1 over ``cases`` payload masses on a local cluster: cold (start-up included) and warm throughput,
    and each worker's first-case against later-case times."""
    from distributed import Client, LocalCluster

    from hexapod_pin.sweeps import SweepSpec, open_results, run_sweep

    masses = [10.0 + 2.0 * i for i in range(cases)]
    spec = SweepSpec.grid("isolation", {"design.payload.mass": masses}, fixed={"study.duration": duration})
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None)
    with Client(cluster) as client:
        cold = run_sweep(spec, tmp / f"cold{n_workers}.zarr", client=client, progress=False)
        cold_wall = time.perf_counter() - t0
        ds = open_results(tmp / f"cold{n_workers}.zarr").load()
        times: dict[str, list[float]] = {}
        for w, t in zip(ds["worker"].values.ravel(), ds["wall_time_s"].values.ravel(), strict=True):
            times.setdefault(str(w), []).append(float(t))
        warm_spec = SweepSpec.grid("isolation", {"design.payload.mass": masses}, fixed={"study.duration": duration},
                                   seed=1)  # fmt: skip
        t1 = time.perf_counter()
        warm = run_sweep(warm_spec, tmp / f"warm{n_workers}.zarr", client=client, progress=False)
        warm_wall = time.perf_counter() - t1
    cluster.close()
    assert cold.failed == warm.failed == 0
    return {
        "workers": n_workers,
        "cases": cases,
        "duration_s": duration,
        "cold_wall_s": cold_wall,
        "warm_wall_s": warm_wall,
        "warm_cases_per_s": cases / warm_wall,
        "case_times_by_worker_s": times,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--skip-workers", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweeps_"))
    try:
        out: dict = {"load_average": os.getloadavg(), "cpus": os.cpu_count()}
        out["overhead"] = overhead(tmp)
        out["model_reuse"] = model_reuse()
        if not args.skip_workers:
            one = workers(tmp, 1, args.cases, args.duration)
            two = workers(tmp, 2, args.cases, args.duration)
            out["one_worker"], out["two_workers"] = one, two
            out["speed_up_warm"] = one["warm_wall_s"] / two["warm_wall_s"]
            out["speed_up_cold"] = one["cold_wall_s"] / two["cold_wall_s"]
        out["load_average_end"] = os.getloadavg()
        print(json.dumps(out, indent=2))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
