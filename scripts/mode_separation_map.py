"""The mode-separation map of the reference design (for notebook 01): over a grid of TCP positions at the home
height and orientation, the SE(3) distance to the nearest other real assembly mode, a safety margin against a
mode switch.

Run: ``python scripts/mode_separation_map.py [--n 9] [--out docs/images/mode_separation.png]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hexapod_pin import HexapodDesign
from hexapod_pin.kinematics.assembly_modes import mode_separation
from hexapod_pin.kinematics.workspace import workspace_margins

OUT = Path(__file__).resolve().parents[1] / "docs" / "images" / "mode_separation.png"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=9)
    ap.add_argument("--half-width", type=float, default=0.15, help="half width of the x-y grid [m]")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    d = HexapodDesign.default()
    x = np.linspace(-args.half_width, args.half_width, args.n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    poses = np.zeros(X.shape + (6,))
    poses[..., 0], poses[..., 1], poses[..., 2] = X, Y, d.home_pose[2]
    sep = mode_separation(d, poses)  # (n, n) [m]
    inside = workspace_margins(d, poses).inside
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    cs = ax.contourf(1e3 * X, 1e3 * Y, 1e3 * sep, levels=12, cmap="viridis")
    ax.contour(1e3 * X, 1e3 * Y, inside.astype(float), levels=[0.5], colors="w", linewidths=1.5)
    fig.colorbar(cs, ax=ax, label="distance to the nearest other assembly mode [mm]")
    ax.set(xlabel="x [mm]", ylabel="y [mm]", title="Mode separation, reference design (z = home, no rotation)")
    ax.set_aspect("equal")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110, bbox_inches="tight")
    print(f"min {1e3 * sep.min():.0f} mm, max {1e3 * sep.max():.0f} mm over the grid; wrote {args.out}")


if __name__ == "__main__":
    main()
