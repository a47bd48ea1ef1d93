"""Property-based suite (issue 11), the extension points: a user's :class:`Controller`, the :class:`Measurement`
and :class:`Reference` it is handed, the sensor models (:class:`ImuSensors`, :class:`PredictiveSensors`) and a
user's :class:`Motion` with its :class:`MotionSample`.

Two kinds of property: hostile arguments to each constructor (:func:`~properties.outcome.check_outcome`: refused
with a package error naming the argument), and valid use checked against an independent path: eq. (7) written
here from its documented law (scipy's rotation vector for the SE(3) error) against the package's controller in the
closed loop, a sensor's output against the true state or its documented noise level, a prediction against the
motion it predicts, a sample's twist and acceleration against central differences of its poses. The closed-loop
runs last 20 ms on the prebuilt plant (dt = 1 ms). Seeded.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from properties.outcome import PROPS, bad, check_outcome, extreme, ok
from properties.prebuilt import CONTROLLER, INTERNAL, PLANT
from properties.specs import covers
from properties.strategies_arrays import DESIGN, HOME, arrays, floats, scalars, vectors
from scipy.spatial.transform import Rotation

import hexapod_pin as hp

#: Few examples for the properties that run the closed loop (two 20 ms runs per example).
LOOP = settings(PROPS, max_examples=12)
#: Few examples for the sensor sequences (hundreds of sensor calls per example).
SEQ = settings(PROPS, max_examples=20)
#: The closed-loop runs: 20 ms.
DURATION = 0.02
_VEC = arrays(vectors(np.zeros(6), 0.1), (6,), batch="bad")
_POSE = arrays(vectors(HOME, 0.02), (6,), batch="bad")


def _unit(n: int) -> st.SearchStrategy[np.ndarray]:
    return st.lists(floats(-1.0, 1.0), min_size=n, max_size=n).map(np.array)


def _close(name: str, got: object, want: object, tol: float) -> None:
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, f"{name}: shape {got.shape}, expected {want.shape}"
    err = float(np.max(np.abs(got - want), initial=0.0))
    assert err <= tol * max(1.0, float(np.max(np.abs(want), initial=0.0))), f"{name}: off by {err:.3e}"


# ------------------------------------------------------------------------------------------------ user motions
class _Cubic(hp.Motion):
    """A user's motion: ``pose(t) = c0 + c1 t + c2 t^2 + c3 t^3`` per coordinate (coefficients ``(4, 6)``)."""

    def __init__(self, c: np.ndarray) -> None:
        self.c = np.asarray(c, dtype=float)

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c, t = self.c, t[:, None]
        return (
            c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3,
            c[1] + 2 * c[2] * t + 3 * c[3] * t**2,
            np.broadcast_to(2 * c[2], (len(t), 6)) + 6 * c[3] * t,
        )


def _cubics(center: np.ndarray, scale: float, planar: bool = False) -> st.SearchStrategy[_Cubic]:
    """Cubics about ``center`` with coefficients of size ``scale`` [m, rad, per s^k]; ``planar``: alpha and beta
    stay 0 and the motion is quadratic (constant acceleration)."""

    def build(u: list[np.ndarray]) -> _Cubic:
        c = np.array([center + scale * u[0], scale * u[1], scale * u[2], scale * u[3]])
        if planar:
            c[:, 3:5] = 0.0
            c[3] = 0.0
        return _Cubic(c)

    return st.lists(_unit(6), min_size=4, max_size=4).map(build)


def _builtin_motions() -> st.SearchStrategy[hp.Motion]:
    return st.one_of(
        _unit(6).map(lambda u: hp.FixedPose(HOME + 0.1 * u)),
        st.tuples(_unit(6), st.integers(0, 5), floats(0.0, 0.1), floats(0.0, 5.0), floats(-3.0, 3.0)).map(
            lambda a: hp.Sinusoid(HOME + 0.05 * a[0], a[1], a[2], a[3], a[4])
        ),
        # ramps of 0.5 s or more: a shorter ramp is a faster motion, beyond the differences' accuracy
        st.tuples(
            floats(0.0, 0.2), floats(-5.0, 5.0), _unit(2), _unit(3), st.one_of(st.just(0.0), floats(0.5, 2.0))
        ).map(lambda a: hp.Circle(a[0], a[1], 0.75, center_xy=0.05 * a[2], orientation=0.2 * a[3], ramp_time=a[4])),
        st.tuples(st.integers(0, 2**32), floats(0.0, 0.1), st.sampled_from([1.0, 2.0])).map(
            lambda a: hp.BandLimitedNoise(range(6), amplitude=a[1], duration=a[2], seed=a[0], f_max=5.0, center=HOME)
        ),
    )


