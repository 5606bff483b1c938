"""The discrepancy test-data generator (tests/discrepancy_data) is fair, its
mechanisms are what design.py says, and its output is valid measured data.

(a) fairness first: with no mechanism and no noise the generator's independent
    material point reproduces the package's material_point paths and
    calibration.fit.predict to ~1e-10 of each curve's scale, far below the 1-3 %
    noise (measured, max |difference| / max |y|: against material_point triaxial
    q 6e-11, volumetric strain 2e-10, oedometer 1e-15, simple shear 7e-11; against
    predict on a whole dataset q 5e-11, volumetric strain 2e-10, oedometer 2e-15,
    direct shear 4e-11; the driver tolerances are 1e-10 and 1e-11);
(b) each mechanism moves the curves by more than the noise somewhere in the
    design, follows its stated form, stays inside the literature range, and with
    effect 0 reproduces the baseline exactly;
(c) the folder loads with load_measurements, every covariate varies, the design
    is a full factorial, replicates and batches exist, the noise is as stated;
(d) the seeds are fixed and the data are reproducible (same seed -> same bytes).
"""
from __future__ import annotations

import ast
import filecmp
import itertools
import math
import os
import warnings

import numpy as np
import pytest
from discrepancy_data import design as D
from discrepancy_data import generator as G

import snowtire as st
from snowtire import material_point as mp
from snowtire.calibration import load_measurements, predict, replicate_noise, replicate_sets

#: fairness tolerance: relative to the curve's scale (max |y|); the noise is 1-3 %
FAIR_RTOL = 1e-8
#: coarse steps for the generator-against-itself checks (the baseline and the
#: mechanism dataset use the same steps)
COARSE = 1e-3
SEED = D.NULL_SEEDS_CI[0]


def _material(b: G.Baseline) -> st.SnowMaterial:
    return st.SnowMaterial(**b.as_dict())


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _mohr_coulomb_q(s3, phi_deg, c):
    """Triaxial-compression failure deviator of Mohr-Coulomb (the compression cone)."""
    s = math.sin(math.radians(phi_deg))
    n = (1 + s) / (1 - s)
    return s3 * (n - 1) + 2 * c * math.sqrt(n)


@pytest.fixture(scope="module")
def baseline_set(tmp_path_factory):
    """The default dataset of the first CI null seed, written once."""
    ds = G.generate(SEED)
    folder = ds.write(str(tmp_path_factory.mktemp("null") / "data"))
    return ds, folder


@pytest.fixture(scope="module")
def coarse_baseline():
    """Triaxial and oedometer (every mechanism shows there), coarse steps."""
    return G.generate(SEED, noise=False, replicates=False, max_increment=COARSE,
                      test_types=("triaxial", "oedometer"))


# ---------------------------------------------------------------------------
# (a) fairness
# ---------------------------------------------------------------------------

FAIR_CASES = [
    G.Baseline(),                                                  # the nominal set
    G.Baseline(5.5e6, 0.25, 23.0, 2.0e3, 3.0),                     # dilatant
    G.Baseline(8.0e6, 0.2, 30.0, 0.0, 0.0),                        # cohesionless
    G.Baseline(2.0e7, 0.3, 28.0, 4.0e3, 10.0),                     # shifted, strongly dilatant
]


@pytest.mark.parametrize("base", FAIR_CASES, ids=["nominal", "dilatant", "c0", "shifted"])
def test_fairness_against_material_point(base):
    """FIRST: no mechanism, no noise: the generator's triaxial, oedometer and
    simple shear equal material_point's for the same parameters and steps."""
    mat = _material(base)
    model = G.SnowPoint(base, n=2)
    n = 80
    s3 = np.array([8.0e3, 60.0e3])
    figs = {}
    e = np.linspace(0.0, 0.08, n + 1)
    gen = G.run_triaxial(model, s3, e)
    for j, s in enumerate(s3):
        r = mp.triaxial(mat, s, 0.08, n)
        nc = r.reference_row
        figs["triaxial q"] = max(figs.get("triaxial q", 0),
                                 _rel(gen["deviatoric_stress_Pa"][j], r.deviator[nc:]))
        figs["triaxial ev"] = max(figs.get("triaxial ev", 0),
                                  _rel(gen["volumetric_strain"][j], r.volumetric_strain[nc:]))
    r = mp.oedometer(mat, 0.1, n)
    figs["oedometer"] = _rel(G.run_oedometer(model, np.linspace(0, 0.1, n + 1))
                             ["axial_stress_Pa"][0], r.axial_stress)
    gen = G.run_simple_shear(model, s3, np.linspace(0.0, 0.1, n + 1))
    for j, s in enumerate(s3):
        r = mp.simple_shear(mat, s, 0.1, n)
        figs["simple shear"] = max(figs.get("simple shear", 0),
                                   _rel(gen["shear_stress_Pa"][j], r.stress[r.reference_row:, 5]))
    print(f"fairness {base}: " + ", ".join(f"{k} {v:.1e}" for k, v in figs.items()))
    assert max(figs.values()) < FAIR_RTOL, figs


