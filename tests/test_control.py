"""Controllers against independent computations: pole placement, the SE(3) pose error, eqs. (2), (6), (7) against
inverse dynamics on another spindle model, the reduced and the perturbed internal models."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
import scipy.signal
from conftest import sample_workspace_poses

from hexapod_pin import (
    ComputedTorque,
    HexapodDesign,
    HexapodModel,
    IdealStabilization,
    InputError,
    InternalModel,
    RigidBody,
    StabilizationTracking,
    cardan_angles,
    inverse_dynamics,
    pd_gains,
)
from hexapod_pin.constants import STANDARD_GRAVITY
from hexapod_pin.control.controllers import Measurement, Reference, perturbed_payload, pose_error
from hexapod_pin.simulation.trajectories import Circle

# ---------------------------------------------------------------------------------------------- tolerances
#: Gains and poles are a few float operations on w = 2 pi f (and K_D^2 - 4 K_P is exactly 0): a few ulp.
GAIN_RTOL = 1e-14
#: scipy's step response of a critically damped pair is monotone; allow round-off of its matrix exponential.
STEP_OVERSHOOT_TOL = 1e-9
#: The analytic critically damped step 1 - (1 + w t) e^{-w t} against scipy.signal.step: its ODE accuracy.
STEP_SHAPE_TOL = 1e-6
#: An underdamped pair (K_D reduced by 20 %, zeta = 0.8) overshoots by exp(-pi zeta / sqrt(1 - zeta^2)) = 1.5 %;
#: the check must see it.
UNDERDAMPED_MIN_OVERSHOOT = 1e-2
#: pose_error is exact algebra (trace, acos, a 3 x 3 product) plus a Cardan round trip: ~1e-15 on O(1) numbers.
POSE_ERROR_TOL = 1e-12
#: Two exact models of the same mechanics (mimic in the controller, helical in the oracle): the issue's bound.
EXACT_RTOL = 1e-9
#: Legs of 1e-9 kg against 45 kg on the platform: their share of the velocity terms is ~1e-9 relative.
MASSLESS_LEG_MASS = 1e-9
MASSLESS_RTOL = 1e-6
#: The reduced model at the studies' state (circle r = 0.12 m, 4 s; base tilting 4 deg at 5 Hz): it must differ
#: from the full one by far more than round-off (it drops real terms) and by less than 10 % (it is usable).
REDUCED_MIN_RERR = 1e-4
REDUCED_MAX_RERR = 0.1
#: Near-pi rotations: Pinocchio's log3 stays accurate to ~1e-15 there; 1e-6 rad is a generous bound.
NEAR_PI_TOL = 1e-6

#: Platform and base states for the controller comparisons: home +- box, twists and accelerations N(0, scale).
STATE_BOX = np.array([0.04, 0.04, 0.04, 0.08, 0.08, 0.08])
BASE_BOX = np.array([0.01, 0.01, 0.01, 0.03, 0.03, 0.03])
TWIST_SCALE = np.array([0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
ACCELERATION_SCALE = np.array([2.0, 2.0, 2.0, 5.0, 5.0, 5.0])
#: Reference offsets from the measured state (a tracking error of a few mm / mrad).
REF_OFFSET = np.array([3e-3, 3e-3, 3e-3, 5e-3, 5e-3, 5e-3])
N_STATES = 20
#: Per-DOF bandwidths (all distinct, so a mixed-up DOF order shows).
BANDWIDTHS = np.array([5.0, 8.0, 12.0, 15.0, 20.0, 30.0])


def _rotation(angles: np.ndarray) -> np.ndarray:
    """Cardan R = Rx Ry Rz through Pinocchio's exponential only (independent of hexapod_pin.rotations)."""
    a, b, g = angles
    return pin.exp3(np.array([a, 0.0, 0.0])) @ pin.exp3(np.array([0.0, b, 0.0])) @ pin.exp3(np.array([0.0, 0.0, g]))


