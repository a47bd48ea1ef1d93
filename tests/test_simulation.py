"""The closed-loop simulation: tracking with the perfect model, loop closure, the energy account and the
integrators' orders, determinism, limits and bad values, saturation, delay, the record and its metrics.

Runs are kept short (0.03-2 s of simulated time, coarse steps where the check allows) and shared through
module-scoped fixtures; each test prints what it measured (``pytest -s``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pinocchio as pin
import pytest

from hexapod_pin import (
    BandLimitedNoise,
    Circle,
    FixedPose,
    IdealStabilization,
    InputError,
    InternalModel,
    Plant,
    SimulationResult,
    Sinusoid,
    StabilizationTracking,
    WorkspaceError,
    simulate,
)
from hexapod_pin.control.controllers import Controller
from hexapod_pin.kinematics.inverse import inverse_kinematics
from hexapod_pin.simulation.base_noise import tilt_for_border_displacement
from hexapod_pin.simulation.closed_loop import SimulationError
from hexapod_pin.simulation.trajectories import Motion

# ---------------------------------------------------------------------------------------------- tolerances
#: Perfect model, control rate = plant rate: what is left is the zero-order hold, first order in the period;
#: measured 1.8e-6 m and 2.5e-6 rad at 1 kHz on a 5 cm / 1 Hz circle over a moving base.
TRACKING_TOL = 5e-6
#: Observed order log2(e(dt) / e(dt/2)) of the tracking error: 1 for the zero-order hold (measured 0.97).
ZOH_ORDER = (0.8, 1.2)
#: Refining only the plant step (control still at 1 kHz) leaves the hold error: the error changes by < 10 %.
PLANT_ONLY_CHANGE = 0.1
#: Starting at rest at the reference pose: the initial state is built from it, round-off only.
START_TOL = 1e-12
#: The issue's bound on the loop-closure error over 2 s at dt = 1e-3 (measured ~1e-9 m).
CLOSURE_TOL = 1e-6
#: The reduced formulation rebuilds the tree from the platform state at every step: round-off only.
REDUCED_CLOSURE_TOL = 1e-14
#: Reduced (RK4 at 1 ms) against tree formulation (RK4 at 0.25 ms, where its Baumgarte-limited error is about
#: 1e-12 m; at 1 ms it is 1.3e-9 m) over 0.25 s of tracking under base noise: both are exact constrained
#: dynamics, so what is left is integration error (measured 6e-12 m).
FORMULATIONS_POSE_TOL = 1e-10
#: Energy account E - E0 - W over the same run against the largest |W|: RK4 and the same-stage quadrature of the
#: power are both fourth order; measured ~2e-9.
ENERGY_ACCOUNT_RTOL = 1e-6
#: The issue's bound on the passive energy drift over 2 s, relative to the initial kinetic energy.
ENERGY_DRIFT_MAX = 2e-4
#: Observed orders of the passive drift: semi-implicit Euler first order (measured 1.08), RK4 fourth (4.06).
EULER_ORDER = (0.8, 1.3)
RK4_MIN_ORDER = 3.5
#: Baumgarte gains independent of the step (double pole at 10 rad/s) for the RK4 order: the default gains scale
#: with 1 / dt and make the scheme second order (see test_rk4_with_default_baumgarte_is_fourth_order).
FIXED_BAUMGARTE = (1e2, 20.0)
#: RK4 steps of the passive drift test [s]: coarse enough for a drift above round-off. The tree formulation's
#: drift comes from its Baumgarte terms (2.8e-11 at 1e-2 s); the reduced one's from the slow passive motion
#: alone (1e-15 at 1e-2 s, round-off), so it needs steps ten times coarser.
RK4_STEPS = {"tree": (1e-2, 5e-3), "reduced": (0.1, 0.05)}
#: The paper reports 42-59 dB; the perfect model does far better. 40 dB is the issue's bound.
ISOLATION_MIN_DB = 40.0
#: The switch-on transient (double pole at 2 pi 20 rad/s) decays as (1 + w t) e^(-w t): 5e-5 after 0.1 s.
SETTLE = 0.1
SATURATION = 0.5
#: Relative agreement of the independent isolation computation with metrics(): the same arithmetic.
METRICS_RTOL = 1e-12

# ---------------------------------------------------------------------------------------------- scenarios
#: Tracking: a 5 cm circle at 1 Hz started from rest over 0.2 s, 0.5 s in all.
CIRCLE = {"radius": 0.05, "angular_frequency": 2.0 * np.pi, "ramp_time": 0.2}
TRACKING_DURATION = 0.5
#: Small base noise on all six coordinates (peaks [m, m, m, rad, rad, rad]): lines at 1-5 Hz, 1 s period.
SMALL_NOISE = np.array([0.005, 0.005, 0.005, 0.01, 0.01, 0.01])
#: Passive runs: a constant Cardan-rate reference gives the initial twist (gravity is switched off).
PASSIVE_RATE = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.06])
PASSIVE_DURATION = 2.0
#: The studies' base excitation: 42 mm at the border of the lower platform, about alpha and beta.
STUDY_TILT = tilt_for_border_displacement(0.042)


class _ConstantRate(Motion):
    """``pose(t) = pose0 + t rate``: a reference whose twist at t = 0 is nonzero (the passive runs' start)."""

    def __init__(self, pose0: np.ndarray, rate: np.ndarray) -> None:
        self.pose0, self.rate = np.asarray(pose0, dtype=float), np.asarray(rate, dtype=float)

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(t)
        return self.pose0 + t[:, None] * self.rate, np.tile(self.rate, (n, 1)), np.zeros((n, 6))


class _Zero(Controller):
    """Zero servo moments at any rate (``controller=None`` is fixed at 1 kHz)."""

    name = "zero"

    def update(self, m, ref):
        return np.zeros(6)


class _Recording(StabilizationTracking):
    """Eq. (7), keeping every output it returns (the requested, not the applied, moments)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.outputs: list[np.ndarray] = []

    def update(self, m, ref):
        u = super().update(m, ref)
        self.outputs.append(u.copy())
        return u


class _NaNAfter(Controller):
    """Zero moments, then NaN from ``t_bad`` on."""

    name = "nan"

    def __init__(self, model, t_bad: float) -> None:
        super().__init__(model)
        self.t_bad = t_bad

    def update(self, m, ref):
        return np.full(6, np.nan) if m.t >= self.t_bad - 1e-12 else np.zeros(6)


def _timed(label: str, **kwargs) -> SimulationResult:
    t0 = time.perf_counter()
    r = simulate(**kwargs)
    print(f"  [{label}: {r.t[-1]:.2f} s simulated in {time.perf_counter() - t0:.2f} s]")
    return r


def _assert_equal_results(a: SimulationResult, b: SimulationResult) -> None:
    for k in SimulationResult._ARRAYS:
        x, y = getattr(a, k), getattr(b, k)
        assert x.dtype == y.dtype and np.array_equal(x, y), k
    assert a.events == b.events and a.info == b.info


@pytest.fixture(scope="module")
def internal(design) -> InternalModel:
    return InternalModel.full(design)


@pytest.fixture(scope="module")
def small_noise() -> BandLimitedNoise:
    return BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=3)


@pytest.fixture(scope="module")
def study_noise() -> BandLimitedNoise:
    """The studies' base noise (0.1-5 Hz lines over a 10 s period), seeded."""
    return BandLimitedNoise([3, 4], STUDY_TILT, duration=10.0, seed=1)


# ---------------------------------------------------------------------------------------------- 1. tracking


@pytest.fixture(scope="module")
def tracking_runs(design, internal, small_noise) -> dict:
    """Eq. (7) with the full model on the helical plant; keys (plant dt, control rate, moving base)."""
    ref = Circle(height=float(design.home_pose[2]), **CIRCLE)
    out = {}
    for dt, rate, moving in ((1e-3, 1000.0, True), (5e-4, 2000.0, True), (2.5e-4, 1000.0, True), (1e-3, 1000.0, False)):
        out[dt, rate, moving] = _timed(
            f"tracking dt={dt:g} rate={rate:g} {'moving' if moving else 'fixed'} base",
            plant=Plant(design, dt=dt),
            controller=StabilizationTracking(internal, rate=rate),
            duration=TRACKING_DURATION,
            reference=ref,
            base=small_noise if moving else None,
        )
    return out


def _tracking_error(r: SimulationResult) -> tuple[float, float]:
    d = r.deviation()
    return float(np.max(np.abs(d[:, :3]))), float(np.max(np.abs(d[:, 3:])))


def test_closed_loop_with_the_perfect_model_follows_the_reference(tracking_runs):
    errs = {k: _tracking_error(r) for k, r in tracking_runs.items()}
    for (dt, rate, moving), (ep, er) in errs.items():
        print(f"dt = {dt:g} s, {rate:g} Hz, {'moving' if moving else 'fixed'} base: {ep:.2e} m, {er:.2e} rad")
    for r in tracking_runs.values():
        assert not r.events
        assert np.max(np.abs(r.twist[0])) <= START_TOL  # the ramped circle starts at rest ...
        assert np.max(np.abs(r.pose[0] - r.reference[0])) <= START_TOL  # ... at the reference pose
    for key in ((1e-3, 1000.0, True), (1e-3, 1000.0, False)):
        assert max(errs[key]) <= TRACKING_TOL


def test_tracking_error_is_the_zero_order_hold(tracking_runs):
    """Halving the control period with the plant step halves the error; refining the plant alone does not."""
    coarse = _tracking_error(tracking_runs[1e-3, 1000.0, True])
    fine = _tracking_error(tracking_runs[5e-4, 2000.0, True])
    plant_only = _tracking_error(tracking_runs[2.5e-4, 1000.0, True])
    orders = [float(np.log2(c / f)) for c, f in zip(coarse, fine, strict=True)]
    change = [abs(p / c - 1.0) for p, c in zip(plant_only, coarse, strict=True)]
    print(
        f"tracking error order (position, rotation) with rate = 1 / dt: {orders[0]:.2f}, {orders[1]:.2f}; "
        f"plant step 1e-3 -> 2.5e-4 at 1 kHz changes it by {change[0]:.1%}, {change[1]:.1%}"
    )
    for p in orders:
        assert ZOH_ORDER[0] <= p <= ZOH_ORDER[1]
    assert max(change) <= PLANT_ONLY_CHANGE


# ---------------------------------------------------------------------------------------------- 2. closure, energy


@pytest.fixture(scope="module", params=["reduced", "tree"])
def closure_run(request, design, internal, study_noise) -> SimulationResult:
    return _timed(
        f"closure dt=1e-3 {request.param}",
        plant=Plant(design, dt=1e-3, formulation=request.param),
        controller=StabilizationTracking(internal),
        duration=2.0,
        base=study_noise,
    )


def test_plant_closure_error_over_2_s_at_dt_1e_3(closure_run):
    r = closure_run
    form = r.info["formulation"]
    print(f"closure error over 2 s at dt = 1e-3 ({form}; stabilisation, base noise): max {r.closure_error.max():.1e} m")
    assert len(r.t) == 2001 and not r.events
    assert r.closure_error.max() <= (REDUCED_CLOSURE_TOL if form == "reduced" else CLOSURE_TOL)


def test_reduced_and_tree_formulations_agree(design, internal, small_noise):
    """The null-space (reduced) plant against the KKT (tree) plant: the same closed loop, two exact dynamics."""
    ref = Circle(height=float(design.home_pose[2]), **CIRCLE)
    runs = {
        f: simulate(
            Plant(design, dt=dt, formulation=f),
            StabilizationTracking(internal),
            duration=0.25,
            reference=ref,
            base=small_noise,
        )
        for f, dt in (("reduced", 1e-3), ("tree", 2.5e-4))
    }
    a, b = runs["reduced"], runs["tree"]
    pose = float(np.max(np.abs(a.pose - b.pose)))
    moments = float(np.max(np.abs(a.servo_moments - b.servo_moments)))
    print(f"reduced vs tree plant, 0.25 s: pose {pose:.1e} m, servo moments {moments:.1e} N m")
    assert pose <= FORMULATIONS_POSE_TOL
    assert moments <= FORMULATIONS_POSE_TOL * 1e4  # the PD gains (K_P ~ 1.6e4 1/s^2) amplify pose differences


def test_energy_account_closes_with_servo_and_base_work(closure_run):
    r = closure_run
    residual = float(np.max(np.abs(r.energy - r.energy[0] - r.work)))
    scale = float(np.max(np.abs(r.work)))
    print(f"energy account over 2 s: max |E - E0 - W| = {residual:.1e} J against max |W| = {scale:.2f} J")
    assert scale > 1.0  # servos and base do real work
    assert residual <= ENERGY_ACCOUNT_RTOL * scale


def _passive_drift(design, integrator: str, dt: float, baumgarte=None, formulation: str = "tree") -> float:
    """Max |E - E0 - W| / E0 over 2 s: zero moments, fixed base, gravity switched off, a small initial twist.

    Gravity is switched off after construction (``plant.model.model.gravity = 0``), else the passive platform
    falls onto its stroke limits. The controller is ``None`` (zero moments at 1 kHz) where the step divides 1 ms,
    a zero controller at the step's rate otherwise.
    """
    plant = Plant(design, dt=dt, integrator=integrator, baumgarte=baumgarte, formulation=formulation)
    plant.model.model.gravity = pin.Motion.Zero()
    controller = None if dt <= 1e-3 else _Zero(InternalModel(design), rate=1.0 / dt)
    r = _timed(
        f"passive {integrator} dt={dt:g}",
        plant=plant,
        controller=controller,
        duration=PASSIVE_DURATION,
        reference=_ConstantRate(design.home_pose, PASSIVE_RATE),
    )
    assert not r.events and np.all(r.work == 0.0)  # no moments, base at rest: no work at all
    assert r.energy[0] > 0.0
    return float(np.max(np.abs(r.energy - r.energy[0] - r.work)) / r.energy[0])


@pytest.fixture(scope="module")
def passive_drifts(design) -> dict:
    out = {}
    for f in ("tree", "reduced"):
        gains = FIXED_BAUMGARTE if f == "tree" else None
        out[f, "euler", 1e-3] = _passive_drift(design, "euler", 1e-3, formulation=f)
        out[f, "euler", 5e-4] = _passive_drift(design, "euler", 5e-4, formulation=f)
        for dt in RK4_STEPS[f]:
            out[f, "rk4", dt] = _passive_drift(design, "rk4", dt, gains, formulation=f)
    return out


@pytest.mark.parametrize("formulation", ["reduced", "tree"])
def test_passive_energy_drift_is_first_order_for_semi_implicit_euler(passive_drifts, formulation):
    e1, e2 = passive_drifts[formulation, "euler", 1e-3], passive_drifts[formulation, "euler", 5e-4]
    order = float(np.log2(e1 / e2))
    print(f"semi-implicit Euler ({formulation}), passive, 2 s: drift {e1:.2e} (dt 1e-3), {e2:.2e} (5e-4): "
          f"order {order:.2f}")  # fmt: skip
    assert e1 <= ENERGY_DRIFT_MAX and e2 <= ENERGY_DRIFT_MAX
    assert EULER_ORDER[0] <= order <= EULER_ORDER[1]


@pytest.mark.parametrize("formulation", ["reduced", "tree"])
def test_passive_energy_drift_is_fourth_order_for_rk4(passive_drifts, formulation):
    """The tree formulation with step-independent Baumgarte gains, the reduced one needs none; the steps are
    coarse so that the drift is above round-off (RK4_STEPS)."""
    h1, h2 = RK4_STEPS[formulation]
    e1, e2 = passive_drifts[formulation, "rk4", h1], passive_drifts[formulation, "rk4", h2]
    order = float(np.log2(e1 / e2))
    print(f"RK4 ({formulation}), passive, 2 s: drift {e1:.2e} (dt {h1:g}), {e2:.2e} ({h2:g}): order {order:.2f}")
    assert e1 <= ENERGY_DRIFT_MAX and e2 <= ENERGY_DRIFT_MAX
    assert order >= RK4_MIN_ORDER


def test_rk4_with_default_baumgarte_is_fourth_order(design):
    # The default gains (a fixed double pole at 100 rad/s) allow steps up to 5e-3 s (sqrt(Kp) dt <= 0.5).
    e1, e2 = (
        _passive_drift(design, "rk4", 4e-3, formulation="tree"),
        _passive_drift(design, "rk4", 2e-3, formulation="tree"),
    )
    order = float(np.log2(e1 / e2))
    print(f"RK4, default Baumgarte, passive, 2 s: drift {e1:.2e} (dt 4e-3), {e2:.2e} (2e-3): order {order:.2f}")
    assert order >= RK4_MIN_ORDER


def test_baumgarte_gains_too_stiff_for_the_step_are_refused(design):
    with pytest.raises(InputError, match="sqrt"):
        Plant(design, dt=1e-3, formulation="tree", baumgarte=(1e6, 0.0))  # sqrt(Kp) dt = 1 > 0.5
    Plant(design, dt=1e-3, formulation="tree", baumgarte=(2.5e5, 0.0))  # sqrt(Kp) dt = 0.5: allowed
    with pytest.raises(InputError):
        Plant(design, dt=1e-3, formulation="tree", baumgarte=(-1.0, 0.0))
    with pytest.raises(InputError, match="no drift"):  # the reduced formulation has nothing to stabilise
        Plant(design, dt=1e-3, baumgarte=(1e4, 200.0))
    with pytest.raises(InputError, match="formulation"):
        Plant(design, formulation="kkt")


# ---------------------------------------------------------------------------------------------- 3. determinism


def test_runs_are_bitwise_deterministic_within_one_process(design, internal):
    ref = Circle(height=float(design.home_pose[2]), **CIRCLE)

    def run(plant, noise):
        return simulate(plant, StabilizationTracking(internal), duration=0.1, reference=ref, base=noise)

    plant = Plant(design, dt=1e-3)
    noise = BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=11)
    a = run(plant, noise)
    b = run(plant, noise)  # the same plant and noise objects again (cached base table)
    c = run(Plant(design, dt=1e-3), BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=11))
    d = run(Plant(design, dt=1e-3), BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=12))
    _assert_equal_results(a, b)
    _assert_equal_results(a, c)
    diff = float(np.max(np.abs(a.servo_moments - d.servo_moments)))
    print(f"same seed: identical arrays; another seed changes the moments by up to {diff:.2e} N m")
    assert diff > 1e-6


