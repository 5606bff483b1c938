"""Adhesion against slip: mu_L = F_x / F_z of the drive at several slip
ratios, beside the theoretical snow curves of VALIDATION.md B4 (issue 10).

>>> from snowtire.adhesion import adhesion_slip
>>> res = adhesion_slip([0.05, 0.2, 0.4])           # three drives, minutes each
>>> res.slip, res.adhesion, res.adhesion_se, res.theory["burckhardt"]
>>> res.peak_slip, res.falls_after_peak()
>>> res.save("adhesion_slip.csv")                     # or .h5

The theoretical curves are the Burckhardt model and the Magic Formula with
the snow coefficients that VALIDATION.md B4 quotes.  They are empirical fits
for a car tire on a snow-covered road; the paper's curve (its Fig. 13, from
Shoop et al. 1994) is a different one.  They are a level to read the
simulated curve against, not a reference solution.

Slip definitions (NUMERICS.md, "Rolling set-up"): driving
S = 1 - v/(omega R) and SAE kappa = (omega R - v)/v; under traction
kappa = S/(1 - S), so the two differ by 25 % at S = 0.2 and by 67 % at 0.4.
Each curve is evaluated in the slip its source uses (see
:func:`theoretical_curves`).
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ._validate import (
    InputError,
    boolean,
    choice,
    finite,
    finite_array,
    instance,
    path_like,
    positive,
    text,
)
from .stats import SteadyMean, differs

#: the theoretical snow curves of VALIDATION.md B4, in the order they are reported
CURVES = ("burckhardt", "magic_formula")

#: slip definitions (as snowtire.drive.SLIP_DEFINITIONS)
DEFINITIONS = ("driving", "sae")
#: file suffixes AdhesionSlipResult.save writes: CSV, HDF5
SAVE_SUFFIXES = (".csv", ".h5", ".hdf5")

#: result columns: attribute -> unit
COLUMNS = {
    "slip": "-", "adhesion": "-", "adhesion_se": "-", "gross_adhesion": "-",
    "gross_adhesion_se": "-", "net_traction": "N", "net_traction_se": "N",
    "vertical_force": "N", "vertical_force_se": "N", "sinkage": "m", "sinkage_se": "m",
    "wall_time": "s", "tractive_efficiency": "-", "tractive_efficiency_se": "-",
}


# ------------------------------------------------------- theoretical curves
def burckhardt(slip, c1: float = 0.1946, c2: float = 94.129, c3: float = 0.0646) -> np.ndarray:
    """Burckhardt's tire-road friction curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s.

    Source: M. Burckhardt, *Fahrwerktechnik: Radschlupf-Regelsysteme*,
    Vogel, Wuerzburg 1993, as tabulated for road surfaces in U. Kiencke and
    L. Nielsen, *Automotive Control Systems* (Springer); the defaults are the
    snow row quoted by VALIDATION.md B4 (c1 = 0.1946, c2 = 94.129,
    c3 = 0.0646).

    With these coefficients the curve peaks at s* = ln(c1 c2 / c3) / c2 =
    0.0600 with mu* = c1 - c3/c2 - c3 s* = 0.1900 (verified: B4's "peak 0.190
    at s = 0.060" holds), and falls to 0.130 at s = 1.

    Slip: Burckhardt's wheel slip, (omega R - v) / max(omega R, v); under
    traction that is the driving definition 1 - v/(omega R).  Negative slip
    (braking) gives -mu(|s|): the formula is written for |s| and extended as
    an odd function, since c1 (1 - exp(-c2 s)) diverges for s < 0.

    Args:
        slip: scalar or array of slip ratios (-), any shape.
        c1, c2, c3: the coefficients (-).
    Returns:
        mu (-), numpy array of the shape of ``slip`` (0-d for a scalar).
    """
    s = finite_array("slip", slip)
    c1 = finite("c1", c1)
    c2 = positive("c2", c2)
    c3 = finite("c3", c3)
    a = np.abs(s)
    return np.sign(s) * (c1 * (1.0 - np.exp(-c2 * a)) - c3 * a)


def magic_formula(slip, B: float = 5.0, C: float = 2.0, D: float = 0.3,
                  E: float = 1.0) -> np.ndarray:
    """Pacejka's Magic Formula mu(k) = D sin(C atan(B k - E (B k - atan(B k)))).

    Source: E. Bakker, L. Nyborg and H. B. Pacejka, SAE 870421 (1987);
    H. B. Pacejka, *Tire and Vehicle Dynamics* (Butterworth-Heinemann).  The
    defaults are the snow set VALIDATION.md B4 quotes (B = 5, C = 2, D = 0.3,
    E = 1: the "typical coefficients" table of MathWorks' Simscape
    Tire-Road Interaction (Magic Formula) block).

    With E = 1 the argument reduces to atan(B k), so mu = D sin(C atan(atan(B k)));
    with C = 2 it peaks at exactly mu* = D = 0.300 where atan(B k) = tan(pi/4)
    = 1, i.e. k* = tan(1)/B = 0.3115 (verified: B4's "peak 0.300 near
    s = 0.31" holds), and tends to D sin(2 atan(pi/2)) = 0.272 as k grows.

    Slip: Pacejka's longitudinal slip k = (omega R - v)/|v|, the SAE
    definition.  In the driving definition S = k/(1 + k) the peak lies at
    S = 0.2375 (see :func:`theoretical_curves`).

    Args:
        slip: scalar or array of slip ratios k (-), any shape.
        B (-), C (-), D (-, the peak), E (-): the coefficients.
    Returns:
        mu (-), numpy array of the shape of ``slip`` (0-d for a scalar).
    """
    s = finite_array("slip", slip)
    B, C, D, E = (finite(k, v) for k, v in (("B", B), ("C", C), ("D", D), ("E", E)))
    bk = B * s
    return D * np.sin(C * np.arctan(bk - E * (bk - np.arctan(bk))))


def to_sae(slip, definition: str = "driving") -> np.ndarray:
    """SAE slip k = (omega R - v)/v (-) of slip ratios in ``definition``
    ("driving": k = S/(1 - S), S < 1; "sae": unchanged,
    k >= -1 (-1: a locked wheel)).  Array of slip's shape."""
    choice("definition", definition, DEFINITIONS)
    s = finite_array("slip", slip)
    if definition == "driving":
        if np.any(s >= 1.0):
            raise InputError(f"slip must be < 1 under the driving definition "
                             f"S = 1 - v/(omega R), got {float(s[s >= 1.0].flat[0])!r}")
        return s / (1.0 - s)
    if np.any(s < -1.0):
        raise InputError(f"slip must be >= -1 under the SAE definition (omega R - v)/v "
                         f"(-1: a locked wheel), got {float(s[s < -1.0].flat[0])!r}")
    return s.copy()


def to_wheel_slip(slip, definition: str = "driving") -> np.ndarray:
    """Burckhardt's wheel slip (omega R - v)/max(omega R, v) (-) of slip
    ratios in ``definition``: the driving slip under traction, the SAE slip
    under braking.  Array of slip's shape, in [-1, 1]."""
    k = to_sae(slip, definition)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(k >= 0.0, k / (1.0 + k), k)


def theoretical_curves(slip, definition: str = "driving") -> dict[str, np.ndarray]:
    """The B4 snow curves at the given slip ratios.

    Each curve is evaluated in its own source's slip: Burckhardt in the wheel
    slip (:func:`to_wheel_slip`; the driving slip under traction), the Magic
    Formula in the SAE slip (:func:`to_sae`).  So at driving S = 0.4 the Magic
    Formula is read at k = 0.667.

    Args:
        slip: slip ratios (-) in ``definition``, any shape.
        definition: "driving" (S = 1 - v/(omega R)) or "sae" ((omega R - v)/v).
    Returns:
        {"burckhardt": mu, "magic_formula": mu}, arrays (-) of slip's shape.
    """
    return {"burckhardt": burckhardt(to_wheel_slip(slip, definition)),
            "magic_formula": magic_formula(to_sae(slip, definition))}


# ----------------------------------------------------------- input checks
def check_slips(slips, definition: str = "driving") -> np.ndarray:
    """The slip ratios as a (n,) float array; InputError naming ``slips`` and
    the value unless they are a non-empty 1-D sequence of distinct finite
    numbers, each valid for ``definition`` (driving: -1 < S < 1; SAE: k > -1)."""
    choice("definition", definition, DEFINITIONS)
    if isinstance(slips, (str, bytes)):
        raise InputError(f"slips must be a 1-D sequence of slip ratios, got the string {slips!r}")
    try:
        raw = np.asarray(slips)
    except (TypeError, ValueError) as e:
        raise InputError(f"slips must be a 1-D sequence of slip ratios, got {slips!r} ({e})")\
            from None
    if raw.dtype.kind not in "iuf":
        raise InputError(f"slips must be numbers (slip ratios), got {slips!r}")
    if raw.ndim != 1:
        raise InputError(f"slips must be a 1-D sequence of slip ratios, got shape {raw.shape}: "
                         f"{slips!r}")
    if raw.size == 0:
        raise InputError(f"slips must hold at least one slip ratio, got {slips!r}")
    s = raw.astype(float)
    for i, v in enumerate(s):
        if not math.isfinite(v):
            raise InputError(f"slips[{i}] = {float(v)!r} is not a finite slip ratio "
                             f"(slips {slips!r})")
        if definition == "driving" and not (-1.0 < v < 1.0):
            raise InputError(f"slips[{i}] = {float(v)!r} must lie in (-1, 1) under the driving "
                             f"definition S = 1 - v/(omega R) (slips {slips!r})")
        if definition == "sae" and not v > -1.0:
            raise InputError(f"slips[{i}] = {float(v)!r} must exceed -1 under the SAE definition "
                             f"(omega R - v)/v (slips {slips!r})")
    if np.unique(s).size != s.size:
        raise InputError(f"slips must be distinct (a drive is deterministic), got {slips!r}")
    return s


# ------------------------------------------------------------- the result
@dataclass
class AdhesionSlipResult:
    """The adhesion-slip curve of :func:`adhesion_slip`.

    Arrays are (n,), one entry per slip in the order given; means and batch
    standard errors over each drive's steady window (SteadyMean):

    slip (-, in ``slip_definition``), adhesion mu_L = F_x/F_z (-, net traction
    over vertical force) and adhesion_se, gross_adhesion (gross traction
    T/R over F_z, -) and its se, net_traction (N) and se, vertical_force F_z
    (N) and se, sinkage (m) and se, wall_time (s per drive), tractive_efficiency
    (drawbar power / rim power, -) and its se (NaN where a runner's result has
    none, the default when not given).
    theory: {curve: (n,) mu (-)}, the B4 curves at the same slips
    (:func:`theoretical_curves`).  config: the base DriveConfig as a dict.
    drives: the runner's results (not saved).
    """

    slip: np.ndarray
    adhesion: np.ndarray
    adhesion_se: np.ndarray
    gross_adhesion: np.ndarray
    gross_adhesion_se: np.ndarray
    net_traction: np.ndarray
    net_traction_se: np.ndarray
    vertical_force: np.ndarray
    vertical_force_se: np.ndarray
    sinkage: np.ndarray
    sinkage_se: np.ndarray
    wall_time: np.ndarray
    theory: dict
    slip_definition: str = "driving"
    config: dict = field(default_factory=dict)
    drives: list = field(default_factory=list, repr=False)
    tractive_efficiency: np.ndarray | None = None
    tractive_efficiency_se: np.ndarray | None = None

    def __post_init__(self):
        """Check the columns: (n,) arrays of numbers (NaN allowed where a drive
        gave no estimate, never inf; the slips finite), theory {name: (n,)}."""
        self.slip_definition = choice("slip_definition", self.slip_definition, DEFINITIONS)
        self.slip = finite_array("slip", self.slip, shape=(None,))
        n = self.slip.size
        for k in ("tractive_efficiency", "tractive_efficiency_se"):
            if getattr(self, k) is None:          # optional: no estimate
                setattr(self, k, np.full(n, np.nan))
        for k in COLUMNS:
            if k != "slip":
                setattr(self, k, _column(k, getattr(self, k), n))
        instance("theory", self.theory, dict, "dict {curve name: (n,) mu}")
        self.theory = {text("theory name", k): _column(f"theory[{k!r}]", v, n)
                       for k, v in self.theory.items()}
        instance("config", self.config, dict, "dict")
        instance("drives", self.drives, list, "list")

    def _mean(self, i: int) -> SteadyMean:
        nan = math.nan
        return SteadyMean(float(self.adhesion[i]), float(self.adhesion_se[i]), (nan, nan), 0, nan)

    @property
    def peak_index(self) -> int:
        """Index of the largest simulated mu_L (NaN entries ignored)."""
        if not np.isfinite(self.adhesion).any():
            raise ValueError("no finite adhesion in the result")
        return int(np.nanargmax(self.adhesion))

    @property
    def peak_slip(self) -> float:
        """Slip ratio (-) of the largest simulated mu_L."""
        return float(self.slip[self.peak_index])

    @property
    def peak_adhesion(self) -> float:
        """The largest simulated mu_L (-)."""
        return float(self.adhesion[self.peak_index])

    def falls_after_peak(self, k: float = 2.0) -> bool:
        """True when mu_L at some slip above :attr:`peak_slip` lies significantly
        below the peak: |delta| > k sqrt(se_peak^2 + se^2) (snowtire.stats.differs;
        k = 2 by default).  False when the peak is at the largest slip, or when
        the standard errors are unknown (NaN).  k: positive."""
        k = positive("k", k)
        p = self.peak_index
        return any(self.slip[i] > self.slip[p] and self.adhesion[i] < self.adhesion[p]
                   and differs(self._mean(p), self._mean(i), k)
                   for i in range(self.slip.size))

    def columns(self) -> dict[str, tuple[np.ndarray, str]]:
        """{name: ((n,) array, unit)}: the COLUMNS and theory_<curve> (-)."""
        out = {k: (np.asarray(getattr(self, k), dtype=float), u) for k, u in COLUMNS.items()}
        for name, mu in self.theory.items():
            out[f"theory_{name}"] = (np.asarray(mu, dtype=float), "-")
        return out

    def to_dict(self) -> dict:
        """Plain-Python form (JSON-ready): {"columns": {name: list},
        "units": {name: unit}, "slip_definition", "peak_slip" (-),
        "falls_after_peak" (bool), "config"}."""
        cols = self.columns()
        finite = np.isfinite(self.adhesion).any()
        return {"columns": {k: [float(x) for x in v] for k, (v, _) in cols.items()},
                "units": {k: u for k, (_, u) in cols.items()},
                "slip_definition": self.slip_definition,
                "peak_slip": self.peak_slip if finite else math.nan,
                "falls_after_peak": bool(self.falls_after_peak()) if finite else False,
                "config": self.config}

    def save(self, path) -> Path:
        """Write the curve to ``path``: CSV for a .csv suffix (header
        ``name[unit]`` per column, leading ``#`` lines with the slip
        definition and the configuration as JSON), otherwise HDF5
        (/adhesion_slip/<name> with attr ``unit``; root attrs ``config``
        (JSON of :meth:`to_dict` less the columns) and ``units_note``); the
        suffix must be one of SAVE_SUFFIXES (.csv, .h5, .hdf5)."""
        path = Path(path_like("path", path))
        if path.suffix.lower() not in SAVE_SUFFIXES:
            raise InputError(f"path must end in one of {list(SAVE_SUFFIXES)} (CSV or HDF5), "
                             f"got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        d = self.to_dict()
        meta = {k: v for k, v in d.items() if k not in ("columns", "units")}
        cols = self.columns()
        if path.suffix.lower() == ".csv":
            header = ",".join(f"{k}[{u}]" for k, (_, u) in cols.items())
            data = np.column_stack([v for v, _ in cols.values()])
            comments = (f"# adhesion-slip curve (snowtire.adhesion); slip definition "
                        f"{self.slip_definition}; SI units\n"
                        f"# {json.dumps(meta, default=_json_default)}\n")
            with open(path, "w") as f:
                f.write(comments)
                f.write(header + "\n")
                np.savetxt(f, data, delimiter=",", fmt="%.10g")
            return path
        import h5py
        with h5py.File(path, "w") as f:
            f.attrs["config"] = json.dumps(meta, default=_json_default)
            f.attrs["units_note"] = ("SI units; adhesion = net traction / vertical force; "
                                     f"slip definition {self.slip_definition}")
            g = f.create_group("adhesion_slip")
            for k, (v, u) in cols.items():
                g.create_dataset(k, data=v).attrs["unit"] = u
        return path


def _column(name: str, value, n: int) -> np.ndarray:
    """A (n,) float array; NaN allowed (no estimate), inf refused."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InputError(f"{name} must be an array of {n} numbers, got {value!r}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        a = np.asarray(None)
    if a.dtype.kind not in "iuf" or a.shape != (n,):
        what = f"shape {a.shape}" if a.dtype.kind in "iuf" else repr(value)[:80]
        raise InputError(f"{name} must be an array of {n} numbers (one per slip), got {what}")
    a = a.astype(float)
    if np.isinf(a).any():
        raise InputError(f"{name} holds an infinite value {float(a[np.isinf(a)][0])!r}")
    return a


def _json_default(o):
    if isinstance(o, (np.integer, np.floating)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


# ------------------------------------------------------------ the sweep
def adhesion_slip(slips, config=None, *, quiet: bool = True, runner=None) -> AdhesionSlipResult:
    """Run one drive per slip ratio and return mu_L against slip.

    Args:
        slips: non-empty 1-D sequence of distinct slip ratios (-) in
            ``config.slip_definition`` (driving by default: -1 < S < 1).
            All are checked before the first drive runs.
        config: base snowtire.drive.DriveConfig (default: the reduced drive);
            every field but ``slip`` is kept, ``slip_definition`` included.
        quiet: False prints one line per finished drive on stderr and shows
            the runner's progress.
        runner: callable ``runner(config, quiet=quiet)`` returning a result with
            ``.steady[name]`` SteadyMean for adhesion, gross_adhesion,
            net_traction, vertical_force and sinkage (and optionally
            tractive_efficiency and ``.info["wall_time_s"]``); default
            snowtire.drive.run_drive.
    Returns:
        AdhesionSlipResult, one entry per slip in the order given, with the B4
        curves at the same slips.
    Raises:
        InputError naming ``slips`` and the value for bad slips; the
        DriveConfig's InputError for a bad base configuration.
    """
    from .drive import DriveConfig, run_drive

    base = DriveConfig() if config is None else instance("config", config, DriveConfig)
    base.validate()
    quiet = boolean("quiet", quiet)
    if runner is not None and not callable(runner):
        raise InputError(f"runner must be a callable runner(config, quiet=...), got {runner!r}")
    s = check_slips(slips, base.slip_definition)
    runs = [replace(base, slip=float(v)) for v in s]
    for cfg in runs:
        cfg.validate()
    run = run_drive if runner is None else runner
    keys = ("adhesion", "gross_adhesion", "net_traction", "vertical_force", "sinkage",
            "tractive_efficiency")
    vals = {k: np.full(s.size, np.nan) for k in keys}
    ses = {k: np.full(s.size, np.nan) for k in keys}
    wall = np.full(s.size, np.nan)
    drives = []
    for i, cfg in enumerate(runs):
        res = run(cfg, quiet=quiet)
        drives.append(res)
        for k in keys:
            if k in res.steady:     # tractive_efficiency: absent without rim power
                vals[k][i] = res.steady[k].mean
                ses[k][i] = res.steady[k].se
        info = getattr(res, "info", None) or {}
        wall[i] = info.get("wall_time_s", math.nan)
        if not quiet:
            print(f"S = {cfg.slip:g} ({cfg.slip_definition}): mu_L = {vals['adhesion'][i]:.4f} "
                  f"+- {ses['adhesion'][i]:.4f}, F_x = {vals['net_traction'][i]:.1f} N, "
                  f"F_z = {vals['vertical_force'][i]:.1f} N, "
                  f"sinkage {1e3 * vals['sinkage'][i]:.2f} mm", file=sys.stderr)
    cfg_dict = base.to_dict()
    cfg_dict["slip"] = None       # swept: the slip column
    return AdhesionSlipResult(
        slip=s, adhesion=vals["adhesion"], adhesion_se=ses["adhesion"],
        gross_adhesion=vals["gross_adhesion"], gross_adhesion_se=ses["gross_adhesion"],
        net_traction=vals["net_traction"], net_traction_se=ses["net_traction"],
        vertical_force=vals["vertical_force"], vertical_force_se=ses["vertical_force"],
        sinkage=vals["sinkage"], sinkage_se=ses["sinkage"], wall_time=wall,
        tractive_efficiency=vals["tractive_efficiency"],
        tractive_efficiency_se=ses["tractive_efficiency"],
        theory=theoretical_curves(s, base.slip_definition),
        slip_definition=base.slip_definition, config=cfg_dict, drives=drives)


__all__ = ["burckhardt", "magic_formula", "theoretical_curves", "to_sae", "to_wheel_slip",
           "check_slips", "adhesion_slip", "AdhesionSlipResult", "CURVES", "COLUMNS"]
