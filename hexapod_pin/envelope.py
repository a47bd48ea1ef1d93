"""The isolation envelope's fast screen: which sinusoidal base motions the hexapod can isolate, by its limits.

The paper's rig "is to compensate vibration amplitudes up to 80 mm in a frequency range up to 5 Hz". The screen
answers that for a design without simulating: the base moves sinusoidally in one DOF (x, y, z, or a tilt alpha or
beta about the base origin, quoted as the vertical displacement of the base plate's border at
:data:`~hexapod_pin.reference_design.BASE_PLATE_RADIUS`, as the paper quotes its 42 mm), the platform is held
still at the studies' pose ``[0, 0, z_hat, 0, 0, 0]`` in {I}, and

- the legs follow the inverse kinematics of the base motion (stroke, U-joint and spherical-joint angles, the
  conditioning of ``J_p``, the leg speeds ``b_dot = -J_B V_B`` and so the motor speeds ``b_dot / P``);
- the servo moments are eq. (2)'s feedforward, the inverse dynamics of the still platform on the moving base:
  ``P J_p^-T (M_B A_B + G + g)`` (:func:`hexapod_pin.dynamics.platform_dynamics`, the exact model).

With one base coordinate ``s(t) = a sin(w t)`` moving, ``V_B = e_k s_dot`` and ``A_B = e_k s_ddot`` exactly, and
the moments are ``a_k(s) s_ddot + b_k(s) s_dot^2 + c_k(s)`` (``G`` is quadratic in the velocities): one batched
inverse dynamics per amplitude and phase serves every frequency. A test checks the moments against the
controller's own ideal feedforward (:class:`~hexapod_pin.control.IdealStabilization`) on the sampled motion.

Every limit is a *usage*, 1 on the limit (:class:`LimitUsage`): the stroke (the largest excursion from the home
leg length over the room to the nearer end), the U-joint and spherical-joint angles over their limits, the scaled
condition number over the design's maximum, the peak servo moment over the motor's peak torque, the RMS moment
of the hottest motor over its continuous torque, the peak motor speed over the rated speed, and the legs'
clearance (to each other and to both plates, :mod:`hexapod_pin.interference`): the share of the clearance above
``min_leg_clearance`` at the held pose that the motion takes, as for the stroke. A point is
feasible while every usage is <= 1; the limit that binds first, at a frequency, is the one whose boundary
(usage = 1) lies at the smallest amplitude. The same usages come from a simulated run (:func:`motion_usage`), so
the screen and the closed loop (:mod:`hexapod_pin.sweeps.envelope`) are compared limit by limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import LIMIT_TOLERANCE, as_array, as_count, as_positive, require_design
from .design import HexapodDesign
from .errors import InputError
from .interference import leg_clearances
from .kinematics import inverse_kinematics, scaled_jacobian
from .model import HexapodModel
from .reference_design import BASE_PLATE_RADIUS
from .singularity import PARALLEL_SINGULAR_COND

#: The base DOFs of the envelope (gamma, a rotation about the vertical axis, is not a ground vibration here).
ENVELOPE_DOFS = ("x", "y", "z", "alpha", "beta")
_DOF_NAMES = ("x", "y", "z", "alpha", "beta", "gamma")
#: The limits, in the order of :attr:`LimitUsage.usage`'s last axis.
LIMITS = (
    "stroke",
    "u_joint",
    "spherical_joint",
    "condition",
    "moment_peak",
    "moment_rms",
    "motor_speed",
    "leg_clearance",
)
#: What each limit compares, for tables and legends.
LIMIT_LABELS = {
    "stroke": "stroke",
    "u_joint": "U-joint angle",
    "spherical_joint": "spherical-joint angle",
    "condition": "condition number",
    "moment_peak": "peak moment / motor peak",
    "moment_rms": "RMS moment / motor continuous",
    "motor_speed": "motor speed / rated",
    "leg_clearance": "leg clearance used",
}
#: A leg's clearance that falls by less than this [m] over a motion is unchanged (0 used): the clearances'
#: round-off (the same closest points computed at other poses differ by about 1e-16 m; the kernels' searches end at
#: 3e-13 of a leg) is far below it, any clearance that matters far above.
CLEARANCE_ROUNDOFF = 1e-9
#: Default phases per period of the screen (a multiple of 4: the extremes of the displacement and of the velocity
#: are sampled exactly; the peak of a smooth moment is underestimated by at most about (pi / 128)^2 / 2 = 0.03 %).
PHASES = 128


@dataclass(frozen=True)
class LimitUsage:
    """The limits used by periodic motions, a batch ``(...)`` of them; SI units.

    Attributes:
        leg_length_min, leg_length_max: the extreme leg lengths over the motion, ``(..., 6)`` [m].
        u_joint_max: the largest U-joint angle magnitude, ``(...)`` [rad].
        spherical_joint_max: the largest spherical-joint cone angle, ``(...)`` [rad].
        condition_max: the largest scaled condition number of ``J_p``, ``(...)``.
        moment_peak: the largest servo moment magnitude, ``(...)`` [N m] (``inf`` where the motion passes a
            singularity of ``J_p``).
        moment_rms: the RMS servo moment of the hottest motor (the largest per-leg RMS), ``(...)`` [N m].
        motor_speed_peak: the largest motor speed ``|b_dot| / P``, ``(...)`` [rad/s].
        clearance_min: each leg's smallest clearance to the other legs and the plates over the motion, ``(..., 6)``
            [m] (:func:`~hexapod_pin.interference.leg_clearances`).
        usage: the fraction of each limit of :data:`LIMITS` used, ``(..., 8)``: 0 unused, 1 on the limit.
    """

    leg_length_min: np.ndarray
    leg_length_max: np.ndarray
    u_joint_max: np.ndarray
    spherical_joint_max: np.ndarray
    condition_max: np.ndarray
    moment_peak: np.ndarray
    moment_rms: np.ndarray
    motor_speed_peak: np.ndarray
    clearance_min: np.ndarray
    usage: np.ndarray

    @property
    def margin(self) -> np.ndarray:
        """``1 - max usage``, ``(...)``: > 0 inside every limit, < 0 beyond one."""
        return 1.0 - np.max(self.usage, axis=-1)

    @property
    def within(self) -> np.ndarray:
        """Every usage ``<= 1`` (with the package's round-off allowance), ``(...)`` bool."""
        return np.all(self.usage <= 1.0 + LIMIT_TOLERANCE, axis=-1)

    @property
    def binding(self) -> np.ndarray:
        """Index into :data:`LIMITS` of the most used limit, ``(...)`` int."""
        return np.argmax(self.usage, axis=-1)


def limit_usage(
    design: HexapodDesign,
    home_lengths: np.ndarray,
    leg_length_min: np.ndarray,
    leg_length_max: np.ndarray,
    u_joint_max: np.ndarray,
    spherical_joint_max: np.ndarray,
    condition_max: np.ndarray,
    moment_peak: np.ndarray,
    moment_rms: np.ndarray,
    motor_speed_peak: np.ndarray,
    clearance_min: np.ndarray,
) -> LimitUsage:
    """The :class:`LimitUsage` of extreme values (shapes as its attributes; ``home_lengths (6,)`` [m], the legs at
    the held pose): the one rule of the screen and of the simulated runs.

    The leg clearance's usage is, like the stroke's, the share of the room left at the held pose that the motion
    takes: per leg ``(c_home - c_min) / (c_home - min_leg_clearance)`` (0 where the clearance only grows), the
    largest over the legs; 1 when a leg comes down to ``min_leg_clearance``; a fall below
    :data:`CLEARANCE_ROUNDOFF` counts as none."""
    d = design
    lo = np.asarray(leg_length_min, dtype=float)
    hi = np.asarray(leg_length_max, dtype=float)
    tiny = np.finfo(float).tiny  # a home length on a stroke end: no motion that way uses 0, any motion a lot
    extend = np.maximum(hi - home_lengths, 0.0) / np.maximum(d.leg_length_max - home_lengths, tiny)
    retract = np.maximum(home_lengths - lo, 0.0) / np.maximum(home_lengths - d.leg_length_min, tiny)
    stroke = np.max(np.maximum(extend, retract), axis=-1)
    c_min = np.asarray(clearance_min, dtype=float)
    c_home = leg_clearances(d, held_pose(d)).clearance
    drop = c_home - c_min
    drop = np.where(drop > CLEARANCE_ROUNDOFF, drop, 0.0)  # the same clearance, computed at another pose: unused
    clearance = np.max(drop / np.maximum(c_home - d.min_leg_clearance, tiny), axis=-1)
    usage = np.stack(
        np.broadcast_arrays(
            stroke,
            np.asarray(u_joint_max) / d.u_joint_limit,
            np.asarray(spherical_joint_max) / d.spherical_joint_limit,
            np.asarray(condition_max) / d.max_condition_number,
            np.asarray(moment_peak) / d.motor_torque_peak,
            np.asarray(moment_rms) / d.motor_torque_continuous,
            np.asarray(motor_speed_peak) / d.motor_speed_max,
            clearance,
        ),
        axis=-1,
    )
    return LimitUsage(lo, hi, *(np.asarray(x, dtype=float) for x in (u_joint_max, spherical_joint_max,
                      condition_max, moment_peak, moment_rms, motor_speed_peak)), c_min, usage)  # fmt: skip


def held_pose(design: HexapodDesign) -> np.ndarray:
    """The pose the platform is held at, ``[0, 0, z_hat, 0, 0, 0]`` in {I} (study 1's reference), ``(6,)``."""
    return np.array([0.0, 0.0, float(design.home_pose[2]), 0.0, 0.0, 0.0])


def dof_index(dof: object) -> int:
    """The base DOF of the envelope, 0..4 or its name (``"x"`` ... ``"beta"``); :class:`InputError` otherwise."""
    if isinstance(dof, str) and dof in ENVELOPE_DOFS:
        return ENVELOPE_DOFS.index(dof)
    if isinstance(dof, (int, np.integer)) and not isinstance(dof, (bool, np.bool_)) and 0 <= dof < 5:
        return int(dof)
    raise InputError(f"dof: expected one of {', '.join(ENVELOPE_DOFS)} (or 0..4), got {dof!r:.60}")


def base_amplitude(dof: object, displacement: object, radius: float = BASE_PLATE_RADIUS) -> np.ndarray:
    """The base motion's amplitude ``(n,)`` [m, or rad for a tilt] of displacements ``(n,)`` [m]: a translation's
    own, or a tilt's vertical displacement of the border at ``radius`` [m] (``arcsin(displacement / radius)``).

    Raises:
        InputError: naming ``displacement`` (not finite, <= 0, or for a tilt beyond the border's radius).
    """
    k = dof_index(dof)
    d = np.atleast_1d(as_array(displacement, "displacement", ()))
    if d.ndim != 1 or d.size == 0 or not np.all(d > 0.0):
        raise InputError(f"displacement: expected amplitudes > 0 [m] in a 1-D grid, got {displacement!r:.80}")
    radius = as_positive(radius, "radius")
    if k < 3:
        return d.astype(float)
    if not np.all(d < radius):
        raise InputError(f"displacement: a tilt's border displacement must be < the radius {radius} m, got {d.max()}")
    return np.arcsin(d / radius)


def motion_usage(
    design: HexapodDesign,
    pose: object,
    twist: object,
    base_pose: object,
    base_twist: object,
    servo_moments: object,
) -> LimitUsage:
    """The limits used over the samples ``(K, 6)`` of a motion (a simulated run's steady state), all in {I}:
    platform pose and twist, base pose and twist, servo moments [N m]. Batch shape ``()``."""
    require_design(design)
    p, V = as_array(pose, "pose", (6,)), as_array(twist, "twist", (6,))
    z, Vb = as_array(base_pose, "base_pose", (6,)), as_array(base_twist, "base_twist", (6,))
    u = as_array(servo_moments, "servo_moments", (6,))
    k = p.shape[0]
    if p.ndim != 2 or k == 0 or any(a.shape != (k, 6) for a in (V, z, Vb, u)):
        raise InputError(f"pose, twist, base_pose, base_twist, servo_moments: expected (K, 6) each, K > 0, got "
                         f"{[a.shape for a in (p, V, z, Vb, u)]}")  # fmt: skip
    kin = inverse_kinematics(design, p, z)
    speed = np.einsum("kij,kj->ki", kin.J_p, V) - np.einsum("kij,kj->ki", kin.J_B, Vb)
    home = inverse_kinematics(design, held_pose(design)).b
    return limit_usage(
        design, home, kin.b.min(axis=0), kin.b.max(axis=0), np.max(np.abs(kin.u_joint_angles)),
        np.max(kin.spherical_joint_angles), np.max(_scaled_condition(design, kin.J_p)), np.max(np.abs(u)),
        np.max(np.sqrt(np.mean(u**2, axis=0))), np.max(np.abs(speed)) / design.pitch,
        leg_clearances(design, p, z).clearance.min(axis=0),
    )  # fmt: skip


def _scaled_condition(design: HexapodDesign, J_p: np.ndarray) -> np.ndarray:
    sv = np.linalg.svd(scaled_jacobian(design, J_p), compute_uv=False)
    return sv[..., 0] / np.maximum(sv[..., -1], np.finfo(float).tiny)


@dataclass(frozen=True)
class EnvelopeScreen:
    """The screen of one DOF over displacements ``(n_a,)`` times frequencies ``(n_f,)``.

    Attributes:
        dof: ``"x"`` ... ``"beta"``.
        displacement: ``(n_a,)`` [m]: the translation's amplitude, or a tilt's at the base plate's border.
        amplitude: the base motion's amplitude ``(n_a,)`` [m or rad].
        frequency: ``(n_f,)`` [Hz].
        limits: the :class:`LimitUsage` of every point, batch ``(n_a, n_f)``.
    """

    dof: str
    displacement: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    limits: LimitUsage

    def boundary(self, limit: str) -> np.ndarray:
        """The displacement [m] at which ``limit`` (a name of :data:`LIMITS`) is reached, per frequency ``(n_f,)``:
        the first crossing of usage 1 going up the grid, interpolated in log-log; ``inf`` if it is not reached on
        the grid, ``0.0`` if it is exceeded already at the smallest displacement."""
        if limit not in LIMITS:
            raise InputError(f"limit: expected one of {', '.join(LIMITS)}, got {limit!r:.60}")
        u = self.limits.usage[..., LIMITS.index(limit)]  # (n_a, n_f)
        out = np.full(u.shape[1], np.inf)
        over = u > 1.0
        first = np.argmax(over, axis=0)
        for j in np.flatnonzero(over.any(axis=0)):
            i = first[j]
            if i == 0:
                out[j] = 0.0
                continue
            x0, x1 = np.log(self.displacement[i - 1]), np.log(self.displacement[i])
            y0, y1 = np.log(max(u[i - 1, j], 1e-300)), np.log(u[i, j])
            out[j] = math.exp(x0 + (x1 - x0) * (0.0 - y0) / (y1 - y0)) if y1 > y0 else self.displacement[i]
        return out

    def capability(self) -> tuple[np.ndarray, np.ndarray]:
        """The largest feasible displacement per frequency ``(n_f,)`` [m] (the smallest boundary) and the index
        into :data:`LIMITS` of the limit that sets it ``(n_f,)`` (``-1`` where none binds on the grid)."""
        b = np.stack([self.boundary(name) for name in LIMITS])
        first = np.argmin(b, axis=0)
        cap = b[first, np.arange(b.shape[1])]
        return cap, np.where(np.isfinite(cap), first, -1)


def screen_envelope(
    design: HexapodDesign,
    dof: object,
    displacement: object,
    frequency: object,
    *,
    phases: int = PHASES,
    radius: float = BASE_PLATE_RADIUS,
    model: HexapodModel | None = None,
) -> EnvelopeScreen:
    """Screen one DOF's sinusoidal base motions ``displacement (n_a,)`` [m] x ``frequency (n_f,)`` [Hz] with the
    platform held still (see the module doc); no simulation.

    Args:
        design: the hexapod.
        dof: ``"x"``, ``"y"``, ``"z"``, ``"alpha"``, ``"beta"`` (or 0..4).
        displacement: amplitudes > 0 [m]; for a tilt the border's vertical displacement at ``radius`` [m].
        frequency: frequencies > 0 [Hz].
        phases: samples per period, a multiple of 4, >= 8 (the screen evaluates half of them, the other half
            repeats them).
        radius: the border's distance from the tilt axis [m].
        model: the exact model of ``design`` (a moving-base :class:`~hexapod_pin.model.HexapodModel`), to reuse;
            default: the dynamics' own cache.
    Raises:
        InputError: naming the bad argument; SingularityError for a leg of zero length on the way.
    """
    require_design(design)
    if model is not None and not (isinstance(model, HexapodModel) and model.design is design and model.moving_base):
        raise InputError("model: expected the moving-base HexapodModel of this design (or None)")
    k = dof_index(dof)
    amp = base_amplitude(k, displacement, radius)
    disp = np.atleast_1d(as_array(displacement, "displacement", ())).astype(float)
    f = np.atleast_1d(as_array(frequency, "frequency", ()))
    if f.ndim != 1 or f.size == 0 or not np.all(f > 0.0):
        raise InputError(f"frequency: expected frequencies > 0 [Hz] in a 1-D grid, got {frequency!r:.80}")
    n = as_count(phases, "phases", 8, 100_000)
    if n % 4:
        raise InputError(f"phases: expected a multiple of 4 (the extremes sampled exactly), got {n}")
    # Every quantity at phase theta equals the one at pi - theta (the same displacement, the same s_dot^2): the
    # half period -pi/2..pi/2 (n/2 + 1 phases) holds them all, the inner phases twice in the full period.
    theta = 2.0 * math.pi * np.arange(-n // 4, n // 4 + 1) / n
    weight = np.full(theta.size, 2.0 / n)
    weight[[0, -1]] = 1.0 / n
    sin, cos = np.sin(theta), np.cos(theta)
    n = theta.size
    na = amp.size
    base = np.zeros((na * n, 6))
    base[:, k] = (amp[:, None] * sin).ravel()
    unit = np.zeros((na * n, 6))
    unit[:, k] = 1.0
    pose = np.broadcast_to(held_pose(design), base.shape)
    kin = inverse_kinematics(design, pose, base)
    clear = leg_clearances(design, pose, base).clearance.reshape(na, n, 6)  # the legs' clearance, per phase
    # per (amplitude, phase): the moments' three parts, a s_ddot + b s_dot^2 + c, and the leg speeds per s_dot
    cond = _scaled_condition(design, kin.J_p)
    # cond(J_p) <= cond(J_p D) cond(D^-1), D the scaling: the dynamics' own singularity check passes where ok; beyond,
    # the moments are unbounded: inf
    L = design.characteristic_length
    ok = cond * max(L, 1.0 / L) < PARALLEL_SINGULAR_COND
    parts = np.full((na * n, 6, 3), np.inf)
    if ok.any():
        from .dynamics import platform_dynamics

        hm = design if model is None else model
        dyn = platform_dynamics(hm, pose[ok], np.zeros((int(ok.sum()), 6)), base[ok], unit[ok], check_workspace=False)
        rhs = np.stack([dyn.M_B[:, :, k], dyn.G, dyn.g], axis=-1)
        parts[ok] = design.pitch * np.linalg.solve(np.swapaxes(dyn.J_p, -1, -2), rhs)
    parts = parts.reshape(na, n, 6, 3)
    w = 2.0 * math.pi * f
    peak, rms = np.empty((na, f.size)), np.empty((na, f.size))
    for j0 in range(0, f.size, 8):  # a few frequencies at a time: (n_a, 8, n, 6) temporaries
        wj = w[j0 : j0 + 8, None]
        s_dd = -amp[:, None, None] * (wj**2 * sin)[None]  # (n_a, m, n)
        s_d2 = (amp[:, None, None] * (wj * cos)[None]) ** 2
        with np.errstate(invalid="ignore"):  # inf parts (a singular sample) stay inf
            tau = parts[:, None, :, :, 0] * s_dd[..., None] + parts[:, None, :, :, 1] * s_d2[..., None]
            tau += parts[:, None, :, :, 2]
        tau = np.where(np.isnan(tau), np.inf, tau)
        peak[:, j0 : j0 + 8] = np.max(np.abs(tau), axis=(2, 3))
        rms[:, j0 : j0 + 8] = np.max(np.sqrt(np.einsum("amjl,j->aml", tau**2, weight)), axis=-1)
    speed_per_w = np.max(np.abs(kin.J_B[:, :, k]).reshape(na, n, 6) * (amp[:, None] * cos)[..., None],
                         axis=(1, 2)) / design.pitch  # fmt: skip
    b = kin.b.reshape(na, n, 6)
    cond = cond.reshape(na, n)
    grid = (na, f.size)
    home = inverse_kinematics(design, held_pose(design)).b
    limits = limit_usage(
        design, home, np.broadcast_to(b.min(axis=1)[:, None], grid + (6,)),
        np.broadcast_to(b.max(axis=1)[:, None], grid + (6,)),
        np.broadcast_to(np.max(np.abs(kin.u_joint_angles).reshape(na, -1), axis=1)[:, None], grid),
        np.broadcast_to(np.max(kin.spherical_joint_angles.reshape(na, -1), axis=1)[:, None], grid),
        np.broadcast_to(np.max(cond, axis=1)[:, None], grid), peak, rms, speed_per_w[:, None] * w[None, :],
        np.broadcast_to(clear.min(axis=1)[:, None], grid + (6,)),
    )  # fmt: skip
    return EnvelopeScreen(_DOF_NAMES[k], disp, amp, f, limits)


def screen_all(
    design: HexapodDesign,
    displacement: object,
    frequency: object,
    dofs: tuple[str, ...] = ENVELOPE_DOFS,
    **kw: object,
) -> dict[str, EnvelopeScreen]:
    """:func:`screen_envelope` of every DOF in ``dofs``, by name."""
    return {d: screen_envelope(design, d, displacement, frequency, **kw) for d in dofs}  # type: ignore[arg-type]


__all__ = [
    "ENVELOPE_DOFS",
    "LIMITS",
    "LIMIT_LABELS",
    "EnvelopeScreen",
    "LimitUsage",
    "base_amplitude",
    "held_pose",
    "limit_usage",
    "motion_usage",
    "screen_all",
    "screen_envelope",
]
