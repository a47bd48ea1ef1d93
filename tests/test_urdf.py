"""Tests of the URDF generator :mod:`hexapod_pin.description.urdf` against Pinocchio, yourdfpy and the package's
kinematics.

The URDF is an open tree (six legs U-joint -> prismatic, a spindle that mimics the prismatic, a free-flying
platform); the loops are closed later by point constraints ``leg{i}_tip`` == ``leg{i}_anchor``. These tests
check the text itself (golden file, determinism), that two independent URDF readers build the same tree,
that the tree matches the design data (anchors, mounting frames, masses) and, the key independent check,
that the inverse kinematics' joint angles close the six loops in Pinocchio's tree.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import hexapod_pin
from hexapod_pin import HexapodDesign, inverse_kinematics, load_design
from hexapod_pin.description import urdf as hurdf
from hexapod_pin.description.urdf import matrix_to_rpy, urdf_string

REPO = Path(__file__).resolve().parent.parent
GOLDEN_URDF = REPO / "urdf" / "hexapod.urdf"
REFERENCE_TOML = REPO / "urdf" / "reference_design.toml"

SEED = 20240611
#: Random joint configurations compared between yourdfpy and Pinocchio.
N_CONFIGS = 25
#: Random platform poses used for the loop-closure check and random rotations for the RPY check.
N_POSES = 25
N_ROTATIONS = 200

#: Two double-precision chains of <= 10 4x4 products over lengths ~1 m agree to ~1e-15 m; 1e-12 leaves room.
FRAME_POS_TOL = 1e-12
#: Same for rotation entries (unitless, ~ rotation angle for small errors).
FRAME_ROT_TOL = 1e-12
#: The URDF writes u_i and R_BU_i through shortest-repr floats and RPY angles: round-off ~1e-16.
ANCHOR_TOL = 1e-12
#: IK and Pinocchio FK compute the same points along different float paths: round-off ~1e-15 m.
LOOP_CLOSURE_TOL = 1e-12
#: The support z axis is Rx(t1) Ry(t2) e_z in {U_i}, vs the IK's normalised leg vector: round-off ~1e-16.
UNIT_VECTOR_TOL = 1e-12
#: Spindle angles reach ~63 rad; (b - b_min)/P evaluated with different float orders differ by ~1e-14 rad.
SPINDLE_ANGLE_TOL = 1e-12
#: Sum of ~20 masses of order 10 kg in a different order: relative round-off ~1e-15.
MASS_RTOL = 1e-12
#: Pinocchio's combined inertia of a joint body vs the same sum of pin.Inertia done here: round-off ~1e-16.
INERTIA_ATOL = 1e-12
#: atan2-based RPY extraction along two implementations; round-off ~1e-15 rad away from gimbal lock.
RPY_TOL = 1e-12
#: Joint velocity/effort limits are P * speed and torque / P written as shortest-repr floats: exact up to 1 ulp.
LIMIT_RTOL = 1e-15
#: A wrong joint convention misplaces a leg tip by centimetres; 1 mm is far above round-off and far below that.
WRONG_CONVENTION_MIN_GAP = 1e-3
#: Random rotations whose pitch is within this of +-pi/2 are skipped (RPY is singular there) [rad].
GIMBAL_MARGIN = 1e-3
#: Pose perturbation around home for the loop-closure check: +-30 mm and +-3 deg.
POSE_DELTA_POS = 0.03
POSE_DELTA_ANG = math.radians(3.0)

LEGS = range(6)
LEG_LINKS = ("cross", "support", "cylinder", "tip", "spindle")
PLATFORM_LINKS = ("platform", "payload", *(f"leg{i}_anchor" for i in LEGS))


# ---------------------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def design() -> HexapodDesign:
    return HexapodDesign.default()


@pytest.fixture(scope="module")
def xml(design: HexapodDesign) -> str:
    return urdf_string(design)


@pytest.fixture(scope="module")
def model(xml: str) -> pin.Model:
    return pin.buildModelFromXML(xml, mimic=True)


@pytest.fixture(scope="module")
def ydf(tmp_path_factory: pytest.TempPathFactory, xml: str) -> yourdfpy.URDF:
    path = tmp_path_factory.mktemp("urdf") / "hexapod.urdf"
    path.write_text(xml, encoding="utf-8")
    return yourdfpy.URDF.load(str(path))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


# ---------------------------------------------------------------------------------------------- helpers
def body_frame(model: pin.Model, link: str) -> int:
    """Frame id of link ``link`` (joint and child link share names for the spindle, hence BODY)."""
    return model.getFrameId(link, pin.BODY)


def joint_id(model: pin.Model, name: str) -> int:
    jid = model.getJointId(name)
    assert jid < model.njoints, f"joint {name!r} missing from the Pinocchio model"
    return jid


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def se3_errors(T1: np.ndarray, T2: np.ndarray) -> tuple[float, float]:
    """``(position error [m], max |R1 - R2| entry)`` of two 4x4 homogeneous transforms."""
    return (
        float(np.linalg.norm(T1[:3, 3] - T2[:3, 3])),
        float(np.max(np.abs(T1[:3, :3] - T2[:3, :3]))),
    )


def random_leg_config(design: HexapodDesign, rng: np.random.Generator) -> dict[str, float]:
    """Random U-joint angles within the limits and leg lengths within the stroke, by joint name."""
    ul = design.u_joint_limit
    cfg = {}
    for i in LEGS:
        cfg[f"leg{i}_u1"] = float(rng.uniform(-ul, ul))
        cfg[f"leg{i}_u2"] = float(rng.uniform(-ul, ul))
        cfg[f"leg{i}_prismatic"] = float(rng.uniform(design.leg_length_min, design.leg_length_max))
    return cfg


def platform_q(position: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Pinocchio free-flyer configuration ``[x y z qx qy qz qw]`` of a pose."""
    quat = pin.Quaternion(R)
    quat.normalize()
    return np.concatenate([position, quat.coeffs()])


