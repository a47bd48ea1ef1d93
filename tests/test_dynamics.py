"""Platform dynamics: Pinocchio (mimic, helical, armature) against the hand Newton-Euler model, RNEA, forward
dynamics, statics, the power balance, bad input and batches.

Relative error of a quantity: ``max|a - b| / max|b|`` over all samples and components (``_rel``). Where the
reference vanishes (gravity terms with gravity off, velocity terms at rest) the error is taken against the
scale the quantity would have (stated at each use).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from conftest import sample_workspace_poses

from hexapod_pin import (
    HexapodDesign,
    HexapodModel,
    InputError,
    RigidBody,
    SingularityError,
    WorkspaceError,
    cardan_angles,
    forward_dynamics,
    inverse_dynamics,
    inverse_kinematics,
    leg_velocities,
    mass_matrix,
    platform_dynamics,
    rotation_matrix,
)
from hexapod_pin.constants import STANDARD_GRAVITY
from hexapod_pin.dynamics.newton_euler import NewtonEulerModel
from hexapod_pin.dynamics.newton_euler import inverse_dynamics as ne_inverse_dynamics
from hexapod_pin.kinematics.inverse import platform_jacobian, twist_from_pose_rate
from hexapod_pin.kinematics.workspace import workspace_margins
from hexapod_pin.rotations import angular_velocity_matrix, angular_velocity_matrix_dot

# ---------------------------------------------------------------------------------------------- tolerances
#: Two exact models of the same mechanics (Pinocchio vs hand Newton-Euler, mimic vs helical): the issue's bound;
#: round-off alone is ~1e-14 on O(100) numbers.
EXACT_RTOL = 1e-9
#: Symmetry of M = S_P^T M_t S_P: only the round-off of two 24 x 24 products, a few ulp.
SYMMETRY_RTOL = 1e-12
#: Two code paths doing the same arithmetic (mass_matrix vs platform_dynamics, batch vs single calls).
SAME_PATH_RTOL = 1e-12
#: The velocity terms at rest and J_p^T F = g: round-off of a 6 x 6 solve with cond(J_p) < 10 (scaled).
STATICS_RTOL = 1e-11
#: The armature variant drops the spindle's cross term: its error must be far above round-off ...
ARMATURE_MIN_RERR = 1e-6
#: ... and small at a realistic state (the 5 Hz / 4 deg base tilt of the studies): below 1 %.
ARMATURE_MAX_RERR = 1e-2
#: Central differences of U on SE(3) with h = 1e-5: truncation h^2 |U'''| / 6 ~ 1e-10 * 1e3 / 6 ~ 2e-8 N against
#: |g| ~ 1e3 N, round-off eps |U| / h ~ 1e-8 N: both ~1e-11 relative; 1e-7 leaves a wide margin.
FD_POSE_STEP = 1e-5
FD_GRADIENT_RTOL = 1e-7
N_FD_POSES = 30
#: Leg masses of 1e-9 kg against 45 kg on the platform: the leg share of the weight is ~2e-9 relative.
MASSLESS_LEG_MASS = 1e-9
MASSLESS_RTOL = 1e-6
#: dE/dt by central differences with h = 1e-5 s: truncation h^2 |E'''| / 6 ~ 1e-10 * 1e4 / 6 ~ 2e-7 W and
#: round-off eps |E| / h ~ 2e-16 * 600 / 1e-5 ~ 1e-8 W, against a servo power of ~100 W: ~1e-9 relative.
FD_TIME_STEP = 1e-5
POWER_RTOL = 1e-7

# ---------------------------------------------------------------------------------------------- sampling
#: Platform poses: home +- [m, m, m, rad, rad, rad].
STATE_BOX = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1])
#: Base poses: +- [m, m, m, rad, rad, rad] (the studies' base noise is of this order).
BASE_BOX = np.array([0.02, 0.02, 0.02, 0.04, 0.04, 0.04])
#: Standard deviations of random twists [m/s, rad/s] and accelerations [m/s^2, rad/s^2]: O(1) "fast" states.
TWIST_SCALE = np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0])
ACCELERATION_SCALE = np.array([5.0, 5.0, 5.0, 10.0, 10.0, 10.0])
#: States per case for the model comparisons (the issue asks for >= 100).
N_STATES = 100
GRAVITIES = (0.0, STANDARD_GRAVITY)


@dataclass(frozen=True)
class States:
    """A batch of platform (and base) states; base fields ``None`` for a fixed base."""

    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray
    base_pose: np.ndarray | None = None
    base_twist: np.ndarray | None = None
    base_acceleration: np.ndarray | None = None

    @property
    def moving(self) -> bool:
        return self.base_pose is not None

    @property
    def base(self) -> tuple:
        """Base arguments to append to ``(pose, twist, acceleration)``."""
        return (self.base_pose, self.base_twist, self.base_acceleration) if self.moving else ()

    def __len__(self) -> int:
        return len(self.pose)


def _states(design: HexapodDesign, n: int, seed: int, moving: bool) -> States:
    """``n`` random states inside the workspace (also relative to the moved base)."""
    rng = np.random.default_rng(seed)
    pose = sample_workspace_poses(design, n, seed, STATE_BOX)
    twist = rng.normal(size=(n, 6)) * TWIST_SCALE
    acc = rng.normal(size=(n, 6)) * ACCELERATION_SCALE
    if not moving:
        return States(pose, twist, acc)
    base = rng.uniform(-1.0, 1.0, (n, 6)) * BASE_BOX
    for _ in range(100):
        bad = ~workspace_margins(design, pose, base).inside
        if not np.any(bad):
            break
        base[bad] = rng.uniform(-1.0, 1.0, (int(bad.sum()), 6)) * BASE_BOX
    assert np.all(workspace_margins(design, pose, base).inside)
    return States(
        pose, twist, acc, base, rng.normal(size=(n, 6)) * TWIST_SCALE, rng.normal(size=(n, 6)) * ACCELERATION_SCALE
    )


def _rel(a: np.ndarray, b: np.ndarray, scale: float | None = None) -> float:
    """``max|a - b| / max|b|`` (or ``/ scale``)."""
    s = float(np.max(np.abs(b))) if scale is None else scale
    assert s > 0.0
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / s


def _base_name(moving: bool) -> str:
    return "moving" if moving else "fixed"


def _mv(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.einsum("nij,nj->ni", M, x)


_MODEL_CACHE: dict[tuple, tuple[HexapodDesign, HexapodModel]] = {}


def _model(design: HexapodDesign, spindle: str, moving: bool, gravity: float = STANDARD_GRAVITY) -> HexapodModel:
    """Cached HexapodModel (designs are unhashable: keyed by id, the design kept alive next to its model)."""
    key = (id(design), spindle, moving, gravity)
    if key not in _MODEL_CACHE or _MODEL_CACHE[key][0] is not design:
        _MODEL_CACHE[key] = (design, HexapodModel(design, spindle=spindle, moving_base=moving, gravity=gravity))
    return _MODEL_CACHE[key][1]


@pytest.fixture(scope="module")
def designs(design) -> dict[bool, HexapodDesign]:
    """The reference design with (True) and without (False) its payload."""
    return {True: design, False: design.replace(payload=None)}


def _realistic_states(design: HexapodDesign, n: int = 16) -> States:
    """The studies' case: the base tilts about x at 5 Hz by 4 deg, the platform holds the home pose."""
    amp, w = np.radians(4.0), 2.0 * np.pi * 5.0
    t = np.linspace(0.0, 0.2, n, endpoint=False)
    z = np.zeros((n, 6))
    vz = np.zeros((n, 6))
    az = np.zeros((n, 6))
    # alpha only: E(phi) e_x = e_x, so omega_B = alpha_dot e_x and omega_B_dot = alpha_ddot e_x exactly.
    z[:, 3], vz[:, 3], az[:, 3] = amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)
    pose = np.repeat(design.home_pose[None], n, axis=0)
    return States(pose, np.zeros((n, 6)), np.zeros((n, 6)), z, vz, az)


