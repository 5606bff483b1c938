"""Bed building: exact mass of SnowBed.add_block / lattice, and road_bed.

Rule (SPEC: the bed's mass is exact): along each axis the box side L_i holds
n_i = round(L_i / Delta) cells of Delta_i = L_i / n_i; particles sit at the cell
centres with volume prod(Delta_i), so the mass is density x box volume.  A side
thinner than one spacing is refused; fewer than 4 vertical layers warn.
Budget: ~10 s.
"""
import warnings

import numpy as np
import pytest
from scipy.spatial import cKDTree

import snowtire as st

G = 9.81
SNOW = st.SnowMaterial()
RHO = SNOW.density


def _mass(bed):
    return float(bed.assemble()["mass"].sum())


def _quiet_block(bed, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no layer warning expected
        return bed.add_block(*args, **kw)


def test_mass_exact_for_a_box_that_is_not_a_multiple_of_the_spacing():
    """0.1 m cube at 0.03 m: formerly 27 particles of 0.03^3, 73 % of the mass."""
    bed = st.SnowBed(dim=3)
    with pytest.warns(UserWarning, match="3 particle layer"):
        part = bed.add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.1), 0.03)
    assert part.positions.shape[0] == 27
    assert part.spacings == pytest.approx((0.1 / 3,) * 3, rel=1e-15)
    assert _mass(bed) == pytest.approx(RHO * 0.1**3, rel=1e-12)
    # particles at the cell centres, Delta_i / 2 inside the faces
    assert part.positions.min(axis=0) == pytest.approx([0.1 / 6] * 3, rel=1e-13)
    assert part.positions.max(axis=0) == pytest.approx([0.1 - 0.1 / 6] * 3, rel=1e-13)


def test_paper_bed_patch_mass_top_layer_and_geostatic_stress():
    """The paper's 37.5 mm of snow at 7 mm (formerly 5 layers up to 35 mm, 93 % of
    the mass): now 5 layers of 7.5 mm, the top layer 3.75 mm below the true top."""
    lo, hi, sp = (0.0, -0.02, 0.0), (0.05, 0.02, 0.0375), 0.007
    k0 = 0.25
    bed = st.SnowBed(dim=3)
    part = _quiet_block(bed, SNOW, lo, hi, sp, geostatic_gravity=G, k0=k0)
    dx, dy, dz = part.spacings
    assert (dx, dy, dz) == pytest.approx((0.05 / 7, 0.04 / 6, 0.0375 / 5), rel=1e-15)
    assert part.positions.shape[0] == 7 * 6 * 5
    volume = 0.05 * 0.04 * 0.0375
    assert _mass(bed) == pytest.approx(RHO * volume, rel=1e-12)
    assert part.volume == pytest.approx(dx * dy * dz, rel=1e-15)
    z = part.positions[:, 2]
    assert z.max() == pytest.approx(0.0375 - 0.5 * dz, rel=1e-14)
    assert z.min() == pytest.approx(0.5 * dz, rel=1e-14)
    assert len(np.unique(np.round(z, 12))) == 5
    # geostatic sigma_zz = -rho g (true top - z), lateral k0 sigma_zz
    s = part.stress
    np.testing.assert_allclose(s[:, 2], -RHO * G * (0.0375 - z), rtol=1e-14)
    np.testing.assert_allclose(s[:, 0], k0 * s[:, 2], rtol=1e-14)
    np.testing.assert_allclose(s[:, 1], k0 * s[:, 2], rtol=1e-14)
    assert np.all(s[:, 3:] == 0.0)
    # h0 = CSLH x the volume-equivalent spacing of the non-cubic lattice
    h = bed.assemble()["h"]
    assert part.spacing == pytest.approx((dx * dy * dz) ** (1 / 3), rel=1e-15)
    np.testing.assert_allclose(h, 1.2 * part.spacing, rtol=1e-15)
    # the overlap check uses the smallest Delta_i: a face-sharing neighbour block passes
    bed.add_block(SNOW, (0.05, -0.02, 0.0), (0.1, 0.02, 0.0375), sp)
    bed.assemble()


