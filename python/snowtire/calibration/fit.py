"""Baseline calibration: the Drucker-Prager snow parameters from lab tests.

The five parameters of :class:`snowtire.SnowMaterial` (:data:`PARAMETERS`) are
fitted by weighted least squares (``scipy.optimize.least_squares``) to any mix
of triaxial, oedometer and direct-shear curves in a
:class:`~snowtire.calibration.data.MeasuredData`.  The model of each test is the
C++ material-point driver (:func:`snowtire.material_point.run_path`, the update
the SPH step calls) along the lab path, evaluated at the measured x values:

- triaxial: isotropic consolidation to the confining pressure, then axial
  shortening with the lateral stress held (as ``material_point.triaxial``);
  y = deviatoric stress q and volumetric strain, both from the consolidated state.
- oedometer: axial shortening with zero lateral strain from zero stress (as
  ``material_point.oedometer``); y = axial stress.
- direct_shear: modelled as simple shear at constant normal stress
  (``material_point.simple_shear``: oedometric consolidation to the normal
  stress, then shear with the normal stress held and zero lateral strain);
  the shear strain is gamma = shear_displacement / specimen_height; y = tau_xz.
  A shear box forces a thin failure zone, which simple shear does not: the
  model's displacement scale is the specimen height, an assumption to keep in
  mind when the measured curve is compared.

Strains are engineering (compression positive) in the data; the path steps are
logarithmic (-ln(1 - e)) inside, as in ``material_point``.  Each interval
between measured x values is cut into steps no longer than ``max_increment``.

Residuals are (y - model) / sigma with sigma from y_sigma where given, else the
pooled replicate noise of the experiment's replicate set, else the residual RMS
per curve type (test type, y name) of the fit itself, iterated to a fixed point
(docs/measured_data.md).  Parameters are bounded (:data:`BOUNDS`) and mapped to
[0, 1] (E on a log scale; the dilatancy angle as psi / phi so that psi <= phi);
any may be fixed.  A small designed set of starts guards against local minima.
Uncertainty: the covariance s^2 (J^T J)^-1 of the weighted Jacobian at the
optimum, mapped to the physical parameters; parameters the data do not
constrain are flagged (:data:`UNCONSTRAINED_FRACTION`) instead of given an SE.

Plate-sinkage and tire-traction data need the emulator route
(:mod:`snowtire.calibration.emulator`; ``calibrate(data, emulator=em)``): mixed
with lab data they are skipped with a warning; alone, without an emulator, they
are refused.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import material_point as mp
from .._validate import (
    InputError,
    _show,
    boolean,
    integer,
    non_negative,
    positive,
)
from ..materials import SnowMaterial
from .data import LAB_TESTS, MeasuredData, MeasuredDataWarning, replicate_noise

#: the fitted parameters (SnowMaterial field names)
PARAMETERS = ("youngs_modulus", "poisson_ratio", "friction_angle", "cohesion", "dilatancy_angle")
UNITS = {"youngs_modulus": "Pa", "poisson_ratio": "-", "friction_angle": "deg",
         "cohesion": "Pa", "dilatancy_angle": "deg"}

#: physical ranges (SI; degrees).  E 0.1-100 MPa spans quasi-static snow moduli
#: (VALIDATION.md C: Scapozza's fit gives 16 MPa at 300 and 72 MPa at 400 kg/m^3;
#: explicit SPH runs use a few MPa); nu 0-0.45 (snow 0.2-0.3, C); phi 5-50 deg
#: (snow 20-25, trafficked snow 26-32, C); c 0-50 kPa (0.5-6 kPa, Wong's Bekker
#: table, B2); psi 0-phi (SnowMaterial requires psi <= phi; None: up to phi).
BOUNDS = {"youngs_modulus": (1.0e5, 1.0e8), "poisson_ratio": (0.0, 0.45),
          "friction_angle": (5.0, 50.0), "cohesion": (0.0, 5.0e4),
          "dilatancy_angle": (0.0, None)}

#: a parameter whose standard error exceeds this fraction of its range (in the
#: fitted coordinate: decades for E, [0, phi] for psi) is flagged unconstrained
UNCONSTRAINED_FRACTION = 0.25
#: a column of the weighted Jacobian below this fraction of the largest: no sensitivity
NO_SENSITIVITY = 1e-8
#: longest strain step (engineering strain; shear strain gamma for direct shear) of a
#: model path between measured points.  Triaxial and oedometer paths do not depend
#: on the step (measured: 1e-11 relative between 30 and 1200 steps); simple shear
#: converges first order in the step near the elastic-plastic transition (measured:
#: 3 % at gamma = 0.0067 with steps of 3.3e-3, 1.4 % with 8.3e-4), so a fine step
MAX_INCREMENT = 2.5e-4
#: consolidation steps before triaxial and direct shear (as material_point's default)
CONSOLIDATION_POINTS = 5
#: weighted residual of every point where the driver fails at a trial parameter set
FAILED_RESIDUAL = 1.0e3
#: step of the central-difference Jacobian in the [0, 1] coordinates
JACOBIAN_STEP = 1.0e-5

EMULATOR_MESSAGE = ("plate_sinkage/tire_traction calibration needs the emulator route "
                    "(snowtire.calibration.emulator.calibrate_emulated, or "
                    "calibrate(data, emulator=...))")


# ---------------------------------------------------------------------------
# the model of each lab test
# ---------------------------------------------------------------------------

def _grid(x: np.ndarray, max_inc: float) -> np.ndarray:
    """0, the sorted distinct x, and steps no longer than max_inc between them."""
    u = np.unique(np.concatenate([[0.0], x]))
    parts = [u[:1]]
    for a, b in zip(u[:-1], u[1:]):
        k = max(1, int(math.ceil((b - a) / max_inc - 1e-9)))
        parts.append(np.linspace(a, b, k + 1)[1:])
    return np.concatenate(parts)


def _consolidation(nc, target_cols, value):
    dL = np.zeros((nc, 9))
    mode = np.zeros((nc, 6), np.int32)
    mode[:, target_cols] = mp.STRESS
    target = np.zeros((nc, 6))
    target[:, target_cols] = -value * np.linspace(0.0, 1.0, nc + 1)[1:, None]
    return dL, mode, target


def _path_triaxial(model, rho, s3, e, **ctx):
    nc = CONSOLIDATION_POINTS
    all3 = [0, 1, 2, 3, 4, 5]
    dL0, m0, t0 = _consolidation(nc, all3, 0.0)
    t0[:, :3] = -s3 * np.linspace(0.0, 1.0, nc + 1)[1:, None]
    n = e.size - 1
    dL1 = np.zeros((n, 9))
    dL1[:, 8] = np.diff(np.log1p(-e))
    m1 = np.zeros((n, 6), np.int32)
    m1[:, :2] = mp.STRESS
    t1 = np.zeros((n, 6))
    t1[:, :2] = -s3
    r = mp.run_path(model, np.vstack([dL0, dL1]), np.vstack([m0, m1]), np.vstack([t0, t1]),
                    density=rho, **ctx)
    r.reference_row = nc
    return {"deviatoric_stress_Pa": r.deviator[nc:], "volumetric_strain":
            r.volumetric_strain[nc:]}


def _path_oedometer(model, rho, e, **ctx):
    n = e.size - 1
    if n == 0:
        return {"axial_stress_Pa": np.zeros(1)}
    dL = np.zeros((n, 9))
    dL[:, 8] = np.diff(np.log1p(-e))
    r = mp.run_path(model, dL, np.zeros((n, 6), np.int32), np.zeros((n, 6)), density=rho, **ctx)
    return {"axial_stress_Pa": r.axial_stress}


def _path_shear(model, rho, sn, g, **ctx):
    nc = CONSOLIDATION_POINTS
    dL0, m0, t0 = _consolidation(nc, [2], sn)
    n = g.size - 1
    dL1 = np.zeros((n, 9))
    dL1[:, 2] = np.diff(g)                      # L_xz: v_x = gamma_dot z
    m1 = np.zeros((n, 6), np.int32)
    m1[:, 2] = mp.STRESS
    t1 = np.zeros((n, 6))
    t1[:, 2] = -sn
    r = mp.run_path(model, np.vstack([dL0, dL1]), np.vstack([m0, m1]), np.vstack([t0, t1]),
                    density=rho, **ctx)
    return {"shear_stress_Pa": r.stress[nc:, 5]}


@dataclass
class _Exp:
    """One lab experiment prepared for the model: strain grid and where the data sit."""

    eid: str
    test_type: str
    rho: float
    condition: float
    grid: np.ndarray
    where: dict          # y_name -> indices into grid of each data x (file order)
    ctx: dict = field(default_factory=dict)   # strain_rate (1/s), temperature (deg C)


def _prepare(data: MeasuredData, eid: str, max_inc: float) -> _Exp:
    e = data.experiments[eid]
    curves = data.observations[eid]
    tt = e.test_type
    if tt == "direct_shear":
        h = e.conditions["specimen_height_m"]
        scale, cond = 1.0 / h, e.conditions["normal_stress_Pa"]
    else:
        scale = 1.0
        cond = e.conditions.get("confining_pressure_Pa", 0.0)
    xs = {yn: c.x * scale for yn, c in curves.items()}
    for yn, c in curves.items():
        x = xs[yn]
        bad = (x < 0) | ((x >= 1) if tt != "direct_shear" else np.zeros(x.shape, bool))
        if bad.any():
            i = int(np.argmax(bad))
            lim = "[0, 1)" if tt != "direct_shear" else ">= 0"
            raise InputError(
                f"experiment {eid!r} ({tt}): {c.x_name} must be {lim} for the material-point "
                f"model (a monotonic compression-positive path), got {c.x[i]!r} at point {i}")
    grid = _grid(np.concatenate(list(xs.values())), max_inc)
    where = {yn: np.searchsorted(grid, x) for yn, x in xs.items()}
    ctx = {k: float(e.conditions[c]) for k, c in (("strain_rate", "strain_rate_1_s"),
                                                  ("temperature", "temperature_C"))
           if e.conditions.get(c) is not None}
    return _Exp(eid, tt, e.density_kg_m3, cond, grid, where, ctx)


def _run(model, ex: _Exp) -> dict:
    if ex.test_type == "triaxial":
        out = _path_triaxial(model, ex.rho, ex.condition, ex.grid, **ex.ctx)
    elif ex.test_type == "oedometer":
        out = _path_oedometer(model, ex.rho, ex.grid, **ex.ctx)
    else:
        out = _path_shear(model, ex.rho, ex.condition, ex.grid, **ex.ctx)
    return {yn: out[yn][idx] for yn, idx in ex.where.items()}


def _lab_only(data: MeasuredData, what: str) -> list:
    """Ids of the lab experiments with points; others skipped (warning) or refused."""
    if not isinstance(data, MeasuredData):
        raise InputError(f"data must be a MeasuredData (see load_measurements), got "
                         f"{_show(data)}")
    lab = [k for k, e in data.experiments.items()
           if e.test_type in LAB_TESTS and k in data.observations]
    other = [k for k, e in data.experiments.items()
             if e.test_type not in LAB_TESTS and k in data.observations]
    if not lab:
        if other:
            raise InputError(f"{what}: {EMULATOR_MESSAGE} (the data hold only "
                             f"{sorted({data.experiments[k].test_type for k in other})} "
                             f"experiments: {other[:10]})")
        raise InputError(f"{what}: the data hold no lab experiment (one of {list(LAB_TESTS)}) "
                         "with observations")
    if other:
        warnings.warn(f"{what}: {len(other)} plate_sinkage/tire_traction experiment(s) "
                      f"skipped ({other[:10]}): {EMULATOR_MESSAGE}", MeasuredDataWarning,
                      stacklevel=3)
    return lab


def _snow(material) -> SnowMaterial:
    if not isinstance(material, SnowMaterial):
        raise InputError(f"material must be a SnowMaterial, got {_show(material)}")
    return material


def predict(material, data, max_increment: float = MAX_INCREMENT) -> dict:
    """The model's y at every measured x of the lab experiments in ``data``.

    Args:
        material: a SnowMaterial (its cone matching is used; 3D).
        data: MeasuredData; plate/tire experiments are skipped with a warning
            (refused when there is nothing else).
        max_increment: longest engineering-strain step of a path (> 0).
    Returns:
        {experiment_id: {y_name: array}} in the file order of each curve, SI.
    """
    material = _snow(material)
    lab = _lab_only(data, "predict")
    max_increment = positive("max_increment", max_increment)
    model = material.model(3)
    return {eid: _run(model, _prepare(data, eid, max_increment)) for eid in lab}


# ---------------------------------------------------------------------------
# parameter coordinates
# ---------------------------------------------------------------------------

class _Coords:
    """Map between the free parameters and u in [0, 1]^p."""

    def __init__(self, free, fixed):
        self.free = tuple(free)
        self.fixed = dict(fixed)
        lo_phi = BOUNDS["friction_angle"][0]
        if "dilatancy_angle" in self.fixed and "friction_angle" in self.free:
            lo_phi = max(lo_phi, self.fixed["dilatancy_angle"])
        self.lim = {
            "youngs_modulus": tuple(math.log10(b) for b in BOUNDS["youngs_modulus"]),
            "poisson_ratio": BOUNDS["poisson_ratio"],
            "friction_angle": (lo_phi, BOUNDS["friction_angle"][1]),
            "cohesion": BOUNDS["cohesion"],
            # as psi / phi when phi is free, else psi in [0, phi_fixed]
            "dilatancy_angle": (0.0, 1.0) if "friction_angle" in self.free
            else (0.0, self.fixed.get("friction_angle", 0.0)),
        }

    def _t(self, name, theta):
        v = theta[name]
        if name == "youngs_modulus":
            return math.log10(v)
        if name == "dilatancy_angle" and "friction_angle" in self.free:
            return v / theta["friction_angle"]
        return v

    def to_u(self, theta: dict) -> np.ndarray:
        u = []
        for n in self.free:
            lo, hi = self.lim[n]
            u.append((self._t(n, theta) - lo) / (hi - lo))
        return np.clip(np.array(u, float), 0.0, 1.0)

    def to_theta(self, u) -> dict:
        th = dict(self.fixed)
        t = {n: self.lim[n][0] + ui * (self.lim[n][1] - self.lim[n][0])
             for n, ui in zip(self.free, u)}
        for n in self.free:
            if n == "youngs_modulus":
                th[n] = 10.0 ** t[n]
            elif n != "dilatancy_angle":
                th[n] = float(t[n])
        if "dilatancy_angle" in self.free:
            r = t["dilatancy_angle"]
            th["dilatancy_angle"] = float(r * th["friction_angle"]) \
                if "friction_angle" in self.free else float(r)
        return th

    def dtheta_du(self, u) -> np.ndarray:
        """G[i, j] = d theta_i / d u_j (physical units)."""
        th = self.to_theta(u)
        p = len(self.free)
        g = np.zeros((p, p))
        for i, n in enumerate(self.free):
            lo, hi = self.lim[n]
            if n == "youngs_modulus":
                g[i, i] = th[n] * math.log(10.0) * (hi - lo)
            elif n == "dilatancy_angle" and "friction_angle" in self.free:
                j = self.free.index("friction_angle")
                g[i, i] = th["friction_angle"] * (hi - lo)
                g[i, j] = th[n] / th["friction_angle"] * \
                    (self.lim["friction_angle"][1] - self.lim["friction_angle"][0])
            else:
                g[i, i] = hi - lo
        return g

    def range_width(self, name, theta) -> float:
        """The width of a parameter's range in the coordinate the SE is judged in."""
        if name == "youngs_modulus":
            lo, hi = self.lim[name]
            return (hi - lo) * theta[name] * math.log(10.0)   # SE of E -> decades
        if name == "dilatancy_angle":
            return max(theta["friction_angle"], 1e-12)
        lo, hi = self.lim[name]
        return hi - lo