def test_fairness_against_calibration_predict(baseline_set):
    """The whole chain: the noise-free curves of a generated dataset (its real
    x grids, direct shear via the specimen height) equal calibration.predict of
    the data folder with the dataset's baseline parameters."""
    ds, folder = baseline_set
    data = load_measurements(folder)
    pred = predict(st.SnowMaterial(**ds.truth["baseline"]), data)
    worst = {}
    for eid, curves in pred.items():
        tt = data.experiments[eid].test_type
        for yn, y in curves.items():
            key = f"{tt}/{yn}"
            worst[key] = max(worst.get(key, 0.0), _rel(y, ds.clean[eid][yn]))
    print("fairness via predict: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    assert len(worst) == 4
    assert max(worst.values()) < FAIR_RTOL, worst


def test_generator_does_not_import_the_package():
    """generator.py (and design.py) import neither snowtire nor its core."""
    here = os.path.join(os.path.dirname(__file__), "discrepancy_data")
    for name in ("generator.py", "design.py", "__init__.py"):
        tree = ast.parse(open(os.path.join(here, name), encoding="utf-8").read())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""]
            else:
                continue
            assert not any(m.split(".")[0] in ("snowtire", "_core") for m in mods), (name, mods)


# ---------------------------------------------------------------------------
# (b) the mechanisms
# ---------------------------------------------------------------------------

def _max_z(ds, ref, point=D.NOISE["point"][1]):
    """Largest |change| over the largest noise sd (3 % per point and the floor)."""
    z = 0.0
    for eid, curves in ds.clean.items():
        for yn, y in curves.items():
            y0 = ref.clean[eid][yn]
            sd = np.sqrt((point * y0) ** 2 + (D.NOISE["floor"] * np.abs(y0).max()) ** 2)
            z = max(z, float((np.abs(y - y0) / sd).max()))
    return z


@pytest.mark.parametrize("name", D.MECHANISM_NAMES)
def test_mechanism_exceeds_noise_and_zero_effect_is_baseline(name, coarse_baseline):
    """The smaller design effect moves some curve by more than 3 sd of the largest
    noise; effect 0 gives the baseline dataset bit for bit (with its noise)."""
    small = D.MECHANISMS[name]["effects"][0]
    ds = G.generate(SEED, name, small, noise=False, replicates=False, max_increment=COARSE,
                    test_types=coarse_baseline.truth["test_types"])
    z = _max_z(ds, coarse_baseline)
    print(f"{name} effect {small}: max change {z:.1f} noise sd")
    assert z > 3.0
    zero = G.generate(SEED, name, 0.0, noise=True, replicates=False, max_increment=COARSE,
                      test_types=("oedometer",))
    base = G.generate(SEED, None, noise=True, replicates=False, max_increment=COARSE,
                      test_types=("oedometer",))
    assert zero.observations == base.observations
    assert zero.experiments == base.experiments


_CONT = dict(x=G.x_points("triaxial", 12), confining_pressure=[8e3, 80e3],
             density=[300.0, 420.0], temperature=[-14.0, -2.0], strain_rate=[1e-5, 8e-4],
             max_increment=COARSE)


@pytest.fixture(scope="module")
def nominal_triaxial():
    return G.simulate("triaxial", G.Baseline(), None, **_CONT)


