"""All assembly modes by parameter homotopy: Dietmaier's 40 real postures, generic instances, Newton agreement,
an independent cross-check, empty and degenerate cases, and the mode-separation helpers."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import (
    AssemblyModeError,
    DesignError,
    HexapodDesign,
    InputError,
    assembly_modes,
    forward_kinematics,
    inverse_kinematics,
)
from hexapod_pin._kernels import homotopy as hk
from hexapod_pin._kernels import homotopy_lanes as hl
from hexapod_pin._kernels import homotopy_newton_lanes as hn
from hexapod_pin.kinematics.assembly_modes import (
    MODE_TOLERANCE,
    mode_separation,
    nearest_other_mode_distance,
    se3_distance,
)
from hexapod_pin.kinematics.study_solver import (
    GENERIC_SOLUTION_COUNT,
    _distinct,
    check_architecture,
    solve_geometry,
    start_system,
)
from hexapod_pin.rotations import cardan_angles, rotation_matrix

DATA = Path(__file__).resolve().parent / "data"


def generic_design(rng: np.random.Generator, base_design: HexapodDesign) -> tuple[HexapodDesign, np.ndarray]:
    """A random non-planar, non-symmetric 6-6 design (anchors perturbed by 5 cm) and a pose near its home."""
    while True:
        try:
            d = base_design.replace(
                base_anchors=base_design.base_anchors + rng.normal(0.0, 0.05, (6, 3)),
                platform_anchors=base_design.platform_anchors + rng.normal(0.0, 0.05, (6, 3)),
                leg_length_min=0.3,
                leg_length_max=1.2,
            )
        except DesignError:
            continue
        return d, d.home_pose + rng.uniform(-1, 1, 6) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]


@pytest.fixture(scope="module")
def dietmaier(design) -> tuple[HexapodDesign, np.ndarray, np.ndarray]:
    data = json.loads((DATA / "dietmaier_40_real.json").read_text())
    pose = np.concatenate([data["t"], cardan_angles(np.array(data["R"]))])
    d = design.replace(
        base_anchors=data["base"],
        platform_anchors=data["platform"],
        home_pose=pose,
        leg_length_min=0.1,
        leg_length_max=3.0,
        u_joint_limit=1.5,
        spherical_joint_limit=1.5,
        max_condition_number=1e6,
    )
    return d, np.array(data["lengths"]), pose


def test_dietmaier_platform_has_40_real_postures_each_reproducing_the_legs(dietmaier):
    d, b, pose = dietmaier
    m = assembly_modes(d, b, guess=pose)
    assert m.n_complex == 40 and m.count == 40 and m.note == ""
    legs = inverse_kinematics(d, m.poses).b
    assert np.max(np.abs(legs - b)) <= 1e-10
    assert np.all(m.residual <= MODE_TOLERANCE)
    assert m.distance[0] < 1e-6  # the published posture is among them
    # forty distinct postures, on both sides of the parallel singularity
    assert len(_distinct(np.concatenate([m.poses, np.zeros((40, 2))], axis=1).astype(complex))) == 40
    assert set(np.unique(m.det_sign)) == {-1, 1}


def test_generic_instances_have_40_complex_solutions_and_contain_the_pose(design):
    rng = np.random.default_rng(14)
    for _ in range(3):
        d, pose = generic_design(rng, design)
        b = inverse_kinematics(d, pose).b
        m = assembly_modes(d, b, guess=pose)
        assert m.n_complex == GENERIC_SOLUTION_COUNT and m.paths_failed == 0 and m.note == ""
        assert m.count % 2 == 0  # real solutions and conjugate pairs: 40 - K is even
        assert m.distance[0] < 1e-9 and np.all(np.diff(m.distance) >= 0.0)
        assert np.all(m.residual <= MODE_TOLERANCE)
        np.testing.assert_allclose(inverse_kinematics(d, m.poses).b, np.broadcast_to(b, (m.count, 6)), atol=1e-12)
        assert m.inside[0] and m.in_stroke[0] and m.in_joint_limits[0] and m.well_conditioned[0]


def test_the_mode_nearest_a_newton_solution_is_newtons(design):
    poses = sample_workspace_poses(design, 3, seed=3)
    for p in poses:
        b = inverse_kinematics(design, p).b
        newton = forward_kinematics(design, b, design.home_pose).pose
        m = assembly_modes(design, b)
        assert se3_distance(m.nearest(design.home_pose)[None], newton, design.characteristic_length)[0] < 1e-9
        i = m.nearest_index(newton)
        assert m.inside[i] and m.det_sign[i] == np.sign(forward_kinematics(design, b, newton).det_J)


def test_an_independent_tracker_on_another_gamma_finds_the_same_solutions(design):
    rng = np.random.default_rng(7)
    d, pose = generic_design(rng, design)
    b = inverse_kinematics(d, pose).b
    u, o = d.base_anchors, d.platform_anchors
    a = solve_geometry(o, u, b)
    c = solve_geometry(o, u, b, gamma_index=5, rk4=True)
    assert a.n_complex == c.n_complex == 40
    key = np.concatenate([a.complex_solutions, c.complex_solutions])
    assert len(_distinct(key)) == 40  # every solution of one run is one of the other's
    np.testing.assert_allclose(np.sort(a.t[:, 2]), np.sort(c.t[:, 2]), atol=1e-12)


def test_the_reference_design_is_special_28_finite_modes_and_says_so(design):
    pose = design.home_pose + np.array([0.02, -0.03, 0.01, 0.05, -0.04, 0.1])
    m = assembly_modes(design, inverse_kinematics(design, pose).b, guess=pose)
    assert m.n_complex == 28 and m.n_infinite == 12 and m.paths_failed == 0
    assert "28 distinct finite complex solutions, not 40" in m.note
    assert m.distance[0] < 1e-9 and m.inside[0]
    assert np.count_nonzero(m.inside) == 1  # the other modes are outside the workspace
    # planar base and platform: the mirror image of each pose through the base plane is a mode too
    assert m.count % 2 == 0


def test_leg_lengths_with_no_real_solution_give_an_empty_set(design):
    m = assembly_modes(design, np.full(6, 0.01))
    assert m.count == 0 and m.poses.shape == (0, 6) and m.residual.shape == (0,)
    with pytest.raises(AssemblyModeError, match="no real solution"):
        m.nearest(design.home_pose)


def test_an_architecturally_singular_design_is_refused_with_a_clear_message(design):
    # anchors on two circles with the same angular pattern (a conic with a projective correspondence):
    # J_p is singular at every pose
    ang = np.array([0.1, 1.0, 2.2, 3.0, 4.1, 5.3])
    base = np.column_stack([0.5 * np.cos(ang), 0.5 * np.sin(ang), np.zeros(6)])
    plat = np.column_stack([0.3 * np.cos(ang + 0.4), 0.3 * np.sin(ang + 0.4), np.zeros(6)])
    with pytest.raises(DesignError, match="architecturally singular"):
        check_architecture(plat, base)
    bad = copy.copy(design)  # the design's own checks refuse such anchors; bypass them to reach the solver
    object.__setattr__(bad, "base_anchors", base)
    object.__setattr__(bad, "platform_anchors", plat)
    with pytest.raises(DesignError, match="infinitely many solutions"):
        assembly_modes(bad, np.full(6, 0.75))


@pytest.mark.parametrize(
    ("b", "match"),
    [
        ([0.7] * 5, r"b: expected shape \(..., 6\)"),
        ([[0.7] * 6] * 2, r"b: expected shape \(6,\)"),
        ([0.7] * 5 + [math.nan], "b: non-finite"),
        ([0.7] * 5 + [-0.1], "b: leg 5 length"),
    ],
)
def test_bad_leg_lengths_are_input_errors(design, b, match):
    with pytest.raises(InputError, match=match):
        assembly_modes(design, b)


def test_base_pose_moves_the_modes_with_the_base(design):
    base_pose = np.array([0.01, -0.02, 0.03, 0.02, -0.01, 0.05])
    pose = design.home_pose + np.array([0.0, 0.02, 0.0, 0.03, 0.0, 0.0])
    b = inverse_kinematics(design, pose, base_pose).b
    m = assembly_modes(design, b, base_pose, guess=pose)
    assert m.distance[0] < 1e-9
    np.testing.assert_allclose(inverse_kinematics(design, m.poses, base_pose).b, np.tile(b, (m.count, 1)), atol=1e-12)


def test_mode_separation_map_and_nearest_other_mode(design):
    b = design.home_leg_lengths
    sep = nearest_other_mode_distance(design, b, design.home_pose)
    m = assembly_modes(design, b, guess=design.home_pose)
    assert sep == pytest.approx(m.distance[1]) and 0.1 < sep < 5.0
    poses = design.home_pose + np.array([[0.0] * 6, [0.05, 0.0, 0.0, 0.0, 0.0, 0.1]])
    out = mode_separation(design, poses)
    assert out.shape == (2,) and out[0] == pytest.approx(sep) and np.all(np.isfinite(out))
    with pytest.raises(AssemblyModeError, match="not a solution"):
        nearest_other_mode_distance(design, b, design.home_pose + [0.01, 0, 0, 0, 0, 0])


def test_the_stored_start_system_solves_its_instance():
    S = start_system()
    F = np.empty(8, dtype=np.complex128)
    for z in S.z:
        assert hk.polish(z.copy(), S.par, S.c, 0, F) < 1e-10
    assert S.z.shape == (40, 8) and len(_distinct(S.z)) == 40


def test_study_coordinates_round_trip():
    from hexapod_pin.kinematics.study_solver import pose_from_study, study_from_pose

    R = rotation_matrix(np.array([0.3, -0.2, 1.1]))
    t = np.array([0.1, -0.4, 0.8])
    z = study_from_pose(R, t)
    assert abs(z[:4] @ z[4:]) < 1e-15  # on the Study quadric
    R2, t2 = pose_from_study(3.0 * z)  # homogeneous
    np.testing.assert_allclose(R2, R, atol=1e-15)
    np.testing.assert_allclose(t2, t, atol=1e-15)


def test_the_taylor_predictor_coefficients_are_those_of_the_solution_path():
    S = start_system()
    rng = np.random.default_rng(2)
    dpar = 0.3 * (rng.normal(size=(6, 7)) + 1j * rng.normal(size=(6, 7)))
    Z = np.zeros((hk.ORDER + 1, 8), dtype=np.complex128)
    Z[0] = S.z[3]
    V = np.zeros((hk.ORDER + 1, 6, 4), dtype=np.complex128)
    F, J = np.empty(8, dtype=np.complex128), np.empty((8, 8), dtype=np.complex128)
    piv, rhs = np.empty(8, dtype=np.int64), np.empty(8, dtype=np.complex128)
    hk._system(Z[0], S.par, S.c, F, J)
    hk._lu_factor(J, piv)
    hk._taylor(Z, V, S.par.copy(), dpar, J, piv, rhs)
    errors = []
    for delta in (1e-2, 5e-3):
        z = Z[0].copy()
        hk.polish(z, S.par + delta * dpar, S.c, 20, F)  # the path's point at tau = delta
        errors.append(np.max(np.abs(sum(Z[j] * delta**j for j in range(hk.ORDER + 1)) - z)))
    # the truncation error of an order-6 Taylor polynomial falls by 2^7 when delta halves
    assert errors[0] < 1e-9 and errors[0] / errors[1] > 0.5 * 2 ** (hk.ORDER + 1)


def test_compiled_condition_estimates_and_point_comparison_match_numpy():
    S = start_system()
    rc = np.empty(40)
    hk.reciprocal_conditions(S.z, S.par, S.c, rc)
    J = np.empty((40, 8, 8), dtype=np.complex128)
    for i in range(40):
        hk.jacobian(S.z[i].copy(), S.par, S.c, J[i])
    sv = np.linalg.svd(J, compute_uv=False)
    ratio = rc / (sv[:, -1] / sv[:, 0])
    assert np.all((ratio >= 1 / 8) & (ratio <= 8))  # the 1-norm estimate is within a factor n of the 2-norm one
    hk.reciprocal_conditions(np.zeros((1, 8), dtype=np.complex128), S.par, np.zeros(8, dtype=np.complex128), rc[:1])
    assert rc[0] == 0.0  # a singular F_z
    rng = np.random.default_rng(5)
    z = rng.normal(size=(12, 8)) + 1j * rng.normal(size=(12, 8))
    z[7] = (2.0 - 1.0j) * z[3] * (1.0 + 1e-9)  # projectively equal to z[3]
    key = z / np.take_along_axis(z, np.argmax(np.abs(z), axis=1)[:, None], axis=1)
    out = np.empty((12, 12), dtype=bool)
    hk.same_points(key, 1e-6, out)
    np.testing.assert_array_equal(out, np.max(np.abs(key[:, None] - key[None]), axis=-1) <= 1e-6)
    assert out[3, 7] and out.sum() == 12 + 2


def _path_taylor(dpar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The order-ORDER Taylor coefficients at start solution 3 along ``S.par + tau dpar``, by the tracker's
    (legs-innermost) recursion and by the reference one."""
    S = start_system()
    F, J = np.empty(8, dtype=np.complex128), np.empty((8, 8), dtype=np.complex128)
    piv, rhs = np.empty(8, dtype=np.int64), np.empty(8, dtype=np.complex128)
    hk._system(S.z[3], S.par, S.c, F, J)
    hk._lu_factor(J, piv)
    out = []
    for fast in (True, False):
        Z = np.zeros((hk.ORDER + 1, 8), dtype=np.complex128)
        Z[0] = S.z[3]
        if fast:
            V = np.zeros((hk.ORDER + 1, 4, 6), dtype=np.complex128)
            P, DP = np.ascontiguousarray(S.par.T), np.ascontiguousarray(dpar.T)
            hk._taylor_t(Z, V, P, DP, J, piv, rhs, np.empty(6, dtype=np.complex128))
        else:
            hk._taylor(Z, np.zeros((hk.ORDER + 1, 6, 4), dtype=np.complex128), S.par.copy(), dpar, J, piv, rhs)
        out.append(Z)
    return out[0], out[1]


