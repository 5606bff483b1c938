"""THE one place for the discrepancy test data: seeds, effect sizes (with their
literature ranges and sources), the lab design, the baseline parameter ranges and
the noise levels.  The generator (generator.py) reads its defaults from here and
the tests use these defaults.

Conventions: SI units (Pa, kg/m^3, 1/s, deg C), angles in degrees, strains
engineering and compression positive (as the measured-data contract).  Every
mechanism has ONE effect parameter (0 = the baseline exactly) and fixed shape
parameters; the forms are in generator.py (module docstring and ``Mechanism``).
"""
from __future__ import annotations

# ---------------------------------------------------------------------------
# baseline snow (VALIDATION.md section C)
# ---------------------------------------------------------------------------

#: the documented starting set (VALIDATION.md C): not a measurement
NOMINAL = {"youngs_modulus": 5.0e6, "poisson_ratio": 0.2, "friction_angle": 22.0,
           "cohesion": 1.5e3, "dilatancy_angle": 0.0}

#: per-dataset draws of the baseline parameters, near NOMINAL (E log-uniform, the
#: others uniform): snow nu 0.2-0.3, phi 20-25 deg, c 0.5-6 kPa (VALIDATION C, B2);
#: psi small (snow compacts rather than dilates; the package requires psi >= 0)
BASELINE_RANGES = {"youngs_modulus": (3.5e6, 7.0e6), "poisson_ratio": (0.18, 0.28),
                   "friction_angle": (20.0, 25.0), "cohesion": (1.0e3, 2.5e3),
                   "dilatancy_angle": (0.0, 3.0)}

#: "shifted baseline" datasets (DISCREPANCY.md: no extension may be accepted on
#: them): the baseline model with parameters well away from NOMINAL, still snow
#: (trafficked/denser snow: E up to tens of MPa, phi 26-32 deg, VALIDATION C)
SHIFTED_RANGES = {"youngs_modulus": (1.2e7, 2.0e7), "poisson_ratio": (0.26, 0.32),
                  "friction_angle": (27.0, 31.0), "cohesion": (3.0e3, 5.0e3),
                  "dilatancy_angle": (3.0, 6.0)}

# ---------------------------------------------------------------------------
# the lab design (a full factorial per test type; every covariate varies)
# ---------------------------------------------------------------------------

#: nominal levels of the covariates; each dataset jitters them (LEVEL_JITTER)
LEVELS = {
    "confining_pressure_Pa": (10.0e3, 30.0e3, 75.0e3),     # triaxial sigma_3
    "normal_stress_Pa": (8.0e3, 25.0e3, 60.0e3),           # direct shear sigma_n
    "strain_rate_1_s": (2.0e-5, 4.0e-4),                   # ductile range (< 1e-3, VALIDATION C)
    "density_kg_m3": (320.0, 400.0),                       # settled to compacted (VALIDATION C)
    "temperature_C": (-12.0, -4.0),                        # cold-laboratory range
}
#: jitter of each level per dataset: "rel" multiplies by U[1 - j, 1 + j]; "dex" by
#: 10**U[-j, j]; "abs" adds U[-j, j]
LEVEL_JITTER = {
    "confining_pressure_Pa": ("rel", 0.15),
    "normal_stress_Pa": ("rel", 0.15),
    "strain_rate_1_s": ("dex", 0.15),
    "density_kg_m3": ("abs", 15.0),
    "temperature_C": ("abs", 1.5),
}
#: which covariates each test type crosses (full factorial)
FACTORS = {
    "triaxial": ("confining_pressure_Pa", "strain_rate_1_s", "density_kg_m3", "temperature_C"),
    "oedometer": ("strain_rate_1_s", "density_kg_m3", "temperature_C"),
    "direct_shear": ("normal_stress_Pa", "strain_rate_1_s", "density_kg_m3", "temperature_C"),
}
#: direct-shear specimen height (m), drawn per dataset, U[lo, hi]
SPECIMEN_HEIGHT_M = (0.025, 0.035)
#: points per curve, and the largest x of each test type (engineering strain; for
#: direct shear the shear strain gamma = displacement / height)
CURVE_POINTS = 40
X_MAX = {"triaxial": 0.08, "oedometer": 0.10, "direct_shear": 0.10}
#: x_i = X_MAX (i / CURVE_POINTS)**POINT_SPACING_POWER, i = 1..CURVE_POINTS: denser
#: near the start, where the elastic slope and the yield knee are
POINT_SPACING_POWER = 2.0
#: fraction of condition sets with a second replicate, and of those with a third
REPLICATE_FRACTION = 0.35
THIRD_REPLICATE_FRACTION = 0.3
#: batches (days); the `group` column.  Assigned at random, balanced; no batch effect
GROUPS = 4

