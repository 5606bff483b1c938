"""Model-discrepancy diagnosis: where the calibrated baseline disagrees with
measured lab data, which catalogued mechanism explains it, and how much the
extended model gains on data the fit did not see.

The procedure (docs/discrepancy.md; shared/DISCREPANCY.md; thresholds in
:mod:`snowtire.calibration.thresholds`):

1. **Noise model** from replicates (:mod:`._noise`): per-point part and a
   per-curve offset; every residual is whitened by it, so n points of one curve
   are not n independent pieces of evidence.
2. **Baseline fit**: the five Drucker-Prager parameters by bounded
   least squares on the whitened residuals (C++ material-point driver along the
   lab paths, :mod:`.evaluate`), from a start read off the data (initial slopes,
   the failure line of the peaks).
3. **Screen** every catalogue mechanism (:mod:`snowtire.mechanisms`) with a
   score (Lagrange-multiplier) test at the baseline: its fingerprint s =
   d(predictions)/d(effect) (forward difference from 0), with what re-tuning
   the baseline absorbs projected out, s~ = (I - P_J) s; the identifiability
   iota = |s~| / |s|; the statistic z = s~^T e / |s~| divided by the square
   root of the dispersion max(1, chi2_red) (a quasi-score: under a misfit the
   other fingerprints pick up part of it); one-sided where the physics fixes
   the sign, chi-square for a two-parameter effect.  Benjamini-Hochberg across
   the catalogue at the FDR.
4. **Select**: the significant, identifiable mechanism with the largest
   statistic is fitted with every baseline parameter free (the re-tuning
   control); it is accepted when its held-out gain (linearised grouped
   cross-validation: whole experiments per fold, by the ``group`` column when
   there are >= 3 groups, else by condition sets) exceeds GAIN_SIGMAS standard
   errors of the paired per-experiment differences, its effect exceeds
   EFFECT_SIGMAS standard errors, and it does not lose on the fold that
   extrapolates along its covariate.  Then refit, rescreen the rest, repeat
   (at most MAX_CAUSES).  Two significant candidates whose orthogonalised
   fingerprints are nearly parallel (cosine > AMBIGUITY_COSINE) and whose
   gains do not differ significantly give ``ambiguous``, with the candidate
   experiment that best separates them.
5. **Verdict**: ``discrepancy`` (accepted causes, most important first);
   ``ambiguous``; ``no_discrepancy`` when nothing is accepted and the global
   goodness of fit passes its equivalence tolerance; otherwise
   ``inconclusive``, with the smallest effect of each mechanism the design
   could have detected.
"""
from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import optimize, stats

from .._validate import InputError, _show, integer, path_like, positive
from ..materials import SnowMaterial
from ..mechanisms import CATALOGUE, MECHANISM_NAMES
from . import thresholds as T
from ._evaluate import LabEvaluator, experiment_condition
from ._noise import Whitener, estimate_noise
from .data import LAB_TESTS, MeasuredData, MeasuredDataWarning, load_measurements, replicate_sets
from .fit import BOUNDS, PARAMETERS, UNITS

__all__ = ["OUTCOMES", "Diagnosis", "DiagnosisConfig", "diagnose"]

OUTCOMES = ("discrepancy", "no_discrepancy", "ambiguous", "inconclusive")

#: residual of every point where the driver fails at a trial parameter set
_FAILED = 1.0e3


