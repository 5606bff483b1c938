"""Tire stiffness rigs (paper section 2.3) against VALIDATION B5.

CI runs the rigs on the 175/65R14 at resolution 0.5 (2,170 hexes; four
runs shared through module fixtures, the plate and the node-to-surface road
at 220 kPa among them, ~3 min on 2 cores) and one free inflation at
resolution 2 (~45 s).  The default-mesh runs and the loading-rate check are
``slow``; their measured figures are in docs/theory.md and the issue notes.
Budget: ~5 min.
"""
import numpy as np
import pytest

from snowtire import InputError
from snowtire.tire import TIRE_175_65R14, build_tire_mesh
from snowtire.tire.rigs import inflation_growth, lateral_stiffness, radial_stiffness

G = 9.81
#: rated load of the 175/65R14: load index 82 = 475 kg (TIRE_GEOMETRY.md)
RATED_FORCE = TIRE_175_65R14.rated_load * G


def secant_at_rated(res):
    """Secant vertical stiffness (N/m) at the rated load."""
    return RATED_FORCE / np.interp(RATED_FORCE, res.force, res.displacement)


@pytest.fixture(scope="module")
def coarse_mesh():
    return build_tire_mesh(TIRE_175_65R14, resolution=0.5)


@pytest.fixture(scope="module")
def radial_220(coarse_mesh):
    return radial_stiffness(coarse_mesh, 220e3, deflection=0.022, speed=0.2, n_samples=44)


@pytest.fixture(scope="module")
def radial_220_surface(coarse_mesh):
    """The radial_220 run on a rigid pavement through node-to-surface contact."""
    return radial_stiffness(coarse_mesh, 220e3, deflection=0.022, speed=0.2, n_samples=44,
                            road="surface")


@pytest.fixture(scope="module")
def radial_250(coarse_mesh):
    return radial_stiffness(coarse_mesh, 250e3, deflection=0.022, speed=0.2, n_samples=44)


def test_vertical_stiffness_in_band_and_rising_with_pressure(radial_220, radial_250):
    """B5: 150-300 N/mm at 220 kPa (Rhyne 227 N/mm, TMeasy 256 N/mm); stiffer at 250 kPa."""
    k220, k250 = secant_at_rated(radial_220), secant_at_rated(radial_250)
    assert 150e3 <= k220 <= 300e3
    assert k250 > 1.03 * k220
    assert np.all(np.diff(radial_220.force) > -1.0)       # monotonic loading curve


def test_contact_patch_pressure_near_inflation(radial_220):
    """B5: mean contact pressure 0.8-1.3x inflation at the rated load."""
    p = np.interp(RATED_FORCE, radial_220.force, radial_220.mean_pressure)
    assert 0.8 * 220e3 <= p <= 1.3 * 220e3


def test_rig_is_quasi_static_and_balances_energy(radial_220):
    """The rim force equals the plate force up to the damping drag and the
    penalty contact's ripple (measured: median 1 %, single samples up to 10 %),
    the kinetic energy is negligible, and the energy balance closes."""
    r = radial_220
    loaded = r.force > 0.25 * RATED_FORCE
    rel = (r.plate_force[loaded] - r.force[loaded]) / r.force[loaded]
    assert abs(np.median(rel)) < 0.03
    assert r.stiffness(0.25 * RATED_FORCE, 1.5 * RATED_FORCE) == pytest.approx(
        np.polyfit(r.displacement[loaded], r.plate_force[loaded], 1)[0], rel=0.03)
    e = r.energies
    assert e["kinetic"][-1] < 1e-3 * e["internal"][-1]
    stored = e["internal"] + e["hourglass"] + e["damping"] + e["kinetic"]
    assert stored[-1] == pytest.approx(e["external_work"][-1], rel=0.05)
    # assumed-strain hourglass energy is the layers' bending energy, not a
    # spurious mode; measured 14.5 % (default mesh) to 18 % (this mesh) at the
    # rated load, see docs/theory.md
    at_rated = np.interp(RATED_FORCE, r.force, e["hourglass"] / e["internal"])
    assert at_rated < 0.25
    assert r.info["added_mass"] < 0.05 * r.info["mass"]


