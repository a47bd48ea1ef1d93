"""hexapod_pin: kinematics, dynamics and control of Gough-Stewart platforms, built on Pinocchio."""

__version__ = "0.1.0"

from .design import HexapodDesign, RigidBody
from .design_io import load_design, save_design
from .dynamics import DynamicsResult, forward_dynamics, inverse_dynamics, mass_matrix, platform_dynamics
from .errors import (
    AssemblyModeError,
    ConvergenceError,
    DesignError,
    HexapodError,
    InputError,
    SingularityError,
    WorkspaceError,
)
from .forward_kinematics import ForwardKinematicsResult, forward_kinematics
from .kinematics import base_jacobian, inverse_kinematics, leg_velocities, platform_jacobian
from .model import HexapodModel, build_model
from .rotations import cardan_angles, rotation_matrix
from .singularity import singularity_measures
from .workspace import check_pose, workspace_margins

__all__ = [
    "AssemblyModeError",
    "ConvergenceError",
    "DesignError",
    "DynamicsResult",
    "ForwardKinematicsResult",
    "HexapodDesign",
    "HexapodError",
    "HexapodModel",
    "InputError",
    "RigidBody",
    "SingularityError",
    "WorkspaceError",
    "base_jacobian",
    "build_model",
    "cardan_angles",
    "check_pose",
    "forward_dynamics",
    "forward_kinematics",
    "inverse_dynamics",
    "inverse_kinematics",
    "leg_velocities",
    "load_design",
    "mass_matrix",
    "platform_dynamics",
    "platform_jacobian",
    "rotation_matrix",
    "save_design",
    "singularity_measures",
    "workspace_margins",
]
