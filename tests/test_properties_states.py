"""Property-based suite, the state types (issue 12): ``PlatformState`` and ``BaseState`` in place of the arrays give
every function of a state exactly what the arrays give, in the same order everywhere; a field a function does not
take must be zero; hostile fields are refused naming the field."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from properties.outcome import PROPS, check_outcome
from properties.prebuilt import INTERNAL, MODEL
from properties.specs import covers
from properties.strategies_arrays import BAD_SCALARS, DESIGN, HOME, arrays, vectors

import hexapod_pin as hp
from hexapod_pin.dynamics import newton_euler
from hexapod_pin.identification.regressor import payload_regressor

_POSE = vectors(HOME, np.array([0.03, 0.03, 0.03, 0.05, 0.05, 0.05]))
_VEC = vectors(np.zeros(6), 0.5)
_BASE = vectors(np.zeros(6), np.array([0.005, 0.005, 0.005, 0.01, 0.01, 0.01]))


def _same(x, y, path="result"):
    """Equal bit for bit, through dataclasses, named tuples and arrays."""
    if hasattr(x, "__dataclass_fields__"):
        for f in x.__dataclass_fields__:
            _same(getattr(x, f), getattr(y, f), f"{path}.{f}")
    elif isinstance(x, tuple):
        for k, (a, b) in enumerate(zip(x, y, strict=True)):
            _same(a, b, f"{path}[{k}]")
    elif isinstance(x, np.ndarray):
        assert np.array_equal(x, y, equal_nan=True), path
    else:
        assert x == y, path


@covers("PlatformState", "BaseState")
@PROPS
@given(p=_POSE, V=_VEC, A=_VEC, z=_BASE, Vb=_VEC, Ab=_VEC)
def test_states_give_what_the_arrays_give(p, V, A, z, Vb, Ab) -> None:
    """Each function of a state, called with the two states, returns exactly what it returns for the arrays."""
    P, B = hp.PlatformState(p, V, A), hp.BaseState(z, Vb, Ab)
    P0 = hp.PlatformState(p)
    tau = hp.inverse_dynamics(MODEL, p, V, A, z, Vb, Ab).servo_moments
    calls = [
        (hp.inverse_kinematics, (DESIGN, p, z), (DESIGN, P0, hp.BaseState(z))),
        (hp.platform_jacobian, (DESIGN, p, z), (DESIGN, P0, hp.BaseState(z))),
        (hp.leg_lengths_and_jacobian, (DESIGN, p, z), (DESIGN, P0, hp.BaseState(z))),
        (hp.leg_velocities, (DESIGN, p, V, z, Vb), (DESIGN, hp.PlatformState(p, V), hp.BaseState(z, Vb))),
        (hp.workspace_margins, (DESIGN, p, z), (DESIGN, P0, hp.BaseState(z))),
        (hp.singularity_measures, (DESIGN, p, z), (DESIGN, P0, hp.BaseState(z))),
        (hp.inverse_dynamics, (MODEL, p, V, A, z, Vb, Ab), (MODEL, P, B)),
        (hp.platform_dynamics, (MODEL, p, V, z, Vb), (MODEL, hp.PlatformState(p, V), hp.BaseState(z, Vb))),
        (hp.mass_matrix, (MODEL, p, z), (MODEL, P0, hp.BaseState(z))),
        (hp.forward_dynamics, (MODEL, p, V, tau, z, Vb, Ab), (MODEL, hp.PlatformState(p, V), tau, B)),
        (MODEL.tree_state, (p, V, A, z, Vb, Ab), (P, B)),
        (INTERNAL.servo_moments, (p, V, A, z, Vb, Ab), (P, B)),
        (newton_euler.inverse_dynamics, (DESIGN, p, V, A, z, Vb, Ab), (DESIGN, P, B)),
        (payload_regressor, (MODEL, p, V, A, z, Vb, Ab), (MODEL, P, B)),
    ]
    for fn, with_arrays, with_states in calls:
        _same(fn(*with_arrays), fn(*with_states), fn.__qualname__)
    # the base state by keyword, and a base at rest the same as none
    _same(hp.inverse_dynamics(MODEL, P, base=B), hp.inverse_dynamics(MODEL, p, V, A, z, Vb, Ab))
    _same(hp.inverse_dynamics(MODEL, P, hp.BaseState()), hp.inverse_dynamics(MODEL, p, V, A))
    _same(hp.inverse_dynamics(MODEL, pose=P, base=B), hp.inverse_dynamics(MODEL, p, V, A, z, Vb, Ab))


@covers("PlatformState")
@PROPS
@given(
    pose=arrays(_POSE, (6,)),
    twist=arrays(_VEC, (6,), none_ok=True),
    acceleration=arrays(_VEC, (6,), none_ok=True),
)
def test_platform_state_fields_are_checked(pose, twist, acceleration) -> None:
    """Hostile fields (NaN, inf, complex, text, wrong shapes, 10**400, a missing pose) are refused naming the field;
    accepted ones are float arrays of one shape, zeros where not given."""
    _check_state(hp.PlatformState, pose, twist, acceleration)


@covers("BaseState")
@PROPS
@given(
    pose=arrays(_BASE, (6,), none_ok=True),
    twist=arrays(_VEC, (6,), none_ok=True),
    acceleration=arrays(_VEC, (6,), none_ok=True),
)
def test_base_state_fields_are_checked(pose, twist, acceleration) -> None:
    """The same for the base, whose pose may be left out too (the base at {I})."""
    _check_state(hp.BaseState, pose, twist, acceleration)


def _check_state(kind, pose, twist, acceleration) -> None:
    s = check_outcome(kind, pose, twist, acceleration)
    if s is not None:
        assert s.pose.shape[-1:] == (6,) and s.twist.shape == s.pose.shape == s.acceleration.shape
        assert s.pose.dtype == s.twist.dtype == s.acceleration.dtype == np.float64


def test_a_field_the_function_does_not_take_is_refused():
    """The forward dynamics computes the acceleration: a state that holds one is refused, not ignored; the same for
    a base twist given to a function of poses only, and for two base states."""
    tau = np.zeros(6)
    with pytest.raises(hp.InputError, match="forward_dynamics takes no platform acceleration"):
        hp.forward_dynamics(MODEL, hp.PlatformState(HOME, np.zeros(6), np.ones(6)), tau)
    with pytest.raises(hp.InputError, match="inverse_kinematics takes no base twist"):
        hp.inverse_kinematics(DESIGN, hp.PlatformState(HOME), hp.BaseState(np.zeros(6), np.ones(6)))
    with pytest.raises(hp.InputError, match="inverse_kinematics takes no platform twist"):
        hp.inverse_kinematics(DESIGN, hp.PlatformState(HOME, np.ones(6)))
    with pytest.raises(hp.InputError, match="more than one BaseState"):
        hp.inverse_dynamics(MODEL, hp.PlatformState(HOME), hp.BaseState(), hp.BaseState())
    with pytest.raises(hp.InputError, match="given twice"):
        hp.inverse_dynamics(MODEL, hp.PlatformState(HOME), twist=np.zeros(6))
    with pytest.raises(hp.InputTypeError, match="base: expected a BaseState"):
        hp.inverse_dynamics(MODEL, hp.PlatformState(HOME), base=np.zeros(6))
    for value in BAD_SCALARS[:3]:
        with pytest.raises(hp.HexapodError, match=r"platform\.twist"):
            hp.PlatformState(HOME, [value] * 6)