# ---------------------------------------------------------------------------------------------- 4. limits, bad values


@pytest.fixture(scope="module")
def stroke_runs(design, internal) -> tuple[WorkspaceError, SimulationResult]:
    """A 0.3 m, 2 Hz heave reference: the legs hit their upper stroke limit after ~50 ms."""
    kwargs = {
        "controller": StabilizationTracking(internal),
        "duration": 0.5,
        "reference": Sinusoid(design.home_pose, 2, 0.3, 2.0),
    }
    with pytest.raises(WorkspaceError) as info:
        simulate(Plant(design, dt=1e-3), **kwargs)
    stopped = simulate(Plant(design, dt=1e-3), on_limit="stop", **kwargs)
    return info.value, stopped


def test_a_stroke_limit_stops_the_run_with_a_clear_error(design, stroke_runs):
    err, stopped = stroke_runs
    msg = str(err)
    print(f"WorkspaceError: {msg}")
    assert "stroke" in msg and "leg" in msg
    leg = int(msg.split("leg ")[1].split(":")[0])
    r = err.result
    assert isinstance(r, SimulationResult)
    assert 1 < len(r.t) < 501 and len(r.events) == 1 and "stroke" in r.events[0]
    assert r.leg_lengths[-1, leg] > design.leg_length_max  # the last sample is beyond the limit ...
    assert np.all(r.leg_lengths[:-1] <= design.leg_length_max)  # ... the ones before are not
    assert f"t = {r.t[-1]:.4f} s" in r.events[0]
    # on_limit="stop": the same partial record, returned with the event.
    _assert_equal_results(stopped, r)


