"""The composable snow model (SnowModel) in SPH beds (issue 11, "Constitutive
models that compose", SPH items):

- SnowModel with every term off runs the Drucker-Prager baseline's arithmetic in
  a bed too (positions, stresses to round-off);
- a model whose moduli vary with the state (density_modulus, temperature) gives
  each particle its own wave modulus: the stable step, the artificial viscosity
  and the divergence check follow it;
- the update context carries the particle's equivalent strain rate
  sqrt(2/3 D':D') and its material's temperature;
- the start checks ask the model (its yield function, at the internal variables
  the body starts with), and a densification cap starts on the cap.
Small 2D beds (a few hundred particles) on one thread.  Budget: ~6 s on 2 cores.
"""
import math

import numpy as np
import pytest

import snowtire as st
from snowtire import _core

pytestmark = pytest.mark.usefixtures("one_thread")

SP = 0.005                       # m, particle spacing of the 2D beds
DENSE = {"density_modulus": {"modulus_density_exponent": 4.0}}
TEMPERATURE = {"temperature": {"modulus_temperature_coefficient_1_K": 0.05,
                               "strength_temperature_coefficient_1_K": 0.05}}
CAP = {"densification": {"max_compaction": 0.3}}


def column(material, extended=None, n=(16, 24), k0=0.5):
    """A 2D column (n[0] x n[1] particles) on a rough floor against a symmetry
    plane at x = 0, free on the right: it slumps (plastic flow) under gravity."""
    bed = st.SnowBed(dim=2, extended=extended)
    bed.add_block(material, (0, 0), (n[0] * SP, n[1] * SP), SP, geostatic_gravity=9.81, k0=k0)
    sim = st.Simulation(bed, gravity=(0, -9.81, 0))
    sim.add_plane((0, 0, 0), (0, 1, 0), friction=0.5)
    sim.add_symmetry_plane((0, 0, 0), (1, 0, 0))
    return sim


def oedometer(material, n=16, extended=None):
    """A 2D block (n x n) in a frictionless container (symmetry planes), pressed by
    a penalty top plane moving down at 0.5 m/s: uniaxial compaction."""
    w = n * SP
    bed = st.SnowBed(dim=2, extended=extended)
    bed.add_block(material, (0, 0), (w, w), SP)
    sim = st.Simulation(bed, gravity=(0, 0, 0))
    sim.add_container((0, 0, 0), (w, w, 0), symmetry=True)
    sim.add_plane((0, w, 0), (0, -1, 0), velocity=(0, -0.5, 0), name="top")
    return sim


def stable_dt_from_moduli(body):
    """cfl min h / (sqrt(M_i / rho_i) + |v_i|), M_i the particles' wave moduli."""
    c = np.sqrt(body.wave_modulus() / body.rho)
    v = np.linalg.norm(body.v[:, :2], axis=1)
    return body.params.cfl * float(np.min(body.h / (c + v)))


def equivalent_rate(L):
    """sqrt(2/3 D':D') (1/s) of (N, 9) velocity gradients."""
    L = L.reshape(-1, 3, 3)
    D = 0.5 * (L + L.transpose(0, 2, 1))
    Dd = D - np.trace(D, axis1=1, axis2=2)[:, None, None] * np.eye(3) / 3.0
    return np.sqrt(2.0 / 3.0 * np.einsum("nij,nij->n", Dd, Dd))


# ---------------------------------------------------------------- a. round-off
def test_snow_model_with_every_term_off_is_the_baseline_in_a_bed():
    """A cohesionless column slumping for 1500 steps (384 particles yield):
    SnowModel with every term off (SnowBed(extended=True)) reproduces the
    Drucker-Prager bed to round-off (measured: positions 1e-16, stresses 4e-15,
    relative)."""
    snow = st.SnowMaterial(cohesion=0.0, friction_angle=30.0, dilatancy_angle=5.0)
    a, b = column(snow), column(snow, extended=True)
    assert a.body.n_internal == 0 and b.body.n_internal == 2     # DruckerPrager / SnowModel
    assert not b.body.state_dependent_moduli
    a.advance(steps=1500)
    b.advance(steps=1500)
    assert a.time == b.time                                      # the same steps
    assert np.count_nonzero(a.body.eps_p) > 100                  # it did flow plastically
    for name in ("positions", "stress", "velocities"):
        x, y = getattr(a.snow, name), getattr(b.snow, name)
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(x)), name
    np.testing.assert_allclose(b.body.eps_p, a.body.eps_p, rtol=0, atol=1e-12)
    assert b.body.plastic_dissipation() == pytest.approx(a.body.plastic_dissipation(), rel=1e-12)


