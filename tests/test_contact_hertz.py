"""VALIDATION A5: Hertz contact through node-to-surface contact.

A rigid sphere, R = 50 mm, is pressed without friction into an elastic block
(E = 5 MPa, nu = 0.49) through ``Simulation.add_contact``.  Johnson, *Contact
Mechanics* (1985), ch. 4: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (rigid sphere:
E* = E / (1 - nu^2)), a = (3 F R / (4 E*))^(1/3), delta = a^2 / R,
p(r) = p0 sqrt(1 - r^2/a^2), p0 = 3 F / (2 pi a^2).  At F = 10 N: a = 3.848 mm,
delta = 0.2962 mm, p0 = 322.4 kPa (``test_reference_numbers``).  Every
comparison is made with Hertz at the force the run reaches (about 10 N).

Set-up and why:

* Block: the quarter x, y >= 0 of a half-space z <= 0, top face z = 0, with
  symmetry constraints on the planes x = 0 (u_x = 0) and y = 0 (u_y = 0).  A
  uniform core of cubes [0, 1.2 a]^2 x [-1.2 a, 0] is wrapped in shells that
  are scaled copies of the core's outer faces (x = s, y = s, z = -s), so the
  mesh grades geometrically out to a cube of side 283 a, bottom fixed, sides
  free.  Element size h in the core is a/5 (coarse), a/10 (fine) and a/20
  (extra fine, ``slow``).  The shell widths grow 1.44x, 1.2x and 1.095x per
  shell.  Each mesh is the previous one with every element split in eight
  (nested meshes).
  Hertz assumes a half-space.  Far from the contact the displacements are
  Boussinesq's, ~F/(E r), and a finite block cuts them off, so delta comes
  out low by an amount that falls as 1/L.  From a point load the estimate is
  ~0.84 a/L (a 20 a block: ~4 % low).  Measured on the coarse mesh, the delta
  error was -1.97, -1.73, -1.68 and -1.64 % at L = 137, 283, 407 and 844 a.
  The 283 a block therefore sits ~0.15 % below the half-space; a and p0 moved
  by < 0.05 %.
* Material: neo-Hookean (``YeohMaterial``, C20 = C30 = 0) with C10 = mu/2 and
  K = 50 mu, i.e. nu = (3 K/mu - 2)/(2 (3 K/mu + 1)) = 0.49007.  (nu = 0.49
  exactly would be K/mu = 49.7.)  Hertz is evaluated at that nu, which changes
  E* by 0.013 % from nu = 0.49.  At small strain this is linear elasticity
  with E = 5 MPa.  The strains under the sphere are ~a/R = 8 %, and the
  finite-strain kinematics shift the delta error by a few tenths of a percent:
  on the coarse mesh, R = 100 mm at 5 N (the same a, half the a/R) moved it
  from -1.73 % to -1.92 %.
* Sphere: a rigid surface is the contact master and the block's top nodes
  (r <= 1.1 a along the axes) are the slaves.  The cap is meshed over the
  dual cells of those nodes: cell edges halfway between nodes, the first cell
  clipped at the symmetry planes.  Each cell is split into 3 x 3 quads, with
  nodes exactly on the sphere and the right-hand normal out of the sphere (-z).
  Each cell therefore carries the force of exactly one block node.  The cell
  pressure (the area-weighted ``segment_pressure()`` of its nine segments) is
  that node's contact force over its tributary area, with no aliasing between
  two meshes.
  Splitting the cell puts the node at the middle of a quad.  The facets' chord
  deviation from the sphere there is (h/3)^2/(4 R), 0.1 % of delta on the
  coarse mesh.  With one quad per cell it would be h^2/(4 R), and on the
  coarse mesh that changed F by -1.3 % and the delta error to -0.92 % (an
  error that happens to cancel others).
  Making the block faces the master and fine sphere nodes the slaves would
  give each face a varying number of sphere nodes: noisy segment pressures.
* Contact: frictionless, SOFT = 1, ``stiffness_scale=1`` (k = 1/2 m/dt^2, the
  stability bound; no contact is capped).  The penalty acts as a Winkler layer
  in series with the block.  It flattens the pressure: delta drops by about
  half the penetration/delta ratio, a rises and p0 drops.  Measured on the
  coarse mesh:

  ===============  ===============  =======  ======  ======
  stiffness_scale  penetration / d  delta    a       p0
  ===============  ===============  =======  ======  ======
  0.1 (default)    9.4 %            -5.8 %   +5.7 %  -10 %
  0.25             3.9 %            -3.2 %   +2.6 %  -4.4 %
  0.5              2.0 %            -2.2 %   +1.5 %  -2.3 %
  1                1.0 %            -1.7 %   +0.9 %  -1.1 %
  ===============  ===============  =======  ======  ======

  Per node, k ~ (K + 4/3 G) h (mass scaling leaves m/dt^2 unchanged), so
  the penetration/delta ratio falls as h: 0.98 %, 0.49 % and 0.25 %.
* Loading: displacement control.  The sphere goes down to the 10 N Hertz
  approach on a smooth (1 - cos) velocity ramp and then holds.  Every element
  is mass-scaled to the largest element's step; statics do not depend on mass.
  The block is mass-damped near critical for its lowest mode; alpha per step
  was tuned on free and damped runs of each mesh.  The force is 4 x the
  contact's z force.  It is the slowest quantity to settle: it is k x the
  penetration, which is only 0.5 % of delta.  It holds to 1e-3 after ~1600
  steps on the fine mesh; the test checks the drift over the last 190 steps.
* Approach: the displacement u0 of the block's top node at the origin, i.e.
  the block surface under the sphere tip.  The sphere's own displacement is u0
  plus the penalty penetration, and the test checks that d_sphere - u0 =
  ``max_penetration``.
* Contact radius: node status alone only brackets a between the last node in
  contact and the first node out.  On these grids both lie beyond a (last in
  1.07 a coarse, 1.03 a fine) because the outermost contact nodes carry the
  tail of their hat functions.  So a and p0 are fitted, both free, to the cell
  pressures by least squares, with two models:
  "consistent": each node's pressure is compared with p0 sqrt(1 - r^2/a^2)
  averaged over that node's bilinear hat function, which is how the nodal
  force of a pressure field is formed;
  "plain": the pointwise p(r_node).
  The plain fit's bias depends on where the edge falls between nodes (fine
  mesh: +0.53 % at 10.60 N, +0.96 % at 9.99 N); the consistent fit gave
  +0.67 % and +0.65 %.

Measured (one thread on a 2-core machine shared with other jobs, load 4-6).
Errors are against Hertz at the measured F; wall is the stepping time.

==========  ========  =====  =====  =======  =======  =======  =======  =======  ========
mesh        elements  steps  F (N)  delta    a        a plain  p0       p0 plain wall
==========  ========  =====  =====  =======  =======  =======  =======  =======  ========
coarse      2,052     1200   10.10  -1.73 %  +0.87 %  +1.54 %  -1.14 %  -3.32 %  0.5-1.3 s
fine        16,416    2000   9.993  -0.50 %  +0.65 %  +0.96 %  -1.11 %  -1.94 %  14-23 s
extra fine  131,328   4000   9.976  -0.12 %  +0.51 %  +0.48 %  -0.95 %  -1.10 %  352 s
==========  ========  =====  =====  =======  =======  =======  =======  =======  ========

The default (not slow) tests take 16-29 s, the slow one ~6 min more.
Errors in delta fall ~3x per refinement.  The error in a levels off near
+0.5 %: finite strain, the penalty layer (+0.15 % at the extra-fine
penetration) and the fit model are all of that order.
"""
import time

