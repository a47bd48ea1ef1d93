"""Every bad input is a package error (issue 11, part 3): zero-length legs, batch shapes, argument types and ranges,
huge values, the simulation's settings and the saturation's report."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_pin import (
    ConvergenceError,
    HexapodDesign,
    HexapodError,
    HexapodModel,
    InputError,
    InputTypeError,
    SimulationError,
    SingularityError,
    WorkspaceError,
)
from hexapod_pin._checks import LIMIT_TOLERANCE, MAX_MAGNITUDE, as_array, as_count, as_scalar
from hexapod_pin.control.controllers import Controller, InternalModel, StabilizationTracking
from hexapod_pin.design.hexapod import DesignError
from hexapod_pin.dynamics.platform import forward_dynamics, inverse_dynamics, mass_matrix, platform_dynamics
from hexapod_pin.kinematics.forward import forward_kinematics
from hexapod_pin.kinematics.inverse import (
    base_jacobian,
    inverse_kinematics,
    leg_lengths_and_jacobian,
    leg_velocities,
    platform_jacobian,
)
from hexapod_pin.kinematics.singularity import singularity_measures
from hexapod_pin.kinematics.workspace import (
    check_leg_lengths,
    check_pose,
    limit_bounds,
    require_in_workspace,
    workspace_margins,
)
from hexapod_pin.simulation.closed_loop import simulate
from hexapod_pin.simulation.plant import Plant
from hexapod_pin.simulation.trajectories import FixedPose


# ---------------------------------------------------------------------------------------------- zero-length legs
@pytest.fixture(scope="module")
def grid_design(design) -> HexapodDesign:
    """The reference design with its anchors rounded to a 1/1024 m grid: leg 0 has exactly zero length at
    :func:`_zero_pose` (the sums and differences of grid values are exact)."""
    snap = lambda a: np.round(a * 1024) / 1024  # noqa: E731
    return design.replace(base_anchors=snap(design.base_anchors), platform_anchors=snap(design.platform_anchors))


def _zero_pose(d: HexapodDesign) -> np.ndarray:
    return np.concatenate([d.base_anchors[0] - d.platform_anchors[0], np.zeros(3)])


def test_the_reproduction_has_an_exactly_zero_leg(grid_design):
    t = _zero_pose(grid_design)[:3]
    assert np.all(t + grid_design.platform_anchors[0] - grid_design.base_anchors[0] == 0.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda d, p: inverse_kinematics(d, p),
        lambda d, p: platform_jacobian(d, p),
        lambda d, p: base_jacobian(d, p),
        lambda d, p: leg_lengths_and_jacobian(d, p),
        lambda d, p: leg_velocities(d, p, np.zeros(6)),
        lambda d, p: singularity_measures(d, p),
        lambda d, p: inverse_dynamics(d, p, np.zeros(6), np.zeros(6), check_workspace=False),
        lambda d, p: platform_dynamics(d, p, np.zeros(6), check_workspace=False),
        lambda d, p: HexapodModel(d, spindle="helical").tree_state(p, np.zeros(6), np.zeros(6), method="compiled"),
    ],
    ids=["ik", "J_p", "J_B", "lean-ik", "leg-rates", "singularity", "inverse-dynamics", "platform-dynamics", "tree"],
)
def test_a_zero_length_leg_is_a_serial_singularity_naming_the_leg(grid_design, call):
    """Its direction is undefined: SingularityError naming leg 0 (was NaN, ZeroDivisionError, LinAlgError)."""
    with pytest.raises(SingularityError, match="leg 0 has zero length") as info:
        call(grid_design, _zero_pose(grid_design))
    assert info.value.kind == "serial"


def test_a_zero_length_leg_in_a_batch_names_its_index(grid_design):
    poses = np.stack([grid_design.home_pose, grid_design.home_pose, _zero_pose(grid_design)])
    with pytest.raises(SingularityError, match=r"leg 0 has zero length at batch index \(2,\)"):
        leg_lengths_and_jacobian(grid_design, poses)


@pytest.mark.parametrize(
    "call",
    [
        lambda d, p: check_pose(d, p),
        lambda d, p: workspace_margins(d, p),
        lambda d, p: require_in_workspace(d, p),
        lambda d, p: inverse_dynamics(d, p, np.zeros(6), np.zeros(6)),
    ],
    ids=["check_pose", "margins", "require", "inverse-dynamics"],
)
def test_a_zero_length_leg_is_beyond_the_stroke(grid_design, call):
    """Every design has leg_length_min > 0, so the workspace checks refuse it as a stroke violation of leg 0."""
    with pytest.raises(WorkspaceError) as info:
        call(grid_design, _zero_pose(grid_design))
    assert info.value.leg == 0 and info.value.limit == "stroke" and info.value.value == 0.0


def test_forward_kinematics_refuses_a_guess_with_a_zero_length_leg(grid_design):
    with pytest.raises(SingularityError, match="leg 0 has zero length at the guess"):
        forward_kinematics(grid_design, grid_design.home_leg_lengths, _zero_pose(grid_design), check_workspace=False)


def test_a_design_cannot_have_a_zero_minimum_leg_length(design):
    with pytest.raises(DesignError, match="leg_length_min"):
        design.replace(leg_length_min=0.0)


# ---------------------------------------------------------------------------------------------- batch shapes
def test_mismatched_batch_shapes_name_both_arguments(design):
    p3, z2 = np.tile(design.home_pose, (3, 1)), np.zeros((2, 6))
    with pytest.raises(InputError, match=r"pose \(3, 6\), base_pose \(2, 6\)"):
        inverse_kinematics(design, p3, z2)
    with pytest.raises(InputError, match=r"pose \(3, 6\), base_pose \(2, 6\)"):
        leg_lengths_and_jacobian(design, p3, z2)
    with pytest.raises(InputError, match=r"pose \(3, 6\), base_pose \(2, 6\)"):
        require_in_workspace(design, p3, z2)
    with pytest.raises(InputError, match=r"b \(3, 6\), guess \(2, 6\)"):
        forward_kinematics(design, np.tile(design.home_leg_lengths, (3, 1)), np.tile(design.home_pose, (2, 1)))
    with pytest.raises(InputError, match=r"pose \(3, 6\), twist \(2, 6\)"):
        leg_velocities(design, p3, np.zeros((2, 6)))
    with pytest.raises(InputError, match="twist"):
        inverse_dynamics(design, p3, np.zeros((2, 6)), np.zeros((3, 6)))


def test_an_empty_batch_gives_empty_results_everywhere(design):
    e = np.zeros((0, 6))
    assert inverse_kinematics(design, e).b.shape == (0, 6)
    assert platform_jacobian(design, e).shape == (0, 6, 6)
    b, J = leg_lengths_and_jacobian(design, e)
    assert b.shape == (0, 6) and J.shape == (0, 6, 6)
    assert leg_velocities(design, e, e).shape == (0, 6)
    assert workspace_margins(design, e).margin.shape == (0,)
    assert check_pose(design, e).inside.shape == (0,)
    assert singularity_measures(design, e).condition_number.shape == (0,)
    assert forward_kinematics(design, e, e).pose.shape == (0, 6)
    res = inverse_dynamics(design, e, e, e)
    assert res.F.shape == (0, 6) and res.M.shape == (0, 6, 6)
    assert platform_dynamics(design, e, e).G.shape == (0, 6)
    assert mass_matrix(design, e).shape == (0, 6, 6)
    assert forward_dynamics(design, e, e, e).shape == (0, 6)


# ---------------------------------------------------------------------------------------------- argument types
def test_a_model_of_a_non_design_is_a_type_error():
    with pytest.raises(InputTypeError, match="design: expected a HexapodDesign") as info:
        HexapodModel("x")  # type: ignore[arg-type]
    assert isinstance(info.value, TypeError) and isinstance(info.value, InputError)
    with pytest.raises(InputTypeError, match="design"):
        inverse_kinematics("x", np.zeros(6))  # type: ignore[arg-type]
    with pytest.raises(InputTypeError, match="model"):
        inverse_dynamics("x", np.zeros(6), np.zeros(6), np.zeros(6))  # type: ignore[arg-type]
    with pytest.raises(InputTypeError, match="design"):
        Plant("x")  # type: ignore[arg-type]


@pytest.mark.parametrize("lead", [1e-300, 0.0, -0.01, 1e300])
def test_a_screw_lead_out_of_range_is_a_design_error(design, lead):
    with pytest.raises(DesignError, match="screw_lead"):
        design.replace(screw_lead=lead)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_the_shared_checks_refuse_text_bools_and_huge_values():
    with pytest.raises(InputTypeError):
        as_scalar("1", "x")
    with pytest.raises(InputTypeError):
        as_scalar(True, "x")
    with pytest.raises(InputTypeError):
        as_array(["a"] * 6, "x", (6,))
    with pytest.raises(InputTypeError):
        as_array("123456", "x", (6,))
    with pytest.raises(InputError, match="beyond"):
        as_array(np.full(6, 2 * MAX_MAGNITUDE), "x", (6,))
    with pytest.raises(InputError, match="beyond"):
        as_scalar(1e200, "x")
    assert as_array(np.full((3, 6), MAX_MAGNITUDE), "x", (6,)).shape == (3, 6)  # the bound itself passes
    for bad in (1.7, "3", None, True):
        with pytest.raises(InputTypeError):
            as_count(bad, "n")
    assert as_count(np.int64(3), "n") == 3


# ---------------------------------------------------------------------------------------------- forward kinematics
@pytest.mark.parametrize("max_iter", ["x", None, 10**20, -1, 1.7, True])
def test_forward_kinematics_checks_max_iter(design, max_iter):
    with pytest.raises(InputError, match="max_iter"):
        forward_kinematics(design, design.home_leg_lengths, design.home_pose, max_iter=max_iter)


@pytest.mark.parametrize("tol", [np.nan, -1.0, 0.0, np.inf, "1e-9"])
def test_forward_kinematics_checks_tol(design, tol):
    with pytest.raises(InputError, match="tol"):
        forward_kinematics(design, design.home_leg_lengths, design.home_pose, tol=tol)


@pytest.mark.parametrize(
    ("lengths", "check"),
    [([0.58, 0.90] * 3, True), ([0.90, 0.58] * 3, True), ([0.58, 0.58, 0.90, 0.90, 0.58, 0.90], True),
     ([0.01] * 6, False)],
    ids=["alternate", "alternate-2", "mixed", "1-cm"],
)  # fmt: skip
def test_unreachable_leg_lengths_raise_a_convergence_error(design, lengths, check):
    """Leg lengths no pose has (within the stroke, or 1 cm legs): ConvergenceError as documented (was
    AssemblyModeError suggesting allow_mode_change, which cannot help)."""
    with pytest.raises(ConvergenceError, match="no solution"):
        forward_kinematics(design, np.array(lengths), design.home_pose, check_workspace=check)
    with pytest.raises(ConvergenceError):
        forward_kinematics(design, np.array(lengths), design.home_pose, check_workspace=check, allow_mode_change=True)


def test_a_pose_at_a_stroke_limit_is_accepted_by_every_check(design):
    """A pose with a leg exactly at the stroke's end (bisected to the last ulp, from both sides) is inside for
    check_pose, and the forward kinematics' guard accepts its leg lengths and its solution: one tolerance."""
    direction = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    for end, sign in ((design.leg_length_max, 1.0), (design.leg_length_min, -1.0)):
        lo, hi = 0.0, 0.5  # bisect the height at which the longest (shortest) leg reaches the end
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            b = inverse_kinematics(design, design.home_pose + sign * mid * direction).b
            beyond = b.max() > end if sign > 0 else b.min() < end
            lo, hi = (lo, mid) if beyond else (mid, hi)
        for s in (lo, hi):  # the last pose inside and the first beyond, a round-off apart
            pose = design.home_pose + sign * s * direction
            b = inverse_kinematics(design, pose).b
            assert abs((b.max() if sign > 0 else b.min()) - end) < 1e-12
            assert check_pose(design, pose).inside
            check_leg_lengths(design, b)
            fk = forward_kinematics(design, b, design.home_pose)
            assert np.max(np.abs(fk.pose - pose)) < 1e-9


