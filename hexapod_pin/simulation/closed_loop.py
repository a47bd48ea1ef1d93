"""The closed loop: a controller, sensors and a reference around the plant (``hexapod_pin.simulation.plant``).

- The controller runs at its own rate; its output is held between samples (zero-order hold), optionally one
  sample late (a computation or measurement delay).
- Each control sample records the state (:class:`~hexapod_pin.simulation.results.SimulationResult`), checks the
  loop-closure error and the spherical-joint cone angles, and keeps the energy account; a limit is an event
  naming the leg and the limit (by default :class:`~hexapod_pin.errors.WorkspaceError` with the partial result
  attached).
- With ``clamp_until``, the legs are clamped at the start (the platform moves rigidly with the base) and the
  controller takes over afterwards.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .._checks import as_count, as_non_negative, as_positive, as_scalar
from .._kernels.plant_step import RK_STATUS, STATUS_NON_FINITE, STATUS_OK
from ..control.controllers import Controller, Measurement, Reference
from ..errors import InputError, InputTypeError, SimulationError
from ..kinematics.inverse import inverse_kinematics
from ..rotations import (
    cardan_angles,
    cross,
    rotation_matrix,
)
from .plant import MAX_SAMPLES, Plant
from .results import SimulationResult, build_result
from .trajectories import FixedPose, Motion


def rigid_follow(base_pose: np.ndarray, base_twist: np.ndarray, relative: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """Platform poses and twists ``(..., 6)`` when the legs are clamped: a rigid body moving with the base
    (base poses and twists ``(..., 6)`` in {I}; ``relative``: the platform's pose in {B})."""
    R_B = rotation_matrix(base_pose[..., 3:])
    t_B = base_pose[..., :3]
    R = R_B @ relative.rotation
    t = t_B + R_B @ relative.translation
    w_B = base_twist[..., 3:]
    v = base_twist[..., :3] + cross(w_B, t - t_B)
    return np.concatenate([t, cardan_angles(R)], axis=-1), np.concatenate([v, w_B], axis=-1)


def simulate(
    plant: Plant,
    controller: Controller | None,
    *,
    duration: float,
    reference: Motion | None = None,
    base: Motion | None = None,
    clamp_until: float = 0.0,
    delay_samples: int = 0,
    sensors: Callable[[Measurement], Measurement] | None = None,
    on_limit: str = "raise",
    progress: Callable[[float], None] | None = None,
    reference_lead: float = 0.0,
) -> SimulationResult:
    """Run the closed loop from ``t = 0`` for ``duration`` seconds.

    Args:
        plant: the simulated hexapod.
        controller: the controller (its ``rate`` sets the sampling); ``None`` applies zero moments at 1 kHz.
        duration: [s].
        reference: the platform reference (default: the design's home pose, still).
        base: the prescribed base motion (default: at rest at {I}).
        clamp_until: the legs are clamped (the platform moves rigidly with the base, at the reference's
            initial pose relative to the base) until this time [s]; then the controller takes over.
        delay_samples: apply each output this many samples late (computation or measurement delay).
        sensors: a function turning the true :class:`Measurement` into the measured one (noise, filters).
        on_limit: ``"raise"`` (``WorkspaceError`` with ``.result``) or ``"stop"`` (return with an event).
        progress: called with the fraction done, now and then.
        reference_lead: give the controller the reference this far ahead [s] (with a delay predictor).

    The reference and the base are sampled on the control grid once, vectorised, before the loop. Every argument is
    checked once, here (:class:`~hexapod_pin.errors.InputError` naming it); the controller's output is checked
    each sample before the delay and the saturation: a non-finite one raises :class:`SimulationError` whatever the
    saturation, a non-numeric one :class:`~hexapod_pin.errors.InputTypeError`.
    """
    check_run(plant, controller, reference, base, sensors, progress)
    duration = as_positive(duration, "duration")
    clamp_until = as_non_negative(clamp_until, "clamp_until")
    delay_samples = as_count(delay_samples, "delay_samples", 0, MAX_DELAY_SAMPLES)
    reference_lead = as_scalar(reference_lead, "reference_lead")
    reference = reference if reference is not None else FixedPose(plant.design.home_pose)
    base = base if base is not None else FixedPose(np.zeros(6))
    rate = controller.rate if controller is not None else 1000.0
    Tc = 1.0 / rate
    n_sub = max(1, round(Tc / plant.dt))
    if abs(n_sub * plant.dt - Tc) > 1e-12 * Tc:
        raise InputError(f"the plant step {plant.dt} s must divide the control period {Tc} s")
    if not isinstance(on_limit, str) or on_limit not in ("raise", "stop"):
        raise InputError(f"on_limit: expected 'raise' or 'stop', got {on_limit!r}")
    n = round(duration * rate)
    if n > MAX_SAMPLES:
        raise InputError(f"duration: {duration} s at {rate} Hz is {n} samples, more than {MAX_SAMPLES} in one run")
    plant.prepare_base(base, max(duration, n * Tc))  # the steps run: n samples of n_sub steps
    t_rec = np.arange(n + 1) * Tc
    bs = base.sample(t_rec)
    rs = reference.sample(t_rec)
    rl = rs if reference_lead == 0.0 else reference.sample(t_rec + reference_lead)
    rec = {k: np.zeros((n + 1, 6)) for k in ("pose", "twist", "b", "u")}
    rec["reference"], rec["base_pose"] = rs.pose.copy(), bs.pose.copy()
    rec["base_twist"], rec["base_acc"] = bs.twist.copy(), bs.acceleration.copy()
    closure = np.zeros(n + 1)
    energy = np.zeros(n + 1)
    work = np.zeros(n + 1)
    controlled = np.zeros(n + 1, dtype=bool)
    events: list[str] = []

    relative = pin.SE3(rotation_matrix(rs.pose[0, 3:]), rs.pose[0, :3].copy())  # clamped pose in {B}
    q = v = None
    pending = [np.zeros(6)] * delay_samples
    stop_error: Exception | None = None
    W = 0.0
    last = n
    # The loop's arrays and methods bound once (the loop runs a thousand times per simulated second).
    b_pose, b_twist, b_acc = bs.pose, bs.twist, bs.acceleration
    r_pose, r_twist, r_acc = rl.pose, rl.twist, rl.acceleration
    pose_rec, twist_rec, u_rec, b_rec = rec["pose"], rec["twist"], rec["u"], rec["b"]
    platform_state, leg_lengths, closure_error = plant.platform_state, plant.leg_lengths, plant.closure_error
    plant_energy, check_limits = plant.energy_function(), plant.check_limits
    update = controller.update if controller is not None else None
    saturation = plant.saturation
    clipped = np.zeros(6, dtype=np.int64)  # samples clipped per leg by the saturation
    zero6 = np.zeros(6)
    progress_every = max(1, n // 100)
    # The clamped phase, vectorised: the platform rides rigidly on the base (poses, twists, leg lengths).
    n_clamped = int(np.count_nonzero(t_rec < clamp_until))
    if n_clamped:
        pose_rec[:n_clamped], twist_rec[:n_clamped] = rigid_follow(b_pose[:n_clamped], b_twist[:n_clamped], relative)
        b_rec[:n_clamped] = inverse_kinematics(plant.design, pose_rec[:n_clamped], b_pose[:n_clamped]).b
        if progress is not None and n > 0:
            progress(min(n_clamped, n) / n)
    # The reduced plant's fast path: each step checks its end state in the compiled code (rk_end's status), and
    # a sample records the state the last step returned in one compiled call (rk_observe).
    red = plant.reduced if plant.formulation == "reduced" else None
    dt, integrator = plant.dt, plant.integrator
    if red is not None:
        red_step, base_rows = red.step, plant.base_row_views
        last_row = len(base_rows) - 1
    for k in range(n_clamped, n + 1):
        t = k * Tc
        if q is None:
            if clamp_until > 0.0:
                pose0, twist0 = rigid_follow(b_pose[k], b_twist[k], relative)
            else:
                pose0, twist0 = r_pose[k], r_twist[k]
            q, v = plant.initial_state(pose0, twist0, base, t)
        observed = red is not None and red.is_last_state(q, v)
        if observed:
            red.observe(k, pose_rec, twist_rec, b_rec, closure)
        else:
            pose_rec[k], twist_rec[k] = platform_state(q, v)
            b_rec[k], closure[k] = leg_lengths(q), closure_error(q)
        pose, twist = pose_rec[k], twist_rec[k]
        pose.flags.writeable = twist.flags.writeable = False  # the controller sees the records: read only
        # Built unchecked: the plant's state is checked finite every step, the motions' samples on creation.
        true = Measurement.unchecked(t, pose, twist, b_pose[k], b_twist[k], b_acc[k])
        meas = sensors(true) if sensors is not None else true
        ref = Reference.unchecked(r_pose[k], r_twist[k], r_acc[k])
        u = update(meas, ref) if update is not None else zero6
        # The controller's output, checked as it comes (before the delay and the saturation).
        if type(u) is not np.ndarray or u.dtype != np.float64:
            u = _controller_output(u, t)
        if u.shape != (6,):
            res = build_result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
            raise SimulationError(f"the controller returned servo moments of shape {u.shape}, expected (6,)", res)
        if not math.isfinite(u @ u) and not np.isfinite(u).all():  # the dot first: cheaper, exact when finite
            u_rec[k], controlled[k] = u, True
            res = build_result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
            raise SimulationError(f"the controller returned non-finite servo moments at t = {t:.6f} s: {u}", res)
        if delay_samples:
            pending.append(u.copy())  # a copy: a controller may reuse its output buffer
            u = pending.pop(0)
        if saturation is not None:
            over = np.abs(u) > saturation
            if over.any():
                clipped += over
                u = np.clip(u, -saturation, saturation)
        u_rec[k] = u
        controlled[k] = True
        energy[k], work[k] = plant_energy(q, v), W
        if observed and red.rk[RK_STATUS] == STATUS_OK:  # the compiled end of the last step checked every limit
            limit = None
        else:
            limit = check_limits(q, pose, b_pose[k])
        if limit is None and closure[k] > plant.closure_tolerance:
            limit = SimulationError(f"loop-closure error {closure[k]:.3e} m > {plant.closure_tolerance:.1e} m")
        if limit is not None:
            events.append(f"t = {t:.4f} s: {limit}")
            stop_error = limit
            last = k
            break
        if k == n:
            break
        for j in range(n_sub):
            i = 2 * (k * n_sub + j)
            if red is not None and i + 2 <= last_row:  # the reduced step on the base table's rows (its grid)
                q, v, dW = red_step(q, v, t + j * dt, u, *base_rows[i : i + 3], dt, integrator)
            else:
                q, v, dW = plant.step_checked(q, v, t + j * dt, u, base)
            W += dW
            if red is not None:  # the compiled end-of-step check
                status = red.rk[RK_STATUS]
                if status == STATUS_OK:
                    continue
                finite = status != STATUS_NON_FINITE
            else:
                finite = math.isfinite(float(q @ q) + float(v @ v))
            t_step = t + (j + 1) * dt
            if not finite:
                res = build_result(rec, t_rec, closure, energy, work, controlled, events, k, plant, controller, clipped)
                raise SimulationError(f"non-finite state at t = {t_step:.6f} s", res)
            limit = plant.check_joint_limits(q)  # every step; the closure and cone angles per sample
            if limit is not None:  # record the violating state as a last, off-grid sample, then stop
                last = k + 1
                t_rec[last] = t_step
                bs2, rs2 = base.sample(t_step), reference.sample(t_step)
                pose2, twist2 = plant.platform_state(q, v)
                rec["pose"][last], rec["twist"][last], rec["reference"][last] = pose2, twist2, rs2.pose[0]
                rec["base_pose"][last], rec["base_twist"][last] = bs2.pose[0], bs2.twist[0]
                rec["base_acc"][last], rec["u"][last] = bs2.acceleration[0], u
                rec["b"][last], closure[last] = plant.leg_lengths(q), plant.closure_error(q)
                energy[last], work[last], controlled[last] = plant.energy(q, v), W, True
                events.append(f"t = {t_step:.4f} s: {limit}")
                stop_error = limit
                break
        if stop_error is not None:
            break
        if progress is not None and k % progress_every == 0:
            progress(k / n)
    if not controlled.any():
        energy[:] = 0.0
    else:
        first = int(np.argmax(controlled))
        energy[:first] = energy[first]
    if saturation is not None:
        total = 6 * int(np.count_nonzero(controlled))
        events.append(
            f"saturation: {int(clipped.sum())} of {total} servo moments clipped at {saturation:g} N m; "
            f"per leg {clipped.tolist()}"
        )
    res = build_result(rec, t_rec, closure, energy, work, controlled, events, last, plant, controller, clipped)
    if stop_error is not None and on_limit == "raise":
        stop_error.args = (f"the run stopped at t = {res.t[-1]:.4f} s: {stop_error}",)
        stop_error.result = res  # type: ignore[attr-defined]
        raise stop_error
    return res


#: Largest ``delay_samples`` and number of samples of one run (the records are held in memory).
MAX_DELAY_SAMPLES = 10_000


def check_run(plant: object, controller: object, reference: object, base: object, sensors: object,
               progress: object) -> None:  # fmt: skip
    """The types of :func:`simulate`'s objects (:class:`~hexapod_pin.errors.InputTypeError` naming the argument)."""
    if not isinstance(plant, Plant):
        raise InputTypeError(f"plant: expected a Plant, got {type(plant).__name__}")
    if controller is not None and not (callable(getattr(controller, "update", None)) and hasattr(controller, "rate")):
        kind = type(controller).__name__
        raise InputTypeError(f"controller: expected a Controller (update, rate) or None, got {kind}")
    for name, x in (("reference", reference), ("base", base)):
        if x is not None and not isinstance(x, Motion):
            raise InputTypeError(
                f"{name}: expected a Motion (hexapod_pin.simulation.trajectories) or None, got {type(x).__name__!r}"
            )
    for name, x in (("sensors", sensors), ("progress", progress)):
        if x is not None and not callable(x):
            raise InputTypeError(f"{name}: expected a callable or None, got {type(x).__name__}")


def _controller_output(u: object, t: float) -> np.ndarray:
    """The controller's output ``u`` as a float array (any shape; the loop checks it), or
    :class:`~hexapod_pin.errors.InputTypeError` naming it if it is not numeric."""
    try:
        if isinstance(u, (str, bytes)) or u is None:
            raise TypeError
        a = np.asarray(u)
        if a.dtype.kind not in "biufO":
            raise TypeError
        return a.astype(float)
    except (TypeError, ValueError) as err:
        raise InputTypeError(
            f"controller output at t = {t:.6f} s: expected servo moments, 6 numbers [N m], got {u!r:.80}"
        ) from err


__all__ = ["Plant", "SimulationError", "SimulationResult", "simulate"]
