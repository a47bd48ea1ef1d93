"""Control: the time of one controller step (eq. 7, full and reduced model) against one ``pin.rnea`` call.

Run: ``python benchmarks/bench_control.py [--repeats 200] [--out DIR]``.
Target (issue): the eq. (7) step with the full model at most 20 x one ``pin.rnea`` on the same model.
The step's right-hand side ``M A + M_B A_B + G + g`` is one tree inverse dynamics (one ``rnea``), see
``hexapod_pin.control.controllers``; the rest is compiled (``hexapod_pin._kernels.tree``,
``hexapod_pin._kernels.projections``, ``hexapod_pin._kernels.control``).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
from pathlib import Path

import numpy as np
import pinocchio as pin
from _common import RESULTS, median_time, write_report

from hexapod_pin import HexapodDesign
from hexapod_pin.control.controllers import InternalModel, Measurement, Reference, StabilizationTracking

TARGET_RATIO = 20.0


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    d = HexapodDesign.default()
    rng = np.random.default_rng(0)
    pose = d.home_pose + rng.uniform(-1, 1, 6) * [0.03, 0.03, 0.03, 0.05, 0.05, 0.05]
    meas = Measurement(
        0.0, pose, rng.normal(size=6) * 0.1, rng.normal(size=6) * 0.01, rng.normal(size=6) * 0.1, rng.normal(size=6)
    )
    ref = Reference(d.home_pose, np.zeros(6), np.zeros(6))
    rows = {}
    profile_text = ""
    for name, internal in (("full", InternalModel.full(d)), ("reduced", InternalModel.reduced(d))):
        ctl = StabilizationTracking(internal)
        model, data = internal.model.model, internal.model.data
        q = internal.model.configuration(pose, meas.base_pose)[0]
        v = np.zeros(model.nv)
        t_ctl = median_time(lambda c=ctl: c.update(meas, ref), args.repeats)
        t_rnea = median_time(lambda m=model, dd=data, qq=q, vv=v: pin.rnea(m, dd, qq, vv, vv), args.repeats * 10)
        rows[name] = {"controller_us": 1e6 * t_ctl, "rnea_us": 1e6 * t_rnea, "ratio": t_ctl / t_rnea}
        if name == "full":
            prof = cProfile.Profile()
            prof.enable()
            for _ in range(50):
                ctl.update(meas, ref)
            prof.disable()
            s = io.StringIO()
            pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(8)
            profile_text = s.getvalue()
    full = rows["full"]
    verdict = "met" if full["ratio"] <= TARGET_RATIO else "missed"
    lines = [
        "| internal model | controller step [us] | pin.rnea [us] | ratio |",
        "| --- | ---: | ---: | ---: |",
        *(f"| {k} | {r['controller_us']:.1f} | {r['rnea_us']:.2f} | {r['ratio']:.0f} |" for k, r in rows.items()),
        "",
        f"Target eq. (7) full <= {TARGET_RATIO:.0f} x rnea: {verdict} ({full['ratio']:.0f} x, "
        f"{full['ratio'] / TARGET_RATIO:.2f} x the target). One step: the compiled PD command (pose error with "
        "log3), the compiled tree state at the measured pose, one rnea at the commanded acceleration, a compiled "
        "projection and 6 x 6 solve; profile in control.json.",
    ]
    result = {"rows": rows, "target_ratio": TARGET_RATIO, "verdict": verdict, "profile": profile_text}
    write_report(args.out, "control", result, "\n".join(lines))
    return result


if __name__ == "__main__":
    main()
