"""Lockstep batches: many closed-loop runs of one plant stepped together, one Python iteration per time step.

:func:`simulate_batch` runs ``B`` cases that share a plant (design, step, integrator, saturation) and the run's
settings (duration, clamping, delay, rate), each with its own controller, reference, base motion and sensors. Every
time step is one pass for the whole batch: the compiled kernels take ``(B, ...)`` arrays
(:mod:`hexapod_pin._kernels.batch`) and the Pinocchio calls (``crba``, ``rnea``, the energy) run in a tight loop, so
that the per-step Python cost of :func:`hexapod_pin.simulation.closed_loop.simulate` (records, checks, dispatch) is paid
once per batch instead of once per case. Pinocchio 4.1 has no batched ``crba`` (its ``rneaInParallel`` covers ``rnea``
only), so the tree terms stay one call per case and stage.

Each case's arithmetic is the single-case run's, in the same order: the result equals ``simulate`` bit for bit
(``tests/test_batch_simulation.py``). The batch covers the common path only: the reduced formulation and runs
that stay within every limit. A case that leaves it (a limit, a non-finite state or moment, the Cardan
singularity, a controller output that is not six finite floats) drops out of the batch as a :class:`DropOut`
naming the reason; the others go on. The caller reruns a dropped case alone (with ``simulate``, which then
produces the error, the event and the partial record exactly as a single run does):
:func:`hexapod_pin.studies.batch.run_study_batch` does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import as_count, as_non_negative, as_positive, as_scalar
from .._kernels.batch import (
    begin_batch,
    command_batch,
    end_batch,
    gather_batch,
    moments_batch,
    observe_batch,
    rates_batch,
    start_batch,
)
from .._kernels.layout import BASE_SIZE, workspace_layout
from .._kernels.plant_step import RK_SIZE, RK_STATUS, RK_V, RK_X, RK_XS, STATUS_OK
from ..control.controllers import Controller, Measurement, Reference, StabilizationTracking
from ..errors import InputError, InputTypeError
from ..kinematics.inverse import inverse_kinematics
from ..rotations import CARDAN_SINGULAR_COS, rotation_matrix
from .closed_loop import MAX_DELAY_SAMPLES, check_run, rigid_follow
from .plant import MAX_SAMPLES, Plant, base_rows
from .results import SimulationResult, build_result
from .trajectories import FixedPose, Motion

#: Largest batch (the records of every case are held in memory).
MAX_BATCH = 1024
#: The stages' ``rnea`` of the whole batch in one ``pin.rneaInParallel`` call (one thread; equal to the loop of
#: ``rnea`` calls bit for bit) rather than one call per case (``benchmarks/bench_throughput.py`` times both).
RNEA_IN_PARALLEL = True


@dataclass(frozen=True)
class DropOut:
    """A case that left the batch: ``t`` [s] the sample time at which it did, ``reason`` one line. Rerun it
    alone to get its result or its error."""

    t: float
    reason: str


def simulate_batch(
    plant: Plant,
    controllers: Sequence[Controller],
    *,
    duration: float,
    references: Sequence[Motion | None] | None = None,
    bases: Sequence[Motion | None] | None = None,
    sensors: Sequence[Callable[[Measurement], Measurement] | None] | None = None,
    clamp_until: float = 0.0,
    delay_samples: int = 0,
    reference_lead: float = 0.0,
) -> list[SimulationResult | DropOut]:
    """Run ``len(controllers)`` cases in lockstep; each entry is the case's :class:`SimulationResult` (equal to
    ``simulate(plant, controllers[i], reference=references[i], base=bases[i], sensors=sensors[i], ...)`` bit for
    bit) or its :class:`DropOut`.

    Args:
        plant: the shared plant, ``formulation="reduced"``.
        controllers: one per case, all at the same rate (a controller object may not be shared by two cases:
            it may keep state).
        duration, clamp_until, delay_samples, reference_lead: as :func:`~hexapod_pin.simulation.closed_loop.simulate`'s.
        references, bases, sensors: one per case (``None``: the default), or ``None`` for all defaults.

    Raises:
        InputError, InputTypeError: naming the argument (as ``simulate``), or a batch it cannot run (another
        formulation, mixed rates, sequences of other lengths).
    """
    B = len(controllers) if isinstance(controllers, Sequence) else -1
    if not 1 <= B <= MAX_BATCH:
        raise InputError(f"controllers: expected a sequence of 1 to {MAX_BATCH} controllers, got {controllers!r:.60}")
    references, bases, sensors = (_per_case(x, B, name) for x, name in
                                  ((references, "references"), (bases, "bases"), (sensors, "sensors")))  # fmt: skip
    for c, r, b, s in zip(controllers, references, bases, sensors, strict=True):
        if c is None:
            raise InputTypeError("controllers: expected a Controller per case, got None")
        check_run(plant, c, r, b, s, None)
    if len({id(c) for c in controllers}) < B:
        raise InputError("controllers: each case needs its own controller object (a controller may keep state)")
    if plant.formulation != "reduced":
        raise InputError(f"plant: the batch runs the reduced formulation, got {plant.formulation!r}")
    duration = as_positive(duration, "duration")
    clamp_until = as_non_negative(clamp_until, "clamp_until")
    delay_samples = as_count(delay_samples, "delay_samples", 0, MAX_DELAY_SAMPLES)
    reference_lead = as_scalar(reference_lead, "reference_lead")
    rate = controllers[0].rate
    if any(c.rate != rate for c in controllers):
        raise InputError("controllers: every case of a batch runs at the same rate")
    home = FixedPose(plant.design.home_pose)
    references = [r if r is not None else home for r in references]
    bases = [b if b is not None else FixedPose(np.zeros(6)) for b in bases]
    Tc, dt = 1.0 / rate, plant.dt
    n_sub = max(1, round(Tc / dt))
    if abs(n_sub * dt - Tc) > 1e-12 * Tc:
        raise InputError(f"the plant step {dt} s must divide the control period {Tc} s")
    n = round(duration * rate)
    if n > MAX_SAMPLES:
        raise InputError(f"duration: {duration} s at {rate} Hz is {n} samples, more than {MAX_SAMPLES} in one run")
    return _Batch(plant, list(controllers), references, bases, sensors, n, n_sub, Tc, duration, clamp_until,
                  delay_samples, reference_lead).run()  # fmt: skip


def _per_case(x: object, B: int, name: str) -> list:
    if x is None:
        return [None] * B
    if not isinstance(x, Sequence) or len(x) != B:
        raise InputError(f"{name}: expected a sequence of {B} entries (one per case) or None")
    return list(x)


class _Batch:
    """One lockstep run: the cases' records ``(B, K, ...)``, their compiled buffers and the loop."""

    def __init__(self, plant, controllers, references, bases, sensors, n, n_sub, Tc, duration, clamp_until, delay,
                 lead):  # fmt: skip
        self.plant, self.controllers, self.sensors = plant, controllers, sensors
        self.bases, self.n, self.n_sub, self.Tc = bases, n, n_sub, Tc
        self.clamp_until, self.delay = clamp_until, delay
        B, K = len(controllers), n + 1
        self.t_rec = np.arange(K) * Tc
        bs = [b.sample(self.t_rec) for b in bases]
        rs = [r.sample(self.t_rec) for r in references]
        rl = rs if lead == 0.0 else [r.sample(self.t_rec + lead) for r in references]
        stack = np.stack
        self.b_pose, self.b_twist, self.b_acc = (stack([getattr(s, a) for s in bs]) for a in
                                                 ("pose", "twist", "acceleration"))  # fmt: skip
        self.r_pose, self.r_twist, self.r_acc = (stack([getattr(s, a) for s in rl]) for a in
                                                 ("pose", "twist", "acceleration"))  # fmt: skip
        self.reference = stack([s.pose for s in rs])
        # The base rows on the half-step grid, as Plant.prepare_base tabulates them for simulate
        rows = 2 * (round(max(duration, n * Tc) / plant.dt) + 2) + 1
        grid = np.arange(rows) * (0.5 * plant.dt)
        self.table = np.empty((B, rows, BASE_SIZE))
        for b, base in enumerate(bases):
            self.table[b] = base_rows(base.sample(grid))
        self.pose, self.twist, self.legs, self.u = (np.zeros((B, K, 6)) for _ in range(4))
        self.closure, self.energy, self.work = (np.zeros((B, K)) for _ in range(3))
        self.controlled = np.zeros(K, dtype=bool)
        self.clipped = np.zeros((B, 6), dtype=np.int64)
        red = plant.reduced
        self.red, self.cf, self.ci = red, red.cf, red.ci
        self.rk = np.zeros((B, RK_SIZE))
        m = plant.model
        w = workspace_layout(m.nq, m.nv)
        self.ws = np.zeros((B, w.size))
        self.tq = [self.ws[b, w.q] for b in range(B)]
        self.tv = [self.ws[b, w.v] for b in range(B)]
        self.ta = [self.ws[b, w.a] for b in range(B)]
        self.M_t, self.h_t = np.zeros((B, m.nv, m.nv)), np.zeros((B, m.nv))
        # rneaInParallel's inputs and output are (n, B) Fortran-ordered: the transposes of these (B, n) rows
        self.pool = m.model_pool(1) if RNEA_IN_PARALLEL else None
        self.q_rows, self.v_rows, self.a_rows = np.zeros((B, m.nq)), np.zeros((B, m.nv)), np.zeros((B, m.nv))
        self.out: list[SimulationResult | DropOut | None] = [None] * B
        self.active = np.arange(B, dtype=np.int64)
        c0 = controllers[0]
        self.fast = all(s is None for s in sensors) and all(
            type(c) is StabilizationTracking and c.internal is c0.internal for c in controllers
        )
        if self.fast:  # the controller's compiled halves batched around its rnea
            st = c0.internal.sample_dynamics.state
            self.c_ws = np.zeros((B, st.ws.size))
            wc = workspace_layout(c0.internal.model.nq, c0.internal.model.nv)
            self.c_views = [(ws[wc.q], ws[wc.v], ws[wc.a]) for ws in self.c_ws]
            self.c_tau, self.cmd = np.zeros((B, c0.internal.model.nv)), np.zeros((B, 6))
            self.K_P = np.stack([c.gains.K_P for c in controllers])
            self.K_D = np.stack([c.gains.K_D for c in controllers])

    def drop(self, b: int, t: float, reason: str) -> None:
        self.out[b] = DropOut(t, reason)
        self.active = self.active[self.active != b]

    def run(self) -> list[SimulationResult | DropOut]:
        p, n, Tc = self.plant, self.n, self.Tc
        B = len(self.controllers)
        n_clamped = int(np.count_nonzero(self.t_rec < self.clamp_until))
        if n_clamped:  # the clamped phase, vectorised per case as simulate does
            for b in range(B):
                relative = pin.SE3(rotation_matrix(self.reference[b, 0, 3:]), self.reference[b, 0, :3].copy())
                bp, bt = self.b_pose[b, :n_clamped], self.b_twist[b, :n_clamped]
                self.pose[b, :n_clamped], self.twist[b, :n_clamped] = rigid_follow(bp, bt, relative)
                self.legs[b, :n_clamped] = inverse_kinematics(p.design, self.pose[b, :n_clamped], bp).b
        pending = [np.zeros((B, 6))] * self.delay
        W = np.zeros(B)
        dW = np.zeros(B)
        energy_fn, sat, tol = p.energy_function(), p.saturation, p.closure_tolerance
        m, d, conv = p.model.model, p.model.data, p.model.crba_convention
        crba, rnea, rnea_all, pool = pin.crba, pin.rnea, pin.rneaInParallel, self.pool
        qr, vr, ar, nq, nv = self.q_rows, self.v_rows, self.a_rows, m.nq, m.nv
        dt, rk4, pitch, limits = p.dt, p.integrator == "rk4", self.red.pitch, self.red.limits
        rk, ws, cf, ci, table = self.rk, self.ws, self.cf, self.ci, self.table
        M_t, h_t, tq, tv, ta = self.M_t, self.h_t, self.tq, self.tv, self.ta
        cb = np.ones(B)
        first = True
        for k in range(n_clamped, n + 1):
            t = k * Tc
            if first:
                q0 = self._first_sample(k, n_clamped)
            else:
                observe_batch(self.active, rk, ws, cf, ci, k, self.pose, self.twist, self.legs, self.closure, cb)
                for b in self.active[cb[self.active] < CARDAN_SINGULAR_COS]:
                    self.drop(b, t, "the Cardan singularity (beta = +-90 deg)")
            u = self._control(k, t)
            if self.delay:
                pending.append(u.copy())
                u = pending.pop(0)
            if sat is not None:
                over = np.abs(u) > sat
                if over.any():
                    self.clipped += over
                    u = np.clip(u, -sat, sat)
            self.u[:, k] = u
            self.controlled[k] = True
            for b in self.active:
                self.energy[b, k] = energy_fn(q0[b][0], q0[b][1]) if first else energy_fn(tq[b], tv[b])
            self.work[:, k] = W
            if first:
                for b in self.active:
                    limit = p.check_limits(q0[b][0], self.pose[b, k], self.b_pose[b, k])
                    if limit is not None:
                        self.drop(b, t, str(limit))
            for b in self.active[self.closure[self.active, k] > tol]:
                self.drop(b, t, f"loop-closure error {self.closure[b, k]:.3e} m > {tol:.1e} m")
            if k == n or not self.active.size:
                break
            for j in range(self.n_sub):
                row = 2 * (k * self.n_sub + j)
                act = self.active
                if first:  # the platform coordinates of the initial tree states, then their tree states
                    for b in act:
                        x, V = self.red.platform(*q0[b])
                        rk[b, RK_X:RK_V], rk[b, RK_V:RK_XS] = x, V
                    start_batch(act, rk, table, row, cf, ci, ws)
                    first = False
                begin_batch(act, rk, u, pitch)
                stages = ((0, 0.5 * dt, row, row + 1), (1, 0.5 * dt, row + 1, row + 1), (2, dt, row + 1, row + 2),
                          (3, -1.0, row + 2, row + 2)) if rk4 else ((0, -1.0, row, row),)  # fmt: skip
                for i, h, r0, r1 in stages:
                    if pool is None:
                        for b in act:
                            M_t[b] = crba(m, d, tq[b], conv)
                            h_t[b] = rnea(m, d, tq[b], tv[b], ta[b])
                    else:
                        for b in act:
                            M_t[b] = crba(m, d, tq[b], conv)
                        gather_batch(act, ws, nq, nv, qr, vr, ar)
                        rnea_all(1, pool, qr.T, vr.T, ar.T, h_t.T)  # into h_t's rows
                    rates_batch(act, rk, i, h, M_t, h_t, table, r0, r1, cf, ci, ws)
                if end_batch(act, rk, dt, rk4, table, row + 2, cf, ci, ws, limits, dW):
                    for b in act[rk[act, RK_STATUS] != STATUS_OK]:
                        self.drop(b, t + (j + 1) * dt, "a limit or a non-finite state within a step")
                W[act] += dW[act]
            if not self.active.size:
                break
        return [self._finish(b) if self.out[b] is None else self.out[b] for b in range(B)]

    def _first_sample(self, k: int, n_clamped: int) -> list:
        """The initial tree states at sample ``k`` (as ``simulate``: rigidly on the base if clamped, else at the
        reference) and their records; returns ``[(q, v)]`` per case."""
        p, t, states = self.plant, k * self.Tc, []
        for b in range(len(self.controllers)):
            if self.clamp_until > 0.0:
                rel = pin.SE3(rotation_matrix(self.reference[b, 0, 3:]), self.reference[b, 0, :3].copy())
                pose0, twist0 = rigid_follow(self.b_pose[b, k], self.b_twist[b, k], rel)
            else:
                pose0, twist0 = self.r_pose[b, k], self.r_twist[b, k]
            try:
                q, v = p.initial_state(pose0, twist0, self.bases[b], t)
                self.pose[b, k], self.twist[b, k] = p.platform_state(q, v)
            except Exception as e:  # the single run gives the error
                self.drop(b, t, f"the initial state: {type(e).__name__}")
                q = v = None
            else:
                self.legs[b, k], self.closure[b, k] = p.leg_lengths(q), p.closure_error(q)
            states.append((q, v))
        return states

    def _control(self, k: int, t: float) -> np.ndarray:
        """The servo moments ``(B, 6)`` of sample ``k`` (zeros for the cases no longer active)."""
        act = self.active
        if self.fast and act.size:
            c0 = self.controllers[0]
            im = c0.internal
            st = im.sample_dynamics.state
            command_batch(act, k, self.r_pose, self.r_twist, self.r_acc, self.pose, self.twist, self.b_pose,
                          self.b_twist, self.b_acc, self.K_P, self.K_D, im.leg_velocity_terms, st.cf, st.ci,
                          self.c_ws, self.cmd)  # fmt: skip
            mm, dd, views, tau = im.model.model, im.model.data, self.c_views, self.c_tau
            for b in act:
                tau[b] = pin.rnea(mm, dd, *views[b])
            u = np.zeros((len(self.controllers), 6))
            if moments_batch(act, k, self.c_ws, st.ci, tau, im.packed_body, self.twist, not im.leg_velocity_terms,
                             im.pitch, u):  # fmt: skip
                for b in act[~np.isfinite(u[act]).all(axis=1)]:
                    self.drop(b, t, "non-finite servo moments")
            return u
        u = np.zeros((len(self.controllers), 6))
        for b in act:
            pose, twist = self.pose[b, k], self.twist[b, k]
            pose.flags.writeable = twist.flags.writeable = False
            true = Measurement.unchecked(t, pose, twist, self.b_pose[b, k], self.b_twist[b, k], self.b_acc[b, k])
            sensors = self.sensors[b]
            try:
                meas = sensors(true) if sensors is not None else true
                ub = self.controllers[b].update(meas, Reference.unchecked(self.r_pose[b, k], self.r_twist[b, k],
                                                                          self.r_acc[b, k]))  # fmt: skip
            except Exception as e:  # the single run raises it
                self.drop(b, t, f"the controller or the sensors raised {type(e).__name__}")
                continue
            if type(ub) is not np.ndarray or ub.dtype != np.float64 or ub.shape != (6,) or not np.isfinite(ub).all():
                self.drop(b, t, "the controller's output is not six finite floats")
                continue
            u[b] = ub
        return u

    def _finish(self, b: int) -> SimulationResult:
        """Case ``b``'s result, as ``simulate`` assembles it at the end of a completed run."""
        p, n = self.plant, self.n
        controlled = self.controlled.copy()
        energy = self.energy[b]
        first = int(np.argmax(controlled))
        energy[:first] = energy[first]
        events: list[str] = []
        clipped = self.clipped[b]
        if p.saturation is not None:
            total = 6 * int(np.count_nonzero(controlled))
            events.append(f"saturation: {int(clipped.sum())} of {total} servo moments clipped at {p.saturation:g} "
                          f"N m; per leg {clipped.tolist()}")  # fmt: skip
        rec = {"pose": self.pose[b], "twist": self.twist[b], "b": self.legs[b], "u": self.u[b],
               "reference": self.reference[b], "base_pose": self.b_pose[b], "base_twist": self.b_twist[b],
               "base_acc": self.b_acc[b]}  # fmt: skip
        return build_result(rec, self.t_rec.copy(), self.closure[b], energy, self.work[b], controlled, events, n, p,
                       self.controllers[b], clipped)  # fmt: skip


__all__ = ["MAX_BATCH", "DropOut", "simulate_batch"]
