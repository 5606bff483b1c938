"""Independent material-point snow model with one hidden mechanism, a factorial
lab design and realistic noise, written as a measured-data folder.

Test-only code: it imports numpy and the standard library, never the package
(no snowtire.material_point, _core or materials).  It is the "truth" that the
package's discrepancy diagnosis has to find (shared/DISCREPANCY.md).

Conventions (the package's, re-derived; docs/theory.md sections 1, 6, 7, 18)
---------------------------------------------------------------------------
- Stress tension positive inside, Voigt (xx, yy, zz, xy, yz, zx), tensor shear
  strains.  Strain increments are logarithmic (sum of D dt): the Hencky strain of
  the coaxial paths.  Outputs are lab-style: compression positive, engineering
  strains measured from the consolidated state.
- Hypoelastic predictor: p_tr = p - K tr(de), s_tr = s + 2 G dev(de),
  K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu)).
- Drucker-Prager cone matched to Mohr-Coulomb at the compression meridian:
  alpha = 2 sin(phi) / (sqrt(3) (3 - sin(phi))), k = 6 c cos(phi) / (sqrt(3)
  (3 - sin(phi))); the flow potential uses the dilatancy angle psi in the same
  formula.  Written here as the strength Y(p) = sqrt(J2) at yield,
  Y = 3 alpha (p + p_t), p_t = k / (3 alpha) = c cot(phi) (the apex), p = -tr/3.
- Return mapping: backward Euler, solved here as a scalar root in the plastic
  multiplier (dlam) for every mechanism: sqrt(J2)' = sqrt(J2)_tr - G dlam,
  p' = p_tr + 3 K alpha_psi dlam, kappa' = kappa + dlam / sqrt(3) (kappa: the
  equivalent deviatoric plastic strain sqrt(2/3 de_p:de_p)); the apex (tension
  cut-off) when the cone return would pass sqrt(J2) = 0.  For the baseline the
  root is the closed form dlam = f / (G + 9 K alpha alpha_psi) (the first iterate).
- Paths: triaxial = isotropic consolidation (stress controlled) then axial
  log-strain steps uniform in engineering strain with the lateral stress held;
  oedometer = axial steps, lateral strains zero; simple shear (the package's model
  of direct shear) = oedometric consolidation to sigma_n, then L_xz = d gamma per
  step with sigma_zz held and the explicit Jaumann rotation of the start-of-step
  stress, sigma + (W sigma - sigma W).  Steps no longer than design.MAX_INCREMENT
  between measured points (the rule of snowtire.calibration.fit, restated).

Mechanisms (one effect parameter each; 0 gives the baseline bit for bit because
the baseline IS the general model with every effect at 0)
----------------------------------------------------------------------------
- densification: a flat compaction cap p <= p_c(e_c), p_c = p_y (exp(e_c /
  lambda) - 1), volumetric flow, e_c the plastic compaction; the cone-cap corner
  is solved by alternating the two scalar returns to a fixed point.
- rate_dependence: alpha and k times (rate / rate_ref)**m.
- interlocking: phi_mob = phi + dphi g(kappa), g = (kappa / kappa_pk) exp(1 -
  kappa / kappa_pk); psi_mob = psi + (phi_mob - phi) / 0.8 (Bolton).
- cohesion_softening: c_mob = c + dc exp(-kappa / kappa_c).
- curved_envelope: Y = 3 alpha (p_r + p_t) ((p + p_t) / (p_r + p_t))**(1 - b).
- density_modulus: E = E_0 exp(b (rho_0 - rho_ref)).
- temperature: E = E_0 exp(-a (T - T_ref)), c = c_0 exp(-0.5 a (T - T_ref)).
Sources and ranges: design.MECHANISMS.

Noise: y_obs = y (1 + s_point z) + s_floor scale z' + s_offset scale z_curve with
scale = max |y| of the noise-free curve (design.NOISE).
"""
from __future__ import annotations

import csv
import itertools
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import design as D

SQRT3 = math.sqrt(3.0)
TEST_TYPES = ("triaxial", "oedometer", "direct_shear")
#: test type -> (x name, y names): the measured-data contract's names
CURVES = {
    "triaxial": ("axial_strain", ("deviatoric_stress_Pa", "volumetric_strain")),
    "oedometer": ("axial_strain", ("axial_stress_Pa",)),
    "direct_shear": ("shear_displacement_m", ("shear_stress_Pa",)),
}
#: experiments.csv columns written (the contract's order)
EXPERIMENT_COLUMNS = ("experiment_id", "test_type", "density_kg_m3", "confining_pressure_Pa",
                      "strain_rate_1_s", "normal_stress_Pa", "specimen_height_m",
                      "temperature_C", "group")
OBSERVATION_COLUMNS = ("experiment_id", "x_name", "x", "y_name", "y", "y_sigma")
ID_PREFIX = {"triaxial": "TX", "oedometer": "OE", "direct_shear": "DS"}