# ------------------------------------------------------------------------------------------------ Motion
#: Central differences with h = 1e-6 s (test_trajectories): truncation ~ h^2 |x'''| / 6 <= 1e-9 here, round-off
#: ~ eps |x| / h ~ 2e-10; relative to max(1, |derivative|).
FD_STEP = 1e-6
FD_TOL = 1e-8


@covers("Motion", "MotionSample")
@PROPS
@given(
    motion=st.one_of(_builtin_motions(), _cubics(HOME, 0.2)),
    t=st.lists(floats(-1.0, 2.0), min_size=1, max_size=5).map(np.array),
)
def test_motion_sample_matches_finite_differences(motion: hp.Motion, t: np.ndarray) -> None:
    """Any motion (built-in or a user's subclass implementing only ``pose_derivatives``): ``sample(t)`` is a
    :class:`MotionSample` of ``N`` rows whose pose rate, twist and acceleration are the central differences of
    its poses (omega from the rotation matrices by scipy, independent of the package's ``E(phi)``); a scalar time
    gives the same row as in an array."""
    s0 = check_outcome(motion.sample, t)
    assert isinstance(s0, hp.MotionSample) and len(s0) == len(t)
    assert np.array_equal(s0.t, t)
    for name in ("pose", "pose_rate", "pose_acceleration", "twist", "acceleration"):
        assert getattr(s0, name).shape == (len(t), 6), name
    h = FD_STEP
    sp, sm = motion.sample(t + h), motion.sample(t - h)
    _close("pose_rate", (sp.pose - sm.pose) / (2 * h), s0.pose_rate, FD_TOL)
    _close("pose_acceleration", (sp.pose_rate - sm.pose_rate) / (2 * h), s0.pose_acceleration, FD_TOL)
    dR = Rotation.from_euler("XYZ", sp.pose[:, 3:]) * Rotation.from_euler("XYZ", sm.pose[:, 3:]).inv()
    omega = dR.as_rotvec() / (2 * h)  # R(t+h) R(t-h)^T = exp(2 h [omega]) + O(h^3), omega in {I}
    _close("twist", np.concatenate([(sp.pose[:, :3] - sm.pose[:, :3]) / (2 * h), omega], -1), s0.twist, FD_TOL)
    _close("acceleration", (sp.twist - sm.twist) / (2 * h), s0.acceleration, FD_TOL)
    one = motion.sample(float(t[0]))
    assert len(one) == 1
    _close("scalar t", one.acceleration, s0.acceleration[:1], 1e-12)


def _sample_fields(draw, n: int) -> dict[str, object]:
    return {k: np.array([HOME + 0.1 * draw(_unit(6)) for _ in range(n)]) for k in _SAMPLE_FIELDS}


_SAMPLE_FIELDS = ("pose", "pose_rate", "pose_acceleration", "twist", "acceleration")


@st.composite
def _motion_sample_kwargs(draw) -> dict[str, object]:
    """Valid fields of ``N`` rows; one time in two, one field replaced by a hostile value."""
    n = draw(st.integers(1, 3))
    kw = {"t": ok(np.arange(n) * 0.1)} | {k: ok(v) for k, v in _sample_fields(draw, n).items()}
    if draw(st.booleans()):
        name = draw(st.sampled_from(["t", *_SAMPLE_FIELDS]))
        v = kw[name].value
        nan = v.copy()
        nan.flat[draw(st.integers(0, v.size - 1))] = draw(st.sampled_from([math.nan, math.inf, 1e200]))
        hostile = [bad(nan, "non-finite"), bad(np.concatenate([v, v[:1]]), "rows"), bad(None), bad("x")]
        hostile.append(bad(v[None], "3-d") if name != "t" else bad(v[:, None], "2-d"))
        if name != "t":
            hostile += [bad(v[:, :5], "5 columns"), bad(v.astype(complex) + 1j, "complex")]
        kw[name] = draw(st.sampled_from(hostile))
    return kw