def test_the_trackers_taylor_recursion_equals_the_reference_one():
    rng = np.random.default_rng(2)
    dpar = 0.3 * (rng.normal(size=(6, 7)) + 1j * rng.normal(size=(6, 7)))
    fast, ref = _path_taylor(dpar)
    assert np.max(np.abs(fast - ref) / np.abs(ref)) < 1e-12


def test_the_pade_predictor_follows_the_path_to_order_seven_and_is_exact_for_one_pole():
    S = start_system()
    rng = np.random.default_rng(2)
    dpar = 0.3 * (rng.normal(size=(6, 7)) + 1j * rng.normal(size=(6, 7)))
    Z, _ = _path_taylor(dpar)
    F, zp = np.empty(8, dtype=np.complex128), np.empty(8, dtype=np.complex128)
    errors = []
    for delta in (1e-2, 5e-3):
        z = Z[0].copy()
        hk.polish(z, S.par + delta * dpar, S.c, 20, F)  # the path's point at tau = delta
        hk._pade(Z, complex(delta), zp)
        errors.append(np.max(np.abs(zp - z)))
    assert errors[0] < 1e-9 and errors[0] / errors[1] > 0.5 * 2 ** (hk.ORDER + 1)
    # a polynomial of degree ORDER - 2 plus a / (1 - r delta) times delta^(ORDER - 1): reproduced exactly (the
    # Taylor polynomial is not), and a zero leading coefficient falls back to the Taylor polynomial
    a = rng.normal(size=8) + 1j * rng.normal(size=8)
    r = 3.0 + 4.0j
    P = np.zeros((hk.ORDER + 1, 8), dtype=np.complex128)
    P[: hk.ORDER - 1] = rng.normal(size=(hk.ORDER - 1, 8))
    P[hk.ORDER - 1], P[hk.ORDER] = a, a * r
    P[hk.ORDER - 1, 0] = P[hk.ORDER, 0] = 0.0
    delta = 0.05 - 0.1j
    exact = sum(P[j] * delta**j for j in range(hk.ORDER - 1)) + a * delta ** (hk.ORDER - 1) / (1.0 - r * delta)
    exact[0] = sum(P[j, 0] * delta**j for j in range(hk.ORDER + 1))
    hk._pade(P, delta, zp)
    np.testing.assert_allclose(zp, exact, rtol=1e-14, atol=0)


