r"""The paper's 1-DOF vibration isolator (section 5, Fig. 2), derived from first principles.

System: a base panel carries the spindle support and moves vertically by the prescribed ``z(t)`` (up positive).
The spindle (mass ``m2``, axial inertia ``C``) turns in the support by ``phi`` and moves with the base; the
platform (mass ``m3``) rides on the ball-screw nut at height ``q = z + P phi + const`` (pitch ``P`` [m/rad]).
Gravity ``g`` acts downwards.

Lagrange's equation for the free coordinate ``phi`` (the spindle's weight is carried by the support bearings,
so ``m2`` does not enter):

    T = 1/2 m2 z_dot^2 + 1/2 C phi_dot^2 + 1/2 m3 q_dot^2,   U = m2 g z + m3 g q,   q_dot = z_dot + P phi_dot,

    M_servo = C phi_ddot + m3 P (q_ddot + g).

Ideal isolation holds the platform still, ``q_ddot = 0``, so ``phi_ddot = -z_ddot / P`` and

    M_servo = (m3 P^2 g - C z_ddot) / P.                                           (first principles)

The paper prints ``M_servo = (C z_ddot + (m2 + m3) P^2 g) / P``. Two differences:

- the sign of the ``C z_ddot`` term: with ``z`` up positive, a rising base must spin the spindle backwards to
  keep the platform still, which takes a moment opposite to the base acceleration; the printed sign holds only
  if ``z`` is measured downwards (while ``g`` stays a magnitude);
- the ``m2`` term: the spindle moves with the base and its weight goes into the support bearings, not into the
  screw; ``m2`` would enter only if the spindle rode with the platform (nut fixed to the base). For the layout
  of Fig. 2 the printed ``m2`` term is an error. With the reference design's numbers the two formulas differ by
  ``m2 P g`` = 0.15 N m in the static part (see ``tests/test_isolation_1dof.py``).

:func:`pinocchio_model` builds the same system in Pinocchio (the base as a prescribed prismatic joint, the nut
and spindle as one helical joint carrying ``m3`` and ``C``), so the formula can be checked against ``rnea``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .constants import STANDARD_GRAVITY
from .errors import DesignError


@dataclass(frozen=True)
class BallScrewIsolator:
    """The 1-DOF isolator of Fig. 2.

    Attributes:
        m2: spindle mass [kg] (moves with the base); m3: platform and nut mass [kg];
        C: spindle axial inertia with the motor rotor [kg m^2]; P: pitch [m/rad].
    """

    m2: float
    m3: float
    C: float
    P: float

    def __post_init__(self) -> None:
        for k in ("m2", "m3", "C", "P"):
            v = float(getattr(self, k))
            if not np.isfinite(v) or v <= 0.0:
                raise DesignError(k, v, "must be finite and > 0")

    def servo_moment(self, q_ddot: object, z_ddot: object, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """``M_servo = C phi_ddot + m3 P (q_ddot + g)`` with ``phi_ddot = (q_ddot - z_ddot) / P`` [N m]."""
        qdd, zdd = np.asarray(q_ddot, dtype=float), np.asarray(z_ddot, dtype=float)
        return self.C * (qdd - zdd) / self.P + self.m3 * self.P * (qdd + g)

    def ideal_servo_moment(self, z_ddot: object, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Perfect isolation (``q_ddot = 0``): ``(m3 P^2 g - C z_ddot) / P`` [N m]."""
        return self.servo_moment(0.0, z_ddot, g)

    def paper_servo_moment(self, z_ddot: object, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """The paper's printed formula ``(C z_ddot + (m2 + m3) P^2 g) / P`` [N m], for comparison."""
        zdd = np.asarray(z_ddot, dtype=float)
        return (self.C * zdd + (self.m2 + self.m3) * self.P**2 * g) / self.P

    def pinocchio_model(self, g: float = STANDARD_GRAVITY):  # -> pin.Model (imported lazily)
        """A Pinocchio model: joint 1 prismatic ``z`` (base, carries ``m2``), joint 2 helical ``phi`` (``m3``, ``C``).

        Configuration ``(z, phi)``: the platform height is ``z + P phi``.
        """
        import pinocchio as pin

        model = pin.Model()
        model.gravity = pin.Motion(np.array([0.0, 0.0, -g, 0.0, 0.0, 0.0]))
        jz = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "base_z")
        model.appendBodyToJoint(jz, pin.Inertia(self.m2, np.zeros(3), np.diag([1e-3, 1e-3, 1e-3])), pin.SE3.Identity())
        jh = model.addJoint(jz, pin.JointModelHZ(self.P), pin.SE3.Identity(), "spindle")
        model.appendBodyToJoint(jh, pin.Inertia(self.m3, np.zeros(3), np.diag([0.0, 0.0, self.C])), pin.SE3.Identity())
        return model
