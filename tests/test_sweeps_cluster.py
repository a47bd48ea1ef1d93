"""A real Dask cluster on 127.0.0.1: a scheduler and two workers as processes. The client is interrupted
(SIGINT) mid-sweep, the rerun computes only what is missing while one worker is killed by its PID (SIGKILL),
and the results equal a serial run's to every digit."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hexapod_pin.sweeps import SweepSpec, open_results, run_sweep

SPEC = """
name = "cluster test"
study = "sinusoid"
seed = 9
[fixed]
"study.duration" = 0.25
"excitation.dof" = 3
[grid]
"excitation.frequency" = [0.5, 1.0, 1.5, 2.0]
"study.bandwidth" = [10.0, 15.0, 20.0, 25.0]
"""
N_CASES = 16


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=3)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@pytest.fixture
def cluster(tmp_path):
    """``(address, scheduler, [worker, worker])``: processes started here, stopped at the end."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    log = open(tmp_path / "cluster.log", "w")
    py = sys.executable
    procs = [
        subprocess.Popen(
            [py, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=log,
            stderr=log,
        )
    ]
    try:
        worker = [py, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1", "--no-dashboard", "--no-nanny"]
        worker += ["--host", "127.0.0.1", "--preload", "hexapod_pin.sweeps.builtin"]
        for _ in range(2):
            procs.append(subprocess.Popen(worker, stdout=log, stderr=log))
        yield addr, procs[0], procs[1:]
    finally:
        _stop(procs)
        log.close()


def _done_count(store: Path) -> int:
    """Cases marked done, read while the client writes (a chunk being written is retried)."""
    import zarr

    for _ in range(20):
        try:
            return int(np.asarray(zarr.open_group(str(store), mode="r")["done"][...]).sum())
        except Exception:  # not created yet, or a chunk caught mid-write
            time.sleep(0.05)
    return 0


def test_cluster_interrupt_kill_and_determinism(tmp_path, cluster):
    from distributed import Client

    addr, _, workers = cluster
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text(SPEC)
    spec = SweepSpec.from_toml(spec_path)
    assert spec.size == N_CASES
    store = tmp_path / "results.zarr"

    # 1. The client (a process) is interrupted once a few cases are stored.
    client_proc = subprocess.Popen(
        [sys.executable, "-m", "hexapod_pin.sweeps", str(spec_path), "--out", str(store), "--scheduler", addr,
         "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while _done_count(store) < 3 and client_proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert client_proc.poll() is None, client_proc.communicate()
        client_proc.send_signal(signal.SIGINT)
        out, err = client_proc.communicate(timeout=60)
    finally:
        if client_proc.poll() is None:
            client_proc.kill()
            client_proc.wait()
    assert client_proc.returncode == 130, (out, err)
    assert "rerun the same command" in err
    first = open_results(store).load()
    k = int(first["done"].sum())
    assert 3 <= k < N_CASES
    assert json.loads(first.attrs["runs"])[0]["status"] == "interrupted"
    assert not (tmp_path / "results.zarr.lock").exists()

    # 2. The rerun computes only the missing cases; one worker is killed by its PID on the way.
    killed = []
    by_pid = {w.pid: w for w in workers}

    def kill_one(record: dict) -> None:
        # Kill the worker that computed the rerun's first stored case (its name is "host:pid"), so that both
        # workers are sure to have computed stored cases; the batches left go to the survivor.
        if not killed:
            pid = int(record["worker"].rsplit(":", 1)[1])
            os.kill(pid, signal.SIGKILL)
            killed.append(by_pid[pid])
        seen.append(record["index"])

    seen: list[int] = []
    with Client(addr, timeout=60) as client:
        client.wait_for_workers(2, timeout=60)
        summary = run_sweep(spec, store, client=client, progress=False, on_case=kill_one)
    assert killed and killed[0].wait(timeout=10) == -signal.SIGKILL
    assert (summary.computed, summary.already_done, summary.remaining, summary.failed) == (N_CASES - k, k, 0, 0)
    ds = open_results(store).load()
    assert ds["done"].values.all() and (ds["error"].values == "").all()
    was_done = first["done"].values
    assert (ds["computed_run"].values[was_done] == 1).all() and (ds["computed_run"].values[~was_done] == 2).all()
    assert sorted(seen) == sorted(np.flatnonzero(~was_done.ravel()).tolist())
    for name in ds.data_vars:  # what run 1 stored is untouched
        if ds[name].attrs.get("kind"):
            assert np.array_equal(ds[name].values[was_done], first[name].values[was_done], equal_nan=True)

    # 3. The same spec run serially gives the same numbers, to every digit.
    serial = tmp_path / "serial.zarr"
    run_sweep(spec, serial, serial=True, progress=False)
    ref = open_results(serial).load()
    metrics = [n for n in ds.data_vars if ds[n].attrs.get("kind")]
    assert "isolation_dB_alpha" in metrics and np.isfinite(ref["isolation_dB_alpha"].values).all()
    for name in metrics:
        assert np.array_equal(ds[name].values, ref[name].values, equal_nan=True), name
    assert (ds["design_hash"].values == ref["design_hash"].values).all()
    assert len(set(ds["worker"].values.ravel())) >= 2  # both workers computed cases


def test_default_local_cluster_equals_serial(tmp_path):
    """The default engine (an embedded local cluster of worker processes) stores what a serial run stores."""
    spec = SweepSpec.grid("kinematics", {"pose.z": [0.70, 0.75], "anchors.base_radius": [0.48, 0.52]})
    summary = run_sweep(spec, tmp_path / "local.zarr", workers=2, progress=False)
    assert (summary.computed, summary.failed, summary.remaining) == (4, 0, 0)
    run_sweep(spec, tmp_path / "serial.zarr", serial=True, progress=False)
    a, b = open_results(tmp_path / "local.zarr").load(), open_results(tmp_path / "serial.zarr").load()
    assert str(os.getpid()) not in " ".join(a["worker"].values.ravel())  # computed in other processes
    for name in ("condition_number", "margin", "leg_lengths_m", "design_hash"):
        assert np.array_equal(a[name].values, b[name].values), name