# ---------------------------------------------------------------------------
# the model's numerics (the same as snowtire.calibration.fit, restated, not imported)
# ---------------------------------------------------------------------------

#: longest engineering-strain step between measured points (fit.MAX_INCREMENT):
#: simple shear with the explicit Jaumann rotation is first order in the step, so
#: the generator steps as the package's model of the data does
MAX_INCREMENT = 2.5e-4
#: isotropic (triaxial) / oedometric (direct shear) consolidation increments
CONSOLIDATION_POINTS = 5

# ---------------------------------------------------------------------------
# noise (per dataset and y name: point ~ U[lo, hi], offset ~ U[lo, hi])
# ---------------------------------------------------------------------------

#: y_obs = y (1 + point z_i) + floor scale z'_i + offset scale z_curve, scale = max|y|
#: of the curve; z ~ N(0, 1).  y_sigma written = sqrt((point y_obs)^2 + (floor
#: scale_obs)^2), the per-point part only (a lab's stated precision): the per-curve
#: offset is correlated within a curve and is NOT in y_sigma
NOISE = {"point": (0.01, 0.03), "offset": (0.005, 0.015), "floor": 0.002}

# ---------------------------------------------------------------------------
# mechanisms: the effect parameter, its design values, literature range, source
# ---------------------------------------------------------------------------

#: reference states at which every mechanism leaves the baseline unchanged
REFERENCE = {"density_kg_m3": 350.0, "temperature_C": -8.0, "strain_rate_1_s": 1.0e-4,
             "mean_stress_Pa": 30.0e3}

