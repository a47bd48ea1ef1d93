"""M, G, g in platform coordinates and the eq. (2) feedforward (paper section 4), the hand Newton-Euler oracle and the
1-DOF isolation example.

The names of the former module ``hexapod_pin.dynamics`` are importable from here as before.
"""

from .platform import forward_dynamics, inverse_dynamics, mass_matrix, platform_dynamics  # noqa: F401
from .result import DynamicsResult  # noqa: F401
from .sample_dynamics import SampleDynamics  # noqa: F401  (the former module's names)