@pytest.mark.parametrize("name", D.MECHANISM_NAMES)
def test_mechanism_is_continuous_at_zero(name, nominal_triaxial):
    """A tiny effect (1e-6 of the range's low end) changes the curves by ~1e-6:
    the mechanism nests the baseline continuously, not only at 0."""
    tiny = G.Mechanism(name, 1e-6 * D.MECHANISMS[name]["range"][0])
    b = G.simulate("triaxial", G.Baseline(), tiny, **_CONT)
    for yn, a in nominal_triaxial.items():
        assert _rel(b[yn], a) < 1e-4, yn


def _triaxial_end(base, mech, s3, x=None, **cov):
    x = G.x_points("triaxial", 20) if x is None else x
    out = G.simulate("triaxial", base, mech, x=x, confining_pressure=s3,
                     max_increment=COARSE, **cov)
    return x, out["deviatoric_stress_Pa"], out["volumetric_strain"]


def test_density_modulus_form():
    """E = E0 exp(b (rho - rho_ref)): the elastic slope scales so; strength does not."""
    b = D.MECHANISMS["density_modulus"]["effects"][1]
    base, rho = G.Baseline(), np.array([300.0, 350.0, 420.0])
    x, q0, _ = _triaxial_end(base, None, 20e3, density=rho)
    x, q, _ = _triaxial_end(base, G.Mechanism("density_modulus", b), 20e3, density=rho)
    ratio = q[:, 0] / q0[:, 0]                          # first point is elastic
    np.testing.assert_allclose(ratio, np.exp(b * (rho - D.REFERENCE["density_kg_m3"])),
                               rtol=1e-9)
    np.testing.assert_allclose(q[:, -1], q0[:, -1], rtol=1e-9)
    np.testing.assert_allclose(q0[:, 0], base.youngs_modulus * -np.log1p(-x[0]), rtol=1e-9)


def test_temperature_form():
    """E x exp(-a dT) (elastic slope), c x exp(-a dT / 2) (Mohr-Coulomb plateau)."""
    a = D.MECHANISMS["temperature"]["effects"][1]
    base, temp = G.Baseline(), np.array([-15.0, -8.0, -2.0])
    dT = temp - D.REFERENCE["temperature_C"]
    _, q0, _ = _triaxial_end(base, None, 20e3, temperature=temp)
    _, q, _ = _triaxial_end(base, G.Mechanism("temperature", a), 20e3, temperature=temp)
    np.testing.assert_allclose(q[:, 0] / q0[:, 0], np.exp(-a * dT), rtol=1e-9)
    c = base.cohesion * np.exp(-0.5 * a * dT)
    mc = [_mohr_coulomb_q(20e3, base.friction_angle, ci) for ci in c]
    np.testing.assert_allclose(q[:, -1], mc, rtol=1e-8)
    assert q[0, -1] > q[1, -1] > q[2, -1]             # stronger when colder


def test_rate_dependence_form():
    """alpha, k x (rate / rate_ref)^m: the plateau is the Drucker-Prager one of the
    scaled cone, sqrt(3) F (k + 3 alpha s3) / (1 - sqrt(3) F alpha)."""
    m = D.MECHANISMS["rate_dependence"]["effects"][1]
    base, rate, s3 = G.Baseline(), np.array([1e-5, 1e-4, 1e-3]), 30e3
    _, q, _ = _triaxial_end(base, G.Mechanism("rate_dependence", m), s3, strain_rate=rate)
    alpha, k = G.cone_alpha_k(base.friction_angle, base.cohesion)
    F = (rate / D.REFERENCE["strain_rate_1_s"]) ** m
    qf = math.sqrt(3) * F * (k + 3 * alpha * s3) / (1 - math.sqrt(3) * F * alpha)
    np.testing.assert_allclose(q[:, -1], qf, rtol=1e-8)
    np.testing.assert_allclose(q[1, -1], _mohr_coulomb_q(s3, base.friction_angle,
                                                         base.cohesion), rtol=1e-8)
    # 100x rate: F ratio 100^m = 1.74, amplified by friction (p grows with q) to 2.2
    assert 1.74 < q[2, -1] / q[0, -1] < 2.5


