"""Bad-input cases: the mechanism catalogue and the discrepancy diagnosis."""
from __future__ import annotations

import atexit
import shutil
import tempfile

import snowtire as st
from snowtire.calibration.diagnosis import Diagnosis, DiagnosisConfig, diagnose, write_diagnosis
from snowtire.mechanisms import CATALOGUE, Mechanisms, MechanismSpec, Parameter

from .case import Case

M = "snowtire.mechanisms."
G = "snowtire.calibration.diagnosis."


def _tmp():
    d = tempfile.mkdtemp(prefix="snowtire_diagnosis_case_")
    atexit.register(shutil.rmtree, d, ignore_errors=True)
    return d


def _param(**change):
    args = {"name": "x", "field": "rate_coefficient", "unit": "-", "default": 0.0,
            "bounds": (0.0, 1.0), "role": "effect", **change}
    return Parameter(**args)


def _diag(**change):
    args = {"outcome": "no_discrepancy", "causes": [], "baseline": {}, "extended": {},
            "heldout": {}, "mechanisms": {}, "ambiguous": None, "gof": {}, "noise": {},
            "detectable": {}, "info": {}, **change}
    return Diagnosis(**args)


CASES = [
    Case("Mechanisms-unknown-name", M + "Mechanisms", lambda: Mechanisms({"grain_magic": {}}),
         ("grain_magic", "densification")),
    Case("Mechanisms-not-a-mapping", M + "Mechanisms", lambda: Mechanisms(["rate_dependence"]),
         ("mechanisms", "rate_dependence")),
    Case("Mechanisms-unknown-parameter", M + "Mechanisms",
         lambda: Mechanisms({"rate_dependence": {"exponent": 0.1}}),
         ("exponent", "rate_coefficient")),
    Case("Mechanisms-out-of-range", M + "Mechanisms",
         lambda: Mechanisms({"interlocking": {"peak_friction_increase_deg": 40.0}}),
         ("peak_friction_increase_deg", "40.0", "15.0")),
    Case("Mechanisms-nan", M + "Mechanisms",
         lambda: Mechanisms({"temperature": {"modulus_temperature_coefficient_1_K": float("nan")}}),
         ("modulus_temperature_coefficient_1_K", "nan")),
    Case("Mechanisms-string-value", M + "Mechanisms",
         lambda: Mechanisms({"curved_envelope": {"envelope_curvature": "0.2"}}),
         ("envelope_curvature", "0.2")),
    Case("SnowMaterial-mechanisms-bad", "snowtire.materials.SnowMaterial",
         lambda: st.SnowMaterial(mechanisms={"densification": {"max_compaction": -0.1}}),
         ("max_compaction", "-0.1")),
    Case("densifying_snow-below-density", "snowtire.materials.densifying_snow",
         lambda: st.densifying_snow(300.0), ("final_density", "300")),
    Case("densifying_snow-nan", "snowtire.materials.densifying_snow",
         lambda: st.densifying_snow(float("nan")), ("final_density", "nan")),
    Case("densifying_snow-pressure-negative", "snowtire.materials.densifying_snow",
         lambda: st.densifying_snow(500.0, -1.0), ("compaction_pressure", "-1.0")),
    Case("densifying_snow-beyond-the-cap", "snowtire.materials.densifying_snow",
         lambda: st.densifying_snow(900.0), ("max_compaction", "0.94")),
    Case("SnowMaterial-temperature-positive", "snowtire.materials.SnowMaterial",
         lambda: st.SnowMaterial(temperature=5.0), ("temperature", "5.0")),
    Case("SnowMaterial-model-extended-false", "snowtire.materials.SnowMaterial.model",
         lambda: st.SnowMaterial(mechanisms={"rate_dependence": {"rate_coefficient": 0.1}})
         .model(3, extended=False), ("extended=False", "rate_dependence")),
    Case("Parameter-bad-role", M + "Parameter", lambda: _param(role="knob"), ("role", "knob")),
    Case("Parameter-bounds-reversed", M + "Parameter", lambda: _param(bounds=(1.0, 0.0)),
         ("bounds", "(1.0, 0.0)")),
    Case("Parameter-default-outside", M + "Parameter", lambda: _param(default=2.0),
         ("default", "2.0")),
    Case("Parameter.to_model-nan", M + "Parameter.to_model",
         lambda: CATALOGUE["interlocking"].parameters[0].to_model(float("nan")),
         ("peak_friction_increase_deg", "nan")),
    Case("MechanismSpec-no-effect", M + "MechanismSpec",
         lambda: MechanismSpec("m", (_param(role="shape"),), "density_kg_m3", "", ""),
         ("effect parameter", "'m'")),
    Case("MechanismSpec-parameters-not-tuple", M + "MechanismSpec",
         lambda: MechanismSpec("m", [1, 2], "density_kg_m3", "", ""), ("parameters", "[1, 2]")),
    Case("MechanismSpec.parameter-unknown", M + "MechanismSpec.parameter",
         lambda: CATALOGUE["densification"].parameter("lambda"), ("lambda", "max_compaction")),
    Case("DiagnosisConfig-fdr-above-1", G + "DiagnosisConfig",
         lambda: DiagnosisConfig(fdr=1.5), ("fdr", "1.5")),
    Case("DiagnosisConfig-unknown-mechanism", G + "DiagnosisConfig",
         lambda: DiagnosisConfig(mechanisms=("grain_magic",)), ("grain_magic",)),
    Case("DiagnosisConfig-max-causes-fraction", G + "DiagnosisConfig",
         lambda: DiagnosisConfig(max_causes=1.5), ("max_causes", "1.5")),
    Case("diagnose-missing-folder", G + "diagnose",
         lambda: diagnose("/nonexistent/snowtire-data"), ("/nonexistent/snowtire-data",)),
    Case("diagnose-unknown-option", G + "diagnose",
         lambda: diagnose(_tmp(), tolerance=3), ("tolerance",)),
    Case("diagnose-bad-config", G + "diagnose",
         lambda: diagnose(_tmp(), config={"fdr": 0.1}), ("config", "DiagnosisConfig")),
    Case("Diagnosis-bad-outcome", G + "Diagnosis", lambda: _diag(outcome="maybe"),
         ("outcome", "maybe")),
    Case("Diagnosis-unknown-cause", G + "Diagnosis", lambda: _diag(causes=["grain_magic"]),
         ("causes", "grain_magic")),
    Case("write_diagnosis-not-a-diagnosis", G + "write_diagnosis",
         lambda: write_diagnosis({"outcome": "no_discrepancy"}, _tmp()),
         ("diag", "Diagnosis")),
]