def _log_error(ref_pose: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Independent pose error: [t_ref - t; log3(R_ref R^T)] with Pinocchio."""
    return np.concatenate([ref_pose[:3] - pose[:3], pin.log3(_rotation(ref_pose[3:]) @ _rotation(pose[3:]).T)])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def internal(design) -> dict[str, InternalModel]:
    return {"full": InternalModel.full(design), "reduced": InternalModel.reduced(design)}


@pytest.fixture(scope="module")
def oracle(design) -> HexapodModel:
    """Inverse dynamics on the helical spindle model: exact, built apart from the controllers' mimic model."""
    return HexapodModel(design, spindle="helical", moving_base=True)


@pytest.fixture(scope="module")
def states(design) -> list[tuple[Measurement, Reference]]:
    """Random measurements (moving base) and references near them, inside the workspace."""
    rng = np.random.default_rng(700)
    poses = sample_workspace_poses(design, N_STATES, seed=701, box=STATE_BOX)
    out = []
    for pose in poses:
        m = Measurement(
            0.0,
            pose,
            rng.normal(size=6) * TWIST_SCALE,
            rng.uniform(-1.0, 1.0, 6) * BASE_BOX,
            rng.normal(size=6) * TWIST_SCALE,
            rng.normal(size=6) * ACCELERATION_SCALE,
        )
        ref = Reference(
            pose + rng.uniform(-1.0, 1.0, 6) * REF_OFFSET,
            m.twist + rng.normal(size=6) * 0.1 * TWIST_SCALE,
            rng.normal(size=6) * ACCELERATION_SCALE,
        )
        out.append((m, ref))
    return out


# ---------------------------------------------------------------------------------------------- 1. gains


@pytest.mark.parametrize("bandwidth", [20.0, BANDWIDTHS], ids=["scalar", "per-dof"])
def test_gains_place_the_poles_where_designed(bandwidth):
    g = pd_gains(bandwidth)
    w = 2.0 * np.pi * np.broadcast_to(bandwidth, (6,))
    assert g.K_P.shape == g.K_D.shape == (6,)
    assert np.max(np.abs(g.K_P - w**2) / w**2) <= GAIN_RTOL
    assert np.max(np.abs(g.K_D - 2.0 * w) / w) <= GAIN_RTOL
    poles = g.poles
    assert poles.shape == (6, 2)
    assert np.max(np.abs(poles - (-w)[:, None]) / w[:, None]) <= GAIN_RTOL
    # A double root of s^2 + K_D s + K_P at -w: the polynomial and its derivative both vanish there.
    s = -w
    assert np.max(np.abs(s**2 + g.K_D * s + g.K_P) / w**2) <= GAIN_RTOL
    assert np.max(np.abs(2.0 * s + g.K_D) / w) <= GAIN_RTOL
    print(f"pd_gains({bandwidth}): poles {poles[:, 0].real} rad/s (double, real)")


@pytest.mark.parametrize("bad", [0.0, -5.0, np.nan, np.inf, [20.0] * 5 + [0.0], [20.0] * 5 + [-1.0]])
def test_invalid_bandwidths_raise_input_error(bad):
    with pytest.raises(InputError, match="bandwidth"):
        pd_gains(bad)


@pytest.mark.parametrize("bad", [[20.0, 20.0, 20.0], np.full((2, 6), 20.0), "fast"], ids=["(3,)", "(2,6)", "str"])
def test_badly_shaped_bandwidths_raise_input_error(bad):
    with pytest.raises(InputError):
        pd_gains(bad)


def _step_response(K_P: float, K_D: float) -> tuple[np.ndarray, np.ndarray]:
    """Independent linear simulation: the step of e_ddot + K_D e_dot + K_P e = K_P r (scipy.signal)."""
    w = np.sqrt(K_P)
    t = np.linspace(0.0, 20.0 / w, 4001)
    t, y = scipy.signal.step(scipy.signal.lti([K_P], [1.0, K_D, K_P]), T=t)
    return t, y


def test_step_response_never_overshoots():
    g = pd_gains(BANDWIDTHS)
    worst_over, worst_shape = -np.inf, 0.0
    for kp, kd in zip(g.K_P, g.K_D, strict=True):
        t, y = _step_response(kp, kd)
        w = np.sqrt(kp)
        worst_over = max(worst_over, float(np.max(y) - 1.0))
        assert np.all(np.diff(y) >= -STEP_OVERSHOOT_TOL)  # monotone: the error e = 1 - y never changes sign
        worst_shape = max(worst_shape, float(np.max(np.abs(y - (1.0 - (1.0 + w * t) * np.exp(-w * t))))))
    # The same check sees the overshoot of an underdamped pair (the test can fail).
    _, y_under = _step_response(g.K_P[0], 0.8 * g.K_D[0])
    print(
        f"critically damped steps: max(y) - 1 = {worst_over:.1e}, vs 1 - (1 + w t) e^(-wt): {worst_shape:.1e}; "
        f"zeta = 0.8 overshoots by {np.max(y_under) - 1:.2%}"
    )
    assert worst_over <= STEP_OVERSHOOT_TOL
    assert worst_shape <= STEP_SHAPE_TOL
    assert np.max(y_under) - 1.0 >= UNDERDAMPED_MIN_OVERSHOOT


# ---------------------------------------------------------------------------------------------- 2. pose error


def test_pose_error_is_zero_at_equal_poses(design):
    poses = sample_workspace_poses(design, 50, seed=710)
    worst = max(float(np.max(np.abs(pose_error(p, p)))) for p in poses)
    print(f"pose_error(p, p), 50 poses: max {worst:.1e}")
    assert worst <= POSE_ERROR_TOL


@pytest.mark.parametrize("size", [1e-9, 1e-6, 1e-3, 0.1, 1.0, 2.5])
def test_pose_error_is_the_left_perturbation(design, size):
    """R_ref = exp3(dtheta) R, t_ref = t + dt gives [dt; dtheta] (exactly: log3 inverts exp3 below pi)."""
    rng = np.random.default_rng(720)
    worst = 0.0
    for pose in sample_workspace_poses(design, 20, seed=721):
        d_theta = rng.normal(size=3)
        d_theta *= size / np.linalg.norm(d_theta)
        d_t = rng.normal(size=3) * size
        R_ref = pin.exp3(d_theta) @ _rotation(pose[3:])
        ref = np.concatenate([pose[:3] + d_t, cardan_angles(R_ref)])
        worst = max(worst, float(np.max(np.abs(pose_error(ref, pose) - np.concatenate([d_t, d_theta])))))
    print(f"|dtheta| = {size:g}: pose_error vs [dt; dtheta], max {worst:.1e}")
    assert worst <= POSE_ERROR_TOL


def test_pose_error_is_antisymmetric_and_matches_log3(design):
    a = sample_workspace_poses(design, 50, seed=730)
    b = sample_workspace_poses(design, 50, seed=731)
    anti = max(float(np.max(np.abs(pose_error(x, y) + pose_error(y, x)))) for x, y in zip(a, b, strict=True))
    log3 = max(float(np.max(np.abs(pose_error(x, y) - _log_error(x, y)))) for x, y in zip(a, b, strict=True))
    print(f"pose_error(a, b) + pose_error(b, a): {anti:.1e}; vs Pinocchio log3: {log3:.1e}")
    assert anti <= POSE_ERROR_TOL
    assert log3 <= POSE_ERROR_TOL


@pytest.mark.parametrize("gap", [1e-7, 1e-9])
def test_pose_error_near_pi(design, gap):
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    pose = np.array([0.0, 0.0, 0.75, 0.1, 0.2, 0.3])
    ref = np.concatenate([pose[:3], cardan_angles(pin.exp3((np.pi - gap) * axis) @ _rotation(pose[3:]))])
    expected = (np.pi - gap) * axis
    err = float(np.max(np.abs(pose_error(ref, pose)[3:] - expected)))
    err_log3 = float(np.max(np.abs(_log_error(ref, pose)[3:] - expected)))
    print(f"rotation pi - {gap:g}: pose_error off by {err:.1e} rad (Pinocchio log3: {err_log3:.1e})")
    assert err <= NEAR_PI_TOL


# ---------------------------------------------------------------------------------------------- 3. eqs. (2), (6), (7)


def _command(gains, m: Measurement, ref: Reference) -> np.ndarray:
    """A_cmd = A_ref + K_D e_dot + K_P e with the independent (log3) pose error."""
    return ref.acceleration + gains.K_D * (ref.twist - m.twist) + gains.K_P * _log_error(ref.pose, m.pose)


def test_eq7_with_the_full_model_equals_inverse_dynamics(internal, oracle, states):
    gains = pd_gains(BANDWIDTHS)
    ctrl = StabilizationTracking(internal["full"], gains)
    worst = 0.0
    for m, ref in states:
        u = ctrl.update(m, ref)
        A = _command(gains, m, ref)
        expected = inverse_dynamics(
            oracle, m.pose, m.twist, A, m.base_pose, m.base_twist, m.base_acceleration
        ).servo_moments[0]
        assert u.shape == (6,)
        worst = max(worst, _rel(u, expected))
    print(f"eq. 7 (full model) vs inverse dynamics (helical), {len(states)} states: {worst:.1e}")
    assert worst <= EXACT_RTOL


def test_ideal_stabilization_equals_inverse_dynamics_at_the_still_reference(internal, oracle, states):
    ctrl = IdealStabilization(internal["full"])
    worst = 0.0
    for m, ref in states:
        u = ctrl.update(m, ref)
        expected = inverse_dynamics(
            oracle, ref.pose, np.zeros(6), np.zeros(6), m.base_pose, m.base_twist, m.base_acceleration
        ).servo_moments[0]
        worst = max(worst, _rel(u, expected))
        # Pure feedforward: the measured platform state does not enter.
        other = dataclasses.replace(m, pose=ref.pose + 0.01, twist=m.twist + 1.0)
        assert np.array_equal(ctrl.update(other, ref), u)
    print(f"eq. 2 vs inverse dynamics at the reference pose, platform still, {len(states)} states: {worst:.1e}")
    assert worst <= EXACT_RTOL


def test_computed_torque_ignores_the_base(internal, oracle, states):
    gains = pd_gains(BANDWIDTHS)
    ctrl = ComputedTorque(internal["full"], gains)
    worst = 0.0
    for m, ref in states:
        u = ctrl.update(m, ref)
        expected = inverse_dynamics(oracle, m.pose, m.twist, _command(gains, m, ref)).servo_moments[0]
        worst = max(worst, _rel(u, expected))
        resting = dataclasses.replace(m, base_pose=np.zeros(6), base_twist=np.zeros(6), base_acceleration=np.zeros(6))
        assert np.array_equal(ctrl.update(resting, ref), u)
    # With a moving base eq. 7 differs from eq. 6 (else the comparison above proves nothing about the base).
    m, ref = states[0]
    diff = _rel(
        ComputedTorque(internal["full"], gains).update(m, ref),
        StabilizationTracking(internal["full"], gains).update(m, ref),
    )
    print(f"eq. 6 vs inverse dynamics with the base at rest: {worst:.1e}; eq. 6 vs eq. 7 on a moving base: {diff:.2f}")
    assert worst <= EXACT_RTOL
    assert diff > 1e-3


# ---------------------------------------------------------------------------------------------- 4. internal models


def _realistic_cases(design: HexapodDesign, n: int = 9) -> list[tuple[Measurement, Reference]]:
    """The studies' case: the platform on the 0.12 m / 4 s circle, the base tilting 4 deg at 5 Hz about x."""
    c = Circle(0.12, 2.0 * np.pi / 4.0, float(design.home_pose[2])).sample(np.linspace(0.0, 1.0, n))
    amp, w = np.radians(4.0), 2.0 * np.pi * 5.0
    out = []
    for k, t in enumerate(c.t):
        z, vz, az = np.zeros(6), np.zeros(6), np.zeros(6)
        # alpha only: omega_B = alpha_dot e_x and omega_B_dot = alpha_ddot e_x exactly.
        z[3], vz[3], az[3] = amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)
        out.append(
            (Measurement(t, c.pose[k], c.twist[k], z, vz, az), Reference(c.pose[k], c.twist[k], c.acceleration[k]))
        )
    return out


