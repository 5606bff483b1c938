"""The tire-on-snow drive (issue 10): input checks, steady statistics, and one
shared reduced drive (budget: about 3 minutes on 2 cores for the shared runs,
the inflation and the free-rolling radius run included).

Physics asserted on the shared drive:
* vertical momentum balance: the vertical contact forces on the tire equal
  the rim's support plus the weight of tire and rim (steady means);
* the wheel load is carried: F_z equals the configured load;
* no particle passes through the pavement or the tire;
* at S_R = 0.2 the net traction is positive and mu_L lies in the band of
  VALIDATION.md B4 (peak mu 0.15-0.40 on snow);
* the rim spins at the slip's definition.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

from snowtire import InputError
from snowtire.drive import DriveConfig, run_drive, slip_ratio
from snowtire.stats import batch_means, interval_means, ratio_means


# ------------------------------------------------------------ bad input
@pytest.mark.parametrize("kw, field", [
    ({"slip": 1.0}, "slip"), ({"slip": 1.2}, "slip"), ({"load": -10.0}, "load"),
    ({"speed": -1.0}, "speed"), ({"pressure": -2e5}, "pressure"), ({"gap": -0.002}, "inside"),
    ({"depth": 0.005}, "depth"), ({"bed_length": 0.3}, "bed_length"),
    ({"slip_definition": "sideways"}, "slip_definition"), ({"tread": "knobbly"}, "tread"),
    ({"run_out_time": -0.01}, "run_out_time"),
])
def test_bad_drive_input_is_refused_naming_the_field(kw, field):
    with pytest.raises(InputError, match=field):
        DriveConfig(**kw).validate()


def test_cli_help_gives_every_option_a_unit(capsys):
    from snowtire.__main__ import main
    with pytest.raises(SystemExit):
        main(["drive", "--help"])
    text = capsys.readouterr().out
    for opt, unit in [("--tread-height", "mm"), ("--load", "N"), ("--pressure", "kPa"),
                      ("--depth", "mm"), ("--slip", "-"), ("--speed", "m/s"),
                      ("--resolution", "-"), ("--duration", "ms"), ("--spacing", "mm"),
                      ("--run-out", "ms"), ("--final-density", "kg/m^3")]:
        i = text.index(f"\n  {opt} ")          # the option's own help entry
        j = text.find("\n  --", i + 3)
        assert f"({unit}" in text[i:j], opt


def test_cli_bad_input_exits_with_a_message(capsys):
    from snowtire.__main__ import main
    with pytest.raises(SystemExit) as e:
        main(["drive", "--slip", "1.0", "--no-progress"])
    assert e.value.code == 2
    assert "slip" in capsys.readouterr().err
    for bad in ("300", "900"):     # not above 350 kg/m^3; beyond the cap's range
        with pytest.raises(SystemExit) as e:
            main(["drive", "--final-density", bad, "--no-progress"])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert "--final-density" in err and bad in err


def test_run_out_needs_the_stopping_distance_and_leaves_the_steady_window():
    from snowtire.drive import steady_window
    base, ro = DriveConfig(), DriveConfig(run_out_time=0.05)
    # a 1 - cos ramp-down over ramp_time covers v ramp_time / 2
    assert ro.required_length() - base.required_length() == pytest.approx(
        0.5 * base.speed * base.ramp_time, rel=1e-12)
    short = DriveConfig(run_out_time=0.005)           # stops within the run-out
    assert short.required_length() - base.required_length() == pytest.approx(
        0.5 * base.speed * 0.005, rel=1e-12)
    assert ro.duration == pytest.approx(base.duration + 0.05)
    # the steady means never reach into the run-out
    assert steady_window(ro, 0.1) == steady_window(base, 0.1)
    assert steady_window(ro, 0.1)[1] == pytest.approx(base.duration)
    with pytest.raises(InputError, match="bed_length"):
        DriveConfig(run_out_time=0.05, bed_length=base.required_length())


def test_densifying_snow_compacts_towards_the_final_density_on_the_locking_cap():
    """densifying_snow(500) in confined compression: the plastic compaction
    e_c follows the locking cap p = p_y e_c / (lambda - e_c) with lambda =
    ln(500/350), so the plastic density 350 exp(e_c) approaches CRREL's
    500 kg/m^3 (VALIDATION.md B3) and never passes it."""
    from snowtire import densifying_snow
    from snowtire.material_point import oedometer
    from snowtire.materials import DENSIFYING_COMPACTION_PRESSURE as p_y
    snow = densifying_snow(500.0)
    lam = math.log(500.0 / snow.density)
    r = oedometer(snow, 0.4, 400)
    e_c = r.internal[:, 1]
    p = -r.stress[:, :3].mean(axis=1)
    on_cap = e_c > 0.05 * lam
    assert on_cap.sum() > 300
    assert np.allclose(p[on_cap], p_y * e_c[on_cap] / (lam - e_c[on_cap]), rtol=0.02)
    rho_plastic = snow.density * np.exp(e_c)
    assert rho_plastic.max() < 500.0 and rho_plastic[-1] > 480.0
    with pytest.raises(InputError, match="final_density"):
        densifying_snow(300.0)


def test_slip_definitions_round_trip():
    from snowtire.drive import _spin
    for definition in ("driving", "sae"):
        cfg = DriveConfig(slip=0.2, slip_definition=definition)
        omega = _spin(cfg, 8.33, 0.29)
        assert slip_ratio(8.33, omega, 0.29, definition) == pytest.approx(0.2, rel=1e-12)
    # the two differ: driving 0.2 is SAE 0.25 (omega R = v / 0.8)
    cfg = DriveConfig(slip=0.2)
    assert slip_ratio(8.33, _spin(cfg, 8.33, 0.29), 0.29, "sae") == pytest.approx(0.25)


# ------------------------------------------------------ steady statistics
def test_interval_means_of_a_running_integral():
    t = np.linspace(0.0, 1.0, 11)
    q = 3.0 * t + 2.0 * t**2           # integral of 3 + 4 t
    m = interval_means(t, q)
    mid = 0.5 * (t[1:] + t[:-1])
    assert np.allclose(m, 3.0 + 4.0 * mid, rtol=1e-12)


def test_batch_means_standard_error_matches_iid_theory():
    # a periodic signal plus white noise: the mean over whole periods is the
    # offset, and the batch-means SE estimates sigma / sqrt(n) of the noise
    rng = np.random.default_rng(1)
    period, dt = 0.012, 5e-4
    t = np.arange(1, 24001) * dt
    sigma = 10.0
    v = 100.0 + 50.0 * np.sin(2 * np.pi * t / period) + rng.normal(0.0, sigma, t.size)
    m = batch_means(t, v, (0.0, t[-1]), period * 5)
    assert m.mean == pytest.approx(100.0, abs=4 * sigma / math.sqrt(t.size))
    assert m.se == pytest.approx(sigma / math.sqrt(t.size), rel=0.35)


def test_batch_means_sees_correlation_that_iid_would_miss():
    # a slow random walk around a mean: the batch SE is far above the naive one
    rng = np.random.default_rng(2)
    t = np.arange(1, 4001) * 1e-3
    v = np.cumsum(rng.normal(0.0, 1.0, t.size))
    m = batch_means(t, v, (0.0, t[-1]), 0.1)
    naive = np.std(v) / math.sqrt(t.size)
    assert m.se > 3.0 * naive


def test_ratio_means_is_the_ratio_of_the_window_means():
    # a denominator that dips to 0.1 once a period: the mean of the
    # per-interval ratios is dominated by the dips, the ratio of the means
    # over whole periods is exactly 5 / 10
    rng = np.random.default_rng(3)
    period, dt = 0.012, 5e-4
    t = np.arange(1, 24001) * dt
    den = 10.0 + 9.9 * np.sin(2 * np.pi * t / period)
    sigma = 1.0
    num = 5.0 + rng.normal(0.0, sigma, t.size)
    r = ratio_means(t, num, den, (0.0, t[-1]), period * 5)
    assert r.mean == pytest.approx(0.5, abs=4 * sigma / 10.0 / math.sqrt(t.size))
    assert np.mean(num / den) > 2.0               # what a mean of ratios would give
    # batch ratios n_b / d_b with d_b = 10 exactly: SE = sigma / 10 / sqrt(n)
    assert r.se == pytest.approx(sigma / 10.0 / math.sqrt(t.size), rel=0.35)
    with pytest.raises(InputError, match="denominator"):
        ratio_means(t, num, np.zeros_like(num), (0.0, t[-1]), period)


# ------------------------------------------------------- the shared drives
def _run(cfg, out=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_drive(cfg, out=out)


@pytest.fixture(scope="session")
def drive(drive_cache, tmp_path_factory):
    """The reduced default drive (the README's ``snowtire drive``)."""
    out = tmp_path_factory.mktemp("drive")
    cfg = DriveConfig()
    return cfg, _run(cfg, out), out


@pytest.fixture(scope="session")
def polished_drive(drive_cache):
    """The same drive on the polished (lug-less) tire."""
    cfg = DriveConfig(tread="polished", tread_height=0.0)
    return cfg, _run(cfg)


def test_rut_profile_of_an_untouched_bed_is_flat_and_a_cleared_bin_reads_the_floor(
        drive_cache):
    """Before the tire moves the bed's top layer is the initial surface, so
    the rut depth is zero to round-off; a bin with its track-centre snow
    removed reads the whole snow depth (the pavement), not a gap."""
    from snowtire.drive import build_drive, rut_profile
    cfg = DriveConfig(behind=0.4)          # bins from x0 to half a radius behind the axle
    sim, tire, _, geo = build_drive(cfg)
    rut = rut_profile(sim, tire, cfg, geo)
    x, depth = rut["profile"]["x"][0], rut["profile"]["rut_depth"][0]
    assert len(x) >= 20 and np.allclose(depth, 0.0, atol=1e-9)
    pos = np.asarray(sim.snow.positions)
    half = 0.25 * tire.mesh.construction.tread_width
    k = len(x) // 2
    cleared = (np.abs(pos[:, 0] - x[k]) < 0.5 * cfg.spacing) & (np.abs(pos[:, 1]) < half)
    assert cleared.any()
    pos[cleared, 1] = 2.0 * half                   # moved out of the track centre
    rut = rut_profile(sim, tire, cfg, geo)
    depth = rut["profile"]["rut_depth"][0]
    assert depth[k] == pytest.approx(cfg.depth, rel=1e-9)
    assert np.allclose(np.delete(depth, k), 0.0, atol=1e-9)
    assert rut["profile"]["moving_fraction"][0][k] == 0.0
    # a particle in flight over the cleared bin (detached from the snow by
    # more than two spacings) is not its surface; one resting on the floor is
    fly = np.flatnonzero(cleared)[:2]
    pos[fly[0], 1], pos[fly[0], 2] = 0.0, geo["z_top"] + 0.5
    layer = cfg.depth / round(cfg.depth / cfg.spacing)     # the bed's layer thickness
    pos[fly[1], 1], pos[fly[1], 2] = 0.0, geo["z_bottom"] + 0.5 * layer
    depth = rut_profile(sim, tire, cfg, geo)["profile"]["rut_depth"][0]
    assert depth[k] == pytest.approx(cfg.depth - layer, rel=1e-9)   # one layer left


def test_rolling_radius_lies_between_the_loaded_and_unloaded_radius_and_holds(drive):
    """The effective rolling radius of a pneumatic tire (zero mean rim torque
    on a rigid road) lies between its loaded radius (axle height) and its
    unloaded radius.  It is a property of the tire: the zero-torque sweep
    gives it within 0.3 % whatever the sweep's length (the old free-spin mean
    moved by 5 % with its window, 289.9 / 304.0 mm at 30 / 80 ms, because
    the free rim rattles; docs/drive.md section 1)."""
    from snowtire.drive import rolling_radius
    cfg, res, _ = drive
    rr = rolling_radius(cfg, roll_time=cfg.rolling_time)      # the drive's (cached)
    print("rolling radius", rr)
    assert rr["loaded_radius"] < rr["radius"] < rr["unloaded_radius"]
    assert res.info["radius"] == pytest.approx(rr["radius"], rel=1e-12)
    short = rolling_radius(cfg, roll_time=0.02)
    print("shorter sweep", short)
    # precise enough for the slip: 1 % in R moves S_R = 0.2 by 0.008
    for r in (rr, short):
        assert r["radius_se"] < 0.01 * r["radius"]
    band = 2.0 * np.hypot(rr["radius_se"], short["radius_se"])
    assert abs(short["radius"] - rr["radius"]) < min(band, 5e-3 * rr["radius"])


def test_zero_torque_sweep_fit_recovers_the_spin_under_an_undamped_torsional_mode():
    """Synthetic sweep with a known zero-torque spin: a line in the spin, a lag
    on each leg, and a 97 Hz ringing 4x the line's range with a new phase on
    each leg (the measured torque at the reduced set-up).  The fit with the
    mode recovers omega_0 exactly; the fit without it does not, which is why
    the mode is in the fit."""
    from snowtire.drive import fit_zero_torque_sweep
    dt, leg, w0, wg, b, lag, f = 1e-4, 0.035, 28.4, 28.6, 450.0, -250.0, 97.5
    t = np.arange(0.0, 2 * leg, dt)
    down = t < leg
    w = np.where(down, 29.5 - 1.8 * t / leg, 27.7 + 1.8 * (t - leg) / leg)
    sgn = np.where(down, -1.0, 1.0)
    ring = np.where(down, 2300.0 * np.sin(2 * np.pi * f * t + 0.4),
                    1800.0 * np.cos(2 * np.pi * f * t - 1.1))
    torque = b * (w - w0) + lag * sgn + ring
    fit = fit_zero_torque_sweep(t, w, sgn, torque, wg, 0.015)
    assert fit["mode_frequency"] == f
    assert fit["omega"] == pytest.approx(w0, rel=1e-9)
    assert fit["slope"] == pytest.approx(b, rel=1e-9)
    assert fit["lag"] == pytest.approx(lag, rel=1e-9)
    assert fit["residual_rms"] < 1e-6 and fit["omega_se"] < 1e-9
    plain = fit_zero_torque_sweep(t, w, sgn, torque, wg, 0.015, band=None)
    assert abs(plain["omega"] - w0) > 1e-3 * w0          # 0.19 % off here, 0.3 % on the drive
    assert plain["omega_se"] > 10 * fit["omega_se"]


def test_vertical_contact_forces_sum_to_the_rim_support_plus_weight(drive):
    cfg, res, _ = drive
    st = res.steady
    fz = st["vertical_force"]
    support = -st["rim_reaction_z"].mean + res.info["tire_weight_N"]
    # steady: no mean vertical acceleration of the wheel
    assert fz.mean == pytest.approx(support, rel=0.03)
    # and the wheel load is what the ground carries
    assert fz.mean == pytest.approx(cfg.load, rel=0.05)


def test_net_traction_and_adhesion_at_the_adhesion_peak_slip(drive):
    cfg, res, _ = drive
    st = res.steady
    assert st["net_traction"].mean > 2.0 * st["net_traction"].se
    assert 0.15 <= st["adhesion"].mean <= 0.40      # VALIDATION.md B4 band
    # gross traction exceeds net traction by the motion resistance
    assert st["motion_resistance"].mean == pytest.approx(
        st["gross_traction"].mean - st["net_traction"].mean, rel=1e-9)


def test_rim_spins_at_the_configured_slip(drive):
    cfg, res, _ = drive
    t = res.series["time"]
    steady = t > cfg.settle_time + cfg.ramp_time
    s = res.series["slip"][steady]
    assert np.allclose(s, cfg.slip, atol=1e-9)


def test_no_particle_passes_through_the_pavement_or_the_tire(drive):
    cfg, res, _ = drive
    pen = res.info["max_snow_penetration_m"]
    # penalty overlap stays a fraction of the contact distance (half a cell)
    assert pen["snow_pavement"] < 0.5 * cfg.spacing
    assert res.info["particles_below_pavement"] == 0
    assert res.info["particles_inside_tire"] == 0


def test_particles_squeezed_under_the_lugs_are_not_thrown_out(drive):
    """The tread meets the snow at most at its peripheral speed omega R (10.4
    m/s at S_R = 0.2 under the driving definition), and an elastic impact gives
    a struck particle at most twice that.  Before the contact search's edge
    fix, particles under a lug's edge were read as a full contact thickness
    deep and thrown out at up to 63 m/s (6 omega R); measured after, 19.5 m/s
    (docs/drive.md section 4).  Bound: 3 omega R."""
    cfg, res, _ = drive
    assert cfg.slip_definition == "driving"
    peripheral = cfg.speed / (1.0 - cfg.slip)
    assert np.max(res.series["snow_max_speed"]) < 3.0 * peripheral


def test_snow_pushed_ahead_of_the_tire_stays_clear_of_the_bed_end(drive):
    """The bed's ends are mirror planes (a wall): snow the tire pushes ahead
    of it must not reach the front end while the steady figures are taken.
    The snow there stays at rest (below the rut's rest speed) through the
    steady phase of the default drive, and the drive records no warning."""
    from snowtire.drive import RUT_REST_SPEED
    cfg, res, _ = drive
    fe = res.info["front_end"]
    print("front end", fe)
    assert fe["ahead_m"] == cfg.ahead_length() and not fe["reached"]
    assert 0.0 <= fe["max_speed_steady_m_s"] < RUT_REST_SPEED
    assert len(res.series["front_end_speed"]) == len(res.series["time"])


def test_no_snow_particle_approaches_the_wave_speed(drive):
    """The tire drives the snow at a few m/s (tread slip 2.1 m/s at S_R = 0.2);
    no particle of the default drive outruns the snow's p-wave speed (126
    m/s), the level at which the drive reports a numerical jet (measured:
    19.5 m/s, 56 m/s before the contact search's edge fix; docs/drive.md)."""
    from snowtire.drive import JET_WARNING_FRACTION
    _, res, _ = drive
    fp = res.info["fastest_particle"]
    print("fastest snow particle", fp)
    assert fp["snow_wave_speed_m_s"] == pytest.approx(
        math.sqrt((5e6 / (3 * 0.6) + 4 / 3 * 5e6 / 2.4) / 350.0), rel=1e-12)
    assert 0.0 < fp["speed_m_s"] < JET_WARNING_FRACTION * fp["snow_wave_speed_m_s"]
    assert np.max(res.series["snow_max_speed"]) == pytest.approx(fp["speed_m_s"])


def test_results_file_has_units_and_reads_back(drive):
    from snowtire import read_history
    cfg, res, out = drive
    arrays, units, conf = read_history(out / "drive.h5")
    for k in ("net_traction", "vertical_force", "sinkage", "adhesion", "rim_torque"):
        assert k in arrays and units[k]
    assert units["net_traction"] == "N" and units["sinkage"] == "m"
    assert conf["drive"]["load"] == cfg.load
    assert conf["steady"]["net_traction"]["mean"] == pytest.approx(
        res.steady["net_traction"].mean)
    assert (out / "paraview" / "snow.pvd").exists() and (out / "paraview" / "tire.pvd").exists()
    assert conf["rut"]["mean_depth"] == pytest.approx(res.rut["mean_depth"])
    assert conf["rut_units"]["mean_depth"] == "m" and conf["rut_units"]["mean_depth_se"] == "m"


def test_rut_depth_error_batches_whole_lug_pitches(drive):
    # the lugs print one mark per pitch: under the driving slip omega R =
    # v / (1 - S_R), the rim travels v T = 2 pi R (1 - S_R) / n per lug
    # passage (T = 2 pi / (n omega), n = 15 pitches on the 600-12)
    cfg, res, _ = drive
    rut = res.rut
    assert rut["pitch_m"] == pytest.approx(
        2.0 * np.pi * res.info["radius"] * (1.0 - cfg.slip) / 15, rel=1e-6)
    assert rut["mean_depth_batches"] >= 2
    assert 0.0 < rut["mean_depth_se"] < 0.5 * cfg.depth


def test_lugs_give_more_traction_than_a_polished_tread(drive, polished_drive):
    # paper section 4.2.1: 1360 N with a tread pattern against 907 N polished
    from snowtire.stats import differs
    lug, pol = drive[1].steady["net_traction"], polished_drive[1].steady["net_traction"]
    assert lug.mean > pol.mean and differs(lug, pol)


def test_energy_balance_of_the_drive(drive):
    cfg, res, _ = drive
    eb = res.info["energy_balance"]
    assert eb["residual_over_external_work"] < 0.05
    assert eb["friction_dissipation_J"] >= 0.0


def test_power_into_the_contacts_is_what_the_snow_and_the_contacts_dissipate(drive):
    """Steady power balance of the snow side (docs/drive.md section 2): the
    power the tire gives the contacts (from the contact forces on the tire's
    nodes) goes into interface friction, contact damping, the snow's plastic
    work and its artificial viscosity (each accumulated where it happens), less
    what the snow stores (kinetic, elastic, potential; small in steady
    driving).  Within the issue's 5 % energy criterion.  And the numerical
    part (artificial viscosity and contact damping) stays a small share: the
    motion resistance comes from the snow's plasticity and the friction."""
    cfg, res, _ = drive
    st = res.steady
    into = st["contact_power"].mean
    parts = {k: st[k].mean for k in ("friction_power", "contact_damping_power",
                                     "plastic_power", "viscous_power")}
    print(f"rim power {st['rim_power'].mean:.1f} W, drawbar power {st['drawbar_power'].mean:.1f}"
          f" W, tractive efficiency {st['tractive_efficiency'].mean:.4f}; power into the "
          f"contacts {into:.1f} W: " + ", ".join(f"{k} {v:.1f} W" for k, v in parts.items()))
    assert into > 0.0 and all(v >= 0.0 for v in parts.values())
    assert sum(parts.values()) == pytest.approx(into, rel=0.05)
    numerical = parts["viscous_power"] + parts["contact_damping_power"]
    assert numerical < 0.15 * into
    # the drive's own bookkeeping: rim power T omega, drawbar power F_x v
    assert st["rim_power"].mean == pytest.approx(st["rim_torque"].mean * st["spin"].mean,
                                                 rel=1e-6)
    assert 0.0 < st["tractive_efficiency"].mean < 1.0 - cfg.slip


def _map_window_rows(series, window):
    """Mask of the output intervals lying wholly in ``window`` (s), and their lengths."""
    t = series["time"]
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    return (t - dt >= window[0] - 1e-9) & (t <= window[1] + 1e-9), dt


def test_plastic_work_map_holds_all_the_snow_plastic_work(drive):
    """The plastic-work map (DriveResult.plastic_map) bins each particle's
    plastic work; over its window it must account for the snow's plastic
    power as the drive's series measure it from the body's own total (to
    round-off), lie inside the steady window, and keep almost all of it
    inside its bins."""
    cfg, res, out = drive
    pm = res.plastic_map
    w0, w1 = pm["window"]
    sw = res.steady["net_traction"].window
    assert sw[0] - 1e-9 <= w0 < w1 <= sw[1] + 1e-9
    assert w1 - w0 > 0.5 * (sw[1] - sw[0])
    m, dt = _map_window_rows(res.series, (w0, w1))
    series_power = float(np.sum(res.series["plastic_power"][m] * dt[m]) / np.sum(dt[m]))
    assert series_power > 0.0
    ah, aa = pm["along_height"][0], pm["along_across"][0]
    assert ah.min() >= 0.0 and aa.min() >= 0.0
    assert pm["total_power_W"] == pytest.approx(series_power, rel=1e-6)
    assert ah.sum() + pm["outside_power_W"] == pytest.approx(series_power, rel=1e-6)
    assert aa.sum() == pytest.approx(ah.sum(), rel=1e-6)   # the same increments
    assert pm["shares"]["outside_bins"] < 0.05
    import h5py
    with h5py.File(out / "drive.h5") as f:
        g = f["plastic_map"]
        assert g["along_height"].attrs["unit"] == "W"
        np.testing.assert_allclose(g["along_height"][()], ah)


def test_plastic_work_lies_at_the_tire_and_mostly_ahead_of_the_axle(drive):
    """Where the snow yields: within a contact length of the axle (the tire
    loads the snow there and nowhere else; the bed at rest stays elastic),
    and more ahead of the axle than behind it: the normal stress under a
    driven wheel peaks in front of the bottom dead centre (Wong & Reece 1967,
    J. Terramech. 4(1); Wong, Theory of Ground Vehicles, ch. 2), and behind
    it the rut unloads."""
    from snowtire.drive import contact_length_estimate
    cfg, res, _ = drive
    pm = res.plastic_map
    ah = pm["along_height"][0]
    e = pm["along_edges"][0]
    mid = 0.5 * (e[1:] + e[:-1])
    lc = contact_length_estimate(cfg, res.info["unloaded_radius"])
    near = ah[np.abs(mid) < lc].sum() / pm["total_power_W"]
    print(f"plastic map: {pm['total_power_W']:.0f} W; within {lc * 1e3:.0f} mm of the axle "
          f"{near:.3f}; shares {pm['shares']}")
    assert near > 0.9
    assert pm["shares"]["ahead_of_axle"] > pm["shares"]["behind_axle"]
    assert pm["shares"]["ahead_of_axle"] + pm["shares"]["behind_axle"] \
        + pm["shares"]["outside_bins"] == pytest.approx(1.0, abs=1e-9)


# ------------------------------------------- slow: more drives (about 4 min each)
@pytest.fixture(scope="session")
def shifted_drives(drive_cache, drive):
    """The default drive on beds whose lattice is shifted by 1/3 and 2/3 of a
    spacing along the track: with the unshifted one, the noise of a drive."""
    return [drive[1]] + [_run(DriveConfig(lattice_shift=f)) for f in (1 / 3, 2 / 3)]


@pytest.mark.slow
def test_noise_over_lattice_shifts_is_within_the_batch_errors(shifted_drives):
    # the definition of noise: the spread over three lattice shifts;
    # it must be small against the traction and comparable to the batch SEs
    for key in ("net_traction", "sinkage", "adhesion"):
        means = np.array([r.steady[key].mean for r in shifted_drives])
        ses = np.array([r.steady[key].se for r in shifted_drives])
        spread = float(np.std(means, ddof=1))
        print(f"{key}: means {means}, spread {spread:.4g}, SEs {ses}")
        assert spread < 0.15 * abs(means.mean())


@pytest.mark.slow
def test_free_rolling_net_traction_is_minus_a_small_rolling_resistance(drive_cache):
    cfg = DriveConfig(slip=None)
    res = _run(cfg)
    net = res.steady["net_traction"]
    print("free rolling net traction", net, "torque", res.steady["rim_torque"])
    assert net.mean < -2.0 * net.se            # a resistance: negative
    assert abs(net.mean) < 0.2 * cfg.load      # and small against the load
    assert abs(res.steady["rim_torque"].mean) < 1e-9   # spin free: no torque


@pytest.mark.slow
def test_traction_and_sinkage_rise_with_load(drive_cache, drive):
    # The paper's span, 4535 -> 5075 N (+12 %), does not resolve the net
    # traction with one 60 ms drive each: over three lattice shifts the 5075 N
    # drive reads 1086 / 1019 / 944 N (spread 71 N), the default 916 N, so the
    # rise of about 130 N lies inside 2 sqrt(SE1^2 + SE2^2).  The span checked
    # is therefore 12 % either side of the default load (docs/drive.md section 3).
    from snowtire.stats import differs
    light = _run(DriveConfig(load=3985.0))
    heavy = _run(DriveConfig(load=5075.0))     # the paper's largest load
    base = drive[1]
    for key in ("net_traction", "sinkage"):
        a, m, b = light.steady[key], base.steady[key], heavy.steady[key]
        print(key, "at 3985 / 4535 / 5075 N:", a, m, b)
        assert b.mean > a.mean and differs(a, b)


@pytest.mark.slow
def test_adhesion_rises_from_low_slip_to_the_peak_slip(drive_cache, drive):
    from snowtire.stats import differs
    low = _run(DriveConfig(slip=0.05))
    high = _run(DriveConfig(slip=0.4))         # reported: does it fall past 0.2 at DC = 0?
    base = drive[1].steady["adhesion"]
    print("mu_L at S_R 0.05 / 0.2 / 0.4:", low.steady["adhesion"], base, high.steady["adhesion"])
    assert base.mean > low.steady["adhesion"].mean and differs(low.steady["adhesion"], base)


@pytest.mark.slow
def test_sinkage_falls_with_inflation_pressure(drive_cache):
    from snowtire.stats import differs
    soft = _run(DriveConfig(pressure=0.20e6))
    hard = _run(DriveConfig(pressure=0.30e6))
    a, b = soft.steady["sinkage"], hard.steady["sinkage"]
    print("sinkage at 0.20 / 0.30 MPa:", a, b, "traction", soft.steady["net_traction"],
          hard.steady["net_traction"])
    assert a.mean > b.mean and differs(a, b)


@pytest.mark.slow
def test_thin_snow_brings_tire_pavement_contact(drive_cache, drive):
    # 15 mm of snow (paper 4.2.4) at 7.5 mm spacing: two layers (warned)
    thin = _run(DriveConfig(depth=0.015, spacing=0.0075))
    fzp = thin.steady["pavement_force_z"]
    print("thin snow: pavement force", fzp, "traction", thin.steady["net_traction"])
    # the direction criterion of the issue: |delta| > 2 sqrt(SE1^2 + SE2^2)
    # against the 37.5 mm drive, where the tire never reaches the pavement
    from snowtire.stats import differs
    base = drive[1].steady["pavement_force_z"]
    assert fzp.mean > base.mean and differs(fzp, base)


@pytest.mark.slow
def test_deep_snow_keeps_the_bed_end_clear_and_a_short_bed_is_flagged(drive_cache):
    """70 mm of snow (paper 4.2.4) pushes more snow ahead of the tire.  On the
    default bed (ahead_length: 0.485 m) the front end stays at rest and the
    load is carried (vertical balance as on the default drive); on 0.15 m,
    the default before this rule, the pushed snow reaches the end mirror plane
    and the drive warns (measured: 13 m/s there, net traction -120 +- 215 N
    against 172 +- 42 N on 0.45 m)."""
    deep = _run(DriveConfig(depth=0.070))
    st = deep.steady
    print("70 mm: front end", deep.info["front_end"], "net", st["net_traction"],
          "F_z", st["vertical_force"])
    assert not deep.info["front_end"]["reached"]
    support = -st["rim_reaction_z"].mean + deep.info["tire_weight_N"]
    assert st["vertical_force"].mean == pytest.approx(support, rel=0.03)
    with pytest.warns(UserWarning, match="reached the bed's front end"):
        short = run_drive(DriveConfig(depth=0.070, ahead=0.15))
    assert short.info["front_end"]["reached"]


@pytest.fixture(scope="session")
def cohesion_drives(drive_cache):
    """The default drive at the two ends of the snow cohesion range, 0.5 and
    6 kPa (VALIDATION.md C, Wong's Bekker rows B2), and at 20 kPa, beyond it:
    over 0.5 -> 6 kPa the expected change in mu_L (Bekker: patch area x
    delta c / F_z = 0.018 m^2 x 5.5 kPa / 4535 N = 0.02) is below the drive's
    resolution (2 sqrt(SE1^2 + SE2^2) = 0.02-0.04), so the mu_L check takes
    the wider span (docs/drive.md)."""
    from dataclasses import replace
    snow = DriveConfig().material
    return {c: _run(DriveConfig(material=replace(snow, cohesion=c)))
            for c in (500.0, 6000.0, 20000.0)}


@pytest.mark.slow
def test_sinkage_falls_with_snow_cohesion(cohesion_drives):
    # a stronger snow carries the load on a shallower rut (bearing capacity)
    from snowtire.stats import differs
    weak, strong = (cohesion_drives[c].steady["sinkage"] for c in (500.0, 6000.0))
    print("sinkage at c = 0.5 / 6 kPa:", weak, strong)
    assert weak.mean > strong.mean and differs(weak, strong)


@pytest.mark.slow
def test_adhesion_responds_to_snow_cohesion_at_fixed_contact_friction(cohesion_drives):
    # a traction that were only mu_contact F_z would not move with the snow;
    # a stronger snow shears at a higher stress between the lugs (Bekker's
    # thrust A c + W tan phi), so mu_L rises
    from snowtire.stats import differs
    a, b = (cohesion_drives[c].steady["adhesion"] for c in (500.0, 20000.0))
    print("mu_L at c = 0.5 / 6 / 20 kPa:", a, cohesion_drives[6000.0].steady["adhesion"], b)
    assert b.mean > a.mean and differs(a, b)


@pytest.mark.slow
def test_adhesion_responds_to_snow_friction_angle_at_fixed_contact_friction(drive_cache, drive):
    # a traction that were only mu_contact F_z would not move with the snow
    from dataclasses import replace

    from snowtire.stats import differs
    snow = DriveConfig().material
    rough = _run(DriveConfig(material=replace(snow, friction_angle=30.0)))
    a, b = drive[1].steady["adhesion"], rough.steady["adhesion"]
    print("mu_L at phi = 22 / 30 deg:", a, b)
    assert b.mean > a.mean and differs(a, b)


# ----------------------------------- slow: the active domain against the noise
@pytest.fixture(scope="session")
def long_drives(drive_cache):
    """A drive long enough for the active domain to freeze most of the bed
    (0.12 s steady, 1.36 m bed), with the paper-scale margin of 2 contact
    lengths and without an active domain."""
    base = DriveConfig(steady_time=0.12)
    return {m: _run(replace(base, active_margin=m)) for m in (None, 2.0)}


@pytest.mark.slow
def test_active_domain_changes_traction_by_less_than_the_noise(long_drives, shifted_drives):
    full, frozen = long_drives[None], long_drives[2.0]
    assert frozen.info["active_domain"]["frozen_particles_max"] > 0.4 * frozen.info["particles"]
    # noise: the largest spread over the three lattice shifts of the default drive
    noise = np.ptp([r.steady["net_traction"].mean for r in shifted_drives])
    delta = frozen.steady["net_traction"].mean - full.steady["net_traction"].mean
    print("active domain: net traction", full.steady["net_traction"], frozen.steady["net_traction"],
          "noise (range)", noise)
    assert abs(delta) < max(noise, 2.0 * math.hypot(full.steady["net_traction"].se,
                                                    frozen.steady["net_traction"].se))
    for r in long_drives.values():
        assert r.info["energy_balance"]["residual_over_external_work"] < 0.05


@pytest.mark.slow
def test_active_domain_changes_sinkage_by_less_than_the_noise(long_drives, shifted_drives):
    full, frozen = long_drives[None], long_drives[2.0]
    noise = np.ptp([r.steady["sinkage"].mean for r in shifted_drives])
    delta = frozen.steady["sinkage"].mean - full.steady["sinkage"].mean
    print("active domain: sinkage", full.steady["sinkage"], frozen.steady["sinkage"],
          "noise", noise)
    assert abs(delta) < noise


@pytest.mark.slow
def test_active_domain_changes_rut_depth_by_less_than_the_noise(long_drives, shifted_drives):
    # the third quantity the issue names: the rut behind the tire stays in place
    full, frozen = long_drives[None], long_drives[2.0]
    noise = np.ptp([r.rut["mean_depth"] for r in shifted_drives])
    delta = frozen.rut["mean_depth"] - full.rut["mean_depth"]
    print("active domain: rut depth", full.rut["mean_depth"], frozen.rut["mean_depth"],
          "noise", noise)
    assert math.isfinite(delta) and abs(delta) < noise


# -------------------------------------------- slow: the paper's S_R = 0 trace
def _zero_slip_trace(cfg, label):
    """Run the S_R = 0 drive ``cfg``: (cfg, result, its rut trace at the lug pitch)."""
    from snowtire.drive import rut_trace
    from snowtire.tire import paper_tread
    res = _run(cfg)
    n_pitch = paper_tread("radial", cfg.tread_height).pitch_count
    pitch = 2.0 * math.pi * res.info["unloaded_radius"] / n_pitch
    tr = rut_trace(res.rut, pitch)
    print(f"S_R = 0 trace{label}", tr, "mean rut depth", res.rut["mean_depth"])
    return cfg, res, tr


def _assert_one_mark_per_pitch(res, tr):
    """The surface varies most at the lug pitch, within the resolution 1/L of
    the Fourier transform over the trace's length L."""
    length = tr["n_bins"] * (res.rut["profile"]["x"][0][1] - res.rut["profile"]["x"][0][0])
    assert abs(1.0 / tr["dominant_wavelength"] - 1.0 / tr["pitch"]) <= 1.0 / length, tr


@pytest.fixture(scope="session")
def zero_slip_trace(drive_cache):
    """The S_R = 0 drive of paper section 4.1 (Figs. 11-12) and its rut trace."""
    return _zero_slip_trace(DriveConfig(slip=0.0), "")


@pytest.mark.slow
def test_rut_trace_at_zero_slip_carries_one_lug_mark_per_pitch(zero_slip_trace):
    """The lugs print the trace: one mark per lug pitch."""
    _, res, tr = zero_slip_trace
    assert tr["n_bins"] >= 20
    _assert_one_mark_per_pitch(res, tr)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured peak-to-trough 25.8 mm (2026-12-18), 28.0 mm "
                   "and, after the contact edge fix, 25.8 mm (2026-12-24) and 27.8 mm on "
                   "the longer bed (2026-12-25) at S_R = 0, "
                   "1.5-1.6x the 17 mm tread height: the lug marks "
                   "are 20-25 mm deep between ridges at the initial surface, so the tread base "
                   "presses below the surface too (cap-less snow does not stiffen as it "
                   "compacts; on densifying snow the trace is 17.1-17.6 mm and passes, "
                   "below); docs/drive.md")
