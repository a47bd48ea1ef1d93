"""The closed-form leg kinematics of the tree state against Pinocchio's loop-closure constraints."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import HexapodModel, InputError

#: Both methods are exact; they differ by round-off amplified by 1/P (~200) for the helical coordinates.
REL_TOL = 1e-11


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_kinematic_tree_state_equals_the_constraint_solution(design, spindle, moving_base):
    rng = np.random.default_rng(50)
    n = 40
    poses = sample_workspace_poses(design, n, seed=51, box=np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1]))
    V, A = rng.normal(size=(n, 6)), rng.normal(size=(n, 6)) * 5
    base = {}
    if moving_base:
        base = {
            "base_pose": rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.04, 0.04, 0.04],
            "base_twist": rng.normal(size=(n, 6)),
            "base_acceleration": rng.normal(size=(n, 6)) * 5,
        }
    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    a = model.tree_state(poses, V, A, **base, method="kinematic")
    b = model.tree_state(poses, V, A, **base, method="constraints")
    for field in ("q", "v", "a", "S_P", "S_B"):
        x, y = getattr(a, field), getattr(b, field)
        scale = max(1.0, float(np.max(np.abs(y))))
        assert np.max(np.abs(x - y)) <= REL_TOL * scale, field
    # and the result satisfies the closures: zero closure error at q, K v = 0 checked through the constraint path.
    assert np.max(model.closure_error(a.q)) < 1e-12


def test_unknown_method_is_refused(design):
    with pytest.raises(InputError, match="method"):
        HexapodModel(design).tree_state(design.home_pose, np.zeros(6), np.zeros(6), method="bogus")
