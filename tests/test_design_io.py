"""Design files (TOML): exact round trips, the committed reference file, unit alternatives and clear errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hexapod_pin import DesignError, HexapodDesign, HexapodError, RigidBody, load_design, save_design
from hexapod_pin.design.files import design_from_dict, design_to_toml

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

#: A unit conversion (deg -> rad, rpm -> rad/s) done with another operation order: a few ulp, relative.
CONVERSION_RTOL = 1e-15

REFERENCE_FILE = Path(__file__).resolve().parents[1] / "urdf" / "reference_design.toml"
DEFAULT_TEXT = design_to_toml(HexapodDesign.default())


def _edit(old: str, new: str, text: str = DEFAULT_TEXT) -> str:
    """``text`` with the one occurrence of ``old`` replaced (fails loudly if the edit would not apply)."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def _write(tmp_path: Path, text: str, name: str = "design.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _load_error(path: Path) -> DesignError:
    with pytest.raises(DesignError) as info:
        load_design(path)
    err = info.value
    assert isinstance(err, ValueError)
    assert isinstance(err, HexapodError)
    return err


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _random_body(rng: np.random.Generator, like: RigidBody, axisymmetric: bool = False) -> RigidBody:
    """``like`` with every number perturbed by a random amount (full double precision)."""
    mass = like.mass * rng.uniform(0.8, 1.2)
    # Perturb the second moments of the mass distribution: the moments stay physical (triangle inequality).
    i_xx, i_yy, i_zz = np.diag(like.inertia)
    second = 0.5 * np.array([i_yy + i_zz - i_xx, i_xx + i_zz - i_yy, i_xx + i_yy - i_zz]) * rng.uniform(0.9, 1.1, 3)
    moments = second.sum() - second
    if axisymmetric:
        moments[1] = moments[0]
        return RigidBody(mass, [0.0, 0.0, like.com[2] + rng.uniform(-0.05, 0.05)], np.diag(moments))
    R = _random_rotation(rng)
    inertia = R @ np.diag(moments) @ R.T
    return RigidBody(mass, like.com + rng.uniform(-0.05, 0.05, 3), 0.5 * (inertia + inertia.T))


def _perturbed_design(seed: int = 3) -> HexapodDesign:
    """A general design in which no number is a short decimal, so the file must carry every digit."""
    d = HexapodDesign.default()
    rng = np.random.default_rng(seed)
    return d.replace(
        name='général "6-6" \\ test',
        base_anchors=d.base_anchors + rng.uniform(-0.03, 0.03, (6, 3)),
        platform_anchors=d.platform_anchors + rng.uniform(-0.03, 0.03, (6, 3)),
        home_pose=d.home_pose + np.r_[rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.05, 0.05, 3)],
        leg_length_min=d.leg_length_min * rng.uniform(0.95, 1.0),
        leg_length_max=d.leg_length_max * rng.uniform(1.0, 1.05),
        u_joint_limit=d.u_joint_limit * rng.uniform(0.9, 1.1),
        spherical_joint_limit=d.spherical_joint_limit * rng.uniform(0.9, 1.1),
        screw_lead=d.screw_lead * rng.uniform(0.9, 1.1),
        support=_random_body(rng, d.support),
        spindle=_random_body(rng, d.spindle, axisymmetric=True),
        cylinder=_random_body(rng, d.cylinder),
        platform=_random_body(rng, d.platform),
        payload=_random_body(rng, d.payload),
        motor_torque_continuous=d.motor_torque_continuous * rng.uniform(0.9, 1.1),
        motor_torque_peak=d.motor_torque_peak * rng.uniform(0.9, 1.1),
        motor_speed_max=d.motor_speed_max * rng.uniform(0.9, 1.1),
        max_condition_number=d.max_condition_number * rng.uniform(0.9, 1.1),
    )