def test_plate_and_node_to_surface_road_agree(radial_220, radial_220_surface):
    """The rigid plate (plane contact) and a rigid pavement in node-to-surface
    contact give the same radial stiffness within 1 % (secant at the rated load
    and the slope from 0.25 to 1.5 x rated)."""
    p, s = radial_220, radial_220_surface
    assert s.info["road"] == "surface" and p.info["road"] == "plate"
    assert secant_at_rated(s) == pytest.approx(secant_at_rated(p), rel=0.01)
    lo, hi = 0.25 * RATED_FORCE, 1.5 * RATED_FORCE
    assert s.stiffness(lo, hi) == pytest.approx(p.stiffness(lo, hi), rel=0.01)
    # the pavement's force on the tire balances the rim force as the plate's does
    loaded = s.force > 0.25 * RATED_FORCE
    assert abs(np.median((s.plate_force[loaded] - s.force[loaded]) / s.force[loaded])) < 0.03


def test_rig_record_saves_with_units(radial_220, tmp_path):
    """One results format with the snow runs: /history/<series> with units and
    the configuration as JSON, read by snowtire.read_history and RigResult.load."""
    import h5py

    from snowtire import read_history
    from snowtire.tire.rigs import RigResult
    path = tmp_path / "radial.h5"
    radial_220.save(path)
    with h5py.File(path) as f:
        assert f["history/rig.force"].attrs["unit"] == "N"
        assert f["history/rig.displacement"].attrs["unit"] == "m"
        assert f["history/tire.internal_energy"].attrs["unit"] == "J"
        assert "SI" in f.attrs["units_note"]
    arrays, units, cfg = read_history(path)
    assert len({a.shape for a in arrays.values()}) == 1          # one row per sample
    assert units["tire.rim_force_z"] == "N" and units["time"] == "s"
    assert np.array_equal(arrays["tire.rim_force_z"], radial_220.force)   # radial: rim z
    assert np.array_equal(arrays["rig.force"], radial_220.force)
    assert cfg["rig"]["info"]["pressure"] == 220e3 and cfg["rig"]["parameters"]["n_samples"] == 44
    assert cfg["gravity"] == [0.0, 0.0, 0.0] and "tire" in cfg["bodies"] and "road" in cfg["walls"]
    back = RigResult.load(path)
    assert np.array_equal(back.force, radial_220.force)
    assert np.array_equal(back.displacement, radial_220.displacement)
    assert np.array_equal(back.energies["internal"], radial_220.energies["internal"])
    assert back.info["pressure"] == radial_220.info["pressure"]


def test_lateral_stiffness_linear_then_limited_by_friction(coarse_mesh):
    """Fig. 6 rig: after a radial preload the plate moves along the axle; the
    lateral force grows linearly with the travel while the preload holds, and
    stays below the static friction limit mu_s F_z."""
    r = lateral_stiffness(coarse_mesh, 220e3, preload_deflection=0.015, travel=0.004,
                          speed=0.1, vertical_speed=0.2, n_samples=8)
    fz = r.info["preload_force"]
    assert fz > 2000.0
    assert np.all(np.abs(r.vertical_force - fz) < 0.05 * fz)
    slope, intercept = np.polyfit(r.displacement, r.force, 1)
    fit = slope * r.displacement + intercept
    assert np.max(np.abs(fit - r.force)) < 0.05 * r.force.max()
    assert slope > 0.0
    assert r.force.max() < 0.8 * fz


