"""The platform's and the base's states, one type each, accepted in the same order by every function of a state.

A :class:`PlatformState` holds the platform's pose, twist and acceleration in {I}, a :class:`BaseState` the base's
(the paper's ground motion ``z``). Every function whose arguments are a platform state and a base state takes them
as arrays in the order ``pose, twist, acceleration, base_pose, base_twist, base_acceleration`` (those it needs),
and equally as the two states, in the same place and order::

    hp.inverse_dynamics(model, pose, twist, acceleration, base_pose, base_twist, base_acceleration)
    platform = PlatformState(pose, twist, acceleration)
    hp.inverse_dynamics(model, platform, BaseState(base_pose, base_twist, base_acceleration))
    hp.inverse_kinematics(design, PlatformState(pose), BaseState(base_pose))

(:func:`accepts_states`). A function's other arguments follow the states, in their own order or by keyword. A field
the function does not take must be zero (the forward dynamics computes the acceleration: a state with one is
refused rather than ignored), and a base state at rest at {I} is the same as no base state.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from ._numbers import as_array
from .errors import InputError, InputTypeError

_PLATFORM_FIELDS = ("pose", "twist", "acceleration")
_BASE_FIELDS = ("base_pose", "base_twist", "base_acceleration")


def _fields(owner: str, pose: object, twist: object, acceleration: object) -> tuple[np.ndarray, ...]:
    """The three fields as float arrays ``(..., 6)`` of one batch shape (``None``: zeros of the pose's shape)."""
    p = np.zeros(6) if pose is None else as_array(pose, f"{owner}.pose", (6,))
    out = [np.array(p, dtype=float)]
    for name, x in (("twist", twist), ("acceleration", acceleration)):
        a = np.zeros(p.shape) if x is None else np.array(as_array(x, f"{owner}.{name}", (6,)), dtype=float)
        if a.shape != p.shape:
            raise InputError(f"{owner}.{name}: expected the pose's shape {p.shape}, got {a.shape}")
        out.append(a)
    return tuple(out)  # writable (as the kernels' one specialisation wants): the state's own copies


@dataclass(frozen=True, init=False)
class PlatformState:
    """The platform's motion in {I}, batch shape ``(...)``.

    Attributes:
        pose: ``(..., 6)``: the TCP's position [m] and the Cardan angles alpha, beta, gamma [rad].
        twist: ``(..., 6)``: ``[t_dot; omega]`` [m/s, rad/s] (zeros if not given).
        acceleration: ``(..., 6)``: ``[t_ddot; omega_dot]`` [m/s^2, rad/s^2] (zeros if not given).
    """

    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray

    def __init__(self, pose: object, twist: object | None = None, acceleration: object | None = None) -> None:
        if pose is None:
            raise InputTypeError("platform.pose: expected 6 numbers (or an array (..., 6)), got None")
        for name, value in zip(_PLATFORM_FIELDS, _fields("platform", pose, twist, acceleration), strict=True):
            object.__setattr__(self, name, value)


@dataclass(frozen=True, init=False)
class BaseState:
    """The base's motion in {I} (the pose of {B} and its derivatives), batch shape ``(...)``; all zeros: the base at
    rest at {I}.

    Attributes:
        pose: ``(..., 6)``: the origin of {B} [m] and its Cardan angles [rad] (zeros if not given).
        twist: ``(..., 6)``: ``[t_dot; omega]`` [m/s, rad/s]; acceleration: ``(..., 6)``: ``[t_ddot; omega_dot]``.
    """

    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray

    def __init__(self, pose: object | None = None, twist: object | None = None, acceleration: object | None = None):
        for name, value in zip(_PLATFORM_FIELDS, _fields("base", pose, twist, acceleration), strict=True):
            object.__setattr__(self, name, value)


F = TypeVar("F", bound=Callable)


def accepts_states(fn: F) -> F:
    """Let ``fn`` (whose parameters include ``pose`` and some of ``twist, acceleration, base_pose, base_twist,
    base_acceleration``) also take a :class:`PlatformState` in place of ``pose`` and, after it, a
    :class:`BaseState` (positionally, anywhere after it, or as ``base=``); its other parameters follow in their order
    or by keyword: ``forward_dynamics(model, PlatformState(pose, twist), servo_moments, BaseState(...))``.
    Calls with arrays go straight through."""
    names = list(inspect.signature(fn).parameters)
    at = names.index("pose")
    platform = [n for n in _PLATFORM_FIELDS if n in names]
    base = [n for n in _BASE_FIELDS if n in names]
    others = [n for n in names[at + 1 :] if n not in platform and n not in base]
    what = fn.__qualname__

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if len(args) == at and type(kwargs.get("pose")) is PlatformState:  # the state by keyword: pose=...
            args = (*args, kwargs.pop("pose"))
        if len(args) <= at or type(args[at]) is not PlatformState:
            if "base" not in kwargs:
                return fn(*args, **kwargs)
            return fn(*args, **_base_fields(what, base, kwargs.pop("base")), **kwargs)
        state, rest = args[at], list(args[at + 1 :])
        bases = [k for k, x in enumerate(rest) if type(x) is BaseState]
        if len(bases) > 1:
            raise InputError(f"{what}: more than one BaseState")
        base_state = rest.pop(bases[0]) if bases else None
        if "base" in kwargs:
            if base_state is not None:
                raise InputError(f"{what}: the base state given twice (positionally and as base=)")
            base_state = kwargs.pop("base")
        if len(rest) > len(others):
            raise InputTypeError(f"{what}: after the states, at most {len(others)} arguments ({', '.join(others)})")
        call = dict(zip(others, rest, strict=False))
        for k in kwargs:
            if k in platform or k in base or k in call:
                raise InputError(f"{what}: {k} given twice")
        call.update(kwargs)
        for n in _PLATFORM_FIELDS:
            value = getattr(state, n)
            if n in platform:
                call[n] = value
            elif value.any():
                raise InputError(f"{what} takes no platform {n}: the PlatformState's must be zero")
        call.update(_base_fields(what, base, base_state))
        return fn(*args[:at], **call)

    return wrapper  # type: ignore[return-value]


def _base_fields(what: str, base: list[str], state: object) -> dict:
    """The base arguments of a :class:`BaseState` (``None`` for each field at zero: at rest at {I})."""
    if state is None:
        return {}
    if type(state) is not BaseState:
        raise InputTypeError(f"{what}: base: expected a BaseState, got {type(state).__name__}")
    out = {}
    for n in _PLATFORM_FIELDS:
        value, name = getattr(state, n), f"base_{n}"
        if name in base:
            out[name] = value if value.any() else None
        elif value.any():
            raise InputError(f"{what} takes no base {n}: the BaseState's must be zero")
    return out


__all__ = ["BaseState", "PlatformState", "accepts_states"]
