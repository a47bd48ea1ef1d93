"""The isolation envelope: the screen against the controller's own feedforward, the limit logic, the closed loop
against the screen, the chart command, bad input; and the sweeps' ``stopped_at_limit``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hexapod_pin import HexapodDesign, InputError
from hexapod_pin.collision import PinocchioClearance
from hexapod_pin.control import IdealStabilization, InternalModel, Measurement, Reference
from hexapod_pin.envelope import (
    LIMITS,
    EnvelopeScreen,
    LimitUsage,
    base_amplitude,
    held_pose,
    limit_usage,
    motion_usage,
    screen_envelope,
)
from hexapod_pin.interference import leg_clearances
from hexapod_pin.kinematics import inverse_kinematics
from hexapod_pin.model import HexapodModel
from hexapod_pin.reference_design import BASE_PLATE_RADIUS
from hexapod_pin.sweeps import SweepSpec, SweepSpecError, design_hash, open_results
from hexapod_pin.sweeps.builtin import sinusoid
from hexapod_pin.sweeps.engine import prepare
from hexapod_pin.sweeps.envelope import main
from hexapod_pin.sweeps.registry import CaseContext
from hexapod_pin.trajectories import Sinusoid
from hexapod_pin.workspace import workspace_margins


def _context(design):
    return CaseContext(0, 1, design, design_hash(design))


def test_stopped_at_limit_is_the_runs_completed_flag(design):
    """A saturating run always has an event (its count of clipped moments): it did not stop for it."""
    ctx = _context(design)
    run = {"study.duration": 0.3, "excitation.dof": 4, "excitation.amplitude": 0.02, "excitation.frequency": 1.0}
    out = sinusoid({**run, "study.saturation": True}, ctx)
    assert out["simulated_s"] == pytest.approx(0.3)
    assert out["stopped_at_limit"] == 0.0
    # a base translation of 0.2 m in z (the stroke leaves 0.16 m) stops the controlled run on the stroke
    out = sinusoid({"study.duration": 0.6, "excitation.dof": 2, "excitation.amplitude": 0.2,
                    "excitation.frequency": 1.0}, ctx)  # fmt: skip
    assert out["stopped_at_limit"] == 1.0 and out["simulated_s"] < 0.6


@pytest.mark.parametrize(("dof", "displacement", "frequency"), [("beta", 0.06, 3.0), ("x", 0.05, 4.0)])
def test_screen_equals_the_ideal_feedforward_on_the_sampled_motion(design, dof, displacement, frequency):
    """The screen's moments (inverse dynamics split by DOF, every frequency from one batch) equal the closed
    loop's ideal feedforward (eq. 2, IdealStabilization with the full model, one rnea per sample) along the
    sampled sinusoid, and every usage equals motion_usage's of that motion."""
    n = 32
    screen = screen_envelope(design, dof, [displacement], [frequency], phases=n).limits
    k = ("x", "y", "z", "alpha", "beta").index(dof)
    amp = float(base_amplitude(dof, displacement)[0])
    if dof == "beta":
        assert amp == pytest.approx(math.asin(displacement / BASE_PLATE_RADIUS))
    bs = Sinusoid(np.zeros(6), k, amp, frequency).sample(np.arange(n) / (n * frequency))
    ctrl = IdealStabilization(InternalModel.full(design))
    held, zero = held_pose(design), np.zeros(6)
    u = np.array([ctrl.update(Measurement(0.0, held, zero, bs.pose[j], bs.twist[j], bs.acceleration[j]),
                              Reference(held, zero, zero)) for j in range(n)])  # fmt: skip
    assert screen.moment_peak[0, 0] == pytest.approx(np.max(np.abs(u)), rel=1e-9)
    assert screen.moment_rms[0, 0] == pytest.approx(np.max(np.sqrt(np.mean(u**2, axis=0))), rel=1e-9)
    held_n = np.broadcast_to(held, (n, 6))
    ref = motion_usage(design, held_n, np.zeros((n, 6)), bs.pose, bs.twist, u)
    np.testing.assert_allclose(screen.usage[0, 0], ref.usage, rtol=1e-9)
    clear = LIMITS.index("leg_clearance")  # the closest legs meet at platform anchors the held platform keeps apart
    assert 0.0 < np.delete(screen.usage[0, 0], clear).min() and screen.usage[0, 0].max() < 1.0
    assert screen.usage[0, 0, clear] == 0.0


