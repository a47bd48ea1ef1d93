"""An equivalent MuJoCo model (MJCF) of a hexapod design, for side-by-side comparisons with the Pinocchio plant.

MuJoCo is optional: ``pip install hexapod_pin[mujoco]``. This module imports it only in the functions that need
it (:func:`mujoco_model` and the helpers taking an ``MjModel``); :func:`mjcf_string` needs numpy only.

Tree (leg index ``i`` = 0..5), the same bodies and frames as :mod:`hexapod_pin.urdf`:

    world
    ├─ base                     fixed; or a mocap body (``moving_base=True``), see below
    │  └─ leg{i}_support        pos u_i, frame {U_i}; hinges leg{i}_u1 (x) then leg{i}_u2 (y): frame {L_i}
    │     ├─ leg{i}_spindle     hinge leg{i}_spindle about z, qpos = phi  (``spindle="equality"`` only)
    │     └─ leg{i}_cylinder    slide leg{i}_slide along z, qpos = b (ref = b at home); site leg{i}_tip at its origin
    └─ platform                 free joint platform_joint; frame {M} at the TCP; sites leg{i}_anchor at o_i

- Both U-joint hinges sit in the support body: MuJoCo applies the joints of a body in sequence, each axis turned
  by the joints before it, so the second axis is the cross link's ``y`` as in the URDF (no massless cross body).
- ``qpos0`` is the home pose: every slide and hinge has ``ref`` equal to its home value (U-joints 0, slides
  ``b_i``, spindles ``phi_i = (b_i - b_min) / P``) and the bodies are placed where they are at home, so ``qpos``
  holds the leg lengths and spindle angles themselves, and the platform's free joint starts at the home pose.
- ``spindle="equality"``: the spindle body turns on its own hinge, tied to the stroke by a joint equality
  ``phi - phi_0 = (b - b_0) / P`` (``polycoef="0 1/P 0 0 0"``; MuJoCo's polynomial acts on the offsets from the
  reference positions). This is the exact model (the URDF's mimic, the helical joint of
  :class:`~hexapod_pin.model.HexapodModel`), except that MuJoCo's equality is soft like every constraint.
  ``spindle="armature"``: the spindle body is removed, its mass and full inertia ride on the support and
  ``C / P^2`` is the slide joint's armature (``HexapodModel(spindle="armature")``, which drops the spindle's
  gyroscopic term).
- Loop closures: six ``connect`` equalities with the site semantics (``site1`` = the cylinder tip, ``site2`` = the
  platform anchor ``o_i``), so that they pull the upper joint centres together whatever the configuration.
- Joint limits are not modelled (the Pinocchio plant checks them and does not enforce them either); there are no
  contacts (visual geoms only, ``contype = conaffinity = 0``, and the contact flag disabled).
- Moving base: MuJoCo cannot prescribe a free joint's motion exactly; the natural way is a mocap body, whose pose
  is set from ``mjData.mocap_pos/mocap_quat``. A mocap body is fixed from the viewpoint of the dynamics: the legs
  do not feel the base's velocity or acceleration, only its pose (the change of pose then shows up as a closure
  violation that the soft constraints pull back). It is therefore a kinematic approximation of the paper's base
  vibration; comparisons here use the fixed base.

Constraint settings. MuJoCo constraints are soft: each row behaves like a spring-damper with impedance ``d`` (from
``solimp``) and reference time constant and damping ratio (``solref``). ``stiff=True`` (default) makes them as
rigid as MuJoCo allows with the explicit integrators: ``solref = (2 timestep, 1)`` (the ``refsafe`` floor,
critically damped) and ``solimp = (0.9999, 0.9999, 0.001, 0.5, 2)`` (the largest impedance, ``mjMAXIMP``),
Newton solver with ``tolerance = 1e-10`` (constraint rows are all equalities, so Newton converges in about one
iteration) and exact diagonal of the constraint-space inertia (flag ``diagexact``). ``stiff=False`` keeps
MuJoCo's defaults (``solref = (0.02, 1)``, ``solimp = (0.9, 0.95, 0.001, 0.5, 2)``, ``tolerance = 1e-8``).
``noslip_iterations`` stays 0: NoSlip acts only on friction rows and there are none.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .constants import STANDARD_GRAVITY
from .design import HexapodDesign, RigidBody, merge_bodies
from .errors import InputError
from .kinematics import inverse_kinematics
from .rotations import cardan_angles, quaternion_from_matrix
from .urdf import comment_literal, xml_attribute

if TYPE_CHECKING:  # pragma: no cover
    import mujoco

SPINDLE_VARIANTS = ("equality", "armature")
INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast", "discrete")
#: MuJoCo's largest impedance (``mjMAXIMP``).
MAX_IMPEDANCE = 0.9999
#: ``solimp`` of the stiff settings: constant impedance at its maximum.
STIFF_SOLIMP = (MAX_IMPEDANCE, MAX_IMPEDANCE, 0.001, 0.5, 2.0)
#: MuJoCo's defaults.
DEFAULT_SOLREF = (0.02, 1.0)
DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
STIFF_TOLERANCE = 1e-10
DEFAULT_TOLERANCE = 1e-8

_MISSING = "MuJoCo is not installed: pip install hexapod_pin[mujoco]"


def _mujoco():
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(_MISSING) from e
    return mujoco


def _f(x: float) -> str:
    x = float(x)
    return repr(0.0 if x == 0.0 else x)


def _v(a: Any) -> str:
    return " ".join(_f(x) for x in np.ravel(a))


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    x, y, z, w = quaternion_from_matrix(np.asarray(R, dtype=float))
    return np.array([w, x, y, z])


def _inertial(body: RigidBody) -> str:
    c = body.inertia
    full = (c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[0, 2], c[1, 2])
    return f'<inertial pos="{_v(body.com)}" mass="{_f(body.mass)}" fullinertia="{_v(full)}"/>'


def solver_parameters(timestep: float, stiff: bool = True) -> dict:
    """The constraint settings used by :func:`mjcf_string`: ``solref``, ``solimp``, ``tolerance``, ``diagexact``."""
    if stiff:
        return {
            "solref": (2.0 * timestep, 1.0),
            "solimp": STIFF_SOLIMP,
            "tolerance": STIFF_TOLERANCE,
            "diagexact": True,
        }
    return {"solref": DEFAULT_SOLREF, "solimp": DEFAULT_SOLIMP, "tolerance": DEFAULT_TOLERANCE, "diagexact": False}


def mjcf_string(
    design: HexapodDesign,
    *,
    spindle: str = "equality",
    moving_base: bool = False,
    timestep: float = 1e-3,
    integrator: str = "Euler",
    stiff: bool = True,
    gravity: float = STANDARD_GRAVITY,
    iterations: int = 100,
    model_name: str = "hexapod",
) -> str:
    """The MJCF text of ``design`` (see the module docstring for the tree and the settings).

    Args:
        design: the hexapod.
        spindle: ``"equality"`` (spindle body on its own hinge, tied to the slide by a joint equality; exact up to
            the constraint's softness) or ``"armature"`` (spindle merged into the support, ``C / P^2`` armature).
        moving_base: make the base a mocap body (a kinematically prescribed pose; see the module docstring).
        timestep: ``option/timestep`` [s].
        integrator: ``option/integrator``: ``"Euler"`` (semi-implicit), ``"RK4"``, ``"implicit"``,
            ``"implicitfast"`` or ``"discrete"``.
        stiff: stiffen the equality constraints (see :func:`solver_parameters`); ``False`` keeps MuJoCo's defaults.
        gravity: magnitude along -z [m/s^2].
        iterations: ``option/iterations`` of the constraint solver.
        model_name: ``<mujoco model>`` (escaped; see :func:`hexapod_pin.urdf.xml_attribute`).

    The design's name appears only in a comment, as a :func:`hexapod_pin.urdf.comment_literal`: no text of the
    design changes the element tree (``docs/security.md``).
    """
    if spindle not in SPINDLE_VARIANTS:
        raise InputError(f"spindle: expected one of {SPINDLE_VARIANTS}, got {spindle!r}")
    if integrator not in INTEGRATORS:
        raise InputError(f"integrator: expected one of {INTEGRATORS}, got {integrator!r}")
    if not (math.isfinite(timestep) and timestep > 0.0):
        raise InputError(f"timestep: must be finite and > 0, got {timestep}")
    sp = solver_parameters(timestep, stiff)
    P = design.pitch
    b_min = design.leg_length_min
    b_home = design.home_leg_lengths
    R_home = design.home_rotation
    sol = f'solref="{_v(sp["solref"])}" solimp="{_v(sp["solimp"])}"'
    flags = '<flag contact="disable"' + (' diagexact="enable"' if sp["diagexact"] else "") + "/>"
    L = [
        f"<mujoco model={xml_attribute(model_name, 'model_name')}>",
        f"  <!-- Generated by hexapod_pin.mjcf from design {comment_literal(design.name)} "
        f"(spindle={spindle!r}, stiff={stiff}). -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{_f(timestep)}" integrator="{integrator}" gravity="0 0 {_f(-gravity)}" '
        f'solver="Newton" iterations="{int(iterations)}" tolerance="{_f(sp["tolerance"])}" noslip_iterations="0">',
        f"    {flags}",
        "  </option>",
        "  <default>",
        '    <geom contype="0" conaffinity="0" group="1"/>',
        "  </default>",
        "  <worldbody>",
        '    <body name="base"' + (' mocap="true"' if moving_base else "") + ">",
        '      <geom type="cylinder" size="0.55 0.015" pos="0 0 0.01" rgba="0.55 0.57 0.6 1"/>',
    ]
    support = design.support
    if spindle == "armature":
        support = merge_bodies(design.support, design.spindle, "support+spindle")
    for i in range(6):
        b0 = float(b_home[i])
        phi0 = (b0 - b_min) / P
        L += [
            f'      <body name="leg{i}_support" pos="{_v(design.base_anchors[i])}" '
            f'quat="{_v(_quat_wxyz(design.u_joint_rotations[i]))}">',
            f'        <joint name="leg{i}_u1" type="hinge" axis="1 0 0"/>',
            f'        <joint name="leg{i}_u2" type="hinge" axis="0 1 0"/>',
            f"        {_inertial(support)}",
            '        <geom type="cylinder" size="0.05 0.125" pos="0 0 0.1" rgba="0.12 0.12 0.14 1"/>',
        ]
        if spindle == "equality":
            c, s = math.cos(phi0 / 2.0), math.sin(phi0 / 2.0)
            L += [
                f'        <body name="leg{i}_spindle" quat="{_v((c, 0.0, 0.0, s))}">',
                f'          <joint name="leg{i}_spindle" type="hinge" axis="0 0 1" ref="{_f(phi0)}"/>',
                f"          {_inertial(design.spindle)}",
                '          <geom type="cylinder" size="0.016 0.25" pos="0 0 0.3" rgba="0.75 0.75 0.78 1"/>',
                "        </body>",
            ]
        armature = f' armature="{_f(design.reflected_mass)}"' if spindle == "armature" else ""
        cyl = design.cylinder
        L += [
            f'        <body name="leg{i}_cylinder" pos="0 0 {_f(b0)}">',
            f'          <joint name="leg{i}_slide" type="slide" axis="0 0 1" ref="{_f(b0)}"{armature}/>',
            f"          {_inertial(cyl)}",
            f'          <geom type="cylinder" size="0.035 {_f(abs(cyl.com[2]))}" pos="{_v(cyl.com)}" '
            'rgba="0.85 0.86 0.88 1"/>',
            f'          <site name="leg{i}_tip" size="0.03" rgba="0.8 0.2 0.2 1"/>',
            "        </body>",
            "      </body>",
        ]
    L += [
        "    </body>",
        f'    <body name="platform" pos="{_v(design.home_pose[:3])}" quat="{_v(_quat_wxyz(R_home))}">',
        '      <freejoint name="platform_joint"/>',
        f"      {_inertial(design.platform_with_payload)}",
        '      <geom type="cylinder" size="0.35 0.0125" pos="0 0 -0.0125" rgba="0.2 0.4 0.75 1"/>',
    ]
    for i in range(6):
        L.append(f'      <site name="leg{i}_anchor" pos="{_v(design.platform_anchors[i])}" size="0.02"/>')
    L += ["    </body>", "  </worldbody>", "  <equality>"]
    for i in range(6):
        L.append(f'    <connect name="leg{i}_closure" site1="leg{i}_tip" site2="leg{i}_anchor" {sol}/>')
    if spindle == "equality":
        for i in range(6):
            L.append(
                f'    <joint name="leg{i}_screw" joint1="leg{i}_spindle" joint2="leg{i}_slide" '
                f'polycoef="0 {_f(1.0 / P)} 0 0 0" {sol}/>'
            )
    L += ["  </equality>", "</mujoco>"]
    return "\n".join(L) + "\n"


def mujoco_model(design: HexapodDesign, **kwargs: Any) -> mujoco.MjModel:
    """The compiled ``mujoco.MjModel`` of :func:`mjcf_string` (same keyword arguments)."""
    mj = _mujoco()
    return mj.MjModel.from_xml_string(mjcf_string(design, **kwargs))


# ---------------------------------------------------------------------- state helpers
def _joint_qpos(model: mujoco.MjModel, name: str) -> int:
    return int(model.joint(name).qposadr[0])


def _joint_dof(model: mujoco.MjModel, name: str) -> int:
    return int(model.joint(name).dofadr[0])


def has_spindle(model: mujoco.MjModel) -> bool:
    """Whether ``model`` is the ``"equality"`` variant (it has spindle joints)."""
    mj = _mujoco()
    return mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, "leg0_spindle") >= 0


def configuration(model: mujoco.MjModel, design: HexapodDesign, pose: object) -> np.ndarray:
    """``qpos`` ``(nq,)`` for a platform pose ``(6,)`` (base at rest at {I}) from the inverse kinematics.

    U-joint angles from :func:`~hexapod_pin.kinematics.inverse_kinematics`, slides = ``b``, spindles = ``phi``
    and the platform's free joint ``[x y z qw qx qy qz]`` from the pose.
    """
    p = np.asarray(pose, dtype=float).reshape(6)
    legs = inverse_kinematics(design, p)
    q = np.array(model.qpos0, dtype=float)
    spindles = has_spindle(model)
    for i in range(6):
        q[_joint_qpos(model, f"leg{i}_u1")] = legs.u_joint_angles[i, 0]
        q[_joint_qpos(model, f"leg{i}_u2")] = legs.u_joint_angles[i, 1]
        q[_joint_qpos(model, f"leg{i}_slide")] = legs.b[i]
        if spindles:
            q[_joint_qpos(model, f"leg{i}_spindle")] = legs.spindle_angles[i]
    a = _joint_qpos(model, "platform_joint")
    q[a : a + 3] = p[:3]
    q[a + 3 : a + 7] = _quat_wxyz(legs.R_IM)
    return q


def servo_map(model: mujoco.MjModel, design: HexapodDesign) -> tuple[np.ndarray, float]:
    """The dofs ``(6,)`` the servo moments act on and the gain from moment to generalised force.

    The spindle hinges with gain 1 in the ``"equality"`` variant (the motor torque acts on the spindle); the slides
    with gain ``1 / P`` in the ``"armature"`` variant (the screw's force ``F = M / P``).
    """
    if has_spindle(model):
        return np.array([_joint_dof(model, f"leg{i}_spindle") for i in range(6)]), 1.0
    return np.array([_joint_dof(model, f"leg{i}_slide") for i in range(6)]), 1.0 / design.pitch


def servo_force(model: mujoco.MjModel, design: HexapodDesign, servo_moments: object) -> np.ndarray:
    """``qfrc_applied`` ``(nv,)`` of the six spindle moments [N m] (see :func:`servo_map`)."""
    dofs, gain = servo_map(model, design)
    out = np.zeros(model.nv)
    out[dofs] = gain * np.asarray(servo_moments, dtype=float).reshape(6)
    return out


def site_ids(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Site ids ``(6,)`` of the cylinder tips and of the platform anchors."""
    tips = np.array([model.site(f"leg{i}_tip").id for i in range(6)])
    anchors = np.array([model.site(f"leg{i}_anchor").id for i in range(6)])
    return tips, anchors


def closure_error(model: mujoco.MjModel, data: mujoco.MjData, *, kinematics: bool = True) -> np.ndarray:
    """Distance between each cylinder tip and its platform anchor, ``(6,)`` [m], at ``data.qpos``.

    Args:
        kinematics: run ``mj_kinematics`` first (after ``mj_step`` the site positions are those of the state
            before the step).
    """
    if kinematics:
        _mujoco().mj_kinematics(model, data)
    tips, anchors = site_ids(model)
    return np.linalg.norm(data.site_xpos[tips] - data.site_xpos[anchors], axis=1)


def platform_pose(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """The platform pose ``(x, y, z, alpha, beta, gamma)`` from ``qpos`` (free joint, MuJoCo ``w x y z``)."""
    from .rotations import matrix_from_quaternion

    a = _joint_qpos(model, "platform_joint")
    w, x, y, z = np.asarray(qpos, dtype=float)[a + 3 : a + 7]
    R = matrix_from_quaternion(np.array([x, y, z, w]) / math.sqrt(w * w + x * x + y * y + z * z))
    return np.concatenate([np.asarray(qpos, dtype=float)[a : a + 3], cardan_angles(R)])


def settings(model: mujoco.MjModel) -> dict:
    """The simulation and constraint settings of a compiled model, for reports."""
    mj = _mujoco()
    o = model.opt
    eq = np.flatnonzero(model.eq_type == int(mj.mjtEq.mjEQ_CONNECT))
    return {
        "mujoco": mj.__version__,
        "timestep": float(o.timestep),
        "integrator": mj.mjtIntegrator(o.integrator).name,
        "solver": mj.mjtSolver(o.solver).name,
        "iterations": int(o.iterations),
        "tolerance": float(o.tolerance),
        "noslip_iterations": int(o.noslip_iterations),
        "diagexact": bool(o.enableflags & int(mj.mjtEnableBit.mjENBL_DIAGEXACT)),
        "solref": [float(x) for x in model.eq_solref[eq[0]]],
        "solimp": [float(x) for x in model.eq_solimp[eq[0]]],
        "refsafe": not bool(o.disableflags & int(mj.mjtDisableBit.mjDSBL_REFSAFE)),
        "nq": int(model.nq),
        "nv": int(model.nv),
        "n_equality": int(model.neq),
    }


__all__ = [
    "SPINDLE_VARIANTS",
    "closure_error",
    "configuration",
    "has_spindle",
    "mjcf_string",
    "mujoco_model",
    "platform_pose",
    "servo_force",
    "servo_map",
    "settings",
    "site_ids",
    "solver_parameters",
]
