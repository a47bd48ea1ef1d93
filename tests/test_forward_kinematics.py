"""Direct kinematics: round trips, iteration counts, warm starts, the assembly-mode guard and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import (
    AssemblyModeError,
    ConvergenceError,
    HexapodError,
    InputError,
    SingularityError,
    WorkspaceError,
    forward_kinematics,
    inverse_kinematics,
    rotation_matrix,
)

#: Pose error after FK(IK(pose)) [m and rad]: the issue's bound; Newton reaches ~1e-12 (cond(J_p) ~ 3).
ROUND_TRIP_TOL = 1e-10
#: Iteration bound from the home pose (issue) and from the previous trajectory sample (warm start).
MAX_ITER_FROM_HOME = 8
MAX_ITER_WARM = 6
N_ROUND_TRIP = 2000


def test_round_trip_from_home_over_the_workspace(design):
    poses = sample_workspace_poses(design, N_ROUND_TRIP, seed=20)
    b = inverse_kinematics(design, poses).b
    fk = forward_kinematics(design, b, design.home_pose)
    err = np.max(np.abs(fk.pose - poses), axis=-1)
    print(
        f"\nFK from home over {N_ROUND_TRIP} workspace poses: iterations median {np.median(fk.iterations):.0f}, "
        f"max {fk.iterations.max()}; pose error max {err.max():.2e}; residual max {fk.residual.max():.2e} m"
    )
    assert err.max() < ROUND_TRIP_TOL
    assert fk.iterations.max() <= MAX_ITER_FROM_HOME
    assert np.all(fk.residual <= 1e-12)


def test_round_trip_with_a_moving_base(design):
    rng = np.random.default_rng(21)
    poses = sample_workspace_poses(design, 300, seed=22, box=np.array([0.1, 0.1, 0.08, 0.15, 0.15, 0.2]))
    bases = rng.uniform(-1, 1, (300, 6)) * np.array([0.02, 0.02, 0.02, 0.04, 0.04, 0.04])
    b = inverse_kinematics(design, poses, bases).b
    fk = forward_kinematics(design, b, poses + 0.01, bases, check_workspace=False)
    assert np.max(np.abs(fk.pose - poses)) < ROUND_TRIP_TOL


def test_warm_start_along_a_fast_trajectory(design):
    """The paper's study 2 at 1 kHz: circle of 120 mm in 2 s under 5 Hz base tilts of 4.4 deg."""
    t = np.arange(0.0, 2.0, 1e-3)
    w = 2 * np.pi / 2.0
    poses = np.zeros((len(t), 6))
    poses[:, 0], poses[:, 1], poses[:, 2] = 0.12 * np.sin(w * t), 0.12 * np.cos(w * t), design.home_pose[2]
    bases = np.zeros((len(t), 6))
    bases[:, 3], bases[:, 4] = 0.077 * np.sin(2 * np.pi * 5 * t), 0.077 * np.cos(2 * np.pi * 4.3 * t)
    b = inverse_kinematics(design, poses, bases).b
    iters = []
    guess = poses[0]
    for k in range(len(t)):
        fk = forward_kinematics(design, b[k], guess, bases[k])
        assert np.max(np.abs(fk.pose - poses[k])) < ROUND_TRIP_TOL
        iters.append(int(fk.iterations))
        guess = fk.pose
    print(f"\nwarm-started FK at 1 kHz: iterations median {np.median(iters):.0f}, max {max(iters)}")
    assert max(iters) <= MAX_ITER_WARM


def test_batched_result_equals_one_by_one(design):
    poses = sample_workspace_poses(design, 10, seed=23)
    b = inverse_kinematics(design, poses).b
    batch = forward_kinematics(design, b, design.home_pose)
    for k in range(10):
        single = forward_kinematics(design, b[k], design.home_pose)
        assert np.max(np.abs(single.pose - batch.pose[k])) < ROUND_TRIP_TOL
        assert single.iterations == batch.iterations[k]


def test_unwraps_angles_to_the_guess(design):
    pose = design.home_pose + np.array([0.01, 0.0, 0.0, 0.05, 0.0, 0.1])
    b = inverse_kinematics(design, pose).b
    guess = pose + np.array([0, 0, 0, 2 * np.pi, 0, -2 * np.pi])
    fk = forward_kinematics(design, b, guess)
    assert np.max(np.abs(fk.pose - guess)) < ROUND_TRIP_TOL


