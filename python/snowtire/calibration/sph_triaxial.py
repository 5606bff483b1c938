"""The paper's triaxial calibration test (section 3.2, Fig. 8-9) as an SPH specimen.

:func:`run_sph_triaxial` builds the paper's cylindrical snow specimen (29 mm
diameter x 126 mm high, paper section 3.2) out of SPH particles, consolidates it
isotropically to the confining pressure and shears it at a constant axial
strain rate between rigid platens; :class:`SPHTriaxialResult` holds the curves
(deviator q = sigma_a - sigma_3, axial and lateral stress, volumetric strain
against engineering axial strain; SI, compression positive) and compares them
with the homogeneous material-point curve of
:func:`snowtire.material_point.triaxial` (:meth:`SPHTriaxialResult.compare`).
:func:`loading_rate_check` runs two platen speeds and reports the difference.

Set-up and the choices behind it
--------------------------------
* Geometry: a "polar lattice": rings of particles at radii (k + 1/2) dr
  (dr = R / round(R / spacing)), n_k = round(pi (2k + 1) / 4) particles per
  ring and quadrant at the angles (j + 1/2) (pi / 2) / n_k, in round(H / spacing)
  layers of height dz.  Each ring is a part with its own particle volume
  (the ring sector's area x dz), so the mass is exact and the lateral surface
  is a smooth cylinder with one outer ring (a cubic lattice clipped to the
  cylinder has a staircase surface).  The paper does not say how its
  particles were laid out.
* Quarter model (default): the specimen, its loads and a homogeneous
  response are symmetric about the planes x = 0 and y = 0, which are SPH
  symmetry planes (mirror ghosts, exact free slip); forces and energies are 4x
  the quarter's.  It also removes the rigid-body drift a frictionless specimen
  would have.  ``quarter=False`` builds the whole cylinder (same lattice;
  measured at 3 mm: q at 1 and 2 % within 0.03 % of the quarter's, for 4x the
  particles and 2.3x the wall time).
* Platens: lubricated (frictionless by default), the lab practice for
  element tests and the only case the homogeneous material-point curve
  describes.  The bottom platen is the symmetry plane z = 0 (a frictionless
  rigid platen is a free-slip mirror; it also completes the kernel sums of the
  bottom layer); the top platen is a rigid penalty plane (add_plane) that is
  driven down.  Table 4's steel platens (E 210 GPa) are rigid beside the snow.
* Confinement: a pressure boundary, not a membrane of shell elements (the
  paper's PVC film).  Why not a membrane: the package has no shell elements;
  Table 4 gives the PVC no modulus, and a film of ~10 MPa would add tens of
  kPa at 10 % strain (VALIDATION C), comparable to the confining pressures, so
  it would have to be corrected for anyway; the material-point curve this test
  confirms has no membrane.  A pressure boundary is the membrane-corrected test.
  Two pressure boundaries are built (``confinement``):

  - "pressure" (default), kernel-consistent: each particle gets the external
    force f_i = -F_i(-p I), minus the SPH force that the uniform stress -p I
    would exert on it at the present positions, evaluated by the body's own
    rate and force passes (kernel sums, mirror ghosts, kernel-gradient
    correction).  The momentum equation then acts on sigma + p I, and SPH's
    free-surface condition (no traction of the stress it is given) becomes
    sigma n = -p n on every free face: the lateral surface and the top face
    (the cell pressure on the top cap).  A uniform -p I state is an exact
    discrete equilibrium, so the specimen consolidates to p (measured: the
    middle third's radial stress 30.000 kPa for 30 kPa at 3 and 6 mm, its
    axial stress 29.99 kPa, the bottom reaction 30.03 / 30.07 kPa).  The
    forces are recomputed every ``record_every`` steps (one extra rate and
    force pass, ~5 % of the cost), so they follow the bulging specimen.
  - "lumped": each particle of the outer ring carries p A_i along its inward
    radial normal, A_i = r_face,i dtheta dz its current share of the lateral
    area (r_face,i = r_i R0 / (R0 - dr/2), dz = current height / layers), and
    each top-layer particle p V_i / dz downwards, recomputed every
    ``record_every`` steps from the current positions (the outer ring and top
    layer are tracked as the particles they start as).  It is the textbook
    boundary, but at 5 to 10 particles across the specimen the kernel sums at
    the free surface do not turn these forces into the stress p inside:
    measured lateral stress 25.0 kPa (3 mm) and 21.5 kPa (6 mm) for 30 kPa
    with the gradient correction, 33.5 / 38.4 kPa without, and q at failure
    16 % low at 3 mm.  Kept for the comparison.

* Kernel-gradient correction (SPHSettings.gradient_correction) on by default.
  Standard SPH under-estimates the velocity gradient and the force
  transmission near free surfaces; in a specimen 10 particles across most
  particles are near one.  Measured at 3 mm, 30 kPa, default snow (kernel
  pressure boundary): without the correction the elastic slope is 4.0 MPa for
  E = 5 MPa (-20 %), q at failure 10 % low (36.5 against 40.4 kPa) and the
  bottom reaction after consolidation 9 % below p; with it -0.2 %, +0.5 %
  and +0.1 %.  The paper does not say which SPH formulation its LS-DYNA
  model used; a calibration of SPH parameters against a triaxial specimen of
  this resolution with the standard one would absorb an error of this size
  into the parameters.  Here the continuum parameters are calibrated on the
  material point and this test confirms that the corrected SPH reproduces
  them at 3 and 6 mm (the correction's caveat, no exact angular-momentum
  conservation, is in SPHSettings; a triaxial specimen does not rotate).
* Axial loading as in a triaxial cell: the cell pressure p acts on the top
  face through the external forces, the top platen (the piston) carries the
  deviator force, so q = F_platen / A, sigma_a = p + q, with the current mean
  area A = V / H (V the volume inside the lateral surface, from the outer
  ring's radii layer by layer, H the platen height): the lab's
  A = A0 (1 - e_v) / (1 - e_a).  The bottom platen's reaction gives a second,
  independent sigma_a (the quasi-static check).  Lateral and axial stresses are
  also averaged over the particles of the middle third of the height (volume
  weighted).  The particles' own volume sum m / rho is recorded too; it drifts
  from the geometric volume after yield (continuity-equation error at the
  surfaces), so e_v is taken from the geometry, as a lab takes it from the
  cell.
* Consolidation: p ramps up as a half-cosine over ``consolidation_time``
  (default CONSOLIDATION_TRANSITS = 10 P-wave transits of the height) and is
  held for a quarter of that with mass-proportional velocity damping near
  critical for the fundamental axial mode (HOLD_DAMPING; no force at rest, so
  the equilibrium is unchanged): without it the ramp leaves standing waves of
  ~1-2 % of p that show as +-0.5 kPa ripples on q (+-5 % at 0.2 % strain).
  The damping is switched off for the shearing.
* Seating and shearing: the top platen is placed on the highest top-layer
  particle (touching, no force: H_c, the zero of the axial strain, as the
  material-point driver measures from its consolidated row), approaches at
  SEATING_SPEED = 1 % of its speed until every top-layer particle touches
  (the top face is rough by microns and the penalty contact is ~90x stiffer
  than the specimen), then its speed rises as a half-cosine over
  RAMP_TRANSITS = 10 P-wave transits of the height (a platen started at full
  speed sends a wave of rho c_p v into the specimen) to strain_rate x H_c.
* Gravity is off: a lab specimen of 126 mm of snow at 350 kg/m^3 has
  rho g H = 0.43 kPa of self-weight stress, ~1 % of the confining pressures;
  the material-point curve has none.
* Rate: explicit SPH needs a high strain rate to be affordable; no mass
  scaling is used (the time step, 5.4 us at 3 mm, is set by the P-wave speed,
  126 m/s for the default snow).  Drucker-Prager snow is rate independent; the
  rate effects left are inertia and the artificial viscosity.  Measured at
  3 mm, 30 kPa, default snow (loading_rate_check), q at 0.2 / 0.5 / 1 / 2 /
  5 % strain: 2/s against 1/s +2.4 / +1.2 / +0.3 / -0.0 / +0.0 %; 4/s against
  2/s +2.6 / +1.9 / +1.2 / +1.1 / -0.1 %.  Largest kinetic / internal energy
  after the ramp: 0.30 % at 1/s, 0.77 % at 2/s, 1.7 % at 4/s.  The default
  DEFAULT_STRAIN_RATE = 1/s keeps the rate effect at a few tenths of a per
  cent beyond 1 % strain (about 2 % in the elastic range, where q is small);
  the paper's specimen at 3 mm then costs 12,541 steps to 5 % strain (2,320 of
  them consolidation), 26 s on one core of a shared machine
  (2.6 us per particle-step, 798 particles in the quarter plus their mirror
  ghosts); at 2/s 7,901 steps, 16 s.

Measured against material_point.triaxial (3 mm, 1/s, default snow: E 5 MPa,
nu 0.2, phi 22 deg, c 1.5 kPa; benchmarks/sph_triaxial.py): at 20 / 30 /
40 kPa, q at 2 % +0.32 / +0.33 / +0.29 %, at 5 % +0.37 / +0.49 / +0.57 %,
the peak +0.55 / +0.53 / +0.57 %, the initial slope (0.1-0.4 %) -0.3 / -0.2 /
-0.2 %, q at 0.2 % -1.1 %; the largest |q_sph / q_mp - 1| over 1-5 % is
0.5 / 0.5 / 1.6 % (the last at the yield knee near 1.05 %); the cell
volumetric strain within 0.0003 of the material point's.  VALIDATION A2's
snow (phi 20.7 deg, c 6 kPa) reaches A2's q_f = 39.232 / 61.101 kPa at
20 / 40 kPa to +0.3-0.6 % (tests/test_sph_triaxial.py, slow).  At 6 mm (2
rings, 63 particles, 0.5 s): q at 1 / 2 % +0.6 / +0.2 %, slope +0.5 %.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._validate import (
    InputError,
    allocation,
    boolean,
    choice,
    finite_array,
    in_range,
    instance,
    integer,
    non_negative,
    positive,
)

__all__ = ["SPHTriaxialResult", "run_sph_triaxial", "loading_rate_check", "PAPER_DIAMETER",
           "PAPER_HEIGHT", "DEFAULT_STRAIN_RATE", "RAMP_TRANSITS"]

#: specimen of the paper's section 3.2: "a diameter of 29 mm and a height of 126 mm"
PAPER_DIAMETER = 0.029
PAPER_HEIGHT = 0.126
#: default axial strain rate (1/s); see run_sph_triaxial ("strain_rate")
DEFAULT_STRAIN_RATE = 1.0
#: platen speed ramp, in P-wave transits of the specimen height
RAMP_TRANSITS = 10.0
#: seating speed (fraction of the platen speed): the platen approaches the
#: consolidated top face at this speed until every top-layer particle touches
#: it, then the speed ramp starts (a top face rough by a few um meets the stiff
#: penalty contact at ~0.01 of the impact speed rho c_p v of the ramp alone)
SEATING_SPEED = 0.01
#: longest seating, in P-wave transits of the height (~6 um of platen travel
#: at 1/s for the paper's specimen)
SEATING_TRANSITS = 5.0
#: consolidation ramp, in P-wave transits of the specimen height (then a hold of
#: a quarter of it)
CONSOLIDATION_TRANSITS = 10.0
#: velocity damping of the consolidation hold, in 1 / (P-wave transit time):
#: pi / t_transit is about critical for the specimen's fundamental axial mode
#: (omega = pi c / H for the fixed-fixed bar)
HOLD_DAMPING = math.pi
#: largest axial strain (engineering): beyond it the tracked outer layer and the
#: homogeneous area correction lose their meaning
MAX_AXIAL_STRAIN = 0.3
#: the largest confining pressure accepted (Pa): 100 MPa, far above any snow test
MAX_PRESSURE = 1.0e8
#: confinement modes of run_sph_triaxial
CONFINEMENTS = ("pressure", "lumped")


def _curve(name: str, value, n: int | None) -> np.ndarray:
    a = finite_array(name, value, shape=(None,))
    if n is not None and a.size != n:
        raise InputError(f"{name} must have {n} entries (as axial_strain), got shape {a.shape}")
    return a


@dataclass
class SPHTriaxialResult:
    """Record of an SPH triaxial test (SI; stresses and strains compression positive).

    Arrays (M,), one row per record of the shearing stage (row 0: the
    consolidated state, axial strain 0):

    Attributes:
        axial_strain: engineering axial strain (H_c - H) / H_c (-), H the
            platen height, H_c its value after consolidation.
        deviator: q = F_platen / A (Pa), A = V / H the current mean area.
        axial_stress: sigma_a = confining_pressure + deviator (Pa).
        bottom_axial_stress: the bottom platen's reaction / A (Pa): equals
            axial_stress when inertia is negligible.
        lateral_stress: mean radial stress of the particles of the middle third
            of the height (Pa; volume weighted).
        middle_axial_stress: their mean axial stress -sigma_zz (Pa).
        volumetric_strain: 1 - V / V_c (-), V the volume inside the lateral
            surface (per layer pi R^2 dz, R from the outer ring's positions): the
            lab's cell-volume measure.
        particle_volumetric_strain: 1 - V / V_c (-) with V = sum m / rho (the
            particles' own volumes, from the continuity equation).
        time: simulated time since the start of shearing (s).
        kinetic_energy: kinetic energy of the whole specimen (J).
        internal_energy: stress work (elastic + plastic) of the whole specimen
            since the start, consolidation included (J).
        confining_pressure: sigma_3 (Pa).
        strain_rate: nominal axial strain rate after the platen ramp (1/s).
        spacing: particle spacing asked for (m); ``info`` has the lattice's dr, dz.
        diameter, height: initial specimen size (m).
        material: the material's ``to_dict()``.
        consolidation: the state at the end of consolidation: lateral_stress_Pa,
            middle_axial_stress_Pa, bottom_axial_stress_Pa (the reaction / A),
            volumetric_strain and particle_volumetric_strain (from the unloaded
            specimen), height_m (H_c), area_m2, time_s, kinetic_energy_J, steps.
        info: particles (whole specimen), model_particles (simulated), steps,
            shear_steps, wall_time_s, dt_s (first step), p_wave_speed_m_s,
            transit_time_s (H / c_p), ramp_time_s, consolidation_time_s,
            hold_time_s, quarter, confinement, gradient_correction, layers,
            rings, ring_counts_per_quadrant, dr_m, dz_m, platen_friction,
            platen_speed_m_s, seating_time_s and seating_strain (when every
            top-layer particle touched the platen), max_kinetic_ratio (largest
            kinetic / internal energy after the seating and the speed ramp),
            mass_kg.
    """

    axial_strain: np.ndarray
    deviator: np.ndarray
    axial_stress: np.ndarray
    bottom_axial_stress: np.ndarray
    lateral_stress: np.ndarray
    middle_axial_stress: np.ndarray
    volumetric_strain: np.ndarray
    particle_volumetric_strain: np.ndarray
    time: np.ndarray
    kinetic_energy: np.ndarray
    internal_energy: np.ndarray
    confining_pressure: float
    strain_rate: float
    spacing: float
    diameter: float
    height: float
    material: dict
    consolidation: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    _ARRAYS = ("deviator", "axial_stress", "bottom_axial_stress", "lateral_stress",
               "middle_axial_stress", "volumetric_strain", "particle_volumetric_strain",
               "time", "kinetic_energy", "internal_energy")

    def __post_init__(self):
        self.axial_strain = _curve("axial_strain", self.axial_strain, None)
        if self.axial_strain.size < 2:
            raise InputError("axial_strain must hold at least two records, got shape "
                             f"{self.axial_strain.shape}")
        n = self.axial_strain.size
        for name in self._ARRAYS:
            setattr(self, name, _curve(name, getattr(self, name), n))
        self.confining_pressure = non_negative("confining_pressure", self.confining_pressure,
                                               "Pa")
        self.strain_rate = positive("strain_rate", self.strain_rate, "1/s")
        self.spacing = positive("spacing", self.spacing, "m")
        self.diameter = positive("diameter", self.diameter, "m")
        self.height = positive("height", self.height, "m")
        instance("material", self.material, dict, "dict (SnowMaterial.to_dict())")
        instance("consolidation", self.consolidation, dict, "dict")
        instance("info", self.info, dict, "dict")

    # ------------------------------------------------------------ queries
    def _strains(self, name: str, value) -> np.ndarray:
        e = np.atleast_1d(finite_array(name, value))
        lo, hi = float(self.axial_strain.min()), float(self.axial_strain.max())
        bad = (e < lo) | (e > hi)
        if bad.any():
            raise InputError(f"{name} must lie within the recorded axial strains "
                             f"[{lo:.4g}, {hi:.4g}], got {float(e[bad][0])!r}")
        return e

    def deviator_at(self, strain, window: float = 0.0) -> np.ndarray:
        """q (Pa) at engineering axial strains ``strain`` (-, any shape, within
        the record): linear interpolation, or with ``window`` > 0 (-) the mean of
        the records within +-window/2 (averages the SPH noise).  Shape of strain."""
        e = self._strains("strain", strain)
        w = non_negative("window", window)
        order = np.argsort(self.axial_strain, kind="stable")
        ea, q = self.axial_strain[order], self.deviator[order]
        if w == 0.0:
            out = np.interp(e, ea, q)
        else:
            out = np.array([q[np.abs(ea - x) <= 0.5 * w].mean()
                            if np.any(np.abs(ea - x) <= 0.5 * w) else np.interp(x, ea, q)
                            for x in e.reshape(-1)])
        return out.reshape(np.shape(strain))

    def slope(self, strain_range=(0.001, 0.004)) -> float:
        """dq/de_a (Pa): least-squares slope of q against the axial strain over
        ``strain_range`` = (lo, hi) (-, 0 <= lo < hi, within the record).  In the
        elastic range of a drained triaxial test it is Young's modulus E."""
        lo, hi = self._range("strain_range", strain_range)
        sel = (self.axial_strain >= lo) & (self.axial_strain <= hi)
        if sel.sum() < 3:
            raise InputError(f"strain_range {(lo, hi)} holds {int(sel.sum())} records; need at "
                             "least 3 (widen it or record more often)")
        return float(np.polyfit(self.axial_strain[sel], self.deviator[sel], 1)[0])

    def _range(self, name: str, value) -> tuple[float, float]:
        a = finite_array(name, value, shape=(2,))
        lo, hi = float(a[0]), float(a[1])
        if not 0.0 <= lo < hi:
            raise InputError(f"{name} must satisfy 0 <= lo < hi, got {tuple(a.tolist())!r}")
        self._strains(name, a)
        return lo, hi

    def compare(self, reference, strains=(0.01, 0.02, 0.05), *,
                slope_range=(0.001, 0.004), window: float | None = None) -> dict:
        """This curve beside a material-point triaxial curve of the same test.

        Args:
            reference: a :class:`snowtire.material_point.PathResult` from
                ``material_point.triaxial(material, confining_pressure, e_max, n)``
                (its axial strain must reach this record's largest strain).
            strains: (K,) engineering axial strains (-) at which q is compared.
            slope_range: (lo, hi) axial strains (-) of the initial-slope fit.
            window: averaging window of q (-, >= 0), default 0.2 % of strain
                (averages the record noise; 0: plain interpolation).
        Returns:
            dict (Pa, -): strains; q_sph, q_mp (K,) and q_rel_diff (K,)
            (q_sph / q_mp - 1); peak_sph, peak_mp, peak_rel_diff (peak q over the
            common strain range); slope_sph, slope_mp, slope_rel_diff (dq/de_a
            over slope_range); max_rel_diff_1_5 (largest |q_sph / q_mp - 1|
            over the records with 1 % <= e_a <= 5 %, or over the common range
            if it ends earlier); ev_sph, ev_mp at the strains.
        """
        from ..material_point import PathResult
        instance("reference", reference, PathResult, "material_point.PathResult")
        e = self._strains("strains", strains)
        w = 0.002 if window is None else non_negative("window", window)
        rows = slice(reference.reference_row, None)
        e_mp = reference.axial_strain[rows]
        q_mp_all = reference.deviator[rows]
        ev_mp_all = reference.volumetric_strain[rows]
        emax = min(float(self.axial_strain.max()), float(e_mp.max()))
        if float(e.max()) > float(e_mp.max()) * (1.0 + 1e-9):
            raise InputError(f"strains reach {float(e.max()):.4g}, beyond the reference's "
                             f"largest axial strain {float(e_mp.max()):.4g}")
        q_sph = self.deviator_at(e, w)
        q_mp = np.interp(e, e_mp, q_mp_all)
        common = self.axial_strain <= emax
        q_ref = np.interp(self.axial_strain, e_mp, q_mp_all)
        band = common & (self.axial_strain >= min(0.01, emax)) & (self.axial_strain <= 0.05)
        # smoothed SPH curve over the band (the same window as the point comparison)
        if band.any():
            qs = self.deviator_at(self.axial_strain[band], w)
            max_rel = float(np.max(np.abs(qs / np.where(q_ref[band] != 0, q_ref[band], np.nan)
                                          - 1.0)))
        else:
            max_rel = math.nan
        lo, hi = self._range("slope_range", slope_range)
        s_sph = self.slope((lo, hi))
        sel = (e_mp >= lo) & (e_mp <= hi)
        s_mp = float(np.polyfit(e_mp[sel], q_mp_all[sel], 1)[0]) if sel.sum() >= 2 else \
            float((np.interp(hi, e_mp, q_mp_all) - np.interp(lo, e_mp, q_mp_all)) / (hi - lo))
        peak_sph = float(np.max(self.deviator_at(self.axial_strain[common], w)))
        peak_mp = float(np.max(q_mp_all[e_mp <= emax]))
        order = np.argsort(self.axial_strain, kind="stable")
        return {"strains": e, "q_sph": q_sph, "q_mp": q_mp, "q_rel_diff": q_sph / q_mp - 1.0,
                "peak_sph": peak_sph, "peak_mp": peak_mp,
                "peak_rel_diff": peak_sph / peak_mp - 1.0,
                "slope_sph": s_sph, "slope_mp": s_mp, "slope_rel_diff": s_sph / s_mp - 1.0,
                "max_rel_diff_1_5": max_rel,
                "ev_sph": np.interp(e, self.axial_strain[order], self.volumetric_strain[order]),
                "ev_mp": np.interp(e, e_mp, ev_mp_all)}

    def to_dict(self) -> dict:
        """JSON-friendly copy: lists for the arrays, SI units in the keys."""
        d = {"axial_strain": self.axial_strain.tolist()}
        units = {"deviator": "Pa", "axial_stress": "Pa", "bottom_axial_stress": "Pa",
                 "lateral_stress": "Pa", "middle_axial_stress": "Pa", "volumetric_strain": "-",
                 "particle_volumetric_strain": "-",
                 "time": "s", "kinetic_energy": "J", "internal_energy": "J"}
        for k in self._ARRAYS:
            d[f"{k}_{units[k].replace('-', '1')}"] = getattr(self, k).tolist()
        d.update({"confining_pressure_Pa": self.confining_pressure,
                  "strain_rate_1_s": self.strain_rate, "spacing_m": self.spacing,
                  "diameter_m": self.diameter, "height_m": self.height,
                  "material": self.material, "consolidation": self.consolidation,
                  "info": self.info})
        return d


# ---------------------------------------------------------------- specimen
def _specimen(diameter: float, height: float, spacing: float, quarter: bool) -> dict:
    """The polar lattice (see the module docstring): per ring k the positions
    (N_k, 3) m and the particle volume (m^3); ring (N,) and layer (N,) indices in
    build order; per-quadrant ring counts; n_r, n_z, dr, dz (m)."""
    R = 0.5 * diameter
    n_r = max(1, round(R / spacing))
    n_z = max(1, round(height / spacing))
    dr, dz = R / n_r, height / n_z
    quads = 1 if quarter else 4
    z = (np.arange(n_z) + 0.5) * dz
    out = {"positions": [], "volumes": [], "ring": [], "layer": [], "counts": [],
           "n_r": n_r, "n_z": n_z, "dr": dr, "dz": dz}
    for k in range(n_r):
        r = (k + 0.5) * dr
        nk = max(1, round(math.pi * (2 * k + 1) / 4.0))
        th = (np.arange(quads * nk) + 0.5) * (0.5 * math.pi / nk)
        xy = np.stack([r * np.cos(th), r * np.sin(th)], axis=1)
        pts = np.concatenate([np.repeat(xy[None, :, :], n_z, axis=0),
                              np.repeat(z[:, None, None], th.size, axis=1)], axis=2)
        out["positions"].append(pts.reshape(-1, 3))
        out["volumes"].append(0.25 * math.pi * dr * dr * (2 * k + 1) * dz / nk)
        out["ring"].append(np.full(n_z * th.size, k))
        out["layer"].append(np.repeat(np.arange(n_z), th.size))
        out["counts"].append(nk)
    out["ring"] = np.concatenate(out["ring"])
    out["layer"] = np.concatenate(out["layer"])
    return out


class _Specimen:
    """The simulation of one specimen and its measurements (whole-specimen
    values: forces and energies of a quarter model are multiplied by 4)."""

    def __init__(self, mat, D, H, sp, quarter, settings, mu, confinement):
        import snowtire as st
        g = _specimen(D, H, sp, quarter)
        bed = st.SnowBed(dim=3, settings=settings)
        for k, (x, v) in enumerate(zip(g["positions"], g["volumes"])):
            bed.add_points(mat, x, g["dz"], volume=v, name=f"ring{k}")
        self.sim = sim = st.Simulation(bed, gravity=(0.0, 0.0, 0.0))
        self.share = 4.0 if quarter else 1.0
        if quarter:
            sim.add_symmetry_plane((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), name="sym_x")
            sim.add_symmetry_plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), name="sym_y")
        self.bottom = sim.add_symmetry_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0),
                                             name="bottom_platen")
        self.top = sim.add_plane((0.0, 0.0, H), (0.0, 0.0, -1.0), name="top_platen",
                                 friction=mu)
        self.body = sim.body
        self.geometry, self.H0, self.R0, self.confinement = g, H, 0.5 * D, confinement
        self.n_z = g["n_z"]
        self.outer = g["ring"] == g["n_r"] - 1            # by build id
        self.top_layer = g["layer"] == g["n_z"] - 1
        self.middle = (g["layer"] >= g["n_z"] // 3) & (g["layer"] < g["n_z"] - g["n_z"] // 3)
        self.dtheta = 0.5 * math.pi / g["counts"][-1]
        self.face = self.R0 / (self.R0 - 0.5 * g["dr"])   # r_face / r_centre, outer ring
        self.V0 = math.pi * self.R0**2 * H
        self._cache_step, self._bottom_cache = -1, 0.0

    # ------------------------------------------------------------ loads
    def set_pressure(self, pressure: float) -> None:
        """External forces of the confining pressure (Pa) at the present state."""
        # the kernel evaluation overwrites the mirror planes' forces: keep the
        # last step's bottom reaction first (bottom_force returns it until the
        # next step)
        step = self.sim.step_count
        if step != self._cache_step:
            self._bottom_cache = -self.share * float(self.bottom.force[2])
            self._cache_step = step
        if self.confinement == "pressure":
            self._kernel_pressure(pressure)
        else:
            self._lumped_pressure(pressure)

    def _kernel_pressure(self, pressure: float) -> None:
        # f_i = -(the SPH force of the uniform stress -p I on particle i): the body's
        # own rate and force passes (mirror ghosts, kernel correction) at x now,
        # with v = 0 (no viscosity); state restored after
        b = self.body
        sig, vel = np.array(b.sigma), np.array(b.v)
        b.clear_external_force()
        b.sigma[:] = (-pressure, -pressure, -pressure, 0.0, 0.0, 0.0)
        b.v[:] = 0.0
        b.evaluate_rates()
        b.evaluate_forces()
        f = -np.asarray(b.mass)[:, None] * np.asarray(b.a)
        b.sigma[:] = sig
        b.v[:] = vel
        b.set_external_force(f)

    def _lumped_pressure(self, pressure: float) -> None:
        b = self.body
        ids, x = np.asarray(b.id), np.asarray(b.x)
        vol = np.asarray(b.mass) / np.asarray(b.rho)
        dzc = self.height_from_particles() / self.n_z
        f = np.zeros((ids.size, 3))
        o = self.outer[ids]
        r = np.hypot(x[o, 0], x[o, 1])
        a = pressure * r * self.face * self.dtheta * dzc
        f[o, 0] = -a * x[o, 0] / r
        f[o, 1] = -a * x[o, 1] / r
        t = self.top_layer[ids]
        f[t, 2] = -pressure * vol[t] / dzc
        b.set_external_force(f)

    # ------------------------------------------------------- measurements
    def height_from_particles(self) -> float:
        """Top face height (m): the top layer's mean z plus half a layer."""
        b = self.body
        zt = float(np.asarray(b.x)[self.top_layer[np.asarray(b.id)], 2].mean())
        return zt * self.n_z / (self.n_z - 0.5)

    def platen_height(self) -> float:
        return self.H0 + float(self.top.displacement[2])

    def volumes(self, h: float) -> tuple[float, float]:
        """(geometric volume inside the lateral surface, sum m / rho) (m^3), whole
        specimen; h: the height (m)."""
        b = self.body
        ids, x = np.asarray(b.id), np.asarray(b.x)
        o = self.outer[ids]
        r = np.hypot(x[o, 0], x[o, 1]) * self.face
        lay = self.geometry["layer"][ids[o]]
        r2 = np.bincount(lay, weights=r, minlength=self.n_z) / \
            np.maximum(np.bincount(lay, minlength=self.n_z), 1)
        v_geo = float(np.sum(math.pi * r2**2) * h / self.n_z)
        v_part = self.share * float(np.sum(np.asarray(b.mass) / np.asarray(b.rho)))
        return v_geo, v_part

    def middle_stress(self) -> tuple[float, float]:
        """(mean radial, mean axial) stress of the middle third (Pa, compression +)."""
        b = self.body
        sel = self.middle[np.asarray(b.id)]
        x, s = np.asarray(b.x)[sel], np.asarray(b.sigma)[sel]
        w = (np.asarray(b.mass) / np.asarray(b.rho))[sel]
        r = np.hypot(x[:, 0], x[:, 1])
        c, sn = x[:, 0] / r, x[:, 1] / r
        srr = c * c * s[:, 0] + sn * sn * s[:, 1] + 2.0 * c * sn * s[:, 3]
        return -float(np.average(srr, weights=w)), -float(np.average(s[:, 2], weights=w))

    def bottom_force(self) -> float:
        """Axial force on the bottom platen in the last step (N, whole specimen,
        compression +)."""
        if self.sim.step_count == self._cache_step:
            return self._bottom_cache
        return -self.share * float(self.bottom.force[2])

    def platen_force(self) -> float:
        """Force of the specimen on the top platen (N, whole specimen, + up)."""
        return self.share * float(self.top.force[2])


def _check_material(material):
    from ..materials import ElasticMaterial, SnowMaterial
    if not isinstance(material, (SnowMaterial, ElasticMaterial)):
        raise InputError("material must be a SnowMaterial or ElasticMaterial, got "
                         f"{type(material).__name__} {material!r}"[:200])
    return material


def _ramp(t: float, length: float) -> float:
    """Half-cosine from 0 (t = 0) to 1 (t >= length)."""
    return 0.5 - 0.5 * math.cos(math.pi * min(max(t, 0.0), length) / length)


def run_sph_triaxial(material, confining_pressure: float, axial_strain: float, *,
                     spacing: float = 3e-3, diameter: float = PAPER_DIAMETER,
                     height: float = PAPER_HEIGHT, strain_rate: float = DEFAULT_STRAIN_RATE,
                     confinement: str = "pressure", quarter: bool = True,
                     platen_friction: float = 0.0, consolidation_time: float | None = None,
                     settings=None, record_every: int = 10,
                     quiet: bool = True) -> SPHTriaxialResult:
    """Drained triaxial compression of an SPH snow cylinder (paper section 3.2).

    Isotropic consolidation to ``confining_pressure`` (a half-cosine pressure
    ramp over ``consolidation_time``, then a damped hold of a quarter of it);
    the top platen then seats on the top face at SEATING_SPEED x its speed,
    ramps up over RAMP_TRANSITS P-wave transits and moves down at
    ``strain_rate`` x the consolidated height until ``axial_strain``; the
    confining pressure stays on.  The module docstring gives the set-up and the
    reasons.  Gravity is off.

    Args:
        material: SnowMaterial or ElasticMaterial.
        confining_pressure: sigma_3 (Pa, in [0, 1e8]; compression positive).
        axial_strain: final engineering axial strain (-), in (0, 0.3].
        spacing: nominal particle spacing (m, > 0): dr = R / round(R / spacing)
            radially, dz = H / round(H / spacing) axially; at least 2 rings and 4
            layers (3 mm: 5 rings x 42 layers, 3192 particles in the paper's
            specimen, 798 simulated in the quarter).
        diameter, height: specimen size (m, > 0); default the paper's 29 x 126 mm.
        strain_rate: axial strain rate of the shearing stage (1/s, > 0), default
            DEFAULT_STRAIN_RATE (the platen then moves at ~0.125 m/s).
        confinement: "pressure" (default): the kernel-consistent pressure
            boundary, f_i = -(SPH force of the uniform stress -p I on particle i),
            which makes a uniform -p I state an exact discrete equilibrium and
            puts p on every free face; "lumped": p x the area share of each
            outer-ring particle, radially inward, and p x the cell area of each
            top-layer particle, downwards (the module docstring compares them).
        quarter: model a quarter with symmetry planes (default) or the whole
            cylinder.
        platen_friction: Coulomb coefficient of the top platen (>= 0; default 0,
            lubricated ends; the bottom platen is always a frictionless mirror).
        consolidation_time: length of the consolidation ramp (s, > 0); default
            CONSOLIDATION_TRANSITS P-wave transits of the height.
        settings: SPHSettings; default SPHSettings(gradient_correction=True)
            (the module docstring says why).
        record_every: macro steps between records and pressure-force updates
            (an integer >= 1).
        quiet: False prints progress.
    Returns:
        SPHTriaxialResult (whole-specimen forces and energies).
    Raises:
        InputError naming the field and value: a bad material or settings, a
        non-finite or non-positive size, spacing, rate or strain, a strain
        above 0.3, a spacing that leaves fewer than 2 rings or 4 layers, a
        negative pressure or friction, an unknown confinement.
    """
    import snowtire as st

    mat = _check_material(material)
    p = in_range("confining_pressure", confining_pressure, 0.0, MAX_PRESSURE, "Pa")
    e_max = positive("axial_strain", axial_strain)
    if e_max > MAX_AXIAL_STRAIN:
        raise InputError(f"axial_strain must lie in (0, {MAX_AXIAL_STRAIN}] (engineering; the "
                         f"pressure boundary follows the outer layer), got {axial_strain!r}")
    D = positive("diameter", diameter, "m")
    H = positive("height", height, "m")
    sp = positive("spacing", spacing, "m")
    rate = positive("strain_rate", strain_rate, "1/s")
    confinement = choice("confinement", confinement, CONFINEMENTS)
    quarter = boolean("quarter", quarter)
    mu = non_negative("platen_friction", platen_friction)
    if consolidation_time is not None:
        consolidation_time = positive("consolidation_time", consolidation_time, "s")
    if settings is None:
        settings = st.SPHSettings(gradient_correction=True)
    instance("settings", settings, st.SPHSettings)
    record_every = integer("record_every", record_every, minimum=1)
    quiet = boolean("quiet", quiet)
    if round(0.5 * D / sp) < 2:
        raise InputError(f"spacing = {spacing!r} m leaves fewer than 2 rings across the "
                         f"radius {0.5 * D:.4g} m: use spacing <= {D / 5.0:.4g} m")
    if round(H / sp) < 4:
        raise InputError(f"spacing = {spacing!r} m leaves fewer than 4 layers over the "
                         f"height {H:.4g} m: use spacing <= {H / 4.5:.4g} m")
    n_est = math.pi * 0.25 * D * D * H / sp**3 / (4.0 if quarter else 1.0)
    allocation("spacing", n_est, 2048.0, f"the {D:g} x {H:g} m specimen at spacing "
               f"{spacing!r} m; use a coarser spacing")

    spec = _Specimen(mat, D, H, sp, quarter, settings, mu, confinement)
    sim, body, top = spec.sim, spec.body, spec.top
    c_p = mat.p_wave_speed()
    t_transit = H / c_p
    t_cons = CONSOLIDATION_TRANSITS * t_transit if consolidation_time is None \
        else consolidation_time
    t_hold = 0.25 * t_cons
    dt0 = sim.stable_dt()
    if not quiet:
        print(f"sph_triaxial: {body.n} particles ({'quarter' if quarter else 'whole'}), "
              f"{spec.geometry['n_r']} rings x {spec.n_z} layers, dt {dt0:.3e} s, "
              f"p {p:.4g} Pa, rate {rate:g} 1/s, confinement {confinement}")
    wall0 = time.perf_counter()

    # ---- consolidation: the pressure ramps up, then is held
    def cons_step(s):
        spec.set_pressure(p * _ramp(s.time + 0.5 * record_every * s.stable_dt(), t_cons))
        return True

    spec.set_pressure(p * _ramp(0.5 * record_every * dt0, t_cons))
    sim.advance(t_cons, record_every=record_every, callback=cons_step)
    # hold: the ramp leaves axial and radial standing waves (~1 % of p at 10
    # transits); mass-proportional damping near critical for the fundamental
    # axial mode removes them (no force at rest: the equilibrium is unchanged)
    damping0 = float(body.velocity_damping)
    body.velocity_damping = max(damping0, HOLD_DAMPING / t_transit)
    spec.set_pressure(p)
    sim.advance(t_hold, record_every=record_every, callback=cons_step)
    body.velocity_damping = damping0
    spec.set_pressure(p)
    # the top platen onto the highest top-layer particle (touching, no force)
    ids = np.asarray(body.id)
    z_top = float(np.max(np.asarray(body.x)[spec.top_layer[ids], 2]))
    h_c = z_top + float(top.core.contact.contact_distance)
    vg_c, vp_c = spec.volumes(h_c)
    A_c = vg_c / h_c
    lat_c, ax_c = spec.middle_stress()
    consolidation = {"lateral_stress_Pa": lat_c, "middle_axial_stress_Pa": ax_c,
                     "bottom_axial_stress_Pa": spec.bottom_force() / A_c,
                     "volumetric_strain": 1.0 - vg_c / spec.V0,
                     "particle_volumetric_strain": 1.0 - vp_c / spec.V0,
                     "height_m": h_c, "area_m2": A_c, "time_s": sim.time,
                     "kinetic_energy_J": spec.share * body.kinetic_energy(),
                     "steps": int(sim.step_count)}

    # ---- shearing: seating, then the speed ramp, then constant speed
    top.core.displacement = [0.0, 0.0, h_c - H]
    v_top = rate * h_c
    v_seat = SEATING_SPEED * v_top
    t_ramp = RAMP_TRANSITS * t_transit
    n_top = int(np.count_nonzero(spec.top_layer))
    t0 = sim.time
    rows: list[tuple] = []
    seat = {"end": math.inf}

    def record(s):
        h = spec.platen_height()
        vg, vp = spec.volumes(h)
        area = vg / h
        lat, ax = spec.middle_stress()
        rows.append((s.time - t0, (h_c - h) / h_c, spec.platen_force() / area,
                     spec.bottom_force() / area, lat, ax, 1.0 - vg / vg_c, 1.0 - vp / vp_c,
                     spec.share * body.kinetic_energy(), spec.share * body.stress_work()))

    def speed(t):
        """Platen speed (m/s) at time t since the start of shearing."""
        if t <= seat["end"]:
            return v_seat
        return v_seat + (v_top - v_seat) * _ramp(t - seat["end"], t_ramp)

    def shear_step(s):
        record(s)
        if rows[-1][1] >= e_max * (1.0 - 1e-9):
            return False
        t = s.time - t0
        # seated when every top-layer particle touches the platen, or after
        # SEATING_TRANSITS (a rough top face: then the ramp starts anyway)
        if seat["end"] == math.inf and (int(top.core.n_contacts) >= n_top
                                        or t >= SEATING_TRANSITS * t_transit):
            seat["end"] = t
        spec.set_pressure(p)
        top.velocity = (0.0, 0.0, -speed(t + 0.5 * record_every * s.stable_dt()))
        return True

    record(sim)
    top.velocity = (0.0, 0.0, -v_seat)
    t_end = SEATING_TRANSITS * t_transit + t_ramp + e_max * h_c / v_top
    sim.advance(2.0 * t_end, record_every=record_every, callback=shear_step)
    wall = time.perf_counter() - wall0
    a = np.array(rows)
    after = a[:, 0] >= seat["end"] + t_ramp
    ratio = a[after, 8] / np.maximum(a[after, 9], 1e-300)
    info = {"particles": int(round(body.n * spec.share)), "model_particles": int(body.n),
            "steps": int(sim.step_count), "shear_steps": int(sim.step_count) -
            consolidation["steps"], "wall_time_s": wall, "dt_s": dt0,
            "p_wave_speed_m_s": c_p, "transit_time_s": t_transit, "ramp_time_s": t_ramp,
            "consolidation_time_s": t_cons, "hold_time_s": t_hold, "quarter": quarter,
            "confinement": confinement, "gradient_correction": settings.gradient_correction,
            "layers": spec.n_z, "rings": spec.geometry["n_r"],
            "ring_counts_per_quadrant": list(spec.geometry["counts"]),
            "dr_m": spec.geometry["dr"], "dz_m": spec.geometry["dz"], "platen_friction": mu,
            "platen_speed_m_s": v_top, "seating_time_s": seat["end"],
            "seating_strain": float(np.interp(seat["end"], a[:, 0], a[:, 1]))
            if math.isfinite(seat["end"]) else math.nan,
            "max_kinetic_ratio": float(np.max(ratio)) if ratio.size else math.nan,
            "mass_kg": spec.share * float(np.sum(body.mass))}
    return SPHTriaxialResult(
        axial_strain=a[:, 1], deviator=a[:, 2], axial_stress=p + a[:, 2],
        bottom_axial_stress=a[:, 3], lateral_stress=a[:, 4], middle_axial_stress=a[:, 5],
        volumetric_strain=a[:, 6], particle_volumetric_strain=a[:, 7], time=a[:, 0],
        kinetic_energy=a[:, 8], internal_energy=a[:, 9], confining_pressure=p,
        strain_rate=rate, spacing=sp, diameter=D, height=H, material=mat.to_dict(),
        consolidation=consolidation, info=info)


def loading_rate_check(material, confining_pressure: float, axial_strain: float, *,
                       strain_rates=(DEFAULT_STRAIN_RATE, 2.0 * DEFAULT_STRAIN_RATE),
                       strains=(0.01, 0.02, 0.05), window: float | None = None,
                       **options) -> dict:
    """Run the same test at two strain rates and report the difference in q.

    Args:
        material, confining_pressure, axial_strain: as run_sph_triaxial.
        strain_rates: (slow, fast) axial strain rates (1/s, > 0, slow < fast).
        strains: (K,) engineering axial strains (-) within (0, axial_strain].
        window: averaging window of q (-), as SPHTriaxialResult.compare.
        **options: further run_sph_triaxial keywords (spacing, quarter, ...).
    Returns:
        dict: strains (K,); q_slow, q_fast (K,) Pa; rel_diff (K,) = q_fast /
        q_slow - 1; max_abs_rel_diff; results (slow, fast) SPHTriaxialResult;
        wall_time_s (both runs); strain_rates.
    """
    if "strain_rate" in options:
        raise InputError("give the rates as strain_rates=(slow, fast), not strain_rate="
                         f"{options['strain_rate']!r}")
    rates = finite_array("strain_rates", strain_rates, shape=(2,))
    slow = positive("strain_rates[0]", rates[0], "1/s")
    fast = positive("strain_rates[1]", rates[1], "1/s")
    if not slow < fast:
        raise InputError(f"strain_rates must be (slow, fast) with slow < fast, got "
                         f"{tuple(rates.tolist())!r}")
    e_max = positive("axial_strain", axial_strain)
    e = np.atleast_1d(finite_array("strains", strains))
    if e.size == 0 or np.any(e <= 0.0) or np.any(e > e_max):
        raise InputError(f"strains must lie in (0, axial_strain = {e_max!r}], got "
                         f"{e.tolist()!r}")
    w = 0.002 if window is None else non_negative("window", window)
    out = [run_sph_triaxial(material, confining_pressure, e_max, strain_rate=r, **options)
           for r in (slow, fast)]
    q = [r.deviator_at(e, w) for r in out]
    rel = q[1] / q[0] - 1.0
    return {"strains": e, "q_slow": q[0], "q_fast": q[1], "rel_diff": rel,
            "max_abs_rel_diff": float(np.max(np.abs(rel))), "results": tuple(out),
            "wall_time_s": float(sum(r.info["wall_time_s"] for r in out)),
            "strain_rates": (slow, fast)}
