"""The closed-form leg kinematics of the tree state (compiled, and the tests' numpy oracle) against Pinocchio's
loop-closure constraints."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sample_workspace_poses
from tree_state_oracle import tree_state_numpy

from hexapod_pin import HexapodModel, InputError

#: Both methods are exact; they differ by round-off amplified by 1/P (~200) for the helical coordinates.
REL_TOL = 1e-11


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_closed_form_tree_state_equals_the_constraint_solution(design, spindle, moving_base):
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
    a = tree_state_numpy(model, poses, V, A, *(base.get(k) for k in ("base_pose", "base_twist", "base_acceleration")))
    b = model.tree_state(poses, V, A, **base, method="constraints")
    c = model.tree_state(poses, V, A, **base)  # the package's own: compiled
    for field in ("q", "v", "a", "S_P", "S_B"):
        x, y, w = getattr(a, field), getattr(b, field), getattr(c, field)
        scale = max(1.0, float(np.max(np.abs(y))))
        assert np.max(np.abs(x - y)) <= REL_TOL * scale, field
        assert np.max(np.abs(w - y)) <= REL_TOL * scale, field
    # and the result satisfies the closures: zero closure error at q, K v = 0 checked through the constraint path.
    assert np.max(model.closure_error(a.q)) < 1e-12


def test_unknown_method_is_refused(design):
    with pytest.raises(InputError, match="method"):
        HexapodModel(design).tree_state(design.home_pose, np.zeros(6), np.zeros(6), method="bogus")


@pytest.mark.parametrize("spindle", ["helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_pinocchio_kkt_equals_the_dense_partitioned_solve(design, spindle, moving_base):
    """constrained_dynamics (pin.forwardDynamics with the base rows as constraints) against the dense solve."""
    rng = np.random.default_rng(52)
    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    base = {"base_pose": [0.01, -0.02, 0.0, 0.03, -0.02, 0.01], "base_twist": rng.normal(size=6)} if moving_base else {}
    st = model.tree_state(design.home_pose + 0.01, rng.normal(size=6), rng.normal(size=6), **base)
    q, v = st.q[0], st.v[0]
    tau = model.servo_torque(rng.normal(size=6))[0]
    ab = rng.normal(size=6) if moving_base else None
    gains = (1e4, 200.0)
    a1, lam1, tb1 = model.constrained_dynamics(q, v, tau, ab, gains)
    a2, lam2, tb2 = model._partitioned_dynamics(q, v, tau, np.zeros(6) if ab is None else ab, gains)
    for x, y in ((a1, a2), (lam1, lam2), (tb1, tb2)):
        assert x.shape == y.shape
        if y.size:  # a fixed base has no base force
            assert np.max(np.abs(x - y)) <= REL_TOL * max(1.0, float(np.max(np.abs(y))))