def test_the_stroke_error_carries_the_leg_and_the_limit(stroke_runs):
    err, _ = stroke_runs
    leg = int(str(err).split("leg ")[1].split(":")[0])
    assert err.leg == leg and err.limit == "stroke"


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy warns about the NaN arithmetic before the check
def test_a_nan_servo_moment_raises_a_simulation_error(design, internal):
    with pytest.raises(SimulationError, match="non-finite") as info:
        simulate(Plant(design, dt=1e-3), _NaNAfter(internal, 0.005), duration=0.02)
    r = info.value.result
    print(f"NaN moments from t = 5 ms: {info.value}; partial record of {len(r.t)} samples")
    assert isinstance(info.value, RuntimeError) and isinstance(r, SimulationResult)
    assert len(r.t) == 6 and np.all(np.isnan(r.servo_moments[-1]))
    assert np.all(np.isfinite(r.pose)) and np.all(np.isfinite(r.servo_moments[:-1]))


def test_non_finite_measurements_and_references_raise_input_error(design, internal):
    def bad_sensor(m):
        return dataclasses.replace(m, pose=np.full(6, np.nan)) if m.t > 0.002 else m

    with pytest.raises(InputError, match="non-finite"):
        simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), duration=0.01, sensors=bad_sensor)
    with pytest.raises(InputError, match="non-finite"):  # refused when the reference is built
        FixedPose(np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0]))


