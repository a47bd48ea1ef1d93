"""Every file hexapod_pin writes: whole or not at all, and output folders that are consistent as a whole.

- :func:`atomic_write` writes one file: a temporary file in the same folder, flushed and ``fsync``-ed, then
  ``os.replace`` onto the target. A failed or interrupted write (``KeyboardInterrupt`` included) removes the
  temporary file and leaves the old file untouched. The new file gets the permissions a plain ``open(path, "w")``
  gives (the old file's mode, else ``0o666`` less the umask); a symbolic link is written through.
- :class:`OutputFolder` writes a folder (a study's ``metrics.json``, ``data.npz`` and plots, a ladder with its
  runs' folders): every file goes into a staging folder beside the target, then ``manifest.json`` (the settings,
  the package version, every file with its size and SHA-256) is written last and the staging folder takes the
  target's place in one step (``renameat2(RENAME_EXCHANGE)`` on Linux; elsewhere two renames with Ctrl-C held
  back in between). An interrupted run leaves the previous folder exactly as it was; no old file survives beside
  new ones.
- :func:`check_folder` and :func:`check_file` are the readers' side: a folder whose manifest names a missing file
  or a file whose hash does not match (stale, truncated, edited) is refused with a
  :class:`~hexapod_pin.errors.ResultFileError` naming the file.

The guarantees and the manifest's format: ``docs/files.md``.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from datetime import datetime, timezone
from pathlib import Path
from typing import IO, Any

from .errors import InputError, InputTypeError, OutputFileError, ResultFileError

#: The manifest's file name inside an output folder, and its format tag.
MANIFEST = "manifest.json"
MANIFEST_FORMAT = "hexapod_pin output folder"
MANIFEST_VERSION = 1

#: Names of the files the package writes into output folders: a folder without a manifest (written by an older
#: version) is replaced only if it holds nothing else.
OUTPUT_NAMES = frozenset(
    {
        MANIFEST,
        "metrics.json",
        "data.npz",
        "deviation.png",
        "servo_moments.png",
        "path.png",
        "ladder.json",
        "ladder.md",
        "rates.json",
        "rates.md",
        "rates.png",
        "transmissibility.json",
        "transmissibility.png",
        "identification.json",
        "design.toml",
        "record.npz",
        "envelope.json",
        "envelope.md",
        "screen.npz",
        *(f"envelope_{dof}.png" for dof in ("x", "y", "z", "alpha", "beta", "gamma")),
    }
)

_STAGING = ".staging-"
_OLD = ".old-"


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
    _fsync_dir(target.parent)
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


def _umask() -> int:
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
        return 0o666 & ~_umask()


def _fsync_dir(folder: Path) -> None:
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


# ------------------------------------------------------------------------------------------------ one folder
class OutputFolder:
    """A folder written as a whole: ``with OutputFolder(out, "study", config=...) as stage:`` write every file
    under ``stage.path`` (the staging folder); on leaving the block without an exception the manifest is written
    and the staging folder replaces ``out``. On an exception (``KeyboardInterrupt`` included) the staging folder
    is removed and ``out`` is untouched.

    Args:
        path: the output folder. An existing one is replaced only if it is empty, holds exactly the files its
            manifest lists, or (no manifest) only files named in :data:`OUTPUT_NAMES`: anything else would be
            deleted with it, and is refused.
        kind: what the folder holds (``"study"``, ``"ladder"``, ``"rates"``, ``"transmissibility"``).
        **fields: recorded in the manifest (``config=...``, ``status=...``); ``stage.fields`` may add more
            before the block ends.

    Attributes:
        path: the staging folder to write into; target: the final folder; files: after the commit, the final
        paths of the files written (manifest last).
    """

    def __init__(self, path: str | Path, kind: str, **fields: Any) -> None:
        self.target = Path(os.path.realpath(path))
        self.kind = kind
        self.fields = dict(fields)
        self.path = self.target  # the staging folder, once entered
        self.files: list[Path] = []
        self._staging: Path | None = None

    def __enter__(self) -> OutputFolder:
        check_replaceable(self.target)
        self.target.parent.mkdir(parents=True, exist_ok=True)
        _remove_dead_stagings(self.target)
        try:
            with _interrupts_held():  # a Ctrl-C held back here is raised at the end of the block: cleaned below
                self._staging = Path(
                    tempfile.mkdtemp(dir=self.target.parent, prefix=f".{self.target.name}{_STAGING}{os.getpid()}-")
                )
                os.chmod(self._staging, 0o777 & ~_umask())
        except BaseException:
            if self._staging is not None:
                shutil.rmtree(self._staging, ignore_errors=True)
            raise
        self.path = self._staging
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        try:
            if exc_type is None:
                self._commit()
        finally:
            if self._staging is not None and self._staging.exists():
                shutil.rmtree(self._staging, ignore_errors=True)

    def _commit(self) -> None:
        assert self._staging is not None
        stage = self._staging
        entries = {}
        for p in sorted(stage.rglob("*")):
            rel = p.relative_to(stage).as_posix()
            if p.is_file() and rel != MANIFEST:
                entries[rel] = {"bytes": p.stat().st_size, "sha256": sha256_file(p)}
        from ._version import __version__

        manifest = {
            "format": MANIFEST_FORMAT,
            "format_version": MANIFEST_VERSION,
            "kind": self.kind,
            "package": "hexapod_pin",
            "package_version": __version__,
            "written_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            **self.fields,
            "files": entries,
        }
        atomic_write(stage / MANIFEST, json_text(manifest))
        _fsync_dir(stage)
        _swap_in(stage, self.target)
        self._staging = None
        self.files = [self.target / rel for rel in entries] + [self.target / MANIFEST]


def check_replaceable(target: Path) -> None:
    """Refuse to replace ``target`` if that would delete anything the package did not write there.

    Raises:
        InputError: naming the folder and the first foreign entry.
    """
    if not os.path.lexists(target):
        return
    if not target.is_dir():
        raise InputError(f"out: {target} exists and is not a folder")
    manifest = None
    if (target / MANIFEST).is_file():
        with contextlib.suppress(ResultFileError):
            manifest = read_manifest(target)
    listed = set(manifest["files"]) if manifest is not None else None
    for p in sorted(target.rglob("*")):
        rel = p.relative_to(target).as_posix()
        if p.is_dir() and not p.is_symlink():
            continue
        if rel == MANIFEST or (p.name.startswith(".") and p.name.endswith(".part")):
            continue  # the manifest, or an interrupted atomic write's temporary file
        if listed is not None and rel in listed:
            continue
        if listed is None and p.name in OUTPUT_NAMES and p.is_file() and not p.is_symlink():
            continue
        raise InputError(
            f"out: {target} holds {rel}, which hexapod_pin did not write there; it would be deleted with the old "
            "outputs: move it or choose another output folder"
        )


def _swap_in(staging: Path, target: Path) -> None:
    """Put ``staging`` in ``target``'s place in one step; the old folder is deleted."""
    with _interrupts_held():
        if not os.path.lexists(target):
            os.rename(staging, target)
        elif _exchange(staging, target):
            shutil.rmtree(staging)  # now the old folder
        else:  # no atomic exchange: two renames (a crash between them leaves the old folder at `old`)
            old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}{_OLD}{os.getpid()}-"))
            os.rmdir(old)
            os.rename(target, old)
            os.rename(staging, target)
            shutil.rmtree(old)
        _fsync_dir(target.parent)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False where that is not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):  # glibc < 2.28, musl
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # the kernel or the file system cannot exchange
    raise OSError(err, f"cannot replace {b}: {os.strerror(err)}")