def test_the_limit_bounds_are_the_margins_rule(design):
    lo, hi, u_max, _ = limit_bounds(design)
    half = 0.5 * (design.leg_length_max - design.leg_length_min)
    assert (design.leg_length_min - lo) / half == pytest.approx(LIMIT_TOLERANCE)
    assert (hi - design.leg_length_max) / half == pytest.approx(LIMIT_TOLERANCE)
    assert u_max / design.u_joint_limit - 1.0 == pytest.approx(LIMIT_TOLERANCE)
    b = design.home_leg_lengths.copy()
    b[2] = design.leg_length_max + 10 * (hi - design.leg_length_max)  # clearly beyond the allowance
    with pytest.raises(WorkspaceError):
        check_leg_lengths(design, b)


# ---------------------------------------------------------------------------------------------- huge values
@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the one-pass magnitude test overflows before it refuses
def test_huge_finite_inputs_are_refused_not_nan(design):
    with pytest.raises(InputError, match="twist"):
        leg_velocities(design, design.home_pose, np.full(6, 1e200))
    with pytest.raises(InputError, match="twist"):
        inverse_dynamics(design, design.home_pose, np.full(6, 1e200), np.zeros(6))
    with pytest.raises(InputError, match="servo_moments"):
        forward_dynamics(design, design.home_pose, np.zeros(6), np.full(6, 1e308))