#: iteration limits and tolerances of the solvers
MAX_ITER = 100
ROOT_RTOL = 1e-13        # scalar returns: |residual| <= ROOT_RTOL * scale
DRIVER_RTOL = 1e-11      # mixed control: |sigma_c - target| <= DRIVER_RTOL * scale


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------

def cone_alpha_k(angle_deg, cohesion=0.0):
    """(alpha, k) of the Drucker-Prager cone matched to Mohr-Coulomb at the
    compression meridian, for friction angle ``angle_deg`` and cohesion (Pa)."""
    a = np.radians(angle_deg)
    s = np.sin(a)
    d = SQRT3 * (3.0 - s)
    return 2.0 * s / d, 6.0 * cohesion * np.cos(a) / d


@dataclass(frozen=True)
class Baseline:
    """The five baseline parameters (SI; angles in degrees)."""

    youngs_modulus: float = D.NOMINAL["youngs_modulus"]
    poisson_ratio: float = D.NOMINAL["poisson_ratio"]
    friction_angle: float = D.NOMINAL["friction_angle"]
    cohesion: float = D.NOMINAL["cohesion"]
    dilatancy_angle: float = D.NOMINAL["dilatancy_angle"]

    def as_dict(self) -> dict:
        return {k: float(getattr(self, k)) for k in D.NOMINAL}


@dataclass(frozen=True)
class Mechanism:
    """One hidden mechanism: ``name`` (design.MECHANISM_NAMES, or None for the
    baseline) and its effect parameter (design.MECHANISMS[name]['effect']); the
    shape parameters and reference states default to design.py."""

    name: str | None = None
    effect: float = 0.0
    shape: dict = field(default_factory=dict)
    reference: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.name is not None and self.name not in D.MECHANISMS:
            raise ValueError(f"mechanism must be one of {list(D.MECHANISMS)} or None, "
                             f"got {self.name!r}")
        if self.name is None and self.effect != 0.0:
            raise ValueError("the baseline (name None) takes no effect")
        hi = D.MECHANISMS[self.name]["range"][1] if self.name else 0.0
        if not 0.0 <= self.effect <= hi:
            raise ValueError(f"{self.name}: effect {self.effect!r} outside [0, {hi}] (0: the "
                             "baseline; the top of the literature range, design.MECHANISMS)")

    def parameters(self) -> dict:
        """Every mechanism parameter of the general model: the effects (0 except
        this mechanism's), the shapes and the references."""
        p = {spec["effect"]: 0.0 for spec in D.MECHANISMS.values()}
        for spec in D.MECHANISMS.values():
            p.update(spec["shape"])
        p.update({f"ref_{k}": v for k, v in D.REFERENCE.items()})
        if self.name is not None:
            p[D.MECHANISMS[self.name]["effect"]] = float(self.effect)
        p.update(self.shape)
        p.update({f"ref_{k}": v for k, v in self.reference.items()})
        return p


# ---------------------------------------------------------------------------
# the material point (batched over rows = experiments)
# ---------------------------------------------------------------------------

