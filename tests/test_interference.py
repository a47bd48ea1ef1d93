"""Leg interference: exact segment distances, the clearance limit in the workspace, and Pinocchio/coal's agreement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import lsq_linear, minimize_scalar

from hexapod_pin import DesignError, InputError, WorkspaceError, check_pose, workspace_margins
from hexapod_pin._kernels.interference import segment_distance, segment_plate_distance
from hexapod_pin.description.urdf import plate_cylinders
from hexapod_pin.kinematics.interference import leg_clearances
from hexapod_pin.kinematics.inverse import inverse_kinematics
from hexapod_pin.kinematics.workspace import (
    LIMITS,
    LegInterferenceError,
    orientation_workspace,
    position_workspace,
    smallest_margins,
)
from hexapod_pin.model.collision import PinocchioClearance

#: The compiled distances against a bounded scipy minimisation of the same distance [m].
SCIPY_TOL = 1e-9
#: Against scipy's bounded scalar minimisation (Brent) of a disc's signed distance along a segment [m]: Brent
#: resolves the parameter to about 1e-8 at the kinked minima, so the compiled minimum is lower by up to ~1e-9.
PLATE_SCIPY_TOL = 2e-9
#: Against closed forms of simple configurations (parallel, crossing) [m]: round-off.
EXACT_TOL = 1e-14
#: coal (through Pinocchio) against the compiled distances, positive clearances [m]: GJK's tolerance level.
COAL_TOL = 1e-8
#: A design whose other limits are far away, so that the clearance binds first.
PERMISSIVE = dict(u_joint_limit=1.5, spherical_joint_limit=1.5, max_condition_number=1e6, min_leg_clearance=0.0)


def _scipy_segment_distance(p1, q1, p2, q2) -> float:
    """min over (s, t) in [0, 1]^2 of |p1 + s (q1 - p1) - p2 - t (q2 - p2)|: scipy's bounded linear least squares
    (``lsq_linear``, BVLS: exact for this convex problem)."""
    A = np.column_stack([q1 - p1, -(q2 - p2)])
    res = lsq_linear(A, p2 - p1, bounds=(0.0, 1.0), method="bvls", tol=1e-15)
    return float(np.linalg.norm(A @ res.x - (p2 - p1)))


def _disc_sdf(p, R, H) -> float:
    dr, dh = math.hypot(p[0], p[1]) - R, abs(p[2]) - H
    return math.hypot(max(dr, 0.0), max(dh, 0.0)) if (dr > 0 or dh > 0) else max(dr, dh)


def _scipy_plate_distance(a, b, R, H) -> float:
    f = lambda t: _disc_sdf(a + t * (b - a), R, H)  # noqa: E731
    ts = np.linspace(0.0, 1.0, 201)
    k = int(np.argmin([f(t) for t in ts]))
    bracket = (ts[max(k - 1, 0)], ts[min(k + 1, 200)])
    res = minimize_scalar(f, bounds=bracket, method="bounded", options={"xatol": 1e-13})
    return min(res.fun, f(ts[k]))


def test_segment_distance_against_scipy_random_segments():
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(300):
        p1, q1, p2, q2 = rng.uniform(-1, 1, (4, 3))
        worst = max(worst, abs(segment_distance(p1, q1, p2, q2) - _scipy_segment_distance(p1, q1, p2, q2)))
    assert worst < SCIPY_TOL


@pytest.mark.parametrize(
    ("p1", "q1", "p2", "q2", "expected"),
    [
        ([0, 0, 0], [1, 0, 0], [0.2, 0.3, 0], [0.7, 0.3, 0], 0.3),  # parallel, overlapping
        ([0, 0, 0], [1, 0, 0], [1.4, 0.3, 0], [2.0, 0.3, 0], 0.5),  # parallel, apart: end to end (0.4, 0.3)
        ([0, 0, 0], [1, 0, 0], [0.8, 0.0, 0], [0.3, 0.0, 0], 0.0),  # collinear, overlapping, opposite directions
        ([0, 0, 0], [1, 0, 0], [0.5, -1, 0.25], [0.5, 1, 0.25], 0.25),  # crossing at right angles, 0.25 apart
        ([-1, -1, 0], [1, 1, 0], [-1, 1, 0], [1, -1, 0], 0.0),  # crossing, intersecting
        ([0, 0, 0], [1, 0, 0], [2, -1, 0.1], [2, 1, 0.1], math.hypot(1.0, 0.1)),  # the lines cross, not the segments
        ([0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 2, 0], 1.0),  # a point (zero-length segment)
        ([0, 0, 0], [0, 0, 0], [0, 3, 4], [0, 3, 4], 5.0),  # two points
    ],
    ids=["parallel-overlap", "parallel-apart", "collinear", "crossing", "intersecting", "lines-cross", "point", "pts"],
)
def test_segment_distance_closed_forms(p1, q1, p2, q2, expected):
    p1, q1, p2, q2 = (np.array(v, dtype=float) for v in (p1, q1, p2, q2))
    assert abs(segment_distance(p1, q1, p2, q2) - expected) <= EXACT_TOL
    assert abs(segment_distance(q2, p2, q1, p1) - expected) <= EXACT_TOL  # symmetric, either direction
    # nearly parallel: a tilt of 1e-9 rad changes the distance by less than the tilt times the length
    tilt = np.array([0.0, 0.0, 1e-9])
    assert abs(segment_distance(p1, q1, p2, q2 + tilt) - expected) <= 1e-8


def test_segment_plate_distance_against_scipy_and_closed_forms():
    R, H = 0.35, 0.0125
    rng = np.random.default_rng(8)
    lower, higher = 0.0, 0.0
    for _ in range(300):
        a, b = rng.uniform(-0.6, 0.6, (2, 3)) * [1, 1, 0.3]
        diff = segment_plate_distance(a, b, R, H) - _scipy_plate_distance(a, b, R, H)
        lower, higher = min(lower, diff), max(higher, diff)
    assert -PLATE_SCIPY_TOL < lower and higher < 1e-15  # never above scipy's minimum, at most its resolution below
    v = lambda *x: np.array(x, dtype=float)  # noqa: E731
    assert abs(segment_plate_distance(v(0, 0, 0.1), v(0.1, 0, 0.5), R, H) - (0.1 - H)) <= EXACT_TOL  # above the face
    assert abs(segment_plate_distance(v(0.5, -1, 0), v(0.5, 1, 0), R, H) - 0.15) <= EXACT_TOL  # beside the rim
    assert abs(segment_plate_distance(v(0.4, 0, 0.1), v(0.5, 0, 0.2), R, H) - math.hypot(0.05, 0.1 - H)) <= 1e-12
    assert abs(segment_plate_distance(v(0, 0, -1), v(0, 0, 1), R, H) + H) <= EXACT_TOL  # through the centre


def test_reference_home_pose_is_clear(design):
    lc = leg_clearances(design, design.home_pose)
    assert np.all(lc.clearance > design.min_leg_clearance)
    # the closest legs at home share a platform anchor pair: their axes meet the anchors o_i, o_j 0.104 m apart
    o = design.platform_anchors
    assert np.all(lc.clearance < np.linalg.norm(o[0] - o[5]) - design.leg_diameter + 1e-12)
    rep = check_pose(design, design.home_pose)
    assert np.array_equal(rep.leg_clearance, lc.clearance) and LIMITS[4] == "leg_clearance"
    assert np.all(rep.normalized[4] == (lc.clearance - design.min_leg_clearance) / (0.5 * design.leg_diameter))


def _in_stroke_poses(design, n, seed):
    rng = np.random.default_rng(seed)
    poses = design.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.15, 0.15, 0.1, 0.5, 0.5, 1.2]
    base = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    b = inverse_kinematics(design, poses, base).b
    keep = np.all((b >= design.leg_length_min) & (b <= design.leg_length_max), axis=1)
    return poses[keep], base[keep]


def test_compiled_clearances_equal_pinocchio_coal(design):
    """The compiled path against ``pin.computeDistances`` on the URDF's collision capsules, moving base, poses within
    the stroke (where the URDF's two pieces per leg are the leg's capsule); clearances of either sign."""
    poses, base = _in_stroke_poses(design, 400, seed=9)
    assert len(poses) > 60
    fast = leg_clearances(design, poses, base)
    coal = PinocchioClearance(design).clearances(poses, base)
    clear = fast.clearance > 1e-6  # penetration depths are defined differently (coal: EPA; here: along the axis)
    assert clear.mean() > 0.9 and (fast.clearance < 0.01).any()
    assert np.max(np.abs(fast.clearance - coal.clearance)[clear]) < COAL_TOL
    assert np.mean(fast.partner[clear] == coal.partner[clear]) > 0.95  # ties between equal distances may differ
    deep = fast.clearance < -1e-3
    assert np.all(coal.clearance[deep] < 0.0)


def test_a_pose_where_two_legs_touch(design):
    """Lowered by 0.1 m and twisted by 1.3 rad, the closest legs come nearer (within the stroke); with the leg
    diameter set to their axes' distance (from scipy) they touch: the clearance is zero, the limit names both legs."""
    pose = design.home_pose + [0.0, 0.0, -0.1, 0.0, 0.0, 1.3]
    legs = inverse_kinematics(design, pose)
    u, o = legs.base_points, legs.platform_points
    dist = {(i, j): _scipy_segment_distance(u[i], o[i], u[j], o[j]) for i in range(6) for j in range(i + 1, 6)}
    (i, j), d_min = min(dist.items(), key=lambda kv: kv[1])
    touching = design.replace(leg_diameter=d_min, **PERMISSIVE)
    lc = leg_clearances(touching, pose)
    assert abs(lc.clearance[i]) < SCIPY_TOL and lc.partner[i] == j and lc.partner[j] == i
    assert abs(float(PinocchioClearance(touching).clearances(pose).clearance[i])) < COAL_TOL
    check_pose(design.replace(leg_diameter=d_min - 1e-6, **PERMISSIVE), pose)
    with pytest.raises(LegInterferenceError) as e:
        check_pose(design.replace(leg_diameter=d_min + 1e-6, **PERMISSIVE), pose)
    err = e.value
    assert isinstance(err, WorkspaceError) and err.limit == "leg_clearance"
    assert {err.leg, err.partner} <= {i, j} and err.leg != err.partner and err.value < 0.0
    assert f"leg {err.leg}" in str(err) and f"against the leg {err.partner}" in str(err)


