"""Primitive number checks (no package imports beyond the errors): finite, bounded values of the right type.

Split from :mod:`hexapod_pin._checks` so that :mod:`hexapod_pin.design.hexapod` can use them (``_checks`` imports the
design); every name here stays importable from ``_checks``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError, InputTypeError

#: Largest magnitude accepted for any input value. The kinematics and dynamics square velocities and lengths;
#: values up to 1e150 keep those products (1e300) finite, larger ones would overflow to infinity or NaN. Nothing
#: physical comes near it.
MAX_MAGNITUDE = 1e150
_MAX_SQUARED = MAX_MAGNITUDE * MAX_MAGNITUDE

_NUMERIC_KINDS = "biuf"


def _numeric(x: object, name: str, what: str) -> np.ndarray:
    """``x`` as a float array; text, ``None`` and other non-numbers raise :class:`InputTypeError`."""
    if type(x) is np.ndarray and x.dtype.kind in _NUMERIC_KINDS:
        return x if x.dtype == np.float64 else x.astype(float)
    if x is None or isinstance(x, (str, bytes)):
        raise InputTypeError(f"{name}: expected {what}, got {_shown(x)}")
    try:
        a = np.asarray(x)
        if a.dtype.kind not in _NUMERIC_KINDS + "O":  # text inside a list
            raise TypeError(f"{a.dtype} values")
        return a.astype(float, copy=False)
    except OverflowError as e:  # an integer beyond the float range (10**400)
        raise InputError(f"{name}: a value beyond the float range (over 1.8e308), beyond +-{MAX_MAGNITUDE:.0e}") from e
    except (TypeError, ValueError) as e:
        raise InputTypeError(f"{name}: expected {what}, got {_shown(x)}") from e


def _refuse_bad_values(a: np.ndarray, name: str) -> None:
    """Raise :class:`InputError` naming the first NaN, infinite or too large value of ``a``, if any."""
    bad = ~(np.abs(a) <= MAX_MAGNITUDE)  # NaN fails the comparison
    if np.any(bad):
        idx = np.argwhere(bad)[0]
        v = a[tuple(idx)]
        at = f" at index {tuple(int(i) for i in idx)}" if a.ndim else ""
        kind = "non-finite value" if not math.isfinite(v) else f"value beyond +-{MAX_MAGNITUDE:.0e}"
        raise InputError(f"{name}: {kind} {v}{at}")


def as_array(x: object, name: str, tail: tuple[int, ...]) -> np.ndarray:
    """Return ``x`` as a float array whose trailing dimensions are ``tail``; any leading batch shape.

    Raises:
        InputTypeError: if ``x`` is not numeric.
        InputError: if ``x`` has the wrong trailing shape, or holds NaN, infinity or a value beyond
            :data:`MAX_MAGNITUDE`.
    """
    a = _numeric(x, name, f"a numeric array of shape (..., {_fmt(tail)})")
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail) :] != tail:
        raise InputError(f"{name}: expected shape (..., {_fmt(tail)}), got {a.shape}")
    if not _bounded(a):
        _refuse_bad_values(a, name)  # names the bad value; a large batch of admissible values passes
    return a


def _bounded(a: np.ndarray) -> bool:
    """Whether every value of ``a`` is finite and within :data:`MAX_MAGNITUDE` (NaN fails): its 2-norm for small
    arrays (:func:`bounded_small`), the largest and smallest value for large ones (no temporary, no BLAS threads)."""
    if a.size <= _SMALL:
        return bounded_small(a)
    f = a.reshape(-1)
    return bool(f.max() <= MAX_MAGNITUDE) and bool(f.min() >= -MAX_MAGNITUDE)


def bounded_small(a: np.ndarray) -> bool:
    """Whether the 2-norm of the ``float64`` array ``a`` (a few dozen values) is at most :data:`MAX_MAGNITUDE`:
    then every value is finite and admissible (NaN and infinity fail). Admissible values whose norm is larger fail
    too: the callers' exact test then decides. ``math.hypot`` of the values (no overflow) up to :data:`_HYPOT_MAX`
    of them, a quarter of a dot product's cost for six; a dot product beyond."""
    if a.size <= _HYPOT_MAX:
        return math.hypot(*(a.tolist() if a.ndim == 1 else a.ravel().tolist())) <= MAX_MAGNITUDE
    f = a.reshape(-1)
    return float(f @ f) <= _MAX_SQUARED


#: :func:`bounded_small` sums with ``math.hypot`` up to this many values (faster than ``f @ f`` below it).
_HYPOT_MAX = 36
_SMALL = 64


def as_scalar(x: object, name: str) -> float:
    """Return ``x`` as a finite float of magnitude at most :data:`MAX_MAGNITUDE`, else raise :class:`InputError`
    (:class:`InputTypeError` for text, ``None``, a bool or another non-number)."""
    if type(x) is float:
        v = x
    else:
        if (
            x is None
            or isinstance(x, (str, bytes, bool, np.bool_, complex, np.complexfloating))
            or (isinstance(x, np.ndarray) and x.dtype.kind == "c")
        ):
            raise InputTypeError(f"{name}: expected a real number, got {_shown(x)}")
        try:
            v = float(x)  # type: ignore[arg-type]
        except OverflowError as e:  # an integer beyond the float range (10**400)
            raise InputError(f"{name}: a value beyond the float range, beyond +-{MAX_MAGNITUDE:.0e}") from e
        except (TypeError, ValueError) as e:
            raise InputTypeError(f"{name}: expected a real number, got {_shown(x)}") from e
    if not abs(v) <= MAX_MAGNITUDE:
        kind = "non-finite value" if not math.isfinite(v) else f"value beyond +-{MAX_MAGNITUDE:.0e}"
        raise InputError(f"{name}: {kind} {v}")
    return v


def _shown(x: object, limit: int = 80) -> str:
    """``repr(x)`` cut to ``limit`` characters (a 400-digit integer or a huge list stays readable in a message)."""
    try:
        r = repr(x)
    except ValueError:  # the repr of an integer over 4300 digits raises
        return f"an integer of over 4300 digits ({type(x).__name__})"
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _fmt(tail: tuple[int, ...]) -> str:
    return ", ".join(str(t) for t in tail)
