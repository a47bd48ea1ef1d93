"""Untrusted design text (issue 11): no name changes the structure of a generated file or the model built from it.

For every hostile name (XML comment breakers, CDATA ends, markup, quotes, line breaks, a whole injected robot,
very long names, non-BMP characters, controls, surrogates), either the design refuses it with a
:class:`DesignError` naming ``name``, or: the URDF and the MJCF parse to exactly the element tree of the same
design with a plain name (comments carry the name as a JSON literal that decodes back to it), the TOML file
round-trips it exactly and parses to the same tables, and the model built from it has the same mass matrix
(``crba`` at seeded configurations) and servo moments at home. The generators are also checked with the name
forced past the design's check (``object.__setattr__``): they stay well-formed for any ``str``.
"""

from __future__ import annotations

import copy
import json
import re
import unicodedata
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hexapod_pin import DesignError, HexapodDesign, RigidBody, SimulationResult, load_design, save_design
from hexapod_pin.control.controllers import perturbed_payload
from hexapod_pin.description.urdf import urdf_string
from hexapod_pin.design.files import design_from_dict, design_to_toml
from hexapod_pin.design.hexapod import MAX_NAME_LENGTH
from hexapod_pin.dynamics.platform import inverse_dynamics
from hexapod_pin.model.hexapod_model import HexapodModel
from hexapod_pin.model.mjcf import mjcf_string
from hexapod_pin.viewer import HexapodViewer, scene_commands

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PLAIN = HexapodDesign.default()
#: A complete (if small) robot in one line: the injection the issue describes, short enough to be a valid name.
SMALL_ROBOT = (
    '<robot name="e"><link name="l"><inertial><mass value="1e3"/>'
    '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>'
)
#: The URDF of another hexapod (ten times the payload), as the issue's injection: far longer than a name may be.
OTHER_HEXAPOD = urdf_string(
    PLAIN.replace(payload=RigidBody(10 * PLAIN.payload.mass, PLAIN.payload.com, PLAIN.payload.inertia * 10))
)

#: Accepted names: the generators must escape them.
ACCEPTED = {
    "comment end": "-->",
    "double hyphen": "a--b",
    "trailing hyphen": "a-",
    "hyphen run": "-----",
    "comment breaker": "--><x/><!--",
    "text injection": "-->injected text<!--",
    "CDATA end": "]]>",
    "CDATA end and comment": "]]><!--",
    "CDATA start": "<![CDATA[x",
    "less than": "<",
    "greater than": ">",
    "ampersand": "&",
    "entities": "&amp;&lt;&#0;&#x41;&e;",
    "double quote": '"',
    "single quote": "'",
    "both quotes": "\"'\"'",
    "backslash": "\\",
    "JSON escape text": '\\u0000\\"\\n',
    "TOML multi-line quotes": "\"\"\"'''",
    "processing instruction": "<?xml version='1.0'?><?php ?>",
    "doctype": "<!DOCTYPE r [<!ENTITY e SYSTEM 'file:///etc/passwd'>]>&e;",
    "newline": "line one\nline two",
    "CR LF": "a\r\nb\r",
    "tab": "a\tb",
    "script": "</script><script>alert(1)</script>",
    "injected robot": "-->" + SMALL_ROBOT + "<!--",
    "injected robot, CDATA": "]]>-->" + SMALL_ROBOT + "<![CDATA[<!--",
    "longest": ("--><&\"'" * 40)[:MAX_NAME_LENGTH],
    "non-BMP": "\U0001f916 robot \U00010000 \U0010fffd",
    "right-to-left override": "\u202egnirts",
    "BOM and zero width": "\ufeff\u200b",
    "noncharacter U+FDD0": "\ufdd0",
    "private use": "\ue000\U000f0000",
    "format directives": "%s %n {0} ${x} $(rm -rf /)",
    "empty": "",
    "space": " ",
}
#: Refused names: each gives a DesignError naming ``name``.
REFUSED = {
    "NUL": "\x00",
    "NUL inside": "ab\x00cd",
    "ESC sequence": "\x1b[2J\x1b[31mred",
    "bell": "\x07",
    "form feed": "\x0c",
    "DEL": "\x7f",
    "C1 NEL": "\x85",
    "lone high surrogate": "\ud800",
    "lone low surrogate": "x\udfff",
    "surrogate pair as code points": "\ud83e\udd16",
    "U+FFFE": "\ufffe",
    "U+FFFF": "\uffff",
    "one too long": "x" * (MAX_NAME_LENGTH + 1),
    "very long": "a" * 100_000,
    "whole injected hexapod": "-->" + OTHER_HEXAPOD + "<!--",
}
NOT_STRINGS = [None, 5, 1.5, b"bytes", ["a"], {"a": 1}, True]

