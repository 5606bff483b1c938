"""Bad-input cases: measured data and calibration (snowtire.calibration.*).

Valid objects are built inside each case (one small triaxial experiment);
files go only under a fresh ``tempfile.mkdtemp()`` folder.  No case runs a fit:
each bad argument is refused before the first driver call.
"""
from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

import numpy as np

import snowtire as st
from snowtire.calibration import (
    CalibrationResult,
    Curve,
    Experiment,
    MeasuredData,
    NoiseEstimate,
    calibrate,
    load_measurements,
    predict,
    replicate_noise,
    replicate_sets,
)

from .case import Case

D = "snowtire.calibration.data."
F = "snowtire.calibration.fit."


def _tmp() -> Path:
    d = tempfile.mkdtemp(prefix="snowtire_calibration_case_")
    atexit.register(shutil.rmtree, d, ignore_errors=True)
    return Path(d)


def _exp(**change):
    args = {"experiment_id": "T1", "test_type": "triaxial", "density_kg_m3": 350.0,
            "conditions": {"confining_pressure_Pa": 20e3}, **change}
    return Experiment(**args)


def _curve(**change):
    args = {"x_name": "axial_strain", "x": [0.01, 0.02, 0.03], "y_name": "deviatoric_stress_Pa",
            "y": [1e4, 2e4, 2.2e4], **change}
    return Curve(**args)


def _data():
    return MeasuredData([_exp()], {"T1": [_curve()]})


def _plate_only():
    e = Experiment("P1", "plate_sinkage", 300.0, {"plate_width_m": 0.2})
    return MeasuredData([e], {"P1": [Curve("sinkage_m", [0.01, 0.02], "pressure_Pa",
                                           [1e4, 2e4])]})


def _result(**change):
    args = {"parameters": {"youngs_modulus": 5e6, "poisson_ratio": 0.2, "friction_angle": 22.0,
                           "cohesion": 1.5e3, "dilatancy_angle": 0.0},
            "standard_errors": {}, "free": ("friction_angle", "cohesion"),
            "covariance": np.eye(2), "correlation": np.eye(2), "chi2": 1.0, "dof": 1,
            "chi2_reduced": 1.0, **change}
    return CalibrationResult(**args)


def _folder_with(exp_text, obs_text="experiment_id,x_name,x,y_name,y\n"):
    d = _tmp()
    (d / "experiments.csv").write_text(exp_text)
    (d / "observations.csv").write_text(obs_text)
    return d


def _bad_csv():
    d = _folder_with("experiment_id,test_type,density_kg_m3,confining_pressure_Pa\n"
                     "T1,triaxial,350,twenty\n")
    return load_measurements(d)


def _hdf5_not_ours():
    import h5py
    p = _tmp() / "other.h5"
    with h5py.File(p, "w") as f:
        f.attrs["format"] = "something else"
    return MeasuredData.from_hdf5(p)