def test_bad_run_settings_raise_input_error(design, internal):
    with pytest.raises(InputError, match="divide"):
        simulate(Plant(design, dt=3e-4), StabilizationTracking(internal), duration=0.01)
    with pytest.raises(InputError, match="on_limit"):
        simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), duration=0.01, on_limit="ignore")
    with pytest.raises(InputError):
        Plant(design, integrator="rk45")
    with pytest.raises(InputError):
        Plant(design, dt=0.0)


# ---------------------------------------------------------------------------------------------- 5. saturation, delay


def test_saturation_clips_the_applied_moments(design, internal):
    ctrl = _Recording(internal)
    r = simulate(Plant(design, dt=1e-3, saturation=SATURATION), ctrl, duration=0.05)
    requested = np.array(ctrl.outputs)
    clipped = int(np.sum(np.abs(requested) > SATURATION))
    print(
        f"saturation {SATURATION} N m: requested up to {np.abs(requested).max():.3f} N m, "
        f"{clipped} of {requested.size} values clipped; applied max {np.abs(r.servo_moments).max():.3f} N m"
    )
    assert np.max(np.abs(r.servo_moments)) <= SATURATION
    assert clipped > 0  # the holding moments (~0.6 N m) exceed the limit: the clip is active
    assert np.array_equal(r.servo_moments, np.clip(requested, -SATURATION, SATURATION))
    assert r.info["saturation"] == SATURATION
    assert Plant(design, saturation=True).saturation == design.motor_torque_peak


