"""A hexapod's data (the geometry and bodies of paper sections 3-4): the design dataclass, its bodies, the reference
design, design files, payloads.

The names of the former module ``hexapod_pin.design`` are importable from here as before.
"""

from .hexapod import (  # noqa: F401  (the former module's names)
    INERTIA_RTOL,
    MASS_RANGE,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_NAME_LENGTH,
    MIN_ANCHOR_DISTANCE,
    SCREW_LEAD_RANGE,
    HexapodDesign,
    RigidBody,
    box_inertia,
    check_name,
    cylinder_inertia,
    merge_bodies,
)
