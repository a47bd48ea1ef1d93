"""Throughput: simulated seconds per wall second per core at 1 kHz with RK4 (study 1 under control).

Side by side in one run, medians of interleaved rounds:

1. In one process (one core): the one-case-at-a-time loop (:func:`hexapod_pin.studies.run_study` per case) against
   the lockstep batch (:func:`hexapod_pin.batch_studies.run_study_batch`) on the same ``--batch`` cases (other
   noise seeds, one design and settings).
2. Sweeps (:func:`hexapod_pin.sweeps.run_sweep`) on a local Dask cluster of 1 and of 2 worker processes with one
   thread each: the engine's lockstep batches of 8 (``batch_size=8``) and one case per task (``batch_size=1``);
   the scaling 2 : 1.

Run ``python benchmarks/bench_throughput.py [--duration 1] [--batch 8] [--cases 32] [--repeats 3]``;
``--quick`` is a smoke run (figures meaningless). Writes ``throughput.json`` and ``throughput.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import RESULTS, write_report

#: The issue's targets: per core in aggregate, the batch against the one-case loop, two workers against one.
TARGET_PER_CORE, TARGET_BATCH_RATIO, TARGET_SCALING = 25.0, 2.5, 1.7


def in_process(duration: float, batch: int, repeats: int) -> dict:
    """The one-case loop and the lockstep batch on the same cases, interleaved rounds (one core)."""
    from hexapod_pin import HexapodDesign
    from hexapod_pin.batch_studies import run_study_batch
    from hexapod_pin.simulation import Plant
    from hexapod_pin.studies import StudyConfig, run_study, study_internal_model

    design = HexapodDesign.default()
    configs = [StudyConfig(duration=duration, clamp_until=0.0, settle=0.25 * duration, seed=s)
               for s in range(1, batch + 1)]  # fmt: skip
    plant = Plant(design, dt=configs[0].dt)
    internal = study_internal_model(design, configs[0])
    one = [run_study(c, design, plant=plant, internal=internal) for c in configs[:1]]
    both = run_study_batch(configs[:1], design, plant=plant, internal=internal)
    assert np.array_equal(one[0][0].pose, both[0][0].pose)  # the same numbers (the tests check every array)
    import hexapod_pin.batch_simulation as bs

    def batch_run(parallel: bool):
        bs.RNEA_IN_PARALLEL = parallel
        try:
            return run_study_batch(configs, design, plant=plant, internal=internal)
        finally:
            bs.RNEA_IN_PARALLEL = True

    runs = {
        "one case at a time": lambda: [run_study(c, design, plant=plant, internal=internal) for c in configs],
        "lockstep batch": lambda: batch_run(True),
        "lockstep batch, rnea per case": lambda: batch_run(False),
    }
    walls: dict[str, list[float]] = {k: [] for k in runs}
    cpus: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(repeats):  # interleaved rounds: wall and CPU time (this process) of each
        for k, f in runs.items():
            c0, t0 = time.process_time(), time.perf_counter()
            f()
            walls[k].append(time.perf_counter() - t0)
            cpus[k].append(time.process_time() - c0)
    simulated = batch * duration
    rows = {}
    for k in runs:
        wall, cpu = float(np.median(walls[k])), float(np.median(cpus[k]))
        rows[k] = {"wall_s": wall, "cpu_s": cpu, "rate": simulated / wall, "rate_cpu": simulated / cpu,
                   "walls": walls[k], "cpus": cpus[k]}  # fmt: skip
    ratios = [a / b for a, b in zip(walls["one case at a time"], walls["lockstep batch"], strict=True)]
    ratios_cpu = [a / b for a, b in zip(cpus["one case at a time"], cpus["lockstep batch"], strict=True)]
    parallel_cpu = [a / b for a, b in zip(cpus["lockstep batch, rnea per case"], cpus["lockstep batch"], strict=True)]
    return {"cases": batch, "duration_s": duration, "rows": rows, "ratio": float(np.median(ratios)),
            "ratio_cpu": float(np.median(ratios_cpu)), "ratios": ratios, "ratios_cpu": ratios_cpu,
            "rnea_in_parallel_gain_cpu": float(np.median(parallel_cpu))}  # fmt: skip


def breakdown(batch: int, repeats: int = 5, number: int = 200) -> dict:
    """Where a batched step's time goes: each part of one lockstep step timed alone on a batch's end state
    (best of ``repeats`` x ``number`` calls), in us per case and step (an RK4 step has four crba, four rnea and
    four rates calls)."""
    import dataclasses
    import timeit

    import pinocchio as pin

    from hexapod_pin import HexapodDesign
    from hexapod_pin.batch_kernel import end_batch, observe_batch, rates_batch
    from hexapod_pin.batch_simulation import _Batch
    from hexapod_pin.control import StabilizationTracking
    from hexapod_pin.reference_design import BASE_PLATE_RADIUS
    from hexapod_pin.simulation import Plant
    from hexapod_pin.studies import StudyConfig, base_motion, study_internal_model
    from hexapod_pin.trajectories import FixedPose

    d = HexapodDesign.default()
    p = Plant(d, dt=1e-3)
    cfg = StudyConfig(duration=0.1, clamp_until=0.0)
    im = study_internal_model(d, cfg)
    bases = [base_motion(dataclasses.replace(cfg, seed=s), BASE_PLATE_RADIUS) for s in range(batch)]
    ref = FixedPose(np.array([0, 0, d.home_pose[2], 0, 0, 0.0]))
    bt = _Batch(p, [StabilizationTracking(im) for _ in range(batch)], [ref] * batch, bases, [None] * batch, 100, 1,
                1e-3, 0.1, 0.0, 0, 0.0)  # fmt: skip
    bt.run()
    m, dd, conv, act, ef = p.model.model, p.model.data, p.model.crba_convention, bt.active, p.energy_function()
    rk0, cb, work = bt.rk.copy(), np.ones(batch), np.zeros(batch)

    def us(f, per_step: int = 1) -> float:
        return per_step * min(timeit.repeat(f, number=number, repeat=repeats)) / number * 1e6 / batch

    def end():
        bt.rk[:] = rk0
        end_batch(act, bt.rk, 1e-3, True, bt.table, 12, bt.cf, bt.ci, bt.ws, bt.red.limits, work)

    parts = {
        "crba (4 per step)": us(lambda: [bt.M_t.__setitem__(b, pin.crba(m, dd, bt.tq[b], conv)) for b in act], 4),
        "rnea (4 per step)": us(
            lambda: [bt.h_t.__setitem__(b, pin.rnea(m, dd, bt.tq[b], bt.tv[b], bt.ta[b])) for b in act], 4
        ),
        "energy (computeMechanicalEnergy)": us(lambda: [ef(bt.tq[b], bt.tv[b]) for b in act]),
        "controller's rnea": us(lambda: [bt.c_tau.__setitem__(b, pin.rnea(im._m, im._d, *bt.c_views[b])) for b in act]),
        "compiled rates (4 per step)": us(
            lambda: rates_batch(act, bt.rk, 3, -1.0, bt.M_t, bt.h_t, bt.table, 10, 10, bt.cf, bt.ci, bt.ws), 4
        ),
        "compiled step end": us(end),
        "compiled records": us(
            lambda: observe_batch(act, bt.rk, bt.ws, bt.cf, bt.ci, 50, bt.pose, bt.twist, bt.legs, bt.closure, cb)
        ),
        "controller (all)": us(lambda: bt._control(50, 0.05)),
    }
    # Beside them: one compiled call's dispatch (the rates kernel on no case), per call; Pinocchio's
    # rneaInParallel on the batch's configurations (one thread), per case, against the loop of rnea calls above.
    none = np.zeros(0, dtype=np.int64)
    dispatch = batch * us(lambda: rates_batch(none, bt.rk, 3, -1.0, bt.M_t, bt.h_t, bt.table, 10, 10, bt.cf, bt.ci,
                                              bt.ws))  # fmt: skip
    nq, nv = m.nq, m.nv
    Q = np.asfortranarray(np.stack([bt.tq[b] for b in range(batch)], axis=1))
    V, A = (np.asfortranarray(np.stack([x[b] for b in range(batch)], axis=1)) for x in (bt.tv, bt.ta))
    tau = np.zeros((nv, batch), order="F")
    pool = pin.ModelPool(m, 1)
    pin.rneaInParallel(1, pool, Q, V, A, tau)
    same = all(np.array_equal(tau[:, b], pin.rnea(m, dd, bt.tq[b], bt.tv[b], bt.ta[b])) for b in range(batch))
    parallel = us(lambda: pin.rneaInParallel(1, pool, Q, V, A, tau))
    assert Q.shape == (nq, batch)
    pinocchio = sum(v for k, v in parts.items() if "rnea" in k or "crba" in k or "energy" in k)
    total = sum(v for k, v in parts.items() if k != "controller's rnea")
    return {"batch": batch, "us_per_case_step": parts, "pinocchio_us": pinocchio, "total_us": total,
            "pinocchio_share": pinocchio / total, "dispatch_us_per_call": dispatch,
            "rnea_loop_us_per_case": parts["rnea (4 per step)"] / 4, "rnea_in_parallel_us_per_case": parallel,
            "rnea_in_parallel_equal": same}  # fmt: skip


def sweeps(tmp: Path, duration: float, cases: int, repeats: int) -> dict:
    """Sweeps of ``cases`` noise seeds on 1 and 2 local workers: batched and one case per task."""
    from distributed import Client, LocalCluster

    from hexapod_pin.sweeps import SweepSpec, run_sweep

    def spec(n: int, offset: int) -> SweepSpec:
        seeds = list(range(offset, offset + n))
        fixed = {"study.duration": duration, "study.clamp_until": 0.0, "study.settle": 0.25 * duration}
        return SweepSpec.grid("isolation", {"excitation.seed": seeds}, fixed=fixed)

    out: dict = {}
    for n_workers in (1, 2):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None)
        walls: dict[str, list[float]] = {"batched": [], "one case per task": []}
        cpus: dict[str, list[float]] = {"batched": [], "one case per task": []}
        with Client(cluster) as client:
            run_sweep(spec(2 * n_workers, 10_000), tmp / f"warm{n_workers}.zarr", client=client, progress=False)
            for r in range(repeats):
                for name, size in (("batched", 8), ("one case per task", 1)):
                    c0 = sum(client.run(time.process_time).values())  # the workers' CPU time
                    t0 = time.perf_counter()
                    s = run_sweep(spec(cases, 1), tmp / f"w{n_workers}-{r}-{size}.zarr", client=client,
                                  progress=False, batch_size=size)  # fmt: skip
                    walls[name].append(time.perf_counter() - t0)
                    cpus[name].append(sum(client.run(time.process_time).values()) - c0)
                    assert s.failed == 0 and s.remaining == 0
        cluster.close()
        for name, w in walls.items():
            wall, cpu = float(np.median(w)), float(np.median(cpus[name]))
            rate = cases * duration / wall
            out[f"{n_workers} worker{'s' if n_workers > 1 else ''}, {name}"] = {
                "workers": n_workers, "wall_s": wall, "cpu_s": cpu, "rate": rate, "rate_per_core": rate / n_workers,
                "rate_cpu": cases * duration / cpu, "walls": w, "cpus": cpus[name],
            }  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated time per case [s]")
    ap.add_argument("--batch", type=int, default=8, help="cases of the in-process comparison")
    ap.add_argument("--cases", type=int, default=32, help="cases of each sweep")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-workers", action="store_true")
    ap.add_argument("--quick", action="store_true", help="a smoke run: tiny sizes, no cluster")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    if args.quick:
        args.duration, args.batch, args.repeats, args.skip_workers = 0.05, 2, 1, True
    load0 = os.getloadavg()
    result: dict = {"in_process": in_process(args.duration, args.batch, args.repeats)}
    result["breakdown"] = breakdown(args.batch, number=20 if args.quick else 200)
    if not args.skip_workers:
        tmp = Path(tempfile.mkdtemp(prefix="bench_throughput_"))
        try:
            result["sweeps"] = sweeps(tmp, args.duration, args.cases, args.repeats)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    result["load_average"] = [load0, os.getloadavg()]
    ip = result["in_process"]
    lines = [
        "| run | workers | wall [s] | simulated s per wall s | per worker | CPU [s] | simulated s per CPU s |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for k, r in ip["rows"].items():
        lines.append(f"| in process, {ip['cases']} cases, {k} | 1 | {r['wall_s']:.2f} | {r['rate']:.1f} | "
                     f"{r['rate']:.1f} | {r['cpu_s']:.2f} | {r['rate_cpu']:.1f} |")  # fmt: skip
    best = ip["rows"]["lockstep batch"]["rate"]
    met = "met" if ip["ratio"] >= TARGET_BATCH_RATIO else "missed"
    checks = [f"lockstep batch / one-case loop (median of the rounds' ratios): {ip['ratio']:.2f} in wall time, "
              f"{ip['ratio_cpu']:.2f} in CPU time (target >= {TARGET_BATCH_RATIO}: {met}); the batch with its rnea "
              f"per case takes {ip['rnea_in_parallel_gain_cpu']:.2f} x the CPU time of the batch with "
              "rneaInParallel"]  # fmt: skip
    if "sweeps" in result:
        sw = result["sweeps"]
        for k, r in sw.items():
            lines.append(f"| sweep of {args.cases} cases, {k} | {r['workers']} | {r['wall_s']:.2f} | {r['rate']:.1f} "
                         f"| {r['rate_per_core']:.1f} | {r['cpu_s']:.2f} | {r['rate_cpu']:.1f} |")  # fmt: skip
        for name in ("batched", "one case per task"):
            s = sw[f"2 workers, {name}"]["rate"] / sw[f"1 worker, {name}"]["rate"]
            result[f"scaling_{name.replace(' ', '_')}"] = s
            checks.append(f"2 workers / 1 worker, {name}: {s:.2f} (target >= {TARGET_SCALING}: "
                          f"{'met' if s >= TARGET_SCALING else 'missed'})")  # fmt: skip
        best = sw["2 workers, batched"]["rate_per_core"]
        cpu_rate = sw["2 workers, batched"]["rate_cpu"]
        met = "met" if best >= TARGET_PER_CORE else "missed"
        checks.append(f"per core in aggregate, 2 workers batched: {best:.1f} per wall s, {cpu_rate:.1f} per CPU s of "
                      f"the workers (target >= {TARGET_PER_CORE:.0f}: {met})")  # fmt: skip
    bd = result["breakdown"]
    checks.append(f"where a batched step goes ({bd['batch']} cases, us per case and step, each part alone): "
                  + ", ".join(f"{k} {v:.1f}" for k, v in bd["us_per_case_step"].items())
                  + f"; Pinocchio's calls {bd['pinocchio_us']:.1f} of {bd['total_us']:.1f} "
                  f"({100 * bd['pinocchio_share']:.0f} %); one compiled call's dispatch "
                  f"{bd['dispatch_us_per_call']:.2f} us; rnea per case in a loop {bd['rnea_loop_us_per_case']:.2f} "
                  f"us, in one rneaInParallel (1 thread) {bd['rnea_in_parallel_us_per_case']:.2f} us "
                  f"(equal bit for bit: {bd['rnea_in_parallel_equal']})")  # fmt: skip
    result["per_core"] = best
    result["verdict"] = "met" if best >= TARGET_PER_CORE and ip["ratio"] >= TARGET_BATCH_RATIO else "missed"
    lines += ["", *(f"- {c}" for c in checks), "",
              "CPU time: this process's (in process) or the workers' (`client.run(time.process_time)` before and "
              "after each sweep): what the cases cost whatever else runs on the machine; wall time also holds the "
              "waits for a core on a shared machine.", "",
              f"Study 1 under control, {args.duration:g} s per case, 1 kHz, RK4 at 1 ms, reduced internal model; "
              f"medians of {args.repeats} interleaved rounds; load average {load0[0]:.1f} -> "
              f"{result['load_average'][1][0]:.1f}."]  # fmt: skip
    write_report(args.out, "throughput", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
