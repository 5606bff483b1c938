"""FE loads and constraints: follower pressure (VALIDATION A4 Lame cylinder),
rigid group, plate contact, mass scaling, mass damping, the assumed-strain
hourglass form in bending, bad input.  Every run goes through
``snowtire.Simulation`` (no gravity).  Budget: ~15 s."""
import numpy as np
import pytest

import snowtire as st
from snowtire import InputError, fem
from snowtire.tire import boundary_faces


def isotropic(E, nu, rho=7800.0):
    """Linear isotropic elasticity (SVK) as an OrthotropicMaterial."""
    G = E / (2 * (1 + nu))
    return fem.OrthotropicMaterial(E, E, E, nu, nu, nu, G, G, G, rho)


def block(lx, ly, lz, nx, ny, nz):
    """Structured hex block [0,lx]x[0,ly]x[0,lz]: nodes (N,3), hexes (E,8) VTK order."""
    xs, ys, zs = np.linspace(0, lx, nx + 1), np.linspace(0, ly, ny + 1), np.linspace(0, lz, nz + 1)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    nodes = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)

    def nid(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k
    hexes = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                q = [nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k)]
                hexes.append(q + [n + 1 for n in q])
    return nodes, np.array(hexes)


def annulus(a, b, nr, nt, thick):
    """Quarter annulus a < r < b, 0 < theta < 90 deg, one element thick in z."""
    r, t = np.linspace(a, b, nr + 1), np.linspace(0, np.pi / 2, nt + 1)
    R, T = np.meshgrid(r, t, indexing="ij")
    base = np.stack([R * np.cos(T), R * np.sin(T)], -1).reshape(-1, 2)
    nb = len(base)
    nodes = np.concatenate([np.c_[base, np.zeros(nb)], np.c_[base, np.full(nb, thick)]])
    hexes = []
    for i in range(nr):
        for j in range(nt):
            lo, hi = i * (nt + 1) + j, (i + 1) * (nt + 1) + j
            q = [lo, hi, hi + 1, lo + 1]
            hexes.append(q + [k + nb for k in q])
    return nodes, np.array(hexes)


def simulation(body, name="body", **kw):
    """A Simulation without gravity holding the FE body ``body`` as ``name``."""
    sim = st.Simulation(gravity=(0.0, 0.0, 0.0), dim=3, **kw)
    sim.add_fe_body(body, name)
    return sim


def run_to(body, t_end):
    sim = simulation(body)
    sim.advance(until=t_end, record_every=1000)
    return sim


@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_lame_thick_cylinder(nu):
    """A4: a = 0.1, b = 0.2 m, p = 1 MPa, E = 210 GPa, plane strain:
    u(a) = 0.9079 um at nu = 0.3; sigma_theta = A + B / r^2."""
    a, b, p, E = 0.1, 0.2, 1.0e6, 210e9
    nodes, hexes = annulus(a, b, 8, 24, 0.01)
    cp = np.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / 7800.0)
    period = 4 * np.pi * b / cp
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [isotropic(E, nu)],
                      settings=fem.FESettings(mass_damping=2 * np.pi / period))
    body.prescribe(np.arange(len(nodes)), dofs=(False, False, True))        # plane strain
    body.prescribe(np.nonzero(np.abs(nodes[:, 0]) < 1e-12)[0], dofs=(True, False, False))
    body.prescribe(np.nonzero(np.abs(nodes[:, 1]) < 1e-12)[0], dofs=(False, True, False))
    r0 = np.hypot(nodes[:, 0], nodes[:, 1])
    bf = boundary_faces(hexes)
    body.set_pressure(bf[np.all(np.abs(r0[bf] - a) < 1e-9, axis=1)], p, ramp_time=5 * period)
    run_to(body, 20 * period)
    A = p * a**2 / (b**2 - a**2)
    B = p * a**2 * b**2 / (b**2 - a**2)
    u_exact = (1 + nu) / E * ((1 - 2 * nu) * A * r0 + B / r0)
    if nu == 0.3:
        assert u_exact[np.argmin(r0)] == pytest.approx(0.9079e-6, rel=1e-4)
    x = body.view.positions
    u = np.hypot(x[:, 0], x[:, 1]) - r0
    inner = np.abs(r0 - a) < 1e-9
    assert u[inner].mean() == pytest.approx(u_exact[inner].mean(), rel=0.01)
    assert np.max(np.abs(u - u_exact)) < 0.01 * u_exact.max()
    cen = nodes[hexes].mean(axis=1)
    rc, th = np.hypot(cen[:, 0], cen[:, 1]), np.arctan2(cen[:, 1], cen[:, 0])
    s = body.view.stress
    sn, cs = np.sin(th), np.cos(th)
    s_tt = s[:, 0] * sn**2 + s[:, 1] * cs**2 - 2 * s[:, 3] * sn * cs
    assert np.max(np.abs(s_tt - (A + B / rc**2))) < 0.01 * (A + B / a**2)
    e = body.energies()
    assert e["kinetic"] < 1e-6 * e["internal"]
    balance = e["internal"] + e["hourglass"] + e["damping"] + e["kinetic"]
    assert balance == pytest.approx(e["external_work"], rel=0.01)


