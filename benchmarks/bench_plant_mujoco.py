"""Plant step against MuJoCo's mj_step on the equivalent model: time per step, trajectory accuracy, loop closure.

Run: ``python benchmarks/bench_plant_mujoco.py [--dt 1e-3 2.5e-4] [--duration 3] [--repeats 7] [--quick]
[--out benchmarks/results]``. Needs MuJoCo (``pip install hexapod_pin[mujoco]``). Writes ``plant_mujoco.json`` and
``plant_mujoco.md`` (machine and package versions included).

Our plant (exact helical spindle model, fixed base at rest) in both formulations of its constrained dynamics:
the default ``formulation="reduced"`` (the loop closures solved exactly in closed form at every evaluation: a
compiled tree state, one ``pin.crba``, one ``pin.rnea`` and the compiled platform rates) and
``formulation="tree"`` (the tree's Baumgarte-stabilised KKT solve), against ``mujoco.mj_step`` on
:func:`hexapod_pin.model.mjcf.mujoco_model` with the same ``dt`` (stiff: ``solref = 2 dt``, critically damped, maximum
impedance; and MuJoCo's defaults).

(a) Step time, side by side in the same process: ``Plant(design, dt, integrator="euler").step(q, v, t, u, base)``
    (reduced, semi-implicit Euler: the row of the issue's targets, at most 1.5 times ``mj_step`` with MuJoCo's
    semi-implicit Euler, with a loop-closure error at least 10 times smaller than MuJoCo's), the same with RK4 (four
    evaluations; for information), the tree formulation with Euler and its default Baumgarte gains, and
    ``pin.constraintDynamics`` + ``pin.integrate`` on the fixed-base helical model with the same gains (the tree
    formulation's dynamics in one C++ call). Medians of interleaved repeats (each the mean over ``--steps``
    consecutive steps holding the home statics), so that load changes on a busy machine hit all rows alike. A
    per-piece timing of one reduced Euler step and a cProfile summary of reduced ``Plant.step`` calls show where
    its time goes.
(b) Accuracy over one trajectory from the home pose at rest, gravity on, against the exact reduced model: the
    platform-coordinate forward dynamics (:func:`hexapod_pin.forward_dynamics`, a 6-DOF ODE) integrated by
    scipy's DOP853 at ``rtol = 1e-11``. The open-loop hexapod is unstable about its statics (real eigenvalues up
    to about 4.5 1/s for the reference design: an error grows about 7e5-fold in 3 s), so the servo moments hold
    the home statics through a leg spring-damper, plus a sinusoidal perturbation:

        u_i = u0_i + A sin(2 pi f t + i pi / 3) - P (k (b_i - b0_i) + c b_dot_i)

    Every simulator evaluates ``u`` from its own state at the start of each step and holds it over the step:
    that is exactly how semi-implicit Euler treats any state-dependent force, so the discrete runs integrate the
    same continuous closed-loop ODE as the reference. Reported: platform position and orientation error against
    the reference over time, and the loop-closure error (MuJoCo: distance between the connected sites; ours:
    ``HexapodModel.closure_error``), plus, for MuJoCo's equality spindle, the violation of the screw equality
    as a stroke error ``|P (phi - phi0) - (b - b0)|``. Our plant runs with Euler in the reduced formulation and in
    the tree formulation, with its default Baumgarte gains and with gains at the step limit
    (``sqrt(Kp) dt = 0.5``, ``Kd = 2 sqrt(Kp)``; MuJoCo's stiff ``solref = 2 dt`` is about that pole).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import platform
import pstats
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy
from scipy.integrate import solve_ivp

import hexapod_pin
from hexapod_pin import FixedPose, HexapodDesign, HexapodModel, Plant, forward_dynamics, inverse_dynamics
from hexapod_pin._kernels.plant_step import RK_X, rk_begin, rk_end, rk_rates, tree_state_rk
from hexapod_pin.atomic_io import atomic_write, json_text
from hexapod_pin.kinematics.inverse import inverse_kinematics
from hexapod_pin.model import mjcf
from hexapod_pin.rotations import omega_to_angle_rates, rotation_matrix
from hexapod_pin.simulation.plant import MAX_BAUMGARTE_STEP

#: Leg spring-damper of the accuracy trajectory: about 3 Hz and 10 % damping with ~30 kg per leg.
LEG_STIFFNESS = 1.0e4  # [N/m]
LEG_DAMPING = 1.0e2  # [N s/m]
#: Sinusoidal servo-moment perturbation: amplitude [N m] and frequency [Hz]; leg i is shifted by i pi / 3.
PERTURBATION = 0.3
FREQUENCY = 1.5
#: The issue's targets (the reduced Euler step against MAIN_MJ's mj_step).
TARGET_STEP_RATIO = 1.5  # ours / MuJoCo, at most
TARGET_CLOSURE_RATIO = 10.0  # MuJoCo / ours, at least
RECORD_PERIOD = 0.01  # [s]

MUJOCO_CASES = (
    {"name": "mujoco equality Euler stiff", "spindle": "equality", "integrator": "Euler", "stiff": True},
    {"name": "mujoco armature Euler stiff", "spindle": "armature", "integrator": "Euler", "stiff": True},
    {"name": "mujoco equality discrete stiff", "spindle": "equality", "integrator": "discrete", "stiff": True},
    {"name": "mujoco equality Euler defaults", "spindle": "equality", "integrator": "Euler", "stiff": False},
)


class Excitation:
    """The servo-moment law of the accuracy trajectory (see the module docstring)."""

    def __init__(self, design: HexapodDesign) -> None:
        self.design = design
        self.u0 = inverse_dynamics(design, design.home_pose, np.zeros(6), np.zeros(6)).servo_moments[0]
        self.b0 = design.home_leg_lengths.copy()
        self.phase = np.arange(6) * math.pi / 3.0

    def __call__(self, t: float, b: np.ndarray, b_dot: np.ndarray) -> np.ndarray:
        P = self.design.pitch
        pert = PERTURBATION * np.sin(2.0 * math.pi * FREQUENCY * t + self.phase)
        return self.u0 + pert - P * (LEG_STIFFNESS * (b - self.b0) + LEG_DAMPING * b_dot)


# ---------------------------------------------------------------------- reference
def reference(design: HexapodDesign, spindle: str, duration: float, exc: Excitation, rtol: float = 1e-11):
    """Dense solution of the exact reduced model (platform coordinates) and its number of evaluations and time."""
    hm = HexapodModel(design, spindle=spindle, moving_base=False)
    count = [0]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        count[0] += 1
        p, V = x[:6], x[6:]
        legs = inverse_kinematics(design, p)
        u = exc(t, legs.b, legs.J_p @ V)
        a = forward_dynamics(hm, p, V, u, check_workspace=False)[0]
        return np.concatenate([V[:3], omega_to_angle_rates(p[3:], V[3:]), a])

    t0 = time.perf_counter()
    x0 = np.concatenate([design.home_pose, np.zeros(6)])
    sol = solve_ivp(rhs, (0.0, duration), x0, method="DOP853", rtol=rtol, atol=rtol * 1e-2, dense_output=True)
    if sol.status != 0:
        raise RuntimeError(f"reference integration failed: {sol.message}")
    return sol, count[0], time.perf_counter() - t0


# ---------------------------------------------------------------------- simulators
def run_plant(
    design: HexapodDesign,
    dt: float,
    duration: float,
    exc: Excitation,
    *,
    formulation: str = "reduced",
    baumgarte: tuple[float, float] | None = None,
) -> dict:
    """Our plant, semi-implicit Euler: recorded times, poses and closure errors.

    Args:
        formulation: the plant's ``"reduced"`` or ``"tree"`` formulation.
        baumgarte: the tree formulation's ``(Kp, Kd)``; ``None`` for its default.
    """
    plant = Plant(design, dt=dt, integrator="euler", formulation=formulation, baumgarte=baumgarte)
    base = FixedPose(np.zeros(6))
    plant.prepare_base(base, duration)
    q, v = plant.initial_state(design.home_pose, np.zeros(6), base, 0.0)
    n = round(duration / dt)
    every = max(1, round(RECORD_PERIOD / dt))
    stroke_v = plant.model.leg_v[:, 2]
    scale = plant.model.stroke_scale
    ts, poses, qs = [], [], []
    t0 = time.perf_counter()
    for k in range(n + 1):
        if k % every == 0 or k == n:
            ts.append(k * dt)
            poses.append(plant.platform_state(q, v)[0])
            qs.append(q.copy())
        if k == n:
            break
        u = exc(k * dt, plant.leg_lengths(q), v[stroke_v] / scale)
        q, v, _ = plant.step(q, v, k * dt, u, base)
    wall = time.perf_counter() - t0
    closure = np.max(plant.model.closure_error(np.array(qs)), axis=1)
    return {"t": np.array(ts), "pose": np.array(poses), "closure": closure, "wall_s": wall}


def run_mujoco(design: HexapodDesign, case: dict, dt: float, duration: float, exc: Excitation) -> dict:
    import mujoco

    model = mjcf.mujoco_model(
        design, spindle=case["spindle"], integrator=case["integrator"], stiff=case["stiff"], timestep=dt
    )
    data = mujoco.MjData(model)
    data.qpos[:] = mjcf.configuration(model, design, design.home_pose)
    mujoco.mj_forward(model, data)
    slide_q = [int(model.joint(f"leg{i}_slide").qposadr[0]) for i in range(6)]
    slide_v = [int(model.joint(f"leg{i}_slide").dofadr[0]) for i in range(6)]
    dofs, gain = mjcf.servo_map(model, design)
    n = round(duration / dt)
    every = max(1, round(RECORD_PERIOD / dt))
    ts, qs = [], []
    t0 = time.perf_counter()
    for k in range(n + 1):
        if k % every == 0 or k == n:
            ts.append(k * dt)
            qs.append(data.qpos.copy())
        if k == n:
            break
        data.qfrc_applied[dofs] = gain * exc(k * dt, data.qpos[slide_q], data.qvel[slide_v])
        mujoco.mj_step(model, data)
    wall = time.perf_counter() - t0
    scratch = mujoco.MjData(model)
    closure, screw, poses = [], [], []
    for q in qs:
        scratch.qpos[:] = q
        closure.append(float(np.max(mjcf.closure_error(model, scratch))))
        poses.append(mjcf.platform_pose(model, q))
        if case["spindle"] == "equality":
            phi = np.array([q[model.joint(f"leg{i}_spindle").qposadr[0]] for i in range(6)])
            phi0 = np.array([model.qpos0[model.joint(f"leg{i}_spindle").qposadr[0]] for i in range(6)])
            b, b0 = q[slide_q], model.qpos0[slide_q]
            screw.append(float(np.max(np.abs(design.pitch * (phi - phi0) - (b - b0)))))
    out = {"t": np.array(ts), "pose": np.array(poses), "closure": np.array(closure), "wall_s": wall}
    out["screw"] = np.array(screw) if screw else None
    out["settings"] = mjcf.settings(model)
    return out


def pose_errors(t: np.ndarray, pose: np.ndarray, sol) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and orientation [rad] errors against the dense reference at the recorded times."""
    ref = sol.sol(t)[:6].T
    dp = np.linalg.norm(pose[:, :3] - ref[:, :3], axis=1)
    R, R_ref = rotation_matrix(pose[:, 3:]), rotation_matrix(ref[:, 3:])
    da = np.array([np.linalg.norm(pin.log3(Rr.T @ Ri)) for Ri, Rr in zip(R, R_ref, strict=True)])
    return dp, da