@pytest.mark.parametrize("delay", [1, 2])
def test_delay_applies_each_output_late(design, internal, delay):
    ctrl = _Recording(internal)
    r = simulate(Plant(design, dt=1e-3), ctrl, duration=0.03, delay_samples=delay)
    requested = np.array(ctrl.outputs)
    assert np.all(r.servo_moments[:delay] == 0.0)
    assert np.array_equal(r.servo_moments[delay:], requested[:-delay])
    r0 = simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), duration=0.03)
    # The first samples: the same initial state, so the delayed run applies delay 0's first output `delay` late.
    assert np.array_equal(r.servo_moments[delay], r0.servo_moments[0])
    print(
        f"delay {delay}: applied[k] = requested[k - {delay}], zeros before; first output {r0.servo_moments[0].round(4)}"
    )


def test_delay_shifts_a_state_independent_controller_exactly(design, internal, small_noise):
    """Eq. (2) does not read the platform state: one sample of delay shifts the whole record by one sample."""
    kwargs = {"controller": IdealStabilization(internal), "duration": 0.05, "base": small_noise}
    r0 = simulate(Plant(design, dt=1e-3), **kwargs)
    r1 = simulate(Plant(design, dt=1e-3), delay_samples=1, **kwargs)
    assert np.all(r1.servo_moments[0] == 0.0)
    assert np.array_equal(r1.servo_moments[1:], r0.servo_moments[:-1])
    assert not np.array_equal(r1.servo_moments, r0.servo_moments)


