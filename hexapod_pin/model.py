"""The Pinocchio model of a hexapod: the open tree, its six loop closures, and the tree state.

Three spindle variants are built from the same design (``spindle=``):

``"mimic"`` (exact, the reference)
    Pinocchio's parse of the generated URDF (``hexapod_pin.urdf``): the spindle is a revolute joint tied to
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

The base is fixed (``moving_base=False``) or under a free-flyer whose motion is prescribed (the paper's ground
vibration ``z``). The platform is a free-flyer; the six loop closures at the spherical joints are 3-D point
constraints (``RigidConstraintModel``, ``CONTACT_3D``) between ``leg{i}_tip`` and ``leg{i}_anchor``.

Tree velocities ``v`` follow Pinocchio: a free-flyer's ``v`` is its twist in its own (local) frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._checks import (
    as_array,
    as_array_quick,
    as_non_negative,
    as_scalar,
    as_vector,
    broadcast_batch,
    require_design,
    require_finite,
    writable,
)
from .constants import STANDARD_GRAVITY
from .design import HexapodDesign
from .errors import DesignError, InputError, InputTypeError
from .kinematics import LegKinematics, inverse_kinematics, refuse_zero_length
from .rotations import cross, matrix_from_quaternion, quaternion_from_matrix, skew
from .tree_kernel import (
    CF_SIZE,
    CI_SIZE,
    LEG_COLUMNS,
    tree_state_cardan_batch,
    tree_state_poses,
    workspace_offsets,
)
from .tree_kernel import closure_error as _closure_error_kernel
from .tree_kernel import tree_state as _tree_state_kernel
from .urdf import urdf_string

SPINDLE_VARIANTS = ("mimic", "helical", "armature")
#: Largest accepted ``| |quaternion|^2 - 1 |`` of a free-flyer (platform, base) in a tree configuration ``q``:
#: far above the round-off of an integrated state (the plant renormalises every step), far below a wrong one.
QUATERNION_TOLERANCE = 1e-6


def _se3(R: np.ndarray, p: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(R, dtype=float).copy(), np.asarray(p, dtype=float).copy())


def _inertia(mass: float, com: np.ndarray, inertia: np.ndarray) -> pin.Inertia:
    return pin.Inertia(float(mass), np.asarray(com, dtype=float).copy(), np.asarray(inertia, dtype=float).copy())


def _build_programmatic(design: HexapodDesign, spindle: str, moving_base: bool) -> pin.Model:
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


@dataclass(frozen=True)
class TreeState:
    """Tree configuration, velocity and acceleration consistent with the loop closures; batch ``(N,)``.

    Attributes:
        q: ``(N, nq)``; v: ``(N, nv)``; a: ``(N, nv)`` (Pinocchio conventions).
        S_P: ``(N, nv, 6)``, ``v = S_P V_P + S_B V_B``: the map from the platform twist ``[t_dot; omega]`` in {I}.
        S_B: ``(N, nv, 6)``: the map from the base twist in {I} (zeros for a fixed base).
        legs: the :class:`~hexapod_pin.kinematics.LegKinematics` of the samples.
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    S_P: np.ndarray
    S_B: np.ndarray
    legs: LegKinematics