def test_the_dynamics_stay_finite_up_to_the_bound(design):
    """The bound's reason: velocity products of values up to MAX_MAGNITUDE still fit a float."""
    big = np.full(6, MAX_MAGNITUDE)
    res = inverse_dynamics(design, design.home_pose, big, big, check_workspace=False)
    assert np.all(np.isfinite(res.F))
    assert np.all(np.isfinite(forward_dynamics(design, design.home_pose, big, big, check_workspace=False)))


# ---------------------------------------------------------------------------------------------- simulate
@pytest.fixture(scope="module")
def internal(design) -> InternalModel:
    return InternalModel.reduced(design)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"duration": -1.0}, "duration"),
        ({"duration": np.nan}, "duration"),
        ({"duration": np.inf}, "duration"),
        ({"duration": "1"}, "duration"),
        ({"delay_samples": 1.5}, "delay_samples"),
        ({"delay_samples": -1}, "delay_samples"),
        ({"clamp_until": np.nan}, "clamp_until"),
        ({"clamp_until": -0.1}, "clamp_until"),
        ({"reference_lead": np.nan}, "reference_lead"),
        ({"reference": np.zeros(6)}, "reference"),
        ({"sensors": 3}, "sensors"),
        ({"on_limit": None}, "on_limit"),
    ],
)
def test_simulate_checks_every_argument(design, internal, kwargs, name):
    args = {"duration": 0.01, **kwargs}
    with pytest.raises(InputError, match=name):
        simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), **args)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"closure_tolerance": np.nan}, "closure_tolerance"),
        ({"closure_tolerance": 0.0}, "closure_tolerance"),
        ({"saturation": -1.0}, "saturation"),
        ({"saturation": 0.0}, "saturation"),
        ({"saturation": np.nan}, "saturation"),
        ({"saturation": "12"}, "saturation"),
        ({"dt": "1e-3"}, "dt"),
    ],
)
def test_the_plant_checks_its_settings(design, kwargs, name):
    with pytest.raises(InputError, match=name):
        Plant(design, **{"dt": 1e-3, **kwargs})