# ---------------------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("which", ["default", "perturbed"])
def test_save_then_load_is_exact(tmp_path, which):
    d = HexapodDesign.default() if which == "default" else _perturbed_design()
    path = save_design(d, tmp_path / "nested" / "folder" / "design.toml")
    assert path == tmp_path / "nested" / "folder" / "design.toml"
    loaded = load_design(path)
    assert loaded == d
    assert loaded.name == d.name
    for slot in ("support", "spindle", "cylinder", "platform", "payload"):
        assert np.array_equal(getattr(loaded, slot).inertia, getattr(d, slot).inertia)
    # Loading accepts a str as well, and writing the loaded design reproduces the file.
    assert load_design(str(path)) == d
    assert design_to_toml(loaded) == path.read_text(encoding="utf-8")


def test_perturbed_design_differs_from_the_default():
    """Guards the round trip above against a perturbation that silently changed nothing."""
    d, p = HexapodDesign.default(), _perturbed_design()
    assert p != d
    assert not np.array_equal(p.support.inertia, np.diag(np.diag(p.support.inertia)))  # off-diagonal terms


def test_saving_twice_gives_identical_bytes(tmp_path):
    d = _perturbed_design(seed=5)
    a = save_design(d, tmp_path / "a.toml").read_bytes()
    b = save_design(_perturbed_design(seed=5), tmp_path / "b.toml").read_bytes()
    assert a == b
    assert save_design(d, tmp_path / "a.toml").read_bytes() == a


def test_committed_reference_file_is_the_default_design():
    assert REFERENCE_FILE.read_bytes() == design_to_toml(HexapodDesign.default()).encode("utf-8")
    assert load_design(REFERENCE_FILE) == HexapodDesign.default()


def test_design_from_dict_names_its_source():
    data = tomllib.loads(DEFAULT_TEXT)
    assert design_from_dict(data) == HexapodDesign.default()
    data["legs"]["length_min_m"] = "short"
    with pytest.raises(DesignError) as info:
        design_from_dict(data)
    assert info.value.field == "<design>: legs.length_min_m"


# ---------------------------------------------------------------------------------------------- unit alternatives


def test_degree_and_rpm_keys_load_as_si(tmp_path):
    d = HexapodDesign.default()
    text = _edit("u_joint_limit_rad = 0.5235987755982988", "u_joint_limit_deg = 30.0")
    text = _edit("spherical_joint_limit_rad = 0.4363323129985824", "spherical_joint_limit_deg = 25", text)
    text = _edit("speed_max_rad_per_s = 314.1592653589793", "speed_max_rpm = 3000", text)
    text = _edit(
        "home_pose = [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]", "home_pose_deg = [0.01, -0.02, 0.75, 2.0, -3.0, 4.0]", text
    )
    loaded = load_design(_write(tmp_path, text))
    assert loaded.u_joint_limit == pytest.approx(math.radians(30.0), rel=CONVERSION_RTOL)
    assert loaded.spherical_joint_limit == pytest.approx(math.radians(25.0), rel=CONVERSION_RTOL)
    assert loaded.motor_speed_max == pytest.approx(3000.0 * 2.0 * math.pi / 60.0, rel=CONVERSION_RTOL)
    # Positions stay in metres; only the three angles are converted.
    expected_home = [0.01, -0.02, 0.75, math.radians(2.0), math.radians(-3.0), math.radians(4.0)]
    assert loaded.home_pose == pytest.approx(expected_home, rel=CONVERSION_RTOL)
    # Everything else is the default.
    restored = loaded.replace(
        u_joint_limit=d.u_joint_limit,
        spherical_joint_limit=d.spherical_joint_limit,
        motor_speed_max=d.motor_speed_max,
        home_pose=d.home_pose,
    )
    assert restored == d


# ---------------------------------------------------------------------------------------------- bad files

