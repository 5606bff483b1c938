"""Benchmark: node-to-surface contact of an SPH snow bed against the 600-12
tire's outer surface and a rigid pavement, in the multi-rate loop.

Prints JSON for 112,503 particles (the paper's count) at 7 mm spacing in a
bed 0.35 m wide and 35 mm deep (5 layers; the paper's bed is 3 m x 0.35 m x
37.5 mm, so this one is 3.16 m long for the same count), geostatic stress.
The 600-12 tire (radial tread, 17 mm lugs, inflated over ``--ramp``) has its
lug tips ``--sinkage`` below the snow surface: every particle column under it
is compacted so that its top particle sits r_c - ``--preload`` from the tire
(the rut it has pressed, the grooves filled with snow), so the tread touches
the snow from the first step and no point starts inside the tire.  A rigid
pavement (``Simulation.add_pavement``) is under the snow.  Contacts: snow on
tire (evaluated at the tire's substep, about 14-17 per SPH step), snow on
pavement (at the SPH step).  The rim rolls at ``--speed`` (m/s) with the
matching spin and is driven down at ``--sink-speed``.

It reports, per SPH (macro) step, as the median and range over ``--repeat``
blocks of ``--steps`` steps: the SPH body's and the tire's wall time, each
contact's search and force seconds (every FE substep counted), its candidate
points and pairs, candidates per particle, and the contact cost as a
fraction of the SPH step (the SPH body's own step, neighbour search to
integration) and of the whole macro step.  Issue target: contact at most 20 %
of the SPH step on 2 cores.

    python benchmarks/contact.py
    python benchmarks/contact.py --steps 20 --repeat 5 --sinkage 0.015 --threads 1
"""
from __future__ import annotations

import argparse
import json
import resource
import time
import warnings

PAPER_N = 112_503


def _underside(mesh, pts, top: float, clearance: float):
    """Height (m) each particle of ``pts`` must stay below to be ``clearance``
    (m) from the tire (inf where the tire is not above it).

    The outer faces that reach below the snow surface are sampled every
    ~0.4 mm; for a particle's (x, y) column the highest admissible z is the
    lowest z_s - sqrt(clearance^2 - d^2) over the samples at horizontal
    distance d < clearance."""
    import numpy as np
    from scipy.spatial import cKDTree

    faces = mesh.nodes[mesh.outer_faces]                          # (F, 4, 3)
    faces = faces[faces[:, :, 2].min(axis=1) < top + 0.005]
    s = np.linspace(-1.0, 1.0, 41)
    xi, eta = (g.ravel() for g in np.meshgrid(s, s))
    shp = 0.25 * np.stack([(1 - xi) * (1 - eta), (1 + xi) * (1 - eta),
                           (1 + xi) * (1 + eta), (1 - xi) * (1 + eta)], axis=1)
    smp = np.einsum("sa,fad->fsd", shp, faces).reshape(-1, 3)
    tree = cKDTree(smp[:, :2])
    cols, inv = np.unique(np.round(pts[:, :2], 9), axis=0, return_inverse=True)
    lo, hi = smp[:, :2].min(axis=0) - clearance, smp[:, :2].max(axis=0) + clearance
    z_col = np.full(len(cols), np.inf)
    near = np.nonzero(np.all((cols >= lo) & (cols <= hi), axis=1))[0]
    for c, idx in zip(near, tree.query_ball_point(cols[near], clearance)):
        if idx:
            q = smp[idx]
            d2 = np.sum((q[:, :2] - cols[c]) ** 2, axis=1)
            z_col[c] = np.min(q[:, 2] - np.sqrt(np.maximum(clearance**2 - d2, 0.0)))
    return z_col[inv.ravel()]