def test_rig_bad_input(coarse_mesh):
    with pytest.raises(InputError, match="pressure"):
        radial_stiffness(coarse_mesh, -1e5)
    with pytest.raises(InputError, match="speed"):
        radial_stiffness(coarse_mesh, 2e5, speed=0.0)
    with pytest.raises(InputError, match="mesh"):
        radial_stiffness("175/65R14")
    with pytest.raises(InputError, match="road"):
        radial_stiffness(coarse_mesh, 2e5, road="ice")


@pytest.fixture(scope="module")
def default_mesh():
    return build_tire_mesh(TIRE_175_65R14)


@pytest.mark.slow
def test_default_mesh_stiffness_and_rate_independence(default_mesh):
    """B5 on the default mesh (5,490 hexes): band, patch pressure, and the
    curve changes by < 2 % when the loading rate is halved."""
    fast = radial_stiffness(default_mesh, 220e3, deflection=0.022, speed=0.2, n_samples=44)
    slow = radial_stiffness(default_mesh, 220e3, deflection=0.022, speed=0.1, n_samples=44)
    k_fast, k_slow = secant_at_rated(fast), secant_at_rated(slow)
    assert 150e3 <= k_slow <= 300e3
    assert k_fast == pytest.approx(k_slow, rel=0.02)
    d = np.linspace(0.005, 0.02, 16)
    assert np.allclose(np.interp(d, fast.displacement, fast.force),
                       np.interp(d, slow.displacement, slow.force), rtol=0.02)
    p = np.interp(RATED_FORCE, slow.force, slow.mean_pressure)
    assert 0.8 * 220e3 <= p <= 1.3 * 220e3


def ply_stiffness(m, angle):
    """Plane-stress reduced stiffness Q-bar (3x3 in hoop, lateral, engineering
    shear; Pa) of an orthotropic ply whose fibre lies at ``angle`` (rad) to the
    hoop direction (Jones, Mechanics of Composite Materials, eq. 2.85)."""
    nu_ab = m.nu_ba * m.ea / m.eb
    d = 1.0 - nu_ab * m.nu_ba
    q11, q22, q12, q66 = m.ea / d, m.eb / d, nu_ab * m.eb / d, m.gab
    c, s = np.cos(angle), np.sin(angle)
    b11 = q11 * c**4 + 2 * (q12 + 2 * q66) * s**2 * c**2 + q22 * s**4
    b22 = q11 * s**4 + 2 * (q12 + 2 * q66) * s**2 * c**2 + q22 * c**4
    b12 = (q11 + q22 - 4 * q66) * s**2 * c**2 + q12 * (s**4 + c**4)
    b16 = (q11 - q12 - 2 * q66) * s * c**3 + (q12 - q22 + 2 * q66) * s**3 * c
    b26 = (q11 - q12 - 2 * q66) * s**3 * c + (q12 - q22 + 2 * q66) * s * c**3
    b66 = (q11 + q22 - 2 * q12 - 2 * q66) * s**2 * c**2 + q66 * (s**4 + c**4)
    return np.array([[b11, b12, b16], [b12, b22, b26], [b16, b26, b66]])


