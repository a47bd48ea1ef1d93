"""Results of one sample whose fields are views of the compiled row that holds them, made when first read.

A single call (one pose, one sample) computes every value of its result in one compiled call, into one row; the
result's dataclass then names the pieces. Making the twelve numpy views of a workspace report costs as much as the
compiled margins themselves (about 5 us), so :class:`RowFields` makes each view when it is first read and keeps it.
Nothing is computed late: every value is in the row when the call returns.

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

    Build one with :func:`row_result`. Like the dataclass it is frozen, compares equal by its fields and shows its
    fields in ``dir``; ``vars()`` lists only the fields read so far."""

    __slots__ = ()
    ROW_FIELDS: ClassVar[dict[str, Callable[[Any], Any]]] = {}

    def __getattr__(self, name: str) -> Any:
        make = type(self).ROW_FIELDS.get(name)
        d = object.__getattribute__(self, "__dict__")
        if make is None or "_row" not in d:
            raise AttributeError(f"{self._result_type().__name__!r} object has no attribute {name!r}")
        value = d[name] = make(d["_row"])
        return value

    def __setattr__(self, name: str, value: object) -> None:
        raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(type(self).ROW_FIELDS))

    def __eq__(self, other: object) -> bool:
        base = self._result_type()
        if not isinstance(other, base):
            return NotImplemented
        names = [f.name for f in dataclasses.fields(base)]
        return tuple(getattr(self, n) for n in names) == tuple(getattr(other, n) for n in names)

    __hash__ = None  # type: ignore[assignment]  (as the dataclass's: its fields are arrays)

    @classmethod
    def _result_type(cls) -> type:
        """The dataclass the class extends."""
        return next(c for c in cls.__mro__[1:] if dataclasses.is_dataclass(c) and not issubclass(c, RowFields))

    def _values(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self._result_type())}

    def __reduce__(self) -> tuple:  # a copy or a pickle is the plain dataclass, every field set
        return (self._result_type(), tuple(self._values().values()))

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in self._values().items())
        return f"{self._result_type().__qualname__}({fields})"


def row_result(cls: type, row: object) -> object:
    """An instance of ``cls`` (a :class:`RowFields` subclass of a frozen dataclass) over ``row``."""
    obj = object.__new__(cls)
    object.__getattribute__(obj, "__dict__")["_row"] = row
    return obj


__all__ = ["RowFields", "row_result"]
