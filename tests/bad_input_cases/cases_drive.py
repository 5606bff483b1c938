"""Bad-input cases of the drive and its helpers: ``snowtire.drive``,
``snowtire.adhesion`` and ``snowtire.plate``.

No case runs a simulation: every one fails at validation.  The result
objects (DriveResult, AdhesionSlipResult, PlateSinkageResult) are built from
small synthetic arrays; DriveConfig() is cheap (no tire is built).  The one
case that builds a tire (a load below the tire's weight, ~0.2 s) fails before
the inflation runs.
"""
from __future__ import annotations

import math

import numpy as np

from snowtire.adhesion import (
    AdhesionSlipResult,
    adhesion_slip,
    burckhardt,
    check_slips,
    magic_formula,
    theoretical_curves,
    to_sae,
    to_wheel_slip,
)
from snowtire.drive import (
    DriveConfig,
    DriveResult,
    active_window,
    build_drive,
    build_tire,
    contact_length_estimate,
    fit_zero_torque_sweep,
    inflated_positions,
    lug_period,
    lug_tip_radius,
    rolling_radius,
    run_drive,
    rut_profile,
    rut_trace,
    slip_ratio,
    steady_window,
)
from snowtire.plate import (
    WONG_SNOW,
    BekkerSnow,
    PlateSinkageResult,
    bekker_pressure,
    crrel_final_density,
    crrel_rut_depth,
    plate_sinkage,
    scapozza_modulus,
    wong_snow_material,
)

from .case import Case

D = "snowtire.drive."
A = "snowtire.adhesion."
P = "snowtire.plate."


def _never(cfg, quiet=True):
    raise AssertionError("no drive may run for bad input")


def _changed(**kw) -> DriveConfig:
    """A valid DriveConfig with fields changed after construction (the
    functions that take it validate it again)."""
    cfg = DriveConfig()
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


def _adhesion_result(**over) -> AdhesionSlipResult:
    s = np.array([0.05, 0.2])
    kw = {k: np.array([0.1, 0.2]) for k in (
        "adhesion", "adhesion_se", "gross_adhesion", "gross_adhesion_se", "net_traction",
        "net_traction_se", "vertical_force", "vertical_force_se", "sinkage", "sinkage_se",
        "wall_time")}
    kw.update(slip=s, theory=theoretical_curves(s))
    kw.update(over)
    return AdhesionSlipResult(**kw)


def _plate_result(**over) -> PlateSinkageResult:
    z = np.linspace(0.0, 0.05, 51)
    p = 2.5e4 * (1.0 + 2.0 * z)
    kw = dict(sinkage=z, force=p * 0.01, pressure=p, time=z / 0.25, plate_width=0.1,
              material={"density": 200.0}, bed=(0.3, 0.3, 0.1), spacing=0.01, speed=0.25,
              ramp_sinkage=0.001, under_plate_density=203.0, under_plate_pressure=2.0e4)
    kw.update(over)
    return PlateSinkageResult(**kw)


def _drive_result(**over) -> DriveResult:
    kw = dict(series={"time": np.array([0.1, 0.2]), "speed": np.array([8.0, 8.3])},
              steady={}, rut={}, info={"radius": 0.29}, config={})
    kw.update(over)
    return DriveResult(**kw)


NAN = float("nan")
# a sound 10-sample sweep (time s, spin rad/s, sign, torque N m) for the fit's cases
_SWEEP = ([1e-4 * i for i in range(10)], [28.0 + 0.1 * i for i in range(10)],
          [-1.0] * 5 + [1.0] * 5, [10.0 * i for i in range(10)])