import numpy as np
import pytest
from scipy.optimize import least_squares

import snowtire as st
from snowtire.fem import FEBody, FESettings, YeohMaterial

E, R, BULK_RATIO, RHO = 5.0e6, 0.05, 50.0, 1100.0   # Pa, m, K/mu, kg/m^3
NU = (3 * BULK_RATIO - 2) / (2 * (3 * BULK_RATIO + 1))
MU = E / (2 * (1 + NU))
F_NOMINAL = 10.0                                      # N


def hertz(F, nu=NU):
    """(a, delta, p0) of a rigid sphere R on an elastic half-space (E, nu) at force F."""
    e_star = E / (1 - nu**2)
    a = (3 * F * R / (4 * e_star)) ** (1 / 3)
    return a, a * a / R, 3 * F / (2 * np.pi * a * a)


A0 = hertz(F_NOMINAL)[0]
CORE = 1.2 * A0              # uniform core half-width (m)
H_BASE = A0 / 20             # element size of the finest mesh (m)
SHELL_GROWTH = 1.2 ** 0.5    # its shell width ratio (1.2 on the fine mesh)
BLOCK = 200 * A0             # the block reaches at least this far (m)

#: per mesh: elements across a, every stride-th shell of the extra-fine mesh, ramp and
#: hold steps, mass damping (1/step, near critical for the lowest mode: tuned on free
#: and damped runs of each mesh)
MESHES = {
    "coarse": dict(per_a=5, stride=4, ramp=300, hold=900, alpha=0.016),
    "fine": dict(per_a=10, stride=2, ramp=500, hold=1500, alpha=0.008),
    "extra_fine": dict(per_a=20, stride=1, ramp=1000, hold=3000, alpha=0.004),
}


