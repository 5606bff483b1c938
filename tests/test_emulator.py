"""The emulator route for plate and tire data (issue 11; budget about 30 s).

The simulator here is a closed-form stand-in for a drive, written for these
tests (it does not call the package's mechanism code): an adhesion-slip curve
mu(s) = mu_max (1 - exp(-s / s0)) with mu_max a smooth minimum of the contact
friction and the snow's shear resistance 0.8 tan(phi).  A hidden "interlocking"
raises the snow's friction angle by A (4535 N / load)^2 degrees - more at light
loads, where grains interlock before they crush - which no re-tuning of phi
and the contact friction can copy across loads.  A "fine resolution" adds a
bias that grows with slip.  The tests require the route to fit, to find the
hidden effect, to keep quiet on nulls and re-tuned baselines, and to name the
resolution as a numerical cause before blaming physics.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from snowtire import InputError
from snowtire.calibration import Experiment, MeasuredData
from snowtire.calibration.data import Curve
from snowtire.calibration.emulator import (
    Emulator,
    EmulatorInput,
    calibrate_emulated,
    diagnose_emulated,
    latin_hypercube,
    run_design,
)

S0 = 0.06          # slip scale of the stand-in curve (-)
LOADS = (3500.0, 4535.0, 5500.0)
SLIPS = (0.05, 0.1, 0.15, 0.2, 0.3)
NOISE = 0.004      # per-point noise of the "measured" mu_L (about a drive's SE)


def toy_mu(slip, load, phi, mu_c, dphi=0.0, fine_bias=0.0):
    """The stand-in drive: mu_L at slip and load (SI; angles in degrees).

    The smaller of two resistances, each with its own slip scale: sliding at
    the contact (mu_c, mobilised by S0 / 2) and shearing the snow (0.8 tan phi,
    mobilised by 2 S0), so that phi and mu_c leave different curve shapes."""
    phi_eff = np.radians(phi + dphi * (4535.0 / load) ** 2)
    snow = 0.8 * np.tan(phi_eff) * (1 - np.exp(-slip / (2 * S0)))
    contact = mu_c * (1 - np.exp(-slip / (0.5 * S0)))
    return (contact ** -3 + snow ** -3) ** (-1 / 3) + fine_bias * slip


INPUTS = [EmulatorInput("friction_angle", 16.0, 32.0, "parameter", "deg"),
          EmulatorInput("contact_friction", 0.2, 0.45, "parameter", "-"),
          EmulatorInput("interlocking.peak_friction_increase_deg", 0.0, 10.0, "mechanism", "deg"),
          EmulatorInput("slip_ratio", 0.03, 0.35, "covariate", "-"),
          EmulatorInput("load_N", 3400.0, 5600.0, "covariate", "N")]


def toy_runner(values):
    """One stand-in run: the curve plus a run's scatter of SE 0.002 (seeded by
    the run's inputs, so a design gives the same results in any order)."""
    rng = np.random.default_rng(abs(hash(tuple(round(v, 9) for v in values.values()))) % 2**32)
    mu = rng.normal(0.0, 0.002) + toy_mu(
        values["slip_ratio"], values["load_N"], values["friction_angle"],
        values["contact_friction"], values["interlocking.peak_friction_increase_deg"])
    return {"adhesion_coefficient": mu}, {"adhesion_coefficient": 0.002}


@pytest.fixture(scope="module")
def emulator():
    X = latin_hypercube(INPUTS, 70, seed=3, baseline_fraction=1 / 3)
    return run_design(toy_runner, INPUTS, X, test_type="tire_traction",
                      resolution={"spacing_m": 0.01}, fixed={"inflation_Pa": 0.25e6},
                      source="closed-form stand-in (tests/test_emulator.py)")


def measured(phi=24.0, mu_c=0.30, dphi=0.0, fine_bias=0.0, seed=0):
    """mu-slip curves at three loads, two replicates each, noise NOISE."""
    rng = np.random.default_rng(seed)
    exps, obs = [], {}
    s = np.array(SLIPS)
    for load in LOADS:
        for rep in range(2):
            eid = f"L{int(load)}-r{rep}"
            exps.append(Experiment(eid, "tire_traction", 350.0,
                                   {"load_N": load, "inflation_Pa": 0.25e6, "speed_m_s": 8.33,
                                    "snow_depth_m": 0.0375, "tread": "radial"}))
            mu = toy_mu(s, load, phi, mu_c, dphi, fine_bias) + rng.normal(0, NOISE, s.size)
            obs[eid] = [Curve("slip_ratio", s, "adhesion_coefficient", mu, np.full(s.size, NOISE))]
    return MeasuredData(exps, obs)


