"""What an identification run measures, and a simulated run of it.

:class:`IdentificationRecord` holds the measured platform states and servo moments of a run (and the base's
motion, if the base moved). :func:`simulate_identification_run` makes one from a motion and the true design:

- servo moments: the true design's inverse dynamics along the motion (the moments that make the platform follow
  it exactly; the controller's tracking is not simulated) plus white motor-current noise of
  ``torque_noise`` times the rated (continuous) torque, 1-sigma per sample (default 0.5 %: 0.016 N m for the
  reference motor of 3.2 N m);
- states: the leg lengths quantised by the motor encoders (``encoder_counts`` per spindle revolution, default
  2^17: 0.24 um of stroke with the reference 32 mm lead), mapped to poses by the forward kinematics; the twist and
  the acceleration are the quantised poses differentiated offline by a zero-phase Savitzky-Golay filter
  (``smoothing`` seconds wide, cubic), as a rig would post-process its encoder log.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter

from .._checks import as_array, as_count, as_non_negative, as_positive, require_design
from ..atomic_io import as_path, save_npz
from ..design.hexapod import HexapodDesign
from ..dynamics.platform import inverse_dynamics
from ..errors import InputError, ResultFileError
from ..kinematics.forward import forward_kinematics
from ..kinematics.inverse import leg_lengths
from ..rotations import angular_velocity_matrix, angular_velocity_matrix_dot
from ..simulation.trajectories import Motion

#: Motor-current noise, 1-sigma per sample, as a fraction of the rated (continuous) torque.
DEFAULT_TORQUE_NOISE = 0.005
#: Encoder counts per spindle (motor) revolution: a 17-bit encoder.
DEFAULT_ENCODER_COUNTS = 2**17
#: Width of the Savitzky-Golay differentiator [s].
DEFAULT_SMOOTHING = 0.05
_FIELDS = ("pose", "twist", "acceleration", "servo_moments")
_BASE_FIELDS = ("base_pose", "base_twist", "base_acceleration")


@dataclass(frozen=True, eq=False)
class IdentificationRecord:
    """The measurements of an identification run, ``N`` samples, all in {I}.

    Attributes:
        t: sample times ``(N,)`` [s], increasing.
        pose, twist, acceleration: the platform's ``(N, 6)`` [m, rad; m/s, rad/s; m/s^2, rad/s^2]
            (``[t_dot; omega]``, ``[t_ddot; omega_dot]``).
        servo_moments: the measured spindle moments ``(N, 6)`` [N m].
        base_pose, base_twist, base_acceleration: the base's ``(N, 6)``, or ``None`` for a base at rest at {I}
            (all three or none).
    """

    t: np.ndarray
    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray
    servo_moments: np.ndarray
    base_pose: np.ndarray | None = None
    base_twist: np.ndarray | None = None
    base_acceleration: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = as_array(self.t, "record.t", ())
        if t.ndim != 1 or t.shape[0] < 2:
            raise InputError(f"record.t: expected shape (N,) with N >= 2, got {t.shape}")
        if not np.all(np.diff(t) > 0.0):
            raise InputError("record.t: the sample times must increase")
        object.__setattr__(self, "t", t)
        n = t.shape[0]
        base = [getattr(self, k) is None for k in _BASE_FIELDS]
        if any(base) and not all(base):
            raise InputError("record: give base_pose, base_twist and base_acceleration together, or none of them")
        for k in _FIELDS + (() if all(base) else _BASE_FIELDS):
            a = as_array(getattr(self, k), f"record.{k}", (6,))
            if a.shape != (n, 6):
                raise InputError(f"record.{k}: expected shape ({n}, 6) (as many rows as t), got {a.shape}")
            object.__setattr__(self, k, a)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def moving_base(self) -> bool:
        """Whether the record has a base motion."""
        return self.base_pose is not None

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def head(self, duration: float) -> IdentificationRecord:
        """The first ``duration`` seconds of the record (at least 2 samples)."""
        d = as_positive(duration, "duration")
        k = max(2, int(np.searchsorted(self.t, self.t[0] + d, side="right")))
        return IdentificationRecord(
            self.t[:k],
            *(getattr(self, f)[:k] for f in _FIELDS),
            *((None,) * 3 if not self.moving_base else (getattr(self, f)[:k] for f in _BASE_FIELDS)),
        )

    def save(self, path: str | Path) -> Path:
        """Write the record as ``.npz`` (arrays named as the attributes) through the package's atomic writer."""
        arrays = {k: getattr(self, k) for k in ("t",) + _FIELDS + _BASE_FIELDS if getattr(self, k) is not None}
        return save_npz(as_path(path, "path"), **arrays)

    @classmethod
    def load(cls, path: str | Path) -> IdentificationRecord:
        """Read a record written by :meth:`save` (or any ``.npz`` with those arrays).

        Raises:
            ResultFileError: the file cannot be read or lacks an array; InputError: bad shapes or values.
        """
        p = as_path(path, "path")
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: np.array(z[k]) for k in z.files}
        except (OSError, ValueError, EOFError) as err:
            raise ResultFileError(p, f"not a readable .npz record ({err})") from err
        missing = [k for k in ("t",) + _FIELDS if k not in arrays]
        if missing:
            raise ResultFileError(p, f"the record lacks the arrays {missing}")
        return cls(**{k: arrays.get(k) for k in ("t",) + _FIELDS + _BASE_FIELDS})