def pin_config(
    model: pin.Model, legs: dict[str, float], platform: np.ndarray | None = None, base: np.ndarray | None = None
) -> np.ndarray:
    """Pinocchio ``q`` from joint values by name; free-flyers at identity unless given (7-vectors)."""
    q = pin.neutral(model)
    for name, value in legs.items():
        q[model.idx_qs[joint_id(model, name)]] = value
    if platform is not None:
        j = joint_id(model, "platform_joint")
        q[model.idx_qs[j] : model.idx_qs[j] + 7] = platform
    if base is not None:
        j = joint_id(model, "base_joint")
        q[model.idx_qs[j] : model.idx_qs[j] + 7] = base
    return q


def pin_frames(model: pin.Model, q: np.ndarray) -> pin.Data:
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return data


def oMf(model: pin.Model, data: pin.Data, link: str) -> np.ndarray:
    return data.oMf[body_frame(model, link)].homogeneous


def random_pose_near_home(design: HexapodDesign, rng: np.random.Generator) -> np.ndarray:
    delta = np.concatenate(
        [rng.uniform(-POSE_DELTA_POS, POSE_DELTA_POS, 3), rng.uniform(-POSE_DELTA_ANG, POSE_DELTA_ANG, 3)]
    )
    return design.home_pose + delta


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniformly random rotation from a random unit quaternion."""
    v = rng.normal(size=4)
    return pin.Quaternion(*(v / np.linalg.norm(v))).toRotationMatrix()


def all_links(ydf: yourdfpy.URDF) -> list[str]:
    return [link.name for link in ydf.robot.links]


# ---------------------------------------------------------------------------------------------- 1. text
def test_golden_file_matches_generator(xml: str) -> None:
    committed = GOLDEN_URDF.read_bytes()
    assert xml.encode("utf-8") == committed, (
        f"{GOLDEN_URDF} is stale or the generator changed: regenerate it with `python -m hexapod_pin.description.urdf` "
        "and review the diff"
    )


def test_output_is_deterministic(design: HexapodDesign) -> None:
    assert urdf_string(design) == urdf_string(design)
    assert urdf_string(design, moving_base=True) == urdf_string(design, moving_base=True)
    # A fresh but equal design gives the same text too (no dependence on object identity or caches).
    assert urdf_string(HexapodDesign.default()) == urdf_string(design)


def test_moving_base_only_changes_base_joint(design: HexapodDesign) -> None:
    fixed = urdf_string(design).splitlines()
    moving = urdf_string(design, moving_base=True).splitlines()
    diff = [(a, b) for a, b in zip(fixed, moving, strict=True) if a != b]
    assert len(fixed) == len(moving)
    assert diff == [('  <joint name="base_joint" type="fixed">', '  <joint name="base_joint" type="floating">')]


# ---------------------------------------------------------------------------------------------- 2. parsing
def test_yourdfpy_loads_and_validates(ydf: yourdfpy.URDF) -> None:
    assert ydf.validate() is True
    expected_actuated = [f"leg{i}_{j}" for i in LEGS for j in ("u1", "u2", "prismatic")] + ["platform_joint"]
    assert ydf.actuated_joint_names == expected_actuated
    # 18 leg coordinates + 6 counted for the floating platform (yourdfpy's convention).
    assert ydf.num_dofs == 24


def test_yourdfpy_loads_moving_base(tmp_path: Path, design: HexapodDesign) -> None:
    path = hurdf.write_urdf(design, tmp_path / "sub" / "moving.urdf", moving_base=True)
    u = yourdfpy.URDF.load(str(path))
    assert u.validate() is True
    assert u.joint_map["base_joint"].type == "floating"
    assert u.num_dofs == 30


@pytest.mark.parametrize(("moving_base", "nq", "nv"), [(False, 25, 24), (True, 32, 30)])
def test_pinocchio_dimensions(design: HexapodDesign, moving_base: bool, nq: int, nv: int) -> None:
    m = pin.buildModelFromXML(urdf_string(design, moving_base=moving_base), mimic=True)
    assert (m.nq, m.nv) == (nq, nv)
    # universe + 6 x (u1, u2, prismatic, spindle) + platform [+ base]
    assert m.njoints == 1 + 24 + 1 + int(moving_base)
    if moving_base:
        assert m.joints[joint_id(m, "base_joint")].shortname() == "JointModelFreeFlyer"
        assert m.parents[joint_id(m, "base_joint")] == 0
        for i in LEGS:
            assert m.parents[joint_id(m, f"leg{i}_u1")] == joint_id(m, "base_joint")
    else:
        assert not m.existJointName("base_joint")  # a fixed joint is merged into the universe


def test_pinocchio_joint_types_and_tree(model: pin.Model) -> None:
    types = {model.names[j]: model.joints[j].shortname() for j in range(1, model.njoints)}
    expected = {"platform_joint": "JointModelFreeFlyer"}
    for i in LEGS:
        expected |= {
            f"leg{i}_u1": "JointModelRX",
            f"leg{i}_u2": "JointModelRY",
            f"leg{i}_prismatic": "JointModelPZ",
            f"leg{i}_spindle": "JointModelMimic",
        }
    assert types == expected
    parent = {model.names[j]: model.names[model.parents[j]] for j in range(1, model.njoints)}
    assert parent["platform_joint"] == "universe"
    for i in LEGS:
        assert parent[f"leg{i}_u1"] == "universe"
        assert parent[f"leg{i}_u2"] == f"leg{i}_u1"
        assert parent[f"leg{i}_prismatic"] == f"leg{i}_u2"
        assert parent[f"leg{i}_spindle"] == f"leg{i}_u2"


def test_pinocchio_joint_limits(model: pin.Model, design: HexapodDesign) -> None:
    ul = design.u_joint_limit
    for i in LEGS:
        for name, lo, hi in (
            (f"leg{i}_u1", -ul, ul),
            (f"leg{i}_u2", -ul, ul),
            (f"leg{i}_prismatic", design.leg_length_min, design.leg_length_max),
        ):
            k = model.idx_qs[joint_id(model, name)]
            assert (model.lowerPositionLimit[k], model.upperPositionLimit[k]) == (lo, hi), name
        kv = model.idx_vs[joint_id(model, f"leg{i}_prismatic")]
        assert model.velocityLimit[kv] == pytest.approx(design.motor_speed_max * design.pitch, rel=LIMIT_RTOL)
        assert model.effortLimit[kv] == pytest.approx(design.motor_torque_peak / design.pitch, rel=LIMIT_RTOL)


def test_spindle_mimic_parameters(model: pin.Model, design: HexapodDesign) -> None:
    """Each spindle mimics its own leg's prismatic joint with phi = (b - b_min) / P."""
    P = design.pitch
    for i in LEGS:
        mimic = model.joints[joint_id(model, f"leg{i}_spindle")].extract()
        assert isinstance(mimic, pin.JointModelMimic)
        # Written with shortest round-trip repr, so the parsed doubles are the generator's doubles.
        assert mimic.scaling == 1.0 / P
        assert mimic.offset == -design.leg_length_min / P
        # The leader is this leg's prismatic joint: the mimic reads its configuration and velocity slots and
        # adds no coordinate of its own (nq = nv = 0 in Pinocchio 4.1).
        leader = model.joints[joint_id(model, f"leg{i}_prismatic")]
        assert (mimic.idx_q, mimic.idx_v) == (leader.idx_q, leader.idx_v)
        assert (mimic.nq, mimic.nv) == (0, 0)


