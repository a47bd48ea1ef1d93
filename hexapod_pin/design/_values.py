"""The checks of a design's numbers: :class:`~hexapod_pin.errors.DesignError` naming the field, on the shared rules
of :mod:`hexapod_pin._numbers` (no text, complex numbers, NaN, infinity or values beyond ``MAX_MAGNITUDE``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._numbers import _bounded, _numeric, _refuse_bad_values, _shown, as_scalar
from ..errors import DesignError, InputError

__all__ = ["_array", "_in_range", "_positive", "_real", "_shown"]


def _design_error(name: str, value: Any, err: InputError) -> DesignError:
    """An :class:`InputError` of the shared number checks as a :class:`DesignError` naming the field."""
    reason = str(err).removeprefix(f"{name}: ")
    return DesignError(name, _short(value), reason)


def _short(value: Any) -> Any:
    """``value`` itself (the offending input, kept as ``DesignError.value``), unless its ``repr`` is over 200
    characters (a 400-digit integer, a huge list): then the ``repr`` cut short."""
    r = _shown(value, 200)
    return value if not r.endswith("...") and not r.startswith("an integer of over") else r


def _array(name: str, value: Any, shape: tuple[int, ...], max_abs: float | None = None) -> np.ndarray:
    """``value`` as a read-only float array of exactly ``shape`` (a copy), finite (the shared rules: no text,
    complex numbers or values beyond ``MAX_MAGNITUDE``) and, if given, at most ``max_abs`` in magnitude."""
    try:
        a = np.array(_numeric(value, name, f"numbers of shape {shape}"), dtype=float)
        if a.shape != shape:
            raise DesignError(name, _short(value), f"expected shape {shape}, got {a.shape}")
        if not _bounded(a):
            _refuse_bad_values(a, name)
    except InputError as e:
        raise _design_error(name, value, e) from e
    if max_abs is not None and a.size and float(np.max(np.abs(a))) > max_abs:
        raise DesignError(name, _shown(a.tolist()), f"values must be within +-{max_abs:g}")
    a.setflags(write=False)
    return a


def _positive(name: str, value: Any, upper: float | None = None) -> float:
    """``value`` as a finite float > 0 (and <= ``upper`` if given), else :class:`DesignError` naming ``name``."""
    try:
        v = as_scalar(value, name)
    except InputError as e:
        raise _design_error(name, value, e) from e
    if v <= 0.0:
        raise DesignError(name, value, "must be finite and > 0")
    if upper is not None and v > upper:
        raise DesignError(name, value, f"must be <= {upper:g}")
    return v


def _real(name: str, value: Any, max_abs: float) -> float:
    """``value`` as a finite float within ``+-max_abs``, else :class:`DesignError` naming ``name``."""
    try:
        v = as_scalar(value, name)
    except InputError as e:
        raise _design_error(name, value, e) from e
    if abs(v) > max_abs:
        raise DesignError(name, value, f"must be within +-{max_abs:g}")
    return v


def _in_range(name: str, value: Any, bounds: tuple[float, float], unit: str) -> float:
    v = _positive(name, value)
    lo, hi = bounds
    if not lo <= v <= hi:
        raise DesignError(name, value, f"must be in [{lo:g}, {hi:g}] {unit}")
    return v