# ---------------------------------------------------------------------------------------------- 1. Pinocchio vs NE
@pytest.mark.parametrize("payload", [True, False], ids=["payload", "empty"])
@pytest.mark.parametrize("gravity", GRAVITIES, ids=["g0", "g"])
@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_pinocchio_matches_newton_euler(designs, moving, gravity, payload):
    d = designs[payload]
    s = _states(d, N_STATES, seed=100 + 10 * moving + 2 * payload + (gravity > 0), moving=moving)
    ne = ne_inverse_dynamics(NewtonEulerModel(d, gravity), s.pose, s.twist, s.acceleration, *s.base)
    worst: dict[str, float] = {}
    for spindle in ("mimic", "helical"):
        res = inverse_dynamics(_model(d, spindle, moving, gravity), s.pose, s.twist, s.acceleration, *s.base)
        err = {
            "M": _rel(res.M, ne.M),
            "G": _rel(res.G, ne.G),
            "F": _rel(res.F, ne.F),
            "servo_moments": _rel(res.servo_moments, ne.servo_moments),
            "J_p": _rel(res.J_p, ne.J_p),
        }
        if moving:
            err["M_B"] = _rel(res.M_B, ne.M_B)
        else:  # the fixed-base model has no base coordinates: its M_B is zero by construction
            assert np.all(res.M_B == 0.0)
        if gravity > 0:
            err["g"] = _rel(res.g, ne.g)
        else:  # g vanishes: compare against the size it would have, |M| * standard gravity
            scale = float(np.max(np.abs(ne.M))) * STANDARD_GRAVITY
            err["g"] = _rel(res.g, ne.g, scale)
            assert np.max(np.abs(ne.g)) == 0.0
            assert np.max(np.abs(res.g)) <= EXACT_RTOL * scale
        for k, e in err.items():
            worst[k] = max(worst.get(k, 0.0), e)
            assert e <= EXACT_RTOL, f"{spindle}: {k} relative error {e:.2e}"
    summary = ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
    base = "moving" if moving else "fixed"
    print(f"Pinocchio (mimic, helical) vs NE, {base} base, g={gravity}, payload={payload}, {len(s)} states: {summary}")


