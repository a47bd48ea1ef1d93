"""The sweep engine in process (serial): the store's layout, reruns, failing cases, model reuse, plots."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

import hexapod_pin
from hexapod_pin import HexapodDesign, InputError, Sinusoid
from hexapod_pin.studies.paper import run_study
from hexapod_pin.sweeps import (
    Param,
    SweepSpec,
    SweepStoreError,
    apply_design,
    design_hash,
    open_results,
    register_study,
    run_sweep,
    to_dataframe,
)
from hexapod_pin.sweeps.builtin import run_metrics, study_config
from hexapod_pin.sweeps.engine import _deferred_interrupt, prepare, run_case
from hexapod_pin.sweeps.plots import plot_metric
from hexapod_pin.sweeps.registry import CACHE_STATS


@register_study("test_fragile", metrics=("value",), parameters={"pose.x": Param("float")})
def fragile(params, context):
    """Raises for pose.x = 0; returns an undeclared output for pose.x = 2."""
    x = params["pose.x"]
    if x == 2.0:
        return {"value": x, "surprise": 1.0}
    return {"value": 1.0 / x}


def _spec(**kw):
    return SweepSpec.grid("kinematics", {"pose.z": [0.70, 0.75, 0.80], "design.payload.mass": [10.0, 20.0]}, **kw)


def test_store_layout_and_rerun(tmp_path):
    spec = _spec(seed=5, name="kin")
    store = tmp_path / "kin.zarr"
    s = run_sweep(spec, store, serial=True, progress=False)
    assert (s.run, s.total, s.computed, s.failed, s.remaining, s.interrupted) == (1, 6, 6, 0, 0, False)
    ds = open_results(store)
    assert dict(ds["done"].sizes) == {"pose.z": 3, "design.payload.mass": 2}
    assert ds["pose.z"].values.tolist() == [0.70, 0.75, 0.80]
    assert ds["done"].values.all() and (ds["error"].values == "").all() and (ds["computed_run"].values == 1).all()
    assert ds["leg_lengths_m"].dims == ("pose.z", "design.payload.mass", "leg")
    assert json.loads(ds.attrs["spec"]) == spec.to_dict() and ds.attrs["spec_hash"] == spec.hash
    assert ds.attrs["hexapod_pin_version"] == hexapod_pin.__version__
    d = apply_design(HexapodDesign.default(), {"design.payload.mass": 20.0})
    assert ds["design_hash"].values[1, 1] == design_hash(d)
    assert "base_anchors_m" in ds.attrs["base_design"]
    # the metrics are the study's, stored exactly
    pose = np.array([0.0, 0.0, 0.80, 0.0, 0.0, 0.0])
    assert ds["condition_number"].values[2, 0] == float(hexapod_pin.workspace_margins(d, pose).condition_number)
    df = to_dataframe(store)
    assert len(df) == 6 and {"condition_number", "done", "error", "design_hash"} <= set(df.columns)
    assert df.index.names == ["pose.z", "design.payload.mass"]
    assert "leg_lengths_m[5]" in to_dataframe(store, include_arrays=True).columns
    again = run_sweep(spec, store, serial=True, progress=False)
    assert (again.run, again.computed, again.already_done, again.remaining) == (2, 0, 6, 0)
    runs = json.loads(open_results(store).attrs["runs"])
    assert [r["status"] for r in runs] == ["complete", "complete"] and [r["computed"] for r in runs] == [6, 0]


def test_interrupted_run_then_rerun_computes_only_the_missing(tmp_path):
    spec = SweepSpec.explicit("kinematics", [{"pose.z": z} for z in (0.70, 0.72, 0.74, 0.76, 0.78)])
    store = tmp_path / "list.zarr"
    s = run_sweep(spec, store, serial=True, progress=False, limit=2)
    assert (s.computed, s.remaining, s.interrupted) == (2, 3, True)
    seen = []
    s = run_sweep(spec, store, serial=True, progress=False, on_case=lambda r: seen.append(r["index"]))
    assert (s.computed, s.already_done, s.remaining) == (3, 2, 0) and seen == [2, 3, 4]
    ds = open_results(store)
    assert ds["computed_run"].values.tolist() == [1, 1, 2, 2, 2]
    assert ds["pose.z"].dims == ("case",) and ds["pose.z"].values.tolist() == [0.70, 0.72, 0.74, 0.76, 0.78]


def test_an_interrupt_waits_until_the_case_is_written():
    order = []
    with pytest.raises(KeyboardInterrupt):
        with _deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            order.append("written")
    assert order == ["written"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_failing_case_is_stored_with_its_error(tmp_path):
    spec = SweepSpec.grid("test_fragile", {"pose.x": [1.0, 0.0, 2.0, 4.0], "design.payload.mass": [-1.0, 10.0]})
    store = tmp_path / "f.zarr"
    s = run_sweep(spec, store, serial=True, progress=False)
    assert (s.computed, s.failed, s.remaining) == (8, 6, 0)
    ds = open_results(store).load()
    err = ds["error"].values
    assert all(e.startswith("DesignError: payload.mass = -1.0") for e in err[:, 0])
    assert err[1, 1] == "ZeroDivisionError: float division by zero"
    assert err[2, 1] == "TypeError: the study returned an undeclared output 'surprise'"
    assert all("\n" not in e for e in err.ravel())
    assert ds["value"].values[:, 1].tolist()[0] == 1.0 and ds["value"].values[3, 1] == 0.25
    assert np.isnan(ds["value"].values[1, 1]) and ds["done"].values.all()
    again = run_sweep(spec, store, serial=True, progress=False, retry_failed=True)
    assert (again.computed, again.failed) == (6, 6)  # only the failed cases, which fail again


def test_another_spec_or_a_live_client_is_refused(tmp_path):
    store = tmp_path / "s.zarr"
    run_sweep(_spec(), store, serial=True, progress=False)
    with pytest.raises(SweepStoreError, match="holds the results of another spec") as e:
        run_sweep(_spec(seed=1), store, serial=True, progress=False)
    assert "\n" not in str(e.value) and isinstance(e.value, InputError)
    lock = tmp_path / "s.zarr.lock"
    lock.write_text(f"{socket.gethostname()}:{os.getpid()}")  # a live client
    with pytest.raises(SweepStoreError, match="in use by another client"):
        run_sweep(_spec(), store, serial=True, progress=False)
    lock.write_text(f"{socket.gethostname()}:999999999")  # a dead one: its stale lock is taken over
    assert run_sweep(_spec(), store, serial=True, progress=False).already_done == 6
    assert not lock.exists()
    with pytest.raises(SweepStoreError, match="no sweep store"):
        open_results(tmp_path / "missing.zarr")


def test_study_runs_equal_run_study_and_reuse_the_model():
    """The sweep's study 1 (noise and sinusoid) gives run_study's numbers exactly, with the model reused."""
    spec = SweepSpec.explicit(
        "sinusoid",
        [
            {"excitation.frequency": 1.0, "study.delay_samples": 0},
            {"excitation.frequency": 2.0, "study.delay_samples": 1},
        ],
        fixed={"study.duration": 0.3, "excitation.dof": 4, "excitation.amplitude": 0.05},
    )
    study, _, tasks, _ = prepare(spec)
    fn = (study.function, study.metrics, dict(study.arrays))
    built = CACHE_STATS["built"]
    records = [run_case(*fn, *t) for t in tasks]
    assert CACHE_STATS["built"] - built <= 2  # the plant and the internal model, once for both cases
    for rec, (_, own, design, _, seed) in zip(records, tasks, strict=True):
        assert rec["error"] == ""
        config = study_config("isolation", own, seed, "sinusoid")
        assert config.clamp_until == pytest.approx(0.1) and config.settle == pytest.approx(0.05)
        base = Sinusoid(np.zeros(6), 4, 0.05, own["excitation.frequency"])
        result, _ = run_study(config, design, base=base)
        expected = run_metrics(result, config)
        assert expected.keys() == rec["outputs"].keys()
        for k, v in expected.items():
            assert np.array_equal(v, rec["outputs"][k]), k
    noise = SweepSpec.explicit("isolation", [{"excitation.seed": 3}], fixed={"study.duration": 0.3})
    study, _, tasks, _ = prepare(noise)
    rec = run_case(study.function, study.metrics, dict(study.arrays), *tasks[0])
    config = study_config("isolation", tasks[0][1], 0)
    assert config.seed == 3
    result, _ = run_study(config, HexapodDesign.default())
    assert rec["outputs"]["isolation_dB_alpha"] == run_metrics(result, config)["isolation_dB_alpha"]


def test_plots_from_the_store(tmp_path):
    store = tmp_path / "kin.zarr"
    run_sweep(_spec(), store, serial=True, progress=False)
    assert plot_metric(store, "condition_number").stat().st_size > 1000
    out = plot_metric(store, "leg_lengths_m", sel={"leg": "2", "design.payload.mass": "10.0"}, out=tmp_path / "l.png")
    assert out.exists()
    with pytest.raises(InputError, match="fix all but two"):
        plot_metric(store, "leg_lengths_m")
    with pytest.raises(InputError, match="not in"):
        plot_metric(store, "nope")
    mc = SweepSpec.monte_carlo("kinematics", {"pose.z": {"uniform": [0.7, 0.8]}}, 12, seed=2)
    run_sweep(mc, tmp_path / "mc.zarr", serial=True, progress=False)
    assert plot_metric(tmp_path / "mc.zarr", "condition_number").exists()


def test_an_unreachable_scheduler_is_a_one_line_error(tmp_path):
    import dask
    import distributed  # noqa: F401  (its config defaults, before the config is set and restored)

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]  # nothing listens there once closed
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(InputError, match="cannot connect") as e:
            run_sweep(_spec(), tmp_path / "s.zarr", scheduler=f"tcp://127.0.0.1:{port}", progress=False)
    assert "\n" not in str(e.value)
    ds = open_results(tmp_path / "s.zarr")
    assert ds["done"].values.sum() == 0
    (run,) = json.loads(ds.attrs["runs"])
    assert run["status"] == "failed" and "cannot connect" in run["error"]


def test_rung_and_excitation_settings():
    c = study_config("isolation", {"study.rung": "4 + IMU noise", "study.bandwidth": 15.0}, 0)
    assert (c.model, c.delay_samples, c.sensors, c.bandwidth) == ("reduced", 1, "imu", 15.0)
    c = study_config("isolation", {"study.rung": "1 ideal", "study.model": "reduced"}, 0)
    assert c.model == "reduced"  # an explicit setting wins over the rung's
    c = study_config("isolation", {"excitation.amplitude": 0.02, "excitation.frequency": 3.0}, 42)
    assert (c.border_displacement, c.f_max, c.seed, c.duration, c.clamp_until) == (0.02, 3.0, 42, 15.0, 5.0)
    c = study_config("isolation", {"excitation.amplitude": 0.02}, 42, "sinusoid")
    assert c.border_displacement == 0.042  # a sinusoid's amplitude is its own


SLOW_STUDY = """
import os, time
from hexapod_pin.sweeps import register_study

