"""Single calls: each public function on one sample (checks on, model prebuilt) against ``pin.rnea`` and ``pin.crba``.

Run: ``python benchmarks/bench_single_call.py [--rounds 200] [--inner 20] [--quick] [--out DIR]``.

Every round calls each function ``--inner`` times in a row (a warm call, as in a loop over samples) and records
the mean of those calls; the functions take turns round by round, so that a load change on the shared machine hits
them alike. The ratios are the medians of the rounds' ratios to ``pin.rnea`` and to ``pin.crba + pin.rnea`` of the
same round, on the same model (the default ``HexapodModel``: helical spindles, moving base; ``crba`` in the model's
faster convention, :attr:`~hexapod_pin.model.HexapodModel.crba_convention`; both at the tree state of the pose).
The three dynamics calls are also timed on the URDF's mimic model (``spindle="mimic"``, the default before the one
spindle default), against that model's own ``crba + rnea``, in the same rounds.

Targets (issue 12, section 5): ``inverse_dynamics``, ``forward_dynamics`` and ``mass_matrix`` <= 3 x
(``crba + rnea``); ``inverse_kinematics`` <= 4 x ``rnea``; ``forward_kinematics`` from a nearby guess <= 8 x
``rnea``; ``check_pose`` <= 4 x ``rnea``.

The full run also times ``python -m hexapod_pin`` (the default 4 s study) in a subprocess with an empty numba cache
(``NUMBA_CACHE_DIR`` a fresh temporary directory), then again with that cache filled (target <= 10 s for the first
run); as a user gets it (the second, warming process only with a core to spare) and with that process forced
(``HEXAPOD_PIN_WARM=1``). ``--quick`` is a smoke run (few rounds, no subprocess; figures meaningless).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from _common import RESULTS, write_report

from hexapod_pin import HexapodDesign
from hexapod_pin.dynamics import forward_dynamics, inverse_dynamics, mass_matrix
from hexapod_pin.kinematics import inverse_kinematics
from hexapod_pin.kinematics.forward import forward_kinematics
from hexapod_pin.kinematics.workspace import check_pose
from hexapod_pin.model import HexapodModel

#: name -> (reference, target ratio): ``"rnea"`` or ``"crba+rnea"``.
TARGETS = {
    "inverse_dynamics": ("crba+rnea", 3.0),
    "forward_dynamics": ("crba+rnea", 3.0),
    "mass_matrix": ("crba+rnea", 3.0),
    "inverse_kinematics": ("rnea", 4.0),
    "forward_kinematics": ("rnea", 8.0),
    "check_pose": ("rnea", 4.0),
}
#: The calls also timed on the mimic model (with its ``rnea`` and ``crba``).
MIMIC_ROWS = ("rnea", "crba", "inverse_dynamics", "forward_dynamics", "mass_matrix")
#: Target for ``python -m hexapod_pin`` with an empty numba cache [s].
TARGET_FIRST_RUN_S = 10.0


def calls(design: HexapodDesign, hm: HexapodModel, seed: int = 12, package: str | None = None) -> dict:
    """The timed calls on one sample near the home pose (seeded), the Pinocchio references first; with
    ``package``, the public functions of that copy of the package (``--baseline``) instead of this one's."""
    if package is not None:
        import importlib

        dyn = importlib.import_module(f"{package}.dynamics")
        # the modules themselves (the old top-level names, hexapod_pin._moved, hold only under "hexapod_pin")
        fkm = importlib.import_module(f"{package}.kinematics.forward")
        kin = importlib.import_module(f"{package}.kinematics")
        wsm = importlib.import_module(f"{package}.kinematics.workspace")
        f = {"inverse_dynamics": dyn.inverse_dynamics, "forward_dynamics": dyn.forward_dynamics,
             "mass_matrix": dyn.mass_matrix, "inverse_kinematics": kin.inverse_kinematics,
             "forward_kinematics": fkm.forward_kinematics, "check_pose": wsm.check_pose}  # fmt: skip
    else:
        f = {"inverse_dynamics": inverse_dynamics, "forward_dynamics": forward_dynamics, "mass_matrix": mass_matrix,
             "inverse_kinematics": inverse_kinematics, "forward_kinematics": forward_kinematics,
             "check_pose": check_pose}  # fmt: skip
    rng = np.random.default_rng(seed)
    pose = design.home_pose + rng.uniform(-1, 1, 6) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    twist = rng.uniform(-1, 1, 6) * [0.1, 0.1, 0.1, 0.3, 0.3, 0.3]
    acc = rng.uniform(-1, 1, 6) * [2.0, 2.0, 2.0, 5.0, 5.0, 5.0]
    moments = rng.uniform(-1, 1, 6) * 0.5
    b = f["inverse_kinematics"](design, pose).b
    # A nearby guess: the previous sample of a 1 kHz trajectory moving at 0.1 m/s and 0.3 rad/s.
    guess = pose - 1e-3 * twist
    st = hm.tree_state(pose, twist, acc)
    q, v, a = st.q[0].copy(), st.v[0].copy(), st.a[0].copy()
    m, d, conv = hm.model, hm.data, hm.crba_convention
    return {
        "rnea": lambda: pin.rnea(m, d, q, v, a),
        "crba": lambda: pin.crba(m, d, q, conv),
        "inverse_dynamics": lambda: f["inverse_dynamics"](hm, pose, twist, acc),
        "forward_dynamics": lambda: f["forward_dynamics"](hm, pose, twist, moments),
        "mass_matrix": lambda: f["mass_matrix"](hm, pose),
        "inverse_kinematics": lambda: f["inverse_kinematics"](design, pose),
        "forward_kinematics": lambda: f["forward_kinematics"](design, b, guess),
        "check_pose": lambda: f["check_pose"](design, pose),
    }


