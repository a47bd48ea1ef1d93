"""Assembly modes: the correctness run over seeded random generic 6-6 instances, the cross-check and the Newton
agreement (issue 14's figures; ``docs/assembly_modes.md`` quotes them).

Run: ``python benchmarks/assembly_modes_correctness.py [--n 10000] [--sample 200] [--out DIR]``.

- Instances: base and platform anchors uniform in [-1, 1]^3 m, a rotation uniform on SO(3), a translation uniform
  in [-1, 1]^3 + (0, 0, 1) m, the leg lengths of that pose; instance ``i`` from ``default_rng([seed, i])``.
  Counted: distinct finite complex solutions (40 expected), real ones, and whether the generating pose is among
  them; a miss is reported with its cause (failed paths, paths to infinity, singular roots).
- Cross-check on the first ``--sample`` instances: an independent run (the RK4 tracker, another gamma, and the
  second start system ``benchmarks/data/start_system_66_alt.npz`` from ``make_start_system.py --seed 7``) must
  give the same solution set.
- Newton agreement on ``--sample`` poses of the reference design: where the forward kinematics converges from the
  home pose, the assembly mode nearest the home pose is Newton's solution.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _common import RESULTS, machine_info

from hexapod_pin import HexapodDesign, assembly_modes, forward_kinematics, inverse_kinematics
from hexapod_pin.atomic_io import atomic_write
from hexapod_pin.errors import HexapodError
from hexapod_pin.kinematics.assembly_modes import se3_distance
from hexapod_pin.kinematics.study_solver import StartSystem, pose_from_study, solve_geometry
from hexapod_pin.kinematics.workspace import workspace_margins

ALT_START = Path(__file__).resolve().parent / "data" / "start_system_66_alt.npz"


def instance(seed: int, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng([seed, i])
    a, b = rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3))
    q = rng.normal(size=4)
    R, _ = pose_from_study(np.concatenate([q / np.linalg.norm(q), np.zeros(4)]))
    t = rng.uniform(-1, 1, 3) + [0.0, 0.0, 1.0]
    return a, b, np.linalg.norm(a @ R.T + t - b, axis=1), R, t


def alt_start() -> StartSystem | None:
    if not ALT_START.exists():
        return None
    with np.load(ALT_START) as f:
        return StartSystem(*(np.ascontiguousarray(f[k]) for k in ("par", "c", "z", "gammas")))


def same_sets(z1: np.ndarray, z2: np.ndarray) -> bool:
    """Two sets of real poses (rotation and translation stacked, ``(K, 12)``) equal up to order."""
    if z1.shape != z2.shape:
        return False
    d = np.max(np.abs(z1[:, None, :] - z2[None, :, :]), axis=-1)
    return bool(np.all(np.min(d, axis=1) < 1e-8) and np.all(np.min(d, axis=0) < 1e-8))


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--sample", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--first", type=int, default=0, help="first instance index (to split a run over processes)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    solve_geometry(*instance(args.seed, 0)[:3])  # compile
    counts, reals, times, misses, lost, res_max = [], [], [], [], [], 0.0
    reruns = 0
    for i in range(args.first, args.first + args.n):
        a, b, L, R, t = instance(args.seed, i)
        t0 = time.perf_counter()
        s = solve_geometry(a, b, L)
        times.append(time.perf_counter() - t0)
        counts.append(s.n_complex)
        reals.append(len(s.t))
        reruns += s.reruns > 0
        if len(s.t):
            res_max = max(res_max, float(np.max(s.residual)))
        found = len(s.t) and np.min(np.max(np.abs(s.t - t), axis=1) + np.max(np.abs(s.R - R), axis=(1, 2))) < 1e-8
        if not found:
            lost.append(i)
        if s.n_complex != 40:
            misses.append(
                {"instance": i, "n_complex": s.n_complex, "paths_failed": s.paths_failed, "n_infinite": s.n_infinite,
                 "n_singular": s.n_singular, "reruns": s.reruns}
            )  # fmt: skip
            print("miss:", misses[-1], flush=True)
        if (i + 1 - args.first) % 1000 == 0:
            print(f"{i + 1} instances: {np.mean(np.array(counts) == 40):.4%} with 40, {len(misses)} misses, "
                  f"median {1e3 * np.median(times):.1f} ms", flush=True)  # fmt: skip
    counts, reals = np.array(counts), np.array(reals)
    # cross-check: an independent tracker, gamma and start system
    S2 = alt_start()
    agree, checked = 0, 0
    for i in range(args.first, args.first + min(args.sample, args.n)):
        a, b, L, _, _ = instance(args.seed, i)
        s1 = solve_geometry(a, b, L)
        s2 = solve_geometry(a, b, L, gamma_index=5, rk4=True, start=S2)
        checked += 1
        k1 = np.concatenate([s1.R.reshape(-1, 9), s1.t], axis=1)
        k2 = np.concatenate([s2.R.reshape(-1, 9), s2.t], axis=1)
        agree += s1.n_complex == s2.n_complex and same_sets(k1, k2)
    # Newton agreement on the reference design
    d = HexapodDesign.default()
    rng = np.random.default_rng(args.seed)
    box = np.array([0.15, 0.15, 0.12, 0.3, 0.3, 0.45])
    poses = d.home_pose + rng.uniform(-1, 1, (4 * args.sample, 6)) * box
    poses = poses[workspace_margins(d, poses).inside][: args.sample] if args.sample else poses[:0]
    newton_ok, newton_match, api_times = 0, 0, []
    for p in poses:
        b = inverse_kinematics(d, p).b
        try:
            fk = forward_kinematics(d, b, d.home_pose).pose
        except HexapodError:
            continue
        newton_ok += 1
        t0 = time.perf_counter()
        m = assembly_modes(d, b)
        api_times.append(time.perf_counter() - t0)
        newton_match += se3_distance(m.nearest(d.home_pose)[None], fk, d.characteristic_length)[0] < 1e-9
    hist = {int(k): int(v) for k, v in zip(*np.unique(reals, return_counts=True), strict=True)}
    result = {
        "instances": args.n,
        "first": args.first,
        "fraction_40": float(np.mean(counts == 40)),
        "misses": misses,
        "generating_pose_lost": lost,
        "instances_with_reruns": int(reruns),
        "real_solution_histogram": hist,
        "max_residual_m": res_max,
        "median_ms": 1e3 * float(np.median(times)),
        "p90_ms": 1e3 * float(np.percentile(times, 90)),
        "cross_check": {"instances": checked, "agree": int(agree), "alt_start": S2 is not None},
        "newton": {"poses": len(poses), "newton_converged": newton_ok, "nearest_mode_is_newtons": int(newton_match)},
        "reference_design_api_median_ms": 1e3 * float(np.median(api_times)) if api_times else None,
        "info": machine_info(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    name = "assembly_modes_correctness" + (f"_{args.first}" if args.first else "")
    atomic_write(args.out / f"{name}.json", json.dumps(result, indent=2))
    print(json.dumps({k: v for k, v in result.items() if k != "info"}, indent=2))
    return result


if __name__ == "__main__":
    main()
