"""The emulator route: calibration and discrepancy diagnosis of plate-sinkage
and tire-traction data (issue 11; docs/discrepancy.md, "The emulator route").

A plate or tire test costs minutes of SPH per point, so a fit that needs
thousands of model evaluations cannot call the simulator.  The route:

1. **Design.**  A space-filling Latin hypercube (:func:`latin_hypercube`,
   ``scipy.stats.qmc`` with the centred discrepancy optimised) over the inputs:
   the *tuned* parameters (snow friction angle, cohesion, the snow-tire
   contact friction), the effect parameters of the *candidate mechanisms*, and
   the *covariates* of the data (slip ratio, load, snow depth; sinkage for a
   plate).  Each design point is one simulator run (:func:`tire_runner`,
   :func:`plate_runner`) at one particle resolution, with its own standard
   error (batch means over lug passages for a drive).
2. **Emulator.**  One Gaussian process per output (:class:`Emulator`;
   ``sklearn.gaussian_process.GaussianProcessRegressor``): a constant times an
   anisotropic squared-exponential kernel on inputs scaled to [0, 1], plus a
   fitted white-noise nugget (the run-to-run scatter a run's own SE misses,
   e.g. the lattice noise); each run's SE^2 is added to the diagonal.  The
   prediction is a mean and a standard deviation.
3. **Fit.**  :func:`calibrate_emulated` fits the tuned parameters (mechanisms
   off) by weighted least squares with the emulator's predictive variance
   *added* to the measurement variance, sigma^2 = sigma_y^2 + s_emu^2(theta, x).
   s_emu depends on theta; it is held at the previous iterate and updated
   (a fixed point, 3 passes), so the optimiser cannot lower its cost by moving
   where the emulator knows least.
4. **Diagnosis.**  :func:`diagnose_emulated`: the baseline's global goodness
   of fit; a *numerical* check first (the particle resolution is a numerical
   factor, not a tuned parameter: the baseline is rerun at a second
   resolution, and a misfit that the finer resolution removes is reported as
   numerical, not blamed on physics); then each candidate mechanism of the
   emulator is fitted with every tuned parameter free, tested by the
   likelihood ratio (Benjamini-Hochberg across candidates), checked for
   identifiability against the tuned parameters (contact friction included),
   and accepted only when its held-out gain - leave one level of the held-out
   covariate (load, else depth) out - exceeds twice its standard error.

Names: an emulator input is a tuned parameter (``friction_angle`` deg,
``cohesion`` Pa, ``contact_friction`` -, or any other SnowMaterial field of
:data:`snowtire.calibration.PARAMETERS`), a mechanism effect parameter written
``"<mechanism>.<parameter>"`` (``"interlocking.peak_friction_increase_deg"``,
names from :data:`snowtire.mechanisms.CATALOGUE`), or a covariate: the
experiment condition (``load_N``, ``snow_depth_m``, ``inflation_Pa``,
``speed_m_s``, ``plate_width_m``) or the curve's x (``slip_ratio``,
``sinkage_m``).  An output is a y name of the data contract
(``adhesion_coefficient``, ``sinkage_m``, ``pressure_Pa``).  Everything is SI
except the angles (degrees), as in the data contract.
"""
from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .._validate import InputError, _show, finite, finite_array, integer, path_like, text
from ..mechanisms import CATALOGUE
from .data import CURVES, MeasuredData, load_measurements, replicate_noise
from .fit import PARAMETERS

__all__ = ["EmulatorInput", "Emulator", "EmulatedFit", "RunTable", "latin_hypercube",
           "run_design", "tire_runner", "plate_runner", "calibrate_emulated",
           "diagnose_emulated", "magic_formula_data", "KINDS", "TUNED_EXTRA", "EXAMPLES"]

#: stored example designs and runs shipped with the package (docs/discrepancy.md)
EXAMPLES = Path(__file__).resolve().parent.parent / "data"

#: input kinds: tuned parameters (re-tuned by every fit), candidate mechanism
#: effect parameters (0 = off: the baseline), covariates (the data's conditions)
KINDS = ("parameter", "mechanism", "covariate")
#: tuned parameters that are not SnowMaterial fields: the snow-tire static
#: friction coefficient (paper Table 5: 0.30; the kinetic one is kept at half
#: of it, the paper's 0.15/0.30)
TUNED_EXTRA = ("contact_friction",)
#: covariates an emulator may take: experiment conditions and curve x names
COVARIATES = ("load_N", "snow_depth_m", "inflation_Pa", "speed_m_s", "plate_width_m",
              "plate_length_m", "temperature_C", "slip_ratio", "sinkage_m")
#: conditions whose levels may form the held-out folds
HOLDOUTS = ("load_N", "snow_depth_m", "inflation_Pa", "speed_m_s", "plate_width_m",
            "temperature_C")
#: the emulated test types and the x name of their curves
FIELD_TESTS = ("plate_sinkage", "tire_traction")
#: fixed-point passes of the emulator variance in a fit (the fitted parameters
#: change by < 1e-3 of their range after the third on the tests' emulators)
VARIANCE_PASSES = 3
#: relative tolerance of a fixed condition of the design against the data
FIXED_RTOL = 1e-6


# ---------------------------------------------------------------------------
# inputs and the design
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class EmulatorInput:
    """One emulator input: its name, range (SI; degrees for angles) and kind.

    The design spans [low, high]; the emulator refuses to predict outside it
    (a Gaussian process reverts to its mean there: not a model).  A mechanism
    input must start at 0 (its baseline) and lie in the catalogue's range.
    """

    name: str
    low: float
    high: float
    kind: str
    unit: str = ""

    def __post_init__(self):
        text("name", self.name)
        if self.kind not in KINDS:
            raise InputError(f"kind of input {self.name!r} must be one of {list(KINDS)}, "
                             f"got {_show(self.kind)}")
        lo = float(finite_array(f"{self.name}.low", [self.low])[0])
        hi = float(finite_array(f"{self.name}.high", [self.high])[0])
        if not hi > lo:
            raise InputError(f"input {self.name!r}: high must exceed low, got [{lo!r}, {hi!r}]")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        if self.kind == "parameter" and self.name not in PARAMETERS + TUNED_EXTRA:
            raise InputError(f"parameter input {self.name!r} is not one of "
                             f"{list(PARAMETERS + TUNED_EXTRA)}")
        if self.kind == "covariate" and self.name not in COVARIATES:
            raise InputError(f"covariate input {self.name!r} is not one of {list(COVARIATES)}")
        if self.kind == "mechanism":
            mech, _, pname = self.name.partition(".")
            if mech not in CATALOGUE:
                raise InputError(f"mechanism input {self.name!r}: unknown mechanism {mech!r}; "
                                 f"known: {list(CATALOGUE)} (write '<mechanism>.<parameter>')")
            p = CATALOGUE[mech].parameter(pname)
            if p.role != "effect":
                raise InputError(f"mechanism input {self.name!r}: {pname!r} is a {p.role} "
                                 f"parameter; only effect parameters are emulated")
            if lo != 0.0:
                raise InputError(f"mechanism input {self.name!r} must start at 0 (the "
                                 f"baseline), got low {lo!r}")
            if hi > p.bounds[1]:
                raise InputError(f"mechanism input {self.name!r}: high {hi!r} exceeds the "
                                 f"catalogue range {p.bounds} ({p.source})")

    @property
    def mechanism(self) -> str | None:
        """The mechanism name of a mechanism input, else None."""
        return self.name.partition(".")[0] if self.kind == "mechanism" else None

    def to_unit(self, v):
        """Map values (input units) to [0, 1] over the range (arrays keep their shape)."""
        v = finite(self.name, v) if np.ndim(v) == 0 else finite_array(self.name, v)
        return (v - self.low) / (self.high - self.low)

    def from_unit(self, u):
        """Map [0, 1] coordinates back to input units."""
        name = f"{self.name} (unit coordinate)"
        u = finite(name, u) if np.ndim(u) == 0 else finite_array(name, u)
        return self.low + u * (self.high - self.low)


def _write_json(path, doc: dict) -> Path:
    p = Path(path_like("path", path))
    p.write_text(json.dumps(doc, indent=1))
    return p


def _read_json(path, what: str) -> dict:
    """The JSON object in `path`; InputError naming `what` and the file otherwise."""
    p = Path(path_like("path", path))
    try:
        d = json.loads(p.read_text())
    except (OSError, ValueError) as e:
        raise InputError(f"{what} {str(p)!r} cannot be read as JSON: {e}") from None
    if not isinstance(d, dict):
        raise InputError(f"{what} {str(p)!r} must hold a JSON object, got {_show(d)}")
    return d


def _inputs(inputs) -> tuple:
    if isinstance(inputs, EmulatorInput):
        inputs = [inputs]
    try:
        items = tuple(inputs)
    except TypeError:
        raise InputError(f"inputs must be a sequence of EmulatorInput, got {_show(inputs)}") \
            from None
    if not items or not all(isinstance(i, EmulatorInput) for i in items):
        raise InputError(f"inputs must be a non-empty sequence of EmulatorInput, "
                         f"got {_show(inputs)}")
    names = [i.name for i in items]
    if len(set(names)) != len(names):
        raise InputError(f"inputs: duplicate names in {names}")
    return items


