"""Symmetry planes (mirror ghosts, LS-DYNA *BOUNDARY_SPH_SYMMETRY_PLANE).

A half (or quarter) model bounded by symmetry planes must reproduce the full
model: the ghosts carry exactly the mirrored particles' positions, velocities
and stresses, so the two runs agree to round-off, through plastic flow and
contact.  Also: particles cannot leak through a plane, and bad input is named.
Budget: ~15 s.
"""
import numpy as np
import pytest

import snowtire as st

SPACING = 0.01
MAT = st.SnowMaterial(density=400.0, youngs_modulus=2e6, poisson_ratio=0.3,
                      friction_angle=30.0, cohesion=0.0)


#: the standard form, and the corrected form with artificial stress (every ghost term)
SETTINGS = {"standard": {}, "corrected+AS": {"gradient_correction": True,
                                             "artificial_stress": True}}


def slump(lower, upper, planes, steps=4000, settings="standard"):
    """A cohesionless block released 5 mm above a rough floor, slumping under gravity."""
    bed = st.SnowBed(dim=3, settings=st.SPHSettings(**SETTINGS[settings]))
    bed.add_block(MAT, lower, upper, SPACING)
    sim = st.Simulation(bed, fixed_dt=2e-5)
    sim.add_plane((0, 0, -0.005), (0, 0, 1), name="floor", friction=0.5)
    for p, n in planes:
        sim.add_symmetry_plane(p, n)
    sim.advance(steps=steps)
    return sim


def by_position(sim, x0):
    """Rows of the final state ordered by the particles' build positions x0."""
    key = np.lexsort(np.round(x0 / SPACING * 2).astype(int).T[::-1])
    ids = np.argsort(sim.snow.id)          # storage row of each build index
    rows = ids[key]
    return sim.snow.positions[rows], sim.snow.velocities[rows], sim.snow.stress[rows]


@pytest.fixture(scope="module", params=list(SETTINGS))
def full(request):
    lo, hi = (-0.06, -0.04, 0.0), (0.06, 0.04, 0.08)
    return request.param, slump(lo, hi, [], settings=request.param)


def mirrored_subset(full_sim, keep):
    x0 = st.sph.lattice((-0.06, -0.04, 0.0), (0.06, 0.04, 0.08), SPACING, 3)
    x, v, s = by_position(full_sim, x0)
    x0s = x0[np.lexsort(np.round(x0 / SPACING * 2).astype(int).T[::-1])]
    sel = keep(x0s)
    return x[sel], v[sel], s[sel]


@pytest.mark.parametrize("case", ["half", "quarter"])
def test_symmetric_part_model_reproduces_the_full_model(full, case):
    if case == "half":
        lo, planes = (0.0, -0.04, 0.0), [((0, 0, 0), (1, 0, 0))]
        keep = lambda x0: x0[:, 0] > 0                                   # noqa: E731
    else:
        lo, planes = (0.0, 0.0, 0.0), [((0, 0, 0), (1, 0, 0)), ((0, 0, 0), (0, 1, 0))]
        keep = lambda x0: (x0[:, 0] > 0) & (x0[:, 1] > 0)                # noqa: E731
    settings, full = full
    part = slump(lo, (0.06, 0.04, 0.08), planes, settings=settings)
    x0 = st.sph.lattice(lo, (0.06, 0.04, 0.08), SPACING, 3)
    xp, vp, sp = by_position(part, x0)
    xf, vf, sf = mirrored_subset(full, keep)
    # the run is not trivial: the block fell onto the floor and yielded
    assert np.abs(vf).max() > 0.05
    assert np.max(full.snow.plastic_strain) > 1e-3
    assert np.abs(xp - xf).max() < 1e-9
    assert np.abs(vp - vf).max() < 1e-6
    assert np.abs(sp - sf).max() < 1e-6 * np.abs(sf).max()
    # the vertical reaction is the part's share of the full floor reaction
    share = 2 if case == "half" else 4
    fz = part.walls["floor"].force[2] * share
    assert fz == pytest.approx(full.walls["floor"].force[2], rel=1e-9)
    assert part.body.n_ghosts > 0


