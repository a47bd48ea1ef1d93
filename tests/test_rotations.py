"""Cardan angles, their rate map, quaternions and the SO(3) exponential against Pinocchio, finite differences and
the numpy oracles (``tests/rotations_oracle.py``) of the compiled kernels they wrap."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import rotations_oracle as oracle

from hexapod_pin import InputError, SingularityError, cardan_angles, rotation_matrix
from hexapod_pin._kernels.rotations import (
    cardan_from_rotation,
    exp3,
    quaternion_from_rotation,
    quaternion_to_rotation,
    rotation_from_cardan,
)
from hexapod_pin.rotations import (
    angle_rates_to_omega,
    angular_velocity_matrix,
    angular_velocity_matrix_dot,
    exp_so3,
    matrix_from_quaternion,
    omega_to_angle_rates,
    quaternion_from_matrix,
    skew,
)

#: Exact maths in double precision: a few ulp of O(1) quantities.
EXACT = 1e-13
#: The compiled kernels against their numpy twins, the same formulas: an ulp or two (libm against numpy's loops).
TWIN = 1e-15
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


def _rotations(seed: int) -> np.ndarray:
    """Rotations near each of Shepperd's four branches (angle close to pi about x, y, z), small and random ones."""
    rng = _rng(seed)
    mats = [oracle.rotation_matrix(rng.uniform(-0.3, 0.3, 3))]
    for axis in np.eye(3):
        mats.append(pin.exp3((np.pi - 0.05) * axis + rng.uniform(-0.02, 0.02, 3)))
    mats += [pin.exp3(rng.uniform(-3, 3, 3)) for _ in range(50)]
    return np.array(mats)


def test_the_public_conversions_equal_their_numpy_oracles():
    """One implementation, compiled: the public batched functions against the former numpy formulas."""
    rng = _rng(8)
    angles = rng.uniform(-1.0, 1.0, (200, 3)) * np.array([np.pi, np.pi / 2, np.pi])
    angles[:4, 1] = [np.pi / 2 - 1e-5, -(np.pi / 2 - 1e-5), np.pi / 2 - 1e-3, 0.0]  # near gimbal lock
    R = rotation_matrix(angles)
    assert np.max(np.abs(R - oracle.rotation_matrix(angles))) <= TWIN
    assert np.max(np.abs(cardan_angles(R) - oracle.cardan_angles(R))) <= TWIN
    mats = _rotations(9)
    q = quaternion_from_matrix(mats)
    assert np.max(np.abs(q - oracle.quaternion_from_matrix(mats))) <= TWIN
    assert np.all(q[:, 3] >= 0.0)
    assert np.max(np.abs(matrix_from_quaternion(q) - oracle.matrix_from_quaternion(q))) <= TWIN
    assert np.max(np.abs(matrix_from_quaternion(q) - mats)) < EXACT
    for scale in (1e-12, 1e-9, 1e-6, 1e-2, 1.0, 3.0):
        w = rng.normal(size=(20, 3)) * scale
        assert np.max(np.abs(exp_so3(w) - oracle.exp_so3(w))) <= TWIN


def test_the_public_conversions_are_the_kernels_bit_for_bit():
    """The batched wrappers and the kernels' scalar calls (the tree state, the plant) give the same bits."""
    rng = _rng(10)
    angles = rng.uniform(-1.0, 1.0, (50, 3))
    mats = _rotations(11)
    R, out = np.empty((3, 3)), np.empty(6)
    for a, M in zip(angles, mats, strict=False):
        rotation_from_cardan(a, R)
        assert np.array_equal(R, rotation_matrix(a))
        M = np.ascontiguousarray(M)
        cb = cardan_from_rotation(M, out)
        assert cb == np.hypot(M[0, 0], M[0, 1])
        if cb > 1e-3:
            assert np.array_equal(out[3:], cardan_angles(M))
        quaternion_from_rotation(M, out, 2)
        assert np.array_equal(out[2:], quaternion_from_matrix(M))
        quaternion_to_rotation(out, 2, R)
        assert np.array_equal(R, matrix_from_quaternion(out[2:]))
        exp3(a, R)
        assert np.array_equal(R, exp_so3(a))
    assert np.array_equal(rotation_matrix(angles.reshape(5, 10, 3))[2, 3], rotation_matrix(angles[23]))


def test_cardan_refusal_names_the_smallest_cos_beta_of_a_batch():
    R = rotation_matrix(np.array([[0.1, 0.2, 0.3], [0.3, np.pi / 2, 0.1], [0.0, 0.5, 0.0]]))
    with pytest.raises(SingularityError, match=r"cos\(beta\) = [0-9.e+-]+"):
        cardan_angles(R)
    assert cardan_angles(np.empty((0, 3, 3))).shape == (0, 3)


@pytest.mark.parametrize(
    ("function", "bad"),
    [(exp_so3, np.zeros(2)), (quaternion_from_matrix, np.eye(4)), (matrix_from_quaternion, np.zeros((2, 3)))],
    ids=["exp_so3", "quaternion_from_matrix", "matrix_from_quaternion"],
)
def test_unchecked_conversions_refuse_wrong_shapes(function, bad):
    with pytest.raises(InputError, match="expected shape"):
        function(bad)
