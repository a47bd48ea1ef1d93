"""``python -m hexapod_pin``: the package's main job.

A kinematic summary of the design at its home pose, then a short version of the paper's study 1 (base noise
0-5 Hz about alpha and beta, legs clamped, then the stabilisation controller of eq. (7) with the reduced model
and a one-sample delay) with its isolation in dB next to the paper's 42-59 dB.

Exit status: 0; 1 if the study stopped early on a limit; 2 for an error (one line on stderr); 130 on Ctrl-C.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import numpy as np

from . import HexapodDesign, forward_kinematics, inverse_kinematics, platform_jacobian
from ._entry import EXIT_CHECK_FAILED, ArgumentParser, run_entry, say
from .design.files import load_design
from .kinematics.singularity import singularity_measures
from .kinematics.workspace import workspace_margins


def main(argv: Sequence[str] | None = None) -> int:
    """Print the kinematic summary, then run the short study (``--duration`` seconds, 0 to skip); returns the
    exit status."""
    return run_entry(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = ArgumentParser(prog="python -m hexapod_pin", description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", help="design file (TOML); default: the reference design")
    ap.add_argument("--design", dest="design_option", metavar="DESIGN", help="the same, as the other commands")
    ap.add_argument("--duration", type=float, default=4.0, help="simulated time of the study [s] (0: skip)")
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.design and args.design_option:
        ap.error("give the design file once (positional or --design)")
    path = args.design or args.design_option
    design = load_design(path) if path else HexapodDesign.default()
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
    if args.duration > 0:
        return _short_study(design, args.duration)
    return 0


def _short_study(design: HexapodDesign, duration: float) -> int:
    from .studies.paper import PAPER, StudyConfig, run_study

    config = StudyConfig(
        study="isolation",
        duration=duration,
        clamp_until=duration / 3,
        settle=min(0.5, duration / 12),
        model="reduced",
        delay_samples=1,
    )
    print(
        f"study 1, short: {duration:g} s, legs clamped for {config.clamp_until:.2g} s, then eq. (7) with the reduced "
        "model and a one-sample delay at 1 kHz ..."
    )
    _, metrics = run_study(config, design)
    iso = metrics.get("isolation_dB", {})
    gamma = metrics.get("induced_rms", {}).get("gamma_deg", float("nan"))
    lo, hi = PAPER["isolation_dB_alpha_beta"]
    print(
        f"isolation: alpha {iso.get('alpha', float('nan')):.1f} dB, beta {iso.get('beta', float('nan')):.1f} dB "
        f"(paper: {lo:.0f}-{hi:.0f} dB); induced gamma {gamma:.2e} deg RMS; "
        f"{metrics['real_time_factor']:.2f} x real time"
    )
    stop = metrics.get("stopped")
    if stop:
        say(f"stopped early: {stop['message']} ({duration:g} s asked for)")
        return EXIT_CHECK_FAILED
    return 0


if __name__ == "__main__":
    sys.exit(main())
