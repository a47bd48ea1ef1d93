"""Shared fixtures: the reference design and seeded samplers of poses inside its workspace."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_pin import HexapodDesign
from hexapod_pin.kinematics.workspace import workspace_margins

#: Box around the home pose from which workspace poses are drawn: +-[m, m, m, rad, rad, rad].
POSE_BOX = np.array([0.15, 0.15, 0.12, 0.3, 0.3, 0.45])


@pytest.fixture(scope="session")
def design() -> HexapodDesign:
    return HexapodDesign.default()


def sample_workspace_poses(design: HexapodDesign, n: int, seed: int, box: np.ndarray = POSE_BOX) -> np.ndarray:
    """``n`` poses ``(n, 6)`` drawn uniformly in ``home +- box`` and kept if inside every workspace limit."""
    rng = np.random.default_rng(seed)
    out = []
    while sum(len(o) for o in out) < n:
        p = design.home_pose + rng.uniform(-1.0, 1.0, (4 * n, 6)) * box
        out.append(p[workspace_margins(design, p).inside])
    return np.concatenate(out)[:n]
