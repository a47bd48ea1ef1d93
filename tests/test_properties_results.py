"""Property-based suite (issue 11), the result types of the kinematics and the gains: :class:`LegKinematics`,
:class:`WorkspaceReport` (with :class:`LegInterferenceError`), :class:`SingularityReport` and :class:`PDGains`.

Unlike the table entries (any argument, only the outcome checked), these properties draw valid inputs and check
the documented meaning of every field against an independent computation: the geometry from the design's anchors
and scipy's rotations, the Jacobian by central differences of the leg lengths, the condition number and the
determinant from numpy's SVD of a Jacobian built here, the poles from ``numpy.roots``. Seeded.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from properties.outcome import PROPS, check_outcome, extreme, ok
from properties.specs import covers
from properties.strategies_arrays import DESIGN, EXTREME_SCALARS, HOME, floats, scalars
from scipy.spatial.transform import Rotation

import hexapod_pin as hp
from hexapod_pin.kinematics.workspace import LIMITS

#: Fewer examples for the properties that run the forward kinematics or the workspace per example.
FEW = settings(PROPS, max_examples=60)
#: Poses drawn in ``HOME +- box`` [m, m, m, rad, rad, rad]: ``NEAR`` is mostly inside the workspace, ``WIDE`` (the
#: conftest's sampling box) crosses every limit.
NEAR = np.array([0.05, 0.05, 0.04, 0.1, 0.1, 0.15])
WIDE = np.array([0.15, 0.15, 0.12, 0.3, 0.3, 0.45])
#: Base poses within +-0.01 [m, rad] of {I}.
BASE_BOX = 0.01
#: A design whose legs interfere in about a third of the WIDE poses (30 mm minimum clearance, 5 mm by default).
CLEARANCE_DESIGN = DESIGN.replace(min_leg_clearance=0.03)
#: Geometry (sums and products of O(1) numbers): a few ulp.
EXACT = 1e-12
#: Central differences of the leg lengths with h = 1e-6: truncation ~ h^2 |b'''| ~ 1e-12, round-off
#: ~ eps |b| / h ~ 2e-10 m/s per unit twist.
FD_STEP = 1e-6
FD_TOL = 1e-8
#: Forward kinematics: converged to its default 1e-12 m on the leg lengths; the pose then agrees to
#: cond(J_p) * 1e-12 (cond <= 10 inside the workspace).
FK_TOL = 1e-9


# ------------------------------------------------------------------------------------------------ helpers
def _unit(n: int) -> st.SearchStrategy[np.ndarray]:
    return st.lists(floats(-1.0, 1.0), min_size=n, max_size=n).map(np.array)


@st.composite
def pose_batches(draw, box: np.ndarray = NEAR, base: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """A batch ``(n, 6)`` of poses in ``HOME +- box`` (n = 1..4) and base poses ``(n, 6)`` near {I}, or ``None``."""
    n = draw(st.integers(1, 4))
    pose = np.array([HOME + box * draw(_unit(6)) for _ in range(n)])
    if not base or draw(st.booleans()):
        return pose, None
    return pose, np.array([BASE_BOX * draw(_unit(6)) for _ in range(n)])


def _rot(angles: np.ndarray) -> np.ndarray:
    """``Rx(alpha) Ry(beta) Rz(gamma)`` ``(n, 3, 3)`` by scipy (intrinsic XYZ), independent of the package."""
    return Rotation.from_euler("XYZ", angles).as_matrix()


def _geometry(design: hp.HexapodDesign, pose: np.ndarray, base: np.ndarray | None):
    """The legs from the anchors: ``(R_IM, t, o, u)`` with ``o (n, 6, 3)`` the platform and ``u`` the base points."""
    R, t = _rot(pose[:, 3:]), pose[:, :3]
    o = t[:, None, :] + np.einsum("njk,ik->nij", R, design.platform_anchors)
    if base is None:
        u = np.broadcast_to(design.base_anchors, o.shape)
    else:
        u = base[:, None, :3] + np.einsum("njk,ik->nij", _rot(base[:, 3:]), design.base_anchors)
    return R, t, o, u


def _jacobian(design: hp.HexapodDesign, pose: np.ndarray, base: np.ndarray | None) -> np.ndarray:
    """``J_p`` ``(n, 6, 6)`` from the geometry: row i = ``[e_i, (R a_i) x e_i]`` (``b_dot_i = e_i . (v + w x r_i)``)."""
    _, t, o, u = _geometry(design, pose, base)
    e = (o - u) / np.linalg.norm(o - u, axis=-1, keepdims=True)
    return np.concatenate([e, np.cross(o - t[:, None, :], e)], axis=-1)


def _scaled(design: hp.HexapodDesign, J: np.ndarray) -> np.ndarray:
    """``J diag(1, 1, 1, 1/L, 1/L, 1/L)`` with ``L`` the mean anchor distance from the TCP (the documented scaling)."""
    L = np.mean(np.linalg.norm(design.platform_anchors, axis=1))
    return J * np.array([1.0, 1.0, 1.0, 1 / L, 1 / L, 1 / L])


def _close(name: str, got: np.ndarray, want: np.ndarray, tol: float = EXACT) -> None:
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, f"{name}: shape {got.shape}, expected {want.shape}"
    err = float(np.max(np.abs(got - want), initial=0.0))
    assert err <= tol * max(1.0, float(np.max(np.abs(want), initial=0.0))), f"{name}: off by {err:.3e}"


# ------------------------------------------------------------------------------------------------ LegKinematics
@covers("LegKinematics")
@PROPS
@given(poses=pose_batches(), twist=_unit(6))
def test_leg_kinematics_fields(poses, twist: np.ndarray) -> None:
    """Each field of ``inverse_kinematics``' result has its documented shape and meaning (from the anchors and
    scipy's rotations); ``J_p`` is the derivative of the leg lengths along a twist (central differences), and the
    compiled lean path (``leg_lengths_and_jacobian``) agrees."""
    pose, base = poses
    n = len(pose)
    lk = check_outcome(hp.inverse_kinematics, DESIGN, pose, base)
    assert isinstance(lk, hp.LegKinematics)
    R, t, o, u = _geometry(DESIGN, pose, base)
    R_B = np.broadcast_to(np.eye(3), (n, 3, 3)) if base is None else _rot(base[:, 3:])
    _close("R_IM", lk.R_IM, R)
    _close("R_IB", lk.R_IB, R_B)
    _close("platform_points", lk.platform_points, o)
    _close("base_points", lk.base_points, u)
    _close("platform_arms", lk.platform_arms, o - t[:, None, :])
    _close("base_arms", lk.base_arms, u - (0.0 if base is None else base[:, None, :3]))
    _close("leg_vectors", lk.leg_vectors, o - u)
    _close("b", lk.b, np.linalg.norm(o - u, axis=-1))
    _close("|unit_vectors|", np.linalg.norm(lk.unit_vectors, axis=-1), np.ones((n, 6)))
    _close("b e_b", lk.b[..., None] * lk.unit_vectors, o - u)
    _close("spindle_angles", lk.spindle_angles, (lk.b - DESIGN.leg_length_min) / (DESIGN.screw_lead / (2 * math.pi)))
    # U-joint: the leg direction in {U_i} = R_BU,i^T R_IB^T e_I is Rx(theta1) Ry(theta2) e_z.
    assert lk.u_joint_angles.shape == (n, 6, 2)
    e_U = np.einsum("ikj,nlk,nil->nij", DESIGN.u_joint_rotations, R_B, lk.unit_vectors)
    th = lk.u_joint_angles.reshape(-1, 2)
    _close("u_joint_angles", Rotation.from_euler("XY", th).as_matrix()[:, :, 2].reshape(n, 6, 3), e_U)
    # Spherical joint: the cone angle between the leg direction in {M} and the joint's axis.
    e_M = np.einsum("nkj,nik->nij", R, lk.unit_vectors)
    axis = DESIGN.spherical_joint_axes
    cone = lk.spherical_joint_angles
    assert cone.shape == (n, 6) and np.all((cone >= 0.0) & (cone <= math.pi))
    _close("cos(cone)", np.cos(cone), np.einsum("nij,ij->ni", e_M, axis) / np.linalg.norm(axis, axis=-1))
    # J_p: b_dot = J_p V, against central differences of |o_i(h) - u_i| (the platform moved by the twist V).
    _close("J_p", lk.J_p, _jacobian(DESIGN, pose, base))
    _close("platform_jacobian", hp.platform_jacobian(DESIGN, pose, base), lk.J_p)

    def lengths(h: float) -> np.ndarray:
        dR = Rotation.from_rotvec(h * twist[3:]).as_matrix()
        oh = (t + h * twist[:3])[:, None, :] + np.einsum("jk,nik->nij", dR, o - t[:, None, :])
        return np.linalg.norm(oh - u, axis=-1)

    fd = (lengths(FD_STEP) - lengths(-FD_STEP)) / (2 * FD_STEP)
    _close("J_p V", lk.J_p @ twist, fd, FD_TOL)
    b_lean, J_lean = hp.leg_lengths_and_jacobian(DESIGN, pose, base)
    _close("leg_lengths_and_jacobian b", b_lean, lk.b)
    _close("leg_lengths_and_jacobian J_p", J_lean, lk.J_p)


@covers("LegKinematics")
@FEW
@given(poses=pose_batches(), nudge=_unit(6))
def test_leg_kinematics_round_trip(poses, nudge: np.ndarray) -> None:
    """Poses well inside the workspace come back from their leg lengths (forward kinematics from a guess 1 mm
    and 1 mrad away)."""
    pose, base = poses
    inside = hp.workspace_margins(DESIGN, pose, base).margin > 0.05
    if not np.any(inside):
        return
    pose = pose[inside]
    base = None if base is None else base[inside]
    b = hp.inverse_kinematics(DESIGN, pose, base).b
    fk = hp.forward_kinematics(DESIGN, b, pose + 1e-3 * nudge, base)
    _close("forward_kinematics(inverse_kinematics(pose))", fk.pose, pose, FK_TOL)
    assert np.all(fk.residual <= 1e-12)


# ------------------------------------------------------------------------------------------------ workspace
@covers("WorkspaceReport", "LegInterferenceError")
@FEW
@given(which=st.sampled_from(["reference", "30 mm clearance"]), poses=pose_batches(WIDE))
def test_workspace_report(which: str, poses) -> None:
    """The margins of ``workspace_margins`` from their definitions (leg lengths, joint angles, scaled ``cond(J_p)``
    by numpy's SVD, each leg's clearance no smaller than that of the leg it names); the limiting constraint is the
    smallest normalised margin; ``check_pose`` returns the report when every pose is inside, else raises the error
    of the first pose outside, a ``LegInterferenceError`` (naming the partner, picklable) for the clearance."""
    d = DESIGN if which == "reference" else CLEARANCE_DESIGN
    pose, base = poses
    n = len(pose)
    rep = check_outcome(hp.workspace_margins, d, pose, base)
    assert isinstance(rep, hp.WorkspaceReport)
    lk = hp.inverse_kinematics(d, pose, base)
    b = np.linalg.norm(np.subtract(*_geometry(d, pose, base)[2:]), axis=-1)
    _close("b", rep.b, b)
    stroke = np.minimum(b - d.leg_length_min, d.leg_length_max - b)
    _close("stroke_margin", rep.stroke_margin, stroke)
    u_margin = d.u_joint_limit - np.max(np.abs(lk.u_joint_angles), axis=-1)
    _close("u_joint_margin", rep.u_joint_margin, u_margin)
    _close("spherical_joint_margin", rep.spherical_joint_margin, d.spherical_joint_limit - lk.spherical_joint_angles)
    cond = np.linalg.cond(_scaled(d, _jacobian(d, pose, base)))
    _close("condition_number", rep.condition_number, cond, 1e-9)
    assert rep.leg_clearance.shape == rep.clearance_partner.shape == (n, 6)
    partner = rep.clearance_partner
    assert np.all((partner >= 0) & (partner <= 7) & (partner != np.arange(6)))
    for k, i in zip(*np.nonzero(partner < 6), strict=True):  # leg i's nearest is leg j: j is at least as near to i
        assert rep.leg_clearance[k, partner[k, i]] <= rep.leg_clearance[k, i] + 1e-12
    half = 0.5 * (d.leg_length_max - d.leg_length_min)
    cmax = d.max_condition_number
    rows = [
        stroke / half,
        u_margin / d.u_joint_limit,
        rep.spherical_joint_margin / d.spherical_joint_limit,
        np.repeat(((cmax - cond) / (cmax - 1.0))[:, None], 6, axis=1),
        (rep.leg_clearance - d.min_leg_clearance) / (0.5 * d.leg_diameter),
    ]
    _close("normalized", rep.normalized, np.stack(rows, axis=1), 1e-9)
    _close("margin", rep.margin, rep.normalized.min(axis=(-2, -1)))
    k = np.arange(n)
    assert np.all(rep.normalized[k, rep.limiting, np.maximum(rep.limiting_leg, 0)] == rep.margin)
    assert np.all((rep.limiting_leg == -1) == (rep.limiting == LIMITS.index("condition")))
    assert np.array_equal(rep.inside, rep.margin >= -1e-9)
    assert list(rep.limiting_names()) == [LIMITS[i] for i in rep.limiting]
    try:
        checked = hp.check_pose(d, pose, base)
    except hp.WorkspaceError as err:
        assert not np.all(rep.inside)
        first = int(np.argmax(~rep.inside))
        lim, leg = LIMITS[rep.limiting[first]], int(rep.limiting_leg[first])
        assert (err.limit, err.leg, err.index) == (lim, None if leg < 0 else leg, (first,)), str(err)
        assert isinstance(err, hp.LegInterferenceError) == (lim == "leg_clearance")
        if lim == "leg_clearance":
            assert err.partner == rep.clearance_partner[first, leg] and err.value == rep.leg_clearance[first, leg]
            assert err.lower == d.min_leg_clearance and err.upper == math.inf and "against the" in str(err)
            back = pickle.loads(pickle.dumps(err))
            assert type(back) is hp.LegInterferenceError and str(back) == str(err)
            assert (back.leg, back.partner, back.value, back.index) == (err.leg, err.partner, err.value, err.index)
        elif lim == "stroke":
            assert err.value == rep.b[first, leg]
    else:
        assert np.all(rep.inside)
        assert isinstance(checked, hp.WorkspaceReport)
        _close("check_pose margin", checked.margin, rep.margin, 0.0)


@covers("LegInterferenceError")
@PROPS
@given(
    leg=st.integers(0, 5),
    partner=st.integers(0, 7),
    value=st.one_of(floats(-0.1, 0.005), st.sampled_from([math.nan, -math.inf, 1e300])),
    index=st.one_of(st.none(), st.lists(st.integers(0, 10**6), min_size=1, max_size=3).map(tuple)),
)
def test_leg_interference_error(leg: int, partner: int, value: float, index) -> None:
    """A ``WorkspaceError`` of the limit ``leg_clearance`` (interval ``[lower, inf)``, unit m) whose message names
    the leg, the batch index and the partner by ``PARTNERS``' name, and that survives pickling (a Dask worker sends
    it back) with every field."""
    from hexapod_pin.kinematics.interference import PARTNERS

    err = hp.LegInterferenceError(leg, partner, value, 0.005, index)
    assert isinstance(err, hp.WorkspaceError) and isinstance(err, ValueError)
    assert (err.leg, err.partner, err.limit, err.lower, err.upper, err.index) == (
        leg, partner, "leg_clearance", 0.005, math.inf, index)  # fmt: skip
    msg = str(err)
    assert f"leg {leg}:" in msg and msg.endswith(f"(against the {PARTNERS[partner]})")
    assert (f"at batch index {index}" in msg) == (index is not None)
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is hp.LegInterferenceError and str(back) == msg
    same = (back.leg, back.partner, back.lower, back.upper, back.index) == (leg, partner, 0.005, math.inf, index)
    assert same and (back.value == value or (math.isnan(value) and math.isnan(back.value)))


# ------------------------------------------------------------------------------------------------ singularity
@st.composite
def _singularity_poses(draw):
    pose, base = draw(pose_batches(WIDE))
    if draw(st.integers(0, 3)) == 0:  # one pose on the Cardan singularity (beta = +-90 deg, or within 1e-9)
        pose[0, 4] = draw(st.sampled_from([1.0, -1.0])) * math.pi / 2 + draw(st.sampled_from([0.0, 1e-9, 1e-3]))
    return pose, base


@covers("SingularityReport")
@FEW
@given(poses=_singularity_poses())
def test_singularity_report(poses) -> None:
    """``singularity_measures``: det and condition number of the scaled ``J_p`` (built here, numpy's SVD), the
    Cardan cosine, the distance to a stroke end; the flags follow the documented thresholds; the condition number
    is the one of ``workspace_margins``."""
    pose, base = poses
    rep = check_outcome(hp.singularity_measures, DESIGN, pose, base, _inf_ok=("condition_number",))
    assert isinstance(rep, hp.SingularityReport)
    Js = _scaled(DESIGN, _jacobian(DESIGN, pose, base))
    sv = np.linalg.svd(Js, compute_uv=False)
    _close("condition_number", rep.condition_number, sv[:, 0] / sv[:, -1], 1e-9)
    _close("|det_J|", np.abs(rep.det_J), np.prod(sv, axis=-1), 1e-9)
    assert np.array_equal(np.sign(rep.det_J), np.sign(np.linalg.det(Js)))
    assert np.all(rep.condition_number >= 1.0 - 1e-12)
    _close("cos_beta", rep.cos_beta, np.cos(pose[:, 4]), 0.0)
    b = np.linalg.norm(np.subtract(*_geometry(DESIGN, pose, base)[2:]), axis=-1)
    dist = np.min(np.minimum(np.minimum(b - DESIGN.leg_length_min, DESIGN.leg_length_max - b), b), axis=-1)
    _close("stroke_distance", rep.stroke_distance, dist)
    assert np.array_equal(rep.cardan, np.abs(np.cos(pose[:, 4])) < 1e-6)
    assert np.array_equal(rep.parallel, rep.condition_number > 1e8)
    assert np.array_equal(rep.serial, dist < 1e-9)
    assert np.array_equal(rep.singular, rep.cardan | rep.parallel | rep.serial)
    _close("workspace condition_number", hp.workspace_margins(DESIGN, pose, base).condition_number,
           rep.condition_number, 1e-12)  # fmt: skip


# ------------------------------------------------------------------------------------------------ PDGains
def _check_poles(g: hp.PDGains, tol: float) -> None:
    """The poles are the roots of ``s^2 + K_D s + K_P`` per DOF: Vieta's sum and product, and ``numpy.roots``."""
    p = g.poles
    assert p.shape == (6, 2) and np.iscomplexobj(p)
    _close("p1 + p2", (p[:, 0] + p[:, 1]).real, -g.K_D, tol)
    _close("Im(p1 + p2)", (p[:, 0] + p[:, 1]).imag / np.maximum(g.K_D, 1.0), np.zeros(6), tol)
    _close("p1 p2 / K_P", (p[:, 0] * p[:, 1]) / np.maximum(g.K_P, 1e-300), np.ones(6), tol)
    for j in range(6):
        ref = np.sort_complex(np.roots([1.0, g.K_D[j], g.K_P[j]]))
        got = np.sort_complex(p[j])
        scale = math.sqrt(g.K_P[j]) + g.K_D[j]
        assert np.max(np.abs(got - ref)) <= 1e-6 * scale, (j, got, ref)
    assert np.all(p.real <= 0.0)  # gains >= 0: no unstable pole


@covers("PDGains", "pd_gains")
@PROPS
@given(
    f=st.one_of(floats(0.1, 500.0), st.lists(floats(0.1, 500.0), min_size=6, max_size=6).map(np.array)),
)
def test_pd_gains_place_a_double_pole(f) -> None:
    """``pd_gains(f)``: a double real pole at ``-2 pi f`` per DOF (``K_P = w^2``, ``K_D = 2 w``)."""
    g = check_outcome(hp.pd_gains, f)
    w = 2 * math.pi * np.broadcast_to(f, (6,))
    assert isinstance(g, hp.PDGains) and g.K_P.shape == g.K_D.shape == (6,)
    _close("K_P / w^2", g.K_P / w**2, np.ones(6))
    _close("K_D / 2w", g.K_D / (2 * w), np.ones(6))
    # A double root is sensitive: the discriminant's round-off eps K_D^2 moves the poles by sqrt(eps) w.
    _close("poles / -w", g.poles / -w[:, None], np.ones((6, 2)), 1e-7)
    _check_poles(g, 1e-12)


@covers("PDGains")
@PROPS
@given(
    K_P=st.one_of(floats(1e-2, 1e7), st.lists(floats(1e-2, 1e7), min_size=6, max_size=6).map(np.array)),
    zeta=st.one_of(floats(0.0, 20.0), st.lists(floats(0.0, 20.0), min_size=6, max_size=6).map(np.array)),
)
def test_pd_gains_poles_any_damping(K_P, zeta) -> None:
    """Any valid gains (under-, critically and over-damped, damping ratio 0..20): the poles are the roots of
    ``s^2 + K_D s + K_P``, a conjugate pair of modulus ``sqrt(K_P)`` when under-damped."""
    K_D = 2.0 * np.asarray(zeta) * np.sqrt(K_P)
    g = check_outcome(hp.PDGains, K_P, K_D)
    _close("K_P", g.K_P, np.broadcast_to(K_P, (6,)), 0.0)
    _check_poles(g, 1e-9)
    under = np.broadcast_to(zeta, (6,)) < 0.99
    _close("|p| under-damped", np.abs(g.poles[under]), np.sqrt(g.K_P[under])[:, None] * np.ones(2), 1e-9)


@covers("PDGains")
@PROPS
@given(K_P=scalars(floats(0.0, 1e6)), K_D=scalars(floats(0.0, 1e4)))
def test_pd_gains_constructor(K_P, K_D) -> None:
    """Hostile gains are refused naming the gain (negative, NaN, text, wrong shapes); accepted ones give finite
    gains of shape ``(6,)``."""
    g = check_outcome(hp.PDGains, K_P=K_P, K_D=K_D)
    if g is not None:
        assert g.K_P.shape == g.K_D.shape == (6,) and np.all(g.K_P >= 0) and np.all(g.K_D >= 0)


@covers("PDGains")
@PROPS
@given(
    K_P=st.one_of(st.sampled_from(EXTREME_SCALARS).map(extreme), floats(0.0, 1e6).map(ok)),
    K_D=st.one_of(st.sampled_from(EXTREME_SCALARS).map(extreme), floats(0.0, 1e4).map(ok)),
)
def test_pd_gains_extreme_poles(K_P, K_D) -> None:
    """Extreme finite gains: refused, or their poles are finite (the roots of a finite quadratic are)."""
    check_outcome(lambda K_P, K_D: hp.PDGains(K_P, K_D).poles, K_P=K_P, K_D=K_D)