def time_rounds(funcs: dict, rounds: int, inner: int) -> dict[str, np.ndarray]:
    """Per round and function, the mean time [s] of ``inner`` calls in a row; the functions take turns."""
    for f in funcs.values():
        for _ in range(max(3, inner)):
            f()
    out = {k: np.empty(rounds) for k in funcs}
    clock = time.perf_counter
    for r in range(rounds):
        for name, f in funcs.items():
            t0 = clock()
            for _ in range(inner):
                f()
            out[name][r] = (clock() - t0) / inner
    return out


def first_run(
    timeout: float = 600.0, package: str = "hexapod_pin", path: Path | None = None, warm: str | None = None
) -> dict:
    """Wall and CPU time [s] of ``python -m hexapod_pin`` (or another copy ``package`` found in ``path``) with an
    empty numba cache, then with that cache filled; ``warm`` sets ``HEXAPOD_PIN_WARM`` (``"1"``: the study's kernels
    compiled in a second process whatever the load, ``"0"``: never; see ``hexapod_pin.__main__``). The CPU time
    is the process's and its children's."""
    import resource

    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = str(path or root) + os.pathsep + env.get("PYTHONPATH", "")
    if warm is not None:
        env["HEXAPOD_PIN_WARM"] = warm
    out = {}
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as cache:
        env["NUMBA_CACHE_DIR"] = cache
        for label in ("empty_cache_s", "filled_cache_s"):
            r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
            # run from the copy's own folder: ``python -m`` puts the working directory first on sys.path
            proc = subprocess.run([sys.executable, "-m", package], env=env, capture_output=True, text=True,
                                  timeout=timeout, cwd=str(path or root))  # fmt: skip
            out[label] = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            out[label.replace("_s", "_cpu_s")] = r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime
            out[label.replace("_s", "_status")] = proc.returncode
    out["load1"] = os.getloadavg()[0]
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=200)
    ap.add_argument("--inner", type=int, default=20)
    ap.add_argument("--quick", action="store_true", help="a smoke run: 3 rounds of 2 calls, no first-run row")
    ap.add_argument("--no-first-run", action="store_true", help="skip the empty-numba-cache row")
    ap.add_argument(
        "--baseline",
        type=Path,
        help="a directory holding another copy of the package as `hexapod_pin_before` (e.g. `git archive <commit> "
        "hexapod_pin | tar -x -C DIR && mv DIR/hexapod_pin DIR/hexapod_pin_before`): its calls are timed in the same "
        "rounds, a 'before' column",
    )
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    rounds, inner = (3, 2) if args.quick else (args.rounds, args.inner)
    design = HexapodDesign.default()
    hm = HexapodModel(design)
    funcs = calls(design, hm)
    mimic = HexapodModel(design, spindle="mimic")
    funcs.update({f"mimic_{k}": v for k, v in calls(design, mimic).items() if k in MIMIC_ROWS})
    if args.baseline is not None:
        import importlib

        sys.path.insert(0, str(args.baseline))
        old = importlib.import_module("hexapod_pin_before")
        d0 = old.HexapodDesign.default()
        hm0 = importlib.import_module("hexapod_pin_before.model").HexapodModel(d0)
        old_calls = calls(d0, hm0, package=old.__name__)
        funcs.update({f"before_{k}": v for k, v in old_calls.items() if k in TARGETS})
    t = time_rounds(funcs, rounds, inner)
    ref = {"rnea": t["rnea"], "crba+rnea": t["crba"] + t["rnea"]}
    rows = []
    for name, (against, target) in TARGETS.items():
        ratio = float(np.median(t[name] / ref[against]))
        rows.append({
            "call": name,
            "us": 1e6 * float(np.median(t[name])),
            "ratio_rnea": float(np.median(t[name] / t["rnea"])),
            "ratio_crba_rnea": float(np.median(t[name] / ref["crba+rnea"])),
            "against": against,
            "ratio": ratio,
            "target": target,
            "met": ratio <= target,
        })  # fmt: skip
        if f"before_{name}" in t:
            rows[-1]["before_us"] = 1e6 * float(np.median(t[f"before_{name}"]))
            rows[-1]["before_ratio"] = float(np.median(t[f"before_{name}"] / ref[against]))
    us_rnea, us_crba = 1e6 * float(np.median(t["rnea"])), 1e6 * float(np.median(t["crba"]))
    lines = [
        f"One call each (checks on, default model prebuilt: {hm!r}), {rounds} rounds of {inner} calls, medians; "
        f"`pin.rnea` {us_rnea:.1f} us, `pin.crba` {us_crba:.1f} us in the same rounds.",
        "",
        "| call | time [us] | / rnea | / (crba + rnea) | target | status |",
        "| --- | ---: | ---: | ---: | --- | --- |",
    ]
    if args.baseline is not None:
        lines[2:4] = [
            "| call | before [us] | before: ratio | after [us] | after / rnea | after / (crba + rnea) | target "
            "| status |",
            "| --- | ---: | ---: | ---: | ---: | ---: | --- | --- |",
        ]
    for r in rows:
        before = f"{r['before_us']:.1f} | {r['before_ratio']:.1f} | " if "before_us" in r else ""
        lines.append(
            f"| `{r['call']}` | {before}{r['us']:.1f} | {r['ratio_rnea']:.1f} | {r['ratio_crba_rnea']:.1f} "
            f"| <= {r['target']:g} x {r['against']} | {'met' if r['met'] else 'missed'} |"
        )
    ref_m = t["mimic_crba"] + t["mimic_rnea"]
    mimic_rows = {
        k: {"us": 1e6 * float(np.median(t[f"mimic_{k}"])), "ratio_crba_rnea": float(np.median(t[f"mimic_{k}"] / ref_m))}
        for k in MIMIC_ROWS[2:]
    }
    lines += [
        "",
        f"On the URDF's mimic model ({mimic!r}; `pin.rnea` {1e6 * float(np.median(t['mimic_rnea'])):.1f} us, "
        f"`pin.crba` {1e6 * float(np.median(t['mimic_crba'])):.1f} us in the same rounds):",
        "",
        "| call | time [us] | ratio to the mimic model's / (crba + rnea), or / rnea (no model) |",
        "| --- | ---: | ---: |",
    ]
    lines += [f"| `{k}` | {r['us']:.1f} | {r['ratio_crba_rnea']:.1f} |" for k, r in mimic_rows.items()]
    # The model-free calls against the mimic model's rnea: the unit the issue's targets were written in.
    for r in rows:
        if r["against"] == "rnea":
            ratio = float(np.median(t[r["call"]] / t["mimic_rnea"]))
            mimic_rows[r["call"]] = {"us": r["us"], "ratio_rnea": ratio}
            lines.append(f"| `{r['call']}` (no model) | {r['us']:.1f} | {ratio:.1f} x the mimic model's `rnea` |")
    result: dict = {"rounds": rounds, "inner": inner, "rnea_us": us_rnea, "crba_us": us_crba, "rows": rows,
                    "mimic_rows": mimic_rows}  # fmt: skip
    if not (args.quick or args.no_first_run):
        fr = first_run()
        fr["met"] = fr["empty_cache_s"] <= TARGET_FIRST_RUN_S
        result["first_run"] = fr
        lines.append(
            f"\n`python -m hexapod_pin` with an empty numba cache: {fr['empty_cache_s']:.1f} s (exit "
            f"{fr['empty_cache_status']}, {fr['empty_cache_cpu_s']:.1f} s CPU, load {fr['load1']:.1f}), then "
            f"{fr['filled_cache_s']:.1f} s with that cache filled; target <= {TARGET_FIRST_RUN_S:g} s: "
            f"{'met' if fr['met'] else 'missed'}."
        )
        fw = result["first_run_warming"] = first_run(warm="1")
        lines.append(
            f"With the study's kernels compiled in a second process whatever the load (`HEXAPOD_PIN_WARM=1`): "
            f"{fw['empty_cache_s']:.1f} s (exit {fw['empty_cache_status']}, {fw['empty_cache_cpu_s']:.1f} s CPU), "
            f"then {fw['filled_cache_s']:.1f} s."
        )
        if args.baseline is not None:
            with tempfile.TemporaryDirectory(prefix="baseline_") as tmp:
                # the copy under its own name again: its old top-level names (``_moved``) hold only as hexapod_pin
                (Path(tmp) / "hexapod_pin").symlink_to((args.baseline / "hexapod_pin_before").resolve())
                fb = result["first_run_before"] = first_run(path=Path(tmp))
            lines.append(
                f"The baseline copy (as `hexapod_pin`), right after: {fb['empty_cache_s']:.1f} s with an "
                f"empty cache (exit {fb['empty_cache_status']}), {fb['filled_cache_s']:.1f} s with it filled."
            )
    met = all(r["met"] for r in rows) and result.get("first_run", {}).get("met", True)
    result["verdict"] = "met" if met else "missed"
    write_report(args.out, "single_call", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
