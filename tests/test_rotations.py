"""Cardan angles, their rate map and the SO(3) exponential against Pinocchio and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hexapod_pin import InputError, SingularityError, cardan_angles, rotation_matrix
from hexapod_pin.rotations import (
    angle_rates_to_omega,
    angular_velocity_matrix,
    angular_velocity_matrix_dot,
    exp_so3,
    omega_to_angle_rates,
    skew,
)

#: Exact maths in double precision: a few ulp of O(1) quantities.
EXACT = 1e-13
#: Central differences with h = 1e-6: truncation h^2 ~ 1e-12, round-off eps/h ~ 1e-10.
FD_STEP = 1e-6
FD_TOL = 1e-8


def _rng(seed: int = 1) -> np.random.Generator:
    return np.random.default_rng(seed)


def test_rotation_matrix_is_rx_ry_rz_composed_by_pinocchio():
    for a, b, g in _rng().uniform(-np.pi, np.pi, (100, 3)):
        expected = pin.exp3(np.array([a, 0, 0])) @ pin.exp3(np.array([0, b, 0])) @ pin.exp3(np.array([0, 0, g]))
        assert np.max(np.abs(rotation_matrix([a, b, g]) - expected)) < EXACT


def test_rotation_matrix_batches_and_is_orthonormal():
    angles = _rng(2).uniform(-np.pi, np.pi, (4, 5, 3))
    R = rotation_matrix(angles)
    assert R.shape == (4, 5, 3, 3)
    assert np.max(np.abs(R @ np.swapaxes(R, -1, -2) - np.eye(3))) < EXACT
    assert np.max(np.abs(np.linalg.det(R) - 1.0)) < EXACT
    assert np.array_equal(R[2, 3], rotation_matrix(angles[2, 3]))


def test_cardan_angles_invert_rotation_matrix():
    angles = _rng(3).uniform(-1.0, 1.0, (500, 3)) * np.array([np.pi, np.pi / 2 * 0.999, np.pi])
    assert np.max(np.abs(cardan_angles(rotation_matrix(angles)) - angles)) < 1e-12


def test_cardan_angles_refuses_gimbal_lock():
    with pytest.raises(SingularityError, match="cardan"):
        cardan_angles(rotation_matrix([0.3, np.pi / 2, 0.1]))


def test_angular_velocity_matrix_against_finite_differences():
    rng = _rng(4)
    for _ in range(50):
        phi, phid = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        Rd = (rotation_matrix(phi + FD_STEP * phid) - rotation_matrix(phi - FD_STEP * phid)) / (2 * FD_STEP)
        W = Rd @ rotation_matrix(phi).T  # omega^ in {I}
        omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.max(np.abs(angle_rates_to_omega(phi, phid) - omega_fd)) < FD_TOL
        assert np.max(np.abs(omega_to_angle_rates(phi, omega_fd) - phid)) < FD_TOL * 10
        Ed_fd = (angular_velocity_matrix(phi + FD_STEP * phid) - angular_velocity_matrix(phi - FD_STEP * phid)) / (
            2 * FD_STEP
        )
        assert np.max(np.abs(angular_velocity_matrix_dot(phi, phid) - Ed_fd)) < FD_TOL


def test_det_E_is_cos_beta_and_singular_rates_raise():
    phi = _rng(5).uniform(-1, 1, (20, 3))
    assert np.max(np.abs(np.linalg.det(angular_velocity_matrix(phi)) - np.cos(phi[:, 1]))) < EXACT
    with pytest.raises(SingularityError):
        omega_to_angle_rates([0.0, np.pi / 2, 0.0], [1.0, 0.0, 0.0])


def test_exp_so3_matches_pinocchio_including_tiny_angles():
    rng = _rng(6)
    for scale in (1e-12, 1e-9, 1e-6, 1e-2, 1.0, 3.0):
        for w in rng.normal(size=(20, 3)) * scale:
            assert np.max(np.abs(exp_so3(w) - pin.exp3(w))) < EXACT
    batch = rng.normal(size=(7, 3))
    assert np.max(np.abs(exp_so3(batch)[3] - pin.exp3(batch[3]))) < EXACT


def test_skew_is_the_cross_product():
    a, b = _rng(7).normal(size=(2, 3))
    assert np.max(np.abs(skew(a) @ b - np.cross(a, b))) < EXACT
    assert np.max(np.abs(skew(a) - pin.skew(a))) == 0.0


@pytest.mark.parametrize(
    "bad", [[0.0, np.nan, 0.0], [np.inf, 0.0, 0.0], [0.0, 0.0], [[0.0, 0.0, 0.0, 0.0]], "abc"], ids=str
)
def test_rotation_matrix_rejects_bad_input(bad):
    with pytest.raises(InputError):
        rotation_matrix(bad)
