"""Benchmark: the paper's SPH triaxial specimen (section 3.2) against the
material-point curve (issue 11).

Runs snowtire.calibration.sph_triaxial.run_sph_triaxial on the paper's
29 x 126 mm specimen and prints JSON: particles, steps, wall time, the
q(e_a) comparison with material_point.triaxial (q at 1, 2, 5 %, peak, initial
slope), the consolidation state, inertia (largest kinetic / internal energy)
and, with --rate-check, the same run at twice the strain rate.

    python benchmarks/sph_triaxial.py                      # 3 mm, 30 kPa, default snow
    python benchmarks/sph_triaxial.py --spacing 0.006 --threads 2
    python benchmarks/sph_triaxial.py --snow a2 --pressure 40e3 --rate-check
"""
from __future__ import annotations

import argparse
import json

import numpy as np

import snowtire as st
from snowtire.calibration.sph_triaxial import DEFAULT_STRAIN_RATE, run_sph_triaxial
from snowtire.material_point import triaxial

SNOWS = {"default": st.SnowMaterial(),
         "a2": st.SnowMaterial(friction_angle=20.7, cohesion=6e3)}   # VALIDATION A2


def _lists(d: dict) -> dict:
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, default=0.003, help="particle spacing (m)")
    ap.add_argument("--pressure", type=float, default=30e3, help="confining pressure (Pa)")
    ap.add_argument("--strain", type=float, default=0.05, help="final axial strain (-)")
    ap.add_argument("--rate", type=float, default=DEFAULT_STRAIN_RATE, help="strain rate (1/s)")
    ap.add_argument("--snow", choices=sorted(SNOWS), default="default")
    ap.add_argument("--confinement", choices=("pressure", "lumped"), default="pressure")
    ap.add_argument("--no-correction", action="store_true",
                    help="standard SPH (no kernel-gradient correction)")
    ap.add_argument("--whole", action="store_true", help="the whole cylinder, not a quarter")
    ap.add_argument("--rate-check", action="store_true", help="also run at twice the rate")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    st.set_threads(a.threads)
    mat = SNOWS[a.snow]
    settings = st.SPHSettings(gradient_correction=not a.no_correction)
    kw = dict(spacing=a.spacing, confinement=a.confinement, quarter=not a.whole,
              settings=settings)
    r = run_sph_triaxial(mat, a.pressure, a.strain, strain_rate=a.rate, **kw)
    mp = triaxial(mat, a.pressure, a.strain, 500)
    strains = [e for e in (0.002, 0.005, 0.01, 0.02, 0.05) if e <= a.strain]
    c = r.compare(mp, strains)
    out = {"benchmark": "sph_triaxial", "snow": a.snow, "confining_pressure_Pa": a.pressure,
           "spacing_m": a.spacing, "strain_rate_1_s": a.rate, "confinement": a.confinement,
           "gradient_correction": not a.no_correction, "threads": a.threads,
           "particles": r.info["particles"], "model_particles": r.info["model_particles"],
           "steps": r.info["steps"], "shear_steps": r.info["shear_steps"],
           "wall_time_s": r.info["wall_time_s"],
           "us_per_particle_step": 1e6 * r.info["wall_time_s"] / r.info["steps"]
           / r.info["model_particles"],
           "dt_s": r.info["dt_s"], "max_kinetic_ratio": r.info["max_kinetic_ratio"],
           "consolidation": r.consolidation, "comparison": _lists(c)}
    if a.rate_check:
        fast = run_sph_triaxial(mat, a.pressure, a.strain, strain_rate=2.0 * a.rate, **kw)
        q0, q1 = r.deviator_at(strains, 0.002), fast.deviator_at(strains, 0.002)
        out["rate_check"] = {"strain_rates_1_s": [a.rate, 2.0 * a.rate], "strains": strains,
                             "q_slow_Pa": q0.tolist(), "q_fast_Pa": q1.tolist(),
                             "rel_diff": (q1 / q0 - 1.0).tolist(),
                             "wall_time_fast_s": fast.info["wall_time_s"],
                             "max_kinetic_ratio_fast": fast.info["max_kinetic_ratio"]}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
