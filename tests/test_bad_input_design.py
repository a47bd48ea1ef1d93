"""Bad input to the designs, the bodies and the files the package writes (issue 11): each case a package error
naming the argument, with its builtin; written files untouched on failure."""

from __future__ import annotations

import math
import os
import re
import sys

import numpy as np
import pytest

import hexapod_pin as hp
from hexapod_pin.design.hexapod import MASS_RANGE, MAX_INERTIA, MAX_LENGTH
from hexapod_pin.errors import DesignError, InputTypeError, OutputFileError, ResultFileError

D = hp.HexapodDesign.default()
DATA = {
    f: getattr(D, f)
    for f in (
        "leg_length_min",
        "leg_length_max",
        "u_joint_limit",
        "spherical_joint_limit",
        "screw_lead",
        "support",
        "spindle",
        "cylinder",
        "platform",
        "payload",
        "motor_torque_continuous",
        "motor_torque_peak",
        "motor_speed_max",
        "max_condition_number",
    )
}
SYM = dict(base_radius=0.5, platform_radius=0.3, base_pair_angle=0.2, platform_pair_angle=0.2, height=0.75)


def _raises_naming(fn, field: str, builtin: type = ValueError) -> DesignError:
    with pytest.raises(DesignError) as info:
        fn()
    assert isinstance(info.value, builtin)
    assert field in str(info.value), str(info.value)
    return info.value


# ------------------------------------------------------------------------------------------------ design fields
@pytest.mark.parametrize(
    "changes, field",
    [
        ({"u_joint_limit": np.complex128(0.5 + 0.5j)}, "u_joint_limit"),
        ({"leg_length_min": np.complex128(0.5 + 0.5j)}, "leg_length_min"),
        ({"base_anchors": D.base_anchors + 0.5j}, "base_anchors"),
        ({"leg_length_min": 10**400}, "leg_length_min"),
        ({"home_pose": [10**400] * 6}, "home_pose"),
        ({"motor_speed_max": "300"}, "motor_speed_max"),
        ({"motor_speed_max": True}, "motor_speed_max"),
        ({"platform_anchors": D.platform_anchors * 1e200}, "platform_anchors"),
        ({"leg_length_max": 2 * MAX_LENGTH}, "leg_length_max"),
        ({"home_pose": D.home_pose + [0, 0, 2 * MAX_LENGTH, 0, 0, 0]}, "home_pose"),
    ],
)
def test_design_refuses_complex_huge_and_text_values(changes: dict, field: str) -> None:
    _raises_naming(lambda: D.replace(**changes), field)


def test_replace_names_the_change_that_broke_the_home_pose() -> None:
    err = _raises_naming(lambda: D.replace(leg_length_max=0.7388), "leg_length_max")
    assert err.field == "home_pose" and "leg 0 length" in str(err)


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"platform_pair_angle": "nan"}, "platform_pair_angle"),
        ({"height": 1e308, "base_radius": -math.inf}, "base_radius"),
        ({"base_radius": 1e200}, "base_radius"),
        ({"base_radius": 0.5 + 0.5j}, "base_radius"),
        ({"base_anchor_z": 0.5 + 0.5j}, "base_anchor_z"),
        ({"platform_radius": -(10**400)}, "platform_radius"),
        ({"height": -0.75}, "height"),
        ({"base_pair_angle": 7.0}, "base_pair_angle"),
    ],
)
def test_symmetric_checks_each_argument_up_front(kw: dict, field: str) -> None:
    _raises_naming(lambda: hp.HexapodDesign.symmetric(**{**SYM, **kw}, **DATA), field)


def test_symmetric_names_its_arguments_when_the_layout_is_invalid() -> None:
    """A valid set of arguments whose layout puts the home pose outside the stroke: the error names the layout."""
    err = _raises_naming(lambda: hp.HexapodDesign.symmetric(**{**SYM, "height": 0.95}, **DATA), "height")
    assert err.field == "home_pose" and "base_radius = 0.5" in str(err)


def test_symmetric_still_builds_a_valid_design() -> None:
    d = hp.HexapodDesign.symmetric(**SYM, **DATA)
    assert np.all(np.isfinite(d.home_leg_lengths))


# ------------------------------------------------------------------------------------------------ bodies
@pytest.mark.parametrize(
    "kw, field",
    [
        ({"mass": 1e200}, "body.mass"),
        ({"mass": 2 * MASS_RANGE[1]}, "body.mass"),
        ({"mass": MASS_RANGE[0] / 10}, "body.mass"),
        ({"mass": np.complex128(1.0 + 1.0j)}, "body.mass"),
        ({"com": [10**400, 0, 0]}, "body.com"),
        ({"com": [2 * MAX_LENGTH, 0, 0]}, "body.com"),
        ({"inertia": np.eye(3) * 2 * MAX_INERTIA}, "body.inertia"),
    ],
)
def test_body_values_are_bounded(kw: dict, field: str) -> None:
    args = {"mass": 1.0, "com": [0.0, 0.0, 0.0], "inertia": np.eye(3), **kw}
    _raises_naming(lambda: hp.RigidBody(**args), field)