BAD_FILES = {
    # id: (old text, new text, key path the error must name, words of the message)
    "missing-length-min": ("length_min_m = 0.58\n", "", "legs.length_min_m", "missing"),
    "string-for-number": ("length_max_m = 0.9", 'length_max_m = "0.9"', "legs.length_max_m", "expected a number"),
    "bool-for-number": ("torque_peak_Nm = 12.0", "torque_peak_Nm = true", "motor.torque_peak_Nm", "expected a number"),
    "negative-payload-mass": ("mass_kg = 25.0", "mass_kg = -25.0", "bodies.payload.mass_kg", "-25.0"),
    "nan-spindle-mass": ("mass_kg = 3.0", "mass_kg = nan", "bodies.spindle.mass_kg", "nan"),
    "base-anchors-five-rows": (
        "    [0.492403876506104, -0.08682408883346517, 0.04],\n",
        "",
        "geometry.base_anchors_m",
        "6 x 3",
    ),
    "base-anchor-two-columns": (
        "[0.492403876506104, -0.08682408883346517, 0.04],",
        "[0.492403876506104, -0.08682408883346517],",
        "geometry.base_anchors_m",
        "6 x 3",
    ),
    "base-anchor-not-a-number": (
        "[0.492403876506104, -0.08682408883346517, 0.04],",
        '[0.492403876506104, "y", 0.04],',
        "geometry.base_anchors_m",
        "expected a number",
    ),
    "payload-com-shape": ("com_m = [0.03, -0.02, 0.2]", "com_m = [0.03, -0.02]", "bodies.payload.com_m", "shape 3"),
    "support-inertia-not-symmetric": (
        "[0.0588, 0.0, 0.0],",
        "[0.0588, 0.01, 0.0],",
        "bodies.support.inertia_kg_m2",
        "symmetric",
    ),
    "home-pose-short": (
        "home_pose = [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]",
        "home_pose = [0.0, 0.0, 0.75]",
        "geometry.home_pose",
        "shape 6",
    ),
    "unknown-key-in-legs": ("[legs]\n", "[legs]\nlenght_min_m = 0.58\n", "legs.lenght_min_m", "unknown key"),
    "typo-replaces-a-key": (
        "screw_lead_m_per_rev",
        "screw_lead_mm_per_rev",
        "legs.screw_lead_m_per_rev",
        "missing",
    ),
    "unknown-key-in-geometry": ("[geometry]\n", "[geometry]\nscale = 1.0\n", "geometry.scale", "unknown key"),
    "unknown-key-in-body": (
        "[bodies.platform]\n",
        '[bodies.platform]\ncolour = "red"\n',
        "bodies.platform.colour",
        "unknown key",
    ),
    "unknown-body": (
        "[bodies.support]\n",
        "[bodies.motor]\nmass_kg = 1.0\n\n[bodies.support]\n",
        "bodies.motor",
        "unknown key",
    ),
    "missing-body": ("[bodies.spindle]\n", "[bodies.spindles]\n", "bodies.spindle", "missing table"),
    "unknown-top-level-key": ('name = "reference"\n', 'name = "reference"\nauthor = "me"\n', "author", "unknown key"),
    "unknown-section": ("[legs]\n", "[extras]\nnote = 1\n\n[legs]\n", "extras", "unknown key"),
    "missing-section": ("[limits]\n", "", "limits", "missing table"),
    "name-not-a-string": ('name = "reference"', "name = 3", "name", "expected a string"),
    "wrong-format": ('format = "hexapod_pin.design"', 'format = "urdf"', "format", "hexapod_pin.design"),
    "missing-format": ('format = "hexapod_pin.design"\n', "", "format", "hexapod_pin.design"),
    "wrong-version": ("version = 1\n", "version = 2\n", "version", "expected 1"),
    "angle-in-two-units": (
        "[legs]\n",
        "[legs]\nu_joint_limit_deg = 30.0\n",
        "legs.u_joint_limit_rad or legs.u_joint_limit_deg",
        "given twice",
    ),
    "speed-in-two-units": (
        "[motor]\n",
        "[motor]\nspeed_max_rpm = 3000.0\n",
        "motor.speed_max_rad_per_s or motor.speed_max_rpm",
        "given twice",
    ),
    "home-pose-in-two-units": (
        "[geometry]\n",
        "[geometry]\nhome_pose_deg = [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]\n",
        "geometry.home_pose or geometry.home_pose_deg",
        "exactly one",
    ),
    # Design-level violations are reported under the file key of the offending field.
    "stroke-inverted": ("length_min_m = 0.58", "length_min_m = 0.95", "legs.length_max_m", "leg_length_min = 0.95"),
    "motor-peak-below-continuous": (
        "torque_peak_Nm = 12.0",
        "torque_peak_Nm = 3.0",
        "motor.torque_peak_Nm",
        "torque_continuous",
    ),
    "u-joint-limit-right-angle": (
        "u_joint_limit_rad = 0.5235987755982988",
        "u_joint_limit_rad = 1.6",
        "legs.u_joint_limit_rad",
        "pi/2",
    ),
    "spindle-off-axis": ("com_m = [0.0, 0.0, 0.3]", "com_m = [0.01, 0.0, 0.3]", "bodies.spindle", "axisymmetric"),
    "base-anchors-coincide": (
        "[0.492403876506104, 0.08682408883346517, 0.04],",
        "[0.492403876506104, -0.08682408883346517, 0.04],",
        "geometry.base_anchors_m",
        "coincide",
    ),
    "home-outside-stroke": (
        "home_pose = [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]",
        "home_pose = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]",
        "geometry.home_pose",
        "outside the stroke",
    ),
    # Untrusted files (issue 11): numbers beyond the float range, non-finite numbers, names a design refuses,
    # arrays of tables where a table is expected.
    "400-digit-integer": ("mass_kg = 3.0", "mass_kg = " + "9" * 400, "bodies.spindle.mass_kg", "floating-point range"),
    "negative-400-digit-anchor": (
        "[0.492403876506104, -0.08682408883346517, 0.04],",
        "[0.492403876506104, -" + "1" * 400 + ", 0.04],",
        "geometry.base_anchors_m",
        "floating-point range",
    ),
    "infinite-stroke": ("length_max_m = 0.9", "length_max_m = inf", "legs.length_max_m", "finite"),
    "overflowing-float-literal": ("length_max_m = 0.9", "length_max_m = 1e400", "legs.length_max_m", "finite"),
    "nan-in-inertia": ("[0.0588, 0.0, 0.0],", "[0.0588, nan, 0.0],", "bodies.support.inertia_kg_m2", "finite"),
    "huge-integer-version": ("version = 1\n", "version = " + "9" * 400 + "\n", "version", "expected 1"),
    "name-an-array": ('name = "reference"', 'name = ["reference"]', "name", "expected a string"),
    "name-with-nul": ('name = "reference"', 'name = "ref\\u0000erence"', "name", "U+0000"),
    "name-with-escape-sequence": ('name = "reference"', 'name = "\\u001b[2J"', "name", "U+001B"),
    "name-too-long": ('name = "reference"', 'name = "' + "x" * 300 + '"', "name", "longer than 256"),
    "body-array-of-tables": ("[bodies.support]\n", "[[bodies.support]]\n", "bodies.support", "missing table"),
    "section-array-of-tables": ("[motor]\n", "[[motor]]\n", "motor", "missing table"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_file_names_the_file_and_the_key(tmp_path, case):
    old, new, key, words = BAD_FILES[case]
    path = _write(tmp_path, _edit(old, new))
    err = _load_error(path)
    assert err.field == f"{path}: {key}", str(err)
    assert str(path) in str(err)
    assert words in str(err), str(err)


@pytest.mark.parametrize(
    ("old", "new"),
    [("[legs]\n", "[legs\n"), ("length_max_m = 0.9\n", "length_max_m = 0.9\nlength_max_m = 1.0\n")],
    ids=["unclosed-table", "duplicate-key"],
)
def test_invalid_toml_names_the_file(tmp_path, old, new):
    path = _write(tmp_path, _edit(old, new))
    err = _load_error(path)
    assert err.field == str(path)
    assert "not valid TOML" in err.reason


def _write_bytes(tmp_path: Path, data: bytes) -> Path:
    path = tmp_path / "design.toml"
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (DEFAULT_TEXT.replace("reference", "r\u00e9f\u00e9rence").encode("latin-1"), "not UTF-8 text (byte 0xe9"),
        (b"\xff\xfe" + DEFAULT_TEXT.encode("utf-16-le"), "not UTF-8"),
        (bytes(range(256)), "not UTF-8"),
        (np.random.default_rng(7).bytes(4096), "not UTF-8"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "not UTF-8"),
        (DEFAULT_TEXT.encode() + b"\x00\x00", "not valid TOML"),
        ("\ufeff".encode() + DEFAULT_TEXT.encode(), "not valid TOML"),
        (_edit("mass_kg = 3.0", "mass_kg = " + "9" * 5000).encode(), "4300 digits"),
        (DEFAULT_TEXT.replace("[limits]", "[limits]\nx = " + "[" * 5000 + "]" * 5000, 1).encode(), "not valid TOML"),
    ],
    ids=["latin-1", "utf-16", "all-bytes", "random-bytes", "png", "nul-bytes", "bom", "5000-digits", "deep-nesting"],
)
def test_unreadable_content_names_the_file(tmp_path, data, words):
    """Before: UnicodeDecodeError, ValueError (int digits limit) or RecursionError escaped load_design."""
    path = _write_bytes(tmp_path, data)
    err = _load_error(path)
    assert err.field == str(path)
    assert words in err.reason, err.reason


