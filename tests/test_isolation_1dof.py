"""The 1-DOF isolator of section 5: the first-principles servo moment against a Pinocchio model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hexapod_pin import DesignError, HexapodDesign
from hexapod_pin.dynamics.isolation_1dof import STANDARD_GRAVITY, BallScrewIsolator

#: rnea and the closed form are the same few products: round-off of O(10 N m) numbers.
EXACT = 1e-12


@pytest.fixture
def isolator() -> BallScrewIsolator:
    d = HexapodDesign.default()
    return BallScrewIsolator(m2=d.spindle.mass, m3=d.platform.mass, C=d.spindle_inertia, P=d.pitch)


def test_ideal_moment_matches_pinocchio(isolator):
    model = isolator.pinocchio_model()
    data = model.createData()
    rng = np.random.default_rng(40)
    for z, zd, zdd in rng.normal(size=(50, 3)) * [0.05, 0.5, 20.0]:
        q = np.array([z, 0.3])
        v = np.array([zd, -zd / isolator.P])  # platform still: q_dot = z_dot + P phi_dot = 0
        a = np.array([zdd, -zdd / isolator.P])
        tau = pin.rnea(model, data, q, v, a)
        assert abs(tau[1] - isolator.ideal_servo_moment(zdd)) < EXACT * max(1.0, abs(tau[1]))


def test_general_moment_matches_pinocchio(isolator):
    model = isolator.pinocchio_model(g=3.0)
    data = model.createData()
    rng = np.random.default_rng(41)
    for qdd, zdd in rng.normal(size=(50, 2)) * 10.0:
        a = np.array([zdd, (qdd - zdd) / isolator.P])
        tau = pin.rnea(model, data, np.zeros(2), np.zeros(2), a)
        assert abs(tau[1] - isolator.servo_moment(qdd, zdd, g=3.0)) < EXACT * max(1.0, abs(tau[1]))


def test_forward_dynamics_holds_the_platform_still(isolator):
    """Feeding the ideal moment into Pinocchio's ABA with the base accelerating keeps q_ddot = 0."""
    model = isolator.pinocchio_model()
    data = model.createData()
    for zdd in (-30.0, -1.0, 0.0, 2.5, 40.0):
        M = pin.crba(model, data, np.zeros(2))
        h = pin.rnea(model, data, np.zeros(2), np.zeros(2), np.zeros(2))
        # Partitioned: base acceleration known, solve the spindle row for phi_ddot.
        phidd = (isolator.ideal_servo_moment(zdd) - h[1] - M[1, 0] * zdd) / M[1, 1]
        assert abs(zdd + isolator.P * phidd) < 1e-12


def test_paper_formula_differs_by_the_sign_of_C_and_the_spindle_weight(isolator):
    zdd = np.linspace(-20, 20, 9)
    ours = isolator.ideal_servo_moment(zdd)
    paper = isolator.paper_servo_moment(zdd)
    g, P = STANDARD_GRAVITY, isolator.P
    # paper = ours with z_ddot -> -z_ddot and an extra spindle weight m2 P g
    assert np.max(np.abs(paper - isolator.ideal_servo_moment(-zdd) - isolator.m2 * P * g)) < EXACT
    print(
        f"\n1-DOF: static moments ours {ours[4]:.4f} N m, paper {paper[4]:.4f} N m; m2 P g = {isolator.m2 * P * g:.4f}"
    )
    assert abs(paper[4] - ours[4] - 0.15) < 0.01  # the figure quoted in the module docstring


@pytest.mark.parametrize("field", ["m2", "m3", "C", "P"])
def test_invalid_parameters(field):
    kwargs = {"m2": 1.0, "m3": 1.0, "C": 1e-4, "P": 1e-3, field: -1.0}
    with pytest.raises(DesignError):
        BallScrewIsolator(**kwargs)
