"""FE tire materials and the hex8 body: VALIDATION A3 (Yeoh homogeneous
deformation), small-strain moduli, orthotropic compliance, patch test,
energy balance, stable-step bound, Drucker stability, bad input.

Expected values come from closed forms written here (A3 formulas, the Table 2
and 3 numbers, the compliance matrix built below), never from the code."""
import numpy as np
import pytest
from scipy.optimize import brentq

import snowtire as st
from snowtire import fem

# VTK hexahedron: unit cube corners
CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
TREAD = (2.37e6, -9.87e6, 43.66e6)  # Table 2 C10, C20, C30 (Pa)


def a3_stress(mode, lam, c10, c20, c30):
    """VALIDATION A3, incompressible Yeoh true stress."""
    if mode == "uniaxial":
        i1, g = lam**2 + 2 / lam, lam**2 - 1 / lam
    elif mode == "equibiaxial":
        i1, g = 2 * lam**2 + lam**-4, lam**2 - lam**-4
    else:
        i1, g = lam**2 + 1 + lam**-2, lam**2 - lam**-2
    x = i1 - 3
    return 2 * g * (c10 + 2 * c20 * x + 3 * c30 * x * x)


def kinematics(mode, lam, t):
    if mode == "uniaxial":
        return np.diag([lam, t, t]), 1
    if mode == "equibiaxial":
        return np.diag([lam, lam, t]), 2
    return np.diag([lam, 1.0, t]), 2


def free_lateral(mat, mode, lam):
    """Lateral stretch making the free stress component vanish (solved here)."""
    def g(t):
        F, k = kinematics(mode, lam, t)
        return fem.cauchy_stress(mat, F)[k, k]
    t = brentq(g, 0.2, 3.0, xtol=1e-14)
    return kinematics(mode, lam, t)[0]


CASES = [("uniaxial", 1.2), ("uniaxial", 0.8), ("equibiaxial", 1.1), ("pure_shear", 1.15)]


@pytest.mark.parametrize("mode,lam", CASES)
def test_a3_converges_with_bulk_ratio(mode, lam):
    # Measured relative errors (tread, these stretches): K/mu = 20: 3-8 %,
    # 100: 0.7-1.8 %, 1000: 0.07-0.18 %; the error falls ~ mu/K.
    exact = a3_stress(mode, lam, *TREAD)
    errs = []
    for ratio in (20.0, 100.0, 1000.0):
        m = fem.YeohMaterial(*TREAD, density=1130.0, bulk_ratio=ratio)
        F = free_lateral(m, mode, lam)
        errs.append(abs(fem.cauchy_stress(m, F)[0, 0] - exact) / abs(exact))
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] > 5.0            # ~ 1/K convergence
    assert errs[0] < 0.10                     # K/mu = 20 (the default): < 10 %
    assert errs[2] < 2.5e-3                   # K/mu = 1000: < 0.25 %


@pytest.mark.parametrize("mode,lam", CASES + [("uniaxial", 1.5)])
def test_a3_isochoric_exact(mode, lam):
    # On J = 1 paths the pressure term vanishes: sigma_11 - sigma_free equals A3.
    m = fem.YeohMaterial(*TREAD, density=1130.0)
    F = {"uniaxial": np.diag([lam, lam**-0.5, lam**-0.5]),
         "equibiaxial": np.diag([lam, lam, lam**-2]),
         "pure_shear": np.diag([lam, 1.0, 1 / lam])}[mode]
    s = fem.cauchy_stress(m, F)
    k = 1 if mode == "uniaxial" else 2
    assert s[0, 0] - s[k, k] == pytest.approx(a3_stress(mode, lam, *TREAD), rel=1e-10)