# ---------------------------------------------------------------------------------------------- 3. frames
def test_leg_frames_yourdfpy_equal_pinocchio(model: pin.Model, ydf: yourdfpy.URDF, design: HexapodDesign, rng):
    """All links except the platform side at random leg configurations; platform free-flyer at identity.

    yourdfpy keeps the floating ``platform_joint`` at its origin (identity), so Pinocchio's platform is set to
    identity too and the platform-side frames are included in the comparison.

    Caveat: yourdfpy's scene graph (trimesh) drops edge transforms within 1e-8 of identity when chaining and
    skips updates smaller than 1e-8, so it cannot resolve sub-1e-8 effects of a joint near zero; the random
    configurations keep every joint far from zero, and the URDF's fixed joints are exactly identity.
    """
    links = all_links(ydf)
    assert set(links) >= {f"leg{i}_{k}" for i in LEGS for k in LEG_LINKS} | set(PLATFORM_LINKS)
    worst = (0.0, 0.0)
    for _ in range(N_CONFIGS):
        cfg = random_leg_config(design, rng)
        ydf.update_cfg(cfg)
        data = pin_frames(model, pin_config(model, cfg))
        for link in links:
            pos, rot = se3_errors(ydf.get_transform(link, "world"), oMf(model, data, link))
            assert pos <= FRAME_POS_TOL, f"{link}: position differs by {pos:.3g} m"
            assert rot <= FRAME_ROT_TOL, f"{link}: rotation differs by {rot:.3g}"
            worst = (max(worst[0], pos), max(worst[1], rot))
    print(f"max frame error yourdfpy vs Pinocchio: {worst[0]:.3g} m, rotation {worst[1]:.3g}")


