"""All solutions of the 6-6 direct kinematics for raw geometry, by parameter homotopy in Study coordinates.

The formulation is in ``docs/assembly_modes.md`` and :mod:`hexapod_pin._kernels.homotopy`. This module holds the
geometry-level solver (:func:`solve_geometry`): it normalises the instance, tracks the 40 stored start solutions
(``data/start_system_66.npz``, made by ``scripts/make_start_system.py``) to it, re-runs failed or colliding paths
on fresh gammas, and sorts the endpoints into distinct complex solutions and real poses. The design-level API,
with the workspace flags, is :mod:`hexapod_pin.kinematics.assembly_modes`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .._kernels import homotopy as hk
from .._kernels import homotopy_endpoints as he
from .._kernels import homotopy_newton_lanes as hn
from .._kernels.homotopy_rk4 import track_paths_rk4
from ..errors import DesignError

#: The stored generic complex instance with its 40 solutions.
START_SYSTEM_FILE = Path(__file__).resolve().parents[1] / "data" / "start_system_66.npz"
#: The number of complex solutions of a generic 6-6 platform.
GENERIC_SOLUTION_COUNT = 40
#: Two endpoints closer than this (relative, in projective Study coordinates) are one solution.
DISTINCT_TOL = 1e-6
#: A solution is real when its imaginary part, after scaling out the projective factor, is below this (relative).
REAL_TOL = 1e-7
#: Rounds of all 40 paths on fresh gammas while some still fail.
MAX_RERUNS = 4
#: Up to this many paths gone to infinity call for a fresh round (a generic instance loses one or two that way
#: at most, a special design many: the reference design 12).
MAX_LOST = 4
#: The tracker's step-size target: the first Newton correction after a predictor step (relative); a re-run of a
#: failed or colliding path uses a 100 times smaller one.
PREDICTOR_TARGET = 1e-3
#: An endpoint whose Jacobian's reciprocal condition estimate is below this is singular (not isolated or multiple).
SINGULAR_RCOND = 1e-10


@dataclass(frozen=True)
class StartSystem:
    """A generic complex instance: leg parameters ``par (6, 7)``, patch ``c (8,)``, solutions ``z (40, 8)``."""

    par: np.ndarray
    c: np.ndarray
    z: np.ndarray
    gammas: np.ndarray


@lru_cache(maxsize=1)
def start_system() -> StartSystem:
    """The stored start system (loaded once)."""
    with np.load(START_SYSTEM_FILE) as f:
        return StartSystem(
            np.ascontiguousarray(f["par"]), np.ascontiguousarray(f["c"]), np.ascontiguousarray(f["z"]),
            np.ascontiguousarray(f["gammas"]),
        )  # fmt: skip


def leg_parameters(platform: np.ndarray, base: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The kernel's leg parameters ``(6, 7)`` complex: ``d = a - b``, ``sigma = a + b`` and ``s`` (squared length),
    from platform anchors ``a (6, 3)`` in {M}, base anchors ``b (6, 3)`` and ``s (6,)``."""
    par = np.empty((6, 7), dtype=np.complex128)
    par[:, 0:3] = platform - base
    par[:, 3:6] = platform + base
    par[:, 6] = s
    return par


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Quaternion product ``p q`` of ``(..., 4)`` arrays ``(w, x, y, z)`` (real or complex)."""
    pw, pv, qw, qv = p[..., :1], p[..., 1:], q[..., :1], q[..., 1:]
    w = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    return np.concatenate([w, pw * qv + qw * pv + np.cross(pv, qv)], axis=-1)


def study_from_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Study coordinates ``(e, g)`` ``(8,)`` of a rotation ``R (3, 3)`` and translation ``t (3,)``: ``g = t e``."""
    from ..rotations import quaternion_from_matrix

    q = quaternion_from_matrix(R)  # (x, y, z, w)
    e = np.array([q[3], q[0], q[1], q[2]])
    return np.concatenate([e, quat_mul(np.concatenate([[0.0], t]), e)])


