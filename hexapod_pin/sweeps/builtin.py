"""The built-in studies.

- ``isolation`` (the paper's study 1) and ``tracking`` (study 2): one closed-loop run of
  :func:`hexapod_pin.studies.run_study`'s set-up, with the base noise or a one-DOF sinusoid as excitation;
- ``sinusoid``: study 1 under a one-DOF sinusoidal base motion (``excitation.dof``, ``amplitude``,
  ``frequency``), the envelope study's building block;
- ``envelope``: one point of the isolation envelope (:mod:`hexapod_pin.sweeps.envelope`): study 1 under a one-DOF
  sinusoid of ``excitation.displacement`` [m] (a tilt's at the base plate's border) at ``excitation.frequency``, with
  the limits its steady state uses and the fast screen's at the same point (:mod:`hexapod_pin.envelope`);
- ``kinematics``: workspace margins and conditioning at one pose (cheap).

Parameters besides ``design.*`` / ``anchors.*``:

- ``study.*``: the :class:`~hexapod_pin.studies.StudyConfig` fields (the controller's rung settings ``model``,
  ``delay_samples``, ``sensors``, ``predict``, ``saturation``, ``bandwidth`` [Hz], ``rate`` [Hz],
  ``payload_mass_error``; the run's ``duration``, ``clamp_until``, ``settle`` [s], ``plant_dt`` [s]...), and
  ``study.rung``, a rung of :data:`hexapod_pin.ladder.RUNGS` by name (its settings, under explicit ones);
- ``excitation.*``: ``kind`` (``"noise"``: the studies' 0-``frequency`` Hz noise about alpha and beta,
  ``amplitude`` [m] at the border of the base plate; ``"sinusoid"``: ``amplitude`` [m or rad] at ``frequency``
  [Hz] on ``dof``, with ``phase`` [rad]) and ``seed`` (noise and IMU seed; default the case's own seed).

A short run (``study.duration`` <= 5 s) without ``study.clamp_until`` is clamped for its first third, and its
``settle`` is at most a quarter of the controlled time, as ``python -m hexapod_pin.studies`` does.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..studies import SENSORS, StudyConfig
from .params import Param, SweepSpecError
from .registry import CaseContext, register_study

DOFS = ("x", "y", "z", "alpha", "beta", "gamma")

RUN_METRICS = (
    *(f"isolation_dB_{d}" for d in DOFS),
    "induced_gamma_deg",
    "induced_z_mm",
    "path_xy_max_mm",
    "path_xy_rms_mm",
    "vertical_max_mm",
    "rotation_max_deg",
    "rotation_rms_deg",
    "servo_moment_peak_Nm",
    "servo_moment_rms_Nm",
    "closure_error_max_m",
    "stopped_at_limit",
    "simulated_s",
)
RUN_ARRAYS = {"servo_moment_peak_leg_Nm": (("leg",), (6,))}


def _study_parameters() -> dict[str, Param]:
    kinds = {"float": "float", "int": "int", "str": "str", "bool": "bool", "float | None": "float"}
    choices = {"model": ("full", "reduced"), "sensors": SENSORS}
    out = {}
    for f in dataclasses.fields(StudyConfig):
        if f.name in ("study", "seed", "border_displacement", "f_max"):  # the study; the excitation's
            continue
        out[f"study.{f.name}"] = Param(kinds[str(f.type)], choices.get(f.name, ()))
    from ..ladder import RUNGS

    out["study.rung"] = Param("str", tuple(RUNGS))
    out |= {
        "excitation.kind": Param("str", ("noise", "sinusoid")),
        "excitation.dof": Param("dof"),
        "excitation.amplitude": Param("float"),
        "excitation.frequency": Param("float"),
        "excitation.phase": Param("float"),
        "excitation.seed": Param("int"),
    }
    return out


RUN_PARAMETERS = _study_parameters()


def _check_run(default_kind: str):
    def check(params: Mapping[str, Any]) -> None:
        kind = params.get("excitation.kind", default_kind)
        if kind == "noise" and ("excitation.dof" in params or "excitation.phase" in params):
            bad = "excitation.dof" if "excitation.dof" in params else "excitation.phase"
            raise SweepSpecError(
                f"{bad}: the noise excitation is about alpha and beta; set excitation.kind = 'sinusoid'"
            )
        for k in ("excitation.amplitude", "excitation.frequency", "study.duration", "study.rate", "study.bandwidth"):
            v = params.get(k)
            if v is not None and (v < 0 if k.startswith("excitation") else v <= 0):
                raise SweepSpecError(f"{k} = {v!r}: must be {'>= 0' if k.startswith('excitation') else '> 0'}")

    return check


def study_config(study: str, params: Mapping[str, Any], seed: int, default_kind: str = "noise") -> StudyConfig:
    """The :class:`StudyConfig` of a case (its ``study.*`` and ``excitation.*`` parameters; see the module doc)."""
    kw: dict[str, Any] = {}
    if "study.rung" in params:
        from ..ladder import RUNGS

        kw.update(RUNGS[params["study.rung"]])
    kw.update({k[6:]: v for k, v in params.items() if k.startswith("study.") and k != "study.rung"})
    kw["seed"] = params.get("excitation.seed", seed)
    if params.get("excitation.kind", default_kind) == "noise":
        if "excitation.amplitude" in params:
            kw["border_displacement"] = params["excitation.amplitude"]
        if "excitation.frequency" in params:
            kw["f_max"] = params["excitation.frequency"]
    duration = kw.get("duration", StudyConfig.duration)
    if "clamp_until" not in kw:
        kw["clamp_until"] = StudyConfig.clamp_until if duration > StudyConfig.clamp_until else duration / 3.0
    if "settle" not in kw:
        controlled = duration - (kw["clamp_until"] if study == "isolation" else 0.0)
        kw["settle"] = min(StudyConfig.settle, 0.25 * controlled)
    return StudyConfig(study=study, **kw)


def closed_loop_run(study: str, params: Mapping[str, Any], context: CaseContext, default_kind: str = "noise"):
    """One run of study 1 or 2 with the case's design and settings; returns ``(result, config, metrics)``, the
    last :func:`~hexapod_pin.studies.run_study`'s metrics (its ``completed`` and ``stopped`` included).

    :func:`hexapod_pin.studies.run_study` itself, with the plant and the controller's internal model built once per
    design and process (:meth:`CaseContext.cached`) and, for a sinusoidal excitation, its base motion.
    """
    from ..studies import run_study

    config, plant, internal, base = _case_setup(study, params, context, default_kind)
    design = context.design
    result, metrics = run_study(config, design, base=base, plant=plant, internal=internal)
    return result, config, metrics


def _case_setup(study: str, params: Mapping[str, Any], context: CaseContext, default_kind: str):
    """``(config, plant, internal, base)`` of :func:`closed_loop_run`'s case (``base`` ``None``: the noise)."""
    from ..reference_design import BASE_PLATE_RADIUS
    from ..simulation import Plant
    from ..studies import study_internal_model
    from ..trajectories import Sinusoid, tilt_for_border_displacement

    config = study_config(study, params, context.seed, default_kind)
    design = context.design
    saturation = True if config.saturation else None
    plant = context.cached(("plant", config.dt, saturation), lambda: Plant(design, dt=config.dt, saturation=saturation))
    internal = context.cached(
        ("internal", config.model, config.payload_mass_error), lambda: study_internal_model(design, config)
    )
    base = None
    if params.get("excitation.kind", default_kind) == "sinusoid":
        dof = params.get("excitation.dof", 3)
        default_amp = config.border_displacement
        if dof >= 3:
            default_amp = float(tilt_for_border_displacement(config.border_displacement, BASE_PLATE_RADIUS))
        amp = params.get("excitation.amplitude", default_amp)
        base = Sinusoid(
            np.zeros(6), dof, amp, params.get("excitation.frequency", 1.0), params.get("excitation.phase", 0.0)
        )
    return config, plant, internal, base