def summary(t: np.ndarray, dp: np.ndarray, da: np.ndarray, closure: np.ndarray) -> dict:
    marks = sorted({float(x) for x in (0.5, 1.0, 2.0, t[-1]) if x <= t[-1] + 1e-12})
    idx = [int(np.argmin(np.abs(t - m))) for m in marks]
    return {
        "position_error_max_m": float(np.max(dp)),
        "position_error_rms_m": float(np.sqrt(np.mean(dp**2))),
        "orientation_error_max_rad": float(np.max(da)),
        "closure_error_max_m": float(np.max(closure)),
        "closure_error_rms_m": float(np.sqrt(np.mean(closure**2))),
        "over_time": [
            {"t": float(t[i]), "position_error_m": float(dp[i]), "orientation_error_rad": float(da[i])} for i in idx
        ],
    }


# ---------------------------------------------------------------------- timing
def interleaved_step_times(steppers: dict, steps: int, repeats: int) -> dict:
    """Median time per step [s] of each stepper; the repeats are interleaved, so that a load change on a busy
    machine affects all of them alike and their ratios stay meaningful."""
    for f in steppers.values():
        f(steps)  # warm up
    times: dict = {k: [] for k in steppers}
    for _ in range(repeats):
        for name, f in steppers.items():
            t = time.perf_counter()
            f(steps)
            times[name].append((time.perf_counter() - t) / steps)
    return {k: float(np.median(v)) for k, v in times.items()}


