"""The Pinocchio model with its loop closures (paper section 4), its MuJoCo counterpart and coal's clearance check.

- :mod:`.tree`: the open tree and its three spindle variants; the mass-matrix pattern;
- :mod:`.hexapod_model`: :class:`HexapodModel`, the tree with its six closures and the tree state;
- :mod:`.constrained_dynamics`: the closures' KKT system; :mod:`.sample_state`: one state at a time, compiled;
- :mod:`.arrays`: checked input arrays; :mod:`.mjcf`: the MuJoCo model; :mod:`.collision`: coal's clearances.

The names of the former module ``hexapod_pin.model`` are importable from here as before.
"""

from .hexapod_model import QUATERNION_TOLERANCE, HexapodModel, TreeState, build_model  # noqa: F401
from .sample_state import SampleState  # noqa: F401  (the former module's names)
from .tree import CRBA_CONVENTIONS, SPINDLE_VARIANTS, mass_matrix_pattern  # noqa: F401