def test_limit_logic_on_hand_made_cases(design):
    home = inverse_kinematics(design, held_pose(design)).b
    half = home + 0.5 * (design.leg_length_max - home)
    values = dict(u_joint_max=0.25 * design.u_joint_limit, spherical_joint_max=0.5 * design.spherical_joint_limit,
                  condition_max=0.4 * design.max_condition_number, moment_peak=0.6 * design.motor_torque_peak,
                  moment_rms=0.7 * design.motor_torque_continuous,
                  motor_speed_peak=0.8 * design.motor_speed_max)  # fmt: skip
    c_home = leg_clearances(design, held_pose(design)).clearance
    values["clearance_min"] = c_home - 0.3 * (c_home - design.min_leg_clearance) * np.linspace(0.5, 1.0, 6)
    u = limit_usage(design, home, np.full(6, design.leg_length_min), half, **values)
    np.testing.assert_allclose(u.usage, [1.0, 0.25, 0.5, 0.4, 0.6, 0.7, 0.8, 0.3], rtol=1e-12)
    assert LIMITS[int(u.binding)] == "stroke" and bool(u.within) and float(u.margin) == pytest.approx(0.0, abs=1e-12)
    u = limit_usage(design, home, home, half, **{**values, "moment_rms": 1.5 * design.motor_torque_continuous})
    assert u.usage[0] == pytest.approx(0.5) and LIMITS[int(u.binding)] == "moment_rms"
    assert not bool(u.within) and float(u.margin) == pytest.approx(-0.5)

    # boundaries: usage_k = (d / d_k)^p reaches 1 at d_k exactly (log-log interpolation of a power law)
    d = np.geomspace(1e-3, 0.1, 9)
    f = np.array([1.0, 2.0])
    d_k = np.array([0.5, 0.02, 0.003, 0.5, 0.05, 0.0005, 0.07, 0.2])  # stroke, condition never, moment_rms below
    d_k = np.broadcast_to(d_k, (2, 8)).copy()
    d_k[1, 1] = 0.0025  # at 2 Hz the U-joint binds first
    usage = (d[:, None, None] / d_k[None]) ** 2.0
    usage[..., 5] = 0.5  # moment_rms: never at 1 Hz...
    usage[:, 1, 5] = 2.0  # ...and beyond already at the smallest displacement at 2 Hz
    lims = LimitUsage(*(np.zeros((9, 2, 6)),) * 2, *(np.zeros((9, 2)),) * 6, np.zeros((9, 2, 6)), usage)
    s = EnvelopeScreen("x", d, d, f, lims)
    np.testing.assert_allclose(s.boundary("u_joint"), [0.02, 0.0025], rtol=1e-12)
    np.testing.assert_allclose(s.boundary("spherical_joint"), [0.003, 0.003], rtol=1e-12)
    assert s.boundary("stroke").tolist() == [math.inf, math.inf]
    assert s.boundary("moment_rms").tolist() == [math.inf, 0.0]
    cap, first = s.capability()
    assert cap[0] == pytest.approx(0.003) and LIMITS[first[0]] == "spherical_joint"
    assert cap[1] == 0.0 and LIMITS[first[1]] == "moment_rms"
    unused = LimitUsage(
        *(np.zeros((9, 2, 6)),) * 2, *(np.zeros((9, 2)),) * 6, np.zeros((9, 2, 6)), np.full((9, 2, 8), 0.1)
    )
    none = EnvelopeScreen("x", d, d, f, unused)
    cap, first = none.capability()
    assert cap.tolist() == [math.inf, math.inf] and first.tolist() == [-1, -1]