def test_pressure_resultants():
    """Uniform pressure: zero net force on a closed surface; p * area along
    the inward normal on one face; equal quarters on a rectangle."""
    nodes, hexes = block(0.2, 0.1, 0.05, 2, 2, 1)
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [fem.YeohMaterial(1e6)])
    faces = boundary_faces(hexes)
    body.set_pressure(faces, 1000.0)
    body.evaluate()
    f_total = body.view.forces.sum(axis=0)  # internal forces sum to zero as well
    assert np.abs(f_total).max() < 1e-9 * 1000.0 * 0.1
    top = faces[np.all(nodes[faces][:, :, 2] > 0.05 - 1e-12, axis=1)]
    body.set_pressure(top, 1000.0)
    body.evaluate()
    fz = body.view.forces[:, 2]  # unstrained: no internal force
    assert fz.sum() == pytest.approx(-1000.0 * 0.2 * 0.1, rel=1e-12)
    corner = np.nonzero(np.all(np.abs(nodes - [0.0, 0.0, 0.05]) < 1e-12, axis=1))[0][0]
    assert body.view.forces[corner, 2] == pytest.approx(-1000.0 * 0.1 * 0.05 / 4, rel=1e-12)


def test_pressure_ramp_is_smooth():
    nodes, hexes = block(0.1, 0.1, 0.1, 1, 1, 1)
    body = fem.FEBody(nodes, hexes, [0], [fem.YeohMaterial(1e6)])
    body.set_pressure(boundary_faces(hexes), 2e5, ramp_time=0.01, start_time=0.002)
    p = [body.core.pressure_at(t) for t in (0.0, 0.002, 0.007, 0.012, 0.1)]
    assert p == pytest.approx([0.0, 0.0, 1e5, 2e5, 2e5])


def test_rigid_group_rotates_rigidly():
    """Prescribed spin of the rigid group about y: its nodes keep their
    distances and follow R(omega t) exactly; the rest of the body follows."""
    nodes, hexes = block(0.1, 0.1, 0.1, 2, 2, 2)
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [fem.YeohMaterial(1e6, density=1000.0)],
                      settings=fem.FESettings(mass_damping=50.0))
    top = np.nonzero(nodes[:, 2] > 0.1 - 1e-12)[0]
    body.set_rigid(top, center=(0.05, 0.05, 0.1))
    omega = 2.0
    body.core.rigid_velocity = [0, 0, 0, 0, omega, 0]
    sim = run_to(body, 0.25 * np.pi / omega)   # 45 deg
    ang = omega * sim.time
    R = np.array([[np.cos(ang), 0, np.sin(ang)], [0, 1, 0], [-np.sin(ang), 0, np.cos(ang)]])
    assert np.allclose(body.core.rigid_rotation, R, atol=1e-12)
    expect = (nodes[top] - [0.05, 0.05, 0.1]) @ R.T + [0.05, 0.05, 0.1]
    assert np.allclose(body.view.positions[top], expect, atol=1e-12)
    assert np.all(body.view.jacobian > 0.5)