def test_saturation_off_and_on(design):
    assert Plant(design, dt=1e-3, saturation=None).saturation is None
    assert Plant(design, dt=1e-3, saturation=False).saturation is None
    assert Plant(design, dt=1e-3, saturation=True).saturation == design.motor_torque_peak
    assert Plant(design, dt=1e-3, saturation=2).saturation == 2.0


class _Constant(Controller):
    def __init__(self, internal, value, rate=1000.0):
        super().__init__(internal, rate)
        self.value = value
        self.name = f"constant {value!r}"

    def update(self, m, ref):
        return self.value


def test_a_controller_returning_text_is_an_input_error_naming_its_output(design, internal):
    with pytest.raises(InputTypeError, match="controller output"):
        simulate(Plant(design, dt=1e-3), _Constant(internal, ["a"] * 6), duration=0.01)
    with pytest.raises(InputTypeError, match="controller output"):
        simulate(Plant(design, dt=1e-3), _Constant(internal, "abcdef"), duration=0.01, delay_samples=1)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("saturation", [None, 0.5])
@pytest.mark.parametrize("delay", [0, 2])
def test_a_non_finite_controller_output_is_an_error_whatever_the_saturation(design, internal, saturation, delay):
    with pytest.raises(SimulationError, match=r"non-finite servo moments at t = 0\.000000") as info:
        simulate(
            Plant(design, dt=1e-3, saturation=saturation),
            _Constant(internal, np.full(6, np.inf)),
            duration=0.01,
            delay_samples=delay,
        )
    assert isinstance(info.value, HexapodError) and info.value.result is not None


