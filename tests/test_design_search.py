"""The design search: the Pareto front against a brute-force oracle, the workspace grid against finer grids and
the workspace functions, the paired drive, the command end to end and its design files, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hexapod_pin import HexapodDesign, InputError, load_design
from hexapod_pin.cli import main as cli_main
from hexapod_pin.singularity import singularity_measures
from hexapod_pin.sweeps import SweepSpec, SweepSpecError, design_hash, open_results, run_sweep
from hexapod_pin.sweeps.builtin import closed_loop_run, run_metrics
from hexapod_pin.sweeps.design_search import (
    DEFAULT_RUN,
    OBJECTIVES,
    case_design,
    design_search,
    main,
    objectives,
    search_cases,
    write_outputs,
)
from hexapod_pin.sweeps.engine import prepare
from hexapod_pin.sweeps.params import apply_design
from hexapod_pin.sweeps.registry import CaseContext
from hexapod_pin.sweeps.search_metrics import (
    dominated_by,
    dominates,
    grid_workspace,
    paired_drive,
    pareto_front,
    workspace_box,
)
from hexapod_pin.workspace import position_workspace, smallest_margins, workspace_margins

ROOT = Path(__file__).resolve().parent.parent
#: The tests' short isolation run and coarse workspace grid.
QUICK = {"study.duration": 1.5, "search.cell": 0.02}


def _context(design):
    return CaseContext(0, 1, design, design_hash(design))


# ----------------------------------------------------------------------------------------------- Pareto front
def _oracle_front(v: np.ndarray) -> np.ndarray:
    n = len(v)
    ok = np.all(np.isfinite(v), axis=1)
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        if not ok[i]:
            continue
        out[i] = not any(ok[j] and all(v[j] >= v[i]) and any(v[j] > v[i]) for j in range(n) if j != i)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pareto_front_equals_the_brute_force_oracle(seed):
    rng = np.random.default_rng(seed)
    v = rng.integers(0, 6, (150, 4)).astype(float)  # many ties and repeated points
    v[rng.integers(0, 150, 5), rng.integers(0, 4, 5)] = np.nan
    expected = _oracle_front(v)
    for block in (2_000_000, 1000, 1):  # one block, several, one row at a time
        assert np.array_equal(pareto_front(v, block=block), expected)
    c = rng.normal(size=(300, 3))  # continuous: the front of a cloud
    assert np.array_equal(pareto_front(c), _oracle_front(c))
    ref = v[3]
    assert np.array_equal(dominates(v, ref), [all(r >= ref) and any(r > ref) for r in v])
    assert np.array_equal(dominated_by(v, ref), [all(ref >= r) and any(ref > r) for r in v])


def test_pareto_front_bad_input():
    for bad in (np.zeros(4), np.zeros((3, 0)), "abc"):
        with pytest.raises((InputError, ValueError)):
            pareto_front(bad)


# --------------------------------------------------------------------------------------------- the workspace
def test_the_box_holds_the_whole_workspace(design):
    """Every position inside the limits on a wide grid (1.4 m x 1.4 m x 1 m, 3 cm) lies in workspace_box, for
    the reference and a lopsided design."""
    other = apply_design(design, {"anchors.base_radius": 0.58, "anchors.platform_radius": 0.22,
                                  "anchors.base_pair_angle": 0.6, "anchors.height": 0.8})  # fmt: skip
    for d in (design, other):
        lo, hi = workspace_box(d)
        x, z = np.arange(-0.7, 0.7, 0.03), np.arange(0.2, 1.2, 0.03)
        P = np.stack(np.meshgrid(x, x, z, indexing="ij"), axis=-1).reshape(-1, 3)
        poses = np.concatenate([P, np.zeros_like(P)], axis=1)
        inside = smallest_margins(d, poses, np.zeros_like(poses)) >= -1e-9
        assert inside.sum() > 500
        assert np.all(P[inside] >= lo) and np.all(P[inside] <= hi)


def test_the_grid_volume_converges(design):
    """The 20 mm grid's volume and mean 1/cond against the 10 mm grid's: within 1 % and 0.1 % (the 10 mm grid is
    within 0.05 % of the 5 mm one; docs/sweeps.md)."""
    coarse, fine = grid_workspace(design, 0.02), grid_workspace(design, 0.01)
    assert coarse.volume == pytest.approx(fine.volume, rel=0.01)
    assert np.mean(coarse.inverse_condition) == pytest.approx(np.mean(fine.inverse_condition), rel=1e-3)
    assert 0.04 < fine.volume < 0.06 and fine.components == 1


def test_the_reference_metrics_by_direct_calls(design):
    """The study's workspace volume and mean 1/cond equal position_workspace's cells and singularity_measures'
    condition numbers on the same grid; its isolation and peak moment equal a direct closed_loop_run's."""
    out = design_search(QUICK, _context(design))
    g = grid_workspace(design, QUICK["search.cell"])
    m = position_workspace(design, *g.axes)
    assert g.components == 1 and np.array_equal(m.inside, g.region)
    assert out["workspace_volume_m3"] == m.inside.sum() * 0.02**3
    cond = singularity_measures(design, m.poses[m.inside]).condition_number
    assert out["inverse_condition_mean"] == pytest.approx(np.mean(1.0 / cond), rel=1e-12)
    assert out["home_condition_number"] == pytest.approx(2.9, abs=0.05)  # reference_design's docstring
    run = {**DEFAULT_RUN, "study.duration": QUICK["study.duration"]}
    direct = run_metrics(*closed_loop_run("isolation", run, _context(design)))
    assert out["isolation_dB"] == min(direct["isolation_dB_alpha"], direct["isolation_dB_beta"])
    assert out["servo_moment_peak_Nm"] == direct["servo_moment_peak_Nm"]
    shares = [out[f"boundary_share_{k}"] for k in ("stroke", "u_joint", "spherical_joint", "condition",
                                                     "leg_clearance")]  # fmt: skip
    assert sum(shares) == pytest.approx(1.0) and out["boundary_share_stroke"] > 0.5


