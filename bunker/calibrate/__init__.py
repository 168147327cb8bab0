"""Calibration: fit model parameters to measurements of one's own robot and field (docs/calibration.md).

:func:`calibrate` (CLI ``bunker calibrate``) fits parameter paths (``terrain.soils.sandy_loam.kphi``)
of one or several experiments jointly, with the reduced or the full model (or the reduced model first),
by least squares on residuals weighted so that the figure of merit is the TIC of eq. 6, and writes
``fitted.yaml`` (an override file for ``bunker simulate --set-file``), ``calibration.json`` and a
figure.
"""

from bunker.calibrate.api import MODELS, CalibrationResult, calibrate
from bunker.calibrate.fit import FD_STEP, FIT_REDUCED_OVERRIDES, CalibrationError
from bunker.calibrate.measured import Measurement, load_measurement
from bunker.calibrate.parameters import LINEAR_RANGES, FitParameter, parse_bounds

__all__ = [
    "FD_STEP",
    "FIT_REDUCED_OVERRIDES",
    "LINEAR_RANGES",
    "MODELS",
    "CalibrationError",
    "CalibrationResult",
    "FitParameter",
    "Measurement",
    "calibrate",
    "load_measurement",
    "parse_bounds",
]