def test_platform_frames_relative(model: pin.Model, ydf: yourdfpy.URDF, design: HexapodDesign, rng) -> None:
    """With a random platform pose in Pinocchio, the platform-side frames relative to the platform agree."""
    ydf.update_cfg(random_leg_config(design, rng))
    for _ in range(N_CONFIGS):
        q_ff = platform_q(rng.uniform(-1.0, 1.0, 3), random_rotation(rng))
        data = pin_frames(model, pin_config(model, {}, platform=q_ff))
        T_platform = oMf(model, data, "platform")
        np.testing.assert_allclose(T_platform[:3, 3], q_ff[:3], rtol=0, atol=FRAME_POS_TOL)
        for link in PLATFORM_LINKS:
            rel_pin = np.linalg.solve(T_platform, oMf(model, data, link))
            rel_ydf = ydf.get_transform(link, "platform")
            pos, rot = se3_errors(rel_ydf, rel_pin)
            assert pos <= FRAME_POS_TOL, f"{link}: position differs by {pos:.3g} m"
            assert rot <= FRAME_ROT_TOL, f"{link}: rotation differs by {rot:.3g}"


def test_spindle_follows_mimic_in_both_libraries(model: pin.Model, ydf: yourdfpy.URDF, design: HexapodDesign, rng):
    """The spindle frame is the support frame rotated about z by (b_i - b_min) / P of its OWN leg.

    Each leg gets a different length, so a mimic reading the wrong leader (yourdfpy indexes its leader by
    actuated-joint position) would be caught.
    """
    for _ in range(N_CONFIGS):
        cfg = random_leg_config(design, rng)
        ydf.update_cfg(cfg)
        data = pin_frames(model, pin_config(model, cfg))
        for i in LEGS:
            phi = (cfg[f"leg{i}_prismatic"] - design.leg_length_min) / design.pitch
            expected = rot_z(phi)
            R_pin = oMf(model, data, f"leg{i}_support")[:3, :3].T @ oMf(model, data, f"leg{i}_spindle")[:3, :3]
            T_ydf = ydf.get_transform(f"leg{i}_spindle", f"leg{i}_support")
            np.testing.assert_allclose(R_pin, expected, rtol=0, atol=SPINDLE_ANGLE_TOL, err_msg=f"Pinocchio leg {i}")
            np.testing.assert_allclose(T_ydf[:3, :3], expected, rtol=0, atol=SPINDLE_ANGLE_TOL, err_msg=f"yourdfpy {i}")
            # Pure rotation: the spindle's origin stays at the U-joint centre.
            np.testing.assert_allclose(T_ydf[:3, 3], 0.0, rtol=0, atol=FRAME_POS_TOL)
            sp = oMf(model, data, f"leg{i}_spindle")[:3, 3]
            np.testing.assert_allclose(sp, oMf(model, data, f"leg{i}_support")[:3, 3], rtol=0, atol=FRAME_POS_TOL)