@pytest.mark.parametrize("a", [3.0 - 4.0j, 1e-200 + 3e-201j, -2e200 + 1e199j, 1e-300j, 7.0 + 0j])
def test_the_lu_reciprocal_pivot_is_the_reciprocal(a):
    r = hk._recip(a)
    assert abs(r * a - 1.0) < 1e-15


def test_the_flags_are_the_workspace_limits(design, dietmaier):
    from hexapod_pin.kinematics.inverse import leg_lengths_and_jacobian, scaled_jacobian
    from hexapod_pin.kinematics.workspace import workspace_margins

    d, b, _ = dietmaier
    cases = [(d, b, None), (design, inverse_kinematics(design, design.home_pose).b, None)]
    base = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.1])
    cases.append((design, inverse_kinematics(design, design.home_pose + [0.03, 0, 0, 0, 0.1, 0], base).b, base))
    mixed = 0
    for dd, bb, z in cases:
        m = assembly_modes(dd, bb, base_pose=z)
        rep = workspace_margins(dd, m.poses, z)
        np.testing.assert_array_equal(m.in_stroke, np.all(rep.stroke_margin >= 0.0, axis=-1))
        joints = np.all(rep.u_joint_margin >= 0.0, axis=-1) & np.all(rep.spherical_joint_margin >= 0.0, axis=-1)
        np.testing.assert_array_equal(m.in_joint_limits, joints)
        np.testing.assert_allclose(m.condition_number, rep.condition_number, rtol=1e-12)
        Js = scaled_jacobian(dd, leg_lengths_and_jacobian(dd, m.poses, z)[1])
        np.testing.assert_array_equal(m.det_sign, np.sign(np.linalg.det(Js)).astype(int))
        mixed += len(set(joints)) == 2
    assert mixed >= 1  # some case has modes on both sides of the joint limits


