"""Payloads: a rigid body, or a robot from example-robot-data locked at a configuration on the platform.

A robot locked at ``q`` is one rigid body: its composite inertia (every link's inertia moved to a common
frame by Pinocchio's SE(3) action and summed) is the payload. It includes the robot's base link, which
Pinocchio stores on the universe joint and which ``pin.computeTotalMass`` leaves out: mounted on the platform,
the base link moves with it (for the UR5: 20.99 kg in all, 4 kg of it the base link). ``mount`` is the
placement of the robot's base frame in the platform frame {M}.

The robots come from the PyPI packages ``example-robot-data`` (the files) and ``example-robot-data-loaders``
(the Python module ``example_robot_data``), both dependencies of hexapod_pin.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_array
from ..errors import InputError
from .hexapod import RigidBody


def robot_payload(robot: pin.Model, q: object, mount: pin.SE3 | None = None, name: str = "robot") -> RigidBody:
    """The composite rigid body of ``robot`` locked at ``q``, expressed in {M}.

    Args:
        robot: a Pinocchio model (fixed base).
        q: its configuration ``(robot.nq,)``.
        mount: placement of the robot's base frame in {M} (default: at the TCP, axes aligned).
    """
    q = as_array(q, "q", (robot.nq,))
    data = robot.createData()
    pin.forwardKinematics(robot, data, q)
    total = pin.Inertia.Zero()
    for j in range(robot.njoints):
        total += data.oMi[j].act(robot.inertias[j])
    if total.mass <= 0.0:
        raise InputError(f"robot {robot.name!r} has no mass")
    in_M = (mount if mount is not None else pin.SE3.Identity()).act(total)
    return RigidBody(float(in_M.mass), np.array(in_M.lever), np.array(in_M.inertia), name=name)


def example_robot_payload(
    robot_name: str = "ur5", q: object | None = None, mount: pin.SE3 | None = None
) -> tuple[RigidBody, pin.Model]:
    """A robot of example-robot-data (for example ``"ur5"``) as a payload; ``q`` defaults to its ``q0``.

    Returns:
        the payload in {M} and the robot's Pinocchio model.
    """
    import example_robot_data

    try:
        robot = example_robot_data.load(robot_name)
    except Exception as err:  # the loader raises plain exceptions for unknown names
        raise InputError(f"example-robot-data has no robot {robot_name!r}: {err}") from err
    q0 = robot.q0 if q is None else q
    return robot_payload(robot.model, q0, mount, name=robot_name), robot.model
