"""The three kinds of singularity (paper, section 3) of :mod:`hexapod_pin.kinematics.singularity`, each located here by
an
independent path: J_p built by hand from the leg lines, the Cardan singularity by its closed form, a stroke end
by solving for the leg length in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hexapod_pin import HexapodDesign, SingularityError
from hexapod_pin.kinematics.singularity import PARALLEL_SINGULAR_COND, check_singularity, singularity_measures

#: Agreement of the package's det / condition number with the hand-built J_p (relative).
RTOL = 1e-12


@pytest.fixture(scope="module")
def d() -> HexapodDesign:
    return HexapodDesign.default()


def _hand_scaled_jacobian(d: HexapodDesign, gamma: float, z: float) -> np.ndarray:
    """Rows [e_i, (R o_i) x e_i / L] for the platform at (0, 0, z) turned by gamma about z, base at rest."""
    c, s = math.cos(gamma), math.sin(gamma)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    Ro = d.platform_anchors @ R.T
    b = np.array([0.0, 0.0, z]) + Ro - d.base_anchors
    e = b / np.linalg.norm(b, axis=1, keepdims=True)
    L = float(np.mean(np.linalg.norm(d.platform_anchors, axis=1)))
    return np.hstack([e, np.cross(Ro, e) / L])


def _pose(z: float, gamma: float = 0.0, beta: float = 0.0) -> np.ndarray:
    return np.array([0.0, 0.0, z, 0.0, beta, gamma])


def test_measures_equal_the_hand_built_jacobian(d):
    gammas = np.linspace(-0.6, 0.6, 7)
    rep = singularity_measures(d, np.stack([_pose(0.75, g) for g in gammas]))
    for k, g in enumerate(gammas):
        J = _hand_scaled_jacobian(d, float(g), 0.75)
        assert rep.det_J[k] == pytest.approx(np.linalg.det(J), rel=RTOL)
        assert rep.condition_number[k] == pytest.approx(np.linalg.cond(J), rel=RTOL)
    assert not rep.singular.any()


def test_parallel_singularity_of_the_torsion(d):
    """Turning the platform about z, det J_p changes sign at some gamma in (0, pi): the symmetric layout's
    torsion singularity. Located by brentq on the hand-built determinant, the package flags it there (its
    condition number beyond the limit), not 1 mrad either side, and its det changes sign across it."""
    det = lambda g: float(np.linalg.det(_hand_scaled_jacobian(d, g, 0.75)))  # noqa: E731
    grid = np.linspace(0.0, math.pi, 181)
    signs = np.sign([det(g) for g in grid])
    k = int(np.flatnonzero(signs[:-1] != signs[1:])[0])
    g_star = brentq(det, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
    J = _hand_scaled_jacobian(d, g_star, 0.75)
    sv = np.linalg.svd(J, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-12  # rank-deficient: one twist needs no leg motion
    rep = singularity_measures(d, np.stack([_pose(0.75, g) for g in (g_star - 1e-3, g_star, g_star + 1e-3)]))
    assert rep.parallel.tolist() == [False, True, False]
    assert rep.condition_number[1] > PARALLEL_SINGULAR_COND
    assert rep.det_J[0] * rep.det_J[2] < 0.0
    with pytest.raises(SingularityError, match="parallel") as info:
        check_singularity(d, _pose(0.75, g_star))
    assert info.value.kind == "parallel" and info.value.condition_number > PARALLEL_SINGULAR_COND


def test_cardan_singularity_at_beta_90_deg(d):
    """cos(beta) = 0 at beta = +-90 deg (the closed form), flagged there and not at 89.9 deg."""
    poses = np.stack([_pose(0.75, beta=b) for b in (math.pi / 2, -math.pi / 2, math.radians(89.9))])
    rep = singularity_measures(d, poses)
    assert rep.cardan.tolist() == [True, True, False]
    assert np.allclose(rep.cos_beta, np.cos(poses[:, 4]), rtol=0.0, atol=0.0)
    with pytest.raises(SingularityError, match="cardan") as info:
        check_singularity(d, poses[[2, 0]])
    assert info.value.kind == "cardan" and "batch index (1,)" in str(info.value)


def test_serial_singularity_at_a_stroke_end(d):
    """Pure heave: every leg has length sqrt(rho^2 + (z - dz)^2) with rho, dz from the anchors; at the z where
    that equals the longest stroke, the legs are at their end: flagged, and not 1 mm lower."""
    rho2 = float(np.sum((d.platform_anchors[0, :2] - d.base_anchors[0, :2]) ** 2))
    dz = d.base_anchors[0, 2] - d.platform_anchors[0, 2]
    z_end = dz + math.sqrt(d.leg_length_max**2 - rho2)
    rep = singularity_measures(d, np.stack([_pose(z_end), _pose(z_end - 1e-3)]))
    assert rep.stroke_distance[0] == pytest.approx(0.0, abs=1e-12)
    assert rep.serial.tolist() == [True, False]
    assert rep.stroke_distance[1] > 0.9e-3
    with pytest.raises(SingularityError, match="serial"):
        check_singularity(d, _pose(z_end))
    assert not check_singularity(d, d.home_pose).singular