def _solve_decreasing(fun, x0, lo, hi, active, scale, slope=None):
    """Roots of decreasing functions, row by row: fun(lo) > 0 >= fun(hi) where
    active.  Newton (the slope function if given, else a forward difference),
    safeguarded by bisection."""
    x = np.clip(x0, lo, hi)
    r = fun(x)
    tol = ROOT_RTOL * scale
    width0 = hi - lo
    for _ in range(MAX_ITER):
        done = ~active | (np.abs(r) <= tol)
        if done.all():
            return x
        lo = np.where(r > 0, x, lo)
        hi = np.where(r < 0, x, hi)
        if slope is None:
            h = 1e-8 * (np.abs(x) + width0) + 1e-300
            d = (fun(x + h) - r) / h
        else:
            d = slope(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x - r / d
        bad = ~np.isfinite(xn) | (d >= 0) | (xn <= lo) | (xn >= hi)
        xn = np.where(bad, 0.5 * (lo + hi), xn)
        stuck = hi - lo <= 4e-16 * np.maximum(np.abs(hi), 1e-300)
        x = np.where(done, x, np.where(stuck, 0.5 * (lo + hi), xn))
        r = np.where(done | stuck, 0.0, fun(x))
    if not (np.abs(r[active]) <= tol[active]).all():
        raise RuntimeError("discrepancy generator: a scalar return did not converge")
    return x


class SnowPoint:
    """The general model for N rows (one per experiment): baseline parameters,
    the mechanism's parameters, and per-row covariates (density, temperature,
    strain rate)."""

    def __init__(self, baseline: Baseline, mechanism: Mechanism | None = None, *,
                 density=D.REFERENCE["density_kg_m3"],
                 temperature=D.REFERENCE["temperature_C"],
                 strain_rate=D.REFERENCE["strain_rate_1_s"], n: int | None = None):
        mechanism = mechanism or Mechanism()
        rho, temp, rate = np.broadcast_arrays(np.asarray(density, float),
                                              np.asarray(temperature, float),
                                              np.asarray(strain_rate, float))
        if rho.ndim == 0:
            rho, temp, rate = (np.full(n or 1, float(v)) for v in (rho, temp, rate))
        self.n = rho.size
        P = mechanism.parameters()
        self.P = P
        b = baseline
        aT = P["modulus_temperature_coefficient_1_K"]
        dT = temp - P["ref_temperature_C"]
        E = (b.youngs_modulus
             * np.exp(P["modulus_density_coefficient_m3_kg"] * (rho - P["ref_density_kg_m3"]))
             * np.exp(-aT * dT))
        nu = b.poisson_ratio
        self.K = E / (3.0 * (1.0 - 2.0 * nu))
        self.G = E / (2.0 * (1.0 + nu))
        self.E = E
        self.c = b.cohesion * np.exp(-P["strength_to_stiffness_ratio"] * aT * dT)
        self.F = (rate / P["ref_strain_rate_1_s"]) ** P["rate_exponent"]
        self.phi = float(b.friction_angle)
        self.psi = float(b.dilatancy_angle)
        self.dphi = P["peak_friction_increase_deg"]
        self.kpk = P["peak_plastic_strain"]
        self.bolton = P["dilatancy_ratio"]
        self.dc = P["peak_cohesion_increase_Pa"]
        self.kc = P["softening_plastic_strain"]
        self.curv = P["curvature_exponent"]
        self.p_r = P["ref_mean_stress_Pa"]
        self.lam = P["compressibility"]
        self.p_y = P["compaction_pressure_Pa"]
        # without interlocking or softening the cone does not depend on kappa: its
        # constants are computed once (the same numbers as the general expressions)
        self._fixed = self.dphi == 0.0 and self.dc == 0.0
        if self._fixed:
            self._a, k = cone_alpha_k(self.phi, self.c)
            self._pt = k / (3.0 * self._a)
            self._apsi = cone_alpha_k(self.psi)[0]

    # -- strength, flow, cap ------------------------------------------------
    def _hump(self, kappa):
        t = kappa / self.kpk
        return t * np.exp(1.0 - t)

    def strength(self, p, kappa):
        """(Y, p_t): sqrt(J2) at yield at mean stress p (Pa, compression positive)
        and plastic strain kappa; p_t the apex distance (Y = 0 at p = -p_t)."""
        if self._fixed:
            a, pt = self._a, self._pt
        else:
            phi = self.phi + self.dphi * self._hump(kappa)
            c = self.c + self.dc * np.exp(-kappa / self.kc)
            a, k = cone_alpha_k(phi, c)
            pt = k / (3.0 * a)
        x = (p + pt) / (self.p_r + pt)
        shape = np.where(x > 0.0, np.maximum(x, 0.0) ** (1.0 - self.curv), x)
        return self.F * 3.0 * a * (self.p_r + pt) * shape, pt

    def alpha_psi(self, kappa):
        if self._fixed:
            return self._apsi
        psi = self.psi + self.dphi * self._hump(kappa) / self.bolton
        return cone_alpha_k(psi)[0]

    def cap(self, ecv):
        """Cap pressure p_c (Pa) after plastic compaction ecv (inf: no cap)."""
        if self.lam == 0.0:
            return np.full(np.shape(ecv), np.inf)
        return self.p_y * np.expm1(ecv / self.lam)

    # -- the returns ----------------------------------------------------------
    def _cone_return(self, sj, p_in, kappa):
        """(dlam, apex) of the cone return from (sqrt(J2)_tr, p_in)."""
        G, K = self.G, self.K
        Y0, _ = self.strength(p_in, kappa)
        f = sj - Y0
        on = f > 0.0
        zero = np.zeros_like(sj)
        if not on.any():
            return zero, np.zeros(sj.shape, bool)

        def r(dl):
            kap = kappa + dl / SQRT3
            Y, _ = self.strength(p_in + 3.0 * K * self.alpha_psi(kap) * dl, kap)
            return sj - G * dl - Y

        hi = sj / G
        apex = on & (r(hi) >= 0.0)
        solve = on & ~apex
        dl = zero
        if solve.any():
            a = self._a if self._fixed else \
                cone_alpha_k(self.phi + self.dphi * self._hump(kappa))[0]
            guess = f / (G + 9.0 * K * self.F * a * self.alpha_psi(kappa))
            dl = _solve_decreasing(r, np.where(solve, guess, 0.0), zero, hi, solve,
                                   np.maximum(sj, 1.0))
        dl = np.where(apex, hi, np.where(solve, dl, 0.0))
        return dl, apex

    def _cap_return(self, p_pre, ecv):
        """dmu (plastic compaction of the step) of the cap return from p_pre."""
        zero = np.zeros_like(p_pre)
        if self.lam == 0.0:
            return zero
        K = self.K
        pc = self.cap(ecv)
        on = p_pre > pc
        if not on.any():
            return zero
        hi = np.where(on, (p_pre - pc) / K, 0.0)
        slope = self.p_y / self.lam * np.exp(ecv / self.lam)
        guess = np.where(on, (p_pre - pc) / (K + slope), 0.0)

        def g(dm):
            return p_pre - K * dm - self.cap(ecv + dm)

        def dg(dm):
            return -K - self.p_y / self.lam * np.exp((ecv + dm) / self.lam)

        dm = _solve_decreasing(g, guess, zero, hi, on, np.maximum(np.abs(p_pre), 1.0), dg)
        return np.where(on, dm, 0.0)

    def update(self, sig, deps, kappa, ecv):
        """One step: (sigma (N, 6), kappa, e_c) after the strain increment deps
        (N, 6), from the (already rotated) start stress sig."""
        K, G = self.K, self.G
        p0 = -(sig[:, 0] + sig[:, 1] + sig[:, 2]) / 3.0
        tr = deps[:, 0] + deps[:, 1] + deps[:, 2]
        s_tr = sig.copy()
        s_tr[:, :3] += p0[:, None]
        e = deps.copy()
        e[:, :3] -= (tr / 3.0)[:, None]
        s_tr += 2.0 * G[:, None] * e
        p_tr = p0 - K * tr
        sj = np.sqrt(0.5 * (s_tr[:, 0] ** 2 + s_tr[:, 1] ** 2 + s_tr[:, 2] ** 2)
                     + s_tr[:, 3] ** 2 + s_tr[:, 4] ** 2 + s_tr[:, 5] ** 2)
        Y0, _ = self.strength(p_tr, kappa)
        if not ((sj > Y0).any() or (p_tr > self.cap(ecv)).any()):
            out = s_tr
            out[:, :3] -= p_tr[:, None]
            return out, kappa, ecv
        # cone and cap: alternate the two scalar returns to their common fixed point
        dmu = np.zeros_like(sj)
        for _ in range(MAX_ITER):
            dl, apex = self._cone_return(sj, p_tr - K * dmu, kappa)
            p_pre = p_tr + 3.0 * K * self.alpha_psi(kappa + dl / SQRT3) * dl
            dmu_new = np.where(apex, 0.0, self._cap_return(p_pre, ecv))
            if (K * np.abs(dmu_new - dmu) <= 1e-11 * np.maximum(np.abs(p_tr), 1.0)).all():
                break
            dmu = dmu_new
        else:
            raise RuntimeError("discrepancy generator: the cone-cap corner did not converge")
        kap1 = kappa + dl / SQRT3
        p1 = p_tr + 3.0 * K * self.alpha_psi(kap1) * dl - K * dmu
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(sj > 0.0, (sj - G * dl) / sj, 0.0)
        out = s_tr * ratio[:, None]
        if apex.any():
            _, pt = self.strength(np.zeros_like(sj), kap1)
            out[apex] = 0.0
            p1 = np.where(apex, -pt, p1)
        out[:, :3] -= p1[:, None]
        return out, kap1, ecv + dmu


# ---------------------------------------------------------------------------
# mixed control and the lab paths
# ---------------------------------------------------------------------------

def _elastic_increment(model, deps):
    tr = deps[:, 0] + deps[:, 1] + deps[:, 2]
    lam = model.K - 2.0 * model.G / 3.0
    out = 2.0 * model.G[:, None] * deps
    out[:, :3] += (lam * tr)[:, None]
    return out


class _State:
    def __init__(self, n):
        self.sig = np.zeros((n, 6))
        self.eps = np.zeros((n, 6))
        self.kappa = np.zeros(n)
        self.ecv = np.zeros(n)
        self.u_prev = np.zeros(n)


def _strain_step(model, st, deps):
    st.sig, st.kappa, st.ecv = model.update(st.sig, deps, st.kappa, st.ecv)
    st.eps = st.eps + deps


def _mixed_step(model, st, base, unit, comp, target):
    """deps = base + u unit with u (one unknown per row) such that the new
    sigma[:, comp] equals target; secant iteration with a bracket."""
    unit = np.asarray(unit, float)
    slope = _elastic_increment(model, np.broadcast_to(unit, base.shape).copy())[:, comp]
    trial0 = st.sig[:, comp] + _elastic_increment(model, base)[:, comp]
    scale = np.maximum.reduce([np.ones(model.n), np.abs(st.sig).max(axis=1), np.abs(target),
                               np.abs(_elastic_increment(model, base)).max(axis=1)])
    tol = DRIVER_RTOL * scale

    def ev(u):
        s, k, e = model.update(st.sig, base + u[:, None] * unit, st.kappa, st.ecv)
        return s[:, comp] - target, (s, k, e)

    xb = (target - trial0) / slope                      # the elastic solution
    rb, out = ev(xb)
    if (np.abs(rb) <= tol).all():
        _accept(st, base + xb[:, None] * unit, out, xb)
        return
    lo = np.full(model.n, -np.inf)
    hi = np.full(model.n, np.inf)
    lo = np.where(rb < 0, xb, lo)
    hi = np.where(rb > 0, xb, hi)
    xa, ra = xb, rb
    xb = np.where(np.abs(st.u_prev - xa) > 1e-14 * np.abs(xa), st.u_prev,
                  xa * (1.0 + 1e-6) + 1e-18)
    xb = np.where(np.abs(ra) <= tol, xa, xb)
    rb, out = ev(xb)
    for _ in range(MAX_ITER):
        done = np.abs(rb) <= tol
        if done.all():
            _accept(st, base + xb[:, None] * unit, out, xb)
            return
        lo = np.where(rb < 0, np.maximum(lo, xb), lo)
        hi = np.where(rb > 0, np.minimum(hi, xb), hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = xb - rb * (xb - xa) / (rb - ra)
        bracket = np.isfinite(lo) & np.isfinite(hi)
        bad = ~np.isfinite(xn) | (xn <= lo) | (xn >= hi)
        with np.errstate(invalid="ignore"):
            mid = 0.5 * (lo + hi)
        xn = np.where(bad, np.where(bracket, mid, xb - rb / slope), xn)
        xa, ra = np.where(done, xa, xb), np.where(done, ra, rb)
        xb = np.where(done, xb, xn)
        rb, out = ev(xb)
    raise RuntimeError(f"discrepancy generator: mixed control did not converge "
                       f"(residual {np.abs(rb).max():.3g} Pa)")


def _accept(st, deps, out, u):
    st.sig, st.kappa, st.ecv = out
    st.eps = st.eps + deps
    st.u_prev = u


def _ramp(n):
    return np.linspace(0.0, 1.0, n + 1)[1:]


def _consolidate(model, st, value, comps, unit, nc):
    for f in _ramp(nc):
        _mixed_step(model, st, np.zeros((model.n, 6)), unit, comps, -value * f)


def run_triaxial(model, confining_pressure, axial_strain, consolidation_points=None):
    """Drained triaxial compression for every row: isotropic consolidation to
    sigma_3 (Pa, per row), then engineering axial strains ``axial_strain`` (grid
    from 0).  Returns {'deviatoric_stress_Pa', 'volumetric_strain'}: (N, n+1),
    engineering, from the consolidated state."""
    nc = consolidation_points or D.CONSOLIDATION_POINTS
    s3 = np.broadcast_to(np.asarray(confining_pressure, float), (model.n,))
    e = np.asarray(axial_strain, float)
    st = _State(model.n)
    _consolidate(model, st, s3, 0, (1.0, 1.0, 1.0, 0.0, 0.0, 0.0), nc)
    st.u_prev = np.zeros(model.n)
    eps0 = st.eps.copy()
    dez = np.diff(np.log1p(-e))
    q = np.zeros((model.n, e.size))
    ev = np.zeros((model.n, e.size))
    lateral = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)

    def record(i):
        q[:, i] = -st.sig[:, 2] + 0.5 * (st.sig[:, 0] + st.sig[:, 1])
        ev[:, i] = -np.expm1((st.eps - eps0)[:, :3].sum(axis=1))

    record(0)
    for i, dz in enumerate(dez):
        base = np.zeros((model.n, 6))
        base[:, 2] = dz
        _mixed_step(model, st, base, lateral, 0, -s3)
        record(i + 1)
    return {"deviatoric_stress_Pa": q, "volumetric_strain": ev, "state": st}


def run_oedometer(model, axial_strain):
    """Confined compression from zero stress: {'axial_stress_Pa': (N, n+1)}."""
    e = np.asarray(axial_strain, float)
    st = _State(model.n)
    sa = np.zeros((model.n, e.size))
    for i, dz in enumerate(np.diff(np.log1p(-e))):
        d = np.zeros((model.n, 6))
        d[:, 2] = dz
        _strain_step(model, st, d)
        sa[:, i + 1] = -st.sig[:, 2]
    return {"axial_stress_Pa": sa, "state": st}


def _rotate(sig, dgamma):
    """sigma + (W sigma - sigma W) for the spin of L_xz = dgamma (Voigt rows)."""
    w = 0.5 * dgamma
    s = np.empty((sig.shape[0], 3, 3))
    idx = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))
    for j, (a, b) in enumerate(idx):
        s[:, a, b] = s[:, b, a] = sig[:, j]
    W = np.zeros_like(s)
    W[:, 0, 2] = w
    W[:, 2, 0] = -w
    r = s + W @ s - s @ W
    return np.stack([r[:, a, b] for a, b in idx], axis=1)


