"""Load and save designs as human-readable TOML files, units in the key names.

The format (``urdf/reference_design.toml`` is an example)::

    format = "hexapod_pin.design"
    version = 1
    name = "reference"

    [geometry]
    base_anchors_m = [[x, y, z], ...]        # 6 U-joint centres u_i in {B}
    platform_anchors_m = [[x, y, z], ...]    # 6 spherical-joint centres o_i in {M}
    home_pose = [x_m, y_m, z_m, alpha_rad, beta_rad, gamma_rad]

    [legs]
    length_min_m, length_max_m, u_joint_limit_rad, spherical_joint_limit_rad, screw_lead_m_per_rev,
    diameter_m (optional, default 0.07)

    [motor]
    torque_continuous_Nm, torque_peak_Nm, speed_max_rad_per_s

    [limits]
    max_condition_number, min_leg_clearance_m (optional, default 0.005)

    [bodies.support]   # also spindle, cylinder, platform, payload (the payload table is optional)
    mass_kg, com_m = [x, y, z], inertia_kg_m2 = [[...], [...], [...]]   # about the centre of gravity

Angles may also be given in degrees (``*_deg`` instead of ``*_rad``, ``home_pose_deg`` with angles in
degrees) and the motor speed in rpm (``speed_max_rpm``). Errors name the file and the key path.

A design file is untrusted input (``docs/security.md``): :func:`load_design` reads at most
:data:`MAX_FILE_BYTES` of UTF-8 text with :mod:`tomllib` only, checks every value's type and range where it is
read, and raises :class:`~hexapod_pin.errors.DesignError` naming the file and the key for anything else.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from ..errors import DesignError
from .hexapod import HexapodDesign, RigidBody

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

FORMAT = "hexapod_pin.design"
VERSION = 1
BODIES = ("support", "spindle", "cylinder", "platform", "payload")

# design field -> (section, key, unit conversions accepted: key suffix -> factor to SI)
_SCALARS: dict[str, tuple[str, str, dict[str, float]]] = {
    "leg_length_min": ("legs", "length_min", {"_m": 1.0}),
    "leg_length_max": ("legs", "length_max", {"_m": 1.0}),
    "u_joint_limit": ("legs", "u_joint_limit", {"_rad": 1.0, "_deg": math.pi / 180.0}),
    "spherical_joint_limit": ("legs", "spherical_joint_limit", {"_rad": 1.0, "_deg": math.pi / 180.0}),
    "screw_lead": ("legs", "screw_lead", {"_m_per_rev": 1.0}),
    "motor_torque_continuous": ("motor", "torque_continuous", {"_Nm": 1.0}),
    "motor_torque_peak": ("motor", "torque_peak", {"_Nm": 1.0}),
    "motor_speed_max": ("motor", "speed_max", {"_rad_per_s": 1.0, "_rpm": math.pi / 30.0}),
    "max_condition_number": ("limits", "max_condition_number", {"": 1.0}),
    "leg_diameter": ("legs", "diameter", {"_m": 1.0}),
    "min_leg_clearance": ("limits", "min_leg_clearance", {"_m": 1.0}),
}
#: Fields a file may leave out (files written before they existed): the design's defaults apply.
_OPTIONAL = {"leg_diameter", "min_leg_clearance"}
_SECTIONS = {"geometry", "legs", "motor", "limits", "bodies"}
#: Largest design file read [bytes]; the reference file is about 3 kB.
MAX_FILE_BYTES = 1 << 20


def _err(path: Path | str, key: str, value: Any, reason: str) -> DesignError:
    return DesignError(f"{path}: {key}", _shown(value), reason)


def _shown(value: Any) -> Any:
    """``value`` for an error message: itself if its ``repr`` is short, else a short description of it."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 1024:
        try:
            digits = str(len(str(abs(value))))
        except ValueError:  # str() refuses integers over sys.get_int_max_str_digits() digits
            digits = "over 4300"
        return f"<integer of {digits} digits>"
    try:
        text = repr(value)
    except ValueError:  # such an integer inside a list
        return f"<{type(value).__name__}>"
    return value if len(text) <= 200 else f"<{type(value).__name__}: {text[:120]}...>"