def build(a):
    import numpy as np

    import snowtire as st
    from snowtire.tire import TIRE_600_12, FETire, build_tire_mesh, paper_tread

    spacing = 0.007                                  # NUMERICS.md: paper bed, Delta ~ 7 mm
    ny, nz = int(round(a.width / spacing)), a.layers
    mesh = build_tire_mesh(TIRE_600_12, paper_tread("radial", 0.017))
    outer = mesh.node_sets["outer"]
    xo = mesh.nodes[outer]
    r_tip = float(np.hypot(xo[:, 0], xo[:, 2]).max())
    top = -r_tip + a.sinkage                         # snow surface; axle at the origin
    bottom = top - nz * spacing                      # pavement top
    # lattice filled column by column along x (the last column is partial)
    nx = int(np.ceil(a.particles / (ny * nz)))
    x0 = -0.5 * nx * spacing
    pts = st.lattice((x0, -0.5 * ny * spacing, bottom),
                     (x0 + nx * spacing, 0.5 * ny * spacing, top), spacing)
    pts = pts[np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))][:a.particles]
    # the rut: each column under the tire is compacted so that its top particle
    # sits r_c less the preload below the tire (the grooves filled with snow)
    depth0 = top - pts[:, 2]
    z_under = _underside(mesh, pts, top, 0.5 * spacing - a.preload)
    zb, zt = bottom + 0.5 * spacing, top - 0.5 * spacing       # lowest, highest centre
    ratio = np.clip((z_under - zb) / (zt - zb), 0.51, 1.0)    # SnowBed: gaps > spacing/2
    pts[:, 2] = zb + (pts[:, 2] - zb) * ratio
    compacted = ratio < 1.0
    snow = st.SnowMaterial()
    bed = st.SnowBed(dim=3)
    stress = np.zeros((len(pts), 6))
    sv = -snow.density * 9.81 * depth0
    stress[:, :3] = 0.25 * sv[:, None]
    stress[:, 2] = sv
    bed.add_points(snow, pts, spacing, stress=stress)
    sim = st.Simulation(bed, max_ratio=a.max_ratio)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # Drucker note of the bead rubber
        tire = FETire(mesh, st.fem.FESettings(mass_damping=0.0))
    tire.inflate(a.pressure, ramp_time=a.ramp)
    sim.add_tire(tire)
    lo, hi = pts.min(axis=0) - 0.5 * spacing, pts.max(axis=0) + 0.5 * spacing
    sim.add_pavement((lo[0], lo[1], bottom - 0.05), (hi[0], hi[1], bottom),
                     segment_size=a.pavement_segment)
    c_tire = sim.add_contact("snow", "tire", check_overlap=a.check_overlap)
    c_pave = sim.add_contact("snow", "pavement")
    n_in, deepest = c_tire.core.overlap(1e-7)[:2]    # points that start behind a tire segment
    core = tire.core
    core.rigid_velocity = [a.speed, 0.0, -a.sink_speed, 0.0, a.speed / r_tip, 0.0]
    info = {"bed_m": (hi - lo).tolist(), "bed_lower_m": lo.tolist(), "snow_top_z_m": top,
            "pavement_z_m": bottom, "lug_tip_radius_m": r_tip, "sinkage_m": a.sinkage,
            "preload_m": a.preload, "rim_velocity": list(core.rigid_velocity),
            "particles_compacted_in_rut": int(compacted.sum()),
            "smallest_column_ratio": float(ratio.min()),
            "points_starting_behind_a_tire_segment": int(n_in), "deepest_m": deepest,
            "tire_elements": int(mesh.hexes.shape[0]), "tire_nodes": int(mesh.nodes.shape[0]),
            "tire_segments": int(len(mesh.outer_faces)),
            "pavement_segments": int(len(c_pave.core.quads))}
    return sim, tire, {"snow_tire": c_tire, "snow_pavement": c_pave}, info


def _snapshot(sim, contacts) -> dict:
    clk = sim.clock_report()
    snap = {"wall": time.perf_counter(), "clk": clk}
    for k, c in contacts.items():
        cc = c.core
        snap[k] = (cc.search_seconds, cc.force_seconds, cc.n_builds,
                   clk[c.name]["wall_time_s"], clk[c.master]["steps"])
    return snap


def _block(s0, s1, steps, contacts) -> dict:
    """Per-SPH-step figures between two snapshots."""
    per = 1.0 / steps
    sph = (s1["clk"]["snow"]["wall_time_s"] - s0["clk"]["snow"]["wall_time_s"]) * per
    fe = (s1["clk"]["tire"]["wall_time_s"] - s0["clk"]["tire"]["wall_time_s"]) * per
    out = {"total_s": (s1["wall"] - s0["wall"]) * per, "sph_body_s": sph, "tire_s": fe}
    contact = 0.0
    for k, c in contacts.items():
        a, b = s0[k], s1[k]
        inter = (b[3] - a[3]) * per
        contact += inter
        out[k] = {"search_s": (b[0] - a[0]) * per, "force_s": (b[1] - a[1]) * per,
                  "interaction_s": inter, "fraction_of_sph_step": inter / sph,
                  "builds": b[2] - a[2], "evaluations": (b[4] - a[4]) * per}
        if c.master == "pavement":     # a rigid surface: evaluated at the SPH step
            out[k]["evaluations"] = 1.0
    out["contacts_s"] = contact
    out["contact_fraction_of_sph_step"] = contact / sph
    out["contact_fraction_of_macro_step"] = contact / out["total_s"]
    return out


