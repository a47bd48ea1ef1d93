"""Per-sample cost of the sensor models: ``ImuSensors`` (rung 4), the rig's readings alone, and
``EstimatorSensors`` (readings + one estimator step + the one-sample prediction, rung 4e).

    python scripts/estimation_step_cost.py [--samples 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hexapod_pin.control.controllers import Measurement
from hexapod_pin.control.sensors import ImuSensors
from hexapod_pin.design.hexapod import HexapodDesign
from hexapod_pin.estimation import EstimatorSensors
from hexapod_pin.simulation.base_noise import BandLimitedNoise


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=2000)
    n = ap.parse_args().samples
    design = HexapodDesign.default()
    t = np.arange(n + 20) / 1000.0
    s = BandLimitedNoise([3, 4], 0.076, duration=max(1.0, t[-1]), seed=3).sample(t)
    home = np.asarray(design.home_pose, dtype=float)
    ms = [Measurement(t[k], home, np.zeros(6), s.pose[k], s.twist[k], s.acceleration[k]) for k in range(len(t))]
    est = EstimatorSensors(design, 1000.0, seed=1, ahead=1)
    models = {"ImuSensors (rung 4)": ImuSensors(1000.0), "RigSensors (readings only)": est.rig,
              "EstimatorSensors (rung 4e)": est}  # fmt: skip
    for f in models.values():
        for m in ms[:20]:  # compile and start
            f(m)
    for name, f in models.items():
        t0 = time.perf_counter()
        for m in ms[20:]:
            f(m)
        print(f"{name:28s} {(time.perf_counter() - t0) / n * 1e6:8.1f} us per sample")


if __name__ == "__main__":
    main()