#: Step-time rows of our plant: name -> (integrator, formulation).
STEP_REDUCED = "Plant.step euler (reduced)"
PLANT_ROWS = {
    STEP_REDUCED: ("euler", "reduced"),
    "Plant.step rk4 (reduced)": ("rk4", "reduced"),
    "Plant.step euler (tree)": ("euler", "tree"),
}
CONSTRAINT_DYNAMICS = "pin.constraintDynamics + integrate (fixed base)"


def plant_stepper(plant: Plant, steps: int, repeats: int, u0: np.ndarray):
    """``f(n)`` advancing ``plant`` by ``n`` steps from the home statics, on its tabulated base grid."""
    dt = plant.dt
    base = FixedPose(np.zeros(6))
    duration = dt * steps * (repeats + 2)
    plant.prepare_base(base, duration)
    q0, v0 = plant.initial_state(plant.design.home_pose, np.zeros(6), base, 0.0)
    state = [q0, v0, 0.0]

    def f(n: int) -> None:
        q, v, t = state
        if t + n * dt > duration:  # stay on the tabulated base grid
            t = 0.0
        for _ in range(n):
            q, v, _ = plant.step(q, v, t, u0, base)
            t += dt
        state[:] = [q, v, t]

    return f


def steppers(design: HexapodDesign, dt: float, steps: int, repeats: int, exc: Excitation) -> dict:
    """Functions ``f(n)`` advancing each simulator by ``n`` steps, holding the home statics."""
    import mujoco

    u0 = exc.u0
    out = {
        name: plant_stepper(Plant(design, dt=dt, integrator=integrator, formulation=formulation), steps, repeats, u0)
        for name, (integrator, formulation) in PLANT_ROWS.items()
    }

    # Pinocchio's constraintDynamics on the fixed-base helical model, with the tree formulation's default
    # Baumgarte gains: the same dynamics (it matches constrained_dynamics to ~1e-11) through one C++ call.
    fb = HexapodModel(design, spindle="helical", moving_base=False)
    kp, kd = Plant(design, dt=dt, formulation="tree").baumgarte
    for cm in fb.constraint_models:
        cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(kp, kd))
    pin.initConstraintDynamics(fb.model, fb.data, fb.constraint_models, fb.constraint_datas)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)
    tau_fb = fb.servo_torque_checked(u0)
    fb_state = [fb.configuration(design.home_pose)[0], np.zeros(fb.nv)]

    def ours_cd(n: int) -> None:
        q, v = fb_state
        m, d, cms, cds = fb.model, fb.data, fb.constraint_models, fb.constraint_datas
        for _ in range(n):
            a = pin.constraintDynamics(m, d, q, v, tau_fb, cms, cds, prox)
            v = v + dt * a
            q = pin.integrate(m, q, v * dt)
        fb_state[:] = [q, v]

    out[CONSTRAINT_DYNAMICS] = ours_cd
    for case in MUJOCO_CASES:
        model = mjcf.mujoco_model(
            design, spindle=case["spindle"], integrator=case["integrator"], stiff=case["stiff"], timestep=dt
        )
        data = mujoco.MjData(model)
        data.qpos[:] = mjcf.configuration(model, design, design.home_pose)
        data.qfrc_applied[:] = mjcf.servo_force(model, design, u0)

        def mj(n: int, model=model, data=data) -> None:
            for _ in range(n):
                mujoco.mj_step(model, data)

        out[f"{case['name']} mj_step"] = mj
    return out