def run_simple_shear(model, normal_stress, shear_strain, consolidation_points=None):
    """Simple shear at constant normal stress (the package's model of direct
    shear): oedometric consolidation to sigma_n (Pa, per row), then shear strain
    gamma (grid from 0; (n+1,) or (N, n+1)).  {'shear_stress_Pa': tau_xz (N, n+1)}."""
    nc = consolidation_points or D.CONSOLIDATION_POINTS
    sn = np.broadcast_to(np.asarray(normal_stress, float), (model.n,))
    g = np.broadcast_to(np.asarray(shear_strain, float), (model.n, np.shape(shear_strain)[-1]))
    st = _State(model.n)
    vertical = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    _consolidate(model, st, sn, 2, vertical, nc)
    st.u_prev = np.zeros(model.n)
    tau = np.zeros(g.shape)
    tau[:, 0] = st.sig[:, 5]
    for i in range(g.shape[1] - 1):
        dg = g[:, i + 1] - g[:, i]
        st.sig = _rotate(st.sig, dg)
        base = np.zeros((model.n, 6))
        base[:, 5] = 0.5 * dg
        _mixed_step(model, st, base, vertical, 2, -sn)
        tau[:, i + 1] = st.sig[:, 5]
    return {"shear_stress_Pa": tau, "state": st}