def closed_loop_key(study: str, params: Mapping[str, Any], context: CaseContext, default_kind: str = "noise"):
    """The lockstep batch a case of study 1 or 2 may join (:func:`hexapod_pin.batch_studies.batch_key`, with the
    design's hash); ``None`` when its settings are refused (it then runs alone and stores its error)."""
    from ..batch_studies import batch_key

    try:
        config = study_config(study, params, context.seed, default_kind)
    except (TypeError, ValueError):
        return None
    return (context.design_hash, repr(batch_key(config)))


def closed_loop_batch(study: str, cases: list, default_kind: str = "noise") -> list:
    """:func:`closed_loop_run` of many cases of one :func:`closed_loop_key` in one lockstep batch
    (:func:`hexapod_pin.batch_studies.run_study_batch`): per case ``(result, config, metrics)``, equal to
    :func:`closed_loop_run`'s, or the exception it raises."""
    from ..batch_studies import run_study_batch

    setups = [_case_setup(study, params, context, default_kind) for params, context in cases]
    _, plant, internal, _ = setups[0]
    runs = run_study_batch([s[0] for s in setups], cases[0][1].design, [s[3] for s in setups], plant=plant,
                           internal=internal, errors="return")  # fmt: skip
    return [r if isinstance(r, Exception) else (r[0], s[0], r[1]) for s, r in zip(setups, runs, strict=True)]