def test_the_screen_reports_leg_interference(design):
    """A layout whose legs of neighbouring pairs pass 47 mm apart mid-way, with 3 mm of clearance above its limit at
    the held pose, under a base translation in y: the screen's clearance is the minimum of Pinocchio's (coal) over
    the sampled motion, and its usage crosses 1 where the workspace's leg-clearance limit is first violated on the
    motion. (With the reference layout the closest legs are the pairs at their shared platform anchors, which a
    held platform keeps apart: the usage stays 0.)"""
    from hexapod_pin.sweeps.params import apply_design

    layout = {"anchors.base_radius": 0.546, "anchors.platform_radius": 0.320, "anchors.base_pair_angle": 0.473,
              "anchors.platform_pair_angle": 0.613, "anchors.height": 0.658}  # fmt: skip
    crossing = apply_design(design, layout)
    c_home = float(leg_clearances(crossing, held_pose(crossing)).clearance.min())
    assert c_home > 0.04
    crossing = crossing.replace(min_leg_clearance=c_home - 0.003)
    n, f = 16, 1.0
    disp = np.geomspace(0.01, 0.12, 12)
    screen = screen_envelope(crossing, "y", disp, [f], phases=n)
    theta = 2.0 * math.pi * np.arange(-n // 4, n // 4 + 1) / n
    base = np.zeros((theta.size, 6))
    held = np.broadcast_to(held_pose(crossing), base.shape)
    base[:, 1] = disp[-1] * np.sin(theta)
    pin = PinocchioClearance(crossing).clearances(held, base).clearance
    np.testing.assert_allclose(screen.limits.clearance_min[-1, 0], pin.min(axis=0), rtol=0, atol=1e-9)
    usage = screen.limits.usage[:, 0, LIMITS.index("leg_clearance")]
    assert usage.min() < 1.0 < usage.max()
    for i, a in enumerate(disp):
        base[:, 1] = a * np.sin(theta)
        clear = workspace_margins(crossing, held, base).leg_clearance
        assert (usage[i] <= 1.0) == bool(np.all(clear >= crossing.min_leg_clearance)), i
    ref = screen_envelope(design, "y", disp, [f], phases=n).limits.usage[..., LIMITS.index("leg_clearance")]
    assert np.all(ref == 0.0)


@pytest.fixture(scope="module")
def envelope_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("envelope") / "env"
    argv = ["--out", str(out), "--dofs", "z,beta", "--fine", "6x5", "--phases", "32", "--displacements", "40",
            "--frequencies", "5", "--rung", "3 + one-sample delay", "--serial", "--quiet"]  # fmt: skip
    assert main(argv) == 0
    return out, argv


def test_chart_command_writes_the_charts_and_the_answer(envelope_run):
    out, argv = envelope_run
    names = {p.name for p in out.iterdir()}
    assert names == {"envelope_z.png", "envelope_beta.png", "envelope.json", "envelope.md", "screen.npz",
                     "manifest.json"}  # fmt: skip
    assert (out / "envelope_z.png").stat().st_size > 10_000
    summary = json.loads((out / "envelope.json").read_text())
    for dof in ("z", "beta"):
        a = summary["answer"][dof]
        assert 1.0 < a["displacement_at_5Hz_mm"] < 120.0 and a["binding_at_5Hz"] in LIMITS
        assert len(summary["capability"][dof]["displacement_mm"]) == 5
    assert "| z |" in (out / "envelope.md").read_text()
    store = out.with_name("env.zarr")
    assert open_results(store)["done"].values.all()
    # redrawn from the store: nothing computed again
    assert main([*argv, "--no-run"]) == 0
    assert (open_results(store)["computed_run"].values == 1).all()


def test_closed_loop_agrees_with_the_screen_on_the_limits(envelope_run):
    out, _ = envelope_run
    summary = json.loads((out / "envelope.json").read_text())
    points = summary["closed_loop"]
    assert {p["dof"] for p in points} == {"z", "beta"}
    for p in points:
        (r,) = p["rungs"].values()
        assert not r["stopped"] and r["isolation_dB"] > 40.0
        assert r["binding"] == r["screen_binding"]
        for name in LIMITS:  # the platform is held to a fraction of a mm: the same motion, the same moments
            assert r["usage"][name] == pytest.approx(r["screen_usage"][name], abs=0.01, rel=0.01), (p["dof"], name)
    (a,) = summary["agreement"].values()
    assert a["runs"] == a["same_feasibility"] == a["same_binding"] == 2
    assert max(a["max_relative_difference"].values()) < 0.01


def test_bad_input(design, capsys, tmp_path):
    for dof in ("gamma", 5, True, None):
        with pytest.raises(InputError, match="dof"):
            screen_envelope(design, dof, [0.01], [1.0])
    for disp in ([-0.01], [], [math.nan], [[0.01]], [0.6]):
        with pytest.raises(InputError, match="displacement"):
            screen_envelope(design, "alpha", disp, [1.0])
    for freq in ([0.0], [], [math.inf]):
        with pytest.raises(InputError, match="frequency"):
            screen_envelope(design, "x", [0.01], freq)
    for phases in (4, 10, 2.0):
        with pytest.raises(InputError, match="phases"):
            screen_envelope(design, "x", [0.01], [1.0], phases=phases)
    with pytest.raises(InputError, match="model"):
        screen_envelope(design, "x", [0.01], [1.0], model=HexapodModel(HexapodDesign.default()))
    s = screen_envelope(design, "x", [0.01, 0.02], [1.0])
    with pytest.raises(InputError, match="limit"):
        s.boundary("torque")
    with pytest.raises(InputError, match="servo_moments"):
        motion_usage(design, np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(SweepSpecError, match=r"excitation.dof = 5"):
        prepare(SweepSpec.grid("envelope", {"excitation.dof": ["gamma"]}))
    with pytest.raises(SweepSpecError, match=r"excitation.displacement"):
        prepare(SweepSpec.grid("envelope", {"excitation.displacement": [0.0]}))
    for bad in (["--dofs", "gamma"], ["--fine", "1x5"], ["--rung", "nope"], ["--frequencies", "a,b"]):
        capsys.readouterr()
        assert main(["--out", str(tmp_path / "o"), "--screen-only", *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and bad[0] in err
    assert not (tmp_path / "o").exists()