def _remove_dead_stagings(target: Path) -> None:
    """Remove staging and old folders beside ``target`` left by writers that no longer run."""
    for marker in (_STAGING, _OLD):
        for p in target.parent.glob(f".{target.name}{marker}*"):
            try:
                pid = int(p.name[len(target.name) + 1 + len(marker) :].split("-")[0])
            except ValueError:
                continue
            if pid != os.getpid() and not _alive(pid) and p.is_dir():
                shutil.rmtree(p, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """Hold back SIGINT (Ctrl-C) for a few system calls; it is delivered when the block ends (main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[tuple[int, Any]] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append((signum, frame)))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            if callable(previous):
                previous(*caught[0])  # Python's default handler raises KeyboardInterrupt here
            elif previous == signal.SIG_DFL:
                os.kill(os.getpid(), signal.SIGINT)


# ---------------------------------------------------------------------------------------------------- readers
def read_manifest(folder: str | Path) -> dict | None:
    """The manifest of an output folder, or ``None`` if it has none.

    Raises:
        ResultFileError: for a manifest that is not valid JSON or not in the package's format.
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        m = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ResultFileError(path, f"unreadable manifest: {e}") from e
    if not isinstance(m, dict) or m.get("format") != MANIFEST_FORMAT or not isinstance(m.get("files"), dict):
        raise ResultFileError(path, f"not a {MANIFEST_FORMAT} manifest")
    for rel, entry in m["files"].items():
        if not (
            isinstance(entry, dict) and isinstance(entry.get("sha256"), str) and isinstance(entry.get("bytes"), int)
        ):
            raise ResultFileError(path, f"malformed entry for {rel!r}")
    return m


def check_folder(folder: str | Path) -> dict | None:
    """Check an output folder against its manifest; returns the manifest (``None`` without one).

    Raises:
        ResultFileError: naming every listed file that is missing, and every one whose size or hash differs
            (stale, truncated or edited after the run wrote it).
    """
    folder = Path(folder)
    m = read_manifest(folder)
    if m is None:
        return None
    missing, stale = [], []
    for rel, entry in m["files"].items():
        p = folder / rel
        if not p.is_file():
            missing.append(rel)
        elif p.stat().st_size != entry["bytes"] or sha256_file(p) != entry["sha256"]:
            stale.append(rel)
    if missing or stale:
        parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
            [f"stale (size or hash differs) {', '.join(stale)}"] if stale else []
        )
        raise ResultFileError(folder, f"does not match its {MANIFEST}: {'; '.join(parts)}")
    return m


def check_file(path: str | Path) -> None:
    """If ``path``'s folder has a manifest listing it, check the file's size and hash against it.

    Raises:
        ResultFileError: naming the file if it differs from what the run wrote.
    """
    path = Path(path)
    m = read_manifest(path.parent)
    if m is None or path.name not in m["files"]:
        return
    entry = m["files"][path.name]
    if path.stat().st_size != entry["bytes"] or sha256_file(path) != entry["sha256"]:
        raise ResultFileError(path, f"does not match {path.parent / MANIFEST} (stale, truncated or edited)")


__all__ = [
    "MANIFEST",
    "OUTPUT_NAMES",
    "OutputFolder",
    "as_path",
    "atomic_write",
    "check_file",
    "check_folder",
    "check_replaceable",
    "json_text",
    "read_manifest",
    "save_figure",
    "save_npz",
    "sha256_file",
]
