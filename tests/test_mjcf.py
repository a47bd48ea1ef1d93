"""The MuJoCo model of a design (hexapod_pin.model.mjcf) against the Pinocchio model, and a smoke run of its benchmark.

MuJoCo is optional (``pip install hexapod_pin[mujoco]``): the whole module is skipped without it.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

mujoco = pytest.importorskip("mujoco")

from hexapod_pin import HexapodModel, InputError, inverse_dynamics, mass_matrix  # noqa: E402
from hexapod_pin.model import mjcf  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ("equality", "armature")
#: A pose away from home, inside the workspace: every joint is off its reference value.
OFF_HOME = np.array([0.03, -0.02, 0.04, 0.05, -0.04, 0.1])


@pytest.fixture(scope="module")
def mimic(design):
    return HexapodModel(design, spindle="mimic", moving_base=False)


def _forward(model, design, pose):
    data = mujoco.MjData(model)
    data.qpos[:] = mjcf.configuration(model, design, pose)
    mujoco.mj_forward(model, data)
    return data


@pytest.mark.parametrize("spindle", VARIANTS)
def test_compiles_with_the_expected_sizes_and_total_mass(design, spindle):
    model = mjcf.mujoco_model(design, spindle=spindle)
    legs = 4 if spindle == "equality" else 3  # u1, u2, slide (+ spindle)
    assert model.nv == 6 * legs + 6 and model.nq == model.nv + 1
    assert model.neq == 6 + (6 if spindle == "equality" else 0)
    total = float(np.sum(model.body_mass))
    assert abs(total - design.moving_mass) <= 1e-9 * design.moving_mass
    assert model.opt.gravity.tolist() == [0.0, 0.0, -9.80665]


def test_text_is_deterministic_and_arguments_are_checked(design):
    assert mjcf.mjcf_string(design) == mjcf.mjcf_string(design)
    for kw in ({"spindle": "mimic"}, {"integrator": "euler"}, {"timestep": 0.0}):
        with pytest.raises(InputError):
            mjcf.mjcf_string(design, **kw)


def test_stiff_and_default_settings(design):
    stiff = mjcf.settings(mjcf.mujoco_model(design, timestep=5e-4))
    assert stiff["solref"] == pytest.approx([1e-3, 1.0]) and stiff["solimp"][:2] == [0.9999, 0.9999]
    assert stiff["integrator"] == "mjINT_EULER" and stiff["timestep"] == 5e-4 and stiff["diagexact"]
    soft = mjcf.settings(mjcf.mujoco_model(design, stiff=False, integrator="implicitfast"))
    assert soft["solref"] == [0.02, 1.0] and soft["solimp"] == [0.9, 0.95, 0.001, 0.5, 2.0]
    assert soft["integrator"] == "mjINT_IMPLICITFAST" and not soft["diagexact"]


@pytest.mark.parametrize("spindle", VARIANTS)
def test_home_pose_is_qpos0_and_closes_the_loops(design, spindle):
    model = mjcf.mujoco_model(design, spindle=spindle)
    q = mjcf.configuration(model, design, design.home_pose)
    assert np.max(np.abs(q - model.qpos0)) < 1e-12
    data = _forward(model, design, design.home_pose)
    assert np.max(mjcf.closure_error(model, data)) <= 1e-9
    assert data.nefc == 18 + (6 if spindle == "equality" else 0)  # only the equality rows: no contacts, no limits
    assert np.max(np.abs(data.efc_pos)) <= 1e-9
    assert np.max(np.abs(mjcf.platform_pose(model, data.qpos) - design.home_pose)) < 1e-12


@pytest.mark.parametrize("spindle", VARIANTS)
@pytest.mark.parametrize("offset", [np.zeros(6), OFF_HOME])
def test_body_frames_match_pinocchio(design, mimic, spindle, offset):
    pose = design.home_pose + offset
    model = mjcf.mujoco_model(design, spindle=spindle)
    data = _forward(model, design, pose)
    assert np.max(mjcf.closure_error(model, data, kinematics=False)) <= 1e-9
    pm, pd = mimic.model, mimic.data
    pin.framesForwardKinematics(pm, pd, mimic.configuration(pose)[0])
    parts = ("support", "cylinder") + (("spindle",) if spindle == "equality" else ())
    names = [f"leg{i}_{p}" for i in range(6) for p in parts] + ["platform"]
    for name in names:
        T = pd.oMf[pm.getFrameId(name, pin.FrameType.BODY)]
        b = model.body(name).id
        assert np.max(np.abs(data.xpos[b] - T.translation)) <= 1e-9, name
        assert np.max(np.abs(data.xmat[b].reshape(3, 3) - T.rotation)) <= 1e-9, name
    tips, anchors = mjcf.site_ids(model)
    for i in range(6):
        for site, frame in ((tips[i], f"leg{i}_tip"), (anchors[i], f"leg{i}_anchor")):
            assert np.max(np.abs(data.site_xpos[site] - pd.oMf[pm.getFrameId(frame)].translation)) <= 1e-9, frame


def _platform_mass_matrix(model, data, design):
    """``S^T M S`` with ``v = S [t_dot; omega]`` (in {I}) and ``S`` in the null space of the equality rows."""
    nv = model.nv
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(model, data, M)
    tips, anchors = mjcf.site_ids(model)
    rows = []
    for i in range(6):
        jt, ja = np.zeros((3, nv)), np.zeros((3, nv))
        mujoco.mj_jacSite(model, data, jt, None, tips[i])
        mujoco.mj_jacSite(model, data, ja, None, anchors[i])
        rows.append(jt - ja)
    if mjcf.has_spindle(model):  # the screw: phi_dot - b_dot / P = 0
        for i in range(6):
            r = np.zeros((1, nv))
            r[0, model.joint(f"leg{i}_spindle").dofadr[0]] = 1.0
            r[0, model.joint(f"leg{i}_slide").dofadr[0]] = -1.0 / design.pitch
            rows.append(r)
    K = np.vstack(rows)
    pv = int(model.joint("platform_joint").dofadr[0])
    plat = np.arange(pv, pv + 6)
    legs = np.setdiff1d(np.arange(nv), plat)
    R = data.xmat[model.body("platform").id].reshape(3, 3)
    S = np.zeros((nv, 6))
    S[pv : pv + 3, :3] = np.eye(3)  # MuJoCo's free joint: linear velocity in the world frame,
    S[pv + 3 : pv + 6, 3:] = R.T  # angular velocity in the body frame
    S[legs] = -np.linalg.solve(K[:, legs], K[:, plat] @ S[plat])
    return S.T @ M @ S


@pytest.mark.parametrize("spindle", VARIANTS)
def test_platform_mass_matrix_matches_pinocchio(design, spindle):
    pose = design.home_pose + OFF_HOME
    model = mjcf.mujoco_model(design, spindle=spindle)
    data = _forward(model, design, pose)
    M_mj = _platform_mass_matrix(model, data, design)
    exact = HexapodModel(design, spindle="mimic" if spindle == "equality" else "armature", moving_base=False)
    M_pin = mass_matrix(exact, pose)[0]
    assert np.max(np.abs(M_mj - M_pin)) <= 1e-9 * np.max(np.abs(M_pin))


def test_statics_hold_the_home_pose(design):
    """The home statics (servo moments from hexapod_pin) keep MuJoCo's platform still, up to the soft constraints."""
    model = mjcf.mujoco_model(design, timestep=1e-3)
    data = _forward(model, design, design.home_pose)
    u0 = inverse_dynamics(design, design.home_pose, np.zeros(6), np.zeros(6)).servo_moments[0]
    data.qfrc_applied[:] = mjcf.servo_force(model, design, u0)
    for _ in range(100):
        mujoco.mj_step(model, data)
    assert np.max(mjcf.closure_error(model, data)) < 1e-7
    assert np.max(np.abs(mjcf.platform_pose(model, data.qpos) - design.home_pose)) < 1e-4