def test_curved_envelope_form():
    """sqrt(J2)_f = 3 alpha (p_r + p_t) ((p + p_t) / (p_r + p_t))^(1 - b): the
    plateau solves q / sqrt(3) = Y(s3 + q / 3); secant friction falls with p."""
    b = D.MECHANISMS["curved_envelope"]["effects"][1]
    base, s3 = G.Baseline(), np.array([5e3, 20e3, 60e3, 120e3])
    _, q, _ = _triaxial_end(base, G.Mechanism("curved_envelope", b), s3)
    alpha, k = G.cone_alpha_k(base.friction_angle, base.cohesion)
    pt, pr = k / (3 * alpha), D.REFERENCE["mean_stress_Pa"]
    expect = []
    for s in s3:
        lo, hi = 0.0, 1e7
        for _ in range(200):                            # bisection on the plateau
            qm = 0.5 * (lo + hi)
            y = 3 * alpha * (pr + pt) * ((s + qm / 3 + pt) / (pr + pt)) ** (1 - b)
            lo, hi = (qm, hi) if qm / math.sqrt(3) < y else (lo, qm)
        expect.append(0.5 * (lo + hi))
    np.testing.assert_allclose(q[:, -1], expect, rtol=1e-8)
    mc = np.array([_mohr_coulomb_q(s, base.friction_angle, base.cohesion) for s in s3])
    ratio = q[:, -1] / mc
    assert ratio[0] > 1.0 > ratio[-1] and np.all(np.diff(ratio) < 0)


def test_cohesion_softening_form():
    """Peak near Mohr-Coulomb with c + dc, then softening to the baseline c; the
    drop is largest at low confinement (the intercept)."""
    dc = D.MECHANISMS["cohesion_softening"]["effects"][1]
    base, s3 = G.Baseline(), np.array([5e3, 80e3])
    x = np.concatenate([np.linspace(2e-4, 0.03, 100), np.linspace(0.032, 0.08, 12)])
    _, q, _ = _triaxial_end(base, G.Mechanism("cohesion_softening", dc), s3, x=x)
    peak = np.array([_mohr_coulomb_q(s, base.friction_angle, base.cohesion + dc) for s in s3])
    res = np.array([_mohr_coulomb_q(s, base.friction_angle, base.cohesion) for s in s3])
    assert np.all(q.max(axis=1) <= peak * (1 + 1e-9))
    assert np.all(q.max(axis=1) >= res + 0.9 * (peak - res))
    np.testing.assert_allclose(q[:, -1], res, rtol=2e-3)
    drop = q.max(axis=1) / q[:, -1]
    assert drop[0] > drop[1] > 1.0 and drop[0] < 2.5


def test_interlocking_form():
    """A friction peak above the critical state with dilation (Bolton), back to
    the baseline plateau; the excess grows with confinement (a slope effect)."""
    dphi = D.MECHANISMS["interlocking"]["effects"][1]
    base, s3 = G.Baseline(), np.array([10e3, 80e3])
    _, q0, ev0 = _triaxial_end(base, None, s3)
    _, q, ev = _triaxial_end(base, G.Mechanism("interlocking", dphi), s3)
    crit = np.array([_mohr_coulomb_q(s, base.friction_angle, base.cohesion) for s in s3])
    top = np.array([_mohr_coulomb_q(s, base.friction_angle + dphi, base.cohesion) for s in s3])
    assert np.all(q.max(axis=1) > crit * 1.1) and np.all(q.max(axis=1) <= top * (1 + 1e-9))
    np.testing.assert_allclose(q[:, -1], crit, rtol=2e-2)
    assert np.all(ev[:, -1] < ev0[:, -1] - 2e-3)          # dilation
    assert (q.max(axis=1) - crit)[1] > 2 * (q.max(axis=1) - crit)[0]


