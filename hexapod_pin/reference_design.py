"""The package's reference design (``HexapodDesign.default()``), with the reasoning for every number.

It is modelled on the paper's test rig: six electromechanical axes with ball screws driven by brushless
AC servo motors, meant to isolate vibration amplitudes up to 80 mm at up to 5 Hz, excited by up to 42 mm at
the border of the lower platform while the TCP tracks a 120 mm-radius circle. The paper gives no dimensions,
so the numbers below are plausible choices for such a rig, each with its reason. SI units throughout.

Geometry
    Base anchors on a 0.50 m radius, platform anchors on 0.30 m, pairs 20 deg apart, TCP 0.75 m above the base
    frame. A 0.55 m-radius base plate puts its border at 0.55 m: 42 mm there is a tilt of 0.042 / 0.55 = 4.4 deg
    (the studies' base noise about alpha and beta). U-joint centres 40 mm above the base plate (yoke height),
    spherical-joint centres 45 mm below the TCP (the TCP is on the platform's top face; brackets below it).
    The ratio 0.6 between the radii with 20 deg pairs gives a well-conditioned Jacobian (scaled condition
    number 2.9 at home) and mid-stroke legs of 0.743 m.
Stroke
    0.58 m to 0.90 m (320 mm). The two studies' envelope (circle of 120 mm at the home height in {I} while the
    base tilts by +-5 deg about both horizontal axes at once) needs legs from 0.638 m to 0.855 m; the
    remaining 58 mm and 45 mm are kept as margin (see ``tests/test_reference_design.py``, which checks the
    envelope and an 80 mm base translation in every axis).
Joint limits
    U-joints +-30 deg per axis (typical cardan joints allow 30 to 45 deg); spherical joints 25 deg cone (a
    standard ball joint). The studies' envelope uses 16.4 deg and 10.7 deg.
Drive: screw and motor as a pair
    The base noise moves the legs at up to about 20 m/s^2 (42 mm in a 0-5 Hz band), while the stabilised
    platform hardly accelerates. The servo moment is then ``C b_ddot / P + P F``: the rotor term falls with the
    pitch and the load term grows with it, with a best pitch near ``sqrt(C b_ddot / F)`` ~ 5e-3 m/rad for
    F ~ 200 N. Hence a high-lead ball screw 32 x 32 mm (lead 32 mm/rev, P = 5.09e-3 m/rad) and a 3-stack
    servo motor of 88 mm flange class, direct drive through a coupling:
    - spindle: steel screw of 3.0 kg over 0.50 m with an effective radius of 14.5 mm: axial inertia 3.15e-4 kg m^2;
      motor rotor 1.7e-4 kg m^2, coupling 0.2e-4 kg m^2: C = 5.05e-4 kg m^2, reflected C / P^2 = 19.5 kg per leg;
    - motor torque 3.2 N m continuous, 12 N m peak (rated values of this motor class). Rough estimate for the
      studies: rotor term 5.05e-4 * 20 / 5.09e-3 = 2.0 N m plus load term about 1 N m: within the continuous
      rating in RMS and far below the peak. The control issue checks the simulated moments against these;
    - rated speed 3000 rpm: a leg speed limit of 1.6 m/s, ten times the studies' peak leg speed.
Bodies (the paper's 19: 6 supports, 6 spindles, 6 cylinders, the platform; plus the payload)
    - support with motor stator, bearing block and U-joint yoke: 7.0 kg, centre of gravity 0.10 m up the leg,
      inertia of a 0.06 m-radius, 0.30 m-long cylinder;
    - spindle (above): 3.0 kg, centre 0.30 m up the leg (the screw runs from 0.05 m to 0.55 m);
    - cylinder with nut, rod end and spherical-joint housing: 3.5 kg, a 35 mm-radius aluminium tube of 0.50 m
      whose centre is 0.25 m below the upper joint centre;
    - platform: 20 kg aluminium plate of 0.35 m radius and 25 mm thickness, pocketed; centre 12.5 mm below the
      TCP;
    - payload: a 25 kg instrument (for example a small telescope), box 0.30 x 0.30 x 0.40 m, its centre of
      gravity off the axis and above the TCP: s = (0.03, -0.02, 0.20) m in {M}, so that the coupling terms of
      eq. (28) matter.
Conditioning limit
    A scaled condition number of 10 (about 3.4 times the home value) bounds the usable workspace; the
    stroke and joint limits are reached first in the studies' envelope.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .bodies import RigidBody, box_inertia, cylinder_inertia

#: Radius of the lower platform's border, where the paper quotes the 42 mm excitation [m].
BASE_PLATE_RADIUS = 0.55
#: Radius of the upper platform plate [m] (visual geometry and inertia).
PLATFORM_PLATE_RADIUS = 0.35

_SPINDLE_MASS = 3.0
_SPINDLE_RADIUS = 0.0145
_SPINDLE_LENGTH = 0.50
#: The motor's rotor inertia [kg m^2] (3-stack servo motor, 88 mm flange class).
ROTOR_INERTIA = 1.7e-4
_COUPLING_INERTIA = 0.2e-4
#: The motor's rated speed [rad/s].
RATED_SPEED = 3000.0 * 2.0 * math.pi / 60.0  # 3000 rpm


def reference_parameters() -> dict[str, Any]:
    """The reference design's arguments to :meth:`HexapodDesign.symmetric` (the module docstring gives the reasons).

    ``HexapodDesign.default()`` builds the design from them; this module sits below :mod:`hexapod_pin.design`
    and depends only on :mod:`hexapod_pin.bodies`. Lengths [m], angles [rad], moments [N m], speed [rad/s].
    """
    spindle_inertia = cylinder_inertia(_SPINDLE_MASS, _SPINDLE_RADIUS, _SPINDLE_LENGTH)
    spindle_inertia[2, 2] += ROTOR_INERTIA + _COUPLING_INERTIA
    return dict(
        base_radius=0.50,
        platform_radius=0.30,
        base_pair_angle=math.radians(20.0),
        platform_pair_angle=math.radians(20.0),
        height=0.75,
        base_anchor_z=0.04,
        platform_anchor_z=-0.045,
        leg_length_min=0.58,
        leg_length_max=0.90,
        u_joint_limit=math.radians(30.0),
        spherical_joint_limit=math.radians(25.0),
        screw_lead=0.032,
        support=RigidBody(7.0, np.array([0.0, 0.0, 0.10]), cylinder_inertia(7.0, 0.06, 0.30)),
        spindle=RigidBody(_SPINDLE_MASS, np.array([0.0, 0.0, 0.30]), spindle_inertia),
        cylinder=RigidBody(3.5, np.array([0.0, 0.0, -0.25]), cylinder_inertia(3.5, 0.035, 0.50, 0.030)),
        platform=RigidBody(20.0, np.array([0.0, 0.0, -0.0125]), cylinder_inertia(20.0, PLATFORM_PLATE_RADIUS, 0.025)),
        payload=RigidBody(25.0, np.array([0.03, -0.02, 0.20]), box_inertia(25.0, (0.30, 0.30, 0.40))),
        motor_torque_continuous=3.2,
        motor_torque_peak=12.0,
        motor_speed_max=RATED_SPEED,
        max_condition_number=10.0,
        name="reference",
    )