def test_particles_do_not_leak_through_a_symmetry_plane():
    """A block thrown at 2 m/s against a symmetry plane (no gravity) is stopped by
    it and never crosses it.  (It is not a contact wall: the mirror image is the
    same material, so an elastic block may stay bonded to it, as two identical
    blocks colliding in the full model would.)"""
    bed = st.SnowBed(dim=3)
    mat = st.ElasticMaterial(400.0, 2e6, 0.3)
    bed.add_block(mat, (0.002, 0, 0), (0.052, 0.03, 0.03), SPACING, velocity=(-2.0, 0, 0))
    sim = st.Simulation(bed, gravity=(0, 0, 0))
    wall = sim.add_symmetry_plane((0, 0, 0), (1, 0, 0), name="mirror")
    xmin, fx = [], []

    def watch(s):
        xmin.append(s.snow.positions[:, 0].min())
        fx.append(wall.force[0])
    sim.advance(0.03, record_every=20, callback=watch)
    assert min(xmin) >= 0.0
    assert min(fx) < 0.0                       # the particles pushed on the plane (-x)
    assert sim.snow.velocities[:, 0].mean() > -0.2   # and were stopped (from -2 m/s)


def test_symmetry_plane_bad_input():
    bed = st.SnowBed(dim=3)
    bed.add_block(st.ElasticMaterial(400.0, 2e6, 0.3), (0, 0, 0), (0.03, 0.03, 0.03), SPACING)
    sim = st.Simulation(bed)
    with pytest.raises(st.InputError, match="behind the symmetry plane"):
        sim.add_symmetry_plane((0.02, 0, 0), (1, 0, 0))
    with pytest.raises(st.InputError, match="normal"):
        sim.add_symmetry_plane((0, 0, 0), (0, 0, 0))
    with pytest.raises(st.InputError, match="point"):
        sim.add_symmetry_plane((0, np.nan, 0), (1, 0, 0))
    with pytest.raises(st.InputError, match="frictionless"):
        sim.add_container((0, 0, 0), (0.03, 0.03, 0.03), symmetry=True, friction=0.3)
    with pytest.raises(st.InputError, match="frictionless"):
        sim.add_container((0, 0, 0), (0.03, 0.03, 0.03), symmetry=True, stiffness_scale=0.4)
    w = sim.add_symmetry_plane((0, 0, 0), (1, 0, 0), name="m")
    with pytest.raises(st.InputError, match="fixed"):
        w.velocity = (1.0, 0, 0)
    bed2 = st.SnowBed(dim=2)
    bed2.add_block(st.ElasticMaterial(400.0, 2e6, 0.3), (0, 0), (0.03, 0.03), SPACING)
    with pytest.raises(st.InputError, match="x-y plane"):
        st.Simulation(bed2).add_symmetry_plane((0, 0, 0), (0, 0, 1))


def test_container_with_mirror_sides_and_rough_floor():
    """symmetry=True with floor_friction: mirror side walls, a penalty floor with friction."""
    bed = st.SnowBed(dim=3, settings=st.SPHSettings(velocity_damping=200.0))
    bed.add_block(st.SnowMaterial(), (0, 0, 0), (0.04, 0.04, 0.03), SPACING,
                  geostatic_gravity=9.81)
    sim = st.Simulation(bed)
    walls = sim.add_container((0, 0, 0), (0.04, 0.04, 0.03), floor_friction=0.6, symmetry=True)
    kinds = {w.name: w.kind for w in walls}
    assert kinds == {"wall_xmin": "symmetry", "wall_xmax": "symmetry", "wall_ymin": "symmetry",
                     "wall_ymax": "symmetry", "wall_zmin": "plane"}
    assert sim.walls["wall_zmin"].core.contact.mu_static == 0.6
    sim.advance(0.05)
    weight = sim.snow.masses.sum() * 9.81
    total = sum(w.force for w in walls)
    # settled (damped): the floor carries the weight, the mirrors no vertical load
    assert total[2] == pytest.approx(-weight, rel=0.02)
    assert abs(sim.walls["wall_xmin"].force[2]) < 1e-6 * weight