def latin_hypercube(inputs, n: int, seed: int = 0, baseline_fraction: float = 0.0) -> np.ndarray:
    """A space-filling design over the inputs' ranges.

    Args:
        inputs: sequence of EmulatorInput (d of them).
        n: number of runs (>= 2; about 10 per input is the usual rule for a
            Gaussian-process emulator, Loeppky et al. 2009).
        seed: random seed (the design is reproducible).
        baseline_fraction: share of the runs put on the baseline face (every
            mechanism input 0), a Latin hypercube of their own over the other
            inputs.  A diagnosis fits the baseline there, where a plain
            hypercube has few runs (measured on tests/test_emulator.py's
            stand-in: emulator error 0.008 at the face with none, 2.4x its
            stated sd); 1/3 is the choice of the diagnosis designs.
    Returns:
        (n, d) array of input values (SI; degrees for angles), columns in the
        order of `inputs`.
    """
    from scipy.stats import qmc
    items = _inputs(inputs)
    n = integer("n", n, minimum=2)
    seed = integer("seed", seed, minimum=0)
    f = float(finite_array("baseline_fraction", [baseline_fraction])[0])
    if not 0.0 <= f < 1.0:
        raise InputError(f"baseline_fraction must lie in [0, 1), got {baseline_fraction!r}")
    mech = [k for k, i in enumerate(items) if i.kind == "mechanism"]
    n_base = int(round(f * n)) if mech else 0
    rng = np.random.default_rng(seed)
    u = qmc.LatinHypercube(d=len(items), optimization="random-cd", rng=rng).random(n - n_base)
    if n_base:
        ub = qmc.LatinHypercube(d=len(items), optimization="random-cd", rng=rng).random(n_base)
        ub[:, mech] = 0.0
        u = np.vstack([u, ub])
    return np.column_stack([i.from_unit(u[:, k]) for k, i in enumerate(items)])


# ---------------------------------------------------------------------------
# the emulator
# ---------------------------------------------------------------------------

def _gp_predict(gp, U):
    """Mean and sd of a fitted GaussianProcessRegressor (normalize_y, kernel
    k1 + White) at U: sklearn's own arithmetic with the inverse covariance
    cached, ~10x faster for the small batches a fit evaluates thousands of times."""
    from scipy.linalg import cho_solve
    if not hasattr(gp, "k_inv_"):
        gp.k_inv_ = cho_solve((gp.L_, True), np.eye(gp.L_.shape[0]))
    Ks = gp.kernel_.k1(U, gp.X_train_)
    mean = Ks @ gp.alpha_
    var = gp.kernel_.diag(U) - np.einsum("ij,jk,ik->i", Ks, gp.k_inv_, Ks)
    std, mu = np.ravel(gp._y_train_std)[0], np.ravel(gp._y_train_mean)[0]
    return mean * std + mu, np.sqrt(np.clip(var, 0.0, None)) * std


