"""Saving and loading :class:`~hexapod_pin.simulation.results.SimulationResult` (``.npz``, written atomically, read
back with every array's shape and type checked, no pickles)."""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_io import as_path, save_npz
from ..errors import ResultFileError
from ..output_folder import check_file

#: The arrays of a result file: name -> (trailing shape, dtype kind: "f" float, "b" bool).
ARRAYS: dict[str, tuple[tuple[int, ...], str]] = {
    "t": ((), "f"),
    "pose": ((6,), "f"),
    "twist": ((6,), "f"),
    "reference": ((6,), "f"),
    "base_pose": ((6,), "f"),
    "base_twist": ((6,), "f"),
    "base_acceleration": ((6,), "f"),
    "leg_lengths": ((6,), "f"),
    "servo_moments": ((6,), "f"),
    "closure_error": ((), "f"),
    "energy": ((), "f"),
    "work": ((), "f"),
    "controlled": ((), "b"),
}


def result_path(path: str | Path) -> Path:
    """The file :func:`save_result` writes for ``path``: ``.npz`` appended if the name lacks it (as numpy does)."""
    path = as_path(path)
    return path if path.name.endswith(".npz") else path.with_name(path.name + ".npz")


def save_result(result: Any, path: str | Path) -> Path:
    """Write ``result``'s arrays, events and info (JSON) to ``path`` (see :func:`result_path`); return it.

    Raises:
        InputTypeError: if ``path`` is not a path; OutputFileError: naming it if it cannot be written.
    """
    path = result_path(path)
    arrays = {k: np.asarray(getattr(result, k)) for k in ARRAYS}
    events, info = json.dumps(list(result.events)), json.dumps(dict(result.info))
    save_npz(path, **arrays, events=events, info=info)
    return path


def load_result(path: str | Path) -> dict[str, Any]:
    """Read a file written by :func:`save_result`: the keyword arguments of ``SimulationResult``.

    Raises:
        ResultFileError: naming the file if it is missing, not an ``.npz`` archive, truncated, holds other
            arrays (or pickled objects), arrays of the wrong shape or type, NaN or infinity in a float array, or
            differs from its folder's manifest.
        InputTypeError: if ``path`` is not a path (``str`` or ``os.PathLike``).
    """
    path = as_path(path)
    if not path.exists():
        hint = result_path(path)
        also = f" (there is {hint})" if hint != path and hint.exists() else ""
        raise ResultFileError(path, f"no such result file{also}")
    if path.is_dir():
        raise ResultFileError(path, "is a folder, not a result file (its data.npz?)")
    check_file(path)
    try:
        archive = np.load(path, allow_pickle=False)
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise ResultFileError(path, "not an .npz archive (a single .npy array)")
        with archive as f:
            missing = [k for k in (*ARRAYS, "events", "info") if k not in f.files]
            if missing:
                raise ResultFileError(path, f"not a SimulationResult file: no {', '.join(missing)}")
            out = {k: f[k] for k in ARRAYS}
            events, info = str(f["events"][()]), str(f["info"][()])
    except ResultFileError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
        raise ResultFileError(path, f"not a readable .npz result file (truncated or foreign): {e}") from e
    k = out["t"].shape[0] if out["t"].ndim == 1 else -1
    if k < 1:
        raise ResultFileError(path, f"t: expected shape (K,) with K >= 1, got {out['t'].shape}")
    for name, (tail, kind) in ARRAYS.items():
        a = out[name]
        if a.shape != (k, *tail) or a.dtype.kind != kind:
            want = "float" if kind == "f" else "bool"
            raise ResultFileError(path, f"{name}: expected {want} of shape {(k, *tail)}, got {a.dtype} {a.shape}")
        if kind == "f" and not np.isfinite(a).all():
            idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
            raise ResultFileError(path, f"{name}: non-finite value {a[idx]} at index {idx}")
    try:
        out["events"], out["info"] = json.loads(events), json.loads(info)
    except ValueError as e:
        raise ResultFileError(path, f"events/info: not JSON: {e}") from e
    if not isinstance(out["events"], list) or not all(isinstance(e, str) for e in out["events"]):
        raise ResultFileError(path, "events: expected a list of strings")
    if not isinstance(out["info"], dict):
        raise ResultFileError(path, "info: expected a JSON object")
    return out