@covers("MotionSample")
@PROPS
@given(kw=_motion_sample_kwargs())
def test_motion_sample_constructor(kw) -> None:
    """A user's ``MotionSample`` of ``N`` rows keeps its values as float arrays; a field of another row count or
    width, non-finite, complex or not numeric is refused naming it."""
    s = check_outcome(hp.MotionSample, **kw)
    if s is not None:
        for name, a in kw.items():
            assert getattr(s, name).dtype == np.float64 and np.array_equal(getattr(s, name), a.value), name


# ------------------------------------------------------------------------------------------------ Measurement
@covers("Measurement")
@PROPS
@given(
    t=floats(0.0, 10.0),
    pose=_POSE,
    twist=_VEC,
    base_pose=_VEC,
    base_twist=_VEC,
    base_acceleration=arrays(vectors(np.zeros(6), 5.0), (6,), batch="bad"),
)
def test_measurement(t: float, **kw) -> None:
    """A user's ``Measurement`` (a sensor model returns one): each field a float ``(6,)`` holding the values
    given; NaN, infinity, wrong shapes, batches, text or ``None`` refused naming the field."""
    m = check_outcome(hp.Measurement, t, **kw)
    if m is not None:
        assert m.t == t
        for name, a in kw.items():
            v = getattr(m, name)
            assert v.shape == (6,) and v.dtype == np.float64 and np.array_equal(v, np.asarray(a.value, float)), name


@covers("Measurement")
@PROPS
@given(t=scalars(floats(0.0, 10.0)))
def test_measurement_time(t) -> None:
    """The time of a ``Measurement``: a finite number, else refused naming ``t``."""
    z = np.zeros(6)
    check_outcome(lambda t: hp.Measurement(t, HOME, z, z, z, z), t=t)


@covers("Reference")
@PROPS
@given(pose=_POSE, twist=_VEC, acceleration=arrays(vectors(np.zeros(6), 5.0), (6,), batch="bad"))
def test_reference(**kw) -> None:
    """A user's ``Reference``: each field a float ``(6,)`` holding the values given; hostile values refused naming
    the field."""
    r = check_outcome(hp.Reference, **kw)
    if r is not None:
        for name, a in kw.items():
            v = getattr(r, name)
            assert v.shape == (6,) and v.dtype == np.float64 and np.array_equal(v, np.asarray(a.value, float)), name


# ------------------------------------------------------------------------------------------------ Controller
@covers("Controller")
@PROPS
@given(
    model=st.sampled_from([ok(INTERNAL), bad(hp.InternalModel), bad(DESIGN), bad(PLANT), bad(None), bad("model")]),
    rate=scalars(floats(1.0, 1e4)),
)
def test_controller_constructor(model, rate) -> None:
    """The base class a user derives from: an ``InternalModel`` and a positive rate, ``period = 1 / rate``."""
    c = check_outcome(hp.Controller, model=model, rate=rate)
    if c is not None:
        assert c.internal is model.value and c.period == 1.0 / c.rate and c.rate == float(rate.value)


class _UserTracking(hp.Controller):
    """A user's eq. (7), from its documented law and the public API only: ``v = A_ref + K_D (V_ref - V) + K_P e``
    with ``e = [t_ref - t; log(R_ref R^T)]`` (scipy's rotation vector), then ``InternalModel.servo_moments`` at the
    moving base. Records what it is handed and what it returns."""

    name = "user eq. 7"

    def __init__(self, model: hp.InternalModel, gains: hp.PDGains, rate: float) -> None:
        super().__init__(model, rate)
        self.gains = gains
        self.seen: list[tuple[hp.Measurement, hp.Reference, np.ndarray]] = []

    def command(self, m: hp.Measurement, ref: hp.Reference) -> np.ndarray:
        R = Rotation.from_euler("XYZ", m.pose[3:])
        R_ref = Rotation.from_euler("XYZ", ref.pose[3:])
        e = np.concatenate([ref.pose[:3] - m.pose[:3], (R_ref * R.inv()).as_rotvec()])
        return ref.acceleration + self.gains.K_D * (ref.twist - m.twist) + self.gains.K_P * e

    def update(self, m: hp.Measurement, ref: hp.Reference) -> list[float]:
        v = self.command(m, ref)
        u = self.internal.servo_moments(m.pose, m.twist, v, m.base_pose, m.base_twist, m.base_acceleration)
        self.seen.append((m, ref, u.copy()))
        return u.tolist()  # a user's controller need not return an array


