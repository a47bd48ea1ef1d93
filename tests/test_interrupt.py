"""Ctrl-C at random moments of a study over an existing output folder: the folder is always the old complete one
or the new complete one (docs/files.md), and the command ends with one line and exit status 130.

Most trials fork this (warm) test process into a child that runs the study command's ``main`` (the same code
``python -m hexapod_pin.studies`` runs, without paying the imports for every trial); two trials run the real
``python -m hexapod_pin.studies`` subprocess, one interrupted while it imports, one in its write phase.
"""

from __future__ import annotations

import hashlib
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexapod_pin.atomic_io import MANIFEST, check_folder
from hexapod_pin.studies import StudyConfig, run_study, write_outputs
from hexapod_pin.study_command import main

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork and SIGINT")

OLD = ["isolation", "--duration", "0.25", "--seed", "7", "--quiet"]
NEW = ["isolation", "--duration", "0.3", "--seed", "11", "--quiet"]
N_FORKED = 21  # Ctrl-C moments: half uniform over the whole run, half over the write phase, one after the end


def _snapshot(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _staging_seen(parent: Path, name: str) -> bool:
    return any(parent.glob(f".{name}.staging-*"))


def _fork_study(argv: list[str], err: Path) -> int:
    pid = os.fork()
    if pid == 0:  # the child: the study command with stdout discarded and stderr to a file
        code = 99
        try:
            sys.stdout = open(os.devnull, "w")
            sys.stderr = open(err, "w")
            signal.signal(signal.SIGINT, signal.default_int_handler)
            code = main(argv)
        except BaseException:  # anything escaping main fails the trial
            code = 98
        finally:
            for f in (sys.stdout, sys.stderr):
                f.flush()
            os._exit(code)
    return pid


def _interrupt(pid: int, parent: Path, name: str, delay: float, after_staging: bool) -> int:
    """SIGINT ``delay`` s after the start (or after the staging folder appears); returns the exit status."""
    t0 = time.perf_counter()
    if after_staging:
        while not _staging_seen(parent, name):
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return os.waitstatus_to_exitcode(status)
            time.sleep(0.002)
        t0 = time.perf_counter()
    while time.perf_counter() - t0 < delay:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.001)
    os.kill(pid, signal.SIGINT)
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def _classify(out: Path, old: dict[str, str]) -> str:
    """``"old"`` or ``"new"``; fails the test for anything else."""
    assert out.is_dir(), "the output folder vanished"
    leftovers = [p.name for p in out.parent.iterdir() if p != out and p.name != "err.txt"]
    assert not leftovers, f"staging or old folders left beside the output: {leftovers}"
    now = _snapshot(out)
    if now == old:
        return "old"
    manifest = check_folder(out)  # every listed file present with its hash
    assert manifest is not None and manifest["status"] == "complete"
    assert set(now) == {*manifest["files"], MANIFEST}, f"not in the manifest: {set(now) - set(manifest['files'])}"
    assert manifest["config"]["seed"] == 11 and manifest["config"]["duration"] == 0.3, "neither old nor new"
    return "new"


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """Compile and import everything once in this process (the forked children inherit it)."""
    config = StudyConfig(study="isolation", duration=0.05, clamp_until=0.02, settle=0.01)
    write_outputs(*run_study(config), tmp_path_factory.mktemp("warm") / "w", "warm")


def _old_folder(root: Path) -> tuple[Path, Path, dict[str, str]]:
    """``root/run/out``, a complete folder of the old settings, and a pristine copy to restore it from."""
    out = root / "run" / "out"
    pid = _fork_study([*OLD, "--out", str(out)], root / "err_old.txt")
    assert os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0
    pristine = root / "pristine"
    shutil.copytree(out, pristine)
    return out, pristine, _snapshot(out)


def _restore(out: Path, pristine: Path) -> None:
    shutil.rmtree(out)
    shutil.copytree(pristine, out)


def _check_exit(code: int, err: Path, state: str) -> None:
    lines = err.read_text().splitlines() if err.exists() else []
    if code == 0:  # finished before the signal
        assert state == "new" and not lines, lines
    else:
        assert code == 130, (code, lines)
        assert lines == ["hexapod-pin: interrupted"], lines


def test_ctrl_c_at_random_moments_leaves_the_old_or_the_new_folder(warm, tmp_path):
    out, pristine, old = _old_folder(tmp_path)
    err = out.parent / "err.txt"
    # The run's timing: total time and the start of the write phase (the staging folder appears).
    t0 = time.perf_counter()
    pid = _fork_study([*NEW, "--out", str(out)], err)
    while not _staging_seen(out.parent, out.name) and not os.waitpid(pid, os.WNOHANG)[0]:
        time.sleep(0.002)
    t_write = time.perf_counter() - t0
    assert os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0
    t_total = time.perf_counter() - t0
    assert _classify(out, old) == "new"

    rng = random.Random(20261216)
    moments = [(rng.uniform(0.0, 1.2 * t_total), False) for _ in range(N_FORKED // 2)]
    moments += [(rng.uniform(0.0, 1.2 * (t_total - t_write)), True) for _ in range(N_FORKED - N_FORKED // 2 - 1)]
    moments.append((3.0 * t_total, False))  # after the end: the new folder
    landed = {"old": 0, "new": 0}
    for delay, after_staging in moments:
        _restore(out, pristine)
        err.unlink(missing_ok=True)
        pid = _fork_study([*NEW, "--out", str(out)], err)
        code = _interrupt(pid, out.parent, out.name, delay, after_staging)
        state = _classify(out, old)
        _check_exit(code, err, state)
        landed[state] += 1
    print(f"\n{N_FORKED} Ctrl-C moments (run {t_total:.2f} s, writing from {t_write:.2f} s): {landed}")
    assert landed["old"] >= 1 and landed["new"] >= 1


def test_ctrl_c_in_the_real_command_while_importing_and_while_writing(warm, tmp_path):
    out, pristine, old = _old_folder(tmp_path)
    err = out.parent / "err.txt"
    cmd = [sys.executable, "-m", "hexapod_pin.studies", *NEW, "--out", str(out)]
    for after_staging, delay in ((False, 0.8), (True, 0.0)):
        _restore(out, pristine)
        with open(err, "w") as stderr:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=stderr)
            code = _interrupt(proc.pid, out.parent, out.name, delay, after_staging)
            proc.returncode = code
        state = _classify(out, old)
        _check_exit(code, err, state)
        assert state == "old" or code == 0