class Emulator:
    """Gaussian-process emulator of one simulator at one resolution.

    Args:
        inputs: sequence of EmulatorInput (d; names and ranges).
        X: (n, d) design matrix of the runs (input units).
        outputs: {y_name: (n,) array} simulator results per run (SI).
        output_se: {y_name: (n,) array} standard error of each result (>= 0),
            or None (then the nugget alone carries the run noise).
        test_type: "plate_sinkage" or "tire_traction" (the data it emulates).
        resolution: {name: value} of the numerical resolution of the runs
            (e.g. {"spacing_m": 0.01, "tire_resolution": 0.5}); not an input.
        fixed: {condition: value} held constant over the design (SI; ``tread``
            a string); data at other values are refused.
        source: free text: how the runs were made.
        seed: seed of the hyperparameter optimiser's restarts.
        restarts: extra random starts of the marginal-likelihood optimiser.
    """

    def __init__(self, inputs, X, outputs, output_se=None, *, test_type: str,
                 resolution=None, fixed=None, source: str = "", seed: int = 0,
                 restarts: int = 4):
        self.inputs = _inputs(inputs)
        d = len(self.inputs)
        self.X = finite_array("X", X, shape=(None, d))
        n = self.X.shape[0]
        if n < d + 2:
            raise InputError(f"X: an emulator of {d} inputs needs at least {d + 2} runs, "
                             f"got {n}")
        for k, i in enumerate(self.inputs):
            col = self.X[:, k]
            if col.min() < i.low - 1e-9 * abs(i.high - i.low) or \
                    col.max() > i.high + 1e-9 * abs(i.high - i.low):
                raise InputError(f"X column {i.name!r} leaves its range [{i.low}, {i.high}]: "
                                 f"[{col.min()!r}, {col.max()!r}]")
        if test_type not in FIELD_TESTS:
            raise InputError(f"test_type must be one of {list(FIELD_TESTS)}, got "
                             f"{_show(test_type)}")
        self.test_type = test_type
        if not isinstance(outputs, dict) or not outputs:
            raise InputError(f"outputs must be a non-empty dict {{y_name: array}}, "
                             f"got {_show(outputs)}")
        names = CURVES[test_type][1]
        self.outputs, self.output_se = {}, {}
        for yn, y in outputs.items():
            if yn not in names:
                raise InputError(f"outputs: {yn!r} is not a y name of {test_type} "
                                 f"({list(names)})")
            self.outputs[yn] = finite_array(f"outputs[{yn!r}]", y, shape=(n,))
            se = None if output_se is None else output_se.get(yn)
            se = np.zeros(n) if se is None else finite_array(f"output_se[{yn!r}]", se, shape=(n,))
            if (se < 0).any():
                raise InputError(f"output_se[{yn!r}] must be >= 0, got {se.min()!r}")
            self.output_se[yn] = se
        xname = CURVES[test_type][0]
        if xname not in [i.name for i in self.inputs]:
            raise InputError(f"inputs: a {test_type} emulator needs the covariate {xname!r} "
                             f"(the curves' x)")
        self.resolution = dict(resolution or {})
        self.fixed = dict(fixed or {})
        self.source = str(source)
        self.seed = integer("seed", seed, minimum=0)
        self.restarts = integer("restarts", restarts, minimum=0)
        self._gp = {yn: self._fit(yn) for yn in self.outputs}
        # the process's own sd is often optimistic between sparse runs; it is
        # scaled so that the leave-one-out standardised errors have unit RMS
        # (never scaled down), as in Bastos & O'Hagan (2009)'s diagnostics
        self._loo = {yn: self._leave_one_out(yn) for yn in self.outputs}
        self.sd_scale = {}
        for yn, (m, s) in self._loo.items():
            z = (self.outputs[yn] - m) / np.sqrt(s ** 2 + self.output_se[yn] ** 2)
            self.sd_scale[yn] = max(1.0, float(np.sqrt(np.mean(z ** 2))))

    # -- names
    @property
    def names(self) -> tuple:
        return tuple(i.name for i in self.inputs)

    def of_kind(self, kind: str) -> tuple:
        """The inputs of one kind ("parameter", "mechanism", "covariate")."""
        if kind not in KINDS:
            raise InputError(f"kind must be one of {list(KINDS)}, got {_show(kind)}")
        return tuple(i for i in self.inputs if i.kind == kind)

    def _unit(self, X):
        return np.column_stack([i.to_unit(X[:, k]) for k, i in enumerate(self.inputs)])

    def _fit(self, yn):
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
        y = self.outputs[yn]
        B = self._basis(self._unit(self.X))
        detrended = y - B @ np.linalg.lstsq(B, y, rcond=None)[0]
        scale = float(np.std(detrended)) or 1.0
        d = len(self.inputs)
        # length scales from 0.03 (a tenth of a typical design gap) to 30 (flat)
        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.full(d, 0.5), (0.03, 30.0))
                  + WhiteKernel(1e-2, (1e-8, 1.0)))
        alpha = (self.output_se[yn] / scale) ** 2 + 1e-10
        gp = GaussianProcessRegressor(kernel, alpha=alpha, normalize_y=True,
                                      n_restarts_optimizer=self.restarts,
                                      random_state=self.seed)
        U = self._unit(self.X)
        # a linear trend first (universal kriging, least squares): the process
        # then models the curvature only and reverts to the trend, not to a
        # constant, near the edges of the design
        trend = np.linalg.lstsq(self._basis(U), y, rcond=None)[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(U, y - self._basis(U) @ trend)
        gp.trend_ = trend
        return gp

    @staticmethod
    def _basis(U):
        return np.column_stack([np.ones(U.shape[0]), U])

    def hyperparameters(self, y_name: str) -> dict:
        """Fitted kernel of one output: amplitude, length scale per input
        (in [0, 1] units of its range) and the nugget (output units)."""
        gp = self._gp[self._output(y_name)]
        k = gp.kernel_
        scale = float(gp._y_train_std)
        return {"amplitude": float(math.sqrt(k.k1.k1.constant_value)) * scale,
                "length_scales": dict(zip(self.names, np.atleast_1d(k.k1.k2.length_scale)
                                          .astype(float).tolist())),
                "nugget_sd": float(math.sqrt(k.k2.noise_level)) * scale}

    def _output(self, y_name):
        if not isinstance(y_name, str) or y_name not in self._gp:
            raise InputError(f"y_name must be one of the emulated outputs {list(self._gp)}, "
                             f"got {_show(y_name)}")
        return y_name

    def check_inside(self, X, what: str = "X"):
        """Refuse points outside the design ranges (naming the input and value)."""
        X = np.atleast_2d(finite_array(what, X))
        if X.shape[1] != len(self.inputs):
            raise InputError(f"{what} must have {len(self.inputs)} columns {list(self.names)}, "
                             f"got shape {X.shape}")
        for k, i in enumerate(self.inputs):
            col = X[:, k]
            tol = 1e-9 * (i.high - i.low)
            bad = (col < i.low - tol) | (col > i.high + tol)
            if bad.any():
                j = int(np.argmax(bad))
                raise InputError(f"{what}: {i.name} = {float(col[j])!r} lies outside the "
                                 f"emulator's design range [{i.low}, {i.high}] ({i.unit}); "
                                 f"a Gaussian process does not extrapolate: extend the "
                                 f"design")

    def predict(self, X, y_name: str):
        """Emulated mean and standard deviation.

        Args:
            X: (m, d) inputs (or (d,)), inside the design ranges.
            y_name: the output.
        Returns:
            (mean, sd): (m,) arrays in the output's SI unit; sd includes the
            fitted nugget (run-to-run scatter) and the emulator's own
            uncertainty, scaled by ``sd_scale`` (leave-one-out calibration).
        """
        X = np.atleast_2d(finite_array("X", X))
        if X.shape[1] != len(self.inputs):
            raise InputError(f"X must have {len(self.inputs)} columns {list(self.names)}, "
                             f"got shape {X.shape}")
        self.check_inside(X)
        gp = self._gp[self._output(y_name)]
        U = self._unit(X)
        mean, sd = _gp_predict(gp, U)
        return mean + self._basis(U) @ gp.trend_, sd * self.sd_scale[y_name]

    def leave_one_out(self, y_name: str):
        """Leave-one-run-out predictions at the design points, kernel held at its fit.

        Returns:
            (mean, sd, y, se): (n,) arrays; the standardised error
            (y - mean) / sqrt(sd^2 + se^2) should look like N(0, 1) when the
            emulator's uncertainty is honest.
        """
        yn = self._output(y_name)
        mean, sd = self._loo[yn]
        return (mean.copy(), sd * self.sd_scale[yn], self.outputs[yn].copy(),
                self.output_se[yn].copy())

    def _leave_one_out(self, yn: str):
        """Unscaled leave-one-out (mean, sd), computed once at construction."""
        from sklearn.gaussian_process import GaussianProcessRegressor
        gp = self._gp[yn]
        U, y = self._unit(self.X), self.outputs[yn]
        alpha = np.asarray(gp.alpha)
        mean, sd = np.empty(y.size), np.empty(y.size)
        for j in range(y.size):
            keep = np.arange(y.size) != j
            g = GaussianProcessRegressor(gp.kernel_, alpha=alpha[keep], normalize_y=True,
                                         optimizer=None)
            B = self._basis(U)
            trend = np.linalg.lstsq(B[keep], y[keep], rcond=None)[0]
            g.fit(U[keep], y[keep] - B[keep] @ trend)
            m, s = g.predict(U[j:j + 1], return_std=True)
            mean[j], sd[j] = m[0] + B[j] @ trend, s[0]
        return mean, sd

    def validation(self) -> dict:
        """Leave-one-out check of every output: RMS error, the RMS of the
        standardised errors and the fraction inside +-2 sd (about 0.95 when
        the emulator's uncertainty is honest)."""
        out = {}
        for yn in self.outputs:
            m, s, y, se = self.leave_one_out(yn)
            z = (y - m) / np.sqrt(s ** 2 + se ** 2)
            out[yn] = {"rms_error": float(np.sqrt(np.mean((y - m) ** 2))),
                       "rms_standardised": float(np.sqrt(np.mean(z ** 2))),
                       "coverage_2sd": float(np.mean(np.abs(z) <= 2.0)),
                       "output_sd": float(np.std(y)), "runs": int(y.size)}
        return out

    # -- persistence
    def to_dict(self) -> dict:
        return {"test_type": self.test_type, "resolution": self.resolution,
                "fixed": self.fixed, "source": self.source, "seed": self.seed,
                "restarts": self.restarts,
                "inputs": [{"name": i.name, "low": i.low, "high": i.high, "kind": i.kind,
                            "unit": i.unit} for i in self.inputs],
                "X": self.X.tolist(),
                "outputs": {k: v.tolist() for k, v in self.outputs.items()},
                "output_se": {k: v.tolist() for k, v in self.output_se.items()}}

    def save(self, path) -> Path:
        """Write the design and its results (JSON; the Gaussian processes are
        refitted on load, deterministically)."""
        return _write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, d: dict) -> Emulator:
        if not isinstance(d, dict):
            raise InputError(f"emulator data must be a dict, got {_show(d)}")
        try:
            if not isinstance(d["inputs"], list) or not all(isinstance(i, dict)
                                                            for i in d["inputs"]):
                raise InputError(f"emulator data: inputs must be a list of "
                                 f"{{name, low, high, kind, unit}}, got {_show(d['inputs'])}")
            inputs = [EmulatorInput(**i) for i in d["inputs"]]
            return cls(inputs, np.asarray(d["X"], float), d["outputs"], d.get("output_se"),
                       test_type=d["test_type"], resolution=d.get("resolution"),
                       fixed=d.get("fixed"), source=d.get("source", ""),
                       seed=d.get("seed", 0), restarts=d.get("restarts", 4))
        except KeyError as e:
            raise InputError(f"emulator data: missing field {e.args[0]!r}") from None
        except TypeError as e:
            raise InputError(f"emulator data: malformed entry ({e})") from None

    @classmethod
    def load(cls, path) -> Emulator:
        """Read an emulator written by :meth:`save`."""
        return cls.from_dict(_read_json(path, "emulator file"))

    def __repr__(self):
        return (f"Emulator({self.test_type}, {self.X.shape[0]} runs, inputs {list(self.names)}, "
                f"outputs {list(self.outputs)}, resolution {self.resolution})")


# ---------------------------------------------------------------------------
# simulators: one design point -> outputs and their standard errors
# ---------------------------------------------------------------------------

def _material(values: dict, base_material, shapes=None):
    """`base_material` with the parameter and mechanism inputs of `values`
    applied; `shapes` {mechanism: {shape parameter: value}} fixes the shape
    parameters of a mechanism switched on (the catalogue default otherwise)."""
    snow = {k: float(v) for k, v in values.items() if k in PARAMETERS}
    mech = {m: dict(p) for m, p in (shapes or {}).items()}
    for k, v in values.items():
        if "." in k:
            m, _, pname = k.partition(".")
            mech.setdefault(m, {})[pname] = float(v)
    material = replace(base_material, **snow)
    if any("." in k for k in values):
        merged = base_material.mechanisms.to_dict()
        for m, p in mech.items():
            merged[m] = dict(merged.get(m, {}), **p)
        material = replace(material, mechanisms=merged)
    return material


def _check_shapes(shapes):
    """{mechanism: {shape parameter: value}}, checked against the catalogue."""
    if shapes is None:
        return
    from ..mechanisms import Mechanisms
    if not isinstance(shapes, dict):
        raise InputError(f"shapes must be a dict {{mechanism: {{parameter: value}}}}, "
                         f"got {_show(shapes)}")
    for m, ps in shapes.items():
        if m not in CATALOGUE:
            raise InputError(f"shapes: unknown mechanism {m!r}; known: {list(CATALOGUE)}")
        Mechanisms({m: ps})            # names, finiteness, ranges