def test_clipped_samples_are_counted_per_leg_in_events_info_and_metrics(design, internal):
    u = np.array([0.1, -0.8, 0.3, 0.9, -0.2, 0.5])  # legs 1 and 3 beyond 0.4 N m, leg 5 beyond 0.45
    res = simulate(Plant(design, dt=1e-3, saturation=0.45), _Constant(internal, u), duration=0.02, on_limit="stop")
    n = int(res.controlled.sum())
    expect = [0, n, 0, n, 0, n]
    assert res.info["saturation_clipped"] == expect
    sat = res.metrics()["saturation"]
    assert sat["limit_Nm"] == 0.45 and sat["clipped_samples_per_leg"] == expect
    assert sat["clipped_samples"] == 3 * n and sat["clipped_fraction"] == pytest.approx(0.5)
    assert any(e.startswith(f"saturation: {3 * n} of {6 * n} servo moments clipped") for e in res.events)
    assert np.all(np.abs(res.servo_moments[res.controlled]) <= 0.45)
    plain = simulate(Plant(design, dt=1e-3), _Constant(internal, np.zeros(6)), duration=0.01)
    assert "saturation" not in plain.metrics() and plain.info["saturation_clipped"] is None


def test_simulation_error_lives_with_the_other_errors():
    import hexapod_pin
    import hexapod_pin.errors
    import hexapod_pin.simulation.closed_loop

    assert hexapod_pin.simulation.closed_loop.SimulationError is hexapod_pin.errors.SimulationError
    assert "SimulationError" in hexapod_pin.__all__ and hexapod_pin.SimulationError is SimulationError
    assert issubclass(SimulationError, RuntimeError) and issubclass(SimulationError, HexapodError)


def test_fixed_pose_still_accepts_a_reference(design, internal):
    res = simulate(Plant(design, dt=1e-3), StabilizationTracking(internal), duration=0.005,
                   reference=FixedPose(design.home_pose))  # fmt: skip
    assert res.t.shape == (6,)


@pytest.mark.parametrize("value", [[10**400, 0, 0, 0, 0, 0], [0, 0, 0.75, 0, 0, -(10**400)]])
def test_integers_beyond_the_float_range_are_an_input_error(value):
    with pytest.raises(InputError, match="pose: a value beyond the float range"):
        inverse_kinematics(HexapodDesign.default(), value)


@pytest.mark.parametrize("value", [10**400, np.complex128(0.5 + 0.5j), 1j])
def test_scalars_beyond_the_float_range_or_complex_are_refused(value):
    from hexapod_pin._checks import as_scalar

    with pytest.raises(InputError, match="gravity"):
        as_scalar(value, "gravity")
