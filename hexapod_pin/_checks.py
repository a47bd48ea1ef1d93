"""Input checks shared by the public functions: shapes and finite values, with clear errors."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def as_array(x: object, name: str, tail: tuple[int, ...]) -> np.ndarray:
    """Return ``x`` as a float array whose trailing dimensions are ``tail``; any leading batch shape.

    Raises:
        InputError: if ``x`` is not numeric, has the wrong trailing shape, or holds NaN or infinity.
    """
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputError(f"{name}: expected a numeric array of shape (..., {_fmt(tail)}), got {x!r}") from e
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail) :] != tail:
        raise InputError(f"{name}: expected shape (..., {_fmt(tail)}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise InputError(f"{name}: non-finite value {a[tuple(bad)]} at index {tuple(int(i) for i in bad)}")
    return a


def as_scalar(x: object, name: str) -> float:
    """Return ``x`` as a finite float, else raise :class:`InputError`."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as e:
        raise InputError(f"{name}: expected a number, got {x!r}") from e
    if not np.isfinite(v):
        raise InputError(f"{name}: non-finite value {v}")
    return v


def _fmt(tail: tuple[int, ...]) -> str:
    return ", ".join(str(t) for t in tail)


def as_positive(x: object, name: str) -> float:
    """``x`` as a finite float > 0, else :class:`InputError`."""
    v = as_scalar(x, name)
    if v <= 0.0:
        raise InputError(f"{name}: must be > 0, got {v}")
    return v


def as_non_negative(x: object, name: str) -> float:
    """``x`` as a finite float >= 0, else :class:`InputError`."""
    v = as_scalar(x, name)
    if v < 0.0:
        raise InputError(f"{name}: must be >= 0, got {v}")
    return v
