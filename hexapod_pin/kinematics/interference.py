"""Leg interference: the clearance of each leg to the other legs and to both plates, a workspace limit.

Geometry (``docs/interference.md``):

- leg i is the capsule of radius ``leg_diameter / 2`` around the segment ``[u_i, o_i]`` between its joint centres
  (the URDF's collision capsules: :func:`~hexapod_pin.description.urdf.leg_capsules`);
- the plates are solid discs, those of the URDF (:func:`~hexapod_pin.description.urdf.plate_cylinders`): the base plate
in {B},
  the platform plate in {M};
- pairs: every leg with every other leg (15 pairs, adjacent legs included: those are the ones that cross), and
  every leg with each plate. Each leg is jointed to both plates; against a plate, the leg's part within
  ``s = leg_diameter`` of its joint on that plate (``min(s, b_i / 2)``) is left out: that is the joint's own region,
  whose contact with its plate the joint-angle limits govern.

The clearance of a leg is the smallest signed distance of its capsule to any partner [m]: negative when they
interfere (two legs: the axes' distance minus the diameter; a plate: the smallest signed distance of the leg's axis
to the disc minus the radius). The limit is ``clearance >= min_leg_clearance``.

Two paths compute it:

- :func:`leg_clearances`: compiled exact distances (:mod:`hexapod_pin._kernels.interference`), batched; the
  workspace's path;
- :class:`~hexapod_pin.model.collision.PinocchioClearance`: Pinocchio's collision support (coal) on the URDF's collision
  geometry (``buildGeomFromUrdfString``, ``computeDistances``), one pose at a time; the cross-check of the tests.
  It sits in the model layer (it builds the Pinocchio model), this module in the kinematics layer.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._checks import broadcast_batch, check_pose_array, require_design
from .._kernels.interference import joint_centres, leg_clearances_kernel
from .._kernels.rotations import rotation_from_cardan
from ..description.urdf import plate_cylinders
from ..design.hexapod import HexapodDesign

#: Names of the partners of :attr:`LegClearance.partner`: the legs, then the plates.
PARTNERS = ("leg 0", "leg 1", "leg 2", "leg 3", "leg 4", "leg 5", "base plate", "platform plate")


@dataclass(frozen=True)
class LegClearance:
    """The clearance of each leg for a batch ``(...)`` of poses.

    Attributes:
        clearance: the smallest signed distance of leg i to another leg or a plate, ``(..., 6)`` [m].
        partner: what sets it, ``(..., 6)`` int: another leg 0..5, 6 the base plate, 7 the platform plate
            (names in :data:`PARTNERS`).
    """

    clearance: np.ndarray
    partner: np.ndarray


#: :func:`interference_constants` per design object (``id`` -> weak reference, constants): the hot paths' single
#: poses would otherwise pay the plates' derivation (tens of microseconds) on every call.
_CONSTANTS: dict[int, tuple[weakref.ref, tuple[float, float, np.ndarray]]] = {}


def interference_constants(design: HexapodDesign) -> tuple[float, float, np.ndarray]:
    """The leg radius [m], the joint exclusion ``s`` [m] and the plates ``(2, 3)`` (:func:`plate_cylinders`,
    read-only), computed once per design object (designs are immutable)."""
    hit = _CONSTANTS.get(id(design))
    if hit is not None and hit[0]() is design:
        return hit[1]
    plates = np.ascontiguousarray(plate_cylinders(design), dtype=float)
    plates.setflags(write=False)
    value = (0.5 * design.leg_diameter, float(design.leg_diameter), plates)
    if len(_CONSTANTS) >= 256:  # designs made in a loop (a sweep): keep the cache small
        _CONSTANTS.clear()
    _CONSTANTS[id(design)] = (weakref.ref(design), value)
    return value


def leg_clearances(design: HexapodDesign, pose: object, base_pose: object | None = None) -> LegClearance:
    """The clearances of poses ``(..., 6)`` [m, rad] in {I} (optionally with base poses ``(..., 6)``), compiled.

    Raises:
        InputError: a pose or base pose of the wrong shape or with non-finite values.
    """
    require_design(design)
    p = check_pose_array(pose, "pose")
    z = None if base_pose is None else check_pose_array(base_pose, "base_pose")
    shape = p.shape if z is None else broadcast_batch(("pose", "base_pose"), (p, z)) + (6,)
    pf = np.ascontiguousarray(np.broadcast_to(p, shape).reshape(-1, 6), dtype=float)
    zf = np.zeros_like(pf) if z is None else np.ascontiguousarray(np.broadcast_to(z, shape).reshape(-1, 6))
    c, k = np.empty((pf.shape[0], 6)), np.empty((pf.shape[0], 6), dtype=np.int64)
    clearances_batch(design, pf, zf, c, k)
    return LegClearance(c.reshape(shape), k.reshape(shape))


def clearances_batch(design: HexapodDesign, pose: np.ndarray, base_pose: np.ndarray, c: np.ndarray, k: np.ndarray):
    """:func:`leg_clearances` of poses ``(N, 6)`` with base poses ``(N, 6)`` into ``c, k (N, 6)``; no input checks."""
    r, s, plates = interference_constants(design)
    _clearances(
        pose, base_pose, np.ascontiguousarray(design.platform_anchors, dtype=float),
        np.ascontiguousarray(design.base_anchors, dtype=float), r, s, plates, c, k,
    )  # fmt: skip


@njit(cache=True, no_cfunc_wrapper=True)
def _clearances(pose, base_pose, anchors, base_anchors, radius, exclusion, plates, c, k) -> None:
    R, R_B = np.empty((3, 3)), np.empty((3, 3))
    u, o = np.empty((6, 3)), np.empty((6, 3))
    a, bb, w = np.empty(3), np.empty(3), np.empty(3)
    for n in range(pose.shape[0]):
        rotation_from_cardan(pose[n, 3:], R)
        rotation_from_cardan(base_pose[n, 3:], R_B)
        joint_centres(pose[n], base_pose[n], anchors, base_anchors, R, R_B, u, o)
        leg_clearances_kernel(u, o, R_B, base_pose[n, :3], R, pose[n, :3], radius, exclusion, plates, c[n], k[n],
                              a, bb, w)  # fmt: skip


__all__ = ["PARTNERS", "LegClearance", "interference_constants", "leg_clearances"]
