"""The lockstep batch simulator equals the one-case-at-a-time loop, bit for bit, case by case; a case that leaves
the batch drops out and the others go on; the sweep engine's batches store what one-at-a-time runs store."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexapod_pin import HexapodDesign
from hexapod_pin.batch_simulation import DropOut, simulate_batch
from hexapod_pin.batch_studies import batch_key, run_study_batch
from hexapod_pin.control import Controller, StabilizationTracking, pd_gains
from hexapod_pin.errors import InputError, InputTypeError
from hexapod_pin.reference_design import BASE_PLATE_RADIUS
from hexapod_pin.simulation import Plant, SimulationResult, simulate
from hexapod_pin.studies import StudyConfig, base_motion, run_study, study_internal_model
from hexapod_pin.trajectories import Circle, FixedPose, Sinusoid

DESIGN = HexapodDesign.default()


@pytest.fixture(scope="module")
def plant():
    return Plant(DESIGN, dt=1e-3)


def _same(a: SimulationResult, b: SimulationResult) -> None:
    for name in SimulationResult._ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype, name
        assert np.array_equal(x, y), (name, float(np.max(np.abs(x - y))))
    assert a.events == b.events and a.info == b.info


def _noise(seed: int, amplitude: float = 0.042):
    return base_motion(StudyConfig(duration=0.4, seed=seed, border_displacement=amplitude), BASE_PLATE_RADIUS)


@pytest.mark.parametrize(("model", "parallel"), [("reduced", True), ("full", True), ("reduced", False)])
def test_batch_equals_simulate_bit_for_bit(plant, model, parallel, monkeypatch):
    """Isolation runs (clamped, then eq. 7) with other noise seeds and bandwidths: the batch's compiled path, its
    stages' rnea in one rneaInParallel call or one call per case."""
    import hexapod_pin.batch_simulation as bs

    monkeypatch.setattr(bs, "RNEA_IN_PARALLEL", parallel)
    internal = study_internal_model(DESIGN, StudyConfig(model=model))
    ref = FixedPose(np.array([0, 0, DESIGN.home_pose[2], 0, 0, 0.0]))
    bases = [_noise(1), _noise(2), _noise(3, 0.03)]
    gains = [pd_gains(20.0), pd_gains(20.0), pd_gains(12.0)]
    kw = {"duration": 0.3, "clamp_until": 0.1}
    single = [simulate(plant, StabilizationTracking(internal, g), reference=ref, base=b, **kw)
              for b, g in zip(bases, gains, strict=True)]  # fmt: skip
    batch = simulate_batch(plant, [StabilizationTracking(internal, g) for g in gains], references=[ref] * 3,
                           bases=bases, **kw)  # fmt: skip
    for s, r in zip(single, batch, strict=True):
        _same(s, r)
    assert not np.array_equal(single[0].pose, single[1].pose)  # the cases differ


def test_batch_with_sensors_delay_saturation_and_tracking_equals_simulate():
    """The generic path (each case's own controller and sensors called per sample): study 2 with IMU noise, a
    delay with its predictor, saturation at a low limit (clipped moments and their event), at 500 Hz."""
    configs = [StudyConfig(study="tracking", duration=0.25, sensors="imu", seed=s, delay_samples=1, predict=True,
                           rate=500.0, saturation=True) for s in (4, 5)]  # fmt: skip
    plant = Plant(DESIGN, dt=configs[0].dt, saturation=2.0)
    internal = study_internal_model(DESIGN, configs[0])
    single = [run_study(c, DESIGN, plant=plant, internal=internal) for c in configs]
    batch = run_study_batch(configs, DESIGN, plant=plant, internal=internal)
    for (r1, m1), (r2, m2) in zip(single, batch, strict=True):
        _same(r1, r2)
        for k in ("wall_time_s", "real_time_factor"):
            m1.pop(k), m2.pop(k)
        assert m1 == m2
    assert single[0][1]["raw"]["saturation"]["clipped_samples"] > 0
    assert isinstance(plant, Plant) and len({id(r) for r, _ in batch}) == 2


