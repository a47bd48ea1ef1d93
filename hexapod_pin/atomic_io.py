"""Every file hexapod_pin writes: whole or not at all.

:func:`atomic_write` writes one file: a temporary file in the same folder, flushed and ``fsync``-ed, then
``os.replace`` onto the target. A failed or interrupted write (``KeyboardInterrupt`` included) removes the temporary
file and leaves the old file untouched. The new file gets the permissions a plain ``open(path, "w")`` gives (the old
file's mode, else ``0o666`` less the umask); a symbolic link is written through. Whole folders, written as one and
checked on reading: :mod:`hexapod_pin.output_folder`.

The guarantees: ``docs/files.md``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from .errors import InputError, InputTypeError, OutputFileError


# ---------------------------------------------------------------------------------------------------- one file
def atomic_write(
    path: str | Path,
    data: bytes | str | None = None,
    *,
    writer: Callable[[IO[bytes]], object] | None = None,
    encoding: str = "utf-8",
) -> Path:
    """Write ``data`` (bytes, or text in ``encoding``), or whatever ``writer(file)`` writes, to ``path``.

    ``writer`` gets the temporary file open in binary mode (``np.savez_compressed(f, ...)``,
    ``fig.savefig(f, format="png")``). Parent folders are created. Returns the path written.

    Raises:
        InputError: for neither or both of ``data`` and ``writer``.
        InputTypeError: if ``path`` is not a path (``str`` or ``os.PathLike``).
        OutputFileError: naming ``path`` if it cannot be written: it is a folder, lies under a regular file, or
            the folder is not writable (an ``OSError``; the old file, if any, is untouched).
    """
    if (data is None) == (writer is None):
        raise InputError("atomic_write: pass either data or writer")
    if isinstance(data, str):
        data = data.encode(encoding)
    elif data is not None and not isinstance(data, bytes | bytearray | memoryview):
        raise InputError(f"atomic_write: data must be bytes or str, got {type(data).__name__}")
    path = as_path(path)
    try:
        target = Path(os.path.realpath(path)) if path.is_symlink() else path
        if target.is_dir():
            raise OutputFileError(path, "is a folder")
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _output_error(path, e) from e
    mode = _file_mode(target)
    tmp: str | None = None
    try:
        try:
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".part")
        except OSError as e:
            raise _output_error(path, e) from e
        with os.fdopen(fd, "wb") as f:
            if writer is not None:
                writer(f)
            else:
                f.write(data)  # type: ignore[arg-type]
            f.flush()
            os.fsync(f.fileno())
            if hasattr(os, "fchmod"):
                os.fchmod(f.fileno(), mode)
        try:
            os.replace(tmp, target)
        except OSError as e:
            raise _output_error(path, e) from e
        tmp = None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    fsync_dir(target.parent)
    return path


def as_path(path: object, name: str = "path") -> Path:
    """``path`` as a :class:`~pathlib.Path`: a ``str`` or ``os.PathLike`` (``None``, a number, bytes refused).

    Raises:
        InputTypeError: naming ``name``.
    """
    if isinstance(path, Path):
        return path
    if isinstance(path, str) or (isinstance(path, os.PathLike) and isinstance(os.fspath(path), str)):
        return Path(path)
    raise InputTypeError(f"{name}: expected a file path (str or os.PathLike), got {type(path).__name__} {path!r:.60}")


def _output_error(path: Path, err: OSError) -> OutputFileError:
    """``err`` as an :class:`OutputFileError` naming ``path``, with the reason in words."""
    if isinstance(err, OutputFileError):
        return err
    if isinstance(err, FileExistsError | NotADirectoryError):
        reason = f"a parent is a regular file, not a folder ({err.filename})"
    elif isinstance(err, IsADirectoryError):
        reason = "is a folder"
    elif isinstance(err, PermissionError):
        reason = f"no permission ({err.filename or path.parent})"
    else:
        reason = err.strerror or str(err)
    return OutputFileError(path, reason)


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Write a matplotlib figure with :func:`atomic_write`, in the format of ``path``'s suffix (PNG without one).

    Raises:
        ValueError: for a suffix matplotlib cannot write.
    """
    fmt = Path(path).suffix[1:].lower() or "png"
    return atomic_write(path, writer=lambda f: fig.savefig(f, format=fmt, dpi=dpi))


def save_npz(path: str | Path, **arrays: Any) -> Path:
    """Write ``arrays`` as a compressed ``.npz`` with :func:`atomic_write`, to ``path`` exactly."""
    import numpy as np

    return atomic_write(path, writer=lambda f: np.savez_compressed(f, **arrays))


def json_text(obj: Any) -> str:
    """``obj`` as strict JSON text (indented): non-finite floats become the strings ``"NaN"``, ``"Infinity"``,
    ``"-Infinity"`` (Python's ``json`` would write the invalid tokens ``NaN`` and ``Infinity``); numpy scalars
    and arrays become numbers and lists."""
    return json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n"


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    if hasattr(obj, "tolist"):  # numpy scalars and arrays
        return _jsonable(obj.tolist())
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj
        return "NaN" if math.isnan(obj) else ("Infinity" if obj > 0 else "-Infinity")
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"not JSON serialisable: {obj!r}")


def sha256_file(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:  # reading only
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows (Linux), else set and restored."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:  # reading only; Linux >= 4.7
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # elsewhere: read it by setting it (and put it back at once)
    os.umask(mask)
    return mask


def _file_mode(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~current_umask()


def fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (best effort: not every platform can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


__all__ = [
    "as_path",
    "atomic_write",
    "current_umask",
    "fsync_dir",
    "json_text",
    "save_figure",
    "save_npz",
    "sha256_file",
]