# ---------------------------------------------------------------------------------------------- 2. variants
@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_exact_variants_agree(design, moving):
    s = _states(design, N_STATES, seed=200 + moving, moving=moving)
    a = inverse_dynamics(_model(design, "mimic", moving), s.pose, s.twist, s.acceleration, *s.base)
    b = inverse_dynamics(_model(design, "helical", moving), s.pose, s.twist, s.acceleration, *s.base)
    err = {k: _rel(getattr(b, k), getattr(a, k)) for k in ("M", "M_B", "G", "g", "F") if moving or k != "M_B"}
    print(f"mimic vs helical, {_base_name(moving)} base: " + ", ".join(f"{k} {v:.1e}" for k, v in err.items()))
    assert max(err.values()) <= EXACT_RTOL


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
def test_moving_base_at_rest_equals_fixed_base(design, spindle):
    """The free-flyer base at {I} with no motion gives the fixed-base model's dynamics."""
    s = _states(design, N_STATES, seed=220, moving=False)
    fixed = inverse_dynamics(_model(design, spindle, False), s.pose, s.twist, s.acceleration)
    z = np.zeros(6)
    for base in ((), (z, z, z)):  # base arguments omitted, and given as zeros
        moving = inverse_dynamics(_model(design, spindle, True), s.pose, s.twist, s.acceleration, *base)
        for f in ("M", "G", "g", "F"):
            assert _rel(getattr(moving, f), getattr(fixed, f)) <= EXACT_RTOL, f


def test_armature_variant_is_a_small_approximation(design):
    real = _realistic_states(design)
    fast = _states(design, N_STATES, seed=210, moving=True)
    out = {}
    for name, s in (("realistic", real), ("fast", fast)):
        ex = inverse_dynamics(_model(design, "mimic", True), s.pose, s.twist, s.acceleration, *s.base)
        ar = inverse_dynamics(_model(design, "armature", True), s.pose, s.twist, s.acceleration, *s.base)
        out[name] = (_rel(ar.F, ex.F), _rel(ar.G, ex.G), _rel(ar.M, ex.M))
        # The spindle's inertia does not change the weight: gravity terms are exact in the armature variant too.
        assert _rel(ar.g, ex.g) <= EXACT_RTOL
    print(
        "armature vs exact, relative error F / G / M: realistic (5 Hz, 4 deg base tilt) "
        + " / ".join(f"{e:.2e}" for e in out["realistic"])
        + "; fast random states "
        + " / ".join(f"{e:.2e}" for e in out["fast"])
    )
    eF, eG, _ = out["realistic"]
    assert ARMATURE_MIN_RERR < eF < ARMATURE_MAX_RERR
    assert ARMATURE_MIN_RERR < eG < ARMATURE_MAX_RERR
    assert out["fast"][0] > ARMATURE_MIN_RERR and out["fast"][1] > ARMATURE_MIN_RERR


# ---------------------------------------------------------------------------------------------- 3. mass matrix
@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_mass_matrix_symmetric_positive_definite(design, spindle, moving):
    s = _states(design, N_STATES, seed=300 + moving, moving=moving)
    model = _model(design, spindle, moving)
    res = platform_dynamics(model, s.pose, s.twist, s.base_pose, s.base_twist)
    M = res.M
    asym = _rel(M, np.swapaxes(M, -1, -2), float(np.max(np.abs(M))))
    eig = np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, -1, -2)))
    print(
        f"M ({spindle}, {_base_name(moving)}): asymmetry {asym:.1e}, eigenvalues in [{eig.min():.3g}, {eig.max():.3g}]"
    )
    assert asym <= SYMMETRY_RTOL
    assert np.all(eig > 0.0)
    M2 = mass_matrix(model, s.pose, s.base_pose)
    assert _rel(M2, M) <= SAME_PATH_RTOL


# ---------------------------------------------------------------------------------------------- 4. RNEA projection
@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_inverse_dynamics_equals_rnea_projection(design, spindle, moving):
    s = _states(design, 40, seed=400 + moving, moving=moving)
    model = _model(design, spindle, moving)
    res = inverse_dynamics(model, s.pose, s.twist, s.acceleration, *s.base)
    st = model.tree_state(s.pose, s.twist, s.acceleration, *s.base)
    proj = np.stack([st.S_P[k].T @ pin.rnea(model.model, model.data, st.q[k], st.v[k], st.a[k]) for k in range(len(s))])
    rhs = _mv(res.M, s.acceleration) + res.G + res.g
    if moving:
        rhs = rhs + _mv(res.M_B, s.base_acceleration)
    lhs = _mv(np.swapaxes(res.J_p, -1, -2), res.F)
    e1, e2 = _rel(rhs, proj), _rel(lhs, proj)
    print(f"S_P^T rnea vs M A + M_B A_B + G + g ({spindle}, {_base_name(moving)}): {e1:.1e}; J_p^T F: {e2:.1e}")
    assert e1 <= EXACT_RTOL and e2 <= EXACT_RTOL