def shell_radii(stride):
    """Radii of the shells (m): every ``stride``-th of the finest mesh's."""
    widths = H_BASE * SHELL_GROWTH ** np.arange(1, 800)
    s = CORE + np.concatenate([[0.0], np.cumsum(widths)])
    last = int(np.nonzero(s >= BLOCK)[0][0])
    last += -last % 4
    return s[:last + 1:stride]


def octant_block(h, shells):
    """Nodes (N, 3) and hexes (E, 8, VTK order) of the quarter half-space block.

    A uniform core [0, c]^2 x [-c, 0] of cubes of size h (c = shells[0]), then
    one layer of hexes between each pair of shells, shell k being the core's
    outer faces (x = c, y = c, z = -c) scaled by shells[k] / c.
    """
    c = shells[0]
    n = int(round(c / h))
    g = np.arange(n + 1)
    I, J, K = np.meshgrid(g, g, g, indexing="ij")
    idx = np.arange(I.size).reshape(I.shape)
    nodes = [np.column_stack([I.ravel(), J.ravel(), -K.ravel()]) * h]
    corners = [idx[:-1, :-1, :-1], idx[1:, :-1, :-1], idx[1:, 1:, :-1], idx[:-1, 1:, :-1],
               idx[:-1, :-1, 1:], idx[1:, :-1, 1:], idx[1:, 1:, 1:], idx[:-1, 1:, 1:]]
    hexes = [np.column_stack([q.ravel() for q in corners])]
    u, v = (w.ravel() for w in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    faces = np.concatenate([
        np.column_stack([idx[n, u, v], idx[n, u + 1, v], idx[n, u + 1, v + 1], idx[n, u, v + 1]]),
        np.column_stack([idx[u, n, v], idx[u + 1, n, v], idx[u + 1, n, v + 1], idx[u, n, v + 1]]),
        np.column_stack([idx[u, v, n], idx[u + 1, v, n], idx[u + 1, v + 1, n], idx[u, v + 1, n]])])
    outer = np.unique(faces)
    local = np.full(idx.size, -1)
    local[outer] = np.arange(len(outer))
    layer = [outer]
    count = idx.size
    for s in shells[1:]:
        nodes.append(nodes[0][outer] * (s / c))
        layer.append(count + np.arange(len(outer)))
        count += len(outer)
    for k in range(len(shells) - 1):
        hexes.append(np.column_stack([layer[k][local[faces]], layer[k + 1][local[faces]]]))
    nodes, hexes = np.concatenate(nodes), np.concatenate(hexes).astype(np.int64)
    p = nodes[hexes]
    vol = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 3] - p[:, 0]), p[:, 4] - p[:, 0])
    hexes[vol < 0] = hexes[vol < 0][:, [0, 3, 2, 1, 4, 7, 6, 5]]
    assert np.all(vol != 0.0)
    return nodes, hexes