def test_densification_form():
    """Oedometer with the cap (psi = 0): the end state satisfies
    eps_v = p / K + lambda ln(1 + p / p_y); the stress is snow-like (tens of kPa
    at 10 %), far below the cap-free cone; triaxial contraction grows with s3."""
    lam = D.MECHANISMS["densification"]["effects"][1]
    py = D.MECHANISMS["densification"]["shape"]["compaction_pressure_Pa"]
    base = G.Baseline()
    model = G.SnowPoint(base, G.Mechanism("densification", lam), n=1)
    e = np.linspace(0.0, 0.1, 101)
    out = G.run_oedometer(model, e)
    sig = out["state"].sig[0]
    p = -sig[:3].sum() / 3.0
    ev = -math.log1p(-0.1)
    assert abs(p / model.K[0] + lam * math.log1p(p / py) - ev) < 1e-9
    assert out["state"].ecv[0] == pytest.approx(lam * math.log1p(p / py), rel=1e-9)
    sa = out["axial_stress_Pa"][0, -1]
    free = G.run_oedometer(G.SnowPoint(base, n=1), e)["axial_stress_Pa"][0, -1]
    assert 20e3 < sa < 300e3 and sa < 0.5 * free
    _, _, ev0 = _triaxial_end(base, None, np.array([10e3, 75e3]))
    _, _, evc = _triaxial_end(base, G.Mechanism("densification", lam), np.array([10e3, 75e3]))
    extra = evc[:, -1] - ev0[:, -1]
    assert extra[1] > extra[0] > 0 and evc[1, -1] < 0.1


def test_design_effects_inside_literature_ranges():
    for name, spec in D.MECHANISMS.items():
        lo, hi = spec["range"]
        assert len(spec["effects"]) >= 2
        assert all(lo <= e <= hi for e in spec["effects"]), name
        assert spec["source"] and spec["form"] and spec["effect"]
        with pytest.raises(ValueError):
            G.Mechanism(name, 1.01 * hi)
    assert set(D.MECHANISMS) == {"densification", "rate_dependence", "interlocking",
                                 "cohesion_softening", "curved_envelope", "density_modulus",
                                 "temperature"}


# ---------------------------------------------------------------------------
# (c) the measured-data contract, the design and the noise
# ---------------------------------------------------------------------------

def test_output_loads_and_design_is_factorial(baseline_set):
    ds, folder = baseline_set
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # no ignored column, no empty test
        data = load_measurements(folder)
    assert len(data) == ds.truth["n_experiments"] == len(ds.experiments)
    tab = data.table
    types = np.array(tab["test_type"])
    assert set(types) == {"triaxial", "oedometer", "direct_shear"}
    for tt, factors in D.FACTORS.items():
        rows = types == tt
        cols = {f: np.asarray(tab[f], float)[rows] for f in factors}
        for f, v in cols.items():
            assert np.unique(v).size == len(D.LEVELS[f]), (tt, f)          # it varies
        combos = set(zip(*(cols[f] for f in factors)))
        assert len(combos) == math.prod(len(D.LEVELS[f]) for f in factors)  # full factorial
        if tt == "direct_shear":
            assert np.all(np.asarray(tab["specimen_height_m"], float)[rows] > 0)
    # replicates and batches
    sets = replicate_sets(data)
    assert len(sets) >= 5 and all(len(s) >= 2 for s in sets)
    assert {data.experiments[s[0]].test_type for s in sets} >= {"triaxial", "direct_shear"}
    assert len(data.groups) == D.GROUPS
    sizes = [len(v) for v in data.groups.values()]
    assert max(sizes) - min(sizes) <= 1
    assert replicate_noise(data)
    # y_sigma given everywhere, curves complete
    for eid, curves in data.observations.items():
        tt = data.experiments[eid].test_type
        assert set(curves) == set(G.CURVES[tt][1])
        for c in curves.values():
            assert len(c) == D.CURVE_POINTS and c.y_sigma is not None
            assert np.all(np.isfinite(c.y_sigma))


def test_noise_is_as_stated(baseline_set):
    """Realised per-point multiplicative noise and per-curve offsets match the
    levels drawn for the dataset (truth), inside 1-3 % and 0.5-1.5 %."""
    ds, _ = baseline_set
    obs = {}
    for eid, _xn, _x, yn, y, _s in ds.observations:
        obs.setdefault((eid, yn), []).append(y)
    tt_of = {e["experiment_id"]: e["test_type"] for e in ds.experiments}
    floor = D.NOISE["floor"]
    for key, lv in ds.truth["noise"].items():
        assert D.NOISE["point"][0] <= lv["point"] <= D.NOISE["point"][1]
        assert D.NOISE["offset"][0] <= lv["offset"] <= D.NOISE["offset"][1]
        tt, yn = key.split("/")
        ss = ww = npts = 0.0
        means = []
        for eid, curves in ds.clean.items():
            if tt_of[eid] != tt:
                continue
            y0 = curves[yn]
            scale = np.abs(y0).max()
            # w = (y - y0) / scale = (y0 / scale) s_point z + floor z' + s_offset z_curve
            w = (np.array(obs[(eid, yn)]) - y0) / scale
            n = w.size
            ss += ((w - w.mean()) ** 2).sum() * n / (n - 1)
            ww += ((y0 / scale) ** 2).sum()
            npts += n
            means.append(w.mean())
        point = math.sqrt(max(ss - npts * floor ** 2, 0.0) / ww)
        offset = float(np.std(means))
        assert 0.8 * lv["point"] < point < 1.25 * lv["point"], (key, point, lv)
        assert 0.5 * lv["offset"] < offset < 1.5 * math.hypot(lv["offset"], 0.5 * lv["point"]), \
            (key, offset, lv)


