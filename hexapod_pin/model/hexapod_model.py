"""The Pinocchio model of a hexapod: the open tree, its six loop closures, and the tree state.

The tree and its three spindle variants (``spindle="mimic"``, ``"helical"``, ``"armature"``) are built in
:mod:`hexapod_pin.model.tree`; the closure-constrained dynamics (the KKT system) are in
:mod:`hexapod_pin.model.constrained_dynamics`; the single-sample tree state of the real-time loops in
:mod:`hexapod_pin.model.sample_state`.

The base is fixed (``moving_base=False``) or under a free-flyer whose motion is prescribed (the paper's ground
vibration ``z``). The platform is a free-flyer; the six loop closures at the spherical joints are 3-D point
constraints (``RigidConstraintModel``, ``CONTACT_3D``) between ``leg{i}_tip`` and ``leg{i}_anchor``.

Tree velocities ``v`` follow Pinocchio: a free-flyer's ``v`` is its twist in its own (local) frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import LIMIT_TOLERANCE, as_array, as_scalar, as_vector, broadcast_batch, require_design, require_finite
from .._kernels.layout import CF_SIZE, CI_SIZE, TreeConstants, pack_constants
from .._kernels.tree import (
    LEG_COLUMNS,
    tree_state_cardan_batch,
)
from .._kernels.tree import closure_error as _closure_error_kernel
from ..constants import STANDARD_GRAVITY
from ..description.urdf import urdf_string
from ..design.hexapod import HexapodDesign
from ..errors import DesignError, InputError, InputTypeError
from ..kinematics.inverse import LegKinematics, inverse_kinematics, refuse_zero_length
from ..rotations import cross, matrix_from_quaternion
from ..states import accepts_states
from .arrays import F64, free_flyer_q, free_flyer_rows, pose_batch, tree_batch
from .constrained_dynamics import ConstrainedDynamics
from .sample_state import SampleState
from .tree import CRBA_CONVENTIONS, DEFAULT_SPINDLE, SPINDLE_VARIANTS, build_programmatic, mass_matrix_pattern

#: Largest accepted ``| |quaternion|^2 - 1 |`` of a free-flyer (platform, base) in a tree configuration ``q``:
#: far above the round-off of an integrated state (the plant renormalises every step), far below a wrong one.
QUATERNION_TOLERANCE = 1e-6


@dataclass(frozen=True)
class TreeState:
    """Tree configuration, velocity and acceleration consistent with the loop closures; batch ``(N,)``.

    Attributes:
        q: ``(N, nq)``; v: ``(N, nv)``; a: ``(N, nv)`` (Pinocchio conventions).
        S_P: ``(N, nv, 6)``, ``v = S_P V_P + S_B V_B``: the map from the platform twist ``[t_dot; omega]`` in {I}.
        S_B: ``(N, nv, 6)``: the map from the base twist in {I} (zeros for a fixed base).
        legs: the :class:`~hexapod_pin.kinematics.inverse.LegKinematics` of the samples.
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    S_P: np.ndarray
    S_B: np.ndarray
    legs: LegKinematics


