"""Resolution study of the drive (issue 10): runs the reduced drive at each
requested particle spacing and tire mesh resolution and prints, as JSON, one
row per run with the steady traction, sinkage and power split (standard
errors from batch means), the particle and element counts, the steps per
body and the wall time.

    python benchmarks/spacing.py                                # 10, 7.5, 6, 5 mm
    python benchmarks/spacing.py --spacings 10 5 --resolutions 0.5 1.0
    python benchmarks/spacing.py --spacings 7.5 --lattice-shifts 0 0.333 0.667

Every other DriveConfig field stays at the reduced default (37.5 mm of snow,
S_R = 0.2, 4535 N, 250 kPa).  The cost grows with the particle count times
the snow steps: about 1.5 min at 10 mm, 13 min at 5 mm and 35 min at 4 mm
on 2 cores (docs/drive.md section 4, "Particle spacing").  The power split
says where a change of the motion resistance goes: into the snow's plastic
work, the interface friction, or the numerical dissipation (artificial
viscosity and contact damping).  The plastic-work map (DriveResult.plastic_map)
says where in the snow the plastic work goes: each row carries its shares
and its profiles in 5 mm height bands above the pavement and in 20 mm bands
along the track about the axle (W).
"""
from __future__ import annotations

import argparse
import json
import warnings
from dataclasses import replace

#: steady figures of each row
FIGURES = ("net_traction", "gross_traction", "motion_resistance", "vertical_force", "sinkage",
           "adhesion", "tractive_efficiency", "contact_power", "friction_power",
           "plastic_power", "viscous_power", "contact_damping_power")


def _bands(power, edges, width):
    """Sum the map's bins (power W over ``edges`` m, its first axis) into bands
    of ``width`` m: [(band start m, W), ...] of the bands holding work."""
    import numpy as np
    mid = 0.5 * (edges[1:] + edges[:-1])
    k = np.floor((mid - edges[0]) / width + 1e-9).astype(int)
    out = np.bincount(k, weights=power)
    return [(float(edges[0] + i * width), float(w)) for i, w in enumerate(out) if w > 0.0]


def map_profiles(pm: dict) -> dict:
    """The plastic-work map's shares and band profiles (W) of one drive."""
    if not pm:
        return {}
    ah = pm["along_height"][0]
    return {"total_power_W": pm["total_power_W"], "shares": pm["shares"],
            "by_height_5mm_W": _bands(ah.sum(axis=0), pm["height_edges"][0], 0.005),
            "by_along_20mm_W": _bands(ah.sum(axis=1), pm["along_edges"][0], 0.02)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--spacings", type=float, nargs="+", default=[10.0, 7.5, 6.0, 5.0],
                   help="particle spacings (mm)")
    p.add_argument("--resolutions", type=float, nargs="+", default=[0.5],
                   help="tire mesh resolutions (-; 1 = the default 600-12 mesh)")
    p.add_argument("--lattice-shifts", type=float, nargs="+", default=[0.0],
                   help="bed lattice shifts, fractions of a spacing along the track (-)")
    args = p.parse_args()
    for name in ("spacings", "resolutions"):
        if min(getattr(args, name)) <= 0:
            p.error(f"--{name} must be positive, got {getattr(args, name)}")
    warnings.simplefilter("ignore")
    from snowtire.drive import STEADY_UNITS, DriveConfig, run_drive

    rows = []
    for res in args.resolutions:
        for mm in args.spacings:
            for shift in args.lattice_shifts:
                cfg = replace(DriveConfig(), spacing=mm * 1e-3, resolution=res,
                              lattice_shift=shift)
                r = run_drive(cfg)
                st = r.steady
                rows.append({
                    "spacing_m": cfg.spacing, "resolution": res, "lattice_shift": shift,
                    "particles": r.info["particles"], "elements": r.info["elements"],
                    "steps": r.info["steps"], "wall_time_s": r.info["wall_time_s"],
                    "steady": {k: {"mean": st[k].mean, "se": st[k].se}
                               for k in FIGURES if k in st},
                    "rut_depth_m": r.rut.get("mean_depth"),
                    "plastic_map": map_profiles(r.plastic_map)})
                print(json.dumps(rows[-1], default=float), flush=True)
    print(json.dumps({"scenario": "drive resolution study", "runs": rows,
                      "units": {k: STEADY_UNITS[k] for k in FIGURES}}, indent=1, default=float))


if __name__ == "__main__":
    main()
