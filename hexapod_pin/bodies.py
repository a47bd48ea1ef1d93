"""Rigid bodies: the inertial data of one body, its checks, and the inertia of simple shapes.

The lowest layer of a design: :class:`RigidBody` (mass, centre of gravity and inertia in the body's own frame),
the name rule every generated file relies on (:func:`check_name`), and the helpers that build the reference
design's bodies (:func:`cylinder_inertia`, :func:`box_inertia`, :func:`merge_bodies`). SI units throughout.
Like :mod:`hexapod_pin.design`, this module depends on numpy only.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._design_values import _array, _in_range
from .errors import DesignError

#: Relative tolerance for the symmetry of an inertia tensor and the triangle inequality (round-off level).
INERTIA_RTOL = 1e-9
#: Accepted body masses [kg]: 1 ug (the tests' "massless" legs weigh 1e-9 kg) to 1000 t (beyond the largest
#: flight-simulator payloads); heavier bodies square to beyond the float range in the mass matrix (1e200 kg: NaN).
MASS_RANGE = (1e-9, 1e6)
#: Largest accepted principal moment of inertia [kg m^2]: 1e6 kg at a 10 m radius of gyration; larger ones
#: overflow the dynamics' products like the masses above.
MAX_INERTIA = 1e8
#: Largest accepted length [m] (anchor coordinates, centres of gravity, the home pose's position, the stroke):
#: no hexapod is larger than a few metres; 1e200 m legs square to infinity.
MAX_LENGTH = 1e3
#: Longest accepted design or body name [characters]: a label, not a document.
MAX_NAME_LENGTH = 256
#: Characters refused in names: those outside XML 1.0's ``Char`` (the C0 controls but tab, LF and CR; lone
#: surrogates, which are not Unicode scalar values and have no UTF-8 or TOML form; U+FFFE, U+FFFF) and the
#: controls DEL and C1 (U+007F-U+009F). Tab and line breaks stay allowed: every generated file escapes them.
_FORBIDDEN_IN_NAME = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def check_name(field: str, value: Any) -> str:
    """``value`` as a plain ``str`` if it is an acceptable name, else :class:`DesignError` naming ``field``.

    A name is a ``str`` of at most :data:`MAX_NAME_LENGTH` characters without control characters (tab, LF and CR
    excepted), surrogates, U+FFFE or U+FFFF; any other text is fine (quotes, ``<``, ``&``, ``--``, ``]]>``,
    non-BMP characters, line breaks): the generated files escape it. See ``docs/security.md``.
    """
    if not isinstance(value, str):
        raise DesignError(field, value, f"expected a string, got {type(value).__name__}")
    s = str.__str__(value)  # a plain str, also for a str subclass
    if len(s) > MAX_NAME_LENGTH:
        raise DesignError(field, s[:32] + "...", f"{len(s)} characters: longer than {MAX_NAME_LENGTH}")
    bad = _FORBIDDEN_IN_NAME.search(s)
    if bad is not None:
        raise DesignError(
            field,
            s if len(s) <= 64 else s[:64] + "...",
            f"character U+{ord(bad.group()):04X} at index {bad.start()} is not allowed in a name "
            "(control characters other than tab and line breaks, surrogates, U+FFFE and U+FFFF are refused)",
        )
    return s


@dataclass(frozen=True, eq=False)
class RigidBody:
    """Inertial data of one rigid body, expressed in the body's own frame.

    Attributes:
        mass: [kg], in :data:`MASS_RANGE`.
        com: centre of gravity in the body frame, shape ``(3,)`` [m], coordinates within +-:data:`MAX_LENGTH`.
        inertia: inertia tensor about the centre of gravity, axes of the body frame, shape ``(3, 3)`` [kg m^2];
            symmetric positive definite with principal moments obeying the triangle inequality, at most
            :data:`MAX_INERTIA`.
        name: a label for error messages (a name as in :func:`check_name`); a design names its bodies after
            their slots.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    name: str = field(default="body", compare=False)

    def __post_init__(self) -> None:
        n = check_name("name", self.name)
        object.__setattr__(self, "name", n)
        object.__setattr__(self, "mass", _in_range(f"{n}.mass", self.mass, MASS_RANGE, "kg"))
        object.__setattr__(self, "com", _array(f"{n}.com", self.com, (3,), MAX_LENGTH))
        inertia = _array(f"{n}.inertia", self.inertia, (3, 3))
        object.__setattr__(self, "inertia", inertia)
        scale = float(np.max(np.abs(inertia)))
        if scale == 0.0:
            raise DesignError(f"{n}.inertia", inertia.tolist(), "must be positive definite, got zero")
        if np.max(np.abs(inertia - inertia.T)) > INERTIA_RTOL * scale:
            raise DesignError(f"{n}.inertia", inertia.tolist(), "must be symmetric")
        moments = np.linalg.eigvalsh(inertia)
        if moments[0] <= 0.0:
            raise DesignError(f"{n}.inertia", inertia.tolist(), f"must be positive definite (moments {moments})")
        if moments[2] > (moments[0] + moments[1]) * (1.0 + INERTIA_RTOL):
            raise DesignError(
                f"{n}.inertia", inertia.tolist(), f"principal moments {moments} violate the triangle inequality"
            )
        if moments[2] > MAX_INERTIA:
            raise DesignError(f"{n}.inertia", inertia.tolist(), f"principal moment {moments[2]:.3g} > {MAX_INERTIA:g}")

    def with_name(self, name: str) -> RigidBody:
        """The same body under another name (names appear in error messages)."""
        return dataclasses.replace(self, name=name)

    def inertia_about_origin(self) -> np.ndarray:
        """Inertia about the body-frame origin (parallel-axis theorem), shape ``(3, 3)`` [kg m^2]."""
        c = self.com
        return self.inertia + self.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RigidBody):
            return NotImplemented
        return (
            self.mass == other.mass
            and np.array_equal(self.com, other.com)
            and np.array_equal(self.inertia, other.inertia)
        )

    __hash__ = None  # type: ignore[assignment]


def merge_bodies(a: RigidBody, b: RigidBody, name: str) -> RigidBody:
    """Two bodies given in the same frame as one rigid body (parallel-axis theorem about the common centre)."""
    m = a.mass + b.mass
    c = (a.mass * a.com + b.mass * b.com) / m
    inertia = np.zeros((3, 3))
    for body in (a, b):
        d = body.com - c
        inertia += body.inertia + body.mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return RigidBody(m, c, inertia, name=name)


def cylinder_inertia(mass: float, radius: float, length: float, inner_radius: float = 0.0) -> np.ndarray:
    """Inertia about the centre of a (hollow) cylinder with its axis along ``z``, shape ``(3, 3)`` [kg m^2]."""
    r2 = radius**2 + inner_radius**2
    axial = 0.5 * mass * r2
    transverse = mass * (3.0 * r2 + length**2) / 12.0
    return np.diag([transverse, transverse, axial])


def box_inertia(mass: float, size: tuple[float, float, float]) -> np.ndarray:
    """Inertia about the centre of a solid box with edge lengths ``size`` [m], shape ``(3, 3)`` [kg m^2]."""
    x, y, z = size
    return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
