"""Running a sweep: serially in process, on an embedded local Dask cluster (default), or on any Dask cluster.

The client builds every case's design (its hash goes into the store), submits the cases not yet done, and writes
each result into the store as it completes. A case that raises is stored with its error; a killed worker's cases
are rescheduled by Dask on the others; an interrupted client loses nothing already written, and the rerun
computes only the missing cases.

On a cluster, the cases of a study with a batch hook (the closed-loop studies) that share a design and settings
run in lockstep batches, one task each (:func:`batches`, :func:`run_batch`,
:mod:`hexapod_pin.batch_simulation`): the stored numbers are the one-at-a-time run's, to every digit; a batch's
cases are stored together when it completes; a case that fails in a batch is stored with its own error.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DesignError, InputError
from .cases import case_seed, split, swept_values
from .params import SweepSpecError, apply_design
from .registry import CaseContext, get_study, worker_id
from .spec import SweepSpec, design_hash
from .store import ResultStore, _now, _version

#: Longest stored error message [characters].
MAX_ERROR = 2000


class SweepSchedulerError(InputError):
    """The Dask scheduler cannot be reached (a wrong address, or the cluster is not up)."""


@dataclass
class SweepSummary:
    """What one run did.

    Attributes:
        store: the store's path; run: this run's number (1 for the first).
        total: cases in the sweep; already_done: done before this run; computed: finished by this run (failed
            ones included); failed: of those, the ones stored with an error; remaining: still not done.
        interrupted: the run stopped early (``KeyboardInterrupt`` or ``limit``); wall_time_s: the run's duration.
    """

    store: str
    run: int
    total: int
    already_done: int
    computed: int
    failed: int
    remaining: int
    interrupted: bool
    wall_time_s: float


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split())
    return f"{type(e).__name__}: {msg}"[:MAX_ERROR]


@contextlib.contextmanager
def _deferred_interrupt():
    """Hold back SIGINT (in the main thread) until the block is done, then raise ``KeyboardInterrupt``."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda sig, frame: caught.append(sig))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt


def _outputs(result: Any, metrics: tuple[str, ...], arrays: Mapping) -> dict[str, Any]:
    """A study's returned mapping checked against its declared metrics and arrays (``TypeError`` naming it)."""
    if not isinstance(result, Mapping):
        raise TypeError(f"the study returned {type(result).__name__}, expected a mapping of metric -> value")
    outputs: dict[str, Any] = {}
    for k, v in result.items():
        if k in metrics:
            if isinstance(v, (str, bytes)) or np.ndim(v) != 0:
                raise TypeError(f"metric {k!r}: expected a real scalar, got {v!r}")
            outputs[k] = float(v)
        elif k in arrays:
            a = np.asarray(v, dtype=float)
            if a.shape != tuple(arrays[k][1]):
                raise TypeError(f"array {k!r}: expected shape {tuple(arrays[k][1])}, got {a.shape}")
            outputs[k] = a
        else:
            raise TypeError(f"the study returned an undeclared output {k!r}")
    return outputs


def _record(index: int, result: Any, metrics, arrays, dhash: str, wall: float) -> dict[str, Any]:
    """The stored record of one case from what its study returned, or the exception it raised."""
    outputs: dict[str, Any] = {}
    error = ""
    try:
        if isinstance(result, BaseException):
            raise result
        outputs = _outputs(result, metrics, arrays)
    except Exception as e:  # a failing case is stored with its error; the sweep goes on
        outputs, error = {}, _one_line(e)
    return {"index": index, "outputs": outputs, "error": error, "design_hash": dhash, "worker": worker_id(),
            "wall_time_s": wall}  # fmt: skip


