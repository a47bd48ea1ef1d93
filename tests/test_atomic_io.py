"""The one write helper, output folders written as a whole, and the readers' checks (docs/files.md)."""

from __future__ import annotations

import ast
import json
import os
import re
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hexapod_pin import HexapodDesign, SimulationResult, save_design
from hexapod_pin.atomic_io import atomic_write, json_text
from hexapod_pin.errors import InputError, ResultFileError
from hexapod_pin.output_folder import MANIFEST, OutputFolder, check_file, check_folder, read_manifest

ROOT = Path(__file__).resolve().parent.parent


def _result(k: int = 5) -> SimulationResult:
    rng = np.random.default_rng(3)
    six = {n: rng.normal(size=(k, 6)) for n in SimulationResult._ARRAYS[1:9]}
    return SimulationResult(
        t=np.arange(k) * 1e-3,
        **six,
        closure_error=np.zeros(k),
        energy=np.ones(k),
        work=np.zeros(k),
        controlled=np.arange(k) > 1,
        events=["e"],
        info={"dt": 1e-3},
    )


# ----------------------------------------------------------------------------------------------- atomic_write
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "f.bin"
    atomic_write(path, b"old")

    def writer(f):
        f.write(b"partial new content")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(path, writer=writer)
    assert path.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["f.bin"]


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "f.txt"
    atomic_write(path, "old")

    def writer(f):
        f.write(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, writer=writer)
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["f.txt"]


def test_new_files_get_the_umask_mode_and_old_files_keep_theirs(tmp_path):
    mask = os.umask(0o027)
    try:
        atomic_write(tmp_path / "new.txt", "x")
        (tmp_path / "plain.txt").write_text("x")  # what open() gives, for comparison
    finally:
        os.umask(mask)
    mode = stat.S_IMODE((tmp_path / "new.txt").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode) == 0o640
    os.chmod(tmp_path / "new.txt", 0o600)
    atomic_write(tmp_path / "new.txt", "y")
    assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o600


def test_a_symlink_is_written_through(tmp_path):
    (tmp_path / "real.txt").write_text("old")
    (tmp_path / "link.txt").symlink_to(tmp_path / "real.txt")
    atomic_write(tmp_path / "link.txt", "new")
    assert (tmp_path / "link.txt").is_symlink() and (tmp_path / "real.txt").read_text() == "new"


def test_atomic_write_takes_data_or_a_writer():
    with pytest.raises(InputError):
        atomic_write("x", b"a", writer=lambda f: None)
    with pytest.raises(InputError):
        atomic_write("x")


def test_json_text_is_strict_json():
    text = json_text({"a": float("nan"), "b": [float("inf"), -float("inf")], "c": np.float64(1.5), "d": np.arange(2)})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c}")) == {
        "a": "NaN",
        "b": ["Infinity", "-Infinity"],
        "c": 1.5,
        "d": [0, 1],
    }


def test_a_failing_save_design_leaves_the_old_file(tmp_path):
    path = save_design(HexapodDesign.default(), tmp_path / "d.toml")
    before = path.read_bytes()
    bad = HexapodDesign.default()
    object.__setattr__(bad, "name", "bad \udc80 surrogate")  # cannot be encoded as UTF-8
    with pytest.raises(ValueError):
        save_design(bad, path)
    assert path.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["d.toml"]


# ------------------------------------------------------------------------------------------------ OutputFolder
def _write_run(out: Path, files: dict[str, str], **fields) -> list[Path]:
    with OutputFolder(out, "study", **fields) as stage:
        for name, text in files.items():
            atomic_write(stage.path / name, text)
    return stage.files


def test_a_new_run_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "out"
    _write_run(out, {"metrics.json": "{}", "path.png": "old plot"}, config={"run": 1})
    files = _write_run(out, {"metrics.json": "{}", "deviation.png": "new"}, config={"run": 2})
    assert sorted(os.listdir(out)) == ["deviation.png", MANIFEST, "metrics.json"]  # no old path.png beside
    assert files[-1] == out / MANIFEST and set(files) == {out / n for n in os.listdir(out)}
    m = check_folder(out)
    assert m["config"] == {"run": 2} and m["package_version"] and set(m["files"]) == {"metrics.json", "deviation.png"}
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no staging or old folder left


def test_a_failed_run_leaves_the_old_folder(tmp_path):
    out = tmp_path / "out"
    _write_run(out, {"metrics.json": "old"})
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    for exc in (RuntimeError, KeyboardInterrupt):
        with pytest.raises(exc), OutputFolder(out, "study") as stage:
            atomic_write(stage.path / "metrics.json", "new")
            raise exc
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
        assert sorted(os.listdir(tmp_path)) == ["out"]


def test_a_folder_with_foreign_files_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"notes\.txt"):
        _write_run(out, {"metrics.json": "{}"})
    assert (out / "notes.txt").read_text() == "mine"
    _write_run(tmp_path / "run", {"metrics.json": "{}"})
    (tmp_path / "run" / "extra.txt").write_text("added later")
    with pytest.raises(InputError, match=r"extra\.txt"):
        _write_run(tmp_path / "run", {"metrics.json": "{}"})
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        _write_run(tmp_path / "file", {"metrics.json": "{}"})


def test_a_folder_of_an_older_version_without_manifest_is_replaced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("metrics.json", "data.npz", "deviation.png", "path.png"):
        (out / name).write_text("old")
    _write_run(out, {"metrics.json": "{}"})
    assert sorted(os.listdir(out)) == [MANIFEST, "metrics.json"]