@register_study("slow_for_interrupt_test", metrics=("x",))
def slow(params, context):
    if context.index == 1:  # case 0 is stored first; case 1 announces itself and computes for a long time
        open(os.environ["SLOW_STUDY_STARTED"], "w").close()
        time.sleep(60)
    return {"x": float(context.index)}
"""


def test_ctrl_c_while_a_case_computes_stores_what_is_done_and_says_rerun(tmp_path):
    """``python -m hexapod_pin.sweeps``: SIGINT lands in a case's computation (not while a result is stored):
    exit 130 with the rerun message, case 0 stored, and the rerun computes only the rest."""
    (tmp_path / "slow_study_mod.py").write_text(SLOW_STUDY)
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text('study = "slow_study_mod:slow"\n[grid]\n"design.screw_lead" = [0.004, 0.005, 0.006]\n')
    started = tmp_path / "started"
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    env["SLOW_STUDY_STARTED"] = str(started)
    store = tmp_path / "slow.zarr"
    cmd = [sys.executable, "-m", "hexapod_pin.sweeps", str(spec_path), "--out", str(store), "--serial", "--quiet"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not started.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None and started.exists(), proc.communicate()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, (out, err)
    assert "rerun the same command" in err and err.count("\n") == 1, err
    ds = open_results(store)
    assert ds["done"].values.tolist() == [True, False, False]
    assert json.loads(ds.attrs["runs"])[-1]["status"] == "interrupted"