def test_leg_interference_bounds_the_workspace_of_thick_legs(design):
    """At the home orientation the reference's stroke and spherical joints bind long before the legs meet. With a
    longer stroke (0.45-1.1 m) and wider joints (45 deg, 60 deg) the workspace reaches low where the legs lie
    flat; 95 mm legs instead of 70 mm then lose cells to the clearance limit, and every lost cell violates it
    (workspace_margins of the thick design); the shares of the limits that bound the workspace sum to 1."""
    wide = design.replace(leg_length_min=0.45, leg_length_max=1.1, u_joint_limit=math.radians(45.0),
                          spherical_joint_limit=math.radians(60.0))  # fmt: skip
    thick = wide.replace(leg_diameter=0.095)
    g0, g = grid_workspace(wide, 0.03), grid_workspace(thick, 0.03)
    assert g0.boundary_share[4] == 0.0 and g.boundary_share[4] > 0.1
    assert g.boundary_share.sum() == pytest.approx(1.0) and g.volume < g0.volume
    lost = g0.positions(g0.region & ~g.region)
    assert len(lost) > 100
    rep = workspace_margins(thick, np.concatenate([lost, np.zeros_like(lost)], axis=1))
    assert np.all(rep.leg_clearance.min(axis=1) < thick.min_leg_clearance)


# ------------------------------------------------------------------------------------------- the paired drive
def test_the_paired_drive(design):
    """The reference lead gives the reference design exactly; other leads keep the leg force ratings and the leg
    speed (up to 6000 rpm), with the rotor inertia in proportion to the torque."""
    assert design_hash(apply_design(design, paired_drive(0.032))) == design_hash(design)
    for lead in (0.01, 0.02, 0.04):
        d = apply_design(design, paired_drive(lead))
        assert d.motor_torque_continuous / d.pitch == pytest.approx(design.motor_torque_continuous / design.pitch)
        assert d.motor_torque_peak / d.pitch == pytest.approx(design.motor_torque_peak / design.pitch)
        speed = min(design.pitch * design.motor_speed_max, d.pitch * 6000 * math.pi / 30)
        assert d.pitch * d.motor_speed_max == pytest.approx(speed)
        rotor = (d.spindle_inertia - design.spindle_inertia) / (lead / 0.032 - 1.0)
        assert rotor == pytest.approx(1.7e-4)
    with pytest.raises(InputError, match="lead"):
        paired_drive(0.0)


def test_search_cases_start_with_the_reference():
    rows = search_cases(samples=5, seed=3)
    assert len(rows) == 6 and rows == search_cases(samples=5, seed=3)
    ref = apply_design(HexapodDesign.default(), rows[0])
    assert np.allclose(ref.base_anchors, HexapodDesign.default().base_anchors, rtol=0, atol=1e-12)
    assert len(search_cases(grid=2)) == 1 + 2**6