def test_a_side_of_a_whole_and_a_half_spacings_rounds_up_despite_its_round_off():
    """The rule is n = L/Delta rounded to the nearest whole number, halves up
    (lattice_spacings).  A bed built from its top down, bottom = top - depth,
    carries the subtraction's round-off: 37.5 mm at 5 mm reads 7.4999999999999
    spacings and once got 7 layers of 5.36 mm instead of 8 of 4.69 mm.  The
    half must still round up, and the cells must still tile the box."""
    top = -0.2854321                      # a drive's snow top under the tire (m)
    bottom = top - 0.0375
    side = top - bottom
    assert side / 0.005 < 7.5             # the round-off this guards against
    dz = st.lattice_spacings((0.0, 0.0, bottom), (1.02, 0.25, top), 0.005)[2]
    assert round(side / dz) == 8
    assert 8 * dz == pytest.approx(side, rel=1e-15)
    # a side clearly below the half still rounds down: 7.49 spacings -> 7
    dz = st.lattice_spacings((0.0, 0.0, 0.0), (1.0, 1.0, 7.49 * 0.005), 0.005)[2]
    assert dz == pytest.approx(7.49 * 0.005 / 7, rel=1e-15)


def test_2d_mass_exact_and_vertical_axis_is_y():
    bed = st.SnowBed(dim=2)
    part = _quiet_block(bed, SNOW, (0.0, 0.0), (0.1, 0.043), 0.01, geostatic_gravity=G)
    assert part.spacings == pytest.approx((0.01, 0.043 / 4), rel=1e-15)
    assert _mass(bed) == pytest.approx(RHO * 0.1 * 0.043, rel=1e-12)      # kg/m
    y = part.positions[:, 1]
    assert y.max() == pytest.approx(0.043 - 0.043 / 8, rel=1e-14)
    np.testing.assert_allclose(part.stress[:, 1], -RHO * G * (0.043 - y), rtol=1e-14)
    assert np.all(part.positions[:, 2] == 0.0)


def test_box_thinner_than_one_spacing_is_refused():
    bed = st.SnowBed(dim=3)
    with pytest.raises(st.InputError, match=r"z extent.*0\.005 m.*thinner than one spacing"):
        bed.add_block(SNOW, (0, 0, 0), (0.1, 0.1, 0.005), 0.01)
    with pytest.raises(st.InputError, match=r"x extent.*0\.009 m.*thinner"):
        bed.add_block(SNOW, (0, 0, 0), (0.009, 0.1, 0.1), 0.01)
    with pytest.raises(st.InputError, match=r"y extent.*thinner"):
        st.lattice((0, 0), (0.1, 0.004), 0.005, dim=2)
    with pytest.raises(st.InputError, match=r"y extent.*thinner"):
        st.lattice_spacings((0, 0, 0), (0.1, 0.004, 0.1), 0.005)
    assert not bed.parts
    # exactly one spacing (up to the round-off of upper - lower) is accepted ...
    with pytest.warns(UserWarning, match="1 particle layer"):
        one = bed.add_block(SNOW, (0, 0, 0.02), (0.03, 0.03, 0.03), 0.01)
    assert one.positions.shape[0] == 9
    # ... and so is anything up to 1.5 spacings: one cell of the whole side
    with pytest.warns(UserWarning, match="1 particle layer"):
        thick = bed.add_block(SNOW, (0, 0, 0.1), (0.03, 0.03, 0.1149), 0.01)
    assert thick.spacings[2] == pytest.approx(0.0149, rel=1e-12)


def test_layer_warning_threshold():
    with pytest.warns(UserWarning, match=r"3 particle layer\(s\) along z"):
        st.SnowBed(dim=3).add_block(SNOW, (0, 0, 0), (0.05, 0.05, 0.03), 0.01)
    with pytest.warns(UserWarning, match=r"2 particle layer\(s\) along y"):
        st.SnowBed(dim=2).add_block(SNOW, (0, 0), (0.05, 0.02), 0.01)
    _quiet_block(st.SnowBed(dim=3), SNOW, (0, 0, 0), (0.05, 0.05, 0.04), 0.01)
    _quiet_block(st.SnowBed(dim=3), SNOW, (0, 0, 0), (0.05, 0.05, 0.035), 0.01)   # 4 x 8.75 mm
    # thin in x or y only, or a kinematic rig part, does not warn
    _quiet_block(st.SnowBed(dim=3), SNOW, (0, 0, 0), (0.01, 0.02, 0.05), 0.01)
    _quiet_block(st.SnowBed(dim=3), SNOW, (0, 0, 0), (0.05, 0.05, 0.02), 0.01, kinematic=True)


