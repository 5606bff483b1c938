"""Baseline calibration on lab tests (issue 11): snowtire.calibration.fit.

Synthetic data come from the package's material-point driver
(material_point.triaxial / oedometer / simple_shear) at KNOWN parameters, with
2 % noise (fixed seeds); the fit must recover the parameters within 3 of its
own standard errors, and to ~1e-4 from noise-free data.  The phi-c correlation
is checked against the design: one confining pressure cannot separate phi from
c (the failure deviator q_f = a(phi) sigma_3 + b(phi, c) gives one number), three
can.  Budget: ~15 s on one thread (measured 9 s before the cluster-robust test, which adds
4.6 s for two 15-experiment fits; each small fit ~1-1.5 s: 5 starts,
~0.5-1 ms per path).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import snowtire as st
from snowtire import material_point as mp
from snowtire.calibration import (
    Curve,
    Experiment,
    MeasuredData,
    MeasuredDataWarning,
    calibrate,
    load_measurements,
    predict,
)
from snowtire.calibration.fit import MAX_INCREMENT, PARAMETERS

TRUE = {"youngs_modulus": 8.0e6, "poisson_ratio": 0.25, "friction_angle": 24.0,
        "cohesion": 3.0e3, "dilatancy_angle": 6.0}
SNOW = st.SnowMaterial(**TRUE)
N = 30                          # points per curve
SHEAR_STEPS = 400               # gamma 0.1 in steps of MAX_INCREMENT, sampled every 10


def synthetic(s3s=(10e3, 20e3, 40e3), vol=True, oed=True, shear=True, noise=0.02, seed=1,
              give_sigma=True, replicates=1, abs_noise=None, offset=0.0):
    """MeasuredData from the driver at TRUE: noise = fraction of each curve's
    largest |y| (or abs_noise {y_name: sigma}), y_sigma written when give_sigma;
    offset: a per-curve offset, that fraction of the curve's largest |y| times
    one normal draw per curve (a specimen's seating error; not in y_sigma)."""
    rng = np.random.default_rng(seed)
    exps, obs = [], {}

    def add(eid, tt, cond, curves):
        exps.append(Experiment(eid, tt, 350.0, cond))
        out = []
        for xn, x, yn, y in curves:
            s = abs_noise[yn] if abs_noise else noise * float(np.max(np.abs(y)))
            yy = y + s * rng.standard_normal(y.size)
            if offset:
                yy = yy + offset * float(np.max(np.abs(y))) * rng.standard_normal()
            out.append(Curve(xn, x, yn, yy, np.full(y.size, s) if give_sigma and s else None))
        obs[eid] = out

    for k in range(replicates):
        for i, s3 in enumerate(s3s):
            r = mp.triaxial(SNOW, s3, 0.05, n_points=N)
            x = r.axial_strain[r.reference_row + 1:]
            cs = [("axial_strain", x, "deviatoric_stress_Pa", r.deviator[r.reference_row + 1:])]
            if vol:
                cs.append(("axial_strain", x, "volumetric_strain",
                           r.volumetric_strain[r.reference_row + 1:]))
            add(f"T{i}-{k}", "triaxial", {"confining_pressure_Pa": s3}, cs)
        if oed:
            r = mp.oedometer(SNOW, 0.05, n_points=N)
            add(f"O-{k}", "oedometer", {}, [("axial_strain", r.axial_strain[1:],
                                             "axial_stress_Pa", r.axial_stress[1:])])
        if shear:
            h = 0.02
            assert 0.1 / SHEAR_STEPS == MAX_INCREMENT
            r = mp.simple_shear(SNOW, 20e3, 0.1, n_points=SHEAR_STEPS)
            g = np.linspace(0.0, 0.1, SHEAR_STEPS + 1)[10::10]
            add(f"S-{k}", "direct_shear", {"normal_stress_Pa": 20e3, "specimen_height_m": h},
                [("shear_displacement_m", g * h, "shear_stress_Pa",
                  r.stress[r.reference_row + 10::10, 5])])
    return MeasuredData(exps, obs)


def z_scores(res):
    return {k: (res.parameters[k] - TRUE[k]) / res.standard_errors[k] for k in TRUE}


def test_model_reproduces_the_driver():
    """predict() runs the same paths as material_point (triaxial and oedometer to
    1e-9: the driver does not depend on the step there; simple shear on the same steps)."""
    d = synthetic(noise=0.0)
    p = predict(SNOW, d)
    for eid, curves in d.observations.items():
        for yn, c in curves.items():
            assert np.max(np.abs(p[eid][yn] - c.y)) <= 1e-9 * np.max(np.abs(c.y)), (eid, yn)


def test_noisy_data_recovered_within_three_standard_errors():
    """2 % noise with y_sigma given.  Measured (seed 1): E 7.90e6 +- 7.8e4 Pa,
    nu 0.2536 +- 0.0032, phi 23.966 +- 0.072 deg, c 2983 +- 40 Pa, psi 5.998 +- 0.019 deg
    (z = -1.2, 1.1, -0.5, -0.4, -0.1); chi2_reduced 0.85 on 245 dof.  Over 40 seeds
    the z-scores had SD 0.76-0.91 and 95-100 % of them within 2."""
    res = calibrate(synthetic())
    assert not res.unconstrained and set(res.free) == set(PARAMETERS)
    z = z_scores(res)
    assert all(abs(v) < 3.0 for v in z.values()), z
    assert 0.7 < res.chi2_reduced < 1.3
    assert res.dof == sum(len(c) for d in res.residuals.values() for c in d.values()) - 5
    assert res.noise_source["T0-0"] == {"deviatoric_stress_Pa": "given",
                                        "volumetric_strain": "given"}
    m = res.material
    assert isinstance(m, st.SnowMaterial) and m.friction_angle == res.parameters["friction_angle"]
    # the correlation matrix is one, symmetric, and phi-c is reported explicitly
    c = res.correlation
    np.testing.assert_allclose(np.diag(c), 1.0, rtol=1e-12)
    np.testing.assert_allclose(c, c.T, atol=1e-12)
    assert res.phi_c_correlation == res.correlation_of("friction_angle", "cohesion") < -0.5
    json.dumps(res.to_dict())


def test_noise_free_data_recovered_to_1e4():
    """No noise and no y_sigma (the residual route, which makes sigma ~ 1e-12 of
    the curves): measured relative errors ~1e-11."""
    res = calibrate(synthetic(noise=0.0))
    for k, v in TRUE.items():
        assert res.parameters[k] == pytest.approx(v, rel=1e-4), k
    assert res.noise_source["O-0"] == {"axial_stress_Pa": "residuals"}


def test_phi_c_correlation_falls_with_three_confining_pressures():
    """Triaxial curves (q and volumetric strain) only.  One confining pressure
    (20 kPa): after yield q = q_f, one number for two parameters, so phi and c are
    exactly degenerate: measured rho = -1.000 and both flagged unconstrained.
    Three (0, 20, 40 kPa): measured rho = -0.48 and both constrained (with
    10/20/40 kPa it was -0.88: a design without the unconfined test separates
    them less)."""
    one = calibrate(synthetic(s3s=(20e3,), oed=False, shear=False))
    three = calibrate(synthetic(s3s=(0.0, 20e3, 40e3), oed=False, shear=False))
    assert one.phi_c_correlation < -0.9
    assert {"friction_angle", "cohesion"} <= set(one.unconstrained)
    assert one.standard_errors["friction_angle"] is None
    assert "cohesion" in one.unconstrained["friction_angle"]       # names the partner
    assert abs(three.phi_c_correlation) < 0.7 < abs(one.phi_c_correlation)
    assert not three.unconstrained
    z = z_scores(three)
    assert all(abs(v) < 3.0 for v in z.values()), z


def test_dilatancy_flagged_without_volumetric_data():
    """Deviator only, three confining pressures: after yield q does not depend on
    psi (or, before it, on nu), so both are flagged and get no SE; phi, c and E
    stay constrained and within 3 SE."""
    res = calibrate(synthetic(s3s=(0.0, 20e3, 40e3), vol=False, oed=False, shear=False))
    assert "dilatancy_angle" in res.unconstrained
    assert "poisson_ratio" in res.unconstrained
    assert res.standard_errors["dilatancy_angle"] is None
    for k in ("youngs_modulus", "friction_angle", "cohesion"):
        assert abs(res.parameters[k] - TRUE[k]) < 3 * res.standard_errors[k], k


def test_fixed_parameters():
    """Fixing nu and psi at their true values (one by value, one by name from
    `material`) leaves three free parameters, recovered within 3 SE."""
    mat = st.SnowMaterial(density=350.0, dilatancy_angle=TRUE["dilatancy_angle"])
    res = calibrate(synthetic(shear=False), fixed={"poisson_ratio": 0.25}, material=mat)
    assert res.free == tuple(PARAMETERS)[:1] + tuple(PARAMETERS)[2:]
    res2 = calibrate(synthetic(shear=False), fixed=["dilatancy_angle"], material=mat,
                     starts=[{"friction_angle": 30.0, "cohesion": 1e3}])
    assert res.parameters["poisson_ratio"] == 0.25 and res.standard_errors["poisson_ratio"] is None
    assert res2.parameters["dilatancy_angle"] == 6.0 and "dilatancy_angle" not in res2.free
    for r in (res, res2):
        for k in r.free:
            assert abs(r.parameters[k] - TRUE[k]) < 3 * r.standard_errors[k], k


def test_noise_from_residuals_per_curve_type():
    """Without y_sigma or replicates each curve type's sigma is its residual RMS
    with n (1 - p/n) degrees of freedom: a known absolute noise is recovered
    (~10 %, 90 points per triaxial type) and chi2_reduced is 1 by construction."""
    noise = {"deviatoric_stress_Pa": 400.0, "volumetric_strain": 2e-4,
             "axial_stress_Pa": 3e3, "shear_stress_Pa": 250.0}
    res = calibrate(synthetic(give_sigma=False, abs_noise=noise, seed=5))
    assert res.noise_source["T1-0"]["deviatoric_stress_Pa"] == "residuals"
    assert res.chi2_reduced == pytest.approx(1.0, rel=1e-3)
    for eid, yn in (("T0-0", "deviatoric_stress_Pa"), ("T0-0", "volumetric_strain")):
        assert res.sigma[eid][yn][0] == pytest.approx(noise[yn], rel=0.2)
    z = z_scores(res)
    assert all(abs(v) < 3.0 for v in z.values()), z


def test_noise_from_replicates():
    """Two replicates of each test and no y_sigma: each set's pooled replicate
    sigma weights its curves."""
    res = calibrate(synthetic(give_sigma=False, replicates=2, s3s=(0.0, 20e3, 40e3),
                              shear=False, abs_noise={"deviatoric_stress_Pa": 400.0,
                                                      "volumetric_strain": 2e-4,
                                                      "axial_stress_Pa": 3e3}))
    assert res.noise_source["T0-1"] == {"deviatoric_stress_Pa": "replicates",
                                        "volumetric_strain": "replicates"}
    s = res.sigma["T0-0"]["deviatoric_stress_Pa"]
    assert s[0] == s[-1] == res.sigma["T0-1"]["deviatoric_stress_Pa"][0]
    assert s[0] == pytest.approx(400.0, rel=0.35)         # 29 dof: SE 13 %
    z = z_scores(res)
    assert all(abs(v) < 3.0 for v in z.values()), z


def test_verdict_does_not_depend_on_units_or_row_order(tmp_path):
    """The same data written in kPa with the rows reversed give the same fit (to a
    small fraction of the SE: the residual has kinks where a point crosses the
    yield strain q_f / E, and least squares stops on xtol a little apart)."""
    d = synthetic(s3s=(0.0, 20e3, 40e3), oed=False, shear=False)
    d.save(tmp_path / "pa")
    exp = (tmp_path / "pa" / "experiments.csv").read_text().splitlines()
    obs = (tmp_path / "pa" / "observations.csv").read_text().splitlines()
    conv = []
    for line in obs[1:]:
        eid, xn, x, yn, y, s = line.split(",")
        if yn.endswith("_Pa"):
            yn, y, s = yn[:-3] + "_kPa", repr(float(y) / 1e3), repr(float(s) / 1e3)
        conv.append(",".join([eid, xn, x, yn, y, s]))
    (tmp_path / "kpa").mkdir()
    (tmp_path / "kpa" / "experiments.csv").write_text("\n".join([exp[0]] + exp[:0:-1]) + "\n")
    (tmp_path / "kpa" / "observations.csv").write_text("\n".join([obs[0]] + conv[::-1]) + "\n")
    start = [{"friction_angle": 20.0, "cohesion": 2e3}]
    a = calibrate(load_measurements(tmp_path / "pa"), starts=start)
    b = calibrate(load_measurements(tmp_path / "kpa"), starts=start)
    for k in PARAMETERS:       # measured: E differs by 2e-5 relative = 0.002 SE
        assert abs(b.parameters[k] - a.parameters[k]) < 0.01 * a.standard_errors[k], k
    assert b.chi2 == pytest.approx(a.chi2, rel=1e-6)


def test_plate_and_tire_data_are_skipped_or_refused():
    d = synthetic(s3s=(20e3,), vol=False, oed=False, shear=False, noise=0.0)
    plate = Experiment("P1", "plate_sinkage", 300.0, {"plate_width_m": 0.2})
    tire = Experiment("W1", "tire_traction", 300.0, {"load_N": 4535.0, "inflation_Pa": 2.5e5,
                                                     "speed_m_s": 8.33, "snow_depth_m": 0.0375,
                                                     "tread": "radial"})
    obs = {"P1": [Curve("sinkage_m", np.array([0.01, 0.02]), "pressure_Pa",
                        np.array([1e4, 2e4]))],
           "W1": [Curve("slip_ratio", np.array([0.1, 0.2]), "adhesion_coefficient",
                        np.array([0.2, 0.25]))]}
    only = MeasuredData([plate, tire], obs)
    with pytest.raises(st.InputError, match="needs the emulator route"):
        calibrate(only)
    mixed = MeasuredData(list(d.experiments.values()) + [plate, tire],
                         {**d.observations, **obs})
    with pytest.warns(MeasuredDataWarning, match="emulator route"):
        res = calibrate(mixed, fixed={"poisson_ratio": 0.25, "dilatancy_angle": 0.0,
                                      "friction_angle": 24.0},
                        starts=[{"cohesion": 1e3}])
    assert res.skipped == ("P1", "W1") and set(res.residuals) == {"T0-0"}
    assert res.parameters["cohesion"] == pytest.approx(TRUE["cohesion"], rel=1e-6)


def test_bounds_and_start_checks():
    d = synthetic(s3s=(20e3,), vol=False, oed=False, shear=False)
    with pytest.raises(st.InputError, match=r"fixed\['cohesion'\] must lie in \[0, 50000\]"):
        calibrate(d, fixed={"cohesion": 6e4})
    with pytest.raises(st.InputError, match="every parameter is fixed"):
        calibrate(d, fixed=list(PARAMETERS))
    with pytest.raises(st.InputError, match="starts.*'youngs_modulus' is fixed"):
        calibrate(d, fixed=["youngs_modulus"], starts=[{"youngs_modulus": 1e7}])
    assert math.isnan(calibrate(d, fixed=["cohesion", "poisson_ratio", "dilatancy_angle"],
                                starts=[{}]).phi_c_correlation)


def test_standard_errors_by_experiment_see_per_curve_offsets():
    """A per-curve offset (3 % of the curve's scale) on top of 0.5 % point noise
    correlates the ~30 points of a curve.  The plain SEs (points independent,
    scaled by chi2_reduced) cannot see that; the cluster-robust ones (over the
    15 experiments) must come out larger, by about sqrt(points per curve) for a
    level-like parameter.  With independent noise only the two agree within a
    factor 2 (the cluster-robust estimate scatters with 15 clusters)."""
    iid = calibrate(synthetic(noise=0.02, replicates=3, seed=3))
    off = calibrate(synthetic(noise=0.005, offset=0.03, replicates=3, seed=3))
    for name in PARAMETERS:
        a, b = iid.standard_errors[name], iid.standard_errors_by_experiment[name]
        assert 0.5 < b / a < 2.0, (name, a, b)
    ratios = {n: off.standard_errors_by_experiment[n] / off.standard_errors[n]
              for n in PARAMETERS}
    assert ratios["cohesion"] > 2.0 and ratios["friction_angle"] > 2.0, ratios
    assert set(off.to_dict()["standard_errors_by_experiment"]) == set(PARAMETERS)
