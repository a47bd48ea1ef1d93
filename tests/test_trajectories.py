"""Reference motions: exact derivatives against finite differences, the spectrum and peak of the band-limited
noise, the circle's geometry and ramp, and input checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from hexapod_pin import InputError
from hexapod_pin.design.reference import BASE_PLATE_RADIUS
from hexapod_pin.kinematics.inverse import twist_from_pose_rate
from hexapod_pin.simulation.base_noise import BandLimitedNoise, tilt_for_border_displacement
from hexapod_pin.simulation.trajectories import Circle, FixedPose, MotionSample, Sinusoid

#: Central differences with h = 1e-6 s: truncation ~ h^2 |x'''| / 6 ~ 1e-9 for the fastest motion here (5 Hz
#: noise), round-off ~ eps |x| / h ~ 2e-10 on O(1) poses; errors are relative to max(1, |derivative|).
FD_STEP = 1e-6
FD_TOL = 1e-8
#: Closed-form values (positions on the circle, speeds, the ramp's end state): a few ulp of O(1) numbers.
EXACT_TOL = 1e-12
#: Peak of the noise: found to rounding by the module; checked by an independent bounded 1-D maximisation
#: (xatol 1e-12 s, so the value is exact to ~ |x''| xatol^2 ~ 1e-20 relative).
PEAK_RTOL = 1e-10
#: The spectrum of one period: out-of-band energy is rounding only, (eps)^2 relative ~ 1e-32, far below 1e-20.
SPECTRUM_LEAK_TOL = 1e-20
#: Equal-amplitude lines: every in-band bin holds (a N / 2)^2 to FFT rounding, ~1e-13 relative.
LINE_ENERGY_RTOL = 1e-9
#: Periodicity: t and t + k duration differ only by the rounding of the argument reduction, ~ eps * duration.
PERIODIC_TOL = 1e-12
#: Continuity across the ramp end: over +-delta = 1e-7 s the acceleration moves by <= 2 delta |jerk| = 7e-7
#: (|jerk| = r w^3 = 3.7 m/s^3 there); a jump would be O(r w^2) ~ 1 m/s^2.
RAMP_DELTA = 1e-7
RAMP_CONT_TOL = 5e-6
#: Jerk continuity: one-sided differences over h = 1e-5 s err by ~ h/2 |snap| ~ 1e-4 m/s^3 each (the snap jumps
#: at the ramp end); a jerk jump (an s that is only C2) would be ~ r w s''' ~ 1 m/s^3.
JERK_STEP = 1e-5
JERK_CONT_TOL = 1e-3


def _rot_x(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _rot_y(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rot_z(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _rotation(pose: np.ndarray) -> np.ndarray:
    """R = Rx Ry Rz from elementary rotations (independent of hexapod_pin.rotations), ``(N, 3, 3)``."""
    return _rot_x(pose[:, 3]) @ _rot_y(pose[:, 4]) @ _rot_z(pose[:, 5])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _motions() -> dict[str, object]:
    rng = np.random.default_rng(40)
    center = np.array([0.01, -0.02, 0.75, 0.05, -0.08, 0.3])
    out: dict[str, object] = {"fixed": FixedPose(center + rng.normal(0.0, 0.1, 6))}
    for dof in range(6):
        out[f"sinusoid{dof}"] = Sinusoid(center, dof, 0.3 if dof >= 3 else 0.05, 1.7, phase=rng.uniform(0, 6))
    out["circle"] = Circle(0.12, np.pi, 0.75, center_xy=(0.02, -0.01), orientation=(0.1, -0.2, 0.3))
    out["circle_ramp"] = Circle(0.12, np.pi, 0.75, center_xy=(0.02, -0.01), orientation=(0.1, -0.2, 0.3), ramp_time=1.5)
    out["noise"] = BandLimitedNoise(range(6), [0.04, 0.04, 0.04, 0.0764, 0.0764, 0.2], 10.0, seed=41, center=center)
    return out


MOTIONS = _motions()


@pytest.mark.parametrize("name", list(MOTIONS))
def test_derivatives_match_finite_differences(name):
    motion = MOTIONS[name]
    rng = np.random.default_rng(42)
    t = np.concatenate([rng.uniform(-0.5, 12.0, 200), [0.0, 1.5, 10.0]])
    h = FD_STEP
    s0, sp, sm = motion.sample(t), motion.sample(t + h), motion.sample(t - h)

    errs = {
        "pose_rate": _rel((sp.pose - sm.pose) / (2 * h), s0.pose_rate),
        "pose_acceleration": _rel((sp.pose_rate - sm.pose_rate) / (2 * h), s0.pose_acceleration),
    }
    # Twist: linear part from the position, omega = vee(R_dot R^T) with R_dot from the rotation matrices.
    W = (_rotation(sp.pose) - _rotation(sm.pose)) / (2 * h) @ np.swapaxes(_rotation(s0.pose), -1, -2)
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)
    errs["twist"] = _rel(np.concatenate([(sp.pose[:, :3] - sm.pose[:, :3]) / (2 * h), omega], -1), s0.twist)
    errs["skew(W)"] = _rel(W + np.swapaxes(W, -1, -2), np.zeros_like(W))  # R_dot R^T is skew: the check is sound
    # Acceleration: the difference of the (just checked) twist.
    errs["acceleration"] = _rel((sp.twist - sm.twist) / (2 * h), s0.acceleration)
    print(f"\n{name}: " + ", ".join(f"{k} {v:.1e}" for k, v in errs.items()))
    assert max(errs.values()) < FD_TOL
    # The conversion agrees with the package's kinematics helper.
    assert _rel(twist_from_pose_rate(s0.pose, s0.pose_rate), s0.twist) < EXACT_TOL


def test_shapes_for_scalar_and_array_times():
    for motion in MOTIONS.values():
        s = motion.sample(0.3)
        assert isinstance(s, MotionSample) and len(s) == 1 and s.t.shape == (1,)
        for a in (s.pose, s.pose_rate, s.pose_acceleration, s.twist, s.acceleration):
            assert a.shape == (1, 6)
        s = motion.sample(np.linspace(0.0, 1.0, 7))
        assert len(s) == 7 and s.pose.shape == (7, 6) and s.acceleration.shape == (7, 6)
        # One sample at a time gives the same numbers as the batch.
        assert _rel(motion.sample(s.t[3]).acceleration[0], s.acceleration[3]) < EXACT_TOL


def test_fixed_pose_and_sinusoid_values():
    pose = np.array([0.1, 0.2, 0.7, 0.01, 0.02, 0.03])
    s = FixedPose(pose).sample(np.arange(5.0))
    assert np.array_equal(s.pose, np.tile(pose, (5, 1)))
    assert not np.any(s.pose_rate) and not np.any(s.twist) and not np.any(s.acceleration)

    sin = Sinusoid(pose, 4, 0.05, 2.0, phase=0.3)
    t_peak = (np.pi / 2 - 0.3) / (2 * np.pi * 2.0)
    s = sin.sample([t_peak, t_peak + 0.25])  # the crest, then half a period later the trough
    assert abs(s.pose[0, 4] - (pose[4] + 0.05)) < EXACT_TOL and abs(s.pose[1, 4] - (pose[4] - 0.05)) < EXACT_TOL
    assert np.max(np.abs(np.delete(s.pose, 4, axis=1) - np.delete(pose, 4))) == 0.0
    assert abs(s.pose_acceleration[0, 4] + 0.05 * (4 * np.pi) ** 2) < EXACT_TOL


# -- Circle ------------------------------------------------------------------------------------------------------

R_CIRCLE, W_CIRCLE, Z_CIRCLE, T_RAMP = 0.12, np.pi, 0.75, 1.5  # the paper's study: 120 mm in 2 s
CENTER_XY = np.array([0.02, -0.01])


def test_circle_geometry_and_speed():
    for ramp in (0.0, T_RAMP):
        c = Circle(R_CIRCLE, W_CIRCLE, Z_CIRCLE, center_xy=CENTER_XY, orientation=(0.1, -0.2, 0.3), ramp_time=ramp)
        t = np.linspace(-1.0, 6.0, 701)
        s = c.sample(t)
        d = s.pose[:, :2] - CENTER_XY
        assert np.max(np.abs(np.linalg.norm(d, axis=1) - R_CIRCLE)) < EXACT_TOL
        assert np.max(np.abs(s.pose[:, 2] - Z_CIRCLE)) < EXACT_TOL and not np.any(s.twist[:, 2:])
        assert np.max(np.abs(s.pose[:, 3:] - [0.1, -0.2, 0.3])) < EXACT_TOL and not np.any(s.acceleration[:, 2:])
        full = t >= ramp
        v, a = s.twist[full, :2], s.acceleration[full, :2]
        assert np.max(np.abs(np.linalg.norm(v, axis=1) - R_CIRCLE * W_CIRCLE)) < EXACT_TOL
        assert np.max(np.abs(np.linalg.norm(a, axis=1) - R_CIRCLE * W_CIRCLE**2)) < EXACT_TOL
        # Angular speed about the centre: (d x v)_z / r^2 = -w (sin/cos form: from +y towards +x, clockwise).
        rate = (d[full, 0] * v[:, 1] - d[full, 1] * v[:, 0]) / R_CIRCLE**2
        assert np.max(np.abs(rate + W_CIRCLE)) < EXACT_TOL
        # Centripetal: the acceleration points at the centre.
        assert np.max(np.abs(a + W_CIRCLE**2 * d[full])) < EXACT_TOL


def test_circle_start_point_per_the_paper():
    for ramp in (0.0, T_RAMP):
        s = Circle(R_CIRCLE, W_CIRCLE, Z_CIRCLE, center_xy=CENTER_XY, ramp_time=ramp).sample(0.0)
        assert np.max(np.abs(s.pose[0] - [CENTER_XY[0], CENTER_XY[1] + R_CIRCLE, Z_CIRCLE, 0, 0, 0])) < EXACT_TOL
    # Without a ramp the circle starts at full speed along +x: v = (r w, 0).
    s = Circle(R_CIRCLE, W_CIRCLE, Z_CIRCLE).sample(0.0)
    assert np.max(np.abs(s.twist[0] - [R_CIRCLE * W_CIRCLE, 0, 0, 0, 0, 0])) < EXACT_TOL


def test_circle_ramp_starts_at_rest_and_reaches_full_speed_smoothly():
    c = Circle(R_CIRCLE, W_CIRCLE, Z_CIRCLE, center_xy=CENTER_XY, ramp_time=T_RAMP)
    s0 = c.sample(0.0)
    assert np.all(np.isfinite(s0.acceleration)) and np.max(np.abs(s0.twist)) == 0.0
    assert np.max(np.abs(s0.acceleration)) < EXACT_TOL
    # Before the start it rests at the start point.
    s_before = c.sample(np.linspace(-2.0, 0.0, 11))
    assert np.max(np.abs(s_before.pose - s0.pose)) == 0.0 and np.max(np.abs(s_before.twist)) == 0.0
    # During the ramp the speed grows strictly from 0 to r w.
    speed = np.linalg.norm(c.sample(np.linspace(0.0, T_RAMP, 301)).twist[:, :2], axis=1)
    assert np.all(np.diff(speed) > 0.0) and abs(speed[-1] - R_CIRCLE * W_CIRCLE) < EXACT_TOL
    # C2 (indeed C3) across the ramp end: velocity and acceleration continuous, jerk bounded.
    lo, hi = c.sample(T_RAMP - RAMP_DELTA), c.sample(T_RAMP + RAMP_DELTA)
    jump_v = np.max(np.abs(hi.twist - lo.twist))
    jump_a = np.max(np.abs(hi.acceleration - lo.acceleration))
    h = JERK_STEP
    jerk_lo = (c.sample(T_RAMP).acceleration - c.sample(T_RAMP - h).acceleration) / h
    jerk_hi = (c.sample(T_RAMP + h).acceleration - c.sample(T_RAMP).acceleration) / h
    jump_j = np.max(np.abs(jerk_hi - jerk_lo))
    print(f"\nramp end over +-{RAMP_DELTA} s: |dv| {jump_v:.1e}, |da| {jump_a:.1e}; jerk jump {jump_j:.1e}")
    assert jump_v < RAMP_CONT_TOL and jump_a < RAMP_CONT_TOL
    assert jump_j < JERK_CONT_TOL
    # After the ramp it is the unramped circle delayed by T/2.
    t = np.linspace(T_RAMP, 8.0, 50)
    ref = Circle(R_CIRCLE, W_CIRCLE, Z_CIRCLE, center_xy=CENTER_XY).sample(t - T_RAMP / 2)
    s = c.sample(t)
    for a, b in ((s.pose, ref.pose), (s.twist, ref.twist), (s.acceleration, ref.acceleration)):
        assert np.max(np.abs(a - b)) < EXACT_TOL


# -- Band-limited noise ------------------------------------------------------------------------------------------

NOISE_CASES = [
    # (duration, f_min, f_max, amplitude): the paper's 0-5 Hz band, and a band with an explicit lower edge.
    (10.0, None, 5.0, [0.0764, 0.04]),
    (4.0, 1.0, 3.0, [0.01, 0.2]),
]


@pytest.mark.parametrize(("duration", "f_min", "f_max", "amplitude"), NOISE_CASES)
def test_noise_spectrum_is_in_band_with_equal_lines(duration, f_min, f_max, amplitude):
    center = np.array([0.0, 0.0, 0.75, 0.0, 0.0, 0.0])
    noise = BandLimitedNoise([3, 2], amplitude, duration, seed=43, f_max=f_max, f_min=f_min, center=center)
    k_lo = 1 if f_min is None else round(f_min * duration)
    k_hi = round(f_max * duration)
    assert np.allclose(noise.frequencies, np.arange(k_lo, k_hi + 1) / duration, rtol=0, atol=EXACT_TOL)
    n = 4096
    t = np.arange(n) * duration / n
    x = noise.sample(t).pose[:, [3, 2]] - center[[3, 2]]
    assert not np.any(noise.sample(t).pose[:, [0, 1, 4, 5]] - center[[0, 1, 4, 5]])
    X = np.fft.rfft(x, axis=0)
    energy = np.abs(X) ** 2
    band = np.zeros(len(energy), dtype=bool)
    band[k_lo : k_hi + 1] = True
    leak = energy[~band].sum(axis=0) / energy.sum(axis=0)
    line = (noise.line_amplitudes * n / 2) ** 2
    spread = np.max(np.abs(energy[band] / line - 1.0))
    print(
        f"\nnoise {duration} s, [{k_lo / duration}, {f_max}] Hz: {band.sum()} lines, out-of-band energy {leak}, "
        f"line spread {spread:.1e}, rms {noise.rms}"
    )
    assert np.all(leak < SPECTRUM_LEAK_TOL)
    assert spread < LINE_ENERGY_RTOL
    assert np.max(np.abs(np.sqrt(np.mean(x**2, axis=0)) / noise.rms - 1.0)) < LINE_ENERGY_RTOL


@pytest.mark.parametrize(("duration", "f_min", "f_max", "amplitude"), NOISE_CASES)
def test_noise_peak_equals_the_request(duration, f_min, f_max, amplitude):
    noise = BandLimitedNoise([0, 5], amplitude, duration, seed=44, f_max=f_max, f_min=f_min)
    dofs = [0, 5]
    # A grid 10 times finer than the module's, then a bounded maximisation around its best point.
    n = int(200 * f_max * duration)
    t = np.arange(n) * duration / n
    x = noise.sample(t).pose[:, dofs]
    for j, d in enumerate(dofs):
        assert np.max(np.abs(x[:, j])) <= amplitude[j] * (1 + PEAK_RTOL)
        k = int(np.argmax(np.abs(x[:, j])))
        dt = duration / n
        res = minimize_scalar(
            lambda tt, d=d: -abs(noise.sample(tt).pose[0, d]),
            bounds=(t[k] - dt, t[k] + dt),
            method="bounded",
            options={"xatol": 1e-12},
        )
        print(f"\npeak dof {d}: requested {amplitude[j]}, found {-res.fun!r}, fine grid {np.max(np.abs(x[:, j]))!r}")
        assert abs(-res.fun / amplitude[j] - 1.0) < PEAK_RTOL


def test_noise_is_seeded_and_periodic():
    a = BandLimitedNoise([3, 4], 0.0764, 10.0, seed=45)
    b = BandLimitedNoise([3, 4], 0.0764, 10.0, seed=45)
    c = BandLimitedNoise([3, 4], 0.0764, 10.0, seed=46)
    t = np.random.default_rng(47).uniform(0.0, 10.0, 300)
    sa, sb, sc = a.sample(t), b.sample(t), c.sample(t)
    for name in ("pose", "pose_rate", "pose_acceleration", "twist", "acceleration"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name))
    assert np.array_equal(a.phases, b.phases) and not np.array_equal(a.phases, c.phases)
    assert np.max(np.abs(sa.pose - sc.pose)) > 0.01  # independent draws differ by a good fraction of 0.0764
    # The two DOFs are independent draws, not copies.
    assert not np.allclose(sa.pose[:, 3], sa.pose[:, 4])
    for k in (1, 3, -2):
        sk = a.sample(t + k * 10.0)
        for name in ("pose", "pose_rate", "pose_acceleration", "twist", "acceleration"):
            assert _rel(getattr(sk, name), getattr(sa, name)) < PERIODIC_TOL


def test_tilt_for_border_displacement():
    angle = tilt_for_border_displacement(0.042)
    assert isinstance(angle, float) and abs(angle - 0.0764) < 5e-5  # the paper's 42 mm at the border: 4.38 deg
    assert abs(BASE_PLATE_RADIUS * np.sin(angle) - 0.042) < EXACT_TOL
    arr = tilt_for_border_displacement(np.array([-0.02, 0.0, 0.08]), radius=0.5)
    assert arr.shape == (3,) and np.max(np.abs(0.5 * np.sin(arr) - [-0.02, 0.0, 0.08])) < EXACT_TOL


_C6 = np.zeros(6)
BAD = {
    "fixed short": lambda: FixedPose(np.zeros(5)),
    "fixed nan": lambda: FixedPose([0, 0, np.nan, 0, 0, 0]),
    "fixed batch": lambda: FixedPose(np.zeros((2, 6))),
    "sin dof 6": lambda: Sinusoid(_C6, 6, 0.1, 1.0),
    "sin dof -1": lambda: Sinusoid(_C6, -1, 0.1, 1.0),
    "sin dof float": lambda: Sinusoid(_C6, 1.5, 0.1, 1.0),
    "sin dof bool": lambda: Sinusoid(_C6, True, 0.1, 1.0),
    "sin amplitude": lambda: Sinusoid(_C6, 0, -0.1, 1.0),
    "sin frequency": lambda: Sinusoid(_C6, 0, 0.1, -1.0),
    "sin phase": lambda: Sinusoid(_C6, 0, 0.1, 1.0, phase=np.inf),
    "sin center": lambda: Sinusoid(np.zeros(3), 0, 0.1, 1.0),
    "circle radius": lambda: Circle(-0.1, 1.0, 0.7),
    "circle w": lambda: Circle(0.1, np.nan, 0.7),
    "circle height": lambda: Circle(0.1, 1.0, "high"),
    "circle ramp": lambda: Circle(0.1, 1.0, 0.7, ramp_time=-1.0),
    "circle center": lambda: Circle(0.1, 1.0, 0.7, center_xy=(0, 0, 0)),
    "circle orientation": lambda: Circle(0.1, 1.0, 0.7, orientation=(0, 0)),
    "noise dof": lambda: BandLimitedNoise([7], 0.1, 10.0, seed=0),
    "noise no dofs": lambda: BandLimitedNoise([], 0.1, 10.0, seed=0),
    "noise repeated dofs": lambda: BandLimitedNoise([1, 1], 0.1, 10.0, seed=0),
    "noise dofs not a list": lambda: BandLimitedNoise(3, 0.1, 10.0, seed=0),
    "noise amplitude": lambda: BandLimitedNoise([1], -0.1, 10.0, seed=0),
    "noise amplitude shape": lambda: BandLimitedNoise([1, 2], [0.1, 0.1, 0.1], 10.0, seed=0),
    "noise duration 0": lambda: BandLimitedNoise([1], 0.1, 0.0, seed=0),
    "noise duration <0": lambda: BandLimitedNoise([1], 0.1, -10.0, seed=0),
    "noise seed": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=-1),
    "noise seed float": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=1.5),
    "noise f_max": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=0, f_max=-5.0),
    "noise f_min": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=0, f_min=-1.0),
    "noise f_min > f_max": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=0, f_min=6.0),
    "noise no line": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=0, f_min=0.11, f_max=0.19),
    "noise center": lambda: BandLimitedNoise([1], 0.1, 10.0, seed=0, center=np.zeros(7)),
    "t nan": lambda: FixedPose(_C6).sample([0.0, np.nan]),
    "t 2-D": lambda: Circle(0.1, 1.0, 0.7).sample(np.zeros((2, 2))),
    "t text": lambda: Sinusoid(_C6, 0, 0.1, 1.0).sample("now"),
    "tilt beyond": lambda: tilt_for_border_displacement(0.6),
    "tilt radius": lambda: tilt_for_border_displacement(0.01, radius=0.0),
    "tilt nan": lambda: tilt_for_border_displacement(np.nan),
    "sample shape": lambda: MotionSample(np.zeros(2), *(np.zeros((3, 6)),) * 5),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_inputs_raise_input_error(case):
    with pytest.raises(InputError):
        BAD[case]()