def test_a_pose_where_a_leg_hits_the_platform_plate(design):
    """Lowered by 0.1 m and tilted about y, the platform plate's rim comes down onto leg 0 (within the stroke): the
    tilt where they touch (bisection on the compiled clearance) agrees with scipy's distance from the leg's axis to
    the disc and with coal."""
    d = design.replace(**PERMISSIVE)
    R, lo, hi = plate_cylinders(d)[1]
    r = 0.5 * d.leg_diameter

    def clearance(beta: float) -> np.ndarray:
        return leg_clearances(d, d.home_pose + [0, 0, -0.1, 0, beta, 0])

    a, b = 0.5, 0.8
    assert clearance(a).clearance.min() > 0.0 > clearance(b).clearance[0]
    while b - a > 1e-13:
        m = 0.5 * (a + b)
        a, b = (m, b) if clearance(m).clearance[0] > 0.0 else (a, m)
    pose = d.home_pose + [0, 0, -0.1, 0, a, 0]
    lc = clearance(a)
    assert lc.partner[0] == 7 and abs(lc.clearance[0]) < 1e-10
    legs = inverse_kinematics(d, pose)
    u, o, R_M = legs.base_points[0], legs.platform_points[0], legs.R_IM
    end = o - d.leg_diameter * (o - u) / np.linalg.norm(o - u)  # the part near its own joint is left out
    to_plate = lambda p: R_M.T @ (p - pose[:3]) - [0.0, 0.0, 0.5 * (lo + hi)]  # noqa: E731
    assert abs(_scipy_plate_distance(to_plate(u), to_plate(end), R, 0.5 * (hi - lo)) - r) < SCIPY_TOL
    assert abs(float(PinocchioClearance(d).clearances(pose).clearance[0])) < COAL_TOL
    with pytest.raises(LegInterferenceError, match="against the platform plate") as e:
        check_pose(d, d.home_pose + [0, 0, -0.1, 0, a + 1e-3, 0])
    assert e.value.leg == 0 and e.value.partner == 7