# ---------------------------------------------------------------------------------------------- 5. forward dynamics
def test_constraint_dynamics_returns_the_commanded_acceleration_fixed_base(design):
    """Pinocchio's own constraintDynamics on the helical model, driven by the inverse-dynamics servo moments."""
    s = _states(design, 40, seed=500, moving=False)
    model = _model(design, "helical", False)
    m, d = model.model, model.data
    res = inverse_dynamics(model, s.pose, s.twist, s.acceleration)
    ref = inverse_dynamics(_model(design, "mimic", False), s.pose, s.twist, s.acceleration)
    st = model.tree_state(s.pose, s.twist, np.zeros(6))
    pin.initConstraintDynamics(m, d, model.constraint_models, model.constraint_datas)
    e_acc = e_ref = e_kkt = e_lam = 0.0
    for k in range(len(s)):
        A = s.acceleration[k]
        # The mimic model's moments drive the helical model too: the two are the same mechanics.
        tau_ref = model.servo_torque(ref.servo_moments[k])[0]
        a_ref = pin.constraintDynamics(m, d, st.q[k], st.v[k], tau_ref, model.constraint_models, model.constraint_datas)
        e_ref = max(e_ref, _rel(model.platform_acceleration(st.q[k], st.v[k], a_ref)[0], A))
        tau = model.servo_torque(res.servo_moments[k])[0]
        a = pin.constraintDynamics(m, d, st.q[k], st.v[k], tau, model.constraint_models, model.constraint_datas)
        lam_c = d.lambda_c.copy()
        e_acc = max(e_acc, _rel(model.platform_acceleration(st.q[k], st.v[k], a)[0], A))
        # The package's dense KKT solve gives the same tree acceleration and the same closure forces.
        a2, lam, _ = model.constrained_dynamics(st.q[k], st.v[k], tau)
        e_kkt = max(e_kkt, _rel(a2, a))
        # lambda_c is LOCAL in the tip frame; lambda is in {I}; the same sign (force on the cylinder tip).
        pin.framesForwardKinematics(m, d, st.q[k])
        lam_local = np.concatenate(
            [d.oMf[int(f)].rotation.T @ lam[3 * i : 3 * i + 3] for i, f in enumerate(model.tip_frames)]
        )
        e_lam = max(e_lam, _rel(lam_local, lam_c))
    print(
        f"constraintDynamics (helical, fixed base, {len(s)} states): A back {e_acc:.1e} (mimic moments {e_ref:.1e}); "
        f"constrained_dynamics vs constraintDynamics: a {e_kkt:.1e}, lambda (tip frame) {e_lam:.1e}"
    )
    assert max(e_acc, e_ref, e_kkt, e_lam) <= EXACT_RTOL


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
def test_constrained_dynamics_with_a_prescribed_moving_base(design, spindle):
    s = _states(design, 40, seed=510, moving=True)
    model = _model(design, spindle, True)
    res = inverse_dynamics(model, s.pose, s.twist, s.acceleration, *s.base)
    st = model.tree_state(s.pose, s.twist, s.acceleration, *s.base)
    tau = model.servo_torque(res.servo_moments)
    bv = slice(model.base_v, model.base_v + 6)
    e_acc = e_tree = 0.0
    for k in range(len(s)):
        a, lam, _ = model.constrained_dynamics(st.q[k], st.v[k], tau[k], base_acceleration=st.a[k, bv])
        assert lam.shape == (18,)
        e_acc = max(e_acc, _rel(model.platform_acceleration(st.q[k], st.v[k], a)[0], s.acceleration[k]))
        e_tree = max(e_tree, _rel(a, st.a[k]))
    # Platform-coordinate forward dynamics: A = M^-1 (J_p^T F - M_B A_B - G - g).
    A_fd = forward_dynamics(model, s.pose, s.twist, res.servo_moments, *s.base)
    e_fd = _rel(A_fd, s.acceleration)
    print(
        f"moving base, {spindle}: constrained_dynamics A back {e_acc:.1e}, tree a {e_tree:.1e}; "
        f"forward_dynamics A back {e_fd:.1e}"
    )
    assert max(e_acc, e_tree, e_fd) <= EXACT_RTOL


@pytest.mark.parametrize("spindle", ["mimic", "helical", "armature"])
def test_forward_dynamics_inverts_inverse_dynamics_fixed_base(design, spindle):
    s = _states(design, N_STATES, seed=520, moving=False)
    model = _model(design, spindle, False)
    res = inverse_dynamics(model, s.pose, s.twist, s.acceleration)
    assert _rel(forward_dynamics(model, s.pose, s.twist, res.servo_moments), s.acceleration) <= EXACT_RTOL