# ---------------------------------------------------------------------------------------------- 6. study, record


@pytest.fixture(scope="module")
def study_run(design, internal, study_noise) -> SimulationResult:
    """Study 1 in short: legs clamped for 0.2 s, then eq. (7) with the full model, 0.5 s, default plant."""
    return _timed(
        "study dt=2.5e-4",
        plant=Plant(design),
        controller=StabilizationTracking(internal),
        duration=0.5,
        reference=FixedPose(np.array([0.0, 0.0, design.home_pose[2], 0.0, 0.0, 0.0])),
        base=study_noise,
        clamp_until=0.2,
    )


def _metrics(r: SimulationResult, settle: float = 0.0) -> dict:
    # gamma is not excited while clamped (rms 0): its isolation is -inf and numpy warns about log10(0).
    with np.errstate(divide="ignore"):
        return r.metrics(settle=settle)


def test_short_study_isolates_alpha_and_beta(study_run):
    m = _metrics(study_run, SETTLE)
    m0 = _metrics(study_run)
    iso, iso0 = m["isolation_dB"], m0["isolation_dB"]
    print(
        f"isolation (full model, settle {SETTLE} s): alpha {iso['alpha']:.1f} dB, beta {iso['beta']:.1f} dB "
        f"(x {iso['x']:.1f}, y {iso['y']:.1f}, z {iso['z']:.1f}); without settling, the switch-on transient "
        f"gives alpha {iso0['alpha']:.1f} dB, beta {iso0['beta']:.1f} dB"
    )
    assert not m["events"]
    assert iso["alpha"] > ISOLATION_MIN_DB and iso["beta"] > ISOLATION_MIN_DB


def _settled(r: SimulationResult, settle: float) -> np.ndarray:
    """The controlled samples at least ``settle`` after the switch-on."""
    return r.controlled & (r.t >= r.t[r.controlled][0] + settle)


def _isolation(r: SimulationResult, settle: float) -> np.ndarray:
    """Independent: 20 log10(rms clamped / rms controlled) of pose - reference, angles wrapped."""
    dev = r.pose - r.reference
    dev[:, 3:] = np.angle(np.exp(1j * dev[:, 3:]))
    rms = [np.sqrt(np.mean(dev[mask] ** 2, axis=0)) for mask in (~r.controlled, _settled(r, settle))]
    return 20.0 * np.log10(rms[0][:5] / rms[1][:5])  # gamma (not excited) left out


def test_metrics_keys_and_isolation(study_run, tracking_runs):
    r = study_run
    for settle in (0.0, SETTLE):
        m = _metrics(r, settle)
        assert set(m) == {
            "events",
            "clamped",
            "controlled",
            "isolation_dB",
            "path_xy_max",
            "path_xy_rms",
            "servo_moment_peak",
            "servo_moment_rms",
            "closure_error_max",
            "energy_account_residual_max",
        }
        assert set(m["clamped"]) == set(m["controlled"]) == {"rms", "peak", "samples"}
        assert m["clamped"]["samples"] == 200
        assert m["controlled"]["samples"] == int(np.sum(_settled(r, settle))) > 150
        got = np.array([m["isolation_dB"][k] for k in ("x", "y", "z", "alpha", "beta")])
        assert np.max(np.abs(got - _isolation(r, settle)) / np.abs(got)) <= METRICS_RTOL
        assert m["closure_error_max"] == float(r.closure_error.max())
    # A run without clamping has no clamped statistics and no isolation.
    m = _metrics(tracking_runs[1e-3, 1000.0, True])
    assert "clamped" not in m and "isolation_dB" not in m and "controlled" in m
    print(f"metrics keys: {sorted(_metrics(r))}")