def _unknown(src: Path | str, prefix: str, key: str, table: dict[str, Any]) -> DesignError:
    """The error for a key the format does not know: the file's key and value shown escaped and shortened."""
    shown = key if key.isprintable() else repr(key)[1:-1]  # no raw line breaks or terminal escapes in a message
    return _err(src, prefix + (shown if len(shown) <= 80 else shown[:80] + "..."), table[key], "unknown key")


def _number(src: Path | str, key: str, v: Any) -> float:
    """``v`` as a finite float; a bool, a non-number, inf, nan or an integer beyond the float range is refused."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(src, key, v, "expected a number")
    try:
        x = float(v)
    except OverflowError:
        raise _err(src, key, v, "out of the floating-point range") from None
    if not math.isfinite(x):
        raise _err(src, key, x, "must be finite")
    return x


def _matrix(src: Path | str, key: str, v: Any, rows: int | None, cols: int) -> list[Any]:
    ok = isinstance(v, list) and all(isinstance(r, list) and len(r) == cols for r in v)
    if cols == 0:
        ok = isinstance(v, list)
    if not ok or (rows is not None and len(v) != rows):
        shape = f"{rows} x {cols}" if cols else f"{rows}"
        raise _err(src, key, v, f"expected an array of shape {shape}")
    flat = [x for r in v for x in r] if cols else v
    for x in flat:
        _number(src, key, x)
    return v


def _pick(src: Path | str, table: dict[str, Any], section: str, key: str, units: dict[str, float]) -> tuple[float, str]:
    """The value in SI and the key it was read from."""
    found = [(key + suf, f) for suf, f in units.items() if key + suf in table]
    if len(found) != 1:
        opts = " or ".join(f"{section}.{key}{s}" for s in units)
        raise _err(src, opts, None, "missing" if not found else "given twice in different units")
    name, factor = found[0]
    return _number(src, f"{section}.{name}", table[name]) * factor, f"{section}.{name}"


def design_from_dict(data: dict[str, Any], source: Path | str = "<design>") -> HexapodDesign:
    """Build a design from the parsed TOML mapping; errors name ``source`` and the key path."""
    if not isinstance(data, dict):
        raise _err(source, "(top level)", type(data).__name__, "expected a table (a mapping of keys to values)")
    if data.get("format") != FORMAT:
        raise _err(source, "format", data.get("format"), f"expected {FORMAT!r}")
    if type(data.get("version")) is not int or data.get("version") != VERSION:
        raise _err(source, "version", data.get("version"), f"expected {VERSION}")
    unknown = set(data) - _SECTIONS - {"format", "version", "name"}
    if unknown:
        raise _unknown(source, "", sorted(unknown)[0], data)
    for s in _SECTIONS:
        if not isinstance(data.get(s), dict):
            raise _err(source, s, data.get(s), "missing table")
    used: dict[str, set[str]] = {s: set() for s in _SECTIONS}
    key_of: dict[str, str] = {  # design field -> the key path it was read from
        "base_anchors": "geometry.base_anchors_m",
        "platform_anchors": "geometry.platform_anchors_m",
        "base_anchors/platform_anchors": "geometry.base_anchors_m / geometry.platform_anchors_m",
        "spindle": "bodies.spindle",
    }
    geo = data["geometry"]
    fields: dict[str, Any] = {}
    fields["base_anchors"] = _matrix(source, "geometry.base_anchors_m", geo.get("base_anchors_m"), 6, 3)
    fields["platform_anchors"] = _matrix(source, "geometry.platform_anchors_m", geo.get("platform_anchors_m"), 6, 3)
    used["geometry"] |= {"base_anchors_m", "platform_anchors_m"}
    if ("home_pose" in geo) == ("home_pose_deg" in geo):
        raise _err(source, "geometry.home_pose or geometry.home_pose_deg", None, "give exactly one")
    key = "home_pose" if "home_pose" in geo else "home_pose_deg"
    hp = [_number(source, f"geometry.{key}", x) for x in _matrix(source, f"geometry.{key}", geo[key], 6, 0)]
    if key == "home_pose_deg":
        hp = hp[:3] + [math.radians(a) for a in hp[3:]]
    fields["home_pose"] = hp
    used["geometry"].add(key)
    key_of["home_pose"] = f"geometry.{key}"
    for f, (section, k, units) in _SCALARS.items():
        if f in _OPTIONAL and not any(k + s in data[section] for s in units):
            continue
        fields[f], key_of[f] = _pick(source, data[section], section, k, units)
        used[section] |= {k + s for s in units}
    bodies = data["bodies"]
    for name in BODIES:
        t = bodies.get(name)
        if name == "payload" and t is None:
            fields[name] = None  # an empty platform: the table is optional
            continue
        if not isinstance(t, dict):
            raise _err(source, f"bodies.{name}", t, "missing table")
        extra = set(t) - {"mass_kg", "com_m", "inertia_kg_m2"}
        if extra:
            raise _unknown(source, f"bodies.{name}.", sorted(extra)[0], t)
        try:
            fields[name] = RigidBody(
                _number(source, f"bodies.{name}.mass_kg", t.get("mass_kg")),
                _matrix(source, f"bodies.{name}.com_m", t.get("com_m"), 3, 0),
                _matrix(source, f"bodies.{name}.inertia_kg_m2", t.get("inertia_kg_m2"), 3, 3),
                name=name,
            )
        except DesignError as e:
            if e.field.startswith(str(source)):
                raise
            sub = e.field.split(".", 1)[1]
            suffix = {"mass": "mass_kg", "com": "com_m", "inertia": "inertia_kg_m2"}[sub]
            raise _err(source, f"bodies.{name}.{suffix}", e.value, e.reason) from e
    used["bodies"] = set(BODIES)
    for s in _SECTIONS:
        extra = set(data[s]) - used[s]
        if extra:
            k = sorted(extra)[0]
            raise _unknown(source, f"{s}.", k, data[s])
    name = data.get("name", "custom")
    if not isinstance(name, str):
        raise _err(source, "name", name, "expected a string")
    try:
        return HexapodDesign(name=name, **fields)
    except DesignError as e:
        key = key_of.get(e.field, e.field)
        value = e.value if key == "name" else _raw(data, key, e.value)  # the name's value as check_name shows it
        raise _err(source, key, value, e.reason) from e


def _raw(data: dict[str, Any], key: str, default: Any) -> Any:
    """The value at a dotted key path as written in the file (in the file's unit), else ``default``."""
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def load_design(path: str | Path) -> HexapodDesign:
    """Read a design file (TOML). Raises :class:`DesignError` naming the file and the key path."""
    if not isinstance(path, (str, Path)):
        raise DesignError("path", path, "expected the design file's path (str or pathlib.Path)")
    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise DesignError(str(path), None, f"cannot read the design file: {e.strerror or e}") from e
    if len(raw) > MAX_FILE_BYTES:
        raise DesignError(str(path), None, f"larger than {MAX_FILE_BYTES} bytes: not a design file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DesignError(str(path), None, f"not UTF-8 text (byte {raw[e.start]:#04x} at offset {e.start})") from e
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as e:  # RecursionError: arrays nested too deeply
        raise DesignError(str(path), None, f"not valid TOML: {e}") from e
    except ValueError as e:  # int() refusing a literal of more than sys.get_int_max_str_digits() digits
        raise DesignError(str(path), None, f"not a design file: {str(e).split(';')[0]}") from e
    return design_from_dict(data, path)


def _t(x: float) -> str:
    x = float(x)
    return repr(0.0 if x == 0.0 else x)


def _row(a: Any) -> str:
    return "[" + ", ".join(_t(x) for x in a) + "]"


def _rows(m: Any) -> str:
    return "[\n" + "".join(f"    {_row(r)},\n" for r in m) + "]"


def design_to_toml(design: HexapodDesign) -> str:
    """The design as TOML text (deterministic; floats written to round-trip exactly)."""
    d = design
    deg = math.degrees
    out = [
        "# hexapod_pin design file. SI units; each key names its unit. Frames: {B} base, {M} platform (TCP).",
        f'format = "{FORMAT}"',
        f"version = {VERSION}",
        f"name = {_quote(d.name)}",
        "",
        "[geometry]",
        "# U-joint centres u_i in {B} [m]",
        f"base_anchors_m = {_rows(d.base_anchors)}",
        "# spherical-joint centres o_i in {M} [m]",
        f"platform_anchors_m = {_rows(d.platform_anchors)}",
        "# platform pose relative to {B} at which the joints are at their neutral angles [m, m, m, rad, rad, rad]",
        f"home_pose = {_row(d.home_pose)}",
        "",
        "[legs]",
        f"length_min_m = {_t(d.leg_length_min)}",
        f"length_max_m = {_t(d.leg_length_max)}",
        f"u_joint_limit_rad = {_t(d.u_joint_limit)}  # {deg(d.u_joint_limit):.4g} deg, each U-joint axis",
        f"spherical_joint_limit_rad = {_t(d.spherical_joint_limit)}  # {deg(d.spherical_joint_limit):.4g} deg cone",
        f"screw_lead_m_per_rev = {_t(d.screw_lead)}  # pitch P = {d.pitch:.6g} m/rad",
        f"diameter_m = {_t(d.leg_diameter)}  # outer diameter: each leg is a capsule of it (interference)",
        "",
        "[motor]",
        f"torque_continuous_Nm = {_t(d.motor_torque_continuous)}",
        f"torque_peak_Nm = {_t(d.motor_torque_peak)}",
        f"speed_max_rad_per_s = {_t(d.motor_speed_max)}  # {d.motor_speed_max * 30 / math.pi:.6g} rpm",
        "",
        "[limits]",
        "# largest scaled condition number of J_p allowed in the workspace",
        f"max_condition_number = {_t(d.max_condition_number)}",
        "# smallest clearance between two legs, and between a leg and a plate [m]",
        f"min_leg_clearance_m = {_t(d.min_leg_clearance)}",
    ]
    notes = {
        "support": "lower support with motor stator, in {L_i} (origin u_i, z along the leg)",
        "spindle": "spindle with motor rotor, in {S_i}; inertia_kg_m2[2][2] is C",
        "cylinder": "cylinder with ball-screw nut, in {C_i} (origin at the upper joint centre)",
        "platform": "upper platform, in {M}",
        "payload": "payload, in {M}; com_m is the offset s",
    }
    for name in BODIES:
        b: RigidBody | None = getattr(d, name)
        if b is None:
            out += ["", f"# no [bodies.{name}]: {notes[name].split(',')[0]} absent"]
            continue
        out += [
            "",
            f"[bodies.{name}]",
            f"# {notes[name]}; inertia about the centre of gravity",
            f"mass_kg = {_t(b.mass)}",
            f"com_m = {_row(b.com)}",
            f"inertia_kg_m2 = {_rows(b.inertia)}",
        ]
    return "\n".join(out) + "\n"


def _quote(s: str, key: str = "name") -> str:
    """A TOML basic string: JSON's escapes (``\\n``, ``\\"``, ``\\uXXXX``) are valid TOML escapes.

    A lone surrogate (not a Unicode scalar value) has no TOML form: :class:`DesignError` naming ``key``.
    """
    if any("\ud800" <= c <= "\udfff" for c in s):
        raise DesignError(key, s, "a lone surrogate cannot be written to TOML")
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")  # TOML also forbids a raw DEL


def save_design(design: HexapodDesign, path: str | Path) -> Path:
    """Write the design to ``path`` as TOML (parent folders created), atomically: a failed save leaves the old
    file untouched; return the path.

    Raises:
        InputTypeError: if ``design`` is not a :class:`~hexapod_pin.design.hexapod.HexapodDesign` or ``path`` not a
        path.
        OutputFileError: naming ``path`` if it cannot be written (a folder, under a regular file, no permission).
    """
    from .._checks import require_design
    from ..atomic_io import as_path, atomic_write

    require_design(design)
    path = as_path(path)
    return atomic_write(path, design_to_toml(design))
