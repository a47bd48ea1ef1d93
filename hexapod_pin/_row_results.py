"""Results of one sample whose fields are views of the compiled row that holds them, made when first read.

A single call (one pose, one sample) computes every value of its result in one compiled call, into one row; the
result's dataclass then names the pieces. Making the thirteen numpy views of a workspace report costs more than the
compiled margins themselves (about 5 us against 6 us), so :class:`RowFields` makes each view when it is first read
and keeps it. Nothing is computed late: every value is in the row when the call returns.

To the user such a result is the dataclass it extends (``isinstance``, :func:`dataclasses.fields`,
:func:`dataclasses.asdict`, ``repr``); a copy or a pickle is an instance of that dataclass itself, every field set.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, ClassVar


class RowFields:
    """A mixin for a subclass of a frozen result dataclass: the instance holds ``_row`` (the compiled call's output
    buffers) and makes the field ``name`` as ``ROW_FIELDS[name](_row)`` on first access.

    Build one with :func:`row_result`."""

    __slots__ = ()
    ROW_FIELDS: ClassVar[dict[str, Callable[[Any], Any]]] = {}

    def __getattr__(self, name: str) -> Any:
        make = type(self).ROW_FIELDS.get(name)
        if make is None:
            raise AttributeError(f"{self._result_type().__name__!r} object has no attribute {name!r}")
        d = object.__getattribute__(self, "__dict__")
        value = d[name] = make(d["_row"])
        return value

    @classmethod
    def _result_type(cls) -> type:
        """The dataclass the class extends."""
        return next(c for c in cls.__mro__[1:] if dataclasses.is_dataclass(c) and not issubclass(c, RowFields))

    def _values(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self._result_type())}

    def __reduce__(self) -> tuple:  # a copy or a pickle is the plain dataclass, every field set
        return (_rebuild, (self._result_type(), self._values()))

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in self._values().items())
        return f"{self._result_type().__qualname__}({fields})"


def _rebuild(cls: type, values: dict[str, Any]) -> object:
    return cls(**values)


def row_result(cls: type, row: object) -> object:
    """An instance of ``cls`` (a :class:`RowFields` subclass of a frozen dataclass) over ``row``."""
    obj = object.__new__(cls)
    object.__getattribute__(obj, "__dict__")["_row"] = row
    return obj


__all__ = ["RowFields", "row_result"]
