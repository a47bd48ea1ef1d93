"""Singularity measures and the paper's three kinds of singularity (section 3).

1. ``cardan``: the Cardan parameterisation degenerates at ``beta = +-90 deg`` (``det E = cos beta = 0``);
   the pose is fine, its angles are not unique and the angle rates blow up.
2. ``parallel``: ``J_p`` is singular (``det J_p = 0``): some platform twist needs no leg motion, and
   finite loads need infinite leg forces (the paper's "structural singularity").
3. ``serial``: the inverse map loses rank: a leg can no longer change its length in one direction, so the
   platform loses a degree of freedom. For prismatic legs this happens at a zero leg length, and in
   practice at a stroke end; both are reported.

The measures use the dimensionless scaled Jacobian (:func:`hexapod_pin.kinematics.inverse.scaled_jacobian`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.hexapod import HexapodDesign
from ..errors import SingularityError
from ..rotations import CARDAN_SINGULAR_COS
from ..states import accepts_states
from .inverse import inverse_kinematics, platform_jacobian, scaled_jacobian

#: Scaled condition number above which J_p counts as numerically singular (double precision loses >= 8 digits).
PARALLEL_SINGULAR_COND = 1e8
#: Distance to a stroke end [m] (or a leg length) below which a leg counts as at its end.
SERIAL_SINGULAR_LENGTH = 1e-9


@dataclass(frozen=True)
class SingularityReport:
    """Measures for a batch ``(...)`` of poses.

    Attributes:
        det_J: determinant of the scaled ``J_p`` (dimensionless), ``(...)``; its sign names the assembly mode.
        condition_number: 2-norm condition number of the scaled ``J_p``, ``(...)``.
        cos_beta: ``cos(beta)`` of the pose, ``(...)``: 0 at the Cardan singularity.
        stroke_distance: smallest distance of a leg to a stroke end or to zero length, ``(...)`` [m].
        cardan, parallel, serial: flags of the three kinds, ``(...)`` bool.
    """

    det_J: np.ndarray
    condition_number: np.ndarray
    cos_beta: np.ndarray
    stroke_distance: np.ndarray
    cardan: np.ndarray
    parallel: np.ndarray
    serial: np.ndarray

    @property
    def singular(self) -> np.ndarray:
        """Any of the three kinds, ``(...)`` bool."""
        return self.cardan | self.parallel | self.serial


@accepts_states
def singularity_measures(design: HexapodDesign, pose: object, base_pose: object | None = None) -> SingularityReport:
    """Determinant, condition number and the three kinds of singularity for poses ``(..., 6)``."""
    legs = inverse_kinematics(design, pose, base_pose)
    Js = scaled_jacobian(design, platform_jacobian(design, pose, base_pose, legs=legs))
    det = np.linalg.det(Js)
    sv = np.linalg.svd(Js, compute_uv=False)
    with np.errstate(divide="ignore"):
        cond = np.where(sv[..., -1] > 0, sv[..., 0] / np.where(sv[..., -1] > 0, sv[..., -1], 1.0), np.inf)
    cos_beta = np.cos(np.asarray(pose, dtype=float)[..., 4])
    cos_beta = np.broadcast_to(cos_beta, det.shape)
    b = legs.b
    dist = np.min(np.minimum(np.minimum(b - design.leg_length_min, design.leg_length_max - b), b), axis=-1)
    return SingularityReport(
        det_J=det,
        condition_number=cond,
        cos_beta=cos_beta,
        stroke_distance=dist,
        cardan=np.abs(cos_beta) < CARDAN_SINGULAR_COS,
        parallel=cond > PARALLEL_SINGULAR_COND,
        serial=dist < SERIAL_SINGULAR_LENGTH,
    )


def check_singularity(design: HexapodDesign, pose: object, base_pose: object | None = None) -> SingularityReport:
    """Raise :class:`SingularityError` naming the kind if any pose is singular; else return the report."""
    rep = singularity_measures(design, pose, base_pose)
    for kind in ("parallel", "cardan", "serial"):
        flags = np.asarray(getattr(rep, kind))
        if np.any(flags):
            idx = tuple(int(i) for i in np.argwhere(flags)[0]) if flags.ndim else None
            at = f" at batch index {idx}" if idx is not None else ""
            c = float(rep.condition_number[idx] if idx is not None else rep.condition_number)
            detail = {
                "parallel": f"scaled cond(J_p) = {c:.3g} > {PARALLEL_SINGULAR_COND:.0e}",
                "cardan": "beta = +-90 deg",
                "serial": "a leg is at a stroke end or at zero length",
            }[kind]
            raise SingularityError(kind, detail + at, condition_number=c)
    return rep
