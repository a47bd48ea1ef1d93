"""Input checks shared by the public functions: shapes and finite values, with clear errors."""

from __future__ import annotations

import math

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


def as_vectors(names: tuple[str, ...], values: tuple[object, ...], size: int = 6) -> tuple[np.ndarray, ...]:
    """Several single vectors ``(size,)`` as float arrays, checked in one pass (the real-time loops' inputs).

    Raises:
        InputError: naming the first argument that is not numeric, has another shape or holds NaN or infinity.
    """
    out = []
    total = 0.0
    for name, x in zip(names, values, strict=True):
        if type(x) is np.ndarray and x.dtype == np.float64:
            a = x
        else:
            try:
                a = np.asarray(x, dtype=float)
            except (TypeError, ValueError) as e:
                raise InputError(f"{name}: expected a numeric array of shape ({size},), got {x!r}") from e
        if a.shape != (size,):
            raise InputError(f"{name}: expected shape ({size},), got {a.shape}")
        total += float(a @ a)
        out.append(a)
    if not math.isfinite(total):  # NaN or infinity somewhere (or values beyond 1e154): find and name it
        for name, a in zip(names, out, strict=True):
            as_array(a, name, (size,))
    return tuple(out)