def test_the_taylor_recursion_in_lanes_equals_the_reference_one_in_every_lane():
    S = start_system()
    rng = np.random.default_rng(3)
    dpar = 0.3 * (rng.normal(size=(6, 7)) + 1j * rng.normal(size=(6, 7)))
    F, J = np.empty(8, dtype=np.complex128), np.empty((8, 8, 8), dtype=np.complex128)
    piv, rhs = np.empty((8, 8), dtype=np.int64), np.empty(8, dtype=np.complex128)
    Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, W = hl.lane_arrays(S.par, dpar)
    taus = rng.normal(size=8) * 0.05 + 1j * rng.normal(size=8) * 0.05
    ref = np.zeros((8, hk.ORDER + 1, 8), dtype=np.complex128)
    for i in range(8):  # eight paths, each at its own parameters (a start solution, polished there)
        pc = S.par + taus[i] * dpar
        ref[i, 0] = S.z[5 * i]
        hk.polish(ref[i, 0], pc, S.c, 20, F)
        hk._system(ref[i, 0], pc, S.c, F, J[i])
        hk._lu_factor(J[i], piv[i])
        hl.to_lanes(i, ref[i, 0], J[i], piv[i], complex(taus[i]), Zl, LUl, perm, Tl)
    hl._taylor_lanes(Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, 8, W)
    for i in range(8):
        pc = S.par + taus[i] * dpar
        Z = ref[i].copy()
        hl.from_lanes(i, Zl, Z)
        hk._taylor(ref[i], np.zeros((hk.ORDER + 1, 6, 4), dtype=np.complex128), pc, dpar, J[i], piv[i], rhs)
        assert np.max(np.abs(Z - ref[i]) / np.abs(ref[i])) < 1e-12