CASES = [
    # Curve
    Case("Curve-x-nan", D + "Curve", lambda: _curve(x=[0.01, float("nan"), 0.03]),
         ("x", "nan")),
    Case("Curve-x_name-unknown", D + "Curve", lambda: _curve(x_name="strain"),
         ("x_name", "'strain'")),
    Case("Curve-y-length", D + "Curve", lambda: _curve(y=[1.0, 2.0]), ("y", "(2,)")),
    Case("Curve-y_sigma-negative", D + "Curve", lambda: _curve(y_sigma=[1.0, -2.0, 1.0]),
         ("y_sigma", "-2.0")),
    # Experiment
    Case("Experiment-test_type-unknown", D + "Experiment", lambda: _exp(test_type="triax"),
         ("test_type", "'triax'")),
    Case("Experiment-conditions-required-missing", D + "Experiment",
         lambda: _exp(conditions={}), ("confining_pressure_Pa", "triaxial")),
    Case("Experiment-conditions-not-applicable", D + "Experiment",
         lambda: _exp(conditions={"confining_pressure_Pa": 1e4, "load_N": 10.0}),
         ("load_N", "triaxial")),
    Case("Experiment-density-string", D + "Experiment", lambda: _exp(density_kg_m3="350"),
         ("density_kg_m3", "'350'")),
    Case("Experiment-tread-unknown", D + "Experiment",
         lambda: Experiment("W", "tire_traction", 300.0,
                            {"load_N": 4535.0, "inflation_Pa": 2.5e5, "speed_m_s": 8.33,
                             "snow_depth_m": 0.0375, "tread": "knobbly"}),
         ("tread", "'knobbly'")),
    Case("Experiment.condition-name-unknown", D + "Experiment.condition",
         lambda: _exp().condition("pressure"), ("name", "'pressure'")),
    # MeasuredData
    Case("MeasuredData-experiments-string", D + "MeasuredData",
         lambda: MeasuredData("T1", {}), ("experiments", "'T1'")),
    Case("MeasuredData-observations-unknown-id", D + "MeasuredData",
         lambda: MeasuredData([_exp()], {"T9": [_curve()]}), ("experiment_id", "'T9'")),
    Case("MeasuredData-curve-of-another-test", D + "MeasuredData",
         lambda: MeasuredData([_exp()], {"T1": [_curve(y_name="axial_stress_Pa")]}),
         ("axial_stress_Pa", "triaxial")),
    Case("MeasuredData-duplicate-id", D + "MeasuredData",
         lambda: MeasuredData([_exp(), _exp()], {}), ("duplicate", "'T1'")),
    Case("MeasuredData.curves-unknown-id", D + "MeasuredData.curves",
         lambda: _data().curves("T9"), ("experiment_id", "'T9'")),
    Case("MeasuredData.select-test_types-string", D + "MeasuredData.select",
         lambda: _data().select(test_types="triaxial"), ("test_types", "'triaxial'")),
    Case("MeasuredData.select-unknown-group", D + "MeasuredData.select",
         lambda: _data().select(groups=["day9"]), ("groups", "'day9'")),
    Case("MeasuredData.save-folder-number", D + "MeasuredData.save",
         lambda: _data().save(42), ("folder", "42")),
    Case("MeasuredData.to_hdf5-path-none", D + "MeasuredData.to_hdf5",
         lambda: _data().to_hdf5(None), ("path", "None")),
    Case("MeasuredData.from_hdf5-missing", D + "MeasuredData.from_hdf5",
         lambda: MeasuredData.from_hdf5("/nonexistent/m.h5"), ("path", "/nonexistent/m.h5")),
    Case("MeasuredData.from_hdf5-other-format", D + "MeasuredData.from_hdf5",
         _hdf5_not_ours, ("other.h5", "format")),
    # NoiseEstimate
    Case("NoiseEstimate-sigma-negative", D + "NoiseEstimate",
         lambda: NoiseEstimate("triaxial", "volumetric_strain", ("a", "b"), -1.0, 3, 3),
         ("sigma", "-1.0")),
    Case("NoiseEstimate-y_name-other-test", D + "NoiseEstimate",
         lambda: NoiseEstimate("triaxial", "pressure_Pa", ("a", "b"), 1.0, 3, 3),
         ("y_name", "'pressure_Pa'")),
    # load_measurements
    Case("load_measurements-folder-missing", D + "load_measurements",
         lambda: load_measurements("/nonexistent/folder"), ("folder", "/nonexistent/folder")),
    Case("load_measurements-non-numeric-cell", D + "load_measurements", _bad_csv,
         ("experiments.csv", "data row 1", "'confining_pressure_Pa'", "'twenty'")),
    Case("load_measurements-folder-number", D + "load_measurements",
         lambda: load_measurements(3.5), ("folder", "3.5")),
    # replicate_sets / replicate_noise
    Case("replicate_sets-rtol-string", D + "replicate_sets",
         lambda: replicate_sets(_data(), rtol="0.01"), ("rtol", "'0.01'")),
    Case("replicate_sets-data-list", D + "replicate_sets",
         lambda: replicate_sets([1, 2]), ("data", "[1, 2]")),
    Case("replicate_noise-rtol-negative", D + "replicate_noise",
         lambda: replicate_noise(_data(), rtol=-1.0), ("rtol", "-1.0")),
    Case("replicate_noise-data-string", D + "replicate_noise",
         lambda: replicate_noise("data"), ("data", "'data'")),
    # CalibrationResult
    Case("CalibrationResult-parameters-incomplete", F + "CalibrationResult",
         lambda: _result(parameters={"cohesion": 1.0}), ("parameters", "cohesion")),
    Case("CalibrationResult-covariance-shape", F + "CalibrationResult",
         lambda: _result(covariance=np.eye(3)), ("covariance", "(3, 3)")),
    Case("CalibrationResult.correlation_of-unknown", F + "CalibrationResult.correlation_of",
         lambda: _result().correlation_of("friction_angle", "E"), ("b", "'E'")),
    # predict
    Case("predict-material-string", F + "predict", lambda: predict("snow", _data()),
         ("material", "'snow'")),
    Case("predict-max_increment-zero", F + "predict",
         lambda: predict(st.SnowMaterial(), _data(), max_increment=0.0),
         ("max_increment", "0.0")),
    Case("predict-plate-only", F + "predict", lambda: predict(st.SnowMaterial(), _plate_only()),
         ("plate_sinkage/tire_traction", "emulator route")),
    # calibrate
    Case("calibrate-data-string", F + "calibrate", lambda: calibrate("data"),
         ("data", "'data'")),
    Case("calibrate-plate-only", F + "calibrate", lambda: calibrate(_plate_only()),
         ("plate_sinkage/tire_traction calibration needs the emulator route",)),
    Case("calibrate-fixed-unknown-name", F + "calibrate",
         lambda: calibrate(_data(), fixed={"E": 1e7}), ("fixed", "'E'")),
    Case("calibrate-fixed-out-of-range", F + "calibrate",
         lambda: calibrate(_data(), fixed={"cohesion": -1.0}), ("fixed['cohesion']", "-1.0")),
    Case("calibrate-fixed-string", F + "calibrate",
         lambda: calibrate(_data(), fixed="cohesion"), ("fixed", "'cohesion'")),
    Case("calibrate-starts-string", F + "calibrate",
         lambda: calibrate(_data(), starts="centre"), ("starts", "'centre'")),
    Case("calibrate-starts-out-of-range", F + "calibrate",
         lambda: calibrate(_data(), starts=[{"friction_angle": 70.0}]),
         ("starts[0]['friction_angle']", "70.0")),
    Case("calibrate-absolute_sigma-string", F + "calibrate",
         lambda: calibrate(_data(), absolute_sigma="yes"), ("absolute_sigma", "'yes'")),
    Case("calibrate-material-dict", F + "calibrate",
         lambda: calibrate(_data(), material={"density": 300}), ("material", "density")),
    Case("calibrate-max_nfev-fraction", F + "calibrate",
         lambda: calibrate(_data(), max_nfev=2.5), ("max_nfev", "2.5")),
    Case("calibrate-too-few-points", F + "calibrate",
         lambda: calibrate(_data()), ("3 points", "5 free parameters")),
    Case("calibrate-axial-strain-negative", F + "calibrate",
         lambda: calibrate(MeasuredData([_exp()], {"T1": [_curve(x=[-0.01, 0.01, 0.02])]}),
                           fixed=["poisson_ratio", "dilatancy_angle", "youngs_modulus"]),
         ("axial_strain", "-0.01", "'T1'")),
]
