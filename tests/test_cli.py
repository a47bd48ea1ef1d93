"""The hexapod-pin command line, called through main(argv)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hexapod_pin import HexapodDesign, inverse_kinematics
from hexapod_pin.cli import main
from hexapod_pin.description.urdf import urdf_string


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


# ------------------------------------------------------------------ every failure: one line (issue 11, part 3)
def _one_error_line(capsys, *words: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hexapod-pin: error:"), err
    assert all(w in err[0] for w in words), err
    return err[0]


def test_ik_far_out_is_an_error_not_infinity(capsys):
    assert main(["ik", "1e200", "0", "0.76", "0", "0", "0"]) == 2
    out = capsys.readouterr()
    assert "Infinity" not in out.out and len(out.err.strip().splitlines()) == 1 and "beyond" in out.err


def test_workspace_resolution_too_large_is_refused_before_allocating(tmp_path, capsys):
    assert main(["workspace", "--resolution", "1000000", "-o", str(tmp_path / "w.png")]) == 2
    _one_error_line(capsys, "--resolution")
    assert main(["workspace", "--resolution", "1", "-o", str(tmp_path / "w.png")]) == 2
    _one_error_line(capsys, "--resolution")
    assert not (tmp_path / "w.png").exists()


def test_view_of_a_garbage_or_stale_result_is_one_line(tmp_path, capsys):
    (tmp_path / "garbage.npz").write_bytes(b"garbage")
    assert main(["view", "--no-wait", "--result", str(tmp_path / "garbage.npz")]) == 2
    out = capsys.readouterr()
    assert "meshcat" not in out.out  # refused before the viewer's server starts
    assert len(out.err.strip().splitlines()) == 1 and "garbage.npz" in out.err
    from hexapod_pin.studies.paper import StudyConfig, run_study, write_outputs

    run = tmp_path / "run"
    write_outputs(*run_study(StudyConfig(duration=0.05, clamp_until=0.02, settle=0.01)), run)
    (run / "deviation.png").write_bytes(b"edited")
    (run / "servo_moments.png").unlink()
    assert main(["view", "--no-wait", "--result", str(run)]) == 2
    _one_error_line(capsys, "deviation.png", "servo_moments.png", "missing", "stale")


def test_huge_integer_or_missing_design_file_is_one_line_everywhere(tmp_path, capsys):
    from hexapod_pin import save_design
    from hexapod_pin.__main__ import main as package_main
    from hexapod_pin.studies.command import main as studies_main

    good = save_design(HexapodDesign.default(), tmp_path / "good.toml").read_text()
    huge = tmp_path / "huge.toml"
    huge.write_text(good.replace("mass_kg = ", "mass_kg = " + "9" * 5000 + " # ", 1))
    for design in (huge, tmp_path / "missing.toml"):
        assert main(["ik", "0", "0", "0.76", "0", "0", "0", "--design", str(design)]) == 2
        _one_error_line(capsys)
        assert package_main(["--design", str(design), "--duration", "0"]) == 2
        _one_error_line(capsys)
        assert package_main([str(design), "--duration", "0"]) == 2
        _one_error_line(capsys)
        assert studies_main(["isolation", "--design", str(design), "--out", str(tmp_path / "o")]) == 2
        _one_error_line(capsys)


def test_usage_errors_are_one_line(capsys):
    assert main(["ik", "1", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0] and "--help" in err[0]


def test_a_closed_pipe_ends_quietly():
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hexapod_pin.cli", "ik", "0", "0", "0.76", "0", "0", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # the reader is gone before anything is written (``| head`` that already exited)
    err = proc.stderr.read().decode()
    assert proc.wait() == 141 and err == ""


def test_sweep_subcommand_runs_the_sweep_command_line(capsys, tmp_path):
    assert main(["sweep", "studies"]) == 0
    assert "isolation" in capsys.readouterr().out
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "s.zarr")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.toml" in err[0]


# ------------------------------------------------------------------ fk --all (issue 14)
def test_fk_all_lists_every_real_mode_with_its_flags(capsys):
    d = HexapodDesign.default()
    pose = np.array([0.02, -0.01, 0.76, 2.0, -1.0, 3.0])
    b = inverse_kinematics(d, np.r_[pose[:3], np.radians(pose[3:])]).b
    assert main(["fk", *(repr(float(x)) for x in b), "--all", "--deg", "--guess", *map(str, pose)]) == 0
    out = _json(capsys)
    assert out["complex_solutions"] == 28 and out["paths_to_infinity"] == 12 and "note" in out  # special design
    sols = out["solutions"]
    assert out["real_solutions"] == len(sols) >= 2 and out["sorted_by"] == "distance_from_guess_m"
    first = sols[0]
    assert first["distance_from_guess_m"] < 1e-9 and np.max(np.abs(np.array(first["pose_m_deg"]) - pose)) < 1e-6
    assert first["inside_workspace"] and first["in_stroke"] and first["in_joint_limits"] and first["well_conditioned"]
    dist = [s["distance_from_guess_m"] for s in sols]
    assert dist == sorted(dist) and dist[1] > 0.1
    assert {s["det_J_sign"] for s in sols} <= {-1, 1}
    for s in sols:  # every one a solution: the printed pose reproduces the legs (10 significant digits)
        p = np.array(s["pose_m_deg"])
        legs = inverse_kinematics(d, np.r_[p[:3], np.radians(p[3:])]).b
        assert np.max(np.abs(legs - b)) < 1e-8 and s["residual_m"] <= 1e-12


def test_fk_all_without_a_guess_and_with_no_real_solution(capsys):
    d = HexapodDesign.default()
    assert main(["fk", *(repr(float(x)) for x in d.home_leg_lengths), "--all"]) == 0
    out = _json(capsys)
    assert out["sorted_by"] == "z (descending)" and all("distance_from_guess_m" not in s for s in out["solutions"])
    z = [s["pose_m_rad"][2] for s in out["solutions"]]
    assert z == sorted(z, reverse=True) and max(z) == pytest.approx(d.home_pose[2], abs=1e-9)
    # legs that no pose has: an empty list, not an error (and no stroke refusal: --all is purely geometric)
    assert main(["fk", *["0.01"] * 6, "--all"]) == 0
    out = _json(capsys)
    assert out["real_solutions"] == 0 and out["solutions"] == []


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--allow-mode-change"], ("--allow-mode-change", "--all")),
        (["--guess", "0", "0", "nan", "0", "0", "0"], ("guess",)),
    ],
    ids=["allow-mode-change", "nan-guess"],
)
def test_fk_all_bad_input_is_one_line(capsys, extra, words):
    assert main(["fk", *["0.75"] * 6, "--all", *extra]) == 2
    _one_error_line(capsys, *words)


def test_fk_all_negative_leg_is_one_line(capsys):
    assert main(["fk", "0.75", "0.75", "0.75", "0.75", "0.75", "-0.1", "--all"]) == 2
    _one_error_line(capsys, "leg 5")


@pytest.mark.parametrize(
    "name", ["identify", "estimate", "frequency-response", "envelope", "robustness", "design-search"]
)
def test_the_commands_of_their_own_run_under_hexapod_pin(name, capsys, tmp_path):
    """``hexapod-pin NAME ...`` is ``python -m MODULE ...``: the same help, the same one-line usage error."""
    from hexapod_pin.cli import PASSTHROUGH

    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert f"python -m {PASSTHROUGH[name].removesuffix('.__main__')}" in out and "--out" in out
    assert main([name, "--out", str(tmp_path / "out"), "--no-such-option"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--no-such-option" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


_WARMED = """
import sys
from numba.core.registry import CPUDispatcher
from hexapod_pin import HexapodDesign
from hexapod_pin.__main__ import _short_study, _study_kernels_cached, _warm


