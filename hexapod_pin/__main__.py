"""``python -m hexapod_pin``: the package's main job.

A kinematic summary of the design at its home pose, then a short version of the paper's study 1 (base noise
0-5 Hz about alpha and beta, legs clamped, then the stabilisation controller of eq. (7) with the reduced model
and a one-sample delay) with its isolation in dB next to the paper's 42-59 dB.

Exit status: 0; 1 if the study stopped early on a limit; 2 for an error (one line on stderr); 130 on Ctrl-C.

With an empty numba cache (a new machine, a CI run, a source change), most of the first run is numba compiling the
kernels, one after the other. The study's kernels are then compiled in a second process, started at once, while
this one compiles the summary's: that process runs the same study for :data:`WARM_DURATION` seconds, with no
output, which fills the cache; this one waits for it before its own study, whose kernels it then loads from the
cache (the same machine code). That pays only with a core to spare: it is done when the numba cache lacks the
study's kernels, the process may use two cores or more and the load average of the last minute leaves one free
(a second process on a busy machine only adds its imports). ``HEXAPOD_PIN_WARM=0`` never does it, ``=1`` whatever
the load; ``NUMBA_DISABLE_JIT`` never.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import HexapodDesign, forward_kinematics, inverse_kinematics, platform_jacobian
from ._entry import EXIT_CHECK_FAILED, ArgumentParser, run_entry, say
from .design.files import load_design
from .kinematics.singularity import singularity_measures
from .kinematics.workspace import workspace_margins


def main(argv: Sequence[str] | None = None) -> int:
    """Print the kinematic summary, then run the short study (``--duration`` seconds, 0 to skip); returns the
    exit status."""
    return run_entry(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = ArgumentParser(prog="python -m hexapod_pin", description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", help="design file (TOML); default: the reference design")
    ap.add_argument("--design", dest="design_option", metavar="DESIGN", help="the same, as the other commands")
    ap.add_argument("--duration", type=float, default=4.0, help="simulated time of the study [s] (0: skip)")
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.design and args.design_option:
        ap.error("give the design file once (positional or --design)")
    path = args.design or args.design_option
    with _warming(path, args.duration > 0) as wait_for_warming:
        return _run(path, args.duration, wait_for_warming)


def _run(path: str | None, duration: float, wait_for_warming) -> int:
    design = load_design(path) if path else HexapodDesign.default()
    home = design.home_pose
    # the margins first: the warming process, if any, compiles the inverse kinematics meanwhile (its study needs it)
    ws = workspace_margins(design, home)
    sing = singularity_measures(design, home)
    legs = inverse_kinematics(design, home)
    J_p = platform_jacobian(design, home, legs=legs)
    fk = forward_kinematics(design, legs.b, home + np.array([0.01, -0.01, 0.02, 0.02, -0.01, 0.03]))
    np.set_printoptions(precision=6, suppress=True)
    print(
        f"hexapod_pin design {design.name!r}: moving mass {design.moving_mass:.1f} kg, "
        f"pitch P = {design.pitch:.4e} m/rad"
    )
    print(f"home pose (x, y, z [m], alpha, beta, gamma [rad]): {home}")
    print(f"leg lengths b [m]: {legs.b}")
    print(f"stroke [m]: [{design.leg_length_min}, {design.leg_length_max}]")
    print(f"J_p row 0: {J_p[0]}")
    print(f"scaled cond(J_p) = {float(sing.condition_number):.4f}, det = {float(sing.det_J):+.4e}")
    print(f"smallest normalised workspace margin: {float(ws.margin):.3f} ({ws.limiting_names()})")
    err = float(np.max(np.abs(fk.pose - home)))
    print(f"forward kinematics from a perturbed guess: {int(fk.iterations)} Newton steps, pose error {err:.1e}")
    if duration > 0:
        wait_for_warming()
        return _short_study(design, duration)
    return 0


def _study_config(duration: float):
    from .studies.paper import StudyConfig

    return StudyConfig(
        study="isolation",
        duration=duration,
        clamp_until=duration / 3,
        settle=min(0.5, duration / 12),
        model="reduced",
        delay_samples=1,
    )


def _short_study(design: HexapodDesign, duration: float) -> int:
    from .studies.paper import PAPER, run_study

    config = _study_config(duration)
    print(
        f"study 1, short: {duration:g} s, legs clamped for {config.clamp_until:.2g} s, then eq. (7) with the reduced "
        "model and a one-sample delay at 1 kHz ..."
    )
    _, metrics = run_study(config, design)
    iso = metrics.get("isolation_dB", {})
    gamma = metrics.get("induced_rms", {}).get("gamma_deg", float("nan"))
    lo, hi = PAPER["isolation_dB_alpha_beta"]
    print(
        f"isolation: alpha {iso.get('alpha', float('nan')):.1f} dB, beta {iso.get('beta', float('nan')):.1f} dB "
        f"(paper: {lo:.0f}-{hi:.0f} dB); induced gamma {gamma:.2e} deg RMS; "
        f"{metrics['real_time_factor']:.2f} x real time"
    )
    stop = metrics.get("stopped")
    if stop:
        say(f"stopped early: {stop['message']} ({duration:g} s asked for)")
        return EXIT_CHECK_FAILED
    return 0


#: Simulated time [s] of the warming process's study: both phases (clamped, then under control) and the records,
#: so every kernel of the short study (``tests/test_cli.py`` holds the 4 s study to compile nothing new after it).
WARM_DURATION = 0.03
#: The longest wait for the warming process [s]; then this process compiles what is left itself.
WARM_TIMEOUT = 300.0


def _study_kernels_cached() -> bool:
    """Whether the numba cache holds an index, newer than its source, for the study's first and last kernels (from
    numba's public ``stats.cache_path`` and its index files' names, ``<module>.<function>-<line>.py<version>.nbi``);
    True also when that cannot be told, so that nothing is started."""
    try:
        from ._kernels.plant_step import rk_observe
        from ._kernels.tree import tree_state_cardan_batch

        for kernel in (tree_state_cardan_batch, rk_observe):
            source = Path(kernel.py_func.__code__.co_filename)
            pattern = f"{source.stem}.{kernel.py_func.__qualname__}-*.py{sys.version_info[0]}{sys.version_info[1]}*.nbi"
            newest = max((f.stat().st_mtime for f in Path(kernel.stats.cache_path).glob(pattern)), default=None)
            if newest is None or newest < source.stat().st_mtime:
                return False
        return True
    except Exception:  # no cache (a function numba cannot cache), a numba without these names: do nothing
        return True


def _warming_wanted() -> bool:
    """Whether to start the warming process (see the module)."""
    setting = os.environ.get("HEXAPOD_PIN_WARM", "")
    if setting == "0" or os.environ.get("NUMBA_DISABLE_JIT", "") not in ("", "0"):
        return False
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if cores < 2 or _study_kernels_cached():
        return False
    return setting == "1" or _spare_core(cores)


def _spare_core(cores: int) -> bool:
    """Whether the last minute's load average leaves a core free (True where the system does not tell)."""
    try:
        return os.getloadavg()[0] <= cores - 1
    except (AttributeError, OSError):
        return True


