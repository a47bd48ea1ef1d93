"""Generate the hexapod's URDF: an open kinematic tree, closed later by six point constraints.

Tree (leg index ``i`` = 0..5; every name below is a link, indented under its parent with the joint):

    world
    ├─ base                      base_joint: fixed, or floating for a moving base (``moving_base=True``)
    │  └─ leg{i}_cross           leg{i}_u1: revolute about x of the mounting frame {U_i}, origin at u_i
    │     └─ leg{i}_support      leg{i}_u2: revolute about y (the U-joint's second axis); frame {L_i}
    │        ├─ leg{i}_cylinder  leg{i}_prismatic: prismatic along z; its position IS the leg length b [m]
    │        │  └─ leg{i}_tip    fixed, at the upper joint centre (loop-closure point, cylinder side)
    │        └─ leg{i}_spindle   leg{i}_spindle: revolute about z, <mimic> of leg{i}_prismatic:
    │                            phi = (b - leg_length_min) / P
    └─ platform                  platform_joint: floating, the platform pose in {I}; frame {M} at the TCP
       ├─ payload                fixed, frame {M}; inertial at the payload's centre of gravity s
       └─ leg{i}_anchor          fixed, at o_i (loop-closure point, platform side)

Collision geometry (``<collision>``, read by ``pin.buildGeomFromUrdfString(..., pin.COLLISION)``; see
``docs/interference.md`` and :mod:`hexapod_pin.kinematics.interference`): the two plates as thin cylinders (those of the
visuals, :func:`plate_cylinders`) and each leg as capsules of radius ``leg_diameter / 2`` on its axis, two on the
support and two on the cylinder (:func:`leg_capsules`). A capsule is a ``<cylinder>`` named in the link's
``<collision_checking><capsule name=.../></collision_checking>``, the convention Pinocchio's parser reads.

Pinocchio visits sibling joints in name order and needs a mimic's leader before the mimic: hence the names
``leg{i}_prismatic`` < ``leg{i}_spindle``.

The output is deterministic (fixed order, shortest round-trip float formatting), so the committed
``urdf/hexapod.urdf`` can be compared byte for byte. Regenerate it with ``python -m hexapod_pin.description.urdf``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..design.hexapod import HexapodDesign, RigidBody
from ..errors import InputError

#: Visual sizes [m]: purely cosmetic, derived from nothing dynamic.
VISUAL = {
    "base_thickness": 0.03,
    "base_margin": 0.05,
    "platform_thickness": 0.025,
    "joint_radius": 0.03,
    "motor_radius": 0.05,
    "motor_length": 0.25,
    "spindle_radius": 0.016,
    "cylinder_radius": 0.035,
}

REPO_URDF = Path(__file__).resolve().parents[2] / "urdf"


#: What :func:`comment_literal` escapes after JSON's escapes: DEL, C1 controls, surrogates, U+FFFE and U+FFFF.
_COMMENT_ESCAPES = re.compile("[\x7f-\x9f\ud800-\udfff\ufffe\uffff]")
#: Characters XML 1.0 cannot hold at all (outside its ``Char`` production).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def comment_literal(text: str) -> str:
    """``text`` as a JSON string literal that is safe inside an XML comment, whatever the ``str``.

    JSON's escapes (``\\"``, ``\\\\``, ``\\n``, ``\\u0000``) plus ``\\uXXXX`` for DEL, the C1 controls, lone
    surrogates, U+FFFE and U+FFFF, and ``-`` written ``\\u002d`` where the next character is ``-``: the literal
    holds only characters XML 1.0 allows and never ``--``, so it cannot end or break the comment, and
    ``json.loads`` of it gives ``text`` back exactly (for text without surrogate code points, which a design's name
    cannot hold: JSON decodes the escapes of a high and a low surrogate in a row as one character).
    """
    s = json.dumps(text, ensure_ascii=False)
    s = _COMMENT_ESCAPES.sub(lambda m: f"\\u{ord(m.group()):04x}", s)
    return re.sub("-(?=-)", r"\\u002d", s)


def xml_attribute(value: object, arg: str) -> str:
    """``value`` quoted and escaped as an XML attribute value (with its quotes); :class:`InputError` naming ``arg``
    for a non-``str`` or a character that XML 1.0 cannot hold (NUL, other C0 controls, surrogates)."""
    if not isinstance(value, str):
        raise InputError(f"{arg}: expected a string, got {type(value).__name__}")
    bad = _NOT_XML.search(value)
    if bad is not None:
        raise InputError(f"{arg}: character U+{ord(bad.group()):04X} at index {bad.start()} cannot appear in XML")
    return quoteattr(value)  # also escapes tab, CR and LF as character references


def _f(x: float) -> str:
    """Shortest round-trip text of a float; ``-0.0`` written as ``0.0``."""
    x = float(x)
    if x == 0.0:
        x = 0.0
    return repr(x)


def _v(a: Sequence[float]) -> str:
    return " ".join(_f(x) for x in a)


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw ``(r, p, y)`` with ``R = Rz(y) Ry(p) Rx(r)`` [rad]."""
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    r = math.atan2(R[2, 1], R[2, 2])
    y = math.atan2(R[1, 0], R[0, 0])
    return np.array([r, p, y])