class HexapodModel(ConstrainedDynamics):
    """The Pinocchio model of ``design`` with its loop closures.

    Args:
        design: the hexapod.
        spindle: ``"helical"`` (exact, all algorithms; the default, :data:`~hexapod_pin.model.tree.DEFAULT_SPINDLE`),
            ``"mimic"`` (the URDF's parse, exact) or ``"armature"`` (approximate).
        moving_base: put the base under a free-flyer (prescribed motion); otherwise it is fixed at {I}.
        gravity: magnitude of gravity along -z of {I} [m/s^2]; 0 switches it off.
    """

    def __init__(
        self,
        design: HexapodDesign,
        *,
        spindle: str = DEFAULT_SPINDLE,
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
            self.model = build_programmatic(design, spindle, moving_base)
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
        #: The free-flyers' quaternion slices of ``q``: refused when not unit (:meth:`configuration_vector`).
        self._quaternions = [("platform", self.platform_q + 3)] + ([("base", self.base_q + 3)] if moving_base else [])
        #: d(stroke coordinate)/d(b): 1 for prismatic variants, 1/P for the helical one.
        self.stroke_scale = 1.0 / design.pitch if spindle == "helical" else 1.0
        L = design.characteristic_length
        #: An upper bound on the 2-norm condition number of ``J_p`` at every pose the workspace check accepts: the
        #: scaled ``J_p``'s limit (``max_condition_number``, with the round-off allowance) times the condition number
        #: of the scaling ``diag(1, 1, 1, L, L, L)``.
        self.workspace_cond_bound = design.max_condition_number * (1.0 + LIMIT_TOLERANCE) * max(L, 1.0 / L)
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
        self.platform_joint = jp
        for i in range(6):
            tip, anchor = m.frames[int(self.tip_frames[i])], m.frames[int(self.anchor_frames[i])]
            assert tip.parentJoint == self._stroke_joints[i] and tip.placement.isIdentity()
            assert anchor.parentJoint == jp and np.allclose(anchor.placement.translation, design.platform_anchors[i])
        # The compiled kernel's constants (hexapod_pin._kernels.tree): design geometry and tree indices.
        self.kernel_constants = TreeConstants(
            platform_anchors=np.array(design.platform_anchors, dtype=float),  # writable copies (_checks.writable)
            base_anchors=np.array(design.base_anchors, dtype=float),
            u_joint_rotations=np.array(design.u_joint_rotations, dtype=float),
            spherical_axes=np.array(design.spherical_joint_axes, dtype=float),
            leg_length_min=float(design.leg_length_min),
            stroke_scale=float(self.stroke_scale),
            helical=spindle == "helical",
            leg_q=np.ascontiguousarray(self.leg_q, dtype=np.int64),
            leg_v=np.ascontiguousarray(self.leg_v, dtype=np.int64),
            platform_q=int(self.platform_q),
            platform_v=int(self.platform_v),
            base_q=int(self.base_q) if moving_base else -1,
            base_v=int(self.base_v) if moving_base else -1,
        )
        #: The same constants packed for the kernel's real-time entry points (:mod:`hexapod_pin._kernels.layout`).
        self.cf, self.ci = pack_constants(self.kernel_constants, self.nq, self.nv)
        self._pool: pin.ModelPool | None = None
        self._single: SampleState | None = None
        self._pool_key: tuple = ()
        #: Where ``crba``'s matrix can be nonzero (:func:`mass_matrix_pattern`). After the constants, ``ci`` holds it
        #: as compressed rows twice: restricted to the columns where ``S_P`` can be nonzero (platform and legs), then
        #: to those of ``S_B`` (base and legs), then the range of ``S_P``'s rows: ``_kernels.projections.mass_times``.
        self.mass_pattern = mass_matrix_pattern(m)
        legs = list(self.leg_v.ravel())
        rows_P = legs + list(range(self.platform_v, self.platform_v + 6))
        rows_B = legs + (list(range(self.base_v, self.base_v + 6)) if moving_base else [])
        packed = [self.ci]
        for rows in (rows_P, rows_B):
            keep = np.zeros(self.nv, dtype=bool)
            keep[rows] = True
            pattern = self.mass_pattern & keep[None, :]
            packed += [np.concatenate([[0], np.cumsum(pattern.sum(axis=1))]), np.nonzero(pattern)[1]]
        lo, hi = min(rows_P), max(rows_P) + 1  # then the rows where S_P can be nonzero: one range in this tree
        assert sorted(rows_P) == list(range(lo, hi))
        packed += [[lo, hi]]
        self.ci = np.concatenate(packed).astype(np.int64)
        assert self.cf.shape == (CF_SIZE,) and self.ci.shape[0] > CI_SIZE + 2 * self.nv
        # Bodies admissible one by one (masses, inertias up to MAX_MAGNITUDE) can still overflow the tree's mass
        # matrix (mass times lever arm squared): refuse such a design here rather than return infinite dynamics.
        if not np.isfinite(pin.crba(m, self.data, pin.neutral(m))).all():
            raise DesignError("design", design.name, "the tree's mass matrix overflows: masses or inertias too large")

    @property
    def single_call_state(self) -> SampleState:
        """A :class:`SampleState` owned by the model for the one-sample calls of ``hexapod_pin.dynamics`` (each call
        overwrites it; they copy what they return)."""
        if self._single is None:
            self._single = self.sample_state()
        return self._single

    def model_pool(self, threads: int) -> pin.ModelPool:
        """A ``pin.ModelPool`` of ``threads`` copies of the model for ``rneaInParallel``, made once and made again
        when the model's gravity changes (the pool holds copies)."""
        gravity = self.model.gravity.vector.copy()
        pool = self._pool
        if pool is None or self._pool_key != (threads, *gravity):
            pool = self._pool = pin.ModelPool(self.model, threads)
            self._pool_key = (threads, *gravity)
        return pool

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
    def configuration_vector(self, q: object, name: str = "q") -> np.ndarray:
        """One tree configuration ``(nq,)``, checked (:func:`~hexapod_pin._checks.as_vector`) with unit free-flyer
        quaternions (:data:`QUATERNION_TOLERANCE`), else :class:`InputError` naming ``name``."""
        q = as_vector(q, name, self.nq)
        for joint, i in self._quaternions:
            x = q[i : i + 4]
            if not abs(float(x @ x) - 1.0) <= QUATERNION_TOLERANCE:
                raise InputError(f"{name}: the {joint} quaternion {name}[{i}:{i + 4}] = {x} is not a unit quaternion")
        return q

    def _configuration_batch(self, q: object, name: str = "q") -> np.ndarray:
        """Tree configurations ``(nq,)`` or ``(N, nq)`` as ``(N, nq)``, checked as :meth:`configuration_vector`."""
        q = tree_batch(q, name, self.nq)
        for joint, i in self._quaternions:
            x = q[:, i : i + 4]
            bad = ~(np.abs(np.einsum("ni,ni->n", x, x) - 1.0) <= QUATERNION_TOLERANCE)
            if bad.any():
                k = int(np.argmax(bad))
                raise InputError(f"{name}: the {joint} quaternion {name}[{k}, {i}:{i + 4}] = {x[k]} is not a unit one")
        return q

    def configuration(self, pose: object, base_pose: object | None = None) -> np.ndarray:
        """Tree configurations ``(N, nq)`` for platform poses ``(N, 6)`` (and base poses) in {I}."""
        p, z = pose_batch(pose, "pose"), None if base_pose is None else pose_batch(base_pose, "base_pose")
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
        q[:, self.platform_q : self.platform_q + 7] = free_flyer_q(p[:, :3], legs.R_IM)
        if self.moving_base:
            zz = np.zeros((n, 6)) if z is None else z
            q[:, self.base_q : self.base_q + 7] = free_flyer_q(zz[:, :3], legs.R_IB)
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
    @accepts_states
    def tree_state(
        self,
        pose: object,
        twist: object,
        acceleration: object,
        base_pose: object | None = None,
        base_twist: object | None = None,
        base_acceleration: object | None = None,
        *,
        method: str = "compiled",
    ) -> TreeState:
        """Tree state ``(q, v, a)`` and velocity maps from platform and base states; batch ``(N,)``.

        Two exact methods give the same result (a test checks it to 1e-11, and both against a numpy oracle of the
        closed form in the tests): ``"compiled"`` (default) maps the platform and base twists to the U-joint and
        stroke rates with the closed-form leg kinematics (:mod:`hexapod_pin._kernels.tree`, whose docstring derives
        it; about 1 us per sample, see :class:`~hexapod_pin.model.sample_state.SampleState`); ``"constraints"``
        solves Pinocchio's closure constraints ``K v = 0``, ``K a + gamma = 0`` sample by sample (12 frame
        Jacobians and accelerations each), the independent path.

        Args:
            pose: platform poses ``(N, 6)`` in {I} [m, rad]; twist: ``[t_dot; omega]`` in {I}, ``(N, 6)``;
                acceleration: ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``.
            base_pose, base_twist, base_acceleration: the same for the base {B} (origin and angular motion),
                ``None`` for a base at rest.
        """
        p = pose_batch(pose, "pose")
        n = p.shape[0]
        V = pose_batch(twist, "twist", n)
        A = pose_batch(acceleration, "acceleration", n)
        moving = any(x is not None for x in (base_pose, base_twist, base_acceleration))
        if moving and not self.moving_base:
            raise InputError("base motion given to a fixed-base model: build it with moving_base=True")
        z = pose_batch(base_pose, "base_pose", n) if base_pose is not None else np.zeros((n, 6))
        Vb = pose_batch(base_twist, "base_twist", n) if base_twist is not None else np.zeros((n, 6))
        Ab = (
            pose_batch(base_acceleration, "base_acceleration", n) if base_acceleration is not None else np.zeros((n, 6))
        )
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
        free_flyer_rows(np.swapaxes(legs.R_IM, -1, -2), V, A, self.platform_v, S_P, a)
        if self.moving_base:
            free_flyer_rows(np.swapaxes(legs.R_IB, -1, -2), Vb, Ab, self.base_v, S_B, a)
        if method != "constraints":
            raise InputError(f"method: expected 'compiled' or 'constraints', got {method!r}")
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
        p, V, A, z, Vb, Ab = (x if x.flags.c_contiguous and x.dtype == F64 else np.ascontiguousarray(x, dtype=float)
                              for x in (p, V, A, z, Vb, Ab))  # fmt: skip
        if tree_state_cardan_batch(p, V, A, z, Vb, Ab, self.cf, self.ci, q, v, a, S_P, S_B, J_p, J_B, legs):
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

    def servo_torque_checked(self, servo_moments: np.ndarray) -> np.ndarray:
        """:meth:`servo_torque` for one validated sample ``(6,)`` (the integrators' inner loop)."""
        tau = np.zeros(self.nv)
        tau[self._stroke_v] = servo_moments * self._servo_scale
        return tau

    def platform_acceleration(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The platform's ``[t_ddot; omega_dot]`` in {I}, ``(N, 6)``, from tree states ``q (N, nq)``, ``v, a (N, nv)``
        (or single states ``(nq,)``, ``(nv,)``; the batch sizes broadcast)."""
        q, v, a = self._configuration_batch(q), tree_batch(v, "v", self.nv), tree_batch(a, "a", self.nv)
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

    def energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """Kinetic ``1/2 v^T M_t v`` and potential energy (gravity, zero at z = 0 of {I}) [J] of one state.

        Pinocchio's ``computeKineticEnergy`` and ``computePotentialEnergy`` (``- sum m_i g . c_i``, the same zero);
        both reject mimic joints, whose models sum ``1/2 v^T crba(q) v`` and the bodies' ``m g z`` instead.
        """
        q, v = self.configuration_vector(q), as_vector(v, "v", self.nv)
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
        q, v = self.configuration_vector(q), as_vector(v, "v", self.nv)
        E = float(pin.computeMechanicalEnergy(self.model, self.data, q, v))
        require_finite(E, "q, v: the energy")
        return E

    def max_closure_error(self, q: np.ndarray) -> float:
        """The largest tip-anchor distance [m] of one tree configuration ``(nq,)``, by the compiled forward map of
        the joint coordinates (:func:`hexapod_pin._kernels.tree.closure_error`; :meth:`closure_error` is
        Pinocchio's forward kinematics, 20x slower, and a test checks that both agree)."""
        q = self.configuration_vector(q)
        c = self.kernel_constants
        e = _closure_error_kernel(
            q, c.platform_anchors, c.base_anchors, c.u_joint_rotations, c.leg_length_min, c.stroke_scale, c.helical,
            c.leg_q, c.platform_q, c.base_q,
        )  # fmt: skip
        require_finite(e, "q: the closure error")
        return e


def build_model(design: HexapodDesign, **kwargs: object) -> HexapodModel:
    """``HexapodModel(design, **kwargs)``."""
    return HexapodModel(design, **kwargs)  # type: ignore[arg-type]


__all__ = ["SPINDLE_VARIANTS", "HexapodModel", "SampleState", "TreeState", "build_model", "mass_matrix_pattern"]
