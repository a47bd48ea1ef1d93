"""The results store: an xarray Dataset in a Zarr (v3) store, written case by case.

Layout (see ``docs/sweeps.md``):

- dimensions: the grid's axes (their values as coordinates), or ``case`` for a list or a random sample (each
  swept parameter a coordinate along ``case``); an array output adds its own dimensions (``leg``);
- one float64 variable per metric (NaN until computed), one per array output;
- per case: ``done`` (bool), ``error`` (the exception's one line, ``""`` if none), ``design_hash``,
  ``computed_run`` (the run that computed it, 1, 2...; 0 = not yet), ``wall_time_s`` and ``worker``;
- attributes: ``spec`` (JSON), ``spec_hash``, ``study``, ``hexapod_pin_version``, ``base_design`` (TOML) and
  ``runs`` (JSON list, one record per run).

Only the client writes, a batch of finished cases at a time: their variables, then their ``done`` flags. Zarr
replaces each chunk file atomically, so an interruption at any point leaves every stored case intact and the
cases being written marked not done.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import socket
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_io import atomic_write
from ..errors import InputError
from .registry import Study
from .spec import SweepSpec

FORMAT = "hexapod_pin.sweep"
FORMAT_VERSION = 1
#: Per-case bookkeeping variables (not metrics).
BOOKKEEPING = ("done", "error", "design_hash", "computed_run", "wall_time_s", "worker")
#: Cases per chunk (the client is the only writer, and zarr replaces chunk files atomically).
CHUNK_CASES = 256


class SweepStoreError(InputError):
    """A store cannot be used: another spec's results, not a sweep store, or in use by another client."""


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _version() -> str:
    from .._version import __version__

    return __version__


def _coord_array(values: Sequence[Any]) -> np.ndarray:
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=object)
    return np.array(values)