def refine(x, max_increment=D.MAX_INCREMENT):
    """(grid, index of each x in it): 0, the sorted distinct x, and equal steps no
    longer than max_increment between them (snowtire.calibration.fit's rule)."""
    x = np.asarray(x, float)
    u = np.unique(np.concatenate([[0.0], x]))
    parts = [u[:1]]
    for a, b in zip(u[:-1], u[1:]):
        k = max(1, int(math.ceil((b - a) / max_increment - 1e-9)))
        parts.append(np.linspace(a, b, k + 1)[1:])
    grid = np.concatenate(parts)
    return grid, np.searchsorted(grid, x)


def simulate(test_type, baseline, mechanism=None, *, x, density=D.REFERENCE["density_kg_m3"],
             temperature=D.REFERENCE["temperature_C"],
             strain_rate=D.REFERENCE["strain_rate_1_s"], confining_pressure=None,
             normal_stress=None, specimen_height=None, max_increment=D.MAX_INCREMENT):
    """Noise-free curves {y_name: (N, len(x))} of one test type at the measured x
    (engineering axial strain; shear displacement in m for direct shear), one row
    per entry of the (broadcast) covariates."""
    cov = np.broadcast_arrays(*(np.asarray(v, float) for v in (
        density, temperature, strain_rate,
        0.0 if confining_pressure is None else confining_pressure,
        0.0 if normal_stress is None else normal_stress,
        1.0 if specimen_height is None else specimen_height)))
    rho, temp, rate, s3, sn, h = (np.atleast_1d(v) for v in cov)
    model = SnowPoint(baseline, mechanism, density=rho, temperature=temp, strain_rate=rate)
    x = np.asarray(x, float)
    if test_type == "triaxial":
        grid, where = refine(x, max_increment)
        out = run_triaxial(model, s3, grid)
    elif test_type == "oedometer":
        grid, where = refine(x, max_increment)
        out = run_oedometer(model, grid)
    elif test_type == "direct_shear":
        if specimen_height is None or np.unique(h).size != 1:
            raise ValueError("direct_shear needs one specimen_height (m) for the batch")
        # gamma = displacement * (1 / height), as snowtire.calibration.fit computes it
        grid, where = refine(x * (1.0 / float(h[0])), max_increment)
        out = run_simple_shear(model, sn, grid)
    else:
        raise ValueError(f"test_type must be one of {TEST_TYPES}, got {test_type!r}")
    return {yn: out[yn][:, where] for yn in CURVES[test_type][1]}


