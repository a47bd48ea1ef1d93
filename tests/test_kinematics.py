"""Inverse kinematics and the Jacobians against independent computations and finite differences on SE(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import (
    InputError,
    base_jacobian,
    inverse_kinematics,
    leg_velocities,
    platform_jacobian,
)
from hexapod_pin.kinematics.inverse import scaled_jacobian, twist_from_pose_rate

#: IK is exact algebra on O(1 m) numbers: a few ulp, the issue's bound.
IK_TOL = 1e-12
#: Central differences on SE(3) with h = 1e-6: truncation ~ h^2 * |b'''| ~ 1e-12, round-off ~ eps / h ~ 2e-10.
FD_STEP = 1e-6
FD_TOL = 1e-8
N_JACOBIAN_POSES = 200


def _se3(pose: np.ndarray) -> pin.SE3:
    """Pose -> SE3 through Pinocchio's exponential only (independent of hexapod_pin.rotations)."""
    a, b, g = pose[3:]
    R = pin.exp3(np.array([a, 0.0, 0.0])) @ pin.exp3(np.array([0.0, b, 0.0])) @ pin.exp3(np.array([0.0, 0.0, g]))
    return pin.SE3(R, pose[:3].copy())


def _legs_from_transforms(design, X_IM: pin.SE3, X_IB: pin.SE3) -> np.ndarray:
    """Independent leg lengths: each anchor mapped by Pinocchio SE3 objects, one leg at a time."""
    out = np.empty(6)
    for i in range(6):
        o = X_IM.act(design.platform_anchors[i].copy())
        u = X_IB.act(design.base_anchors[i].copy())
        out[i] = np.sqrt(sum((o[k] - u[k]) ** 2 for k in range(3)))
    return out


def test_ik_matches_independent_leg_vectors(design):
    poses = sample_workspace_poses(design, 200, seed=10)
    rng = np.random.default_rng(11)
    bases = rng.uniform(-1, 1, (200, 6)) * np.array([0.03, 0.03, 0.03, 0.06, 0.06, 0.06])
    b_fixed = inverse_kinematics(design, poses).b
    b_moving = inverse_kinematics(design, poses, bases).b
    for k in range(len(poses)):
        ref = _legs_from_transforms(design, _se3(poses[k]), pin.SE3.Identity())
        assert np.max(np.abs(b_fixed[k] - ref)) < IK_TOL
        ref = _legs_from_transforms(design, _se3(poses[k]), _se3(bases[k]))
        assert np.max(np.abs(b_moving[k] - ref)) < IK_TOL


def test_ik_outputs_are_consistent(design):
    poses = sample_workspace_poses(design, 50, seed=12)
    k = inverse_kinematics(design, poses)
    assert k.b.shape == (50, 6) and k.unit_vectors.shape == (50, 6, 3) and k.u_joint_angles.shape == (50, 6, 2)
    assert np.max(np.abs(np.linalg.norm(k.unit_vectors, axis=-1) - 1.0)) < IK_TOL
    # The U-joint angles rebuild the leg direction: R_BU Rx(theta1) Ry(theta2) e_z = e (base at rest).
    t1, t2 = k.u_joint_angles[..., 0], k.u_joint_angles[..., 1]
    e_U = np.stack([np.sin(t2), -np.sin(t1) * np.cos(t2), np.cos(t1) * np.cos(t2)], axis=-1)
    e = np.einsum("ijk,nik->nij", design.u_joint_rotations, e_U)
    assert np.max(np.abs(e - k.unit_vectors)) < IK_TOL
    assert np.max(np.abs(k.spindle_angles * design.pitch + design.leg_length_min - k.b)) < IK_TOL
    assert np.max(np.abs(k.platform_points - k.base_points - k.leg_vectors)) < IK_TOL


def test_home_pose_has_zero_joint_angles(design):
    k = inverse_kinematics(design, design.home_pose)
    assert np.max(np.abs(k.u_joint_angles)) < IK_TOL
    assert np.max(np.abs(k.spherical_joint_angles)) < 1e-7  # arctan2 of a ~1e-16 cross product: exact to ~1e-8
    assert np.max(np.abs(k.b - design.home_leg_lengths)) < IK_TOL