def test_plate_compression_matches_young_modulus():
    """A frictionless plate pushes the top of a block standing on a
    frictionless floor (z fixed): uniaxial stress, F = E A (delta - g) / H,
    g the penalty penetration."""
    E, nu = 1e7, 0.3
    nodes, hexes = block(0.02, 0.02, 0.04, 2, 2, 4)
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [isotropic(E, nu, 1000.0)],
                      settings=fem.FESettings(mass_damping=2000.0))
    bottom = np.nonzero(nodes[:, 2] < 1e-12)[0]
    body.prescribe(bottom, dofs=(False, False, True))
    body.prescribe([0], dofs=(True, True, False))            # no rigid drift
    top = np.nonzero(nodes[:, 2] > 0.04 - 1e-12)[0]
    sim = simulation(body, "block")
    wall = sim.add_plane((0, 0, 0.04), (0, 0, -1), name="plate", body="block", nodes=top)
    plate = wall.core
    delta, speed = 0.4e-3, 0.01
    wall.velocity = (0, 0, -speed)
    sim.advance(until=delta / speed, record_every=1000)
    wall.velocity = (0, 0, 0)
    sim.advance(duration=0.05, record_every=1000)
    pen = np.asarray(plate.penetration).mean()
    F = plate.force[2]   # tire-on-plate force along +z
    strain = (delta - pen) / 0.04
    assert F == pytest.approx(E * 0.02 * 0.02 * strain, rel=0.02)
    assert 0.0 < pen < delta   # a penalty contact: the plate travel includes it
    assert plate.n_contacts == len(top)


def cantilever_tip_deflection(nx, form, nz=1, energies=None):
    """Tip deflection of a cantilever (L/h = 10, nu = 0, nx x 1 x nz hexes)
    under a tip load over beam theory P L^3 / (3 E I); ``energies``, a dict,
    receives the final energies."""
    E, L, h, P = 1e7, 0.1, 0.01, 0.5
    nodes, hexes = block(L, h, h, nx, 1, nz)
    tip = np.nonzero(nodes[:, 0] > L - 1e-12)[0]
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [isotropic(E, 0.0, 1000.0)],
                      settings=fem.FESettings(mass_damping=200.0, hourglass_form=form))
    body.prescribe(np.nonzero(nodes[:, 0] < 1e-12)[0])
    body.view.external_forces[tip, 2] = -P / len(tip)
    run_to(body, 0.25)   # ~4 periods of the first mode, ~critically damped
    e = body.energies()
    assert e["kinetic"] < 1e-4 * e["internal"]
    if energies is not None:
        energies.update(e)
    sag = nodes[tip, 2].mean() - body.view.positions[tip, 2].mean()
    return sag / (P * L**3 / (3 * E * h**4 / 12))


def test_assumed_strain_hourglass_bends_one_element_thick_beam():
    """Cantilever one element thick (L/h = 10, nu = 0) under a tip load, with
    elements 2.5 h and 1 h long: the assumed-strain form gives beam theory
    P L^3 / (3 E I) within 6 % on both meshes (measured 0.942, 0.964); the
    Flanagan-Belytschko form is off by a factor of about 2 either way (0.49,
    1.89), which is why it is not the default."""
    ratio = {(nx, form): cantilever_tip_deflection(nx, form)
             for nx in (4, 10) for form in ("assumed_strain", "flanagan_belytschko")}
    for nx in (4, 10):
        assert ratio[(nx, "assumed_strain")] == pytest.approx(1.0, abs=0.06)
        assert abs(ratio[(nx, "flanagan_belytschko")] - 1.0) > 0.4
    assert abs(ratio[(4, "assumed_strain")] - ratio[(10, "assumed_strain")]) < 0.03