_BASES = st.one_of(
    st.just(hp.FixedPose(np.zeros(6))),
    st.tuples(st.integers(0, 5), floats(0.0, 0.01), floats(0.0, 5.0)).map(
        lambda a: hp.Sinusoid(np.zeros(6), a[0], a[1], a[2])
    ),
    _cubics(np.zeros(6), 0.01),
)


@covers("Controller", "Measurement", "Reference", "Motion")
@LOOP
@given(
    rate=st.sampled_from([1000.0, 500.0, 250.0]),
    bandwidth=floats(5.0, 50.0),
    reference=_cubics(HOME, 0.01),
    base=_BASES,
)
def test_user_controller_in_the_loop(rate, bandwidth, reference, base) -> None:
    """A user's controller and a user's reference motion run in ``simulate``: the controller is handed, at each
    sample time, a ``Measurement`` (the recorded platform state, the base motion's sample) and a ``Reference`` (the
    reference's sample), fields ``(6,)``; its outputs are applied as returned; and the run equals the package's
    ``StabilizationTracking`` (the same law) to round-off."""
    gains = hp.pd_gains(bandwidth)
    user = _UserTracking(INTERNAL, gains, rate)
    kw = {"duration": DURATION, "reference": reference, "base": base}
    res = hp.simulate(PLANT, user, **kw)
    ref_run = hp.simulate(PLANT, hp.StabilizationTracking(INTERNAL, gains, rate=rate), **kw)
    n = round(DURATION * rate) + 1
    assert len(res.t) == len(user.seen) == n
    for k, (m, r, u) in enumerate(user.seen):
        assert isinstance(m, hp.Measurement) and isinstance(r, hp.Reference)
        assert m.t == res.t[k] == k * (1.0 / rate)
        for name in ("pose", "twist", "base_pose", "base_twist", "base_acceleration"):
            assert getattr(m, name).shape == (6,), name
        assert np.array_equal(m.pose, res.pose[k]) and np.array_equal(m.twist, res.twist[k])
        bs, rs = base.sample(m.t), reference.sample(m.t)
        _close("base_pose", m.base_pose, bs.pose[0], 1e-12)
        _close("base_twist", m.base_twist, bs.twist[0], 1e-12)
        _close("base_acceleration", m.base_acceleration, bs.acceleration[0], 1e-12)
        _close("reference pose", r.pose, rs.pose[0], 1e-12)
        _close("reference twist", r.twist, rs.twist[0], 1e-12)
        _close("reference acceleration", r.acceleration, rs.acceleration[0], 1e-12)
        assert np.array_equal(res.servo_moments[k], u)  # no saturation, no delay: applied as returned
    _close("pose against StabilizationTracking", res.pose, ref_run.pose, 1e-10)
    _close("servo moments against StabilizationTracking", res.servo_moments, ref_run.servo_moments, 1e-8)


@covers("Controller", "Measurement", "Reference")
@PROPS
@given(
    bandwidth=st.one_of(floats(1.0, 100.0), st.lists(floats(1.0, 100.0), min_size=6, max_size=6).map(np.array)),
    pose=_unit(6),
    error=_unit(6),
    twists=st.lists(_unit(6), min_size=3, max_size=3),
    base=_unit(6),
)
def test_user_controller_law(bandwidth, pose, error, twists, base) -> None:
    """For any state and reference (tracking errors up to 0.1 m and 0.5 rad), the user's eq. (7) from the
    documented law equals the package's: its command ``v`` is ``ComputedTorque.command`` and its servo moments are
    ``StabilizationTracking.update``'s."""
    gains = hp.pd_gains(bandwidth)
    user = _UserTracking(INTERNAL, gains, 1000.0)
    pkg = hp.StabilizationTracking(INTERNAL, gains)
    p = HOME + np.r_[0.05 * pose[:3], 0.2 * pose[3:]]
    m = hp.Measurement(0.0, p, 0.1 * twists[0], 0.01 * base, 0.05 * twists[1], np.zeros(6))
    ref = hp.Reference(p + np.r_[0.1 * error[:3], 0.5 * error[3:]], 0.1 * twists[2], 0.5 * twists[0])
    v = np.array(pkg.command(m, ref))
    _close("command", v, user.command(m, ref), 1e-12)
    _close("servo moments", pkg.update(m, ref), user.update(m, ref), 1e-10)