def test_oversized_file_is_refused_unread(tmp_path):
    from hexapod_pin.design.files import MAX_FILE_BYTES

    path = _write(tmp_path, DEFAULT_TEXT + "#" * MAX_FILE_BYTES + "\n")
    err = _load_error(path)
    assert err.field == str(path) and "larger than" in err.reason


@pytest.mark.parametrize("path", [None, 5, b"design.toml", ["a.toml"]], ids=["None", "int", "bytes", "list"])
def test_a_path_that_is_not_a_path_is_refused(path):
    """Before: ``load_design(None)`` raised TypeError from pathlib."""
    with pytest.raises(DesignError) as info:
        load_design(path)
    assert info.value.field == "path"


def test_a_folder_names_the_file(tmp_path):
    err = _load_error(tmp_path)
    assert err.field == str(tmp_path) and "cannot read" in err.reason


@pytest.mark.parametrize("data", [None, [], ["format"], "format = 1", 5, 1.5], ids=repr)
def test_data_that_is_not_a_table_is_refused(data):
    """Before: AttributeError ('NoneType' object has no attribute 'get')."""
    with pytest.raises(DesignError) as info:
        design_from_dict(data, source="f.toml")
    assert info.value.field == "f.toml: (top level)"


@pytest.mark.parametrize(
    ("path", "value", "key"),
    [
        (("legs", "length_min_m"), None, "legs.length_min_m"),
        (("geometry",), None, "geometry"),
        (("geometry",), [1.0], "geometry"),
        (("bodies", "support"), None, "bodies.support"),
        (("bodies", "payload", "com_m"), None, "bodies.payload.com_m"),
        (("bodies", "payload", "com_m"), {"x": 1.0}, "bodies.payload.com_m"),
        (("bodies", "cylinder", "inertia_kg_m2"), [[None] * 3] * 3, "bodies.cylinder.inertia_kg_m2"),
        (("geometry", "base_anchors_m"), [[0.0, 0.0, None]] * 6, "geometry.base_anchors_m"),
        (("geometry", "home_pose"), "home", "geometry.home_pose"),
        (("motor", "torque_peak_Nm"), 10**400, "motor.torque_peak_Nm"),
        (("name",), None, "name"),
        (("version",), None, "version"),
    ],
    ids=lambda x: str(x)[:24],
)
def test_bad_values_in_the_mapping_name_the_key(path, value, key):
    data = tomllib.loads(DEFAULT_TEXT)
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    with pytest.raises(DesignError) as info:
        design_from_dict(data, source="f.toml")
    assert info.value.field == f"f.toml: {key}"


