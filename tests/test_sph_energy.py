"""SPH energy terms (docs/theory.md, "SPH energy terms"): kinetic energy at the
force instant, elastic energy, plastic and viscous dissipation, gravity work.
Without walls or contacts they must balance:
    E_kin(t^n) + E_el + W_p + W_av - W_g = E_kin(0)  (+ the scheme's own error).
Budget: < 10 s on 2 cores."""
import numpy as np
import pytest

import snowtire as st

pytestmark = pytest.mark.usefixtures("one_thread")

ELASTIC = st.ElasticMaterial(400.0, 2e6, 0.25)


def terms(b):
    return dict(ek=b.kinetic_energy_at_forces(), el=b.elastic_energy(),
                wp=b.plastic_dissipation(), wav=b.viscous_dissipation(), wg=b.gravity_work())


def balance(t):
    return t["ek"] + t["el"] + t["wp"] + t["wav"] - t["wg"]


def stored_energy(body, material):
    """sum V (s:s / (4G) + I1^2 / (18K)): the elastic energy of the present
    stresses, from the state alone (the body starts unstressed)."""
    s = body.sigma
    i1 = s[:, :3].sum(1)
    dev = s[:, :3] - i1[:, None] / 3.0
    ss = (dev**2).sum(1) + 2.0 * (s[:, 3:] ** 2).sum(1)
    vol = body.mass / body.rho
    return float((vol * (ss / (4.0 * material.shear_modulus)
                         + i1**2 / (18.0 * material.bulk_modulus))).sum())


def test_free_fall_kinetic_energy_is_gravity_work():
    """A block falling freely: no strain, no dissipation; the kinetic energy at
    the force instant t^n is the gravity work, and both are M (g t^n)^2 / 2."""
    bed = st.SnowBed(dim=3)
    bed.add_block(st.SnowMaterial(), (0, 0, 0), (0.06, 0.06, 0.06), 0.01)
    sim = st.Simulation(bed, gravity=(0, 0, -9.81))
    b = sim.body
    sim.advance(0.02)
    t = terms(b)
    assert t["ek"] > 0.0
    assert t["wg"] == pytest.approx(t["ek"], rel=1e-6)          # measured 2e-15
    tn = sim.time - sim.stepper.dt_last
    assert t["ek"] == pytest.approx(0.5 * b.mass.sum() * (9.81 * tn) ** 2, rel=1e-9)
    assert t["el"] == 0.0 and t["wp"] == 0.0 and t["wav"] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_elastic_block_exchanges_kinetic_and_strain_energy(dim):
    """An elastic block without viscosity, released with a velocity field that
    stretches it along x and compresses it across: over about six periods of
    its lowest longitudinal mode (T = 2 L / c) E_kin + E_el stays at the initial
    kinetic energy (measured: max deviation 8.8e-4 in 3D, 1.8e-4 in 2D), E_el
    is the strain energy of the stresses, and nothing is dissipated."""
    n, sp = (10, 0.01) if dim == 3 else (24, 0.005)
    bed = st.SnowBed(dim=dim, settings=st.SPHSettings(av_alpha=0.0))
    bed.add_block(ELASTIC, (0,) * dim, (n * sp,) * dim, sp)
    sim = st.Simulation(bed, gravity=(0, 0, 0))
    b = sim.body
    x = sim.snow.positions
    shape = np.array([1.0, -0.5, 0.3])[:dim]
    sim.snow.velocities[:, :dim] = 2.0 * (x[:, :dim] - x[:, :dim].mean(0)) * shape
    e0 = b.kinetic_energy()
    period = 2.0 * n * sp / ELASTIC.p_wave_speed()
    dev, el_max = [], 0.0
    for _ in range(60):
        sim.advance(period / 10)
        t = terms(b)
        dev.append(abs(balance(t) - e0) / e0)
        el_max = max(el_max, t["el"])
        assert t["wp"] == 0.0 and t["wav"] == 0.0
    assert max(dev) < 5e-3
    assert el_max > 0.5 * e0                     # the energy really goes to and fro
    assert b.elastic_energy() == pytest.approx(stored_energy(b, ELASTIC), abs=2e-3 * e0)


