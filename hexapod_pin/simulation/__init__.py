"""Motions, the constrained forward-dynamics plant, the closed loop, its batch and its results (paper section 7).

The names of the former module ``hexapod_pin.simulation`` are importable from here as before.
"""

from .closed_loop import (  # noqa: F401  (the former module's names)
    BAUMGARTE_OMEGA,
    FORMULATIONS,
    MAX_BAUMGARTE_STEP,
    MAX_DELAY_SAMPLES,
    MAX_SAMPLES,
    Plant,
    SimulationResult,
    simulate,
)
