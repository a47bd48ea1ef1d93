"""Property-based suite (issue 11), dynamics and control: models, the dynamics functions, the controllers'
internal model and the controllers (see :mod:`properties.outcome` for the property). Seeded, 200 examples per
test. Valid models are built once per distinct argument set (:func:`properties.prebuilt.memo`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from properties.outcome import PROPS, Arg, bad, check_outcome, ok
from properties.prebuilt import DESIGN, INTERNAL, INTERNAL_FULL, MODEL, MQ0, memo, memo_key, models
from properties.specs import Spec, covers, spec_test
from properties.strategies_arrays import (
    HOME,
    arrays,
    base_poses,
    floats,
    pose_pairs,
    poses,
    q_tree,
    scalars,
    twists,
    vec6,
    vectors,
)
from properties.strategies_designs import designs

import hexapod_pin as hp
from hexapod_pin.control.controllers import Measurement, Reference

_POSE_PAIR = (("pose", "base_pose"), pose_pairs())

SPECS: dict[str, Spec] = {
    "pd_gains": Spec(
        hp.pd_gains,
        {"bandwidth_hz": st.one_of(scalars(floats(0.1, 100.0)), arrays(vectors(np.full(6, 20.0), 10.0), (6,)))},
    ),
    "build_model": Spec(
        hp.build_model,
        {
            "design": designs(),
            "spindle": st.sampled_from([ok("mimic"), ok("helical"), ok("armature"), bad("screw"), bad(None)]),
            "moving_base": st.sampled_from([ok(True), ok(False)]),
            "gravity": scalars(floats(0.0, 20.0)),
        },
    ),
    "mass_matrix": Spec(
        hp.mass_matrix,
        {"model": models(), "check_workspace": st.sampled_from([ok(True), ok(False)])},
        _POSE_PAIR,
    ),
    "platform_dynamics": Spec(
        hp.platform_dynamics,
        {
            "model": models(),
            "twist": twists(),
            "base_twist": twists(none_ok=True),
            "check_workspace": st.sampled_from([ok(True), ok(False)]),
        },
        _POSE_PAIR,
        covers=("DynamicsResult",),
    ),
    "inverse_dynamics": Spec(
        hp.inverse_dynamics,
        {
            "model": models(),
            "twist": twists(),
            "acceleration": twists(1.0),
            "base_twist": twists(none_ok=True),
            "base_acceleration": twists(1.0, none_ok=True),
            "check_workspace": st.sampled_from([ok(True), ok(False)]),
        },
        _POSE_PAIR,
        covers=("DynamicsResult",),
    ),
    "forward_dynamics": Spec(
        hp.forward_dynamics,
        {
            "model": models(),
            "twist": twists(),
            "servo_moments": arrays(vectors(np.zeros(6), 5.0), (6,)),
            "base_twist": twists(none_ok=True),
            "base_acceleration": twists(1.0, none_ok=True),
            "check_workspace": st.sampled_from([ok(True), ok(False)]),
        },
        _POSE_PAIR,
    ),
    # ---- HexapodModel's methods (prebuilt mimic model with a moving base)
    "HexapodModel.configuration": Spec(MODEL.configuration, {}, _POSE_PAIR),
    "HexapodModel.tree_state": Spec(
        MODEL.tree_state,
        {
            "twist": twists(),
            "acceleration": twists(1.0),
            "base_twist": twists(none_ok=True),
            "base_acceleration": twists(1.0, none_ok=True),
            "method": st.sampled_from([ok("kinematic"), ok("compiled"), bad("magic"), bad(None)]),
        },
        _POSE_PAIR,
    ),
    "HexapodModel.closure_error": Spec(MODEL.closure_error, {"q": q_tree(MQ0)}),
    "HexapodModel.max_closure_error": Spec(MODEL.max_closure_error, {"q": q_tree(MQ0)}),
    "HexapodModel.servo_torque": Spec(MODEL.servo_torque, {"servo_moments": arrays(vectors(np.zeros(6), 5.0), (6,))}),
    "HexapodModel.energy": Spec(MODEL.energy, {"q": q_tree(MQ0), "v": q_tree(np.zeros(MODEL.nv))}),
    "HexapodModel.mechanical_energy": Spec(
        MODEL.mechanical_energy, {"q": q_tree(MQ0), "v": q_tree(np.zeros(MODEL.nv))}
    ),
    "HexapodModel.constrained_dynamics": Spec(
        MODEL.constrained_dynamics,
        {
            "q": q_tree(MQ0),
            "v": q_tree(np.zeros(MODEL.nv)),
            "tau": q_tree(np.zeros(MODEL.nv)),
            "base_acceleration": arrays(vectors(np.zeros(6), 1.0), (6,), none_ok=True, batch=False),
            "baumgarte": st.one_of(
                st.tuples(floats(0.0, 1e4), floats(0.0, 200.0)).map(ok),
                st.sampled_from([(math.nan, 1.0), (1.0, math.inf), "ab", None, (1.0,), (-1.0, -1.0)]).map(bad),
            ),
        },
    ),
    "HexapodModel.platform_acceleration": Spec(
        MODEL.platform_acceleration,
        {"q": q_tree(MQ0), "v": q_tree(np.zeros(MODEL.nv)), "a": q_tree(np.zeros(MODEL.nv))},
    ),
    # ---- the controllers' internal model (prebuilt)
    "InternalModel.terms": Spec(
        INTERNAL.terms,
        {"twist": twists(), "base_twist": twists(none_ok=True)},
        _POSE_PAIR,
    ),
    "InternalModel.generalized_force": Spec(
        INTERNAL_FULL.generalized_force,
        {
            "pose": poses(batch="bad"),
            "twist": twists(batch="bad"),
            "acceleration": twists(1.0, batch="bad"),
            "base_pose": base_poses(batch="bad"),
            "base_twist": twists(none_ok=True, batch="bad"),
            "base_acceleration": twists(1.0, none_ok=True, batch="bad"),
        },
    ),
    "InternalModel.servo_moments": Spec(
        INTERNAL.servo_moments,
        {
            "pose": poses(batch="bad"),
            "twist": twists(batch="bad"),
            "acceleration": twists(1.0, batch="bad"),
            "base_pose": base_poses(batch="bad"),
            "base_twist": twists(none_ok=True, batch="bad"),
            "base_acceleration": twists(1.0, none_ok=True, batch="bad"),
        },
    ),
}
test_call_property = spec_test(SPECS, __name__)


# ------------------------------------------------------------------------------------------------ models
#: Valid gravities [m/s^2] of the constructors: a few values (gravity enters linearly; the hostile and extreme
#: values are drawn by ``scalars``), so that a valid model is built once per argument set and reused.
_GRAVITY = scalars(st.sampled_from([0.0, 1.62, 9.81, 20.0]))


def _model_and_mass_matrix(kwargs: dict[str, Arg]) -> None:
    hm = check_outcome(hp.HexapodModel, **kwargs)
    if hm is not None:  # a model that was accepted must give finite dynamics at its home pose
        check_outcome(hp.mass_matrix, hm, hm.design.home_pose, check_workspace=False)


@covers("HexapodModel")
@PROPS
@given(
    kwargs=st.fixed_dictionaries(
        {
            "design": designs(),
            "spindle": st.sampled_from([ok("mimic"), ok("helical"), ok("armature"), bad("x"), bad(None), bad(1)]),
            "moving_base": st.sampled_from([ok(True), ok(False)]),
            "gravity": _GRAVITY,
        }
    )
)
def test_hexapod_model_constructor(kwargs: dict[str, Arg]) -> None:
    memo(("HexapodModel", memo_key(*kwargs.values())), lambda: _model_and_mass_matrix(kwargs))


def _internal_model(design: Arg, spindle: Arg, leg_velocity_terms: Arg) -> None:
    im = check_outcome(hp.InternalModel, design, spindle=spindle, leg_velocity_terms=leg_velocity_terms)
    if im is not None:
        z = np.zeros(6)
        check_outcome(im.servo_moments, im.design.home_pose, z, z)


@covers("InternalModel")
@PROPS
@given(
    design=designs(),
    spindle=st.sampled_from([ok("mimic"), ok("armature"), ok("helical"), bad("x"), bad(None)]),
    leg_velocity_terms=st.sampled_from([ok(True), ok(False)]),
)
def test_internal_model_constructor(design: Arg, spindle: Arg, leg_velocity_terms: Arg) -> None:
    key = ("InternalModel", memo_key(design, spindle, leg_velocity_terms))
    memo(key, lambda: _internal_model(design, spindle, leg_velocity_terms))


# ------------------------------------------------------------------------------------------------ controllers
def _update(cls, model, rate, gains=None, *, pose, twist, base_pose, base_twist, base_acceleration, ref_pose):
    """Build the controller, a measurement and a reference, and run one update (each step checked)."""
    ctrl = cls(model, rate=rate) if cls is hp.IdealStabilization else cls(model, gains, rate=rate)
    m = Measurement(0.0, pose, twist, base_pose, base_twist, base_acceleration)
    ref = Reference(ref_pose, np.zeros(6), np.zeros(6))
    return ctrl.update(m, ref)


@covers("IdealStabilization", "ComputedTorque", "StabilizationTracking")
@pytest.mark.parametrize("cls", [hp.IdealStabilization, hp.ComputedTorque, hp.StabilizationTracking])
def test_controller_update(cls) -> None:
    @PROPS
    @given(
        model=st.sampled_from([ok(INTERNAL, "reduced"), ok(INTERNAL_FULL, "full"), bad(DESIGN), bad(None), bad(MODEL)]),
        rate=scalars(st.sampled_from([500.0, 1000.0, 2000.0])),
        gains=st.sampled_from([ok(None), ok(hp.pd_gains(10.0)), bad(20.0), bad("pd")]),
        pose=vec6(0.02, HOME),
        twist=vec6(0.1),
        base_pose=vec6(0.01),
        base_twist=vec6(0.1),
        base_acceleration=vec6(1.0),
        ref_pose=vec6(0.02, HOME),
    )
    def run(model, rate, gains, **kw):
        if cls is hp.IdealStabilization:
            check_outcome(_update, cls, model, rate, **kw)
        else:
            check_outcome(_update, cls, model, rate, gains, **kw)

    run()