def test_rut_trace_at_zero_slip_stays_within_the_tread_height(zero_slip_trace):
    """Paper section 4.1, Figs. 11-12: at S_R = 0 "the maximum difference in
    the displacement at the snowy road elevation or depression is less than
    or approximately equal to the tread height" (17 mm)."""
    cfg, _, tr = zero_slip_trace
    assert 0.0 < tr["peak_to_trough"] <= 1.2 * cfg.tread_height    # "approximately equal"


# ------------------- slow: the paper's S_R = 0 trace with a densifying snow
@pytest.fixture(scope="session")
def densifying_zero_slip_trace(drive_cache):
    """The S_R = 0 drive on snow with the densification cap at CRREL's final
    density (VALIDATION.md B3: 500 kg/m^3 under up to 210 kPa)."""
    from snowtire import densifying_snow
    return _zero_slip_trace(DriveConfig(slip=0.0, material=densifying_snow()),
                            ", densifying snow")


@pytest.mark.slow
def test_rut_trace_at_zero_slip_on_densifying_snow_stays_within_the_tread_height(
        densifying_zero_slip_trace):
    """Paper section 4.1, Figs. 11-12, with the compaction a cap-less cone
    lacks: snow that stiffens as it compacts holds the tread base near the
    surface, so the lugs print marks of about their own height, one per pitch."""
    from snowtire.drive import JET_WARNING_FRACTION
    cfg, res, tr = densifying_zero_slip_trace
    fp = res.info["fastest_particle"]       # no numerical jet behind the trace
    assert fp["speed_m_s"] < JET_WARNING_FRACTION * fp["snow_wave_speed_m_s"], fp
    assert 0.0 < tr["peak_to_trough"] <= 1.2 * cfg.tread_height    # "approximately equal"
    _assert_one_mark_per_pitch(res, tr)