def _material(theta, density, cone) -> SnowMaterial:
    return SnowMaterial(density=density, cone=cone, **{n: theta[n] for n in PARAMETERS})


# ---------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------

@dataclass
class CalibrationResult:
    """A calibration of the baseline snow parameters.

    parameters: {name: value} for all of :data:`PARAMETERS` (SI, degrees).
    standard_errors: {name: SE or None}; None for a fixed parameter and for one
        the data do not constrain (see ``unconstrained``).
    free: the fitted parameters, in the order of ``covariance`` and ``correlation``.
    covariance: (p, p) covariance of the free parameters (physical units),
        s^2 (J^T J)^-1 mapped from the fitted coordinates; s^2 = chi2_reduced
        unless ``absolute_sigma`` (then 1).
    correlation: (p, p) correlation matrix (NaN rows for parameters without
        sensitivity).
    chi2, dof, chi2_reduced: sum of squared weighted residuals, n - p, their ratio.
    residuals / predictions / sigma: {experiment_id: {y_name: array}}, SI:
        y - model, the model, the sigma each point was weighted with.
    noise_source: {experiment_id: {y_name: "given" | "replicates" | "residuals"
        | "mixed"}}.
    unconstrained: {name: reason}; at_bound: parameters on a bound of their range.
    skipped: plate/tire experiments left out; start_costs: (start, cost) of each start.
    density, cone: of the returned ``material``.
    standard_errors_by_experiment: {name: SE or None}, cluster-robust over
        experiments: (J^T J)^-1 (sum_g J_g^T r_g r_g^T J_g) (J^T J)^-1 with the
        small-sample factor G/(G-1) (n-1)/(n-p), G experiments.  The plain
        ``standard_errors`` treat every point as independent; a lab curve's
        points share the specimen (a per-curve offset, a seating error), which
        makes them understate the uncertainty.  These do not assume a noise
        model; they need several experiments (None below 3, rough below ~10).
    """

    parameters: dict
    standard_errors: dict
    free: tuple
    covariance: np.ndarray
    correlation: np.ndarray
    chi2: float
    dof: int
    chi2_reduced: float
    residuals: dict = field(default_factory=dict)
    predictions: dict = field(default_factory=dict)
    sigma: dict = field(default_factory=dict)
    noise_source: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    unconstrained: dict = field(default_factory=dict)
    at_bound: tuple = ()
    skipped: tuple = ()
    start_costs: list = field(default_factory=list)
    density: float = 350.0
    cone: str | None = None
    standard_errors_by_experiment: dict = field(default_factory=dict)
    absolute_sigma: bool = False

    def __post_init__(self):
        if not isinstance(self.parameters, dict) or set(self.parameters) != set(PARAMETERS):
            raise InputError(f"parameters must be a dict with the keys {list(PARAMETERS)}, "
                             f"got {_show(self.parameters)}")
        for n in PARAMETERS:
            v = self.parameters[n]
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) \
                    or not math.isfinite(v):
                raise InputError(f"parameters[{n!r}] must be a finite number, got {_show(v)}")
        if not isinstance(self.free, tuple) or any(f not in PARAMETERS for f in self.free):
            raise InputError(f"free must be a tuple of names from {list(PARAMETERS)}, "
                             f"got {_show(self.free)}")
        p = len(self.free)
        for name in ("covariance", "correlation"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (p, p):
                raise InputError(f"{name} must have shape ({p}, {p}) (one row per free "
                                 f"parameter), got shape {a.shape}")
            setattr(self, name, a)

    @property
    def material(self) -> SnowMaterial:
        """The calibrated SnowMaterial (unconstrained parameters at their estimate)."""
        return _material(self.parameters, self.density, self.cone)

    @property
    def phi_c_correlation(self) -> float:
        """Correlation of friction angle and cohesion (NaN unless both are free)."""
        if "friction_angle" in self.free and "cohesion" in self.free:
            return float(self.correlation[self.free.index("friction_angle"),
                                          self.free.index("cohesion")])
        return float("nan")

    def correlation_of(self, a: str, b: str) -> float:
        """The correlation of two free parameters."""
        for n, v in (("a", a), ("b", b)):
            if not isinstance(v, str) or v not in self.free:
                raise InputError(f"{n} must be one of the free parameters {list(self.free)}, "
                                 f"got {_show(v)}")
        return float(self.correlation[self.free.index(a), self.free.index(b)])

    def summary(self) -> str:
        """A short table: estimate, SE, flags, and the fit statistics."""
        lines = [f"{'parameter':<17}{'estimate':>14}{'SE':>12}{'SE by exp.':>12}  unit  note"]
        for n in PARAMETERS:
            se = self.standard_errors.get(n)
            sc = self.standard_errors_by_experiment.get(n)
            note = "fixed" if n in self.fixed else self.unconstrained.get(n, "")
            if n in self.at_bound:
                note = (note + "; " if note else "") + "at bound"
            lines.append(f"{n:<17}{self.parameters[n]:>14.6g}"
                         f"{'-' if se is None else format(se, '.3g'):>12}"
                         f"{'-' if sc is None else format(sc, '.3g'):>12}  {UNITS[n]:<4}  {note}")
        lines.append(f"chi2_reduced {self.chi2_reduced:.4g} (chi2 {self.chi2:.4g}, dof {self.dof})"
                     f"; phi-c correlation {self.phi_c_correlation:.3f}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready dict (arrays as lists, NaN as None)."""
        def f(v):
            if isinstance(v, dict):
                return {str(k): f(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [f(x) for x in v]
            if isinstance(v, np.ndarray):
                return f(v.tolist())
            if isinstance(v, (float, np.floating)):
                return None if not math.isfinite(float(v)) else float(v)
            if isinstance(v, np.integer):
                return int(v)
            return v
        return f({
            "parameters": self.parameters, "units": UNITS,
            "standard_errors": self.standard_errors,
            "standard_errors_by_experiment": self.standard_errors_by_experiment,
            "free": list(self.free),
            "covariance": self.covariance, "correlation": self.correlation,
            "phi_c_correlation": self.phi_c_correlation, "chi2": self.chi2, "dof": self.dof,
            "chi2_reduced": self.chi2_reduced, "absolute_sigma": self.absolute_sigma,
            "fixed": self.fixed, "unconstrained": self.unconstrained,
            "at_bound": list(self.at_bound), "skipped": list(self.skipped),
            "noise_source": self.noise_source, "residuals": self.residuals,
            "sigma": self.sigma, "start_costs": [[s, c] for s, c in self.start_costs],
            "material": self.material.to_dict(),
        })


# ---------------------------------------------------------------------------
# calibration
# ---------------------------------------------------------------------------

def _fixed(fixed, material) -> dict:
    if fixed is None:
        return {}
    if isinstance(fixed, dict):
        items = dict(fixed)
    elif isinstance(fixed, (str, bytes)) or not hasattr(fixed, "__iter__"):
        raise InputError(f"fixed must be a dict {{name: value}} or a list of names (held at "
                         f"material's value), got {_show(fixed)}")
    else:
        items = {}
        for n in fixed:
            if not isinstance(n, str) or n not in PARAMETERS:
                raise InputError(f"fixed: {_show(n)} is not one of {list(PARAMETERS)}")
            items[n] = getattr(material, n)
    out = {}
    for n, v in items.items():
        if not isinstance(n, str) or n not in PARAMETERS:
            raise InputError(f"fixed: {_show(n)} is not one of {list(PARAMETERS)}")
        out[n] = _in_bounds(f"fixed[{n!r}]", n, v)
    return out


def _in_bounds(label, name, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(v)):
        raise InputError(f"{label} must be a finite number ({UNITS[name]}), got {_show(v)}")
    lo, hi = BOUNDS[name]
    hi_txt = "friction_angle" if hi is None else f"{hi:g}"
    if float(v) < lo or (hi is not None and float(v) > hi):
        raise InputError(f"{label} must lie in [{lo:g}, {hi_txt}] {UNITS[name]}, got {v!r}")
    return float(v)


def _e_guess(blocks) -> float:
    """Young's modulus from the first points' secant slopes (nu = 0.25 assumed)."""
    guesses = []
    for b in blocks:
        x, y = b["x"] * b["scale"], b["y"]
        k = np.argsort(x)
        x, y = x[k], y[k]
        m = x > 0
        if m.sum() == 0 or b["y_name"] == "volumetric_strain":
            continue
        slope = float(np.median(y[m][:3] / x[m][:3]))
        factor = {"deviatoric_stress_Pa": 1.0, "axial_stress_Pa": 1.25 * 0.5 / 0.75,
                  "shear_stress_Pa": 2.5}[b["y_name"]]
        if slope > 0:
            guesses.append(slope * factor)
    e = float(np.median(guesses)) if guesses else 1.0e7
    lo, hi = BOUNDS["youngs_modulus"]
    return min(max(e, lo * 1.01), hi / 1.01)


def _design(e_guess) -> list:
    """Centre plus a 2^(3-1) half fraction on (E, phi, c); nu and psi/phi alternate."""
    c = {"youngs_modulus": e_guess, "poisson_ratio": 0.25, "friction_angle": 25.0,
         "cohesion": 5.0e3, "dilatancy_angle": 0.25 * 25.0}
    out = [c]
    for se, sp in ((-1, -1), (1, -1), (-1, 1), (1, 1)):
        sc = se * sp
        phi = 15.0 if sp < 0 else 40.0
        out.append({"youngs_modulus": e_guess * (2.0 ** se),
                    "poisson_ratio": 0.1 if se < 0 else 0.35,
                    "friction_angle": phi, "cohesion": 20.0e3 if sc > 0 else 1.0e3,
                    "dilatancy_angle": (0.5 if sc > 0 else 0.1) * phi})
    return out


def _starts(starts, coords: _Coords, e_guess) -> list:
    if starts is None:
        return _design(e_guess)
    if isinstance(starts, dict):
        starts = [starts]
    if isinstance(starts, (str, bytes)) or not hasattr(starts, "__iter__"):
        raise InputError(f"starts must be a list of dicts {{name: value}}, got {_show(starts)}")
    starts = list(starts)
    if not starts:
        raise InputError("starts must hold at least one start, got an empty list")
    centre = _design(e_guess)[0]
    out = []
    for i, s in enumerate(starts):
        if not isinstance(s, dict):
            raise InputError(f"starts[{i}] must be a dict {{name: value}}, got {_show(s)}")
        d = dict(centre)
        for n, v in s.items():
            if not isinstance(n, str) or n not in PARAMETERS:
                raise InputError(f"starts[{i}]: {_show(n)} is not one of {list(PARAMETERS)}")
            if n in coords.fixed:
                raise InputError(f"starts[{i}]: {n!r} is fixed; a start gives free "
                                 "parameters only")
            d[n] = _in_bounds(f"starts[{i}][{n!r}]", n, v)
        phi = coords.fixed.get("friction_angle", d["friction_angle"])
        if d["dilatancy_angle"] > phi and "dilatancy_angle" in s:
            raise InputError(f"starts[{i}]: dilatancy_angle {d['dilatancy_angle']!r} exceeds "
                             f"the friction angle {phi!r}")
        out.append(d)
    return out


def _clustered_se(jac, r, bread, blocks, live, g, free, unconstrained) -> dict:
    """Cluster-robust SEs over experiments (see CalibrationResult): {name: SE or
    None}.  jac (n, p): whitened d(model)/du; r (n,): whitened residuals; bread:
    (J^T J)^-1 on the live coordinates (the plain covariance's, before s^2)."""
    out = {n_: None for n_ in PARAMETERS}
    eids = list(dict.fromkeys(b["eid"] for b in blocks))
    if len(eids) < 3 or bread is None:
        return out
    cl = np.concatenate([np.full(b["y"].size, eids.index(b["eid"])) for b in blocks])
    n, p = jac.shape
    J = jac[:, live]
    score = np.zeros((len(eids), J.shape[1]))
    np.add.at(score, cl, J * r[:, None])               # J_g^T r_g per experiment
    factor = len(eids) / (len(eids) - 1) * (n - 1) / max(n - p, 1)
    cov_u = np.zeros((p, p))
    idx = np.flatnonzero(live)
    cov_u[np.ix_(idx, idx)] = factor * bread @ (score.T @ score) @ bread
    cov = g @ cov_u @ g.T
    for i, name in enumerate(free):
        if name not in unconstrained:                  # dead parameters are in it too
            out[name] = float(math.sqrt(max(cov[i, i], 0.0)))
    return out


def calibrate(data, fixed=None, starts=None, material=None, *, absolute_sigma: bool = False,
              max_increment: float = MAX_INCREMENT, replicate_rtol: float = 1e-9,
              max_nfev: int = 400, emulator=None) -> CalibrationResult:
    """Fit the baseline Drucker-Prager parameters to the lab tests in ``data``.

    Args:
        data: MeasuredData (load_measurements); triaxial, oedometer and
            direct_shear curves are fitted; plate/tire experiments are skipped
            with a warning, and refused when there is nothing else.
        fixed: parameters held fixed: {name: value}, or a list of names held at
            ``material``'s value.
        starts: list of {name: value} starting points (missing names: the
            default centre); default: a designed set of 5 (centre plus a half
            fraction over E, phi and c).
        material: SnowMaterial giving the density and cone of the result and
            the values of parameters fixed by name; default SnowMaterial() with
            the median density of the fitted experiments.
        absolute_sigma: True: covariance (J^T J)^-1 with the sigmas taken as
            exact; False (default): scaled by chi2_reduced.
        max_increment: longest engineering-strain step of a model path.
        replicate_rtol: relative tolerance on conditions for replicates.
        max_nfev: function-evaluation limit of each least-squares run.
        emulator: an Emulator (snowtire.calibration.emulator) for plate/tire
            data: the data's experiments of its test type are fitted through
            it instead (calibrate_emulated; returns an EmulatedFit, with
            ``fixed`` as its fixed_values).
    """
    from scipy.optimize import least_squares

    if emulator is not None:
        from .emulator import calibrate_emulated
        return calibrate_emulated(data, emulator, fixed_values=fixed)

    lab = _lab_only(data, "calibrate")
    skipped = tuple(k for k in data.observations if k not in lab)
    if material is None:
        material = SnowMaterial(density=float(np.median(
            [data.experiments[k].density_kg_m3 for k in lab])))
    material = _snow(material)
    absolute_sigma = boolean("absolute_sigma", absolute_sigma)
    max_increment = positive("max_increment", max_increment)
    replicate_rtol = non_negative("replicate_rtol", replicate_rtol)
    max_nfev = integer("max_nfev", max_nfev, minimum=1)
    fx = _fixed(fixed, material)
    free = [n for n in PARAMETERS if n not in fx]
    if not free:
        raise InputError("fixed: every parameter is fixed, nothing to fit (use predict)")
    if "dilatancy_angle" in fx and "friction_angle" in fx and \
            fx["dilatancy_angle"] > fx["friction_angle"]:
        raise InputError(f"fixed: dilatancy_angle {fx['dilatancy_angle']!r} exceeds "
                         f"friction_angle {fx['friction_angle']!r}")
    coords = _Coords(free, fx)

    # the experiments and their points
    exps = {eid: _prepare(data, eid, max_increment) for eid in lab}
    rep = {}
    for est in replicate_noise(data.select(experiment_ids=lab), replicate_rtol):
        for m in est.members:
            rep[(m, est.y_name)] = est.sigma
    blocks = []
    for eid in lab:
        e = data.experiments[eid]
        scale = 1.0 / e.conditions["specimen_height_m"] if e.test_type == "direct_shear" else 1.0
        for yn, c in data.observations[eid].items():
            given = np.full(c.x.shape, np.nan) if c.y_sigma is None else c.y_sigma.copy()
            has = ~np.isnan(given)
            src = np.where(has, "given", "").astype(object)
            if (eid, yn) in rep:
                given[~has] = rep[(eid, yn)]
                src[~has] = "replicates"
            blocks.append({"eid": eid, "y_name": yn, "test_type": e.test_type, "x": c.x,
                           "y": c.y, "scale": scale, "sigma": given, "src": src})
    start_list = _starts(starts, coords, _e_guess(blocks))
    n = sum(b["y"].size for b in blocks)
    p = len(free)
    if n <= p:
        raise InputError(f"data: {n} points for {p} free parameters; the fit needs more "
                         "points than free parameters")
    # curve types whose noise comes from the residuals
    rtypes: dict[tuple, float] = {}
    for b in blocks:
        miss = np.isnan(b["sigma"])
        if miss.any():
            key = (b["test_type"], b["y_name"])
            scale_y = float(np.max(np.abs(b["y"]))) or 1.0
            rtypes[key] = max(rtypes.get(key, 0.0), 0.02 * scale_y)
            b["src"][miss] = "residuals"

    y_all = np.concatenate([b["y"] for b in blocks])

    def sigmas() -> np.ndarray:
        out = []
        for b in blocks:
            s = b["sigma"].copy()
            miss = b["src"] == "residuals"
            if miss.any():
                s[miss] = rtypes[(b["test_type"], b["y_name"])]
            out.append(s)
        return np.concatenate(out)

    def model(theta) -> np.ndarray:
        m = _material(theta, material.density, material.cone).model(3)
        runs = {eid: _run(m, ex) for eid, ex in exps.items()}
        return np.concatenate([runs[b["eid"]][b["y_name"]] for b in blocks])

    sig = sigmas()
    failures = [0]

    def resid(u):
        try:
            pred = model(coords.to_theta(u))
        except (RuntimeError, InputError):
            failures[0] += 1
            return np.full(n, FAILED_RESIDUAL)
        return (y_all - pred) / sig

    def solve(u0):
        r = least_squares(resid, u0, bounds=(0.0, 1.0), method="trf", x_scale=1.0,
                          diff_step=1e-7, ftol=1e-12, xtol=1e-12, gtol=1e-12,
                          max_nfev=max_nfev)
        return r.x, float(2.0 * r.cost)

    best, best_cost, costs = None, np.inf, []
    for s in start_list:
        theta0 = {**s, **fx}
        if "friction_angle" in fx:
            theta0["dilatancy_angle"] = min(theta0["dilatancy_angle"], fx["friction_angle"])
        u, cost = solve(coords.to_u(theta0))
        costs.append(({k: s[k] for k in free}, cost))
        if cost < best_cost:
            best, best_cost = u, cost
    # noise from the residuals: sigma^2 = RSS / (n_type (1 - p / n)), to a fixed point
    for _ in range(8 if rtypes else 0):
        raw = y_all - model(coords.to_theta(best))
        new = {}
        pos = 0
        acc: dict[tuple, list] = {k: [0.0, 0] for k in rtypes}
        for b in blocks:
            k = b["y"].size
            miss = b["src"] == "residuals"
            if miss.any():
                a = acc[(b["test_type"], b["y_name"])]
                a[0] += float(np.sum(raw[pos:pos + k][miss] ** 2))
                a[1] += int(miss.sum())
            pos += k
        for key, (rss, m) in acc.items():
            new[key] = math.sqrt(max(rss, 1e-300) / (m * (1.0 - p / n)))
        change = max(abs(new[k] / rtypes[k] - 1.0) for k in rtypes)
        rtypes.update(new)
        sig = sigmas()
        if change < 1e-4:
            break
        best, best_cost = solve(best)
    r_best = resid(best)
    chi2 = float(np.sum(r_best ** 2))
    dof = n - p
    chi2_red = chi2 / dof
    theta = coords.to_theta(best)

    # covariance from the weighted Jacobian (central differences, one-sided at a bound)
    jac = np.empty((n, p))
    h = JACOBIAN_STEP
    for j in range(p):
        up, dn = best.copy(), best.copy()
        if best[j] + h > 1.0:
            dn[j] -= h
            jac[:, j] = (resid(up) - resid(dn)) / h
        elif best[j] - h < 0.0:
            up[j] += h
            jac[:, j] = (resid(up) - resid(dn)) / h
        else:
            up[j] += h
            dn[j] -= h
            jac[:, j] = (resid(up) - resid(dn)) / (2 * h)
    jac = -jac                                    # d(model / sigma) / du
    norms = np.linalg.norm(jac, axis=0)
    live = norms > NO_SENSITIVITY * max(float(norms.max()), 1e-300)
    s2 = 1.0 if absolute_sigma else chi2_red
    cov_u = np.full((p, p), np.nan)
    bread = None
    if live.any():
        _, sv, vt = np.linalg.svd(jac[:, live], full_matrices=False)
        sv = np.maximum(sv, sv.max() * 1e-15)
        bread = (vt.T / sv ** 2) @ vt                  # (J^T J)^-1 on the live coordinates
        idx = np.flatnonzero(live)
        cov_u[np.ix_(idx, idx)] = bread * s2
    g = coords.dtheta_du(best)
    cov_l = np.where(np.isnan(cov_u), 0.0, cov_u)
    cov = g @ cov_l @ g.T
    dead = [free[j] for j in range(p) if not live[j]]
    # a parameter depending on a dead coordinate (psi = r phi) is dead too
    for i, name in enumerate(free):
        if any(g[i, j] != 0 and not live[j] for j in range(p)) and name not in dead:
            dead.append(name)
    for name in dead:
        i = free.index(name)
        cov[i, :] = cov[:, i] = np.nan
    se_all = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_all, se_all)
    unconstrained = {}
    for i, name in enumerate(free):
        if name in dead:
            unconstrained[name] = ("no sensitivity: the data do not depend on it "
                                   "(e.g. dilatancy without volumetric or shear data)")
            continue
        frac = se_all[i] / coords.range_width(name, theta)
        if frac > UNCONSTRAINED_FRACTION:
            others = [(abs(corr[i, j]), free[j]) for j in range(p)
                      if j != i and free[j] not in dead and np.isfinite(corr[i, j])]
            partner = ""
            if others:
                _, nm = max(others)
                partner = f"; most correlated with {nm} (rho = {corr[i, free.index(nm)]:+.3f})"
            unconstrained[name] = (f"SE {se_all[i]:.3g} {UNITS[name]} exceeds "
                                   f"{UNCONSTRAINED_FRACTION:g} of its range{partner}")
    se = {n_: None for n_ in PARAMETERS}
    for i, name in enumerate(free):
        if name not in unconstrained:
            se[name] = float(se_all[i])
    se_cl = _clustered_se(jac, r_best, bread, blocks, live, g, free, unconstrained)
    at_bound = tuple(name for j, name in enumerate(free) if best[j] <= 1e-6 or best[j] >= 1 - 1e-6)

    # per-experiment outputs
    pred = model(theta)
    sig = sigmas()
    residuals, predictions, sigma_d, source = {}, {}, {}, {}
    pos = 0
    for b in blocks:
        k = b["y"].size
        sl = slice(pos, pos + k)
        residuals.setdefault(b["eid"], {})[b["y_name"]] = y_all[sl] - pred[sl]
        predictions.setdefault(b["eid"], {})[b["y_name"]] = pred[sl]
        sigma_d.setdefault(b["eid"], {})[b["y_name"]] = sig[sl]
        kinds = set(b["src"].tolist())
        source.setdefault(b["eid"], {})[b["y_name"]] = kinds.pop() if len(kinds) == 1 \
            else "mixed"
        pos += k
    if failures[0]:
        warnings.warn(f"calibrate: the material-point driver failed at {failures[0]} trial "
                      "parameter set(s) (given a large residual)", MeasuredDataWarning,
                      stacklevel=2)
    return CalibrationResult(
        parameters={k: float(theta[k]) for k in PARAMETERS}, standard_errors=se,
        free=tuple(free), covariance=cov, correlation=corr, chi2=chi2, dof=dof,
        chi2_reduced=chi2_red, residuals=residuals, predictions=predictions, sigma=sigma_d,
        noise_source=source, fixed=fx, unconstrained=unconstrained, at_bound=at_bound,
        skipped=skipped, start_costs=costs, density=material.density, cone=material.cone,
        absolute_sigma=absolute_sigma, standard_errors_by_experiment=se_cl)