# ---------------------------------------------------------------------------
# the design and the noise
# ---------------------------------------------------------------------------

def x_points(test_type, n=D.CURVE_POINTS, power=D.POINT_SPACING_POWER):
    """Measured x of a test type's curves (strain; gamma for direct shear)."""
    i = np.arange(1, n + 1, dtype=float)
    return D.X_MAX[test_type] * (i / n) ** power


def _draw_baseline(rng, ranges) -> Baseline:
    v = {}
    for name in D.NOMINAL:
        lo, hi = ranges[name]
        if name == "youngs_modulus":
            v[name] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        else:
            v[name] = float(rng.uniform(lo, hi))
    return Baseline(**v)


def _draw_levels(rng) -> dict:
    out = {}
    for name, levels in D.LEVELS.items():
        kind, j = D.LEVEL_JITTER[name]
        u = rng.uniform(-1.0, 1.0, len(levels))
        if kind == "rel":
            vals = [lv * (1.0 + j * ui) for lv, ui in zip(levels, u)]
        elif kind == "dex":
            vals = [lv * 10.0 ** (j * ui) for lv, ui in zip(levels, u)]
        else:
            vals = [lv + j * ui for lv, ui in zip(levels, u)]
        out[name] = tuple(float(x) for x in vals)
    return out