def collide(snow, half=False, dt_scale=1.0, duration=5e-3, samples=20, **settings):
    """Two 7^3 snow blocks meeting at 2 m/s each along x, in gravity, no walls;
    half=True: one block against a symmetry plane at the mid-gap (the same
    problem by symmetry).  Returns the body, E_kin(0) and sampled terms."""
    sp, n = 0.01, 7
    side, gap = n * sp, 1.5 * sp                  # centre gap 2.5 sp > support 2.4 sp
    bed = st.SnowBed(dim=3, settings=st.SPHSettings(**settings))
    bed.add_block(snow, (0, 0, 0), (side, side, side), sp)
    if not half:
        bed.add_block(snow, (side + gap, 0, 0), (2 * side + gap, side, side), sp)
    sim = st.Simulation(bed, gravity=(0, 0, -9.81), dt_scale=dt_scale)
    mid = side + 0.5 * gap
    if half:
        sim.add_symmetry_plane((mid, 0, 0), (-1, 0, 0))
    x = sim.snow.positions
    sim.snow.velocities[:, 0] = np.where(x[:, 0] < mid, 2.0, -2.0)
    e0 = sim.body.kinetic_energy()
    hist = []
    for _ in range(samples):
        sim.advance(duration / samples)
        hist.append(terms(sim.body))
    return sim.body, e0, hist


@pytest.fixture(scope="module")
def collision(one_thread):
    return collide(st.SnowMaterial())


def test_snow_collision_dissipates_and_balances(collision):
    """Drucker-Prager blocks crushing each other: plastic and viscous
    dissipation grow monotonically and the balance closes to 1 % of the
    initial kinetic energy (measured: max 2.7e-3; it is the scheme's own energy
    error, see the convergence test below)."""
    b, e0, hist = collision
    wp = np.array([t["wp"] for t in hist])
    wav = np.array([t["wav"] for t in hist])
    assert np.all(np.diff(wp) >= 0.0) and np.all(np.diff(wav) >= 0.0)
    assert wav[0] >= 0.0
    assert wp[-1] > 0.3 * e0 and wav[-1] > 0.1 * e0   # measured 0.44 and 0.18
    assert b.eps_p.max() > 0.05
    assert hist[-1]["ek"] < 0.5 * e0                  # the impact took the energy
    res = np.array([balance(t) - e0 for t in hist]) / e0
    assert np.abs(res).max() < 1e-2
    assert hist[-1]["wg"] > 0.0                       # the blocks fall meanwhile
    # the split stored / dissipated: E_el is the energy of the stresses to
    # within 1 % of W_p (measured 0.6 %, halving with the step: the return
    # mapping's sigma_new in W_p, first order)
    assert abs(b.elastic_energy() - stored_energy(b, st.SnowMaterial())) < 1e-2 * wp[-1]


def test_per_particle_plastic_work_sums_to_the_plastic_dissipation(collision):
    """Each particle's plastic work (SnowView.plastic_work, the drive's
    plastic-work map reads it) is its share of W_p: the shares sum to W_p to
    round-off, none is negative, and only particles that yielded carry one
    (a particle with no plastic strain did no plastic work)."""
    b, _, hist = collision
    w = np.asarray(b.w_p)
    assert w.min() >= 0.0
    assert w.sum() == pytest.approx(hist[-1]["wp"], rel=1e-10)
    yielded = np.asarray(b.eps_p) > 0.0
    assert np.all(w[~yielded] == 0.0)
    assert np.count_nonzero(w) > 0.5 * np.count_nonzero(yielded)


def test_symmetry_plane_half_model_has_half_of_every_term(collision):
    """A fixed mirror plane does no work: the half model's terms (ghost pairs
    counted half each in W_av) are half of the full collision's (measured
    agreement 2e-10)."""
    _, e0, full = collision
    _, e0h, half = collide(st.SnowMaterial(), half=True)
    assert e0h == pytest.approx(0.5 * e0, rel=1e-12)
    for key in full[-1]:
        assert half[-1][key] == pytest.approx(0.5 * full[-1][key], rel=1e-8), key


def test_balance_residual_is_first_order_in_the_step():
    """With the kernel-gradient correction the momentum equation is the exact
    energy partner of the velocity gradient, so what is left of the balance is
    the leapfrog's time error (L at x^n with v^(n-1/2)): it halves with the
    step (measured 8.5e-3, 4.2e-3, 2.1e-3 of E_kin(0) at dt_scale 1, 1/2, 1/4),
    i.e. no term is missing.  (In the default form a further -5e-3 remains:
    the sigma/rho^2 momentum form is not the exact partner of the V_j-weighted
    velocity gradient where the density varies.)"""
    snow = st.SnowMaterial()
    res = []
    for scale in (1.0, 0.5):
        _, e0, hist = collide(snow, dt_scale=scale, duration=4.5e-3, samples=1,
                              gradient_correction=True)
        res.append(abs(balance(hist[-1]) - e0) / e0)
    assert res[0] < 2e-2
    assert 0.35 < res[1] / res[0] < 0.65
