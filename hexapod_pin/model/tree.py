"""The open tree of a hexapod as a Pinocchio model, and its mass-matrix pattern.

Three spindle variants are built from the same design (``spindle=``):

``"mimic"`` (exact, the reference)
    Pinocchio's parse of the generated URDF (``hexapod_pin.description.urdf``): the spindle is a revolute joint tied to
    the stroke by ``<mimic>``. ``crba`` and ``rnea`` honour it; ``aba`` and ``constraintDynamics`` reject it.
``"helical"`` (exact)
    Built programmatically: the cylinder sits on a helical joint ``JointModelHZ(P)`` whose coordinate is the
    spindle angle ``phi`` (stroke ``b = b_min + P phi``). The helical body carries the cylinder's mass (centre of
    gravity on the leg axis) and the spindle's axial inertia ``C``; the cylinder's rotational inertia and the
    spindle's mass and transverse inertia ride on the support, which turns with the same angular velocity. The
    kinetic and potential energies equal the mimic model's exactly, and every Pinocchio algorithm accepts it.
``"armature"`` (approximate)
    The spindle is removed: its mass, transverse and axial inertia ride on the support and ``C / P^2`` is added
    as armature of the prismatic joint. This drops only the gyroscopic cross term ``C (omega_L . e) phi_dot``
    between the leg's spin and the spindle's spin: a candidate for a reduced real-time model.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..design.hexapod import HexapodDesign
from ..errors import DesignError

SPINDLE_VARIANTS = ("mimic", "helical", "armature")
#: The one spindle default of every model, plant and internal model: exact, accepted by every Pinocchio algorithm
#: (``aba``, ``constraintDynamics``, the energies) and the fastest exact variant (``docs/architecture.md``, "The
#: spindle default"). ``"mimic"`` is the URDF's own parse, for the viewer, the collision model and the cross-checks.
DEFAULT_SPINDLE = "helical"


def _se3(R: np.ndarray, p: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(R, dtype=float).copy(), np.asarray(p, dtype=float).copy())


def _inertia(mass: float, com: np.ndarray, inertia: np.ndarray) -> pin.Inertia:
    return pin.Inertia(float(mass), np.asarray(com, dtype=float).copy(), np.asarray(inertia, dtype=float).copy())


def build_programmatic(design: HexapodDesign, spindle: str, moving_base: bool) -> pin.Model:
    """The helical or armature variant, joint for joint like the URDF tree, without the spindle joint."""
    P = design.pitch
    cyl = design.cylinder
    if spindle == "helical" and np.max(np.abs(cyl.com[:2])) > 1e-12:
        raise DesignError(
            "cylinder.com", cyl.com.tolist(), "the helical spindle model needs the cylinder's centre of gravity on z"
        )
    model = pin.Model()
    model.name = f"hexapod_{spindle}"
    root = 0
    if moving_base:
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base_joint")
    sp = design.spindle
    It = float(sp.inertia[0, 0])
    C = design.spindle_inertia
    for i in range(6):
        leg = f"leg{i}"
        ul = design.u_joint_limit
        j1 = model.addJoint(
            root,
            pin.JointModelRX(),
            _se3(design.u_joint_rotations[i], design.base_anchors[i]),
            f"{leg}_u1",
            np.zeros(1),
            np.zeros(1),
            np.array([-ul]),
            np.array([ul]),
        )
        j2 = model.addJoint(
            j1,
            pin.JointModelRY(),
            pin.SE3.Identity(),
            f"{leg}_u2",
            np.zeros(1),
            np.zeros(1),
            np.array([-ul]),
            np.array([ul]),
        )
        support = _inertia(design.support.mass, design.support.com, design.support.inertia)
        support += _inertia(sp.mass, sp.com, np.diag([It, It, 0.0]))
        if spindle == "helical":
            support += _inertia(0.0, np.zeros(3), cyl.inertia)
            phi_max = (design.leg_length_max - design.leg_length_min) / P
            j3 = model.addJoint(
                j2,
                pin.JointModelHZ(P),
                _se3(np.eye(3), [0.0, 0.0, design.leg_length_min]),
                f"{leg}_helical",
                np.array([design.motor_torque_peak]),
                np.array([design.motor_speed_max]),
                np.array([0.0]),
                np.array([phi_max]),
            )
            body = _inertia(cyl.mass, cyl.com, np.diag([0.0, 0.0, C]))
        else:
            support += _inertia(0.0, np.zeros(3), np.diag([0.0, 0.0, C]))
            j3 = model.addJoint(
                j2,
                pin.JointModelPZ(),
                pin.SE3.Identity(),
                f"{leg}_prismatic",
                np.array([design.motor_torque_peak / P]),
                np.array([design.motor_speed_max * P]),
                np.array([design.leg_length_min]),
                np.array([design.leg_length_max]),
            )
            body = _inertia(cyl.mass, cyl.com, cyl.inertia)
            model.armature[model.joints[j3].idx_v] = C / P**2
        model.appendBodyToJoint(j2, support, pin.SE3.Identity())
        model.appendBodyToJoint(j3, body, pin.SE3.Identity())
        model.addFrame(pin.Frame(f"{leg}_support", j2, pin.SE3.Identity(), pin.FrameType.BODY))
        # The stroke joint's frame is at b along the leg: the upper joint centre (the helical body also turns).
        model.addFrame(pin.Frame(f"{leg}_cylinder", j3, pin.SE3.Identity(), pin.FrameType.BODY))
        model.addFrame(pin.Frame(f"{leg}_tip", j3, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    jp = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform_joint")
    model.appendBodyToJoint(
        jp, _inertia(design.platform.mass, design.platform.com, design.platform.inertia), pin.SE3.Identity()
    )
    if design.payload is not None:
        pl = design.payload
        model.appendBodyToJoint(jp, _inertia(pl.mass, pl.com, pl.inertia), pin.SE3.Identity())
    model.addFrame(pin.Frame("platform", jp, pin.SE3.Identity(), pin.FrameType.BODY))
    for i in range(6):
        model.addFrame(
            pin.Frame(f"leg{i}_anchor", jp, _se3(np.eye(3), design.platform_anchors[i]), pin.FrameType.OP_FRAME)
        )
    return model


#: The faster ``crba`` convention per spindle model in Pinocchio 4.1 (:attr:`HexapodModel.crba_convention`).
CRBA_CONVENTIONS = {"helical": pin.Convention.LOCAL, "armature": pin.Convention.LOCAL, "mimic": pin.Convention.WORLD}


def mass_matrix_pattern(model: pin.Model) -> np.ndarray:
    """``(nv, nv)`` bool: where the joint-space mass matrix of a kinematic tree can be nonzero.

    ``M[i, j]`` couples two velocity coordinates only if one's joint supports the other's (they lie on one branch
    from the root); mimic joints have no coordinates of their own and act through their primary's. A test checks
    that ``crba`` is exactly zero elsewhere, for every spindle model, at random states.
    """
    joint_of = np.empty(model.nv, dtype=int)
    for j in range(1, model.njoints):
        joint_of[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]] = j
    supports = [set(model.supports[int(j)]) for j in range(model.njoints)]
    pattern = np.zeros((model.nv, model.nv), dtype=bool)
    for a in range(model.nv):
        for b in range(model.nv):
            ja, jb = int(joint_of[a]), int(joint_of[b])
            pattern[a, b] = ja in supports[jb] or jb in supports[ja]
    return pattern