def run_case(
    function: Callable,
    metrics: tuple[str, ...],
    arrays: Mapping[str, tuple[tuple[str, ...], tuple[int, ...]]],
    index: int,
    params: Mapping[str, Any],
    design,
    dhash: str,
    seed: int,
) -> dict[str, Any]:
    """Run one case (on a worker or in process); never raises for the study's own errors: they are returned as
    the record's ``error`` (one line), with the outputs it has. Returns ``{"index", "outputs", "error",
    "design_hash", "worker", "wall_time_s"}``."""
    t0 = time.perf_counter()
    try:
        result: Any = function(params, CaseContext(index, seed, design, dhash))
    except Exception as e:  # stored with its error
        result = e
    return _record(index, result, metrics, arrays, dhash, time.perf_counter() - t0)


def run_batch(
    function: Callable,
    metrics: tuple[str, ...],
    arrays: Mapping[str, tuple[tuple[str, ...], tuple[int, ...]]],
    batch: Callable[[list], list],
    cases: list[tuple[int, Mapping[str, Any], Any, str, int]],
) -> list[dict[str, Any]]:
    """Run cases of one batch key in one lockstep call of the study's ``batch`` (on a worker or in process): one
    record per case, as :func:`run_case`'s (each case's error its own; ``wall_time_s`` the batch's wall time
    shared equally). If the batch call itself fails, every case is run alone with :func:`run_case`."""
    t0 = time.perf_counter()
    try:
        results = batch([(own, CaseContext(i, seed, design, dh)) for i, own, design, dh, seed in cases])
        if not isinstance(results, list) or len(results) != len(cases):
            raise TypeError("the batch returned another number of results than cases")
    except Exception:  # the batch as a whole failed: each case alone (its own result or error)
        return [run_case(function, metrics, arrays, *c) for c in cases]
    wall = (time.perf_counter() - t0) / len(cases)
    return [_record(c[0], r, metrics, arrays, c[3], wall) for c, r in zip(cases, results, strict=True)]


#: Largest lockstep batch the engine forms (cases of one batch key on one worker); the gain of a longer batch is
#: small (docs/benchmarks.md, "Throughput and scale").
MAX_BATCH_CASES = 8


