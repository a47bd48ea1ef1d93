"""The paper's two studies (section 7), one command each, and the ladder of imperfections.

Study 1, stabilisation: the platform should stay at ``[0, 0, z_hat, 0, 0, 0]`` while the base is excited with
band-limited noise (0-5 Hz) about alpha and beta, 42 mm at the border of the lower platform. The legs are
clamped for the first 5 s, then the controller (eq. 7) takes over. The isolation per DOF is
``20 log10(rms clamped / rms controlled)``.

Study 2, tracking: the TCP tracks the 120 mm circle ``[r sin(w t), r cos(w t), z_hat, 0, 0, 0]`` under the same
vibration; the path deviation in x-y, the vertical and the rotation deviations are reported.

Run ``python -m hexapod_pin.studies isolation --out out/isolation`` (or ``tracking``; ``--help`` lists the
options: duration, controller model, payload error, delay, sensors, saturation, control rate, seed), or
``python -m hexapod_pin.studies ladder --out out/ladder`` for every rung side by side. Each run writes
``metrics.json``, ``data.npz``, PNG plots and ``manifest.json`` to its folder, as a whole: an interrupted run
leaves the previous folder as it was (``docs/files.md``).

Exit status: 0 when the run completed, 1 when it stopped early on a limit (its outputs are written; the metrics'
``stopped`` says when, which leg and why), 2 for an error (one line on stderr), 130 on Ctrl-C.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic_io import OutputFolder, atomic_write, json_text, save_figure
from .control import InternalModel, Measurement, StabilizationTracking, pd_gains, perturbed_payload
from .design import HexapodDesign
from .errors import WorkspaceError
from .sensors import ImuSensors, PredictiveSensors
from .simulation import Plant, SimulationError, SimulationResult, simulate
from .trajectories import BandLimitedNoise, Circle, FixedPose, Motion, tilt_for_border_displacement

#: The paper's figures, for the side-by-side tables.
PAPER = {
    "isolation_dB_alpha_beta": (42.0, 59.0),
    "path_xy_max_mm": 1.4,
    "path_xy_rms_mm": 0.5,
    "vertical_max_mm": 0.2,
    "rotation_max_deg": 0.18,
    "rotation_rms_deg": 0.05,
}


#: The sensor models of a study (:attr:`StudyConfig.sensors`).
SENSORS = ("perfect", "imu", "estimator")


@dataclass(frozen=True)
class StudyConfig:
    """Settings of one study run (SI units; the defaults are the paper's conditions).

    Attributes:
        study: ``"isolation"`` (study 1) or ``"tracking"`` (study 2).
        duration: total simulated time [s]; clamp_until: legs clamped until then [s] (study 1).
        settle: time after the switch-on left out of the controlled statistics [s].
        border_displacement: base excitation at the border of the lower platform [m] (about alpha and beta).
        f_max: the noise band's upper edge [Hz]; seed: the noise seed.
        circle_radius [m], circle_period [s], circle_ramp [s]: study 2's reference.
        rate: control rate [Hz]; bandwidth: PD bandwidth [Hz]; plant_dt: plant step [s] (default: the control
            period, at most 1e-3 s: RK4 on the plant's reduced formulation, whose error at 1 ms is far below the
            smallest reported motion; the ladder's numerical floor measures it).
        model: ``"full"`` or ``"reduced"`` internal model; payload_mass_error: relative error of the
            controller's payload mass (0.1 = +10 %).
        delay_samples: a computation (or measurement) delay in control samples.
        sensors: ``"perfect"``, ``"imu"`` (MEMS noise, see :mod:`hexapod_pin.sensors`) or ``"estimator"`` (the
            same IMUs and the leg encoders through the state estimator, :mod:`hexapod_pin.estimation`).
        predict: compensate the delay by predicting the state one sample ahead (beyond the paper); with the
            estimator, its own model predicts.
        saturation: clip the servo moments at the motor's peak torque.
    """

    study: str = "isolation"
    duration: float = 15.0
    clamp_until: float = 5.0
    settle: float = 0.5
    border_displacement: float = 0.042
    f_max: float = 5.0
    seed: int = 1
    circle_radius: float = 0.12
    circle_period: float = 4.0
    circle_ramp: float = 1.0
    rate: float = 1000.0
    bandwidth: float = 20.0
    plant_dt: float | None = None
    model: str = "reduced"
    payload_mass_error: float = 0.0
    delay_samples: int = 0
    sensors: str = "perfect"
    predict: bool = False
    saturation: bool = False

    def __post_init__(self) -> None:
        if self.study not in ("isolation", "tracking"):
            raise ValueError(f"study: expected 'isolation' or 'tracking', got {self.study!r}")
        if self.model not in ("full", "reduced"):
            raise ValueError(f"model: expected 'full' or 'reduced', got {self.model!r}")
        if self.sensors not in SENSORS:
            raise ValueError(f"sensors: expected one of {SENSORS}, got {self.sensors!r}")

    @property
    def dt(self) -> float:
        """The plant step [s]."""
        if self.plant_dt is not None:
            return self.plant_dt
        period = 1.0 / self.rate
        return period / max(1, math.ceil(period / 1e-3 - 1e-9))


def base_motion(config: StudyConfig, radius: float) -> BandLimitedNoise:
    """The base noise of the studies: 0-f_max Hz about alpha and beta, peak tilt from the border displacement."""
    amp = tilt_for_border_displacement(config.border_displacement, radius)
    period = max(config.duration, 1.0)
    return BandLimitedNoise([3, 4], amp, duration=period, seed=config.seed, f_max=config.f_max)


def study_internal_model(design: HexapodDesign, config: StudyConfig) -> InternalModel:
    """The controller's internal model of a study: full or reduced, of the design with the payload mass error."""
    ctrl = perturbed_payload(design, 1.0 + config.payload_mass_error) if config.payload_mass_error else design
    return InternalModel.full(ctrl) if config.model == "full" else InternalModel.reduced(ctrl)


def study_sensors(design: HexapodDesign, config: StudyConfig, controller: StabilizationTracking):
    """The sensor model ``config.sensors`` names (``None``: perfect), with ``config.predict``'s predictor: for
    ``"perfect"`` and ``"imu"`` a :class:`~hexapod_pin.sensors.PredictiveSensors`, for ``"estimator"`` the
    estimator's own prediction."""
    sensors = None
    if config.sensors == "imu":
        sensors = ImuSensors(rate=config.rate, seed=config.seed + 1000)
    elif config.sensors == "estimator":
        from .estimation import EstimatorSensors

        ahead = config.delay_samples if config.predict else 0
        return EstimatorSensors(design, rate=config.rate, seed=config.seed + 1000, ahead=ahead)
    if config.predict:
        sensors = PredictiveSensors(controller, inner=sensors, delay_samples=config.delay_samples)
    return sensors


def run_study(
    config: StudyConfig,
    design: HexapodDesign | None = None,
    progress=None,
    base: Motion | None = None,
    *,
    plant: Plant | None = None,
    internal: InternalModel | None = None,
    sensors: Callable[[Measurement], Measurement] | None = None,
) -> tuple[SimulationResult, dict]:
    """Run one study; returns the recorded result and its metrics (with the settings).

    ``base`` replaces the studies' base noise (the frequency response uses it for its multisines). ``plant`` and
    ``internal`` are prebuilt objects for this design and ``config`` (the plant of ``config.dt`` and saturation, the
    controller's internal model with its payload error), reused across runs by the sweeps. ``sensors`` is a
    prebuilt sensor model (e.g. an :class:`~hexapod_pin.estimation.EstimatorSensors` of other noise densities)
    used instead of the one ``config.sensors`` names (then ``config.predict`` adds no predictor). A run that
    stops early on a limit (a :class:`~hexapod_pin.errors.WorkspaceError` or a
    :class:`~hexapod_pin.simulation.SimulationError` with its partial record) returns what it recorded; its
    metrics' ``stopped`` says when, where and why (see :func:`study_metrics`), ``completed`` is False, and the
    real-time factor is the simulated time actually run over the wall time.
    """
    from .reference_design import BASE_PLATE_RADIUS

    design = design if design is not None else HexapodDesign.default()
    internal = internal if internal is not None else study_internal_model(design, config)
    controller = StabilizationTracking(internal, pd_gains(config.bandwidth), rate=config.rate)
    plant = plant if plant is not None else Plant(design, dt=config.dt, saturation=True if config.saturation else None)
    z_hat = float(design.home_pose[2])
    if config.study == "isolation":
        reference = FixedPose(np.array([0.0, 0.0, z_hat, 0.0, 0.0, 0.0]))
        clamp = config.clamp_until
    else:
        reference = Circle(
            config.circle_radius, 2 * math.pi / config.circle_period, z_hat, ramp_time=config.circle_ramp
        )
        clamp = 0.0
    base = base if base is not None else base_motion(config, BASE_PLATE_RADIUS)
    sensors = sensors if sensors is not None else study_sensors(design, config, controller)
    t0 = time.perf_counter()
    stop: Exception | None = None
    try:
        result = simulate(
            plant,
            controller,
            duration=config.duration,
            reference=reference,
            base=base,
            clamp_until=clamp,
            delay_samples=config.delay_samples,
            sensors=sensors,
            on_limit="raise",  # the error carries the leg and the limit, and the partial record
            progress=progress,
            reference_lead=config.delay_samples / config.rate if config.predict else 0.0,
        )
    except (WorkspaceError, SimulationError) as err:
        if getattr(err, "result", None) is None:
            raise
        result, stop = err.result, err
        if not result.events:  # a non-finite state raises without an event: record why the run ended
            result.events.append(f"t = {result.t[-1]:.4f} s: {err}")
    wall = time.perf_counter() - t0
    metrics = study_metrics(result, config, stop)
    metrics["config"] = dataclasses.asdict(config)
    metrics["simulated_time_s"] = float(result.t[-1])
    metrics["wall_time_s"] = wall
    metrics["real_time_factor"] = float(result.t[-1]) / wall if wall > 0 else math.inf
    result.info["config"] = dataclasses.asdict(config)
    return result, metrics


def study_metrics(result: SimulationResult, config: StudyConfig, stop: Exception | None = None) -> dict:
    """The study's figures in the paper's units (mm, deg, dB) next to the raw metrics (SI).

    ``completed`` is whether the run reached ``config.duration``; ``stopped`` is ``None``, or for a run ended
    early by ``stop`` (or by a limit event of an ``on_limit="stop"`` run): ``time_s`` (the last recorded sample
    [s]), ``requested_duration_s``, ``leg`` (0..5, or ``None`` for a platform-level or numerical stop), ``limit``
    (``"stroke"``, ``"u_joint"``, ``"spherical_joint"``, ... or ``None``), ``error`` (the exception's class) and
    ``message``. Keys of the raw metrics starting with ``saturation`` are passed through.
    """
    m = result.metrics(settle=config.settle)
    out: dict = {"raw": m, "events": m["events"], "completed": True, "stopped": None}
    t_end = float(result.t[-1])
    if stop is not None or t_end < round(config.duration * config.rate) / config.rate - 0.5 / config.rate:
        out["completed"] = False
        out["stopped"] = {
            "time_s": t_end,
            "requested_duration_s": config.duration,
            "leg": getattr(stop, "leg", None),
            "limit": getattr(stop, "limit", None),
            "error": type(stop).__name__ if stop is not None else None,
            "message": str(stop) if stop is not None else "; ".join(result.events) or "the run ended early",
        }
    out.update({k: v for k, v in m.items() if k.startswith("saturation")})
    ctl = m.get("controlled")
    if ctl is None:
        return out
    if config.study == "isolation" and "isolation_dB" in m:
        out["isolation_dB"] = {k: v for k, v in m["isolation_dB"].items() if math.isfinite(v)}
        out["induced_rms"] = {"gamma_deg": math.degrees(ctl["rms"]["gamma"]), "z_mm": 1e3 * ctl["rms"]["z"]}
    out["path_xy_max_mm"] = 1e3 * m["path_xy_max"]
    out["path_xy_rms_mm"] = 1e3 * m["path_xy_rms"]
    out["vertical_max_mm"] = 1e3 * ctl["peak"]["z"]
    rot = ("alpha", "beta", "gamma")
    out["rotation_max_deg"] = math.degrees(max(ctl["peak"][k] for k in rot))
    out["rotation_rms_deg"] = math.degrees(max(ctl["rms"][k] for k in rot))
    out["servo_moment_peak_Nm"] = m["servo_moment_peak"]
    out["servo_moment_rms_Nm"] = m["servo_moment_rms"]
    out["closure_error_max_m"] = m["closure_error_max"]
    return out


def write_outputs(result: SimulationResult, metrics: dict, out: Path, title: str = "") -> list[Path]:
    """Write ``metrics.json``, ``data.npz``, the plots and ``manifest.json`` as the folder ``out``; return the
    files (the manifest last).

    The folder is replaced as a whole (:class:`~hexapod_pin.atomic_io.OutputFolder`): an interrupted or failed
    write leaves the previous folder as it was, and no file of an earlier run stays beside the new ones.

    Raises:
        InputError: if ``out`` holds files the package did not write there (they would be deleted).
    """
    status = "complete" if metrics.get("stopped") is None else "stopped"
    with OutputFolder(out, "study", config=metrics.get("config"), status=status) as stage:
        atomic_write(stage.path / "metrics.json", json_text(metrics))
        result.save(stage.path / "data.npz")
        plot_result(result, stage.path, title or metrics.get("config", {}).get("study", ""))
    return stage.files


def plot_result(result: SimulationResult, out: Path, title: str) -> list[Path]:
    """Deviation of each DOF over time (mm, deg), the servo moments and, for tracking, the x-y path."""
    from matplotlib.figure import Figure  # no pyplot: no backend switch, safe inside notebooks

    dev = result.deviation()
    scale = np.array([1e3, 1e3, 1e3, 180 / math.pi, 180 / math.pi, 180 / math.pi])
    labels = ["x [mm]", "y [mm]", "z [mm]", "alpha [deg]", "beta [deg]", "gamma [deg]"]
    fig = Figure(figsize=(11, 8))
    axes = fig.subplots(3, 2, sharex=True)
    for j, ax in enumerate(axes.T.ravel()):
        ax.plot(result.t, dev[:, j] * scale[j], lw=0.7)
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
        if result.controlled.any() and not result.controlled.all():
            ax.axvline(result.t[np.argmax(result.controlled)], color="k", ls="--", lw=0.8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{title}: platform deviation from the reference (dashed: control on)")
    fig.tight_layout()
    files = [save_figure(fig, out / "deviation.png")]

    on = result.controlled
    fig = Figure(figsize=(8, 4))
    ax = fig.subplots()
    ax.plot(result.t[on], result.servo_moments[on], lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("servo moment [N m]")
    ax.set_title(f"{title}: servo moments (legs 0-5)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    files.append(save_figure(fig, out / "servo_moments.png"))

    if not (result.controlled.all() and np.ptp(result.reference[:, 0]) > 1e-3):
        return files
    fig = Figure(figsize=(11, 4.5))
    a1, a2 = fig.subplots(1, 2)
    a1.plot(result.reference[:, 0] * 1e3, result.reference[:, 1] * 1e3, "k--", lw=0.8, label="reference")
    a1.plot(result.pose[:, 0] * 1e3, result.pose[:, 1] * 1e3, lw=0.8, label="TCP")
    a1.set_aspect("equal")
    a1.set_xlabel("x [mm]")
    a1.set_ylabel("y [mm]")
    a1.legend()
    a2.plot(result.t, np.hypot(dev[:, 0], dev[:, 1]) * 1e3, lw=0.7)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("x-y path deviation [mm]")
    a2.grid(alpha=0.3)
    fig.suptitle(f"{title}: circle tracking under base vibration")
    fig.tight_layout()
    files.append(save_figure(fig, out / "path.png"))
    return files


if __name__ == "__main__":  # an entry point, not a dependency: the command lives above the ladder
    from hexapod_pin.study_command import main

    sys.exit(main())