def test_small_strain_modulus():
    c10 = TREAD[0]
    mu = 2 * c10
    for ratio in (20.0, 1000.0):
        m = fem.YeohMaterial(*TREAD, density=1130.0, bulk_ratio=ratio)
        eps = 1e-6
        F = free_lateral(m, "uniaxial", 1 + eps)
        E = fem.cauchy_stress(m, F)[0, 0] / eps
        K = ratio * mu
        assert E == pytest.approx(9 * K * mu / (3 * K + mu), rel=1e-4)
    assert E == pytest.approx(6 * c10, rel=1e-3)   # K/mu = 1000: E -> 6 C10


def one_element(materials, nodes=CUBE, fibre=None, hourglass=0.1):
    return fem.FEBody(nodes, np.arange(8)[None, :], [0], materials, fibre=fibre,
                      settings=fem.FESettings(hourglass_coefficient=hourglass))


def simulation(body, **kw):
    """A Simulation without gravity holding the FE body ``body``."""
    sim = st.Simulation(gravity=(0.0, 0.0, 0.0), dim=3, **kw)
    sim.add_fe_body(body, "body")
    return sim


def drive(body, F_target, n=50, dt=1e-6):
    """Move every node along x = F(t) X, F(t) = I + (t/T)(F - I), by prescribed velocities."""
    sim = simulation(body, fixed_dt=dt)
    X = np.array(body.view.reference_positions)
    nodes = np.arange(len(X))
    for k in range(n):
        Fn = np.eye(3) + (k + 1) / n * (np.asarray(F_target) - np.eye(3))
        v = (X @ Fn.T - body.view.positions) / dt
        body.prescribe(nodes, v)
        sim.advance(steps=1)
    body.evaluate()


def test_single_element_driven_yeoh():
    m = fem.YeohMaterial(*TREAD, density=1130.0, bulk_ratio=100.0)
    for mode, lam in CASES:
        F = free_lateral(m, mode, lam)
        b = one_element([m], nodes=CUBE * 0.01)
        drive(b, F)
        np.testing.assert_allclose(b.view.positions, (CUBE * 0.01) @ F.T, atol=1e-12)
        s = b.view.stress[0]
        exact = a3_stress(mode, lam, *TREAD)
        # finite K = 100 mu: A3 to the material-function tolerance above (< 2 %)
        assert s[0] == pytest.approx(exact, rel=0.02)
        k = 1 if mode == "uniaxial" else 2
        assert abs(s[k]) < 1e-6 * abs(exact)
        e = b.energies()
        assert e["hourglass"] < 1e-20 + 1e-12 * e["internal"]


# ---------------------------------------------------------------- orthotropic
BELT = dict(ea=80641.06e6, eb=57.49e6, nu_ba=2.67e-4, nu_cb=0.49, gab=13.99e6, gbc=19.29e6)


def belt_compliance():
    """Local compliance from Table 3 (V_ba = LS-DYNA minor ratio)."""
    Ea, Eb = BELT["ea"], BELT["eb"]
    nu_ab = BELT["nu_ba"] * Ea / Eb
    S = np.diag([1 / Ea, 1 / Eb, 1 / Eb, 1 / BELT["gab"], 1 / BELT["gbc"], 1 / BELT["gab"]])
    S[0, 1] = S[1, 0] = S[0, 2] = S[2, 0] = -nu_ab / Ea
    S[1, 2] = S[2, 1] = -BELT["nu_cb"] / Eb
    return S


def tensor_from_voigt_strain(e):
    return np.array([[e[0], e[3] / 2, e[5] / 2],
                     [e[3] / 2, e[1], e[4] / 2],
                     [e[5] / 2, e[4] / 2, e[2]]])