def test_reduced_model_is_a_small_approximation(design, internal):
    full = StabilizationTracking(internal["full"])
    reduced = StabilizationTracking(internal["reduced"])
    errs = []
    for m, ref in _realistic_cases(design):
        uf, ur = full.update(m, ref), reduced.update(m, ref)
        errs.append(float(np.linalg.norm(ur - uf) / np.linalg.norm(uf)))
    worst = max(errs)
    print(f"reduced vs full model (eq. 7, studies' state): |du| / |u| max {worst:.2%}, mean {np.mean(errs):.2%}")
    assert "reduced" in internal["reduced"].name and "full" in internal["full"].name
    assert REDUCED_MIN_RERR <= worst <= REDUCED_MAX_RERR


def _hand_platform_velocity_terms(design: HexapodDesign, pose: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Eq. (28)'s platform terms by hand, body by body: [sum m w x (w x s); sum w x Theta_O w] in {I}."""
    R = _rotation(pose[3:])
    w = twist[3:]
    lin, ang = np.zeros(3), np.zeros(3)
    for body in (design.platform, design.payload):
        c = body.com
        theta_O = R @ (body.inertia + body.mass * (c @ c * np.eye(3) - np.outer(c, c))) @ R.T
        lin += body.mass * np.cross(w, np.cross(w, R @ c))
        ang += np.cross(w, theta_O @ w)
    return np.concatenate([lin, ang])


def _massless_legs(design: HexapodDesign) -> HexapodDesign:
    def tiny(b: RigidBody) -> RigidBody:
        return RigidBody(MASSLESS_LEG_MASS, b.com, b.inertia * (MASSLESS_LEG_MASS / b.mass))

    return design.replace(support=tiny(design.support), spindle=tiny(design.spindle), cylinder=tiny(design.cylinder))


def test_reduced_velocity_terms_are_the_platforms_own(design, internal):
    rng = np.random.default_rng(740)
    poses = sample_workspace_poses(design, 10, seed=741, box=STATE_BOX)
    twists = rng.normal(size=(10, 6)) * TWIST_SCALE
    hand = max(
        _rel(internal["reduced"].terms(p, v, None, None).G[0], _hand_platform_velocity_terms(design, p, v))
        for p, v in zip(poses, twists, strict=True)
    )
    # Physics check: with (nearly) massless legs the full model's G is the platform's alone.
    light = _massless_legs(design)
    full_l, red_l = InternalModel.full(light), InternalModel.reduced(light)
    massless = max(
        _rel(red_l.terms(p, v, None, None).G[0], full_l.terms(p, v, None, None).G[0])
        for p, v in zip(poses, twists, strict=True)
    )
    print(f"reduced G vs the hand formula: {hand:.1e}; vs the full model with 1e-9 kg legs: {massless:.1e}")
    assert hand <= EXACT_RTOL
    assert massless <= MASSLESS_RTOL


def test_perturbed_payload_scales_the_mass_exactly(design):
    p = design.payload
    d = perturbed_payload(design, 1.1)
    assert d.payload.mass == p.mass * 1.1
    assert np.array_equal(d.payload.com, p.com) and np.array_equal(d.payload.inertia, p.inertia)
    for f in dataclasses.fields(design):
        if f.name not in ("payload", "name"):
            a, b = getattr(d, f.name), getattr(design, f.name)
            assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b, f.name
    d2 = perturbed_payload(design, 1.0, com_offset=(0.01, -0.02, 0.005), inertia_factor=1.5)
    assert d2.payload.mass == p.mass
    assert np.array_equal(d2.payload.com, p.com + np.array([0.01, -0.02, 0.005]))
    assert np.array_equal(d2.payload.inertia, 1.5 * p.inertia)
    with pytest.raises(InputError):
        perturbed_payload(design.replace(payload=None), 1.1)


def test_perturbed_payload_changes_the_gravity_terms_by_its_extra_weight(design):
    """At the home pose the controller's g changes by the extra 0.1 m_payload of weight and its moment."""
    pose = design.home_pose
    g_nom = InternalModel.full(design).terms(pose, np.zeros(6), None, None).g[0]
    g_pert = InternalModel.full(perturbed_payload(design, 1.1)).terms(pose, np.zeros(6), None, None).g[0]
    dm = 0.1 * design.payload.mass
    f = np.array([0.0, 0.0, dm * STANDARD_GRAVITY])  # the legs hold the weight: J_p^T F = g, +z
    s = _rotation(pose[3:]) @ design.payload.com
    expected = np.concatenate([f, np.cross(s, f)])
    err = _rel(g_pert - g_nom, expected)
    print(f"perturbed payload (+10 %): change of g vs the extra weight {expected.round(3)}: {err:.1e}")
    assert err <= EXACT_RTOL


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_one_rnea_step_equals_the_assembled_terms(design, internal, kind):
    """The controllers' right-hand side (one tree inverse dynamics) equals M A + M_B A_B + G + g from terms()."""
    rng = np.random.default_rng(750)
    model = internal[kind]
    poses = sample_workspace_poses(design, 8, seed=751, box=STATE_BOX)
    worst = 0.0
    for p in poses:
        V, A = rng.normal(size=6) * TWIST_SCALE, rng.normal(size=6) * 5
        z = rng.uniform(-1, 1, 6) * [0.01, 0.01, 0.01, 0.02, 0.02, 0.02]
        Vb, Ab = rng.normal(size=6) * 0.1, rng.normal(size=6)
        res = model.terms(p, V, z, Vb)
        expected = res.M[0] @ A + res.M_B[0] @ Ab + res.G[0] + res.g[0]
        rhs, J_p = model.generalized_force(p, V, A, z, Vb, Ab)
        worst = max(worst, _rel(rhs, expected))
        assert np.array_equal(J_p, res.J_p[0])
        # The controllers' fused path: the same force through the compiled solve, as spindle moments.
        u = model.servo_moments(p, V, A, z, Vb, Ab)
        worst = max(worst, _rel(u, design.pitch * np.linalg.solve(res.J_p[0].T, expected)))
    assert worst <= EXACT_RTOL


def test_the_compiled_6x6_solve_equals_numpy_and_refuses_a_singular_jacobian():
    from hexapod_pin._kernels.linalg6 import solve_transposed6

    rng = np.random.default_rng(752)
    x = np.empty(6)
    for _ in range(50):
        J, b = rng.normal(size=(6, 6)), rng.normal(size=6)
        J[:, 0] *= 1e-3 if rng.random() < 0.5 else 1.0  # badly scaled columns need the pivoting
        solve_transposed6(J, b, x)
        expected = np.linalg.solve(J.T, b)
        assert np.max(np.abs(x - expected)) <= 1e-9 * max(1.0, float(np.max(np.abs(expected))))
    J = rng.normal(size=(6, 6))
    J[3] = 0.0  # a leg with no direction: J^T has a zero column
    with pytest.raises(ZeroDivisionError, match="singular"):
        solve_transposed6(J, np.ones(6), x)


def test_the_batched_forces_and_their_condition_number_equal_numpy():
    """``platform_forces_batch``: the forces as numpy's solve, the 1-norm condition number of ``J_p^T`` as
    ``np.linalg.cond(., 1)``, and ``inf`` (forces NaN) for an exactly singular ``J_p``."""
    from hexapod_pin._kernels.projections import platform_forces_batch

    rng = np.random.default_rng(753)
    n = 40
    M, M_B = rng.normal(size=(n, 6, 6)), rng.normal(size=(n, 6, 6))
    G, g, A, A_B = (rng.normal(size=(n, 6)) for _ in range(4))
    J_p = rng.normal(size=(n, 6, 6))
    J_p[:, :, 2] *= 1e-4  # badly scaled, well inside the refusal threshold
    J_p[7, 2] = 0.0  # a leg row of zeros: singular
    F, cond = np.empty((n, 6)), np.empty(n)
    platform_forces_batch(M, M_B, G, g, A, A_B, J_p, F, cond)
    rhs = np.einsum("nij,nj->ni", M, A) + np.einsum("nij,nj->ni", M_B, A_B) + G + g
    ok = np.arange(n) != 7
    expected = np.linalg.solve(np.swapaxes(J_p[ok], 1, 2), rhs[ok][..., None])[..., 0]
    assert np.max(np.abs(F[ok] - expected) / np.max(np.abs(expected), axis=1, keepdims=True)) <= 1e-9
    assert np.allclose(cond[ok], np.linalg.cond(np.swapaxes(J_p[ok], 1, 2), 1), rtol=1e-9)
    assert cond[7] == np.inf and np.all(np.isnan(F[7]))