def test_emulator_uncertainty_is_honest_on_fresh_points(emulator):
    rng = np.random.default_rng(11)
    u = rng.random((200, len(INPUTS)))
    X = np.column_stack([i.from_unit(u[:, k]) for k, i in enumerate(INPUTS)])
    truth = toy_mu(X[:, 3], X[:, 4], X[:, 0], X[:, 1], X[:, 2])
    mean, sd = emulator.predict(X, "adhesion_coefficient")
    z = (truth - mean) / sd
    # the emulator is useful (error small against the output's spread) and its
    # stated sd covers the truth about as often as a normal error would
    assert np.sqrt(np.mean((truth - mean) ** 2)) < 0.15 * np.std(truth)
    assert np.mean(np.abs(z) <= 2.0) >= 0.85
    v = emulator.validation()["adhesion_coefficient"]
    assert v["coverage_2sd"] >= 0.85 and v["runs"] == 70


def test_emulator_refuses_to_extrapolate(emulator):
    x = np.array([[24.0, 0.3, 0.0, 0.5, 4535.0]])      # slip 0.5 outside [0.03, 0.35]
    with pytest.raises(InputError, match="slip_ratio"):
        emulator.predict(x, "adhesion_coefficient")


def test_emulator_round_trips_through_its_file(emulator, tmp_path):
    p = emulator.save(tmp_path / "em.json")
    again = Emulator.load(p)
    X = latin_hypercube(INPUTS, 20, seed=5)
    a = emulator.predict(X, "adhesion_coefficient")
    b = again.predict(X, "adhesion_coefficient")
    np.testing.assert_allclose(a[0], b[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(a[1], b[1], rtol=1e-6, atol=1e-10)


def test_calibration_through_the_emulator_recovers_the_baseline(emulator):
    fit = calibrate_emulated(measured(phi=21.0, mu_c=0.28, seed=4), emulator)
    for name, truth in (("friction_angle", 21.0), ("contact_friction", 0.28)):
        se = fit.standard_errors[name]
        assert se is not None and se > 0
        assert abs(fit.parameters[name] - truth) < 3.0 * se + 0.02 * truth, (name, fit)
    assert fit.chi2_reduced < 1.6
    assert fit.noise_source == "y_sigma"


def _same_resolution(values, conditions):
    """A second resolution that changes nothing (the stand-in is converged)."""
    s = np.array([c["slip_ratio"] for c in conditions])
    load = np.array([c["load_N"] for c in conditions])
    return toy_mu(s, load, values["friction_angle"], values["contact_friction"]), \
        np.full(s.size, 0.002)


def test_hidden_interlocking_is_found_and_gains_on_a_held_out_load(emulator):
    d = diagnose_emulated(measured(dphi=6.0, seed=1), emulator,
                          resolution_check=_same_resolution)
    assert d.outcome == "discrepancy" and d.causes == ["interlocking"], d.summary()
    s = d.mechanisms["interlocking"]
    assert s["gain"] > 2.0 * s["gain_se"] and s["identifiability"] > 0.05
    assert d.heldout["folds"] == "load_N"
    assert abs(s["parameters"]["interlocking.peak_friction_increase_deg"] - 6.0) < 2.0
    # the re-tuned baseline leaves a load trend (light loads above it), as the
    # hidden effect acts most at light loads
    assert d.baseline["residual_trends"]["load_N"]["adhesion_coefficient"]["slope_z"] < -3.0
    # a converged resolution does not explain a physical misfit away
    assert not d.info["numerical"]["explains_misfit"]


def test_ensemble_finds_the_hidden_effect_and_keeps_quiet_on_nulls(emulator):
    """10 seeds each: the hidden interlocking (4-8 deg) first in >= 8; nulls at
    tunings spread over the design: at most 1 discovery."""
    rng = np.random.default_rng(2027)
    found = false = 0
    for seed in range(10):
        d = diagnose_emulated(measured(dphi=4.0 + 4.0 * rng.random(), seed=100 + seed),
                              emulator)
        found += d.causes[:1] == ["interlocking"]
        phi, mu_c = 18.0 + 12.0 * rng.random(), 0.22 + 0.18 * rng.random()
        null = diagnose_emulated(measured(phi=phi, mu_c=mu_c, seed=200 + seed), emulator)
        false += null.outcome == "discrepancy"
    assert found >= 8 and false <= 1, (found, false)


@pytest.mark.parametrize("phi, mu_c, seed", [(24.0, 0.30, 2), (19.0, 0.36, 3), (28.0, 0.25, 5)])
def test_baseline_data_give_no_discrepancy_at_any_tuning(emulator, phi, mu_c, seed):
    d = diagnose_emulated(measured(phi=phi, mu_c=mu_c, seed=seed), emulator)
    assert d.outcome == "no_discrepancy", d.summary()
    assert d.mechanisms["interlocking"]["verdict"] == "rejected"


def test_resolution_is_checked_as_a_numerical_cause_first(emulator):
    data = measured(fine_bias=0.3, seed=6)        # the data follow the finer resolution

    def fine(values, conditions):
        s = np.array([c["slip_ratio"] for c in conditions])
        load = np.array([c["load_N"] for c in conditions])
        mu = toy_mu(s, load, values["friction_angle"], values["contact_friction"],
                    fine_bias=0.3)
        return mu, np.full(s.size, 0.002)

    plain = diagnose_emulated(data, emulator)
    assert plain.gof["baseline_p_value"] < 0.01        # the coarse baseline misfits
    checked = diagnose_emulated(data, emulator, resolution_check=fine)
    assert checked.outcome == "inconclusive" and checked.causes == []
    assert checked.info["numerical"]["explains_misfit"], checked.info["numerical"]


def test_emulator_bad_input_names_the_field():
    with pytest.raises(InputError, match="must start at 0"):
        EmulatorInput("interlocking.peak_friction_increase_deg", 1.0, 5.0, "mechanism")
    with pytest.raises(InputError, match="effect"):
        EmulatorInput("interlocking.peak_plastic_strain", 0.0, 0.01, "mechanism")
    with pytest.raises(InputError, match="exceeds the catalogue range"):
        EmulatorInput("interlocking.peak_friction_increase_deg", 0.0, 40.0, "mechanism")
    with pytest.raises(InputError, match="high must exceed low"):
        EmulatorInput("friction_angle", 30.0, 20.0, "parameter")
    with pytest.raises(InputError, match="not one of"):
        EmulatorInput("grain_size", 0.0, 1.0, "parameter")
    X = latin_hypercube(INPUTS, 12, seed=0)
    with pytest.raises(InputError, match="needs at least"):
        Emulator(INPUTS, X[:5], {"adhesion_coefficient": np.zeros(5)},
                 test_type="tire_traction")
    with pytest.raises(InputError, match="outputs"):
        Emulator(INPUTS, X, {"pressure_Pa": np.zeros(12)}, test_type="tire_traction")
    with pytest.raises(InputError, match="leaves its range"):
        Y = X.copy()
        Y[0, 0] = 99.0
        Emulator(INPUTS, Y, {"adhesion_coefficient": np.zeros(12)}, test_type="tire_traction")
    with pytest.raises(InputError, match="NaN|finite"):
        Emulator(INPUTS, X, {"adhesion_coefficient": np.full(12, math.nan)},
                 test_type="tire_traction")


def test_data_outside_the_design_are_refused_naming_the_condition(emulator):
    data = measured()
    e = next(iter(data.experiments.values()))
    bad = MeasuredData([Experiment(e.experiment_id, e.test_type, e.density_kg_m3,
                                   dict(e.conditions, inflation_Pa=0.30e6))],
                       {e.experiment_id: list(data.observations[e.experiment_id].values())})
    with pytest.raises(InputError, match="inflation_Pa"):
        calibrate_emulated(bad, emulator)
    far = MeasuredData([Experiment(e.experiment_id, e.test_type, e.density_kg_m3,
                                   dict(e.conditions, load_N=8000.0))],
                       {e.experiment_id: list(data.observations[e.experiment_id].values())})
    with pytest.raises(InputError, match="load_N = 8000"):
        calibrate_emulated(far, emulator)


def test_cli_diagnoses_tire_data_through_an_emulator_file(emulator, tmp_path, capsys):
    import json

    from snowtire.__main__ import main
    folder = measured(dphi=6.0, seed=1).save(tmp_path / "data")
    em_file = emulator.save(tmp_path / "em.json")
    out = tmp_path / "diag"
    assert main(["diagnose", str(folder), "--out", str(out), "--emulator", str(em_file)]) == 0
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["outcome"] == "discrepancy" and d["causes"] == ["interlocking"]
    assert d["info"]["route"] == "emulator" and d["gain"] > 2 * d["gain_se"]
    assert "interlocking" in (out / "report.md").read_text()
    # a file that is not an emulator: a clear error, exit status 2
    (tmp_path / "bad.json").write_text("{\"inputs\": []}")
    with pytest.raises(SystemExit) as e:
        main(["diagnose", str(folder), "--out", str(out), "--emulator",
              str(tmp_path / "bad.json")])
    assert e.value.code == 2 and "emulator" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["diagnose", str(folder), "--emulator", str(tmp_path / "missing.json")])
    assert e.value.code == 2 and "--emulator" in capsys.readouterr().err


def test_mixed_lab_and_tire_data_are_refused_with_the_way_out(emulator):
    from snowtire import diagnose
    tire = measured()
    tri = Experiment("T1", "triaxial", 350.0, {"confining_pressure_Pa": 2e4})
    mixed = MeasuredData(list(tire.experiments.values()) + [tri],
                         {**tire.observations,
                          "T1": [Curve("axial_strain", np.array([0.01, 0.02]),
                                       "deviatoric_stress_Pa", np.array([3e4, 4e4]))]})
    with pytest.raises(InputError, match="one route at a time"):
        diagnose(mixed, emulator=emulator)


# ------------------------------------------------ plate data: whole curves per run
def toy_plate_pressure(z, phi, c):
    """A stand-in bearing curve p(z) (Pa): a plateau near the bearing pressure
    of a c-phi soil, reached over 5 mm."""
    phi_r = np.radians(phi)
    nq = math.exp(math.pi * math.tan(phi_r)) * math.tan(math.pi / 4 + phi_r / 2) ** 2
    nc = (nq - 1) / math.tan(phi_r)
    return (1.3 * c * nc + 2000.0 * nq) * (1 - np.exp(-np.asarray(z) / 0.005))


def test_plate_curves_are_emulated_and_calibrated():
    inputs = [EmulatorInput("friction_angle", 15.0, 30.0, "parameter", "deg"),
              EmulatorInput("cohesion", 500.0, 6000.0, "parameter", "Pa"),
              EmulatorInput("sinkage_m", 0.002, 0.04, "covariate", "m")]
    z = np.linspace(0.002, 0.04, 8)

    def runner(values):
        p = toy_plate_pressure(z, values["friction_angle"], values["cohesion"])
        return {"pressure_Pa": p}, {"pressure_Pa": np.full(z.size, 200.0)}

    runner.sinkages = z
    X = latin_hypercube(inputs, 16, seed=4)
    em = run_design(runner, inputs, X, test_type="plate_sinkage",
                    fixed={"plate_width_m": 0.1})
    assert em.X.shape == (16 * z.size, 3)          # one row per run and sinkage
    rng = np.random.default_rng(9)
    exps, obs = [], {}
    for rep in range(3):
        eid = f"P{rep}"
        exps.append(Experiment(eid, "plate_sinkage", 300.0, {"plate_width_m": 0.1}))
        p = toy_plate_pressure(z, 22.0, 2500.0)
        obs[eid] = [Curve("sinkage_m", z, "pressure_Pa", p * (1 + rng.normal(0, 0.01, z.size)))]
    data = MeasuredData(exps, obs)
    # one plate width sees one bearing pressure: phi and c trade off along a
    # line, and the fit must say so instead of reporting both
    both = calibrate_emulated(data, em)
    assert both.noise_source == "replicates"
    r = both.correlation["friction_angle"]["cohesion"]
    assert None in both.standard_errors.values() or (r is not None and abs(r) > 0.9), both
    fit = calibrate_emulated(data, em, fixed_values={"friction_angle": 22.0})
    se = fit.standard_errors["cohesion"]
    assert se is not None and abs(fit.parameters["cohesion"] - 2500.0) < 3 * se + 75.0, fit


def test_stored_second_resolution_runs_replay_and_refuse_other_parameters(emulator, tmp_path):
    from snowtire.calibration.emulator import RunTable
    conditions = [{"slip_ratio": s, "load_N": w} for w in LOADS for s in SLIPS]

    def one_run(v):
        mu = toy_mu(v["slip_ratio"], v["load_N"], v["friction_angle"], v["contact_friction"])
        return {"adhesion_coefficient": float(mu)}, {"adhesion_coefficient": 0.002}

    table = RunTable.run(one_run, {"friction_angle": 24.0, "contact_friction": 0.3},
                         conditions, resolution={"spacing_m": 0.0075})
    again = RunTable.load(table.save(tmp_path / "runs.json"))
    mean, se = again({"friction_angle": 24.0, "contact_friction": 0.3}, conditions[::-1])
    want = toy_mu(np.array([c["slip_ratio"] for c in conditions[::-1]]),
                  np.array([c["load_N"] for c in conditions[::-1]]), 24.0, 0.3)
    np.testing.assert_allclose(mean, want, rtol=1e-12)
    assert again.resolution == {"spacing_m": 0.0075}
    with pytest.raises(InputError, match="friction_angle = 24.0"):
        again({"friction_angle": 25.0, "contact_friction": 0.3}, conditions)
    with pytest.raises(InputError, match="no stored run"):
        again({"friction_angle": 24.0, "contact_friction": 0.3}, [{"slip_ratio": 0.33,
                                                                   "load_N": 4535.0}])


@pytest.mark.slow
def test_plate_runner_reads_a_real_sph_plate_run():
    """One real SPH plate run through the runner (9 s on 2 cores): a whole
    curve per run, positive pressures, and a lattice-ripple SE well below them."""
    from snowtire.calibration.emulator import plate_runner
    z = np.array([0.01, 0.02, 0.03])
    run = plate_runner(z, bed=(0.2, 0.2, 0.1), spacing=0.0125, plate_width=0.1)
    out, se = run({"friction_angle": 22.0, "cohesion": 1500.0})
    p, s = out["pressure_Pa"], se["pressure_Pa"]
    assert p.shape == z.shape and np.all(p > 0) and np.all(s < 0.2 * p), (p, s)


def test_a_vague_emulator_gives_inconclusive_not_no_discrepancy():
    """Eight runs over five inputs: the emulator's sd exceeds the data's noise,
    every tuning looks consistent, and the diagnosis must not call that a pass."""
    X = latin_hypercube(INPUTS, 8, seed=3, baseline_fraction=1 / 3)
    vague = run_design(toy_runner, INPUTS, X, test_type="tire_traction",
                       fixed={"inflation_Pa": 0.25e6})
    d = diagnose_emulated(measured(seed=2), vague)
    assert d.info["emulator_sd_over_noise"] > 2.0
    assert d.outcome == "inconclusive" and d.info["emulator_limited"], d.summary()


# --------------------------------------- the stored drive design of the notebook
def test_stored_drive_design_has_an_honest_emulator():
    """The 30 reduced drives behind notebooks/tire_interlocking.ipynb (made by
    notebooks/data/make_tire_design.py): the emulator's leave-one-run-out sd
    covers the held-out drives about as often as it claims, and the second
    resolution's runs were made at a finer spacing than the design's."""
    from snowtire.calibration.emulator import EXAMPLES, RunTable
    em = Emulator.load(EXAMPLES / "tire_design_12.5mm.json")
    assert em.X.shape == (30, 5) and em.resolution["spacing_m"] == 0.0125
    assert (em.X[:, 2] == 0.0).sum() == 10                 # a third on the baseline face
    v = em.validation()["adhesion_coefficient"]
    assert v["coverage_2sd"] >= 0.8 and v["rms_error"] < 0.5 * v["output_sd"], v
    check = RunTable.load(EXAMPLES / "tire_resolution_check_10mm.json")
    assert check.resolution["spacing_m"] < em.resolution["spacing_m"]