@pytest.mark.parametrize("load", ["a", "b", "ab"])
def test_orthotropic_against_compliance(load):
    m = fem.OrthotropicMaterial.preset("belt")
    assert m.nu_ab == pytest.approx(0.3745, abs=5e-4)
    th = np.radians(30.0)
    Q = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1.0]])
    sig_loc = {"a": [1, 0, 0, 0, 0, 0], "b": [0, 1, 0, 0, 0, 0], "ab": [0, 0, 0, 1, 0, 0]}[load]
    # 1 Pa: SVK's second-order strain times E_a (80 GPa) is ~4 % at 1 kPa in shear
    sig_loc = np.array(sig_loc, float) * 1.0
    eps_loc = tensor_from_voigt_strain(belt_compliance() @ sig_loc)
    eps = Q @ eps_loc @ Q.T
    F = np.eye(3) + eps
    sl = np.array([[sig_loc[0], sig_loc[3], 0], [sig_loc[3], sig_loc[1], 0], [0, 0, 0]])
    expect = Q @ sl @ Q.T
    s = fem.cauchy_stress(m, F, fibre=Q[:, 0])
    np.testing.assert_allclose(s, expect, atol=1e-3)
    if load == "a":   # major Poisson ratio: eps_b / eps_a = -nu_ab
        assert eps_loc[1, 1] / eps_loc[0, 0] == pytest.approx(-0.3745, abs=5e-4)
    # same through a driven element
    b = one_element([m], nodes=CUBE * 0.01, fibre=[Q[:, 0]])
    drive(b, F, n=5)
    st_ = b.view.stress[0]
    S = np.array([[st_[0], st_[3], st_[5]], [st_[3], st_[1], st_[4]], [st_[5], st_[4], st_[2]]])
    np.testing.assert_allclose(S, expect, atol=1e-3)


# ---------------------------------------------------------------- patch test
def patch_mesh():
    """2x2x2 hexes on a distorted 3x3x3 node grid (interior and face nodes moved)."""
    g = np.linspace(0.0, 0.02, 3)
    X = np.array([[x, y, z] for z in g for y in g for x in g])
    rng = np.random.default_rng(3)
    ijk = np.array([[i, j, k] for k in range(3) for j in range(3) for i in range(3)])
    for d in range(3):
        inner = (ijk[:, d] == 1)
        X[inner, d] += rng.uniform(-0.002, 0.002, inner.sum())
    nid = lambda i, j, k: i + 3 * j + 9 * k  # noqa: E731
    H = []
    for k in range(2):
        for j in range(2):
            for i in range(2):
                H.append([nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k),
                          nid(i, j, k + 1), nid(i + 1, j, k + 1), nid(i + 1, j + 1, k + 1),
                          nid(i, j + 1, k + 1)])
    return X, np.array(H)


@pytest.mark.parametrize("which", ["yeoh", "belt"])
def test_patch_linear_field(which):
    X, H = patch_mesh()
    if which == "yeoh":
        mat = fem.YeohMaterial.preset("tread")
    else:
        mat = fem.OrthotropicMaterial.preset("belt")
    fib = np.tile(np.array([1.0, 1.0, 0.0]) / np.sqrt(2), (len(H), 1))
    b = fem.FEBody(X, H, np.zeros(len(H), int), [mat], fibre=fib)
    F = np.array([[1.1, 0.05, 0.0], [0.0, 0.95, 0.02], [0.03, 0.0, 1.02]])
    if which == "belt":
        F = np.eye(3) + 1e-4 * (F - np.eye(3))
    b.view.positions[:] = X @ F.T
    b.evaluate()
    expect = fem.cauchy_stress(mat, F, fibre=fib[0])
    ev = expect[[0, 1, 2, 0, 1, 2], [0, 1, 2, 1, 2, 0]]
    scale = np.abs(expect).max()
    np.testing.assert_allclose(b.view.stress, np.tile(ev, (len(H), 1)), atol=1e-9 * scale)
    centre = 13  # the interior node: equilibrium under uniform stress
    f = b.view.forces
    fmax = np.abs(f).max()
    assert np.abs(f[centre]).max() < 1e-9 * fmax
    e = b.energies()
    assert e["hourglass"] < 1e-12 * e["internal"]


