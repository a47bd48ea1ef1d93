"""Bad input to the tree-level API is a package error naming the argument (issue 11): HexapodModel's methods on tree
states, InternalModel, Plant, the controllers, pd_gains and SimulationResult.metrics. Each case is an example the
property suite (tests/test_properties.py) found failing before the fix, as a foreign exception, NaN/inf output or
an accepted bad value."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hexapod_pin as hp
from hexapod_pin._checks import as_scalar
from hexapod_pin.control.controllers import InternalModel
from hexapod_pin.errors import DesignError, InputError, InputTypeError

BIG = 10**400  # an integer beyond the float range


@pytest.fixture(scope="module")
def design():
    return hp.HexapodDesign.default()


@pytest.fixture(scope="module")
def model(design):
    return hp.HexapodModel(design)  # mimic spindles, moving base


@pytest.fixture(scope="module")
def plant(design):
    return hp.Plant(design, dt=1e-3)


@pytest.fixture(scope="module")
def internal(design):
    return InternalModel.reduced(design)


@pytest.fixture(scope="module")
def q0(model, design):
    return model.configuration(design.home_pose)[0]


@pytest.fixture(scope="module")
def state(plant, design):
    return plant.initial_state(design.home_pose, np.zeros(6), hp.FixedPose(np.zeros(6)), 0.0)


def _raises(cls, name, fn, *args, **kwargs):
    with pytest.raises(cls) as info:
        fn(*args, **kwargs)
    assert name in str(info.value), str(info.value)
    return info.value


# ------------------------------------------------------------------------------------------------ shared checks
def test_as_vector_refuses_each_kind_of_bad_value():
    from hexapod_pin._checks import as_vector

    good = np.zeros(4)
    assert as_vector(good, "x", 4) is good  # the array itself: the plant's identity cache relies on it
    assert as_vector([1, 2, 3, 4], "x", 4).dtype == np.float64
    for bad, cls in [
        ([BIG, 0, 0, 0], InputError),  # was OverflowError (InputTypeError is an InputError too)
        (np.full(4, 1 + 1j), InputTypeError),
        (np.ones(4, dtype=bool), InputTypeError),
        (np.full(4, "x"), InputTypeError),
        (None, InputTypeError),
        ([[1.0, 2.0], [1.0]], InputTypeError),
        (np.zeros(5), InputError),
        (np.array([0, 0, math.nan, 0]), InputError),
        (np.array([0, 0, 1e151, 0]), InputError),
    ]:
        _raises(cls, "x", as_vector, bad, "x", 4)


def test_as_scalar_refuses_complex_and_big_integers():
    _raises(InputTypeError, "s", as_scalar, np.complex128(0.5 + 0.5j), "s")  # was its real part
    _raises(InputTypeError, "s", as_scalar, np.array(0.5 + 0.5j), "s")
    _raises(InputError, "s", as_scalar, BIG, "s")  # was OverflowError (a number, too large: an InputError)


# ------------------------------------------------------------------------------------------------ HexapodModel
def test_model_methods_take_lists_and_refuse_bad_tree_states(model, q0):
    nv = model.nv
    q, v = q0.tolist(), [0.0] * nv
    # lists used to reach Pinocchio (Boost.Python ArgumentError)
    assert math.isfinite(model.mechanical_energy(q, v))
    assert all(math.isfinite(e) for e in model.energy(q, v))
    a, lam, fb = model.constrained_dynamics(q, v, [0.0] * nv)
    assert np.isfinite(a).all() and np.isfinite(lam).all() and np.isfinite(fb).all()
    _raises(InputTypeError, "v", model.energy, q0, None)  # was numpy's matmul ValueError
    _raises(InputTypeError, "v", model.energy, q0, np.full(nv, 1e-3 + 1j))  # was accepted (NaN)
    _raises(InputError, "v", model.energy, q0, np.r_[np.zeros(nv - 1), 1e154])  # was inf
    _raises(InputError, "q", model.max_closure_error, np.r_[math.nan, q0[1:]])  # was accepted: 0.0
    _raises(InputError, "q", model.max_closure_error, [BIG, *q0[1:]])  # was OverflowError
    _raises(InputError, "q", model.closure_error, [BIG, *q0[1:]])
    _raises(InputError, "q", model.energy, np.zeros(model.nq), v)  # no unit quaternion: not a configuration
    _raises(InputError, "baumgarte", model.constrained_dynamics, q0, v, v, None, (math.nan, 1.0))
    _raises(InputTypeError, "base_acceleration", model.constrained_dynamics, q0, v, v, np.full(6, "x"))


def test_platform_acceleration_checks_and_broadcasts(model, q0):
    nv = model.nv
    z = np.zeros(nv)
    _raises(InputError, "a", model.platform_acceleration, q0, z, np.array(0.1))  # was numpy's broadcast error
    _raises(InputTypeError, "q", model.platform_acceleration, None, z, z)  # was IndexError
    out = model.platform_acceleration(q0, np.ones(nv, dtype=bool), z)  # was TypeError (bool subtract)
    assert out.shape == (1, 6) and np.isfinite(out).all()
    _raises(InputError, "q", model.platform_acceleration, np.stack([q0, q0]), np.zeros((3, nv)), z)


def test_configuration_of_an_empty_batch_with_one_base_pose(model, design):
    q = model.configuration(np.zeros((0, 6)), np.zeros(6))  # was numpy's concatenate ValueError
    assert q.shape == (0, model.nq)


def test_tree_state_refuses_a_big_integer(model, design):
    _raises(InputError, "twist", model.tree_state, design.home_pose, [BIG, 0, 0, 0, 0, 0], np.zeros(6))


def test_a_design_whose_mass_matrix_overflows_is_refused(design):
    # masses x 1e200 made the model's mass matrix NaN; such a body is now refused where it is made (MASS_RANGE)
    b = design.platform
    with pytest.raises(DesignError, match="mass"):
        hp.RigidBody(b.mass * 1e200, b.com, b.inertia * 1e200, name=b.name)


# ------------------------------------------------------------------------------------------------ InternalModel
def test_internal_model_checks_its_inputs(internal, design):
    z = np.zeros(6)
    _raises(InputError, "pose", internal.servo_moments, np.array(0.1), z, z)  # was numba's TypingError
    _raises(InputError, "pose", internal.servo_moments, np.r_[math.nan, design.home_pose[1:]], z, z)  # was NaN
    _raises(InputError, "base_twist", internal.servo_moments, design.home_pose, z, z, z, [z, z])
    _raises(InputError, "pose", internal.generalized_force, np.r_[math.nan, design.home_pose[1:]], z, z)
    assert np.isfinite(internal.servo_moments(design.home_pose.tolist(), z, z)).all()
    _raises(InputTypeError, "leg_velocity_terms", InternalModel, design, leg_velocity_terms="yes")


# ------------------------------------------------------------------------------------------------ Plant
def test_plant_methods_check_the_tree_state(plant, state, design):
    q, v = state
    rest = hp.FixedPose(np.zeros(6))
    _raises(InputError, "q", plant.step, np.zeros(plant.model.nq), v, 0.0, np.zeros(6), rest)  # ZeroDivisionError
    _raises(InputTypeError, "q", plant.platform_state, None, v)  # was TypeError (not subscriptable)
    assert plant.leg_lengths(q.tolist()).shape == (6,)  # was TypeError (list indexed by an array)
    _raises(InputError, "q", plant.leg_lengths, np.zeros(plant.model.nq - 1))  # was accepted
    _raises(InputError, "q", plant.check_limits, np.r_[math.nan, q[1:]], design.home_pose, np.zeros(6))
    _raises(InputError, "q", plant.closure_error, np.r_[math.nan, q[1:]])  # was accepted: 0.0
    _raises(InputError, "t", plant.step, q, v, math.nan, np.zeros(6), rest)
    _raises(InputTypeError, "base", plant.step, q, v, 0.0, np.zeros(6), design)  # was AttributeError
    _raises(InputTypeError, "base", plant.base_coordinates, design, 0.0)
    _raises(InputError, "duration", plant.prepare_base, rest, math.inf)  # was OverflowError
    _raises(InputTypeError, "duration", plant.prepare_base, rest, np.complex128(0.5 + 0.5j))  # was accepted
    _raises(InputError, "pose", plant.initial_state, design.home_pose[None], np.zeros(6), rest, 0.0)


# ------------------------------------------------------------------------------------------------ control
def test_controllers_check_their_arguments(internal):
    _raises(InputTypeError, "model", hp.ComputedTorque, None)  # was AttributeError at the first update
    _raises(InputTypeError, "gains", hp.ComputedTorque, internal, 20.0)
    _raises(InputError, "rate", hp.IdealStabilization, internal, rate=BIG)  # was OverflowError
    _raises(InputError, "rate", hp.IdealStabilization, internal, rate=-1.0)


def test_pd_gains_refuses_complex_and_big_integers():
    _raises(InputError, "bandwidth_hz", hp.pd_gains, [BIG] * 6)  # was OverflowError
    _raises(InputTypeError, "bandwidth_hz", hp.pd_gains, np.full(6, 20 + 1j))  # was its real part
    _raises(InputError, "bandwidth_hz", hp.pd_gains, np.full(5, 20.0))


def test_metrics_refuses_a_bad_settle(plant):
    res = hp.simulate(plant, None, duration=0.002)
    for bad in (math.nan, -1.0, None, "1"):
        with pytest.raises((InputError, InputTypeError), match="settle"):
            res.metrics(settle=bad)  # nan was accepted; None, "1" gave TypeErrors
