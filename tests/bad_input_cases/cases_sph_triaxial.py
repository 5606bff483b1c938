"""Bad-input cases: the SPH triaxial specimen (snowtire.calibration.sph_triaxial).

No case runs a simulation: every bad argument is refused before the specimen
is built (run_sph_triaxial checks all its inputs first).  The result's methods
are exercised on a small hand-made SPHTriaxialResult.
"""
from __future__ import annotations

import numpy as np

import snowtire as st
from snowtire.calibration.sph_triaxial import (
    SPHTriaxialResult,
    loading_rate_check,
    run_sph_triaxial,
)

from .case import Case

M = "snowtire.calibration.sph_triaxial."
MAT = st.SnowMaterial()


def _run(**change):
    args = {"material": MAT, "confining_pressure": 30e3, "axial_strain": 0.01, **change}
    return run_sph_triaxial(**args)


def _result(**change):
    e = np.linspace(0.0, 0.01, 11)
    q = 5e6 * np.minimum(e, 0.008)
    args = {"axial_strain": e, "deviator": q, "axial_stress": 3e4 + q,
            "bottom_axial_stress": 3e4 + q, "lateral_stress": np.full(11, 3e4),
            "middle_axial_stress": 3e4 + q, "volumetric_strain": 0.6 * e,
            "particle_volumetric_strain": 0.6 * e, "time": e, "kinetic_energy": 1e-6 * e,
            "internal_energy": np.full(11, 1e-3), "confining_pressure": 3e4,
            "strain_rate": 1.0, "spacing": 0.003, "diameter": 0.029, "height": 0.126,
            "material": MAT.to_dict(), **change}
    return SPHTriaxialResult(**args)


def _mp():
    return st.material_point.triaxial(MAT, 3e4, 0.01, 20)


CASES = [
    # run_sph_triaxial
    Case("run_sph_triaxial-material-dict", M + "run_sph_triaxial",
         lambda: _run(material={"density": 350}), ("material", "density")),
    Case("run_sph_triaxial-confining_pressure-negative", M + "run_sph_triaxial",
         lambda: _run(confining_pressure=-1e3), ("confining_pressure", "-1000.0")),
    Case("run_sph_triaxial-axial_strain-too-large", M + "run_sph_triaxial",
         lambda: _run(axial_strain=0.5), ("axial_strain", "0.5")),
    Case("run_sph_triaxial-spacing-zero", M + "run_sph_triaxial",
         lambda: _run(spacing=0.0), ("spacing", "0.0")),
    Case("run_sph_triaxial-spacing-too-coarse", M + "run_sph_triaxial",
         lambda: _run(spacing=0.01), ("spacing", "0.01", "2 rings")),
    Case("run_sph_triaxial-diameter-nan", M + "run_sph_triaxial",
         lambda: _run(diameter=float("nan")), ("diameter", "nan")),
    Case("run_sph_triaxial-height-string", M + "run_sph_triaxial",
         lambda: _run(height="0.126"), ("height", "'0.126'")),
    Case("run_sph_triaxial-strain_rate-negative", M + "run_sph_triaxial",
         lambda: _run(strain_rate=-1.0), ("strain_rate", "-1.0")),
    Case("run_sph_triaxial-confinement-unknown", M + "run_sph_triaxial",
         lambda: _run(confinement="membrane"), ("confinement", "'membrane'")),
    Case("run_sph_triaxial-quarter-int", M + "run_sph_triaxial",
         lambda: _run(quarter=1), ("quarter", "1")),
    Case("run_sph_triaxial-platen_friction-negative", M + "run_sph_triaxial",
         lambda: _run(platen_friction=-0.1), ("platen_friction", "-0.1")),
    Case("run_sph_triaxial-consolidation_time-zero", M + "run_sph_triaxial",
         lambda: _run(consolidation_time=0.0), ("consolidation_time", "0.0")),
    Case("run_sph_triaxial-settings-dict", M + "run_sph_triaxial",
         lambda: _run(settings={"cfl": 0.2}), ("settings", "cfl")),
    Case("run_sph_triaxial-record_every-fraction", M + "run_sph_triaxial",
         lambda: _run(record_every=2.5), ("record_every", "2.5")),
    # loading_rate_check
    Case("sph_triaxial.loading_rate_check-rates-reversed", M + "loading_rate_check",
         lambda: loading_rate_check(MAT, 3e4, 0.01, strain_rates=(2.0, 1.0)),
         ("strain_rates", "(2.0, 1.0)")),
    Case("sph_triaxial.loading_rate_check-strains-beyond", M + "loading_rate_check",
         lambda: loading_rate_check(MAT, 3e4, 0.01, strains=(0.02,)),
         ("strains", "0.02")),
    Case("sph_triaxial.loading_rate_check-strain_rate-keyword", M + "loading_rate_check",
         lambda: loading_rate_check(MAT, 3e4, 0.01, strain_rate=1.0),
         ("strain_rates", "strain_rate=1.0")),
    # SPHTriaxialResult and its methods
    Case("sph_triaxial.SPHTriaxialResult-deviator-length", M + "SPHTriaxialResult",
         lambda: _result(deviator=np.zeros(3)), ("deviator", "(3,)")),
    Case("sph_triaxial.SPHTriaxialResult-strain_rate-zero", M + "SPHTriaxialResult",
         lambda: _result(strain_rate=0.0), ("strain_rate", "0.0")),
    Case("sph_triaxial.SPHTriaxialResult.deviator_at-beyond", M + "SPHTriaxialResult.deviator_at",
         lambda: _result().deviator_at(0.05), ("strain", "0.05")),
    Case("sph_triaxial.SPHTriaxialResult.deviator_at-window-negative",
         M + "SPHTriaxialResult.deviator_at",
         lambda: _result().deviator_at(0.005, window=-0.001), ("window", "-0.001")),
    Case("sph_triaxial.SPHTriaxialResult.slope-range-reversed", M + "SPHTriaxialResult.slope",
         lambda: _result().slope((0.004, 0.001)), ("strain_range", "(0.004, 0.001)")),
    Case("sph_triaxial.SPHTriaxialResult.compare-reference-dict", M + "SPHTriaxialResult.compare",
         lambda: _result().compare({"q": 1.0}), ("reference", "PathResult")),
    Case("sph_triaxial.SPHTriaxialResult.compare-strains-nan", M + "SPHTriaxialResult.compare",
         lambda: _result().compare(_mp(), strains=(0.005, float("nan"))),
         ("strains", "nan")),
]
