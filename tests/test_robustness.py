"""The Monte Carlo robustness study (issue 13, section 3): its error model, its agreement with run_study when every
error is zero, and its command on a small sample (the 200-sample figures come from the command itself)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexapod_pin import HexapodDesign
from hexapod_pin.studies.paper import run_study
from hexapod_pin.sweeps import SweepSpec, SweepSpecError, open_results, run_sweep
from hexapod_pin.sweeps.builtin import run_metrics, study_config
from hexapod_pin.sweeps.registry import CaseContext
from hexapod_pin.sweeps.robustness import DEFAULT_RUNG, main, perturbed_anchors, robustness
from hexapod_pin.sweeps.spec import design_hash

SHORT = {"robust.isolation_duration": 0.6, "robust.tracking_duration": 0.4}


def test_anchor_errors_are_seeded_and_sized():
    d = HexapodDesign.default()
    a, big = perturbed_anchors(d, 2e-4, seed=11)
    b, _ = perturbed_anchors(d, 2e-4, seed=11)
    c, _ = perturbed_anchors(d, 2e-4, seed=12)
    assert np.array_equal(a.base_anchors, b.base_anchors) and not np.array_equal(a.base_anchors, c.base_anchors)
    moved = np.concatenate([a.base_anchors - d.base_anchors, a.platform_anchors - d.platform_anchors])
    assert big == pytest.approx(np.abs(moved).max(), rel=0.0, abs=1e-15)  # rounding of the 0.5 m anchors
    # 36 draws of N(0, 0.2 mm): their spread is 0.2 mm within the chi distribution's 1 % quantiles (about +-30 %)
    assert 1.4e-4 < float(np.std(moved)) < 2.6e-4
    same, zero = perturbed_anchors(d, 0.0, seed=11)
    assert zero == 0.0 and np.array_equal(same.base_anchors, d.base_anchors)


def test_without_errors_a_case_is_run_study_on_its_rung_to_every_digit():
    """All errors zero: the case equals study 1 and study 2 of ``run_study`` on rung 4 with the same seed."""
    d = HexapodDesign.default()
    ctx = CaseContext(index=0, seed=5, design=d, design_hash=design_hash(d))
    out = robustness(dict(SHORT), ctx)
    for study, key in (("isolation", "isolation_dB_alpha"), ("tracking", "path_xy_rms_mm")):
        p = {"study.rung": DEFAULT_RUNG, "study.duration": SHORT[f"robust.{study}_duration"]}
        config = study_config(study, p, 5)
        assert config.sensors == "imu" and config.delay_samples == 1 and config.model == "reduced"
        result, run = run_study(config, d)
        assert out[key] == run_metrics(result, config, run)[key]
    assert out["anchor_error_max_m"] == 0.0


def test_a_payload_model_error_costs_isolation_in_z():
    """A 30 % heavy payload model leaves a standing gravity error: z isolates clearly worse than without it."""
    d = HexapodDesign.default()
    ctx = CaseContext(index=0, seed=5, design=d, design_hash=design_hash(d))
    p = {**SHORT, "study.rung": "3 + one-sample delay"}
    exact = robustness(p, ctx)["isolation_dB_z"]
    wrong = robustness({**p, "robust.payload_mass_error": 0.3}, ctx)["isolation_dB_z"]
    assert wrong < exact - 6.0, (exact, wrong)


@pytest.mark.parametrize(
    ("key", "value", "text"),
    [
        ("robust.anchor_tolerance", -1e-4, "must be >= 0"),
        ("robust.payload_mass_error", -1.0, "must be > -1"),
        ("robust.isolation_duration", 0.0, "must be > 0"),
    ],
)
def test_bad_settings_are_one_line_spec_errors(tmp_path, key, value, text):
    spec = SweepSpec.explicit("robustness", [{key: value}])
    with pytest.raises(SweepSpecError, match=text):
        run_sweep(spec, tmp_path / "bad.zarr", serial=True, progress=False)


def test_the_command_writes_its_store_table_and_plot_and_resumes(tmp_path, capsys):
    argv = ["--out", str(tmp_path), "--samples", "3", "--serial", "--quiet"]
    argv += ["--isolation-duration", "0.6", "--tracking-duration", "0.4"]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "robustness.json").read_text())
    assert (summary["cases"], summary["done"], summary["failed"]) == (3, 3, 0)
    ds = open_results(tmp_path / "robustness.zarr")
    alpha = np.sort(ds["isolation_dB_alpha"].values)
    s = summary["metrics"]["isolation_dB_alpha"]
    assert s["worst"] == alpha[0] and s["median"] == alpha[1] and s["n"] == 3
    assert s["p5"] == pytest.approx(np.percentile(alpha, 5.0), rel=1e-15)
    assert summary["metrics"]["path_xy_rms_mm"]["worst"] == float(ds["path_xy_rms_mm"].values.max())
    assert (tmp_path / "robustness.png").stat().st_size > 10_000
    assert "| isolation_dB_alpha |" in (tmp_path / "robustness.md").read_text()
    # The three draws differ in every error.
    assert len(set(ds["robust.payload_mass_error"].values.tolist())) == 3
    capsys.readouterr()
    assert main(argv) == 0  # rerun: nothing missing, the same table
    assert json.loads((tmp_path / "robustness.json").read_text()) == summary
    assert main(["--out", str(tmp_path), "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
