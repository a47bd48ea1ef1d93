"""Checked input arrays of the model (poses, twists, tree coordinates) and the free-flyer rows of the tree state."""

from __future__ import annotations

import numpy as np

from .._checks import as_array, as_array_quick, as_vector, writable
from ..errors import InputError
from ..rotations import cross, quaternion_from_matrix

EYE3 = np.eye(3)
SHAPE_3, SHAPE_6, SHAPE_33 = (3,), (6,), (3, 3)
F64 = np.dtype(np.float64)


def real_array(x: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a checked ``float64`` array of ``shape`` (as is when it already is one): real numbers, finite and
    within :data:`~hexapod_pin._checks.MAX_MAGNITUDE` (:func:`~hexapod_pin._checks.as_vector`), else
    :class:`InputError` naming it (the compiled kernel does not check bounds, and would compile another
    specialisation for other types)."""
    if len(shape) == 1:
        return writable(as_vector(x, name, shape[0]))
    a = as_array(x, name, shape)
    if a.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got {a.shape}")
    return writable(np.ascontiguousarray(a))


def tree_batch(x: object, name: str, size: int) -> np.ndarray:
    """Tree coordinates ``(size,)`` or ``(N, size)``, checked (:func:`~hexapod_pin._checks.as_array`), as
    ``(N, size)``."""
    a = as_array(x, name, (size,))
    if a.ndim > 2:
        raise InputError(f"{name}: expected shape ({size},) or (N, {size}), got {a.shape}")
    return np.atleast_2d(a)


def free_flyer_rows(Rt: np.ndarray, V: np.ndarray, A: np.ndarray, iv: int, S: np.ndarray, a: np.ndarray) -> None:
    """A free-flyer's rows of ``S`` (``diag(R^T, R^T)``) and its Pinocchio acceleration in ``a`` (in place), batched:
    ``a = [R^T t_ddot - (R^T omega) x (R^T t_dot); R^T omega_dot]`` (the spatial acceleration in its own frame)."""
    S[:, iv : iv + 3, :3] = Rt
    S[:, iv + 3 : iv + 6, 3:] = Rt
    v = local_twist(Rt, V)
    a[:, iv : iv + 6] = local_twist(Rt, A)
    a[:, iv : iv + 3] -= cross(v[:, 3:], v[:, :3])


def local_twist(Rt: np.ndarray, V: np.ndarray) -> np.ndarray:
    return np.concatenate([np.einsum("nij,nj->ni", Rt, V[:, :3]), np.einsum("nij,nj->ni", Rt, V[:, 3:])], axis=-1)


def pose_batch(x: object, name: str, n: int | None = None) -> np.ndarray:
    a = as_array_quick(x, name, SHAPE_6)
    if a.ndim == 1:
        a = a[None]
    elif a.ndim != 2:
        raise InputError(f"{name}: expected shape (6,) or (N, 6), got {a.shape}")
    if n is not None and a.shape[0] != n:
        if a.shape[0] == 1:
            return np.broadcast_to(a, (n, 6)).copy()
        raise InputError(f"{name}: expected {n} samples (as many as pose, or one), got shape {a.shape}")
    return a


def free_flyer_q(t: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Pinocchio free-flyer configurations ``[x y z qx qy qz qw]`` from positions and rotations."""
    return np.concatenate([t, quaternion_from_matrix(R)], axis=-1)