def test_cylinder_translates_by_leg_length(model: pin.Model, design: HexapodDesign, rng) -> None:
    """{C_i} is {L_i} moved by b_i along its z axis; the tip coincides with the cylinder frame."""
    cfg = random_leg_config(design, rng)
    data = pin_frames(model, pin_config(model, cfg))
    for i in LEGS:
        L = oMf(model, data, f"leg{i}_support")
        C = oMf(model, data, f"leg{i}_cylinder")
        np.testing.assert_allclose(C[:3, :3], L[:3, :3], rtol=0, atol=FRAME_ROT_TOL)
        expected = L[:3, 3] + cfg[f"leg{i}_prismatic"] * L[:3, 2]
        np.testing.assert_allclose(C[:3, 3], expected, rtol=0, atol=FRAME_POS_TOL)
        np.testing.assert_allclose(oMf(model, data, f"leg{i}_tip"), C, rtol=0, atol=FRAME_POS_TOL)


def test_moving_base_model_carries_the_legs(design: HexapodDesign, model: pin.Model, rng) -> None:
    """Moving the base free-flyer moves every leg frame rigidly; at identity it equals the fixed-base model."""
    moving = pin.buildModelFromXML(urdf_string(design, moving_base=True), mimic=True)
    cfg = random_leg_config(design, rng)
    q_base = platform_q(rng.uniform(-0.1, 0.1, 3), random_rotation(rng))
    T_base = pin.XYZQUATToSE3(q_base).homogeneous
    d_fixed = pin_frames(model, pin_config(model, cfg))
    d_moving = pin_frames(moving, pin_config(moving, cfg, base=q_base))
    for i in LEGS:
        for k in LEG_LINKS:
            link = f"leg{i}_{k}"
            pos, rot = se3_errors(oMf(moving, d_moving, link), T_base @ oMf(model, d_fixed, link))
            assert pos <= FRAME_POS_TOL and rot <= FRAME_ROT_TOL, f"{link}: {pos:.3g} m, {rot:.3g}"


# ---------------------------------------------------------------------------------------------- 4. anchors
def test_u_joint_placements(model: pin.Model, design: HexapodDesign) -> None:
    data = pin_frames(model, pin.neutral(model))
    for i in LEGS:
        j = joint_id(model, f"leg{i}_u1")
        M = model.jointPlacements[j]
        np.testing.assert_allclose(M.translation, design.base_anchors[i], rtol=0, atol=ANCHOR_TOL)
        np.testing.assert_allclose(M.rotation, design.u_joint_rotations[i], rtol=0, atol=ANCHOR_TOL)
        # The second U-joint axis sits at the same centre with no extra rotation.
        M2 = model.jointPlacements[joint_id(model, f"leg{i}_u2")]
        np.testing.assert_allclose(M2.homogeneous, np.eye(4), rtol=0, atol=ANCHOR_TOL)
        # The frame of the same name, at the neutral configuration.
        Mf = data.oMf[model.getFrameId(f"leg{i}_u1", pin.JOINT)]
        np.testing.assert_allclose(Mf.translation, design.base_anchors[i], rtol=0, atol=ANCHOR_TOL)
        np.testing.assert_allclose(Mf.rotation, design.u_joint_rotations[i], rtol=0, atol=ANCHOR_TOL)


def test_anchor_frames_on_platform(model: pin.Model, design: HexapodDesign) -> None:
    platform = joint_id(model, "platform_joint")
    for i in LEGS:
        f = model.frames[body_frame(model, f"leg{i}_anchor")]
        assert f.parentJoint == platform
        np.testing.assert_allclose(f.placement.translation, design.platform_anchors[i], rtol=0, atol=ANCHOR_TOL)
        np.testing.assert_allclose(f.placement.rotation, np.eye(3), rtol=0, atol=ANCHOR_TOL)
        tip = model.frames[body_frame(model, f"leg{i}_tip")]
        assert tip.parentJoint == joint_id(model, f"leg{i}_prismatic")
        np.testing.assert_allclose(tip.placement.homogeneous, np.eye(4), rtol=0, atol=ANCHOR_TOL)


