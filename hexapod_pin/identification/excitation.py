"""Excitation for payload identification: a periodic Fourier-series motion of the platform's six DOF, optimised
for the condition number of the stacked payload regressor within the machine's limits.

The motion (per DOF ``k`` of the Cardan pose ``(x, y, z, alpha, beta, gamma)`` in {I}, base at rest):

    pose_k(t) = center_k + sum_{l=1..L} a_kl sin(l w t) + b_kl cos(l w t),      w = 2 pi f_0

is periodic with period ``1 / f_0``; its derivatives are analytic. :func:`optimise_excitation` minimises
``log10 cond(W D^-1)`` over the coefficients, where ``W`` stacks the regressor
(:func:`~hexapod_pin.identification.regressor.payload_regressor`) over one period and ``D`` scales its columns to
unit norm (the condition number is then independent of the parameters' units). Constraints, at every sample of
the period:

- the workspace (stroke, U-joint and spherical-joint angles, ``cond(J_p)``): normalised margin
  (:func:`~hexapod_pin.kinematics.workspace.workspace_margins`) at least ``workspace_margin``;
- the leg speed ``|b_dot| <= speed_fraction P omega_max`` (the motor's rated speed);
- the servo moments of the design's nominal payload ``|M| <= torque_fraction M_peak``, and their RMS per leg at most
  the continuous torque.

scipy's SLSQP does the optimisation from seeded random coefficients (shrunk until feasible), so a seed gives the
same motion every time. The optimisation samples ``samples`` points per period; the result is then checked on a
grid of ``check_samples`` points and shrunk (amplitudes times 0.98 per step) until it holds there too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from .._checks import as_array, as_count, as_positive, require_design
from ..design.hexapod import HexapodDesign
from ..dynamics.platform import inverse_dynamics
from ..errors import ConvergenceError, InputError, SingularityError, WorkspaceError
from ..kinematics.inverse import leg_velocities
from ..kinematics.workspace import workspace_margins
from ..simulation.trajectories import Motion
from .regressor import payload_regressor

#: Default amplitude scale of the initial coefficients per DOF [m, m, m, rad, rad, rad] (then shrunk to fit).
DEFAULT_SCALE = (0.01, 0.01, 0.01, 0.03, 0.03, 0.03)


@dataclass(frozen=True, eq=False)
class FourierExcitation(Motion):
    """A periodic Fourier-series platform motion (see the module docstring).

    Attributes:
        center: the mean pose ``(6,)`` in {I} [m, rad].
        base_frequency: ``f_0`` [Hz] (> 0): the period is ``1 / f_0``.
        sin, cos: coefficients ``a, b`` of shape ``(6, L)`` [m, rad], ``L >= 1`` harmonics.
    """

    center: np.ndarray
    base_frequency: float
    sin: np.ndarray
    cos: np.ndarray
    _orders: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = as_array(self.center, "center", (6,))
        if c.shape != (6,):
            raise InputError(f"center: expected shape (6,), got {c.shape}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "base_frequency", as_positive(self.base_frequency, "base_frequency"))
        a, b = as_array(self.sin, "sin", ()), as_array(self.cos, "cos", ())
        if a.ndim != 2 or a.shape[0] != 6 or a.shape[1] < 1 or b.shape != a.shape:
            raise InputError(f"sin, cos: expected two arrays of shape (6, L), L >= 1, got {a.shape} and {b.shape}")
        object.__setattr__(self, "sin", a)
        object.__setattr__(self, "cos", b)
        object.__setattr__(self, "_orders", np.arange(1, a.shape[1] + 1, dtype=float))

    @property
    def harmonics(self) -> int:
        """``L``, the number of harmonics."""
        return int(self.sin.shape[1])

    @property
    def period(self) -> float:
        """``1 / f_0`` [s]."""
        return 1.0 / self.base_frequency

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2.0 * math.pi * self.base_frequency * self._orders  # (L,)
        s, c = np.sin(t[:, None] * w), np.cos(t[:, None] * w)  # (N, L)
        a, b = self.sin, self.cos
        pose = self.center + s @ a.T + c @ b.T
        rate = (c * w) @ a.T - (s * w) @ b.T
        acc = -(s * w**2) @ a.T - (c * w**2) @ b.T
        return pose, rate, acc


@dataclass(frozen=True)
class ExcitationResult:
    """An optimised excitation.

    Attributes:
        motion: the :class:`FourierExcitation`.
        condition_number: ``cond(W D^-1)`` over one period (the optimisation's grid).
        initial_condition_number: the same for the feasible random start.
        limits: the checks on the fine grid (:func:`excitation_limits`).
        iterations: SLSQP iterations; message: SLSQP's message.
    """

    motion: FourierExcitation
    condition_number: float
    initial_condition_number: float
    limits: dict
    iterations: int
    message: str


def parameter_scales(design: HexapodDesign) -> np.ndarray:
    """``D (10,)``: the scale of each parameter for the condition number, ``[1, l, l, l, l^2 ...]`` with ``l`` the
    platform's radius (the largest distance of a platform joint from the TCP) [m]: the columns of ``W D`` are the
    moments per kilogram placed at distance ``l``."""
    ell = float(np.max(np.linalg.norm(design.platform_anchors, axis=-1)))
    return np.array([1.0, ell, ell, ell] + [ell**2] * 6)


def scaled_condition_number(W: np.ndarray, scales: np.ndarray) -> float:
    """``cond(W D)`` of a stacked regressor ``(..., 10)`` with ``D = diag(scales)`` (:func:`parameter_scales`)."""
    Y = np.asarray(W, dtype=float).reshape(-1, W.shape[-1]) * scales
    sv = np.linalg.svd(Y, compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0.0 else math.inf


def _terms(design: HexapodDesign, pose: np.ndarray, twist: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per sample of a flat batch ``(N, 6)``: the workspace margin, the speed and torque ratios ``(N,)``, the
    moments ``(N, 6)`` and the regressor ``(N, 6, 10)`` (one batched call of each)."""
    margins = workspace_margins(design, pose).margin
    speed = np.max(np.abs(leg_velocities(design, pose, twist)), axis=-1) / (design.pitch * design.motor_speed_max)
    M = inverse_dynamics(design, pose, twist, acc, check_workspace=False).servo_moments
    torque = np.max(np.abs(M), axis=-1) / design.motor_torque_peak
    W = payload_regressor(design, pose, twist, acc, check_workspace=False)
    return margins, speed, torque, M, W


def excitation_limits(design: HexapodDesign, motion: Motion, t: object) -> dict:
    """The limit checks of ``motion`` sampled at ``t (N,)`` [s], base at rest (the constraints of the module
    docstring, as ratios: within the limits while each ``*_ratio`` is <= 1 and the margin >= the one asked for).

    Returns a dict: ``workspace_margin`` (smallest normalised margin), ``speed_ratio`` (largest ``|b_dot|`` over
    ``P omega_max``), ``torque_ratio`` (largest ``|M|`` over the peak torque), ``rms_torque_ratio`` (largest RMS per
    leg over the continuous torque).
    """
    require_design(design)
    s = motion.sample(t)
    margins, speed, torque, M, _ = _terms(design, s.pose, s.twist, s.acceleration)
    return {
        "workspace_margin": float(np.min(margins)),
        "speed_ratio": float(np.max(speed)),
        "torque_ratio": float(np.max(torque)),
        "rms_torque_ratio": float(np.max(np.sqrt(np.mean(M**2, axis=0))) / design.motor_torque_continuous),
    }


def _within(lim: dict, margin: float, speed: float, torque: float) -> bool:
    return (
        lim["workspace_margin"] >= margin
        and lim["speed_ratio"] <= speed
        and lim["torque_ratio"] <= torque
        and lim["rms_torque_ratio"] <= 1.0
    )


def optimise_excitation(
    design: HexapodDesign,
    *,
    base_frequency: float = 0.5,
    harmonics: int = 5,
    seed: int = 0,
    maxiter: int = 40,
    samples: int = 80,
    check_samples: int = 2000,
    workspace_margin: float = 0.1,
    speed_fraction: float = 0.8,
    torque_fraction: float = 0.8,
    scale: object = DEFAULT_SCALE,
) -> ExcitationResult:
    """The Fourier excitation of ``design`` with the smallest scaled regressor condition number found.

    Args:
        design: the machine (its payload is the nominal one for the torque limits).
        base_frequency: ``f_0`` [Hz]; harmonics: ``L``; seed: the random start's seed.
        maxiter: SLSQP iterations (0: the feasible random start as it is).
        samples: points per period of the optimisation; check_samples: of the final check.
        workspace_margin: the smallest normalised workspace margin (0..1); speed_fraction, torque_fraction: the
            share of the rated speed and the peak torque allowed (0..1].
        scale: the random start's amplitude per DOF ``(6,)`` [m, rad].
    Raises:
        InputError: bad arguments; ConvergenceError: no feasible start (the limits leave no room to move).
    """
    require_design(design)
    f0 = as_positive(base_frequency, "base_frequency")
    L = as_count(harmonics, "harmonics", 1, 50)
    seed = as_count(seed, "seed", 0)
    maxiter = as_count(maxiter, "maxiter", 0, 10_000)
    n = as_count(samples, "samples", 4, 100_000)
    n_check = as_count(check_samples, "check_samples", 4, 1_000_000)
    margin = as_positive(workspace_margin, "workspace_margin")
    speed, torque = as_positive(speed_fraction, "speed_fraction"), as_positive(torque_fraction, "torque_fraction")
    if margin >= 1.0 or speed > 1.0 or torque > 1.0:
        raise InputError("workspace_margin must be < 1, speed_fraction and torque_fraction <= 1")
    sc = as_array(scale, "scale", (6,))
    if sc.shape != (6,) or np.any(sc <= 0.0):
        raise InputError(f"scale: expected 6 positive amplitudes, got {sc}")
    center = np.array(design.home_pose, dtype=float)
    t = np.arange(n) / (n * f0)
    unit = np.repeat(sc[:, None] / np.arange(1, L + 1), 2, axis=1)  # (6, 2L): harmonic l's amplitude scale / l

    def motion_of(x: np.ndarray) -> FourierExcitation:
        c = x.reshape(6, 2 * L) * unit
        return FourierExcitation(center, f0, c[:, 0::2], c[:, 1::2])

    scales = parameter_scales(design)
    nx = 6 * 2 * L

    def batch(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Costs ``(K,)`` and constraints ``(K, 3 n + 1)`` of coefficient vectors ``X (K, nx)``, in one batch."""
        K = X.shape[0]
        samples = [motion_of(x).sample(t) for x in X]
        pose, twist, acc = (np.concatenate([getattr(s, k) for s in samples]) for k in ("pose", "twist", "acceleration"))
        try:
            margins, spd, trq, M, W = _terms(design, pose, twist, acc)
        except (WorkspaceError, SingularityError):  # far outside (a leg of zero length, singular): one by one
            if K == 1:
                return np.array([20.0]), np.full((1, 3 * n + 1), -1.0)
            parts = [batch(x[None]) for x in X]
            return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        rms = np.max(np.sqrt(np.mean(M.reshape(K, n, 6) ** 2, axis=1)), axis=-1) / design.motor_torque_continuous
        W = W.reshape(K, n * 6, 10)
        cost = np.array([math.log10(min(scaled_condition_number(w, scales), 1e20)) for w in W])
        cons = np.concatenate(
            [
                margins.reshape(K, n) - margin,
                1.0 - spd.reshape(K, n) / speed,
                1.0 - trq.reshape(K, n) / torque,
                1.0 - rms[:, None],
            ],
            axis=1,
        )
        return cost, cons

    cache: dict = {}
    step = 1e-6

    def evaluate(x: np.ndarray, gradient: bool = False) -> tuple:
        key = (x.tobytes(), gradient)
        if key not in cache:
            X = x[None] if not gradient else np.vstack([x, x + step * np.eye(nx)])
            cost, cons = batch(X)
            out = (cost[0], cons[0])
            if gradient:  # forward differences, every perturbed motion in the same batched calls
                out += ((cost[1:] - cost[0]) / step, ((cons[1:] - cons[0]) / step).T)
            if len(cache) > 8:
                cache.clear()
            cache[key] = out
        return cache[key]

    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal(6 * 2 * L)
    for _ in range(60):  # shrink the random start until it is feasible
        if np.all(evaluate(x0)[1] >= 0.0):
            break
        x0 = 0.8 * x0
    else:
        raise ConvergenceError(
            "no feasible excitation start: the limits leave no room to move the platform", 60, math.nan
        )
    cost0 = evaluate(x0)[0]
    x, iterations, message = x0, 0, "not optimised (maxiter = 0)"
    if maxiter:
        res = minimize(
            lambda x: evaluate(x)[0],
            x0,
            jac=lambda x: evaluate(x, True)[2],
            method="SLSQP",
            constraints=[{"type": "ineq", "fun": lambda x: evaluate(x)[1], "jac": lambda x: evaluate(x, True)[3]}],
            options={"maxiter": maxiter, "ftol": 1e-4},
        )
        iterations, message = int(res.nit), str(res.message)
        if np.all(evaluate(res.x)[1] >= -1e-9) and evaluate(res.x)[0] <= cost0:
            x = res.x
    t_check = np.arange(n_check) / (n_check * f0)
    for _ in range(200):  # the fine grid: shrink until every limit holds between the optimisation's samples too
        lim = excitation_limits(design, motion_of(x), t_check)
        if _within(lim, margin, speed, torque):
            break
        x = 0.98 * x
    else:  # pragma: no cover - the start was feasible on the coarse grid, so shrinking ends inside
        raise ConvergenceError("the excitation could not be brought within the limits on the fine grid", 200, math.nan)
    motion = motion_of(x)
    s = motion.sample(t)
    W = payload_regressor(design, s.pose, s.twist, s.acceleration, check_workspace=False)
    return ExcitationResult(motion, scaled_condition_number(W, scales), 10.0**cost0, lim, iterations, message)


__all__ = [
    "DEFAULT_SCALE",
    "ExcitationResult",
    "FourierExcitation",
    "excitation_limits",
    "optimise_excitation",
    "parameter_scales",
    "scaled_condition_number",
]
