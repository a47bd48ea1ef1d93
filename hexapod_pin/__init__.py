"""hexapod_pin: kinematics, dynamics and control of Gough-Stewart platforms, built on Pinocchio."""

# First: run as a command, Ctrl-C during the (slow) imports below exits 130 with one line, no traceback.
from . import (
    _entry,  # noqa: F401
    _moved,
)
from ._version import __version__ as __version__
from .control.controllers import (
    ComputedTorque,
    Controller,
    IdealStabilization,
    InternalModel,
    Measurement,
    PDGains,
    Reference,
    StabilizationTracking,
    pd_gains,
)
from .control.sensors import ImuSensors, PredictiveSensors
from .design.files import load_design, save_design
from .design.hexapod import HexapodDesign, RigidBody
from .dynamics.platform import forward_dynamics, inverse_dynamics, mass_matrix, platform_dynamics
from .dynamics.result import DynamicsResult
from .errors import (
    AssemblyModeError,
    ConvergenceError,
    DesignError,
    HexapodError,
    InputError,
    InputTypeError,
    SimulationError,
    SingularityError,
    WorkspaceError,
)
from .kinematics.assembly_modes import AssemblyModes, assembly_modes
from .kinematics.forward import ForwardKinematicsResult, forward_kinematics
from .kinematics.inverse import (
    LegKinematics,
    base_jacobian,
    inverse_kinematics,
    leg_lengths_and_jacobian,
    leg_velocities,
    platform_jacobian,
)
from .kinematics.singularity import SingularityReport, singularity_measures
from .kinematics.workspace import LegInterferenceError, WorkspaceReport, check_pose, workspace_margins
from .model.hexapod_model import HexapodModel, build_model
from .rotations import cardan_angles, rotation_matrix
from .simulation.base_noise import BandLimitedNoise
from .simulation.closed_loop import simulate
from .simulation.plant import Plant
from .simulation.results import SimulationResult
from .simulation.trajectories import Circle, FixedPose, Motion, MotionSample, Sinusoid
from .states import BaseState, PlatformState

_moved.install()  # the flat layout's module paths, with a DeprecationWarning

__all__ = [
    "AssemblyModeError",
    "AssemblyModes",
    "BandLimitedNoise",
    "BaseState",
    "Circle",
    "ComputedTorque",
    "Controller",
    "ConvergenceError",
    "DesignError",
    "DynamicsResult",
    "FixedPose",
    "ForwardKinematicsResult",
    "HexapodDesign",
    "HexapodError",
    "HexapodModel",
    "IdealStabilization",
    "ImuSensors",
    "InputError",
    "InputTypeError",
    "InternalModel",
    "LegInterferenceError",
    "LegKinematics",
    "Measurement",
    "Motion",
    "MotionSample",
    "PDGains",
    "Plant",
    "PlatformState",
    "PredictiveSensors",
    "Reference",
    "RigidBody",
    "SimulationError",
    "SimulationResult",
    "SingularityError",
    "SingularityReport",
    "Sinusoid",
    "StabilizationTracking",
    "WorkspaceError",
    "WorkspaceReport",
    "assembly_modes",
    "base_jacobian",
    "build_model",
    "cardan_angles",
    "check_pose",
    "forward_dynamics",
    "forward_kinematics",
    "inverse_dynamics",
    "inverse_kinematics",
    "leg_lengths_and_jacobian",
    "leg_velocities",
    "load_design",
    "mass_matrix",
    "pd_gains",
    "platform_dynamics",
    "platform_jacobian",
    "rotation_matrix",
    "save_design",
    "simulate",
    "singularity_measures",
    "workspace_margins",
]
