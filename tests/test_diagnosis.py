"""The discrepancy diagnosis finds what the data hide (issue 11).

Data come from the independent generator in tests/discrepancy_data (no package
import; different functional forms from the package's mechanisms; 1-3 % point
noise plus per-curve offsets; replicates; a factorial design).  Seeds and effect
sizes: design.py.  Decision thresholds: the defaults (calibration/thresholds.py).

The CI ensemble (7 mechanisms x 10 seeds, 20 nulls, 10 shifted baselines) runs
once per session in a process pool (2 workers) at the CI configuration: lab
paths stepped at design.CI_MAX_INCREMENT in both the generator and the
diagnosis (the same discretisation on both sides keeps the test fair).
Budget: about 3 minutes on 2 cores (measured 166 s for the file).  A case's fresh-seed test set
is simulated in the same batch as its dataset (generator.generate_batch) and read
only after the decision.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from discrepancy_data import design as D
from discrepancy_data import generator as G

from snowtire.calibration import load_measurements
from snowtire.calibration._evaluate import LabEvaluator
from snowtire.calibration.diagnosis import OUTCOMES, diagnose, write_diagnosis
from snowtire.materials import SnowMaterial

INC = D.CI_MAX_INCREMENT
SEEDS_PER_MECHANISM = 10


def _material(model: dict) -> SnowMaterial:
    return SnowMaterial(mechanisms=model["mechanisms"], **model["parameters"])


def _fresh_gain(ds, diag_dict) -> float:
    """1 - err_ext / err_base on ``ds``, a fresh-seed dataset of the diagnosed
    truth (new design jitter, replicates and noise) that played no part in the
    decision; err = sum ((y - model) / y_sigma)^2."""
    with tempfile.TemporaryDirectory() as tmp:
        ds.write(tmp)
        data = load_measurements(tmp)
    eids = sorted(data.experiments)
    ev = LabEvaluator(data, eids, INC, threads=1)
    try:
        err = []
        for key in ("baseline", "extended"):
            r = (ev.y - ev(_material(diag_dict[key]))) / ev.y_sigma
            err.append(float(r @ r))
    finally:
        ev.close()
    return 1.0 - err[1] / err[0]


def _one(case):
    kind, mech, effect, seed = case
    fresh = None
    if kind == "shifted":
        ds = G.generate(seed, shifted=True, max_increment=INC)
    elif mech:
        # the fresh-seed test set of the same truth (seed + 500: its own design
        # and noise streams) is simulated in the same batch, and read only
        # after the decision
        ds, fresh = G.generate_batch([seed, seed + 500], mech, effect, max_increment=INC)
    else:
        ds = G.generate(seed, None, None, max_increment=INC)
    with tempfile.TemporaryDirectory() as tmp:
        ds.write(tmp)
        d = diagnose(tmp, max_increment=INC, threads=1)
    out = {"case": case, "outcome": d.outcome, "causes": list(d.causes),
           "gain": d.heldout["gain"], "gain_se": d.heldout["gain_se"],
           "seconds": d.info["seconds"],
           "p": {m: s["rounds"][0]["p_value"] for m, s in d.mechanisms.items()}}
    if mech and d.causes and d.causes[0] == mech:
        out["fresh_gain"] = _fresh_gain(fresh, d.to_dict())
    return out


def _cases():
    cases = []
    for mech in D.MECHANISM_NAMES:
        chosen = [c for c in D.cases(ci=True) if c[0] == mech][:SEEDS_PER_MECHANISM]
        cases += [("mechanism", m, e, s) for m, e, s in chosen]
    cases += [("null", None, 0.0, s) for s in D.NULL_SEEDS_CI]
    cases += [("shifted", None, 0.0, s) for s in D.SHIFTED_SEEDS]
    return cases


@pytest.fixture(scope="session")
def ensemble():
    env = {"OMP_NUM_THREADS": "1"}
    os.environ.update(env)
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_one, _cases(), chunksize=1))
    return results


def _by(results, kind, mech=None):
    return [r for r in results if r["case"][0] == kind and (mech is None or r["case"][1] == mech)]


@pytest.mark.parametrize("mechanism", D.MECHANISM_NAMES)
def test_hidden_mechanism_is_found_first(ensemble, mechanism):
    rs = _by(ensemble, "mechanism", mechanism)
    assert len(rs) == SEEDS_PER_MECHANISM
    hits = [r for r in rs if r["outcome"] == "discrepancy" and r["causes"][:1] == [mechanism]]
    summary = [(r["case"][2], r["case"][3], r["outcome"], r["causes"]) for r in rs]
    assert len(hits) >= 8, summary


@pytest.mark.parametrize("mechanism", D.MECHANISM_NAMES)
def test_gain_of_correct_detections_holds_on_a_fresh_seed(ensemble, mechanism):
    rs = [r for r in _by(ensemble, "mechanism", mechanism) if "fresh_gain" in r]
    assert rs
    for r in rs:
        assert r["gain"] > 2.0 * r["gain_se"]
        assert r["fresh_gain"] > 0.0, (r["case"], r["fresh_gain"])


def test_nulls_give_no_discrepancy(ensemble):
    rs = _by(ensemble, "null")
    assert len(rs) == 20
    outcomes = [r["outcome"] for r in rs]
    assert sum(o == "no_discrepancy" for o in outcomes) >= 17, outcomes
    assert sum(o == "discrepancy" for o in outcomes) <= 3, outcomes


def test_shifted_baselines_accept_no_extension(ensemble):
    rs = _by(ensemble, "shifted")
    assert len(rs) == 10
    for r in rs:
        assert r["causes"] == [], r
        assert r["outcome"] != "discrepancy"


def test_null_score_p_values_are_not_concentrated_near_zero(ensemble):
    # 20 nulls x 7 mechanisms: under the null the one-sided p-values are about
    # uniform; at most FDR-level excess below 0.05 (binomial 140, p 0.05: mean 7,
    # P(X > 16) < 1e-3)
    p = np.array([v for r in _by(ensemble, "null") for v in r["p"].values()])
    assert (p < 0.05).sum() <= 16, np.sort(p)[:20]


def test_one_diagnosis_time_is_reported(ensemble):
    secs = [r["seconds"] for r in ensemble]
    print(f"diagnosis seconds: median {np.median(secs):.2f}, max {max(secs):.2f}, "
          f"n {len(secs)}")
    summary = {}
    for kind, mech in [("mechanism", m) for m in D.MECHANISM_NAMES] + [("null", None),
                                                                       ("shifted", None)]:
        rs = _by(ensemble, kind, mech)
        key = mech or kind
        summary[key] = {
            "n": len(rs), "seconds_median": float(np.median([r["seconds"] for r in rs])),
            "outcomes": {o: sum(r["outcome"] == o for r in rs) for o in OUTCOMES},
            "first_cause_hits": sum(r["causes"][:1] == [mech] for r in rs) if mech else None,
            "extra_causes": sum(len(r["causes"]) > 1 for r in rs),
            "fresh_gain_min": min([r["fresh_gain"] for r in rs if "fresh_gain" in r],
                                  default=None)}
    print("ENSEMBLE " + json.dumps(summary))
    assert all(s > 0 for s in secs)


# ---------------------------------------------------------------------------
# ambiguous: peak-then-softening deviator data at one confining pressure
# ---------------------------------------------------------------------------
# At one confining pressure, interlocking (excess proportional to pressure) and
# cohesion_softening (excess constant) raise the peak alike.  They still differ
# in the strain at which the excess peaks (bond breakage from first yield,
# interlocking mobilised over plastic strain), and a well-sampled curve shows
# it: with 40 points per curve the diagnosis names the hidden one either way
# (second test).  The ambiguity the issue describes is that of a coarsely
# sampled curve, 6 points (a lab reporting the peak region only): there the
# shapes are below the noise, and the outcome must be ``ambiguous``.

def _single_pressure(seed, mechanism, effect, n_points):
    ds = G.generate(seed, mechanism, effect, max_increment=INC, test_types=("triaxial",),
                    levels={"confining_pressure_Pa": (30.0e3,)},
                    y_names=("deviatoric_stress_Pa",), n_points=n_points)
    with tempfile.TemporaryDirectory() as tmp:
        ds.write(tmp)
        return diagnose(tmp, max_increment=INC)


@pytest.mark.parametrize("seed", D.SEEDS["cohesion_softening"][:2])
def test_single_pressure_peak_softening_is_ambiguous(seed):
    d = _single_pressure(seed, "cohesion_softening", 3.0e3, n_points=6)
    assert d.outcome == "ambiguous", d.summary()
    assert set(d.ambiguous["mechanisms"]) == {"interlocking", "cohesion_softening"}
    # the suggested experiment: more confining pressures, the candidate that
    # lowers the cosine between the two fingerprints most (two such coarse
    # curves take it from ~0.999 to ~0.91-0.92)
    sep = d.ambiguous["separating_experiment"]
    assert "confining pressures" in sep["description"], sep
    assert min(c["cosine"] for c in sep["candidates"]) == sep["cosine"]
    assert sep["cosine"] < d.ambiguous["cosine"], sep


@pytest.mark.parametrize("mechanism, effect", [("cohesion_softening", 3.0e3),
                                               ("interlocking", 4.0)])
def test_single_pressure_well_sampled_curves_name_the_hidden_cause(mechanism, effect):
    for seed in D.SEEDS[mechanism][:2]:
        d = _single_pressure(seed, mechanism, effect, n_points=D.CURVE_POINTS)
        assert d.outcome == "discrepancy" and d.causes[:1] == [mechanism], d.summary()
        # the two were compared as near-parallel candidates, not screened apart
        other = ({"interlocking", "cohesion_softening"} - {mechanism}).pop()
        assert d.mechanisms[mechanism]["ambiguity_cosine"] > d.info["thresholds"][
            "ambiguity_cosine"], d.mechanisms[mechanism]
        assert d.mechanisms[other]["ambiguity_cosine"] == d.mechanisms[mechanism][
            "ambiguity_cosine"]


# ---------------------------------------------------------------------------
# metamorphic checks
# ---------------------------------------------------------------------------

def _read(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def _write(path, header, rows):
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _to_kpa(folder):
    h, rows = _read(os.path.join(folder, "experiments.csv"))
    for name in ("confining_pressure_Pa", "normal_stress_Pa"):
        j = h.index(name)
        h[j] = name[:-3] + "_kPa"
        for r in rows:
            r[j] = repr(float(r[j]) / 1e3) if r[j] else ""
    _write(os.path.join(folder, "experiments.csv"), h, rows)
    h, rows = _read(os.path.join(folder, "observations.csv"))
    iy, iv, isg = h.index("y_name"), h.index("y"), h.index("y_sigma")
    for r in rows:
        if r[iy].endswith("_Pa"):
            r[iy] = r[iy][:-3] + "_kPa"
            r[iv] = repr(float(r[iv]) / 1e3)
            r[isg] = repr(float(r[isg]) / 1e3) if r[isg] else ""
    _write(os.path.join(folder, "observations.csv"), h, rows)


def _shuffle_rows(folder):
    rng = np.random.default_rng(7)
    for name in ("experiments.csv", "observations.csv"):
        h, rows = _read(os.path.join(folder, name))
        _write(os.path.join(folder, name), h, [rows[i] for i in rng.permutation(len(rows))])


def _rename(folder, dup=False):
    h, rows = _read(os.path.join(folder, "experiments.csv"))
    i = h.index("experiment_id")
    new = {r[i]: f"renamed-{k:04d}-{r[i][::-1]}" for k, r in enumerate(rows)}
    out = [[new[r[i]] if j == i else v for j, v in enumerate(r)] for r in rows]
    if dup:
        out = rows + out
    _write(os.path.join(folder, "experiments.csv"), h, out)
    h, rows = _read(os.path.join(folder, "observations.csv"))
    i = h.index("experiment_id")
    out = [[new[r[i]] if j == i else v for j, v in enumerate(r)] for r in rows]
    _write(os.path.join(folder, "observations.csv"), h, rows + out if dup else out)


def _extra_column(folder):
    h, rows = _read(os.path.join(folder, "experiments.csv"))
    _write(os.path.join(folder, "experiments.csv"), h + ["operator_shoe_size"],
           [r + ["43"] for r in rows])


METAMORPHIC = {"kPa columns": _to_kpa, "row order": _shuffle_rows, "renamed ids": _rename,
               "irrelevant column": _extra_column}


@pytest.fixture(scope="module", params=[("rate_dependence", 0.05, D.SEEDS["rate_dependence"][0]),
                                        (None, 0.0, D.NULL_SEEDS_CI[0])],
                ids=["rate_dependence", "null"])
def reference(request, tmp_path_factory):
    mech, eff, seed = request.param
    folder = str(tmp_path_factory.mktemp("ref"))
    G.generate(seed, mech, eff if mech else None, max_increment=INC).write(folder)
    return folder, diagnose(folder, max_increment=INC)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("change", list(METAMORPHIC))
def test_verdict_invariant_under(reference, change, tmp_path):
    folder, ref = reference
    new = str(tmp_path / "d")
    shutil.copytree(folder, new)
    METAMORPHIC[change](new)
    d = diagnose(new, max_increment=INC)
    assert (d.outcome, d.causes) == (ref.outcome, ref.causes)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_duplicating_every_experiment_does_not_make_a_null_a_discovery(reference, tmp_path):
    folder, ref = reference
    if ref.causes:
        pytest.skip("the null reference only")
    new = str(tmp_path / "d")
    shutil.copytree(folder, new)
    _rename(new, dup=True)
    d = diagnose(new, max_increment=INC)
    assert d.outcome != "discrepancy" and d.causes == []
    assert d.info["duplicates_dropped"] == ref.info["n_experiments"]


# ---------------------------------------------------------------------------
# the command line and diagnosis.json
# ---------------------------------------------------------------------------

def test_cli_writes_diagnosis_json_and_report(tmp_path):
    folder = str(tmp_path / "data")
    G.generate(D.SEEDS["temperature"][0], "temperature", 0.06, max_increment=INC).write(folder)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "snowtire", "diagnose", folder, "--out", str(out),
                        "--max-increment", str(INC)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["outcome"] in OUTCOMES
    for key in ("causes", "baseline", "extended", "heldout_error", "gain", "gain_se",
                "mechanisms"):
        assert key in d
    assert d["outcome"] == "discrepancy" and d["causes"][0] == "temperature"
    assert d["gain"] > 2.0 * d["gain_se"]
    assert set(d["mechanisms"]) == set(D.MECHANISM_NAMES)
    for m in d["mechanisms"].values():
        assert {"statistic", "p_value", "q_value", "identifiability", "verdict"} <= set(m)
    assert "temperature" in d["extended"]["mechanisms"]
    text = (out / "report.md").read_text()
    assert "temperature" in text and "| mechanism |" in text


def test_cli_refuses_a_missing_folder(tmp_path):
    r = subprocess.run([sys.executable, "-m", "snowtire", "diagnose", str(tmp_path / "nope")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "nope" in r.stderr


def test_write_diagnosis_round_trips(tmp_path, reference):
    _, ref = reference
    paths = write_diagnosis(ref, tmp_path)
    d = json.loads(open(paths["json"]).read())
    assert d["outcome"] == ref.outcome


# ---------------------------------------------------------------------------
# slow: 200 nulls (false-discovery rate and p-value uniformity for the docs)
# ---------------------------------------------------------------------------

@pytest.mark.slow
def test_slow_null_ensemble_fdr_and_uniformity():
    from scipy import stats
    cases = [("null", None, 0.0, s) for s in D.NULL_SEEDS_SLOW]
    with ProcessPoolExecutor(max_workers=2) as pool:
        rs = list(pool.map(_one, cases, chunksize=2))
    disc = sum(r["outcome"] == "discrepancy" for r in rs)
    p = np.array([v for r in rs for v in r["p"].values()])
    ks = stats.kstest(p, "uniform")
    # the one-parameter mechanisms alone (temperature's two-parameter statistic
    # puts the wrong-sign half at p = 1, which is not uniform by construction)
    p1 = np.array([v for r in rs for m, v in r["p"].items() if m != "temperature"])
    print(json.dumps({"n": len(rs), "discrepancy": disc,
                      "outcomes": {o: sum(r["outcome"] == o for r in rs) for o in OUTCOMES},
                      "ks_p": ks.pvalue, "ks_p_one_parameter": stats.kstest(p1, "uniform").pvalue,
                      "frac_p_below_0.05": float((p < 0.05).mean()),
                      "frac_p_below_0.05_one_parameter": float((p1 < 0.05).mean())}))
    assert disc / len(rs) <= 0.10
