"""Property-based suite (issue 11), the package's own contract: the exception hierarchy, the coverage of
``hexapod_pin.__all__`` by the property tests, and self-tests of the property check :func:`check_outcome`."""

from __future__ import annotations

import dataclasses
import importlib
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from properties import outcome
from properties.outcome import BAD, EXTREME, OK, PROPS, OutcomeError, bad, check_outcome, extreme, ok
from properties.specs import COVERED, covers

import hexapod_pin as hp
from hexapod_pin.errors import HexapodError, InputError

# ------------------------------------------------------------------------------------------------ exceptions
#: Each exported exception -> the builtins it must also inherit (after HexapodError in the MRO: the errors
#: module's table) and a constructor call from the arguments of its signature's types.
EXCEPTIONS = {
    "HexapodError": ((), lambda cls, text, value: cls(text)),
    "InputError": ((ValueError,), lambda cls, text, value: cls(text)),
    "InputTypeError": ((ValueError, TypeError), lambda cls, text, value: cls(text)),
    "DesignError": ((ValueError,), lambda cls, text, value: cls(text, value, text)),
    "WorkspaceError": (
        (ValueError,),
        lambda cls, text, value: cls(3, text, float(value), 0.0, float(value), (1,), "m"),
    ),
    "LegInterferenceError": (  # a WorkspaceError: leg, partner (0..7: a leg or a plate), clearance, lower, index
        (ValueError,),
        lambda cls, text, value: cls(3, int(value) % 8 if math.isfinite(value) else 6, float(value), 0.005, (1,)),
    ),
    "SingularityError": ((ValueError,), lambda cls, text, value: cls(text, text, float(value))),
    "ConvergenceError": (
        (RuntimeError,),
        lambda cls, text, value: cls(text, int(value) if math.isfinite(value) else 0, float(value)),
    ),
    "AssemblyModeError": ((RuntimeError,), lambda cls, text, value: cls(text)),
    "SimulationError": ((RuntimeError,), lambda cls, text, value: cls(text, None if value > 0 else text)),
}


@covers(*EXCEPTIONS)
@PROPS
@given(
    name=st.sampled_from(sorted(EXCEPTIONS)),
    value=st.one_of(st.floats(), st.integers(-(10**30), 10**30)),
    text=st.text(max_size=20),
)
def test_exceptions(name: str, value: float, text: str) -> None:
    """The documented hierarchy (errors module table), and every constructor gives a printable message from the
    arguments of its signature's types (including NaN and infinite values)."""
    cls = getattr(hp, name)
    builtins, make = EXCEPTIONS[name]
    assert issubclass(cls, hp.HexapodError)
    for builtin in builtins:
        assert issubclass(cls, builtin) and cls.__mro__.index(builtin) > cls.__mro__.index(hp.HexapodError)
    err = make(cls, text, value)
    assert isinstance(str(err), str)


# ------------------------------------------------------------------------------------------------ coverage
def test_every_export_has_a_property() -> None:
    """A new export without a property fails here (add a table entry or a ``@covers`` test); so does a
    registered name that is not exported."""
    here = Path(__file__).parent
    for path in sorted(here.glob("test_properties*.py")):
        importlib.import_module(path.stem)
    assert set(COVERED) == set(hp.__all__), set(hp.__all__) ^ set(COVERED)
    for name, tests in COVERED.items():
        assert tests, name


# ------------------------------------------------------------------------------------------------ self-test
class _Fake(HexapodError, ValueError):
    pass


def test_check_outcome_catches_each_kind_of_failure(monkeypatch) -> None:
    """The helper itself: each way a function can break the property is caught, and the good outcomes pass."""
    monkeypatch.setattr(outcome, "COLLECT", None)  # raise, even in collect mode

    def returns_nan(x):
        return {"a": (np.array([1.0, math.nan]),)}

    def returns_inf_field(x):
        return dataclasses.make_dataclass("R", ["condition_number", "b"])(np.array([math.inf]), np.ones(2))

    def returns_nan_field(x):
        return dataclasses.make_dataclass("R", ["condition_number"])(np.array([math.nan]))

    def index_error(x):
        raise IndexError("index 7 is out of bounds")

    def unnamed(x):
        raise InputError("something is wrong")

    def named(x):
        raise InputError(f"x: expected a number, got {x!r}")

    def bare(x):
        raise HexapodError("x: no builtin")

    def physical(x):
        raise hp.WorkspaceError(2, "stroke", 1.0, 0.5, 0.9)

    def returns_fine(x):
        return np.ones(3)

    def fails(fn, *a, **k):
        with pytest.raises(OutcomeError):
            check_outcome(fn, *a, **k)

    fails(returns_nan, 1.0)
    fails(returns_nan_field, 1.0, _inf_ok=("condition_number",))
    fails(returns_inf_field, 1.0)
    check_outcome(returns_inf_field, 1.0, _inf_ok=("condition_number",))
    fails(index_error, 1.0)
    fails(index_error, bad(math.nan))
    fails(unnamed, bad(math.nan))
    fails(unnamed, extreme(1e300))
    fails(bare, bad(math.nan))
    fails(physical, bad(math.nan))  # a bad input must get an input error, not a physical one
    fails(returns_fine, bad(math.nan))  # a bad input must not be accepted
    fails(lambda x: (_ for _ in ()).throw(ValueError("x: plain")), bad("x"))
    assert check_outcome(named, bad(math.nan)) is None
    assert check_outcome(named, x=bad(math.nan)) is None
    assert check_outcome(physical, extreme(1e300)) is None
    assert check_outcome(returns_fine, ok(1.0)) is not None
    check_outcome(lambda x: _Fake("x = 1"), 1.0)  # returning an exception object is a result, not a raise
    # names must appear as words: "tx" does not name "t"; "measurement.pose" names "pose"
    fails(lambda t: (_ for _ in ()).throw(InputError("tx: bad")), bad(None))
    check_outcome(lambda pose: (_ for _ in ()).throw(InputError("measurement.pose: bad")), bad(None))
    assert {OK, EXTREME, BAD} == {0, 1, 2}