#: Hostile pieces for the generated names, mixed with arbitrary text.
FRAGMENTS = [
    "-",
    "--",
    "-->",
    "<!--",
    "]]>",
    "<![CDATA[",
    "<",
    ">",
    "&",
    ";",
    '"',
    "'",
    "\\",
    "\n",
    "\r",
    "\t",
    "\x00",
    "\x1b",
    "\x7f",
    "\ud800",
    "\udc00",
    "\ufffe",
    "\U0001f916",
    "<x/>",
    SMALL_ROBOT,
    "&amp;",
]
ANY_CHAR = st.characters(min_codepoint=0, max_codepoint=0x10FFFF, exclude_categories=())  # surrogates included
ANY_NAME = st.lists(st.sampled_from(FRAGMENTS) | st.text(ANY_CHAR, max_size=8), max_size=12).map("".join)
#: Names from the alphabet a design accepts.
SAFE_CHAR = st.characters(min_codepoint=0, max_codepoint=0x10FFFF, exclude_categories=("Cs", "Cc")) | st.sampled_from(
    "\t\n\r"
)
SAFE_FRAGMENTS = [f for f in FRAGMENTS if not re.search("[\x00\x1b\x7f\ud800-\udfff\ufffe]", f)]
SAFE_NAME = (
    st.lists(st.sampled_from(SAFE_FRAGMENTS) | st.text(SAFE_CHAR, max_size=8), max_size=12)
    .map("".join)
    .map(lambda s: s[:MAX_NAME_LENGTH].replace("\ufffe", "").replace("\uffff", ""))
)

