"""The hexapod-pin command line, called through main(argv)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexapod_pin import HexapodDesign, inverse_kinematics
from hexapod_pin.cli import main
from hexapod_pin.urdf import urdf_string


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_urdf_writes_the_generated_file(tmp_path, capsys):
    out = tmp_path / "h.urdf"
    assert main(["urdf", "-o", str(out)]) == 0
    assert out.read_text() == urdf_string(HexapodDesign.default())


def test_ik_and_fk_round_trip(capsys):
    d = HexapodDesign.default()
    pose = [0.02, -0.01, 0.76, 2.0, -1.0, 3.0]
    assert main(["ik", *map(str, pose), "--deg"]) == 0
    ik = _json(capsys)
    expected = inverse_kinematics(d, np.r_[pose[:3], np.radians(pose[3:])]).b
    assert np.max(np.abs(np.array(ik["leg_lengths_m"]) - expected)) < 1e-9  # printed with 10 significant digits
    assert ik["inside_workspace"] is True
    assert main(["fk", *map(str, ik["leg_lengths_m"]), "--deg"]) == 0
    fk = _json(capsys)
    assert np.max(np.abs(np.array(fk["pose_m_deg"]) - pose)) < 1e-6 and fk["iterations"] <= 8


def test_ik_check_fails_outside_the_workspace(capsys):
    assert main(["ik", "0", "0", "1.2", "0", "0", "0", "--check"]) == 1
    assert _json(capsys)["inside_workspace"] is False


@pytest.mark.parametrize("kind", ["position", "orientation"])
def test_workspace_plot(tmp_path, capsys, kind):
    out = tmp_path / f"{kind}.png"
    assert main(["workspace", "--kind", kind, "--resolution", "21", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000 and "grid points inside" in capsys.readouterr().out


def test_simulate_passes_study_options(tmp_path, capsys):
    assert main(["simulate", "isolation", "--duration", "0.6", "--out", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "metrics.json").exists() and "isolation_dB" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fk", "0.1", "0.1", "0.1", "0.1", "0.1", "0.1"], "stroke"),
        (["ik", "0", "0", "nan", "0", "0", "0"], "non-finite"),
        (["urdf", "--design", "/no/such/file.toml"], "cannot read"),
        (["fk", "0.7", "0.7", "0.7", "0.7", "0.7", "0.7", "--guess", "0", "0", "-0.6", "0", "0", "0"], "error"),
    ],
    ids=["stroke", "nan", "missing-design", "far-guess"],
)
def test_errors_print_one_line_and_exit_non_zero(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hexapod-pin: error:") and message in err[0]


def test_usage_errors_exit_non_zero(capsys):
    assert main(["ik", "1", "2"]) == 2
    assert main(["no-such-command"]) == 2
    assert main(["urdf", "--bogus"]) == 2