def pose_from_study(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations ``(..., 3, 3)`` and translations ``(..., 3)`` of real Study coordinates ``(..., 8)``."""
    e, g = z[..., :4], z[..., 4:]
    n = np.sum(e * e, axis=-1)
    w, v = e[..., 0], e[..., 1:]
    R = (w * w - np.sum(v * v, axis=-1))[..., None, None] * np.eye(3)
    R = R + 2.0 * v[..., :, None] * v[..., None, :]
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    R = (R + 2.0 * w[..., None, None] * K) / n[..., None, None]
    econj = e * np.array([1.0, -1.0, -1.0, -1.0])
    t = quat_mul(g, econj)[..., 1:] / n[..., None]
    return R, t


@dataclass(frozen=True)
class GeometrySolution:
    """Result of :func:`solve_geometry`.

    Attributes:
        R: rotations of the real solutions, ``(K, 3, 3)``; t: their translations ``(K, 3)`` [m], base frame.
        residual: ``max_i |leg length - b_i|`` of each real solution, ``(K,)`` [m].
        singular: which real solutions are singular roots (``F_z`` rank-deficient), ``(K,)`` bool.
        complex_solutions: the distinct finite solutions in Study coordinates of the normalised instance (anchors
            about their centroids, scaled to an RMS radius of 1), ``(M, 8)``.
        n_complex: ``M``; n_singular: how many of them are singular roots.
        n_infinite: paths that went to infinity (the design has fewer finite solutions than 40).
        paths_failed: paths that failed after every re-run; reruns: re-run rounds made.
    """

    R: np.ndarray
    t: np.ndarray
    residual: np.ndarray
    singular: np.ndarray
    complex_solutions: np.ndarray
    n_complex: int
    n_singular: int
    n_infinite: int
    paths_failed: int
    reruns: int


def _normalisation(platform: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    cp, cb = platform.mean(axis=0), base.mean(axis=0)
    scale = float(np.sqrt(0.5 * (np.mean(np.sum((platform - cp) ** 2, 1)) + np.mean(np.sum((base - cb) ** 2, 1)))))
    return cp, cb, scale


def check_architecture_once(platform: np.ndarray, base: np.ndarray) -> None:
    """:func:`check_architecture`, remembered for the last few geometries that passed (it depends on the anchors
    only: a rigid motion of the base changes no pose's singularity)."""
    a, b = np.ascontiguousarray(platform, dtype=float), np.ascontiguousarray(base, dtype=float)
    _architecture_ok(a.tobytes(), b.tobytes())


@lru_cache(maxsize=64)
def _architecture_ok(platform: bytes, base: bytes) -> bool:
    check_architecture(np.frombuffer(platform).reshape(6, 3), np.frombuffer(base).reshape(6, 3))
    return True


def check_architecture(platform: np.ndarray, base: np.ndarray, rng: np.random.Generator | None = None) -> None:
    """Raise :class:`DesignError` if the geometry is architecturally singular: ``J_p`` is singular at every pose,
    so the direct kinematics has no isolated solutions. Tested at four random poses (a generic design is singular
    at none of them)."""
    rng = np.random.default_rng(1) if rng is None else rng
    cp, cb, scale = _normalisation(platform, base)
    a, b = (platform - cp) / scale, (base - cb) / scale
    worst = np.inf
    for _ in range(4):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R, _ = pose_from_study(np.concatenate([q, np.zeros(4)]))
        t = rng.normal(size=3)
        r = a @ R.T
        legs = t + r - b
        e = legs / np.linalg.norm(legs, axis=1, keepdims=True)
        J = np.hstack([e, np.cross(r, e)])
        sv = np.linalg.svd(J, compute_uv=False)
        worst = min(worst, sv[-1] / sv[0])
    if worst < 1e-10:
        raise DesignError(
            "base_anchors/platform_anchors",
            float(worst),
            "the design is architecturally singular: J_p is singular at every pose (reciprocal condition "
            f"{worst:.1e} at the best of four random poses), so the leg lengths do not determine the pose and the "
            "direct kinematics has infinitely many solutions, not 40",
        )


def _track(
    starts: np.ndarray, par0: np.ndarray, par1: np.ndarray, c: np.ndarray, gamma: complex, rk4: bool = False,
    tight: bool = False,
):  # fmt: skip
    n = starts.shape[0]
    ends = np.empty((n, 8), dtype=np.complex128)
    status, steps, rejects = (np.empty(n, dtype=np.int64) for _ in range(3))
    f = track_paths_rk4 if rk4 else hn.track_paths
    tol = PREDICTOR_TARGET * (1e-2 if tight else 1.0)
    f(np.ascontiguousarray(starts), par0, par1, c, complex(gamma), ends, status, steps, rejects, 2000, 1e-10, tol)
    return ends, status, steps


def _projective_key(z: np.ndarray) -> np.ndarray:
    """``z`` scaled by its largest-modulus component (a canonical representative of the projective point)."""
    k = np.argmax(np.abs(z), axis=-1)
    return z / np.take_along_axis(z, k[..., None], axis=-1)


def _rcond(z: np.ndarray, par: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Reciprocal (1-norm) condition numbers of ``F_z`` at the points ``z (n, 8)``."""
    out = np.empty(len(z))
    hk.reciprocal_conditions(np.ascontiguousarray(z, dtype=np.complex128), par, c, out)
    return out


def _same(z: np.ndarray) -> np.ndarray:
    """``(n, n)`` bool: the points ``z (n, 8)`` that are projectively equal (within :data:`DISTINCT_TOL`)."""
    out = np.empty((len(z), len(z)), dtype=bool)
    hk.same_points(np.ascontiguousarray(_projective_key(z)), DISTINCT_TOL, out)
    return out


def _distinct(z: np.ndarray) -> np.ndarray:
    """Indices of the first of each group of projectively equal points in ``z (n, 8)``."""
    if len(z) == 0:
        return np.zeros(0, dtype=int)
    same = _same(z)
    first = np.argmax(same, axis=1)  # the first index equal to each point
    return np.flatnonzero(first == np.arange(len(z)))


@dataclass(frozen=True)
class TrackReport:
    """Endpoints of :func:`track_all`: the distinct finite solutions ``z (M, 8)`` (normalised units), which of
    them have a singular Jacobian ``singular (M,)`` (a multiple root, or a point of a solution curve), the paths
    that went to infinity or failed, and the re-run rounds."""

    z: np.ndarray
    singular: np.ndarray
    n_infinite: int
    paths_failed: int
    reruns: int


def track_all(
    par1: np.ndarray, gamma_index: int = 0, rk4: bool = False, start: StartSystem | None = None
) -> TrackReport:
    """Track the 40 start solutions to the (normalised) leg parameters ``par1 (6, 7)``.

    A path that failed (step size underflow, too many steps, an endpoint that does not solve the system) and
    every path of a group that ended at one point (some jumped) is re-run on the same gamma with a 100 times
    tighter predictor tolerance (the same path, so the endpoint replaces the old one). If failures or collisions
    remain, all 40 paths are re-run on the next stored gamma and the distinct endpoints of all runs are pooled (a
    fresh gamma may permute which start solution reaches which endpoint), at most :data:`MAX_RERUNS` times or
    until 40 are found. Paths that went to infinity (``TRACK_DIVERGED``) call for a fresh round too when they are at
    most :data:`MAX_LOST` (generic paths that ran off near the patch's hyperplane); a design with fewer than 40
    finite solutions sends many there on every gamma.
    """
    S = start_system() if start is None else start
    g = S.gammas
    pool: list[np.ndarray] = []
    reruns, n_infinite, failed = 0, 0, 0
    for r in range(MAX_RERUNS + 1):
        ends, status, _ = _track(S.z, S.par, par1, S.c, g[(gamma_index + r) % len(g)], rk4)
        redo, fin = np.empty(len(ends), dtype=np.bool_), np.empty(len(ends), dtype=np.bool_)
        # an endpoint must solve the target system; failed paths and colliding good ones are redone
        failed, n_div, n_inf = he.check_round(ends, status, par1, S.c, DISTINCT_TOL, redo, fin)
        if failed:  # the same paths, smaller steps
            bi = np.flatnonzero(redo)
            e2, s2, _ = _track(S.z[bi], S.par, par1, S.c, g[(gamma_index + r) % len(g)], rk4, tight=True)
            ends[bi], status[bi] = e2, s2
            failed, n_div, n_inf = he.check_round(ends, status, par1, S.c, DISTINCT_TOL, redo, fin)
        pool.append(ends[fin])
        # a generic path can pass near the patch's hyperplane and run off: a fresh round finds its solution; a
        # design with fewer finite solutions sends many paths to infinity on every gamma, and is left alone
        few_lost = 0 < n_div <= MAX_LOST
        n_infinite = n_div + n_inf
        # one round's finite endpoints are distinct already (colliding ones are redone, not kept)
        zs = np.concatenate(pool) if len(pool) > 1 else pool[0]
        zs = zs[_distinct(zs)] if len(pool) > 1 else zs
        if (failed == 0 and not few_lost) or len(zs) >= GENERIC_SOLUTION_COUNT or r == MAX_RERUNS:
            break
        reruns += 1
    singular = _rcond(zs, par1, S.c) < SINGULAR_RCOND if len(zs) else np.zeros(0, bool)
    return TrackReport(z=zs, singular=singular, n_infinite=n_infinite, paths_failed=failed, reruns=reruns)


def solve_geometry(
    platform: object, base: object, lengths: object, gamma_index: int = 0, rk4: bool = False,
    start: StartSystem | None = None,
) -> GeometrySolution:  # fmt: skip
    """All solutions of ``|R a_i + t - b_i| = L_i``, ``i = 0..5``, no input checks.

    Args:
        platform: platform anchors ``a (6, 3)`` in {M} [m]; base: base anchors ``b (6, 3)`` in the base frame [m].
        lengths: leg lengths ``L (6,)`` [m], > 0.
        gamma_index: the stored gamma to start with; rk4: track with the RK4 tracker; start: another start system
            (the last three for independent cross-checks).
    """
    a, b, L = np.asarray(platform, float), np.asarray(base, float), np.asarray(lengths, float)
    cp, cb, scale = _normalisation(a, b)
    par1 = leg_parameters((a - cp) / scale, (b - cb) / scale, (L / scale) ** 2)
    rep = track_all(par1, gamma_index, rk4, start)
    zs = rep.z
    m = len(zs)
    real = np.zeros(m, dtype=np.bool_)
    Rs, tn = np.empty((m, 3, 3)), np.empty((m, 3))
    K = he.real_solutions(np.ascontiguousarray(zs), par1, REAL_TOL, real, Rs, tn) if m else 0
    Rs = Rs[:K]
    ts = scale * tn[:K] - Rs @ cp + cb
    legs = np.linalg.norm(np.einsum("kij,nj->kni", Rs, a) + ts[:, None, :] - b, axis=-1)
    return GeometrySolution(
        R=Rs,
        t=ts,
        residual=np.max(np.abs(legs - L), axis=-1) if len(ts) else np.zeros(0),
        singular=rep.singular[real],
        complex_solutions=zs,
        n_complex=len(zs),
        n_singular=int(np.count_nonzero(rep.singular)),
        n_infinite=rep.n_infinite,
        paths_failed=rep.paths_failed,
        reruns=rep.reruns,
    )