def test_save_load_round_trip_is_exact(study_run, stroke_runs, tmp_path):
    for name, r in (("study", study_run), ("stopped", stroke_runs[1])):
        path = r.save(tmp_path / name / "data.npz")
        back = SimulationResult.load(path)
        _assert_equal_results(back, r)
        assert _metrics(back) == _metrics(r)
    print(f"save/load: {len(study_run.t)} and {len(stroke_runs[1].t)} samples, events {stroke_runs[1].events}")


# ---------------------------------------------------------------------------------------------- 6. the reduced step


class _ListController(StabilizationTracking):
    """Eq. (7) returning a plain list (a user's controller need not return numpy arrays)."""

    def update(self, m, ref):
        return super().update(m, ref).tolist()


class _WrongShape(Controller):
    name = "wrong shape"

    def update(self, m, ref):
        return np.zeros(5)


def test_controller_outputs_are_converted_or_refused(design, internal):
    a = simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), duration=0.02)
    b = simulate(Plant(design, dt=1e-3), _ListController(internal), duration=0.02)
    assert np.array_equal(a.servo_moments, b.servo_moments)
    with pytest.raises(SimulationError, match="shape"):
        simulate(Plant(design, dt=1e-3), _WrongShape(internal), duration=0.01)


def test_reduced_step_cache_is_exact_and_survives_a_failed_step(design, monkeypatch):
    """Continuing from the last step's arrays (cached end state) equals a fresh plant; a step that fails part-way
    leaves no stale cache behind, and moments of a wrong shape are refused before anything changes."""
    base = BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=13)
    u = np.full(6, 0.2)
    real_crba = pin.crba

    def failing_crba(*args):  # the second stage of a step fails, after the buffers took the other state
        failing_crba.calls += 1
        if failing_crba.calls == 2:
            raise RuntimeError("injected failure")
        return real_crba(*args)

    def run(plant, steps, poison=None):
        plant.prepare_base(base, 0.1)
        q, v = q0, v0 = plant.initial_state(design.home_pose, np.zeros(6), base, 0.0)
        for k in range(steps):
            if poison == "shape" and k == 2:
                with pytest.raises(InputError, match="servo_moments"):
                    plant.step(q0.copy(), v0.copy(), 0.0, np.zeros(5), base)
            if poison == "part-way" and k == 2:  # another state, failing inside the step
                failing_crba.calls = 0
                monkeypatch.setattr(pin, "crba", failing_crba)
                with pytest.raises(RuntimeError, match="injected"):
                    plant.step(q0.copy(), v0.copy(), 0.0, u, base)
                monkeypatch.setattr(pin, "crba", real_crba)
            q, v, _ = plant.step(q, v, k * 1e-3, u, base)
        return q, v

    cached, refused, poisoned = Plant(design, dt=1e-3), Plant(design, dt=1e-3), Plant(design, dt=1e-3)
    q1, v1 = run(cached, 5)
    q3, v3 = run(refused, 5, poison="shape")
    q2, v2 = run(poisoned, 5, poison="part-way")
    assert cached.reduced.cache_hits == 4  # every step after the first continued from the last one's end state
    assert refused.reduced.cache_hits == 4  # the refused call changed nothing
    assert poisoned.reduced.cache_hits == 3  # the step after the failed one started afresh
    plant = Plant(design, dt=1e-3)  # the same steps, each from fresh copies (no cache hit)
    plant.prepare_base(base, 0.1)
    q, v = plant.initial_state(design.home_pose, np.zeros(6), base, 0.0)
    for k in range(5):
        q, v, _ = plant.step(q.copy(), v.copy(), k * 1e-3, u, base)
    assert plant.reduced.cache_hits == 0
    for x, y in ((q1, q), (v1, v), (q2, q), (v2, v), (q3, q), (v3, v)):
        assert np.max(np.abs(x - y)) <= 1e-13
    with pytest.raises(ValueError):  # the returned state is read-only: the cache relies on it
        q1[0] = 0.0