# ---------------------------------------------------------------- dynamics
def block(nx, ny, nz, h):
    nid = lambda i, j, k: i + (nx + 1) * (j + (ny + 1) * k)  # noqa: E731
    X = np.array([[i * h, j * h, k * h] for k in range(nz + 1) for j in range(ny + 1)
                  for i in range(nx + 1)], float)
    H = [[nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k),
          nid(i, j, k + 1), nid(i + 1, j, k + 1), nid(i + 1, j + 1, k + 1), nid(i, j + 1, k + 1)]
         for k in range(nz) for j in range(ny) for i in range(nx)]
    return X, np.array(H)


def oscillate(nx, ny, nz, setup, n_chunks=40, chunk=50, dt_scale=1.0):
    X, H = block(nx, ny, nz, 0.01)
    b = fem.FEBody(X, H, np.zeros(len(H), int), [fem.YeohMaterial.preset("tread")])
    setup(b, X, X.max(axis=0))
    b.evaluate()
    e = b.energies()
    e0 = e["kinetic"] + e["internal"] + e["hourglass"]
    sim = simulation(b, dt_scale=dt_scale)
    worst, hg, ei, ek = 0.0, [], [], []
    for _ in range(n_chunks):
        sim.advance(steps=chunk, record_every=chunk)
        e = b.energies()
        # kinetic energy at the force evaluation (the leapfrog's half steps averaged)
        kin = b.core.kinetic_energy_at_forces()
        worst = max(worst, abs(kin + e["internal"] + e["hourglass"] - e0) / e0)
        hg.append(e["hourglass"])
        ei.append(e["internal"])
        ek.append(kin)
    assert sim.step_count == n_chunks * chunk
    return e0, worst, max(hg) / max(ei), max(ek)


def test_free_oscillation_energy_balance():
    # axial free vibration of a 60 x 20 x 20 mm tread block (6 x 2 x 2 hexes),
    # started by a sine velocity field, ~ 5 periods.  Measured: energy error
    # 2.5 %, max hourglass / max internal energy 0.9 %.
    def axial(b, X, L):
        b.view.velocities[:, 0] = 2.0 * np.sin(np.pi * (X[:, 0] - L[0] / 2) / L[0])
    e0, worst, hg_ratio, ek_max = oscillate(6, 2, 2, axial)
    assert worst < 0.05
    assert hg_ratio < 0.10
    assert ek_max > 0.5 * e0


def test_free_bending_energy_balance():
    # bending released from a bent shape, 2 hexes through the thickness: the
    # bending is carried largely by the hourglass modes (measured max
    # hourglass / internal 31 %; with the assumed-strain form that is the
    # element's bending energy, not a spurious mode).  The form is the exact
    # gradient of its energy, so the energy error is the time discretisation
    # of the stiff bending modes: measured 5.2 % at the default step, 0.9 % at
    # half of it, 0.16 % at a quarter.
    def bend(b, X, L):
        u = np.zeros_like(X)
        u[:, 2] = 0.016 * ((X[:, 0] - L[0] / 2) / L[0]) ** 2
        u[:, 0] = 0.08 * (X[:, 2] - L[2] / 2) * (X[:, 0] - L[0] / 2) / L[0]
        b.view.positions[:] = X + u
    e0, worst, hg_ratio, ek_max = oscillate(4, 2, 2, bend)
    assert worst < 0.06
    assert ek_max > 0.05 * e0
    _, worst_half, _, _ = oscillate(4, 2, 2, bend, n_chunks=80, dt_scale=0.5)
    assert worst_half < 0.25 * worst


def cube_dilatational_dt(L, K, rho):
    # one free cube, lumped mass rho L^3/8: uniform dilatation u_I = s (X_I - Xc)
    # gives omega^2 = 12 K / (rho L^2) (derived by hand: H = s I, energy 9/2 K s^2 V)
    return 2.0 / np.sqrt(12.0 * K / (rho * L * L))


