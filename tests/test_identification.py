"""Payload identification: the regressor against inverse_dynamics, the log-Cholesky chart, the excitation, the
estimation (noiseless: the truth; with the constraint active: physical) and bad input."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pinocchio as pin
import pytest

from hexapod_pin.design.hexapod import RigidBody, box_inertia
from hexapod_pin.dynamics.platform import inverse_dynamics
from hexapod_pin.errors import InputError, InputTypeError, ResultFileError, WorkspaceError
from hexapod_pin.identification import (
    FourierExcitation,
    IdentificationRecord,
    body_from_parameters,
    excitation_limits,
    identify,
    identify_payload,
    is_physical,
    log_cholesky_from_parameters,
    log_cholesky_jacobian,
    optimise_excitation,
    parameters_from_body,
    parameters_from_log_cholesky,
    payload_errors,
    payload_free,
    payload_moments,
    payload_regressor,
    pseudo_inertia,
    simulate_identification_run,
)
from hexapod_pin.identification.__main__ import main
from hexapod_pin.identification.estimation import chart_bounds
from hexapod_pin.identification.procedure import run_identification
from hexapod_pin.model.hexapod_model import HexapodModel

#: The regressor reproduces inverse_dynamics to this [N m] (the moments are about 1 N m).
REGRESSOR_TOL = 1e-10


def _states(design, n, seed, moving=True):
    rng = np.random.default_rng(seed)
    pose = design.home_pose + rng.uniform(-1, 1, (n, 6)) * np.array([0.05, 0.05, 0.04, 0.1, 0.1, 0.15])
    twist = rng.normal(size=(n, 6)) * np.array([0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
    acc = rng.normal(size=(n, 6)) * np.array([3.0, 3.0, 3.0, 10.0, 10.0, 10.0])
    if not moving:
        return pose, twist, acc
    base = (rng.normal(size=(n, 6)) * 0.005, rng.normal(size=(n, 6)) * 0.05, rng.normal(size=(n, 6)) * 2.0)
    return pose, twist, acc, *base


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
def test_regressor_plus_payload_free_moments_is_inverse_dynamics(design, spindle):
    states = _states(design, 40, seed=3)
    hm = HexapodModel(design, spindle=spindle)
    W, M0 = payload_moments(hm, *states)
    M = inverse_dynamics(hm, *states).servo_moments
    theta = parameters_from_body(design.payload)
    assert W.shape == (40, 6, 10) and M0.shape == (40, 6)
    assert np.max(np.abs(M0 + W @ theta - M)) < REGRESSOR_TOL
    assert np.max(np.abs(M - M0)) > 0.1  # the payload matters: the check is not trivial


def test_regressor_on_a_fixed_base_and_with_the_base_at_rest(design):
    states = _states(design, 20, seed=4, moving=False)
    hm = HexapodModel(design, moving_base=False)
    W, M0 = payload_moments(hm, *states)
    M = inverse_dynamics(hm, *states).servo_moments
    assert np.max(np.abs(M0 + W @ parameters_from_body(design.payload) - M)) < REGRESSOR_TOL
    W_moving = payload_regressor(design, *states)  # the design's (moving-base) model with the base at rest
    assert np.max(np.abs(W_moving - W)) < REGRESSOR_TOL


def test_body_regressor_is_the_platform_block_of_pinocchios_torque_regressor(design):
    """On the helical model (computeJointTorqueRegressor rejects mimic joints) the platform joint's column block
    of the tree regressor is zero except on the platform's rows, where it is bodyRegressor's matrix."""
    hm = HexapodModel(design, spindle="helical")
    st = hm.tree_state(*_states(design, 3, seed=5))
    m, d = hm.model, hm.data
    jp, pv = m.getJointId("platform_joint"), hm.platform_v
    for k in range(3):
        Y = pin.computeJointTorqueRegressor(m, d, st.q[k], st.v[k], st.a[k])[:, 10 * (jp - 1) : 10 * jp]
        pin.rnea(m, d, st.q[k], st.v[k], st.a[k])
        Yb = pin.bodyRegressor(d.v[jp], d.a_gf[jp])
        assert np.max(np.abs(Y[pv : pv + 6] - Yb)) < 1e-12
        assert np.max(np.abs(np.delete(Y, np.s_[pv : pv + 6], axis=0))) == 0.0


def test_log_cholesky_gives_positive_definite_pseudo_inertia_and_round_trips():
    rng = np.random.default_rng(7)
    for _ in range(200):
        phi = rng.normal(size=10) * np.array([1, 1, 1, 1, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5])
        theta = parameters_from_log_cholesky(phi)
        assert np.min(np.linalg.eigvalsh(pseudo_inertia(theta))) > 0.0
        assert is_physical(theta)
        assert np.allclose(log_cholesky_from_parameters(theta), phi, rtol=1e-9, atol=1e-9)
        body = body_from_parameters(theta)  # physical: a valid RigidBody (positive definite, triangle inequality)
        assert np.allclose(parameters_from_body(body), theta, rtol=1e-9, atol=1e-12)


def test_log_cholesky_jacobian_matches_finite_differences():
    rng = np.random.default_rng(8)
    for _ in range(5):
        phi = rng.normal(size=10)
        h = 1e-6
        fd = np.array(
            [
                (parameters_from_log_cholesky(phi + h * e) - parameters_from_log_cholesky(phi - h * e)) / (2 * h)
                for e in np.eye(10)
            ]
        ).T
        J = log_cholesky_jacobian(phi)
        assert np.max(np.abs(J - fd)) < 1e-6 * max(1.0, np.max(np.abs(J)))


def test_parameters_of_the_reference_payload_follow_pinocchios_convention(design):
    p = design.payload
    theta = parameters_from_body(p)
    I_O = p.inertia_about_origin()
    assert theta[0] == p.mass
    assert np.allclose(theta[1:4], p.mass * p.com)
    assert np.allclose(theta[4:], I_O[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]])
    assert np.allclose(parameters_from_log_cholesky(log_cholesky_from_parameters(theta)), theta, rtol=1e-12)


def test_unphysical_parameters_are_refused_with_a_package_error(design):
    theta = parameters_from_body(design.payload)
    bad = theta.copy()
    bad[0] = -1.0  # negative mass
    assert not is_physical(bad)
    with pytest.raises(InputError, match="not physical"):
        body_from_parameters(bad)
    with pytest.raises(InputError, match="not physical"):
        log_cholesky_from_parameters(bad)
    rod = theta.copy()
    rod[4] = rod[6] = rod[9] = 1e-6  # inertia about the TCP far below m c^2: no mass distribution has it
    assert not is_physical(rod)
    with pytest.raises(InputError, match="shape"):
        parameters_from_log_cholesky(np.zeros(9))
    with pytest.raises(InputError):
        parameters_from_log_cholesky([np.nan] * 10)
    with pytest.raises(InputError, match="exponents"):
        parameters_from_log_cholesky([1e3] + [0.0] * 9)


@pytest.fixture(scope="module")
def excitation(design):
    return optimise_excitation(design, harmonics=3, maxiter=6, samples=40, check_samples=400, seed=0)


def test_excitation_is_within_the_limits_better_conditioned_and_reproducible(design, excitation):
    ex = excitation
    assert ex.condition_number <= ex.initial_condition_number
    t = np.linspace(0.0, ex.motion.period, 1001)
    lim = excitation_limits(design, ex.motion, t)
    assert lim["workspace_margin"] >= 0.1 and lim["speed_ratio"] <= 0.8 and lim["torque_ratio"] <= 0.8
    assert lim["rms_torque_ratio"] <= 1.0
    again = optimise_excitation(design, harmonics=3, maxiter=6, samples=40, check_samples=400, seed=0)
    assert np.array_equal(again.motion.sin, ex.motion.sin) and np.array_equal(again.motion.cos, ex.motion.cos)
    s = ex.motion.sample(np.array([0.0, ex.motion.period]))  # periodic
    assert np.allclose(s.pose[0], s.pose[1]) and np.allclose(s.twist[0], s.twist[1])


def test_noiseless_identification_recovers_the_truth(design, excitation):
    record = simulate_identification_run(
        design, excitation.motion, duration=2.0, rate=100.0, torque_noise=0.0, encoder_counts=0
    )
    result = identify(design, record)
    assert not result.constraint_active
    assert np.allclose(result.theta, parameters_from_body(design.payload), rtol=1e-9, atol=1e-10)
    e = payload_errors(design.payload, result.body)
    assert e["mass_rel"] < 1e-9 and e["com_mm"] < 1e-6 and e["principal_inertia_rel_max"] < 1e-8
    assert result.residual_rms < 1e-10
    # The design's own payload plays no part: a design with another payload gives the same answer.
    other = dataclasses.replace(design, payload=RigidBody(1.0, np.zeros(3), np.eye(3) * 0.01))
    assert np.allclose(identify_payload(other, record).com, design.payload.com, atol=1e-12)


def test_noisy_short_run_meets_the_targets(design, excitation):
    """4 s with 0.5 % torque noise and a 17-bit encoder (the 20 s run of the command is far better)."""
    record = simulate_identification_run(design, excitation.motion, duration=4.0, rate=500.0, seed=1)
    e = payload_errors(design.payload, identify_payload(design, record))
    assert e["mass_rel"] <= 0.01 and e["com_mm"] <= 2.0 and e["principal_inertia_rel_max"] <= 0.10, e


def test_the_fit_stays_physical_when_the_least_squares_solution_is_not(design, excitation):
    record = simulate_identification_run(
        design, excitation.motion, duration=1.0, rate=100.0, torque_noise=0.0, encoder_counts=0
    )
    W, M0 = payload_moments(design, record.pose, record.twist, record.acceleration)
    plate = RigidBody(25.0, np.array([0.03, -0.02, 0.2]), box_inertia(25.0, (0.4, 0.4, 0.002)))
    theta_bad = parameters_from_body(plate)
    theta_bad[9] += 0.2 * plate.inertia[2, 2]  # I_zz > I_xx + I_yy about the centre of gravity: unphysical
    assert not is_physical(theta_bad)
    bad = dataclasses.replace(record, servo_moments=M0 + W @ theta_bad)
    result = identify(design, bad)
    assert result.constraint_active and result.converged and is_physical(result.theta)
    assert np.allclose(result.theta_unconstrained, theta_bad, rtol=1e-8)
    A, y = W.reshape(-1, 10), (bad.servo_moments - M0).ravel()
    cost = np.sum((A @ result.theta - y) ** 2)
    rng = np.random.default_rng(0)
    phi = log_cholesky_from_parameters(result.theta)
    lower, upper = chart_bounds()
    assert np.all(phi >= lower - 1e-12) and np.all(phi <= upper + 1e-12)
    for _ in range(20):  # a local minimum in the admitted physical set: nearby admitted parameters fit worse
        near = parameters_from_log_cholesky(np.clip(phi + 1e-3 * rng.normal(size=10), lower, upper))
        assert np.sum((A @ near - y) ** 2) >= cost


def test_bad_records_are_refused_naming_the_field(design, excitation):
    n = 10
    ok = {
        "t": np.arange(n) * 0.01,
        **{k: np.zeros((n, 6)) for k in ("pose", "twist", "acceleration")},
        "servo_moments": np.zeros((n, 6)),
    }
    with pytest.raises(InputError, match=r"record\.pose"):
        IdentificationRecord(**{**ok, "pose": np.zeros((n - 1, 6))})
    with pytest.raises(InputError, match=r"record\.servo_moments"):
        IdentificationRecord(**{**ok, "servo_moments": np.full((n, 6), np.nan)})
    with pytest.raises(InputError, match=r"record\.t"):
        IdentificationRecord(**{**ok, "t": ok["t"][::-1]})
    with pytest.raises(InputError, match="together"):
        IdentificationRecord(**ok, base_pose=np.zeros((n, 6)))
    with pytest.raises(InputTypeError, match="record"):
        identify(design, {"t": ok["t"]})
    at_rest = IdentificationRecord(**{**ok, "pose": np.tile(design.home_pose, (n, 1))})
    with pytest.raises(InputError, match="does not excite"):
        identify(design, at_rest)
    outside = IdentificationRecord(**{**ok, "pose": np.tile(design.home_pose + [0, 0, 1.0, 0, 0, 0], (n, 1))})
    with pytest.raises(WorkspaceError):
        identify(design, outside)
    with pytest.raises(InputError, match="base motion"):
        payload_regressor(HexapodModel(design, moving_base=False), *_states(design, 2, seed=1))
    with pytest.raises(InputError, match="payload"):
        run_identification(payload_free(design))  # a simulated run needs the truth
    with pytest.raises(InputError, match="duration"):
        run_identification(design, duration=-1.0)  # refused before the excitation is optimised
    with pytest.raises(InputError, match="sin, cos"):
        FourierExcitation(design.home_pose, 0.5, np.zeros((6, 2)), np.zeros((5, 2)))
    with pytest.raises(InputError, match="base_frequency"):
        FourierExcitation(design.home_pose, 0.0, np.zeros((6, 2)), np.zeros((6, 2)))
    with pytest.raises(InputError, match="harmonics"):
        optimise_excitation(design, harmonics=0)


def test_the_command_writes_its_folder_and_takes_a_measured_record(design, tmp_path, capsys):
    out = tmp_path / "ident"
    code = main(
        ["--out", str(out), "--duration", "1", "--rate", "200", "--harmonics", "2", "--maxiter", "0", "--quiet"]
    )
    assert code == 0
    summary = json.loads((out / "identification.json").read_text())
    assert summary["errors"]["mass_rel"] < 0.05 and summary["samples"] == 201
    assert {p.name for p in out.iterdir()} == {"identification.json", "design.toml", "record.npz", "manifest.json"}
    record = IdentificationRecord.load(out / "record.npz")
    assert len(record) == 201 and not record.moving_base
    again = tmp_path / "again"
    assert main(["--out", str(again), "--record", str(out / "record.npz"), "--quiet"]) == 0
    measured = json.loads((again / "identification.json").read_text())
    assert measured["errors"] is None
    assert np.allclose(measured["identified_payload"]["theta"], summary["identified_payload"]["theta"], rtol=1e-9)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    capsys.readouterr()
    assert main(["--out", str(tmp_path / "x"), "--record", str(tmp_path / "junk.npz")]) == 2
    assert "junk.npz" in capsys.readouterr().err
    with pytest.raises(ResultFileError, match="lacks"):
        np.savez(tmp_path / "partial.npz", t=np.arange(3.0))
        IdentificationRecord.load(tmp_path / "partial.npz")
