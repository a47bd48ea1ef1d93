"""``python -m hexapod_pin``: the package's main job (for now, a kinematic summary of the reference design)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

import numpy as np

from . import HexapodDesign, forward_kinematics, inverse_kinematics, platform_jacobian
from .design_io import load_design
from .singularity import singularity_measures
from .workspace import workspace_margins


def main(argv: Sequence[str] | None = None) -> int:
    """Print the leg lengths, the Jacobian's conditioning and an FK round trip at the home pose."""
    argv = list(sys.argv[1:] if argv is None else argv)
    design = load_design(argv[0]) if argv else HexapodDesign.default()
    home = design.home_pose
    legs = inverse_kinematics(design, home)
    J_p = platform_jacobian(design, home, legs=legs)
    sing = singularity_measures(design, home)
    ws = workspace_margins(design, home)
    fk = forward_kinematics(design, legs.b, home + np.array([0.01, -0.01, 0.02, 0.02, -0.01, 0.03]))
    np.set_printoptions(precision=6, suppress=True)
    print(
        f"hexapod_pin design {design.name!r}: moving mass {design.moving_mass:.1f} kg, "
        f"pitch P = {design.pitch:.4e} m/rad"
    )
    print(f"home pose (x, y, z [m], alpha, beta, gamma [rad]): {home}")
    print(f"leg lengths b [m]: {legs.b}")
    print(f"stroke [m]: [{design.leg_length_min}, {design.leg_length_max}]")
    print(f"J_p row 0: {J_p[0]}")
    print(f"scaled cond(J_p) = {float(sing.condition_number):.4f}, det = {float(sing.det_J):+.4e}")
    print(f"smallest normalised workspace margin: {float(ws.margin):.3f} ({ws.limiting_names()})")
    err = float(np.max(np.abs(fk.pose - home)))
    print(f"forward kinematics from a perturbed guess: {int(fk.iterations)} Newton steps, pose error {err:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