def test_stable_dt_bounds():
    mat = fem.YeohMaterial.preset("tread", bulk_ratio=20.0)
    L = 0.01
    b = one_element([mat], nodes=CUBE * L, hourglass=0.0)
    exact = cube_dilatational_dt(L, mat.bulk, mat.density)
    assert b.view.stable_step[0] == pytest.approx(exact, rel=1e-10)
    # thin belt element (10 x 10 x 1 mm), fibre in plane: direction-aware step
    belt = fem.OrthotropicMaterial.preset("belt")
    thin = CUBE * np.array([0.01, 0.01, 0.001])
    tb = one_element([belt], nodes=thin, fibre=[[1.0, 0.0, 0.0]], hourglass=0.0)
    dt0 = tb.view.stable_step[0]
    c_fibre = np.sqrt(belt.ea / belt.density)
    assert dt0 > 3.0 * 0.001 / c_fibre
    # the bound is sharp for one free element: stable just below, unstable above
    rng = np.random.default_rng(0)
    amp = {}
    for f in (0.98, 1.05):
        tb2 = one_element([belt], nodes=thin, fibre=[[1.0, 0.0, 0.0]], hourglass=0.0)
        tb2.view.positions[:] = thin + 1e-9 * rng.standard_normal(thin.shape)
        sim = simulation(tb2, fixed_dt=f * dt0)
        try:
            sim.advance(steps=400, record_every=400)
            amp[f] = np.abs(np.asarray(tb2.view.positions) - thin).max()
        except st.DivergenceError:
            amp[f] = np.inf
    assert amp[0.98] < 1e-7
    assert amp[1.05] > 1e-5


# ---------------------------------------------------------------- Drucker
def test_drucker_bead_rubber():
    c10, c20, c30 = 4.55e6, -39.05e6, 179.76e6    # Table 2 bead rubber
    lam = np.linspace(0.6, 2.0, 140001)
    s = a3_stress("uniaxial", lam, c10, c20, c30)
    slope = np.gradient(s, lam)
    crossings = lam[1:][np.diff(np.sign(slope)) != 0]
    assert len(crossings) == 4                     # two unstable intervals (independent)
    got = fem.drucker_unstable(fem.YeohMaterial.preset("bead_rubber"), "uniaxial", (0.6, 2.0))
    assert len(got) == 2
    np.testing.assert_allclose(np.ravel(got), crossings, atol=2e-4)
    (a0, b0), (a1, b1) = got
    assert 0.86 < a0 < b0 < 0.92 and 1.09 < a1 < b1 < 1.15
    assert fem.drucker_unstable(fem.YeohMaterial.preset("tread"), "uniaxial", (0.5, 3.0)) == []
    rep = fem.check_presets()
    assert [n for n, r in rep.items() if any(r.values())] == ["bead_rubber"]


# ---------------------------------------------------------------- bad input
def test_bad_input():
    mat = fem.YeohMaterial.preset("tread")
    with pytest.raises(st.InputError, match="unknown Yeoh preset 'treadd'"):
        fem.YeohMaterial.preset("treadd")
    with pytest.raises(st.InputError, match="unknown orthotropic preset 'steel'"):
        fem.OrthotropicMaterial.preset("steel")
    with pytest.raises(st.InputError, match=r"c10 .*-1000000\.0"):
        fem.YeohMaterial(-1e6)
    with pytest.raises(st.InputError, match=r"ea .*-5\.0"):
        fem.OrthotropicMaterial(-5.0, 1e6, 1e6, 0.1, 0.1, 0.3, 1e5, 1e5, 1e5, 1000.0)
    inverted = np.arange(8)[[4, 5, 6, 7, 0, 1, 2, 3]]
    with pytest.raises(st.InputError, match="element 0 is inverted"):
        fem.FEBody(CUBE, inverted[None, :], [0], [mat])
    with pytest.raises(st.InputError, match="material_index"):
        fem.FEBody(CUBE, np.arange(8)[None, :], [1], [mat])
    with pytest.raises(st.InputError, match="det"):
        fem.cauchy_stress(mat, -np.eye(3))
    # inversion during a run: DivergenceError naming element and time
    b = one_element([mat], nodes=CUBE * 0.01)
    sim = simulation(b, fixed_dt=1e-6)
    b.prescribe([0, 1, 2, 3])
    b.prescribe([4, 5, 6, 7], (0.0, 0.0, -2000.0))
    with pytest.raises(st.DivergenceError, match=r"element 0 inverted .* at t = "):
        sim.advance(steps=20)


