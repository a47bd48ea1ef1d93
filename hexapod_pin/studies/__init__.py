"""The paper's two simulation studies (section 7), the ladder of realistic rungs, the frequency response, the envelope
screen,
and their command (``python -m hexapod_pin.studies``).

The names of the former module ``hexapod_pin.studies`` are importable from here as before.
"""

from .paper import (  # noqa: F401  (the former module's names)
    PAPER,
    SENSORS,
    StudyConfig,
    base_motion,
    plot_result,
    run_study,
    study_internal_model,
    study_metrics,
    study_sensors,
    write_outputs,
)