def _calls(g):
    """``f(n)`` calling ``g()`` ``n`` times."""

    def f(n: int) -> None:
        for _ in range(n):
            g()

    return f


def breakdown(design: HexapodDesign, dt: float, exc: Excitation, calls: int, repeats: int, profile: dict) -> dict:
    """Time [us] of each piece of a reduced semi-implicit Euler ``Plant.step`` at the home statics, and of the tree
    formulation's ``constrained_dynamics`` for comparison (interleaved medians of ``calls`` calls).

    cProfile charges Pinocchio's Boost.Python calls to their Python caller, so this times them one by one. The
    calls per step come from ``profile`` (:func:`profile_plant`: one ``crba`` and one ``rnea`` per ``rk_rates``).
    Returns the rows ``{piece, calls_per_step, us}`` and their sum over the reduced step's pieces [us].
    """
    base = FixedPose(np.zeros(6))
    # The pieces on their own plant's buffers, at the state of one step (all base rows are equal: fixed base).
    plant = Plant(design, dt=dt, integrator="euler")
    plant.prepare_base(base, 1.0)
    q, v = plant.initial_state(design.home_pose, np.zeros(6), base, 0.0)
    plant.step(q, v, 0.0, exc.u0, base)
    red = plant.reduced
    st, rk, cf, ci = red.state, red.rk, red.cf, red.ci
    m, d = plant.model.model, plant.model.data
    row = plant._base_at(base, 0.0)
    tree_state_rk(rk, RK_X, row, cf, ci, st.ws)
    M_t = pin.crba(m, d, st.q, pin.Convention.LOCAL)
    h = pin.rnea(m, d, st.q, st.v, st.a)
    rk_scratch = rk.copy()  # rk_end advances its buffer: time it on a copy
    ws_scratch = st.ws.copy()

    tree = Plant(design, dt=dt, integrator="euler", formulation="tree")
    tq, tv = tree.initial_state(design.home_pose, np.zeros(6), base, 0.0)
    tau = tree.model.servo_torque_checked(exc.u0)
    zero = np.zeros(6)
    pieces = {  # name -> (the profiled function whose calls per step count it, or None; f(n))
        "Plant._base_at (base row from the table)": ("_base_at", _calls(lambda: plant._base_at(base, 0.0))),
        "tree_state_rk (compiled tree state)": (
            "tree_state_rk",
            _calls(lambda: tree_state_rk(rk, RK_X, row, cf, ci, st.ws)),
        ),
        "pin.crba (local convention)": ("rk_rates", _calls(lambda: pin.crba(m, d, st.q, pin.Convention.LOCAL))),
        "pin.rnea": ("rk_rates", _calls(lambda: pin.rnea(m, d, st.q, st.v, st.a))),
        "rk_rates (compiled platform acceleration and rates)": (
            "rk_rates",
            _calls(lambda: rk_rates(rk, 0, -1.0, M_t, h, row, row, cf, ci, st.ws)),
        ),
        "rk_begin (compiled: servo forces, first stage state)": (
            "rk_begin",
            _calls(lambda: rk_begin(rk_scratch, exc.u0, red.pitch)),
        ),
        "rk_end (compiled Euler update, the end state's tree state and its checks)": (
            "rk_end",
            _calls(lambda: rk_end(rk_scratch, dt, False, row, cf, ci, ws_scratch, red.limits)),
        ),
        STEP_REDUCED: (None, plant_stepper(Plant(design, dt=dt, integrator="euler"), calls, repeats, exc.u0)),
        "tree: HexapodModel.constrained_dynamics (KKT)": (
            None,
            _calls(lambda: tree.model.constrained_dynamics(tq, tv, tau, zero, tree.baumgarte)),
        ),
    }
    times = interleaved_step_times({k: f for k, (_, f) in pieces.items()}, calls, repeats)
    counts = profile["calls_per_step"]
    rows = []
    for name, (counted_as, _) in pieces.items():
        n = sum(c for fn, c in counts.items() if fn.endswith(f"({counted_as})")) if counted_as else None
        rows.append({"piece": name, "calls_per_step": n, "us": 1e6 * times[name]})
    pieces_sum = sum(r["us"] * r["calls_per_step"] for r in rows if r["calls_per_step"])
    return {"nv": plant.model.nv, "rows": rows, "reduced_step_pieces_sum_us": pieces_sum}