@dataclass
class Dataset:
    """A generated measured-data set: experiments.csv rows, observations.csv rows
    and the hidden truth (never written into the data files)."""

    experiments: list
    observations: list
    truth: dict
    clean: dict = field(default_factory=dict, repr=False)  # {eid: {y_name: noise-free y}}

    def write(self, folder, truth: bool = False) -> str:
        """Write experiments.csv and observations.csv (and truth.json if asked)."""
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, "experiments.csv"), "w", newline="",
                  encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(EXPERIMENT_COLUMNS)
            for e in self.experiments:
                w.writerow([_cell(e.get(c)) for c in EXPERIMENT_COLUMNS])
        with open(os.path.join(folder, "observations.csv"), "w", newline="",
                  encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(OBSERVATION_COLUMNS)
            w.writerows([_cell(v) for v in row] for row in self.observations)
        if truth:
            with open(os.path.join(folder, "truth.json"), "w", encoding="utf-8") as f:
                json.dump(self.truth, f, indent=1, sort_keys=True)
        return folder


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    return repr(float(v))


def _design(seed, shifted, baseline, levels, replicates, test_types):
    """The seed's design: (base, exps, height, levels, rng_noise).  The design and
    the noise come from two independent streams of ``seed``."""
    rng_design, rng_noise = (np.random.default_rng(s)
                             for s in np.random.SeedSequence(int(seed)).spawn(2))
    base = _draw_baseline(rng_design, D.SHIFTED_RANGES if shifted else D.BASELINE_RANGES)
    if baseline is not None:
        base = Baseline(**baseline)
    drawn = _draw_levels(rng_design)
    levels = {**drawn, **{k: tuple(float(x) for x in v) for k, v in (levels or {}).items()}}
    height = float(rng_design.uniform(*D.SPECIMEN_HEIGHT_M))

    # conditions: full factorial, replicates
    exps = []
    for tt in TEST_TYPES:
        for combo in itertools.product(*(levels[f] for f in D.FACTORS[tt])):
            cond = dict(zip(D.FACTORS[tt], combo))
            u1, u2 = rng_design.uniform(size=2)
            k = 1
            if replicates and u1 < D.REPLICATE_FRACTION:
                k = 3 if u2 < D.THIRD_REPLICATE_FRACTION else 2
            if tt in test_types:
                exps.extend({"test_type": tt, **cond} for _ in range(k))
    groups = np.arange(len(exps)) % D.GROUPS
    groups = rng_design.permutation(groups)
    order = rng_design.permutation(len(exps))
    exps = [exps[i] | {"group": f"batch-{groups[i] + 1}"} for i in order]
    counters = dict.fromkeys(TEST_TYPES, 0)
    for e in exps:
        counters[e["test_type"]] += 1
        e["experiment_id"] = f"{ID_PREFIX[e['test_type']]}-{counters[e['test_type']]:03d}"
        if e["test_type"] == "direct_shear":
            e["specimen_height_m"] = height
    return base, exps, height, levels, rng_noise


def _clean_curves(designs, base, mech, test_types, max_increment, n_points):
    """Noise-free curves {eid: {y_name: y}} per design, every design's rows of a
    test type in one batch (the batched material point costs about the same
    for one dataset's rows as for several: numpy call overhead dominates)."""
    xs = {tt: x_points(tt, n_points) for tt in TEST_TYPES}
    out = [{} for _ in designs]
    for tt in test_types:
        rows = [(k, e) for k, d in enumerate(designs) for e in d[1] if e["test_type"] == tt]
        if not rows:
            continue
        heights = [designs[k][2] for k, _ in rows]
        if tt == "direct_shear":
            # the curves are measured at displacement xs * height, that is at
            # shear strain xs whatever the height: one strain grid for the batch
            x, h = xs[tt] * heights[0], heights[0]
        else:
            x, h = xs[tt], None
        ys = simulate(tt, base, mech, x=x,
                      density=[e["density_kg_m3"] for _, e in rows],
                      temperature=[e["temperature_C"] for _, e in rows],
                      strain_rate=[e["strain_rate_1_s"] for _, e in rows],
                      confining_pressure=[e.get("confining_pressure_Pa", 0.0) for _, e in rows],
                      normal_stress=[e.get("normal_stress_Pa", 0.0) for _, e in rows],
                      specimen_height=h, max_increment=max_increment)
        for j, (k, e) in enumerate(rows):
            out[k][e["experiment_id"]] = {yn: ys[yn][j] for yn in CURVES[tt][1]}
    return out


def generate(seed: int, mechanism: str | None = None, effect: float | None = None, *,
             shifted: bool = False, noise: bool = True, replicates: bool = True,
             test_types=TEST_TYPES, max_increment: float = D.MAX_INCREMENT,
             n_points: int = D.CURVE_POINTS, report_sigma: bool = True,
             baseline: dict | None = None, levels: dict | None = None,
             y_names: tuple | None = None) -> Dataset:
    """One dataset: the baseline drawn near NOMINAL (SHIFTED_RANGES if ``shifted``),
    a full factorial per test type with jittered levels, replicates, batches,
    the hidden mechanism (effect default: its first design value) and noise.

    The design and the noise come from two independent streams of ``seed``, so
    the same seed gives the same design and the same noise draws whatever the
    mechanism: effect 0 reproduces the baseline dataset exactly.

    y_sigma (``report_sigma``) is the per-point part of the noise only, from the
    observed y (a lab's stated precision); the per-curve offset is not in it, so
    a likelihood with y_sigma alone overstates the information (measured on a
    null dataset: chi2_reduced 3.9 of the baseline calibration).

    ``baseline``: the baseline parameters to use instead of the seed's draw (the
    draw still happens, so the design and noise streams are unchanged): a fresh
    test set of the same truth is ``generate(new_seed, mech, effect,
    baseline=old.truth['baseline'])`` (or both at once: generate_batch).
    ``levels``: {covariate: tuple of levels} replacing design.LEVELS entries (no
    jitter on them), e.g. a single confining pressure.  ``y_names``: keep only
    these y names (e.g. no volumetric strain)."""
    return generate_batch([seed], mechanism, effect, shifted=shifted, noise=noise,
                          replicates=replicates, test_types=test_types,
                          max_increment=max_increment, n_points=n_points,
                          report_sigma=report_sigma, baseline=baseline, levels=levels,
                          y_names=y_names)[0]


def generate_batch(seeds, mechanism: str | None = None, effect: float | None = None, *,
                   shifted: bool = False, noise: bool = True, replicates: bool = True,
                   test_types=TEST_TYPES, max_increment: float = D.MAX_INCREMENT,
                   n_points: int = D.CURVE_POINTS, report_sigma: bool = True,
                   baseline: dict | None = None, levels: dict | None = None,
                   y_names: tuple | None = None) -> list:
    """Datasets of one truth for several seeds, simulated in one batch: the first
    seed's baseline (or ``baseline``) for all, each seed's own design and noise
    streams.  ``generate_batch([s1, s2], m, e)[1]`` equals ``generate(s2, m, e,
    baseline=generate(s1, m, e).truth['baseline'])`` up to round-off (the
    fresh-seed test set of a truth).  Other arguments: as :func:`generate`."""
    if mechanism is not None and effect is None:
        effect = D.MECHANISMS[mechanism]["effects"][0]
    mech = Mechanism(mechanism, float(effect or 0.0))
    designs = []
    for seed in seeds:
        d = _design(seed, shifted, baseline, levels, replicates, test_types)
        if baseline is None:
            baseline = d[0].as_dict()
        designs.append(d)
    base = designs[0][0]
    cleans = _clean_curves(designs, base, mech, test_types, max_increment, n_points)
    return [_observe(seed, d, clean, mech, mechanism, effect, shifted, noise, test_types,
                     max_increment, n_points, report_sigma, y_names)
            for seed, d, clean in zip(seeds, designs, cleans)]


def _observe(seed, design, clean, mech, mechanism, effect, shifted, noise, test_types,
             max_increment, n_points, report_sigma, y_names) -> Dataset:
    """The noisy observations of one design (its noise stream) and its truth."""
    base, exps, height, levels, rng_noise = design
    xs = {tt: x_points(tt, n_points) for tt in TEST_TYPES}
    # noise: levels per (test type, y name), then per experiment and curve
    levels_noise = {}
    for tt in TEST_TYPES:
        for yn in CURVES[tt][1]:
            levels_noise[f"{tt}/{yn}"] = {
                "point": float(rng_noise.uniform(*D.NOISE["point"])),
                "offset": float(rng_noise.uniform(*D.NOISE["offset"])),
                "floor": float(D.NOISE["floor"])}
    obs = []
    for e in exps:
        tt, eid = e["test_type"], e["experiment_id"]
        xn, yns = CURVES[tt]
        x = xs[tt] * (height if tt == "direct_shear" else 1.0)
        for yn in yns:
            if y_names is not None and yn not in y_names:
                continue
            y = clean[eid][yn]
            lv = levels_noise[f"{tt}/{yn}"]
            zp = rng_noise.standard_normal(y.size)
            zf = rng_noise.standard_normal(y.size)
            zo = rng_noise.standard_normal()
            scale = float(np.abs(y).max())
            if noise:
                yo = y * (1.0 + lv["point"] * zp) + lv["floor"] * scale * zf \
                    + lv["offset"] * scale * zo
            else:
                yo = y.copy()
            so = float(np.abs(yo).max())
            sig = np.sqrt((lv["point"] * yo) ** 2 + (lv["floor"] * so) ** 2)
            sig = np.where((sig > 0.0) & report_sigma, sig, np.nan)
            obs.extend((eid, xn, xi, yn, yi, None if np.isnan(si) else si)
                       for xi, yi, si in zip(x, yo, sig))

    truth = {
        "seed": int(seed), "mechanism": mechanism, "effect": float(effect or 0.0),
        "effect_name": D.MECHANISMS[mechanism]["effect"] if mechanism else None,
        "mechanism_parameters": mech.parameters(), "baseline": base.as_dict(),
        "shifted": bool(shifted), "noise": levels_noise if noise else None,
        "levels": levels, "specimen_height_m": height, "max_increment": max_increment,
        "n_experiments": len(exps), "test_types": list(test_types),
        "report_sigma": bool(report_sigma),
    }
    return Dataset(exps, obs, truth, clean)