def _origin(xyz: Sequence[float] = (0, 0, 0), rpy: Sequence[float] = (0, 0, 0)) -> str:
    return f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'


_INERTIA_TERMS = (
    ("x", "x", 0, 0),
    ("x", "y", 0, 1),
    ("x", "z", 0, 2),
    ("y", "y", 1, 1),
    ("y", "z", 1, 2),
    ("z", "z", 2, 2),
)


def _inertial(body: RigidBody) -> list[str]:
    inertia = body.inertia
    return [
        "    <inertial>",
        f"      {_origin(body.com)}",
        f'      <mass value="{_f(body.mass)}"/>',
        "      <inertia " + " ".join(f'i{a}{b}="{_f(inertia[i, j])}"' for a, b, i, j in _INERTIA_TERMS) + "/>",
        "    </inertial>",
    ]


def _visual(geometry: str, material: str, xyz: Sequence[float] = (0, 0, 0)) -> list[str]:
    return [
        "    <visual>",
        f"      {_origin(xyz)}",
        f"      <geometry>{geometry}</geometry>",
        f'      <material name="{material}"/>',
        "    </visual>",
    ]


def _link(
    name: str, body: RigidBody | None = None, visuals: Sequence[list[str]] = (), collisions: Sequence[str] = ()
) -> list[str]:
    lines = [f"  <link name={quoteattr(name)}>"]
    if body is not None:
        lines += _inertial(body)
    for v in visuals:
        lines += v
    lines += collisions
    lines.append("  </link>")
    return lines


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: Sequence[float] = (0, 0, 0),
    rpy: Sequence[float] = (0, 0, 0),
    axis: Sequence[float] | None = None,
    limit: tuple[float, float, float, float] | None = None,
    mimic: tuple[str, float, float] | None = None,
) -> list[str]:
    lines = [
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f"    {_origin(xyz, rpy)}",
    ]
    if axis is not None:
        lines.append(f'    <axis xyz="{_v(axis)}"/>')
    if limit is not None:
        lo, hi, effort, velocity = limit
        lines.append(f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" velocity="{_f(velocity)}"/>')
    if mimic is not None:
        joint, mult, off = mimic
        lines.append(f'    <mimic joint="{joint}" multiplier="{_f(mult)}" offset="{_f(off)}"/>')
    lines.append("  </joint>")
    return lines


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>'


def plate_cylinders(design: HexapodDesign) -> np.ndarray:
    """The plates' discs, ``(2, 3)``: radius, lower and upper face ``z`` [m] of the base plate in {B} (row 0) and of
    the platform plate in {M} (row 1); the visuals' and the collision geometry's."""
    V = VISUAL
    base_r = float(np.max(np.linalg.norm(design.base_anchors[:, :2], axis=1))) + V["base_margin"]
    plat_r = float(np.max(np.linalg.norm(design.platform_anchors[:, :2], axis=1))) + V["base_margin"]
    base_top = float(np.min(design.base_anchors[:, 2])) - V["joint_radius"]
    return np.array(
        [[base_r, base_top - V["base_thickness"], base_top], [plat_r, -V["platform_thickness"], 0.0]], dtype=float
    )


#: The capsules of a leg in :func:`leg_capsules`' order: (link, role). ``full`` pieces count against the other
#: legs; against a plate, the pieces that leave out the leg's end at that plate (``docs/interference.md``).
LEG_CAPSULES = (
    ("support", "full"),
    ("support", "trimmed"),
    ("cylinder", "full"),
    ("cylinder", "trimmed"),
)


def leg_capsules(design: HexapodDesign) -> np.ndarray:
    """The segments ``(4, 2)`` [m] of a leg's collision capsules along its ``z``, in :data:`LEG_CAPSULES`' order:
    on the support (in {L_i}, from the U-joint centre up) ``[0, a]`` and ``[s, a]``; on the cylinder (in {C_i},
    from the spherical-joint centre down) ``[-a, 0]`` and ``[-a, -s]``, with the joint exclusion ``s =
    leg_diameter`` and ``a = leg_length_min - s``. For leg lengths ``b <= 2 a`` the full pieces cover the leg's axis
    ``[0, b]`` exactly and the trimmed ones ``[s, b]`` and ``[0, b - s]``: the capsule of the compiled distances.
    A piece of zero or negative length (a design with ``leg_length_min <= 2 s``) is left out of the URDF."""
    s = design.leg_diameter
    a = design.leg_length_min - s
    return np.array([[0.0, a], [s, a], [-a, 0.0], [-a, -s]], dtype=float)


def _collision(geometry: str, xyz: Sequence[float] = (0, 0, 0)) -> list[str]:
    return ["    <collision>", f"      {_origin(xyz)}", f"      <geometry>{geometry}</geometry>", "    </collision>"]


def _leg_collisions(design: HexapodDesign, leg: str, link: str) -> list[str]:
    """The ``<collision>`` elements of a leg link (``support`` or ``cylinder``), then its ``<collision_checking>``."""
    r = 0.5 * design.leg_diameter
    body, checking = [], []
    for (piece_link, role), (lo, hi) in zip(LEG_CAPSULES, leg_capsules(design), strict=True):
        if piece_link != link or not hi > lo:
            continue
        name = f"{leg}_{link}_{role}"
        body += [
            f'    <collision name="{name}">',
            f"      {_origin((0.0, 0.0, 0.5 * (lo + hi)))}",
            f"      <geometry>{_cylinder(r, hi - lo)}</geometry>",
            "    </collision>",
        ]
        checking.append(f'      <capsule name="{name}"/>')
    if checking:
        checking = ["    <collision_checking>", *checking, "    </collision_checking>"]
    return body + checking


def _sphere(radius: float) -> str:
    return f'<sphere radius="{_f(radius)}"/>'


MATERIALS = {
    "base_grey": "0.55 0.57 0.6 1",
    "platform_blue": "0.2 0.4 0.75 1",
    "payload_orange": "0.9 0.55 0.15 0.55",
    "motor_black": "0.12 0.12 0.14 1",
    "spindle_steel": "0.75 0.75 0.78 1",
    "cylinder_silver": "0.85 0.86 0.88 1",
    "joint_red": "0.8 0.2 0.2 1",
}


def _equivalent_box(body: RigidBody) -> np.ndarray:
    """Edge lengths [m] of the solid box with the body's mass and the diagonal of its inertia (visual only)."""
    ixx, iyy, izz = np.diag(body.inertia)
    sq = 6.0 / body.mass * np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz])
    return np.sqrt(np.maximum(sq, 1e-6))