def test_missing_file_names_the_file(tmp_path):
    path = tmp_path / "no" / "such.toml"
    err = _load_error(path)
    assert err.field == str(path)
    assert "cannot read" in err.reason
    assert str(path) in str(err)


# ---------------------------------------------------------------------------------------------- regressions


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("u_joint_limit_rad = 0.5235987755982988", "u_joint_limit_deg = 95.0", "legs.u_joint_limit_deg"),
        (
            "home_pose = [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]",
            "home_pose_deg = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]",
            "geometry.home_pose_deg",
        ),
    ],
    ids=["u-joint-limit-deg", "home-pose-deg"],
)
def test_design_error_names_the_key_used_in_the_file(tmp_path, old, new, key):
    path = _write(tmp_path, _edit(old, new))
    assert _load_error(path).field == f"{path}: {key}"


def test_name_with_a_newline_round_trips(tmp_path):
    d = HexapodDesign.default().replace(name="line one\nline two")
    assert load_design(save_design(d, tmp_path / "d.toml")) == d


def test_boolean_version_is_rejected(tmp_path):
    path = _write(tmp_path, _edit("version = 1\n", "version = true\n"))
    assert _load_error(path).field == f"{path}: version"


def test_a_design_without_payload_round_trips(tmp_path):
    d = HexapodDesign.default().replace(payload=None)
    text = design_to_toml(d)
    assert "\n[bodies.payload]\n" not in text  # (a comment says it is absent)
    loaded = load_design(save_design(d, tmp_path / "empty.toml"))
    assert loaded == d and loaded.payload is None
    assert loaded.moving_mass == HexapodDesign.default().moving_mass - HexapodDesign.default().payload.mass