def profile_plant(design: HexapodDesign, dt: float, steps: int, exc: Excitation, top: int = 12) -> dict:
    """cProfile of ``steps`` consecutive reduced semi-implicit Euler ``Plant.step`` calls: the top self times, the
    calls per step of every function, and the cumulative time per step of those of
    :mod:`hexapod_pin.simulation.closed_loop`."""
    plant = Plant(design, dt=dt, integrator="euler")
    base = FixedPose(np.zeros(6))
    plant.prepare_base(base, dt * (steps + 2))
    q, v = plant.initial_state(design.home_pose, np.zeros(6), base, 0.0)
    q, v, _ = plant.step(q, v, 0.0, exc.u0, base)
    prof = cProfile.Profile()
    prof.enable()
    for k in range(1, steps + 1):
        q, v, _ = plant.step(q, v, k * dt, exc.u0, base)
    prof.disable()
    st = pstats.Stats(prof, stream=io.StringIO())
    total = sum(v[2] for v in st.stats.values())
    rows = []
    for (file, line, fn), (_, nc, tt, ct, _) in st.stats.items():
        short = f"{Path(file).name}:{line}({fn})" if line else fn
        rows.append(
            {
                "function": short,
                "calls_per_step": nc / steps,
                "self_us_per_step": 1e6 * tt / steps,
                "cumulative_us_per_step": 1e6 * ct / steps,
                "self_percent": 100.0 * tt / total,
            }
        )
    rows.sort(key=lambda r: -r["self_us_per_step"])
    ours = sorted(
        (r for r in rows if r["function"].startswith("simulation.py:")), key=lambda r: -r["cumulative_us_per_step"]
    )
    return {
        "steps": steps,
        "total_us_per_step": 1e6 * total / steps,
        "top_self": rows[:top],
        "cumulative_us_per_step": {r["function"]: r["cumulative_us_per_step"] for r in ours},
        "calls_per_step": {r["function"]: r["calls_per_step"] for r in rows},
    }