# ---------------------------------------------------------------------------
# (d) seeds and reproducibility
# ---------------------------------------------------------------------------

def test_seeds_fixed_and_distinct():
    all_seeds = list(itertools.chain(*D.SEEDS.values()))
    assert set(D.SEEDS) == set(D.MECHANISM_NAMES)
    assert all(len(s) >= 10 for s in D.SEEDS.values())
    assert len(D.NULL_SEEDS_CI) >= 20 and len(D.NULL_SEEDS_SLOW) >= 200
    pools = all_seeds + list(D.NULL_SEEDS_CI) + list(D.NULL_SEEDS_SLOW) + list(D.SHIFTED_SEEDS)
    assert len(pools) == len(set(pools))
    ci = D.cases(ci=True)
    assert len(ci) == sum(len(s) for s in D.SEEDS.values())
    for name in D.MECHANISM_NAMES:
        assert {e for n, e, _ in ci if n == name} == set(D.MECHANISMS[name]["effects"])
    assert len(D.cases(ci=False)) == 2 * len(ci)


def test_same_seed_same_files(baseline_set, tmp_path):
    ds, folder = baseline_set
    again = G.generate(SEED).write(str(tmp_path / "again"))
    for f in ("experiments.csv", "observations.csv"):
        assert filecmp.cmp(os.path.join(folder, f), os.path.join(again, f), shallow=False)
    other = G.generate(SEED + 1, noise=True, replicates=False, max_increment=COARSE,
                       test_types=("oedometer",)).write(str(tmp_path / "other"))
    assert not filecmp.cmp(os.path.join(folder, "observations.csv"),
                           os.path.join(other, "observations.csv"), shallow=False)
    shifted = G.generate(D.SHIFTED_SEEDS[0], shifted=True, replicates=False,
                         max_increment=COARSE, test_types=("oedometer",))
    for k, (lo, hi) in D.SHIFTED_RANGES.items():
        assert lo <= shifted.truth["baseline"][k] <= hi


def test_without_reported_sigma(tmp_path):
    """report_sigma=False leaves y_sigma out (the fit then pools replicate noise)."""
    ds = G.generate(SEED, replicates=False, max_increment=COARSE, test_types=("oedometer",),
                    report_sigma=False)
    data = load_measurements(ds.write(str(tmp_path / "nosigma")))
    assert all(c.y_sigma is None for d in data.observations.values() for c in d.values())


def test_batched_fresh_seed_set_equals_a_separate_one():
    """generate_batch([s1, s2]) (how the diagnosis tests get the fresh-seed test
    set of a truth) gives for s2 what a separate generate(s2, baseline=s1's)
    gives: the same design and noise draws, the same curves to round-off, every
    test type (direct shear at each seed's own specimen height) included."""
    mech, eff = "interlocking", D.MECHANISMS["interlocking"]["effects"][0]
    first, fresh = G.generate_batch([SEED, SEED + 500], mech, eff, replicates=False,
                                    max_increment=COARSE)
    alone = G.generate(SEED + 500, mech, eff, replicates=False, max_increment=COARSE,
                       baseline=first.truth["baseline"])
    assert fresh.experiments == alone.experiments
    assert fresh.truth["specimen_height_m"] != first.truth["specimen_height_m"]
    a = np.array([o[4] for o in fresh.observations])
    b = np.array([o[4] for o in alone.observations])
    assert [o[:4] for o in fresh.observations] == [o[:4] for o in alone.observations]
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    assert fresh.truth["baseline"] == first.truth["baseline"]
    assert fresh.truth["seed"] == SEED + 500
