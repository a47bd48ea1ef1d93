"""Kinematics: batched inverse kinematics with the platform Jacobian, and forward kinematics (iterations, time).

Run: ``python benchmarks/bench_kinematics.py [--sizes 1 100 10000] [--repeats 7] [--out DIR]``.
Target (issue): batched IK + J_p at most 1 microsecond per pose at N = 10 000 (``leg_lengths_and_jacobian``; the
full ``inverse_kinematics``, with every joint angle, is timed beside it).
All assembly modes (``assembly_modes``, issue 14): target at most 5 ms per instance on one core, timed beside the
Newton forward kinematics of one pose.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _common import RESULTS, interleaved_times, median_time, write_report

from hexapod_pin import (
    HexapodDesign,
    assembly_modes,
    forward_kinematics,
    inverse_kinematics,
    leg_lengths_and_jacobian,
)

TARGET_US_PER_POSE = 1.0
TARGET_MODES_MS = 5.0


def poses(design: HexapodDesign, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return design.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10000])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    d = HexapodDesign.default()
    rows = []
    for n in args.sizes:
        p = poses(d, n)

        t_ik = median_time(lambda p=p: leg_lengths_and_jacobian(d, p), args.repeats)
        t_full = median_time(lambda p=p: inverse_kinematics(d, p).J_p, args.repeats)
        b = inverse_kinematics(d, p).b
        fk = forward_kinematics(d, b, d.home_pose)
        t_fk = median_time(lambda b=b: forward_kinematics(d, b, d.home_pose), args.repeats)
        rows.append(
            {
                "N": n,
                "ik_jp_us_per_pose": 1e6 * t_ik / n,
                "full_ik_jp_us_per_pose": 1e6 * t_full / n,
                "fk_from_home_us_per_pose": 1e6 * t_fk / n,
                "fk_iterations_median": float(np.median(fk.iterations)),
                "fk_iterations_max": int(np.max(fk.iterations)),
            }
        )
    # Warm start along a 1 kHz trajectory: one pose at a time, from the previous solution.
    t = np.arange(0.0, 0.5, 1e-3)
    traj = d.home_pose + np.outer(np.sin(2 * np.pi * 2 * t), [0.05, 0.03, 0.01, 0.03, -0.02, 0.05])
    bt = inverse_kinematics(d, traj).b
    iters = []

    def warm():
        guess = traj[0]
        iters.clear()
        for k in range(len(t)):
            r = forward_kinematics(d, bt[k], guess)
            guess = r.pose
            iters.append(int(r.iterations))

    t_warm = median_time(warm, max(1, args.repeats // 2))
    warm_row = {
        "samples": len(t),
        "us_per_sample": 1e6 * t_warm / len(t),
        "iterations_median": float(np.median(iters)),
        "iterations_max": max(iters),
    }
    modes_row = assembly_modes_row(d, args.repeats, instances=10 if args.repeats >= 3 else 2)
    big = next(r for r in rows if r["N"] == max(args.sizes))
    lines = [
        "| N | IK + J_p, lean [us/pose] | full IK + J_p [us/pose] | FK from home [us/pose] "
        "| FK iterations (median / max) |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {r['N']} | {r['ik_jp_us_per_pose']:.2f} | {r['full_ik_jp_us_per_pose']:.2f} "
            f"| {r['fk_from_home_us_per_pose']:.2f} "
            f"| {r['fk_iterations_median']:.0f} / {r['fk_iterations_max']} |"
        )
    lines.append(
        f"\nWarm-started FK along a 1 kHz trajectory: {warm_row['us_per_sample']:.0f} us per sample, "
        f"{warm_row['iterations_median']:.0f} iterations (max {warm_row['iterations_max']})."
    )
    verdict = "met" if big["ik_jp_us_per_pose"] <= TARGET_US_PER_POSE else "missed"
    lines.append(
        f"Target IK + J_p <= {TARGET_US_PER_POSE} us/pose at N = {big['N']}: {verdict} "
        f"({big['ik_jp_us_per_pose']:.2f} us/pose, {big['ik_jp_us_per_pose'] / TARGET_US_PER_POSE:.2f} x the target)."
    )
    m = modes_row
    mv = "met" if m["generic_ms_median"] <= TARGET_MODES_MS else "missed"
    lines.append(
        f"\nAll assembly modes (parameter homotopy, 40 paths), median over {m['instances']} instances, interleaved "
        f"with one Newton FK: {m['generic_ms_median']:.1f} ms for a generic design (40 complex solutions; CPU time "
        f"{m['generic_cpu_ms_median']:.1f} ms; the compiled path tracking alone {m['tracking_ms_median']:.1f} ms, CPU "
        f"{m['tracking_cpu_ms_median']:.1f} ms, "
        f"{m['steps_per_path']:.1f} accepted and {m['rejected_per_path']:.1f} rejected steps per path), "
        f"{m['reference_ms_median']:.1f} ms for the reference design (28 finite); one Newton FK: "
        f"{m['newton_us_median']:.0f} us; the dense QR (293 x 362) and QZ (69 x 69) of the elimination template "
        f"(fkSGP's method) alone: {m['template_qr_qz_ms']:.1f} ms. One tracking step (CPU time): Taylor coefficients "
        f"{m['taylor_us']:.1f} us ({m.get('taylor_lanes_us_per_path', float('nan')):.2f} us per path with 40 paths in "
        f"lanes, as the tracker computes them), corrector {m['corrector_us']:.1f} us (a system and its LU: "
        f"{m['system_lu_us']:.1f} us), Pade predictor {m['pade_us']:.2f} us. "
        f"Target <= {TARGET_MODES_MS:.0f} ms: {mv} ({m['generic_ms_median'] / TARGET_MODES_MS:.1f} x the target)."
    )
    result = {
        "rows": rows,
        "warm_start": warm_row,
        "assembly_modes": modes_row,
        "target_us_per_pose": TARGET_US_PER_POSE,
        "verdict": verdict,
        "assembly_modes_verdict": mv,
    }
    write_report(args.out, "kinematics", result, "\n".join(lines))
    return result


def assembly_modes_row(d: HexapodDesign, repeats: int, instances: int = 10) -> dict:
    """Times of one ``assembly_modes`` call (all modes of one set of leg lengths) for a generic design (the
    reference's anchors perturbed by 5 cm) and the reference design, of its compiled path tracking alone, and of
    one Newton forward kinematics from the home pose, interleaved round by round per instance (side by side under
    the same load). Medians over the instances of each instance's median; the generic call's CPU time
    (``process_time``, the median of ``repeats // 2`` calls per instance) too, and the tracking's, and the tracker's
    steps per path."""
    import time

    from hexapod_pin._kernels import homotopy as hk
    from hexapod_pin.kinematics import study_solver as ss

    try:  # the tracker with the corrector in lanes too (fifth speed round)
        from hexapod_pin._kernels.homotopy_newton_lanes import track_paths
    except ImportError:
        try:  # the tracker with the Taylor coefficients in lanes (fourth speed round)
            from hexapod_pin._kernels.homotopy_lanes import track_paths
        except ImportError:  # the code before it, to time it with this script
            track_paths = hk.track_paths
    rng = np.random.default_rng(14)
    generic = d.replace(
        base_anchors=d.base_anchors + rng.normal(0.0, 0.05, (6, 3)),
        platform_anchors=d.platform_anchors + rng.normal(0.0, 0.05, (6, 3)),
        leg_length_min=0.3,
        leg_length_max=1.2,
    )
    bg = inverse_kinematics(generic, poses(generic, instances, seed=3)).b
    br = inverse_kinematics(d, poses(d, instances, seed=3)).b
    S = ss.start_system()
    a, u = np.asarray(generic.platform_anchors), np.asarray(generic.base_anchors)
    cp, cu, scale = ss._normalisation(a, u)
    ends, status, steps, rejects = (np.empty((40, 8), complex), *(np.empty(40, np.int64) for _ in range(3)))
    per: dict[str, list] = {k: [] for k in ("generic", "reference", "kernel", "newton", "generic_cpu", "kernel_cpu")}
    step_counts = []
    for k in range(instances):
        par1 = ss.leg_parameters((a - cp) / scale, (u - cu) / scale, (bg[k] / scale) ** 2)

        def kernel(par1=par1):
            track_paths(S.z, S.par, par1, S.c, complex(S.gammas[0]), ends, status, steps, rejects, 2000, 1e-10,
                        ss.PREDICTOR_TARGET)  # fmt: skip

        t = interleaved_times(
            {
                "generic": lambda k=k: assembly_modes(generic, bg[k]),
                "reference": lambda k=k: assembly_modes(d, br[k]),
                "kernel": kernel,
                "newton": lambda k=k: forward_kinematics(d, br[k], d.home_pose),
            },
            max(1, repeats // 2),
        )
        for name, v in t.items():
            per[name].append(float(np.median(v)))
        step_counts.append((steps.mean(), rejects.mean()))
        for name, f in (("generic_cpu", lambda k=k: assembly_modes(generic, bg[k])), ("kernel_cpu", kernel)):
            cpu = []
            for _ in range(max(1, repeats // 2)):
                c0 = time.process_time()
                f()
                cpu.append(time.process_time() - c0)
            per[name].append(float(np.median(cpu)))
    out = {
        "instances": instances,
        "generic_ms_median": 1e3 * float(np.median(per["generic"])),
        "generic_cpu_ms_median": 1e3 * float(np.median(per["generic_cpu"])),
        "tracking_cpu_ms_median": 1e3 * float(np.median(per["kernel_cpu"])),
        "reference_ms_median": 1e3 * float(np.median(per["reference"])),
        "tracking_ms_median": 1e3 * float(np.median(per["kernel"])),
        "newton_us_median": 1e6 * float(np.median(per["newton"])),
        "steps_per_path": float(np.mean([s[0] for s in step_counts])),
        "rejected_per_path": float(np.mean([s[1] for s in step_counts])),
        "generic_n_complex": int(assembly_modes(generic, bg[0]).n_complex),
        "reference_n_complex": int(assembly_modes(d, br[0]).n_complex),
    }
    # The reference to beat, measured here: the dense linear algebra of Martyushev's elimination template (Mech.
    # Mach. Theory 215 (2025) 106170: a 293 x 362 template reduced by QR to a 69 x 69 pencil, solved by QZ).
    import scipy.linalg as sl

    T, A, B = rng.normal(size=(293, 362)), rng.normal(size=(69, 69)), rng.normal(size=(69, 69))
    out["template_qr_qz_ms"] = 1e3 * median_time(lambda: (sl.qr(T, mode="economic"), sl.eig(A, B)), repeats)
    out.update(tracker_step_profile())
    return out


def tracker_step_profile(calls: int = 20000) -> dict:
    """Where a tracking step's time goes: the order-6 Taylor coefficients, the Newton corrector (from a point 1e-4
    off the path: two LUs), one system evaluation with its LU and the Pade predictor's evaluation, each timed over
    ``calls`` compiled calls [us]."""
    import time

    from numba import njit

    from hexapod_pin._kernels import homotopy as hk
    from hexapod_pin.kinematics import study_solver as ss

    if not hasattr(hk, "_taylor_t"):  # the kernel before the Pade predictor (to time it with this script)
        return _tracker_step_profile_before(calls)

    @njit
    def loop(kind, z0, par, dpar, c, n):
        F, J = np.empty(8, np.complex128), np.empty((8, 8), np.complex128)
        piv, rhs, dz, zp = np.empty(8, np.int64), np.empty(8, np.complex128), np.empty(8, np.complex128), z0.copy()
        Z, V = np.empty((hk.ORDER + 1, 8), np.complex128), np.empty((hk.ORDER + 1, 4, 6), np.complex128)
        P, DP, acc6 = np.ascontiguousarray(par.T), np.ascontiguousarray(dpar.T), np.empty(6, np.complex128)
        hk._system(z0, par, c, F, J)
        hk._lu_factor(J, piv)
        Z[0] = z0
        acc = 0.0
        for _ in range(n):
            if kind == 0:
                hk._taylor_t(Z, V, P, DP, J, piv, rhs, acc6)
                acc += Z[3, 0].real
            elif kind == 3:
                hk._pade(Z, 0.01 + 0.002j, zp)
                acc += zp[0].real
            elif kind == 1:
                zp[:] = z0
                zp[0] += 1e-4
                acc += hk._correct(zp, par, c, F, J, piv, rhs, dz, 2.0)
            elif kind == 2:
                hk._system(z0, par, c, F, J)
                hk._lu_factor(J, piv)
                acc += J[7, 7].real
        return acc

    S = ss.start_system()
    dpar = 0.3 * (np.random.default_rng(1).normal(size=(6, 7)) + 0j)
    out = {}
    for kind, name in enumerate(("taylor_us", "corrector_us", "system_lu_us", "pade_us")):
        loop(kind, S.z[3], S.par, dpar, S.c, 10)
        t = time.process_time()
        loop(kind, S.z[3], S.par, dpar, S.c, calls)
        out[name] = 1e6 * (time.process_time() - t) / calls
    out["taylor_lanes_us_per_path"] = _taylor_lanes_profile(S, dpar, calls // 40)
    return out


def _taylor_lanes_profile(S, dpar: np.ndarray, calls: int) -> float:
    """The Taylor coefficients of 40 paths at once in lanes, per path [us] (NaN before the lanes)."""
    import time

    from numba import njit

    try:
        from hexapod_pin._kernels import homotopy_lanes as hl
    except ImportError:
        return float("nan")
    from hexapod_pin._kernels import homotopy as hk

    @njit
    def loop(z, par, dpar, c, n):
        F, J, piv = np.empty(8, np.complex128), np.empty((8, 8), np.complex128), np.empty(8, np.int64)
        Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, W = hl.lane_arrays(par, dpar)
        for i in range(40):
            hk._system(z[i], par, c, F, J)
            hk._lu_factor(J, piv)
            hl.to_lanes(i, z[i], J, piv, 0.0j, Zl, LUl, perm, Tl)
        acc = 0.0
        for _ in range(n):
            hl._taylor_lanes(Zl, Vl, Pl, P0l, DPl, Tl, LUl, perm, 40, W)
            acc += Zl[100]
        return acc

    loop(S.z, S.par, dpar, S.c, 2)
    t = time.process_time()
    loop(S.z, S.par, dpar, S.c, calls)
    return 1e6 * (time.process_time() - t) / calls / 40


def _tracker_step_profile_before(calls: int) -> dict:
    """:func:`tracker_step_profile` for the kernel before the Pade predictor (``_taylor`` with ``V (7, 6, 4)``)."""
    import time

    from numba import njit

    from hexapod_pin._kernels import homotopy as hk
    from hexapod_pin.kinematics import study_solver as ss

    @njit
    def loop(kind, z0, par, dpar, c, n):
        F, J = np.empty(8, np.complex128), np.empty((8, 8), np.complex128)
        piv, rhs, dz, zp = np.empty(8, np.int64), np.empty(8, np.complex128), np.empty(8, np.complex128), z0.copy()
        Z, V = np.empty((hk.ORDER + 1, 8), np.complex128), np.empty((hk.ORDER + 1, 6, 4), np.complex128)
        hk._system(z0, par, c, F, J)
        hk._lu_factor(J, piv)
        Z[0] = z0
        acc = 0.0
        for _ in range(n):
            if kind == 0:
                hk._taylor(Z, V, par, dpar, J, piv, rhs)
                acc += Z[3, 0].real
            elif kind == 1:
                zp[:] = z0
                zp[0] += 1e-4
                acc += hk._correct(zp, par, c, F, J, piv, rhs, dz, 2.0)
            else:
                hk._system(z0, par, c, F, J)
                hk._lu_factor(J, piv)
                acc += J[7, 7].real
        return acc

    S = ss.start_system()
    dpar = 0.3 * (np.random.default_rng(1).normal(size=(6, 7)) + 0j)
    out = {"pade_us": float("nan")}
    for kind, name in enumerate(("taylor_us", "corrector_us", "system_lu_us")):
        loop(kind, S.z[3], S.par, dpar, S.c, 10)
        t = time.process_time()
        loop(kind, S.z[3], S.par, dpar, S.c, calls)
        out[name] = 1e6 * (time.process_time() - t) / calls
    return out


if __name__ == "__main__":
    main()