MECHANISMS = {
    "densification": {
        "effect": "compressibility",
        "effects": (0.03, 0.10),
        "range": (0.02, 0.20),
        "shape": {"compaction_pressure_Pa": 30.0e3},
        "form": "flat compaction cap p <= p_c(e_c), p_c = p_y (exp(e_c / lambda) - 1), "
                "volumetric (associated) cap flow, e_c the plastic compaction (log)",
        "source": "cap plasticity for snow (Meschke, Liu & Mang 1996, J. Eng. Mech. 122; "
                  "Gaume et al. 2018, Nat. Commun. 9:3047 use a Cam-clay cap); the law "
                  "e_c = lambda ln(1 + p / p_y) is an engineering choice.  Range: CRREL "
                  "final densities (VALIDATION B3, Richmond 1995): 350 -> 500 kg/m^3 at "
                  "210 kPa gives lambda = ln(500/350) / ln(1 + 210/30) = 0.17 for fresh "
                  "snow; denser snow less (Abele & Gow 1975, CRREL RR 336: verify)",
    },
    "rate_dependence": {
        "effect": "rate_exponent",
        "effects": (0.05, 0.12),
        "range": (0.03, 0.33),
        "shape": {},
        "form": "strength (alpha and k of the cone, so the failure deviator at a given "
                "mean stress) times (rate / rate_ref)**m: a power law",
        "source": "ductile snow strength rises with strain rate (Mellor 1975, IAHS 114; "
                  "Shapiro et al. 1997, CRREL SR 97-3; Schweizer 1998, Ann. Glaciol. 26: "
                  "ductile-brittle transition near 1e-3 1/s).  Upper bound 1/3: Glen's "
                  "n = 3 for ice creep; snow exponents 0.05-0.3 (engineering reading, verify)",
    },
    "interlocking": {
        "effect": "peak_friction_increase_deg",
        "effects": (3.0, 7.0),
        "range": (2.0, 12.0),
        "shape": {"peak_plastic_strain": 0.01, "dilatancy_ratio": 0.8},
        "form": "phi_mob = phi + dphi g(kappa), g = (kappa / kappa_pk) exp(1 - kappa / "
                "kappa_pk) (peak at kappa_pk, back to the critical state phi); psi_mob = "
                "psi + (phi_mob - phi) / 0.8 (Bolton's stress-dilatancy)",
        "source": "Bolton 1986, Geotechnique 36(1):65 (phi_max - phi_crit = 0.8 psi_max, "
                  "0-15 deg for sands); grain-shape interlocking in granular snow: "
                  "engineering choice of 2-12 deg, peak near 1 % plastic strain",
    },
    "cohesion_softening": {
        "effect": "peak_cohesion_increase_Pa",
        "effects": (1.5e3, 4.0e3),
        "range": (0.5e3, 5.0e3),
        "shape": {"softening_plastic_strain": 0.01},
        "form": "c_mob = c + dc exp(-kappa / kappa_c): bonds break with plastic strain, "
                "residual = the baseline c",
        "source": "bond breakage / damage in snow (Camponovo & Schweizer 2001, Ann. "
                  "Glaciol. 32:44: bonds break beyond 0.5-5e-4 strain; Mahajan & Brown "
                  "1993); peak cohesions 0.5-6 kPa (VALIDATION B2, Wong's Bekker table); "
                  "the exponential law is an engineering choice",
    },
    "curved_envelope": {
        "effect": "curvature_exponent",
        "effects": (0.10, 0.25),
        "range": (0.05, 0.50),
        "shape": {},
        "form": "sqrt(J2)_f = 3 alpha (p_r + p_t) ((p + p_t) / (p_r + p_t))**(1 - b), "
                "p_t = c cot(phi) (the apex), p_r = REFERENCE mean stress: a power-law "
                "envelope, secant friction falling with pressure",
        "source": "power-law failure envelopes (de Mello 1977, Geotechnique 27:291; Charles "
                  "& Watts 1980: exponents 1 - b = 0.7-0.95); snow: Scapozza & Bartelt 2003 "
                  "(J. Glaciol. 49:91) found the yield stress nearly independent of "
                  "confinement at 0-40 kPa (VALIDATION C), i.e. strong curvature (b to 0.5)",
    },
    "density_modulus": {
        "effect": "modulus_density_coefficient_m3_kg",
        "effects": (0.009, 0.0149),
        "range": (0.0085, 0.015),
        "shape": {},
        "form": "E = E_0 exp(b (rho_0 - rho_ref)): exponential in the initial density",
        "source": "Scapozza 2004 (ETH Diss. 15357): E = 0.1873 exp(0.0149 rho) MPa "
                  "(16 MPa at 300, 72 MPa at 400 kg/m^3, VALIDATION C); the power laws "
                  "E ~ rho^n, n = 3-5.13, give d ln E / d rho = n / rho = 0.0086-0.0147 "
                  "m^3/kg at 350 kg/m^3",
    },
    "temperature": {
        "effect": "modulus_temperature_coefficient_1_K",
        "effects": (0.03, 0.06),
        "range": (0.02, 0.08),
        "shape": {"strength_to_stiffness_ratio": 0.5},
        "form": "E = E_0 exp(-a (T - T_ref)), c = c_0 exp(-0.5 a (T - T_ref)): stiffness "
                "strongly, strength (cohesion) mildly, both rising as it gets colder",
        "source": "snow stiffness falls steeply towards 0 deg C (Camponovo & Schweizer "
                  "2001, Ann. Glaciol. 32:44; Shapiro et al. 1997, CRREL SR 97-3: about a "
                  "factor 2 over -20 to -2 deg C, a = 0.02-0.08 /K, verify); cohesion "
                  "with temperature (Matsushita et al. 2012, Ann. Glaciol. 53(61)): the "
                  "strength/stiffness ratio 0.5 is an engineering choice",
    },
}

MECHANISM_NAMES = tuple(MECHANISMS)

# ---------------------------------------------------------------------------
# seeds (fixed; distinct across mechanisms)
# ---------------------------------------------------------------------------

#: 12 seeds per mechanism
SEEDS = {name: tuple(range(1000 * (i + 1) + 1, 1000 * (i + 1) + 13))
         for i, name in enumerate(MECHANISM_NAMES)}
#: baseline + noise (no mechanism): 20 for CI, 200 for the slow suite
NULL_SEEDS_CI = tuple(range(90001, 90021))
NULL_SEEDS_SLOW = tuple(range(91001, 91201))
#: baseline with shifted parameters (SHIFTED_RANGES), no mechanism
SHIFTED_SEEDS = tuple(range(95001, 95011))


def cases(ci: bool = True) -> list:
    """The ensemble (mechanism, effect, seed): in CI each seed gets one of the
    effect sizes in turn (12 datasets per mechanism, half at each size); in the
    slow suite every seed gets every size."""
    out = []
    for name in MECHANISM_NAMES:
        effects = MECHANISMS[name]["effects"]
        for j, seed in enumerate(SEEDS[name]):
            chosen = (effects[j % len(effects)],) if ci else effects
            out.extend((name, e, seed) for e in chosen)
    return out

#: the CI configuration of the diagnosis ensemble: lab paths stepped at this
#: strain increment in BOTH the generator and the diagnosis (the same
#: discretisation on both sides keeps the comparison fair; the package default
#: MAX_INCREMENT above is 4x finer and 4x slower)
CI_MAX_INCREMENT = 1.0e-3
