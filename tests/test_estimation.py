"""The state estimator (hexapod_pin.estimation): its steady state against a Monte Carlo, the interface, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_pin.control.controllers import Measurement
from hexapod_pin.design.hexapod import HexapodDesign
from hexapod_pin.errors import InputError, InputTypeError
from hexapod_pin.estimation import EstimatorSensors, Readings, RigSensors, StateEstimator
from hexapod_pin.estimation.model import base_index, platform_index, state_scale
from hexapod_pin.rotations import cardan_angles, rotation_matrix
from hexapod_pin.simulation.base_noise import BandLimitedNoise
from hexapod_pin.studies.paper import StudyConfig, run_study


@pytest.fixture(scope="module")
def design() -> HexapodDesign:
    return HexapodDesign.default()


@pytest.fixture(scope="module")
def estimator(design) -> StateEstimator:
    return StateEstimator(design, 1000.0)


def test_the_steady_state_covariance_is_the_covariance_of_the_filters_errors(estimator):
    """A seeded Monte Carlo of the linear model: 300 chains of true state and filter over 80 samples, the errors
    started from the steady-state prior covariance; their covariance is the filter's ``P_post``."""
    f = estimator.filter
    n = len(f.P_post)
    # In the scaled states x / d (the SI ones span 30 decades: no matrix root of Q would be accurate).
    d = state_scale(estimator.settings)
    Phi, K, H = f.Phi * (1 / d)[:, None] * d[None, :], f.K / d[:, None], f.H * d[None, :]
    rng = np.random.default_rng(7)
    chains, steps = 300, 80
    Lq, Lr, Lp = _root(f.Q / np.outer(d, d)), _root(f.R), _root(f.P_prior / np.outer(d, d))
    x = np.zeros((chains, n))
    xh = x - rng.standard_normal((chains, n)) @ Lp.T  # the prior error e = x - xh ~ N(0, P_prior)
    I_KH = np.eye(n) - K @ H
    errs = []
    for k in range(steps):
        y = x @ H.T + rng.standard_normal((chains, 18)) @ Lr.T
        xh = xh @ I_KH.T + y @ K.T
        if k >= steps - 40:
            errs.append((x - xh) * d)
        x = x @ Phi.T + rng.standard_normal((chains, n)) @ Lq.T
        xh = xh @ Phi.T
    e = np.concatenate(errs)
    picks = [base_index(3), base_index(3, 1), base_index(3, 2), base_index(0, 2), platform_index(0), platform_index(3),
             platform_index(3, 1), platform_index(1, 1)]  # fmt: skip
    measured = e[:, picks].std(axis=0)
    predicted = np.sqrt(np.diag(f.P_post)[picks])
    np.testing.assert_allclose(measured, predicted, rtol=0.12)