def urdf_string(design: HexapodDesign, *, moving_base: bool = False, robot_name: str = "hexapod") -> str:
    """The URDF of ``design`` as text.

    Args:
        design: the hexapod.
        moving_base: make ``base_joint`` floating (the base's prescribed 6-DOF motion, the paper's ``z``).
        robot_name: the ``<robot name>`` (escaped; see :func:`xml_attribute`).

    The design's name appears only in the leading comment, as a :func:`comment_literal`: no text of the design
    changes the element tree (``docs/security.md``).
    """
    V = VISUAL
    P = design.pitch
    b_min, b_max = design.leg_length_min, design.leg_length_max
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by hexapod_pin.description.urdf from design {comment_literal(design.name)}; do not edit: "
        "regenerate with `python -m hexapod_pin.description.urdf`. -->",
        f"<robot name={xml_attribute(robot_name, 'robot_name')}>",
    ]
    for m, rgba in MATERIALS.items():
        lines.append(f'  <material name="{m}"><color rgba="{rgba}"/></material>')
    plates = plate_cylinders(design)
    base_r, base_top, plat_r = float(plates[0, 0]), float(plates[0, 2]), float(plates[1, 0])
    base_plate = _cylinder(base_r, V["base_thickness"]), (0, 0, base_top - V["base_thickness"] / 2)
    platform_plate = _cylinder(plat_r, V["platform_thickness"]), (0, 0, -V["platform_thickness"] / 2)
    lines += _link("world")
    lines += _joint("base_joint", "floating" if moving_base else "fixed", "world", "base")
    lines += _link(
        "base", visuals=[_visual(base_plate[0], "base_grey", base_plate[1])], collisions=_collision(*base_plate)
    )
    speed = design.motor_speed_max
    torque = design.motor_torque_peak
    for i in range(6):
        leg = f"leg{i}"
        rpy = matrix_to_rpy(design.u_joint_rotations[i])
        ul = design.u_joint_limit
        lines += _joint(
            f"{leg}_u1", "revolute", "base", f"{leg}_cross", design.base_anchors[i], rpy, (1, 0, 0), (-ul, ul, 0, 0)
        )
        lines += _link(f"{leg}_cross", visuals=[_visual(_sphere(V["joint_radius"]), "joint_red")])
        lines += _joint(
            f"{leg}_u2", "revolute", f"{leg}_cross", f"{leg}_support", axis=(0, 1, 0), limit=(-ul, ul, 0, 0)
        )
        lines += _link(
            f"{leg}_support",
            design.support,
            [_visual(_cylinder(V["motor_radius"], V["motor_length"]), "motor_black", (0, 0, design.support.com[2]))],
            _leg_collisions(design, leg, "support"),
        )
        lines += _joint(
            f"{leg}_prismatic",
            "prismatic",
            f"{leg}_support",
            f"{leg}_cylinder",
            axis=(0, 0, 1),
            limit=(b_min, b_max, torque / P, speed * P),
        )
        cyl_len = -2.0 * design.cylinder.com[2]
        lines += _link(
            f"{leg}_cylinder",
            design.cylinder,
            [
                _visual(_cylinder(V["cylinder_radius"], cyl_len), "cylinder_silver", (0, 0, design.cylinder.com[2])),
                _visual(_sphere(V["joint_radius"]), "joint_red"),
            ],
            _leg_collisions(design, leg, "cylinder"),
        )
        lines += _joint(f"{leg}_tip_joint", "fixed", f"{leg}_cylinder", f"{leg}_tip")
        lines += _link(f"{leg}_tip")
        lines += _joint(
            f"{leg}_spindle",
            "revolute",
            f"{leg}_support",
            f"{leg}_spindle",
            axis=(0, 0, 1),
            limit=(0.0, (b_max - b_min) / P, torque, speed),
            mimic=(f"{leg}_prismatic", 1.0 / P, -b_min / P),
        )
        spindle_len = 2.0 * (design.spindle.com[2] - V["motor_length"] / 2) + V["motor_length"] / 2
        lines += _link(
            f"{leg}_spindle",
            design.spindle,
            [_visual(_cylinder(V["spindle_radius"], spindle_len), "spindle_steel", (0, 0, design.spindle.com[2]))],
        )
    lines += _joint("platform_joint", "floating", "world", "platform")
    lines += _link(
        "platform",
        design.platform,
        [_visual(platform_plate[0], "platform_blue", platform_plate[1])],
        _collision(*platform_plate),
    )
    lines += _joint("payload_joint", "fixed", "platform", "payload")
    if design.payload is None:
        lines += _link("payload")
    else:
        lines += _link(
            "payload",
            design.payload,
            [_visual(f'<box size="{_v(_equivalent_box(design.payload))}"/>', "payload_orange", design.payload.com)],
        )
    for i in range(6):
        lines += _joint(f"leg{i}_anchor_joint", "fixed", "platform", f"leg{i}_anchor", design.platform_anchors[i])
        lines += _link(f"leg{i}_anchor")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def write_urdf(design: HexapodDesign, path: str | Path, *, moving_base: bool = False) -> Path:
    """Write :func:`urdf_string` to ``path`` (parent folders created, atomically); return the path."""
    from ..atomic_io import atomic_write

    return atomic_write(Path(path), urdf_string(design, moving_base=moving_base))


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hexapod_pin.description.urdf``: regenerate ``urdf/hexapod.urdf`` (or the URDF of a design file)."""
    from .._entry import run_entry

    return run_entry(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    from .._entry import ArgumentParser
    from ..design.files import load_design, save_design

    ap = ArgumentParser(prog="python -m hexapod_pin.description.urdf", description=main.__doc__.splitlines()[0])
    ap.add_argument("--design", type=Path, help="design file (TOML); default: the reference design")
    ap.add_argument("-o", "--output", type=Path, help="output URDF (default: urdf/hexapod.urdf)")
    ap.add_argument("--moving-base", action="store_true", help="floating base joint")
    args = ap.parse_args(argv)
    design = load_design(args.design) if args.design else HexapodDesign.default()
    out = args.output or REPO_URDF / "hexapod.urdf"
    write_urdf(design, out, moving_base=args.moving_base)
    print(f"wrote {out}")
    if args.design is None and args.output is None:
        toml = save_design(design, REPO_URDF / "reference_design.toml")
        print(f"wrote {toml}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