class HexapodModel:
    """The Pinocchio model of ``design`` with its loop closures.

    Args:
        design: the hexapod.
        spindle: ``"mimic"`` (URDF, exact), ``"helical"`` (exact, all algorithms) or ``"armature"`` (approximate).
        moving_base: put the base under a free-flyer (prescribed motion); otherwise it is fixed at {I}.
        gravity: magnitude of gravity along -z of {I} [m/s^2]; 0 switches it off.
    """

    def __init__(
        self,
        design: HexapodDesign,
        *,
        spindle: str = "mimic",
        moving_base: bool = True,
        gravity: float = STANDARD_GRAVITY,
    ) -> None:
        require_design(design)
        if not isinstance(spindle, str) or spindle not in SPINDLE_VARIANTS:
            raise InputError(f"spindle: expected one of {SPINDLE_VARIANTS}, got {spindle!r}")
        if not isinstance(moving_base, (bool, np.bool_)):
            raise InputTypeError(f"moving_base: expected a bool, got {moving_base!r}")
        moving_base = bool(moving_base)
        self.design = design
        self.spindle = spindle
        #: ``crba``'s convention for this model: both give the same matrix (a test checks it), at different cost in
        #: Pinocchio 4.1 (measured: helical 2.2 us local / 2.8 us world; mimic 5.1 us local / 3.7 us world).
        self.crba_convention = CRBA_CONVENTIONS[spindle]
        self.moving_base = moving_base
        if spindle == "mimic":
            self.model = pin.buildModelFromXML(urdf_string(design, moving_base=moving_base), mimic=True)
        else:
            self.model = _build_programmatic(design, spindle, moving_base)
        self.gravity = as_scalar(gravity, "gravity")
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -self.gravity, 0.0, 0.0, 0.0]))
        self.data = self.model.createData()
        self._zero6 = np.zeros(6)
        m = self.model
        stroke_name = "helical" if spindle == "helical" else "prismatic"
        self.leg_joints = np.array(
            [[m.getJointId(f"leg{i}_{s}") for s in ("u1", "u2", stroke_name)] for i in range(6)], dtype=int
        )
        self.leg_q = np.array([[m.joints[int(j)].idx_q for j in row] for row in self.leg_joints], dtype=int)
        self.leg_v = np.array([[m.joints[int(j)].idx_v for j in row] for row in self.leg_joints], dtype=int)
        jp = m.getJointId("platform_joint")
        self.platform_q = m.joints[jp].idx_q
        self.platform_v = m.joints[jp].idx_v
        if moving_base:
            jb = m.getJointId("base_joint")
            self.base_q, self.base_v = m.joints[jb].idx_q, m.joints[jb].idx_v
        else:
            self.base_q = self.base_v = None
        #: The free-flyers' quaternion slices of ``q``: refused when not unit (:meth:`_configuration_vector`).
        self._quaternions = [("platform", self.platform_q + 3)] + ([("base", self.base_q + 3)] if moving_base else [])
        #: d(stroke coordinate)/d(b): 1 for prismatic variants, 1/P for the helical one.
        self.stroke_scale = 1.0 / design.pitch if spindle == "helical" else 1.0
        self.tip_frames = np.array([m.getFrameId(f"leg{i}_tip") for i in range(6)], dtype=int)
        self.anchor_frames = np.array([m.getFrameId(f"leg{i}_anchor") for i in range(6)], dtype=int)
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for i in range(6):
            tip = m.frames[int(self.tip_frames[i])]
            anchor = m.frames[int(self.anchor_frames[i])]
            cm = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                m,
                tip.parentJoint,
                tip.placement,
                anchor.parentJoint,
                anchor.placement,
                pin.ReferenceFrame.LOCAL,
            )
            cm.name = f"leg{i}_closure"
            self.constraint_models.append(cm)
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for cm in self.constraint_models:
            self.constraint_datas.append(cm.createData())
        self._leg_v = self.leg_v.ravel()
        self._stroke_v = self.leg_v[:, 2].copy()
        self._servo_scale = 1.0 / (design.pitch * self.stroke_scale)
        if moving_base:
            assert self.base_v == 0, "the base free-flyer must come first in the tree"
            self._known_slice, self._free_slice = slice(0, 6), slice(6, self.nv)
        else:
            self._known_slice, self._free_slice = slice(0, 0), slice(0, self.nv)
        rows = 18 + (6 if moving_base else 0)
        self._kkt_jacobian = np.zeros((rows, self.nv))
        self._kkt_drift = np.zeros(rows)
        if moving_base:
            self._kkt_jacobian[18:, :6] = np.eye(6)
        # The closure points sit at the stroke joints' origins (tips) and at o_i on the platform joint (anchors).
        self._stroke_joints = [int(j) for j in self.leg_joints[:, 2]]
        self._platform_joint = jp
        for i in range(6):
            tip, anchor = m.frames[int(self.tip_frames[i])], m.frames[int(self.anchor_frames[i])]
            assert tip.parentJoint == self._stroke_joints[i] and tip.placement.isIdentity()
            assert anchor.parentJoint == jp and np.allclose(anchor.placement.translation, design.platform_anchors[i])
        # The compiled kernel's constants (hexapod_pin.tree_kernel): design geometry and tree indices.
        self._kernel_constants = (
            np.array(design.platform_anchors, dtype=float),  # writable copies (see _checks.writable)
            np.array(design.base_anchors, dtype=float),
            np.array(design.u_joint_rotations, dtype=float),
            np.array(design.spherical_joint_axes, dtype=float),
            float(design.leg_length_min),
            float(self.stroke_scale),
            spindle == "helical",
            np.ascontiguousarray(self.leg_q, dtype=np.int64),
            np.ascontiguousarray(self.leg_v, dtype=np.int64),
            int(self.platform_q),
            int(self.platform_v),
            int(self.base_q) if moving_base else -1,
            int(self.base_v) if moving_base else -1,
        )
        c = self._kernel_constants
        #: The same constants packed for the kernel's real-time entry points (see ``hexapod_pin.tree_kernel``).
        self._cf = np.concatenate([c[0].ravel(), c[1].ravel(), c[2].ravel(), c[3].ravel(), [c[4], c[5]]])
        self._ci = np.concatenate(
            [c[7].ravel(), c[8].ravel(), [c[9], c[10], c[11], c[12], int(c[6]), self.nq, self.nv]]
        )
        #: Where ``crba``'s matrix can be nonzero (:func:`mass_matrix_pattern`). After the constants, ``ci`` holds it
        #: as compressed rows twice: restricted to the columns where ``S_P`` can be nonzero (platform and legs), then
        #: to those of ``S_B`` (base and legs), then the range of ``S_P``'s rows: ``loop_kernel.mass_times``.
        self.mass_pattern = mass_matrix_pattern(m)
        legs = list(self.leg_v.ravel())
        rows_P = legs + list(range(self.platform_v, self.platform_v + 6))
        rows_B = legs + (list(range(self.base_v, self.base_v + 6)) if moving_base else [])
        packed = [self._ci]
        for rows in (rows_P, rows_B):
            keep = np.zeros(self.nv, dtype=bool)
            keep[rows] = True
            pattern = self.mass_pattern & keep[None, :]
            packed += [np.concatenate([[0], np.cumsum(pattern.sum(axis=1))]), np.nonzero(pattern)[1]]
        lo, hi = min(rows_P), max(rows_P) + 1  # then the rows where S_P can be nonzero: one range in this tree
        assert sorted(rows_P) == list(range(lo, hi))
        packed += [[lo, hi]]
        self._ci = np.concatenate(packed).astype(np.int64)
        assert self._cf.shape == (CF_SIZE,) and self._ci.shape[0] > CI_SIZE + 2 * self.nv
        # Bodies admissible one by one (masses, inertias up to MAX_MAGNITUDE) can still overflow the tree's mass
        # matrix (mass times lever arm squared): refuse such a design here rather than return infinite dynamics.
        if not np.isfinite(pin.crba(m, self.data, pin.neutral(m))).all():
            raise DesignError("design", design.name, "the tree's mass matrix overflows: masses or inertias too large")

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def __repr__(self) -> str:
        base = "moving" if self.moving_base else "fixed"
        return f"HexapodModel({self.design.name!r}, spindle={self.spindle!r}, {base} base, nq={self.nq}, nv={self.nv})"

    # ------------------------------------------------------------------ configuration
    def _configuration_vector(self, q: object, name: str = "q") -> np.ndarray:
        """One tree configuration ``(nq,)``, checked (:func:`~hexapod_pin._checks.as_vector`) with unit free-flyer
        quaternions (:data:`QUATERNION_TOLERANCE`), else :class:`InputError` naming ``name``."""
        q = as_vector(q, name, self.nq)
        for joint, i in self._quaternions:
            x = q[i : i + 4]
            if not abs(float(x @ x) - 1.0) <= QUATERNION_TOLERANCE:
                raise InputError(f"{name}: the {joint} quaternion {name}[{i}:{i + 4}] = {x} is not a unit quaternion")
        return q

    def _configuration_batch(self, q: object, name: str = "q") -> np.ndarray:
        """Tree configurations ``(nq,)`` or ``(N, nq)`` as ``(N, nq)``, checked as :meth:`_configuration_vector`."""
        q = _tree_batch(q, name, self.nq)
        for joint, i in self._quaternions:
            x = q[:, i : i + 4]
            bad = ~(np.abs(np.einsum("ni,ni->n", x, x) - 1.0) <= QUATERNION_TOLERANCE)
            if bad.any():
                k = int(np.argmax(bad))
                raise InputError(f"{name}: the {joint} quaternion {name}[{k}, {i}:{i + 4}] = {x[k]} is not a unit one")
        return q

    def configuration(self, pose: object, base_pose: object | None = None) -> np.ndarray:
        """Tree configurations ``(N, nq)`` for platform poses ``(N, 6)`` (and base poses) in {I}."""
        p, z = _batch(pose, "pose"), None if base_pose is None else _batch(base_pose, "base_pose")
        if z is not None and not self.moving_base:
            raise InputError("base_pose given to a fixed-base model: build it with moving_base=True")
        if z is not None and z.shape != p.shape:  # one of them a single pose: broadcast it (or name both)
            (n,) = broadcast_batch(("pose", "base_pose"), (p, z))
            p, z = np.broadcast_to(p, (n, 6)), np.broadcast_to(z, (n, 6))
        legs = inverse_kinematics(self.design, p, z)
        return self._configuration(p, z, legs)

    def _configuration(self, p: np.ndarray, z: np.ndarray | None, legs: LegKinematics) -> np.ndarray:
        n = p.shape[0]
        q = np.zeros((n, self.nq))
        q[:, self.leg_q[:, 0]] = legs.u_joint_angles[..., 0]
        q[:, self.leg_q[:, 1]] = legs.u_joint_angles[..., 1]
        if self.spindle == "helical":
            q[:, self.leg_q[:, 2]] = legs.spindle_angles
        else:
            q[:, self.leg_q[:, 2]] = legs.b
        q[:, self.platform_q : self.platform_q + 7] = _free_flyer_q(p[:, :3], legs.R_IM)
        if self.moving_base:
            zz = np.zeros((n, 6)) if z is None else z
            q[:, self.base_q : self.base_q + 7] = _free_flyer_q(zz[:, :3], legs.R_IB)
        return q

    def closure_error(self, q: np.ndarray) -> np.ndarray:
        """Distance between each tip and its anchor, ``(N, 6)`` [m], for tree configurations ``(N, nq)``."""
        q = self._configuration_batch(q)
        out = np.empty((q.shape[0], 6))
        m, d = self.model, self.data
        for k in range(q.shape[0]):
            pin.framesForwardKinematics(m, d, q[k])
            for i in range(6):
                out[k, i] = np.linalg.norm(
                    d.oMf[int(self.tip_frames[i])].translation - d.oMf[int(self.anchor_frames[i])].translation
                )
        require_finite(out, "q: the closure error")
        return out

    # ------------------------------------------------------------------ full state
    def tree_state(
        self,
        pose: object,
        twist: object,
        acceleration: object,
        base_pose: object | None = None,
        base_twist: object | None = None,
        base_acceleration: object | None = None,
        *,
        method: str = "kinematic",
    ) -> TreeState:
        """Tree state ``(q, v, a)`` and velocity maps from platform and base states; batch ``(N,)``.

        Three exact methods give the same result (tests check it to 1e-12): ``"kinematic"`` (default) maps the
        platform and base twists to the U-joint and stroke rates with the closed-form leg kinematics, vectorised
        over the batch in numpy (see :meth:`_leg_rows`); ``"compiled"`` runs the same formulas compiled
        (:mod:`hexapod_pin.tree_kernel`; about 3x faster here, where the numpy inverse kinematics still fills
        ``legs``; the kernel alone is about 1 us per sample, see :class:`SampleState`); ``"constraints"`` solves
        Pinocchio's closure constraints ``K v = 0``, ``K a + gamma = 0`` sample by sample (12 frame Jacobians and
        accelerations each).

        Args:
            pose: platform poses ``(N, 6)`` in {I} [m, rad]; twist: ``[t_dot; omega]`` in {I}, ``(N, 6)``;
                acceleration: ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``.
            base_pose, base_twist, base_acceleration: the same for the base {B} (origin and angular motion),
                ``None`` for a base at rest.
        """
        p = _batch(pose, "pose")
        n = p.shape[0]
        V = _batch(twist, "twist", n)
        A = _batch(acceleration, "acceleration", n)
        moving = any(x is not None for x in (base_pose, base_twist, base_acceleration))
        if moving and not self.moving_base:
            raise InputError("base motion given to a fixed-base model: build it with moving_base=True")
        z = _batch(base_pose, "base_pose", n) if base_pose is not None else np.zeros((n, 6))
        Vb = _batch(base_twist, "base_twist", n) if base_twist is not None else np.zeros((n, 6))
        Ab = _batch(base_acceleration, "base_acceleration", n) if base_acceleration is not None else np.zeros((n, 6))
        if method == "compiled":
            return self._tree_state_compiled(p, V, A, z, Vb, Ab)
        legs = inverse_kinematics(self.design, p, z if self.moving_base else None)
        q = self._configuration(p, z if self.moving_base else None, legs)
        nv = self.nv
        m, d = self.model, self.data
        # Free-flyer local velocities and accelerations: v = [R^T t_dot; R^T omega],
        # a = [R^T t_ddot - (R^T omega) x (R^T t_dot); R^T omega_dot].
        S_P = np.zeros((n, nv, 6))
        S_B = np.zeros((n, nv, 6))
        a = np.zeros((n, nv))
        _free_flyer_rows(np.swapaxes(legs.R_IM, -1, -2), V, A, self.platform_v, S_P, a)
        if self.moving_base:
            _free_flyer_rows(np.swapaxes(legs.R_IB, -1, -2), Vb, Ab, self.base_v, S_B, a)
        if method == "kinematic":
            self._leg_rows(legs, V, Vb, S_P, S_B, a)
            v = np.einsum("nij,nj->ni", S_P, V) + np.einsum("nij,nj->ni", S_B, Vb)
            lv = self._leg_v
            a[:, lv] += np.einsum("nij,nj->ni", S_P[:, lv], A) + np.einsum("nij,nj->ni", S_B[:, lv], Ab)
            return TreeState(q=q, v=v, a=a, S_P=S_P, S_B=S_B, legs=legs)
        if method != "constraints":
            raise InputError(f"method: expected 'kinematic', 'compiled' or 'constraints', got {method!r}")
        # Loop closures: K v = 0 and K a + gamma = 0, K = d(tip - anchor)/dq in {I} (18 x nv).
        lv = self._leg_v
        # Pass 1 (Pinocchio per sample): closure Jacobians. Then one batched solve for the leg rows of S.
        K = np.empty((n, 18, nv))
        for k in range(n):
            pin.computeJointJacobians(m, d, q[k])
            K[k] = self._closure_jacobian()
        K_L = K[:, :, lv]
        X = np.linalg.solve(K_L, K @ np.concatenate([S_P, S_B], axis=2))  # the leg rows of S are still zero
        S_P[:, lv], S_B[:, lv] = -X[..., :6], -X[..., 6:]
        v = np.einsum("nij,nj->ni", S_P, V) + np.einsum("nij,nj->ni", S_B, Vb)
        # Pass 2: the closure points' accelerations with the leg accelerations still zero (K a + drift).
        gamma = np.empty((n, 18))
        for k in range(n):
            pin.forwardKinematics(m, d, q[k], v[k], a[k])
            gamma[k] = self._closure_acceleration()
        a[:, lv] = -np.linalg.solve(K_L, gamma[..., None])[..., 0]
        return TreeState(q=q, v=v, a=a, S_P=S_P, S_B=S_B, legs=legs)

    def _tree_state_compiled(
        self, p: np.ndarray, V: np.ndarray, A: np.ndarray, z: np.ndarray, Vb: np.ndarray, Ab: np.ndarray
    ) -> TreeState:
        q, v, a, S_P, S_B, _, _, _ = self.compiled_arrays(p, V, A, z, Vb, Ab)
        return TreeState(q=q, v=v, a=a, S_P=S_P, S_B=S_B, legs=inverse_kinematics(self.design, p, z))

    def compiled_arrays(
        self, p: np.ndarray, V: np.ndarray, A: np.ndarray, z: np.ndarray, Vb: np.ndarray, Ab: np.ndarray
    ) -> tuple[np.ndarray, ...]:
        """The compiled kernel over batches ``(N, 6)`` of finite values (base states zero for a fixed base; shapes
        are checked here, values by the public functions).

        Returns ``q (N, nq)``, ``v, a (N, nv)``, ``S_P, S_B (N, nv, 6)``, ``J_p, J_B (N, 6, 6)`` and the per-leg
        values ``legs (N, 6, 5)`` (see :class:`SampleState`).
        """
        n, nv = p.shape[0], self.nv
        shape = (n, 6)
        if not (p.shape == V.shape == A.shape == z.shape == Vb.shape == Ab.shape == shape):
            for name, x in (("pose", p), ("twist", V), ("acceleration", A), ("base_pose", z), ("base_twist", Vb),
                            ("base_acceleration", Ab)):  # fmt: skip
                if x.shape != shape:  # the compiled kernel does not check bounds
                    raise InputError(f"{name}: expected shape ({n}, 6), got {x.shape}")
        q, v, a = np.zeros((n, self.nq)), np.zeros((n, nv)), np.zeros((n, nv))
        S_P, S_B = np.zeros((n, nv, 6)), np.zeros((n, nv, 6))
        J_p, J_B, legs = np.empty((n, 6, 6)), np.empty((n, 6, 6)), np.empty((n, 6, LEG_COLUMNS))
        p, V, A, z, Vb, Ab = (x if x.flags.c_contiguous and x.dtype == _F64 else np.ascontiguousarray(x, dtype=float)
                              for x in (p, V, A, z, Vb, Ab))  # fmt: skip
        if tree_state_cardan_batch(p, V, A, z, Vb, Ab, self._cf, self._ci, q, v, a, S_P, S_B, J_p, J_B, legs):
            refuse_zero_length(legs[:, :, 0])  # its direction is undefined: the kernel's rows are NaN
        return q, v, a, S_P, S_B, J_p, J_B, legs

    def sample_state(self) -> SampleState:
        """A preallocated single-sample tree state filled by the compiled kernel (for real-time loops)."""
        return SampleState(self)

    # ------------------------------------------------------------------ tree-level dynamics
    def servo_torque(self, servo_moments: object) -> np.ndarray:
        """Generalised tree forces ``(N, nv)`` of the six spindle moments ``(N, 6)`` [N m].

        On the stroke coordinate: ``M / P`` for the prismatic variants (mimic, armature), ``M`` for the helical one.
        """
        m = np.atleast_2d(as_array(servo_moments, "servo_moments", (6,)))
        tau = np.zeros((m.shape[0], self.nv))
        tau[:, self.leg_v[:, 2]] = m / (self.design.pitch * self.stroke_scale)  # F = M / P, tau = F db/dcoord
        return tau

    def _servo_torque_1(self, servo_moments: np.ndarray) -> np.ndarray:
        """:meth:`servo_torque` for one validated sample ``(6,)`` (the integrators' inner loop)."""
        tau = np.zeros(self.nv)
        tau[self._stroke_v] = servo_moments * self._servo_scale
        return tau

    def platform_acceleration(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The platform's ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``, from tree states ``q (N, nq)``, ``v, a (N, nv)``
        (or single states ``(nq,)``, ``(nv,)``; the batch sizes broadcast)."""
        q, v, a = self._configuration_batch(q), _tree_batch(v, "v", self.nv), _tree_batch(a, "a", self.nv)
        (n,) = broadcast_batch(("q", "v", "a"), (q, v, a))
        q, v, a = (np.broadcast_to(x, (n, x.shape[1])) for x in (q, v, a))
        R = matrix_from_quaternion(q[:, self.platform_q + 3 : self.platform_q + 7])
        pv = self.platform_v
        lin = a[:, pv : pv + 3] + cross(v[:, pv + 3 : pv + 6], v[:, pv : pv + 3])
        out = np.concatenate(
            [np.einsum("nij,nj->ni", R, lin), np.einsum("nij,nj->ni", R, a[:, pv + 3 : pv + 6])], axis=-1
        )
        require_finite(out, "q, v, a: the platform acceleration")
        return out

    def constrained_dynamics(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau: np.ndarray,
        base_acceleration: np.ndarray | None = None,
        baumgarte: tuple[float, float] = (0.0, 0.0),
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tree accelerations ``a`` ``(nv,)``, closure forces ``(18,)`` [N] and base forces for one state, exactly.

        Solves ``M_t a + h = tau + K^T lambda``, ``K a = -gamma - Kd K v - Kp e`` (Baumgarte gains
        ``(Kp, Kd)`` [1/s^2, 1/s] on the closure error ``e`` in {I}) with Pinocchio's KKT solver
        (``pin.forwardDynamics`` with the constraint Jacobian and drift). With a moving base the base acceleration is
        prescribed exactly by six more constraint rows ``a_base = base_acceleration``; their multipliers are the
        generalised force that drives the base.
        ``lambda`` is the force the cylinder tip receives from the platform, in {I}. The third output is the
        generalised force ``(6,)`` that drives the prescribed base (empty for a fixed base): the base's power is
        its dot product with the base velocity.

        Args:
            q, v, tau: tree configuration ``(nq,)``, velocity and generalised force ``(nv,)``.
            base_acceleration: the base free-flyer's Pinocchio acceleration ``(6,)`` (local frame), moving base only.
            baumgarte: ``(Kp, Kd)``, finite and >= 0.

        Raises:
            InputError: naming the argument (type, shape, NaN, infinity, magnitude), or the state when the
                accelerations overflow.
        """
        q, v, tau = self._configuration_vector(q), as_vector(v, "v", self.nv), as_vector(tau, "tau", self.nv)
        if base_acceleration is not None:
            if not self.moving_base:
                raise InputError("base_acceleration given to a fixed-base model: build it with moving_base=True")
            base_acceleration = as_vector(base_acceleration, "base_acceleration", 6)
        if not isinstance(baumgarte, (tuple, list)) or len(baumgarte) != 2:
            raise InputTypeError(f"baumgarte: expected a pair (Kp, Kd), got {baumgarte!r:.80}")
        gains = (as_non_negative(baumgarte[0], "baumgarte Kp"), as_non_negative(baumgarte[1], "baumgarte Kd"))
        out = self._constrained_dynamics(q, v, tau, base_acceleration, gains)
        require_finite(out[0], "q, v, tau: the accelerations")
        require_finite(out[1], "q, v, tau: the closure forces")
        require_finite(out[2], "q, v, tau: the base forces")
        return out

    def _constrained_dynamics(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau: np.ndarray,
        base_acceleration: np.ndarray | None,
        baumgarte: tuple[float, float],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`constrained_dynamics` on validated ``float64`` inputs (the plant's integrators)."""
        m, d = self.model, self.data
        nv = self.nv
        ab = self._zero6 if base_acceleration is None else base_acceleration
        if self.spindle == "mimic":  # Pinocchio's KKT solver rejects mimic joints: the dense partitioned solve
            return self._partitioned_dynamics(q, v, tau, ab, baumgarte)
        pin.computeAllTerms(m, d, q, v)  # crba, the bias forces, the joint Jacobians (used below and by the KKT)
        K = self._closure_jacobian()
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))  # the closure points' acceleration at a = 0: the drift
        gamma = self._closure_drift(K, v, baumgarte)
        J, drift = self._kkt_jacobian, self._kkt_drift
        J[:18] = K
        drift[:18] = gamma
        if self.moving_base:  # the prescribed base: six more rows, a_base = base_acceleration
            drift[18:] = -ab
        a = pin.forwardDynamics(m, d, tau, J, drift).copy()  # J a = -drift, M a + h = tau + J^T lambda
        lam_all = d.lambda_c
        return a, lam_all[:18].copy(), lam_all[18:].copy()

    def _closure_drift(self, K: np.ndarray, v: np.ndarray, baumgarte: tuple[float, float]) -> np.ndarray:
        """``gamma + Kd K v + Kp e`` after a forward kinematics at zero acceleration."""
        gamma = self._closure_acceleration()
        kp, kd = baumgarte
        if kp or kd:
            gamma = gamma + kd * (K @ v) + kp * self._closure_vector()
        return gamma

    def _partitioned_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, ab: np.ndarray, baumgarte: tuple[float, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same KKT system solved densely with the base rows moved to the right-hand side (any spindle model)."""
        m, d = self.model, self.data
        nv = self.nv
        M_t = pin.crba(m, d, q)
        h = pin.rnea(m, d, q, v, np.zeros(nv))
        pin.computeJointJacobians(m, d, q)
        K = self._closure_jacobian()
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))
        gamma = self._closure_drift(K, v, baumgarte)
        ab = ab if self.moving_base else np.zeros(0)
        kn, fr = self._known_slice, self._free_slice  # the base's velocities come first in the tree
        nf = self.nv - (6 if self.moving_base else 0)
        K_f = K[:, fr]
        kkt = np.zeros((nf + 18, nf + 18))
        kkt[:nf, :nf] = M_t[fr, fr]
        kkt[:nf, nf:] = -K_f.T
        kkt[nf:, :nf] = K_f
        rhs = np.concatenate([tau[fr] - h[fr] - M_t[fr, kn] @ ab, -gamma - K[:, kn] @ ab])
        sol = np.linalg.solve(kkt, rhs)
        a = np.empty(nv)
        a[fr] = sol[:nf]
        a[kn] = ab
        lam = sol[nf:]
        tau_base = M_t[kn] @ a + h[kn] - tau[kn] - K[:, kn].T @ lam
        return a, lam, tau_base

    def energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """Kinetic ``1/2 v^T M_t v`` and potential energy (gravity, zero at z = 0 of {I}) [J] of one state.

        Pinocchio's ``computeKineticEnergy`` and ``computePotentialEnergy`` (``- sum m_i g . c_i``, the same zero);
        both reject mimic joints, whose models sum ``1/2 v^T crba(q) v`` and the bodies' ``m g z`` instead.
        """
        q, v = self._configuration_vector(q), as_vector(v, "v", self.nv)
        m, d = self.model, self.data
        if self.spindle != "mimic":
            T, U = float(pin.computeKineticEnergy(m, d, q, v)), float(pin.computePotentialEnergy(m, d, q))
            require_finite((T, U), "q, v: the energy")
            return T, U
        M_t = pin.crba(m, d, q)
        pin.forwardKinematics(m, d, q)
        grav = -m.gravity.linear
        U = 0.0
        for j in range(1, m.njoints):
            inertia = m.inertias[j]
            if inertia.mass > 0.0:
                U += inertia.mass * float(grav @ d.oMi[j].act(inertia.lever))
        T = 0.5 * float(v @ M_t @ v)
        require_finite((T, U), "q, v: the energy")
        return T, U

    def mechanical_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J] of one state: :meth:`energy` summed, in one Pinocchio call
        (``computeMechanicalEnergy``) where the model allows it."""
        if self.spindle == "mimic":
            return sum(self.energy(q, v))
        q, v = self._configuration_vector(q), as_vector(v, "v", self.nv)
        E = float(pin.computeMechanicalEnergy(self.model, self.data, q, v))
        require_finite(E, "q, v: the energy")
        return E

    def max_closure_error(self, q: np.ndarray) -> float:
        """The largest tip-anchor distance [m] of one tree configuration ``(nq,)``, by the compiled forward map of
        the joint coordinates (:func:`hexapod_pin.tree_kernel.closure_error`; :meth:`closure_error` is
        Pinocchio's forward kinematics, 20x slower, and a test checks that both agree)."""
        q = self._configuration_vector(q)
        c = self._kernel_constants
        e = _closure_error_kernel(q, c[0], c[1], c[2], c[4], c[5], c[6], c[7], c[9], c[11])
        require_finite(e, "q: the closure error")
        return e

    def _leg_rows(
        self, legs: LegKinematics, V: np.ndarray, Vb: np.ndarray, S_P: np.ndarray, S_B: np.ndarray, a: np.ndarray
    ) -> None:
        """Fill the leg rows of ``S_P``, ``S_B`` and the leg drift accelerations of ``a`` (in place), in closed form.

        With the support frame ``R_L = R_IB R_BU Rx(theta1) Ry(theta2)`` (axes ``x_L, y_L``, ``z_L = e``), the upper
        joint's velocity relative to the U-joint centre ``w = W_P V - W_B V_B`` (``W = [I, -[arm]x]``) and
        ``s = e_dot - omega_B x e`` (the leg direction's rate relative to the base):

            b_dot = e . w,   theta2_dot = x_L . s,   theta1_dot = -(y_L . s) / cos(theta2),

        because the U-joint turns the leg by ``theta1_dot a1 + theta2_dot y_L`` relative to the base, and
        ``a1 = c2 x_L + s2 e`` in the support frame. Differentiating with ``A = A_B = 0`` gives the drift:
        ``s_dot = e_ddot - omega_B x e_dot``, ``x_L_dot = omega_L x x_L`` (same for ``y_L``), and
        ``theta1_ddot = -(y_L_dot . s + y_L . s_dot) / c2 + theta1_dot theta2_dot tan(theta2)``.
        """
        n = V.shape[0]
        e, b = legs.unit_vectors, legs.b
        r, rho = legs.platform_arms, legs.base_arms
        th1, th2 = legs.u_joint_angles[..., 0], legs.u_joint_angles[..., 1]
        c1, s1, c2, s2 = np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2)
        R_IU = np.einsum("nij,kjl->nkil", legs.R_IB, self.design.u_joint_rotations)  # (n, 6, 3, 3)
        a1 = R_IU[..., 0]
        # x_L = R_IU Rx(th1) Ry(th2) e_x, y_L = R_IU Rx(th1) e_y.
        x_U = np.stack([c2, s1 * s2, -c1 * s2], axis=-1)
        y_U = np.stack([np.zeros_like(th1), c1, s1], axis=-1)
        x_L = np.einsum("nkij,nkj->nki", R_IU, x_U)
        y_L = np.einsum("nkij,nkj->nki", R_IU, y_U)
        I3 = np.broadcast_to(np.eye(3), (n, 6, 3, 3))
        W_P = np.concatenate([I3, -skew(r)], axis=-1)
        W_B = np.concatenate([I3, -skew(rho)], axis=-1)
        w = np.einsum("nkij,nj->nki", W_P, V) - np.einsum("nkij,nj->nki", W_B, Vb)
        om, omB = V[:, None, 3:], Vb[:, None, 3:]
        bd = np.sum(e * w, axis=-1)
        ed = (w - bd[..., None] * e) / b[..., None]
        sv = ed - cross(omB, e)
        t2d = np.sum(x_L * sv, axis=-1)
        t1d = -np.sum(y_L * sv, axis=-1) / c2
        zero3 = np.zeros((n, 6, 3))
        rows_P = np.stack(
            [
                -np.einsum("nki,nkij->nkj", y_L, W_P) / (b * c2)[..., None],
                np.einsum("nki,nkij->nkj", x_L, W_P) / b[..., None],
                np.einsum("nki,nkij->nkj", e, W_P),
            ],
            axis=2,
        )  # (n, 6 legs, 3 joints, 6)
        rows_B = np.stack(
            [
                (np.einsum("nki,nkij->nkj", y_L, W_B) / b[..., None] - np.concatenate([zero3, x_L], -1))
                / c2[..., None],
                -np.einsum("nki,nkij->nkj", x_L, W_B) / b[..., None] - np.concatenate([zero3, y_L], -1),
                -np.einsum("nki,nkij->nkj", e, W_B),
            ],
            axis=2,
        )
        # Drift: w_dot, b_ddot, e_ddot, s_dot with A = A_B = 0.
        wd = cross(om, cross(om, r)) - cross(omB, cross(omB, rho))
        bdd = np.sum(ed * w, axis=-1) + np.sum(e * wd, axis=-1)
        edd = (wd - bdd[..., None] * e - 2.0 * bd[..., None] * ed) / b[..., None]
        sd = edd - cross(omB, ed)
        om_L = omB + t1d[..., None] * a1 + t2d[..., None] * y_L
        t2dd = np.sum(cross(om_L, x_L) * sv, axis=-1) + np.sum(x_L * sd, axis=-1)
        t1dd = -(np.sum(cross(om_L, y_L) * sv, axis=-1) + np.sum(y_L * sd, axis=-1)) / c2 + t1d * t2d * s2 / c2
        drift = np.stack([t1dd, t2dd, bdd], axis=-1)  # (n, 6, 3)
        scale = np.array([1.0, 1.0, self.stroke_scale])
        lv = self.leg_v  # (6, 3)
        S_P[:, lv] = rows_P * scale[None, None, :, None]
        if self.moving_base:  # a fixed base has no velocity to map (its twist is zero by construction)
            S_B[:, lv] = rows_B * scale[None, None, :, None]
        a[:, lv] = drift * scale

    def _closure_vector(self) -> np.ndarray:
        """Tip minus anchor positions in {I}, ``(18,)`` [m], from the joint placements of the last kinematics."""
        d = self.data
        P = d.oMi[self._platform_joint]
        tips = np.array([d.oMi[j].translation for j in self._stroke_joints])
        return (tips - self.design.platform_anchors @ P.rotation.T - P.translation).ravel()

    def _closure_jacobian(self) -> np.ndarray:
        m, d = self.model, self.data
        K = np.empty((18, self.nv))
        for i in range(6):
            Jt = pin.getFrameJacobian(m, d, int(self.tip_frames[i]), pin.LOCAL_WORLD_ALIGNED)
            Ja = pin.getFrameJacobian(m, d, int(self.anchor_frames[i]), pin.LOCAL_WORLD_ALIGNED)
            K[3 * i : 3 * i + 3] = Jt[:3] - Ja[:3]
        return K

    def _closure_acceleration(self) -> np.ndarray:
        m, d = self.model, self.data
        out = np.empty(18)
        for i in range(6):
            at = pin.getFrameClassicalAcceleration(m, d, int(self.tip_frames[i]), pin.LOCAL_WORLD_ALIGNED).linear
            aa = pin.getFrameClassicalAcceleration(m, d, int(self.anchor_frames[i]), pin.LOCAL_WORLD_ALIGNED).linear
            out[3 * i : 3 * i + 3] = at - aa
        return out


class SampleState:
    """One tree state, overwritten in place by the compiled kernel (:mod:`hexapod_pin.tree_kernel`).

    The real-time loops (controller, plant) call :meth:`update_pose` once per evaluation: the inputs checked
    (types, shapes, finite values), the outputs written into the same buffers, a few microseconds. All vectors
    in {I}; after an update:

    Attributes:
        q ``(nq,)``, v, a ``(nv,)``: the tree state (Pinocchio conventions).
        S_P, S_B: ``(nv, 6)``, ``v = S_P V + S_B V_B``.
        J_p, J_B: ``(6, 6)`` platform and base Jacobians (``b_dot = J_p V - J_B V_B``).
        legs: ``(6, 5)`` per leg: length [m], U-joint angles theta1, theta2 [rad], spherical cone angle [rad],
            length rate [m/s] (columns ``tree_kernel.LEG_*``).
        R, R_B: ``(3, 3)`` platform and base rotations of the last :meth:`update_pose`.
    """

    def __init__(self, model: HexapodModel) -> None:
        nv = model.nv
        self.model = model
        o = workspace_offsets(model.nq, nv)
        #: Every output in one buffer (the kernel's workspace); the attributes are views into it.
        self.ws = np.zeros(o[-1])
        ws = self.ws
        self.q, self.v, self.a = ws[o[0] : o[1]], ws[o[1] : o[2]], ws[o[2] : o[3]]
        self.S_P, self.S_B = ws[o[3] : o[4]].reshape(nv, 6), ws[o[4] : o[5]].reshape(nv, 6)
        self.J_p, self.J_B = ws[o[5] : o[6]].reshape(6, 6), ws[o[6] : o[7]].reshape(6, 6)
        self.legs = ws[o[7] : o[8]].reshape(6, LEG_COLUMNS)
        self.R, self.R_B = ws[o[8] : o[9]].reshape(3, 3), ws[o[9] : o[10]].reshape(3, 3)
        self.R[:], self.R_B[:] = np.eye(3), np.eye(3)
        self._zero6, self._zero3 = np.zeros(6), np.zeros(3)
        self._constants = model._kernel_constants
        self._cf, self._ci = model._cf, model._ci
        self._moving = model.moving_base

    def update(
        self,
        R: np.ndarray,
        t: np.ndarray,
        V: np.ndarray,
        A: np.ndarray,
        R_B: np.ndarray | None = None,
        t_B: np.ndarray | None = None,
        V_B: np.ndarray | None = None,
        A_B: np.ndarray | None = None,
    ) -> SampleState:
        """Fill the state from the platform rotation ``R (3, 3)``, TCP position ``t (3,)``, twist and acceleration
        ``(6,)`` in {I}, and the base's (``None``: at rest at {I}; a fixed-base model ignores them).

        Checked: real numbers of these shapes, finite and within ``MAX_MAGNITUDE`` (:func:`_real`; the compiled
        kernel does not check bounds), else :class:`InputError` naming the argument.
        """
        z6, z3 = self._zero6, self._zero3
        R, t = _real(R, _S33, "R"), _real(t, _S3, "t")
        V, A = _real(V, _S6, "V"), _real(A, _S6, "A")
        if self._moving:
            R_B = _EYE3 if R_B is None else _real(R_B, _S33, "R_B")
            t_B = z3 if t_B is None else _real(t_B, _S3, "t_B")
            V_B = z6 if V_B is None else _real(V_B, _S6, "V_B")
            A_B = z6 if A_B is None else _real(A_B, _S6, "A_B")
        else:
            R_B, t_B, V_B, A_B = _EYE3, z3, z6, z6
        _tree_state_kernel(
            R, t, V, A, R_B, t_B, V_B, A_B, *self._constants,
            self.q, self.v, self.a, self.S_P, self.S_B, self.J_p, self.J_B, self.legs,
        )  # fmt: skip
        return self

    def update_pose(
        self,
        pose: np.ndarray,
        twist: np.ndarray,
        acceleration: np.ndarray,
        base_pose: np.ndarray | None = None,
        base_twist: np.ndarray | None = None,
        base_acceleration: np.ndarray | None = None,
    ) -> SampleState:
        """:meth:`update` from Cardan poses ``(6,)`` [m, rad], checked as :meth:`update` (NaN is an InputError).

        A missing base pose, twist or acceleration is that of a base at rest at {I} (each on its own); a fixed-base
        model ignores all three.
        """
        z6 = self._zero6
        pose, twist = _real(pose, _S6, "pose"), _real(twist, _S6, "twist")
        acceleration = _real(acceleration, _S6, "acceleration")
        if self._moving:
            base_pose = z6 if base_pose is None else _real(base_pose, _S6, "base_pose")
            base_twist = z6 if base_twist is None else _real(base_twist, _S6, "base_twist")
            base_acceleration = z6 if base_acceleration is None else _real(base_acceleration, _S6, "base_acceleration")
        else:
            base_pose = base_twist = base_acceleration = z6
        tree_state_poses(pose, twist, acceleration, base_pose, base_twist, base_acceleration, self._cf, self._ci,
                         self.ws)  # fmt: skip
        return self


_EYE3 = np.eye(3)
_S3, _S6, _S33 = (3,), (6,), (3, 3)
_F64 = np.dtype(np.float64)


def _real(x: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a checked ``float64`` array of ``shape`` (as is when it already is one): real numbers, finite and
    within :data:`~hexapod_pin._checks.MAX_MAGNITUDE` (:func:`~hexapod_pin._checks.as_vector`), else
    :class:`InputError` naming it (the compiled kernel does not check bounds, and would compile another
    specialisation for other types)."""
    if len(shape) == 1:
        return writable(as_vector(x, name, shape[0]))
    a = as_array(x, name, shape)
    if a.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got {a.shape}")
    return writable(np.ascontiguousarray(a))


def _tree_batch(x: object, name: str, size: int) -> np.ndarray:
    """Tree coordinates ``(size,)`` or ``(N, size)``, checked (:func:`~hexapod_pin._checks.as_array`), as
    ``(N, size)``."""
    a = as_array(x, name, (size,))
    if a.ndim > 2:
        raise InputError(f"{name}: expected shape ({size},) or (N, {size}), got {a.shape}")
    return np.atleast_2d(a)


def _free_flyer_rows(Rt: np.ndarray, V: np.ndarray, A: np.ndarray, iv: int, S: np.ndarray, a: np.ndarray) -> None:
    """A free-flyer's rows of ``S`` (``diag(R^T, R^T)``) and its Pinocchio acceleration in ``a`` (in place), batched:
    ``a = [R^T t_ddot - (R^T omega) x (R^T t_dot); R^T omega_dot]`` (the spatial acceleration in its own frame)."""
    S[:, iv : iv + 3, :3] = Rt
    S[:, iv + 3 : iv + 6, 3:] = Rt
    v = _local(Rt, V)
    a[:, iv : iv + 6] = _local(Rt, A)
    a[:, iv : iv + 3] -= cross(v[:, 3:], v[:, :3])


def _local(Rt: np.ndarray, V: np.ndarray) -> np.ndarray:
    return np.concatenate([np.einsum("nij,nj->ni", Rt, V[:, :3]), np.einsum("nij,nj->ni", Rt, V[:, 3:])], axis=-1)


def _batch(x: object, name: str, n: int | None = None) -> np.ndarray:
    a = as_array_quick(x, name, _S6)
    if a.ndim == 1:
        a = a[None]
    elif a.ndim != 2:
        raise InputError(f"{name}: expected shape (6,) or (N, 6), got {a.shape}")
    if n is not None and a.shape[0] != n:
        if a.shape[0] == 1:
            return np.broadcast_to(a, (n, 6)).copy()
        raise InputError(f"{name}: expected {n} samples (as many as pose, or one), got shape {a.shape}")
    return a


def _free_flyer_q(t: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Pinocchio free-flyer configurations ``[x y z qx qy qz qw]`` from positions and rotations."""
    return np.concatenate([t, quaternion_from_matrix(R)], axis=-1)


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


def build_model(design: HexapodDesign, **kwargs: object) -> HexapodModel:
    """``HexapodModel(design, **kwargs)``."""
    return HexapodModel(design, **kwargs)  # type: ignore[arg-type]


__all__ = ["SPINDLE_VARIANTS", "HexapodModel", "SampleState", "TreeState", "build_model", "mass_matrix_pattern"]