def _old_lattice(lo, hi, sp, dim):
    """The former rule, for boxes that are whole multiples of the spacing."""
    lo, hi = np.asarray(lo, float)[:dim], np.asarray(hi, float)[:dim]
    counts = np.maximum(1, np.round((hi - lo) / sp).astype(int))
    axes = [lo[d] + sp * (np.arange(counts[d]) + 0.5) for d in range(dim)]
    pts = np.stack([g.reshape(-1) for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    return pts if dim == 3 else np.hstack([pts, np.zeros((len(pts), 1))])


@pytest.mark.parametrize("lo, hi, sp, dim", [
    ((0, 0, 0), (0.1, 0.1, 0.1), 0.01, 3),
    ((0.002, 0, 0), (0.052, 0.03, 0.04), 0.01, 3),
    ((-0.06, -0.04, 0.0), (0.06, 0.04, 0.08), 0.01, 3),
    ((0.0, -0.01), (0.2, 0.01), 0.002, 2),
])
def test_cubic_lattices_unchanged(lo, hi, sp, dim):
    """Whole-multiple boxes: bit-for-bit the former positions, mass rho Delta^dim and
    h0 = CSLH x the largest nearest-neighbour distance."""
    bed = st.SnowBed(dim=dim)
    part = _quiet_block(bed, SNOW, lo, hi, sp)
    old = _old_lattice(lo, hi, sp, dim)
    assert np.array_equal(part.positions, old)
    assert np.array_equal(st.lattice(lo, hi, sp, dim), old)
    assert part.spacings == (sp,) * dim and part.spacing == sp
    a = bed.assemble()
    assert np.all(a["mass"] == RHO * sp**dim)
    d, _ = cKDTree(old[:, :dim]).query(old[:, :dim], k=2)
    assert np.all(a["h"] == 1.2 * float(d[:, 1].max()))
    assert a["h"][0] == pytest.approx(1.2 * sp, rel=1e-12)


def test_add_points_volume():
    pts = st.lattice((0, 0, 0), (0.03, 0.03, 0.04), 0.01)
    bed = st.SnowBed(dim=3)
    bed.add_points(SNOW, pts, 0.01)
    bed.add_points(SNOW, pts + (0.1, 0, 0), 0.01, volume=2e-6)
    m = bed.assemble()["mass"]
    n = len(pts)
    assert np.all(m[:n] == RHO * 0.01**3)
    assert np.all(m[n:] == RHO * 2e-6)
    with pytest.raises(st.InputError, match="volume"):
        bed.add_points(SNOW, pts, 0.01, volume=-1.0)


def test_road_bed_extents_centring_and_mass():
    L, W, D, sp, o = 0.1, 0.05, 0.0375, 0.007, (1.0, 0.5, -0.2)
    bed = st.road_bed(SNOW, L, W, D, sp, origin=o, k0=0.3)
    assert isinstance(bed, st.SnowBed) and bed.dim == 3 and len(bed.parts) == 1
    part = bed.parts[0]
    assert part.name == "snow"
    dx, dy, dz = part.spacings
    assert part.lower == pytest.approx((1.0, 0.475, -0.2), abs=1e-15)
    assert part.upper == pytest.approx((1.1, 0.525, -0.1625), abs=1e-15)
    x = part.positions
    assert x.min(axis=0) == pytest.approx([1.0 + dx / 2, 0.475 + dy / 2, -0.2 + dz / 2],
                                          abs=1e-14)
    assert x.max(axis=0) == pytest.approx([1.1 - dx / 2, 0.525 - dy / 2, -0.1625 - dz / 2],
                                          abs=1e-14)
    assert x[:, 1].mean() == pytest.approx(0.5, abs=1e-14)              # centred on the track
    assert _mass(bed) == pytest.approx(RHO * L * W * D, rel=1e-12)
    np.testing.assert_allclose(part.stress[:, 2], -RHO * G * (-0.1625 - x[:, 2]), rtol=1e-13)
    np.testing.assert_allclose(part.stress[:, 0], 0.3 * part.stress[:, 2], rtol=1e-13)
    assert part.contact_thickness == pytest.approx(dz / 2, rel=1e-15)
    assert part.face_area == pytest.approx(dx * dy, rel=1e-14)
    free = st.road_bed(SNOW, L, W, D, sp, gravity=None)
    assert np.all(free.parts[0].stress == 0.0)


def test_road_bed_lattice_shift_moves_the_lattice_and_keeps_the_mass():
    L, W, D, sp = 0.1, 0.05, 0.0375, 0.007
    base = st.road_bed(SNOW, L, W, D, sp)
    dx = base.parts[0].spacings[0]
    for shift in (1 / 3, 2 / 3, -0.5):
        bed = st.road_bed(SNOW, L, W, D, sp, lattice_shift=shift)
        p, q = bed.parts[0], base.parts[0]
        assert p.positions.shape == q.positions.shape
        d = p.positions - q.positions
        np.testing.assert_allclose(d[:, 0], shift * dx, rtol=0, atol=1e-15)
        assert np.all(d[:, 1:] == 0.0)
        assert p.lower[0] == pytest.approx(shift * dx, abs=1e-15)
        assert p.upper[0] == pytest.approx(L + shift * dx, abs=1e-15)
        assert p.spacings == pytest.approx(q.spacings, rel=1e-14)
        assert _mass(bed) == pytest.approx(_mass(base), rel=1e-14)
        assert np.array_equal(p.stress, q.stress)


def test_road_bed_bad_input():
    args = (SNOW, 0.1, 0.05, 0.0375, 0.007)
    with pytest.raises(st.InputError, match=r"depth = 0\.005 m is thinner than one spacing"):
        st.road_bed(SNOW, 0.1, 0.05, 0.005, 0.007)
    with pytest.raises(st.InputError, match=r"width = 0\.006 m is thinner"):
        st.road_bed(SNOW, 0.1, 0.006, 0.0375, 0.007)
    with pytest.raises(st.InputError, match=r"length.*-0\.1"):
        st.road_bed(SNOW, -0.1, 0.05, 0.0375, 0.007)
    with pytest.raises(st.InputError, match=r"depth.*\(m\)"):
        st.road_bed(SNOW, 0.1, 0.05, 0.0, 0.007)
    with pytest.raises(st.InputError, match="spacing"):
        st.road_bed(SNOW, 0.1, 0.05, 0.0375, float("nan"))
    with pytest.raises(st.InputError, match="origin"):
        st.road_bed(*args, origin=(0.0, float("inf"), 0.0))
    with pytest.raises(st.InputError, match="lattice_shift"):
        st.road_bed(*args, lattice_shift=float("nan"))
    with pytest.raises(st.InputError, match="settings"):
        st.road_bed(*args, settings={"cslh": 1.2})
    with pytest.raises(st.InputError, match="geostatic_gravity"):
        st.road_bed(*args, gravity=-9.81)
    with pytest.warns(UserWarning, match="2 particle layer"):
        st.road_bed(SNOW, 0.1, 0.05, 0.015, 0.007)          # the paper's thin snow


def test_road_bed_starts_at_rest(one_thread):
    """A geostatic road bed (700 particles, 7.5 mm layers from 37.5 mm at 7 mm) on a
    rough penalty floor between mirror side walls stays at rest for 0.01 s (~730
    steps): peak speed below test_geostatic's bound 0.1 sqrt(2 g Delta).  The floor's
    contact distance is the bed's half vertical cell (part.contact_thickness): the
    bottom layer sits exactly there (measured: peak 3e-4 m/s; with the default
    0.5 x volume-equivalent spacing the bed starts 0.14 mm above the contact and
    lands at 0.058 m/s).  A mirror floor needs no contact distance."""
    sp = 0.007
    for floor in ("rough", "mirror"):
        bed = st.road_bed(SNOW, 0.1, 0.07, 0.0375, sp)
        part = bed.parts[0]
        assert bed.n_particles == 700
        sim = st.Simulation(bed)
        if floor == "rough":
            sim.add_container(part.lower, part.upper, floor_friction=0.6, symmetry=True,
                              contact_distance=part.contact_thickness)
        else:
            sim.add_container(part.lower, part.upper, symmetry=True)
        sim.advance(0.01)
        vmax = np.abs(sim.snow.velocities).max()
        assert vmax < 0.1 * np.sqrt(2 * G * sp), (floor, vmax)