def sphere_cap(h, m, sub=3):
    """Quarter cap of the sphere (tip at the origin, centre (0, 0, R)) over the dual
    cells of the block's top nodes (i h, j h), i, j < m, each cell split into
    sub x sub quads.  Returns nodes, quads (right-hand normal -z, out of the
    sphere) and the (i, j) cell of each quad."""
    edges = np.concatenate([[0.0], (np.arange(m) + 0.5) * h])
    t = np.concatenate([np.linspace(edges[k], edges[k + 1], sub + 1)[:-1] for k in range(m)]
                       + [edges[-1:]])
    X, Y = np.meshgrid(t, t, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), (R - np.sqrt(R * R - X**2 - Y**2)).ravel()])
    idx = np.arange(X.size).reshape(X.shape)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(),
                             idx[1:, :-1].ravel()])
    cell = np.arange(len(t) - 1) // sub
    ci, cj = np.meshgrid(cell, cell, indexing="ij")
    return nodes, quads, np.column_stack([ci.ravel(), cj.ravel()])


def hertz_profile(r, p0, a):
    return p0 * np.sqrt(np.clip(1.0 - (r / a) ** 2, 0.0, None))


def fit_profile(x, y, p, h, F):
    """Least-squares (p0, a) of the Hertz profile to node pressures p at (x, y):
    pointwise ("plain") and averaged over each node's bilinear hat ("consistent")."""
    a_h, _, p_h = hertz(F)
    plain = least_squares(lambda q: hertz_profile(np.hypot(x, y), q[0] * p_h, q[1] * a_h) - p,
                          [1.0, 1.0]).x
    k = 20
    t = ((np.arange(2 * k) + 0.5) / k - 1.0) * h          # offsets across the hat
    w = 1.0 - np.abs(t) / h
    wx = np.where(x[:, None] + t >= 0.0, w, 0.0)          # clipped at the symmetry planes
    wy = np.where(y[:, None] + t >= 0.0, w, 0.0)
    W = wx[:, :, None] * wy[:, None, :]
    W /= W.sum(axis=(1, 2), keepdims=True)
    rr = np.hypot(x[:, None, None] + t[None, :, None], y[:, None, None] + t[None, None, :])

    def hat(q):
        return (W * hertz_profile(rr, q[0] * p_h, q[1] * a_h)).sum(axis=(1, 2)) - p

    cons = least_squares(hat, plain).x
    return {"a": cons[1] * a_h, "p0": cons[0] * p_h,
            "a_plain": plain[1] * a_h, "p0_plain": plain[0] * p_h}