def test_a_case_at_a_limit_drops_out_and_the_others_go_on(plant):
    """A 25 deg tilt at 2 Hz stops on a limit: that case drops out (rerun alone, it gives the single run's
    event and partial record); the two others finish in the batch, equal to their single runs."""
    internal = study_internal_model(DESIGN, StudyConfig())
    ref = FixedPose(np.array([0, 0, DESIGN.home_pose[2], 0, 0, 0.0]))
    bases = [_noise(1), Sinusoid(np.zeros(6), 3, 0.45, 2.0), _noise(7)]
    kw = {"duration": 0.3, "clamp_until": 0.0}
    batch = simulate_batch(plant, [StabilizationTracking(internal) for _ in bases], references=[ref] * 3,
                           bases=bases, **kw)  # fmt: skip
    assert isinstance(batch[1], DropOut) and 0.0 < batch[1].t < 0.3, batch[1]
    for i in (0, 2):
        _same(simulate(plant, StabilizationTracking(internal), reference=ref, base=bases[i], **kw), batch[i])
    configs = [StudyConfig(duration=0.3, clamp_until=0.0, settle=0.05, seed=s) for s in (1, 2)]
    with pytest.raises(InputError, match="batch_key"):
        run_study_batch([configs[0], dataclasses.replace(configs[0], duration=0.2)], DESIGN)
    assert batch_key(configs[0]) == batch_key(dataclasses.replace(configs[1], bandwidth=9.0, f_max=3.0))
    out = run_study_batch(configs, DESIGN, [None, bases[1]], plant=plant, internal=internal)
    alone = run_study(configs[1], DESIGN, base=bases[1], plant=plant, internal=internal)
    _same(alone[0], out[1][0])
    assert out[1][1]["completed"] is False and out[1][1]["stopped"] == alone[1]["stopped"]


class _Raising(Controller):
    name = "raising"

    def update(self, m, ref):
        if m.t > 0.05:
            raise RuntimeError("a controller that fails")
        return np.zeros(6)


def test_a_raising_controller_drops_its_case_and_bad_input_is_refused(plant):
    internal = study_internal_model(DESIGN, StudyConfig())
    kw = {"duration": 0.1}
    out = simulate_batch(plant, [_Raising(internal), StabilizationTracking(internal)], **kw)
    assert isinstance(out[0], DropOut) and "RuntimeError" in out[0].reason
    _same(simulate(plant, StabilizationTracking(internal), **kw), out[1])
    c = StabilizationTracking(internal)
    with pytest.raises(InputError, match="own controller"):
        simulate_batch(plant, [c, c], **kw)
    with pytest.raises(InputError, match="same rate"):
        simulate_batch(plant, [c, StabilizationTracking(internal, rate=500.0)], **kw)
    with pytest.raises(InputError, match="references"):
        simulate_batch(plant, [c], references=[None, None], **kw)
    with pytest.raises(InputTypeError, match="base"):
        simulate_batch(plant, [c], bases=["up"], **kw)
    with pytest.raises(InputError, match="reduced"):
        simulate_batch(Plant(DESIGN, dt=1e-3, formulation="tree"), [c], **kw)
    with pytest.raises(InputError, match="controllers"):
        simulate_batch(plant, [], **kw)


def test_reference_circle_in_the_compiled_path(plant):
    """Study 2's circle (moving reference, no clamping) without sensors: the compiled controller path."""
    internal = study_internal_model(DESIGN, StudyConfig())
    ref = Circle(0.12, 2 * np.pi / 4.0, float(DESIGN.home_pose[2]), ramp_time=1.0)
    bases = [_noise(11), _noise(12)]
    one = [simulate(plant, StabilizationTracking(internal), reference=ref, base=b, duration=0.2) for b in bases]
    two = simulate_batch(plant, [StabilizationTracking(internal) for _ in bases], references=[ref, ref], bases=bases,
                         duration=0.2)  # fmt: skip
    for s, r in zip(one, two, strict=True):
        _same(s, r)