# ------------------------------------------------------------------------------------------------ ImuSensors
def _measurements(motion: hp.Motion, base: hp.Motion, rate: float, n: int) -> list[hp.Measurement]:
    """True measurements of a platform motion over a base motion at ``n`` sample times ``k / rate``."""
    t = np.arange(n) / rate
    s, b = motion.sample(t), base.sample(t)
    return [
        hp.Measurement(float(t[k]), s.pose[k], s.twist[k], b.pose[k], b.twist[k], b.acceleration[k]) for k in range(n)
    ]


@covers("ImuSensors")
@PROPS
@given(
    rate=scalars(st.sampled_from([250.0, 1000.0, 4000.0])),
    seed=st.sampled_from([ok(0), ok(7), ok(np.int64(3)), extreme(2**70), bad(-1), bad(1.5), bad(True), bad(None)]),
    gyro_density=scalars(floats(0.0, 0.01)),
    accel_density=scalars(floats(0.0, 1e-4)),
    pose_noise=arrays(vectors(np.array([2e-6, 4e-6]), 2e-6), (2,), batch="bad"),
    accel_cutoff=scalars(floats(1.0, 100.0)),
    rate_cutoff=scalars(floats(1.0, 100.0)),
)
def test_imu_sensors_constructor(**kw) -> None:
    """Hostile rates, seeds, noise densities, pose noises and cut-offs (negative, at or above the Nyquist
    frequency, NaN, text) are refused naming them; an accepted sensor model returns a finite ``Measurement``."""
    imu = check_outcome(hp.ImuSensors, **kw)
    if imu is not None and all(a.kind == 0 for a in kw.values()):
        m = _measurements(hp.FixedPose(HOME), hp.FixedPose(np.zeros(6)), imu.rate, 1)[0]
        out = check_outcome(imu, m)
        assert isinstance(out, hp.Measurement) and out.t == m.t


_FIELDS = ("pose", "twist", "base_pose", "base_twist", "base_acceleration")


@covers("ImuSensors")
@SEQ
@given(
    rate=st.sampled_from([500.0, 1000.0, 2000.0]),  # above twice the default rate cut-off (200 Hz)
    seed=st.integers(0, 2**32),
    motion=_cubics(HOME, 0.05),
    still=_unit(6),
    scale=floats(0.5, 20.0),
)
def test_imu_sensors_noise(rate, seed, motion, still, scale) -> None:
    """Seeded: the same seed gives the same readings, another seed others. Zero noise gives the true state of a
    steady signal (constant twists, linear base acceleration only: the filters start in steady state). The pose
    and linear acceleration channels carry white noise of the documented 1-sigma ``pose_noise`` and
    ``ND_a g sqrt(f_s / 2)`` (300 samples: the sample deviation within 15 %, about 6 of its standard errors)."""
    n = 300
    noise = {"gyro_density": 0.004 * scale, "accel_density": 25e-6 * scale, "pose_noise": (2e-6 * scale, 4e-6 * scale)}
    base = hp.FixedPose(0.01 * still)
    true = _measurements(motion, base, rate, n)
    a, b, c = (hp.ImuSensors(rate, s, **noise) for s in (seed, seed, seed + 1))
    ra, rb, rc = ([imu(m) for m in true] for imu in (a, b, c))
    for x, y in zip(ra, rb, strict=True):
        assert all(np.array_equal(getattr(x, f), getattr(y, f)) for f in _FIELDS) and x.t == y.t
    assert not np.array_equal(ra[0].pose, rc[0].pose)
    # the pose channels: unfiltered white noise; the base's linear acceleration: the accelerometer's
    dp = np.array([[x.pose - m.pose, x.base_pose - m.base_pose] for x, m in zip(ra, true, strict=True)])
    sigma = np.repeat(noise["pose_noise"], 3)
    assert abs(np.std(dp / sigma) - 1.0) < 0.15
    da = np.array([x.base_acceleration[:3] - m.base_acceleration[:3] for x, m in zip(ra, true, strict=True)])
    assert abs(np.std(da) / (25e-6 * scale * 9.80665 * math.sqrt(rate / 2)) - 1.0) < 0.15
    # zero noise, a steady signal: the true state comes back
    quiet = hp.ImuSensors(rate, seed, gyro_density=0.0, accel_density=0.0, pose_noise=(0.0, 0.0))
    steady = [
        dataclasses.replace(
            m,
            twist=true[0].twist,
            base_twist=true[0].base_twist,
            base_acceleration=np.r_[m.base_acceleration[:3], 0.0, 0.0, 0.0],
        )
        for m in true[:20]
    ]
    for m in steady:
        out = quiet(m)
        for f in _FIELDS:
            _close(f"zero-noise {f}", getattr(out, f), getattr(m, f), 1e-9)


