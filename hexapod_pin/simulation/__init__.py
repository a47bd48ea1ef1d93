"""Motions, the constrained forward-dynamics plant, the closed loop, its batch and its results (paper section 7).

- :mod:`.trajectories`: the base motions and references (``Motion`` and its kinds); :mod:`.base_noise`: the
  band-limited base noise of study 1;
- :mod:`.plant`: the plant, constrained forward dynamics of the open tree with its loop closures;
  :mod:`.reduced_dynamics`: its default (reduced) formulation;
- :mod:`.closed_loop`: :func:`simulate`, the controller, the sensors and a reference around the plant;
- :mod:`.results`: the recorded run; :mod:`.result_io`: its files; :mod:`.batch`: many cases in lockstep.

The names of the former module ``hexapod_pin.simulation`` are importable from here as before.
"""

from .closed_loop import MAX_DELAY_SAMPLES, simulate  # noqa: F401  (the former module's names)
from .plant import BAUMGARTE_OMEGA, FORMULATIONS, MAX_BAUMGARTE_STEP, MAX_SAMPLES, Plant  # noqa: F401
from .results import SimulationResult  # noqa: F401