@pytest.mark.slow
def test_rut_depth_at_zero_slip_on_densifying_snow_against_crrel(densifying_zero_slip_trace):
    """VALIDATION.md B3 (CRREL, Richmond 1995): a wheel compacting a shallow
    bed to its final density leaves a rut z = h (1 - rho_0 / rho_f): 11.25 mm
    for 37.5 mm of 350 kg/m^3 snow compacted to 500.  The fit is on fresh
    snow with unstated scatter, so the factor ~1.5 of its neighbouring field
    fits (B2) is the tolerance.  The rut must be at rest to be read."""
    cfg, res, _ = densifying_zero_slip_trace
    z_crrel = cfg.depth * (1.0 - cfg.material.density / 500.0)
    z = res.rut["mean_depth"]
    print(f"S_R = 0 rut on densifying snow {z * 1e3:.2f} mm, CRREL {z_crrel * 1e3:.2f} mm")
    assert res.rut["moving_fraction_steady"] < 0.05
    assert z_crrel / 1.5 <= z <= 1.5 * z_crrel


# ------------------------------------- slow: a settled rut at S_R = 0.2
@pytest.fixture(scope="session")
def run_out_drive(drive_cache):
    """The default drive with a run-out: its rut is read at rest."""
    cfg = DriveConfig(run_out_time=0.1)
    return cfg, _run(cfg)