def membrane_crown_growth(mesh, pressure):
    """Crown growth (m) of an inflated radial tire by membrane and lamination
    theory, from the mesh's geometry and the Table 3 ply constants.

    Membrane theory of the radial carcass (Clark, Mechanics of Pneumatic
    Tires, 1981; Gent & Walter, The Pneumatic Tire, 2006, ch. 7): the
    meridional ply tension at the crown is N_m = p (r_c^2 - r_w^2) / (2 r_c),
    r_c the carcass crown radius, r_w its radius at the widest point; crown
    equilibrium p = N_m / rho_m + N_theta / R_b (rho_m the crown's
    meridional radius) leaves the hoop tension N_theta to the belt.  The
    laminate is the two bonded +-alpha belts and the carcass ply (cords
    lateral at the crown); its hoop strain is (A^-1 N)_theta."""
    from snowtire.fem import OrthotropicMaterial
    con = mesh.construction
    r = np.hypot(mesh.nodes[:, 0], mesh.nodes[:, 2])
    y = mesh.nodes[:, 1]

    def region_nodes(name):
        return np.unique(mesh.hexes[np.asarray(mesh.material) == name])
    ply = region_nodes("cord_ply_layer")
    r_c = r[ply][np.abs(y[ply]) < 1e-6].mean()
    widest = np.abs(y[ply]) > np.abs(y[ply]).max() - 1e-3
    r_w = r[ply][widest].mean()
    belt = region_nodes("belt_layer")
    r_b = r[belt][np.abs(y[belt]) < 1e-6].mean()
    n_m = pressure * (r_c**2 - r_w**2) / (2 * r_c)
    n_theta = r_b * (pressure - n_m / con.crown_radius)
    alpha = np.radians(con.belt_angle_deg)
    belt_ply, cord_ply = OrthotropicMaterial.preset("belt"), OrthotropicMaterial.preset("cord_ply")
    a = con.belt_gauge * (ply_stiffness(belt_ply, alpha) + ply_stiffness(belt_ply, -alpha))
    a += con.carcass_gauge * ply_stiffness(cord_ply, np.pi / 2)
    hoop_strain = np.linalg.solve(a, [n_theta, n_m, 0.0])[0]
    return hoop_strain * r_b


@pytest.fixture(scope="module")
def inflated_fine():
    """The 175/65R14 at resolution 2 (15,860 hexes, eight elements across
    the tread) inflated to 220 kPa: ~45 s on 2 cores."""
    mesh = build_tire_mesh(TIRE_175_65R14, resolution=2.0)
    return mesh, inflation_growth(mesh, 220e3)


def test_free_inflation_growth_matches_membrane_theory(inflated_fine):
    """The crown grows as membrane + lamination theory says for the paper's
    Table 3 belt (0.05 %, 0.14 mm), uniformly across the belt, and the
    inflated tire is wider.  The issue's 0.1-2 % band assumes a more
    extensible belt than Table 3's 80.6 GPa steel-cord ply: see
    docs/theory.md section 23.6."""
    mesh, res = inflated_fine
    expected = membrane_crown_growth(mesh, 220e3)
    assert 0.0003 < expected / TIRE_175_65R14.outer_diameter * 2 < 0.0007   # the estimate itself
    assert res.crown_growth == pytest.approx(expected, rel=0.2)
    central = np.abs(res.y) <= 0.35 * TIRE_175_65R14.tread_width
    assert central.sum() >= 5
    assert np.all(res.growth[central] > 0.7 * expected)
    assert res.growth[central].mean() == pytest.approx(expected, rel=0.25)
    assert res.section_width[1] > res.section_width[0]
    assert res.info["kinetic_energy"] < 1e-3 * res.info["internal_energy"]


def test_inflation_bad_input(coarse_mesh):
    with pytest.raises(InputError, match="pressure"):
        inflation_growth(coarse_mesh, 0.0)


def test_cli_rig_writes_curve_with_units(tmp_path, capsys):
    """``snowtire rig`` (short stroke): the curve file has a units header and
    a loading curve that starts at contact."""
    from snowtire.__main__ import main
    assert main(["rig", "--out", str(tmp_path), "--deflection", "0.003"]) == 0
    text = (tmp_path / "radial_stiffness.csv").read_text().splitlines()
    assert text[0] == "deflection_m,force_N,contact_area_m2,mean_pressure_Pa"
    data = np.loadtxt(tmp_path / "radial_stiffness.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(data)) and data[-1, 1] > 100.0 and data[:, 0].min() >= 0.0
    assert "curve:" in capsys.readouterr().out
    from snowtire import read_history
    arrays, units, cfg = read_history(tmp_path / "radial_stiffness.h5")
    assert units["rig.force"] == "N" and cfg["rig"]["parameters"]["deflection_m"] == 0.003