def test_assumed_strain_hourglass_energy_is_bending_energy():
    """With the assumed-strain form the 'hourglass' energy of a bent layer is
    its bending energy: the cantilever deflects the same with 1, 2 or 4
    elements through the thickness (measured 0.965 of beam theory each),
    while hourglass / internal falls from 176 to 0.33 to 0.066 as the
    one-point strains take the bending over.  So the 10 % guide, written for
    Flanagan-Belytschko-type control, does not measure accuracy here
    (docs/theory.md section 23.4)."""
    ratio, share = {}, {}
    for nz in (1, 2, 4):
        e = {}
        ratio[nz] = cantilever_tip_deflection(10, "assumed_strain", nz=nz, energies=e)
        share[nz] = e["hourglass"] / e["internal"]
    assert all(r == pytest.approx(1.0, abs=0.06) for r in ratio.values())
    assert max(ratio.values()) - min(ratio.values()) < 0.01
    assert share[1] > 1.0 > share[2] > share[4]
    assert share[4] < 0.1


def plate_period_fe(n_across: int) -> float:
    """Period (s) of the A8 cantilever plate in the FE solver: plane strain,
    hexes n_across through H and 10 n_across along L, nodes at x = 0 fixed,
    released in the first clamped-free mode (tests/test_plate_oscillation.py
    has the SPH run of the same set-up); T from the tip's zero crossings."""
    L, H, rho, E, nu, kl = 0.2, 0.02, 1000.0, 2.0e6, 0.3975, 1.875
    nodes, hexes = block(L, H, H / n_across, 10 * n_across, n_across, 1)
    body = fem.FEBody(nodes, hexes, np.zeros(len(hexes)), [isotropic(E, nu, rho)])
    body.prescribe(np.arange(len(nodes)), dofs=(False, False, True))
    body.prescribe(np.nonzero(nodes[:, 0] < 1e-12)[0])
    k = kl / L
    s = (np.sinh(kl) - np.sin(kl)) / (np.cosh(kl) + np.cos(kl))
    shape = np.cosh(k * nodes[:, 0]) - np.cos(k * nodes[:, 0]) - s * (
        np.sinh(k * nodes[:, 0]) - np.sin(k * nodes[:, 0]))
    body.core.v[:, 1] = 0.5 * shape / shape.max()      # tip 0.5 m/s: deflection ~0.02 m
    sim = simulation(body)
    tip = np.nonzero(nodes[:, 0] > L - 1e-9)[0]
    t, y = [0.0], [0.0]
    while sim.time < 0.4:
        sim.advance(duration=2e-4, record_every=1000)
        t.append(sim.time)
        y.append(float(body.view.positions[tip, 1].mean() - H / 2))
    t, y = np.array(t), np.array(y)
    i = np.nonzero(y[1:-1] * y[2:] < 0.0)[0] + 1
    crossings = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return 2.0 * np.polyfit(np.arange(len(crossings) + 1), np.r_[0.0, crossings], 1)[0]


def test_cantilever_plate_period_a8():
    """VALIDATION A8 with the FE solver: thin-plate period in plane strain
    T = 2 pi / sqrt(E H^2 k^4 / (12 rho (1 - nu^2))) = 0.2541 s.  A continuum
    plate of L/H = 10 swings slightly slower (shear, rotary inertia, root
    compliance): measured 0.2559 s (+0.7 %) at 4 elements across H, 0.2552 s
    at 8 and 16, so the converged continuum period is 0.2552 s (+0.43 %)."""
    stiffness = 2.0e6 * 0.02**2 * (1.875 / 0.2) ** 4 / (12 * 1000 * (1 - 0.3975**2))
    t_ref = 2 * np.pi / np.sqrt(stiffness)
    assert t_ref == pytest.approx(0.2541, abs=1e-4)
    period = plate_period_fe(4)
    assert t_ref <= period <= 1.015 * t_ref