def _root(C: np.ndarray) -> np.ndarray:
    """``L`` with ``L L^T = C`` for a symmetric positive semi-definite ``C`` (eigen-decomposition: ``Q`` and
    ``P`` are too ill-conditioned for a Cholesky factor)."""
    w, V = np.linalg.eigh(0.5 * (C + C.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def _stream(design, duration=3.0, rate=1000.0, seed=3):
    """True measurements: the studies' base noise (alpha, beta), the platform still at the home pose in {I}."""
    base = BandLimitedNoise([3, 4], 0.076, duration=max(duration, 1.0), seed=seed)
    t = np.arange(round(duration * rate) + 1) / rate
    s = base.sample(t)
    home = np.asarray(design.home_pose, dtype=float)
    for k in range(len(t)):
        yield Measurement(t[k], home, np.zeros(6), s.pose[k], s.twist[k], s.acceleration[k])


def test_the_estimators_errors_on_a_sensor_stream_sit_near_its_covariance(design, estimator):
    """The full (nonlinear) estimator on the rig's readings of a band-limited base motion: after 1 s, the RMS
    errors of the tilts and of the base's angular acceleration are within a factor 2 of the filter's sigmas."""
    est = EstimatorSensors(design, 1000.0, seed=11)
    errs = {"tilt": [], "base_alpha_dot": [], "platform_w": []}
    for m in _stream(design):
        out = est(m)
        if m.t < 1.0:
            continue
        R_err = rotation_matrix(out.base_pose[3:]) @ rotation_matrix(m.base_pose[3:]).T
        errs["tilt"].append(cardan_angles(R_err)[:2])
        errs["base_alpha_dot"].append(out.base_acceleration[3:5] - m.base_acceleration[3:5])
        errs["platform_w"].append(out.twist[3:5] - m.twist[3:5])
    s = estimator.error_std()
    for key, sigma in (("tilt", s["base_pose"][3:5]), ("base_alpha_dot", s["base_acceleration"][3:5]),
                       ("platform_w", s["twist"][3:5])):  # fmt: skip
        rms = np.sqrt(np.mean(np.square(errs[key]), axis=0))
        assert np.all(rms < 2.0 * sigma) and np.all(rms > 0.3 * sigma), (key, rms, sigma)


def test_the_estimate_beats_rung_4s_differentiated_gyro(design):
    """The base's angular acceleration: the estimator's error is far below rung 4's (2.2 rad/s^2 of differentiated
    noise through a 40 Hz low-pass with 10 deg of lag at 5 Hz)."""
    from hexapod_pin.control.sensors import ImuSensors

    est, imu = EstimatorSensors(design, 1000.0, seed=2), ImuSensors(1000.0, seed=2)
    e_est, e_imu = [], []
    for m in _stream(design, duration=2.0):
        a, b = est(m), imu(m)
        if m.t >= 0.5:
            e_est.append(a.base_acceleration[3:5] - m.base_acceleration[3:5])
            e_imu.append(b.base_acceleration[3:5] - m.base_acceleration[3:5])
    assert np.sqrt(np.mean(np.square(e_est))) < 0.2 * np.sqrt(np.mean(np.square(e_imu)))


def test_the_sensor_interface(design):
    est = EstimatorSensors(design, 1000.0, seed=0, ahead=1)
    stream = _stream(design, duration=0.01)
    m0 = next(stream)
    out = est(m0)  # the first sample starts the estimator at the true state
    assert isinstance(out, Measurement)
    assert out.t == pytest.approx(m0.t + 1e-3)
    for name in ("pose", "twist", "base_pose", "base_twist", "base_acceleration"):
        v = getattr(out, name)
        assert v.shape == (6,) and np.all(np.isfinite(v))
    r = est.rig(next(stream))
    assert isinstance(r, Readings)
    assert np.all(np.abs(r.leg_lengths / est.rig.encoder_resolution - np.round(r.leg_lengths / 1e-6)) < 1e-6)
    assert np.linalg.norm(r.base_accel) == pytest.approx(9.80665, rel=0.05)  # gravity in the specific force


def test_a_study_runs_with_the_estimator(design):
    config = StudyConfig(study="isolation", duration=0.6, clamp_until=0.2, settle=0.1, delay_samples=1,
                         sensors="estimator", predict=True)  # fmt: skip
    _, metrics = run_study(config, design)
    assert metrics["completed"]
    assert metrics["isolation_dB"]["alpha"] > 30.0


def test_bad_input(design, estimator):
    with pytest.raises(InputTypeError, match="design"):
        StateEstimator("design", 1000.0)
    with pytest.raises(InputError, match="rate"):
        StateEstimator(design, -1.0)
    with pytest.raises(InputError, match="gyro_density"):
        StateEstimator(design, 1000.0, gyro_density=0.0)
    with pytest.raises(InputError, match="cutoff"):
        StateEstimator(design, 1000.0, cutoff=600.0)
    with pytest.raises(InputError, match="base_rms"):
        StateEstimator(design, 1000.0, base_rms=(1e-5, math.nan))
    with pytest.raises(InputError, match="platform_jerk"):
        StateEstimator(design, 1000.0, platform_jerk=3.0)
    with pytest.raises(InputError, match="order"):
        StateEstimator(design, 1000.0, order=2)
    with pytest.raises(InputError, match="encoder_resolution"):
        RigSensors(design, 1000.0, encoder_resolution=-1e-6)
    fresh = StateEstimator(design, 1000.0)
    with pytest.raises(InputError, match="reset"):
        fresh.measurement()
    with pytest.raises(InputTypeError, match="m: expected a Measurement"):
        fresh.reset("state")
    with pytest.raises(InputError, match="ahead"):
        EstimatorSensors(design, 1000.0, ahead=-1)
    with pytest.raises(InputTypeError, match="m: expected a Measurement"):
        EstimatorSensors(design, 1000.0)(np.zeros(6))
    home = np.asarray(design.home_pose, dtype=float)
    fresh.reset(Measurement(0.0, home, np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)))
    with pytest.raises(InputTypeError, match="Readings"):
        fresh.step({"t": 0.001})
    z3 = np.zeros(3)
    with pytest.raises(InputError, match=r"readings\.platform_gyro"):
        Readings(0.001, z3, z3, np.zeros(2), z3, np.ones(6))
    with pytest.raises(InputError, match=r"readings\.leg_lengths"):
        Readings(0.001, z3, z3, z3, z3, np.full(6, np.nan))
    b = RigSensors(design, 1000.0).__call__(Measurement(0.0, home, np.zeros(6), np.zeros(6), np.zeros(6),
                                                        np.zeros(6))).leg_lengths  # fmt: skip
    with pytest.raises(InputError, match="leg_lengths: no platform pose"):
        fresh.step(Readings(0.001, z3, z3, z3, z3, b + np.array([0.3, -0.3, 0.3, -0.3, 0.3, -0.3])))
    with pytest.raises(ValueError, match="sensors"):
        StudyConfig(sensors="kalman")


def test_the_command_prints_the_steady_state_and_runs_a_study(capsys, tmp_path):
    """``python -m hexapod_pin.estimation``: the filter's own errors; with ``--study``, the study of rung 4e,
    equal to ``run_study`` on that rung to every digit (rung 4's sensors); bad values are one-line errors."""
    import json

    from hexapod_pin.estimation.__main__ import main
    from hexapod_pin.studies.ladder import RUNGS, STUDY_DEFAULTS
    from hexapod_pin.studies.paper import StudyConfig, run_study

    assert main(["--json", "--study", "isolation", "--duration", "0.6"]) == 0
    report = json.loads(capsys.readouterr().out)
    std = StateEstimator(HexapodDesign.default(), 1000.0).error_std()
    assert report["error_std"]["base_pose"]["angular_rad"] == std["base_pose"][3:].tolist()
    config = StudyConfig(
        **dict(STUDY_DEFAULTS["isolation"], study="isolation", seed=1, duration=0.6, clamp_until=0.2, settle=0.1),
        **RUNGS["4e IMU + estimator"],
    )
    _, metrics = run_study(config, HexapodDesign.default())
    assert report["study"]["isolation_dB"] == metrics["isolation_dB"]
    assert main(["--gyro-density", "-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "gyro_density" in err and len(err.splitlines()) == 1
    assert main([]) == 0 and "base_acceleration" in capsys.readouterr().out