def test_u_joint_axes_at_home_point_along_the_legs(model: pin.Model, design: HexapodDesign) -> None:
    """At zero U-joint angles the support z axis is the home leg direction and x is horizontal."""
    data = pin_frames(model, pin.neutral(model))
    for i in LEGS:
        R = oMf(model, data, f"leg{i}_support")[:3, :3]
        d = design.home_leg_vectors[i] / design.home_leg_lengths[i]
        np.testing.assert_allclose(R[:, 2], d, rtol=0, atol=UNIT_VECTOR_TOL)
        assert abs(R[2, 0]) <= UNIT_VECTOR_TOL


# ---------------------------------------------------------------------------------------------- 5. kinematics
def ik_configuration(model: pin.Model, design: HexapodDesign, pose: np.ndarray):
    """Pinocchio ``q`` from :func:`inverse_kinematics` and the platform pose; also returns the IK result."""
    k = inverse_kinematics(design, pose)
    legs = {}
    for i in LEGS:
        legs[f"leg{i}_u1"] = float(k.u_joint_angles[i, 0])
        legs[f"leg{i}_u2"] = float(k.u_joint_angles[i, 1])
        legs[f"leg{i}_prismatic"] = float(k.b[i])
    R = hexapod_pin.rotation_matrix(pose[3:])
    return pin_config(model, legs, platform=platform_q(pose[:3], R)), k


def test_ik_closes_the_loops(model: pin.Model, design: HexapodDesign, rng) -> None:
    """The key check: the IK's joint angles put every leg tip on its platform anchor."""
    worst_gap = worst_axis = worst_phi = 0.0
    for n in range(N_POSES):
        pose = design.home_pose if n == 0 else random_pose_near_home(design, rng)
        q, k = ik_configuration(model, design, pose)
        data = pin_frames(model, q)
        R_IM = hexapod_pin.rotation_matrix(pose[3:])
        np.testing.assert_allclose(oMf(model, data, "platform")[:3, :3], R_IM, rtol=0, atol=FRAME_ROT_TOL)
        for i in LEGS:
            tip = oMf(model, data, f"leg{i}_tip")[:3, 3]
            anchor = oMf(model, data, f"leg{i}_anchor")[:3, 3]
            gap = float(np.linalg.norm(tip - anchor))
            assert gap <= LOOP_CLOSURE_TOL, f"pose {pose}, leg {i}: tip is {gap:.3g} m from the anchor"
            np.testing.assert_allclose(anchor, k.platform_points[i], rtol=0, atol=LOOP_CLOSURE_TOL)
            L = oMf(model, data, f"leg{i}_support")
            axis_err = float(np.max(np.abs(L[:3, 2] - k.unit_vectors[i])))
            assert axis_err <= UNIT_VECTOR_TOL, f"leg {i}: support z differs from e_b by {axis_err:.3g}"
            np.testing.assert_allclose(L[:3, 3], k.base_points[i], rtol=0, atol=LOOP_CLOSURE_TOL)
            # The spindle turns by the IK's spindle angle.
            R_rel = L[:3, :3].T @ oMf(model, data, f"leg{i}_spindle")[:3, :3]
            phi_err = float(np.max(np.abs(R_rel - rot_z(float(k.spindle_angles[i])))))
            assert phi_err <= SPINDLE_ANGLE_TOL, f"leg {i}: spindle rotation off by {phi_err:.3g}"
            worst_gap, worst_axis, worst_phi = max(worst_gap, gap), max(worst_axis, axis_err), max(worst_phi, phi_err)
        # The IK must stay within the URDF's joint limits near home (otherwise the check is meaningless).
        assert np.all(q[:18] >= model.lowerPositionLimit[:18]) and np.all(q[:18] <= model.upperPositionLimit[:18])
    print(f"max loop gap {worst_gap:.3g} m, support-axis error {worst_axis:.3g}, spindle error {worst_phi:.3g}")