# ---------------------------------------------------------------------------------------------- 6. statics
@pytest.mark.parametrize("spindle", ["mimic", "helical"])
@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_at_rest_leg_forces_balance_gravity(design, spindle, moving):
    s = _states(design, N_STATES, seed=600 + moving, moving=moving)
    model = _model(design, spindle, moving)
    zero = np.zeros(6)
    base = (s.base_pose, zero, zero) if moving else ()
    res = inverse_dynamics(model, s.pose, zero, zero, *base)
    scale = float(np.max(np.abs(res.g)))
    eG = _rel(res.G, 0.0 * res.G, scale)
    eF = _rel(_mv(np.swapaxes(res.J_p, -1, -2), res.F), res.g)
    print(f"statics ({spindle}, {_base_name(moving)}): |G| / |g| {eG:.1e}, J_p^T F vs g {eF:.1e}")
    assert eG <= STATICS_RTOL and eF <= STATICS_RTOL


def _potential(model: HexapodModel, pose: np.ndarray, base_pose: np.ndarray | None) -> float:
    q = model.configuration(pose, base_pose)[0]
    return float(pin.computePotentialEnergy(model.model, model.data, q))


def _hand_potential(design: HexapodDesign, pose: np.ndarray, gravity: float) -> float:
    """U = g * sum m z_c with the centres of gravity on the leg axes (base at rest)."""
    for body in (design.support, design.spindle, design.cylinder):
        assert np.all(body.com[:2] == 0.0)  # the formula below needs the leg bodies' centres on the leg axis
    k = inverse_kinematics(design, pose)
    pp = design.platform_with_payload
    e, u, o = k.unit_vectors, k.base_points, k.platform_points
    z = pp.mass * (pose[2] + (k.R_IM @ pp.com)[2])
    z += np.sum(design.support.mass * (u + design.support.com[2] * e)[:, 2])
    z += np.sum(design.spindle.mass * (u + design.spindle.com[2] * e)[:, 2])
    z += np.sum(design.cylinder.mass * (o + design.cylinder.com[2] * e)[:, 2])
    return gravity * float(z)


@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_gravity_terms_are_the_gradient_of_the_potential_energy(design, moving):
    """g = dU/d(pose) on SE(3): t + h e_j and exp3(h e_j) R (left, {I}), i.e. the twist [t_dot; omega] in {I}.

    Pinocchio's computePotentialEnergy rejects mimic joints ("does not support Joint Mimic"), so U comes from the
    helical model, whose bodies weigh the same; its U is checked against a hand sum of m g z first.
    """
    model = _model(design, "helical", moving)
    s = _states(design, N_FD_POSES, seed=610 + moving, moving=moving)
    if not moving:
        hand = np.array([_hand_potential(design, p, STANDARD_GRAVITY) for p in s.pose])
        U = np.array([_potential(model, p, None) for p in s.pose])
        assert _rel(U, hand) <= SAME_PATH_RTOL
        mimic = _model(design, "mimic", False)
        try:
            U_mimic = np.array([_potential(mimic, p, None) for p in s.pose])
        except RuntimeError as err:  # Pinocchio 4.1: "This algorithm does not support Joint Mimic type"
            assert "imic" in str(err)
        else:
            assert _rel(U_mimic, hand) <= SAME_PATH_RTOL
    zero = np.zeros(6)
    base = (s.base_pose, zero, zero) if moving else ()
    g = inverse_dynamics(_model(design, "mimic", moving), s.pose, zero, zero, *base).g
    h = FD_POSE_STEP
    worst = 0.0
    for k, p in enumerate(s.pose):
        z = s.base_pose[k] if moving else None
        R = pin.exp3(np.array([p[3], 0, 0])) @ pin.exp3(np.array([0, p[4], 0])) @ pin.exp3(np.array([0, 0, p[5]]))
        grad = np.empty(6)
        for j in range(6):
            U = []
            for sign in (1.0, -1.0):
                dp = np.zeros(6)
                dp[j] = sign * h
                q = np.concatenate([p[:3] + dp[:3], cardan_angles(pin.exp3(dp[3:]) @ R)])
                U.append(_potential(model, q, z))
            grad[j] = (U[0] - U[1]) / (2.0 * h)
        worst = max(worst, _rel(grad, g[k]))
    print(f"g vs central differences of U on SE(3) ({_base_name(moving)} base, {len(s)} poses): {worst:.1e}")
    assert worst <= FD_GRADIENT_RTOL


def _massless_legs(design: HexapodDesign) -> HexapodDesign:
    def tiny(b: RigidBody) -> RigidBody:
        return RigidBody(MASSLESS_LEG_MASS, b.com, b.inertia * (MASSLESS_LEG_MASS / b.mass))

    return design.replace(support=tiny(design.support), spindle=tiny(design.spindle), cylinder=tiny(design.cylinder))


