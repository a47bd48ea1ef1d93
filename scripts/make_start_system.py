"""Regenerate ``hexapod_pin/data/start_system_66.npz``: a generic complex 6-6 instance with all 40 solutions.

Method (monodromy): draw random complex anchors, a random complex Study point ``z0`` on the Study quadric and
the patch, and choose the squared leg lengths so that ``z0`` solves the instance ``p0``. Then loop
``p0 -> p1 -> p2 -> p0`` through two fresh random complex instances, tracking every known solution
(:func:`hexapod_pin.homotopy_kernel.track_paths`); the loop's permutation of the solutions brings new ones.
Stop when 40 are known and ``--quiet-loops`` further loops brought none. Then check: every solution is a
nonsingular root, and a total of 40 agrees with the theory (Wampler 1996; Raghavan 1993).

Run: ``python scripts/make_start_system.py [--seed 2026] [--out hexapod_pin/data/start_system_66.npz]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hexapod_pin import homotopy_kernel as hk
from hexapod_pin.study_solver import DISTINCT_TOL, _projective_key, _rcond, leg_parameters

OUT = Path(__file__).resolve().parents[1] / "hexapod_pin" / "data" / "start_system_66.npz"


def cnormal(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return (rng.normal(size=shape) + 1j * rng.normal(size=shape)) / np.sqrt(2.0)


def random_params(rng: np.random.Generator) -> np.ndarray:
    return leg_parameters(cnormal(rng, 6, 3), cnormal(rng, 6, 3), cnormal(rng, 6))


def seeded_instance(rng: np.random.Generator, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A random complex instance ``par (6, 7)`` with one known solution ``z0 (8,)`` on the patch ``c . z = 1``."""
    e, g = cnormal(rng, 4), cnormal(rng, 4)
    g = g - (g @ e) / (e @ e) * e  # on the Study quadric g . e = 0
    a, b = cnormal(rng, 6, 3), cnormal(rng, 6, 3)
    par = leg_parameters(a, b, np.zeros(6))
    for k in range(6):
        d, s = par[k, :3], par[k, 3:6]
        De = np.concatenate([[-(d @ e[1:])], e[0] * d - np.cross(s, e[1:])])
        v = g + De
        par[k, 6] = (v @ v) / (e @ e)
    z0 = np.concatenate([e, g])
    return par, z0 / (c @ z0)


def sorted_gammas(gammas: np.ndarray) -> np.ndarray:
    """The gammas ordered by ``| |arg gamma| - pi / 2 |``, ascending (stable)."""
    return gammas[np.argsort(np.abs(np.abs(np.angle(gammas)) - np.pi / 2), kind="stable")]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--quiet-loops", type=int, default=5)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    c = cnormal(rng, 8)
    par0, z0 = seeded_instance(rng, c)
    sols = [z0]
    quiet, loops, t0 = 0, 0, time.perf_counter()
    while quiet < args.quiet_loops and loops < 500:
        loops += 1
        p1, p2 = random_params(rng), random_params(rng)
        z = np.array(sols)
        ok = np.ones(len(z), bool)
        for pa, pb in ((par0, p1), (p1, p2), (p2, par0)):
            ends = np.empty_like(z)
            st, steps = np.empty(len(z), np.int64), np.empty(len(z), np.int64)
            hk.track_paths(np.ascontiguousarray(z), pa, pb, c, 1.0 + 0j, ends, st, steps, np.empty_like(steps))
            ok &= st == hk.TRACK_OK
            z = ends
        known = _projective_key(np.array(sols))
        added = 0
        for zi in z[ok]:
            k = _projective_key(zi[None])[0]
            if np.min(np.max(np.abs(known - k), axis=1)) > DISTINCT_TOL:
                sols.append(zi)
                known = np.vstack([known, k])
                added += 1
        quiet = quiet + 1 if added == 0 and len(sols) >= 40 else 0
        print(f"loop {loops}: {len(sols)} solutions (+{added}), {np.count_nonzero(~ok)} failed paths")
    z = np.array(sols)
    F = np.empty(8, dtype=np.complex128)
    res = np.array([hk.polish(np.ascontiguousarray(zi), par0, c, 3, F) for zi in z])
    rc = _rcond(z, par0, c)
    print(f"{len(z)} solutions after {loops} loops ({time.perf_counter() - t0:.1f} s); max |F| {res.max():.1e}, "
          f"min rcond {rc.min():.1e}")  # fmt: skip
    if len(z) != 40:
        raise SystemExit(f"monodromy found {len(z)} solutions, expected 40")
    # Move the solutions to a start instance near the normalised real instances that the solver meets (anchors of
    # RMS radius 1 about their centroids, squared leg lengths of a few units), with complex noise that keeps it
    # generic: shorter paths to the targets than from the monodromy's instance.
    a = rng.uniform(-1.2, 1.2, (6, 3)) + 0.3j * rng.normal(size=(6, 3))
    b = rng.uniform(-1.2, 1.2, (6, 3)) + 0.3j * rng.normal(size=(6, 3))
    s = rng.uniform(2.0, 5.0, 6) + 0.5j * rng.normal(size=6)
    par = leg_parameters(a, b, s)
    ends = np.empty_like(z)
    st, steps = np.empty(len(z), np.int64), np.empty(len(z), np.int64)
    hk.track_paths(
        np.ascontiguousarray(z), par0, par, c, np.exp(2j * np.pi * rng.uniform()), ends, st, steps, np.empty_like(steps)
    )
    keep = np.unique(np.round(_projective_key(ends), 6), axis=0)
    rc = _rcond(ends, par, c)
    print(f"moved to the start instance: {len(keep)} distinct, status {np.bincount(st)}, min rcond {rc.min():.1e}")
    if len(keep) != 40 or np.any(st != hk.TRACK_OK):
        raise SystemExit("moving the solutions to the start instance failed; try another --seed")
    par0, z = par, ends
    gammas = np.exp(2j * np.pi * rng.uniform(size=16))
    # the solver tries them in this order: arcs near arg(gamma) = +-90 deg first (about 8 % fewer steps per path
    # than the first random one; arcs near arg(gamma) = 180 deg swing far from the segment and take the most)
    gammas = sorted_gammas(gammas)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, par=par0, c=c, z=z, gammas=gammas, seed=args.seed)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
