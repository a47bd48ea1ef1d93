"""Sweep parameters: their names, types and how a case's design overrides become a design.

A parameter is a dotted name ``NAMESPACE.FIELD``:

- ``design.<field>[.<subfield>]``: any field of :class:`~hexapod_pin.design.hexapod.HexapodDesign`, nested bodies
  included (``design.payload.mass``, ``design.screw_lead``); one element of an array field with an index,
  ``design.payload.com[2]``, ``design.home_pose[2]``, ``design.payload.inertia[0][0]``;
- ``anchors.<argument>``: an argument of :meth:`HexapodDesign.symmetric` (``base_radius``, ``platform_radius``,
  ``base_pair_angle``, ``platform_pair_angle`` [rad], ``height``, ``base_anchor_z``, ``platform_anchor_z``
  [m]); the others are read from the base design, which must then have the symmetric layout;
- the study's own namespaces (``study.*``, ``excitation.*``, ``pose.*``), declared by each registered study.

SI units throughout. Whole arrays (``design.payload.com = [0, 0, 0.2]``) may be fixed, not swept.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design.hexapod import HexapodDesign, RigidBody
from ..errors import InputError


class SweepSpecError(InputError):
    """A sweep specification is invalid: an unknown parameter, a wrong type, an empty axis... (one line)."""


#: Arguments of ``HexapodDesign.symmetric`` that ``anchors.*`` may set.
ANCHOR_ARGS = (
    "base_radius",
    "platform_radius",
    "base_pair_angle",
    "platform_pair_angle",
    "height",
    "base_anchor_z",
    "platform_anchor_z",
)
_ARRAY_SHAPES = {"base_anchors": (6, 3), "platform_anchors": (6, 3), "home_pose": (6,), "com": (3,), "inertia": (3, 3)}
_INDEX = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


@dataclass(frozen=True)
class Param:
    """The type of one parameter: ``"float"``, ``"int"``, ``"bool"``, ``"str"`` (optionally ``choices``) or
    ``"array"`` of ``shape`` (fixed values only); ``"dof"`` is a pose index 0..5 or its name."""

    kind: str
    choices: tuple[Any, ...] = ()
    shape: tuple[int, ...] = ()
    doc: str = ""

    def check(self, name: str, value: Any, where: str = "") -> Any:
        """``value`` converted to this type (plain Python, JSON-safe); :class:`SweepSpecError` otherwise."""
        at = f"{where}: " if where else ""

        def bad(expected: str) -> SweepSpecError:
            return SweepSpecError(f"{at}{name} = {value!r}: expected {expected}")

        k = self.kind
        if k == "float":
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise bad("a number")
            v = float(value)
            if not math.isfinite(v):
                raise bad("a finite number")
            return v
        if k == "int":
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise bad("an integer")
            return int(value)
        if k == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise bad("true or false")
            return bool(value)
        if k == "dof":
            names = ("x", "y", "z", "alpha", "beta", "gamma")
            if isinstance(value, str) and value in names:
                return names.index(value)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not 0 <= value <= 5:
                raise bad("a pose index 0..5 or one of x, y, z, alpha, beta, gamma")
            return int(value)
        if k == "str":
            if not isinstance(value, str):
                raise bad("a string")
            if self.choices and value not in self.choices:
                raise bad("one of " + ", ".join(repr(c) for c in self.choices))
            return value
        if k == "array":
            try:
                a = np.array(value, dtype=float)
            except (TypeError, ValueError):
                raise bad(f"numbers of shape {self.shape}") from None
            if a.shape != self.shape or not np.all(np.isfinite(a)):
                raise bad(f"finite numbers of shape {self.shape}")
            return a.tolist()
        raise AssertionError(k)  # pragma: no cover

    @property
    def sweepable(self) -> bool:
        """Scalars can be axes; whole arrays only fixed values."""
        return self.kind != "array"


def symmetric_parameters(design: HexapodDesign) -> dict[str, float] | None:
    """The :meth:`HexapodDesign.symmetric` arguments that rebuild ``design``'s anchors, ``None`` if it is not that
    layout (checked by rebuilding to 1e-12 m)."""
    b, p = design.base_anchors, design.platform_anchors
    ang = lambda a, c: math.atan2(a[0] * c[1] - a[1] * c[0], a[0] * c[0] + a[1] * c[1])  # noqa: E731
    args = {
        "base_radius": float(np.hypot(*b[0, :2])),
        "platform_radius": float(np.hypot(*p[0, :2])),
        "base_pair_angle": ang(b[0], b[1]),
        "platform_pair_angle": 2.0 * math.pi / 3.0 - ang(p[0], p[1]),
        "height": float(design.home_pose[2]),
        "base_anchor_z": float(b[0, 2]),
        "platform_anchor_z": float(p[0, 2]),
    }
    try:
        rebuilt = HexapodDesign.symmetric(**args, **_other_fields(design))
    except (ValueError, ArithmeticError):
        return None
    ok = (
        np.allclose(rebuilt.base_anchors, b, rtol=0, atol=1e-12)
        and np.allclose(rebuilt.platform_anchors, p, rtol=0, atol=1e-12)
        and np.allclose(design.home_pose, [0, 0, args["height"], 0, 0, 0], rtol=0, atol=1e-12)
    )
    return args if ok else None


def _other_fields(design: HexapodDesign) -> dict[str, Any]:
    skip = {"base_anchors", "platform_anchors", "home_pose"}
    return {f.name: getattr(design, f.name) for f in dataclasses.fields(design) if f.name not in skip}


def _split_index(part: str, name: str) -> tuple[str, tuple[int, ...]]:
    m = _INDEX.match(part)
    if not m:
        raise SweepSpecError(f"{name}: cannot parse {part!r} (expected FIELD or FIELD[i][j])")
    return m.group(1), tuple(int(i) for i in re.findall(r"\d+", m.group(2)))


def design_param(name: str, base: HexapodDesign) -> Param:
    """The type of a ``design.*`` or ``anchors.*`` parameter; :class:`SweepSpecError` naming an unknown field."""
    ns, _, rest = name.partition(".")
    if ns == "anchors":
        if rest not in ANCHOR_ARGS:
            raise SweepSpecError(f"{name}: unknown field {rest!r} (anchors.* takes {', '.join(ANCHOR_ARGS)})")
        return Param("float")
    parts = rest.split(".")
    if not rest or len(parts) > 2:
        raise SweepSpecError(f"{name}: expected design.FIELD or design.BODY.FIELD")
    field, index = _split_index(parts[0], name)
    fields = {f.name: f for f in dataclasses.fields(HexapodDesign)}
    if field not in fields:
        raise SweepSpecError(f"{name}: unknown field {field!r} of HexapodDesign")
    value = getattr(base, field)
    if isinstance(value, RigidBody) or field == "payload":
        if value is None:
            raise SweepSpecError(f"{name}: the base design has no payload to change")
        if len(parts) != 2 or index:
            raise SweepSpecError(f"{name}: {field} is a body; name one of its fields (mass, com, inertia)")
        field, index = _split_index(parts[1], name)
        if field not in ("mass", "com", "inertia"):
            raise SweepSpecError(f"{name}: unknown field {field!r} of RigidBody (mass, com, inertia)")
    elif len(parts) == 2:
        raise SweepSpecError(f"{name}: {field} has no field {parts[1]!r}")
    if field == "name":
        return Param("str")
    shape = _ARRAY_SHAPES.get(field)
    if shape is None:
        if index:
            raise SweepSpecError(f"{name}: {field} is a scalar and takes no index")
        return Param("float")
    if not index:
        return Param("array", shape=shape)
    if len(index) != len(shape) or any(i >= n for i, n in zip(index, shape, strict=True)):
        raise SweepSpecError(f"{name}: index out of range for {field} of shape {shape}")
    return Param("float")


def apply_design(base: HexapodDesign, overrides: Mapping[str, Any]) -> HexapodDesign:
    """``base`` with the ``design.*`` and ``anchors.*`` overrides applied (validated by the design's own checks:
    a :class:`~hexapod_pin.errors.DesignError` names the field). Overrides are checked by :func:`design_param`."""
    if not overrides:
        return base
    top: dict[str, Any] = {}
    bodies: dict[str, dict[str, Any]] = {}
    anchors: dict[str, float] = {}
    for name in sorted(overrides):  # whole arrays before their elements
        value = overrides[name]
        ns, _, rest = name.partition(".")
        if ns == "anchors":
            anchors[rest] = value
            continue
        parts = rest.split(".")
        if len(parts) == 2:
            field, index = _split_index(parts[1], name)
            target = bodies.setdefault(parts[0], {})
            current = lambda f, b=parts[0]: getattr(getattr(base, b), f)  # noqa: E731
        else:
            field, index = _split_index(parts[0], name)
            target = top
            current = lambda f: getattr(base, f)  # noqa: E731
        if index:
            a = np.array(target.get(field, current(field)), dtype=float)
            a[index] = value
            target[field] = a
        else:
            target[field] = np.array(value, dtype=float) if isinstance(value, list) else value
    if anchors:
        args = symmetric_parameters(base)
        missing = [a for a in ANCHOR_ARGS[:5] if a not in anchors]
        if args is None and missing:
            raise SweepSpecError(
                f"anchors.{missing[0]}: the base design does not have the symmetric layout; give all of "
                + ", ".join(f"anchors.{a}" for a in ANCHOR_ARGS[:5])
            )
        args = dict(args or {"base_anchor_z": 0.0, "platform_anchor_z": 0.0}, **anchors)
        d = HexapodDesign.symmetric(**args, **_other_fields(base))
        top.setdefault("base_anchors", d.base_anchors)
        top.setdefault("platform_anchors", d.platform_anchors)
        top.setdefault("home_pose", d.home_pose)
    for body, changes in bodies.items():
        top[body] = dataclasses.replace(getattr(base, body), **changes)
    return dataclasses.replace(base, **top)