# ------------------------------------------------------------------------------------------------ PredictiveSensors
@covers("PredictiveSensors")
@PROPS
@given(
    controller=st.sampled_from([ok(CONTROLLER), bad(INTERNAL), bad(hp.StabilizationTracking), bad(None), bad("c")]),
    inner=st.sampled_from([ok(None), ok(lambda m: m), bad(1.0), bad("imu"), bad(np.zeros(6))]),
    delay_samples=st.sampled_from([ok(0), ok(1), ok(np.int64(3)), bad(-1), bad(1.5), bad(True), bad(None), bad("1")]),
)
def test_predictive_sensors_constructor(**kw) -> None:
    """Hostile controllers, inner models and delays are refused naming them."""
    check_outcome(hp.PredictiveSensors, **kw)


@covers("PredictiveSensors")
@SEQ
@given(
    rate=st.sampled_from([250.0, 1000.0, 2000.0]),
    delay=st.integers(0, 3),
    motion=_cubics(HOME, 0.1, planar=True),
    base=_cubics(np.zeros(6), 0.05, planar=True),
)
def test_predictive_sensors_predict_constant_acceleration(rate, delay, motion, base) -> None:
    """For platform and base motions of constant acceleration (translations and a turn about z, where the
    documented second-order prediction is exact) the prediction ``d`` samples ahead is the true state at
    ``t + d / rate`` from the second sample on; the first sample, and any sample for ``d = 0``, pass unchanged;
    the inner model is called once per sample."""
    ctrl = hp.StabilizationTracking(INTERNAL, rate=rate)
    calls = []
    pred = hp.PredictiveSensors(ctrl, lambda m: calls.append(m.t) or m, delay)
    true = _measurements(motion, base, rate, 6)
    T = delay / rate
    for k, m in enumerate(true):
        out = pred(m)
        if k == 0 or delay == 0:
            assert out is m
            continue
        t = m.t + T
        assert abs(out.t - t) <= 1e-15
        s, b = motion.sample(t), base.sample(t)
        for f, want in (("pose", s.pose), ("twist", s.twist), ("base_pose", b.pose), ("base_twist", b.twist),
                        ("base_acceleration", b.acceleration)):  # fmt: skip
            _close(f"predicted {f}", getattr(out, f), want[0], 1e-9)
    assert calls == [m.t for m in true]


@covers("ImuSensors", "PredictiveSensors")
@LOOP
@given(seed=st.integers(0, 2**32), delay=st.integers(1, 2))
def test_sensors_in_the_loop_are_reproducible(seed, delay) -> None:
    """A delayed closed loop with IMU noise and the predictor: the same seed reproduces the run exactly; another
    seed gives another run."""

    def run(s: int) -> hp.SimulationResult:
        sensors = hp.PredictiveSensors(CONTROLLER, hp.ImuSensors(CONTROLLER.rate, s), delay)
        return hp.simulate(PLANT, CONTROLLER, duration=DURATION, delay_samples=delay, sensors=sensors)

    a, b, c = run(seed), run(seed), run(seed + 1)
    assert np.array_equal(a.servo_moments, b.servo_moments) and np.array_equal(a.pose, b.pose)
    assert not np.array_equal(a.servo_moments, c.servo_moments)