def test_mass_scaling_reaches_target_and_reports_mass():
    """DT2MS semantics: a thin element below the target step gets density
    (target/dt)^2 and the added mass is reported; a thick one is untouched."""
    nodes, hexes = block(0.01, 0.01, 0.0005, 1, 1, 1)
    mat = fem.YeohMaterial(1e6, density=1000.0)
    plain = fem.FEBody(nodes, hexes, [0], [mat])
    dt0 = plain.core.stable_dt()
    target = 4 * dt0
    scaled = fem.FEBody(nodes, hexes, [0], [mat], settings=fem.FESettings(mass_scaling_dt=target))
    assert scaled.core.stable_dt() == pytest.approx(target, rel=1e-9)
    m0 = 1000.0 * 0.01 * 0.01 * 0.0005
    assert scaled.core.physical_mass == pytest.approx(m0, rel=1e-9)
    assert scaled.core.added_mass == pytest.approx(m0 * 15.0, rel=1e-9)
    assert scaled.view.masses.sum() == pytest.approx(16 * m0, rel=1e-9)
    loose = fem.FEBody(nodes, hexes, [0], [mat], settings=fem.FESettings(mass_scaling_dt=0.5 * dt0))
    assert loose.core.added_mass == 0.0


def test_bad_fe_loads_raise_clear_errors():
    nodes, hexes = block(0.1, 0.1, 0.1, 1, 1, 1)
    body = fem.FEBody(nodes, hexes, [0], [fem.YeohMaterial(1e6)])
    faces = boundary_faces(hexes)
    with pytest.raises(InputError, match="pressure"):
        body.set_pressure(faces, -1.0)
    with pytest.raises(InputError, match="pressure"):
        body.set_pressure(faces, float("nan"))
    with pytest.raises(InputError, match="faces"):
        body.set_pressure(faces[:, :3], 1.0)
    with pytest.raises(InputError, match="node"):
        body.set_pressure(faces + 100, 1.0)
    with pytest.raises(InputError, match="nodes"):
        body.set_rigid([0, 99])
    body.prescribe([1])
    with pytest.raises(InputError, match="prescribed"):
        body.set_rigid([1, 2])
    body.set_rigid([2, 3])
    with pytest.raises(InputError, match="rigid"):
        body.prescribe([2])
    with pytest.raises(InputError, match="mass_damping"):
        fem.FESettings(mass_damping=-1.0)
    with pytest.raises(InputError, match="mass_scaling_dt"):
        fem.FESettings(mass_scaling_dt=float("nan"))
    with pytest.raises(InputError, match="hourglass_form"):
        fem.FESettings(hourglass_form="puso")
    with pytest.raises(InputError, match="normal"):
        simulation(body).add_plane((0, 0, 0), (0, 0, 0), body="body")
    with pytest.raises(InputError, match="no preset for mesh material 'rubber_x'"):
        fem.materials_for_mesh(["tread_rubber", "rubber_x"])


def test_tire_flags_drucker_unstable_bead_rubber():
    """Table 2's bead rubber is Drucker-unstable in uniaxial loading: building
    the tire warns, and the report finds elements once they are stretched
    into an unstable interval (here a uniform stretch of 1.12 along y)."""
    from snowtire.tire import TIRE_175_65R14, FETire, build_tire_mesh
    mesh = build_tire_mesh(TIRE_175_65R14, resolution=0.5)
    with pytest.warns(UserWarning, match="bead_rubber"):
        tire = FETire(mesh)
    rep = tire.drucker_report()
    assert list(rep) == ["bead_rubber"] and rep["bead_rubber"][0] == 0
    lam = tire.principal_stretches()
    assert np.allclose(lam, 1.0, atol=1e-9)
    tire.core.x[:, 1] *= 1.12
    count, total = tire.drucker_report()["bead_rubber"]
    assert count == total > 0


def test_cord_mass_counted_once():
    """Cords are their own Table 3 layers, so the rubber around them takes the
    plain-compound density instead of Table 2's cord-inclusive 7530 / 3850."""
    idx, mats = fem.materials_for_mesh(["belt_rubber", "carcass_rubber", "belt_layer"])
    assert [m.density for m in mats] == [fem.SKIM_RUBBER_DENSITY, fem.SKIM_RUBBER_DENSITY, 4990.0]
    _, homog = fem.materials_for_mesh(["belt_rubber", "carcass_rubber"], homogenised_density=True)
    assert [m.density for m in homog] == [7530.0, 3850.0]
    plain = [fem.YEOH_TABLE2[n][0] for n in fem.YEOH_TABLE2 if n not in fem.HOMOGENISED]
    assert fem.SKIM_RUBBER_DENSITY == pytest.approx(np.mean(plain))
