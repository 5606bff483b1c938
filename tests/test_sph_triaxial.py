"""The paper's triaxial calibration test (section 3.2) as an SPH specimen (issue 11).

* The SPH body's external-force facility (SPHBody.set_external_force): a = f/m
  on free particles, its work equals the kinetic energy it gives, the rows
  travel with their particles through the storage re-sorting, bad shapes and
  non-finite values are refused.
* CI (coarse 6 mm spacing: 2 rings x 21 layers, 63 particles in the quarter,
  ~0.5 s a run on one core): after consolidation the specimen carries the
  confining pressure (middle-third radial and axial stress, bottom reaction;
  measured within 0.3 %, asserted 2 %), the consolidation volume change is p/K
  (-1.3 %), the drained elastic slope dq/de_a is E (measured +0.7 %, asserted
  within the issue's 15 %), q reaches the Mohr-Coulomb failure deviator of
  VALIDATION A2's formula (measured +0.3-0.5 %, asserted 3 %), the quarter
  model matches the whole cylinder, and the lumped area-share confinement
  misses p by > 10 % at this spacing (measured 21.5 kPa for 30 kPa: why the
  kernel-consistent pressure boundary is the default).
* slow (3 mm, the paper's specimen: 5 rings x 42 layers, 3192 particles,
  798 simulated; ~27 s a run at 1/s on one core): VALIDATION A2's snow
  (phi 20.7 deg, c 6 kPa) at sigma_3 = 20 and 40 kPa against the
  material-point curve (measured: q within 0.5 % at 2 and 5 %, 1.2 % at 1 %
  near the 40 kPa yield knee; slope -0.3 / -0.2 %) and A2's closed-form q_f
  (+0.3 to +0.6 %); the loading-rate check (1/s against 2/s: +0.3 / -0.0 /
  +0.0 % at 1 / 2 / 5 %).  Together ~100 s.

Tolerances (the physics): with lubricated platens the specimen deforms
homogeneously, so the continuum answer *is* the material-point curve; what
is left is discretisation (kernel sums at the free surfaces, corrected to
first order by the kernel-gradient correction), the platen's penalty
compliance (~1 % of the strain), inertia (kinetic / internal energy < 1 %)
and the record noise.  A2 itself gives ~2 % for an SPH specimen; the CI
elastic slope keeps the issue's 15 % because the 6 mm specimen is 2 particles
wide (measured +0.7 %); the slow test asserts 3 % on q over 1-5 % (measured
<= 1.2 %), 3 % on the peak and 5 % on the slope (measured < 0.6 %), the
brief's 10-15 % being far wider than what a homogeneous specimen needs.
Without the kernel-gradient correction (standard SPH) the same 3 mm specimen
is 20 % too soft and 10 % too weak, and would fail these tolerances.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import snowtire as st
from snowtire.calibration.sph_triaxial import (
    PAPER_DIAMETER,
    PAPER_HEIGHT,
    loading_rate_check,
    run_sph_triaxial,
)
from snowtire.material_point import triaxial

P = 30e3
CI_SPACING = 0.006


def _q_failure(phi_deg: float, c: float, s3: float) -> float:
    """VALIDATION A2: q_f = sigma_1f - sigma_3 with the outer (compression) cone."""
    s = math.sin(math.radians(phi_deg))
    return s3 * (1 + s) / (1 - s) + 2 * c * math.cos(math.radians(phi_deg)) / (1 - s) - s3


@pytest.fixture(autouse=True)
def _one_thread():
    st.set_threads(1)
    yield


# ---------------------------------------------------------- external force
def _free_particles(n=4, gap=0.05, spacing=0.01):
    """n particles far apart (no neighbours: one part each, h = 1.2 spacing), gravity
    off; storage re-sorted at every pair-list rebuild."""
    bed = st.SnowBed(dim=3, settings=st.SPHSettings(resort_interval=1, neighbour_skin=0.01))
    mat = st.ElasticMaterial(1000.0, 1e5, 0.3)
    for i in range(n):
        bed.add_points(mat, [[(n - 1 - i) * gap, 0.0, 0.0]], spacing)
    return st.Simulation(bed, gravity=(0.0, 0.0, 0.0))


def test_external_force_accelerates_and_its_work_is_the_kinetic_energy():
    sim = _free_particles()
    b = sim.body
    m = np.asarray(b.mass).copy()
    f = np.zeros((b.n, 3))
    f[:, 2] = 1e-3 * (1 + np.arange(b.n))           # different per particle
    f[:, 1] = -2e-3
    assert b.external_force is None
    b.set_external_force(f)
    t = 0.02
    sim.advance(t)
    tt = sim.time
    v = np.asarray(b.v)
    order = np.argsort(np.asarray(b.id))
    # every free particle: v = (f / m) t_v, one t_v for all (the leapfrog velocity
    # lags the clock by up to a step)
    acc = f / m[:, None]
    tv = v[order][:, 1:] / acc[:, 1:]
    np.testing.assert_allclose(tv, tv[0, 0], rtol=1e-9)
    assert tt - sim.stable_dt() * 1.01 <= tv[0, 0] <= tt
    np.testing.assert_array_equal(v[:, 0], 0.0)
    ke = 0.5 * float(np.sum(m * np.sum(v**2, axis=1)))
    # trapezoidal work at the force instants: exact for constant forces up to the
    # half step between v^(n-1/2) and v^n
    assert b.external_work() == pytest.approx(ke, rel=2e-2)
    np.testing.assert_array_equal(b.external_force[order], f)
    b.clear_external_force()
    v0 = np.array(b.v)
    sim.advance(steps=20)
    np.testing.assert_allclose(np.asarray(b.v), v0, rtol=0, atol=1e-15)


def test_external_force_travels_with_its_particle_through_resorting():
    sim = _free_particles(n=6)
    b = sim.body
    f = np.zeros((b.n, 3))
    ids = np.asarray(b.id)
    k = int(np.flatnonzero(ids == 2)[0])
    f[k, 0] = -5e-3                                 # particle 2 moves towards 1 and 0
    b.set_external_force(f)
    # the particles were built in reverse x order: the first re-sort (by cell)
    # moves every row
    sim.advance(0.05)
    assert b.n_list_rebuilds > 1
    ids = np.asarray(b.id)
    moved = np.linalg.norm(np.asarray(b.v), axis=1) > 0
    assert set(ids[moved].tolist()) == {2}
    ef = b.external_force
    np.testing.assert_array_equal(ef[ids == 2][0], [-5e-3, 0.0, 0.0])
    assert np.all(ef[ids != 2] == 0.0)


def test_external_force_bad_shape_and_values_are_refused():
    sim = _free_particles()
    b = sim.body
    with pytest.raises(ValueError, match=r"shape \(4, 3\)"):
        b.set_external_force(np.zeros((3, 3)))
    f = np.zeros((4, 3))
    f[1, 2] = np.nan
    with pytest.raises(ValueError, match="finite"):
        b.set_external_force(f)


# ---------------------------------------------------------------- CI specimen
@pytest.fixture(scope="module")
def ci_run():
    st.set_threads(1)
    return run_sph_triaxial(st.SnowMaterial(), P, 0.012, spacing=CI_SPACING)


def test_ci_specimen_layout(ci_run):
    r = ci_run
    info = r.info
    assert (info["rings"], info["layers"], info["model_particles"]) == (2, 21, 63)
    assert r.diameter == PAPER_DIAMETER and r.height == PAPER_HEIGHT
    mat = st.SnowMaterial()
    # exact mass: the polar lattice fills the cylinder
    assert info["mass_kg"] == pytest.approx(mat.density * math.pi * 0.25 * PAPER_DIAMETER**2
                                            * PAPER_HEIGHT, rel=1e-12)


def test_ci_consolidation_reaches_the_confining_pressure(ci_run):
    c = ci_run.consolidation
    mat = st.SnowMaterial()
    assert c["lateral_stress_Pa"] == pytest.approx(P, rel=0.02)
    assert c["middle_axial_stress_Pa"] == pytest.approx(P, rel=0.02)
    assert c["bottom_axial_stress_Pa"] == pytest.approx(P, rel=0.02)
    # isotropic elastic compression: e_v = p / K (the cone's inside)
    assert c["volumetric_strain"] == pytest.approx(P / mat.bulk_modulus, rel=0.05)
    assert c["kinetic_energy_J"] < 1e-5 * ci_run.internal_energy[0]   # damped hold
    # the confinement holds during shearing
    np.testing.assert_allclose(ci_run.lateral_stress, P, rtol=0.02)


def test_ci_elastic_slope_is_youngs_modulus(ci_run):
    E = st.SnowMaterial().youngs_modulus
    # drained triaxial, elastic range (the default snow yields at q_f / E = 0.81 %)
    assert ci_run.slope((0.001, 0.006)) == pytest.approx(E, rel=0.15)


def test_ci_failure_deviator_and_inertia(ci_run):
    mat = st.SnowMaterial()
    qf = _q_failure(mat.friction_angle, mat.cohesion, P)
    q = ci_run.deviator_at(np.array([0.011, 0.012]), window=0.001)
    np.testing.assert_allclose(q, qf, rtol=0.03)
    # the two platens agree (quasi-static) and the kinetic energy is small
    sel = ci_run.axial_strain > 0.009                # past the yield transient
    np.testing.assert_allclose(ci_run.bottom_axial_stress[sel] - P, ci_run.deviator[sel],
                               rtol=0.05)
    assert ci_run.info["max_kinetic_ratio"] < 0.02
    mp = triaxial(mat, P, 0.012, 240)
    cmp = ci_run.compare(mp, (0.004, 0.01), slope_range=(0.001, 0.006))
    assert np.all(np.abs(cmp["q_rel_diff"]) < 0.10)
    assert abs(cmp["peak_rel_diff"]) < 0.03


def test_ci_quarter_matches_whole_cylinder(ci_run):
    whole = run_sph_triaxial(st.SnowMaterial(), P, 0.012, spacing=CI_SPACING, quarter=False)
    assert whole.info["model_particles"] == 4 * ci_run.info["model_particles"]
    e = np.array([0.004, 0.006, 0.011])
    np.testing.assert_allclose(whole.deviator_at(e, 0.001), ci_run.deviator_at(e, 0.001),
                               rtol=0.05)
    assert whole.consolidation["lateral_stress_Pa"] == pytest.approx(P, rel=0.02)


def test_ci_lumped_confinement_misses_the_pressure():
    """The area-share (lumped) pressure on the outer layer is the textbook
    boundary, but at 2 particles across the radius the SPH kernel sums at the
    free surface do not turn it into the stress p inside: measured 21.5 kPa
    against 30 kPa with the kernel correction (38 kPa without).  The default
    kernel-consistent boundary gives p to 0.01 %."""
    r = run_sph_triaxial(st.SnowMaterial(), P, 0.002, spacing=CI_SPACING, confinement="lumped")
    assert abs(r.consolidation["lateral_stress_Pa"] / P - 1.0) > 0.10


# ------------------------------------------------------------ slow: 3 mm
A2 = st.SnowMaterial(friction_angle=20.7, cohesion=6e3)     # VALIDATION A2 / B2 "Sweden"


@pytest.mark.slow
@pytest.mark.parametrize("s3", [20e3, 40e3])
def test_paper_specimen_matches_material_point(s3):
    r = run_sph_triaxial(A2, s3, 0.05, spacing=0.003)
    mp = triaxial(A2, s3, 0.05, 500)
    c = r.compare(mp, (0.01, 0.02, 0.05))
    print(f"\nsigma_3 {s3 / 1e3:.0f} kPa: q_sph {np.round(c['q_sph'] / 1e3, 3)} kPa, q_mp "
          f"{np.round(c['q_mp'] / 1e3, 3)} kPa, rel {np.round(c['q_rel_diff'], 4)}, peak "
          f"{c['peak_rel_diff']:+.4f}, slope {c['slope_rel_diff']:+.4f}, "
          f"max |rel| 1-5 % {c['max_rel_diff_1_5']:.4f}, wall {r.info['wall_time_s']:.1f} s")
    assert c["max_rel_diff_1_5"] < 0.03
    assert abs(c["peak_rel_diff"]) < 0.03
    assert abs(c["slope_rel_diff"]) < 0.05
    # VALIDATION A2: q_f 39.232 kPa at 20 kPa, 61.101 kPa at 40 kPa; ~2 % for SPH
    qf = {20e3: 39.232e3, 40e3: 61.101e3}[s3]
    assert _q_failure(20.7, 6e3, s3) == pytest.approx(qf, rel=1e-4)
    np.testing.assert_allclose(r.deviator_at([0.02, 0.05], 0.002), qf, rtol=0.02)
    # confinement and volume: p held, e_v (cell volume) as the material point
    np.testing.assert_allclose(r.lateral_stress, s3, rtol=0.02)
    np.testing.assert_allclose(c["ev_sph"], c["ev_mp"], rtol=0.1, atol=2e-4)
    assert r.info["max_kinetic_ratio"] < 0.01


@pytest.mark.slow
def test_loading_rate_check():
    out = loading_rate_check(st.SnowMaterial(), P, 0.05, strain_rates=(1.0, 2.0),
                             strains=(0.01, 0.02, 0.05), spacing=0.003)
    print(f"\nrate check 1/s vs 2/s: q {np.round(out['q_slow'] / 1e3, 3)} / "
          f"{np.round(out['q_fast'] / 1e3, 3)} kPa, rel {np.round(out['rel_diff'], 4)}, "
          f"wall {out['wall_time_s']:.1f} s")
    assert out["max_abs_rel_diff"] < 0.03
    for r in out["results"]:
        assert r.info["max_kinetic_ratio"] < 0.02
