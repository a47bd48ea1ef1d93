"""Leg interference through Pinocchio's collision support (coal): the independent path of
:func:`hexapod_pin.interference.leg_clearances`.

The URDF's collision geometry (:func:`~hexapod_pin.urdf.urdf_string`, moving base) goes into a
``pin.GeometryModel``; ``pin.computeDistances`` gives the capsules' distances. One pose at a time: this is the
cross-check of the tests and of ``benchmarks/bench_interference.py``, not the workspace's path.
"""

from __future__ import annotations

import numpy as np

from ._checks import require_design
from .design import HexapodDesign
from .errors import DesignError
from .interference import LegClearance
from .interference_kernel import BASE_PLATE, PLATFORM_PLATE
from .kinematics import check_pose_array
from .urdf import LEG_CAPSULES

#: coal's GJK tolerance in :class:`PinocchioClearance` (its default, 1e-6, is a relative tolerance that left errors
#: of up to 7e-7 m on capsule-disc distances; with 1e-12 the paths agree to 1e-12 m).
GJK_TOLERANCE = 1e-12


class PinocchioClearance:
    """The same clearances through Pinocchio's collision support: the URDF's collision geometry
    (:func:`~hexapod_pin.urdf.urdf_string`, moving base) in a ``pin.GeometryModel`` with one collision pair per
    pair of capsules (and capsule and plate) that counts, and ``pin.computeDistances`` (coal).

    Leg pairs: the support and cylinder capsules marked ``full`` of both legs (4 pairs). Leg and base plate: the
    support's ``trimmed`` and the cylinder's ``full`` capsule; leg and platform plate: the support's ``full`` and the
    cylinder's ``trimmed`` one (:data:`~hexapod_pin.urdf.LEG_CAPSULES`).

    Raises:
        DesignError: ``leg_length_max > 2 (leg_length_min - leg_diameter)``: the URDF's two fixed-length pieces per
            leg cannot cover the leg's axis over the whole stroke (the compiled path has no such restriction).
    """

    def __init__(self, design: HexapodDesign) -> None:
        import pinocchio as pin

        from .model import HexapodModel
        from .urdf import urdf_string

        require_design(design)
        a = design.leg_length_min - design.leg_diameter
        if design.leg_length_max > 2.0 * a:
            raise DesignError(
                "leg_length_max",
                design.leg_length_max,
                f"the URDF's two collision capsules per leg cover legs up to 2 (leg_length_min - leg_diameter) = "
                f"{2.0 * a:.6g} m only",
            )
        self.design = design
        self.hexapod = HexapodModel(design, spindle="mimic", moving_base=True)
        model = self.hexapod.model
        self.geometry_model = pin.buildGeomFromUrdfString(model, urdf_string(design, moving_base=True), pin.COLLISION)
        gm = self.geometry_model
        ids = {}
        for g, obj in enumerate(gm.geometryObjects):
            ids.setdefault(model.frames[obj.parentFrame].name, []).append(g)
        pieces = {}  # (leg, link, role) -> geometry id
        for i in range(6):
            for link in ("support", "cylinder"):
                roles = [role for piece_link, role in LEG_CAPSULES if piece_link == link]
                for role, g in zip(roles, ids[f"leg{i}_{link}"], strict=True):
                    pieces[i, link, role] = g
        base, platform = ids["base"][0], ids["platform"][0]
        #: (geometry pair index) -> (leg, partner): partner a leg j > leg, or BASE_PLATE / PLATFORM_PLATE.
        self.pair_owner: list[tuple[int, int]] = []
        full = [("support", "full"), ("cylinder", "full")]
        for i in range(6):
            for j in range(i + 1, 6):
                for pi in full:
                    for pj in full:
                        gm.addCollisionPair(pin.CollisionPair(pieces[(i, *pi)], pieces[(j, *pj)]))
                        self.pair_owner.append((i, j))
            for plate, code, mine in ((base, BASE_PLATE, "support"), (platform, PLATFORM_PLATE, "cylinder")):
                for link in ("support", "cylinder"):
                    role = "trimmed" if link == mine else "full"
                    gm.addCollisionPair(pin.CollisionPair(pieces[i, link, role], plate))
                    self.pair_owner.append((i, code))
        self.geometry_data = gm.createData()  # after the pairs: a data made before them crashes computeDistances
        for request in self.geometry_data.distanceRequests:  # coal's default 1e-6 left 7e-7 m errors (capsule-disc)
            request.gjk_tolerance = GJK_TOLERANCE
        self.data = model.createData()
        self._pin = pin

    def clearances(self, pose: object, base_pose: object | None = None) -> LegClearance:
        """:func:`leg_clearances` of poses ``(N, 6)`` (or one ``(6,)``) through ``pin.computeDistances``."""
        p = check_pose_array(pose, "pose")
        single = p.ndim == 1
        q = self.hexapod.configuration(np.atleast_2d(p), None if base_pose is None else np.atleast_2d(base_pose))
        c, k = np.full((q.shape[0], 6), np.inf), np.full((q.shape[0], 6), -1, dtype=np.int64)
        pin, model, gm, gd = self._pin, self.hexapod.model, self.geometry_model, self.geometry_data
        for n in range(q.shape[0]):
            pin.computeDistances(model, self.data, gm, gd, q[n])
            for res, (i, j) in zip(gd.distanceResults, self.pair_owner, strict=True):
                d = res.min_distance
                for leg, other in ((i, j), (j, i)) if j < 6 else ((i, j),):
                    if d < c[n, leg]:
                        c[n, leg], k[n, leg] = d, other
        return LegClearance(c[0], k[0]) if single else LegClearance(c, k)


__all__ = ["PinocchioClearance"]