def _metrics_batch(study: str, default_kind: str, cases: list) -> list:
    return [r if isinstance(r, Exception) else run_metrics(*r) for r in closed_loop_batch(study, cases, default_kind)]


def isolation_batch(cases: list) -> list:
    """:func:`isolation` of many cases in one lockstep batch (the study's ``batch`` hook)."""
    return _metrics_batch("isolation", "noise", cases)


def tracking_batch(cases: list) -> list:
    """:func:`tracking` of many cases in one lockstep batch."""
    return _metrics_batch("tracking", "noise", cases)


def sinusoid_batch(cases: list) -> list:
    """:func:`sinusoid` of many cases in one lockstep batch."""
    return _metrics_batch("isolation", "sinusoid", cases)


def isolation_key(params: Mapping[str, Any], context: CaseContext):
    return closed_loop_key("isolation", params, context, "noise")


def tracking_key(params: Mapping[str, Any], context: CaseContext):
    return closed_loop_key("tracking", params, context, "noise")


def sinusoid_key(params: Mapping[str, Any], context: CaseContext):
    return closed_loop_key("isolation", params, context, "sinusoid")


def run_metrics(result, config: StudyConfig, metrics: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The scalar metrics of :data:`RUN_METRICS` (paper units: dB, mm, deg, N m) and the per-leg peak moments.

    ``metrics`` are the run's own (:func:`~hexapod_pin.studies.run_study`'s, which know why a run stopped); without
    them they are recomputed by :func:`~hexapod_pin.studies.study_metrics`. ``stopped_at_limit`` is 1 when the run
    did not complete (it ended early on a limit), 0 when it did: the events also hold marks that stop nothing
    (the saturation's count of clipped moments).
    """
    from ..studies import study_metrics

    m = metrics if metrics is not None else study_metrics(result, config)
    out: dict[str, Any] = {f"isolation_dB_{k}": v for k, v in m.get("isolation_dB", {}).items()}
    if "induced_rms" in m:
        out["induced_gamma_deg"] = m["induced_rms"]["gamma_deg"]
        out["induced_z_mm"] = m["induced_rms"]["z_mm"]
    for k in (
        "path_xy_max_mm",
        "path_xy_rms_mm",
        "vertical_max_mm",
        "rotation_max_deg",
        "rotation_rms_deg",
        "servo_moment_peak_Nm",
        "servo_moment_rms_Nm",
        "closure_error_max_m",
    ):
        if k in m:
            out[k] = m[k]
    out["closure_error_max_m"] = m["raw"]["closure_error_max"]
    out["stopped_at_limit"] = float(not m["completed"])
    out["simulated_s"] = float(result.t[-1])
    on = result.controlled
    if on.any():
        out["servo_moment_peak_leg_Nm"] = np.max(np.abs(result.servo_moments[on]), axis=0)
    return out


@register_study(
    "isolation",
    metrics=RUN_METRICS,
    arrays=RUN_ARRAYS,
    parameters=RUN_PARAMETERS,
    check=_check_run("noise"),
    description="study 1: stabilisation under base noise (or a sinusoid); isolation per DOF [dB]",
    batch=isolation_batch,
    batch_key=isolation_key,
)
def isolation(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """Study 1 (stabilisation) for one case."""
    return run_metrics(*closed_loop_run("isolation", params, context, "noise"))


@register_study(
    "tracking",
    metrics=RUN_METRICS,
    arrays=RUN_ARRAYS,
    parameters=RUN_PARAMETERS,
    check=_check_run("noise"),
    description="study 2: the 120 mm circle under base noise; path, vertical and rotation deviations",
    batch=tracking_batch,
    batch_key=tracking_key,
)
def tracking(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """Study 2 (tracking) for one case."""
    return run_metrics(*closed_loop_run("tracking", params, context, "noise"))


@register_study(
    "sinusoid",
    metrics=RUN_METRICS,
    arrays=RUN_ARRAYS,
    parameters=RUN_PARAMETERS,
    check=_check_run("sinusoid"),
    description="study 1 under a one-DOF sinusoidal base motion (excitation.dof, amplitude, frequency)",
    batch=sinusoid_batch,
    batch_key=sinusoid_key,
)
def sinusoid(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """Study 1 under a sinusoidal base motion for one case (default: about alpha at 1 Hz, 42 mm at the border)."""
    return run_metrics(*closed_loop_run("isolation", params, context, "sinusoid"))


def _envelope_metrics() -> tuple[str, ...]:
    from ..envelope import LIMITS

    own = (
        "isolation_dB",
        "margin",
        "binding",
        *(f"usage_{name}" for name in LIMITS),
        "leg_length_min_m",
        "leg_length_max_m",
        "u_joint_max_deg",
        "spherical_joint_max_deg",
        "condition_max",
        "moment_peak_Nm",
        "moment_rms_Nm",
        "motor_speed_peak_rpm",
        "screen_margin",
        "screen_binding",
        *(f"screen_usage_{name}" for name in LIMITS),
    )
    return (*own, *(m for m in RUN_METRICS if m not in own))


ENVELOPE_METRICS = _envelope_metrics()
ENVELOPE_PARAMETERS = {
    **{k: v for k, v in RUN_PARAMETERS.items() if not k.startswith("excitation.")},
    "excitation.dof": Param("dof"),
    "excitation.displacement": Param("float"),
    "excitation.frequency": Param("float"),
    "excitation.seed": Param("int"),
}
#: The envelope study's run, unless its ``study.*`` say otherwise: the legs clamped for a whole number of periods
#: of at least this long [s] (the isolation's reference), the same after the switch-on and its settling time.
ENVELOPE_WINDOW = 0.5
ENVELOPE_SETTLE = 0.25


def _check_envelope(params: Mapping[str, Any]) -> None:
    dof = params.get("excitation.dof", 3)
    if dof == 5:
        raise SweepSpecError("excitation.dof = 5: the envelope moves the base in x, y, z, alpha or beta")
    for k in ("excitation.displacement", "excitation.frequency", "study.duration", "study.rate", "study.bandwidth"):
        v = params.get(k)
        if v is not None and v <= 0:
            raise SweepSpecError(f"{k} = {v!r}: must be > 0")
    d = params.get("excitation.displacement")
    from ..reference_design import BASE_PLATE_RADIUS

    if d is not None and dof >= 3 and d >= BASE_PLATE_RADIUS:
        raise SweepSpecError(f"excitation.displacement = {d!r}: a tilt's border displacement must be < "
                             f"{BASE_PLATE_RADIUS} m")  # fmt: skip


def envelope_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """The ``sinusoid`` run of one envelope point: the base amplitude from ``excitation.displacement`` [m] (at the
    border of the base plate for a tilt), the legs clamped for ``m`` whole periods (``m T >=``
    :data:`ENVELOPE_WINDOW`), then :data:`ENVELOPE_SETTLE` and ``m`` more periods controlled; ``study.*`` given in
    ``params`` win."""
    from ..envelope import base_amplitude

    dof = params.get("excitation.dof", 3)
    f = params.get("excitation.frequency", 1.0)
    disp = params.get("excitation.displacement", 0.042)
    periods = math.ceil(ENVELOPE_WINDOW * f - 1e-9)
    window = periods / f
    run = {
        "study.clamp_until": window,
        "study.settle": ENVELOPE_SETTLE,
        "study.duration": window + ENVELOPE_SETTLE + window,
    }
    run.update({k: v for k, v in params.items() if k.startswith("study.")})
    run |= {
        "excitation.kind": "sinusoid",
        "excitation.dof": dof,
        "excitation.amplitude": float(base_amplitude(dof, disp)[0]),
        "excitation.frequency": f,
        "excitation.phase": 0.0,
    }
    if "excitation.seed" in params:
        run["excitation.seed"] = params["excitation.seed"]
    return run


def envelope_limits(result, config: StudyConfig, design) -> dict[str, Any]:
    """The limits used by a run's steady state (the controlled samples after ``config.settle``; all controlled ones
    if the run stopped before), :func:`hexapod_pin.envelope.motion_usage`, as the envelope's metrics."""
    from ..envelope import LIMITS, motion_usage

    on = result.controlled
    if not on.any():
        return {}
    steady = on & (result.t >= result.t[np.argmax(on)] + config.settle)
    w = steady if steady.any() else on
    u = motion_usage(design, result.pose[w], result.twist[w], result.base_pose[w], result.base_twist[w],
                     result.servo_moments[w])  # fmt: skip
    out = {f"usage_{name}": float(u.usage[i]) for i, name in enumerate(LIMITS)}
    out |= {
        "margin": float(u.margin),
        "binding": float(u.binding),
        "leg_length_min_m": float(u.leg_length_min.min()),
        "leg_length_max_m": float(u.leg_length_max.max()),
        "u_joint_max_deg": math.degrees(u.u_joint_max),
        "spherical_joint_max_deg": math.degrees(u.spherical_joint_max),
        "condition_max": float(u.condition_max),
        "moment_peak_Nm": float(u.moment_peak),
        "moment_rms_Nm": float(u.moment_rms),
        "motor_speed_peak_rpm": float(u.motor_speed_peak) * 60.0 / (2.0 * math.pi),
    }
    return out


