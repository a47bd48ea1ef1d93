"""Every assembly mode: all real solutions of the direct kinematics of a 6-6 platform, with their flags.

:func:`assembly_modes` solves ``|t + T_IM o_i - u_i| = b_i`` (``docs/conventions.md``, eq. 1-2) for all poses by
parameter homotopy in Study coordinates (:mod:`hexapod_pin.kinematics.study_solver`, formulation in
``docs/assembly_modes.md``): 40 paths from a stored generic complex instance, each real endpoint polished by
Newton. The computation is purely geometric; the flags report the design's stroke, joint and conditioning
limits, the side of the parallel singularity (sign of ``det J_p``) and the distance from a guess.

:func:`nearest_other_mode_distance` and :func:`mode_separation` measure how far the nearest *other* real
assembly mode is from a pose: the margin against a mode switch.

Example (the mode-separation map over a grid of positions at the home orientation)::

    import numpy as np
    from hexapod_pin import HexapodDesign
    from hexapod_pin.kinematics.assembly_modes import mode_separation

    d = HexapodDesign.default()
    x = np.linspace(-0.1, 0.1, 9)
    X, Y = np.meshgrid(x, x, indexing="ij")
    poses = np.zeros(X.shape + (6,))
    poses[..., 0], poses[..., 1], poses[..., 2] = X, Y, d.home_pose[2]
    sep = mode_separation(d, poses)  # (9, 9) [m]; plot with plt.contourf(X, Y, sep)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_array, require_design
from .._kernels.linalg6 import condition_number6
from .._kernels.rotations import TO_CARDAN, convert_batch
from ..design.hexapod import HexapodDesign
from ..errors import AssemblyModeError, InputError
from ..rotations import exp_so3, rotation_matrix
from .inverse import LegKinematics, check_pose_array, inverse_kinematics, leg_lengths_and_jacobian, scaled_jacobian
from .study_solver import GENERIC_SOLUTION_COUNT, check_architecture_once, solve_geometry

#: Real solutions are polished until the leg-length residual is at most this [m].
MODE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class AssemblyModes:
    """Result of :func:`assembly_modes` for one set of leg lengths; ``K`` real solutions.

    Attributes:
        b: the leg lengths ``(6,)`` [m]; base_pose: the base pose ``(6,)`` in {I}, or ``None``.
        poses: the real solutions, platform poses in {I}, ``(K, 6)`` [m, rad], sorted by ``distance`` when a guess
            was given, else by the TCP height ``z`` (descending).
        residual: ``max_i |b_i - H_i(pose)|`` of each, ``(K,)`` [m] (``<= MODE_TOLERANCE`` unless ``singular``).
        det_sign: sign of ``det J_p`` (scaled), ``(K,)`` int: the side of the parallel singularity.
        condition_number: scaled ``cond(J_p)``, ``(K,)``.
        in_stroke: every leg within ``[leg_length_min, leg_length_max]``, ``(K,)`` bool (the same for all: the
            leg lengths are given).
        in_joint_limits: every U-joint and spherical-joint angle within its limit, ``(K,)`` bool.
        well_conditioned: ``condition_number <= max_condition_number``, ``(K,)`` bool.
        inside: all three, ``(K,)`` bool: the solution is a pose the rig can reach.
        distance: SE(3) distance from the guess, ``sqrt(|dt|^2 + (L theta)^2)`` with ``theta`` the rotation angle
            between the two and ``L`` the design's characteristic length, ``(K,)`` [m]; ``None`` without a guess.
        singular: the solution is a singular root of the system (on a parallel singularity: modes merging), ``(K,)``
            bool; its residual may exceed the tolerance.
        n_complex: number of distinct finite complex solutions found (real ones included): 40 for a generic 6-6
            platform; fewer for special geometries (for example 28 for the symmetric planar reference design).
        n_infinite: homotopy paths that went to infinity (``40 - n_complex`` for a special geometry).
        paths_failed: paths that failed on every gamma (0 in all our runs).
        note: a message for a non-generic count, else ``""``.
    """

    b: np.ndarray
    base_pose: np.ndarray | None
    poses: np.ndarray
    residual: np.ndarray
    det_sign: np.ndarray
    condition_number: np.ndarray
    in_stroke: np.ndarray
    in_joint_limits: np.ndarray
    well_conditioned: np.ndarray
    inside: np.ndarray
    distance: np.ndarray | None
    singular: np.ndarray
    n_complex: int
    n_infinite: int
    paths_failed: int
    note: str
    characteristic_length: float

    @property
    def count(self) -> int:
        """``K``, the number of real solutions."""
        return len(self.poses)

    def distances_to(self, pose: object) -> np.ndarray:
        """SE(3) distances ``(K,)`` [m] of the solutions from a pose ``(6,)`` (see :attr:`distance`)."""
        return se3_distance(self.poses, check_pose_array(pose, "pose"), self.characteristic_length)

    def nearest_index(self, guess: object) -> int:
        """Index of the real solution nearest (in SE(3)) to ``guess`` ``(6,)``.

        Raises:
            AssemblyModeError: there is no real solution.
        """
        g = as_array(guess, "guess", (6,))
        if g.shape != (6,):
            raise InputError(f"guess: expected shape (6,), got {g.shape}")
        if self.count == 0:
            raise AssemblyModeError("the leg lengths have no real solution: there is no assembly mode to pick")
        return int(np.argmin(self.distances_to(g)))

    def nearest(self, guess: object) -> np.ndarray:
        """The real solution nearest (in SE(3)) to ``guess`` ``(6,)``: a pose ``(6,)`` [m, rad]."""
        return self.poses[self.nearest_index(guess)].copy()


def se3_distance(poses: np.ndarray, pose: np.ndarray, length: float) -> np.ndarray:
    """``sqrt(|t1 - t2|^2 + (length * angle(R1^T R2))^2)`` between poses ``(..., 6)`` and a pose ``(6,)`` [m]."""
    dt = np.linalg.norm(poses[..., :3] - pose[:3], axis=-1)
    R = np.einsum("ji,...jk->...ik", rotation_matrix(pose[3:]), rotation_matrix(poses[..., 3:]))  # R2^T R1
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    s = 0.5 * np.linalg.norm(
        np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1), axis=-1
    )
    return np.hypot(dt, length * np.arctan2(s, c))  # atan2: exact near 0 and pi, unlike arccos


def _cardan(R: np.ndarray) -> np.ndarray:
    """Cardan angles ``(K, 3)`` of rotations ``(K, 3, 3)``, with no refusal at ``beta = +-90 deg`` (the split of
    ``alpha`` and ``gamma`` is then arbitrary, and the rotation is still reproduced): the compiled formula of
    :func:`~hexapod_pin.rotations.cardan_angles`, whose smallest ``cos(beta)`` is not looked at here."""
    flat = np.array(R, dtype=float, order="C").reshape(-1, 9)  # a writable copy: the kernel's one specialisation
    out = np.empty((flat.shape[0], 3))
    convert_batch(TO_CARDAN, flat, out)
    return out


def _polish(design: HexapodDesign, b: np.ndarray, poses: np.ndarray, base_pose: np.ndarray | None):
    """Newton on SE(3) (as the forward kinematics) for poses whose residual exceeds :data:`MODE_TOLERANCE`; at most
    three steps. Returns the residuals ``(K,)`` [m] and the inverse kinematics at the polished poses (which
    :func:`_flags` reads); updates ``poses`` in place."""
    for _ in range(4):
        bl, J = leg_lengths_and_jacobian(design, poses, base_pose)
        r = b - bl
        todo = np.max(np.abs(r), axis=-1) > 0.1 * MODE_TOLERANCE
        if not np.any(todo):
            break
        try:
            step = np.linalg.solve(J[todo], r[todo][..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
        R = np.einsum("kij,kjl->kil", exp_so3(step[:, 3:]), rotation_matrix(poses[todo, 3:]))
        poses[todo, :3] += step[:, :3]
        poses[todo, 3:] = _cardan(R)
    legs = inverse_kinematics(design, poses, base_pose)
    return np.max(np.abs(b - legs.b), axis=-1), legs


def _flags(design: HexapodDesign, legs: LegKinematics):
    """Of the poses of ``legs`` (their inverse kinematics, ``K`` poses): every leg within its stroke, every U-joint
    and spherical joint within its limit (``(K,)`` bool each), the scaled ``cond(J_p)`` and the sign of the scaled
    ``det J_p`` ``(K,)``: the definitions of :func:`hexapod_pin.kinematics.workspace.workspace_margins` (a test
    holds them equal), without its leg-clearance test, which the flags do not report."""
    stroke = np.minimum(legs.b - design.leg_length_min, design.leg_length_max - legs.b)
    u = design.u_joint_limit - np.max(np.abs(legs.u_joint_angles), axis=-1)
    s = design.spherical_joint_limit - legs.spherical_joint_angles
    Js = np.ascontiguousarray(scaled_jacobian(design, legs.J_p))
    W = np.empty((6, 6))
    cond = np.array([condition_number6(J, W) for J in Js])  # workspace_margins' own condition number
    joints = np.all(u >= 0.0, axis=-1) & np.all(s >= 0.0, axis=-1)
    return np.all(stroke >= 0.0, axis=-1), joints, cond, np.sign(np.linalg.det(Js)).astype(int)


def assembly_modes(
    design: HexapodDesign, b: object, base_pose: object | None = None, guess: object | None = None
) -> AssemblyModes:
    """All real assembly modes (poses) of ``design`` for the leg lengths ``b``.

    Args:
        design: the hexapod.
        b: leg lengths ``(6,)`` [m], each > 0. No stroke limit is applied: :attr:`AssemblyModes.in_stroke` reports it.
        base_pose: pose of the base {B} in {I}, ``(6,)``, or ``None`` for a base at rest.
        guess: an optional platform pose ``(6,)`` in {I}: the solutions get their SE(3) distance from it and are
            sorted by it.
    Returns:
        :class:`AssemblyModes`; leg lengths with no real solution give ``count == 0`` (not an error).
    Raises:
        InputError: ``b`` (or ``base_pose``, ``guess``) not finite, of the wrong shape, or a leg length <= 0.
        DesignError: an architecturally singular design (``J_p`` singular at every pose: infinitely many solutions).
    """
    require_design(design)
    bb = as_array(b, "b", (6,))
    if bb.shape != (6,):
        raise InputError(f"b: expected shape (6,), got {bb.shape}")
    if np.any(bb <= 0.0):
        i = int(np.argmax(bb <= 0.0))
        raise InputError(f"b: leg {i} length {bb[i]!r} m must be > 0")
    z = None
    u = np.asarray(design.base_anchors, float)
    if base_pose is not None:
        z = as_array(base_pose, "base_pose", (6,))
        if z.shape != (6,):
            raise InputError(f"base_pose: expected shape (6,), got {z.shape}")
        u = z[:3] + u @ rotation_matrix(z[3:]).T
    g = None if guess is None else as_array(guess, "guess", (6,))
    if g is not None and g.shape != (6,):
        raise InputError(f"guess: expected shape (6,), got {g.shape}")
    o = np.asarray(design.platform_anchors, float)
    check_architecture_once(o, design.base_anchors)  # the anchors in {B}: a base pose changes nothing
    sol = solve_geometry(o, u, bb)
    poses = np.concatenate([sol.t, _cardan(sol.R)], axis=-1) if len(sol.t) else np.zeros((0, 6))
    L = design.characteristic_length
    if len(poses):
        residual, legs = _polish(design, bb, poses, z)
        in_stroke, joints, cond, det_sign = _flags(design, legs)
        distance = se3_distance(poses, g, L) if g is not None else None
        order = np.argsort(distance, kind="stable") if g is not None else np.argsort(-poses[:, 2], kind="stable")
        well = cond <= design.max_condition_number
        singular = sol.singular
    else:
        order = np.zeros(0, dtype=int)
        residual = cond = np.zeros(0)
        distance = np.zeros(0) if g is not None else None
        det_sign = np.zeros(0, dtype=int)
        in_stroke = joints = well = singular = np.zeros(0, dtype=bool)
    note = ""
    if sol.n_complex != GENERIC_SOLUTION_COUNT:
        note = (
            f"{sol.n_complex} distinct finite complex solutions, not {GENERIC_SOLUTION_COUNT}: "
            f"{sol.n_infinite} homotopy paths went to infinity and {sol.paths_failed} failed; "
            + (f"{sol.n_singular} solutions are singular (multiple) roots; " if sol.n_singular else "")
            + "the geometry (or these leg lengths) is not generic: a planar or symmetric design has fewer "
            "finite assembly modes"
        )
    return AssemblyModes(
        b=bb,
        base_pose=z,
        poses=poses[order],
        residual=residual[order],
        det_sign=det_sign[order],
        condition_number=cond[order],
        in_stroke=in_stroke[order],
        in_joint_limits=joints[order],
        well_conditioned=well[order],
        inside=(in_stroke & joints & well)[order],
        distance=None if distance is None else distance[order],
        singular=singular[order],
        n_complex=sol.n_complex,
        n_infinite=sol.n_infinite,
        paths_failed=sol.paths_failed,
        note=note,
        characteristic_length=L,
    )


def nearest_other_mode(
    design: HexapodDesign, b: object, pose: object, base_pose: object | None = None
) -> tuple[float, np.ndarray | None]:
    """The nearest *other* real assembly mode of ``pose`` (a solution for the leg lengths ``b`` ``(6,)``): its SE(3)
    distance [m] from ``pose`` and its pose ``(6,)`` in {I}; ``(inf, None)`` when there is none.

    Raises:
        AssemblyModeError: ``pose`` is not one of the real solutions for ``b`` (farther than 1e-6 m from all).
    """
    p = check_pose_array(pose, "pose")
    if p.shape != (6,):
        raise InputError(f"pose: expected shape (6,), got {p.shape}")
    modes = assembly_modes(design, b, base_pose, guess=p)
    if modes.count == 0 or modes.distance[0] > 1e-6:
        near = f"{modes.distance[0]:.3g} m" if modes.count else "none"
        raise AssemblyModeError(f"pose is not a solution for the leg lengths b (nearest real solution: {near})")
    if modes.count == 1:
        return float("inf"), None
    return float(modes.distance[1]), modes.poses[1].copy()


def nearest_other_mode_distance(
    design: HexapodDesign, b: object, pose: object, base_pose: object | None = None
) -> float:
    """SE(3) distance [m] from ``pose`` (a solution for the leg lengths ``b``) to the nearest *other* real assembly
    mode; ``inf`` when there is none (:func:`nearest_other_mode`, which also gives that mode's pose). For
    :func:`~hexapod_pin.kinematics.forward` results: ``b`` the measured leg lengths and ``pose`` the returned pose.

    Raises:
        AssemblyModeError: ``pose`` is not one of the real solutions for ``b`` (farther than 1e-6 m from all).
    """
    return nearest_other_mode(design, b, pose, base_pose)[0]


def mode_separation(design: HexapodDesign, poses: object, base_pose: object | None = None) -> np.ndarray:
    """The distance to the nearest other real assembly mode at each pose ``(..., 6)`` in {I}: a map ``(...)`` [m]
    of the safety margin against a mode switch (``inf`` where the pose's mode is the only real one).

    The leg lengths of each pose come from the inverse kinematics; each costs one :func:`assembly_modes` call.
    """
    P = check_pose_array(poses, "poses")
    flat = P.reshape(-1, 6)
    b = leg_lengths_and_jacobian(design, flat, base_pose)[0]
    out = np.empty(len(flat))
    for k in range(len(flat)):
        out[k] = nearest_other_mode_distance(design, b[k], flat[k], base_pose)
    return out.reshape(P.shape[:-1])


__all__ = [
    "MODE_TOLERANCE",
    "AssemblyModes",
    "assembly_modes",
    "mode_separation",
    "nearest_other_mode",
    "nearest_other_mode_distance",
    "se3_distance",
]