# ---------------------------------------------------------------------- main
OURS = "ours Plant euler (reduced)"
OURS_TREE = "ours Plant euler (tree)"
OURS_STIFF = "ours Plant euler (tree), Baumgarte at the step limit"
MAIN_MJ = MUJOCO_CASES[0]["name"]


def accuracy(design: HexapodDesign, dt: float, duration: float, exc: Excitation, refs: dict) -> tuple[dict, dict]:
    """Accuracy rows of our plant's variants and of the MuJoCo cases at one step; and MuJoCo's settings."""
    sims, settings = {}, {}
    w = MAX_BAUMGARTE_STEP / dt
    variants = {
        OURS: {},
        OURS_TREE: {"formulation": "tree"},
        OURS_STIFF: {"formulation": "tree", "baumgarte": (w * w, 2.0 * w)},
    }
    for name, kw in variants.items():
        r = run_plant(design, dt, duration, exc, **kw)
        s = summary(r["t"], *pose_errors(r["t"], r["pose"], refs["mimic"]), r["closure"])
        s["wall_s"] = r["wall_s"]
        if "baumgarte" in kw:
            s["baumgarte"] = list(kw["baumgarte"])
        sims[name] = s
    for case in MUJOCO_CASES:
        r = run_mujoco(design, case, dt, duration, exc)
        s = summary(r["t"], *pose_errors(r["t"], r["pose"], refs["mimic"]), r["closure"])
        s["wall_s"] = r["wall_s"]
        if case["spindle"] == "armature":  # the same run against its own (armature) model: integration error only
            dp_a, da_a = pose_errors(r["t"], r["pose"], refs["armature"])
            s["against_armature_model"] = {
                "position_error_max_m": float(np.max(dp_a)),
                "orientation_error_max_rad": float(np.max(da_a)),
            }
        if r["screw"] is not None:
            s["screw_equality_error_max_m"] = float(np.max(r["screw"]))
        sims[case["name"]] = s
        settings[case["name"]] = r["settings"]
    return sims, settings


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, nargs="+", default=[1e-3, 2.5e-4], help="steps [s]")
    ap.add_argument("--duration", type=float, default=3.0, help="accuracy trajectory [s]")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=500, help="steps per timing repeat")
    ap.add_argument("--profile-steps", type=int, default=300)
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = ap.parse_args(argv)
    if args.quick:
        args.dt, args.duration, args.repeats, args.steps, args.profile_steps = [2e-3], 0.06, 2, 10, 10
    import mujoco

    t_start = time.perf_counter()
    design = HexapodDesign.default()
    exc = Excitation(design)
    refs, ref_info = {}, {}
    for spindle in ("mimic", "armature"):
        sol, nfev, wall = reference(design, spindle, args.duration, exc)
        refs[spindle] = sol
        ref_info[spindle] = {"nfev": nfev, "wall_s": wall}
    runs = []
    for dt in args.dt:
        times = interleaved_step_times(steppers(design, dt, args.steps, args.repeats, exc), args.steps, args.repeats)
        sims, settings = accuracy(design, dt, args.duration, exc, refs)
        t_mj = times[f"{MAIN_MJ} mj_step"]
        step_ratio = times[STEP_REDUCED] / t_mj
        closure_ratio = sims[MAIN_MJ]["closure_error_max_m"] / max(sims[OURS]["closure_error_max_m"], 1e-300)
        runs.append(
            {
                "dt": dt,
                "step_time_us": {k: 1e6 * v for k, v in times.items()},
                "step_ratio_ours_over_mujoco": step_ratio,
                "step_ratio_over_mujoco": {k: v / t_mj for k, v in times.items()},
                "closure_ratio_mujoco_over_ours": closure_ratio,
                "closure_ratio_mujoco_over": {
                    k: sims[MAIN_MJ]["closure_error_max_m"] / max(s["closure_error_max_m"], 1e-300)
                    for k, s in sims.items()
                },
                "targets_met": {
                    f"step ratio <= {TARGET_STEP_RATIO}": bool(step_ratio <= TARGET_STEP_RATIO),
                    f"closure ratio >= {TARGET_CLOSURE_RATIO}": bool(closure_ratio >= TARGET_CLOSURE_RATIO),
                },
                "accuracy": sims,
                "mujoco_settings": settings,
            }
        )
    prof = profile_plant(design, args.dt[0], args.profile_steps, exc)
    pieces = breakdown(design, args.dt[0], exc, calls=max(10, args.steps), repeats=args.repeats, profile=prof)
    baumgarte = Plant(design, formulation="tree").baumgarte
    info = {
        "machine": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "mujoco": mujoco.__version__,
        "hexapod_pin": getattr(hexapod_pin, "__version__", "dev"),
        "repeats": args.repeats,
        "steps_per_repeat": args.steps,
        "duration_s": args.duration,
        "quick": args.quick,
        "excitation": {
            "law": "u = u0 + A sin(2 pi f t + i pi/3) - P (k (b - b0) + c b_dot), from each simulator's own state "
            "at the start of each step",
            "u0_Nm": exc.u0.tolist(),
            "A_Nm": PERTURBATION,
            "f_Hz": FREQUENCY,
            "k_N_per_m": LEG_STIFFNESS,
            "c_Ns_per_m": LEG_DAMPING,
        },
        "reference": {
            "model": "forward_dynamics in platform coordinates (HexapodModel spindle='mimic', fixed base), "
            "scipy solve_ivp DOP853, rtol 1e-11, atol 1e-13",
            **ref_info,
        },
        "plant": {
            "integrator": "euler (semi-implicit); rk4 in one step-time row",
            "spindle": "helical",
            "formulations": {
                "reduced": "default: closures solved exactly in closed form at every evaluation, "
                "M A = J_p^T F - S_P^T rnea, M = S_P^T crba S_P",
                "tree": "KKT solve of the tree with the closure constraints, Baumgarte-stabilised",
            },
            "baumgarte_default": list(baumgarte),
            "baumgarte_step_limit": f"sqrt(Kp) dt = {MAX_BAUMGARTE_STEP}, Kd = 2 sqrt(Kp)",
        },
    }
    info["runtime_s"] = time.perf_counter() - t_start
    result = {"info": info, "runs": runs, "profile": prof, "breakdown": pieces}
    atomic_write(args.out / "plant_mujoco.json", json_text(result))
    text = markdown(result)
    atomic_write(args.out / "plant_mujoco.md", text)
    print(text)
    return result


