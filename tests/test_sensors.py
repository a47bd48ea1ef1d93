"""The measurement models of :mod:`hexapod_pin.control.sensors`, against figures derived here independently: the noise
levels from the stated densities, the filters' noise gain and lag from scipy's own frequency response, and the
delay predictor against an exactly known motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hexapod_pin import HexapodDesign, InputError
from hexapod_pin.control.controllers import IdealStabilization, InternalModel, Measurement
from hexapod_pin.control.sensors import ACCEL_DENSITY_G, GYRO_DENSITY_DEG, ImuSensors, PredictiveSensors
from hexapod_pin.errors import InputTypeError

RATE = 1000.0
Z6 = np.zeros(6)
#: Relative tolerance of a standard deviation estimated from N_SAMPLES correlated samples (about 10 sigma of the
#: estimator for the filtered channels' effective sample count).
STD_RTOL = 0.05
N_SAMPLES = 8_000


def _still(t: float = 0.0) -> Measurement:
    return Measurement(t, Z6, Z6, Z6, Z6, Z6)


def _noise_gain(cutoff: float, rate: float) -> float:
    """RMS gain of the second-order Butterworth for white noise: sqrt(sum h[k]^2) of its impulse response."""
    b, a = signal.butter(2, cutoff, fs=rate)
    impulse = np.zeros(4000)
    impulse[0] = 1.0
    h = signal.lfilter(b, a, impulse)
    return float(np.sqrt(np.sum(h**2)))


def test_noise_levels_follow_from_the_stated_densities():
    """sigma = density * sqrt(f_s / 2): the docstring's 1.6e-3 rad/s and 5.5e-3 m/s^2 at 1 kHz."""
    s = ImuSensors(RATE)
    assert s.sigma_gyro == pytest.approx(math.radians(GYRO_DENSITY_DEG) * math.sqrt(RATE / 2), rel=1e-15)
    assert s.sigma_accel == pytest.approx(ACCEL_DENSITY_G * 9.80665 * math.sqrt(RATE / 2), rel=1e-15)
    assert round(s.sigma_gyro, 4) == 1.6e-3 and round(s.sigma_accel, 4) == 5.5e-3


def test_measured_noise_has_the_stated_spread():
    """Over 8 000 samples of a still rig: the accelerometer channel's spread is sigma_accel, the angular rates'
    is sigma_gyro times the 200 Hz filter's noise gain, the poses' is the stated pose noise; all zero-mean."""
    s = ImuSensors(RATE, seed=3)
    out = [s(_still(k / RATE)) for k in range(N_SAMPLES)]
    lin = np.array([m.base_acceleration[:3] for m in out])
    rates = np.array([m.twist[3:] for m in out])
    pose = np.array([m.pose for m in out])
    assert np.std(lin, axis=0) == pytest.approx(np.full(3, s.sigma_accel), rel=STD_RTOL)
    gain = _noise_gain(200.0, RATE)
    assert np.std(rates[100:], axis=0) == pytest.approx(np.full(3, s.sigma_gyro * gain), rel=STD_RTOL)
    assert np.std(pose, axis=0) == pytest.approx(np.repeat([2e-6, 4e-6], 3), rel=STD_RTOL)
    for x, sigma in ((lin, s.sigma_accel), (pose[:, :3], 2e-6)):
        assert np.all(np.abs(np.mean(x, axis=0)) < 5.0 * sigma / math.sqrt(N_SAMPLES))


def test_angular_acceleration_lags_as_the_filter_says():
    """Noise off, a 5 Hz base rotation: the angular acceleration from the differentiated gyro has unit gain and
    the Butterworth's phase (scipy's freqz) plus half a sample of the backward difference: about 10 deg."""
    f, w = 5.0, 2.0 * math.pi * 5.0
    s = ImuSensors(RATE, gyro_density=0.0, accel_density=0.0, pose_noise=(0.0, 0.0))
    t = np.arange(3000) / RATE
    acc = []
    for tk in t:
        omega = np.array([0.0, 0.0, 0.0, math.sin(w * tk), 0.0, 0.0])
        omega_dot = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        omega_dot[3] = w * math.cos(w * tk)
        acc.append(s(Measurement(float(tk), Z6, Z6, Z6, omega, omega_dot)).base_acceleration[3])
    acc = np.array(acc)[1000:]
    tt = t[1000:]
    # Least-squares fit acc = A cos(w t) + B sin(w t): amplitude and lag behind w cos(w t).
    X = np.stack([np.cos(w * tt), np.sin(w * tt)], axis=1)
    A, B = np.linalg.lstsq(X, acc, rcond=None)[0]
    lag_deg = math.degrees(math.atan2(B, A))
    b, a = signal.butter(2, 40.0, fs=RATE)
    H = signal.freqz(b, a, worN=[f], fs=RATE)[1][0]
    expected_lag = -math.degrees(np.angle(H)) + math.degrees(w * 0.5 / RATE)
    diff_gain = 2.0 * math.sin(w / (2.0 * RATE)) * RATE / w  # the backward difference's gain
    assert abs(lag_deg - expected_lag) < 0.01
    assert math.hypot(A, B) == pytest.approx(w * abs(H) * diff_gain, rel=1e-6)
    assert round(-math.degrees(np.angle(H))) == 10  # the docstring's figure: the filter's own lag at 5 Hz


