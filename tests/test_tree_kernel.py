"""The compiled tree-state kernel and the single-sample dynamics against the numpy path, Pinocchio and Newton-Euler."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import rotations_oracle as oracle
from conftest import sample_workspace_poses
from tree_state_oracle import tree_state_numpy

from hexapod_pin import HexapodModel, InputError
from hexapod_pin._kernels.control import pd_command
from hexapod_pin._kernels.rotations import log3, quaternion_from_rotation, rotation_from_cardan
from hexapod_pin._kernels.tree import (
    LEG_B,
    LEG_B_DOT,
    LEG_SPHERICAL,
    LEG_THETA1,
    LEG_THETA2,
)
from hexapod_pin.dynamics import newton_euler
from hexapod_pin.dynamics import platform as dynamics
from hexapod_pin.dynamics.sample_dynamics import SampleDynamics
from hexapod_pin.kinematics.inverse import inverse_kinematics
from hexapod_pin.rotations import rotation_matrix

#: Exact formulas on both sides; round-off is amplified by 1/P (~200) on the helical coordinates.
REL_TOL = 1e-11
BOX = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1])


def _states(design, n, seed, moving):
    rng = np.random.default_rng(seed)
    poses = sample_workspace_poses(design, n, seed=seed + 1, box=BOX)
    V, A = rng.normal(size=(n, 6)), rng.normal(size=(n, 6)) * 5
    if not moving:
        return poses, V, A, None, None, None
    z = rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.04, 0.04, 0.04]
    return poses, V, A, z, rng.normal(size=(n, 6)), rng.normal(size=(n, 6)) * 5


def _close(x, y, tol=REL_TOL):
    return np.max(np.abs(x - y)) <= tol * max(1.0, float(np.max(np.abs(y))))


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_compiled_tree_state_equals_numpy_and_constraint_paths(design, spindle, moving_base):
    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    p, V, A, z, Vb, Ab = _states(design, 30, 60, moving_base)
    base = {"base_pose": z, "base_twist": Vb, "base_acceleration": Ab} if moving_base else {}
    c = model.tree_state(p, V, A, **base, method="compiled")
    refs = {"numpy oracle": tree_state_numpy(model, p, V, A, z, Vb, Ab)}
    refs["constraints"] = model.tree_state(p, V, A, **base, method="constraints")
    for method, ref in refs.items():
        for field in ("q", "v", "a", "S_P", "S_B"):
            assert _close(getattr(c, field), getattr(ref, field)), (method, field)


@pytest.mark.parametrize("moving_base", [False, True])
def test_sample_state_fills_every_output_like_the_batch(design, moving_base):
    model = HexapodModel(design, spindle="mimic", moving_base=moving_base)
    p, V, A, z, Vb, Ab = _states(design, 12, 61, moving_base)
    zz = np.zeros_like(p) if z is None else z
    legs = inverse_kinematics(design, p, z)
    ref = model.tree_state(p, V, A, *(() if z is None else (z, Vb, Ab)))
    st = model.sample_state()
    for k in range(p.shape[0]):
        args = (p[k], V[k], A[k]) + (() if z is None else (z[k], Vb[k], Ab[k]))
        st.update_pose(*args)
        for field in ("q", "v", "a", "S_P", "S_B"):
            assert _close(getattr(st, field), getattr(ref, field)[k]), field
        assert _close(st.J_p, legs.J_p[k], 1e-14)
        assert _close(st.J_B, legs.J_B[k], 1e-14)
        assert _close(st.legs[:, LEG_B], legs.b[k], 1e-14)
        assert _close(st.legs[:, [LEG_THETA1, LEG_THETA2]], legs.u_joint_angles[k], 1e-13)
        assert _close(st.legs[:, LEG_SPHERICAL], legs.spherical_joint_angles[k], 1e-12)
        b_dot = legs.J_p[k] @ V[k] - (0 if Vb is None else legs.J_B[k] @ Vb[k])
        assert _close(st.legs[:, LEG_B_DOT], b_dot, 1e-14)
        assert _close(st.R, rotation_matrix(p[k, 3:]), 1e-15)
        assert _close(st.R_B, rotation_matrix(zz[k, 3:]), 1e-15)


def test_compiled_quaternion_matches_numpy_on_every_branch():
    rng = np.random.default_rng(62)
    # Rotations near each of Shepperd's four branches (angle close to pi about x, y, z, and small ones).
    mats = [oracle.rotation_matrix(rng.uniform(-0.3, 0.3, 3))]
    for axis in np.eye(3):
        mats.append(pin.exp3((np.pi - 0.05) * axis + rng.uniform(-0.02, 0.02, 3)))
    mats += [pin.exp3(rng.uniform(-3, 3, 3)) for _ in range(50)]
    out = np.empty(4)
    for R in mats:
        quaternion_from_rotation(np.ascontiguousarray(R), out, 0)
        assert np.max(np.abs(out - oracle.quaternion_from_matrix(R))) < 1e-15
    R = np.empty((3, 3))
    ang = rng.uniform(-1, 1, 3)
    rotation_from_cardan(ang, R)
    assert np.max(np.abs(R - oracle.rotation_matrix(ang))) < 1e-16


@pytest.mark.parametrize("spindle", ["mimic", "helical"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_sample_dynamics_equals_newton_euler(design, spindle, moving_base):
    """One rnea (inverse dynamics) and crba + rnea (terms) per sample against the hand-derived oracle."""
    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    ne = newton_euler.NewtonEulerModel(design)
    p, V, A, z, Vb, Ab = _states(design, 10, 63, moving_base)
    ref = newton_euler.inverse_dynamics(ne, p, V, A, z, Vb, Ab)
    sd = SampleDynamics(model)
    for k in range(p.shape[0]):
        base = () if z is None else (z[k], Vb[k], Ab[k])
        F = sd.inverse_dynamics(p[k], V[k], A[k], *base)
        assert np.max(np.abs(F - ref.F[k])) <= 1e-12 * np.max(np.abs(ref.F[k]))
        M, M_B, G, g = sd.terms(p[k], V[k], *base[:2])
        for x, y in ((M, ref.M[k]), (G, ref.G[k]), (g, ref.g[k])):
            assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(y)))
        if moving_base:
            assert np.max(np.abs(M_B - ref.M_B[k])) <= 1e-12 * np.max(np.abs(ref.M_B[k]))


def test_gravity_from_the_mass_matrices_equals_pinocchios_gravity(design):
    """The moving-base shortcut g = (M + M_B) [0, 0, g0, 0, 0, 0] against computeGeneralizedGravity."""
    model = HexapodModel(design, spindle="mimic", moving_base=True)
    p, V, _, z, Vb, _ = _states(design, 20, 64, True)
    st = model.tree_state(p, V, np.zeros_like(p), z, Vb, np.zeros_like(p))
    res = dynamics.platform_dynamics(model, p, V, z, Vb)
    for k in range(p.shape[0]):
        g_t = pin.computeGeneralizedGravity(model.model, model.data, st.q[k])
        g_ref = st.S_P[k].T @ g_t
        assert np.max(np.abs(res.g[k] - g_ref)) <= 1e-12 * np.max(np.abs(g_ref))


def test_sample_dynamics_outputs_are_reused_buffers(design):
    sd = SampleDynamics(HexapodModel(design))
    a = sd.generalized_force(design.home_pose, np.zeros(6), np.zeros(6))
    first = a.copy()
    b = sd.generalized_force(design.home_pose + 0.01, np.zeros(6), np.zeros(6))
    assert a is b and not np.allclose(first, b)


def test_sample_state_refuses_wrong_shapes(design):
    st = HexapodModel(design).sample_state()
    z = np.zeros(6)
    with pytest.raises(InputError, match="expected shape"):
        st.update_pose(np.zeros(5), z, z)
    with pytest.raises(InputError, match="expected shape"):
        st.update_pose(design.home_pose, np.zeros(7), z)
    with pytest.raises(InputError, match="expected shape"):
        st.update_pose(design.home_pose, z, z, np.zeros(6), np.zeros(3), z)
    with pytest.raises(InputError, match="V: expected shape"):
        st.update(np.eye(3), np.zeros(3), np.zeros(7), z)
    with pytest.raises(InputError, match="q: expected shape"):
        HexapodModel(design).max_closure_error(np.zeros(25))
    f32 = design.home_pose.astype(np.float32)  # converted, not silently compiled for another type
    a = st.update_pose(f32, z, z).q.copy()
    assert np.array_equal(a, st.update_pose(design.home_pose, z, z).q)


def test_compiled_log3_matches_pinocchio_up_to_pi():
    rng = np.random.default_rng(65)
    out = np.empty(3)
    vectors = [rng.normal(size=3) * s for s in (1e-9, 1e-5, 1e-3, 0.1, 1.0, 2.0, 3.0)]
    vectors += [(np.pi - d) * a / np.linalg.norm(a) for d in (1e-2, 1e-3, 1e-4, 1e-6) for a in rng.normal(size=(3, 3))]
    vectors += list(rng.uniform(-1.8, 1.8, (100, 3)))
    for w in vectors:
        R = pin.exp3(w)
        log3(np.ascontiguousarray(R), out, 0)
        ref = pin.log3(R)
        assert np.max(np.abs(out - ref)) <= 1e-10 * max(1.0, np.linalg.norm(ref)), w


def test_pd_command_equals_the_public_pose_error(design):
    from hexapod_pin.control.controllers import pd_gains, pose_error

    rng = np.random.default_rng(66)
    g = pd_gains(20.0)
    out = np.empty(6)
    for _ in range(20):
        ref, pose = design.home_pose + rng.normal(size=6) * 0.05, design.home_pose + rng.normal(size=6) * 0.05
        Vr, V, Ar = rng.normal(size=(3, 6))
        pd_command(ref, Vr, Ar, pose, V, g.K_P, g.K_D, out)
        expected = Ar + g.K_D * (Vr - V) + g.K_P * pose_error(ref, pose)
        assert np.max(np.abs(out - expected)) <= 1e-12 * np.max(np.abs(expected))


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_compiled_closure_error_equals_pinocchios_kinematics(design, spindle, moving_base):
    """The tree's forward map of the joint coordinates against Pinocchio's frames, also off the closures."""
    rng = np.random.default_rng(67)
    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    q0 = model.configuration(design.home_pose + 0.01, np.full(6, 0.01) if moving_base else None)[0]
    for k in range(20):
        q = q0.copy()
        if k:
            q[model.leg_q.ravel()] += rng.normal(size=18) * 1e-3
        assert abs(model.max_closure_error(q) - model.closure_error(q).max()) <= 1e-15


@pytest.mark.parametrize("given", ["twist", "acceleration", "both"])
def test_sample_path_honours_a_base_twist_without_a_base_pose(design, given):
    """A missing base pose is the base at rest at {I} on its own: its twist and acceleration still count."""
    model = HexapodModel(design)
    rng = np.random.default_rng(68)
    V, A, Vb, Ab = rng.normal(size=(4, 6))
    Vb = Vb if given in ("twist", "both") else None
    Ab = Ab if given in ("acceleration", "both") else None
    ref = dynamics.inverse_dynamics(model, design.home_pose, V, A, None, Vb, Ab).F[0]
    F = SampleDynamics(model).inverse_dynamics(design.home_pose, V, A, None, Vb, Ab)
    assert np.max(np.abs(F - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_dynamics_read_the_models_gravity_at_call_time(design):
    """The gravity shortcut and the parallel rnea's model pool follow a changed model.gravity."""
    model = HexapodModel(design)
    p = design.home_pose + np.zeros((20, 6))
    z = np.zeros((20, 6))
    before = dynamics.inverse_dynamics(model, p, z, z).F
    model.model.gravity = pin.Motion.Zero()
    for n in (1, 20):  # the per-sample loop and the pooled batch
        res = dynamics.inverse_dynamics(model, p[:n], z[:n], z[:n])
        assert np.max(np.abs(res.F)) <= 1e-9 and np.max(np.abs(res.g)) <= 1e-9
    model.model.gravity = pin.Motion(np.array([0.0, 0.0, -9.80665, 0.0, 0.0, 0.0]))
    assert np.max(np.abs(dynamics.inverse_dynamics(model, p, z, z).F - before)) <= 1e-9


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving_base", [False, True])
def test_mass_matrix_is_zero_outside_its_pattern_and_the_sparse_products_are_exact(design, spindle, moving_base):
    """``crba`` is exactly zero where :func:`mass_matrix_pattern` says so (random states), the pattern is no larger
    than the tree's branches make it, and the compiled products over it equal the dense ones."""
    from hexapod_pin._kernels.projections import mass_times, platform_transpose_times
    from hexapod_pin.model.tree import mass_matrix_pattern

    model = HexapodModel(design, spindle=spindle, moving_base=moving_base)
    pattern = mass_matrix_pattern(model.model)
    assert np.array_equal(pattern, model.mass_pattern) and np.array_equal(pattern, pattern.T)
    p, V, A, z, Vb, Ab = _states(design, 8, 62, moving_base)
    base = {"base_pose": z, "base_twist": Vb, "base_acceleration": Ab} if moving_base else {}
    st = model.tree_state(p, V, A, **base, method="compiled")
    for k in range(8):
        M_t = pin.crba(model.model, model.data, st.q[k], pin.Convention.LOCAL).copy()
        assert np.all(M_t[~pattern] == 0.0)
        # Both conventions give the same matrix (the model uses the faster one: HexapodModel.crba_convention).
        M_w = pin.crba(model.model, model.data, st.q[k], pin.Convention.WORLD)
        assert np.max(np.abs(M_w - M_t)) <= 1e-13 * np.max(np.abs(M_t))
        MS = np.empty((model.nv, 6))
        S_P = np.ascontiguousarray(st.S_P[k])
        for which, S in enumerate((st.S_P[k], st.S_B[k])):
            dense = M_t @ S
            mass_times(M_t, np.ascontiguousarray(S), model.ci, which, False, MS)
            assert np.max(np.abs(MS - dense)) <= 1e-12 * max(1.0, float(np.max(np.abs(dense))))
            expected = S_P.T @ dense
            scale = max(1.0, float(np.max(np.abs(expected))))
            out = np.empty((6, 6))
            MS[:] = np.nan  # only S_P's rows are formed and read
            mass_times(M_t, np.ascontiguousarray(S), model.ci, which, True, MS)
            platform_transpose_times(S_P, MS, model.ci, which == 0, out)
            assert np.max(np.abs(out - expected)) <= 1e-12 * scale
            rows = np.flatnonzero(np.any(S_P != 0.0, axis=1))
            assert np.all(np.isnan(np.delete(MS, rows, axis=0)))  # the rows S_P cannot use stay untouched
    # The pattern is the tree's structure: the platform on its own, each leg with itself and the base.
    expected = np.zeros_like(pattern)
    pv = model.platform_v
    expected[pv : pv + 6, pv : pv + 6] = True
    base_rows = list(range(model.base_v, model.base_v + 6)) if moving_base else []
    for legs in model.leg_v:
        rows = base_rows + [int(j) for j in legs]
        expected[np.ix_(rows, rows)] = True
    assert np.array_equal(pattern, expected)