def _mirrored_pose(design, pose: np.ndarray) -> np.ndarray:
    """The other assembly mode: the platform mirrored through the (planar) base-anchor plane.

    The platform anchors are planar (z = h in {M}), so the mirror image of the platform is a rigid motion of it:
    R' = S R D, t' = S t + 2 c e_z + 2 h S R e_z with S = D = diag(1, 1, -1) and c the base-plane height.
    """
    c = float(design.base_anchors[0, 2])
    h = float(design.platform_anchors[0, 2])
    S = np.diag([1.0, 1.0, -1.0])
    R = rotation_matrix(pose[3:])
    R2 = S @ R @ S
    t2 = S @ pose[:3] + np.array([0, 0, 2 * c]) + 2 * h * (S @ R @ np.array([0, 0, 1.0]))
    a2 = np.array([np.arctan2(-R2[1, 2], R2[2, 2]), np.arcsin(R2[0, 2]), np.arctan2(-R2[0, 1], R2[0, 0])])
    return np.concatenate([t2, a2])


def test_mirrored_assembly_mode_is_refused_unless_allowed(design):
    pose = design.home_pose + np.array([0.02, -0.03, 0.01, 0.05, 0.02, -0.04])
    mirror = _mirrored_pose(design, pose)
    b = inverse_kinematics(design, pose).b
    assert np.max(np.abs(inverse_kinematics(design, mirror).b - b)) < 1e-12  # really another solution
    near_mirror = mirror + np.array([0.01, 0.01, -0.01, 0.02, -0.02, 0.02])
    with pytest.raises(AssemblyModeError):
        forward_kinematics(design, b, near_mirror)
    fk = forward_kinematics(design, b, near_mirror, allow_mode_change=True)
    assert np.max(np.abs(fk.pose - mirror)) < ROUND_TRIP_TOL
    assert np.sign(fk.det_J) != np.sign(forward_kinematics(design, b, design.home_pose).det_J)


def test_far_guesses_never_return_another_assembly_mode(design):
    """From far, random guesses FK either finds the true pose or raises: it never returns another solution."""
    rng = np.random.default_rng(24)
    poses = sample_workspace_poses(design, 5, seed=25)
    outcomes = {"true pose": 0, "refused": 0}
    for pose in poses:
        b = inverse_kinematics(design, pose).b
        for _ in range(60):
            guess = np.concatenate([rng.uniform(-0.8, 0.8, 3), rng.uniform(-np.pi, np.pi, 3)])
            guess[4] = rng.uniform(-1.4, 1.4)
            try:
                fk = forward_kinematics(design, b, guess)
            except (AssemblyModeError, ConvergenceError, SingularityError):
                outcomes["refused"] += 1
                continue
            err = np.abs(fk.pose - pose)
            err[3:] = np.abs(np.angle(np.exp(1j * err[3:])))  # compare angles modulo 2 pi
            assert err.max() < ROUND_TRIP_TOL, f"another assembly mode returned from guess {guess}"
            outcomes["true pose"] += 1
    print(f"\nfar guesses: {outcomes}")
    assert outcomes["true pose"] > 0  # the guard does not refuse everything


def test_leg_lengths_with_no_solution_raise(design):
    """1 cm legs cannot join anchor circles of 0.5 m and 0.3 m: no pose exists, and FK must say so."""
    with pytest.raises((ConvergenceError, SingularityError, AssemblyModeError)):
        forward_kinematics(design, np.full(6, 0.01), design.home_pose, check_workspace=False)


def test_leg_lengths_outside_the_stroke_raise(design):
    b = design.home_leg_lengths.copy()
    b[3] = design.leg_length_max + 0.01
    with pytest.raises(WorkspaceError) as e:
        forward_kinematics(design, b, design.home_pose)
    assert e.value.leg == 3 and e.value.limit == "stroke"


def test_convergence_error_reports_iterations_and_residual(design):
    b = inverse_kinematics(design, design.home_pose + np.array([0.1, 0, 0, 0, 0, 0.2])).b
    with pytest.raises(ConvergenceError) as e:
        forward_kinematics(design, b, design.home_pose, max_iter=1)
    assert e.value.iterations == 1 and e.value.residual > 1e-12
    assert isinstance(e.value, RuntimeError) and isinstance(e.value, HexapodError)


@pytest.mark.parametrize(
    ("b", "guess"),
    [
        (np.full(6, np.nan), None),
        (np.full(5, 0.7), None),
        (np.full(6, 0.7), [0, 0, 0.7, 0, np.inf, 0]),
        (np.full(6, 0.7), [0, 0, 0.7]),
    ],
    ids=["nan-b", "short-b", "inf-guess", "short-guess"],
)
def test_bad_input_raises_input_error(design, b, guess):
    with pytest.raises(InputError):
        forward_kinematics(design, b, design.home_pose if guess is None else guess)