@pytest.mark.parametrize(
    "key",
    ['"\\u001b[2J\\u001b[31m"', '"two\\nlines"', '"' + "k" * 500 + '"', '"\\u202eevil"'],
    ids=["ansi", "lf", "long", "bidi"],
)
def test_unknown_keys_from_the_file_are_shown_escaped_and_short(tmp_path, key):
    """A file's own text in an error message: no terminal escapes, no line breaks, bounded length."""
    path = _write(tmp_path, _edit("[legs]\n", f"[legs]\n{key} = '{'v' * 500}'\n"))
    err = _load_error(path)
    assert err.reason == "unknown key" and err.field.startswith(f"{path}: legs.")
    message = str(err)
    assert message.isprintable() and len(message) < 400 + len(str(path)), message


def test_long_values_are_shortened_in_the_message(tmp_path):
    path = _write(tmp_path, _edit("length_max_m = 0.9", f"length_max_m = '{'9' * 100_000}'"))
    err = _load_error(path)
    assert err.field == f"{path}: legs.length_max_m" and len(str(err)) < 400 + len(str(path))


@pytest.mark.parametrize("value", [10**5000, [10**5000], -(10**400)], ids=["5000-digits", "in-a-list", "400-digits"])
def test_huge_integers_from_python_data_name_the_key(value):
    """Before: repr of an integer over 4300 digits raised ValueError while building the message."""
    data = tomllib.loads(DEFAULT_TEXT)
    data["version"] = value
    with pytest.raises(DesignError) as info:
        design_from_dict(data, source="f.toml")
    assert info.value.field == "f.toml: version"
    data = tomllib.loads(DEFAULT_TEXT)
    data["motor"]["torque_peak_Nm"] = value
    with pytest.raises(DesignError) as info:
        design_from_dict(data, source="f.toml")
    assert info.value.field == "f.toml: motor.torque_peak_Nm"


def test_the_interference_fields_round_trip_and_are_optional(tmp_path):
    """leg_diameter and min_leg_clearance are saved and read back (they were lost once); a file written before
    they existed loads with the defaults; a bad value names its key."""
    d = HexapodDesign.default().replace(leg_diameter=0.05, min_leg_clearance=0.002)
    loaded = load_design(save_design(d, tmp_path / "thin.toml"))
    assert (loaded.leg_diameter, loaded.min_leg_clearance) == (0.05, 0.002) and loaded == d
    old = "\n".join(
        line for line in design_to_toml(d).splitlines() if not line.startswith(("diameter_m", "min_leg_clearance_m"))
    )
    ref = HexapodDesign.default()
    older = load_design(_write(tmp_path, old, "older.toml"))
    assert (older.leg_diameter, older.min_leg_clearance) == (ref.leg_diameter, ref.min_leg_clearance)
    path = _write(tmp_path, _edit("diameter_m = 0.07", "diameter_m = -0.07", design_to_toml(ref)), "bad.toml")
    err = _load_error(path)
    assert err.field == f"{path}: legs.diameter_m" and err.value == -0.07