def test_the_limit_in_the_workspace_maps_and_the_hot_path(design):
    """With wide joint limits the plate rims reach the legs at large tilts: the maps name the clearance, and the
    compiled margins of the hot paths (``smallest_margins``) equal the report's."""
    d = design.replace(**PERMISSIVE)
    a = np.radians(np.linspace(-50, 50, 11))
    m = orientation_workspace(d, a, a, 0.0, d.home_pose[:3])
    names = m.report.limiting_names()
    assert "leg_clearance" in set(names[~m.inside]) and m.inside.any()
    assert m.report.leg_clearance.shape == (11, 11, 1, 6) and m.report.normalized.shape == (11, 11, 1, 5, 6)
    p = position_workspace(d, np.linspace(-0.1, 0.1, 5), 0.0, d.home_pose[2])
    assert p.report.clearance_partner.shape == (5, 1, 1, 6)
    rng = np.random.default_rng(10)
    poses = d.home_pose + rng.uniform(-1, 1, (300, 6)) * [0.1, 0.1, 0.08, 0.8, 0.8, 0.6]
    base = rng.uniform(-1, 1, (300, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    rep = workspace_margins(d, poses, base)
    assert (rep.limiting_names()[~rep.inside] == "leg_clearance").any()
    assert np.max(np.abs(smallest_margins(d, poses, base) - rep.margin)) <= 1e-12
    # the old limits alone: the clearance only removes poses
    old = (rep.normalized[..., :4, :].reshape(300, -1).min(-1)) >= -1e-9
    assert np.all(old[rep.inside]) and (old & ~rep.inside).any()


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"leg_diameter": 0.0}, "leg_diameter"),
        ({"leg_diameter": -0.07}, "leg_diameter"),
        ({"leg_diameter": float("nan")}, "leg_diameter"),
        ({"leg_diameter": "0.07"}, "leg_diameter"),
        ({"leg_diameter": 1e4}, "leg_diameter"),
        ({"min_leg_clearance": -1e-3}, "min_leg_clearance"),
        ({"min_leg_clearance": float("inf")}, "min_leg_clearance"),
        ({"min_leg_clearance": True}, "min_leg_clearance"),
    ],
)
def test_bad_design_values(design, change, field):
    with pytest.raises(DesignError, match=field):
        design.replace(**change)