# ------------------------------------------------- b. per-particle wave modulus
def test_density_stiffened_snow_steps_with_its_wave_modulus():
    """E = E_0 (rho / 350)^4 under uniaxial compaction: every particle's wave
    modulus is the model's at its density, the stable step is
    cfl min h / (c_i + |v_i|) with c_i from it and falls as the snow densifies,
    and the run stays finite.  Cost: the step count for the same simulated time
    rises by the figure printed (measured 1.195: 2528 steps against 2116 for
    the top pressed down 12.5 % of the height, mean density 396, largest
    433 kg/m^3; dt 9.5 -> 6.2 us; wall force 1.32x the baseline's)."""
    base = oedometer(st.SnowMaterial())
    dense_mat = st.SnowMaterial(mechanisms=DENSE)
    dense = oedometer(dense_mat)
    body = dense.body
    assert body.state_dependent_moduli and not base.body.state_dependent_moduli
    dt0 = body.stable_dt()
    assert dt0 == pytest.approx(base.body.stable_dt(), rel=1e-12)   # rho_0 = rho_ref
    t_end = 0.02
    n_base, n_dense = base.advance(t_end), dense.advance(t_end)
    rho = body.rho
    assert rho.max() > 1.15 * 350.0                                 # it compacted
    model = dense_mat.model(2)
    for i in (int(np.argmin(rho)), int(np.argmax(rho))):
        assert body.wave_modulus()[i] == pytest.approx(
            model.wave_modulus(body.internal[i], float(rho[i])), rel=1e-14)
    M_ref = st.SnowMaterial().bulk_modulus + 4 * st.SnowMaterial().shear_modulus / 3
    np.testing.assert_allclose(body.wave_modulus(), M_ref * (rho / 350.0) ** 4, rtol=1e-12)
    np.testing.assert_allclose(base.body.wave_modulus(), M_ref, rtol=0)
    dt1 = body.stable_dt()
    assert dt1 == pytest.approx(stable_dt_from_moduli(body), rel=1e-12)
    assert dt1 < 0.8 * dt0 and dt1 < 0.8 * base.body.stable_dt()
    assert np.all(np.isfinite(dense.snow.stress)) and np.all(np.isfinite(dense.snow.positions))
    assert dense.walls["top"].force[1] > base.walls["top"].force[1]   # stiffer snow
    ratio = n_dense / n_base
    print(f"\ndensity_modulus n = 4, mean density 350 -> {rho.mean():.0f} kg/m^3 in {t_end} s: "
          f"{n_dense} steps vs {n_base} (baseline), ratio {ratio:.3f}; dt {dt0:.3e} -> "
          f"{dt1:.3e} s")
    assert 1.02 < ratio < 1.6


# ------------------------------------------------------ c. the update context
def test_temperature_reaches_the_model_colder_is_stiffer_and_stronger():
    """Temperature term on: the bed at -14 deg C (E x 1.3) is stiffer than the
    one at -2 deg C (E x 0.7): its start step is smaller by sqrt(0.7 / 1.3)
    exactly and its wall force larger (measured 1.84x); with the term off
    (SnowModel, every term off) the temperature changes nothing, bit for bit."""
    def run(temp, mech):
        sim = oedometer(st.SnowMaterial(mechanisms=mech, temperature=temp), n=12, extended=True)
        dt0 = sim.body.stable_dt()
        assert sim.body.material_temperature(0) == temp
        sim.advance(0.005)
        return sim, dt0
    (cold, dt_cold), (warm, dt_warm) = run(-14.0, TEMPERATURE), run(-2.0, TEMPERATURE)
    assert dt_cold / dt_warm == pytest.approx(math.sqrt(0.7 / 1.3), rel=1e-12)
    f_cold, f_warm = cold.walls["top"].force[1], warm.walls["top"].force[1]
    assert f_cold > 1.2 * f_warm > 0.0
    (c_off, _), (w_off, _) = run(-14.0, {}), run(-2.0, {})
    np.testing.assert_array_equal(c_off.snow.stress, w_off.snow.stress)
    np.testing.assert_array_equal(c_off.snow.positions, w_off.snow.positions)
    # the stronger (colder) cohesion: the yield function at the same stress
    model = st.SnowMaterial(mechanisms=TEMPERATURE).model(2)
    s = np.array([-2e3, -2e3, -2e3, 1e3, 0.0, 0.0])
    assert model.yield_function(s, temperature=-14.0) < model.yield_function(s, temperature=-2.0)


