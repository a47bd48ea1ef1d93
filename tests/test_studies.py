"""Short versions of the paper's two studies, the ladder table and the transmissibility (full runs: commands)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hexapod_pin.studies.command import main
from hexapod_pin.studies.frequency_response import transmissibility
from hexapod_pin.studies.ladder import ladder_table
from hexapod_pin.studies.paper import PAPER, StudyConfig, run_study, write_outputs

#: A rigid (clamped) platform reproduces the base rotation exactly: the ratio is 1 up to round-off.
CLAMPED_TOL_DB = 1e-9


@pytest.fixture(scope="module")
def isolation_run():
    config = StudyConfig(study="isolation", duration=1.2, clamp_until=0.5, settle=0.2, model="reduced")
    return config, *run_study(config)


def test_short_isolation_study_beats_the_paper(isolation_run):
    config, result, metrics = isolation_run
    iso = metrics["isolation_dB"]
    print(
        f"\nshort study 1 (reduced model, 0.5 s clamped + 0.7 s): alpha {iso['alpha']:.1f}, beta {iso['beta']:.1f} dB"
    )
    assert iso["alpha"] > PAPER["isolation_dB_alpha_beta"][0] and iso["beta"] > PAPER["isolation_dB_alpha_beta"][0]
    assert "gamma" not in iso  # the base does not turn about gamma: no isolation figure, an induced motion
    assert metrics["induced_rms"]["gamma_deg"] >= 0.0
    assert not metrics["events"]
    assert result.controlled.sum() == round((config.duration - config.clamp_until) * config.rate) + 1
    clamped = ~result.controlled
    assert np.max(np.abs(result.leg_lengths[clamped] - result.leg_lengths[0])) < 1e-12  # legs really clamped


def test_outputs_are_written(isolation_run, tmp_path):
    _, result, metrics = isolation_run
    files = write_outputs(result, metrics, tmp_path, "test")
    names = {f.name for f in files}
    assert {"metrics.json", "data.npz", "deviation.png", "servo_moments.png"} <= names
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["isolation_dB"] == pytest.approx(metrics["isolation_dB"])


def test_short_tracking_study():
    config = StudyConfig(study="tracking", duration=0.8, circle_ramp=0.3, model="reduced", delay_samples=1)
    result, metrics = run_study(config)
    print(f"\nshort study 2: path max {metrics['path_xy_max_mm']:.4f} mm, rms {metrics['path_xy_rms_mm']:.4f} mm")
    assert metrics["path_xy_max_mm"] < PAPER["path_xy_max_mm"]
    assert metrics["path_xy_rms_mm"] < PAPER["path_xy_rms_mm"]
    assert metrics["rotation_max_deg"] < PAPER["rotation_max_deg"]
    r = np.hypot(result.reference[:, 0], result.reference[:, 1])
    assert np.max(np.abs(r - config.circle_radius)) < 1e-12


def test_cli_runs_a_study(tmp_path, capsys):
    assert main(["isolation", "--duration", "0.6", "--out", str(tmp_path), "--quiet", "--model", "full"]) == 0
    out = capsys.readouterr().out
    assert "isolation_dB" in out and (tmp_path / "metrics.json").exists()


def test_ladder_table_lists_the_paper_first():
    summary = {
        "paper": PAPER,
        "rungs": {"1 ideal": {"isolation": {"isolation_dB": {"alpha": 70.0, "beta": 71.0}}, "tracking": {}}},
        "numerical_floor": {"integration_error_rms": 1e-9, "smallest_motion_rms": 1e-6, "margin_dB": 60.0},
    }
    table = ladder_table(summary)
    lines = table.splitlines()
    assert lines[2].startswith("| paper") and "| 70.0 | 71.0 |" in lines[3]
    assert "60.0 dB below" in table


def test_transmissibility_clamped_is_rigid_and_control_isolates():
    res = transmissibility(period=0.5, settle=0.2, f_min=2.0, f_max=10.0, dofs=[4], jobs=1)
    clamped = 20 * np.log10(np.abs(res["clamped"]["beta"]))
    controlled = 20 * np.log10(np.abs(res["controlled"]["beta"]))
    print(f"\ntransmissibility beta 2-10 Hz: controlled {controlled.round(1)} dB")
    assert np.max(np.abs(clamped)) < CLAMPED_TOL_DB
    assert np.all(controlled < -20.0)
    assert np.all(np.diff(controlled) > 0)  # the residual grows with frequency (delay and hold)
    assert math.isclose(res["frequencies"][0], 2.0)


def test_a_study_stopped_on_a_limit_exits_1_and_says_where_and_why(tmp_path, capsys):
    # A PD bandwidth far beyond what 1 kHz sampling supports: the loop is unstable and a leg hits its stroke.
    argv = ["isolation", "--duration", "0.6", "--bandwidth", "400", "--out", str(tmp_path), "--quiet"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stopped early" in err[0] and "stroke" in err[0]
    m = json.loads((tmp_path / "metrics.json").read_text())
    stop = m["stopped"]
    assert m["completed"] is False and stop["limit"] == "stroke" and stop["error"] == "WorkspaceError"
    assert 0 <= stop["leg"] < 6 and 0.2 < stop["time_s"] < 0.6 and stop["requested_duration_s"] == 0.6
    assert m["simulated_time_s"] == stop["time_s"]
    assert m["real_time_factor"] == pytest.approx(stop["time_s"] / m["wall_time_s"])
    assert json.loads((tmp_path / "manifest.json").read_text())["status"] == "stopped"


def test_a_completed_study_reports_its_simulated_time(isolation_run):
    config, _, metrics = isolation_run
    assert metrics["completed"] is True and metrics["stopped"] is None
    assert metrics["simulated_time_s"] == pytest.approx(config.duration)
    assert metrics["real_time_factor"] == pytest.approx(metrics["simulated_time_s"] / metrics["wall_time_s"])


def test_the_ladders_recorded_commands_reproduce_its_runs():
    """Every rung's recorded command, through the study command's own parser and defaults, gives the ladder's
    configuration of that run (study 2's 10 s included: the command's default is 15 s). The legs' clamp applies to
    study 1 only, so it is not compared for study 2."""
    import dataclasses

    from hexapod_pin.studies.command import _config_from_args, build_parser
    from hexapod_pin.studies.ladder import RUNGS, _command, _configs

    for name, study, config in _configs(RUNGS, None, None):
        argv = _command(study, config).split()[3:]  # after "python -m hexapod_pin.studies"
        got = dataclasses.asdict(_config_from_args(build_parser().parse_args(argv), study))
        if study == "tracking":
            got.pop("clamp_until"), config.pop("clamp_until")
        assert got == config, (name, study, argv)