def test_largest_accepted_body_has_a_finite_inertia_about_the_origin() -> None:
    body = hp.RigidBody(MASS_RANGE[1], [MAX_LENGTH] * 3, np.eye(3) * MAX_INERTIA)
    assert np.all(np.isfinite(body.inertia_about_origin()))


def test_huge_platform_mass_is_refused_instead_of_a_nan_mass_matrix() -> None:
    """masses*1e200 (platform and payload) used to be accepted; its mass matrix was NaN."""
    p = D.platform
    _raises_naming(lambda: hp.RigidBody(p.mass * 1e200, p.com, p.inertia * 1e200), "body.mass")


def _scaled(name: str, mass: float) -> hp.RigidBody:
    b = getattr(D, name)
    return hp.RigidBody(mass, b.com, b.inertia * (mass / b.mass))


@pytest.mark.parametrize("legs_mass, top_mass", [(MASS_RANGE[0], None), (None, MASS_RANGE[1] / 2)])
def test_accepted_extreme_masses_give_finite_dynamics(legs_mass, top_mass) -> None:
    changes = {}
    if legs_mass is not None:
        changes.update({k: _scaled(k, legs_mass) for k in ("support", "spindle", "cylinder")})
    if top_mass is not None:
        changes.update({k: _scaled(k, top_mass) for k in ("platform", "payload")})
    d = D.replace(**changes)
    for spindle in ("mimic", "helical"):
        model = hp.HexapodModel(d, spindle=spindle)
        assert np.all(np.isfinite(hp.mass_matrix(model, d.home_pose, check_workspace=False)))
        z = np.zeros(6)
        assert np.all(np.isfinite(hp.InternalModel(d, spindle=spindle).servo_moments(d.home_pose, z, z)))


# ------------------------------------------------------------------------------------------------ files
def test_save_design_refuses_a_non_design_and_a_non_path(tmp_path) -> None:
    with pytest.raises(InputTypeError, match=r"\bdesign\b"):
        hp.save_design(1.0, tmp_path / "d.toml")
    for path in (None, 1.0):
        with pytest.raises(InputTypeError, match=r"\bpath\b"):
            hp.save_design(D, path)


def test_failed_design_write_names_the_path_and_is_an_os_error(tmp_path) -> None:
    blocker = tmp_path / "file.toml"
    blocker.write_text("old")
    for target in (tmp_path, blocker / "d.toml"):
        with pytest.raises(OutputFileError) as info:
            hp.save_design(D, target)
        assert isinstance(info.value, OSError) and str(target) in str(info.value)
    assert blocker.read_text() == "old"


@pytest.mark.skipif(sys.platform == "win32" or os.geteuid() == 0, reason="root ignores file permissions")
def test_failed_write_without_permission_leaves_the_old_file(tmp_path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    target = folder / "d.toml"
    target.write_text("old")
    folder.chmod(0o500)
    try:
        with pytest.raises(OutputFileError, match="no permission"):
            hp.save_design(D, target)
    finally:
        folder.chmod(0o700)
    assert target.read_text() == "old"


@pytest.fixture(scope="module")
def result() -> hp.SimulationResult:
    return hp.simulate(hp.Plant(D, dt=1e-3), None, duration=0.003)


def test_result_save_and_load_refuse_none(result) -> None:
    with pytest.raises(InputTypeError, match=r"\bpath\b"):
        result.save(None)
    with pytest.raises(InputTypeError, match=r"\bpath\b"):
        hp.SimulationResult.load(None)


def test_result_save_under_a_file_is_an_output_file_error(result, tmp_path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputFileError, match=re.escape(os.path.join("f", "r.npz"))):
        result.save(tmp_path / "f" / "r.npz")


@pytest.mark.parametrize("name, value", [("pose", np.nan), ("energy", np.inf), ("t", -np.inf)])
def test_result_file_with_non_finite_values_is_refused(result, tmp_path, name: str, value: float) -> None:
    arrays = {k: np.array(getattr(result, k)) for k in hp.SimulationResult._ARRAYS}
    arrays[name][-1] = value
    path = tmp_path / "r.npz"
    np.savez(path, **arrays, events="[]", info="{}")
    with pytest.raises(ResultFileError, match=rf"{name}: non-finite"):
        hp.SimulationResult.load(path)


# ------------------------------------------------------------------------------------------------ rotations
def test_rotations_refuse_integers_beyond_the_float_range() -> None:
    with pytest.raises(hp.InputError, match=r"\bangles\b"):
        hp.rotation_matrix([10**400, 0, 0])
    with pytest.raises(hp.InputError, match=r"\bR\b"):
        hp.cardan_angles([[10**400, 0, 0], [0, 1, 0], [0, 0, 1]])
