"""Band-limited noise of the base (the paper's study 1 excitation): a seeded multisine with a flat spectrum up to
``f_max`` and its exact peak, plus the tilt that moves a plate's border by a given displacement."""

from __future__ import annotations

import operator
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .._checks import as_array, as_non_negative, as_positive
from ..design.reference import BASE_PLATE_RADIUS
from ..errors import InputError
from .trajectories import Motion, _dof_index, _frozen, _pose6, _zeros_like_t

#: Peak search of :class:`BandLimitedNoise`: grid points per period of the highest line before Newton refinement.
PEAK_GRID_PER_PERIOD = 20


#: Newton iterations on ``x'(t) = 0`` from each candidate grid point; quadratic convergence from within one
#: grid step (1/20 of the shortest period) reaches double precision in 3-5 steps, 8 leave margin.
PEAK_NEWTON_ITERATIONS = 8


#: Time samples per block when evaluating a multisine: bounds the temporary ``(block, n_lines)`` arrays.
_BLOCK = 8192


#: Relative slack when deciding whether ``k / duration`` lies on a band edge (``f_max = 5``, ``duration = 10``
#: must include ``k = 50`` despite the rounding of ``5 * 10``).
_BAND_EDGE_RTOL = 1e-9


def _multisine(
    t: np.ndarray, frequencies: np.ndarray, phases: np.ndarray, amplitudes: np.ndarray, period: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x_d(t) = a_d sum_k sin(2 pi f_k t + phi_dk)`` and its two derivatives, each ``(N, n)``.

    Args:
        t: ``(N,)`` [s]; reduced modulo ``period`` first (every ``f_k`` is a multiple of ``1 / period``), so that
            the result is periodic to rounding for any ``t``.
        frequencies: ``(K,)`` [Hz]; phases: ``(n, K)`` [rad]; amplitudes: ``(n,)``.
    Uses ``sin(a + phi) = sin a cos phi + cos a sin phi``: ``N K`` sines and cosines, then matrix products.
    """
    t_red = t - period * np.floor(t / period)
    w = 2.0 * np.pi * frequencies
    cp, sp = np.cos(phases).T, np.sin(phases).T  # (K, n)
    out = [np.empty((len(t), len(amplitudes))) for _ in range(3)]
    for i in range(0, len(t), _BLOCK):
        a = np.outer(t_red[i : i + _BLOCK], w)
        sa, ca = np.sin(a), np.cos(a)
        out[0][i : i + _BLOCK] = sa @ cp + ca @ sp
        out[1][i : i + _BLOCK] = (ca * w) @ cp - (sa * w) @ sp
        out[2][i : i + _BLOCK] = -((sa * w**2) @ cp + (ca * w**2) @ sp)
    return out[0] * amplitudes, out[1] * amplitudes, out[2] * amplitudes


def _multisine_peaks(frequencies: np.ndarray, phases: np.ndarray, period: float) -> np.ndarray:
    """Peak ``max_t |sum_k sin(2 pi f_k t + phi_dk)|`` over one period for each row of ``phases``, ``(n,)``.

    A grid of :data:`PEAK_GRID_PER_PERIOD` points per period of the highest line, then Newton on ``x' = 0`` from
    every grid point within ``D`` of the grid maximum, ``D = (1/2) sum_k (2 pi f_k)^2 (dt/2)^2`` bounding how far
    the grid point nearest the true peak can fall below it. Each Newton step is clipped to one grid step. The
    result is the largest value found, never below the grid maximum; it equals the true peak to rounding.
    """
    n_grid = max(64, int(np.ceil(PEAK_GRID_PER_PERIOD * frequencies.max() * period)))
    dt = period / n_grid
    t = np.arange(n_grid) * dt
    ones = np.ones(len(phases))
    x = np.abs(_multisine(t, frequencies, phases, ones, period)[0])  # (n_grid, n)
    grid_max = x.max(axis=0)
    D = 0.5 * np.sum((2.0 * np.pi * frequencies) ** 2) * (0.5 * dt) ** 2
    peaks = grid_max.copy()
    for d in range(len(phases)):
        cand = t[x[:, d] >= grid_max[d] - D]
        tc = cand.copy()
        ph = phases[d : d + 1]
        for _ in range(PEAK_NEWTON_ITERATIONS):
            _, xd, xdd = _multisine(tc, frequencies, ph, ones[:1], period)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(xdd[:, 0] != 0.0, -xd[:, 0] / xdd[:, 0], 0.0)
            tc = np.clip(tc + np.clip(step, -dt, dt), cand - dt, cand + dt)
        val = np.abs(_multisine(tc, frequencies, ph, ones[:1], period)[0][:, 0])
        peaks[d] = max(grid_max[d], float(val.max()))
    return peaks


@dataclass(frozen=True, eq=False)
class BandLimitedNoise(Motion):
    """Seeded band-limited noise on chosen pose coordinates: a multisine with a requested peak.

    For each coordinate ``dofs[j]``::

        pose[:, dofs[j]] = center[dofs[j]] + a_j sum_k sin(2 pi f_k t + phi_jk),   f_k = k / duration,

    over every integer ``k >= 1`` with ``f_min <= k / duration <= f_max``: equal-amplitude lines filling the band,
    so the signal is periodic over ``duration`` and a sample over exactly one ``duration`` has its whole spectrum
    in the band. The phases ``phi_jk`` are uniform in ``[0, 2 pi)`` from ``np.random.default_rng(seed)``, drawn
    as one ``(len(dofs), K)`` array (independent per coordinate). ``a_j`` is chosen so that
    ``max_t |pose[:, dofs[j]] - center[dofs[j]]| = amplitude_j`` (peak found to rounding, see
    :func:`_multisine_peaks`). The other coordinates stay at ``center``.

    Attributes:
        dofs: distinct pose indices 0..5 (x, y, z, alpha, beta, gamma), non-empty.
        amplitude: peak per coordinate, a scalar or ``(len(dofs),)``, >= 0 [m or rad].
        duration: period [s], > 0.
        seed: non-negative integer seed.
        f_max: upper band edge [Hz], > 0 (default 5 Hz, the paper's band).
        f_min: lower band edge [Hz], >= 0; ``None`` = ``1 / duration``, the lowest non-constant line.
        center: pose ``(6,)`` [m, rad] about which the noise moves.
        frequencies: the lines ``f_k``, ``(K,)`` [Hz] (derived).
        phases: ``phi_jk``, ``(len(dofs), K)`` [rad] (derived).
        line_amplitudes: ``a_j``, ``(len(dofs),)`` (derived).
        rms: RMS over one period about the centre, ``a_j sqrt(K / 2)``, ``(len(dofs),)`` (derived).
    """

    dofs: Sequence[int]
    amplitude: float | np.ndarray
    duration: float
    seed: int
    f_max: float = 5.0
    f_min: float | None = None
    center: np.ndarray = field(default_factory=lambda: np.zeros(6))
    frequencies: np.ndarray = field(init=False, repr=False)
    phases: np.ndarray = field(init=False, repr=False)
    line_amplitudes: np.ndarray = field(init=False, repr=False)
    rms: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        try:
            raw = list(self.dofs)  # type: ignore[arg-type]
        except TypeError as e:
            raise InputError(f"dofs: expected a sequence of pose indices 0..5, got {self.dofs!r}") from e
        dofs = tuple(_dof_index(d, "dofs") for d in raw)
        if not dofs:
            raise InputError("dofs: at least one pose index is needed")
        if len(set(dofs)) != len(dofs):
            raise InputError(f"dofs: indices must be distinct, got {dofs}")
        set_(self, "dofs", dofs)
        amp = as_array(self.amplitude, "amplitude", ())
        if amp.ndim == 0:
            amp = np.full(len(dofs), float(amp))
        if amp.shape != (len(dofs),):
            raise InputError(f"amplitude: expected a scalar or shape ({len(dofs)},), got {amp.shape}")
        if np.any(amp < 0.0):
            raise InputError(f"amplitude: must be >= 0, got {amp}")
        set_(self, "amplitude", _frozen(amp))
        duration = as_positive(self.duration, "duration")
        set_(self, "duration", duration)
        if isinstance(self.seed, (bool, np.bool_)):
            raise InputError(f"seed: expected a non-negative integer, got {self.seed!r}")
        try:
            seed = operator.index(self.seed)  # type: ignore[arg-type]
        except TypeError as e:
            raise InputError(f"seed: expected a non-negative integer, got {self.seed!r}") from e
        if seed < 0:
            raise InputError(f"seed: expected a non-negative integer, got {seed}")
        set_(self, "seed", int(seed))
        f_max = as_positive(self.f_max, "f_max")
        f_min = 1.0 / duration if self.f_min is None else as_non_negative(self.f_min, "f_min")
        if f_min > f_max:
            raise InputError(f"f_min = {f_min} Hz is above f_max = {f_max} Hz")
        set_(self, "f_max", f_max)
        set_(self, "f_min", f_min)
        set_(self, "center", _pose6(self.center, "center"))

        k_lo = max(1, int(np.ceil(f_min * duration * (1.0 - _BAND_EDGE_RTOL))))
        k_hi = int(np.floor(f_max * duration * (1.0 + _BAND_EDGE_RTOL)))
        if k_hi < k_lo:
            raise InputError(
                f"no line k / duration in [{f_min}, {f_max}] Hz for duration = {duration} s "
                f"(the line spacing is 1 / duration = {1.0 / duration} Hz)"
            )
        k = np.arange(k_lo, k_hi + 1, dtype=float)
        freqs = k / duration
        phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, (len(dofs), len(k)))
        unit_peaks = _multisine_peaks(freqs, phases, duration)
        a = amp / unit_peaks
        set_(self, "frequencies", _frozen(freqs))
        set_(self, "phases", _frozen(phases))
        set_(self, "line_amplitudes", _frozen(a))
        set_(self, "rms", _frozen(a * np.sqrt(len(k) / 2.0)))

    def pose_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, xd, xdd = _multisine(t, self.frequencies, self.phases, self.line_amplitudes, self.duration)
        pose = np.broadcast_to(self.center, (len(t), 6)).copy()
        rate, acc = _zeros_like_t(t), _zeros_like_t(t)
        idx = list(self.dofs)
        pose[:, idx] += x
        rate[:, idx] = xd
        acc[:, idx] = xdd
        return pose, rate, acc


def tilt_for_border_displacement(displacement: object, radius: object = BASE_PLATE_RADIUS) -> float | np.ndarray:
    """Tilt angle that moves a plate's border vertically by ``displacement``: ``arcsin(displacement / radius)``.

    The paper quotes the base excitation as 42 mm at the border of the lower platform; with the reference
    design's ``BASE_PLATE_RADIUS = 0.55`` m that is a tilt of 0.0764 rad (4.38 deg).

    Args:
        displacement: vertical displacement of the border [m], scalar or array, ``|displacement| <= radius``.
        radius: distance of the border from the tilt axis [m], > 0.
    Returns:
        The tilt [rad], a float for a scalar ``displacement``, else an array of its shape.
    Raises:
        InputError: non-finite values, ``radius <= 0`` or ``|displacement| > radius``.
    """
    r = as_positive(radius, "radius")
    d = as_array(displacement, "displacement", ())
    if np.any(np.abs(d) > r):
        raise InputError(f"displacement: |displacement| must be <= radius = {r} m, got {d}")
    angle = np.arcsin(d / r)
    return float(angle) if angle.ndim == 0 else angle


__all__ = ["PEAK_GRID_PER_PERIOD", "PEAK_NEWTON_ITERATIONS", "BandLimitedNoise", "tilt_for_border_displacement"]
