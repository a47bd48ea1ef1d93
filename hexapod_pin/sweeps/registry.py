"""Named studies: a study is a function of one case's parameters that returns named scalar metrics (and optional
arrays). Register your own with :func:`register_study`; a spec names it by its registered name or as
``"package.module:function"`` (a function decorated with :func:`register_study` in an importable module, so that
the workers can import it too).
"""

from __future__ import annotations

import functools
import importlib
import os
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..design import HexapodDesign
from .params import Param, SweepSpecError

#: A study: ``study(params, context) -> {metric: float, array_name: np.ndarray}``; ``params`` maps the case's
#: non-design parameter names (``"study.bandwidth"``) to values; the design is ``context.design``.
StudyFunction = Callable[[Mapping[str, Any], "CaseContext"], Mapping[str, Any]]


@dataclass(frozen=True)
class Study:
    """A registered study.

    Attributes:
        name: its name in specs.
        function: the study itself (module-level, so that workers import it).
        metrics: names of the scalar metrics it returns (a missing one is stored as NaN).
        arrays: optional array outputs, name -> (dimension names, shape).
        parameters: its own parameters (``"study.bandwidth"``) and their types; ``design.*`` and ``anchors.*``
            are accepted by every study.
        check: optional ``check(params) -> None`` run on the client for every case before anything is computed;
            it raises :class:`SweepSpecError` for an inconsistent combination.
        description: one line.
        batch: optional ``batch([(params, context), ...]) -> [mapping or exception, ...]``: the same study for many
            cases at once (module-level), each entry equal to ``function(params, context)`` or the exception it
            raises; the engine gives it only cases of one :attr:`batch_key`.
        batch_key: optional ``batch_key(params, context) -> hashable or None``: cases with equal keys may run in
            one :attr:`batch` call (``None``: run alone). Computed on the client, so it must be cheap.
    """

    name: str
    function: StudyFunction
    metrics: tuple[str, ...]
    arrays: Mapping[str, tuple[tuple[str, ...], tuple[int, ...]]] = field(default_factory=dict)
    parameters: Mapping[str, Param] = field(default_factory=dict)
    check: Callable[[Mapping[str, Any]], None] | None = None
    description: str = ""
    batch: Callable[[list], list] | None = None
    batch_key: Callable[[Mapping[str, Any], CaseContext], Any] | None = None


_REGISTRY: dict[str, Study] = {}


def register_study(
    name: str,
    *,
    metrics: tuple[str, ...] | list[str],
    arrays: Mapping[str, tuple[tuple[str, ...], tuple[int, ...]]] | None = None,
    parameters: Mapping[str, Param] | None = None,
    check: Callable[[Mapping[str, Any]], None] | None = None,
    description: str = "",
    batch: Callable[[list], list] | None = None,
    batch_key: Callable[[Mapping[str, Any], CaseContext], Any] | None = None,
) -> Callable[[StudyFunction], StudyFunction]:
    """Decorator registering ``function`` as the study ``name`` (see :class:`Study`); returns it unchanged."""
    if (batch is None) != (batch_key is None):
        raise SweepSpecError(f"study {name!r}: batch and batch_key go together")

    def deco(function: StudyFunction) -> StudyFunction:
        _REGISTRY[name] = Study(
            name,
            function,
            tuple(metrics),
            dict(arrays or {}),
            dict(parameters or {}),
            check,
            description,
            batch,
            batch_key,
        )
        return function

    return deco


#: The modules that register the built-in studies, imported by name when the registry is first read: they sit
#: above the engine (they run closed loops), so the registry names them instead of importing them.
BUILTIN_STUDY_MODULES = (
    "hexapod_pin.sweeps.builtin",
    "hexapod_pin.sweeps.robustness",
    "hexapod_pin.sweeps.design_search",
)


def studies() -> dict[str, Study]:
    """The registered studies by name (the built-in ones included)."""
    for module in BUILTIN_STUDY_MODULES:
        importlib.import_module(module)  # registers its studies (a no-op once imported)
    return dict(_REGISTRY)


def get_study(name: str) -> Study:
    """The study registered as ``name``, or ``"module:function"`` imported; :class:`SweepSpecError` if unknown."""
    known = studies()
    if name in known:
        return known[name]
    if ":" in name:
        module, _, attr = name.partition(":")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise SweepSpecError(f"study = {name!r}: cannot import it ({e})") from None
        for s in _REGISTRY.values():
            if s.function is fn:
                return s
        raise SweepSpecError(f"study = {name!r}: {attr} is not decorated with register_study")
    raise SweepSpecError(f"study = {name!r}: unknown study (registered: {', '.join(sorted(known))})")


# ---------------------------------------------------------------------- the workers' per-process model cache
_CACHE: OrderedDict[tuple, Any] = OrderedDict()
_CACHE_SIZE = 16
#: Builds and reuses in this process: {"built": n, "reused": n}.
CACHE_STATS = {"built": 0, "reused": 0}


@dataclass(frozen=True)
class CaseContext:
    """What a study gets besides its parameters.

    Attributes:
        index: the case's flat index in the sweep.
        seed: the case's own seed, derived from the spec's seed and the index (``numpy.random.SeedSequence``),
            the same wherever the case runs.
        design: the case's design (base design with its ``design.*`` / ``anchors.*`` overrides).
        design_hash: :func:`~hexapod_pin.sweeps.spec.design_hash` of it.
    """

    index: int
    seed: int
    design: HexapodDesign
    design_hash: str

    def cached(self, key: tuple, factory: Callable[[], Any]) -> Any:
        """``factory()`` built once per process for this design and ``key``, then reused (a small LRU cache):
        workers build each design's model once, not once per case. The object must be reusable across runs."""
        k = (self.design_hash, *key)
        if k in _CACHE:
            _CACHE.move_to_end(k)
            CACHE_STATS["reused"] += 1
            return _CACHE[k]
        value = factory()
        _CACHE[k] = value
        CACHE_STATS["built"] += 1
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
        return value


@functools.cache
def worker_id() -> str:
    """``host:pid`` of this process."""
    import socket

    return f"{socket.gethostname()}:{os.getpid()}"