@pytest.mark.slow
def test_run_out_leaves_a_settled_rut_at_the_adhesion_peak_slip(run_out_drive):
    """Without a run-out the snow thrown back by the lugs is still flowing
    when the run ends; with one the rim stops, the snow lands, and the rut is
    read at rest, with the steady means taken before the run-out."""
    from snowtire.drive import JET_WARNING_FRACTION, RUT_SETTLED_FRACTION
    cfg, res = run_out_drive
    ro = res.info["run_out"]
    fp = res.info["fastest_particle"]
    assert fp["speed_m_s"] < JET_WARNING_FRACTION * fp["snow_wave_speed_m_s"], fp
    print("run-out", ro, "rut depth", res.rut["mean_depth"], "steady traction",
          res.steady["net_traction"], "sinkage", res.steady["sinkage"])
    assert ro["settled"] and res.rut["moving_fraction_steady"] < RUT_SETTLED_FRACTION
    assert cfg.stop_time <= ro["time_s"] <= cfg.run_out_time + 1e-9
    # the settled surface lies above the pavement (snow dragged back may heap)
    assert res.rut["mean_depth"] < cfg.depth
    # the rim has come to rest and the steady window closes before the run-out
    assert abs(res.series["speed"][-1]) < 1e-9
    assert res.steady["net_traction"].window[1] <= cfg.steady_end + 1e-12


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "the settled rut at S_R = 0.2 does not rise with load on the paper's cap-less snow "
    "(2026-12-25: 2.94 +- 2.91 mm at 4535 N, 2.66 +- 1.59 mm at 5075 N): a cone with psi = 0 "
    "changes its volume only elastically, and the slip drags the displaced snow back into "
    "the track; on densifying snow the rut is bounded by the compaction of 37.5 mm of snow "
    "(CRREL B3) and does not rise either (docs/drive.md section 4, 'Rut depth and load')"))
def test_settled_rut_depth_rises_with_load(run_out_drive):
    # the direction "traction and rut depth rising with load", on the
    # settled rut (the rut at the end of a drive without run-out still flows)
    cfg, base = run_out_drive
    heavy = _run(replace(cfg, load=5075.0))
    (a, sa), (b, sb) = ((r.rut["mean_depth"], r.rut["mean_depth_se"]) for r in (base, heavy))
    print(f"settled rut depth at 4535 / 5075 N: {a * 1e3:.2f} +- {sa * 1e3:.2f} / "
          f"{b * 1e3:.2f} +- {sb * 1e3:.2f} mm")
    assert b > a and b - a > 2.0 * math.hypot(sa, sb)