def test_tire_mesh_body_and_direction_aware_step():
    from snowtire.tire import TIRE_600_12, build_tire_mesh, paper_tread
    mesh = build_tire_mesh(TIRE_600_12, paper_tread("radial", 0.017))
    mi, mats = fem.materials_for_mesh(mesh.material)
    assert len(mats) == 11
    fib = np.where(np.linalg.norm(mesh.fibre, axis=1)[:, None] > 0, mesh.fibre, [1.0, 0, 0])
    b = fem.FEBody(mesh.nodes, mesh.hexes, mi, mats, fibre=fib)
    assert np.all(np.asarray(b.view.reference_volume) > 0)
    # mass equals sum rho V over elements
    rho = np.array([m.density for m in mats])[mi]
    assert np.sum(b.view.masses) == pytest.approx(np.sum(rho * np.asarray(b.view.reference_volume)),
                                                  rel=1e-12)
    # belt: the conservative L_min / c_fibre would throw away the in-plane factor
    P = mesh.nodes[mesh.hexes]
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    lmin = np.min([np.linalg.norm(P[:, i] - P[:, j], axis=1) for i, j in edges], axis=0)
    k = [m.name for m in mats].index("belt")
    sel = mi == k
    c_fibre = np.sqrt(mats[k].ea / mats[k].density)
    assert np.min(np.asarray(b.view.stable_step)[sel] / (lmin[sel] / c_fibre)) > 5.0
    assert 2e-7 < b.core.stable_dt() < 1e-5


def test_batched_kernel_matches_scalar_loop():
    """The SIMD batched element kernel (the default) and the scalar element
    loop give the same forces, stresses, energies and stable step on a tire
    (Yeoh and orthotropic elements, padding lanes) under a random deformation."""
    from snowtire.tire import TIRE_175_65R14, build_tire_mesh
    mesh = build_tire_mesh(TIRE_175_65R14, resolution=0.5)
    mi, mats = fem.materials_for_mesh(mesh.material)
    rng = np.random.default_rng(3)
    dx = rng.normal(scale=3e-4, size=mesh.nodes.shape)
    out = []
    for vec in (True, False):
        b = fem.FEBody(mesh.nodes, mesh.hexes, mi, mats, fibre=mesh.fibre,
                       settings=fem.FESettings(vectorised=vec))
        assert b.core.vectorised == vec
        b.core.x[:] = mesh.nodes + dx
        b.core.evaluate()
        e = b.energies()
        out.append((np.array(b.core.f), np.array(b.core.stress), e["internal"], e["hourglass"],
                    b.core.stable_dt()))
    (f1, s1, u1, h1, dt1), (f2, s2, u2, h2, dt2) = out
    assert np.abs(f1 - f2).max() <= 1e-11 * np.abs(f2).max()
    assert np.abs(s1 - s2).max() <= 1e-11 * np.abs(s2).max()
    assert u1 == pytest.approx(u2, rel=1e-11) and h1 == pytest.approx(h2, rel=1e-11)
    assert dt1 == pytest.approx(dt2, rel=1e-6)
    assert u1 > 0.0 and h1 > 0.0