def measured_states(
    design: HexapodDesign, pose: np.ndarray, rate: float, encoder_counts: int, smoothing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses, twists and accelerations ``(N, 6)`` as the encoders see them (see the module docstring), from true
    poses ``(N, 6)`` sampled at ``rate`` [Hz], base at rest."""
    b = leg_lengths(design, pose)
    res = design.screw_lead / encoder_counts
    bq = design.leg_length_min + res * np.round((b - design.leg_length_min) / res)
    pq = forward_kinematics(design, bq, pose).pose
    window = max(5, 2 * round(0.5 * smoothing * rate) + 1)
    if window > pq.shape[0]:
        raise InputError(f"duration: too short for the {smoothing} s differentiator ({pq.shape[0]} samples)")
    kw = {"window_length": window, "polyorder": 5, "delta": 1.0 / rate, "axis": 0, "mode": "interp"}
    p, pd, pdd = (savgol_filter(pq, deriv=k, **kw) for k in (0, 1, 2))
    E = angular_velocity_matrix(p[:, 3:])
    E_dot = angular_velocity_matrix_dot(p[:, 3:], pd[:, 3:])
    omega = np.einsum("nij,nj->ni", E, pd[:, 3:])
    omega_dot = np.einsum("nij,nj->ni", E, pdd[:, 3:]) + np.einsum("nij,nj->ni", E_dot, pd[:, 3:])
    return p, np.concatenate([pd[:, :3], omega], axis=1), np.concatenate([pdd[:, :3], omega_dot], axis=1)


def simulate_identification_run(
    design: HexapodDesign,
    motion: Motion,
    *,
    duration: float = 20.0,
    rate: float = 1000.0,
    torque_noise: float = DEFAULT_TORQUE_NOISE,
    encoder_counts: int = DEFAULT_ENCODER_COUNTS,
    smoothing: float = DEFAULT_SMOOTHING,
    seed: int = 0,
) -> IdentificationRecord:
    """A simulated identification run of the true ``design`` (its payload is the truth) along ``motion``.

    Args:
        design: the true machine and payload; motion: the excitation (base at rest).
        duration [s], rate [Hz]: the record; torque_noise: 1-sigma moment noise over the rated torque (>= 0);
        encoder_counts: per spindle revolution (0: no quantisation, exact states); smoothing: the
        differentiator's width [s]; seed: the noise seed.
    """
    require_design(design)
    if not isinstance(motion, Motion):
        raise InputError(f"motion: expected a Motion, got {type(motion).__name__}")
    duration, rate = as_positive(duration, "duration"), as_positive(rate, "rate")
    noise = as_non_negative(torque_noise, "torque_noise")
    counts = as_count(encoder_counts, "encoder_counts", 0, 2**40)
    smoothing = as_positive(smoothing, "smoothing")
    seed = as_count(seed, "seed", 0)
    n = round(duration * rate) + 1
    if n > 10_000_000:
        raise InputError(f"duration, rate: {n} samples is too many (at most 1e7)")
    t = np.arange(n) / rate
    s = motion.sample(t)
    M = inverse_dynamics(design, s.pose, s.twist, s.acceleration).servo_moments
    rng = np.random.default_rng(seed)
    M = M + rng.normal(0.0, noise * design.motor_torque_continuous, M.shape)
    if counts:
        pose, twist, acc = measured_states(design, s.pose, rate, counts, smoothing)
    else:
        pose, twist, acc = s.pose, s.twist, s.acceleration
    return IdentificationRecord(t, pose, twist, acc, M)


__all__ = [
    "DEFAULT_ENCODER_COUNTS",
    "DEFAULT_SMOOTHING",
    "DEFAULT_TORQUE_NOISE",
    "IdentificationRecord",
    "measured_states",
    "simulate_identification_run",
]