def test_no_start_up_spike_and_seeded_noise():
    """The first angular acceleration equals the true one (noise off); equal seeds give equal noise."""
    s = ImuSensors(RATE, gyro_density=0.0, accel_density=0.0, pose_noise=(0.0, 0.0))
    base_acc = np.array([0.1, -0.2, 0.3, 1.5, -2.5, 0.5])
    m = s(Measurement(0.0, Z6, Z6, Z6, np.array([0, 0, 0, 0.2, 0.1, -0.1]), base_acc))
    assert np.allclose(m.base_acceleration, base_acc, rtol=0.0, atol=1e-12)
    a, b, c = ImuSensors(RATE, seed=5), ImuSensors(RATE, seed=5), ImuSensors(RATE, seed=6)
    ma, mb, mc = a(_still()), b(_still()), c(_still())
    assert np.array_equal(ma.twist, mb.twist) and np.array_equal(ma.pose, mb.pose)
    assert not np.array_equal(ma.twist, mc.twist)


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"rate": 0.0}, "rate"),
        ({"rate": RATE, "accel_cutoff": 600.0}, "accel_cutoff"),
        ({"rate": RATE, "rate_cutoff": -1.0}, "rate_cutoff"),
        ({"rate": RATE, "pose_noise": (1e-6, -1e-6)}, "pose_noise"),
        ({"rate": RATE, "gyro_density": -0.1}, "gyro_density"),
        ({"rate": RATE, "seed": -1}, "seed"),
    ],
)
def test_bad_sensor_settings_are_named(kwargs, text):
    with pytest.raises(InputError, match=text):
        ImuSensors(**kwargs)


@pytest.fixture(scope="module")
def controller() -> IdealStabilization:
    return IdealStabilization(InternalModel(HexapodDesign.default()), rate=RATE)


def test_prediction_is_exact_for_constant_jerk_base_and_constant_acceleration_platform(controller):
    """Base translation with constant jerk, platform translation with constant acceleration, angles at zero
    (their Cardan rates equal the angular velocity): one sample ahead, the predictor reproduces the true base
    twist and acceleration and the platform's twist and pose, to rounding."""
    T = 1.0 / RATE
    j = np.array([0.5, -0.3, 0.2, 0.0, 0.0, 0.0])  # base jerk
    a_p = np.array([0.2, 0.1, -0.4, 0.0, 0.0, 0.0])  # platform acceleration

    def truth(t: float) -> Measurement:
        base_pose = j * t**3 / 6
        base_twist, base_acc = j * t**2 / 2, j * t
        pose = np.array([0.0, 0.0, 0.75, 0, 0, 0]) + a_p * t**2 / 2
        return Measurement(t, pose, a_p * t, base_pose, base_twist, base_acc)

    p = PredictiveSensors(controller, delay_samples=1)
    assert p(truth(0.1)).t == 0.1  # the first sample has no history: passed through
    m = p(truth(0.1 + T))
    true_next = truth(0.1 + 2 * T)
    assert m.t == pytest.approx(true_next.t, abs=1e-15)
    for name in ("base_twist", "base_acceleration", "twist", "pose"):
        assert np.allclose(getattr(m, name), getattr(true_next, name), rtol=0.0, atol=1e-13), name
    # The base pose: second order in T with the measured twist and acceleration; its error is the jerk's j T^3/6.
    assert np.allclose(m.base_pose, true_next.base_pose, rtol=0.0, atol=np.max(np.abs(j)) * T**3 / 6 * 1.0001)


def test_predictor_arguments_are_checked(controller):
    with pytest.raises(InputTypeError, match="controller"):
        PredictiveSensors(object())
    with pytest.raises(InputTypeError, match="inner"):
        PredictiveSensors(controller, inner=3)
    with pytest.raises(InputError, match="delay_samples"):
        PredictiveSensors(controller, delay_samples=-1)
    m = _still(0.2)
    assert PredictiveSensors(controller, delay_samples=0)(m) is m