def test_strain_rate_reaches_the_model():
    """Rate term on (m = 0.1): the particles that yielded in the last step sit on
    the cone of *their own* equivalent strain rate sqrt(2/3 D':D'), D the rate of
    deformation of that update (body.L), to round-off (measured |f| <= 5e-16 of
    the stress scale, 156 particles, rates 0.003-0.7 1/s), and off the reference
    cone (median f 0.11 of it); the faster-than-reference column is stronger: it
    dissipates less (measured 0.84x the baseline's plastic work)."""
    mat = st.SnowMaterial(cohesion=0.0, friction_angle=30.0, dilatancy_angle=5.0,
                          mechanisms={"rate_dependence": {"rate_coefficient": 0.1}})
    sim = column(mat, n=(12, 16))
    sim.advance(steps=499)
    eps0 = sim.body.eps_p.copy()
    sim.advance(steps=1)
    b = sim.body
    plastic = b.eps_p > eps0
    assert plastic.sum() > 20
    rate = equivalent_rate(b.L)[plastic]
    assert np.all(rate > 1e-4)                         # faster than the reference rate
    model = mat.model(2)
    s, q, rho = b.sigma[plastic], b.internal[plastic], b.rho[plastic]
    f_own = np.array([model.yield_function(s[i], q[i], float(rho[i]), math.nan, float(rate[i]))
                      for i in range(len(s))])
    f_ref = np.array([model.yield_function(s[i], q[i], float(rho[i])) for i in range(len(s))])
    scale = np.abs(s[:, :3]).sum(axis=1) + 1.0
    assert np.all(np.abs(f_own) <= 1e-9 * scale)
    assert np.median(f_ref / scale) > 1e-3             # outside the reference cone
    base = column(st.SnowMaterial(cohesion=0.0, friction_angle=30.0, dilatancy_angle=5.0),
                  n=(12, 16))
    base.advance(steps=500)
    assert b.plastic_dissipation() < base.body.plastic_dissipation()


# ------------------------------------------------- d. start checks and the cap
def test_geostatic_check_asks_the_model():
    """The geostatic check refuses a start outside the surface (DP and SnowModel,
    naming k0 and f) and asks the model: a curved envelope, stronger at low
    pressure, admits the cohesionless elastic-K0 start the straight cone refuses."""
    loose = st.SnowMaterial(cohesion=0.0)
    with pytest.raises(st.InputError, match=r"k0 = 0.25 .*outside the Drucker-Prager cone.*"
                                            r"every depth.*f = .*Pa.*0\.6254"):
        st.SnowBed(dim=3).add_block(loose, (0, 0, 0), (0.1, 0.1, 0.1), 0.01,
                                    geostatic_gravity=9.81)
    capped = st.SnowMaterial(cohesion=0.0, mechanisms=CAP)
    with pytest.raises(st.InputError, match=r"k0 = 0.25 .*outside the yield surface of the snow"
                                            r" model.*densification.*every depth.*f = "):
        st.SnowBed(dim=3).add_block(capped, (0, 0, 0), (0.1, 0.1, 0.1), 0.01,
                                    geostatic_gravity=9.81)
    weak = st.SnowMaterial(cohesion=100.0, mechanisms=CAP)
    with pytest.raises(st.InputError, match=r"below a depth of 0\.192 m"):   # as DP's onset
        st.SnowBed(dim=3).add_block(weak, (0, 0, 0), (0.1, 0.1, 1.0), 0.02,
                                    geostatic_gravity=9.81)
    curved = st.SnowMaterial(cohesion=0.0,
                             mechanisms={"curved_envelope": {"envelope_curvature": 0.6}})
    st.SnowBed(dim=3).add_block(curved, (0, 0, 0), (0.1, 0.1, 0.1), 0.01,
                                geostatic_gravity=9.81)
    # add_points: a tensile stress is refused, with f and the stress in the message
    with pytest.raises(st.InputError, match=r"stress of particle 0 = \(1000000.0, .*snow model"
                                            r".*f = "):
        st.SnowBed(dim=3).add_points(capped, [[0.0, 0.0, 0.0]], 0.01,
                                     stress=[1e6, 1e6, 1e6, 0, 0, 0])
    st.SnowBed(dim=3).add_points(capped, [[0.0, 0.0, 0.0]], 0.01,
                                 stress=[-5e3, -5e3, -5e3, 0, 0, 0])       # on the cap