@register_study(
    "envelope",
    metrics=ENVELOPE_METRICS,
    arrays=RUN_ARRAYS,
    parameters=ENVELOPE_PARAMETERS,
    check=_check_envelope,
    description="one point of the isolation envelope: study 1 under a one-DOF sinusoid (excitation.dof, "
    "displacement [m, at the border for a tilt], frequency); isolation [dB], the limits used, the screen's",
)
def envelope(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """One point of the envelope (:mod:`hexapod_pin.sweeps.envelope`): the closed loop under the sinusoid, its
    isolation of the excited DOF, the limits its steady state uses, and the screen's usage at the same point."""
    from ..envelope import LIMITS, screen_envelope

    run = envelope_params(params)
    result, config, metrics = closed_loop_run("isolation", run, context, "sinusoid")
    out = run_metrics(result, config, metrics)
    dof = DOFS[run["excitation.dof"]]
    out["isolation_dB"] = out.get(f"isolation_dB_{dof}", math.nan)
    out |= envelope_limits(result, config, context.design)
    disp = params.get("excitation.displacement", 0.042)
    from ..model import HexapodModel

    model = context.cached(("screen model",), lambda: HexapodModel(context.design))
    screen = screen_envelope(context.design, dof, [disp], [run["excitation.frequency"]], model=model).limits
    out["screen_margin"] = float(screen.margin[0, 0])
    out["screen_binding"] = float(screen.binding[0, 0])
    out |= {f"screen_usage_{name}": float(screen.usage[0, 0, i]) for i, name in enumerate(LIMITS)}
    return out


KINEMATICS_METRICS = (
    "margin",
    "inside",
    "condition_number",
    "det_J",
    "stroke_margin_min_m",
    "u_joint_margin_min_rad",
    "spherical_joint_margin_min_rad",
)


@register_study(
    "kinematics",
    metrics=KINEMATICS_METRICS,
    arrays={"leg_lengths_m": (("leg",), (6,))},
    parameters={f"pose.{d}": Param("float") for d in DOFS},
    description="workspace margins and conditioning at a pose (pose.x..pose.gamma; default the home pose)",
)
def kinematics(params: Mapping[str, Any], context: CaseContext) -> dict[str, Any]:
    """Margins to every workspace limit and the conditioning at the pose ``pose.*`` [m, rad] in {B}."""
    from ..singularity import singularity_measures
    from ..workspace import workspace_margins

    pose = context.design.home_pose.copy()
    for i, d in enumerate(DOFS):
        pose[i] = params.get(f"pose.{d}", pose[i])
    w = workspace_margins(context.design, pose)
    s = singularity_measures(context.design, pose)
    return {
        "margin": float(w.margin),
        "inside": float(w.inside),
        "condition_number": float(w.condition_number),
        "det_J": float(s.det_J),
        "stroke_margin_min_m": float(np.min(w.stroke_margin)),
        "u_joint_margin_min_rad": float(np.min(w.u_joint_margin)),
        "spherical_joint_margin_min_rad": float(np.min(w.spherical_joint_margin)),
        "leg_lengths_m": np.asarray(w.b, dtype=float),
    }