# ------------------------------------------------------------------------------------------ the command, end to end
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("search") / "out"
    argv = ["--out", str(out), "--samples", "3", "--serial", "--quiet", "--isolation-duration", "1.5",
            "--cell", "0.02"]  # fmt: skip
    assert main(argv) == 0
    return out, argv


def test_the_command_writes_every_output(tiny_run):
    out, argv = tiny_run
    assert {p.name for p in out.iterdir()} >= {"design_search.zarr", "design_search.json", "design_search.md",
                                               "design_search.png"}  # fmt: skip
    assert (out / "design_search.png").stat().st_size > 20_000
    s = json.loads((out / "design_search.json").read_text())
    ds = open_results(out / "design_search.zarr")
    assert s["cases"] == 4 and s["done"] == 4 and ds.attrs["hexapod_pin_version"]
    assert json.loads(ds.attrs["spec"])["study"] == "design_search" and "numpy" in s["versions"]
    v, ok = objectives(ds)
    assert s["front"] == np.flatnonzero(pareto_front(np.where(ok[:, None], v, np.nan))).tolist()
    assert s["reference"]["case"] == 0 and s["reference"]["metrics"]["workspace_volume_m3"] > 0.04
    # redrawn from the store alone: the same summary, nothing computed again
    before = (out / "design_search.json").read_text()
    assert main([*argv, "--no-run"]) == 0
    assert (out / "design_search.json").read_text() == before
    assert (open_results(out / "design_search.zarr")["computed_run"].values == 1).all()


def test_dominating_designs_are_saved_and_really_dominate(tmp_path, design):
    """Three designs with the command's settings: the reference, case 243 of docs/sweeps.md's search (seed 0,
    300 samples: the one that dominates the reference) and one whose platform legs touch at home (stored as a
    failing case with its error). The dominating one's file loads back and, computed again, dominates."""
    keys = ("anchors.base_radius", "anchors.platform_radius", "anchors.base_pair_angle",
            "anchors.platform_pair_angle", "anchors.height")  # fmt: skip
    rows = search_cases(samples=300, seed=0)
    touching = {**dict(zip(keys, (0.5, 0.2, 0.35, 0.17, 0.75), strict=True)), **paired_drive(0.032)}
    spec = SweepSpec.explicit("design_search", [rows[0], rows[243], touching], fixed=DEFAULT_RUN)
    run_sweep(spec, tmp_path / "s.zarr", serial=True, progress=False)
    ds = open_results(tmp_path / "s.zarr")
    assert str(ds["error"].values[2]).startswith("LegInterferenceError")
    summary = write_outputs(tmp_path / "s.zarr", tmp_path)
    assert [r["case"] for r in summary["dominating"]] == [1] and summary["failures"] == {"LegInterferenceError": 1}
    loaded = load_design(tmp_path / summary["dominating"][0]["file"])
    assert design_hash(loaded) == design_hash(case_design(ds, 1))
    again = design_search({}, _context(loaded))
    signs = np.array(list(OBJECTIVES.values()))
    new = np.array([again[k] for k in OBJECTIVES]) * signs
    old = np.array([summary["reference"]["metrics"][k] for k in OBJECTIVES]) * signs
    assert dominates(new[None], old)[0]
    saved = load_design(ROOT / "docs" / "designs" / "design_search_243.toml")  # the file docs/sweeps.md names
    assert design_hash(saved) == design_hash(loaded)


# ------------------------------------------------------------------------------------------------- bad input
def test_bad_input_is_one_line(capsys, tmp_path):
    out = str(tmp_path / "o")
    for bad in (["--samples", "-1"], ["--grid", "9"], ["--cell", "0"], ["--isolation-duration", "nan"],
                ["--samples", "2", "--grid", "2"], ["--rung", "nope"]):  # fmt: skip
        capsys.readouterr()
        assert main(["--out", out, "--serial", "--quiet", *bad]) == 2, bad
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and (bad[0] in err or "rung" in err), err
    assert not (tmp_path / "o").exists()
    with pytest.raises(SweepSpecError, match=r"search\.cell"):
        prepare(SweepSpec.explicit("design_search", [{"search.cell": -0.01}]))
    with pytest.raises(InputError, match="cell"):
        grid_workspace(HexapodDesign.default(), 0.0)


def test_hexapod_pin_design_search_is_the_command(capsys):
    assert cli_main(["design-search", "--help"]) == 0
    assert "python -m hexapod_pin.sweeps.design_search" in capsys.readouterr().out