def test_geostatic_bed_with_a_cap_starts_on_the_cap():
    """Densification cap on: a geostatic bed is accepted, each particle starts
    with e_c = lambda p0 / (p0 + p_y), so p_c(e_c) = p0, and its first steps keep
    the pressure (measured: -5.7..+0.3 % after 21 steps, against the baseline's
    settling wobble of -4.5..+5.6 %; e_c grows by 0.9 %); started at e_c = 0
    instead, its first update crushes it (p -> 0.035 p0)."""
    mat = st.SnowMaterial(mechanisms=CAP)
    model = mat.model(2)

    def bed():
        b = st.SnowBed(dim=2)
        b.add_block(mat, (0, 0), (8 * SP, 16 * SP), SP, geostatic_gravity=9.81, k0=0.3)
        sim = st.Simulation(b, gravity=(0, -9.81, 0))
        sim.add_container((0, 0, 0), (8 * SP, 16 * SP, 0), symmetry=True)
        return sim
    sim = bed()
    b = sim.body
    p0 = -b.sigma[:, :3].sum(axis=1) / 3.0
    e0 = b.internal[:, 1].copy()
    assert p0.min() > 0.0
    lam, py = 0.3, 30.0e3
    np.testing.assert_allclose(e0, lam * p0 / (p0 + py), rtol=1e-14)
    pc = np.array([model.cap_pressure(e) for e in e0])
    np.testing.assert_allclose(pc, p0, rtol=1e-12)
    assert np.all(pc >= p0)                                      # on the cap, not outside
    np.testing.assert_allclose(_core.initial_internal(model, b.sigma)[:, 1], e0, rtol=0)
    sim.advance(steps=21)
    order = np.argsort(b.id)                                     # storage is re-sorted
    p1 = (-b.sigma[:, :3].sum(axis=1) / 3.0)[order]
    deep = p0 > 0.5 * p0.max()
    assert np.all(np.abs(p1[deep] / p0[deep] - 1.0) < 0.08)
    assert np.all(b.internal[order, 1] <= 1.02 * e0)
    crushed = bed()
    crushed.body.internal[:, 1] = 0.0                            # the start off the cap
    crushed.advance(steps=2)                                     # the first update
    pz = -crushed.body.sigma[:, :3].sum(axis=1) / 3.0
    assert np.max(pz[np.argsort(crushed.body.id)][deep] / p0[deep]) < 0.2


def test_bed_model_choice_and_temperature_plumbing():
    """SnowBed.extended picks the model (a flag: True/False/None only; False is
    refused for a material with a mechanism on), and each material's temperature
    (None -> NaN) reaches the body."""
    with pytest.raises(st.InputError, match="extended"):
        st.SnowBed(dim=2, extended="yes")
    plain = st.SnowBed(dim=2, extended=False)
    plain.add_block(st.SnowMaterial(mechanisms=DENSE), (0, 0), (0.02, 0.02), SP)
    with pytest.raises(st.InputError, match=r"extended=False.*density_modulus"):
        st.Simulation(plain)
    bed = st.SnowBed(dim=2)
    bed.add_block(st.SnowMaterial(temperature=-5.0, mechanisms=TEMPERATURE), (0, 0),
                  (0.02, 0.02), SP)
    bed.add_block(st.SnowMaterial(), (0.03, 0), (0.05, 0.02), SP)
    bed.add_block(st.ElasticMaterial(400.0, 1e6, 0.25), (0.06, 0), (0.08, 0.02), SP)
    body = st.Simulation(bed).body
    assert body.material_temperature(0) == -5.0
    assert math.isnan(body.material_temperature(1)) and math.isnan(body.material_temperature(2))
    assert body.state_dependent_moduli
    m = body.wave_modulus()
    mat0 = st.SnowMaterial()
    M0 = mat0.bulk_modulus + 4 * mat0.shear_modulus / 3
    assert m[body.material == 0] == pytest.approx(M0 * (1 - 0.05 * (-5.0 + 8.0)), rel=1e-14)
    assert np.all(m[body.material == 1] == M0)
    body.set_material_temperature(0, -8.0)                    # the reference: no effect
    assert body.wave_modulus()[body.material == 0] == pytest.approx(M0, rel=1e-14)
    with pytest.raises(ValueError, match="temperature"):
        body.set_material_temperature(0, math.inf)