def batches(study, todo: list, n_workers: int, batch_size: int | None = None) -> list[list]:
    """``todo``'s cases grouped for the workers: lists of cases of one batch key (the study's ``batch_key``), at
    most ``batch_size`` each (default: :data:`MAX_BATCH_CASES`, and no more than a quarter of a group's cases per
    worker, so that every worker gets several tasks: a killed worker loses little, the load stays balanced); a
    study without a batch hook gets one case per list."""
    if study.batch is None or batch_size == 1:
        return [[t] for t in todo]
    groups: dict[Any, list] = {}
    alone = []
    for t in todo:
        i, own, design, dh, seed = t
        key = None if design is None else study.batch_key(own, CaseContext(i, seed, design, dh))
        (alone.append([t]) if key is None else groups.setdefault(key, []).append(t))
    out = []
    for cases in groups.values():
        size = batch_size or max(1, min(MAX_BATCH_CASES, len(cases) // (4 * max(1, n_workers))))
        out += [cases[j : j + size] for j in range(0, len(cases), size)]
    return sorted(out + alone, key=lambda b: b[0][0])


def prepare(spec: SweepSpec):
    """``(study, swept values, tasks, invalid)``: every case's study parameters, design and seed; ``invalid``
    maps the cases whose design is invalid to their error record (they are stored without being run)."""
    study = get_study(spec.study)
    swept = swept_values(spec)
    designs: dict[str, tuple[Any, str] | str] = {}
    tasks: list[tuple[int, dict, Any, str, int]] = []
    invalid: dict[int, dict] = {}
    for i, values in enumerate(swept):
        overrides, own = split({**spec.fixed, **values})
        if study.check is not None:
            try:
                study.check(own)
            except SweepSpecError as e:
                where = ", ".join(f"{k} = {v!r}" for k, v in values.items())
                raise SweepSpecError(f"{spec.source}: case {i} ({where}): {e}") from None
        key = json.dumps(overrides, sort_keys=True)
        if key not in designs:
            try:
                d = apply_design(spec.design, overrides)
                designs[key] = (d, design_hash(d))
            except DesignError as e:
                designs[key] = "DesignError: " + " ".join(str(e).split())
            except SweepSpecError as e:
                raise SweepSpecError(f"{spec.source}: {e}") from None
        entry = designs[key]
        if isinstance(entry, str):
            invalid[i] = {
                "index": i,
                "outputs": {},
                "error": entry,
                "design_hash": "",
                "worker": "",
                "wall_time_s": 0.0,
            }
            tasks.append((i, own, None, "", case_seed(spec.seed, i)))
        else:
            tasks.append((i, own, entry[0], entry[1], case_seed(spec.seed, i)))
    return study, swept, tasks, invalid


def run_sweep(
    spec: SweepSpec,
    store: str | Path,
    *,
    scheduler: str | None = None,
    serial: bool = False,
    workers: int | None = None,
    client=None,
    progress: bool = True,
    retry_failed: bool = False,
    limit: int | None = None,
    on_case: Callable[[dict], None] | None = None,
    batch_size: int | None = None,
) -> SweepSummary:
    """Run ``spec`` into the Zarr store ``store``, computing only the cases not done yet.

    Args:
        spec: the sweep.
        store: the store's path (created if missing; refused if it holds another spec's results).
        scheduler: a Dask scheduler's address (``"tcp://host:8786"``): run on that cluster.
        serial: run in this process, one case after the other (for debugging).
        workers: worker processes of the embedded local cluster (default: one per core).
        client: an existing ``distributed.Client`` to use (e.g. of a ``dask_jobqueue.SLURMCluster``).
        progress: show a tqdm progress bar with the ETA.
        retry_failed: compute again the cases stored with an error.
        limit: stop after this many cases computed by this run (the rest stays missing).
        on_case: called with each case's record once it is stored (``index``, ``outputs``, ``error``...).
        batch_size: on a cluster, cases of a study with a batch hook that share a design and settings run in
            lockstep batches of at most this many (:func:`batches`; default automatic, ``1``: one at a time).
            A batch's cases are stored together when it completes. Serial runs compute one case at a time.

    Returns the :class:`SweepSummary`. A ``KeyboardInterrupt`` is re-raised once the store is consistent.
    """
    t0 = time.perf_counter()
    study, swept, tasks, invalid = prepare(spec)
    rs = ResultStore.open_for(store, spec, study, swept)
    rs.lock()
    try:
        done = rs.flag("done")
        if retry_failed:
            failed_before = done & (rs.flag("error") != "")
            done = done & ~failed_before
        runs = rs.runs
        run = len(runs) + 1
        already = int(done.sum())
        record = {"run": run, "started": _now(), "version": _version(), "status": "running"}
        record["mode"] = "serial" if serial else (scheduler or ("client" if client is not None else "local"))
        rs.set_runs([*runs, record])
        todo = [t for t in tasks if not done[t[0]]]
        counts = {"computed": 0, "failed": 0}
        interrupted = False

        def store_records(recs: list[dict]) -> None:
            with _deferred_interrupt():  # a Ctrl-C waits until the cases are written whole
                rs.write_cases(recs, run)
            for rec in recs:
                counts["computed"] += 1
                counts["failed"] += bool(rec["error"])
                if on_case is not None:
                    on_case(rec)
            bar.update(len(recs))

        from tqdm.auto import tqdm

        bar = tqdm(total=spec.size, initial=already, disable=not progress, unit="case", desc=spec.name or spec.study)
        try:
            bad = [invalid[t[0]] for t in todo if t[0] in invalid][:limit]
            if bad:
                store_records(bad)
            todo = [t for t in todo if t[0] not in invalid]
            if limit is not None:
                todo = todo[: max(0, limit - counts["computed"])]
                interrupted = len(todo) + already + counts["computed"] < spec.size
            fn = (study.function, study.metrics, dict(study.arrays))
            if serial:
                _run_serial(fn, todo, store_records)
            elif todo:
                _run_dask(fn, todo, store_records, spec, run, scheduler, workers, client, study, batch_size)
        except KeyboardInterrupt:
            interrupted = True
            raise
        except BaseException as e:
            record["error"] = _one_line(e)
            raise
        finally:
            bar.close()
            record.update(
                finished=_now(),
                status="failed" if "error" in record else "interrupted" if interrupted else "complete",
                computed=counts["computed"],
                failed=counts["failed"],
                wall_time_s=time.perf_counter() - t0,
            )
            rs.set_runs([*runs, record])
        remaining = int((~rs.flag("done")).sum())
        return SweepSummary(str(rs.path), run, spec.size, already, counts["computed"], counts["failed"], remaining,
                            interrupted, time.perf_counter() - t0)  # fmt: skip
    finally:
        rs.unlock()


#: Serial runs write fast cases together, at most this long after the first of them finished [s].
SERIAL_FLUSH_S = 0.5


def _run_serial(fn, todo, store_records) -> None:
    """One case after the other in this process; a case that took longer than a store write (or the batch's age
    above :data:`SERIAL_FLUSH_S`) is written at once, quick ones together."""
    pending: list[dict] = []
    since = time.perf_counter()
    try:
        for i, own, design, dh, seed in todo:
            rec = run_case(*fn, i, own, design, dh, seed)
            if not pending:
                since = time.perf_counter()
            pending.append(rec)
            if rec["wall_time_s"] > 0.05 or time.perf_counter() - since > SERIAL_FLUSH_S:
                store_records(pending)
                pending = []
    finally:
        if pending:
            store_records(pending)


def _run_dask(fn, todo, store_records, spec: SweepSpec, run: int, scheduler, workers, client, study,
              batch_size) -> None:  # fmt: skip
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    own_client = client is None
    if client is None:
        if scheduler is not None:
            try:
                client = Client(scheduler)
            except (OSError, TimeoutError, ValueError, TypeError) as e:
                raise SweepSchedulerError(
                    f"scheduler {scheduler!r}: cannot connect ({' '.join(str(e).split())})"
                ) from None
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
            )
            client = Client(cluster)
    futures = []
    try:
        prefix = f"hexapod-sweep-{spec.hash[:12]}-r{run}"
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        futures = []
        groups = batches(study, todo, n_workers, batch_size)
        for group in groups:
            if len(group) == 1:
                i, own, design, dh, seed = group[0]
                futures.append(client.submit(run_case, *fn, i, own, design, dh, seed, key=f"{prefix}-{i}", pure=False))
            else:  # one lockstep batch: one task, its cases' records written together when it completes
                key = f"{prefix}-b{group[0][0]}"
                futures.append(client.submit(run_batch, *fn, study.batch, group, key=key, pure=False))
        index_of = {f.key: [t[0] for t in g] for f, g in zip(futures, groups, strict=True)}
        for done in as_completed(futures).batches():  # what completed since the last write, written together
            recs = []
            for fut in done:
                try:
                    res = fut.result()
                    recs += res if isinstance(res, list) else [res]
                except Exception as e:  # the task itself failed (e.g. it killed its workers: KilledWorker)
                    recs += [{"index": i, "outputs": {}, "error": _one_line(e), "design_hash": "", "worker": "",
                              "wall_time_s": float("nan")} for i in index_of[fut.key]]  # fmt: skip
            store_records(recs)
            for fut in done:
                fut.release()
    finally:
        for f in futures:
            if not f.done():
                f.cancel()
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


def summary_text(s: SweepSummary) -> str:
    """One line for the terminal."""
    d = asdict(s)
    state = "interrupted" if s.interrupted else "complete"
    return (
        f"{d['store']}: run {s.run} {state}: {s.computed} computed ({s.failed} failed), {s.already_done} already done,"
        f" {s.remaining} of {s.total} missing, {s.wall_time_s:.1f} s"
    )
