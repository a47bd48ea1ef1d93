"""Property-based suite, files (issue 11): ``load_design`` and ``save_design`` on hostile design files and paths,
``SimulationResult.load`` on garbage, truncated and foreign ``.npz`` files, and the result's methods.

A refused file must raise a :class:`~hexapod_pin.HexapodError` (with its builtin) naming the file.
"""

from __future__ import annotations

import io
import json
import math
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from properties.outcome import PROPS, Arg, bad, check_outcome, extreme, fail, ok
from properties.specs import covers
from properties.strategies_arrays import DESIGN, scalars
from properties.strategies_designs import designs

import hexapod_pin as hp
from hexapod_pin.design.files import design_to_toml

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TMP = Path(tempfile.mkdtemp(prefix="hexapod-props-"))
REFERENCE_TOML = design_to_toml(DESIGN)
REFERENCE_DATA = tomllib.loads(REFERENCE_TOML)


# ------------------------------------------------------------------------------------------------ TOML writer
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(data: dict[str, Any], prefix: str = "") -> str:
    """A TOML document of ``data`` (tables as ``[a.b]`` headers, everything else inline)."""
    lines = [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            name = f"{prefix}{json.dumps(k)}"
            lines.append(f"\n[{name}]")
            lines.append(toml_text(v, name + "."))
    return "\n".join(lines)


def _key_paths(d: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for k, v in d.items():
        out.append((*prefix, k))
        if isinstance(v, dict):
            out += _key_paths(v, (*prefix, k))
    return out


KEY_PATHS = _key_paths(REFERENCE_DATA)
HOSTILE_VALUES = [
    10**400,
    -(10**400),
    2**63,
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e-300,
    0,
    True,
    "0.5",
    "",
    [],
    [[]],
    [1.0, "x"],
    [[0.0, 0.0, 0.0]] * 7,
    [[0.0, 0.0]] * 6,
    {"a": 1},
]


def _mutate(data: dict[str, Any], path: tuple[str, ...], action: str, value: Any) -> dict[str, Any]:
    out = json.loads(json.dumps(data))
    node = out
    for p in path[:-1]:
        node = node[p]
    if action == "delete":
        del node[path[-1]]
    elif action == "add":
        node[path[-1] + "_extra"] = 1.0
    else:
        node[path[-1]] = value
    return out


@st.composite
def design_files(draw) -> tuple[bytes, int, str]:
    """Bytes of a design file, its kind and a label: the reference file, a mutated key (deleted, replaced by a
    hostile value, an extra key), a hostile name, binary or non-UTF-8 bytes, a truncated file."""
    choice = draw(st.integers(0, 9))
    if choice == 0:
        return REFERENCE_TOML.encode(), hp_ok, "reference"
    if choice <= 4:
        path = draw(st.sampled_from(KEY_PATHS))
        action = draw(st.sampled_from(["delete", "replace", "replace", "add"]))
        value = draw(st.sampled_from(HOSTILE_VALUES))
        data = _mutate(REFERENCE_DATA, path, action, value)
        return toml_text(data).encode(), hp_extreme, f"{action} {'.'.join(path)} = {value!r}"[:80]
    if choice == 5:
        name = draw(st.sampled_from(["a-->b", "<robot name='x'/>", "]]><!--", "\u2603 \x7f", "x" * 5000, "\\n\n"]))
        data = dict(REFERENCE_DATA, name=name)
        return toml_text(data).encode(), hp_ok, f"name={name[:20]!r}"
    if choice == 6:
        return draw(st.binary(max_size=200)), hp_extreme, "binary"
    if choice == 7:
        return b"\xff\xfe\x00name = 'x'\n" + REFERENCE_TOML.encode("utf-16"), hp_extreme, "non-UTF-8"
    if choice == 8:
        k = draw(st.integers(0, len(REFERENCE_TOML) - 1))
        return REFERENCE_TOML[:k].encode(), hp_extreme, f"truncated at {k}"
    text = REFERENCE_TOML.replace("mass_kg = 7.0", "mass_kg = " + "9" * 400)
    return text.encode(), hp_extreme, "400-digit mass"


hp_ok, hp_extreme = 0, 1
_counter = iter(range(10**9))


def write_file(content: bytes, suffix: str = ".toml") -> Path:
    p = TMP / f"f{next(_counter)}{suffix}"
    p.write_bytes(content)
    return p


def _file_arg(path: Path, kind: int, label: str) -> Arg:
    return Arg(path, kind, names=(str(path), path.name), label=label)


SPECIAL_PATHS = [
    (TMP / "missing.toml", "missing"),
    (TMP, "a directory"),
    (TMP / "f-notadir.toml" / "x.toml", "under a file"),
]
(TMP / "f-notadir.toml").write_text("x")


@covers("load_design")
@PROPS
@given(f=design_files(), special=st.integers(0, 9))
def test_load_design(f: tuple[bytes, int, str], special: int) -> None:
    content, kind, label = f
    if special < len(SPECIAL_PATHS):
        path, label = SPECIAL_PATHS[special]
        arg = _file_arg(path, 2, label)
    else:
        arg = _file_arg(write_file(content), kind, label)
    check_outcome(hp.load_design, arg)


@covers("save_design")
@PROPS
@given(
    design=designs(),
    where=st.sampled_from(
        [ok("file"), ok("new folder"), extreme("under a file"), extreme("a directory"), bad(None), bad(1.0)]
    ),
)
def test_save_design(design: Arg, where: Arg) -> None:
    """Save, then (if it saved) load again: the same design (near-degenerate ones included)."""
    n = next(_counter)
    target = {
        "file": TMP / f"s{n}.toml",
        "new folder": TMP / f"d{n}" / "s.toml",
        "under a file": TMP / "f-notadir.toml" / "s.toml",
        "a directory": TMP,
    }.get(where.value, where.value)
    path = Arg(target, where.kind, names=(str(target), "path"), label=str(where.value))
    out = check_outcome(hp.save_design, design, path)
    if out is not None:
        back = check_outcome(hp.load_design, out)
        if back is not None and back != design.value:
            fail(f"save_design then load_design changed the design {design.label}", fn="save_design", kind="round trip")


# ------------------------------------------------------------------------------------------------ results
def _result() -> hp.SimulationResult:
    plant = hp.Plant(DESIGN, dt=1e-3)
    return hp.simulate(plant, None, duration=0.005)


RESULT = _result()
RESULT_PATH = RESULT.save(TMP / "result.npz")
RESULT_BYTES = RESULT_PATH.read_bytes()


def _npz(**arrays: Any) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _zip(name: str, data: bytes) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr(name, data)
    return buf.getvalue()


_good = {k: getattr(RESULT, k) for k in hp.SimulationResult._ARRAYS}
FOREIGN_NPZ = {
    "foreign keys": _npz(a=np.zeros(3)),
    "missing events": _npz(**_good, info=json.dumps({})),
    "events not JSON": _npz(**_good, events="[not json", info="{}"),
    "info a list": _npz(**_good, events="[]", info="[1, 2]"),
    "events a number": _npz(**_good, events="3", info="{}"),
    "object array": _npz(**{**_good, "t": np.array([object()], dtype=object)}, events="[]", info="{}"),
    "t as strings": _npz(**{**_good, "t": np.array(["a", "b"])}, events="[]", info="{}"),
    "pose wrong shape": _npz(**{**_good, "pose": np.zeros((2, 5))}, events="[]", info="{}"),
    "pose NaN": _npz(**{**_good, "pose": np.full_like(_good["pose"], np.nan)}, events="[]", info="{}"),
    "zip of text": _zip("t.npy", b"hello"),
    "plain .npy": (lambda b: (np.save(b, np.zeros(3)), b.getvalue())[1])(io.BytesIO()),
    "empty": b"",
    "text": b"not a zip file at all",
}


@st.composite
def result_files(draw) -> Arg:
    choice = draw(st.integers(0, 4))
    if choice == 0:
        k = draw(st.integers(0, len(RESULT_BYTES) - 1))
        p = write_file(RESULT_BYTES[:k], ".npz")
        return _file_arg(p, 2, f"truncated at {k}")
    if choice == 1:
        k = draw(st.integers(0, len(RESULT_BYTES) - 1))
        b = bytearray(RESULT_BYTES)
        b[k] ^= 0xFF
        return _file_arg(write_file(bytes(b), ".npz"), 1, f"byte {k} flipped")
    if choice == 2:
        return _file_arg(write_file(draw(st.binary(max_size=300)), ".npz"), 1, "binary")
    if choice == 3:
        label = draw(st.sampled_from(sorted(FOREIGN_NPZ)))
        return _file_arg(write_file(FOREIGN_NPZ[label], ".npz"), 2, label)
    return draw(
        st.sampled_from(
            [
                _file_arg(RESULT_PATH, 0, "genuine"),
                _file_arg(TMP / "missing.npz", 2, "missing"),
                _file_arg(TMP, 2, "a directory"),
                Arg(None, 2, label="None"),
            ]
        )
    )


@covers("SimulationResult")
@PROPS
@given(path=result_files())
def test_simulation_result_load(path: Arg) -> None:
    res = check_outcome(hp.SimulationResult.load, path)
    if res is not None:  # a loaded result is usable
        check_outcome(res.metrics)


@covers("SimulationResult")
@PROPS
@given(
    settle=scalars(st.floats(0.0, 0.01)),
    where=st.sampled_from([ok("file"), extreme("under a file"), extreme("a directory"), bad(None)]),
)
def test_simulation_result_methods(settle: Arg, where: Arg) -> None:
    check_outcome(RESULT.metrics, settle=settle)
    check_outcome(RESULT.deviation)
    target = {
        "file": TMP / f"r{next(_counter)}.npz",
        "under a file": TMP / "f-notadir.toml" / "r.npz",
        "a directory": TMP,
    }
    t = target.get(where.value, where.value)
    out = check_outcome(RESULT.save, Arg(t, where.kind, names=(str(t), "path"), label=str(where.value)))
    if out is not None:  # the returned path is the file written, and it loads back to the same result
        back = check_outcome(hp.SimulationResult.load, out)
        if back is not None and not (np.array_equal(back.pose, RESULT.pose) and back.events == RESULT.events):
            fail(f"SimulationResult.save({t}) then load: another result", fn="SimulationResult.save", kind="round trip")
