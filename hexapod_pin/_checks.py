"""Input checks shared by the public functions: types, shapes, finite and bounded values, with clear errors.

The rules, applied by every public function through these helpers:

- Numbers: finite and at most :data:`MAX_MAGNITUDE` in magnitude; text, ``None`` or a bool where a number belongs is
  an :class:`~hexapod_pin.errors.InputTypeError` (an ``InputError`` and a ``TypeError``).
- Batches: the leading (batch) shapes of the array arguments of one call must broadcast together
  (:func:`broadcast_batch`), else an ``InputError`` naming both arguments and their shapes. An empty batch
  ``(0, ...)`` is valid and gives empty results of the matching shapes.
- Limits: a value counts as within a limit up to :data:`LIMIT_TOLERANCE` of the limit's range (one rule for every
  limit check: the workspace, the forward kinematics' guard, the plant's limits).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ._numbers import (  # noqa: F401  (re-exported: the shared checks' public names)
    MAX_MAGNITUDE,
    _bounded,
    _fmt,
    _numeric,
    _refuse_bad_values,
    _shown,
    as_array,
    as_scalar,
    bounded_small,
)
from .design.hexapod import HexapodDesign
from .errors import InputError, InputTypeError

#: Round-off allowance of every limit check, relative to the limit's range: a value is within a limit while its
#: normalised margin (:class:`~hexapod_pin.kinematics.workspace.WorkspaceReport`: 1 mid-range, 0 on the limit) is
#: ``>= -LIMIT_TOLERANCE``. For the stroke that is ``LIMIT_TOLERANCE`` times the half stroke (1.6e-10 m for the
#: reference design), far above the round-off of the kinematics (1e-15 m) and the forward kinematics' default
#: tolerance (1e-12 m), far below anything physical.
LIMIT_TOLERANCE = 1e-9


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


def as_count(x: object, name: str, lower: int = 0, upper: int | None = None) -> int:
    """``x`` as an int in ``[lower, upper]``: an integer (Python or numpy), not a bool, a float or text.

    Raises:
        InputTypeError: not an integer (``1.7``, ``"x"``, ``None``, ``True``).
        InputError: outside the range.
    """
    if type(x) is int:
        v = x
    elif isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Integral):
        raise InputTypeError(f"{name}: expected an integer, got {_shown(x)}")
    else:
        v = int(x)
    if v < lower or (upper is not None and v > upper):
        hi = "" if upper is None else f" and <= {upper}"
        raise InputError(f"{name}: must be >= {lower}{hi}, got {_shown(v)}")
    return v


def broadcast_batch(names: tuple[str, ...], arrays: tuple[np.ndarray, ...], tail: int = 1) -> tuple[int, ...]:
    """The common batch shape of arrays whose last ``tail`` dimensions are their own (``pose (..., 6)``).

    Raises:
        InputError: naming the arguments and their shapes when their batch shapes do not broadcast together.
    """
    shapes = [a.shape[: a.ndim - tail] for a in arrays]
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        listed = ", ".join(f"{n} {a.shape}" for n, a in zip(names, arrays, strict=True))
        raise InputError(f"batch shapes do not broadcast together: {listed}") from None


def require_design(design: object, name: str = "design") -> None:
    """Raise :class:`InputTypeError` unless ``design`` is a :class:`~hexapod_pin.design.hexapod.HexapodDesign`."""
    if not isinstance(design, HexapodDesign):
        raise InputTypeError(f"{name}: expected a HexapodDesign, got {type(design).__name__} {design!r:.60}")


def as_vectors(names: tuple[str, ...], values: tuple[object, ...], size: int = 6) -> tuple[np.ndarray, ...]:
    """Several single vectors ``(size,)`` as float arrays, checked in one pass (the real-time loops' inputs).

    Raises:
        InputError: naming the first argument that is not numeric, has another shape or holds NaN, infinity or a
            value beyond :data:`MAX_MAGNITUDE`.
    """
    out = []
    ok = True
    for name, x in zip(names, values, strict=True):
        if type(x) is np.ndarray and x.dtype == np.float64:
            a = x
        else:
            a = _numeric(x, name, f"a numeric array of shape ({size},)")
        if a.shape != (size,):
            raise InputError(f"{name}: expected shape ({size},), got {a.shape}")
        out.append(a)
        ok = ok and bounded_small(a)
    if not ok:  # NaN, infinity or a large value somewhere: find and name it
        for name, a in zip(names, out, strict=True):
            as_array(a, name, (size,))
    return tuple(out)


def as_vector(x: object, name: str, size: int) -> np.ndarray:
    """One vector ``(size,)`` (a tree configuration, velocity, force) as a ``float64`` array, checked: ``x`` itself
    when it already is one, else a contiguous copy. Integers convert; bools, complex numbers, text, ``None`` and
    objects do not.

    Raises:
        InputTypeError: not an array of real numbers (naming ``name``).
        InputError: another shape, or NaN, infinity or a value beyond :data:`MAX_MAGNITUDE` (naming ``name``).
    """
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (size,):
        a = x
    else:
        what = f"a real array of shape ({size},)"
        if x is None or isinstance(x, (str, bytes, bool, np.bool_)):
            raise InputTypeError(f"{name}: expected {what}, got {x!r:.80}")
        try:
            a = np.asarray(x)
            kind = a.dtype.kind
            if kind == "O":  # a list holding Python ints beyond the float range, or non-numbers
                kind = np.asarray(a.astype(float)).dtype.kind
        except OverflowError as e:
            raise InputError(f"{name}: value beyond the float range in {x!r:.80}") from e
        except (TypeError, ValueError) as e:
            raise InputTypeError(f"{name}: expected {what}, got {x!r:.80}") from e
        if kind not in "iuf":
            raise InputTypeError(f"{name}: expected {what}, got {a.dtype} values")
        if a.shape != (size,):
            raise InputError(f"{name}: expected shape ({size},), got {a.shape}")
        a = np.ascontiguousarray(a, dtype=float)
    if not bounded_small(a):  # NaN, infinity or a large value somewhere: name it if it is one
        _refuse_bad_values(a, name)
    return a


def require_finite(value: object, what: str) -> None:
    """Raise :class:`InputError` when a result computed from admissible inputs overflowed (``value``: a float or
    an array; ``what`` names the inputs and the quantity, e.g. ``"q, v: the energy"``)."""
    ok = math.isfinite(value) if isinstance(value, float) else bool(np.isfinite(np.asarray(value)).all())
    if not ok:
        raise InputError(f"{what} is not finite (the inputs are too large for it): {value!r:.120}")


def as_vectors_quick(names: tuple[str, ...], values: tuple[object, ...], size: int = 6) -> tuple[np.ndarray, ...]:
    """:func:`as_vectors` with one dot product for the whole set when every value already is a ``float64`` array
    ``(size,)`` (the common case of a real-time call: about half the cost); any other case, and a set with a bad
    or large value, goes through :func:`as_vectors`, which names the argument."""
    for x in values:
        if type(x) is not np.ndarray or x.dtype != _F64 or x.shape != (size,):
            return as_vectors(names, values, size)
    for x in values:
        if not bounded_small(x):
            return as_vectors(names, values, size)
    return values  # type: ignore[return-value]


_F64 = np.dtype(np.float64)


def one_sample(x: object) -> np.ndarray | None:
    """``x`` as a C-contiguous writable ``float64`` array ``(6,)`` when it is a C-contiguous ``float64`` array
    ``(6,)`` or ``(1, 6)``: ``x`` itself (a view for ``(1, 6)``), or a copy when it is read-only (a design's
    ``home_pose``: see :func:`writable`); ``None`` for anything else. The single calls' fast paths take it; their
    full paths convert the rest or name the problem. The values are not checked."""
    if type(x) is not np.ndarray or x.dtype is not _F64 or x.size != 6:
        return None
    f = x.flags
    if not f.c_contiguous:
        return None
    if x.ndim != 1:
        if x.ndim != 2 or x.shape[1] != 6:
            return None
        x = x.reshape(6)
    return x if f.writeable else x.copy()


def as_array_quick(x: object, name: str, tail: tuple[int, ...]) -> np.ndarray:
    """:func:`as_array` with its checks done in line when ``x`` already is a small ``float64`` array of the right
    trailing shape and admissible values (the common case of a single call; ``x`` itself is returned, as
    :func:`as_array` does); anything else goes through :func:`as_array`, which converts or names the problem."""
    if type(x) is np.ndarray and x.dtype == _F64 and x.shape[x.ndim - len(tail) :] == tail and x.size <= _SMALL:
        if x.ndim >= len(tail) and bounded_small(x):
            return x
    return as_array(x, name, tail)


_SMALL = 64


def writable(x: np.ndarray) -> np.ndarray:
    """``x``, or a copy of it when it is read-only (a design's arrays, ``home_pose``): numba compiles one
    specialisation of a kernel per array flag, so the kernels are given writable arrays only (they do not write
    their inputs)."""
    return x if x.flags.writeable else x.copy()


def check_pose_array(pose: object, name: str = "pose") -> np.ndarray:
    """Validate a pose array ``(..., 6)`` [m, rad]; raise :class:`~hexapod_pin.errors.InputError` if bad."""
    return as_array_quick(pose, name, _S6)


_S6 = (6,)