def test_moving_the_base_and_the_platform_together_changes_nothing(design):
    """A rigid motion applied to both platform and base leaves every leg length and joint angle unchanged."""
    poses = sample_workspace_poses(design, 30, seed=13)
    motion = np.array([0.02, -0.01, 0.03, 0.05, -0.04, 0.2])
    X = _se3(motion)
    moved = np.empty_like(poses)
    for n, p in enumerate(poses):
        Y = X * _se3(p)
        moved[n, :3] = Y.translation
        moved[n, 3:] = _cardan_from_matrix(Y.rotation)
    a = inverse_kinematics(design, poses)
    b = inverse_kinematics(design, moved, motion)
    assert np.max(np.abs(a.b - b.b)) < IK_TOL
    assert np.max(np.abs(a.u_joint_angles - b.u_joint_angles)) < 1e-11
    assert np.max(np.abs(a.spherical_joint_angles - b.spherical_joint_angles)) < 1e-7


def _cardan_from_matrix(R: np.ndarray) -> np.ndarray:
    return np.array([np.arctan2(-R[1, 2], R[2, 2]), np.arcsin(R[0, 2]), np.arctan2(-R[0, 1], R[0, 0])])


def _lengths_at(design, t: np.ndarray, R: np.ndarray, base: pin.SE3) -> np.ndarray:
    return _legs_from_transforms(design, pin.SE3(R, t), base)


def test_platform_jacobian_against_central_differences_on_se3(design):
    poses = sample_workspace_poses(design, N_JACOBIAN_POSES, seed=14)
    J = platform_jacobian(design, poses)
    worst = 0.0
    for n, p in enumerate(poses):
        X = _se3(p)
        J_fd = np.empty((6, 6))
        for j in range(6):
            d = np.zeros(6)
            d[j] = FD_STEP
            plus = _lengths_at(design, X.translation + d[:3], pin.exp3(d[3:]) @ X.rotation, pin.SE3.Identity())
            minus = _lengths_at(design, X.translation - d[:3], pin.exp3(-d[3:]) @ X.rotation, pin.SE3.Identity())
            J_fd[:, j] = (plus - minus) / (2 * FD_STEP)
        worst = max(worst, float(np.max(np.abs(J[n] - J_fd))))
    print(f"J_p vs central differences over {len(poses)} poses: max error {worst:.2e}")
    assert worst < FD_TOL


def test_base_jacobian_against_central_differences(design):
    poses = sample_workspace_poses(design, 50, seed=15)
    base = np.array([0.01, -0.02, 0.005, 0.03, -0.02, 0.01])
    J_B = base_jacobian(design, poses, base)
    Z = _se3(base)
    for n, p in enumerate(poses):
        X = _se3(p)
        J_fd = np.empty((6, 6))
        for j in range(6):
            d = np.zeros(6)
            d[j] = FD_STEP
            plus = _lengths_at(
                design, X.translation, X.rotation, pin.SE3(pin.exp3(d[3:]) @ Z.rotation, Z.translation + d[:3])
            )
            minus = _lengths_at(
                design, X.translation, X.rotation, pin.SE3(pin.exp3(-d[3:]) @ Z.rotation, Z.translation - d[:3])
            )
            J_fd[:, j] = -(plus - minus) / (2 * FD_STEP)
        assert np.max(np.abs(J_B[n] - J_fd)) < FD_TOL


def test_jacobian_equals_eq_20_as_printed(design):
    """Eq. (20): row i = (1/b_i) [(t - u_i + T o_i)^T, (o~_i (t - u_i))^T] with o_i = T_IM o_i in {I}."""
    poses = sample_workspace_poses(design, 20, seed=16)
    k = inverse_kinematics(design, poses)
    J = platform_jacobian(design, poses)
    t = poses[:, None, :3]
    o = k.platform_arms
    eq20 = np.concatenate([t - k.base_points + o, np.cross(o, t - k.base_points)], axis=-1) / k.b[..., None]
    assert np.max(np.abs(J - eq20)) < IK_TOL


