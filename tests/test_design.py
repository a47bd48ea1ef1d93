"""HexapodDesign and RigidBody: validation, derived data, the symmetric constructor and the reference workspace."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hexapod_pin import DesignError, HexapodDesign, HexapodError, RigidBody
from hexapod_pin.design.hexapod import MAX_NAME_LENGTH, check_name
from hexapod_pin.design.reference import BASE_PLATE_RADIUS
from hexapod_pin.kinematics.inverse import inverse_kinematics
from hexapod_pin.kinematics.workspace import workspace_margins

#: Exact maths in double precision on O(1) quantities (rotations, unit vectors, angles): a few ulp.
EXACT = 1e-12
#: The same closed-form expression evaluated in another operation order: a few ulp, relative.
FORMULA_RTOL = 1e-14
#: Anchor coordinates (O(0.5 m)) after a rotation by 120 deg: a few ulp of cos/sin times the radius [m].
POSITION_TOL = 1e-12
#: The reference design's docstring quotes lengths to 1 mm [m] ...
DOC_LENGTH_TOL = 0.5e-3
#: ... angles to 0.1 deg [deg] ...
DOC_ANGLE_TOL = 0.05
#: ... the condition number and the reflected mass to one decimal ...
DOC_DECIMAL_TOL = 0.05
#: ... and the pitch to three significant digits (5.09e-3 m/rad) [m/rad].
DOC_PITCH_TOL = 0.005e-3

#: The paper's studies: the TCP on a 120 mm-radius circle at the home height while the base tilts by up to
#: 5 deg about both horizontal axes (42 mm at the border of the base plate is 4.4 deg).
STUDY_CIRCLE_RADIUS = 0.12
STUDY_TILT = math.radians(5.0)
STUDY_BASE_TRANSLATION = 0.08


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def _assert_design_error(err: DesignError, field: str, text: str = "") -> None:
    """The error names ``field``, is both a ValueError and a HexapodError, and its message holds ``text``."""
    assert err.field == field, f"field {err.field!r}, expected {field!r}: {err}"
    assert isinstance(err, ValueError)
    assert isinstance(err, HexapodError)
    assert str(err).startswith(f"{field} = ")
    assert text in str(err), f"{text!r} not in {str(err)!r}"


def _general_design(seed: int = 7, rotate_home: bool = False) -> HexapodDesign:
    """A non-symmetric, non-planar 6-6 design: the default's anchors moved by up to 3 cm along every axis."""
    d = HexapodDesign.default()
    rng = _rng(seed)
    home = np.array(d.home_pose)
    if rotate_home:
        home += np.r_[rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.05, 0.05, 3)]
    return d.replace(
        base_anchors=d.base_anchors + rng.uniform(-0.03, 0.03, (6, 3)),
        platform_anchors=d.platform_anchors + rng.uniform(-0.03, 0.03, (6, 3)),
        home_pose=home,
        name=f"general-{seed}",
    )


def _symmetric_kwargs() -> dict[str, object]:
    """All fields of the default except the geometry that :meth:`HexapodDesign.symmetric` builds."""
    d = HexapodDesign.default()
    skip = {"base_anchors", "platform_anchors", "home_pose"}
    return {f.name: getattr(d, f.name) for f in dataclasses.fields(d) if f.name not in skip}


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _azimuth(points: np.ndarray) -> np.ndarray:
    return np.arctan2(points[:, 1], points[:, 0])


