"""The Pinocchio model with its loop closures (paper section 4), its MuJoCo counterpart and coal's clearance check.

The names of the former module ``hexapod_pin.model`` are importable from here as before.
"""

from .hexapod_model import (  # noqa: F401  (the former module's names)
    CRBA_CONVENTIONS,
    QUATERNION_TOLERANCE,
    SPINDLE_VARIANTS,
    HexapodModel,
    SampleState,
    TreeState,
    build_model,
    mass_matrix_pattern,
)
