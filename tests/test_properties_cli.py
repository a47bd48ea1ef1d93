"""Property-based suite, command line (issue 11): every subcommand of ``hexapod-pin`` (``cli.main(argv)``), plus
``python -m hexapod_pin`` (``__main__.main``) and ``python -m hexapod_pin.studies`` (``study_command.main``), fed
hostile argv lists and hostile design files.

The property (:func:`check_cli`): exit status 0 (1 for ``ik --check`` outside the workspace) with valid JSON on
stdout where the command prints JSON (no NaN or Infinity, every number finite), or exit status 2 with one error
line on stderr and no traceback. argparse's own usage errors print their usage block before that line; the
block is accepted, the last line must be the error. Nothing may escape ``main`` but argparse's ``SystemExit``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import subprocess
import sys
import traceback
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure
from properties import outcome
from properties.outcome import PROPS, OutcomeError, fail
from properties.strategies_arrays import DESIGN, HOME
from test_properties_files import REFERENCE_TOML, TMP, write_file

import hexapod_pin as hp
from hexapod_pin import __main__ as package_main
from hexapod_pin import cli, study_command

# ------------------------------------------------------------------------------------------------ rendering
#: Rendering a figure (matplotlib's tick and text layout: 1-5 s per figure) is most of a valid ``simulate`` or
#: ``workspace`` run and the same code for every valid run of one kind, while the package's part (the data and
#: the plot calls with it, the write through ``atomic_io``, the error handling) does not depend on it. So each
#: kind of run (the argv words below and the figure's index in the run) renders in full once per session; later
#: runs of that kind save a blank figure into the same file object (``tight_layout`` skipped).
_RENDER_KEYS = ("simulate", "workspace", "view", "isolation", "tracking", "--duration", "--resolution", "--kind")
_RENDERED: set[tuple] = set()
_render: dict[str, object] = {"key": None, "figure": 0}
_real_savefig, _real_tight_layout = Figure.savefig, Figure.tight_layout


def _render_key(argv: Sequence[str]) -> tuple:
    return tuple(
        (w, argv[i + 1] if w.startswith("--") and i + 1 < len(argv) else "")
        for i, w in enumerate(argv)
        if w in _RENDER_KEYS
    )


def _render_in_full() -> bool:
    return (_render["key"], _render["figure"]) not in _RENDERED


def _savefig(self: Figure, fname: object, *args: object, **kwargs: object) -> object:
    full = _render_in_full()
    _RENDERED.add((_render["key"], _render["figure"]))
    _render["figure"] = int(_render["figure"]) + 1  # type: ignore[call-overload]
    if full:
        return _real_savefig(self, fname, *args, **kwargs)
    return _real_savefig(Figure(figsize=self.get_size_inches()), fname, *args, **kwargs)


def _tight_layout(self: Figure, *args: object, **kwargs: object) -> None:
    if _render_in_full():
        _real_tight_layout(self, *args, **kwargs)


@pytest.fixture(autouse=True, scope="module")
def _bounded_rendering():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", _savefig)
        mp.setattr(Figure, "tight_layout", _tight_layout)
        yield


# ------------------------------------------------------------------------------------------------ files
B_HOME = hp.inverse_kinematics(DESIGN, HOME).b
RESULT_FILE = TMP / "cli-result.npz"
hp.simulate(hp.Plant(DESIGN, dt=1e-3), None, duration=0.003).save(RESULT_FILE)
DESIGN_FILES = {
    "reference": write_file(REFERENCE_TOML.encode()),
    "binary": write_file(bytes(range(256))),
    "non-UTF-8": write_file(b"\xff\xfe\xfa" + REFERENCE_TOML.encode("latin-1")),
    "400 digits": write_file(REFERENCE_TOML.replace("mass_kg = 7.0", "mass_kg = " + "9" * 400).encode()),
    "missing key": write_file(REFERENCE_TOML.replace("length_max_m = 0.9\n", "").encode()),
    "wrong type": write_file(REFERENCE_TOML.replace("length_max_m = 0.9", 'length_max_m = "0.9"').encode()),
    "nan": write_file(REFERENCE_TOML.replace("mass_kg = 7.0", "mass_kg = nan").encode()),
    "xml name": write_file(REFERENCE_TOML.replace('name = "reference"', 'name = "a-->b <x/> ]]> &amp;"').encode()),
    "empty": write_file(b""),
    "missing": TMP / "no-such-design.toml",
    "a directory": TMP,
}
RESULT_FILES = {
    "genuine": RESULT_FILE,
    "garbage": write_file(b"PK\x03\x04garbage", ".npz"),
    "truncated": write_file(RESULT_FILE.read_bytes()[:300], ".npz"),
    "missing": TMP / "no-such-result.npz",
}
UNDER_A_FILE = TMP / "cli-notadir"
UNDER_A_FILE.write_text("x")


# ------------------------------------------------------------------------------------------------ the property
def _reject_constant(c: str) -> float:
    raise ValueError(f"non-finite JSON constant {c}")


def _finite_json(x: object) -> bool:
    if isinstance(x, float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(_finite_json(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite_json(v) for v in x)
    return True


def _meta(main: Callable, argv: list[str], what: object) -> dict:
    kind = type(what).__name__ if isinstance(what, BaseException) else f"exit {what}"
    return {"fn": f"{main.__module__}.main", "kind": kind, "args": {"argv": " ".join(argv)[:300]}}


def run_main(main: Callable[[Sequence[str]], int], argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        except Exception as e:
            tb = "".join(traceback.format_exception_only(type(e), e)).strip()
            fail(f"main({argv!r}) let {type(e).__name__} escape (a traceback): {tb[:400]}", **_meta(main, argv, e))
            return -1, out.getvalue(), err.getvalue()
    return rc, out.getvalue(), err.getvalue()


def check_cli(main: Callable[[Sequence[str]], int], argv: list[str], *, json_out: bool = False) -> tuple[int, str]:
    """Run ``main(argv)`` and check the command-line property; return the status and stdout."""
    _render["key"], _render["figure"] = _render_key(argv), 0
    rc, out, err = run_main(main, argv)
    if rc == -1:  # collect mode: the escape was recorded
        return rc, out
    where = f"main({argv!r})"
    if "Traceback" in err or "Traceback" in out:
        return fail(f"{where} printed a traceback: {err[-400:]}", **_meta(main, argv, rc)), out
    if rc == 2:
        lines = [ln for ln in err.strip().splitlines() if ln.strip()]
        if not lines:
            return fail(f"{where} exited 2 with nothing on stderr", **_meta(main, argv, rc)), out
        if lines[0].startswith("usage:"):  # argparse: its usage block, then one error line
            if ": error: " not in lines[-1]:
                return fail(f"{where}: a usage error without its error line: {err!r}", **_meta(main, argv, rc)), out
        elif len(lines) != 1 or "error" not in lines[0]:
            return fail(
                f"{where} exited 2 with {len(lines)} lines on stderr (one expected): {err[:600]!r}",
                **_meta(main, argv, rc),
            ), out
        return rc, out
    if rc == 1 and "--check" in argv:
        pass
    elif rc != 0:
        return fail(f"{where} exited {rc}; stderr: {err[:400]!r}", **_meta(main, argv, rc)), out
    if json_out and "--help" not in argv and "-h" not in argv:
        try:
            data = json.loads(out, parse_constant=_reject_constant)
        except ValueError as e:
            return fail(
                f"{where} exited {rc} but printed no valid JSON ({e}): {out[:400]!r}", **_meta(main, argv, rc)
            ), out
        if not _finite_json(data):
            return fail(f"{where} printed a non-finite number: {out[:400]!r}", **_meta(main, argv, rc)), out
    return rc, out


# ------------------------------------------------------------------------------------------------ argv pieces
HOSTILE_NUMBERS = ["1e200", "-1e200", "nan", "inf", "-inf", "1e-300", "1" + "0" * 400, "abc", "", "0x10", "--", "1e309"]


def numbers(valid: Sequence[float], scale: float) -> st.SearchStrategy[str]:
    """A number on the command line: near a valid value (mostly) or hostile."""
    return st.one_of(
        st.tuples(st.sampled_from(list(valid)), st.floats(-1.0, 1.0)).map(lambda t: repr(t[0] + scale * t[1])),
        st.sampled_from(HOSTILE_NUMBERS),
    )


def six(valid: Sequence[float], scale: float) -> st.SearchStrategy[list[str]]:
    """Six numbers, each one near its valid value or hostile; sometimes fewer (argparse's nargs)."""
    return st.one_of(
        st.tuples(*[numbers([v], scale) for v in valid]).map(list),
        st.lists(numbers(list(valid), scale), min_size=0, max_size=5),
    )


def design_opt() -> st.SearchStrategy[list[str]]:
    return st.one_of(
        st.just([]),
        st.sampled_from(sorted(DESIGN_FILES)).map(lambda k: ["--design", str(DESIGN_FILES[k])]),
        st.just(["--design"]),
    )


def flags(*names: str) -> st.SearchStrategy[list[str]]:
    return st.lists(st.sampled_from(names), unique=True, max_size=len(names))


@st.composite
def ik_argv(draw) -> list[str]:
    argv = ["ik", *draw(six(HOME, 0.05))]
    argv += draw(flags("--deg", "--check"))
    if draw(st.booleans()):
        argv += ["--base-pose", *draw(six(np.zeros(6), 0.01))]
    return argv + draw(design_opt())


@st.composite
def fk_argv(draw) -> list[str]:
    argv = ["fk", *draw(six(B_HOME, 0.01))]
    argv += draw(flags("--deg", "--allow-mode-change"))
    if draw(st.booleans()):
        argv += ["--guess", *draw(six(HOME, 0.02))]
    if draw(st.booleans()):
        argv += ["--base-pose", *draw(six(np.zeros(6), 0.01))]
    return argv + draw(design_opt())


def out_path(suffix: str) -> st.SearchStrategy[list[str]]:
    return st.sampled_from(["file", "folder", "under a file", "a directory", "missing value"]).map(
        lambda k: {
            "file": ["-o", str(TMP / f"out{suffix}")],
            "folder": ["-o", str(TMP / "new" / f"out{suffix}")],
            "under a file": ["-o", str(UNDER_A_FILE / f"out{suffix}")],
            "a directory": ["-o", str(TMP)],
            "missing value": ["-o"],
        }[k]
    )


@st.composite
def urdf_argv(draw) -> list[str]:
    return ["urdf", *draw(out_path(".urdf")), *draw(flags("--moving-base")), *draw(design_opt())]


@st.composite
def workspace_argv(draw) -> list[str]:
    # Tiny resolutions only (or absurd ones, which must fail at once): a real map is slow, not hostile.
    argv = ["workspace", *draw(out_path(".png"))]
    argv += ["--resolution", draw(st.sampled_from(["2", "3", "1", "0", "-1", "10" * 6, "1" + "0" * 400, "2.5", "x"]))]
    argv += ["--kind", draw(st.sampled_from(["position", "orientation", "volume"]))]
    for opt, valid, scale in (
        ("--z", 0.75, 0.05),
        ("--gamma", 0.0, 10.0),
        ("--span", 0.1, 0.05),
        ("--span-deg", 10, 5),
    ):
        if draw(st.booleans()):
            argv += [opt, draw(numbers([valid], scale))]
    if draw(st.booleans()):
        argv += ["--angles", *draw(st.lists(numbers([0.0], 5.0), min_size=3, max_size=3))]
    return argv + draw(design_opt())


STUDY_DURATIONS = ["nan", "inf", "-1", "0", "1e200", "abc", "1" + "0" * 400, "1e-300", "0.003"]


@st.composite
def simulate_argv(draw) -> list[str]:
    # Real runs only with a 3 ms duration; the ladder and the rate sweep only with arguments refused before
    # they run (their runs are long and spawn processes).
    study = draw(st.sampled_from(["isolation", "tracking", "ladder", "rates", "bogus"]))
    argv = ["simulate", study, "--out", str(TMP / "study"), "--quiet"]
    if study in ("ladder", "rates"):
        argv += draw(
            st.sampled_from(
                [
                    ["--design", str(DESIGN_FILES["binary"])],
                    ["--design", str(DESIGN_FILES["400 digits"])],
                    ["--seed", "x"],
                    ["--duration"],
                    ["--help"],
                ]
            )
        )
        return argv
    argv += ["--duration", draw(st.sampled_from(STUDY_DURATIONS))]
    for opt, pool in (
        ("--rate", ["1000", "500", "nan", "0", "-1", "1e-300", "1e200", "x"]),
        ("--plant-dt", ["0.001", "0.0007", "0", "-1", "nan", "1e-300", "1e200"]),
        ("--delay-samples", ["0", "1", "-1", "1" + "0" * 18, "1" + "0" * 400, "x"]),
        ("--bandwidth", ["20", "0", "-5", "nan", "1e300"]),
        ("--payload-mass-error", ["0.1", "-1", "-2", "nan", "1e300"]),
        ("--seed", ["1", "-1", "1" + "0" * 40]),
        ("--clamp-until", ["0.001", "-1", "nan", "1e300"]),
    ):
        if draw(st.integers(0, 3)) == 0:
            argv += [opt, draw(st.sampled_from(pool))]
    argv += draw(flags("--predict", "--saturation"))
    argv += draw(st.sampled_from([[], ["--model", "full"], ["--sensors", "imu"], ["--model", "x"]]))
    return argv + draw(design_opt())


@st.composite
def view_argv(draw) -> list[str]:
    argv = ["view", "--no-wait", "--html", draw(st.sampled_from([str(TMP / "v.html"), str(UNDER_A_FILE / "v.html")]))]
    if draw(st.booleans()):
        argv += ["--pose", *draw(six(HOME, 0.02))]
    argv += draw(flags("--deg"))
    if draw(st.booleans()):
        argv += ["--result", str(RESULT_FILES[draw(st.sampled_from(sorted(RESULT_FILES)))])]
    return argv + draw(design_opt())


BENCH_ARGV = [["bench", "--help"], ["bench", "--out"], ["bench", "--bogus"], ["bench", "--quick", "x"], ["bench", "-h"]]
TOP_ARGV = [[], ["--help"], ["bogus"], ["ik"], ["fk", "1"], ["--version"], ["-x"], ["ik", "--design"]]


# ------------------------------------------------------------------------------------------------ tests
@PROPS
@given(argv=ik_argv())
def test_cli_ik(argv: list[str]) -> None:
    check_cli(cli.main, argv, json_out=True)


@PROPS
@given(argv=fk_argv())
def test_cli_fk(argv: list[str]) -> None:
    check_cli(cli.main, argv, json_out=True)


@PROPS
@given(argv=urdf_argv())
def test_cli_urdf(argv: list[str]) -> None:
    rc, out = check_cli(cli.main, argv)
    if rc == 0:  # the written URDF is well-formed XML, whatever the design's name
        path = Path(out.strip().removeprefix("wrote "))
        try:
            ET.parse(path)
        except ET.ParseError as e:
            fail(f"main({argv!r}) wrote a URDF that is not well-formed XML: {e}", **_meta(cli.main, argv, e))


@PROPS
@given(argv=workspace_argv())
def test_cli_workspace(argv: list[str]) -> None:
    check_cli(cli.main, argv)


@PROPS
@given(argv=simulate_argv())
def test_cli_simulate(argv: list[str]) -> None:
    check_cli(cli.main, argv)


@PROPS
@given(argv=view_argv())
def test_cli_view(argv: list[str]) -> None:
    check_cli(cli.main, argv)


@PROPS
@given(argv=st.sampled_from(BENCH_ARGV + TOP_ARGV))
def test_cli_bench_and_top_level(argv: list[str]) -> None:
    """``bench`` only with arguments that do not start the benchmarks; the top level without a subcommand."""
    check_cli(cli.main, argv)


@PROPS
@given(
    duration=st.sampled_from(["0", "-1", "nan", "inf", "1e200", "x", "1" + "0" * 400, "0.003"]),
    design=st.sampled_from(["", *sorted(DESIGN_FILES)]),
)
def test_package_main(duration: str, design: str) -> None:
    """``python -m hexapod_pin [DESIGN] --duration D``."""
    argv = ["--duration", duration] + ([str(DESIGN_FILES[design])] if design else [])
    check_cli(package_main.main, argv)


@PROPS
@given(argv=simulate_argv())
def test_studies_main(argv: list[str]) -> None:
    """``python -m hexapod_pin.studies STUDY ...``: the same argv as ``hexapod-pin simulate``."""
    check_cli(study_command.main, argv[1:])


def test_cli_subprocess_error_is_one_line() -> None:
    """Through a real process: a hostile design file gives status 2, one stderr line, no traceback."""
    r = subprocess.run(
        [sys.executable, "-m", "hexapod_pin.cli", "fk", *map(str, B_HOME), "--design", str(DESIGN_FILES["binary"])],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2, r
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr


def test_check_cli_catches_each_kind_of_failure(monkeypatch) -> None:
    """The helper itself."""
    monkeypatch.setattr(outcome, "COLLECT", None)  # raise, even in collect mode
    import pytest

    def tb(argv):
        raise IndexError("boom")

    def two_lines(argv):
        print("error: a\nerror: b", file=sys.stderr)
        return 2

    def nan_json(argv):
        print(json.dumps({"x": float("nan")}))
        return 0

    def huge_json(argv):
        print('{"x": 1e400}')
        return 0

    def rc3(argv):
        return 3

    def fine(argv):
        print(json.dumps({"x": 1.0}))
        return 0

    def one_line(argv):
        print("prog: error: x", file=sys.stderr)
        return 2

    for f in (tb, two_lines, nan_json, huge_json, rc3):
        with pytest.raises(OutcomeError):
            check_cli(f, [], json_out=True)
    assert check_cli(fine, [], json_out=True)[0] == 0
    assert check_cli(one_line, [], json_out=True)[0] == 2
