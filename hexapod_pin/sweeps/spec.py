"""The sweep specification: which study, over which parameters, in Python or as a TOML file.

A sweep is one of

- ``grid``: the full grid of the axes' values (the axes become the store's dimensions);
- ``list``: an explicit list of cases (dimension ``case``);
- ``monte_carlo`` / ``latin_hypercube``: ``samples`` seeded random cases from per-parameter distributions
  (dimension ``case``): ``{"uniform": [lo, hi]}``, ``{"normal": [mean, std]}``, ``{"loguniform": [lo, hi]}``,
  ``{"integers": [lo, hi]}`` (inclusive) or ``{"choice": [v1, v2, ...]}``;

plus ``fixed`` parameters shared by every case. The TOML form (see ``docs/sweeps.md``)::

    study = "isolation"
    seed = 7
    design = "my_design.toml"      # optional, relative to the spec file; default the reference design
    [fixed]
    "study.duration" = 2.0
    [grid]
    "design.payload.mass" = [10.0, 25.0, 40.0]
    "study.bandwidth" = [10.0, 20.0]

Every mistake is a :class:`SweepSpecError` of one line naming the file, the key and the value.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..design import HexapodDesign
from ..errors import DesignError
from .params import Param, SweepSpecError, design_param
from .registry import Study, get_study

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KINDS = ("grid", "list", "monte_carlo", "latin_hypercube")
DISTRIBUTIONS = ("uniform", "normal", "loguniform", "integers", "choice")
_TOP_KEYS = {"name", "study", "seed", "design", "fixed", "grid", "cases", "sample"}


def design_canonical(design: HexapodDesign) -> dict[str, Any]:
    """The design as the plain data :func:`design_hash` hashes: every field but the name, bodies as
    ``{mass, com, inertia}``, arrays as lists; a field that has a default and holds it is left out.

    Leaving defaults out keeps a design's hash when a later version adds a field with a default: a store written
    before the field existed still resumes, since its designs had, in effect, the new field's default.
    """
    data = {}
    for f in dataclasses.fields(design):
        if f.name == "name":
            continue
        v = getattr(design, f.name)
        if f.default is not dataclasses.MISSING and isinstance(f.default, (int, float)) and v == f.default:
            continue
        if v is not None and hasattr(v, "mass"):
            v = {"mass": v.mass, "com": v.com.tolist(), "inertia": v.inertia.tolist()}
        elif hasattr(v, "tolist"):
            v = v.tolist()
        data[f.name] = v
    return data


def design_hash(design: HexapodDesign) -> str:
    """sha256 (hex) of the design's canonical JSON (:func:`design_canonical`; floats round-trip exactly)."""
    return hashlib.sha256(json.dumps(design_canonical(design), sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A sweep (see the module docstring). Validated on construction: :class:`SweepSpecError` for a mistake.

    Attributes:
        study: a registered study's name (or ``"module:function"``).
        kind: one of :data:`KINDS`.
        axes: ``grid``: parameter -> its values (order kept: the store's dimensions).
        cases: ``list``: one mapping of parameter -> value per case.
        distributions: ``monte_carlo`` / ``latin_hypercube``: parameter -> ``{"uniform": [lo, hi]}``...
        samples: number of random cases.
        seed: the sweep's seed: the random cases and every case's own seed derive from it.
        fixed: parameters shared by all cases.
        design: the base design (default: the reference design).
        name: a label.
        source: where the spec came from (for error messages).
    """

    study: str
    kind: str
    axes: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    cases: Sequence[Mapping[str, Any]] = ()
    distributions: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    fixed: Mapping[str, Any] = field(default_factory=dict)
    design: HexapodDesign | None = None
    name: str = ""
    source: str = "<spec>"

    def __post_init__(self) -> None:
        src = self.source
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if self.design is None:
            set_("design", HexapodDesign.default())
        elif not isinstance(self.design, HexapodDesign):
            raise SweepSpecError(f"{src}: design = {self.design!r}: expected a HexapodDesign")
        if not isinstance(self.study, str):
            raise SweepSpecError(f"{src}: study = {self.study!r}: expected a study name")
        try:
            study = get_study(self.study)
        except SweepSpecError as e:
            raise SweepSpecError(f"{src}: {e}") from None
        if self.kind not in KINDS:
            raise SweepSpecError(f"{src}: kind = {self.kind!r}: expected one of {', '.join(KINDS)}")
        set_("seed", Param("int").check("seed", self.seed, src))
        if self.seed < 0:
            raise SweepSpecError(f"{src}: seed = {self.seed}: must be >= 0")
        set_("name", Param("str").check("name", self.name, src))
        check = lambda n, v, where: self.param(n, where, study).check(n, v, where)  # noqa: E731
        if not isinstance(self.fixed, Mapping):
            raise SweepSpecError(f"{src}: fixed = {self.fixed!r}: expected a table of parameter = value")
        set_("fixed", {n: check(n, v, f"{src}: fixed") for n, v in self.fixed.items()})
        swept: list[str] = []
        if self.kind == "grid":
            set_("axes", self._axes(src, check))
            swept = list(self.axes)
        elif self.kind == "list":
            set_("cases", self._cases(src, check))
            swept = sorted({n for c in self.cases for n in c})
        else:
            set_("distributions", self._distributions(src, study))
            set_("samples", Param("int").check("samples", self.samples, f"{src}: sample"))
            if self.samples < 1:
                raise SweepSpecError(f"{src}: sample: samples = {self.samples}: must be >= 1 (an empty sweep)")
            swept = list(self.distributions)
        for n in swept:
            if n in self.fixed:
                raise SweepSpecError(f"{src}: {n}: both fixed and swept")
            if not self.param(n, src, study).sweepable:
                raise SweepSpecError(f"{src}: {n}: a whole array can only be fixed; sweep one element, {n}[i]")

    # ------------------------------------------------------------------ validation helpers
    def param(self, name: str, where: str = "", study: Study | None = None) -> Param:
        """The type of parameter ``name``; :class:`SweepSpecError` (one line) for an unknown one."""
        at = f"{where}: " if where else ""
        if not isinstance(name, str):
            raise SweepSpecError(f"{at}{name!r}: a parameter name must be a string")
        study = study or get_study(self.study)
        ns = name.partition(".")[0]
        if ns in ("design", "anchors"):
            try:
                return design_param(name, self.design)
            except SweepSpecError as e:
                raise SweepSpecError(f"{at}{e}") from None
        if name in study.parameters:
            return study.parameters[name]
        own = ", ".join(study.parameters) or "none"
        raise SweepSpecError(f"{at}{name}: unknown parameter for study {study.name!r} (design.*, anchors.* and: {own})")

    def _axes(self, src: str, check) -> dict[str, list]:
        if not isinstance(self.axes, Mapping) or not self.axes:
            raise SweepSpecError(f"{src}: grid: empty grid (give at least one parameter with its values)")
        out = {}
        for n, values in self.axes.items():
            if not isinstance(values, (list, tuple)):
                raise SweepSpecError(f"{src}: grid: {n} = {values!r}: expected a list of values")
            if not values:
                raise SweepSpecError(f"{src}: grid: {n} = []: empty grid axis")
            vals = [check(n, v, f"{src}: grid") for v in values]
            dup = {json.dumps(v) for v in vals}
            if len(dup) != len(vals):
                raise SweepSpecError(f"{src}: grid: {n} = {values!r}: repeated values")
            out[n] = vals
        return out

    def _cases(self, src: str, check) -> list[dict]:
        if not isinstance(self.cases, (list, tuple)) or not self.cases:
            raise SweepSpecError(f"{src}: cases: empty list of cases")
        out = []
        for i, c in enumerate(self.cases):
            if not isinstance(c, Mapping) or not c:
                raise SweepSpecError(f"{src}: cases[{i}] = {c!r}: expected a non-empty table of parameter = value")
            out.append({n: check(n, v, f"{src}: cases[{i}]") for n, v in c.items()})
        names = set(out[0])
        for i, c in enumerate(out):
            if set(c) != names:
                extra = sorted(set(c) ^ names)[0]
                raise SweepSpecError(f"{src}: cases[{i}]: {extra}: every case must set the same parameters")
        return out

    def _distributions(self, src: str, study: Study) -> dict[str, dict]:
        where = f"{src}: sample.params"
        if not isinstance(self.distributions, Mapping) or not self.distributions:
            raise SweepSpecError(f"{where}: empty sample (give at least one parameter with its distribution)")
        out = {}
        for n, d in self.distributions.items():
            p = self.param(n, where, study)
            if not isinstance(d, Mapping) or len(d) != 1 or next(iter(d)) not in DISTRIBUTIONS:
                raise SweepSpecError(
                    f"{where}: {n} = {d!r}: expected one of " + ", ".join(f"{{{k} = [...]}}" for k in DISTRIBUTIONS)
                )
            ((kind, args),) = d.items()
            if not isinstance(args, (list, tuple)) or not args:
                raise SweepSpecError(f"{where}: {n}.{kind} = {args!r}: expected a non-empty list")
            if kind == "choice":
                out[n] = {kind: [p.check(n, v, where) for v in args]}
                continue
            numeric = "int" if kind == "integers" else "float"
            if p.kind != numeric and not (kind == "integers" and p.kind == "float"):
                raise SweepSpecError(f"{where}: {n}: {kind} does not fit a parameter of type {p.kind} (use choice)")
            if len(args) != 2:
                raise SweepSpecError(f"{where}: {n}.{kind} = {list(args)!r}: expected two numbers")
            a, b = (Param(numeric).check(f"{n}.{kind}", v, where) for v in args)
            if kind == "normal" and not b > 0:
                raise SweepSpecError(f"{where}: {n}.normal = {list(args)!r}: the standard deviation must be > 0")
            if kind != "normal" and not a < b:
                raise SweepSpecError(f"{where}: {n}.{kind} = {list(args)!r}: expected lo < hi")
            if kind == "loguniform" and not a > 0:
                raise SweepSpecError(f"{where}: {n}.loguniform = {list(args)!r}: expected 0 < lo")
            out[n] = {kind: [a, b]}
        return out

    # ------------------------------------------------------------------ views
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (the design by its hash), stored with the results."""
        d: dict[str, Any] = {"name": self.name, "study": self.study, "kind": self.kind, "seed": self.seed}
        d["design_hash"] = design_hash(self.design)
        d["fixed"] = dict(self.fixed)
        if self.kind == "grid":
            d["axes"] = {k: list(v) for k, v in self.axes.items()}
        elif self.kind == "list":
            d["cases"] = [dict(c) for c in self.cases]
        else:
            d["distributions"] = {k: dict(v) for k, v in self.distributions.items()}
            d["samples"] = self.samples
        return d

    @property
    def hash(self) -> str:
        """sha256 (hex) of :meth:`to_dict` without the name: equal specs give equal hashes."""
        d = self.to_dict()
        d.pop("name")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    @property
    def dims(self) -> tuple[str, ...]:
        """The store's dimensions: the grid's axes, else ``("case",)``."""
        return tuple(self.axes) if self.kind == "grid" else ("case",)

    @property
    def shape(self) -> tuple[int, ...]:
        """Sizes of :attr:`dims`."""
        if self.kind == "grid":
            return tuple(len(v) for v in self.axes.values())
        return (len(self.cases),) if self.kind == "list" else (self.samples,)

    @property
    def size(self) -> int:
        """Number of cases."""
        return math.prod(self.shape)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def grid(cls, study: str, axes: Mapping[str, Sequence[Any]], **kw: Any) -> SweepSpec:
        """The full grid of ``axes`` (parameter -> values)."""
        return cls(study, "grid", axes=axes, **kw)

    @classmethod
    def explicit(cls, study: str, cases: Sequence[Mapping[str, Any]], **kw: Any) -> SweepSpec:
        """An explicit list of cases."""
        return cls(study, "list", cases=cases, **kw)

    @classmethod
    def monte_carlo(cls, study: str, distributions: Mapping[str, Mapping], samples: int, **kw: Any) -> SweepSpec:
        """``samples`` independent random cases."""
        return cls(study, "monte_carlo", distributions=distributions, samples=samples, **kw)

    @classmethod
    def latin_hypercube(cls, study: str, distributions: Mapping[str, Mapping], samples: int, **kw: Any) -> SweepSpec:
        """``samples`` random cases stratified in every parameter (a Latin hypercube)."""
        return cls(study, "latin_hypercube", distributions=distributions, samples=samples, **kw)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<spec>", base_dir: Path | None = None) -> SweepSpec:
        """The spec of a parsed TOML mapping (see the module docstring)."""
        unknown = sorted(set(data) - _TOP_KEYS)
        if unknown:
            raise SweepSpecError(f"{source}: {unknown[0]}: unknown key (expected {', '.join(sorted(_TOP_KEYS))})")
        if "study" not in data:
            raise SweepSpecError(f"{source}: study: missing (the name of a registered study)")
        given = [k for k in ("grid", "cases", "sample") if k in data]
        if len(given) != 1:
            raise SweepSpecError(f"{source}: give exactly one of [grid], [[cases]] or [sample], got {given or 'none'}")
        kw: dict[str, Any] = {"source": source, "seed": data.get("seed", 0), "name": data.get("name", "")}
        kw["fixed"] = data.get("fixed", {})
        if "design" in data:
            path = data["design"]
            if not isinstance(path, str):
                raise SweepSpecError(f"{source}: design = {path!r}: expected the path of a design file")
            from ..design_io import load_design

            p = Path(path) if base_dir is None or Path(path).is_absolute() else base_dir / path
            try:
                kw["design"] = load_design(p)
            except DesignError as e:
                raise SweepSpecError(f"{source}: design: {e}") from None
        study = data["study"]
        if "grid" in data:
            if not isinstance(data["grid"], Mapping):
                raise SweepSpecError(f"{source}: grid: expected a table of parameter = [values]")
            return cls(study, "grid", axes=data["grid"], **kw)
        if "cases" in data:
            return cls(study, "list", cases=data["cases"], **kw)
        s = data["sample"]
        if not isinstance(s, Mapping):
            raise SweepSpecError(f"{source}: sample: expected a table with method, samples and [sample.params]")
        extra = sorted(set(s) - {"method", "samples", "params"})
        if extra:
            raise SweepSpecError(f"{source}: sample.{extra[0]}: unknown key (expected method, samples, params)")
        method = s.get("method", "monte_carlo")
        if method not in ("monte_carlo", "latin_hypercube"):
            raise SweepSpecError(f"{source}: sample.method = {method!r}: expected 'monte_carlo' or 'latin_hypercube'")
        if "samples" not in s:
            raise SweepSpecError(f"{source}: sample.samples: missing (the number of cases)")
        return cls(study, method, distributions=s.get("params", {}), samples=s["samples"], **kw)

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepSpec:
        """Read a spec file; :class:`SweepSpecError` naming the file for any mistake."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as e:
            raise SweepSpecError(f"{path}: cannot read the spec file: {e.strerror}") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise SweepSpecError(f"{path}: not valid TOML: {e}") from None
        return cls.from_dict(data, str(path), path.parent)