def test_a_singular_guess_is_refused_and_a_batch_names_its_first_failure(design):
    """A guess at the torsion singularity (gamma = 90 deg) raises SingularityError at the guess; a batch names the
    failing sample: the singular guess (iteration 0) before another sample's later failure, and a guess in the
    mirrored assembly mode by its index."""
    b = design.home_leg_lengths
    singular = design.home_pose.copy()
    singular[5] = np.pi / 2
    with pytest.raises(SingularityError, match="the guess") as info:
        forward_kinematics(design, b, singular, check_workspace=False)
    assert info.value.kind == "parallel" and info.value.condition_number >= 1e8
    pose = design.home_pose + np.array([0.02, -0.03, 0.01, 0.05, 0.02, -0.04])
    near_mirror = _mirrored_pose(design, pose) + np.array([0.01, 0.01, -0.01, 0.02, -0.02, 0.02])
    bb = np.stack([b, b, inverse_kinematics(design, pose).b, b])
    guesses = np.stack([design.home_pose, design.home_pose, near_mirror, singular])
    with pytest.raises(SingularityError, match=r"the guess at batch index \(3,\)"):
        forward_kinematics(design, bb, guesses, check_workspace=False)  # iteration 0 comes first
    with pytest.raises(AssemblyModeError, match=r"batch index \(2,\)"):
        forward_kinematics(design, bb[:3], guesses[:3])
    ok = forward_kinematics(design, bb[:2], guesses[:2])
    assert np.all(ok.residual <= 1e-12) and np.all(ok.iterations == 0)


# ------------------------------------------------------------------ report_modes (issue 14)
def test_report_modes_gives_the_nearest_other_real_mode(design):
    from hexapod_pin.kinematics.assembly_modes import assembly_modes, se3_distance

    pose = design.home_pose + np.array([0.02, -0.03, 0.01, 0.05, 0.02, -0.04])
    b = inverse_kinematics(design, pose).b
    plain = forward_kinematics(design, b, design.home_pose)
    assert plain.other_mode_distance is None and plain.other_mode_pose is None  # off by default
    fk = forward_kinematics(design, b, design.home_pose, report_modes=True)
    np.testing.assert_array_equal(fk.pose, plain.pose)
    m = assembly_modes(design, b, guess=fk.pose)
    assert fk.other_mode_distance.shape == () and fk.other_mode_pose.shape == (6,)
    assert fk.other_mode_distance == pytest.approx(m.distance[1], rel=1e-12)
    # the other mode solves the same legs, at that SE(3) distance, and is not the pose itself
    assert np.max(np.abs(inverse_kinematics(design, fk.other_mode_pose).b - b)) < 1e-12
    L = design.characteristic_length
    assert se3_distance(fk.other_mode_pose[None], fk.pose, L)[0] == pytest.approx(float(fk.other_mode_distance))
    assert fk.other_mode_distance > 0.1
    # the planar reference design: the mirror image through the base plane is another mode, no nearer
    mirror = _mirrored_pose(design, fk.pose)
    assert np.min(m.distances_to(mirror)) < 1e-9
    assert se3_distance(mirror[None], fk.pose, L)[0] >= fk.other_mode_distance


def test_report_modes_is_per_pose_in_a_batch_and_follows_the_base_pose(design):
    poses = design.home_pose + np.array([[0.0] * 6, [0.03, 0.0, -0.02, 0.0, 0.05, 0.1]])
    base_pose = np.array([[0.0] * 6, [0.01, -0.02, 0.03, 0.02, -0.01, 0.05]])
    b = inverse_kinematics(design, poses, base_pose).b
    fk = forward_kinematics(design, b, poses, base_pose, report_modes=True)
    assert fk.other_mode_distance.shape == (2,) and fk.other_mode_pose.shape == (2, 6)
    for k in range(2):
        one = forward_kinematics(design, b[k], poses[k], base_pose[k], report_modes=True)
        assert fk.other_mode_distance[k] == pytest.approx(float(one.other_mode_distance), rel=1e-12)
        np.testing.assert_allclose(fk.other_mode_pose[k], one.other_mode_pose, atol=1e-12)
    np.testing.assert_allclose(inverse_kinematics(design, fk.other_mode_pose, base_pose).b, b, atol=1e-12)


@pytest.mark.parametrize("value", ["yes", 1, None, np.array([True, False])])
def test_report_modes_must_be_a_bool(design, value):
    with pytest.raises(InputError, match="report_modes"):
        forward_kinematics(design, design.home_leg_lengths, design.home_pose, report_modes=value)


def test_report_modes_with_a_loose_tolerance_is_a_clear_error(design):
    b = inverse_kinematics(design, design.home_pose + np.array([0.05, 0, 0, 0, 0, 0.1])).b
    fk = forward_kinematics(design, b, design.home_pose, tol=1e-4)
    assert fk.residual > 1e-7  # Newton stopped early: the pose is not a solution to 1e-6 m
    with pytest.raises(AssemblyModeError, match=r"report_modes: .*not a solution.*tighten tol"):
        forward_kinematics(design, b, design.home_pose, tol=1e-4, report_modes=True)