class ResultStore:
    """A sweep's Zarr store; :meth:`open_for` creates it or reopens it for the same spec."""

    def __init__(self, path: str | Path) -> None:
        import zarr

        self.path = Path(path)
        try:
            self.group = zarr.open_group(str(self.path), mode="r+")
        except (FileNotFoundError, ValueError, zarr.errors.GroupNotFoundError) as e:
            raise SweepStoreError(f"{self.path}: not a sweep store ({e})") from None
        if self.group.attrs.get("format") != FORMAT:
            raise SweepStoreError(f"{self.path}: not a sweep store (no format = {FORMAT!r} attribute)")
        self.shape = tuple(json.loads(self.group.attrs["shape"]))
        self._arrays: dict[str, Any] = {}
        self._mem: dict[str, np.ndarray] | None = None
        self.chunks = tuple(self.group["done"].chunks)
        kinds = {name: a.attrs.get("kind") for name, a in self.group.arrays()}
        #: The metric variables, and the array outputs with their extra shapes.
        self.metrics = sorted(n for n, kind in kinds.items() if kind == "metric")
        self.array_shapes = {n: self.group[n].shape[len(self.shape) :] for n, kind in kinds.items() if kind == "array"}

    # ------------------------------------------------------------------ creation
    @classmethod
    def open_for(
        cls, path: str | Path, spec: SweepSpec, study: Study, swept: Sequence[Mapping[str, Any]]
    ) -> ResultStore:
        """The store at ``path`` for ``spec``: created (template of NaN, nothing done) if missing; refused with
        :class:`SweepStoreError` if it holds another spec's results."""
        path = Path(path)
        if not path.exists():
            cls._create(path, spec, study, swept)
        store = cls(path)
        if store.group.attrs.get("spec_hash") != spec.hash:
            raise SweepStoreError(
                f"{path}: holds the results of another spec (spec_hash {store.group.attrs.get('spec_hash', '?')[:12]}"
                f" vs {spec.hash[:12]}); use another --out or remove it"
            )
        if spec.kind != "grid":
            stored = store.dataset()
            for name in swept[0]:
                now, was = _coord_array([c[name] for c in swept]), stored[name].values
                if now.shape != was.shape or not all(a == b for a, b in zip(now, was, strict=True)):
                    raise SweepStoreError(f"{path}: the cases of {name} differ from the stored ones (numpy/scipy?)")
        return store

    @classmethod
    def _create(cls, path: Path, spec: SweepSpec, study: Study, swept: Sequence[Mapping[str, Any]]) -> None:
        """The template: the coordinates written by xarray, every variable created empty (its fill value: NaN,
        ``False``, 0, ``""``), so that creating a large sweep's store writes no chunk."""
        import shutil

        import xarray as xr
        import zarr

        from ..design_io import design_to_toml

        dims, shape = spec.dims, spec.shape
        if spec.kind == "grid":
            coords = {n: _coord_array(v) for n, v in spec.axes.items()}
        else:
            coords = {"case": np.arange(spec.size)}
            for n in swept[0]:
                coords[n] = ("case", _coord_array([c[n] for c in swept]))
        attrs = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "study": spec.study,
            "spec": json.dumps(spec.to_dict(), sort_keys=True),
            "spec_hash": spec.hash,
            "hexapod_pin_version": _version(),
            "base_design": design_to_toml(spec.design),
            "created": _now(),
            "shape": json.dumps(list(shape)),
            "runs": "[]",
        }
        tmp = path.with_name(path.name + ".creating")
        shutil.rmtree(tmp, ignore_errors=True)
        with _quiet():
            xr.Dataset(coords=coords, attrs=attrs).to_zarr(str(tmp), mode="w", zarr_format=3, consolidated=False)
            group = zarr.open_group(str(tmp), mode="r+")
            chunks = case_chunks(shape)

            def create(name, dtype, fill, extra_dims=(), extra_shape=(), kind=None):
                group.create_array(
                    name,
                    shape=shape + tuple(extra_shape),
                    chunks=chunks + tuple(extra_shape),
                    dtype=dtype,
                    fill_value=fill,
                    dimension_names=(*dims, *extra_dims),
                    attributes={"kind": kind} if kind else {},
                )

            for m in study.metrics:
                create(m, "float64", np.nan, kind="metric")
            for name, (extra_dims, extra_shape) in study.arrays.items():
                create(name, "float64", np.nan, extra_dims, extra_shape, kind="array")
            create("done", "bool", False)
            create("computed_run", "int32", 0)
            create("wall_time_s", "float64", np.nan)
            for name in ("error", "design_hash", "worker"):
                create(name, str, "")
            zarr.consolidate_metadata(str(tmp))
        os.replace(tmp, path)  # a complete template or nothing

    # ------------------------------------------------------------------ reading
    def dataset(self):
        """The results as a lazy :class:`xarray.Dataset`."""
        return open_results(self.path)

    def flag(self, name: str) -> np.ndarray:
        """A per-case variable, flat in case order."""
        return np.asarray(self.group[name][...]).reshape(-1)

    @property
    def runs(self) -> list[dict]:
        """The runs so far (one record each)."""
        return json.loads(self.group.attrs.get("runs", "[]"))

    # ------------------------------------------------------------------ writing (the client only)
    def _array(self, name: str):
        if name not in self._arrays:
            self._arrays[name] = self.group[name]
        return self._arrays[name]

    def write_cases(self, records: Sequence[Mapping[str, Any]], run: int) -> None:
        """Write finished cases: every output (NaN where a case has none) and the bookkeeping, then the ``done``
        flags. The client keeps the store's variables in memory and writes whole chunks (no read), concurrently,
        in two zarr calls. Zarr replaces each chunk file atomically (a new file renamed over the old), so a crash
        leaves every chunk either before or after the write, and the cases being written not done."""
        from zarr.core.sync import sync

        if not records:
            return
        mem = self._memory()
        k = len(records)
        at = np.unravel_index(np.array([r["index"] for r in records], dtype=np.intp), self.shape)
        for name in self.metrics:
            mem[name][at] = [r["outputs"].get(name, np.nan) for r in records]
        for name, extra in self.array_shapes.items():
            values = np.full((k, *extra), np.nan)
            for j, r in enumerate(records):
                if name in r["outputs"]:
                    values[j] = r["outputs"][name]
            mem[name][at] = values
        for name in ("error", "design_hash", "worker", "wall_time_s"):
            mem[name][at] = [r[name] for r in records]
        mem["computed_run"][at] = run
        mem["done"][at] = True
        chunks = {tuple(int(i) // c for i, c in zip(p, self.chunks, strict=True)) for p in zip(*at, strict=True)}
        regions = [tuple(slice(i * c, (i + 1) * c) for i, c in zip(ch, self.chunks, strict=True)) for ch in chunks]
        names = [n for n in mem if n != "done"]
        sync(_gather([self._array(n).async_array.setitem(r, mem[n][r]) for n in names for r in regions]))
        sync(_gather([self._array("done").async_array.setitem(r, mem["done"][r]) for r in regions]))

    def _memory(self) -> dict[str, np.ndarray]:
        """Every variable of the store, read once (the client is the only writer)."""
        if self._mem is None:
            names = [*self.metrics, *self.array_shapes, *BOOKKEEPING]
            self._mem = {n: np.asarray(self._array(n)[...]) for n in names}
            for n in ("error", "design_hash", "worker"):
                self._mem[n] = self._mem[n].astype(object)
        return self._mem

    def write_case(self, index: int, record: Mapping[str, Any], run: int) -> None:
        """Write one finished case (see :meth:`write_cases`)."""
        self.write_cases([dict(record, index=index)], run)

    def set_runs(self, runs: list[dict]) -> None:
        """Replace the run records (attributes; the consolidated metadata refreshed)."""
        import zarr

        self.group.attrs["runs"] = json.dumps(runs)
        with _quiet():
            zarr.consolidate_metadata(str(self.path))

    # ------------------------------------------------------------------ one client at a time
    def lock(self) -> None:
        """Take the store's lock file (``host:pid``); :class:`SweepStoreError` if a live client holds it."""
        lock = self.lock_path
        me = f"{socket.gethostname()}:{os.getpid()}"
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                owner = lock.read_text().strip() if lock.exists() else ""
                host, _, pid = owner.partition(":")
                if host == socket.gethostname() and pid.isdigit() and not _alive(int(pid)):
                    lock.unlink(missing_ok=True)  # a stale lock of a dead client on this host
                    continue
                raise SweepStoreError(
                    f"{self.path}: in use by another client ({owner}); remove {lock} if it is not"
                ) from None
            with os.fdopen(fd, "w") as f:
                f.write(me)
            return
        raise SweepStoreError(f"{self.path}: cannot take the lock {lock}")  # pragma: no cover

    def unlock(self) -> None:
        """Release the lock file."""
        self.lock_path.unlink(missing_ok=True)

    @property
    def lock_path(self) -> Path:
        """``STORE.lock`` next to the store: the client writing it now."""
        return self.path.with_name(self.path.name + ".lock")


async def _gather(coroutines: list) -> None:
    await asyncio.gather(*coroutines)


def case_chunks(shape: tuple[int, ...], cases: int = CHUNK_CASES) -> tuple[int, ...]:
    """Chunks over the case dimensions of about ``cases`` cases, the last dimension first."""
    out = []
    room = cases
    for n in reversed(shape):
        c = max(1, min(n, room))
        out.append(c)
        room = max(1, room // c)
    return tuple(reversed(out))


@contextlib.contextmanager
def _quiet():
    """Zarr's notes that consolidated metadata and string dtypes are extensions of the v3 core spec, silenced."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(onsolidated metadata|not part of the Zarr format 3).*")
        yield


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def open_results(path: str | Path):
    """A sweep store as a lazy :class:`xarray.Dataset` (attributes: the spec, its hash, the version...)."""
    import xarray as xr

    path = Path(path)
    if not (path / "zarr.json").exists():
        raise SweepStoreError(f"{path}: no sweep store there")
    with _quiet():
        return xr.open_zarr(str(path), consolidated=True, chunks=None)


def to_dataframe(path_or_dataset, *, include_arrays: bool = False):
    """The results as a pandas table: one row per case (grid axes or the case index as the index), the swept
    parameters, every metric and the bookkeeping columns. ``include_arrays`` adds array outputs as one column
    per element (``servo_moment_peak_leg_Nm[3]``)."""
    ds = open_results(path_or_dataset) if isinstance(path_or_dataset, (str, Path)) else path_or_dataset
    case_dims = set(ds["done"].dims)
    scalar = [k for k in ds.data_vars if set(ds[k].dims) == case_dims]
    df = ds[scalar].to_dataframe()
    if include_arrays:
        for k in ds.data_vars:
            extra = [d for d in ds[k].dims if d not in case_dims]
            if len(extra) == 1:
                for j in range(ds.sizes[extra[0]]):
                    df[f"{k}[{j}]"] = ds[k].isel({extra[0]: j}).to_dataframe()[k].reindex(df.index).values
    return df


def export_parquet(path: str | Path, out: str | Path) -> Path:
    """Write :func:`to_dataframe` (with the arrays' elements) as Parquet, for SQL engines (needs pyarrow)."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise InputError("Parquet export needs pyarrow (pip install pyarrow); or export CSV") from None
    out = Path(out)
    table = to_dataframe(path, include_arrays=True).reset_index()
    atomic_write(out, table.to_parquet())  # the bytes in memory, then written whole: never half a file
    return out