@pytest.mark.parametrize("spindle", ["mimic", "armature"])
def test_reduced_plant_on_the_other_spindle_models(design, internal, small_noise, spindle):
    """The mimic model is exact like the helical one; the armature model drops the spindles' gyroscopic terms."""
    ref = Circle(height=float(design.home_pose[2]), **CIRCLE)
    runs = {
        s: simulate(
            Plant(design, dt=1e-3, spindle=s),
            StabilizationTracking(internal),
            duration=0.25,
            reference=ref,
            base=small_noise,
        )
        for s in ("helical", spindle)
    }
    diff = float(np.max(np.abs(runs[spindle].pose - runs["helical"].pose)))
    print(f"reduced plant, {spindle} against helical over 0.25 s: {diff:.1e} m")
    assert diff <= (1e-10 if spindle == "mimic" else 1e-6)
    assert runs[spindle].closure_error.max() <= REDUCED_CLOSURE_TOL


def test_spherical_joint_limit_stops_the_reduced_plant_within_the_step(design, internal):
    """With a plant step finer than the control period, a cone angle beyond its limit is caught at the step."""
    limit, amplitude, frequency = 0.1, 0.2, 1.0  # [rad], [rad], [Hz]: alpha swings the cone angles past 0.1 rad
    tight = dataclasses.replace(design, spherical_joint_limit=limit)
    ctrl = StabilizationTracking(InternalModel.full(tight))
    reference = Sinusoid(tight.home_pose, dof=3, amplitude=amplitude, frequency=frequency)
    with pytest.raises(WorkspaceError) as info:
        simulate(Plant(tight, dt=2.5e-4), ctrl, duration=1.0, reference=reference)
    assert info.value.limit == "spherical_joint"
    r = info.value.result
    overshoot = float(np.max(inverse_kinematics(tight, r.pose[-1]).spherical_joint_angles)) - limit
    rate = 2 * np.pi * frequency * amplitude  # the largest alpha rate [rad/s]
    print(f"spherical limit: stopped at t = {r.t[-1]:.5f} s, {overshoot:.1e} rad beyond the limit")
    assert 0.0 < overshoot <= 1.2 * rate * 2.5e-4  # within one plant step (a per-sample check allows 4)


@pytest.mark.parametrize("spindle", ["helical", "mimic", "armature"])
def test_the_loops_energy_function_is_the_plants_energy(design, spindle):
    plant = Plant(design, spindle=spindle, dt=1e-3)
    base = BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=14)
    q, v = plant.initial_state(design.home_pose, np.full(6, 0.05), base, 0.3)
    kinetic, potential = plant.model.energy(q, v)  # two separate Pinocchio calls (mimic: crba and the bodies)
    assert abs(plant.energy_function()(q, v) - (kinetic + potential)) <= 1e-12 * max(1.0, abs(potential))
    assert kinetic > 1e-6  # the state moves: the kinetic part is tested too


def test_steps_finer_than_the_control_period_over_a_partial_last_period(design, internal):
    """n_sub > 1 with a duration that is not a whole number of control periods: the run covers its samples (the
    base table holds every step), equal to the run over the whole periods."""
    ctrl = StabilizationTracking(internal, rate=100.0)
    base = BandLimitedNoise(range(6), SMALL_NOISE, duration=1.0, seed=15)
    a = simulate(Plant(design, dt=1e-3), ctrl, duration=0.0151, base=base)
    b = simulate(Plant(design, dt=1e-3), StabilizationTracking(internal, rate=100.0), duration=0.02, base=base)
    assert a.t[-1] == pytest.approx(0.02) and np.array_equal(a.pose, b.pose)


class _BlowUp(Controller):
    """Huge moments from 3 ms on: the state overflows."""

    name = "blow-up"

    def update(self, m, ref):
        return np.full(6, 1e300 if m.t >= 0.003 else 0.0)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy warns about the overflow before the check
@pytest.mark.parametrize("formulation", ["reduced", "tree"])
def test_a_state_that_overflows_raises_a_simulation_error_with_the_record(design, internal, formulation):
    with pytest.raises(SimulationError, match="non-finite state") as info:
        simulate(Plant(design, dt=1e-3, formulation=formulation), _BlowUp(internal), duration=0.02)
    assert info.value.result is not None and info.value.result.t[-1] == pytest.approx(0.003)


class _Infinite(Controller):
    name = "infinite"

    def update(self, m, ref):
        return np.full(6, np.inf)


def test_an_infinite_output_is_an_error_even_with_saturation(design, internal):
    """The controller's output is checked before the delay and the saturation (issue 11: it used to saturate to the
    limit and the run went on)."""
    with pytest.raises(SimulationError, match="non-finite servo moments"):
        simulate(Plant(design, dt=1e-3, saturation=0.5), _Infinite(internal), duration=0.01)