@pytest.mark.parametrize("payload", [True, False], ids=["payload", "empty"])
def test_massless_legs_carry_the_platform_weight(designs, payload):
    d = _massless_legs(designs[payload])
    pp = d.platform_with_payload
    W = pp.mass * STANDARD_GRAVITY
    s = _states(d, N_STATES, seed=620 + payload, moving=False)
    zero = np.zeros(6)
    res = inverse_dynamics(_model(d, "mimic", False), s.pose, zero, zero)
    k = res.J_p  # rows [e_i, r_i x e_i]
    force = np.einsum("ni,nij->nj", res.F, k[..., :3])
    moment = np.einsum("ni,nij->nj", res.F, k[..., 3:])
    weight = np.broadcast_to([0.0, 0.0, W], force.shape)
    c_I = np.einsum("nij,j->ni", rotation_matrix(s.pose[:, 3:]), pp.com)  # TCP to the centre of gravity, in {I}
    e_f = _rel(force, weight)
    e_m = _rel(moment, np.cross(c_I, weight), W * d.characteristic_length)  # against the weight's lever scale
    print(f"massless legs, payload={payload}: sum F_i e_i vs (0, 0, m g) {e_f:.1e}, moment about the TCP {e_m:.1e}")
    assert e_f <= MASSLESS_RTOL and e_m <= MASSLESS_RTOL


# ---------------------------------------------------------------------------------------------- 7. power balance
_AMP = np.array([0.03, 0.03, 0.03, 0.05, 0.05, 0.05])
_FREQ = np.array([0.7, 0.9, 1.1, 1.3, 0.8, 1.2])
_PHASE = np.array([0.0, 1.0, 2.0, 0.5, 1.5, 2.5])