def run_case(per_a, stride, ramp, hold, alpha, stiffness_scale=1.0, sub=3, force=F_NOMINAL):
    """Press the sphere to the Hertz approach at ``force``; return the measured state."""
    h = A0 / per_a
    nodes, hexes = octant_block(h, shell_radii(stride))
    mat = YeohMaterial(c10=MU / 2, bulk_modulus=BULK_RATIO * MU, density=RHO)
    probe = FEBody(nodes, hexes, np.zeros(len(hexes)), [mat])
    dt_target = 0.95 * float(np.max(probe.core.dt_element0))
    body = FEBody(nodes, hexes, np.zeros(len(hexes)), [mat],
                  settings=FESettings(mass_scaling_dt=dt_target))
    tol = 1e-6 * h
    L = np.max(nodes[:, 0])
    body.prescribe(np.nonzero(nodes[:, 0] < tol)[0], dofs=(True, False, False))
    body.prescribe(np.nonzero(nodes[:, 1] < tol)[0], dofs=(False, True, False))
    body.prescribe(np.nonzero(nodes[:, 2] < -L + tol)[0])
    sim = st.Simulation(gravity=(0.0, 0.0, 0.0))
    sim.add_fe_body(body, "block")
    m = int(round(CORE / h))                 # cells of the nodes i, j < m (r <= 1.1 a)
    snodes, squads, cell = sphere_cap(h, m, sub)
    sphere = sim.add_rigid_surface(snodes, squads, name="sphere")
    top = np.nonzero((np.abs(nodes[:, 2]) < tol) & (nodes[:, 0] < (m - 0.5) * h)
                     & (nodes[:, 1] < (m - 0.5) * h))[0]
    contact = sim.add_contact("block", "sphere", slave_nodes=top, friction=0.0,
                              stiffness_scale=stiffness_scale)
    origin = int(np.nonzero(np.all(np.abs(nodes) < tol, axis=1))[0][0])
    dt = sim.stable_dt()
    prm = body.core.params
    prm.mass_damping = alpha / dt
    body.core.params = prm

    approach, t_ramp = hertz(force)[1], ramp * dt
    forces = []

    def drive(s):
        t = s.time
        v = approach / t_ramp * (1.0 - np.cos(2 * np.pi * t / t_ramp)) if t < t_ramp else 0.0
        sphere.core.velocity = [0.0, 0.0, -v]
        forces.append(4.0 * contact.force[2])

    drive(sim)
    t0 = time.perf_counter()
    sim.advance(steps=ramp + hold, record_every=10, callback=drive)
    wall = time.perf_counter() - t0

    c = contact.core
    F = float(np.mean(forces[-10:]))
    key = cell[:, 0] * m + cell[:, 1]
    seg_area = np.asarray(c.segment_area)
    cell_force = np.bincount(key, contact.segment_pressure() * seg_area, m * m)
    cell_area = np.bincount(key, seg_area, m * m)
    p = cell_force / cell_area
    i, j = np.divmod(np.arange(m * m), m)
    u0 = -(body.view.positions[origin, 2] - nodes[origin, 2])
    out = {"F": F, "u0": u0, "d_sphere": -sphere.core.displacement[2],
           "penetration": c.max_penetration, "n_capped": c.n_capped, "h": h,
           "x": i * h, "y": j * h, "p": p, "p_cell": p.reshape(m, m),
           "F_drift": abs(forces[-1] / forces[-20] - 1.0), "n_elements": len(hexes),
           "steps": sim.step_count, "wall_s": wall}
    out.update(fit_profile(out["x"], out["y"], out["p"], h, F))
    r = np.hypot(out["x"], out["y"])
    out["r_last_in"] = r[out["p"] > 0].max()
    out["r_first_out"] = r[out["p"] <= 0].min()
    a_h, d_h, p_h = hertz(F)
    out["err"] = {"delta": u0 / d_h - 1, "a": out["a"] / a_h - 1, "p0": out["p0"] / p_h - 1,
                  "a_plain": out["a_plain"] / a_h - 1, "p0_plain": out["p0_plain"] / p_h - 1}
    return out


def report(name, r):
    e = r["err"]
    a_h, d_h, _ = hertz(r["F"])
    print(f"\n{name}: {r['n_elements']} elements, {r['steps']} steps, {r['wall_s']:.1f} s; "
          f"F {r['F']:.3f} N; delta {r['u0'] * 1e3:.4f} mm ({e['delta']:+.2%}); "
          f"a {r['a'] * 1e3:.4f} mm ({e['a']:+.2%}, plain {e['a_plain']:+.2%}); "
          f"p0 {r['p0'] / 1e3:.1f} kPa ({e['p0']:+.2%}, plain {e['p0_plain']:+.2%}); "
          f"penetration {r['penetration'] / d_h:.2%} of delta; node status: last in "
          f"{r['r_last_in'] / a_h:.3f} a, first out {r['r_first_out'] / a_h:.3f} a")


