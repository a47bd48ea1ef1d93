"""Workspace limits, maps and the three kinds of singularity."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import (
    AssemblyModeError,
    InputError,
    SingularityError,
    WorkspaceError,
    check_pose,
    forward_kinematics,
    inverse_kinematics,
    singularity_measures,
    workspace_margins,
)
from hexapod_pin.kinematics.singularity import check_singularity
from hexapod_pin.kinematics.workspace import (
    LIMITS,
    check_leg_lengths,
    orientation_workspace,
    position_workspace,
    require_in_workspace,
    smallest_margins,
)

#: Bisection on a smooth scalar to this width [m or rad].
BISECT_TOL = 1e-12


def _bisect(f, lo: float, hi: float) -> float:
    """Root of f on [lo, hi] where f changes sign."""
    flo = f(lo)
    while hi - lo > BISECT_TOL:
        mid = 0.5 * (lo + hi)
        if (f(mid) > 0) == (flo > 0):
            lo, flo = mid, f(mid)
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_home_is_inside_with_margins(design):
    rep = check_pose(design, design.home_pose)
    assert bool(rep.inside) and 0.0 < float(rep.margin) <= 1.0
    assert np.all(rep.stroke_margin > 0.1)


@pytest.mark.parametrize(
    ("change", "pose_offset", "limit", "leg"),
    [
        ({}, [0.05, 0, 0.2, 0, 0, 0], "stroke", None),
        ({"u_joint_limit": math.radians(3.0)}, [0.1, 0, 0, 0, 0, 0], "u_joint", None),
        ({"spherical_joint_limit": math.radians(2.0)}, [0, 0, 0, 0, 0, 0.2], "spherical_joint", None),
        ({"max_condition_number": 3.0}, [0, 0, 0, 0, 0, 0.4], "condition", None),
    ],
    ids=["stroke", "u_joint", "spherical", "condition"],
)
def test_check_pose_names_leg_and_limit(design, change, pose_offset, limit, leg):
    d = design.replace(**change)
    pose = d.home_pose + np.array(pose_offset)
    with pytest.raises(WorkspaceError) as e:
        check_pose(d, pose)
    err = e.value
    assert err.limit == limit
    if limit == "condition":
        assert err.leg is None and err.value > 3.0
    else:
        assert err.leg in range(6)
        if leg is not None:
            assert err.leg == leg
        assert not (err.lower <= err.value <= err.upper)
        assert f"leg {err.leg}" in str(err)
        if limit == "stroke":
            b = inverse_kinematics(d, pose).b
            assert err.value == b[err.leg] == b.max()
    assert isinstance(err, ValueError)


def test_check_pose_reports_the_batch_index(design):
    poses = np.tile(design.home_pose, (4, 1))
    poses[2, 2] += 0.3
    with pytest.raises(WorkspaceError) as e:
        check_pose(design, poses)
    assert e.value.index == (2,) and e.value.limit == "stroke"


def test_margins_agree_with_the_joint_angles(design):
    poses = sample_workspace_poses(design, 100, seed=30)
    rep = workspace_margins(design, poses)
    k = inverse_kinematics(design, poses)
    assert np.allclose(rep.u_joint_margin, design.u_joint_limit - np.abs(k.u_joint_angles).max(-1), atol=0, rtol=0)
    lim = rep.limiting
    assert np.all((lim >= 0) & (lim < len(LIMITS)))
    # The reported margin is the normalised margin of the reported limiting constraint.
    leg = np.where(rep.limiting_leg < 0, 0, rep.limiting_leg)
    assert np.array_equal(rep.margin, rep.normalized[np.arange(100), lim, leg])
    assert np.all(rep.margin == rep.normalized.reshape(100, -1).min(-1))


def test_position_map_boundary_matches_the_analytic_stroke_limit(design):
    """At zero orientation all legs are equally long; the top of the workspace is where b = b_max."""
    r_xy = np.linalg.norm(design.platform_anchors[0, :2] - design.base_anchors[0, :2])
    dz = design.base_anchors[0, 2] - design.platform_anchors[0, 2]
    z_top = dz + math.sqrt(design.leg_length_max**2 - r_xy**2)
    zs = np.linspace(z_top - 0.05, z_top + 0.05, 101)
    m = position_workspace(design, 0.0, 0.0, zs)
    assert m.inside.shape == (1, 1, 101)
    inside = m.inside[0, 0]
    last_inside = zs[inside].max()
    assert last_inside <= z_top < zs[np.searchsorted(zs, last_inside) + 1]
    assert LIMITS[int(m.limiting[0, 0, -1])] == "stroke"
    assert np.array_equal(m.poses[0, 0, 7], [0.0, 0.0, zs[7], 0.0, 0.0, 0.0])


def test_orientation_map_layout(design):
    a = np.radians(np.linspace(-20, 20, 5))
    g = np.radians(np.linspace(-40, 40, 7))
    m = orientation_workspace(design, a, 0.0, g, design.home_pose[:3])
    assert m.inside.shape == (5, 1, 7)
    assert np.array_equal(m.poses[3, 0, 6, 3:], [a[3], 0.0, g[6]])
    assert bool(m.inside[2, 0, 3])  # home
    assert set(m.axes) == {"alpha", "beta", "gamma"}
    with pytest.raises(InputError):
        orientation_workspace(design, np.zeros((2, 2)), 0.0, 0.0, design.home_pose[:3])


def test_check_leg_lengths(design):
    check_leg_lengths(design, design.home_leg_lengths)
    b = np.tile(design.home_leg_lengths, (3, 1))
    b[1, 4] = design.leg_length_min - 1e-6
    with pytest.raises(WorkspaceError) as e:
        check_leg_lengths(design, b)
    assert e.value.leg == 4 and e.value.index == (1,)


def _torsion_singularity(design) -> float:
    """The platform torsion (gamma) at which det J_p changes sign, found by bisection."""

    def det(g: float) -> float:
        return float(singularity_measures(design, design.home_pose + np.array([0, 0, 0, 0, 0, g])).det_J)

    gs = np.linspace(0.0, math.pi, 181)
    signs = np.sign([det(g) for g in gs])
    k = int(np.argmax(signs != signs[0]))
    assert k > 0, "expected a torsion singularity between 0 and 180 deg"
    return _bisect(det, gs[k - 1], gs[k])


def test_parallel_singularity_is_detected(design):
    g = _torsion_singularity(design)
    pose = design.home_pose + np.array([0, 0, 0, 0, 0, g])
    rep = singularity_measures(design, pose)
    print(
        f"\ntorsion singularity at gamma = {math.degrees(g):.6f} deg, scaled cond = {float(rep.condition_number):.3e}"
    )
    assert bool(rep.parallel) and bool(rep.singular)
    with pytest.raises(SingularityError) as e:
        check_singularity(design, pose)
    assert e.value.kind == "parallel" and e.value.condition_number > 1e8
    b = inverse_kinematics(design, pose).b
    with pytest.raises(SingularityError):
        forward_kinematics(design, b, pose, check_workspace=False)
    # Either side of the singularity the determinant has opposite signs: two assembly modes.
    before = singularity_measures(design, design.home_pose + np.array([0, 0, 0, 0, 0, g - 0.05]))
    after = singularity_measures(design, design.home_pose + np.array([0, 0, 0, 0, 0, g + 0.05]))
    assert np.sign(before.det_J) != np.sign(after.det_J)
    # From a guess on the other side, FK stays in the guess's mode (the two solutions near the singularity) or
    # refuses; it never returns the solution across the singularity.
    pose_after = design.home_pose + np.array([0, 0, 0, 0, 0, g + 0.05])
    b_after = inverse_kinematics(design, pose_after).b
    try:
        fk = forward_kinematics(design, b_after, pose_after - [0, 0, 0, 0, 0, 0.1], check_workspace=False)
    except AssemblyModeError:
        return
    assert np.sign(fk.det_J) == np.sign(before.det_J)
    assert np.max(np.abs(inverse_kinematics(design, fk.pose).b - b_after)) < 1e-12
    assert np.max(np.abs(fk.pose - pose_after)) > 1e-3


def test_cardan_and_serial_singularities_are_detected(design):
    pose = design.home_pose + np.array([0, 0, 0, 0, math.pi / 2, 0])
    rep = singularity_measures(design, pose)
    assert bool(rep.cardan) and not bool(rep.parallel)
    with pytest.raises(SingularityError) as e:
        check_singularity(design, pose)
    assert e.value.kind == "cardan"
    # A leg at its stroke end: the serial kind (a DOF is lost in one direction).
    r_xy = np.linalg.norm(design.platform_anchors[0, :2] - design.base_anchors[0, :2])
    dz = design.base_anchors[0, 2] - design.platform_anchors[0, 2]
    z_top = dz + math.sqrt(design.leg_length_max**2 - r_xy**2)
    rep = singularity_measures(design, [0, 0, z_top, 0, 0, 0])
    assert bool(rep.serial) and float(rep.stroke_distance) < 1e-12
    with pytest.raises(SingularityError) as e:
        check_singularity(design, [0, 0, z_top, 0, 0, 0])
    assert e.value.kind == "serial"
    ok = check_singularity(design, sample_workspace_poses(design, 50, seed=31))
    assert not np.any(ok.singular)


def test_the_studies_envelope_is_far_from_singular(design):
    """The paper: joint limits come before singularities; here every workspace sample is well conditioned."""
    poses = sample_workspace_poses(design, 2000, seed=32)
    rep = singularity_measures(design, poses)
    assert rep.condition_number.max() < design.max_condition_number
    assert np.all(np.sign(rep.det_J) == np.sign(rep.det_J[0]))


def test_compiled_margins_equal_the_report_inside_and_beyond_the_workspace(design):
    """``smallest_margins`` (the hot paths' check) against ``workspace_margins``, with a moving base, over poses
    inside the workspace and well beyond it (every limit hit); ``require_in_workspace`` decides as ``check_pose``."""
    rng = np.random.default_rng(31)
    n = 400
    boxes = ([0.1, 0.1, 0.08, 0.3, 0.3, 0.6], [0.02, 0.02, 0.02, 0.05, 0.05, 1.5])  # the second: torsion
    poses = design.home_pose + np.concatenate([rng.uniform(-1, 1, (n // 2, 6)) * box for box in boxes])
    base = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    fast = smallest_margins(design, poses, base)
    report = workspace_margins(design, poses, base)
    assert np.max(np.abs(fast - report.margin)) <= 1e-12
    assert 0.2 < report.inside.mean() < 0.9  # both sides of the boundary are exercised
    assert {"stroke", "spherical_joint", "condition"} <= set(report.limiting_names()[~report.inside])
    for k in range(0, n, 7):
        try:
            check_pose(design, poses[k], base[k])
            expected = None
        except WorkspaceError as err:
            expected = str(err)
        try:
            require_in_workspace(design, poses[k], base[k])
            got = None
        except WorkspaceError as err:
            got = str(err)
        assert got == expected


#: Designs, pose spreads and base spreads where each limit binds somewhere (the reference's stroke and spherical
#: joints, a tight U-joint, a tight condition number, wide joint limits at large tilts for the legs' clearance to each
#: other and to the platform plate, and a wide stroke under a strongly tilted base for the base plate's).
_SMALL_BASE = [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
_WIDE = {"u_joint_limit": 1.5, "spherical_joint_limit": 1.5, "max_condition_number": 1e6, "min_leg_clearance": 0.0}
_GATE_CASES = {
    "reference": ({}, [0.1, 0.1, 0.08, 0.5, 0.5, 0.5], _SMALL_BASE),
    "tight U-joint": ({"u_joint_limit": 0.25}, [0.1, 0.1, 0.08, 0.5, 0.5, 0.5], _SMALL_BASE),
    "tight condition": ({"max_condition_number": 3.2}, [0.1, 0.1, 0.08, 0.5, 0.5, 0.5], _SMALL_BASE),
    "wide joints": (_WIDE, [0.1, 0.1, 0.08, 0.8, 0.8, 0.6], _SMALL_BASE),
    "tilted base": (
        {**_WIDE, "leg_length_min": 0.3, "leg_length_max": 1.5},
        [0.1, 0.1, 0.08, 0.8, 0.8, 0.6],
        [0.1, 0.1, 0.1, 0.9, 0.9, 0.3],
    ),
}


@pytest.mark.parametrize("moving", [False, True], ids=["base at rest", "moving base"])
def test_the_single_samples_gate_is_a_lower_bound_of_the_margin(moving):
    """The single-sample dynamics' workspace gate (``single_sample_state`` with its check, through
    ``_kernels/margins.py: tree_gate_margin``: the tree state's legs, ``J_p`` and rotations, and the condition
    number's bound) against :func:`workspace_margins` on designs where each of the five limits binds: never above the
    exact margin (to round-off, 1e-12), so that it never passes a pose the exact check refuses; and equal (to 1e-9)
    to an oracle: the other limits' exact margins and the condition number's Frobenius bound of the scaled
    ``platform_jacobian`` (the exact number where that bound is not past the guard)."""
    from hexapod_pin import HexapodDesign, platform_jacobian
    from hexapod_pin._kernels.margins import FAST_MARGIN_GUARD
    from hexapod_pin._kernels.single_sample import single_sample_state
    from hexapod_pin.kinematics.inverse import design_constants
    from hexapod_pin.model import HexapodModel

    rng = np.random.default_rng(21)
    zero, seen = np.zeros(6), set()
    for change, spread, base_spread in _GATE_CASES.values():
        design = HexapodDesign.default().replace(**change)
        hm = HexapodModel(design)
        dc, ws = design_constants(design), hm.single_call_state.ws
        poses = design.home_pose + rng.uniform(-1, 1, (200, 6)) * spread
        bases = rng.uniform(-1, 1, (200, 6)) * np.array(base_spread) * moving
        rep = workspace_margins(design, poses, bases if moving else None)
        seen |= {LIMITS[k] for k in rep.limiting}
        at_clearance = rep.limiting == LIMITS.index("leg_clearance")
        legs = np.maximum(rep.limiting_leg, 0)
        seen |= {f"partner {p}" for p in rep.clearance_partner[np.arange(200), legs][at_clearance]}
        gate = np.array([single_sample_state(p, zero, zero, z, zero, zero, True, dc, hm.cf, hm.ci, ws)
                         for p, z in zip(poses, bases, strict=True)])  # fmt: skip
        assert np.all(gate <= rep.margin + 1e-12)
        # the oracle: the exact margins of the other limits, and the condition number's Frobenius bound
        # ||J|| ||J^-1|| of the scaled J_p from platform_jacobian (the exact number where that is not past the guard)
        others = np.delete(rep.normalized, LIMITS.index("condition"), axis=-2).min(axis=(-2, -1))
        J = platform_jacobian(design, poses, bases if moving else None)
        J = J * np.array([1.0, 1.0, 1.0, *(3 * [1.0 / design.characteristic_length])])
        bound = np.linalg.norm(J, axis=(-2, -1)) * np.linalg.norm(np.linalg.inv(J), axis=(-2, -1))
        c_max = design.max_condition_number
        by_bound = (c_max - bound) / (c_max - 1.0)
        exact_cond = (c_max - rep.condition_number) / (c_max - 1.0)
        expected = np.minimum(others, np.where(by_bound > FAST_MARGIN_GUARD, by_bound, exact_cond))
        assert np.max(np.abs(gate - expected)) <= 1e-9
    plates = {"partner 7"} | ({"partner 6"} if moving else set())  # the platform plate; the base plate under a tilt
    assert set(LIMITS) <= seen and plates <= seen
