"""Benchmark: explicit FE step of the 600-12 tire at its default mesh.

Prints JSON: element-steps per second (internal forces, hourglass control,
central-difference update, stepped by ``snowtire.Simulation``), the stable time step and
the element that sets it, per material, the step and added mass with the
rigs' DT2MS mass scaling, and the wall time of the radial stiffness rig
(175/65R14, 220 kPa, 25 mm at 0.1 m/s; the paper's rig tire).  The tire is
given a small random velocity field so every element deforms.  Issue 3's
target: >= 1e7 element-steps/s on 2 cores.

    python benchmarks/fem_step.py [--steps 200] [--bulk-ratio 20] [--no-rig]
"""
import argparse
import json
import time
from dataclasses import replace

import numpy as np

from snowtire import Simulation, _core, fem, tire
from snowtire.tire import rigs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--bulk-ratio", type=float, default=20.0)
    ap.add_argument("--tread", default="radial", choices=["polished", "radial", "s_shape"])
    ap.add_argument("--height", type=float, default=0.017, help="tread height (m)")
    ap.add_argument("--hourglass", default="assumed_strain",
                    choices=["assumed_strain", "flanagan_belytschko"])
    ap.add_argument("--no-rig", action="store_true", help="skip the radial rig (minutes)")
    ap.add_argument("--rig-resolution", type=float, default=1.0)
    ap.add_argument("--rig-speed", type=float, default=0.1, help="plate speed (m/s)")
    a = ap.parse_args()
    mesh = tire.build_tire_mesh(tire.TIRE_600_12,
                                tread=tire.TreadPattern(kind=a.tread, height=a.height))
    index, mats = fem.materials_for_mesh(mesh.material, bulk_ratio=a.bulk_ratio)
    fibre = mesh.fibre   # zero for rubber: isotropic materials ignore it
    settings = fem.FESettings(hourglass_form=a.hourglass)
    body = fem.FEBody(mesh.nodes, mesh.hexes, index, mats, fibre=fibre, settings=settings)
    scaled = fem.FEBody(mesh.nodes, mesh.hexes, index, mats, fibre=fibre,
                        settings=replace(settings, mass_scaling_dt=rigs.RIG_MASS_SCALING_DT))
    rng = np.random.default_rng(0)
    v = body.view.velocities
    v[:] = rng.normal(scale=1e-3, size=v.shape)
    sim = Simulation(gravity=(0.0, 0.0, 0.0), dim=3)
    sim.add_fe_body(body, "tire")
    dt0 = sim.stable_dt()
    sim.advance(steps=5, record_every=5)              # warm-up
    t0 = time.perf_counter()
    sim.advance(steps=a.steps, record_every=a.steps)  # one history record at the end
    wall = time.perf_counter() - t0
    dte = np.asarray(body.view.stable_step)
    per_material = {}
    for k, m in enumerate(mats):
        sel = index == k
        per_material[getattr(m, "name", str(k))] = {"elements": int(sel.sum()),
                                                    "min_dt_s": float(dte[sel].min())}
    rig = None
    if not a.no_rig:
        rmesh = tire.build_tire_mesh(tire.TIRE_175_65R14, resolution=a.rig_resolution)
        r = rigs.radial_stiffness(rmesh, 220e3, deflection=0.025, speed=a.rig_speed)
        rated = tire.TIRE_175_65R14.rated_load * 9.81
        rig = {"tire": "175/65R14", "elements": r.info["elements"], "pressure_Pa": 220e3,
               "deflection_m": 0.025, "speed_m_per_s": a.rig_speed,
               "wall_time_s": r.info["wall_time"], "steps": r.info["steps"],
               "added_mass_kg": r.info["added_mass"], "mass_kg": r.info["mass"],
               "secant_stiffness_at_rated_load_N_per_m":
                   rated / float(np.interp(rated, r.force, r.displacement)),
               "radius_growth": r.info["radius_growth"]}
    print(json.dumps({
        "benchmark": "fem_step",
        "mesh": {"tire": "600-12", "tread": a.tread, "tread_height_m": a.height,
                 "elements": int(mesh.hexes.shape[0]), "nodes": int(mesh.nodes.shape[0])},
        "threads": _core.openmp_threads(),
        "bulk_ratio_K_over_mu": a.bulk_ratio,
        "steps": a.steps,
        "wall_time_s": wall,
        "element_steps_per_s": mesh.hexes.shape[0] * a.steps / wall,
        "stable_dt_s": dt0,
        "stable_dt_by_material_s": per_material,
        "hourglass_form": a.hourglass,
        "mass_scaling_target_dt_s": rigs.RIG_MASS_SCALING_DT,
        "stable_dt_with_mass_scaling_s": scaled.stable_dt(),
        "added_mass_fraction": scaled.core.added_mass / scaled.core.physical_mass,
        "radial_stiffness_rig": rig,
        "radial_stiffness_rig_wall_time_s": rig["wall_time_s"] if rig else None,
        "target_element_steps_per_s": 1e7,
    }, indent=2))


if __name__ == "__main__":
    main()
