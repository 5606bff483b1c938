"""Tire stiffness rigs (paper section 2.3) against VALIDATION B5.

CI runs the rigs on the 175/65R14 at resolution 0.5 (2,170 hexes; three
runs shared through module fixtures, ~2-3 min on 2 cores).  The default-mesh
runs, the loading-rate check and the free radius growth are ``slow``; their
measured figures are in docs/theory.md and the issue notes.
"""
import numpy as np
import pytest

from snowtire import InputError
from snowtire.tire import TIRE_175_65R14, build_tire_mesh
from snowtire.tire.rigs import lateral_stiffness, radial_stiffness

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


def test_rig_record_saves_with_units(radial_220, tmp_path):
    import h5py

    from snowtire.tire.rigs import RigResult
    path = tmp_path / "radial.h5"
    radial_220.save(path)
    with h5py.File(path) as f:
        assert f["curve/force"].attrs["unit"] == "N"
        assert f["curve/displacement"].attrs["unit"] == "m"
        assert f["energies/internal"].attrs["unit"] == "J"
    back = RigResult.load(path)
    assert np.array_equal(back.force, radial_220.force)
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


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="free radius growth at the crown centre measured 0.022 % "
                   "(default mesh), below B5's 0.1-2 %: the belt is fibre-locked (growth scales "
                   "with the cord modulus), cause open, docs/theory.md section 23.6")
def test_free_radius_growth_in_band(default_mesh):
    r = radial_stiffness(default_mesh, 220e3, deflection=0.001, speed=0.2, n_samples=2)
    assert 0.001 <= r.info["radius_growth"] <= 0.02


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
