"""A robot locked on the platform as a payload, checked by independent Pinocchio paths."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hexapod_pin import HexapodDesign, InputError
from hexapod_pin.design.payload import example_robot_payload, robot_payload

#: Composite inertias are sums of a dozen products: round-off of O(1) numbers.
EXACT = 1e-12
MOUNT = pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.4])), np.array([0.05, -0.02, 0.01]))


@pytest.fixture(scope="module")
def ur5():
    import example_robot_data

    return example_robot_data.load("ur5")


def test_composite_inertia_matches_pinocchio_centroidal_inertia(ur5):
    q = np.array([0.3, -1.2, 1.0, -0.4, 1.1, 0.2])
    body = robot_payload(ur5.model, q, MOUNT)
    data = ur5.model.createData()
    base = ur5.model.inertias[0]  # the base link, on the universe joint: Pinocchio's centroidal terms omit it
    moving_mass = pin.computeTotalMass(ur5.model)
    assert abs(body.mass - (moving_mass + base.mass)) < EXACT
    com_moving = pin.centerOfMass(ur5.model, data, q)
    pin.ccrba(ur5.model, data, q, np.zeros(ur5.model.nv))
    moving = pin.Inertia(moving_mass, com_moving, data.Ig.inertia)  # centroidal inertia, world axes
    expected = MOUNT.act(moving + base)
    assert np.max(np.abs(body.com - expected.lever)) < EXACT
    assert np.max(np.abs(body.inertia - expected.inertia)) < EXACT


def test_locked_robot_equals_a_rigid_payload_on_a_platform(ur5):
    """Append the UR5 to a free-flying platform, lock its joints with buildReducedModel: the platform's inertia
    becomes platform + payload."""
    design = HexapodDesign.default()
    q = np.array([0.0, -1.57, 1.57, 0.0, 0.5, 0.0])
    payload = robot_payload(ur5.model, q, MOUNT)
    plat = pin.Model()
    jp = plat.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform_joint")
    plat.appendBodyToJoint(
        jp, pin.Inertia(design.platform.mass, design.platform.com, design.platform.inertia), pin.SE3.Identity()
    )
    fid = plat.addFrame(pin.Frame("tcp", jp, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    both = pin.appendModel(plat, ur5.model, fid, MOUNT)
    lock = [both.getJointId(n) for n in ur5.model.names[1:]]
    q_full = np.concatenate([pin.neutral(plat), q])
    reduced = pin.buildReducedModel(both, lock, q_full)
    merged = reduced.inertias[reduced.getJointId("platform_joint")]
    expected = design.replace(payload=payload).platform_with_payload
    assert abs(merged.mass - expected.mass) < EXACT
    assert np.max(np.abs(merged.lever - expected.com)) < EXACT
    assert np.max(np.abs(merged.inertia - expected.inertia)) < EXACT


def test_example_robot_payload_defaults_and_errors(ur5):
    body, model = example_robot_payload("ur5")
    assert model.nq == 6 and abs(body.mass - sum(i.mass for i in ur5.model.inertias)) < EXACT
    print(f"\nUR5 payload at q0: {body.mass:.3f} kg, COG {body.com} m in {{M}}")
    with pytest.raises(InputError):
        example_robot_payload("no-such-robot")
    with pytest.raises(InputError):
        robot_payload(ur5.model, np.zeros(5))