def test_the_corrector_in_lanes_equals_the_scalar_one_in_every_lane():
    S = start_system()
    rng = np.random.default_rng(5)
    dpar = 0.3 * (rng.normal(size=(6, 7)) + 1j * rng.normal(size=(6, 7)))
    L, n = hl.LANES, 8
    _, _, _, P0l, DPl, _, LUl, perm, _ = hl.lane_arrays(S.par, dpar)
    Zp, dz, A, P1 = np.zeros(16 * L), np.zeros(16 * L), np.zeros(8 * 9 * 2 * L), np.zeros(7 * 6 * 2 * L)
    permw, piv_l = np.zeros(8 * L, dtype=np.int64), np.zeros(L, dtype=np.int64)
    zn, live, res, act, first, prev, nd, commit, best, bad = np.zeros((10, L))
    T1 = np.zeros(2 * L)
    F, J, piv = np.empty(8, dtype=np.complex128), np.empty((n, 8, 8), dtype=np.complex128), np.empty((n, 8), np.int64)
    rhs, dzs = np.empty(8, dtype=np.complex128), np.empty(8, dtype=np.complex128)
    taus = 0.02 * (rng.normal(size=n) + 1j * rng.normal(size=n))
    sizes = [1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 0.3]  # from converging at once to rejected
    zs, ref = np.empty((n, 8), dtype=np.complex128), np.empty(n)
    for i in range(n):
        pc = S.par + taus[i] * dpar
        z = S.z[3 * i].copy()
        hk.polish(z, pc, S.c, 20, F)
        zs[i] = z + sizes[i] * (1.0 + np.linalg.norm(z)) * (rng.normal(size=8) + 1j * rng.normal(size=8)) / 4.0
        for m in range(8):
            Zp[2 * m * L + i], Zp[(2 * m + 1) * L + i] = zs[i, m].real, zs[i, m].imag
        T1[i], T1[L + i] = taus[i].real, taus[i].imag
        zn[i] = 1.0 + np.linalg.norm(zs[i])
        live[i] = 1.0
        ref[i] = hk._correct(zs[i], pc, S.c, F, J[i], piv[i], rhs, dzs, zn[i])
    hn._params_lanes(P0l, DPl, T1, P1, n)
    hn._correct_lanes(Zp, P1, S.c, zn, live, A, permw, dz, LUl, perm, res, act, first, prev, nd, commit, best,
                      piv_l, bad, n)  # fmt: skip
    assert np.sum(ref[:n] >= 0.0) >= 5 and np.sum(ref[:n] < 0.0) >= 1  # accepted and rejected lanes
    for i in range(n):
        assert (res[i] >= 0.0) == (ref[i] >= 0.0)
        if ref[i] < 0.0:
            continue
        # the first correction (relative to 1 + |z|), to 1e-12 of itself or 1e-15 of the point (the residual's
        # cancellation bounds a tiny correction's relative accuracy)
        assert abs(res[i] - ref[i]) <= max(1e-12 * ref[i], 1e-15)
        z = np.array([complex(Zp[2 * m * L + i], Zp[(2 * m + 1) * L + i]) for m in range(8)])
        assert np.max(np.abs(z - zs[i])) <= 1e-12 * (1.0 + np.linalg.norm(zs[i]))
        lu = np.array([[complex(LUl[(16 * r + 2 * q) * L + i], LUl[(16 * r + 2 * q + 1) * L + i]) for q in range(8)]
                       for r in range(8)])  # fmt: skip
        assert np.max(np.abs(lu - J[i])) <= 1e-12 * np.max(np.abs(J[i]))
        rows = list(range(8))
        for k in range(8):
            rows[k], rows[piv[i, k]] = rows[piv[i, k]], rows[k]
        np.testing.assert_array_equal(perm.reshape(8, L)[:, i], rows)


def test_the_lane_tracker_follows_the_same_paths_as_the_path_by_path_one():
    S = start_system()
    rng = np.random.default_rng(4)
    par1 = S.par + 0.2 * (rng.normal(size=(6, 7)) + 0.3j * rng.normal(size=(6, 7)))
    out = []
    for f in (hk.track_paths, hl.track_paths, hn.track_paths):
        ends, status, steps, rejects = (np.empty((40, 8), complex), *(np.empty(40, np.int64) for _ in range(3)))
        f(S.z, S.par, par1, S.c, complex(S.gammas[0]), ends, status, steps, rejects, 2000, 1e-10, 1e-3)
        out.append((ends, status, steps, rejects))
    e0, s0, n0, r0 = out[0]
    for e1, s1, n1, r1 in out[1:]:  # the Taylor coefficients in lanes; the corrector in lanes too
        np.testing.assert_array_equal(s1, s0)
        np.testing.assert_array_equal(n1, n0)  # the same steps: only the rounding differs
        np.testing.assert_array_equal(r1, r0)
        ok = s0 == hk.TRACK_OK
        assert ok.sum() >= 36 and np.max(np.abs(e1[ok] - e0[ok])) < 1e-10
