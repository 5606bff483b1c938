"""Command line: ``snowtire demo`` (the default job) runs a small snow demo on
built-in defaults — a rigid plate pressed into a 3D Drucker-Prager snow bed —
prints plate pressure and sinkage, and writes results (HDF5 history with
units and config, ParaView particle series).

Until the tire and contact exist this is the package's main job.
``snowtire rig`` runs the radial stiffness rig of the 175/65R14 (paper
Fig. 5) and writes the force-deflection curve.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def demo(out: Path, spacing: float = 0.01, duration: float = 0.06, speed: float = 0.5,
         quiet: bool = False, settings=None, write: bool = True) -> dict:
    """Plate sinkage in a snow bed.

    A 0.30 x 0.30 x 0.10 m bed of default snow (SnowMaterial(): 350 kg/m^3,
    E 5 MPa, phi 22 deg, c 1.5 kPa) between frictionless symmetry-plane walls on a rough floor
    (mu 0.6, paper Table 5 SPH-road); a 0.10 x 0.10 m rigid plate starts on the
    surface and moves down at `speed` m/s.  `settings`: SPHSettings (default
    SPHSettings()); write=False skips the output files.  Returns a dict of final
    figures (SI) and the plate force history ("history": rows of time s,
    sinkage m, force N).
    """
    import numpy as np

    import snowtire as st

    snow = st.SnowMaterial()
    bed = st.SnowBed(dim=3, settings=settings or st.SPHSettings())
    L, H, B = 0.30, 0.10, 0.10
    bed.add_block(snow, (0, 0, 0), (L, L, H), spacing, geostatic_gravity=9.81)
    sim = st.Simulation(bed)
    # frictionless side walls as symmetry planes (exact free-slip walls: the bed
    # stands for a wider one), rough floor (paper Table 5 SPH-road 0.60 / 0.40)
    sim.add_container((0, 0, 0), (L, L, H), floor_friction=0.6, symmetry=True)
    c0 = 0.5 * (L - B)
    # The plate's lower face starts at the snow surface H: the top particles sit
    # spacing/2 below it, at the wall contact distance, so contact starts at t = 0
    # and the plate displacement is the sinkage.
    plate = sim.add_box((c0, c0, H), (c0 + B, c0 + B, H + 0.02), name="plate",
                        velocity=(0, 0, -speed), friction=0.3, friction_kinetic=0.15)
    hist = None
    if write:
        out.mkdir(parents=True, exist_ok=True)
        hist = st.HistoryWriter(out / "demo_history.h5", sim)
        sim.add_output(hist, every=duration / 30)
        sim.add_output(st.ParticleSeriesWriter(out / "particles", prefix="snow"),
                       every=duration / 6)
    if not quiet:
        print(f"snowtire demo: {sim.snow.n} particles, dt = {sim.stable_dt():.3e} s, "
              f"{duration} s of plate sinkage at {speed} m/s")
        print(f"{'time [s]':>10} {'sinkage [mm]':>13} {'plate force [N]':>16} "
              f"{'pressure [kPa]':>15}")
    t0 = time.perf_counter()
    rows = []

    def report(s):
        sink = -plate.displacement[2]
        fz = plate.force[2]          # the snow pushes the plate up: fz > 0
        rows.append((s.time, sink, fz))
        if not quiet and len(rows) % 20 == 0:
            print(f"{s.time:10.4f} {1e3 * sink:13.2f} {fz:16.1f} {fz / B**2 / 1e3:15.2f}")

    sim.advance(duration, record_every=25, callback=report)
    if hist is not None:
        hist.write(sim)
    wall = time.perf_counter() - t0
    sink = -plate.displacement[2]
    fz = float(np.mean([r[2] for r in rows[-10:]]))
    result = {"particles": sim.snow.n, "steps": sim.step_count, "wall_time_s": wall,
              "sinkage_m": sink, "plate_force_N": fz, "plate_pressure_Pa": fz / B**2,
              "max_plastic_strain": float(sim.snow.plastic_strain.max()),
              "history": rows}
    if not quiet and write:
        print(f"done in {wall:.1f} s ({sim.step_count} steps): sinkage {1e3 * sink:.1f} mm, "
              f"plate pressure {fz / B**2 / 1e3:.1f} kPa")
        print(f"results: {out / 'demo_history.h5'} (history, units, config), "
              f"{out / 'particles' / 'snow.pvd'} (ParaView)")
    return result


def rig(out: Path, resolution: float = 0.5, pressure: float = 220e3,
        deflection: float = 0.022, speed: float = 0.2, road: str = "plate") -> dict:
    """Radial stiffness rig of the 175/65R14 (paper Fig. 5): prints the secant
    stiffness at the rated load and writes the curve to ``out/radial_stiffness.csv``
    (deflection m, force N, contact area m^2, mean pressure Pa) and the whole
    record to ``out/radial_stiffness.h5`` (``RigResult.save``: the histories with
    units and the configuration, the format of every run; ``snowtire.read_history``).

    Args: resolution (mesh refinement; 0.5 = 2,170 hexes, ~30 s on 2 cores),
    pressure (Pa), deflection (m), speed (m/s), road ("plate": a rigid plane;
    "surface": a rigid pavement in node-to-surface contact).  Returns the summary dict.
    """
    import numpy as np

    from .tire import TIRE_175_65R14, build_tire_mesh
    from .tire.rigs import radial_stiffness

    mesh = build_tire_mesh(TIRE_175_65R14, resolution=resolution)
    r = radial_stiffness(mesh, pressure, deflection=deflection, speed=speed, road=road)
    rated = TIRE_175_65R14.rated_load * 9.81
    summary = {"elements": mesh.n_elements, "pressure_Pa": pressure, "road": road,
               "rated_load_N": rated, "wall_time_s": r.info["wall_time"],
               "radius_growth": r.info["radius_growth"]}
    if r.force.max() >= rated:
        summary["secant_stiffness_N_per_mm"] = rated / np.interp(rated, r.force,
                                                                 r.displacement) / 1e3
        summary["mean_contact_pressure_kPa"] = np.interp(rated, r.force, r.mean_pressure) / 1e3
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "radial_stiffness.csv",
               np.c_[r.displacement, r.force, r.contact_area, r.mean_pressure], delimiter=",",
               header="deflection_m,force_N,contact_area_m2,mean_pressure_Pa", comments="")
    r.save(out / "radial_stiffness.h5")
    for k, v in summary.items():
        print(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")
    print(f"curve: {out / 'radial_stiffness.csv'}; full record (HDF5, units): "
          f"{out / 'radial_stiffness.h5'}")
    return summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="snowtire", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd")
    d = sub.add_parser("demo", help="small snow demo on built-in defaults (default job)")
    d.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    d.add_argument("--spacing", type=float, default=0.01, help="particle spacing (m)")
    d.add_argument("--duration", type=float, default=0.06, help="simulated time (s)")
    r = sub.add_parser("rig", help="radial stiffness rig of the 175/65R14 (paper Fig. 5)")
    r.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    r.add_argument("--resolution", type=float, default=0.5, help="mesh refinement (1 = default)")
    r.add_argument("--pressure", type=float, default=220e3, help="inflation pressure (Pa)")
    r.add_argument("--deflection", type=float, default=0.022, help="plate travel (m)")
    r.add_argument("--speed", type=float, default=0.2, help="plate speed (m/s)")
    r.add_argument("--road", default="plate", choices=["plate", "surface"],
                   help="rigid plane, or rigid pavement in node-to-surface contact")
    args = p.parse_args(argv)
    if args.cmd == "rig":
        rig(args.out, args.resolution, args.pressure, args.deflection, args.speed, args.road)
        return 0
    if args.cmd in (None, "demo"):
        out = getattr(args, "out", Path("results"))
        demo(out, getattr(args, "spacing", 0.01), getattr(args, "duration", 0.06))
        return 0
    p.print_help()
    return 1


if __name__ == "__main__":
    sys.exit(main())
