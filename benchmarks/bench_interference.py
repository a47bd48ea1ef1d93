"""Leg interference: the cost per pose of the clearance limit, and what it changes in the reference workspace.

Run: ``python benchmarks/bench_interference.py [--n 2000] [--coal-n 200] [--repeats 5] [--resolution 61] [--out DIR]``.

Timed side by side in one process (medians):
- the compiled clearances alone (``interference.leg_clearances``, batched);
- ``workspace_margins`` (every limit, the clearance included) and ``smallest_margins`` (the hot paths' compiled
  check, the clearance included);
- Pinocchio + coal: ``computeDistances`` on the URDF's collision capsules, one pose per call.

The workspace comparison counts the points inside with and without the clearance row: the position map at the home
height (+-0.2 m) and the orientation map at the home position (+-30 deg, gamma 0), as ``hexapod-pin workspace``
draws them, and a wide random sample of poses.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _common import RESULTS, interleaved_times, write_report

from hexapod_pin import HexapodDesign
from hexapod_pin._checks import LIMIT_TOLERANCE
from hexapod_pin.collision import PinocchioClearance
from hexapod_pin.interference import clearances_batch, leg_clearances
from hexapod_pin.kinematics import inverse_kinematics
from hexapod_pin.workspace import LIMITS, orientation_workspace, position_workspace, smallest_margins, workspace_margins


def poses(design: HexapodDesign, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    p = design.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.08, 0.3, 0.3, 0.6]
    z = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    return p, z


def _inside_counts(report) -> dict:
    """Points inside with every limit, and with the four limits without the clearance."""
    k = LIMITS.index("leg_clearance")
    norm = report.normalized
    old = np.delete(norm, k, axis=-2).reshape(norm.shape[:-2] + (-1,)).min(-1) >= -LIMIT_TOLERANCE
    new = np.asarray(report.inside)
    return {
        "points": int(new.size),
        "inside_without_clearance": int(old.sum()),
        "inside_with_clearance": int(new.sum()),
        "removed_by_clearance": int((old & ~new).sum()),
        "nearest_limit_inside_is_clearance": int((new & (report.limiting == k)).sum()),
        "smallest_clearance_inside_m": float(report.leg_clearance[new].min()) if new.any() else None,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--coal-n", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--resolution", type=int, default=61)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    d = HexapodDesign.default()
    p, z = poses(d, args.n)
    pc, zc = p[: args.coal_n], z[: args.coal_n]
    coal = PinocchioClearance(d)
    p1, z1 = p[:1].copy(), z[:1].copy()
    c1, k1 = np.empty((1, 6)), np.empty((1, 6), dtype=np.int64)
    times = interleaved_times(
        {
            "clearances": lambda: leg_clearances(d, p, z),
            "workspace_margins": lambda: workspace_margins(d, p, z),
            "smallest_margins": lambda: smallest_margins(d, p, z),
            "coal": lambda: coal.clearances(pc, zc),
        },
        args.repeats,
    )
    one = {
        "one_pose_smallest_margins": lambda: smallest_margins(d, p1, z1),
        "one_pose_clearance_kernel": lambda: clearances_batch(d, p1, z1, c1, k1),
    }
    times.update(interleaved_times(one, 200 * args.repeats))
    sizes = {"coal": args.coal_n, "one_pose_smallest_margins": 1, "one_pose_clearance_kernel": 1}
    per = {k: 1e6 * float(np.median(v)) / sizes.get(k, args.n) for k, v in times.items()}
    fast, slow = leg_clearances(d, pc, zc), coal.clearances(pc, zc)
    b = inverse_kinematics(d, pc, zc).b
    in_stroke = np.all((b >= d.leg_length_min) & (b <= d.leg_length_max), axis=1)
    clear = (fast.clearance > 1e-6) & in_stroke[:, None]  # the URDF's pieces are the capsule within the stroke
    agreement = float(np.max(np.abs(fast.clearance - slow.clearance)[clear])) if clear.any() else None

    n = args.resolution
    xs = np.linspace(-0.2, 0.2, n)
    a = np.radians(np.linspace(-30.0, 30.0, n))
    rng = np.random.default_rng(1)
    wide = d.home_pose + rng.uniform(-1, 1, (20000, 6)) * [0.3, 0.3, 0.25, 0.6, 0.6, 1.5]
    workspace = {
        "position_map": _inside_counts(position_workspace(d, xs, xs, d.home_pose[2]).report),
        "orientation_map": _inside_counts(orientation_workspace(d, a, a, 0.0, d.home_pose[:3]).report),
        "wide_random_sample": _inside_counts(workspace_margins(d, wide)),
    }
    home = workspace_margins(d, d.home_pose)
    lines = [
        f"| path | us / pose (N = {args.n}; coal N = {args.coal_n}) |",
        "| --- | ---: |",
        f"| compiled clearances, batched | {per['clearances']:.2f} |",
        f"| `workspace_margins` (all limits, clearance included) | {per['workspace_margins']:.2f} |",
        f"| `smallest_margins` (hot paths' check, clearance included) | {per['smallest_margins']:.2f} |",
        f"| Pinocchio + coal `computeDistances`, one pose per call | {per['coal']:.1f} |",
        f"| one pose: `smallest_margins` (`require_in_workspace`'s check) | {per['one_pose_smallest_margins']:.2f} |",
        f"| one pose: its clearance kernel (`clearances_batch`) | {per['one_pose_clearance_kernel']:.2f} |",
        "",
        f"coal / compiled clearances: {per['coal'] / per['clearances']:.0f} x; largest difference where clear "
        f"({int(in_stroke.sum())} poses within the stroke): {agreement:.2e} m. Home: smallest clearance "
        f"{float(home.leg_clearance.min()) * 1e3:.1f} mm, margin "
        f"{float(home.margin):.3f} ({home.limiting_names()}).",
        "",
        "| reference workspace | points | inside without clearance | inside with | removed | nearest limit inside "
        "is clearance | smallest clearance inside [mm] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, w in workspace.items():
        sc = w["smallest_clearance_inside_m"]
        lines.append(
            f"| {name} | {w['points']} | {w['inside_without_clearance']} | {w['inside_with_clearance']} "
            f"| {w['removed_by_clearance']} | {w['nearest_limit_inside_is_clearance']} "
            f"| {'-' if sc is None else f'{sc * 1e3:.1f}'} |"
        )
    result = {"us_per_pose": per, "coal_agreement_m": agreement, "workspace": workspace}
    write_report(args.out, "interference", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