@pytest.fixture(scope="module")
def runs(one_thread):
    res = {name: run_case(**MESHES[name]) for name in ("coarse", "fine")}
    for name, r in res.items():
        report(name, r)
    return res


def test_reference_numbers():
    """VALIDATION A5's figures follow from the formulas (nu = 0.49, F = 10 N)."""
    a, d, p0 = hertz(10.0, nu=0.49)
    assert a == pytest.approx(3.848e-3, abs=0.5e-6)
    assert d == pytest.approx(0.2962e-3, abs=0.05e-6)
    assert p0 == pytest.approx(322.4e3, abs=50.0)
    assert 2 * (1 + 0.49) / (3 * (1 - 2 * 0.49)) == pytest.approx(49.67, abs=0.01)
    assert BULK_RATIO >= 50 and NU == pytest.approx(0.49007, abs=1e-5)


def test_quasi_static_state(runs):
    """The runs reached a steady state near 10 N with no contact capped."""
    for r in runs.values():
        assert r["F"] == pytest.approx(F_NOMINAL, rel=0.05)
        assert r["F_drift"] < 2e-3
        assert r["n_capped"] == 0


def test_approach_fine_mesh(runs):
    """The approach on the fine mesh (10 elements across a) is within 3 % of
    Hertz at the measured force."""
    assert abs(runs["fine"]["err"]["delta"]) < 0.03


def test_contact_radius_fine_mesh(runs):
    """Contact radius (both fits) within 5 % of Hertz on the fine mesh; p0 too."""
    e = runs["fine"]["err"]
    assert abs(e["a"]) < 0.05 and abs(e["a_plain"]) < 0.05
    assert abs(e["p0"]) < 0.05


def test_errors_fall_with_refinement(runs):
    """Refining the mesh (every element split in eight) reduces the errors."""
    c, f = runs["coarse"]["err"], runs["fine"]["err"]
    for k in ("delta", "a", "a_plain"):
        assert abs(f[k]) < abs(c[k]), k


def test_penetration_is_part_of_the_approach(runs):
    """The sphere's displacement is the block's surface displacement plus the
    penalty penetration at the tip, and the penetration falls with h."""
    for r in runs.values():
        d_h = hertz(r["F"])[1]
        assert r["d_sphere"] - r["u0"] == pytest.approx(r["penetration"], abs=1e-3 * d_h)
        assert 0.0 < r["penetration"] < 0.02 * d_h
    assert runs["fine"]["penetration"] < 0.7 * runs["coarse"]["penetration"]


def test_pressure_is_clean(runs):
    """Cell pressures are symmetric about x = y (no segment noise), the fitted
    Hertz profile carries the measured force, and node status alone brackets a
    only to within one element (it lies beyond a by up to h)."""
    for r in runs.values():
        p = r["p_cell"]
        assert np.max(np.abs(p - p.T)) < 1e-3 * r["p0"]
        assert 2 * np.pi / 3 * r["a"] ** 2 * r["p0"] == pytest.approx(r["F"], rel=0.01)
        a_h = hertz(r["F"])[0]
        assert r["r_first_out"] - r["h"] < a_h < r["r_first_out"] + r["h"]


@pytest.mark.slow
def test_extra_fine_mesh(runs):
    """20 elements across a (every fine element split in eight again): the
    errors keep falling and the tolerances hold."""
    r = run_case(**MESHES["extra_fine"])
    report("extra_fine", r)
    assert r["F"] == pytest.approx(F_NOMINAL, rel=0.05) and r["n_capped"] == 0
    assert r["F_drift"] < 2e-3
    e, f = r["err"], runs["fine"]["err"]
    assert abs(e["delta"]) < 0.03 and abs(e["a"]) < 0.05 and abs(e["p0"]) < 0.05
    for k in ("delta", "a"):
        assert abs(e[k]) < abs(f[k]), k