@contextmanager
def _warming(path: str | None, wanted: bool):
    """Start the warming process (see the module) when the cache is empty; yields the wait for it. The process
    is ended on the way out if it is still running (an error, Ctrl-C)."""
    proc = None
    if wanted and _warming_wanted():
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # this copy of the package, not another
        code = (
            f"import sys; sys.path.insert(0, {root!r}); from hexapod_pin.__main__ import _warm; "
            f"_warm({path!r}, {os.getpid()})"
        )
        try:
            proc = subprocess.Popen(
                [sys.executable, "-c", code],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        except OSError:
            proc = None

    def wait() -> None:
        if proc is not None:
            try:
                proc.wait(timeout=WARM_TIMEOUT)
            except subprocess.TimeoutExpired:
                proc.kill()

    try:
        yield wait
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()


def _warm(path: str | None, parent: int | None = None) -> None:
    """The warming process: the short study for :data:`WARM_DURATION` seconds, its results dropped; it ends
    itself if its ``parent`` process goes away (killed, without its clean-up)."""
    import threading
    import time

    from .studies.paper import run_study

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    if parent is not None:
        threading.Thread(target=watch, daemon=True).start()
    design = load_design(path) if path else HexapodDesign.default()
    run_study(_study_config(WARM_DURATION), design)


if __name__ == "__main__":
    sys.exit(main())