@dataclass(frozen=True)
class DiagnosisConfig:
    """Numerics and decision thresholds of a diagnosis (defaults: thresholds.py).

    Attributes:
        max_increment: longest strain step of a lab path (as calibrate's
            MAX_INCREMENT, 2.5e-4).
        fdr, min_identifiability, gain_sigmas, effect_sigmas, ambiguity_cosine,
        gof_tolerance, max_causes: the decision thresholds (thresholds.py).
        gof_min_p: the emulator route's significance condition on a lack of
            fit (thresholds.GOF_MIN_P; the lab route does not use it).
        emulator_sd_ratio: the emulator route's largest emulator sd relative to
            the measurement sd for a "no discrepancy" (thresholds.EMULATOR_SD_RATIO).
        mechanisms: the catalogue entries screened (default: all seven).
        threads: worker threads for the model runs (None: CPU count).
    """

    max_increment: float = 2.5e-4
    fdr: float = T.FDR
    min_identifiability: float = T.MIN_IDENTIFIABILITY
    gain_sigmas: float = T.GAIN_SIGMAS
    effect_sigmas: float = T.EFFECT_SIGMAS
    ambiguity_cosine: float = T.AMBIGUITY_COSINE
    gof_tolerance: float = T.GOF_TOLERANCE
    gof_min_p: float = T.GOF_MIN_P
    emulator_sd_ratio: float = T.EMULATOR_SD_RATIO
    max_causes: int = T.MAX_CAUSES
    mechanisms: tuple = MECHANISM_NAMES
    threads: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "max_increment", positive("max_increment", self.max_increment))
        for name in ("fdr", "min_identifiability", "ambiguity_cosine", "gof_min_p"):
            v = positive(name, getattr(self, name))
            if v >= 1.0:
                raise InputError(f"{name} must lie in (0, 1), got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("gain_sigmas", "effect_sigmas", "gof_tolerance", "emulator_sd_ratio"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "max_causes", integer("max_causes", self.max_causes, 1, 7))
        mech = tuple(self.mechanisms)
        for m in mech:
            if m not in CATALOGUE:
                raise InputError(f"mechanisms: unknown {m!r}; known: {list(CATALOGUE)}")
        object.__setattr__(self, "mechanisms", mech)
        if self.threads is not None:
            object.__setattr__(self, "threads", integer("threads", self.threads, 1, 64))

    def thresholds(self) -> dict:
        return {k: getattr(self, k) for k in ("fdr", "min_identifiability", "gain_sigmas",
                                              "effect_sigmas", "ambiguity_cosine",
                                              "gof_tolerance", "gof_min_p", "emulator_sd_ratio",
                                              "max_causes")}


# ---------------------------------------------------------------------------
# parameter coordinates: every fitted parameter mapped to [0, 1]
# ---------------------------------------------------------------------------

_E_LO, _E_HI = BOUNDS["youngs_modulus"]


def _to_u(name, v, theta=None):
    if name == "youngs_modulus":
        return (math.log(v) - math.log(_E_LO)) / (math.log(_E_HI) - math.log(_E_LO))
    if name == "dilatancy_angle":
        return v / theta["friction_angle"] if theta["friction_angle"] > 0 else 0.0
    lo, hi = BOUNDS[name]
    return (v - lo) / (hi - lo)


def _from_u(name, u, theta=None):
    if name == "youngs_modulus":
        return math.exp(math.log(_E_LO) + u * (math.log(_E_HI) - math.log(_E_LO)))
    if name == "dilatancy_angle":
        return u * theta["friction_angle"]
    lo, hi = BOUNDS[name]
    return lo + u * (hi - lo)


@dataclass
class _Model:
    """A model under fit: the baseline parameters plus switched-on mechanisms'
    effect parameters (shapes at their defaults, references centred)."""

    theta: dict
    effects: dict                      # {mechanism: {effect parameter: value}}
    references: dict                   # {mechanism: {reference parameter: value}}
    shapes: dict = field(default_factory=dict)   # {mechanism: {shape parameter: value}}
    free_shapes: tuple = ()            # mechanisms whose shapes are fitted

    def _extra(self):
        """(mechanism, parameter spec, kind) of every fitted non-baseline coordinate."""
        out = []
        for m, ps in self.effects.items():
            spec = CATALOGUE[m]
            out += [(m, spec.parameter(p), "effect") for p in ps]
            if m in self.free_shapes:
                out += [(m, p, "shape") for p in spec.shapes]
        return out

    def u(self):
        out = [_to_u(n, self.theta[n], self.theta) for n in PARAMETERS]
        for m, p, kind in self._extra():
            if kind == "effect":
                out.append(self.effects[m][p.name] / p.bounds[1])
            else:
                v = self.shapes.get(m, {}).get(p.name, p.default)
                lo, hi = p.bounds
                out.append(math.log(v / lo) / math.log(hi / lo))
        return np.array(out)

    def with_u(self, u):
        theta = {}
        for i, n in enumerate(PARAMETERS):
            if n != "dilatancy_angle":
                theta[n] = _from_u(n, float(u[i]))
        theta["dilatancy_angle"] = _from_u("dilatancy_angle", float(u[4]), theta)
        eff = {m: dict(ps) for m, ps in self.effects.items()}
        shp = {m: dict(ps) for m, ps in self.shapes.items()}
        for i, (m, p, kind) in enumerate(self._extra(), start=len(PARAMETERS)):
            if kind == "effect":
                eff[m][p.name] = float(u[i]) * p.bounds[1]
            else:
                lo, hi = p.bounds
                shp.setdefault(m, {})[p.name] = lo * math.exp(float(u[i]) * math.log(hi / lo))
        return _Model(theta, eff, self.references, shp, self.free_shapes)

    def material(self, density=350.0) -> SnowMaterial:
        mech = {}
        for m, ps in self.effects.items():
            if any(v != 0.0 for v in ps.values()):
                mech[m] = {**ps, **self.shapes.get(m, {}), **self.references.get(m, {})}
        return SnowMaterial(density=density, mechanisms=mech, **self.theta)

    def to_dict(self):
        return {"parameters": {n: float(self.theta[n]) for n in PARAMETERS},
                "units": dict(UNITS),
                "mechanisms": {m: {**{p: float(v) for p, v in ps.items()},
                                   **{p: float(v) for p, v in self.shapes.get(m, {}).items()},
                                   **{p: float(v) for p, v in self.references.get(m, {}).items()}}
                               for m, ps in self.effects.items()}}


# ---------------------------------------------------------------------------
# the problem: data, evaluator, whitening, fits
# ---------------------------------------------------------------------------

class _Problem:
    def __init__(self, data: MeasuredData, eids, cfg: DiagnosisConfig):
        self.data = data
        self.eids = eids
        self.cfg = cfg
        self.ev = LabEvaluator(data, eids, cfg.max_increment, threads=cfg.threads)
        self.y = self.ev.y
        self.types = [f"{data.experiments[eid].test_type}/{yn}"
                      for eid, yn, _ in self.ev.curve_slices]
        self.exp_of_point = np.empty(self.ev.n, int)
        index = {eid: i for i, eid in enumerate(eids)}
        for eid, _, sl in self.ev.curve_slices:
            self.exp_of_point[sl] = index[eid]
        self.white = None

    def predict(self, model: _Model) -> np.ndarray:
        try:
            out = self.ev(model.material())
        except (RuntimeError, InputError):
            return None
        return out if np.all(np.isfinite(out)) else None

    def resid(self, model: _Model) -> np.ndarray:
        """Whitened residual (y - eta), large where the driver fails."""
        eta = self.predict(model)
        if eta is None:
            return np.full(self.ev.n, _FAILED)
        return self.white(self.y - eta)

    def fit(self, start: _Model, max_nfev=60):
        """Bounded least squares in [0, 1] coordinates, with the weak prior
        thresholds.PRIOR_WEIGHT (u - u_start) as extra residuals; returns
        (model, e (N,), J (N, p), u): the data rows only."""
        cache = {}
        u0 = np.clip(start.u(), 0.0, 1.0)
        n, w = self.ev.n, T.PRIOR_WEIGHT

        def data(u):
            key = u.tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = self.resid(start.with_u(u))
            return cache[key]

        def fun(u):
            return np.concatenate([data(u), w * (u - u0)])

        def jac(u):
            r0 = data(u)
            J = _fd_jacobian(lambda v: self.resid(start.with_u(v)), u, u.size, r0)
            cache.clear()
            cache[u.tobytes()] = r0
            return np.vstack([J, w * np.eye(u.size)])

        sol = optimize.least_squares(fun, u0, jac=jac, bounds=(0.0, 1.0), method="trf",
                                     x_scale="jac", max_nfev=max_nfev, xtol=1e-7, ftol=1e-7)
        m = start.with_u(sol.x)
        e = data(sol.x)
        return m, e, sol.jac[:n], sol.x

    def fingerprint(self, model: _Model, eta0, mech: str) -> np.ndarray:
        """Whitened d(eta)/d(effect/top) at effect 0 for each effect parameter of mech:
        (N, k).  Sign: positive where a positive effect raises the prediction."""
        spec = CATALOGUE[mech]
        cols = []
        for p in spec.effects:
            h = T.FINGERPRINT_STEP
            eff = {**model.effects, mech: {q.name: (h * q.bounds[1] if q.name == p.name else 0.0)
                                            for q in spec.effects}}
            eta = self.predict(_Model(model.theta, eff, model.references, model.shapes))
            if eta is None:
                cols.append(np.zeros(self.ev.n))
                continue
            cols.append(self.white(eta - eta0) / h)
        return np.array(cols).T

    def shape_directions(self, model: _Model, eta0, mech: str, S) -> np.ndarray:
        """Whitened d(fingerprint)/d(ln shape) (N, n_shapes) x the effect step: the
        directions a free shape parameter adds to the mechanism's tangent space."""
        spec = CATALOGUE[mech]
        cols = []
        h = T.FINGERPRINT_STEP
        e0 = spec.effects[0]
        for p in spec.shapes:
            v = p.default * math.exp(0.5)
            eff = {**model.effects, mech: {q.name: (h * q.bounds[1] if q.name == e0.name else 0.0)
                                            for q in spec.effects}}
            shp = {**model.shapes, mech: {p.name: v}}
            eta = self.predict(_Model(model.theta, eff, model.references, shp))
            if eta is None:
                continue
            cols.append((self.white(eta - eta0) / h - S[:, 0]) / 0.5)
        return np.array(cols).T if cols else np.zeros((self.ev.n, 0))


def _initial_guess(data, eids) -> dict:
    """A start read off the data: E from the initial triaxial slopes, nu from the
    initial dilatancy ratio, phi and c from the failure line of the peaks
    (q_f = M (p_f + c cot phi), M = 6 sin phi / (3 - sin phi)), psi 1 deg."""
    th = {"youngs_modulus": 5e6, "poisson_ratio": 0.25, "friction_angle": 22.0,
          "cohesion": 1.5e3, "dilatancy_angle": 1.0}
    Es, nus, pf, qf = [], [], [], []
    for eid in eids:
        e = data.experiments[eid]
        obs = data.observations[eid]
        if e.test_type == "triaxial" and "deviatoric_stress_Pa" in obs:
            c = obs["deviatoric_stress_Pa"]
            o = np.argsort(c.x)
            x, y = c.x[o], c.y[o]
            small = (x > 0) & (x <= max(2e-4, x[x > 0].min() * 1.01 if (x > 0).any() else 0))
            if small.any():
                Es.append(np.median(y[small] / x[small]))
            s3 = e.conditions["confining_pressure_Pa"]
            qmax = float(y.max())
            pf.append(s3 + qmax / 3.0)
            qf.append(qmax)
            if "volumetric_strain" in obs:
                v = obs["volumetric_strain"]
                sm = (v.x > 0) & (v.x <= 2e-4)
                if sm.any():
                    nus.append(0.5 * (1.0 - np.median(v.y[sm] / v.x[sm])))
        elif e.test_type == "oedometer" and "axial_stress_Pa" in obs and not Es:
            c = obs["axial_stress_Pa"]
            sm = (c.x > 0) & (c.x <= 2e-4)
            if sm.any():
                Es.append(np.median(c.y[sm] / c.x[sm]) * 0.9)     # M ~ E / 0.9 at nu 0.2
    if Es:
        th["youngs_modulus"] = float(np.clip(np.median(Es), 2e5, 5e7))
    if nus:
        th["poisson_ratio"] = float(np.clip(np.median(nus), 0.02, 0.43))
    if len(set(np.round(pf, 6))) >= 2:
        M, a = np.polyfit(pf, qf, 1)
        if 0.1 < M < 2.5:
            s = 3.0 * M / (6.0 + M)
            phi = math.degrees(math.asin(s))
            th["friction_angle"] = float(np.clip(phi, 6.0, 48.0))
            c = a / M * math.tan(math.radians(phi)) if a > 0 else 100.0
            th["cohesion"] = float(np.clip(c, 50.0, 4.5e4))
    th["dilatancy_angle"] = min(1.0, 0.5 * th["friction_angle"])
    return th


def _centres(data, eids) -> dict:
    """The data's centre of each covariate: the reference state of the mechanisms
    (so an effect parameter is orthogonal to the baseline level)."""
    def vals(key, tests=None):
        out = []
        for eid in eids:
            e = data.experiments[eid]
            if tests and e.test_type not in tests:
                continue
            v = e.conditions.get(key)
            if v is not None:
                out.append(float(v))
        return np.array(out)

    rates = vals("strain_rate_1_s")
    temps = vals("temperature_C")
    rho = np.array([data.experiments[e].density_kg_m3 for e in eids], float)
    press = np.array([experiment_condition(data.experiments[e]) for e in eids
                      if data.experiments[e].test_type != "oedometer"], float)
    ref = {}
    if rates.size:
        ref["rate_dependence"] = {"reference_strain_rate_1_s": float(np.exp(np.log(rates).mean()))}
    if temps.size:
        ref["temperature"] = {"reference_temperature_C": float(temps.mean())}
    ref["density_modulus"] = {"reference_density_kg_m3": float(rho.mean())}
    if press.size:
        ref["curved_envelope"] = {"reference_pressure_Pa": float(np.exp(np.log(press).mean()))}
    return ref


def _bh(p: np.ndarray) -> np.ndarray:
    """Benjamini-Hochberg adjusted p-values (q-values)."""
    n = p.size
    if n == 0:
        return p
    o = np.argsort(p)
    q = p[o] * n / np.arange(1, n + 1)
    q = np.minimum.accumulate(q[::-1])[::-1]
    out = np.empty(n)
    out[o] = np.minimum(q, 1.0)
    return out


def _project(J):
    """Orthonormal basis of the columns of J (rank-revealing)."""
    if J.size == 0:
        return np.zeros((J.shape[0], 0))
    U, s, _ = np.linalg.svd(J, full_matrices=False)
    keep = s > 1e-10 * s.max()
    return U[:, keep]


# ---------------------------------------------------------------------------
# held-out error: linearised grouped cross-validation
# ---------------------------------------------------------------------------

def _folds(data, eids, n_folds=5):
    """Fold index of each experiment: the group column when >= 3 groups, else
    condition sets (replicates together) dealt round-robin in a content order."""
    groups = [data.experiments[e].group for e in eids]
    if all(g is not None for g in groups) and len(set(groups)) >= 3:
        labels = sorted(set(groups))
        return np.array([labels.index(g) for g in groups]), "group"
    keys = []
    for e in eids:
        x = data.experiments[e]
        keys.append((x.test_type, round(x.density_kg_m3, 6),
                     tuple(sorted((k, round(v, 9) if isinstance(v, float) else v)
                                  for k, v in x.conditions.items()))))
    uniq = sorted(set(keys))
    return np.array([uniq.index(k) % n_folds for k in keys]), "condition sets"


def _heldout(e, J, exp_of_point, n_exp, fold_of_exp, train_mask_fn=None):
    """Per-experiment held-out whitened SSR (n_exp,; NaN where never held out).

    For each fold: the Gauss-Newton step from the full-data optimum using the
    training rows only and the fit's weak prior (ridge w = thresholds.PRIOR_WEIGHT
    on the step), delta = (J_tr^T J_tr + w^2 I)^-1 J_tr^T e_tr, and the held-out
    residual e_k - J_k delta.  ``fold_of_exp``: fold label per experiment, -1 =
    always in training."""
    err = np.full(n_exp, np.nan)
    labels = sorted(set(int(f) for f in fold_of_exp if f >= 0))
    ridge = T.PRIOR_WEIGHT * np.eye(J.shape[1])
    zeros = np.zeros(J.shape[1])
    for k in labels:
        test_exp = fold_of_exp == k
        test = test_exp[exp_of_point]
        tr = ~test
        Jt, et = np.vstack([J[tr], ridge]), np.concatenate([e[tr], zeros])
        delta = np.linalg.lstsq(Jt, et, rcond=1e-10)[0]
        r = e[test] - J[test] @ delta
        sse = np.bincount(exp_of_point[test], weights=r * r, minlength=n_exp)
        err[test_exp] = sse[test_exp]
    return err


def _gain(err_b, err_x):
    """(gain, SE) of 1 - sum err_x / sum err_b from paired per-experiment errors."""
    ok = np.isfinite(err_b) & np.isfinite(err_x)
    b, x = err_b[ok], err_x[ok]
    n = b.size
    if n < 3 or b.sum() <= 0:
        return float("nan"), float("nan")
    d = b - x
    g = d.sum() / b.sum()
    se = math.sqrt(n / (n - 1) * float(((d - g * b) ** 2).sum())) / b.sum()
    return float(g), float(se)


# ---------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------

@dataclass
class Diagnosis:
    """The result of :func:`diagnose` (every number SI; see ``to_dict`` for the
    JSON layout written by ``snowtire diagnose``).

    Attributes:
        outcome: one of OUTCOMES.
        causes: accepted mechanism names, most important first.
        baseline, extended: {"parameters", "units", "mechanisms"} of the two models.
        heldout: held-out errors (whitened SSR per experiment summed), gain and SE.
        mechanisms: per-mechanism screen/fit statistics.
        ambiguous: None, or {"mechanisms", "cosine", "separating_experiment"}.
        gof: global goodness of fit of the final model.
        noise: the noise model.
        detectable: smallest detectable effect per mechanism (inconclusive designs).
        curves: {eid: {y_name: {"x", "y", "baseline", "extended"}}} for plots.
        covariates: {eid: {covariate: value}}.
    """

    outcome: str
    causes: list
    baseline: dict
    extended: dict
    heldout: dict
    mechanisms: dict
    ambiguous: dict | None
    gof: dict
    noise: dict
    detectable: dict
    info: dict
    curves: dict = field(default_factory=dict, repr=False)
    covariates: dict = field(default_factory=dict, repr=False)
    residuals: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        if self.outcome not in OUTCOMES:
            raise InputError(f"outcome must be one of {list(OUTCOMES)}, got {_show(self.outcome)}")
        if not isinstance(self.causes, list) or any(c not in CATALOGUE for c in self.causes):
            raise InputError(f"causes must be a list of mechanism names {list(CATALOGUE)}, "
                             f"got {_show(self.causes)}")
        for name in ("baseline", "extended", "heldout", "mechanisms", "gof", "noise",
                     "detectable", "info"):
            if not isinstance(getattr(self, name), dict):
                raise InputError(f"{name} must be a dict, got {_show(getattr(self, name))}")

    def to_dict(self) -> dict:
        """The diagnosis.json content (plain types)."""
        return _plain({
            "outcome": self.outcome, "causes": self.causes, "baseline": self.baseline,
            "extended": self.extended,
            "heldout_error": {"baseline": self.heldout.get("baseline_error"),
                              "extended": self.heldout.get("extended_error")},
            "gain": self.heldout.get("gain"), "gain_se": self.heldout.get("gain_se"),
            "heldout": self.heldout, "mechanisms": self.mechanisms,
            "ambiguous": self.ambiguous, "gof": self.gof, "noise": self.noise,
            "detectable_effects": self.detectable, "info": self.info,
        })

    def summary(self) -> str:
        lines = [f"outcome: {self.outcome}" + (f" ({', '.join(self.causes)})" if self.causes
                                                else "")]
        g = self.heldout.get("gain")
        if g is not None and np.isfinite(g):
            lines.append(f"held-out gain {g:.3f} +- {self.heldout['gain_se']:.3f}")
        if self.ambiguous:
            lines.append(f"ambiguous between {self.ambiguous['mechanisms']}: "
                         f"{self.ambiguous['separating_experiment']['description']}")
        lines.append(f"chi2_reduced baseline {self.gof['baseline_chi2_reduced']:.3f}, final "
                     f"{self.gof['chi2_reduced']:.3f}")
        num = self.info.get("numerical")
        if num:
            lines.append(f"resolution check {num['resolution']}: chi2_reduced "
                         f"{num['chi2_reduced_second_resolution']:.3f} with its shift; it "
                         f"{'explains' if num['explains_misfit'] else 'does not explain'} "
                         f"the misfit")
        if self.info.get("emulator_limited"):
            lines.append(f"emulator-limited: its sd is {self.info['emulator_sd_over_noise']:.2f}"
                         f" x the noise at the data (add runs)")
        if self.info.get("baseline_at_design_edge"):
            lines.append(f"re-tuned baseline at the design's edge: "
                         f"{', '.join(self.info['baseline_at_design_edge'])} (extend the design)")
        lines.append(f"{'mechanism':20s} {'z':>8s} {'q':>8s} {'iota':>6s} {'gain':>8s} verdict")
        for m, s in self.mechanisms.items():
            gain = s.get("gain")
            lines.append(f"{m:20s} {s['statistic']:8.2f} {s['q_value']:8.3g} "
                         f"{s['identifiability']:6.3f} "
                         f"{(f'{gain:8.3f}' if gain is not None else '       -')} {s['verdict']}")
        return "\n".join(lines)


def _plain(o):
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    return o


# ---------------------------------------------------------------------------
# the procedure
# ---------------------------------------------------------------------------

def _dedupe(data: MeasuredData, eids):
    """Drop experiments that are exact copies of another (same type, density,
    conditions and curves): a duplicated record is not a new measurement."""
    seen, keep, dropped = [], [], []
    for eid in eids:
        e = data.experiments[eid]
        obs = data.observations[eid]
        sig = (e.test_type, e.density_kg_m3, tuple(sorted(e.conditions.items())),
               tuple(sorted(obs)))
        dup = False
        for s, other in seen:
            if s == sig and all(np.array_equal(obs[yn].x, data.observations[other][yn].x)
                                and np.allclose(obs[yn].y, data.observations[other][yn].y,
                                                rtol=T.DUPLICATE_RTOL, atol=0.0)
                                for yn in obs):
                dup = True
                dropped.append((eid, other))
                break
        if not dup:
            seen.append((sig, eid))
            keep.append(eid)
    return keep, dropped


def _content_order(data, eids):
    """Experiments in an order fixed by their content, not their ids or rows (the
    verdict must not change with renamed ids or reordered rows)."""
    def key(eid):
        e = data.experiments[eid]
        obs = data.observations[eid]
        first = obs[sorted(obs)[0]]
        return (e.test_type, e.density_kg_m3,
                tuple(sorted((k, v) for k, v in e.conditions.items() if not isinstance(v, str))),
                float(np.sum(first.y)), eid)
    return sorted(eids, key=key)


def _sort_curves(data: MeasuredData) -> MeasuredData:
    """Each curve's points sorted by x (row order must not matter)."""
    from .data import Curve
    obs = {}
    for eid, curves in data.observations.items():
        obs[eid] = {}
        for yn, c in curves.items():
            o = np.lexsort((c.y, c.x))
            obs[eid][yn] = Curve(c.x_name, c.x[o], c.y_name, c.y[o],
                                 None if c.y_sigma is None else c.y_sigma[o])
    return MeasuredData(list(data.experiments.values()), obs)


def diagnose(data, config: DiagnosisConfig | None = None, *, emulator=None,
             resolution_check=None, holdout=None, **overrides) -> Diagnosis:
    """Diagnose where the calibrated baseline disagrees with measured data, and why.

    Args:
        data: a measured-data folder (experiments.csv + observations.csv, see
            docs/measured_data.md) or a MeasuredData.  Lab tests (triaxial,
            oedometer, direct shear) go through the material-point route;
            plate_sinkage and tire_traction need an ``emulator`` (without one
            they are skipped with a warning).
        config: DiagnosisConfig (thresholds default to thresholds.py); keyword
            overrides of its fields are accepted too.
        emulator: an :class:`snowtire.calibration.emulator.Emulator` (or the
            path of its JSON file) for plate/tire data: the emulator route,
            :func:`snowtire.calibration.emulator.diagnose_emulated`.  Data that
            mix lab and plate/tire tests are diagnosed one route at a time
            (``data.select(test_types=...)``).
        resolution_check, holdout: passed to diagnose_emulated (the second
            particle resolution; the covariate of the held-out folds).
    Returns:
        Diagnosis (``.outcome``, ``.causes``, ``.to_dict()`` for diagnosis.json).
    """
    t0 = time.perf_counter()
    cfg = config or DiagnosisConfig()
    if not isinstance(cfg, DiagnosisConfig):
        raise InputError(f"config must be a DiagnosisConfig, got {_show(cfg)}")
    if overrides:
        known = set(DiagnosisConfig.__dataclass_fields__)
        bad = sorted(set(overrides) - known)
        if bad:
            raise InputError(f"diagnose: unknown option(s) {bad}; the options are the fields "
                             f"of DiagnosisConfig: {sorted(known)}")
        cfg = replace(cfg, **overrides)
    if not isinstance(data, MeasuredData):
        data = load_measurements(path_like("data", data))
    data = _sort_curves(data)
    lab = [k for k, e in data.experiments.items() if e.test_type in LAB_TESTS
           and data.observations.get(k)]
    other = [k for k, e in data.experiments.items() if e.test_type not in LAB_TESTS
             and data.observations.get(k)]
    if emulator is not None:
        from .emulator import Emulator, diagnose_emulated
        if not isinstance(emulator, Emulator):
            emulator = Emulator.load(path_like("emulator", emulator))
        if lab:
            raise InputError(f"diagnose: the data mix {len(lab)} lab and {len(other)} "
                             f"plate/tire experiment(s); diagnose one route at a time: "
                             f"data.select(test_types=[{emulator.test_type!r}]) with the "
                             f"emulator, the lab tests without it")
        return diagnose_emulated(data, emulator, resolution_check=resolution_check,
                                 holdout=holdout, config=cfg)
    if not lab:
        raise InputError("diagnose: the data hold no lab experiment with observations "
                         f"(plate_sinkage/tire_traction need the emulator route: pass "
                         f"emulator=; got {len(other)} such)")
    if other:
        warnings.warn(f"diagnose: {len(other)} plate_sinkage/tire_traction experiment(s) "
                      f"skipped (they need the emulator route, emulator=): {other[:10]}",
                      MeasuredDataWarning,
                      stacklevel=2)
    eids, dropped = _dedupe(data, _content_order(data, lab))
    if dropped:
        warnings.warn(f"diagnose: {len(dropped)} experiment(s) are exact copies of others and "
                      f"count once: {dropped[:5]}", MeasuredDataWarning, stacklevel=2)
    prob = _Problem(data, eids, cfg)
    try:
        return _run(prob, data, eids, cfg, dropped, other, t0)
    finally:
        prob.ev.close()


def _run(prob, data, eids, cfg, dropped, other, t0):
    n_exp = len(eids)
    reps = [tuple(i for i in s if i in eids) for s in replicate_sets(data)]
    reps = [s for s in reps if len(s) >= 2]
    noise = estimate_noise(data, reps, prob.types, prob.ev.curve_slices, prob.y,
                           prob.ev.y_sigma)
    need_resid = any(v["source"].startswith("residuals") for v in noise.types.values())
    prob.white = Whitener(prob.ev.curve_slices, prob.types, prob.y, prob.ev.y_sigma, noise)
    refs = _centres(data, eids)
    start = _Model(_initial_guess(data, eids), {}, refs)
    base, e_b, J_b, _ = prob.fit(start)
    if need_resid:
        eta = prob.predict(base)
        noise = estimate_noise(data, reps, prob.types, prob.ev.curve_slices, prob.y,
                               prob.ev.y_sigma, residual=None if eta is None else prob.y - eta)
        prob.white = Whitener(prob.ev.curve_slices, prob.types, prob.y, prob.ev.y_sigma, noise)
        base, e_b, J_b, _ = prob.fit(base, max_nfev=20)
    N = prob.ev.n
    chi2_b = float(e_b @ e_b)
    dof_b = N - len(PARAMETERS)
    folds, fold_kind = _folds(data, eids)
    err_base = _heldout(e_b, J_b, prob.exp_of_point, n_exp, folds)
    base_unc = _uncertainty(base, e_b, J_b)
    trends = _residual_trends(prob, data, eids, e_b)

    table = {m: {"rounds": []} for m in cfg.mechanisms}
    current, e_cur, J_cur, err_cur = base, e_b, J_b, err_base
    accepted, ambiguous = [], None
    remaining = list(cfg.mechanisms)
    gain_info = {}
    for rnd in range(cfg.max_causes):
        if not remaining:
            break
        eta0 = prob.predict(current)
        chi2r = float(e_cur @ e_cur) / (N - J_cur.shape[1])
        disp = max(1.0, chi2r)
        Q = _project(J_cur)
        stats_r = {}
        for m in remaining:
            S = prob.fingerprint(current, eta0, m)          # (N, k), whitened d eta
            St = S - Q @ (Q.T @ S)
            norm_s = np.linalg.norm(S)
            norm_t = np.linalg.norm(St)
            iota = norm_t / norm_s if norm_s > 0 else 0.0
            k = S.shape[1]
            if norm_s <= 0:
                table[m]["no_information"] = True
            if norm_t <= 0:
                z, p = 0.0, 1.0
            elif k == 1:
                z = float(St[:, 0] @ e_cur / np.linalg.norm(St[:, 0])) / math.sqrt(disp)
                p = float(stats.norm.sf(z))
            else:
                g = St.T @ e_cur
                G = St.T @ St
                chi = float(g @ np.linalg.lstsq(G, g, rcond=1e-12)[0]) / disp
                # signed: the direction of the best step must be physical (effects >= 0)
                step = np.linalg.lstsq(G, g, rcond=1e-12)[0]
                z = math.sqrt(chi) if np.all(step >= -1e-12 * np.abs(step).max()) \
                    else math.sqrt(chi) * (1.0 if step.sum() > 0 else -1.0)
                p = float(stats.chi2.sf(chi, k)) if z > 0 else 1.0
            dir_t = St.sum(axis=1)
            stats_r[m] = {"statistic": z, "p_value": p, "identifiability": float(iota),
                          "S": S, "St": St, "dir": dir_t / (np.linalg.norm(dir_t) or 1.0)}
        names = list(stats_r)
        q = _bh(np.array([stats_r[m]["p_value"] for m in names]))
        for m, qv in zip(names, q):
            s = stats_r[m]
            s["q_value"] = float(qv)
            s["significant"] = bool(qv <= cfg.fdr)
            s["identifiable"] = bool(s["identifiability"] >= cfg.min_identifiability)
            table[m]["rounds"].append({"round": rnd + 1, "statistic": s["statistic"],
                                       "p_value": s["p_value"], "q_value": s["q_value"],
                                       "identifiability": s["identifiability"]})
        cands = sorted([m for m in names if stats_r[m]["significant"]
                        and stats_r[m]["identifiable"]],
                       key=lambda m: -stats_r[m]["statistic"])
        for m in names:
            if stats_r[m]["significant"] and not stats_r[m]["identifiable"]:
                table[m]["verdict"] = "not credited: re-tunes the baseline (low identifiability)"
        if not cands:
            break
        fitted = {}

        def fit_candidate(m, current=current, e_cur=e_cur, J_cur=J_cur, err_cur=err_cur,
                          stats_r=stats_r, disp=disp, fitted=fitted):
            spec = CATALOGUE[m]
            St = stats_r[m]["St"]
            beta = np.linalg.lstsq(St, e_cur, rcond=1e-12)[0]       # GN step in effect/top
            beta = np.clip(beta, 0.0, 1.0)                            # S is per unit of effect/top
            eff = {**current.effects,
                   m: {p.name: float(b) * p.bounds[1] for p, b in zip(spec.effects, beta)}}
            st = _Model(current.theta, eff, current.references,
                        {**current.shapes, m: {p.name: p.default for p in spec.shapes}},
                        current.free_shapes + ((m,) if spec.shapes else ()))
            mx, e_x, J_x, ux = prob.fit(st)
            err_x = _heldout(e_x, J_x, prob.exp_of_point, n_exp, folds)
            g, se = _gain(err_cur, err_x)
            # effect and its SE (covariance s^2 (J^T J)^-1 in the [0, 1] coordinates)
            dof = N - J_x.shape[1]
            s2 = max(1.0, float(e_x @ e_x) / dof)
            cov = s2 * np.linalg.pinv(J_x.T @ J_x)
            k0 = J_x.shape[1] - len(spec.effects) - len(spec.shapes)
            eff_u = ux[k0:k0 + len(spec.effects)]
            eff_se = np.sqrt(np.maximum(np.diag(cov)[k0:k0 + len(spec.effects)], 0.0))
            # likelihood-ratio evidence of the effect (robust where the baseline
            # parameters are degenerate, e.g. phi and c at one confinement)
            lr = max(0.0, float(e_cur @ e_cur - e_x @ e_x)) / disp
            # extrapolation fold along the mechanism's covariate
            cov_name = spec.covariate
            vals = np.array([_covariate(data.experiments[e], cov_name) for e in eids])
            ok = np.isfinite(vals)
            gx = sex = float("nan")
            if ok.sum() >= 6 and len(np.unique(vals[ok])) >= 2:
                top = np.quantile(vals[ok], 2.0 / 3.0)
                fold = np.where(ok & (vals > top), 0, -1)
                if (fold == 0).sum() >= 3:
                    eb = _heldout(e_cur, J_cur, prob.exp_of_point, n_exp, fold)
                    ex = _heldout(e_x, J_x, prob.exp_of_point, n_exp, fold)
                    gx, sex = _gain(eb, ex)
            fitted[m] = {"model": mx, "e": e_x, "J": J_x, "err": err_x, "gain": g, "gain_se": se,
                         "effect_u": eff_u, "effect_se_u": eff_se, "lr_sigmas": math.sqrt(lr),
                         "extrapolation_gain": gx, "extrapolation_gain_se": sex}
            return fitted[m]

        def acceptable(m, f):
            spec = CATALOGUE[m]
            reasons = []
            if not (np.isfinite(f["gain"]) and f["gain"] > cfg.gain_sigmas * f["gain_se"]):
                reasons.append(f"held-out gain {f['gain']:.3g} not above {cfg.gain_sigmas} SE "
                               f"({f['gain_se']:.2g})")
            if not f["lr_sigmas"] > cfg.effect_sigmas:
                reasons.append(f"effect not away from zero (likelihood ratio "
                               f"{f['lr_sigmas']:.2f} sigma <= {cfg.effect_sigmas})")
            if np.any(f["effect_u"] >= 1.0 - 1e-6):
                reasons.append("effect at the top of its physical range "
                               f"({[p.bounds[1] for p in spec.effects]})")
            if np.isfinite(f["extrapolation_gain"]) and f["extrapolation_gain"] < 0:
                reasons.append(f"loses on the extrapolation fold along {spec.covariate} "
                               f"(gain {f['extrapolation_gain']:.3g})")
            return reasons

        # linearised pre-screen: the one-step (Gauss-Newton) held-out gain of
        # adding the fingerprint to the current model costs no model run; a
        # candidate that does not pass it is not fitted
        passing = []
        for m in cands:
            Ja = np.column_stack([J_cur, stats_r[m]["S"]])
            gl, sel = _gain(err_cur, _heldout(e_cur, Ja, prob.exp_of_point, n_exp, folds))
            table[m].setdefault("linearised", []).append({"round": rnd + 1, "gain": gl,
                                                          "gain_se": sel})
            if np.isfinite(gl) and gl > cfg.gain_sigmas * sel:
                passing.append(m)
            else:
                table[m]["verdict"] = (f"rejected: linearised held-out gain {gl:.3g} not above "
                                       f"{cfg.gain_sigmas} SE ({sel:.2g}), round {rnd + 1}")
        if not passing:
            break
        cands = passing
        best = cands[0]
        fb = fit_candidate(best)
        reasons = acceptable(best, fb)
        # ambiguity: a second significant candidate with a nearly parallel fingerprint
        if rnd == 0 and len(cands) > 1:
            other_m = cands[1]
            cos = _subspace_cosine(prob, current, eta0, Q, stats_r, best, other_m)
            table[best]["ambiguity_cosine"] = table[other_m]["ambiguity_cosine"] = cos
            if cos > cfg.ambiguity_cosine:
                fo = fit_candidate(other_m)
                ro = acceptable(other_m, fo)
                gd, sed = _gain(fb["err"], fo["err"])     # > 0: other better than best
                if not reasons and not ro and abs(gd) <= cfg.gain_sigmas * sed:
                    sep = _separating_experiment(prob, data, eids, current, best, other_m,
                                                 noise)
                    ambiguous = {"mechanisms": [best, other_m], "cosine": cos,
                                 "gains": [fb["gain"], fo["gain"]],
                                 "gain_difference": gd, "gain_difference_se": sed,
                                 "separating_experiment": sep}
                    for m in (best, other_m):
                        table[m]["verdict"] = "ambiguous"
                        _record_fit(table[m], fitted[m], m)
                    break
                if not ro and (reasons or gd > cfg.gain_sigmas * sed):
                    best, fb, reasons = other_m, fo, ro
        _record_fit(table[best], fb, best)
        if reasons:
            table[best]["verdict"] = "rejected: " + "; ".join(reasons)
            break
        table[best]["verdict"] = "accepted"
        accepted.append(best)
        gain_info[best] = {"gain": fb["gain"], "gain_se": fb["gain_se"]}
        current, e_cur, J_cur, err_cur = fb["model"], fb["e"], fb["J"], fb["err"]
        remaining = [m for m in remaining if m != best]

    for m in cfg.mechanisms:
        r = table[m]["rounds"][-1] if table[m]["rounds"] else {}
        table[m].update({k: r.get(k, float("nan")) for k in
                         ("statistic", "p_value", "q_value", "identifiability")})
        if "verdict" not in table[m]:
            sig_rounds = [x["round"] for x in table[m]["rounds"] if x["q_value"] <= cfg.fdr]
            last = r.get("round")
            if not r:
                v = "not screened"
            elif table[m].get("no_information"):
                v = "no information: the data do not vary what it acts on"
            elif not sig_rounds:
                v = "not significant"
            elif last not in sig_rounds:
                v = (f"significant in round(s) {sig_rounds}, not in round {last} once "
                     f"{', '.join(accepted[:last - 1])} was accepted")
            else:
                v = f"significant in round {last}, not fitted: a stronger candidate came first"
            table[m]["verdict"] = v
        table[m]["covariate"] = CATALOGUE[m].covariate

    chi2_f = float(e_cur @ e_cur)
    dof_f = N - J_cur.shape[1]
    gof = {"chi2": chi2_f, "dof": dof_f, "chi2_reduced": chi2_f / dof_f,
           "p_value": float(stats.chi2.sf(chi2_f, dof_f)),
           "baseline_chi2_reduced": chi2_b / dof_b, "tolerance": cfg.gof_tolerance,
           "passes": bool(chi2_f / dof_f <= 1.0 + cfg.gof_tolerance)}
    if ambiguous:
        outcome = "ambiguous"
    elif accepted:
        outcome = "discrepancy"
    elif gof["passes"]:
        outcome = "no_discrepancy"
    else:
        outcome = "inconclusive"
    detectable = _detectable(table, prob, base, e_b, J_b, cfg) if outcome == "inconclusive" \
        else {}
    g, se = _gain(err_base, err_cur)
    heldout = {"baseline_error": float(np.nansum(err_base)),
               "extended_error": float(np.nansum(err_cur)), "gain": g if accepted else 0.0,
               "gain_se": se if accepted else 0.0, "per_cause": gain_info, "folds": fold_kind,
               "n_folds": int(len(set(folds.tolist()))),
               "error_unit": "whitened sum of squares (noise variances)"}
    curves, resid = _curves(prob, base, current)
    cov = {eid: {"test_type": data.experiments[eid].test_type,
                 "density_kg_m3": data.experiments[eid].density_kg_m3,
                 **{k: v for k, v in data.experiments[eid].conditions.items()}} for eid in eids}
    info = {"n_experiments": n_exp, "n_points": N, "evaluations": prob.ev.evaluations,
            "seconds": time.perf_counter() - t0, "duplicates_dropped": len(dropped),
            "skipped_plate_tire": len(other), "thresholds": cfg.thresholds(),
            "max_increment": cfg.max_increment, "references": refs,
            "procedure": "score screen (BH) -> fit best -> linearised grouped CV gain -> "
                         "accept, refit, rescreen the rest"}
    base_d = base.to_dict()
    base_d.update(base_unc)
    base_d["residual_trends"] = trends
    return Diagnosis(outcome, accepted, base_d, current.to_dict(), heldout,
                     {m: {k: v for k, v in s.items()} for m, s in table.items()}, ambiguous,
                     gof, noise.to_dict(), detectable, info, curves, cov, resid)


def _uncertainty(model, e, J):
    """Standard errors and the correlation matrix of the baseline parameters
    (covariance max(1, chi2_red) (J^T J)^-1 in the [0, 1] coordinates, mapped by
    the local derivative of each coordinate map).  phi and c trade off over a
    narrow range of confinement: their correlation is reported."""
    dof = max(1, e.size - J.shape[1])
    s2 = max(1.0, float(e @ e) / dof)
    cov_u = s2 * np.linalg.pinv(J.T @ J)
    u = model.u()
    d = np.empty(len(PARAMETERS))
    for i, n in enumerate(PARAMETERS):
        h = 1e-6
        up = u.copy()
        up[i] = min(1.0, up[i] + h)
        lo = u.copy()
        lo[i] = max(0.0, lo[i] - h)
        d[i] = (model.with_u(up).theta[n] - model.with_u(lo).theta[n]) / (up[i] - lo[i])
    cov = cov_u[:5, :5] * np.outer(d, d)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    return {"standard_errors": {n: float(v) for n, v in zip(PARAMETERS, se)},
            "correlation": {"parameters": list(PARAMETERS), "matrix": corr.tolist()},
            "phi_c_correlation": float(corr[2, 3])}


def _residual_trends(prob, data, eids, e):
    """Trend of the baseline residual along every covariate: per experiment the
    mean whitened residual of each curve type, regressed on the covariate (log
    for the strain rate); and along strain (the curve's point order, early /
    late halves).  Reports slope z-scores (|z| > 3: a trend the noise does not
    explain)."""
    out = {}
    rows = []
    for (eid, _yn, sl), t in zip(prob.ev.curve_slices, prob.types):
        r = e[sl]
        h = r.size // 2
        rows.append((eid, t, float(r.mean()), float(r[:h].mean() - r[h:].mean()), r.size))
    for cov in ("confining_pressure_Pa", "normal_stress_Pa", "strain_rate_1_s", "density_kg_m3",
                "temperature_C"):
        for t in sorted(set(prob.types)):
            xs, ys = [], []
            for eid, tt, m, _, n in rows:
                if tt != t:
                    continue
                ex = data.experiments[eid]
                v = ex.density_kg_m3 if cov == "density_kg_m3" else ex.conditions.get(cov)
                if v is None:
                    continue
                xs.append(math.log(v) if cov == "strain_rate_1_s" else float(v))
                ys.append(m * math.sqrt(n))
            if len(xs) < 4 or len(set(xs)) < 2:
                continue
            res = stats.linregress(xs, ys)
            z = res.slope / res.stderr if res.stderr > 0 else 0.0
            out.setdefault(cov, {})[t] = {"slope_z": float(z), "n": len(xs)}
    for t in sorted(set(prob.types)):
        d = np.array([x[3] * math.sqrt(x[4]) for x in rows if x[1] == t])
        if d.size >= 3:
            out.setdefault("strain", {})[t] = {
                "slope_z": float(d.mean() / (d.std(ddof=1) / math.sqrt(d.size)))
                if d.std(ddof=1) > 0 else 0.0, "n": int(d.size)}
    return out


def _subspace_cosine(prob, model, eta0, Q, stats_r, a, b):
    """Largest canonical cosine between the orthogonalised tangent spaces of two
    mechanisms: each spanned by its effect fingerprint and, for a mechanism with
    shape parameters (free in its fit), the shape directions."""
    bases = []
    for m in (a, b):
        S = stats_r[m]["S"]
        D = prob.shape_directions(model, eta0, m, S)
        M = np.column_stack([S, D]) if D.size else S
        M = M - Q @ (Q.T @ M)
        bases.append(_project(M))
    if bases[0].shape[1] == 0 or bases[1].shape[1] == 0:
        return 0.0
    return float(np.linalg.svd(bases[0].T @ bases[1], compute_uv=False).max())


def _record_fit(entry, f, m):
    spec = CATALOGUE[m]
    entry.update({"gain": f["gain"], "gain_se": f["gain_se"], "lr_sigmas": f["lr_sigmas"],
                  "shapes": dict(f["model"].shapes.get(m, {})),
                  "extrapolation_gain": f["extrapolation_gain"],
                  "extrapolation_gain_se": f["extrapolation_gain_se"],
                  "effect": {p.name: float(u * p.bounds[1])
                             for p, u in zip(spec.effects, f["effect_u"])},
                  "effect_se": {p.name: float(s * p.bounds[1])
                                for p, s in zip(spec.effects, f["effect_se_u"])}})


def _covariate(e, name):
    if name == "confining_pressure_Pa":
        return experiment_condition(e) if e.test_type != "oedometer" else float("nan")
    if name == "density_kg_m3":
        return float(e.density_kg_m3)
    v = e.conditions.get(name)
    return float(v) if v is not None else float("nan")


def _detectable(table, prob, base, e_b, J_b, cfg):
    """Smallest effect per mechanism the design detects with DETECTABLE_POWER:
    (z_crit + z_power) / |s~| in the effect's units."""
    out = {}
    eta0 = prob.predict(base)
    Q = _project(J_b)
    zc = stats.norm.isf(cfg.fdr / max(1, len(cfg.mechanisms))) + stats.norm.isf(
        1.0 - T.DETECTABLE_POWER)
    for m in cfg.mechanisms:
        S = prob.fingerprint(base, eta0, m)
        St = S - Q @ (Q.T @ S)
        out[m] = {p.name: float(zc / max(np.linalg.norm(St[:, i]), 1e-300) * p.bounds[1])
                  for i, p in enumerate(CATALOGUE[m].effects)}
    return out


def _curves(prob, base, final):
    eb = prob.predict(base)
    ef = prob.predict(final)
    curves, resid = {}, {}
    for eid, yn, sl in prob.ev.curve_slices:
        c = prob.data.observations[eid][yn]
        curves.setdefault(eid, {})[yn] = {
            "x": c.x, "y": prob.y[sl],
            "baseline": None if eb is None else eb[sl],
            "extended": None if ef is None else ef[sl]}
        if eb is not None:
            resid.setdefault(eid, {})[yn] = prob.white(prob.y - eb)[sl]
    return curves, resid


def _separating_experiment(prob, data, eids, model, a, b, noise):
    """The candidate experiment that best tells mechanisms a and b apart: the
    one whose addition lowers the cosine between their orthogonalised
    fingerprints most.  Candidates: triaxial tests at confining pressures below
    and above the data's, volumetric strain in the triaxial tests."""
    from .data import Curve, Experiment
    tri = [e for e in eids if data.experiments[e].test_type == "triaxial"]
    if not tri:
        return {"description": "triaxial tests at several confining pressures", "cosine": None}
    e0 = data.experiments[tri[0]]
    c0 = data.observations[tri[0]]["deviatoric_stress_Pa"]
    s3 = sorted({data.experiments[e].conditions["confining_pressure_Pa"] for e in tri})
    cands = {}
    levels = [s3[0] / 3.0, s3[-1] * 3.0] if len(s3) else []
    exps, extra_ids = {}, []
    for i, lv in enumerate(levels):
        eid = f"__sep_{i}"
        exps[eid] = Experiment(eid, "triaxial", e0.density_kg_m3,
                               {**e0.conditions, "confining_pressure_Pa": lv})
        exps[eid + "/curves"] = {"deviatoric_stress_Pa": Curve(c0.x_name, c0.x,
                                                               "deviatoric_stress_Pa",
                                                               np.maximum(c0.y, 1.0), None)}
        extra_ids.append(eid)
    cands["triaxial tests at more confining pressures "
          f"({levels[0] / 1e3:.3g} and {levels[1] / 1e3:.3g} kPa besides "
          f"{[round(v / 1e3, 3) for v in s3]} kPa)"] = extra_ids
    has_vol = any("volumetric_strain" in data.observations[e] for e in tri)
    if not has_vol:
        vid = "__sep_vol"
        exps[vid] = Experiment(vid, "triaxial", e0.density_kg_m3, dict(e0.conditions))
        exps[vid + "/curves"] = {"volumetric_strain": Curve(c0.x_name, c0.x, "volumetric_strain",
                                                            np.full(c0.x.size, 1e-3), None)}
        cands["volumetric strain measured in the triaxial tests"] = [vid]
    # the existing data's part of both augmented matrices (the same for every candidate)
    eta0 = prob.predict(model)
    S0 = np.column_stack([prob.fingerprint(model, eta0, m)[:, 0] for m in (a, b)])
    J0 = _fd_jacobian(lambda v: prob.resid(model.with_u(v)), model.u(), len(PARAMETERS))
    best, tried = None, []
    rel = np.median([v["relative_point"] for v in noise.types.values()]) or 0.02
    for desc, ids in cands.items():
        ev = LabEvaluator(data, ids, prob.cfg.max_increment, threads=1, experiments=exps)
        try:
            def eta(mm, ev=ev):
                return ev(mm.material())

            base_eta = eta(model)
            sc = 1.0 / (rel * np.maximum(np.abs(base_eta).max(), 1e-12))
            cols = []
            for m in (a, b):
                spec = CATALOGUE[m]
                eff = {**model.effects, m: {p.name: T.FINGERPRINT_STEP * p.bounds[1]
                                            for p in spec.effects[:1]}}
                cols.append((eta(_Model(model.theta, eff, model.references)) - base_eta) * sc)
            Jn = _fd_jacobian(lambda v, eta=eta, sc=sc: eta(model.with_u(v)) * sc, model.u(),
                              len(PARAMETERS), base_eta * sc)
        except (RuntimeError, InputError):
            continue
        finally:
            ev.close()
        Saug = np.vstack([S0, np.column_stack(cols)])
        Jaug = np.vstack([J0, Jn])
        Q = _project(Jaug)
        St = Saug - Q @ (Q.T @ Saug)
        na, nb = np.linalg.norm(St, axis=0)
        cos = abs(float(St[:, 0] @ St[:, 1] / (na * nb))) if na > 0 and nb > 0 else 1.0
        tried.append({"description": desc, "cosine": cos})
        if best is None or cos < best["cosine"]:
            best = {"description": desc, "cosine": cos}
    best = best or {"description": "triaxial tests at several confining pressures",
                    "cosine": None}
    best["candidates"] = tried
    best["cosine_now"] = None
    return best


def _fd_jacobian(f, u, n, r0=None):
    """Forward differences of f in the first n [0, 1] coordinates of u (step
    1e-5, backward at the upper bound): (len(f(u)), n)."""
    r0 = f(u) if r0 is None else r0
    J = np.empty((r0.size, n))
    for i in range(n):
        h = 1e-5 if u[i] + 1e-5 <= 1.0 else -1e-5
        up = u.copy()
        up[i] += h
        J[:, i] = (f(up) - r0) / h
    return J


def write_diagnosis(diag: Diagnosis, out) -> dict:
    """Write OUT/diagnosis.json and OUT/report.md (plots as PNG beside it when
    matplotlib is installed).  Returns {name: path}."""
    import os
    if not isinstance(diag, Diagnosis):
        raise InputError(f"diag must be a Diagnosis (from diagnose), got {_show(diag)}")
    out = path_like("out", out)
    os.makedirs(out, exist_ok=True)
    paths = {"json": os.path.join(out, "diagnosis.json"), "report": os.path.join(out, "report.md")}
    with open(paths["json"], "w", encoding="utf-8") as f:
        json.dump(diag.to_dict(), f, indent=1, sort_keys=False)
    from ._report import write_report
    paths.update(write_report(diag, out))
    return paths
