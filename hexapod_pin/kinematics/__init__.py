"""Geometry from the design alone (paper section 3): inverse kinematics and J_p, Newton forward kinematics, every
assembly mode, the workspace, singularities and leg interference.

The names of the former module ``hexapod_pin.kinematics`` are importable from here as before.
"""

from .inverse import (  # noqa: F401  (the former module's names)
    LegKinematics,
    base_jacobian,
    base_points,
    check_pose_array,
    inverse_kinematics,
    leg_lengths,
    leg_lengths_and_jacobian,
    leg_velocities,
    legs_kernel,
    platform_jacobian,
    refuse_zero_length,
    scaled_jacobian,
    twist_from_pose_rate,
)
