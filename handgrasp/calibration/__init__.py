"""Calibration of the robot's unpublished inputs (its posture and fingertip contacts).

* :mod:`~handgrasp.calibration.targets` — the targets, held-out set and objective, fixed in
  ``data/calibration_targets.csv`` before any fit;
* :mod:`~handgrasp.calibration.evaluate` — the calibration set's numbers at given inputs, on one
  fixed sample of random designs;
* :mod:`~handgrasp.calibration.fit` — ``handgrasp calibrate``: a differential evolution over the free
  inputs (cached, resumable), its identifiability profiles, and the calibrated scenario file.
"""

from .evaluate import Sample, calibration_numbers, draw_sample
from .targets import FORMULA, RESIDUALS, Spec, Target, calibration_set, objective, residuals, spec, targets

__all__ = ["Target", "Spec", "FORMULA", "RESIDUALS", "targets", "calibration_set", "spec", "residuals",
           "objective", "Sample", "draw_sample", "calibration_numbers"]
