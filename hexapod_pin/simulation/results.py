"""A recorded run of the closed loop: :class:`SimulationResult` (sampled at the controller's rate, all vectors in {I}),
its metrics, and how the loop's records become one."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._checks import as_non_negative


@dataclass
class SimulationResult:
    """A recorded run, sampled at the controller's rate; all vectors in {I}.

    Attributes:
        t: ``(K,)`` [s]; pose, twist: the platform's ``(K, 6)``; reference: the reference pose ``(K, 6)``;
        base_pose, base_twist, base_acceleration: ``(K, 6)``; leg_lengths: ``(K, 6)`` [m];
        servo_moments: the applied (held, saturated) moments ``(K, 6)`` [N m]; closure_error: the largest
        tip-anchor distance ``(K,)`` [m]; energy: kinetic + potential ``(K,)`` [J]; work: servo plus base work
        since the start ``(K,)`` [J]; controlled: ``(K,)`` bool (False while the legs are clamped);
        events: what stopped or marked the run; info: settings.
    """

    t: np.ndarray
    pose: np.ndarray
    twist: np.ndarray
    reference: np.ndarray
    base_pose: np.ndarray
    base_twist: np.ndarray
    base_acceleration: np.ndarray
    leg_lengths: np.ndarray
    servo_moments: np.ndarray
    closure_error: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    controlled: np.ndarray
    events: list[str] = field(default_factory=list)
    info: dict = field(default_factory=dict)

    _ARRAYS = (
        "t",
        "pose",
        "twist",
        "reference",
        "base_pose",
        "base_twist",
        "base_acceleration",
        "leg_lengths",
        "servo_moments",
        "closure_error",
        "energy",
        "work",
        "controlled",
    )

    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (arrays, plus events and info as JSON), atomically; ``.npz`` is appended to a name
        without it (as numpy does). Returns the path written."""
        from .result_io import save_result

        return save_result(self, path)

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Load a result written by :meth:`save`.

        Raises:
            ResultFileError: naming the file if it is missing, truncated, foreign (other arrays, pickles, wrong
                shapes or types) or stale against its folder's ``manifest.json``.
        """
        from .result_io import load_result

        return cls(**load_result(path))

    def deviation(self) -> np.ndarray:
        """Platform pose minus reference, ``(K, 6)`` [m, rad] (angles as Cardan differences)."""
        d = self.pose - self.reference
        d[:, 3:] = (d[:, 3:] + math.pi) % (2 * math.pi) - math.pi
        return d

    def metrics(self, settle: float = 0.0) -> dict:
        """RMS and peak deviation per DOF, clamped and controlled, and the isolation in dB per DOF.

        With a saturating plant, ``"saturation"``: ``limit_Nm``, ``clipped_samples_per_leg`` (6 ints: the applied
        moments clipped over the controlled samples), ``clipped_samples`` (their sum) and ``clipped_fraction`` (of
        the ``6 x`` controlled samples).

        Args:
            settle: time [s] after the control switches on that is left out of the controlled statistics.
        """
        settle = as_non_negative(settle, "settle")
        dev = self.deviation()
        names = ("x", "y", "z", "alpha", "beta", "gamma")
        out: dict = {"events": list(self.events)}
        on = self.controlled.copy()
        if on.any():
            t_on = self.t[np.argmax(on)]
            on &= self.t >= t_on + settle
        off = ~self.controlled
        for key, mask in (("clamped", off), ("controlled", on)):
            if mask.any():
                out[key] = {
                    "rms": dict(zip(names, np.sqrt(np.mean(dev[mask] ** 2, axis=0)).tolist(), strict=True)),
                    "peak": dict(zip(names, np.max(np.abs(dev[mask]), axis=0).tolist(), strict=True)),
                    "samples": int(mask.sum()),
                }
        if off.any() and on.any():
            # Only where the clamped platform moved: a DOF the base does not excite has no isolation figure
            # (its controlled RMS is reported as induced motion instead).
            rms_off = np.sqrt(np.mean(dev[off] ** 2, axis=0))
            rms_on = np.sqrt(np.mean(dev[on] ** 2, axis=0))
            moved = rms_off > 1e-12 * max(1.0, float(np.max(rms_off)))
            out["isolation_dB"] = {
                n: float(20 * np.log10(a / b)) for n, a, b, ok in zip(names, rms_off, rms_on, moved, strict=True) if ok
            }
        if on.any():
            xy = np.hypot(dev[on, 0], dev[on, 1])
            out["path_xy_max"] = float(xy.max())
            out["path_xy_rms"] = float(np.sqrt(np.mean(xy**2)))
            out["servo_moment_peak"] = float(np.max(np.abs(self.servo_moments[on])))
            out["servo_moment_rms"] = float(np.sqrt(np.mean(self.servo_moments[on] ** 2)))
        clipped = self.info.get("saturation_clipped")
        if self.info.get("saturation") is not None and clipped is not None:
            total = 6 * int(np.count_nonzero(self.controlled))
            out["saturation"] = {
                "limit_Nm": float(self.info["saturation"]),
                "clipped_samples_per_leg": [int(c) for c in clipped],
                "clipped_samples": int(sum(clipped)),
                "clipped_fraction": float(sum(clipped) / total) if total else 0.0,
            }
        out["closure_error_max"] = float(np.max(self.closure_error))
        e = self.energy - self.energy[0] - self.work
        out["energy_account_residual_max"] = float(np.max(np.abs(e)))
        return out


def build_result(
    rec, t_rec, closure, energy, work, controlled, events, last, plant, controller, clipped
) -> SimulationResult:
    k = last + 1
    info = {
        "dt": plant.dt,
        "integrator": plant.integrator,
        "plant_spindle": plant.model.spindle,
        "formulation": plant.formulation,
        "baumgarte": list(plant.baumgarte) if plant.formulation == "tree" else None,
        "saturation": plant.saturation,
        "saturation_clipped": None if plant.saturation is None else [int(c) for c in clipped],
        "controller": None if controller is None else controller.name,
        "controller_model": None if controller is None else controller.internal.name,
        "rate": None if controller is None else controller.rate,
    }
    return SimulationResult(
        t=t_rec[:k],
        pose=rec["pose"][:k],
        twist=rec["twist"][:k],
        reference=rec["reference"][:k],
        base_pose=rec["base_pose"][:k],
        base_twist=rec["base_twist"][:k],
        base_acceleration=rec["base_acc"][:k],
        leg_lengths=rec["b"][:k],
        servo_moments=rec["u"][:k],
        closure_error=closure[:k],
        energy=energy[:k],
        work=work[:k],
        controlled=controlled[:k],
        events=list(events),
        info=info,
    )