def test_wrong_ik_angles_open_the_loops(model: pin.Model, design: HexapodDesign) -> None:
    """Sanity of the loop check: swapping the two U-joint angles (a plausible convention slip) opens them."""
    q, _ = ik_configuration(model, design, design.home_pose + np.array([0.02, -0.01, 0.0, 0.03, -0.02, 0.01]))
    for i in LEGS:
        a, b = model.idx_qs[joint_id(model, f"leg{i}_u1")], model.idx_qs[joint_id(model, f"leg{i}_u2")]
        q[a], q[b] = q[b], q[a]
    data = pin_frames(model, q)
    gaps = [
        np.linalg.norm(oMf(model, data, f"leg{i}_tip")[:3, 3] - oMf(model, data, f"leg{i}_anchor")[:3, 3]) for i in LEGS
    ]
    assert max(gaps) > WRONG_CONVENTION_MIN_GAP


# ---------------------------------------------------------------------------------------------- 6. inertia
def design_body_of(design: HexapodDesign, link: str) -> hexapod_pin.RigidBody | None:
    """The design's RigidBody of a link (``platform``, ``payload``, ``leg{i}_<body>``), None if massless."""
    kind = link.split("_", 1)[1] if link.startswith("leg") else link
    return getattr(design, kind) if kind in ("support", "spindle", "cylinder", "platform", "payload") else None


def test_total_mass(model: pin.Model, design: HexapodDesign) -> None:
    total = sum(model.inertias[j].mass for j in range(model.njoints))
    assert total == pytest.approx(design.moving_mass, rel=MASS_RTOL)
    assert pin.computeTotalMass(model) == pytest.approx(design.moving_mass, rel=MASS_RTOL)
    expected = 6 * (design.support.mass + design.spindle.mass + design.cylinder.mass)
    expected += design.platform.mass + design.payload.mass
    assert total == pytest.approx(expected, rel=MASS_RTOL)


def test_yourdfpy_inertials_match_design(ydf: yourdfpy.URDF, design: HexapodDesign) -> None:
    """Masses, centres of gravity and inertia tensors survive the text exactly (shortest round-trip repr)."""
    massless = []
    for link in all_links(ydf):
        body = design_body_of(design, link)
        inertial = ydf.link_map[link].inertial
        if body is None:
            assert inertial is None, f"{link} should be massless"
            massless.append(link)
            continue
        assert inertial is not None, f"{link} has no <inertial>"
        assert inertial.mass == body.mass, link
        assert np.array_equal(inertial.origin[:3, 3], body.com), link
        assert np.array_equal(inertial.origin[:3, :3], np.eye(3)), link
        assert np.array_equal(inertial.inertia, body.inertia), link
    assert sorted(massless) == sorted(
        ["world", "base", *(f"leg{i}_{k}" for i in LEGS for k in ("cross", "tip", "anchor"))]
    )


def test_pinocchio_joint_inertias(model: pin.Model, design: HexapodDesign) -> None:
    """Each joint body carries the design's bodies (about its joint frame); the platform joint carries two."""

    def inertia(body) -> pin.Inertia:
        return pin.Inertia(body.mass, body.com, body.inertia)

    expected = {"platform_joint": inertia(design.platform) + inertia(design.payload)}
    for i in LEGS:
        expected |= {
            f"leg{i}_u1": pin.Inertia.Zero(),
            f"leg{i}_u2": inertia(design.support),
            f"leg{i}_prismatic": inertia(design.cylinder),
            f"leg{i}_spindle": inertia(design.spindle),
        }
    for name, want in expected.items():
        got = model.inertias[joint_id(model, name)]
        np.testing.assert_allclose(got.matrix(), want.matrix(), rtol=0, atol=INERTIA_ATOL, err_msg=name)