def test_bad_input(design):
    with pytest.raises(InputError, match="pose"):
        leg_clearances(design, np.zeros(5))
    with pytest.raises(InputError, match="pose"):
        leg_clearances(design, [0, 0, float("nan"), 0, 0, 0])
    with pytest.raises(InputError, match="base_pose"):
        leg_clearances(design, design.home_pose, np.zeros((2, 6, 1)))
    with pytest.raises(InputError, match="pose"):
        leg_clearances(design, np.zeros((3, 6)), np.zeros((2, 6)))
    assert leg_clearances(design, np.zeros((0, 6))).clearance.shape == (0, 6)
    with pytest.raises(DesignError, match="leg_length_max"):  # two fixed URDF pieces cannot span this stroke
        PinocchioClearance(design.replace(leg_length_max=1.1))


def test_interference_error_survives_pickling():
    """A worker process sends the error back pickled: it is rebuilt with its fields and message."""
    import pickle

    err = LegInterferenceError(2, 7, -0.003, 0.005, (4,))
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is LegInterferenceError and str(back) == str(err)
    assert (back.leg, back.partner, back.value, back.lower, back.index, back.limit) == (
        2,
        7,
        -0.003,
        0.005,
        (4,),
        err.limit,
    )


def test_the_cli_workspace_plot_has_a_colour_per_limit(tmp_path, monkeypatch):
    """``hexapod-pin workspace`` colours each limit of LIMITS (now five) and "outside": one colour each."""
    import matplotlib.colors

    from hexapod_pin.cli import main

    made = []
    real = matplotlib.colors.ListedColormap
    monkeypatch.setattr(
        matplotlib.colors, "ListedColormap", lambda colors, *a, **k: made.append(colors) or real(colors)
    )
    assert main(["workspace", "--resolution", "5", "-o", str(tmp_path / "w.png")]) == 0
    assert [len(c) for c in made] == [len(LIMITS) + 1]