def compiled():
    mods = [m for n, m in list(sys.modules.items()) if n.startswith("hexapod_pin")]
    return {(m.__name__, k, s) for m in mods for k, d in vars(m).items() if isinstance(d, CPUDispatcher)
            for s in d.signatures}


before = compiled()
_warm(None)
warmed = compiled()
assert _short_study(HexapodDesign.default(), 4.0) == 0
print(len(warmed - before), _study_kernels_cached(), sorted(map(str, compiled() - warmed)))
"""


def test_the_warming_process_compiles_every_kernel_of_the_short_study():
    """With an empty numba cache ``python -m hexapod_pin`` compiles its study's kernels in a second process that
    runs the study for ``WARM_DURATION`` s (``hexapod_pin.__main__``): the 4 s study needs no kernel (nor
    specialisation) more, and the cache then holds the kernels that tell whether to start that process."""
    out = subprocess.run([sys.executable, "-c", _WARMED], capture_output=True, text=True, check=True).stdout
    n, cached, missing = out.strip().splitlines()[-1].split(" ", 2)
    assert int(n) >= 10 and cached == "True" and missing.strip() == "[]"


def test_no_warming_process_when_turned_off(monkeypatch):
    from hexapod_pin.__main__ import _warming, _warming_wanted

    monkeypatch.setenv("HEXAPOD_PIN_WARM", "0")
    assert not _warming_wanted()
    with _warming(None, True) as wait:
        wait()  # nothing started: returns at once


def test_warming_waits_for_a_spare_core(monkeypatch):
    import hexapod_pin.__main__ as package_main

    monkeypatch.setattr(package_main.os, "getloadavg", lambda: (1.5, 1.0, 1.0))
    assert not package_main._spare_core(2) and package_main._spare_core(4)