def _angle_diff(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """``a - b`` wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


# ---------------------------------------------------------------------------------------------- RigidBody

UNIT = np.eye(3)
ORIGIN = np.zeros(3)


def test_valid_body_is_stored_as_floats_and_read_only():
    com = np.array([0.01, -0.02, 0.3])
    inertia = np.diag([2.0, 3.0, 4.0])
    body = RigidBody(5, com, inertia)
    assert isinstance(body.mass, float)
    assert body.mass == 5.0
    assert np.array_equal(body.com, com)
    assert np.array_equal(body.inertia, inertia)
    with pytest.raises(ValueError, match="read-only"):
        body.com[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        body.inertia[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        body.mass = 1.0  # type: ignore[misc]
    # The body holds copies: editing the caller's arrays changes nothing.
    com[0] = 9.0
    inertia[0, 0] = 9.0
    assert body.com[0] == 0.01
    assert body.inertia[0, 0] == 2.0


def test_valid_bodies_at_the_edges_pass():
    """Bodies on the edge of validity are accepted and keep their values exactly."""
    # A thin flat plate meets the triangle inequality with equality: I_zz = I_xx + I_yy.
    plate = RigidBody(1.0, ORIGIN, np.diag([1.0, 1.0, 2.0]))
    assert plate.mass == 1.0 and np.array_equal(plate.inertia, np.diag([1.0, 1.0, 2.0]))
    # A rotated (non-diagonal) symmetric positive definite tensor: its principal moments come back.
    R = _rot_z(0.3) @ np.array([[1, 0, 0], [0, 0.8, 0.6], [0, -0.6, 0.8]])
    rotated = RigidBody(2.0, [0.1, 0.2, 0.3], R @ np.diag([1.0, 1.5, 2.0]) @ R.T)
    assert np.allclose(np.linalg.eigvalsh(rotated.inertia), [1.0, 1.5, 2.0], rtol=0.0, atol=1e-14)
    assert np.array_equal(rotated.com, [0.1, 0.2, 0.3]) and rotated.com.dtype == np.float64
    # Nested lists work as well as arrays.
    listed = RigidBody(1.0, [0, 0, 0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert listed.inertia.dtype == np.float64 and np.array_equal(listed.inertia, np.eye(3))
    assert listed == RigidBody(1.0, ORIGIN, np.eye(3))


@pytest.mark.parametrize(
    ("mass", "com", "inertia", "field", "text"),
    [
        (float("nan"), ORIGIN, UNIT, "body.mass", "nan"),
        (float("inf"), ORIGIN, UNIT, "body.mass", "inf"),
        (0.0, ORIGIN, UNIT, "body.mass", "0.0"),
        (-2.5, ORIGIN, UNIT, "body.mass", "-2.5"),
        ("heavy", ORIGIN, UNIT, "body.mass", "'heavy'"),
        (1.0, [0.0, float("nan"), 0.0], UNIT, "body.com", "nan"),
        (1.0, [0.0, 0.0, float("inf")], UNIT, "body.com", "inf"),
        (1.0, [0.0, 0.1], UNIT, "body.com", "[0.0, 0.1]"),
        (1.0, np.zeros((3, 1)), UNIT, "body.com", "(3, 1)"),
        (1.0, ORIGIN, np.diag([1.0, float("nan"), 1.0]), "body.inertia", "nan"),
        (1.0, ORIGIN, np.eye(2), "body.inertia", "(2, 2)"),
        (1.0, ORIGIN, [1.0, 1.0, 1.0], "body.inertia", "(3,)"),
        (1.0, ORIGIN, [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]], "body.inertia", "0.1"),
        (1.0, ORIGIN, np.zeros((3, 3)), "body.inertia", "positive definite"),
        (1.0, ORIGIN, np.diag([1.0, 1.0, -0.5]), "body.inertia", "-0.5"),
        (1.0, ORIGIN, [[1, 2, 0], [2, 1, 0], [0, 0, 1]], "body.inertia", "positive definite"),
        (1.0, ORIGIN, np.diag([1.0, 1.0, 3.0]), "body.inertia", "3.0"),
        (1.0, ORIGIN, np.diag([1.0, 1.0, 2.0 * (1 + 1e-6)]), "body.inertia", "triangle"),
    ],
    ids=[
        "mass-nan",
        "mass-inf",
        "mass-zero",
        "mass-negative",
        "mass-string",
        "com-nan",
        "com-inf",
        "com-shape-2",
        "com-shape-3x1",
        "inertia-nan",
        "inertia-shape-2x2",
        "inertia-shape-3",
        "inertia-not-symmetric",
        "inertia-zero",
        "inertia-negative-moment",
        "inertia-indefinite",
        "inertia-triangle-violated",
        "inertia-triangle-just-violated",
    ],
)
def test_invalid_body_names_the_field_and_the_value(mass, com, inertia, field, text):
    with pytest.raises(DesignError) as info:
        RigidBody(mass, com, inertia)
    _assert_design_error(info.value, field, text)
    # .value is the offending input itself.
    given = {"body.mass": mass, "body.com": com, "body.inertia": inertia}[field]
    if isinstance(given, str):
        assert info.value.value == given
    else:
        assert np.array_equal(np.asarray(info.value.value, float), np.asarray(given, float), equal_nan=True)


def test_body_errors_carry_the_body_name():
    with pytest.raises(DesignError) as info:
        RigidBody(-1.0, ORIGIN, UNIT, name="payload")
    _assert_design_error(info.value, "payload.mass", "-1.0")


def test_design_bodies_are_named_after_their_slot():
    d = HexapodDesign.default()
    for slot in ("support", "spindle", "cylinder", "platform", "payload"):
        assert getattr(d, slot).name == slot
    # Editing a design's body reports the slot's name ...
    with pytest.raises(DesignError) as info:
        d.replace(support=dataclasses.replace(d.support, mass=-7.0))
    _assert_design_error(info.value, "support.mass", "-7.0")
    # ... and a body given under another name is renamed when it enters the design.
    foreign = RigidBody(7.0, [0.0, 0.0, 0.1], d.support.inertia, name="stator")
    assert d.replace(support=foreign).support.name == "support"


def test_design_revalidates_the_bodies_it_is_given():
    d = HexapodDesign.default()
    # A body that escaped validation (mutated behind the frozen dataclass) is caught by the design.
    broken = RigidBody(7.0, [0.0, 0.0, 0.1], d.support.inertia)
    object.__setattr__(broken, "mass", -7.0)
    with pytest.raises(DesignError) as info:
        d.replace(support=broken)
    _assert_design_error(info.value, "support.mass", "-7.0")

    broken = RigidBody(25.0, [0.0, 0.0, 0.2], d.payload.inertia)
    object.__setattr__(broken, "inertia", np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(DesignError) as info:
        d.replace(payload=broken)
    _assert_design_error(info.value, "payload.inertia", "triangle")

    with pytest.raises(DesignError) as info:
        d.replace(cylinder="not a body")
    _assert_design_error(info.value, "cylinder", "'not a body'")


# ---------------------------------------------------------------------------------------------- HexapodDesign


def _with_row(a: np.ndarray, i: int, row: object) -> np.ndarray:
    out = np.array(a)
    out[i] = row
    return out


def _collinear(z: float) -> np.ndarray:
    """Six distinct points on a line (x from -0.5 m to 0.5 m) at height ``z``."""
    return np.column_stack([np.linspace(-0.5, 0.5, 6), np.zeros(6), np.full(6, z)])


def _parallel_legs(d: HexapodDesign) -> dict[str, object]:
    # o_i = u_i: every leg is the vertical vector (0, 0, 0.75); J_p's first three columns are equal rows.
    return {"platform_anchors": d.base_anchors}


def _concurrent_legs(d: HexapodDesign) -> dict[str, object]:
    # A planar platform that is a scaled copy of the base: all six leg lines meet at one point (rank 3).
    return {"platform_anchors": d.base_anchors * [0.6, 0.6, 0.0]}


def _spindle_inertia(d: HexapodDesign, **entries: float) -> RigidBody:
    inertia = np.array(d.spindle.inertia)
    for key, v in entries.items():
        i, j = int(key[1]), int(key[2])
        inertia[i, j] = inertia[j, i] = v
    return RigidBody(d.spindle.mass, d.spindle.com, inertia)


DESIGN_CASES = {
    "stroke-empty": (lambda d: {"leg_length_min": 0.9}, "leg_length_max", "leg_length_min = 0.9"),
    "stroke-inverted": (lambda d: {"leg_length_min": 0.95}, "leg_length_max", "0.95"),
    "lead-zero": (lambda d: {"screw_lead": 0.0}, "screw_lead", "0.0"),
    "lead-negative": (lambda d: {"screw_lead": -0.032}, "screw_lead", "-0.032"),
    "base-anchor-nan": (
        lambda d: {"base_anchors": _with_row(d.base_anchors, 2, [0.1, math.nan, 0.04])},
        "base_anchors",
        "nan",
    ),
    "platform-anchor-inf": (
        lambda d: {"platform_anchors": _with_row(d.platform_anchors, 5, [0.1, 0.2, math.inf])},
        "platform_anchors",
        "inf",
    ),
    "base-anchors-coincide": (
        lambda d: {"base_anchors": _with_row(d.base_anchors, 3, d.base_anchors[1])},
        "base_anchors",
        "anchors 1 and 3 coincide",
    ),
    "platform-anchors-coincide": (
        lambda d: {"platform_anchors": _with_row(d.platform_anchors, 4, d.platform_anchors[0])},
        "platform_anchors",
        "coincide",
    ),
    "base-anchors-collinear": (lambda d: {"base_anchors": _collinear(0.04)}, "base_anchors", "collinear"),
    "platform-anchors-collinear": (lambda d: {"platform_anchors": _collinear(-0.045)}, "platform_anchors", "collinear"),
    "base-anchors-shape": (lambda d: {"base_anchors": d.base_anchors[:5]}, "base_anchors", "(5, 3)"),
    "platform-anchors-shape": (lambda d: {"platform_anchors": d.platform_anchors[:, :2]}, "platform_anchors", "(6, 2)"),
    "home-pose-shape": (lambda d: {"home_pose": [0.0, 0.0, 0.75]}, "home_pose", "(6,)"),
    "home-pose-cardan": (
        lambda d: {"home_pose": [0.0, 0.0, 0.75, 0.0, math.radians(85.0), 0.0]},
        "home_pose",
        "Cardan",
    ),
    "spindle-com-off-axis": (
        lambda d: {"spindle": RigidBody(3.0, [0.01, 0.0, 0.3], d.spindle.inertia)},
        "spindle",
        "0.01",
    ),
    "spindle-inertia-not-axisymmetric": (
        lambda d: {"spindle": _spindle_inertia(d, I00=0.0625)},
        "spindle",
        "axisymmetric",
    ),
    "spindle-inertia-product-xz": (lambda d: {"spindle": _spindle_inertia(d, I02=1e-4)}, "spindle", "0.0001"),
    "u-joint-limit-right-angle": (lambda d: {"u_joint_limit": math.pi / 2}, "u_joint_limit", "pi/2"),
    "spherical-limit-obtuse": (lambda d: {"spherical_joint_limit": 2.0}, "spherical_joint_limit", "2.0"),
    "motor-peak-below-continuous": (lambda d: {"motor_torque_peak": 3.0}, "motor_torque_peak", "3.0"),
    "motor-speed-zero": (lambda d: {"motor_speed_max": 0.0}, "motor_speed_max", "0.0"),
    "condition-limit-one": (lambda d: {"max_condition_number": 1.0}, "max_condition_number", "1.0"),
    "home-above-stroke": (lambda d: {"home_pose": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}, "home_pose", "outside the stroke"),
    "home-below-stroke-min": (lambda d: {"leg_length_min": 0.75}, "home_pose", "outside the stroke [0.75, 0.9]"),
    "legs-parallel": (_parallel_legs, "base_anchors/platform_anchors", "singular"),
    "legs-concurrent": (_concurrent_legs, "base_anchors/platform_anchors", "singular"),
    "home-ill-conditioned": (
        lambda d: {"max_condition_number": 2.5},
        "base_anchors/platform_anchors",
        "cond(J_p) = 2.9",
    ),
    "body-not-a-body": (lambda d: {"payload": 25.0}, "payload", "RigidBody"),
}


@pytest.mark.parametrize("case", list(DESIGN_CASES))
def test_invalid_design_names_the_field(case):
    changes, field, text = DESIGN_CASES[case]
    d = HexapodDesign.default()
    with pytest.raises(DesignError) as info:
        d.replace(**changes(d))
    _assert_design_error(info.value, field, text)


def test_singular_layouts_really_are_singular():
    """The two degenerate layouts above have a rank-deficient J_p, independent of the package's test."""
    d = HexapodDesign.default()
    for changes in (_parallel_legs(d), _concurrent_legs(d)):
        o = d.home_pose[:3] + np.asarray(changes["platform_anchors"])
        e = o - d.base_anchors
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        J = np.hstack([e, np.cross(o - d.home_pose[:3], e)])
        assert np.linalg.matrix_rank(J) == 3  # planar anchors: J_p loses three of its six ranks


def test_design_accepts_limit_values_on_the_allowed_side():
    """Values just on the allowed side of each limit are accepted, and the design holds them."""
    d = HexapodDesign.default()
    e = d.replace(motor_torque_peak=d.motor_torque_continuous)  # peak == continuous is allowed
    assert e.motor_torque_peak == e.motor_torque_continuous == d.motor_torque_continuous
    e = d.replace(u_joint_limit=1.5, spherical_joint_limit=1.5)  # just below pi/2
    assert (e.u_joint_limit, e.spherical_joint_limit) == (1.5, 1.5)
    e = d.replace(max_condition_number=3.0)  # just above the home value 2.9
    assert e.max_condition_number == 3.0
    assert float(workspace_margins(e, e.home_pose).condition_number) < 3.0  # and home is inside it
    e = d.replace(leg_length_min=0.743, leg_length_max=0.744)  # a 1 mm stroke around the home length 0.7432 m
    assert (e.leg_length_min, e.leg_length_max) == (0.743, 0.744)
    assert bool(workspace_margins(e, e.home_pose).inside)
    assert e.replace(leg_length_min=d.leg_length_min, leg_length_max=d.leg_length_max) == d


def test_design_fields_are_frozen_copies():
    base = np.array(HexapodDesign.default().base_anchors)
    d = HexapodDesign.default().replace(base_anchors=base)
    base[0, 0] = 9.0
    assert d.base_anchors[0, 0] != 9.0
    for name in ("base_anchors", "platform_anchors", "home_pose"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(d, name)[0] = 0.0
    for name in ("u_joint_rotations", "spherical_joint_axes"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(d, name)[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.screw_lead = 0.01  # type: ignore[misc]


def test_cached_home_geometry_is_read_only():
    d = HexapodDesign.default()
    for name in ("home_rotation", "home_leg_vectors"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(d, name)[0, 0] = 0.0


# ---------------------------------------------------------------------------------------------- general 6-6 design


@pytest.mark.parametrize("rotate_home", [False, True], ids=["home-upright", "home-rotated"])
def test_general_design_mounting_frames(rotate_home):
    d = _general_design(seed=7, rotate_home=rotate_home)
    # The layout really is general: not planar, not 3-fold symmetric.
    assert np.ptp(d.base_anchors[:, 2]) > 0.01
    assert np.ptp(d.platform_anchors[:, 2]) > 0.01
    assert np.ptp(d.home_leg_lengths) > 0.01

    R = d.u_joint_rotations
    assert R.shape == (6, 3, 3)
    leg_dirs = d.home_leg_vectors / d.home_leg_lengths[:, None]
    for i in range(6):
        assert np.max(np.abs(R[i].T @ R[i] - np.eye(3))) < EXACT
        assert abs(np.linalg.det(R[i]) - 1.0) < EXACT
        assert np.max(np.abs(R[i][:, 2] - leg_dirs[i])) < EXACT
        assert abs(R[i][2, 0]) < EXACT  # the first U-joint axis is horizontal in {B}

    n = d.spherical_joint_axes
    assert n.shape == (6, 3)
    assert np.max(np.abs(np.linalg.norm(n, axis=1) - 1.0)) < EXACT
    # They are the home leg directions, expressed in {M}.
    assert np.max(np.abs(n @ d.home_rotation.T - leg_dirs)) < EXACT


@pytest.mark.parametrize("rotate_home", [False, True], ids=["home-upright", "home-rotated"])
def test_general_design_joints_are_neutral_at_home(rotate_home):
    d = _general_design(seed=11, rotate_home=rotate_home)
    legs = inverse_kinematics(d, d.home_pose)
    assert np.max(np.abs(legs.b - d.home_leg_lengths)) < POSITION_TOL
    assert np.max(np.abs(legs.u_joint_angles)) < EXACT
    assert np.max(np.abs(legs.spherical_joint_angles)) < EXACT


def test_vertical_leg_gets_a_tangential_first_u_joint_axis():
    d = HexapodDesign.default()
    platform = _with_row(d.platform_anchors, 0, [*d.base_anchors[0, :2], -0.045])
    v = d.replace(platform_anchors=platform)
    u0 = d.base_anchors[0]
    tangent = np.array([-u0[1], u0[0], 0.0]) / math.hypot(u0[0], u0[1])
    R0 = v.u_joint_rotations[0]
    assert np.max(np.abs(R0[:, 2] - [0.0, 0.0, 1.0])) < EXACT
    assert np.max(np.abs(R0[:, 0] - tangent)) < EXACT
    assert abs(np.linalg.det(R0) - 1.0) < EXACT


# ---------------------------------------------------------------------------------------------- symmetric layout

SYM = {
    "base_radius": 0.45,
    "platform_radius": 0.25,
    "base_pair_angle": math.radians(16.0),
    "platform_pair_angle": math.radians(24.0),
    "height": 0.72,
    "base_anchor_z": 0.03,
    "platform_anchor_z": -0.05,
}


@pytest.fixture(scope="module")
def symmetric_design() -> HexapodDesign:
    return HexapodDesign.symmetric(**SYM, **_symmetric_kwargs())


def test_symmetric_anchors_on_their_circles(symmetric_design):
    d = symmetric_design
    assert np.max(np.abs(np.hypot(d.base_anchors[:, 0], d.base_anchors[:, 1]) - SYM["base_radius"])) < POSITION_TOL
    assert (
        np.max(np.abs(np.hypot(d.platform_anchors[:, 0], d.platform_anchors[:, 1]) - SYM["platform_radius"]))
        < POSITION_TOL
    )
    assert np.all(d.base_anchors[:, 2] == SYM["base_anchor_z"])
    assert np.all(d.platform_anchors[:, 2] == SYM["platform_anchor_z"])
    assert np.array_equal(d.home_pose, [0.0, 0.0, SYM["height"], 0.0, 0.0, 0.0])


def test_symmetric_pair_angles_and_pair_centres(symmetric_design):
    d = symmetric_design
    base, plat = _azimuth(d.base_anchors), _azimuth(d.platform_anchors)
    for k in range(3):
        # Base pair k: anchors 2k, 2k+1, centred at 0, 120, 240 deg.
        i, j = 2 * k, 2 * k + 1
        assert abs(_angle_diff(base[j], base[i]) - SYM["base_pair_angle"]) < EXACT
        assert abs(_angle_diff(0.5 * (base[i] + base[j]), math.radians(120.0 * k))) < EXACT
        # Platform pair k: anchors 2k+1, 2k+2, centred at 60, 180, 300 deg.
        i, j = 2 * k + 1, (2 * k + 2) % 6
        centre = plat[i] + 0.5 * _angle_diff(plat[j], plat[i])
        assert abs(_angle_diff(plat[j], plat[i]) - SYM["platform_pair_angle"]) < EXACT
        assert abs(_angle_diff(centre, math.radians(60.0 + 120.0 * k))) < EXACT
    # Each base pair's two legs go to the two neighbouring platform pairs: platform anchor i lies 60 deg minus
    # half a platform pair before (even i) or after (odd i) the centre of base pair i // 2.
    offset = math.pi / 3.0 - SYM["platform_pair_angle"] / 2.0
    for i in range(6):
        side = 1.0 if i % 2 else -1.0
        assert abs(_angle_diff(plat[i], math.radians(120.0 * (i // 2))) - side * offset) < EXACT


def test_symmetric_layout_is_three_fold_symmetric(symmetric_design):
    d = symmetric_design
    R120 = _rot_z(2.0 * math.pi / 3.0)
    shift = [(i + 2) % 6 for i in range(6)]
    # Rotating by 120 deg maps anchor i onto anchor i + 2, on the base and on the platform alike, so it maps
    # leg i onto leg i + 2: the whole hexapod is invariant.
    assert np.max(np.abs(d.base_anchors @ R120.T - d.base_anchors[shift])) < POSITION_TOL
    assert np.max(np.abs(d.platform_anchors @ R120.T - d.platform_anchors[shift])) < POSITION_TOL
    assert np.ptp(d.home_leg_lengths) < POSITION_TOL


def test_symmetric_default_matches_its_documented_parameters():
    d = HexapodDesign.default()
    rebuilt = HexapodDesign.symmetric(
        base_radius=0.50,
        platform_radius=0.30,
        base_pair_angle=math.radians(20.0),
        platform_pair_angle=math.radians(20.0),
        height=0.75,
        base_anchor_z=0.04,
        platform_anchor_z=-0.045,
        **_symmetric_kwargs(),
    )
    assert rebuilt == d


# ---------------------------------------------------------------------------------------------- derived data


def test_default_derived_values():
    d = HexapodDesign.default()
    assert d.name == "reference"
    assert d.screw_lead == 0.032
    P = 0.032 / (2.0 * math.pi)
    assert d.pitch == pytest.approx(P, rel=FORMULA_RTOL)
    C = d.spindle.inertia[2, 2]
    assert d.spindle_inertia == C
    assert d.reflected_mass == pytest.approx(C / P**2, rel=FORMULA_RTOL)
    legs = 6 * (d.support.mass + d.spindle.mass + d.cylinder.mass)
    assert d.moving_mass == pytest.approx(legs + d.platform.mass + d.payload.mass, rel=FORMULA_RTOL)
    assert d.moving_mass == pytest.approx(6 * (7.0 + 3.0 + 3.5) + 20.0 + 25.0, rel=FORMULA_RTOL)
    assert d.body_count == 19
    assert d.characteristic_length == pytest.approx(0.30 * math.hypot(1.0, 0.045 / 0.30), rel=FORMULA_RTOL)


def test_default_matches_its_docstring_figures():
    d = HexapodDesign.default()
    # C = 3.15e-4 (screw) + 1.7e-4 (rotor) + 0.2e-4 (coupling) kg m^2, reflected 19.5 kg per leg.
    assert d.spindle_inertia == pytest.approx(0.5 * 3.0 * 0.0145**2 + 1.7e-4 + 0.2e-4, rel=FORMULA_RTOL)
    assert abs(d.reflected_mass - 19.5) < DOC_DECIMAL_TOL
    assert abs(d.pitch - 5.09e-3) < DOC_PITCH_TOL
    # Home legs of 0.743 m, all equal.
    assert np.max(np.abs(d.home_leg_lengths - 0.743)) < DOC_LENGTH_TOL
    # Scaled condition number 2.9 at home.
    cond = float(workspace_margins(d, d.home_pose).condition_number)
    assert abs(cond - 2.9) < DOC_DECIMAL_TOL
    # Leg speed limit 1.6 m/s at 3000 rpm.
    assert d.motor_speed_max == pytest.approx(3000.0 * math.pi / 30.0, rel=FORMULA_RTOL)
    assert d.pitch * d.motor_speed_max == pytest.approx(1.6, rel=FORMULA_RTOL)


# ---------------------------------------------------------------------------------------------- equality


def test_equality():
    d = HexapodDesign.default()
    assert d == HexapodDesign.default()
    assert d.replace() == d
    assert d.replace() is not d
    assert d != d.replace(screw_lead=0.025)
    assert d != d.replace(motor_torque_peak=12.5)
    assert d != d.replace(name="other")
    nudged = np.array(d.payload.com)
    nudged[0] = np.nextafter(nudged[0], 1.0)
    assert d != d.replace(payload=RigidBody(d.payload.mass, nudged, d.payload.inertia))
    anchors = np.array(d.base_anchors)
    anchors[3, 1] += 1e-9
    assert d != d.replace(base_anchors=anchors)
    assert d != "reference"
    with pytest.raises(TypeError):
        hash(d)


def test_body_equality_ignores_the_name():
    a = RigidBody(1.0, [0.0, 0.0, 0.1], np.eye(3), name="a")
    assert a == RigidBody(1.0, [0.0, 0.0, 0.1], np.eye(3), name="b")
    assert a != RigidBody(1.0, [0.0, 0.0, 0.1], 2.0 * np.eye(3))
    assert a != RigidBody(1.5, [0.0, 0.0, 0.1], np.eye(3))
    assert a != RigidBody(1.0, [0.0, 0.0, 0.2], np.eye(3))


# ---------------------------------------------------------------------------------------------- reference workspace


def _study_poses(design: HexapodDesign, tilt: float, n_circle: int = 24, n_tilt: int = 7):
    """Platform on the study circle at the home height in {I} x base tilts alpha, beta in [-tilt, tilt]."""
    phi = np.linspace(0.0, 2.0 * np.pi, n_circle, endpoint=False)
    tilts = np.linspace(-tilt, tilt, n_tilt)
    P, A, B = np.meshgrid(phi, tilts, tilts, indexing="ij")
    zero = np.zeros_like(P)
    z = np.full_like(P, design.home_pose[2])
    r = STUDY_CIRCLE_RADIUS
    pose = np.stack([r * np.cos(P), r * np.sin(P), z, zero, zero, zero], axis=-1)
    base = np.stack([zero, zero, zero, A, B, zero], axis=-1)
    return pose, base


def test_study_tilt_covers_the_base_excitation():
    # 42 mm at the border of the 0.55 m base plate.
    assert math.degrees(math.asin(0.042 / BASE_PLATE_RADIUS)) == pytest.approx(4.4, abs=DOC_ANGLE_TOL)
    assert math.asin(0.042 / BASE_PLATE_RADIUS) < STUDY_TILT


def test_reference_workspace_holds_the_papers_studies():
    d = HexapodDesign.default()
    pose, base = _study_poses(d, STUDY_TILT)
    assert pose.shape == (24, 7, 7, 6)
    rep = workspace_margins(d, pose, base)
    legs = inverse_kinematics(d, pose, base)
    print(
        f"\nstudies (24 circle points x 7 x 7 tilts of +-5 deg): "
        f"stroke margin {1e3 * rep.stroke_margin.min():.1f} mm, "
        f"U-joint margin {np.degrees(rep.u_joint_margin.min()):.2f} deg, "
        f"spherical margin {np.degrees(rep.spherical_joint_margin.min()):.2f} deg, "
        f"max cond {rep.condition_number.max():.3f} (limit {d.max_condition_number}); "
        f"legs {rep.b.min():.4f}..{rep.b.max():.4f} m, "
        f"U-joint up to {np.degrees(np.abs(legs.u_joint_angles).max()):.2f} deg, "
        f"spherical up to {np.degrees(legs.spherical_joint_angles.max()):.2f} deg, "
        f"limiting: {', '.join(sorted({str(n) for n in rep.limiting_names().ravel()}))}"
    )
    assert np.all(rep.inside)
    assert rep.stroke_margin.min() > 0.0
    assert rep.u_joint_margin.min() > 0.0
    assert rep.spherical_joint_margin.min() > 0.0
    assert rep.condition_number.max() < d.max_condition_number


def test_reference_docstring_envelope_figures():
    """The docstring's envelope: legs 0.638 m to 0.855 m, U-joints 16.4 deg, spherical joints 10.7 deg.

    The two joint angles are *regression values*: the package's own inverse kinematics produced them for the
    docstring. The leg lengths are derived independently below (``test_reference_figures_derived_by_hand``)."""
    d = HexapodDesign.default()
    pose, base = _study_poses(d, STUDY_TILT)
    legs = inverse_kinematics(d, pose, base)
    assert abs(legs.b.min() - 0.638) < DOC_LENGTH_TOL
    assert abs(legs.b.max() - 0.855) < DOC_LENGTH_TOL
    assert abs(np.degrees(np.abs(legs.u_joint_angles).max()) - 16.4) < DOC_ANGLE_TOL
    assert abs(np.degrees(legs.spherical_joint_angles.max()) - 10.7) < DOC_ANGLE_TOL


def test_study_grid_can_leave_the_workspace():
    """The check above has teeth: three times the tilt drives legs beyond the stroke."""
    d = HexapodDesign.default()
    pose, base = _study_poses(d, 3.0 * STUDY_TILT)
    rep = workspace_margins(d, pose, base)
    assert not np.all(rep.inside)
    assert set(rep.limiting_names()[~rep.inside]) == {"stroke"}


def test_reference_workspace_holds_80_mm_base_translations():
    d = HexapodDesign.default()
    base = np.zeros((6, 6))
    for k in range(3):
        base[2 * k, k] = STUDY_BASE_TRANSLATION
        base[2 * k + 1, k] = -STUDY_BASE_TRANSLATION
    rep = workspace_margins(d, np.broadcast_to(d.home_pose, (6, 6)), base)
    print(
        "\n80 mm base translations (+x, -x, +y, -y, +z, -z): stroke margins "
        + ", ".join(f"{1e3 * m:.1f}" for m in rep.stroke_margin.min(axis=-1))
        + " mm"
    )
    assert np.all(rep.inside)
    # ... while 0.4 m is beyond the stroke in every direction.
    rep = workspace_margins(d, np.broadcast_to(d.home_pose, (6, 6)), base * (0.4 / STUDY_BASE_TRANSLATION))
    assert not np.any(rep.inside)


# ------------------------------------------------------------------------------------------ names (issue 11)
@pytest.mark.parametrize(
    ("name", "ok"),
    [
        ("x" * MAX_NAME_LENGTH, True),
        ("\U0001f916" * MAX_NAME_LENGTH, True),  # characters, not UTF-16 units or bytes
        ("x" * (MAX_NAME_LENGTH + 1), False),
        ("tab\tnew\nline\r", True),
        ("a\x0bb", False),
        ("\x1b[31m", False),
        ("\x9f", False),
        ("\ud7ff\ue000\ufffd\U0010ffff", True),  # the edges of XML 1.0's Char
        ("\udbff", False),
        ("\uffff", False),
    ],
    ids=["256", "256-non-BMP", "257", "tab-lf-cr", "vertical-tab", "escape", "C1", "char-edges", "surrogate", "FFFF"],
)
def test_name_alphabet_and_length(name, ok):
    if ok:
        assert HexapodDesign.default().replace(name=name).name == name
        assert check_name("name", name) == name
        return
    with pytest.raises(DesignError) as info:
        HexapodDesign.default().replace(name=name)
    assert info.value.field == "name"
    assert "U+" in info.value.reason or "longer than" in info.value.reason


def test_name_error_names_the_character_and_its_index():
    with pytest.raises(DesignError, match=r"U\+0000 at index 3"):
        HexapodDesign.default().replace(name="abc\x00")


def test_non_string_name_is_refused_for_designs_and_bodies():
    """Before: ``name=None`` and ``name=5`` were stored (a design saved ``name = null``, not TOML)."""
    for value in (None, 5, b"x"):
        with pytest.raises(DesignError, match="expected a string") as info:
            HexapodDesign.default().replace(name=value)
        assert info.value.field == "name"
        with pytest.raises(DesignError) as info:
            RigidBody(1.0, ORIGIN, UNIT, name=value)
        assert info.value.field == "name"


# ------------------------------------------------- the reference design's figures, derived from its table alone


def _hand_anchors() -> tuple[np.ndarray, np.ndarray]:
    """The reference design's anchors built here from its docstring's table, not by the package: base pairs
    centred at 0, 120, 240 deg, 20 deg apart, on 0.50 m at z = 0.04 m; leg i's platform anchor lies 40 deg
    further from its base pair's centre (60 deg minus half the 20 deg platform pair), on 0.30 m, 45 mm below
    the TCP. Returns (base anchors u_i in {B}, platform anchors o_i in {M}), ``(6, 3)`` [m]."""
    centre = np.repeat(np.radians([0.0, 120.0, 240.0]), 2)
    side = np.tile([-1.0, 1.0], 3)
    th_b = centre + side * np.radians(10.0)
    th_p = centre + side * np.radians(50.0)
    u = np.stack([0.50 * np.cos(th_b), 0.50 * np.sin(th_b), np.full(6, 0.04)], axis=1)
    o = np.stack([0.30 * np.cos(th_p), 0.30 * np.sin(th_p), np.full(6, -0.045)], axis=1)
    return u, o


def _hand_rot(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Rx(alpha) @ Ry(beta), ``(..., 3, 3)``, written out here."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    z, one = np.zeros_like(alpha), np.ones_like(alpha)
    Rx = np.stack([one, z, z, z, ca, -sa, z, sa, ca], -1).reshape(*np.shape(alpha), 3, 3)
    Ry = np.stack([cb, z, sb, z, one, z, -sb, z, cb], -1).reshape(*np.shape(alpha), 3, 3)
    return Rx @ Ry


def test_reference_figures_derived_by_hand():
    """The docstring's 0.743 m home legs, cond 2.9 and 0.638-0.855 m envelope, from the table by independent
    arithmetic (law of cosines, a hand-built J_p, leg vectors written out) — and the package agrees to 1e-12."""
    d = HexapodDesign.default()
    u, o = _hand_anchors()
    assert np.max(np.abs(d.base_anchors - u)) < POSITION_TOL
    assert np.max(np.abs(d.platform_anchors - o)) < POSITION_TOL

    # Home legs by the law of cosines: radii 0.50 and 0.30 m, 40 deg apart, height 0.75 - 0.045 - 0.04 m.
    b_home = math.sqrt(0.50**2 + 0.30**2 - 2 * 0.50 * 0.30 * math.cos(math.radians(40.0)) + 0.665**2)
    assert np.max(np.abs(d.home_leg_lengths - b_home)) < POSITION_TOL
    assert round(b_home, 3) == 0.743

    # Scaled condition number at home: rows [e_i, o_i x e_i], the last three columns over L = |o_i|.
    b = np.array([0.0, 0.0, 0.75]) + o - u
    e = b / np.linalg.norm(b, axis=1, keepdims=True)
    L = math.hypot(0.30, 0.045)
    J = np.hstack([e, np.cross(o, e) / L])
    cond = float(np.linalg.cond(J))
    assert abs(float(workspace_margins(d, d.home_pose).condition_number) - cond) < 1e-12 * cond
    assert round(cond, 1) == 2.9

    # The studies' envelope: TCP on the 120 mm circle at 0.75 m in {I}, base tilted by alpha, beta in +-5 deg.
    pose, base = _study_poses(d, STUDY_TILT)
    R_IB = _hand_rot(base[..., 3], base[..., 4])
    legs_I = pose[..., None, :3] + o - np.einsum("...ij,kj->...ki", R_IB, u)
    lengths = np.linalg.norm(legs_I, axis=-1)
    assert np.max(np.abs(inverse_kinematics(d, pose, base).b - lengths)) < POSITION_TOL
    assert (round(float(lengths.min()), 3), round(float(lengths.max()), 3)) == (0.638, 0.855)