def tire_runner(base=None, shapes=None, **config_overrides):
    """A simulator for :func:`run_design`: one reduced drive per design point.

    Inputs map onto :class:`snowtire.drive.DriveConfig`: SnowMaterial fields
    and mechanism parameters onto ``material``, ``contact_friction`` onto
    ``snow_tire_friction`` = (mu, mu / 2), ``slip_ratio`` onto ``slip``,
    ``load_N``, ``snow_depth_m``, ``inflation_Pa``, ``speed_m_s`` onto
    ``load``, ``depth``, ``pressure``, ``speed``.  The outputs are the steady
    means and batch-means SEs of ``adhesion_coefficient`` (mu_L) and
    ``sinkage_m``.

    Args:
        base: DriveConfig to start from (default DriveConfig()).
        shapes: {mechanism: {shape parameter: value}} of the emulated
            mechanisms (catalogue defaults otherwise).
        config_overrides: further DriveConfig fields for every run.
    Returns:
        callable(values: dict) -> ({y_name: value}, {y_name: se}).
    """
    from ..drive import DriveConfig, run_drive
    base = DriveConfig() if base is None else base
    if not isinstance(base, DriveConfig):
        raise InputError(f"base must be a DriveConfig, got {_show(base)}")
    if config_overrides:
        base = replace(base, **config_overrides)     # DriveConfig names an unknown field
    base.validate()
    _check_shapes(shapes)
    keymap = {"slip_ratio": "slip", "load_N": "load", "snow_depth_m": "depth",
              "inflation_Pa": "pressure", "speed_m_s": "speed"}

    def run(values: dict):
        material = _material(values, base.material, shapes)
        kw = {keymap[k]: float(v) for k, v in values.items() if k in keymap}
        if "contact_friction" in values:
            mu = float(values["contact_friction"])
            kw["snow_tire_friction"] = (mu, 0.5 * mu)
        cfg = replace(base, material=material, **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = run_drive(cfg)
        a, s = r.steady["adhesion"], r.steady["sinkage"]
        return ({"adhesion_coefficient": a.mean, "sinkage_m": s.mean},
                {"adhesion_coefficient": a.se, "sinkage_m": s.se})

    return run


def plate_runner(sinkages, shapes=None, **plate_kwargs):
    """A simulator for :func:`run_design`: one SPH plate-sinkage run per design
    point (:func:`snowtire.plate.plate_sinkage`), read at the given sinkages.

    The design's covariate ``sinkage_m`` is not a run input: each run gives the
    whole curve, so :func:`run_design` expands a run into one row per sinkage.

    Args:
        sinkages: (k,) sinkages (m) at which each run's pressure is read.
        shapes: as :func:`tire_runner`.
        plate_kwargs: plate_sinkage arguments for every run (bed, spacing, ...).
    Returns:
        callable(values: dict) -> ({"pressure_Pa": (k,)}, {"pressure_Pa": (k,)}).
    """
    from ..materials import SnowMaterial
    from ..plate import plate_sinkage
    z = finite_array("sinkages", sinkages, shape=(None,))
    if z.size == 0 or (z <= 0).any():
        raise InputError(f"sinkages must be a non-empty array of positive sinkages (m), "
                         f"got {_show(sinkages)}")
    _check_shapes(shapes)
    base_material = plate_kwargs.pop("material", None) or SnowMaterial()

    def run(values: dict):
        material = _material(values, base_material, shapes)
        kw = dict(plate_kwargs)
        if "plate_width_m" in values:
            kw["plate_width"] = float(values["plate_width_m"])
        kw.setdefault("max_sinkage", float(z.max()) * 1.02)
        r = plate_sinkage(material, **kw)
        # the pressure is read over a window of one spacing, the length of its
        # lattice ripple; the ripple's sd within the window is the run's SE (a
        # conservative one: the records in a window are correlated)
        p = r.pressure_at(z)
        if not np.isfinite(p).all():
            k = int(np.argmax(~np.isfinite(p)))
            raise InputError(f"plate_runner: the run recorded no pressure near sinkage "
                             f"{float(z[k])!r} m (it reached {float(r.sinkage.max())!r} m)")
        se = np.array([float(np.std(r.pressure[np.abs(r.sinkage - zi) <= 0.5 * r.spacing]))
                       for zi in z])
        return {"pressure_Pa": p}, {"pressure_Pa": se}

    run.sinkages = z
    return run


def run_design(runner, inputs, X, *, test_type: str, resolution=None, fixed=None,
               source: str = "", progress=None) -> Emulator:
    """Run the simulator at every design point and fit the emulator.

    Args:
        runner: callable(values dict) -> (outputs, ses) (:func:`tire_runner`,
            :func:`plate_runner` or the user's own).  A runner with a
            ``sinkages`` attribute returns whole curves; each run is expanded
            into one row per sinkage (the ``sinkage_m`` column of X is ignored).
        inputs: sequence of EmulatorInput; X: (n, d) design (input units).
        test_type, resolution, fixed, source: as :class:`Emulator`.
        progress: optional callable(i, n) after each run.
    Returns:
        Emulator.
    """
    if not callable(runner):
        raise InputError(f"runner must be callable(values) -> (outputs, ses), got "
                         f"{_show(runner)}")
    items = _inputs(inputs)
    X = finite_array("X", X, shape=(None, len(items)))
    if test_type not in FIELD_TESTS:
        raise InputError(f"test_type must be one of {list(FIELD_TESTS)}, got "
                         f"{_show(test_type)}")
    names = [i.name for i in items]
    curve = getattr(runner, "sinkages", None)
    rows, outs, ses = [], {}, {}
    for j, x in enumerate(X):
        values = {n: float(v) for n, v in zip(names, x) if n != "sinkage_m" or curve is None}
        o, s = runner(values)
        if curve is not None:
            k = names.index("sinkage_m")
            for q, zq in enumerate(curve):
                r = x.copy()
                r[k] = zq
                rows.append(r)
                for yn in o:
                    outs.setdefault(yn, []).append(float(np.asarray(o[yn])[q]))
                    ses.setdefault(yn, []).append(float(np.asarray(s[yn])[q]))
        else:
            rows.append(x)
            for yn in o:
                outs.setdefault(yn, []).append(float(o[yn]))
                ses.setdefault(yn, []).append(float(s[yn]))
        if progress is not None:
            progress(j + 1, X.shape[0])
    return Emulator(items, np.array(rows), outs, ses, test_type=test_type,
                    resolution=resolution, fixed=fixed, source=source)


class RunTable:
    """Simulator runs at one parameter set and a list of conditions: the second
    resolution of a numerical check, stored so that a notebook or a test can
    replay it without rerunning the drives.

    Calling it as ``resolution_check(values, conditions)`` returns the stored
    (mean, se) for each condition; it refuses parameter values other than the
    stored ones (the runs would not apply) and conditions it does not hold.

    Args:
        values: {input name: value} the runs were made at.
        conditions: list of {covariate: value}, one per run.
        outputs: {y_name: (k,) means}; output_se: {y_name: (k,) SEs}.
        y_name: the output the check compares (default: the only one, or
            adhesion_coefficient).
        resolution: {name: value} of the runs' numerical resolution.
        rtol: relative tolerance on matching values and conditions.
    """

    def __init__(self, values, conditions, outputs, output_se, *, y_name=None,
                 resolution=None, rtol: float = 1e-6):
        if not isinstance(values, dict) or not values:
            raise InputError(f"values must be a non-empty dict {{input: value}}, got "
                             f"{_show(values)}")
        self.values = {k: float(finite_array(f"values[{k!r}]", [v])[0]) for k, v in
                       values.items()}
        if not isinstance(conditions, (list, tuple)) or not conditions or \
                not all(isinstance(c, dict) for c in conditions):
            raise InputError(f"conditions must be a non-empty list of {{covariate: value}}, "
                             f"got {_show(conditions)}")
        self.conditions = [{k: float(v) for k, v in c.items()} for c in conditions]
        k = len(self.conditions)
        if not isinstance(outputs, dict) or not outputs:
            raise InputError(f"outputs must be a non-empty dict {{y_name: array}}, got "
                             f"{_show(outputs)}")
        self.outputs = {n: finite_array(f"outputs[{n!r}]", v, shape=(k,))
                        for n, v in outputs.items()}
        self.output_se = {n: finite_array(f"output_se[{n!r}]", (output_se or {}).get(
            n, np.zeros(k)), shape=(k,)) for n in self.outputs}
        if y_name is None:
            y_name = next(iter(self.outputs)) if len(self.outputs) == 1 else \
                "adhesion_coefficient"
        if y_name not in self.outputs:
            raise InputError(f"y_name must be one of {list(self.outputs)}, got {_show(y_name)}")
        self.y_name = y_name
        self.resolution = dict(resolution or {})
        self.rtol = float(rtol)

    @classmethod
    def run(cls, runner, values: dict, conditions, **kw) -> RunTable:
        """Make the table: ``runner(dict(values, **condition))`` for each condition."""
        if not callable(runner):
            raise InputError(f"runner must be callable, got {_show(runner)}")
        outs, ses = {}, {}
        for c in conditions:
            o, s = runner(dict(values, **c))
            for n in o:
                outs.setdefault(n, []).append(float(o[n]))
                ses.setdefault(n, []).append(float(s[n]))
        return cls(values, list(conditions), outs, ses, **kw)

    def _close(self, a, b):
        return abs(a - b) <= self.rtol * max(abs(a), abs(b), 1e-300)

    def __call__(self, values: dict, conditions):
        for k, v in self.values.items():
            if k in values and not self._close(float(values[k]), v):
                raise InputError(f"the stored runs were made at {k} = {v!r}, not "
                                 f"{float(values[k])!r}: rerun them at the new fit")
        mean, se = [], []
        ys, ss = self.outputs[self.y_name], self.output_se[self.y_name]
        for c in conditions:
            for j, stored in enumerate(self.conditions):
                if all(n in c and self._close(float(c[n]), v) for n, v in stored.items()):
                    mean.append(ys[j])
                    se.append(ss[j])
                    break
            else:
                raise InputError(f"no stored run at the condition {c}")
        return np.array(mean), np.array(se)

    def to_dict(self) -> dict:
        return {"values": self.values, "conditions": self.conditions,
                "outputs": {k: v.tolist() for k, v in self.outputs.items()},
                "output_se": {k: v.tolist() for k, v in self.output_se.items()},
                "y_name": self.y_name, "resolution": self.resolution, "rtol": self.rtol}

    def save(self, path) -> Path:
        """Write the table as JSON."""
        return _write_json(path, self.to_dict())

    @classmethod
    def load(cls, path) -> RunTable:
        """Read a table written by :meth:`save`."""
        d = _read_json(path, "run table")
        try:
            args = (d["values"], d["conditions"], d["outputs"], d.get("output_se"))
        except KeyError as e:
            raise InputError(f"run table {str(path)!r}: missing field {e.args[0]!r}") from None
        return cls(*args, y_name=d.get("y_name"), resolution=d.get("resolution"),
                   rtol=d.get("rtol", 1e-6))


def magic_formula_data(loads=(3600.0, 4535.0, 5400.0), slips=(0.05, 0.1, 0.15, 0.2, 0.3),
                       sigma: float = 0.01, replicates: int = 2, seed: int = 0,
                       fixed=None) -> MeasuredData:
    """The theoretical snow curve of VALIDATION.md B4 (Magic Formula, D = 0.3:
    :func:`snowtire.adhesion.theoretical_curves`, at the driving slip) as a
    "measured" mu-slip data set,
    the comparison of the paper's Fig. 13, with Gaussian noise.

    Args:
        loads: wheel loads (N), one set of experiments each (the curve itself
            does not depend on the load: the held-out fold tests that).
        slips: driving slip ratios S_R (-).
        sigma: noise sd per point (-), written as y_sigma.  The run-to-run
            scatter of field traction tests on snow is a few hundredths of mu;
            the notebook uses 0.02 (an engineering choice).
        replicates: experiments per load.
        seed: random seed.
        fixed: tire_traction conditions besides the load (default: the
            paper's 0.25 MPa, 8.33 m/s, 37.5 mm, radial tread; 350 kg/m^3).
    Returns:
        MeasuredData of tire_traction experiments, adhesion_coefficient vs slip_ratio.
    """
    from ..adhesion import theoretical_curves
    from .data import Curve, Experiment
    s = finite_array("slips", slips, shape=(None,))
    sig = float(finite_array("sigma", [sigma])[0])
    if not sig > 0:
        raise InputError(f"sigma must be > 0, got {sigma!r}")
    n_rep = integer("replicates", replicates, minimum=1)
    rng = np.random.default_rng(integer("seed", seed, minimum=0))
    cond = {"inflation_Pa": 0.25e6, "speed_m_s": 8.33, "snow_depth_m": 0.0375,
            "tread": "radial", **(fixed or {})}
    rho = float(cond.pop("density_kg_m3", 350.0))
    mu = theoretical_curves(s, "driving")["magic_formula"]     # B4 at the driving slip
    exps, obs = [], {}
    for load in finite_array("loads", loads, shape=(None,)):
        for r in range(n_rep):
            eid = f"mf-{int(round(load))}N-{r}"
            exps.append(Experiment(eid, "tire_traction", rho, dict(cond, load_N=float(load))))
            obs[eid] = [Curve("slip_ratio", s, "adhesion_coefficient",
                              mu + rng.normal(0.0, sig, s.size), np.full(s.size, sig))]
    return MeasuredData(exps, obs)


# ---------------------------------------------------------------------------
# data through the emulator
# ---------------------------------------------------------------------------

@dataclass
class _Points:
    """The data points an emulator sees: the covariate columns, y, sigma and
    the experiment of each point."""

    eids: list
    y_name: np.ndarray          # (m,) output of each point
    cov: dict                   # {covariate: (m,)}
    y: np.ndarray
    sigma: np.ndarray
    exp_of_point: np.ndarray
    noise_source: str

    def __len__(self):
        return int(self.y.size)


def _points(data: MeasuredData, em: Emulator, outputs=None) -> _Points:
    eids = [k for k, e in data.experiments.items()
            if e.test_type == em.test_type and data.observations.get(k)]
    if not eids:
        raise InputError(f"the data hold no {em.test_type} experiment with observations "
                         f"(the emulator's test type)")
    outputs = tuple(outputs or em.outputs)
    for yn in outputs:
        em._output(yn)
    cov_names = [i.name for i in em.of_kind("covariate")]
    xname = CURVES[em.test_type][0]
    noise = {(n.test_type, n.y_name): n.sigma for n in replicate_noise(data)}
    cols = {c: [] for c in cov_names}
    yn_of, ys, sig, expo = [], [], [], []
    sources = set()
    for j, eid in enumerate(eids):
        e = data.experiments[eid]
        for k, v in em.fixed.items():
            have = e.density_kg_m3 if k == "density_kg_m3" else e.conditions.get(k)
            if have is None:
                continue
            if isinstance(v, str) or isinstance(have, str):
                same = v == have
            else:
                same = abs(have - v) <= FIXED_RTOL * max(abs(v), 1e-300)
            if not same:
                raise InputError(f"experiment {eid!r}: {k} = {have!r} differs from the "
                                 f"emulator's fixed {k} = {v!r}; its design does not cover "
                                 f"it (add {k} as a covariate input or rerun the design)")
        for yn, c in data.observations[eid].items():
            if yn not in outputs:
                continue
            m = len(c)
            for cn in cov_names:
                if cn == xname:
                    cols[cn].extend(c.x.tolist())
                else:
                    v = e.conditions.get(cn)
                    if v is None:
                        raise InputError(f"experiment {eid!r} lacks the condition {cn!r} the "
                                         f"emulator takes as a covariate")
                    cols[cn].extend([float(v)] * m)
            yn_of.extend([yn] * m)
            ys.extend(c.y.tolist())
            s = np.full(m, np.nan) if c.y_sigma is None else c.y_sigma.copy()
            if np.isnan(s).any() and (em.test_type, yn) in noise:
                s = np.where(np.isnan(s), noise[(em.test_type, yn)], s)
                sources.add("replicates")
            elif not np.isnan(s).any():
                sources.add("y_sigma")
            sig.extend(s.tolist())
            expo.extend([j] * m)
    if not ys:
        raise InputError(f"the {em.test_type} data hold none of the emulated outputs "
                         f"{list(outputs)}")
    sig = np.array(sig)
    if np.isnan(sig).any():
        sources.add("residuals")
    pts = _Points(eids, np.array(yn_of), {k: np.array(v) for k, v in cols.items()},
                  np.array(ys), sig, np.array(expo), "+".join(sorted(sources)))
    # the data's covariates must lie in the design (checked once, naming the value)
    for i in em.of_kind("covariate"):
        col = pts.cov[i.name]
        tol = 1e-9 * (i.high - i.low)
        bad = (col < i.low - tol) | (col > i.high + tol)
        if bad.any():
            q = int(np.argmax(bad))
            raise InputError(f"experiment {eids[pts.exp_of_point[q]]!r}: {i.name} = "
                             f"{float(col[q])!r} lies outside the emulator's design range "
                             f"[{i.low}, {i.high}]")
    return pts


class _EmProblem:
    """The weighted least-squares problem of the data through an emulator."""

    def __init__(self, em: Emulator, pts: _Points):
        self.em, self.pts = em, pts
        self.params = [i for i in em.inputs if i.kind != "covariate"]
        self.index = {i.name: k for k, i in enumerate(em.inputs)}
        self.sigma_fixed = pts.sigma.copy()
        # an additive correction of the emulated mean and its variance (the
        # second-resolution shift of the numerical check), 0 otherwise
        self.offset = np.zeros(len(pts))
        self.offset_var = np.zeros(len(pts))
        self.evaluations = 0

    def design(self, values: dict) -> np.ndarray:
        """(m, d) emulator inputs: every data point at the parameter values
        (missing mechanism inputs: 0, the baseline)."""
        m = len(self.pts)
        X = np.empty((m, len(self.em.inputs)))
        for i in self.em.inputs:
            k = self.index[i.name]
            if i.kind == "covariate":
                X[:, k] = self.pts.cov[i.name]
            else:
                X[:, k] = values.get(i.name, 0.0 if i.kind == "mechanism" else
                                     0.5 * (i.low + i.high))
        return X

    def predict(self, values: dict):
        self.evaluations += 1
        X = self.design(values)
        mean = np.empty(len(self.pts))
        sd = np.empty(len(self.pts))
        for yn in set(self.pts.y_name.tolist()):
            sel = self.pts.y_name == yn
            mean[sel], sd[sel] = self.em.predict(X[sel], yn)
        return mean + self.offset, np.sqrt(sd ** 2 + self.offset_var)

    def fit(self, free: list, fixed_values: dict, rows=None, starts=None):
        """Least squares over the `free` inputs (names) with the emulator
        variance added to sigma^2 (fixed point, VARIANCE_PASSES passes).

        Returns (values, whitened residuals (all rows), total sigma, J (all rows,
        d r / d u_free), cost on `rows`)."""
        from scipy.optimize import least_squares
        rows = np.ones(len(self.pts), bool) if rows is None else rows
        items = [self.em.inputs[self.index[n]] for n in free]
        y = self.pts.y
        sig_y = self.sigma_fixed

        def values_of(u):
            v = dict(fixed_values)
            for i, uk in zip(items, u):
                v[i.name] = float(i.from_unit(uk))
            return v

        def resid(u, s_tot):
            mean, _ = self.predict(values_of(u))
            return ((y - mean) / s_tot)[rows]

        if starts is None:
            starts = _unit_starts(len(items)) if items else [np.zeros(0)]
        best = None
        for u0 in starts:
            u = np.asarray(u0, float)
            for _ in range(VARIANCE_PASSES):
                _, sd = self.predict(values_of(u))
                s_tot = np.sqrt(sig_y ** 2 + sd ** 2)
                if items:
                    sol = least_squares(resid, u, args=(s_tot,), bounds=(0.0, 1.0),
                                        x_scale=1.0, diff_step=1e-4, max_nfev=200)
                    u = sol.x
            cost = float(np.sum(resid(u, s_tot) ** 2))
            if best is None or cost < best[0]:
                best = (cost, u.copy(), s_tot.copy())
        cost, u, s_tot = best
        v = values_of(u)
        mean, _ = self.predict(v)
        r = (y - mean) / s_tot
        J = self.jacobian(items, v, s_tot)
        return v, r, s_tot, J, cost

    def jacobian(self, items, values: dict, s_tot, step=1e-4):
        """d r / d u of every free input (central differences in [0, 1] units,
        one-sided at a bound)."""
        J = np.zeros((len(self.pts), len(items)))
        for k, i in enumerate(items):
            u = float(i.to_unit(values[i.name]))
            lo, hi = max(0.0, u - step), min(1.0, u + step)
            vp, vm = dict(values), dict(values)
            vp[i.name] = float(i.from_unit(hi))
            vm[i.name] = float(i.from_unit(lo))
            mp_, _ = self.predict(vp)
            mm_, _ = self.predict(vm)
            J[:, k] = -(mp_ - mm_) / (hi - lo) / s_tot
        return J



def _unit_starts(k: int) -> list:
    """The centre and a 2-point Latin hypercube of the unit cube (reproducible)."""
    from scipy.stats import qmc
    u = qmc.LatinHypercube(d=k, rng=np.random.default_rng(1)).random(2)
    return [np.full(k, 0.5)] + [0.1 + 0.8 * r for r in u]


@dataclass
class EmulatedFit:
    """The baseline fit of plate/tire data through an emulator.

    Attributes:
        parameters: {name: value} of the tuned inputs (input units).
        standard_errors: {name: SE}; None where the data do not constrain it.
        correlation: {name: {name: r}} of the tuned inputs.
        chi2_reduced: whitened SSR / (points - tuned inputs).
        points: data points used; noise_source: where sigma_y came from.
        emulator_sd_rms: RMS emulator sd at the data (output units, per output).
        residuals: (m,) whitened residuals; prediction: (m,) emulated means.
    """

    parameters: dict
    standard_errors: dict
    correlation: dict
    chi2_reduced: float
    points: int
    noise_source: str
    emulator_sd_rms: dict
    residuals: np.ndarray = field(repr=False)
    prediction: np.ndarray = field(repr=False)

    def __post_init__(self):
        for name in ("parameters", "standard_errors", "correlation", "emulator_sd_rms"):
            if not isinstance(getattr(self, name), dict):
                raise InputError(f"{name} must be a dict, got {_show(getattr(self, name))}")
        self.points = integer("points", self.points, minimum=1)
        self.chi2_reduced = float(finite_array("chi2_reduced", [self.chi2_reduced])[0])
        self.residuals = finite_array("residuals", self.residuals, shape=(self.points,))
        self.prediction = finite_array("prediction", self.prediction, shape=(self.points,))

    def to_dict(self) -> dict:
        return {"parameters": self.parameters, "standard_errors": self.standard_errors,
                "correlation": self.correlation, "chi2_reduced": self.chi2_reduced,
                "points": self.points, "noise_source": self.noise_source,
                "emulator_sd_rms": self.emulator_sd_rms}


def _load(data):
    if not isinstance(data, MeasuredData):
        data = load_measurements(path_like("data", data))
    return data


def _uncertainty(prob, items, values, r, J, nu):
    chi2 = float(r @ r) / max(nu, 1)
    se, corr = {}, {}
    if not items:
        return se, corr, chi2
    try:
        cov_u = np.linalg.inv(J.T @ J) * max(1.0, chi2)
    except np.linalg.LinAlgError:
        cov_u = np.full((len(items), len(items)), np.inf)
    width = np.array([i.high - i.low for i in items])
    cov = cov_u * np.outer(width, width)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    for k, i in enumerate(items):
        # a parameter whose SE exceeds a quarter of its range is not constrained
        se[i.name] = float(sd[k]) if np.isfinite(sd[k]) and sd[k] < 0.25 * width[k] else None
        corr[i.name] = {j.name: (float(cov[k, q] / (sd[k] * sd[q]))
                                 if sd[k] > 0 and sd[q] > 0 and np.isfinite(cov[k, q])
                                 else None) for q, j in enumerate(items)}
    return se, corr, chi2


def calibrate_emulated(data, emulator: Emulator, *, fixed_values=None) -> EmulatedFit:
    """Fit the tuned parameters of the baseline to plate or tire data through an emulator.

    Args:
        data: a measured-data folder or MeasuredData; the experiments of the
            emulator's test type are used.
        emulator: Emulator of that test type.
        fixed_values: {input name: value} held fixed instead of fitted.
    Returns:
        EmulatedFit (mechanism inputs at 0: the baseline).
    """
    data = _load(data)
    if not isinstance(emulator, Emulator):
        raise InputError(f"emulator must be an Emulator, got {_show(emulator)}")
    pts = _points(data, emulator)
    return _baseline(_EmProblem(emulator, pts), dict(fixed_values or {}))


def _baseline(prob: _EmProblem, fixed_values: dict) -> EmulatedFit:
    em, pts = prob.em, prob.pts
    for k in fixed_values:
        if k not in prob.index:
            raise InputError(f"fixed_values: {k!r} is not an emulator input {list(prob.index)}")
    tuned = [i for i in em.of_kind("parameter") if i.name not in fixed_values]
    if np.isnan(prob.sigma_fixed).any():
        # no y_sigma and no replicates: the residual RMS per output (a fixed point)
        prob.sigma_fixed = np.where(np.isnan(pts.sigma), 1.0, pts.sigma)
        for _ in range(3):
            v, r, s_tot, J, _ = prob.fit([i.name for i in tuned], fixed_values)
            for yn in set(pts.y_name.tolist()):
                sel = (pts.y_name == yn) & np.isnan(pts.sigma)
                if sel.any():
                    mean, sd = prob.predict(v)
                    rms = float(np.sqrt(np.mean((pts.y[sel] - mean[sel]) ** 2)))
                    prob.sigma_fixed[sel] = max(rms, 1e-12)
    v, r, s_tot, J, _ = prob.fit([i.name for i in tuned], fixed_values)
    nu = len(pts) - len(tuned)
    se, corr, chi2 = _uncertainty(prob, tuned, v, r, J, nu)
    mean, sd = prob.predict(v)
    sd_rms = {yn: float(np.sqrt(np.mean(sd[pts.y_name == yn] ** 2)))
              for yn in sorted(set(pts.y_name.tolist()))}
    params = {i.name: v[i.name] for i in em.of_kind("parameter")}
    return EmulatedFit(params, se, corr, chi2, len(pts), pts.noise_source, sd_rms, r, mean)


# ---------------------------------------------------------------------------
# the diagnosis of plate/tire data
# ---------------------------------------------------------------------------

def _holdout_folds(data, pts: _Points, holdout):
    """Fold of each experiment: one level of the held-out covariate per fold
    (default load_N, else snow_depth_m, else the group, else one experiment per
    fold); the extrapolating fold is the highest level."""
    exps = [data.experiments[e] for e in pts.eids]
    if holdout is not None and holdout not in HOLDOUTS:
        raise InputError(f"holdout must be one of {list(HOLDOUTS)}, got {_show(holdout)}")
    candidates = [holdout] if holdout else ["load_N", "snow_depth_m", "inflation_Pa"]
    for c in candidates:
        vals = [e.conditions.get(c) for e in exps]
        if all(isinstance(v, float) for v in vals) and len(set(vals)) >= 2:
            levels = sorted(set(vals))
            return np.array([levels.index(v) for v in vals]), c, len(levels) - 1
        if holdout:
            raise InputError(f"holdout: {holdout!r} does not take two or more levels over the "
                             f"{pts.eids and exps[0].test_type} experiments")
    groups = [e.group for e in exps]
    if all(g is not None for g in groups) and len(set(groups)) >= 2:
        labels = sorted(set(groups))
        return np.array([labels.index(g) for g in groups]), "group", None
    return np.arange(len(exps)), "experiment", None


def _heldout_errors(prob, free, fixed_values, folds, start: dict):
    """Per-experiment whitened SSR of each experiment when its fold is held out
    (the model refitted on the other folds, from the all-data optimum `start`)."""
    n_exp = len(prob.pts.eids)
    err = np.full(n_exp, np.nan)
    items = [prob.em.inputs[prob.index[n]] for n in free]
    u0 = np.array([float(i.to_unit(start[i.name])) for i in items])
    for f in sorted(set(folds.tolist())):
        test_exp = folds == f
        test = test_exp[prob.pts.exp_of_point]
        v, r, _, _, _ = prob.fit(free, fixed_values, rows=~test, starts=[u0])
        sse = np.bincount(prob.pts.exp_of_point[test], weights=r[test] ** 2, minlength=n_exp)
        err[test_exp] = sse[test_exp]
    return err


def diagnose_emulated(data, emulator: Emulator, *, resolution_check=None, holdout=None,
                      config=None):
    """Where the baseline disagrees with plate or tire data, and why (the emulator route).

    Procedure (docs/discrepancy.md, "The emulator route"):

    1. Baseline fit of the tuned inputs (contact friction included when the
       emulator has it) with every mechanism input at 0; chi^2_nu against the
       noise (y_sigma, else replicates, else residuals: then no GOF verdict).
    2. Numerical cause first: ``resolution_check`` gives the baseline at a
       second particle resolution.  When the finer resolution's prediction
       fits the data (chi^2_nu within the GOF tolerance) while the emulated
       baseline does not, the outcome is ``inconclusive`` with the numerical
       cause ``resolution``: no mechanism is blamed.
    3. Each candidate mechanism of the emulator: fitted with every tuned input
       free; likelihood-ratio p-value (chi^2 with 1 dof per effect input,
       scaled by the extended fit's chi^2_nu when above 1); Benjamini-Hochberg
       at the configured FDR; identifiability iota against the tuned inputs;
       held-out gain (leave one level of ``holdout`` out) with the paired SE.
       Accepted when q <= FDR, iota >= the minimum, the gain exceeds
       gain_sigmas x SE, and the fitted effect is not at the top of the design.
    4. Outcome: ``discrepancy`` (accepted causes, best gain first),
       ``ambiguous`` (two accepted whose fingerprints have a cosine above the
       threshold and whose gains do not differ significantly),
       ``no_discrepancy`` (none accepted, chi^2_nu <= 1 + tolerance or not
       significant, and the emulator sd at the data at most emulator_sd_ratio x
       the noise), else ``inconclusive``.

    Args:
        data: measured-data folder or MeasuredData (experiments of the
            emulator's test type are used).
        emulator: Emulator of that test type with its candidate mechanism inputs.
        resolution_check: None, or callable(values: dict of the fitted baseline
            inputs, conditions: list of {covariate: value} per data point) ->
            (mean, se) arrays at a second particle resolution; or an Emulator
            of the same test type at another resolution (its mechanism inputs,
            if any, at 0).
        holdout: covariate whose levels form the held-out folds (default load_N,
            else snow_depth_m).
        config: DiagnosisConfig for the thresholds (default thresholds.py).
    Returns:
        Diagnosis (``info["route"] == "emulator"``).
    """
    import scipy.stats as ss

    from .diagnosis import Diagnosis, DiagnosisConfig, _bh, _gain
    t0 = time.perf_counter()
    cfg = config or DiagnosisConfig()
    if not isinstance(cfg, DiagnosisConfig):
        raise InputError(f"config must be a DiagnosisConfig, got {_show(cfg)}")
    data = _load(data)
    if not isinstance(emulator, Emulator):
        raise InputError(f"emulator must be an Emulator, got {_show(emulator)}")
    if resolution_check is not None and not (isinstance(resolution_check, Emulator)
                                             or callable(resolution_check)):
        raise InputError(f"resolution_check must be None, an Emulator or a callable, got "
                         f"{_show(resolution_check)}")
    if holdout is not None and holdout not in HOLDOUTS:
        raise InputError(f"holdout must be one of {list(HOLDOUTS)}, got {_show(holdout)}")
    em = emulator
    pts = _points(data, em)
    prob = _EmProblem(em, pts)
    base = _baseline(prob, {})
    tuned = [i.name for i in em.of_kind("parameter")]
    noise_known = "residuals" not in pts.noise_source
    n = len(pts)
    chi2_b = float(base.residuals @ base.residuals)
    folds, fold_by, extrap = _holdout_folds(data, pts, holdout)
    zero = {i.name: 0.0 for i in em.of_kind("mechanism")}
    err_b = _heldout_errors(prob, tuned, zero, folds, base.parameters)

    # -- 2. the numerical cause: the particle resolution
    numerical = None
    if resolution_check is not None:
        numerical = _resolution(prob, base, resolution_check, cfg)

    # -- 3. the candidate mechanisms
    bvals = dict(base.parameters, **zero)
    _, sd_b = prob.predict(bvals)
    s_b = np.sqrt(prob.sigma_fixed ** 2 + sd_b ** 2)
    Jb = prob.jacobian([i for i in em.of_kind("parameter")], bvals, s_b)
    mech_inputs: dict = {}
    for i in em.of_kind("mechanism"):
        mech_inputs.setdefault(i.mechanism, []).append(i)
    stats, pvals = {}, []
    for m, items in mech_inputs.items():
        free = tuned + [i.name for i in items]
        fixed0 = {k: v for k, v in zero.items() if k not in free}
        v, r, s_x, Jx, _ = prob.fit(free, fixed0)
        chi2_x = float(r @ r)
        k = len(items)
        scale = max(1.0, chi2_x / max(n - len(free), 1))
        lr = max(chi2_b - chi2_x, 0.0) / scale
        p = float(ss.chi2.sf(lr, k))
        # identifiability: the fingerprint of the effect at the baseline, less
        # what the tuned inputs' tangent space absorbs
        step = {i.name: 0.02 * (i.high - i.low) for i in items}
        fp = np.zeros(n)
        for i in items:
            vp = dict(bvals)
            vp[i.name] = step[i.name]
            mp_, _ = prob.predict(vp)
            fp += (mp_ - base.prediction) / s_b
        if Jb.shape[1]:
            coef = np.linalg.lstsq(Jb, fp, rcond=1e-10)[0]
            perp = fp - Jb @ coef
        else:
            perp = fp
        iota = float(np.linalg.norm(perp) / np.linalg.norm(fp)) if np.linalg.norm(fp) > 0 \
            else 0.0
        err_x = _heldout_errors(prob, free, fixed0, folds, v)
        gain, gain_se = _gain(err_b, err_x)
        extrap_gain = None
        if extrap is not None:
            sel = folds == extrap
            if np.isfinite(err_b[sel]).all() and err_b[sel].sum() > 0:
                extrap_gain = float(1.0 - err_x[sel].sum() / err_b[sel].sum())
        at_top = any(v[i.name] >= i.low + 0.98 * (i.high - i.low) for i in items)
        free_items = [em.inputs[prob.index[f]] for f in free]
        se_x, _, _ = _uncertainty(prob, free_items, v, r, Jx, n - len(free))
        stats[m] = {"statistic": float(math.sqrt(lr)), "p_value": p, "identifiability": iota,
                    "gain": gain, "gain_se": gain_se, "extrapolation_gain": extrap_gain,
                    "chi2_reduced": chi2_x / max(n - len(free), 1),
                    "parameters": {i.name: v[i.name] for i in items},
                    "effect": {i.name: v[i.name] for i in items},
                    "effect_se": {i.name: (se_x.get(i.name) if se_x.get(i.name) is not None
                                           else float("nan")) for i in items},
                    "values": v, "whitened_residuals": r,
                    "refit": {t: v[t] for t in tuned}, "at_top_of_design": at_top,
                    "fingerprint": perp, "heldout_error": err_x}
        pvals.append(p)
    q = _bh(np.array(pvals)) if pvals else np.array([])
    accepted = []
    for (m, s), qv in zip(stats.items(), q):
        s["q_value"] = float(qv)
        ok = (qv <= cfg.fdr and s["identifiability"] >= cfg.min_identifiability
              and np.isfinite(s["gain"]) and s["gain"] > cfg.gain_sigmas * s["gain_se"]
              and not s["at_top_of_design"]
              and (s["extrapolation_gain"] is None or s["extrapolation_gain"] >= 0.0))
        if numerical is not None and numerical["explains_misfit"]:
            ok = False
        s["verdict"] = "accepted" if ok else "rejected"
        if ok:
            accepted.append(m)
    accepted.sort(key=lambda m: -stats[m]["gain"])

    ambiguous = None
    if len(accepted) >= 2:
        a, b = accepted[:2]
        fa, fb = stats[a]["fingerprint"], stats[b]["fingerprint"]
        cos = float(abs(fa @ fb) / (np.linalg.norm(fa) * np.linalg.norm(fb)))
        d = stats[a]["heldout_error"] - stats[b]["heldout_error"]
        d = d[np.isfinite(d)]
        differ = d.size >= 3 and abs(d.mean()) > cfg.gain_sigmas * d.std(ddof=1) / \
            math.sqrt(d.size)
        if cos > cfg.ambiguity_cosine and not differ:
            ambiguous = {"mechanisms": [a, b], "cosine": cos,
                         "separating_experiment": {
                             "description": f"more levels of {fold_by} (or a covariate the "
                                            f"design holds fixed) where the two fingerprints "
                                            f"differ"}}
    gof_ok = noise_known and _gof_ok(base.chi2_reduced, n - len(tuned), cfg)
    # a tuned input the fit pins at the edge of the design: the best baseline
    # may lie outside it, so a misfit there may be the design's, not the model's
    at_edge = [i.name for i in em.of_kind("parameter")
               if min(base.parameters[i.name] - i.low, i.high - base.parameters[i.name])
               <= 0.02 * (i.high - i.low)]
    sd_ratio = float(np.sqrt(np.mean(sd_b ** 2) / np.mean(prob.sigma_fixed ** 2)))
    emulator_limited = sd_ratio > cfg.emulator_sd_ratio
    if numerical is not None and numerical["explains_misfit"]:
        outcome, causes = "inconclusive", []
    elif ambiguous:
        outcome, causes = "ambiguous", []
    elif accepted:
        outcome, causes = "discrepancy", accepted[:cfg.max_causes]
    elif gof_ok and not emulator_limited:
        outcome, causes = "no_discrepancy", []
    else:
        outcome, causes = "inconclusive", []

    if causes:
        best = stats[causes[0]]
        ext_params = dict(best["refit"])
        err_x = best["heldout_error"]
        ext_pred, _ = prob.predict(best["values"])
        ext_resid = best["whitened_residuals"]
    else:
        ext_params = dict(base.parameters)
        err_x = err_b
        ext_pred, ext_resid = base.prediction, base.residuals
    g, gse = _gain(err_b, err_x)
    hidden = ("fingerprint", "heldout_error", "values", "whitened_residuals")
    mechanisms = {m: {k: v for k, v in s.items() if k not in hidden} for m, s in stats.items()}
    units = {i.name: i.unit for i in em.inputs}
    final_chi2 = (stats[causes[0]]["chi2_reduced"] if causes else base.chi2_reduced)
    # per-curve records for the report's plots
    curves, covariates, residuals = {}, {}, {}
    xname = CURVES[em.test_type][0]
    for j, eid in enumerate(pts.eids):
        e = data.experiments[eid]
        covariates[eid] = {"test_type": e.test_type, "density_kg_m3": e.density_kg_m3,
                           **{k: v for k, v in e.conditions.items() if not isinstance(v, str)}}
        for yn in sorted(set(pts.y_name[pts.exp_of_point == j].tolist())):
            sel = (pts.exp_of_point == j) & (pts.y_name == yn)
            curves.setdefault(eid, {})[yn] = {
                "x": pts.cov[xname][sel], "y": pts.y[sel], "baseline": base.prediction[sel],
                "extended": ext_pred[sel] if causes else None}
            residuals.setdefault(eid, {})[yn] = base.residuals[sel]
    nu_b = n - len(tuned)
    # the baseline's whitened residuals against every covariate (points, OLS):
    # a slope z-score above 3 is a trend the noise does not explain
    trends = {}
    for cname, col in pts.cov.items():
        for yn in sorted(set(pts.y_name.tolist())):
            sel = pts.y_name == yn
            if sel.sum() >= 4 and np.ptp(col[sel]) > 0:
                res = ss.linregress(col[sel], base.residuals[sel])
                z = res.slope / res.stderr if res.stderr > 0 else 0.0
                trends.setdefault(cname, {})[yn] = {"slope_z": float(z), "n": int(sel.sum())}
    return Diagnosis(
        outcome=outcome, causes=list(causes),
        baseline={"parameters": base.parameters, "standard_errors": base.standard_errors,
                  "correlation": base.correlation, "units": units, "mechanisms": {},
                  "residual_trends": trends},
        extended={"parameters": ext_params, "units": units,
                  "mechanisms": {c: stats[c]["parameters"] for c in causes}},
        heldout={"baseline_error": float(np.nansum(err_b)), "extended_error":
                 float(np.nansum(err_x)), "gain": g, "gain_se": gse, "folds": fold_by,
                 "n_folds": int(len(set(folds.tolist()))), "extrapolating_fold": extrap,
                 "error_unit": "whitened SSR per experiment, summed (emulator variance "
                               "included)"},
        mechanisms=mechanisms, ambiguous=ambiguous,
        gof={"baseline_chi2_reduced": base.chi2_reduced, "chi2_reduced": final_chi2,
             "baseline_p_value": float(ss.chi2.sf(base.chi2_reduced * nu_b, nu_b)),
             "noise_known": noise_known, "tolerance": cfg.gof_tolerance,
             "passes": bool(noise_known and _gof_ok(final_chi2, nu_b, cfg))},
        noise={f"{em.test_type}: {yn}": {
            "description": f"sigma_y from {pts.noise_source}, plus the emulator's sd (RMS "
                           f"{sd:.3g} at the baseline fit)"}
            for yn, sd in base.emulator_sd_rms.items()},
        detectable={},
        info={"route": "emulator", "test_type": em.test_type, "n_points": n,
              "n_experiments": len(pts.eids), "emulator": repr(em),
              "emulator_resolution": em.resolution, "emulator_fixed": em.fixed,
              "emulator_validation": em.validation(), "numerical": numerical,
              "emulator_sd_over_noise": sd_ratio, "emulator_limited": emulator_limited,
              "baseline_at_design_edge": at_edge,
              "residual_rms_baseline": float(np.sqrt(np.mean(base.residuals ** 2))),
              "residual_rms_final": float(np.sqrt(np.mean(ext_resid ** 2))),
              "evaluations": prob.evaluations, "seconds": time.perf_counter() - t0,
              "thresholds": cfg.thresholds()},
        curves=curves, covariates=covariates, residuals=residuals)


def _resolution(prob: _EmProblem, base: EmulatedFit, check, cfg) -> dict:
    """The baseline at a second resolution against the data (step 2)."""
    pts = prob.pts
    values = dict(base.parameters)
    values.update({i.name: 0.0 for i in prob.em.of_kind("mechanism")})
    if isinstance(check, Emulator):
        if check.test_type != prob.em.test_type:
            raise InputError(f"resolution_check: an emulator of {check.test_type}, the data "
                             f"are {prob.em.test_type}")
        other = _EmProblem(check, pts)
        vals = {k: v for k, v in values.items() if k in other.index}
        mean, se = other.predict(vals)
        resolution = check.resolution
    elif callable(check):
        conditions = [{k: float(v[j]) for k, v in pts.cov.items()} for j in range(len(pts))]
        out = check(values, conditions)
        mean, se = (finite_array("resolution_check mean", out[0], shape=(len(pts),)),
                    finite_array("resolution_check se", out[1], shape=(len(pts),)))
        resolution = getattr(check, "resolution", None)
    else:
        raise InputError(f"resolution_check must be None, an Emulator or a callable, got "
                         f"{_show(check)}")
    # the shift the second resolution makes at the fitted baseline, applied as
    # an additive correction (multi-fidelity practice, Kennedy & O'Hagan 2000),
    # and the baseline refitted with it
    coarse, coarse_sd = prob.predict(values)
    shift = np.asarray(mean) - coarse
    corrected = _EmProblem(prob.em, pts)
    corrected.sigma_fixed = prob.sigma_fixed
    corrected.offset = shift
    corrected.offset_var = np.asarray(se) ** 2 + coarse_sd ** 2
    refit = _baseline(corrected, {})
    nu = max(len(pts) - len(base.parameters), 1)
    s = np.sqrt(prob.sigma_fixed ** 2 + coarse_sd ** 2)
    explains = bool(not _gof_ok(base.chi2_reduced, nu, cfg)
                    and _gof_ok(refit.chi2_reduced, nu, cfg))
    return {"resolution": resolution, "chi2_reduced_baseline": base.chi2_reduced,
            "chi2_reduced_second_resolution": refit.chi2_reduced,
            "refit_second_resolution": refit.parameters,
            "shift_rms_over_noise": float(np.sqrt(np.mean((shift / s) ** 2))),
            "explains_misfit": explains}


def _gof_ok(chi2_reduced: float, nu: int, cfg) -> bool:
    """The lack of fit is within the noise: chi^2_nu <= 1 + tolerance, or the
    chi-square test does not reject at gof_min_p (few points, thresholds.py)."""
    import scipy.stats as ss
    if chi2_reduced <= 1.0 + cfg.gof_tolerance:
        return True
    return bool(ss.chi2.sf(chi2_reduced * nu, nu) >= cfg.gof_min_p)
