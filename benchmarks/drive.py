"""Benchmark of the tire-on-snow drive: prints JSON figures.

    python benchmarks/drive.py             # paper scale: default 600-12 mesh,
                                           # 7 mm spacing (~107,000 particles), 0.3 s
    python benchmarks/drive.py --reduced   # the README's `snowtire drive`
    python benchmarks/drive.py --final-density 500   # on densifying snow

Reports: wall time, steps and step per body, substep ratio, the time split
(SPH / FE / contact / output, s), the FE share's thread scaling (a short
FE-only run of the drive's tire at 1 and at all threads), steady traction,
sinkage and mu_L with their standard errors, the tractive efficiency and the
power split (rim, drawbar, and the power into the ground by where it goes),
and peak memory (RSS).
Inflation and the free-rolling radius run are cached (``SNOWTIRE_CACHE``); a
first run includes them in ``wall_time_s`` (``setup`` figures are printed).
"""
from __future__ import annotations

import argparse
import json
import resource
import time
import warnings
from dataclasses import replace

#: the steady power split (W): the rim's input, the drawbar output, and where
#: the power into the ground goes (docs/drive.md section 2)
POWERS = ("rim_power", "drawbar_power", "contact_power", "friction_power", "plastic_power",
          "viscous_power", "contact_damping_power")


def fe_thread_scaling(cfg, steps: int = 2000) -> dict:
    """Element-steps per second of the drive's tire alone (inflated, at rest)
    at 1 thread and at the machine's threads (OMP_NUM_THREADS or all)."""
    from snowtire import _core
    from snowtire.drive import _ready_tire
    from snowtire.simulation import Simulation

    out = {}
    n_all = _core.openmp_threads()
    for n in sorted({1, n_all}):
        _core.set_threads(n)
        tire = _ready_tire(cfg)
        sim = Simulation(dim=3)
        sim.add_tire(tire)
        sim.advance(steps=50, record_every=10**9)
        t0 = time.perf_counter()
        sim.advance(steps=steps, record_every=10**9)
        dt = time.perf_counter() - t0
        out[f"threads_{n}"] = {"element_steps_per_s": tire.core.n_elements * steps / dt,
                               "ms_per_step": 1e3 * dt / steps}
    _core.set_threads(n_all)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reduced", action="store_true", help="the README drive instead")
    p.add_argument("--steady", type=float, default=None, help="steady time (s)")
    p.add_argument("--final-density", type=float, default=0.0,
                   help="snow with the densification cap up to this density (kg/m^3; "
                        "snowtire.densifying_snow); 0: the paper's cap-less snow")
    p.add_argument("--run-out", type=float, default=0.0,
                   help="run-out after the steady phase (s; 0: none): the rut is read at rest")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    from snowtire import densifying_snow
    from snowtire.drive import DriveConfig, rolling_radius, run_drive

    cfg = DriveConfig() if args.reduced else DriveConfig.paper()
    if args.steady is not None:
        cfg = replace(cfg, steady_time=args.steady)
    if args.final_density > 0:
        cfg = replace(cfg, material=densifying_snow(args.final_density))
    if args.run_out > 0:
        cfg = replace(cfg, run_out_time=args.run_out)   # refused if the bed is too short
    t0 = time.perf_counter()
    rr = rolling_radius(cfg, roll_time=cfg.rolling_time)
    setup = time.perf_counter() - t0
    res = run_drive(cfg)
    info = res.info
    st = res.steady
    out = {
        "scenario": "reduced drive" if args.reduced else "paper-scale drive",
        "particles": info["particles"], "elements": info["elements"],
        "simulated_s": cfg.duration, "wall_time_s": info["wall_time_s"],
        "setup_inflation_and_rolling_radius_s": setup,
        "rolling_radius": {k: rr[k] for k in ("radius", "radius_se", "unloaded_radius",
                                              "loaded_radius", "torque_mode_frequency",
                                              "wall_time")},
        "steps": info["steps"], "dt_s": info["dt_s"], "ratio": info["ratio"],
        "time_split_s": info["time_split_s"],
        "particle_steps_per_s": info["particles"] * info["steps"]["snow"]
        / max(info["time_split_s"]["sph"], 1e-9),
        "snow": cfg.material.to_dict(),
        "steady": {k: {"mean": st[k].mean, "se": st[k].se}
                   for k in ("net_traction", "gross_traction", "motion_resistance", "sinkage",
                             "adhesion", "gross_adhesion", "vertical_force",
                             "tractive_efficiency", *POWERS) if k in st},
        "rut": {"mean_depth": res.rut["mean_depth"],
                "moving_fraction_steady": res.rut["moving_fraction_steady"],
                "run_out": info["run_out"]},
        "units": {"net_traction": "N", "gross_traction": "N", "motion_resistance": "N",
                  "sinkage": "m", "adhesion": "-", "gross_adhesion": "-", "vertical_force": "N",
                  "mean_depth": "m", "tractive_efficiency": "-", **{k: "W" for k in POWERS},
                  "rolling_radius": "m (torque_mode_frequency Hz, wall_time s)"},
        "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "fe_thread_scaling": fe_thread_scaling(cfg),
    }
    print(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