def test_leg_velocities_with_a_moving_base_against_differences_in_time(design):
    """b_dot = J_p V - J_B V_B, checked along a smooth motion of both platform and base."""

    def pose_at(s):
        return design.home_pose + np.array(
            [0.05 * np.sin(s), 0.04 * np.cos(2 * s), 0.02 * s, 0.1 * s, -0.05 * s, 0.2 * np.sin(s)]
        )

    def base_at(s):
        return np.array([0.01 * s, -0.02 * np.sin(s), 0.01 * s, 0.04 * np.sin(3 * s), 0.03 * s, -0.02 * s])

    h = 1e-6
    for s in np.linspace(-0.5, 0.5, 11):
        p, z = pose_at(s), base_at(s)
        V = twist_from_pose_rate(p, (pose_at(s + h) - pose_at(s - h)) / (2 * h))
        V_B = twist_from_pose_rate(z, (base_at(s + h) - base_at(s - h)) / (2 * h))
        bd_fd = (
            inverse_kinematics(design, pose_at(s + h), base_at(s + h)).b
            - inverse_kinematics(design, pose_at(s - h), base_at(s - h)).b
        ) / (2 * h)
        assert np.max(np.abs(leg_velocities(design, p, V, z, V_B) - bd_fd)) < FD_TOL


def test_batch_shapes_broadcast(design):
    poses = sample_workspace_poses(design, 12, seed=17).reshape(3, 4, 6)
    J = platform_jacobian(design, poses, design.home_pose * 0)
    assert J.shape == (3, 4, 6, 6)
    assert np.max(np.abs(J[1, 2] - platform_jacobian(design, poses[1, 2]))) < IK_TOL
    assert scaled_jacobian(design, J).shape == J.shape


@pytest.mark.parametrize(
    "pose",
    [
        [0, 0, np.nan, 0, 0, 0],
        [0, 0, 0.75, 0, np.inf, 0],
        [0, 0, 0.75, 0, 0],
        np.zeros((2, 7)),
        "home",
        None,
    ],
    ids=["nan", "inf", "short", "wide", "string", "none"],
)
def test_bad_poses_raise_input_error(design, pose):
    with pytest.raises(InputError, match="pose"):
        inverse_kinematics(design, pose)
    with pytest.raises(InputError):
        platform_jacobian(design, pose)


def test_bad_base_pose_and_twists_raise(design):
    with pytest.raises(InputError, match="base_pose"):
        inverse_kinematics(design, design.home_pose, [0, 0, 0, 0, np.nan, 0])
    with pytest.raises(InputError, match="twist"):
        leg_velocities(design, design.home_pose, np.zeros(5))
    with pytest.raises(ValueError):  # InputError is a ValueError too
        inverse_kinematics(design, design.home_pose, np.zeros(3))


def test_lean_leg_lengths_and_jacobian_equal_the_full_inverse_kinematics(design):
    from hexapod_pin import leg_lengths_and_jacobian

    poses = sample_workspace_poses(design, 300, seed=18).reshape(3, 100, 6)
    bases = np.random.default_rng(19).uniform(-1, 1, (3, 100, 6)) * 0.02
    for base in (None, bases):
        b, J = leg_lengths_and_jacobian(design, poses, base)
        k = inverse_kinematics(design, poses, base)
        assert b.shape == (3, 100, 6) and J.shape == (3, 100, 6, 6)
        assert np.max(np.abs(b - k.b)) < IK_TOL and np.max(np.abs(J - k.J_p)) < IK_TOL
    # one pose, and one pose against many base poses (broadcast)
    b1, J1 = leg_lengths_and_jacobian(design, poses[0, 0])
    assert b1.shape == (6,) and J1.shape == (6, 6)
    assert np.max(np.abs(b1 - inverse_kinematics(design, poses[0, 0]).b)) < IK_TOL
    bb, Jb = leg_lengths_and_jacobian(design, poses[0, 0], bases[0])
    kb = inverse_kinematics(design, poses[0, 0], bases[0])
    assert bb.shape == (100, 6) and np.max(np.abs(bb - kb.b)) < IK_TOL and np.max(np.abs(Jb - kb.J_p)) < IK_TOL
    with pytest.raises(InputError):
        leg_lengths_and_jacobian(design, [0, 0, np.nan, 0, 0, 0])