HYPOTHESIS = settings(derandomize=True, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------------------------- helpers
def forced(name: str) -> HexapodDesign:
    """The plain design with ``name`` set past the design's check (the generators must not rely on it)."""
    d = copy.copy(PLAIN)
    object.__setattr__(d, "name", name)
    return d


def tree(xml: str) -> list[tuple]:
    """The element tree in document order: tag, attributes in document order, stripped text and tail, children.

    (The preorder sequence with child counts determines the tree.) ``xml.etree`` (expat) is strict: a ``--``
    inside a comment or a second root element is a ParseError.
    """
    root = ET.fromstring(xml.encode("utf-8"))
    return [
        (e.tag, tuple(e.attrib.items()), (e.text or "").strip(), (e.tail or "").strip(), len(e)) for e in root.iter()
    ]


def comment_name(xml: str) -> str:
    """The design name written in the generated file's comment, decoded from its JSON literal."""
    comments = re.findall(r"<!--(.*?)-->", xml, flags=re.S)
    assert len(comments) == 1, comments
    start = comments[0].index("from design ") + len("from design ")
    name, _ = json.JSONDecoder().raw_decode(comments[0], start)
    return name


def outside_comment(xml: str) -> str:
    """The text with the first comment's content cut out (what a name must not change)."""
    start = xml.index("<!--") + 4
    return xml[:start] + xml[xml.index("-->", start) :]


def check_generators(d: HexapodDesign, full: bool = True) -> None:
    """URDF and MJCF: the plain design's element tree, and the name decodes back from the comment.

    ``full``: both URDF bases and both MJCF spindle variants, element trees compared; else (the property tests,
    for speed) the fixed-base URDF and the equality MJCF, checked to be well-formed (strict parse) and, outside
    their first comment, identical to the plain design's text, which implies the same tree. A forced name with
    surrogate code points is not checked for the comment's decoding (JSON joins a surrogate pair).
    """
    exact = not re.search("[\ud800-\udfff]", d.name)
    xmls = [
        (urdf_string(d, moving_base=mb), PLAIN_URDF[mb], PLAIN_URDF_TEXT[mb])
        for mb in ((False, True) if full else (False,))
    ]
    xmls += [
        (mjcf_string(d, spindle=sp), PLAIN_MJCF[sp], PLAIN_MJCF_TEXT[sp])
        for sp in (("equality", "armature") if full else ("equality",))
    ]
    for xml, expected_tree, expected_text in xmls:
        if full:
            assert tree(xml) == expected_tree
        else:
            ET.fromstring(xml.encode("utf-8"))  # well-formed
            assert outside_comment(xml) == expected_text
        assert comment_name(xml) == d.name or not exact


PLAIN_URDF_TEXT = {mb: outside_comment(urdf_string(PLAIN, moving_base=mb)) for mb in (False, True)}
PLAIN_MJCF_TEXT = {sp: outside_comment(mjcf_string(PLAIN, spindle=sp)) for sp in ("equality", "armature")}
PLAIN_URDF = {mb: tree(urdf_string(PLAIN, moving_base=mb)) for mb in (False, True)}
PLAIN_MJCF = {sp: tree(mjcf_string(PLAIN, spindle=sp)) for sp in ("equality", "armature")}
PLAIN_TOML = tomllib.loads(design_to_toml(PLAIN))


def check_toml(d: HexapodDesign) -> None:
    """The TOML text parses to the plain design's tables with the name exactly, and loads back equal."""
    data = tomllib.loads(design_to_toml(d))
    assert data["name"] == d.name
    assert {**data, "name": PLAIN.name} == PLAIN_TOML
    assert design_from_dict(data) == d


def configurations(hm: HexapodModel, n: int = 3, seed: int = 11) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses = PLAIN.home_pose + rng.uniform(-1.0, 1.0, (n, 6)) * np.array([0.05, 0.05, 0.03, 0.08, 0.08, 0.1])
    return hm.configuration(np.vstack([PLAIN.home_pose, poses]))


PLAIN_MODEL = HexapodModel(PLAIN)
PLAIN_Q = configurations(PLAIN_MODEL)
PLAIN_M = [pin.crba(PLAIN_MODEL.model, PLAIN_MODEL.data, q).copy() for q in PLAIN_Q]
PLAIN_SERVO = inverse_dynamics(PLAIN_MODEL, PLAIN.home_pose, np.zeros(6), np.zeros(6)).servo_moments


def check_model(d: HexapodDesign) -> None:
    """The mimic model (built from the URDF) has the plain model's mass matrix and servo moments at home."""
    hm = HexapodModel(d)
    assert (hm.nq, hm.nv, list(hm.model.names)) == (PLAIN_MODEL.nq, PLAIN_MODEL.nv, list(PLAIN_MODEL.model.names))
    for q, M in zip(configurations(hm), PLAIN_M, strict=True):
        np.testing.assert_allclose(pin.crba(hm.model, hm.data, q), M, rtol=0, atol=1e-12)
    servo = inverse_dynamics(hm, d.home_pose, np.zeros(6), np.zeros(6)).servo_moments
    np.testing.assert_allclose(servo, PLAIN_SERVO, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------- explicit names
def test_the_plain_reference_values():
    """Guards the comparisons: the plain model is the reference one (servo moments about 0.67 N m at home)."""
    assert 0.5 < float(np.max(np.abs(PLAIN_SERVO))) < 1.0
    assert len(PLAIN_M) == 4 and comment_name(urdf_string(PLAIN)) == "reference"


@pytest.mark.parametrize("name", list(ACCEPTED.values()), ids=list(ACCEPTED))
def test_accepted_hostile_name_changes_no_structure(name, tmp_path):
    d = PLAIN.replace(name=name)
    assert d.name == name and type(d.name) is str
    check_generators(d)
    check_toml(d)
    loaded = load_design(save_design(d, tmp_path / "hostile.toml"))
    assert loaded == d and loaded.name == name
    check_model(loaded)


@pytest.mark.parametrize("name", list(REFUSED.values()), ids=list(REFUSED))
def test_refused_name_raises_design_error_and_generators_still_hold(name, tmp_path):
    with pytest.raises(DesignError) as info:
        PLAIN.replace(name=name)
    assert info.value.field == "name"
    assert len(str(info.value)) < 600  # a 100 000-character name is not echoed whole
    # Through a design file: the TOML escape of the name (where TOML has one) is refused naming file and key.
    text = design_to_toml(PLAIN).replace('name = "reference"', "name = " + json.dumps(name), 1)
    path = tmp_path / "refused.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DesignError) as info:
        load_design(path)
    assert info.value.field.startswith(str(path))
    assert info.value.field in (f"{path}: name", str(path))  # the file alone where TOML cannot hold it
    # Defence in depth: forced past the check, the XML generators still give the plain tree.
    check_generators(forced(name))
    if re.search("[\ud800-\udfff]", name):
        with pytest.raises(DesignError, match="surrogate"):
            design_to_toml(forced(name))
    else:
        data = tomllib.loads(design_to_toml(forced(name)))
        assert data["name"] == name and {**data, "name": PLAIN.name} == PLAIN_TOML


def test_forced_injected_hexapod_builds_the_plain_model():
    """The issue's attack: another hexapod's URDF in the name (before: IndexError, or silently other moments)."""
    d = forced("-->" + OTHER_HEXAPOD + "<!--")
    check_generators(d)
    check_model(d)


@pytest.mark.parametrize("value", NOT_STRINGS, ids=[type(v).__name__ for v in NOT_STRINGS])
def test_non_string_names_are_refused(value, tmp_path):
    with pytest.raises(DesignError) as info:
        PLAIN.replace(name=value)
    assert info.value.field == "name"
    with pytest.raises(DesignError) as info:
        RigidBody(1.0, [0.0, 0.0, 0.0], np.eye(3), name=value)
    assert info.value.field == "name"
    with pytest.raises(DesignError) as info:
        design_from_dict({**PLAIN_TOML, "name": value}, source="f.toml")
    assert info.value.field == "f.toml: name"


def test_none_name_is_refused_instead_of_writing_invalid_toml(tmp_path):
    """Before: ``HexapodDesign(name=None)`` was accepted and saved as ``name = null`` (not TOML)."""
    with pytest.raises(DesignError, match="expected a string"):
        PLAIN.replace(name=None)
    assert not list(tmp_path.iterdir())


def test_a_str_subclass_is_stored_as_a_plain_str():
    class Sneaky(str):
        def __str__(self) -> str:
            return "--><x/><!--"

    d = PLAIN.replace(name=Sneaky("plain"))
    assert type(d.name) is str and d.name == "plain"


def test_derived_labels_stay_valid_for_the_longest_name():
    d = PLAIN.replace(name="n" * MAX_NAME_LENGTH)
    p = perturbed_payload(d, 1.1)
    assert len(p.name) == MAX_NAME_LENGTH and p.name.endswith("(payload perturbed)")


def test_result_file_keeps_a_hostile_label_as_data(tmp_path):
    """Design text reaches result files through the controller's label (``info``): JSON inside ``.npz``."""
    n = 3
    z = np.zeros((n, 6))
    label = ACCEPTED["injected robot"] + ACCEPTED["non-BMP"] + '"}, "x": {"'
    res = SimulationResult(
        t=np.arange(n, dtype=float),
        pose=z,
        twist=z,
        reference=z,
        base_pose=z,
        base_twist=z,
        base_acceleration=z,
        leg_lengths=z,
        servo_moments=z,
        closure_error=np.zeros(n),
        energy=np.zeros(n),
        work=np.zeros(n),
        controlled=np.ones(n, bool),
        events=[label],
        info={"controller": label},
    )
    back = SimulationResult.load(res.save(tmp_path / "data.npz"))
    assert back.info == {"controller": label} and back.events == [label]
    with np.load(tmp_path / "data.npz", allow_pickle=False) as f:
        assert f["info"].dtype.kind == "U"


def _scene(html: str) -> list:
    """The page's meshcat commands with three.js's random uuids replaced by one placeholder."""
    uuid = re.compile("^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$", re.I)

    def scrub(x):
        if isinstance(x, dict):
            return {k: scrub(v) for k, v in x.items()}
        if isinstance(x, list):
            return [scrub(v) for v in x]
        return "<uuid>" if isinstance(x, str) and uuid.match(x) else x

    return [scrub(c) for c in scene_commands(html)]


def test_html_export_of_a_hostile_name_is_the_plain_scene(tmp_path):
    """The viewer's page: built from the URDF, so an injected robot (before: IndexError) or markup in the name
    changes nothing; the name is not in the page."""
    name = "</script><script>alert(1)</script>-->" + OTHER_HEXAPOD + "<!--"
    pages = []
    for d in (PLAIN, forced(name)):
        with HexapodViewer(d) as v:
            pages.append(v.export_html(tmp_path / f"{len(pages)}.html").read_text("utf-8"))
    assert _scene(pages[1]) == _scene(pages[0])
    assert len(_scene(pages[0])) > 20
    assert "alert(1)" not in pages[1]


# ---------------------------------------------------------------------------------------------- properties
@settings(HYPOTHESIS, max_examples=150)
@given(name=ANY_NAME)
def test_generators_hold_for_any_str(name):
    """Any ``str`` forced into a design: URDF and MJCF keep the plain tree; TOML round-trips or refuses."""
    d = forced(name)
    check_generators(d, full=False)
    try:
        text = design_to_toml(d)
    except DesignError as e:
        assert re.search("[\ud800-\udfff]", name) and e.field == "name"
        return
    data = tomllib.loads(text)
    assert data["name"] == name and {**data, "name": PLAIN.name} == PLAIN_TOML


@settings(HYPOTHESIS, max_examples=60)
@given(name=ANY_NAME)
def test_a_design_accepts_exactly_the_safe_names(name):
    def refused(c: str) -> bool:
        cat = unicodedata.category(c)
        return (cat == "Cc" and c not in "\t\n\r") or cat == "Cs" or c in "\ufffe\uffff"

    if any(refused(c) for c in name) or len(name) > MAX_NAME_LENGTH:
        with pytest.raises(DesignError) as info:
            PLAIN.replace(name=name)
        assert info.value.field == "name"
    else:
        assert PLAIN.replace(name=name).name == name


@settings(HYPOTHESIS, max_examples=60)
@given(name=SAFE_NAME)
def test_accepted_names_round_trip_and_build_the_plain_model(name, tmp_path_factory):
    d = PLAIN.replace(name=name)
    check_generators(d, full=False)
    check_toml(d)
    path = save_design(d, tmp_path_factory.mktemp("names") / "d.toml")
    loaded = load_design(path)
    assert loaded.name == name
    check_model(loaded)