def _stats(blocks, path):
    vals = []
    for b in blocks:
        v = b
        for key in path:
            v = v[key]
        vals.append(v)
    return {"median": float(sorted(vals)[len(vals) // 2]), "min": float(min(vals)),
            "max": float(max(vals))}


def run(a) -> dict:
    import numpy as np

    import snowtire as st

    if a.threads:
        st.set_threads(a.threads)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    t_build = time.perf_counter()
    sim, tire, contacts, info = build(a)
    t_build = time.perf_counter() - t_build
    sim.advance(steps=a.warmup, record_every=a.warmup)     # first sorts, lists, allocations
    n = sim.snow.n
    cand = {k: [] for k in contacts}

    def sample(s):
        for k, c in contacts.items():
            cc = c.core
            cand[k].append((cc.n_candidate_points, cc.n_candidate_pairs, cc.n_contacts))

    blocks = []
    for _ in range(a.repeat):
        s0 = _snapshot(sim, contacts)
        sim.advance(steps=a.steps, record_every=max(1, a.steps // 5), callback=sample)
        blocks.append(_block(s0, _snapshot(sim, contacts), a.steps, contacts))
    clk = sim.clock_report()
    summary = {key: _stats(blocks, (key,)) for key in
               ("total_s", "sph_body_s", "tire_s", "contacts_s",
                "contact_fraction_of_sph_step", "contact_fraction_of_macro_step")}
    per_contact = {}
    for k, c in contacts.items():
        pts = np.array(cand[k], dtype=float)
        d = {key: _stats(blocks, (k, key)) for key in
             ("search_s", "force_s", "interaction_s", "fraction_of_sph_step")}
        d.update({
            "evaluations_per_sph_step": _stats(blocks, (k, "evaluations"))["median"],
            "builds": int(sum(b[k]["builds"] for b in blocks)),
            "skin_m": c.core.skin,
            "candidate_points": float(pts[:, 0].mean()),
            "candidate_pairs": float(pts[:, 1].mean()),
            "candidate_segments_per_candidate_point":
                float((pts[:, 1] / np.maximum(pts[:, 0], 1)).mean()),
            "candidate_points_fraction_of_particles": float(pts[:, 0].mean() / n),
            "candidate_pairs_per_particle": float(pts[:, 1].mean() / n),
            "contacts": float(pts[:, 2].mean()),
        })
        per_contact[k] = d
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {
        "benchmark": "contact",
        "particles": n,
        "threads": st._core.openmp_threads(),
        "scenario": info,
        "sph_steps_per_block": a.steps,
        "blocks": a.repeat,
        "warmup_steps": a.warmup,
        "substep_ratio": {b: clk[b]["ratio"] for b in ("snow", "tire")},
        "dt_s": {b: clk[b]["dt_s"] for b in ("snow", "tire")},
        "setup_s": t_build,
        "units": {"*_s": "s per SPH (macro) step, median and range over the blocks",
                  "fraction_of_sph_step": "contact wall time / SPH body wall time"},
        "per_sph_step": summary,
        "contacts": per_contact,
        "peak_rss_bytes": rss1,
        "peak_memory_bytes_per_particle": (rss1 - rss0) / n,
        "targets": {"contact_fraction_of_sph_step": 0.20},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=PAPER_N)
    ap.add_argument("--steps", type=int, default=10, help="timed SPH (macro) steps per block")
    ap.add_argument("--repeat", type=int, default=3, help="timed blocks (median and range)")
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--sinkage", type=float, default=0.010, help="lug tips below the snow top (m)")
    ap.add_argument("--speed", type=float, default=1.0, help="rolling speed of the rim (m/s)")
    ap.add_argument("--preload", type=float, default=5e-5,
                    help="penalty overlap (m) of the rut's particles with the lug envelope")
    ap.add_argument("--sink-speed", type=float, default=0.5,
                    help="downward speed of the rim (m/s): drives the tread into the snow")
    ap.add_argument("--pressure", type=float, default=200e3, help="inflation (Pa)")
    ap.add_argument("--ramp", type=float, default=1e-3, help="inflation ramp (s)")
    ap.add_argument("--width", type=float, default=0.35, help="bed width (m)")
    ap.add_argument("--layers", type=int, default=5, help="particle layers (7 mm each)")
    ap.add_argument("--pavement-segment", type=float, default=0.05, help="m")
    ap.add_argument("--max-ratio", type=int, default=64)
    ap.add_argument("--check-overlap", action="store_true",
                    help="let add_contact refuse points that start inside the tire")
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    print(json.dumps(run(a), indent=2))


if __name__ == "__main__":
    main()
