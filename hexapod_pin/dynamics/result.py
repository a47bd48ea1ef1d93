"""The result of the platform-coordinate dynamics (paper section 4, eq. (28)): :class:`DynamicsResult`, and what the
batched (:mod:`hexapod_pin.dynamics.platform`) and the single-sample (:mod:`hexapod_pin.dynamics.single_call`) paths
share to build and check it: the tree states, the compiled solve for the accelerations, the singular-``J_p`` check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SingularityError
from ..kinematics.singularity import PARALLEL_SINGULAR_COND
from ..model.hexapod_model import HexapodModel


@dataclass(frozen=True)
class DynamicsResult:
    """Dynamics in platform coordinates for a batch ``(N,)`` (same fields as the Newton-Euler result).

    Attributes:
        F: servo forces ``(N, 6)`` [N]: ``J_p^T F = M A + M_B A_B + G + g``.
        servo_moments: spindle moments ``P F``, ``(N, 6)`` [N m].
        M: mass matrix ``(N, 6, 6)`` on ``[t_ddot; omega_dot]`` in {I} [kg, kg m, kg m^2].
        M_B: base-acceleration coupling ``(N, 6, 6)``.
        G: centrifugal, Coriolis and gyroscopic terms ``(N, 6)`` [N, N m].
        g: gravity terms ``(N, 6)`` [N, N m].
        J_p: platform Jacobian ``(N, 6, 6)``.
    """

    F: np.ndarray
    servo_moments: np.ndarray
    M: np.ndarray
    M_B: np.ndarray
    G: np.ndarray
    g: np.ndarray
    J_p: np.ndarray


def _contiguous(x: np.ndarray) -> np.ndarray:
    """``x`` C-contiguous and writable (a copy if need be: see :func:`~hexapod_pin._checks.writable`)."""
    f = x.flags
    return x if f.c_contiguous and f.writeable else np.array(x, order="C")


def _zeros(n: int) -> np.ndarray:
    """Zeros ``(n, 6)`` (shared for single samples: never written)."""
    if n == 1:
        return _ZERO_1
    return np.zeros((n, 6))


_ZERO_1 = np.zeros((1, 6))  # never written: the compiled calls only read it


_ZERO_6 = np.zeros(6)  # never written


def _new(cls: type, **fields: object) -> object:
    """An instance of the frozen dataclass ``cls`` with these fields (every one), without the generated
    ``__init__``'s one ``object.__setattr__`` per field."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _gravity_shortcut(hm: HexapodModel) -> tuple[np.ndarray, bool]:
    """``-gravity`` (3,) in {I}, read from the model now, and whether ``g = (M + M_B) [-gravity; 0]`` applies (a
    moving base and a purely linear gravity field)."""
    gx, gy, gz, ax, ay, az = hm.model.gravity.vector.tolist()
    return np.array([-gx, -gy, -gz]), hm.moving_base and not (ax or ay or az)


def _check_singular(cond_1: np.ndarray, J_p: np.ndarray) -> None:
    """Refuse a batch whose ``J_p`` ``(N, 6, 6)`` is (near-)singular, naming the first sample: 2-norm condition
    number at or above :data:`~hexapod_pin.kinematics.singularity.PARALLEL_SINGULAR_COND`.

    ``cond_1 (N,)`` is the 1-norm condition number of ``J_p^T`` from its LU
    (:func:`~hexapod_pin._kernels.projections.cond1_from_lu`: the forces' in ``platform_forces_batch``, the forward
    dynamics' in ``platform_forward``). Since ``cond_2 <= 6 cond_1`` for 6 x 6 matrices,
    a sample with ``6 cond_1`` below the threshold is accepted as it is; only the others need the SVD.
    """
    doubt = np.flatnonzero(~(6.0 * cond_1 < PARALLEL_SINGULAR_COND))
    if doubt.size == 0:
        return
    cond = np.linalg.cond(J_p[doubt])
    bad = ~(cond < PARALLEL_SINGULAR_COND)
    if np.any(bad):
        i = int(np.argmax(bad))
        k = int(doubt[i])
        raise SingularityError("parallel", f"J_p is singular at sample {k} (cond = {cond[i]:.3g})", float(cond[i]))


@dataclass(frozen=True)
class _States:
    """Compiled tree states of a batch with zero platform and base accelerations (see ``compiled_arrays``)."""

    q: np.ndarray
    v: np.ndarray
    c: np.ndarray
    S_P: np.ndarray
    S_B: np.ndarray
    J_p: np.ndarray
