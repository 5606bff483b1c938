"""Bad-input cases: the emulator route (snowtire.calibration.emulator).

No case runs a simulator: the emulators here are fitted to a small closed-form
design (a few milliseconds), and every bad argument is refused before a run.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from snowtire.calibration import Experiment, MeasuredData
from snowtire.calibration.data import Curve
from snowtire.calibration.emulator import (
    EmulatedFit,
    Emulator,
    EmulatorInput,
    RunTable,
    calibrate_emulated,
    diagnose_emulated,
    latin_hypercube,
    magic_formula_data,
    plate_runner,
    run_design,
    tire_runner,
)

from .case import Case

M = "snowtire.calibration.emulator."
INPUTS = [EmulatorInput("friction_angle", 16.0, 32.0, "parameter", "deg"),
          EmulatorInput("contact_friction", 0.2, 0.45, "parameter", "-"),
          EmulatorInput("slip_ratio", 0.03, 0.35, "covariate", "-"),
          EmulatorInput("load_N", 3400.0, 5600.0, "covariate", "N")]


@functools.lru_cache(maxsize=1)
def _em():
    X = latin_hypercube(INPUTS, 12, seed=0)
    mu = np.minimum(X[:, 1], 0.8 * np.tan(np.radians(X[:, 0]))) * (1 - np.exp(-X[:, 2] / 0.06))
    return Emulator(INPUTS, X, {"adhesion_coefficient": mu}, test_type="tire_traction",
                    fixed={"inflation_Pa": 0.25e6}, restarts=0)


def _data(load=4535.0, y=None):
    s = np.array([0.05, 0.1, 0.2])
    e = Experiment("W1", "tire_traction", 350.0, {"load_N": load, "inflation_Pa": 0.25e6,
                                                  "speed_m_s": 8.33, "snow_depth_m": 0.0375,
                                                  "tread": "radial"})
    return MeasuredData([e], {"W1": [Curve("slip_ratio", s, "adhesion_coefficient",
                                           np.array([0.15, 0.2, 0.22]) if y is None else y)]})


def _fit(**change):
    args = {"parameters": {"friction_angle": 22.0}, "standard_errors": {},
            "correlation": {}, "chi2_reduced": 1.0, "points": 3, "noise_source": "y_sigma",
            "emulator_sd_rms": {}, "residuals": np.zeros(3), "prediction": np.zeros(3),
            **change}
    return EmulatedFit(**args)


def _plate_data():
    e = Experiment("P1", "plate_sinkage", 300.0, {"plate_width_m": 0.1})
    return MeasuredData([e], {"P1": [Curve("sinkage_m", np.array([0.01, 0.02]), "pressure_Pa",
                                           np.array([1e4, 2e4]))]})


CASES = [
    # EmulatorInput
    Case("EmulatorInput-kind-unknown", M + "EmulatorInput",
         lambda: EmulatorInput("friction_angle", 10.0, 30.0, "knob"), ("kind", "knob")),
    Case("EmulatorInput-range-inverted", M + "EmulatorInput",
         lambda: EmulatorInput("friction_angle", 30.0, 10.0, "parameter"), ("high", "30.0")),
    Case("EmulatorInput-low-nan", M + "EmulatorInput",
         lambda: EmulatorInput("friction_angle", math.nan, 10.0, "parameter"),
         ("friction_angle.low",)),
    Case("EmulatorInput-parameter-unknown", M + "EmulatorInput",
         lambda: EmulatorInput("grain_size", 0.0, 1.0, "parameter"), ("grain_size",)),
    Case("EmulatorInput-covariate-unknown", M + "EmulatorInput",
         lambda: EmulatorInput("humidity", 0.0, 1.0, "covariate"), ("humidity",)),
    Case("EmulatorInput-mechanism-unknown", M + "EmulatorInput",
         lambda: EmulatorInput("magic.strength", 0.0, 1.0, "mechanism"), ("magic",)),
    Case("EmulatorInput-mechanism-not-at-zero", M + "EmulatorInput",
         lambda: EmulatorInput("interlocking.peak_friction_increase_deg", 2.0, 5.0,
                               "mechanism"), ("start at 0", "2.0")),
    Case("EmulatorInput-mechanism-shape", M + "EmulatorInput",
         lambda: EmulatorInput("interlocking.peak_plastic_strain", 0.0, 0.01, "mechanism"),
         ("peak_plastic_strain", "shape")),
    Case("EmulatorInput-mechanism-beyond-catalogue", M + "EmulatorInput",
         lambda: EmulatorInput("interlocking.peak_friction_increase_deg", 0.0, 50.0,
                               "mechanism"), ("50.0", "catalogue range")),
    Case("EmulatorInput.to_unit-nan", M + "EmulatorInput.to_unit",
         lambda: INPUTS[0].to_unit(math.nan), ("friction_angle",)),
    Case("EmulatorInput.from_unit-text", M + "EmulatorInput.from_unit",
         lambda: INPUTS[0].from_unit("half"), ("friction_angle", "half")),
    # latin_hypercube
    Case("latin_hypercube-n-one", M + "latin_hypercube",
         lambda: latin_hypercube(INPUTS, 1), ("n", "1")),
    Case("latin_hypercube-inputs-not-inputs", M + "latin_hypercube",
         lambda: latin_hypercube(["friction_angle"], 10), ("inputs", "friction_angle")),
    Case("latin_hypercube-duplicate-names", M + "latin_hypercube",
         lambda: latin_hypercube([INPUTS[0], INPUTS[0]], 10), ("duplicate", "friction_angle")),
    Case("latin_hypercube-baseline_fraction-one", M + "latin_hypercube",
         lambda: latin_hypercube(INPUTS, 10, baseline_fraction=1.0),
         ("baseline_fraction", "1.0")),
    Case("latin_hypercube-seed-negative", M + "latin_hypercube",
         lambda: latin_hypercube(INPUTS, 10, seed=-1), ("seed", "-1")),
    # Emulator
    Case("Emulator-too-few-runs", M + "Emulator",
         lambda: Emulator(INPUTS, latin_hypercube(INPUTS, 12)[:4],
                          {"adhesion_coefficient": np.zeros(4)}, test_type="tire_traction"),
         ("at least 6", "4")),
    Case("Emulator-X-shape", M + "Emulator",
         lambda: Emulator(INPUTS, np.zeros((10, 3)), {"adhesion_coefficient": np.zeros(10)},
                          test_type="tire_traction"), ("X", "(10, 3)")),
    Case("Emulator-X-outside", M + "Emulator",
         lambda: Emulator(INPUTS, np.vstack([latin_hypercube(INPUTS, 9), [[40, 0.3, 0.1, 4e3]]]),
                          {"adhesion_coefficient": np.zeros(10)}, test_type="tire_traction"),
         ("friction_angle", "40.0")),
    Case("Emulator-test_type", M + "Emulator",
         lambda: Emulator(INPUTS, latin_hypercube(INPUTS, 10),
                          {"adhesion_coefficient": np.zeros(10)}, test_type="triaxial"),
         ("test_type", "triaxial")),
    Case("Emulator-output-name", M + "Emulator",
         lambda: Emulator(INPUTS, latin_hypercube(INPUTS, 10), {"pressure_Pa": np.zeros(10)},
                          test_type="tire_traction"), ("pressure_Pa",)),
    Case("Emulator-output-nan", M + "Emulator",
         lambda: Emulator(INPUTS, latin_hypercube(INPUTS, 10),
                          {"adhesion_coefficient": np.full(10, math.nan)},
                          test_type="tire_traction"), ("adhesion_coefficient",)),
    Case("Emulator-se-negative", M + "Emulator",
         lambda: Emulator(INPUTS, latin_hypercube(INPUTS, 10),
                          {"adhesion_coefficient": np.zeros(10)},
                          {"adhesion_coefficient": np.full(10, -1.0)},
                          test_type="tire_traction"), ("output_se", "-1.0")),
    Case("Emulator-without-x-covariate", M + "Emulator",
         lambda: Emulator(INPUTS[:2] + INPUTS[3:], latin_hypercube(INPUTS[:2] + INPUTS[3:], 10),
                          {"adhesion_coefficient": np.zeros(10)}, test_type="tire_traction"),
         ("slip_ratio",)),
    Case("Emulator.of_kind-unknown", M + "Emulator.of_kind",
         lambda: _em().of_kind("knob"), ("kind", "knob")),
    Case("Emulator.hyperparameters-unknown", M + "Emulator.hyperparameters",
         lambda: _em().hyperparameters("sinkage_m"), ("y_name", "sinkage_m")),
    Case("Emulator.check_inside-outside", M + "Emulator.check_inside",
         lambda: _em().check_inside([[24.0, 0.3, 0.9, 4e3]]), ("slip_ratio", "0.9")),
    Case("Emulator.predict-columns", M + "Emulator.predict",
         lambda: _em().predict(np.zeros((2, 3)), "adhesion_coefficient"), ("columns", "(2, 3)")),
    Case("Emulator.predict-nan", M + "Emulator.predict",
         lambda: _em().predict([[math.nan, 0.3, 0.1, 4e3]], "adhesion_coefficient"), ("X",)),
    Case("Emulator.predict-outside", M + "Emulator.predict",
         lambda: _em().predict([[24.0, 0.3, 0.1, 9e3]], "adhesion_coefficient"),
         ("load_N", "9000.0")),
    Case("Emulator.leave_one_out-unknown", M + "Emulator.leave_one_out",
         lambda: _em().leave_one_out(3), ("y_name", "3")),
    Case("Emulator.save-folder", M + "Emulator.save",
         lambda: _em().save(12), ("path", "12")),
    Case("Emulator.from_dict-missing", M + "Emulator.from_dict",
         lambda: Emulator.from_dict({"inputs": []}), ("X",)),
    Case("Emulator.from_dict-inputs", M + "Emulator.from_dict",
         lambda: Emulator.from_dict({"inputs": "all", "X": [], "outputs": {},
                                     "test_type": "tire_traction"}), ("inputs", "all")),
    Case("Emulator.load-not-json", M + "Emulator.load",
         lambda: Emulator.load(__file__), ("cannot be read as JSON",)),
    # EmulatedFit
    Case("EmulatedFit-parameters", M + "EmulatedFit",
         lambda: _fit(parameters=[22.0]), ("parameters", "22.0")),
    Case("EmulatedFit-residuals-shape", M + "EmulatedFit",
         lambda: _fit(residuals=np.zeros(2)), ("residuals",)),
    Case("EmulatedFit-chi2-infinite", M + "EmulatedFit",
         lambda: _fit(chi2_reduced=math.inf), ("chi2_reduced",)),
    # runners and the design run
    Case("tire_runner-base", M + "tire_runner",
         lambda: tire_runner({"load": 4535}), ("base", "load")),
    Case("tire_runner-unknown-field", M + "tire_runner",
         lambda: tire_runner(wheels=4), ("wheels",)),
    Case("tire_runner-bad-load", M + "tire_runner",
         lambda: tire_runner(load=-1.0), ("load", "-1.0")),
    Case("tire_runner-shapes", M + "tire_runner",
         lambda: tire_runner(shapes={"interlocking": {"peak_plastic_strain": 2.0}}),
         ("peak_plastic_strain", "2.0")),
    Case("plate_runner-sinkages", M + "plate_runner",
         lambda: plate_runner([0.01, -0.02]), ("sinkages",)),
    Case("plate_runner-shapes", M + "plate_runner",
         lambda: plate_runner([0.01], shapes={"magic": {}}), ("magic",)),
    Case("run_design-runner", M + "run_design",
         lambda: run_design("drive", INPUTS, latin_hypercube(INPUTS, 8),
                            test_type="tire_traction"), ("runner", "drive")),
    Case("run_design-X-shape", M + "run_design",
         lambda: run_design(lambda v: ({}, {}), INPUTS, np.zeros((3, 2)),
                            test_type="tire_traction"), ("X", "(3, 2)")),
    Case("run_design-test_type", M + "run_design",
         lambda: run_design(lambda v: ({}, {}), INPUTS, latin_hypercube(INPUTS, 8),
                            test_type="oedometer"), ("test_type", "oedometer")),
    # stored runs and the B4 data set
    Case("RunTable-values-empty", M + "RunTable",
         lambda: RunTable({}, [{"slip_ratio": 0.1}], {"adhesion_coefficient": [0.2]}, None),
         ("values",)),
    Case("RunTable-outputs-shape", M + "RunTable",
         lambda: RunTable({"friction_angle": 22.0}, [{"slip_ratio": 0.1}],
                          {"adhesion_coefficient": [0.2, 0.3]}, None),
         ("adhesion_coefficient",)),
    Case("RunTable-y_name", M + "RunTable",
         lambda: RunTable({"friction_angle": 22.0}, [{"slip_ratio": 0.1}],
                          {"adhesion_coefficient": [0.2], "sinkage_m": [0.04]}, None,
                          y_name="torque"), ("y_name", "torque")),
    Case("RunTable.run-runner", M + "RunTable.run",
         lambda: RunTable.run("drive", {"friction_angle": 22.0}, [{"slip_ratio": 0.1}]),
         ("runner", "drive")),
    Case("RunTable.save-path", M + "RunTable.save",
         lambda: RunTable({"friction_angle": 22.0}, [{"slip_ratio": 0.1}],
                          {"adhesion_coefficient": [0.2]}, None).save(3.5), ("path", "3.5")),
    Case("RunTable.load-not-json", M + "RunTable.load",
         lambda: RunTable.load(__file__), ("cannot be read as JSON",)),
    Case("magic_formula_data-sigma", M + "magic_formula_data",
         lambda: magic_formula_data(sigma=0.0), ("sigma", "0.0")),
    Case("magic_formula_data-replicates", M + "magic_formula_data",
         lambda: magic_formula_data(replicates=0), ("replicates", "0")),
    Case("magic_formula_data-slips-nan", M + "magic_formula_data",
         lambda: magic_formula_data(slips=[0.1, math.nan]), ("slips",)),
    # fits and diagnoses through an emulator
    Case("calibrate_emulated-emulator", M + "calibrate_emulated",
         lambda: calibrate_emulated(_data(), "em.json"), ("emulator", "em.json")),
    Case("calibrate_emulated-no-such-tests", M + "calibrate_emulated",
         lambda: calibrate_emulated(_plate_data(), _em()), ("tire_traction",)),
    Case("calibrate_emulated-load-outside", M + "calibrate_emulated",
         lambda: calibrate_emulated(_data(load=8000.0), _em()), ("load_N", "8000.0")),
    Case("calibrate_emulated-fixed-unknown", M + "calibrate_emulated",
         lambda: calibrate_emulated(_data(), _em(), fixed_values={"grain": 1.0}), ("grain",)),
    Case("diagnose_emulated-holdout", M + "diagnose_emulated",
         lambda: diagnose_emulated(_data(), _em(), holdout="colour"), ("holdout", "colour")),
    Case("diagnose_emulated-config", M + "diagnose_emulated",
         lambda: diagnose_emulated(_data(), _em(), config={"fdr": 0.1}), ("config", "fdr")),
    Case("diagnose_emulated-resolution_check", M + "diagnose_emulated",
         lambda: diagnose_emulated(_data(), _em(), resolution_check="fine"),
         ("resolution_check", "fine")),
]