def test_engine_batches_store_what_single_cases_store():
    """The sweep engine's batch task (in process): each record equals run_case's, a failing case keeps its own
    error, and cases of other settings are not batched together."""
    from hexapod_pin.sweeps import SweepSpec
    from hexapod_pin.sweeps.engine import batches, prepare, run_batch, run_case

    spec = SweepSpec.grid("sinusoid", {"excitation.frequency": [0.5, 1.0, 40.0], "study.duration": [0.1, 0.15]},
                          fixed={"excitation.amplitude": 0.02})  # fmt: skip
    study, _, tasks, _ = prepare(spec)
    groups = batches(study, tasks, 1, batch_size=8)
    assert sorted(len(g) for g in groups) == [3, 3]  # one batch per duration
    # a case whose parameters make it fail inside the batch: a non-finite amplitude (it fails alone too)
    bad = (tasks[0][0], {**tasks[0][1], "excitation.amplitude": float("nan")}, *tasks[0][2:])
    group = [bad, *groups[0][1:]]
    recs = run_batch(study.function, study.metrics, dict(study.arrays), study.batch, group)
    for rec, t in zip(recs, group, strict=True):
        one = run_case(study.function, study.metrics, dict(study.arrays), *t)
        assert rec["index"] == one["index"] and rec["error"] == one["error"]
        assert rec["outputs"].keys() == one["outputs"].keys()
        for k, v in one["outputs"].items():
            assert np.array_equal(rec["outputs"][k], v, equal_nan=True), k
    assert recs[0]["error"] and not recs[1]["error"] and recs[1]["outputs"]["simulated_s"] > 0
    assert [len(g) for g in batches(study, tasks, 1, batch_size=1)] == [1] * len(tasks)


def test_euler_and_substeps_equal_simulate():
    """Semi-implicit Euler, and two plant steps per control sample (RK4 at 0.5 ms under a 1 kHz controller)."""
    internal = study_internal_model(DESIGN, StudyConfig())
    bases = [_noise(21), _noise(22)]
    for plant in (Plant(DESIGN, dt=1e-3, integrator="euler"), Plant(DESIGN, dt=5e-4)):
        one = [simulate(plant, StabilizationTracking(internal), base=b, duration=0.1, clamp_until=0.02) for b in bases]
        two = simulate_batch(plant, [StabilizationTracking(internal) for _ in bases], bases=bases, duration=0.1,
                             clamp_until=0.02)  # fmt: skip
        for s, r in zip(one, two, strict=True):
            _same(s, r)


def _fake_one(params, context):
    if params.get("x") == 1:
        raise ValueError("case one fails")
    return {"m": 2.0 * params["x"]}


def _fake_batch(cases):
    return [ValueError("case one fails") if p.get("x") == 1 else {"m": 2.0 * p["x"]} for p, _ in cases]


def _broken_batch(cases):
    raise RuntimeError("the batch itself fails")


def test_engine_batch_records_keep_each_case_error_and_a_failed_batch_runs_its_cases_alone():
    from hexapod_pin.sweeps.engine import run_batch

    cases = [(i, {"x": i}, DESIGN, "h", 7) for i in range(3)]
    for batch in (_fake_batch, _broken_batch):
        recs = run_batch(_fake_one, ("m",), {}, batch, cases)
        assert [r["index"] for r in recs] == [0, 1, 2]
        assert recs[1]["error"] == "ValueError: case one fails" and recs[1]["outputs"] == {}
        assert [r["outputs"].get("m") for r in recs] == [0.0, None, 4.0]
        assert all(r["error"] == "" for r in (recs[0], recs[2]))
