"""Bad-input cases: snow materials, SPH settings and beds, kernels, FE box meshes,
pavement, steady statistics, body views and set_threads (issue 12)."""
from __future__ import annotations

import math

import numpy as np

import snowtire as st
from snowtire import meshing, pavement, stats, views

from .case import Case

nan, inf = float("nan"), float("inf")
SNOW = st.SnowMaterial()
ELASTIC = st.ElasticMaterial(400.0, 2e6, 0.3)
MAT = "snowtire.materials."
SPH = "snowtire.sph."


def _bed(dim: int = 3) -> st.SnowBed:
    return st.SnowBed(dim=dim)


def _pts(n_side: int = 2) -> np.ndarray:
    """n_side^3 points 0.01 m apart."""
    return st.lattice((0, 0, 0), (0.01 * n_side,) * 3, 0.01)


def _exact_fill_then_thin_box():
    """The exact-fill rule: a box that is not a whole number of spacings keeps its
    mass (density x box volume, never rescaled); then a box thinner than one spacing
    on the same bed is refused."""
    bed = _bed()
    lo, hi, sp = (0.0, 0.0, 0.0), (0.104, 0.052, 0.0375), 0.01
    part = bed.add_block(SNOW, lo, hi, sp)
    mass = float(np.sum(bed.assemble()["mass"]))
    volume = 0.104 * 0.052 * 0.0375
    assert math.isclose(mass, SNOW.density * volume, rel_tol=1e-12), (mass, volume)
    assert part.spacings == (0.104 / 10, 0.052 / 5, 0.0375 / 4)
    return bed.add_block(SNOW, (0.2, 0.0, 0.0), (0.3, 0.1, 0.005), sp)


def _huge_block():
    """~1e12 particles: refused at once, before any allocation."""
    return _bed().add_block(SNOW, (0, 0, 0), (1.0, 1.0, 1.0), 1e-4)


def _sim():
    bed = _bed()
    bed.add_block(ELASTIC, (0, 0, 0), (0.03, 0.03, 0.04), 0.01)
    return st.Simulation(bed)


def _slab():
    return pavement.elastic_slab((0, 0, -0.1), (0.1, 0.1, 0.0), pavement.ASPHALT, 0.05, 1)


def _steady(**kw):
    args = dict(mean=1.0, se=0.1, window=(0.0, 1.0), n_batches=4, batch_length=0.25)
    args.update(kw)
    return stats.SteadyMean(**args)


_T = np.linspace(0.1, 1.0, 10)