CASES = [
    # ------------------------------------------------------- DriveConfig
    Case("DriveConfig-unknown-field", D + "DriveConfig", lambda: DriveConfig(wheel_load=4535.0),
         ("unknown field", "wheel_load", "4535.0")),
    Case("DriveConfig-load-str", D + "DriveConfig", lambda: DriveConfig(load="4535"),
         ("load", "'4535'")),
    Case("DriveConfig-load-negative", D + "DriveConfig", lambda: DriveConfig(load=-10.0),
         ("load", "-10.0")),
    Case("DriveConfig-speed-negative", D + "DriveConfig", lambda: DriveConfig(speed=-1.0),
         ("speed", "-1.0")),
    Case("DriveConfig-contact-damping-negative", D + "DriveConfig",
         lambda: DriveConfig(contact_damping=-0.5), ("contact_damping", "-0.5")),
    Case("DriveConfig-contact-damping-unstable", D + "DriveConfig",
         lambda: DriveConfig(contact_damping=5.0), ("contact_damping", "5.0", "stability")),
    Case("DriveConfig-contact-damping-unstable-at-stiffness", D + "DriveConfig",
         lambda: DriveConfig(contact_stiffness=1.0, contact_damping=2.0),
         ("contact_damping", "2.0", "contact_stiffness 1.0")),
    Case("DriveConfig-pressure-negative", D + "DriveConfig",
         lambda: DriveConfig(pressure=-2e5), ("pressure", "-200000.0")),
    Case("DriveConfig-slip-one-driving", D + "DriveConfig", lambda: DriveConfig(slip=1.0),
         ("slip", "1.0", "driving")),
    Case("DriveConfig-slip-bool", D + "DriveConfig",
         lambda: DriveConfig(slip=True, slip_definition="sae"), ("slip", "True")),
    Case("DriveConfig-slip-str", D + "DriveConfig", lambda: DriveConfig(slip="0.2"),
         ("slip", "'0.2'")),
    Case("DriveConfig-slip-definition-unknown", D + "DriveConfig",
         lambda: DriveConfig(slip_definition="sideways"), ("slip_definition", "'sideways'")),
    Case("DriveConfig-tread-unknown", D + "DriveConfig", lambda: DriveConfig(tread="knobbly"),
         ("tread", "'knobbly'")),
    Case("DriveConfig-tread-height-too-tall", D + "DriveConfig",
         lambda: DriveConfig(tread_height=0.1), ("tread_height", "0.1")),
    Case("DriveConfig-radius-option-unknown", D + "DriveConfig",
         lambda: DriveConfig(radius="loaded"), ("radius", "'loaded'")),
    Case("DriveConfig-radius-bool", D + "DriveConfig", lambda: DriveConfig(radius=True),
         ("radius", "True")),
    Case("DriveConfig-radius-in-mm", D + "DriveConfig", lambda: DriveConfig(radius=290.0),
         ("radius", "290.0")),
    Case("DriveConfig-depth-below-spacing", D + "DriveConfig", lambda: DriveConfig(depth=0.005),
         ("depth", "0.005", "spacing")),
    Case("DriveConfig-bed-too-short", D + "DriveConfig", lambda: DriveConfig(bed_length=0.3),
         ("bed_length", "0.3", "travel")),
    Case("DriveConfig-gap-negative-tire-inside-snow", D + "DriveConfig",
         lambda: DriveConfig(gap=-0.002), ("gap", "-0.002", "inside")),
    Case("DriveConfig-gap-nan", D + "DriveConfig", lambda: DriveConfig(gap=NAN),
         ("gap", "nan")),
    Case("DriveConfig-lattice-shift-whole-cells", D + "DriveConfig",
         lambda: DriveConfig(lattice_shift=2), ("lattice_shift", "2")),
    Case("DriveConfig-friction-kinetic-above-static", D + "DriveConfig",
         lambda: DriveConfig(snow_tire_friction=(0.15, 0.30)),
         ("snow_tire_friction", "(0.15, 0.3)")),
    Case("DriveConfig-rim-inertia-shape", D + "DriveConfig",
         lambda: DriveConfig(rim_inertia=(0.08, 0.15)), ("rim_inertia", "(0.08, 0.15)")),
    Case("DriveConfig-hold-contact-forces-str", D + "DriveConfig",
         lambda: DriveConfig(hold_contact_forces="yes"), ("hold_contact_forces", "'yes'")),
    Case("DriveConfig-material-str", D + "DriveConfig", lambda: DriveConfig(material="snow"),
         ("material", "'snow'")),
    Case("DriveConfig-output-interval-above-steady", D + "DriveConfig",
         lambda: DriveConfig(output_interval=0.1), ("output_interval", "0.1", "steady_time")),
    Case("DriveConfig-spacing-too-fine", D + "DriveConfig", lambda: DriveConfig(spacing=1e-5),
         ("spacing", "1e-05")),
    Case("DriveConfig-active-margin-inf", D + "DriveConfig",
         lambda: DriveConfig(active_margin=math.inf), ("active_margin", "inf")),
    Case("DriveConfig.paper-unknown-field", D + "DriveConfig.paper",
         lambda: DriveConfig.paper(spaceing=0.007), ("spaceing", "0.007")),
    Case("DriveConfig.paper-spacing-str", D + "DriveConfig.paper",
         lambda: DriveConfig.paper(spacing="7mm"), ("spacing", "'7mm'")),
    # --------------------------------------------------- drive functions
    Case("build_tire-not-a-config", D + "build_tire", lambda: build_tire({"tread": "radial"}),
         ("cfg", "DriveConfig", "{'tread': 'radial'}")),
    Case("inflated_positions-inflation-time-zero", D + "inflated_positions",
         lambda: inflated_positions(DriveConfig(), inflation_time=0.0),
         ("inflation_time", "0.0")),
    Case("lug_tip_radius-x-shape", D + "lug_tip_radius",
         lambda: lug_tip_radius(np.zeros((4, 2)), [0]), ("x", "(4, 2)")),
    Case("lug_tip_radius-outer-out-of-range", D + "lug_tip_radius",
         lambda: lug_tip_radius(np.zeros((4, 3)), [1, 5]), ("outer", "5")),
    Case("slip_ratio-still-rim-driving", D + "slip_ratio", lambda: slip_ratio(8.33, 0.0, 0.29),
         ("omega", "0.0")),
    Case("slip_ratio-definition-unknown", D + "slip_ratio",
         lambda: slip_ratio(8.33, 30.0, 0.29, "SAE"), ("definition", "'SAE'")),
    Case("slip_ratio-speed-str", D + "slip_ratio", lambda: slip_ratio("8.33", 30.0, 0.29),
         ("v", "'8.33'")),
    Case("rolling_radius-roll-time-negative", D + "rolling_radius",
         lambda: rolling_radius(DriveConfig(), roll_time=-0.03), ("roll_time", "-0.03")),
    Case("DriveResult-plastic-map-not-dict", D + "DriveResult",
         lambda: _drive_result(plastic_map=[1.0, 2.0]), ("plastic_map", "dict")),
    Case("DriveResult-series-not-dict", D + "DriveResult", lambda: _drive_result(series="x"),
         ("series", "'x'")),
    Case("DriveResult-series-unknown-name", D + "DriveResult",
         lambda: _drive_result(series={"speeed": np.ones(2)}), ("series", "'speeed'")),
    Case("DriveResult.save-not-hdf5", D + "DriveResult.save",
         lambda: _drive_result().save("drive.csv"), ("path", "drive.csv")),
    Case("build_drive-changed-gap-tire-inside-snow", D + "build_drive",
         lambda: build_drive(_changed(gap=-0.01)), ("gap", "-0.01", "inside")),
    Case("build_drive-not-a-config", D + "build_drive", lambda: build_drive(None),
         ("cfg", "None")),
    Case("run_drive-changed-slip-one", D + "run_drive", lambda: run_drive(_changed(slip=1.0)),
         ("slip", "1.0")),
    Case("run_drive-changed-load-str", D + "run_drive",
         lambda: run_drive(_changed(load="4535")), ("load", "'4535'")),
    Case("run_drive-load-below-tire-weight", D + "run_drive",
         lambda: run_drive(DriveConfig(load=100.0)), ("load", "100.0", "weight")),
    Case("run_drive-out-number", D + "run_drive", lambda: run_drive(DriveConfig(), out=5),
         ("out", "5")),
    Case("run_drive-quiet-str", D + "run_drive", lambda: run_drive(DriveConfig(), quiet="no"),
         ("quiet", "'no'")),
    Case("run_drive-progress-int", D + "run_drive",
         lambda: run_drive(DriveConfig(), progress=1), ("progress", "1")),
    Case("steady_window-contact-length-negative", D + "steady_window",
         lambda: steady_window(DriveConfig(), -0.1), ("contact_length", "-0.1")),
    Case("contact_length_estimate-radius-zero", D + "contact_length_estimate",
         lambda: contact_length_estimate(DriveConfig(), 0), ("unloaded_radius", "0")),
    Case("active_window-no-active-margin", D + "active_window",
         lambda: active_window(DriveConfig(), 0.0, 0.3), ("active_margin", "None")),
    Case("active_window-rim-x-nan", D + "active_window",
         lambda: active_window(DriveConfig(active_margin=2.0), NAN, 0.3), ("rim_x", "nan")),
    Case("lug_period-still-rim", D + "lug_period", lambda: lug_period(DriveConfig(), 0.0),
         ("omega", "0.0")),
    Case("fit_zero_torque_sweep-torque-nan", D + "fit_zero_torque_sweep",
         lambda: fit_zero_torque_sweep(*_SWEEP[:3], [0.0] * 9 + [NAN], 28.0, 0.015),
         ("torque", "nan")),
    Case("fit_zero_torque_sweep-short-omega", D + "fit_zero_torque_sweep",
         lambda: fit_zero_torque_sweep(_SWEEP[0], _SWEEP[1][:4], *_SWEEP[2:], 28.0, 0.015),
         ("omega", "(10,)")),
    Case("fit_zero_torque_sweep-one-leg", D + "fit_zero_torque_sweep",
         lambda: fit_zero_torque_sweep(*_SWEEP[:2], [1.0] * 10, _SWEEP[3], 28.0, 0.015),
         ("sign", "both")),
    Case("fit_zero_torque_sweep-band-falls", D + "fit_zero_torque_sweep",
         lambda: fit_zero_torque_sweep(*_SWEEP, 28.0, 0.015, band=(200.0, 50.0)),
         ("band", "200.0")),
    Case("fit_zero_torque_sweep-band-one-number", D + "fit_zero_torque_sweep",
         lambda: fit_zero_torque_sweep(*_SWEEP, 28.0, 0.015, band=97.0), ("band", "97.0")),
    Case("rut_profile-sim-str", D + "rut_profile",
         lambda: rut_profile("sim", None, DriveConfig(), {}), ("sim", "'sim'")),
    Case("rut_profile-pitch-negative", D + "rut_profile",
         lambda: rut_profile("sim", None, DriveConfig(), {}, pitch=-0.1), ("pitch", "-0.1")),
    Case("rut_trace-pitch-zero", D + "rut_trace", lambda: rut_trace({}, 0.0), ("pitch", "0.0")),
    Case("rut_trace-rut-str", D + "rut_trace", lambda: rut_trace("rut", 0.1), ("rut", "'rut'")),
    # ------------------------------------------------------------ adhesion
    Case("burckhardt-slip-str", A + "burckhardt", lambda: burckhardt("0.1"), ("slip", "'0.1'")),
    Case("burckhardt-c2-negative", A + "burckhardt", lambda: burckhardt(0.1, c2=-94.0),
         ("c2", "-94.0")),
    Case("magic_formula-slip-nan", A + "magic_formula", lambda: magic_formula([0.1, NAN]),
         ("slip", "nan")),
    Case("magic_formula-B-str", A + "magic_formula", lambda: magic_formula(0.1, B="5"),
         ("B", "'5'")),
    Case("to_sae-driving-slip-one", A + "to_sae", lambda: to_sae(1.0), ("slip", "1.0")),
    Case("to_sae-definition-unknown", A + "to_sae", lambda: to_sae(0.2, "SAE"),
         ("definition", "'SAE'")),
    Case("to_wheel_slip-sae-below-locked", A + "to_wheel_slip",
         lambda: to_wheel_slip(-1.5, "sae"), ("slip", "-1.5")),
    Case("theoretical_curves-definition-unknown", A + "theoretical_curves",
         lambda: theoretical_curves(0.2, "wheel"), ("definition", "'wheel'")),
    Case("check_slips-driving-one", A + "check_slips", lambda: check_slips([0.2, 1.0]),
         ("slips", "1.0")),
    Case("check_slips-definition-unknown", A + "check_slips",
         lambda: check_slips([0.2], "Driving"), ("definition", "'Driving'")),
    Case("AdhesionSlipResult-column-length", A + "AdhesionSlipResult",
         lambda: _adhesion_result(adhesion=np.array([0.1])), ("adhesion", "(1,)")),
    Case("AdhesionSlipResult-slip-definition", A + "AdhesionSlipResult",
         lambda: _adhesion_result(slip_definition="SAE"), ("slip_definition", "'SAE'")),
    Case("AdhesionSlipResult.falls_after_peak-k-negative",
         A + "AdhesionSlipResult.falls_after_peak",
         lambda: _adhesion_result().falls_after_peak(k=-1.0), ("k", "-1.0")),
    Case("AdhesionSlipResult.save-suffix", A + "AdhesionSlipResult.save",
         lambda: _adhesion_result().save("curve.txt"), ("path", "curve.txt")),
    Case("AdhesionSlipResult.save-path-number", A + "AdhesionSlipResult.save",
         lambda: _adhesion_result().save(3), ("path", "3")),
    Case("adhesion_slip-slip-one", A + "adhesion_slip",
         lambda: adhesion_slip([0.05, 1.0], runner=_never), ("slips", "1.0")),
    Case("adhesion_slip-slips-str", A + "adhesion_slip",
         lambda: adhesion_slip("0.2", runner=_never), ("slips", "'0.2'")),
    Case("adhesion_slip-config-str", A + "adhesion_slip",
         lambda: adhesion_slip([0.2], "fast", runner=_never), ("config", "'fast'")),
    Case("adhesion_slip-quiet-str", A + "adhesion_slip",
         lambda: adhesion_slip([0.2], quiet="no", runner=_never), ("quiet", "'no'")),
    Case("adhesion_slip-runner-not-callable", A + "adhesion_slip",
         lambda: adhesion_slip([0.2], runner=5), ("runner", "5")),
    Case("adhesion_slip-sae-locked", A + "adhesion_slip",
         lambda: adhesion_slip([-1.0], DriveConfig(slip_definition="sae"), runner=_never),
         ("slips", "-1.0")),
    # --------------------------------------------------------------- plate
    Case("BekkerSnow-n-zero", P + "BekkerSnow",
         lambda: BekkerSnow("x", 0.0, 4.37e3, 196.72e3, 1.03e3, 19.7), ("n", "0.0")),
    Case("BekkerSnow-k_c-str", P + "BekkerSnow",
         lambda: BekkerSnow("x", 1.6, "4.37e3", 196.72e3, 1.03e3, 19.7), ("k_c", "'4.37e3'")),
    Case("BekkerSnow-friction-angle-range", P + "BekkerSnow",
         lambda: BekkerSnow("x", 1.6, 4.37e3, 196.72e3, 1.03e3, 95.0),
         ("friction_angle", "95.0")),
    Case("BekkerSnow.pressure-sinkage-negative", P + "BekkerSnow.pressure",
         lambda: WONG_SNOW[0].pressure(-0.01, 0.1), ("sinkage", "-0.01")),
    Case("BekkerSnow.pressure-width-str", P + "BekkerSnow.pressure",
         lambda: WONG_SNOW[0].pressure(0.01, "0.1"), ("plate_width", "'0.1'")),
    Case("bekker_pressure-k_c-str", P + "bekker_pressure",
         lambda: bekker_pressure(0.01, 0.1, 1.6, "4370", 196.72e3), ("k_c", "'4370'")),
    Case("bekker_pressure-sinkage-shape-ragged", P + "bekker_pressure",
         lambda: bekker_pressure([0.01, [0.02, 0.03]], 0.1, 1.6, 4.37e3, 196.72e3),
         ("sinkage",)),
    Case("crrel_final_density-pressure-str", P + "crrel_final_density",
         lambda: crrel_final_density("1e5"), ("max_pressure", "'1e5'")),
    Case("crrel_rut_depth-density-negative", P + "crrel_rut_depth",
         lambda: crrel_rut_depth(0.15, -200.0, 1e5), ("initial_density", "-200.0")),
    Case("scapozza_modulus-density-zero", P + "scapozza_modulus", lambda: scapozza_modulus(0),
         ("density", "0")),
    Case("wong_snow_material-row-number", P + "wong_snow_material",
         lambda: wong_snow_material(3), ("row", "3")),
    Case("wong_snow_material-fixed-field", P + "wong_snow_material",
         lambda: wong_snow_material("U.S.", friction_angle=30.0), ("friction_angle", "30.0")),
    Case("wong_snow_material-modulus-negative", P + "wong_snow_material",
         lambda: wong_snow_material("U.S.", youngs_modulus=-1.0), ("youngs_modulus", "-1.0")),
    Case("PlateSinkageResult-force-length", P + "PlateSinkageResult",
         lambda: _plate_result(force=np.zeros(3)), ("force", "51", "(3,)")),
    Case("PlateSinkageResult-spacing-str", P + "PlateSinkageResult",
         lambda: _plate_result(spacing="0.01"), ("spacing", "'0.01'")),
    Case("PlateSinkageResult.pressure_at-window-zero", P + "PlateSinkageResult.pressure_at",
         lambda: _plate_result().pressure_at(0.02, window=0.0), ("window", "0.0")),
    Case("PlateSinkageResult.binned-bin-width-tiny", P + "PlateSinkageResult.binned",
         lambda: _plate_result().binned(bin_width=1e-15), ("bin_width", "1e-15")),
    Case("PlateSinkageResult.largest_drop-start-negative", P + "PlateSinkageResult.largest_drop",
         lambda: _plate_result().largest_drop(start=-0.01), ("start", "-0.01")),
    Case("PlateSinkageResult.monotonic-tol-negative", P + "PlateSinkageResult.monotonic",
         lambda: _plate_result().monotonic(tol=-0.1), ("tol", "-0.1")),
    Case("PlateSinkageResult.fit_exponent-range-reversed", P + "PlateSinkageResult.fit_exponent",
         lambda: _plate_result().fit_exponent((0.04, 0.01)), ("fit_range", "(0.04, 0.01)")),
    Case("PlateSinkageResult.compare_bekker-single-row", P + "PlateSinkageResult.compare_bekker",
         lambda: _plate_result().compare_bekker(rows=WONG_SNOW[0]), ("rows", "'U.S.'")),
    Case("PlateSinkageResult.compare_bekker-sinkages-nan",
         P + "PlateSinkageResult.compare_bekker",
         lambda: _plate_result().compare_bekker(sinkages=[0.01, NAN]), ("sinkages", "nan")),
    Case("plate_sinkage-record-every-fraction", P + "plate_sinkage",
         lambda: plate_sinkage(record_every=2.5), ("record_every", "2.5")),
    Case("plate_sinkage-quarter-str", P + "plate_sinkage",
         lambda: plate_sinkage(quarter="yes"), ("quarter", "'yes'")),
    Case("plate_sinkage-settings-str", P + "plate_sinkage",
         lambda: plate_sinkage(settings="fast"), ("settings", "'fast'")),
    Case("plate_sinkage-spacing-too-fine", P + "plate_sinkage",
         lambda: plate_sinkage(plate_width=0.1, spacing=2e-5), ("spacing", "2e-05")),
    Case("plate_sinkage-width-negative", P + "plate_sinkage",
         lambda: plate_sinkage(plate_width=-0.1), ("plate_width", "-0.1")),
]