# ---------------------------------------------------------------------------------------------- 7. CLI
def test_main_writes_default(tmp_path: Path, design: HexapodDesign, capsys) -> None:
    out = tmp_path / "nested" / "x.urdf"
    assert hurdf.main(["-o", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == urdf_string(design)
    assert str(out) in capsys.readouterr().out
    assert not (tmp_path / "nested" / "reference_design.toml").exists()


def test_main_moving_base(tmp_path: Path, design: HexapodDesign) -> None:
    out = tmp_path / "m.urdf"
    assert hurdf.main(["--moving-base", "-o", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == urdf_string(design, moving_base=True)


def test_main_with_design_file(tmp_path: Path, design: HexapodDesign) -> None:
    out = tmp_path / "from_toml.urdf"
    assert hurdf.main(["--design", str(REFERENCE_TOML), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert text == urdf_string(load_design(REFERENCE_TOML))
    # The committed design file is the reference design, so the URDF is the committed one.
    assert text == GOLDEN_URDF.read_text(encoding="utf-8")


def test_main_with_modified_design(tmp_path: Path, design: HexapodDesign) -> None:
    """A design file really drives the output (not silently replaced by the default)."""
    toml = REFERENCE_TOML.read_text(encoding="utf-8").replace("length_min_m = 0.58", "length_min_m = 0.57")
    assert "length_min_m = 0.57" in toml
    path = tmp_path / "d.toml"
    path.write_text(toml, encoding="utf-8")
    out = tmp_path / "d.urdf"
    assert hurdf.main(["--design", str(path), "-o", str(out)]) == 0
    m = pin.buildModelFromXML(out.read_text(encoding="utf-8"), mimic=True)
    k = m.idx_qs[joint_id(m, "leg0_prismatic")]
    assert m.lowerPositionLimit[k] == 0.57
    assert m.joints[joint_id(m, "leg0_spindle")].extract().offset == -0.57 / design.pitch


# ---------------------------------------------------------------------------------------------- 8. RPY
def test_matrix_to_rpy_agrees_with_pinocchio(rng) -> None:
    checked = 0
    for _ in range(N_ROTATIONS):
        R = random_rotation(rng)
        rpy = matrix_to_rpy(R)
        if abs(abs(rpy[1]) - math.pi / 2) < GIMBAL_MARGIN:
            continue
        np.testing.assert_allclose(rpy, pin.rpy.matrixToRpy(R), rtol=0, atol=RPY_TOL)
        np.testing.assert_allclose(pin.rpy.rpyToMatrix(*rpy), R, rtol=0, atol=RPY_TOL)
        checked += 1
    assert checked > N_ROTATIONS // 2


def test_rpy_round_trip_from_angles(rng) -> None:
    for _ in range(N_ROTATIONS):
        rpy = rng.uniform(
            [-math.pi, -math.pi / 2 + GIMBAL_MARGIN, -math.pi], [math.pi, math.pi / 2 - GIMBAL_MARGIN, math.pi]
        )
        np.testing.assert_allclose(matrix_to_rpy(pin.rpy.rpyToMatrix(*rpy)), rpy, rtol=0, atol=RPY_TOL)


def test_matrix_to_rpy_conventions() -> None:
    """URDF's R = Rz(y) Ry(p) Rx(r) on single-axis rotations and the u-joint mounting frames."""
    a = 0.7
    np.testing.assert_allclose(matrix_to_rpy(pin.utils.rotate("x", a)), [a, 0, 0], rtol=0, atol=RPY_TOL)
    np.testing.assert_allclose(matrix_to_rpy(pin.utils.rotate("y", a)), [0, a, 0], rtol=0, atol=RPY_TOL)
    np.testing.assert_allclose(matrix_to_rpy(pin.utils.rotate("z", a)), [0, 0, a], rtol=0, atol=RPY_TOL)
    for R in HexapodDesign.default().u_joint_rotations:
        np.testing.assert_allclose(pin.rpy.rpyToMatrix(*matrix_to_rpy(R)), R, rtol=0, atol=RPY_TOL)


# ------------------------------------------------------------------------------------------ untrusted text (issue 11)
@pytest.mark.parametrize(
    "text", ["a--b", "-->", "-", "a-", "---", "\x00\x7f\x85\ufffe\uffff", '"\\', "é\U0001f916", ""]
)
def test_comment_literal_is_comment_safe_and_decodes_back(text):
    import json
    import xml.etree.ElementTree as ET

    lit = hurdf.comment_literal(text)
    assert "--" not in lit and not lit.endswith("-")
    assert json.loads(lit) == text
    ET.fromstring(f"<!-- {lit} --><r/>")  # strict parser: well-formed


def test_robot_name_is_escaped_or_refused():
    import xml.etree.ElementTree as ET

    d = HexapodDesign.default()
    name = '"><link name="x"/><robot name=\'&amp;\n'
    root = ET.fromstring(urdf_string(d, robot_name=name))
    assert root.get("name") == name and len(root.findall("link")) == len(ET.fromstring(urdf_string(d)).findall("link"))
    for bad in ("a\x00b", None, 3):
        with pytest.raises(hexapod_pin.InputError, match="robot_name"):
            urdf_string(d, robot_name=bad)