def _g(x: float) -> str:
    return f"{x:.2e}"


def markdown(result: dict) -> str:
    info, runs, prof, bd = result["info"], result["runs"], result["profile"], result["breakdown"]
    L = ["# Plant step against MuJoCo mj_step", ""]
    L += [
        "## Step time",
        "",
        f"Medians of {info['repeats']} interleaved repeats of {info['steps_per_repeat']} steps, holding the home "
        "statics.",
        "",
        f"| dt [s] | simulator | step [us] | / {MAIN_MJ} |",
        "| ---: | --- | ---: | ---: |",
    ]
    for r in runs:
        for k, v in r["step_time_us"].items():
            L.append(f"| {r['dt']:g} | {k} | {v:.1f} | {r['step_ratio_over_mujoco'][k]:.2f} |")
    L.append("")
    for r in runs:
        met = ", ".join(f"{k}: {'met' if ok else 'NOT met'}" for k, ok in r["targets_met"].items())
        L.append(
            f"- dt = {r['dt']:g} s: {STEP_REDUCED} / {MAIN_MJ} mj_step = {r['step_ratio_ours_over_mujoco']:.2f}; "
            f"closure error {MAIN_MJ} / {OURS} = {r['closure_ratio_mujoco_over_ours']:.3g}. Targets: {met}."
        )
    ex = info["excitation"]
    L += [
        "",
        "## Accuracy against the exact reduced model",
        "",
        f"{info['duration_s']:g} s from the home pose at rest, gravity on; servo moments {ex['law']} "
        f"(A = {ex['A_Nm']} N m, f = {ex['f_Hz']} Hz, k = {ex['k_N_per_m']:g} N/m, c = {ex['c_Ns_per_m']:g} N s/m). "
        f"Reference: {info['reference']['model']}. Errors are maxima over the run, sampled every "
        f"{RECORD_PERIOD * 1e3:g} ms; the closure ratio is MuJoCo's ({MAIN_MJ}) closure error over the row's.",
        "",
        "| dt [s] | simulator | position error [m] | orientation error [rad] | closure error [m] "
        "| closure ratio | screw equality error [m] | run [s] |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in runs:
        for name, s in r["accuracy"].items():
            screw = _g(s["screw_equality_error_max_m"]) if "screw_equality_error_max_m" in s else "-"
            L.append(
                f"| {r['dt']:g} | {name} | {_g(s['position_error_max_m'])} | {_g(s['orientation_error_max_rad'])} "
                f"| {_g(s['closure_error_max_m'])} | {r['closure_ratio_mujoco_over'][name]:.3g} | {screw} "
                f"| {s['wall_s']:.2f} |"
            )
    L.append("")
    for r in runs:
        for name, s in r["accuracy"].items():
            if "against_armature_model" in s:
                a = s["against_armature_model"]
                L.append(
                    f"- dt = {r['dt']:g} s, {name} against its own armature model (integration error only): "
                    f"position {_g(a['position_error_max_m'])} m, orientation {_g(a['orientation_error_max_rad'])} rad."
                )
    L += ["", "Position error over time [m]:", ""]
    first = next(iter(runs[0]["accuracy"].values()))
    marks = [m["t"] for m in first["over_time"]]
    L.append("| dt [s] | simulator | " + " | ".join(f"t = {m:g} s" for m in marks) + " |")
    L.append("| ---: | --- | " + " | ".join("---:" for _ in marks) + " |")
    for r in runs:
        for name, s in r["accuracy"].items():
            L.append(
                f"| {r['dt']:g} | {name} | " + " | ".join(_g(m["position_error_m"]) for m in s["over_time"]) + " |"
            )
    L += ["", "## MuJoCo settings", ""]
    keys = ("integrator", "solver", "iterations", "tolerance", "noslip_iterations", "diagexact", "solref", "solimp")
    L.append("| dt [s] | case | " + " | ".join(keys) + " |")
    L.append("| ---: | --- | " + " | ".join("---" for _ in keys) + " |")
    for r in runs:
        for name, s in r["mujoco_settings"].items():
            L.append(f"| {r['dt']:g} | {name} | " + " | ".join(str(s[k]) for k in keys) + " |")
    L += [
        "",
        "Stiff: solref[0] = 2 dt (the refsafe floor of the explicit integrators), critically damped, impedance at "
        "MuJoCo's maximum 0.9999; defaults: MuJoCo's own. No contacts, no joint limits; NoSlip acts on friction "
        "rows only (none here).",
        "",
        "## Where Plant.step's time goes",
        "",
        f"One call of each piece of a reduced semi-implicit Euler step at dt = {runs[0]['dt']:g} s, at the home "
        f"statics (the plant's model: moving-base tree, nv = {bd['nv']}), medians of {info['repeats']} interleaved "
        "repeats (the steps advance along the trajectory, as in a run), and the tree formulation's KKT solve "
        "for comparison:",
        "",
        "| piece | calls/step | [us] |",
        "| --- | ---: | ---: |",
    ]
    for row in bd["rows"]:
        count = f"{row['calls_per_step']:.0f}" if row["calls_per_step"] else "-"
        L.append(f"| {row['piece']} | {count} | {row['us']:.2f} |")
    step_us = next(row["us"] for row in bd["rows"] if row["piece"] == STEP_REDUCED)
    L += [
        "",
        "The pieces times their calls per step (counted in the cProfile run below) add up to "
        f"{bd['reduced_step_pieces_sum_us']:.1f} us of the {step_us:.1f} us step; the rest is the Python of "
        "Plant.step (the state packed into the kernel's buffer, the result copied out).",
        "",
        f"cProfile of {prof['steps']} reduced Plant.step euler calls at dt = {runs[0]['dt']:g} s "
        f"({prof['total_us_per_step']:.0f} us/step under the profiler; Pinocchio's calls count as their caller's "
        "self time). Cumulative per step: "
        + ", ".join(f"`{k}` {v:.1f} us" for k, v in prof["cumulative_us_per_step"].items())
        + ".",
        "",
        "| function | calls/step | self [us/step] | self [%] |",
        "| --- | ---: | ---: | ---: |",
    ]
    for row in prof["top_self"]:
        L.append(
            f"| `{row['function']}` | {row['calls_per_step']:.0f} | {row['self_us_per_step']:.1f} "
            f"| {row['self_percent']:.1f} |"
        )
    L += [
        "",
        f"{info['machine']} ({info['cpu_count']} CPUs), Python {info['python']}, numpy {info['numpy']}, "
        f"scipy {info['scipy']}, pinocchio {info['pinocchio']}, mujoco {info['mujoco']}; reference "
        f"{info['reference']['mimic']['nfev']} evaluations in {info['reference']['mimic']['wall_s']:.1f} s; "
        f"total runtime {info['runtime_s']:.1f} s.",
    ]
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    main()