def _trajectory(design: HexapodDesign, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, twist and acceleration in {I} of sinusoids around home, all analytic."""
    w = 2.0 * np.pi * _FREQ
    pose = design.home_pose + _AMP * np.sin(w * t + _PHASE)
    rate = _AMP * w * np.cos(w * t + _PHASE)
    rate2 = -_AMP * w**2 * np.sin(w * t + _PHASE)
    twist = twist_from_pose_rate(pose, rate)
    phi, phid = pose[3:], rate[3:]
    omega_dot = angular_velocity_matrix(phi) @ rate2[3:] + angular_velocity_matrix_dot(phi, phid) @ phid
    return pose, twist, np.concatenate([rate2[:3], omega_dot])


def _energy(model: HexapodModel, pose: np.ndarray, twist: np.ndarray) -> float:
    st = model.tree_state(pose, twist, np.zeros(6))
    q, v = st.q[0], st.v[0]
    kinetic = 0.5 * v @ pin.crba(model.model, model.data, q) @ v
    return float(kinetic + pin.computePotentialEnergy(model.model, model.data, q))


def test_servo_power_equals_rate_of_energy(design):
    helical = _model(design, "helical", False)
    mimic = _model(design, "mimic", False)
    times = np.linspace(0.0, 2.0, 25)
    h = FD_TIME_STEP
    power = {"mimic": [], "helical": []}
    dEdt = []
    for t in times:
        pose, twist, acc = _trajectory(design, t)
        b_dot = leg_velocities(design, pose, twist)
        for name, model in (("mimic", mimic), ("helical", helical)):
            moments = inverse_dynamics(model, pose, twist, acc).servo_moments[0]
            power[name].append(float(moments @ (b_dot / design.pitch)))  # sum_i M_i phi_dot_i
        E = [_energy(helical, *_trajectory(design, t + sign * h)[:2]) for sign in (1.0, -1.0)]
        dEdt.append((E[0] - E[1]) / (2.0 * h))
    dEdt = np.array(dEdt)
    # The trajectory's acceleration is exact: the numerical derivative of the analytic twist agrees.
    acc_fd = (_trajectory(design, 0.3 + h)[1] - _trajectory(design, 0.3 - h)[1]) / (2 * h)
    assert _rel(acc_fd, _trajectory(design, 0.3)[2]) <= POWER_RTOL
    peak = float(np.max(np.abs(power["mimic"])))
    err = {k: _rel(np.array(v), dEdt, peak) for k, v in power.items()}
    print(
        f"power balance over {len(times)} instants (peak servo power {peak:.1f} W): residual / peak "
        f"mimic {err['mimic']:.1e}, helical {err['helical']:.1e}"
    )
    assert max(err.values()) <= POWER_RTOL
    # Not vacuous: the kinetic part matters (a quasi-static power would miss it by far more than the tolerance).
    static = [
        float(
            inverse_dynamics(mimic, p, np.zeros(6), np.zeros(6)).servo_moments[0]
            @ (leg_velocities(design, p, V) / design.pitch)
        )
        for p, V, _ in (_trajectory(design, t) for t in times)
    ]
    assert _rel(np.array(static), dEdt, peak) > 1e3 * POWER_RTOL


# ---------------------------------------------------------------------------------------------- 8. bad input
_NAN6 = np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
_INF6 = np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("arg", ["pose", "twist", "acceleration", "base_pose", "base_twist", "base_acceleration"])
@pytest.mark.parametrize("bad", ["nan", "inf", "short", "wide", "string"])
def test_bad_arrays_raise_input_error(design, arg, bad):
    model = _model(design, "mimic", True)
    h, z = design.home_pose, np.zeros(6)
    args = {"pose": h, "twist": z, "acceleration": z, "base_pose": z, "base_twist": z, "base_acceleration": z}
    val = {"nan": _NAN6, "inf": _INF6, "short": np.zeros(5), "wide": np.zeros((2, 7)), "string": "home"}[bad]
    args[arg] = val
    with pytest.raises(InputError, match=arg):
        inverse_dynamics(model, **args)
    with pytest.raises(InputError, match=arg):
        ne_inverse_dynamics(NewtonEulerModel(design), **args)
    if arg != "acceleration":
        fd_args = {k: v for k, v in args.items() if k != "acceleration"}
        with pytest.raises(InputError, match=arg):
            forward_dynamics(model, servo_moments=z, **fd_args)


@pytest.mark.parametrize("bad", ["nan", "inf", "short", "wide"])
def test_bad_servo_moments_raise_input_error(design, bad):
    model = _model(design, "helical", False)
    val = {"nan": _NAN6, "inf": _INF6, "short": np.zeros(5), "wide": np.zeros((2, 7))}[bad]
    with pytest.raises(InputError, match="servo_moments"):
        forward_dynamics(model, design.home_pose, np.zeros(6), val)
    with pytest.raises(InputError, match="servo_moments"):
        model.servo_torque(val)


def test_pose_beyond_a_stroke_raises_workspace_error(design):
    p = design.home_pose + np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
    model, z = _model(design, "mimic", False), np.zeros(6)
    for call in (
        lambda: inverse_dynamics(model, p, z, z),
        lambda: forward_dynamics(model, p, z, z),
        lambda: platform_dynamics(model, p, z),
        lambda: mass_matrix(model, p),
    ):
        with pytest.raises(WorkspaceError) as info:
            call()
        assert info.value.limit == "stroke"
    # A batch names the first bad sample.
    with pytest.raises(WorkspaceError) as info:
        inverse_dynamics(model, np.stack([design.home_pose, p]), z, z)
    assert info.value.index == (1,)


@pytest.mark.parametrize("gamma", [np.pi / 2, -np.pi / 2], ids=["+90", "-90"])
def test_torsion_singularity_raises(design, gamma):
    p = design.home_pose.copy()
    p[5] = gamma
    z = np.zeros(6)
    model = _model(design, "mimic", False)
    with pytest.raises((SingularityError, WorkspaceError)):
        inverse_dynamics(model, p, z, z)
    with pytest.raises(SingularityError) as info:
        inverse_dynamics(model, p, z, z, check_workspace=False)
    assert info.value.kind == "parallel"
    with pytest.raises(SingularityError):
        forward_dynamics(model, p, z, z, check_workspace=False)
    with pytest.raises(SingularityError) as info:
        ne_inverse_dynamics(NewtonEulerModel(design), p, z, z)
    assert info.value.kind == "parallel"


def test_the_singularity_refusal_is_on_the_2_norm_condition_number(design):
    """Just inside the threshold in the 2-norm (the cheap 1-norm bound is above it) the forces are returned; at
    the torsion singularity the error carries the 2-norm condition number."""
    z = np.zeros(6)
    model = _model(design, "mimic", False)
    p = design.home_pose.copy()
    p[5] = np.pi / 2 - 1.5e-7
    J = platform_jacobian(design, p)
    assert np.linalg.cond(J) < 1e8 < np.linalg.cond(J.T, 1)
    assert np.all(np.isfinite(inverse_dynamics(model, p, z, z, check_workspace=False).F))
    p[5] = np.pi / 2
    with pytest.raises(SingularityError) as info:
        inverse_dynamics(model, np.stack([design.home_pose, p]), z, z, check_workspace=False)
    assert "sample 1" in str(info.value)
    assert info.value.condition_number == pytest.approx(np.linalg.cond(platform_jacobian(design, p)), rel=1e-6)


def test_bad_model_arguments_raise_input_error(design):
    with pytest.raises(InputError, match="spindle"):
        HexapodModel(design, spindle="bogus")
    model, z, h = _model(design, "mimic", False), np.zeros(6), design.home_pose
    with pytest.raises(InputError, match="fixed-base"):
        inverse_dynamics(model, h, z, z, base_pose=z)
    with pytest.raises(InputError, match="fixed-base"):
        inverse_dynamics(model, h, z, z, base_twist=z)
    with pytest.raises(InputError, match="fixed-base"):
        forward_dynamics(model, h, z, z, base_pose=z)
    with pytest.raises(InputError, match="fixed-base"):
        model.configuration(h, z)
    with pytest.raises(InputError, match="fixed-base"):
        model.tree_state(h, z, z, base_pose=z)
    with pytest.raises(InputError, match="pose"):
        inverse_dynamics(model, np.zeros((2, 2, 6)) + h, z, z)  # only (6,) or (N, 6)
    with pytest.raises(InputError, match="twist"):
        inverse_dynamics(model, np.stack([h] * 3), np.zeros((2, 6)), z)  # 2 twists for 3 poses


@pytest.mark.parametrize("func", ["inverse", "forward"])
def test_fixed_base_model_rejects_a_base_acceleration(design, func):
    model, z, h = _model(design, "mimic", False), np.zeros(6), design.home_pose
    with pytest.raises(InputError):
        if func == "inverse":
            inverse_dynamics(model, h, z, z, base_acceleration=np.ones(6))
        else:
            forward_dynamics(model, h, z, z, base_acceleration=np.ones(6))


@pytest.mark.parametrize("arg", ["acceleration", "base_acceleration", "servo_moments"])
def test_sample_count_mismatch_raises_input_error(design, arg):
    model, z = _model(design, "mimic", True), np.zeros(6)
    poses = np.stack([design.home_pose] * 3)
    two = np.zeros((2, 6))
    with pytest.raises(InputError):
        if arg == "acceleration":
            inverse_dynamics(model, poses, z, two)
        elif arg == "base_acceleration":
            inverse_dynamics(model, poses, z, z, z, z, two)
        else:
            forward_dynamics(model, poses, z, two)


@pytest.mark.parametrize("which", ["pinocchio", "newton_euler"])
def test_nan_gravity_raises_input_error(design, which):
    z = np.zeros(6)
    with pytest.raises(InputError):
        if which == "pinocchio":
            HexapodModel(design, gravity=float("nan"))
        else:
            ne_inverse_dynamics(NewtonEulerModel(design, float("nan")), design.home_pose, z, z)


# ---------------------------------------------------------------------------------------------- 9. batches
_FIELDS = ("F", "servo_moments", "M", "M_B", "G", "g", "J_p")


def _diff(a: np.ndarray, b: np.ndarray) -> float:
    """Relative difference, or the absolute one where the reference is all zeros (M_B of a fixed base)."""
    s = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b))) / s if s > 0.0 else float(np.max(np.abs(a)))


@pytest.mark.parametrize("moving", [False, True], ids=["fixed", "moving"])
def test_batch_equals_single_calls(design, moving):
    s = _states(design, 12, seed=900 + moving, moving=moving)
    n = len(s)
    model = _model(design, "mimic", moving)
    ne_model = NewtonEulerModel(design)
    batch = inverse_dynamics(model, s.pose, s.twist, s.acceleration, *s.base)
    ne_batch = ne_inverse_dynamics(ne_model, s.pose, s.twist, s.acceleration, *s.base)
    singles, ne_singles, fd_singles, mm_singles = [], [], [], []
    for k in range(n):
        base = tuple(x[k] for x in s.base)
        singles.append(inverse_dynamics(model, s.pose[k], s.twist[k], s.acceleration[k], *base))
        ne_singles.append(ne_inverse_dynamics(ne_model, s.pose[k], s.twist[k], s.acceleration[k], *base))
        fd_singles.append(forward_dynamics(model, s.pose[k], s.twist[k], batch.servo_moments[k], *base))
        mm_singles.append(mass_matrix(model, s.pose[k], base[0] if moving else None))
    err = {}
    for f in _FIELDS:
        assert all(getattr(r, f).shape == (1, *getattr(batch, f).shape[1:]) for r in singles)
        err[f] = _diff(np.concatenate([getattr(r, f) for r in singles]), getattr(batch, f))
        err[f"NE {f}"] = _diff(np.concatenate([getattr(r, f) for r in ne_singles]), getattr(ne_batch, f))
    err["forward_dynamics"] = _diff(
        np.concatenate(fd_singles), forward_dynamics(model, s.pose, s.twist, batch.servo_moments, *s.base)
    )
    err["mass_matrix"] = _diff(np.concatenate(mm_singles), mass_matrix(model, s.pose, s.base_pose))
    worst = max(err, key=err.get)
    print(f"batch of {n} vs single calls ({_base_name(moving)} base): largest difference {err[worst]:.1e} ({worst})")
    assert err[worst] <= SAME_PATH_RTOL
    # One twist and acceleration (and base twist and acceleration) broadcast over a batch of poses.
    one_base = (s.base_pose, s.base_twist[0], s.base_acceleration[0]) if moving else ()
    rep_base = (s.base_pose, *(np.repeat(x[:1], n, 0) for x in s.base[1:])) if moving else ()
    rep = inverse_dynamics(model, s.pose, s.twist[0], s.acceleration[0], *one_base)
    full = inverse_dynamics(model, s.pose, np.repeat(s.twist[:1], n, 0), np.repeat(s.acceleration[:1], n, 0), *rep_base)
    assert _diff(rep.F, full.F) <= SAME_PATH_RTOL