def test_check_folder_names_missing_and_stale_files(tmp_path):
    out = tmp_path / "out"
    _write_run(out, {"metrics.json": "{}", "a.png": "a", "b.png": "b"})
    (out / "a.png").unlink()
    (out / "b.png").write_text("edited")
    with pytest.raises(ResultFileError, match=r"missing a\.png.*stale.*b\.png"):
        check_folder(out)
    with pytest.raises(ResultFileError, match=r"b\.png"):
        check_file(out / "b.png")
    (out / MANIFEST).write_text("{not json")
    with pytest.raises(ResultFileError, match=MANIFEST):
        read_manifest(out)
    assert check_folder(tmp_path) is None  # no manifest: nothing to check


# ---------------------------------------------------------------------------------------- SimulationResult files
def test_save_returns_the_path_it_wrote(tmp_path):
    r = _result()
    path = r.save(tmp_path / "sim" / "res")
    assert path == tmp_path / "sim" / "res.npz" and path.is_file()
    back = SimulationResult.load(path)
    assert np.array_equal(back.pose, r.pose) and back.events == r.events and back.info == r.info
    with pytest.raises(ResultFileError, match="there is"):
        SimulationResult.load(tmp_path / "sim" / "res")


def _bad_files(tmp_path: Path) -> dict[str, Path]:
    good = _result().save(tmp_path / "good.npz")
    data = good.read_bytes()
    files = {"missing": tmp_path / "missing.npz"}
    (files.setdefault("truncated", tmp_path / "truncated.npz")).write_bytes(data[: len(data) // 2])
    (files.setdefault("tiny", tmp_path / "tiny.npz")).write_bytes(data[:130])
    np.savez(files.setdefault("foreign", tmp_path / "foreign.npz"), a=np.zeros(3))
    (files.setdefault("text", tmp_path / "text.npz")).write_text("not an archive")
    np.save(files.setdefault("npy", tmp_path / "single.npy"), np.zeros(3))
    arrays = dict(np.load(good))
    arrays["events"] = np.array([{"evil": 1}], dtype=object)
    np.savez(files.setdefault("pickle", tmp_path / "pickle.npz"), **arrays)
    arrays = dict(np.load(good))
    arrays["pose"] = arrays["pose"][:, :5]
    np.savez(files.setdefault("shape", tmp_path / "shape.npz"), **arrays)
    arrays = dict(np.load(good))
    arrays["controlled"] = arrays["controlled"].astype(float)
    np.savez(files.setdefault("dtype", tmp_path / "dtype.npz"), **arrays)
    with zipfile.ZipFile(good) as z:  # an archive without one of the arrays
        members = {n: z.read(n) for n in z.namelist() if n != "work.npy"}
    with zipfile.ZipFile(files.setdefault("incomplete", tmp_path / "incomplete.npz"), "w") as z:
        for n, b in members.items():
            z.writestr(n, b)
    files["folder"] = tmp_path
    return files


def test_load_of_a_bad_file_raises_a_package_error_naming_it(tmp_path):
    files = _bad_files(tmp_path)
    for kind, path in files.items():
        with pytest.raises(ResultFileError) as info:
            SimulationResult.load(path)
        assert str(path) in str(info.value) and isinstance(info.value, ValueError), (kind, info.value)


def test_load_refuses_a_result_that_differs_from_its_manifest(tmp_path):
    out = tmp_path / "run"
    with OutputFolder(out, "study") as stage:
        _result().save(stage.path / "data.npz")
    assert SimulationResult.load(out / "data.npz").t.size == 5
    _result(7).save(out / "data.npz")  # replaced behind the manifest's back
    with pytest.raises(ResultFileError, match=r"data\.npz"):
        SimulationResult.load(out / "data.npz")


# --------------------------------------------------------------------------------- no file written any other way
WRITE_CALLS = {
    *("write_text", "write_bytes", "savefig", "savez", "savez_compressed", "save", "tofile", "to_csv", "to_parquet"),
    "dump",
}
#: Direct writes that are atomic by themselves: the sweep store's lock file (``os.open`` with ``O_CREAT | O_EXCL``).
ALLOWED_WRITES = {"store.py: os.open"}


def _direct_writes(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
        if name == "open":
            mode = (
                node.args[1] if len(node.args) > 1 else next((k.value for k in node.keywords if k.arg == "mode"), None)
            )
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "os":
                found.append(f"{path.name}:{node.lineno}: os.open")
            elif mode is not None and not (isinstance(mode, ast.Constant) and set(str(mode.value)) <= set("rbt")):
                found.append(f"{path.name}:{node.lineno}: open(..., {ast.unparse(mode)})")
        elif name in WRITE_CALLS:
            module = f.value.id if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) else ""
            if name in ("save", "dump") and module not in ("np", "numpy", "json", "pickle"):
                continue  # a result's own save (through the helper), not numpy's or json's
            if (
                name in ("to_csv", "to_parquet")
                and not node.args
                and not any(k.arg in ("path", "path_or_buf") for k in node.keywords)
            ):
                continue  # pandas without a path returns the text or bytes in memory (then written by the helper)
            found.append(f"{path.name}:{node.lineno}: {module}.{name}")
    return found


def test_no_module_writes_files_except_through_the_helper():
    allowed = {"atomic_io.py", "_entry.py"}  # _entry: os.open of /dev/null for a closed pipe
    files = [*sorted((ROOT / "hexapod_pin").rglob("*.py")), *sorted((ROOT / "benchmarks").rglob("*.py"))]
    found = [w for p in files if p.name not in allowed for w in _direct_writes(p)]
    found = [w for w in found if re.sub(r":\d+:", ":", w) not in ALLOWED_WRITES]
    assert not found, found
    assert _direct_writes(ROOT / "hexapod_pin" / "atomic_io.py")  # the checker does see writes
