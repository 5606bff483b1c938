"""Calibration of the snow model against measured tests, and the
model-discrepancy diagnosis (issue 11).

- :mod:`snowtire.calibration.data`: the measured-data folder format (a user
  contract: experiments.csv + observations.csv), its reader, writer, HDF5
  mirror and the noise estimate from replicates.
- :mod:`snowtire.calibration.fit`: least-squares calibration of the baseline
  Drucker-Prager parameters on lab tests (triaxial, oedometer, direct shear)
  with the material-point driver, and the parameters' uncertainty.

- :mod:`snowtire.calibration.diagnosis`: where the calibrated baseline
  disagrees with the data, which catalogued mechanism explains it, and the
  held-out gain of the extended model (docs/discrepancy.md).
- :mod:`snowtire.calibration.sph_triaxial`: the paper's SPH triaxial specimen
  (section 3.2), a confirmation of the material-point calibration.

docs/measured_data.md and docs/discrepancy.md describe them.
"""
from .data import (
    CURVES,
    LAB_TESTS,
    TEST_TYPES,
    Curve,
    Experiment,
    MeasuredData,
    MeasuredDataWarning,
    NoiseEstimate,
    load_measurements,
    replicate_noise,
    replicate_sets,
)
from .fit import BOUNDS, PARAMETERS, CalibrationResult, calibrate, predict
from .sph_triaxial import SPHTriaxialResult, loading_rate_check, run_sph_triaxial

__all__ = [
    "CURVES", "LAB_TESTS", "TEST_TYPES", "Curve", "Experiment", "MeasuredData",
    "MeasuredDataWarning", "NoiseEstimate", "load_measurements", "replicate_noise",
    "replicate_sets", "BOUNDS", "PARAMETERS", "CalibrationResult", "calibrate", "predict",
    "SPHTriaxialResult", "loading_rate_check", "run_sph_triaxial",
]