CASES = [
    # --- materials -------------------------------------------------------------
    Case("SnowMaterial-youngs-modulus-string", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(youngs_modulus="5e6"), ("youngs_modulus", "'5e6'")),
    Case("SnowMaterial-density-nan", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(density=nan), ("density", "nan")),
    Case("SnowMaterial-poisson-ratio-half", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(poisson_ratio=0.5), ("poisson_ratio", "0.5")),
    Case("SnowMaterial-friction-angle-95", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(friction_angle=95), ("friction_angle", "95")),
    Case("SnowMaterial-friction-angle-none", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(friction_angle=None), ("friction_angle", "None")),
    Case("SnowMaterial-cohesion-negative", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(cohesion=-1.0), ("cohesion", "-1.0")),
    Case("SnowMaterial-dilatancy-above-friction", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(dilatancy_angle=30.0), ("dilatancy_angle", "30.0")),
    Case("SnowMaterial-cone-unknown", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(cone="outer"), ("cone", "'outer'")),
    Case("SnowMaterial-cone-list", MAT + "SnowMaterial",
         lambda: st.SnowMaterial(cone=["compression"]), ("cone", "['compression']")),
    Case("SnowMaterial.cone_for-dim-fraction", MAT + "SnowMaterial.cone_for",
         lambda: SNOW.cone_for(2.5), ("dim", "2.5")),
    Case("SnowMaterial.drucker_prager-dim-string", MAT + "SnowMaterial.drucker_prager",
         lambda: SNOW.drucker_prager("3"), ("dim", "'3'")),
    Case("SnowMaterial.model-dim-1", MAT + "SnowMaterial.model",
         lambda: SNOW.model(1), ("dim", "1")),
    Case("ElasticMaterial-youngs-modulus-string", MAT + "ElasticMaterial",
         lambda: st.ElasticMaterial(400.0, "2e6", 0.3), ("youngs_modulus", "'2e6'")),
    Case("ElasticMaterial-density-negative", MAT + "ElasticMaterial",
         lambda: st.ElasticMaterial(-400.0, 2e6, 0.3), ("density", "-400.0")),
    Case("ElasticMaterial-poisson-ratio-inf", MAT + "ElasticMaterial",
         lambda: st.ElasticMaterial(400.0, 2e6, inf), ("poisson_ratio", "inf")),
    Case("ElasticMaterial.model-dim-4", MAT + "ElasticMaterial.model",
         lambda: ELASTIC.model(4), ("dim", "4")),
    # --- SPH settings ----------------------------------------------------------
    Case("SPHSettings-kernel-unknown", SPH + "SPHSettings",
         lambda: st.SPHSettings(kernel="gaussian"), ("kernel", "'gaussian'")),
    Case("SPHSettings-cslh-string", SPH + "SPHSettings",
         lambda: st.SPHSettings(cslh="1.2"), ("cslh", "'1.2'")),
    Case("SPHSettings-cslh-too-small", SPH + "SPHSettings",
         lambda: st.SPHSettings(cslh=0.4), ("cslh", "0.4")),
    Case("SPHSettings-cfl-above-one", SPH + "SPHSettings",
         lambda: st.SPHSettings(cfl=2.0), ("cfl", "2.0")),
    Case("SPHSettings-hmin-above-one", SPH + "SPHSettings",
         lambda: st.SPHSettings(hmin=1.5), ("hmin", "1.5")),
    Case("SPHSettings-resort-interval-fraction", SPH + "SPHSettings",
         lambda: st.SPHSettings(resort_interval=2.5), ("resort_interval", "2.5")),
    Case("SPHSettings-flag-string", SPH + "SPHSettings",
         lambda: st.SPHSettings(variable_h="no"), ("variable_h", "'no'")),
    Case("SPHSettings-flag-int", SPH + "SPHSettings",
         lambda: st.SPHSettings(artificial_stress=1), ("artificial_stress", "1")),
    Case("SPHSettings-skin-nan", SPH + "SPHSettings",
         lambda: st.SPHSettings(neighbour_skin=nan), ("neighbour_skin", "nan")),
    Case("SPHSettings-as-n-negative", SPH + "SPHSettings",
         lambda: st.SPHSettings(as_n=-1), ("as_n", "-1")),
    Case("SPHSettings.artificial_stress_exponent-dim",
         SPH + "SPHSettings.artificial_stress_exponent",
         lambda: st.SPHSettings().artificial_stress_exponent(5), ("dim", "5")),
    Case("SPHSettings.to_params-gravity-shape", SPH + "SPHSettings.to_params",
         lambda: st.SPHSettings().to_params(3, (0.0, -9.81)), ("gravity", "(3,)", "(2,)")),
    # --- the bed -----------------------------------------------------------------
    Case("SnowBed-dim-fraction", SPH + "SnowBed",
         lambda: st.SnowBed(dim=2.5), ("dim", "2.5")),
    Case("SnowBed-settings-dict", SPH + "SnowBed",
         lambda: st.SnowBed(settings={"cslh": 1.2}), ("settings", "{'cslh': 1.2}")),
    Case("SnowBed.add_block-material-string", SPH + "SnowBed.add_block",
         lambda: _bed().add_block("snow", (0, 0, 0), (0.1, 0.1, 0.1), 0.01),
         ("material", "'snow'")),
    Case("SnowBed.add_block-spacing-nan", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), nan), ("spacing", "nan")),
    Case("SnowBed.add_block-spacing-string", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), "0.01"),
         ("spacing", "'0.01'")),
    Case("SnowBed.add_block-huge", SPH + "SnowBed.add_block", _huge_block,
         ("spacing = 0.0001", "1e+12", "GiB", "bytes", "would fit")),
    Case("SnowBed.add_block-lower-four-values", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0, 0), (0.1, 0.1, 0.1), 0.01),
         ("lower", "(0, 0, 0, 0)", "(4,)")),
    Case("SnowBed.add_block-upper-string", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), "0.1,0.1,0.1", 0.01),
         ("upper", "'0.1,0.1,0.1'")),
    Case("SnowBed.add_block-upper-below-lower", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, -0.1, 0.1), 0.01),
         ("upper corner", "-0.1")),
    Case("SnowBed.add_block-exact-fill-thin-box", SPH + "SnowBed.add_block",
         _exact_fill_then_thin_box, ("z extent", "0.005", "thinner than one spacing")),
    Case("SnowBed.add_block-velocity-shape", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01, velocity=(1.0, 0.0)),
         ("velocity", "(3,)", "(2,)")),
    Case("SnowBed.add_block-kinematic-string", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01, kinematic="yes"),
         ("kinematic", "'yes'")),
    Case("SnowBed.add_block-name-number", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01, name=3),
         ("name", "3")),
    Case("SnowBed.add_block-k0-without-gravity", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01, k0=0.5),
         ("k0", "0.5", "geostatic_gravity")),
    Case("SnowBed.add_block-geostatic-outside-cone", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(st.SnowMaterial(cohesion=0.0), (0, 0, 0), (0.1, 0.1, 0.1),
                                  0.01, geostatic_gravity=9.81),
         ("k0 = 0.25", "Drucker-Prager")),
    Case("SnowBed.add_block-gravity-negative", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01,
                                  geostatic_gravity=-9.81), ("geostatic_gravity", "-9.81")),
    Case("SnowBed.add_points-stress-outside-yield-surface", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, [[0.0, 0.0, 0.0]], 0.01,
                                   stress=[[1e6, 1e6, 1e6, 0.0, 0.0, 0.0]]),
         ("stress", "1000000.0", "Drucker-Prager yield surface")),
    Case("SnowBed.add_points-positions-shape", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, np.zeros((4, 2)), 0.01),
         ("positions", "(N, 3)", "(4, 2)")),
    Case("SnowBed.add_points-positions-nan", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, np.where(np.arange(24).reshape(8, 3) == 13, nan,
                                                  _pts()), 0.01),
         ("positions", "nan", "(4, 1)")),
    Case("SnowBed.add_points-material-string", SPH + "SnowBed.add_points",
         lambda: _bed().add_points("snow", _pts(), 0.01), ("material", "'snow'")),
    Case("SnowBed.add_points-stress-rows", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, _pts(), 0.01, stress=np.zeros((7, 6))),
         ("stress", "(8, 6)", "(7, 6)")),
    Case("SnowBed.add_points-velocity-rows", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, _pts(), 0.01, velocity=np.zeros((9, 3))),
         ("velocity", "(8, 3)", "(9, 3)")),
    Case("SnowBed.add_points-2d-z", SPH + "SnowBed.add_points",
         lambda: _bed(2).add_points(SNOW, [[0.0, 0.0, 0.0], [0.01, 0.0, 0.1]], 0.01),
         ("positions", "z = 0.1")),
    Case("SnowBed.add_points-coordinate-huge", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, [[0.0, 0.0, 0.0], [1e300, 0.0, 0.0]], 0.01),
         ("positions", "1e+300")),
    Case("SnowBed.add_points-spacing-huge", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, _pts(), 1e300), ("spacing", "1e+300")),
    Case("SnowBed.add_block-gravity-huge", SPH + "SnowBed.add_block",
         lambda: _bed().add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.01,
                                  geostatic_gravity=1e308), ("geostatic_gravity", "1e+308")),
    Case("SnowBed.add_points-volume-string", SPH + "SnowBed.add_points",
         lambda: _bed().add_points(SNOW, _pts(), 0.01, volume="1e-6"), ("volume", "'1e-6'")),
    # --- lattices and the road bed ----------------------------------------------
    Case("lattice-spacing-string", SPH + "lattice",
         lambda: st.lattice((0, 0, 0), (0.1, 0.1, 0.1), "0.01"), ("spacing", "'0.01'")),
    Case("lattice-huge", SPH + "lattice",
         lambda: st.lattice((0, 0, 0), (1.0, 1.0, 1.0), 1e-5),
         ("spacing = 1e-05", "1e+15", "GiB")),
    Case("lattice-dim-4", SPH + "lattice",
         lambda: st.lattice((0, 0, 0), (0.1, 0.1, 0.1), 0.01, dim=4), ("dim", "4")),
    Case("lattice-2d-corner-four-values", SPH + "lattice",
         lambda: st.lattice((0, 0, 0, 0), (0.1, 0.1), 0.01, dim=2), ("lower", "(4,)")),
    Case("lattice_spacings-spacing-negative", SPH + "lattice_spacings",
         lambda: st.lattice_spacings((0, 0, 0), (0.1, 0.1, 0.1), -0.01), ("spacing", "-0.01")),
    Case("lattice_spacings-upper-nan", SPH + "lattice_spacings",
         lambda: st.lattice_spacings((0, 0, 0), (0.1, nan, 0.1), 0.01), ("upper", "nan")),
    Case("road_bed-length-string", SPH + "road_bed",
         lambda: st.road_bed(SNOW, "0.1", 0.05, 0.0375, 0.007), ("length", "'0.1'")),
    Case("road_bed-lattice-shift-string", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 0.1, 0.05, 0.0375, 0.007, lattice_shift="0.5"),
         ("lattice_shift", "'0.5'")),
    Case("road_bed-huge", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 10.0, 1.0, 0.1, 1e-5), ("spacing = 1e-05", "1e+15", "GiB")),
    Case("road_bed-material-none", SPH + "road_bed",
         lambda: st.road_bed(None, 0.1, 0.05, 0.0375, 0.007), ("material", "None")),
    Case("road_bed-origin-shape", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 0.1, 0.05, 0.0375, 0.007, origin=(0.0, 0.0)),
         ("origin", "(3,)", "(2,)")),
    Case("road_bed-origin-strings", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 0.1, 0.05, 0.0375, 0.007, origin=("0", "0", "0")),
         ("origin", "('0', '0', '0')")),
    Case("road_bed-k0-without-gravity", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 0.1, 0.05, 0.0375, 0.007, gravity=None, k0=0.5),
         ("k0", "0.5", "gravity is None")),
    Case("road_bed-gravity-negative", SPH + "road_bed",
         lambda: st.road_bed(SNOW, 0.1, 0.05, 0.0375, 0.007, gravity=-9.81),
         ("gravity", "-9.81")),
    # --- kernels -----------------------------------------------------------------
    Case("kernel_value-h-negative", SPH + "kernel_value",
         lambda: st.kernel_value([0.0, 0.01], -0.01), ("h", "-0.01")),
    Case("kernel_value-kernel-unknown", SPH + "kernel_value",
         lambda: st.kernel_value([0.0, 0.01], 0.01, "gauss"), ("kernel", "'gauss'")),
    Case("kernel_dwdr-r-nan", SPH + "kernel_dwdr",
         lambda: st.kernel_dwdr([0.0, nan], 0.01), ("r", "nan")),
    Case("kernel_dwdr-dim-1", SPH + "kernel_dwdr",
         lambda: st.kernel_dwdr([0.0, 0.01], 0.01, dim=1), ("dim", "1")),
    Case("kernel_type-not-a-string", SPH + "kernel_type",
         lambda: st.sph.kernel_type(3), ("kernel", "3")),
    Case("nominal_neighbours-cslh-string", SPH + "nominal_neighbours",
         lambda: st.sph.nominal_neighbours("1.2"), ("cslh", "'1.2'")),
    # --- views -------------------------------------------------------------------
    Case("SnowView-body-string", "snowtire.views.SnowView",
         lambda: views.SnowView("body", [0]), ("body", "'body'")),
    Case("SnowView.set_active_window-hi-string", "snowtire.views.SnowView.set_active_window",
         lambda: _sim().snow.set_active_window(0.0, "0.2"), ("hi", "'0.2'")),
    Case("SnowView.by_id-unknown-field", "snowtire.views.SnowView.by_id",
         lambda: _sim().snow.by_id("n"), ("name", "'n'", "positions")),
    Case("FEView-core-none", "snowtire.views.FEView",
         lambda: views.FEView(None), ("core", "None")),
    Case("RigidView-core-string", "snowtire.views.RigidView",
         lambda: views.RigidView("road"), ("core", "'road'")),
    # --- statistics --------------------------------------------------------------
    Case("SteadyMean-mean-string", "snowtire.stats.SteadyMean",
         lambda: _steady(mean="1.0"), ("mean", "'1.0'")),
    Case("SteadyMean-n-batches-fraction", "snowtire.stats.SteadyMean",
         lambda: _steady(n_batches=2.5), ("n_batches", "2.5")),
    Case("differs-b-string", "snowtire.stats.differs",
         lambda: stats.differs(_steady(), "b"), ("b", "'b'")),
    Case("differs-k-nan", "snowtire.stats.differs",
         lambda: stats.differs(_steady(), _steady(), nan), ("k", "nan")),
    Case("batch_means-window-strings", "snowtire.stats.batch_means",
         lambda: stats.batch_means(_T, _T, ("0", "1"), 0.1), ("window", "('0', '1')")),
    Case("batch_means-period-negative", "snowtire.stats.batch_means",
         lambda: stats.batch_means(_T, _T, (0.0, 1.0), -0.1), ("period", "-0.1")),
    Case("batch_means-values-shape", "snowtire.stats.batch_means",
         lambda: stats.batch_means(_T, _T[:3], (0.0, 1.0), 0.1), ("values", "(10,)", "(3,)")),
    Case("batch_means-min-batches-fraction", "snowtire.stats.batch_means",
         lambda: stats.batch_means(_T, _T, (0.0, 1.0), 0.1, min_batches=1.5),
         ("min_batches", "1.5")),
    Case("ratio_means-denominator-shape", "snowtire.stats.ratio_means",
         lambda: stats.ratio_means(_T, _T, _T[:3], (0.0, 1.0), 0.1),
         ("denominator", "(10,)", "(3,)")),
    Case("ratio_means-denominator-zero", "snowtire.stats.ratio_means",
         lambda: stats.ratio_means(_T, _T, 0.0 * _T, (0.0, 1.0), 0.1), ("denominator", "0")),
    Case("ratio_means-numerator-string", "snowtire.stats.ratio_means",
         lambda: stats.ratio_means(_T, "abc", _T, (0.0, 1.0), 0.1), ("numerator", "'abc'")),
    Case("interval_means-integral-shape", "snowtire.stats.interval_means",
         lambda: stats.interval_means(_T, _T[:4]), ("integral", "(10,)", "(4,)")),
    Case("interval_means-elapsed-nan", "snowtire.stats.interval_means",
         lambda: stats.interval_means([0.0, nan, 1.0], [0.0, 1.0, 2.0]), ("elapsed", "nan")),
    # --- FE box meshes and the pavement -----------------------------------------
    Case("box_mesh-divisions-fraction", "snowtire.meshing.box_mesh",
         lambda: meshing.box_mesh((0, 0, 0), (1, 1, 1), (2, 2.5, 2)), ("divisions[1]", "2.5")),
    Case("box_mesh-lower-shape", "snowtire.meshing.box_mesh",
         lambda: meshing.box_mesh((0, 0), (1, 1, 1), (2, 2, 2)), ("lower", "(3,)", "(2,)")),
    Case("box_mesh-huge", "snowtire.meshing.box_mesh",
         lambda: meshing.box_mesh((0, 0, 0), (1, 1, 1), (100000, 100000, 100000)),
         ("divisions", "1e+15", "GiB")),
    Case("box_mesh-axes-ends", "snowtire.meshing.box_mesh",
         lambda: meshing.box_mesh((0, 0, 0), (1, 1, 1), (2, 1, 1),
                                  axes=[[0.0, 0.5, 0.9], [0.0, 1.0], [0.0, 1.0]]),
         ("axes[0]", "0.9")),
    Case("isotropic-E-string", "snowtire.pavement.isotropic",
         lambda: pavement.isotropic("10e9", 0.35, 2350.0, "asphalt"), ("E", "'10e9'")),
    Case("isotropic-nu-half", "snowtire.pavement.isotropic",
         lambda: pavement.isotropic(10e9, 0.5, 2350.0, "asphalt"), ("nu", "0.5")),
    Case("top_surface-segment-size-nan", "snowtire.pavement.top_surface",
         lambda: pavement.top_surface((0, 0, -0.1), (1, 1, 0), nan), ("segment_size", "nan")),
    Case("top_surface-huge", "snowtire.pavement.top_surface",
         lambda: pavement.top_surface((0, 0, -0.1), (1, 1, 0), 1e-6),
         ("segment_size = 1e-06", "1e+12", "GiB")),
    Case("elastic_slab-layers-fraction", "snowtire.pavement.elastic_slab",
         lambda: pavement.elastic_slab((0, 0, -0.1), (1, 1, 0), pavement.ASPHALT, 0.5, 2.5),
         ("layers", "2.5")),
    Case("elastic_slab-material-string", "snowtire.pavement.elastic_slab",
         lambda: pavement.elastic_slab((0, 0, -0.1), (1, 1, 0), "asphalt", 0.5, 1),
         ("material", "'asphalt'")),
    Case("top_faces-body-string", "snowtire.pavement.top_faces",
         lambda: pavement.top_faces("slab", 0.0), ("body", "'slab'")),
    Case("top_faces-z-top-nan", "snowtire.pavement.top_faces",
         lambda: pavement.top_faces(_slab(), nan), ("z_top", "nan")),
    # --- threads -----------------------------------------------------------------
    Case("set_threads-fraction", "snowtire.set_threads",
         lambda: st.set_threads(2.5), ("n", "2.5")),
    Case("set_threads-zero", "snowtire.set_threads",
         lambda: st.set_threads(0), ("n", ">= 1", "0")),
    Case("set_threads-string", "snowtire.set_threads",
         lambda: st.set_threads("4"), ("n", "'4'")),
]