def test_moving_base_is_a_mocap_body_that_carries_the_legs(design):
    model = mjcf.mujoco_model(design, moving_base=True)
    assert model.body("base").mocapid[0] == 0 and model.nmocap == 1
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    mujoco.mj_kinematics(model, data)
    before = data.xpos[model.body("leg0_support").id].copy()
    data.mocap_pos[0] = [0.0, 0.0, 0.01]
    mujoco.mj_kinematics(model, data)
    assert np.allclose(data.xpos[model.body("leg0_support").id] - before, [0.0, 0.0, 0.01], atol=1e-12)


def test_plant_mujoco_benchmark_smoke(tmp_path):
    spec = importlib.util.spec_from_file_location("bench_plant_mujoco", ROOT / "benchmarks" / "bench_plant_mujoco.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    result = bench.main(["--quick", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "plant_mujoco.json").read_text())
    assert saved["runs"] == json.loads(json.dumps(result["runs"]))
    (run,) = result["runs"]
    assert all(v > 0 for v in run["step_time_us"].values())
    assert np.isfinite(run["step_ratio_ours_over_mujoco"]) and np.isfinite(run["closure_ratio_mujoco_over_ours"])
    acc = run["accuracy"]
    assert acc[bench.OURS]["closure_error_max_m"] < 1e-12  # the reduced formulation: round-off
    assert acc[bench.OURS_TREE]["closure_error_max_m"] < 1e-5  # the tree formulation: Baumgarte drift
    assert acc[bench.MAIN_MJ]["position_error_max_m"] < 1e-3
    assert run["mujoco_settings"][bench.MAIN_MJ]["solref"][0] == pytest.approx(2 * run["dt"])
    text = (tmp_path / "plant_mujoco.md").read_text()
    assert text.startswith("# Plant step against MuJoCo") and "## MuJoCo settings" in text


def test_model_name_is_escaped_or_refused():
    """Before: ``model_name`` went into the attribute unescaped (a quote gave ill-formed XML)."""
    import xml.etree.ElementTree as ET

    from hexapod_pin import HexapodDesign

    d = HexapodDesign.default()
    name = "a\"b'<c>&d\n"
    xml = mjcf.mjcf_string(d, model_name=name)
    assert ET.fromstring(xml).get("model") == name
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.nbody == mjcf.mujoco_model(d).nbody
    for bad in ("\x00", None):
        with pytest.raises(InputError, match="model_name"):
            mjcf.mjcf_string(d, model_name=bad)
