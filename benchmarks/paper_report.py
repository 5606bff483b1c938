"""Paper-scale drive report (issue 10): runs the paper-resolution set-up
(``DriveConfig.paper()``: default 600-12 mesh, 7 mm spacing on 3 m x 0.35 m
x 37.5 mm, 0.3 s, active domain of 2 contact lengths) and prints the paper's
headline figures side by side with ours and the ratio, as JSON.

    python benchmarks/paper_report.py                 # the default set-up only
    python benchmarks/paper_report.py --trends        # + the tread, load, pressure
                                                      #   and depth series
    python benchmarks/paper_report.py --reduced --trends   # the same on the reduced
                                                      #   drive (about 20 min)
    python benchmarks/paper_report.py --steady 0.12   # a shorter steady phase
    python benchmarks/paper_report.py --snow densifying   # snow with a compaction cap

Each paper-scale drive takes 20-30 minutes on 2 cores; ``--trends`` runs
ten of them.  The paper does not say which force its "traction" sums, so
each traction figure is set beside both our net traction (drawbar pull, the
issue's definition and our headline) and our gross traction (rim torque / R).

The figures of the paper (Wang et al. 2023, section 4.2; SPEC.md section 4)
are exact multiples of the load in most cases
(1360/4535 = 0.300, the SPH-tire static friction), so directions weigh more
than levels: the report prints the direction of each trend beside the
paper's.  The aim for levels is +-25 %; docs/drive.md says why ours fall
outside where they do.
"""
from __future__ import annotations

import argparse
import json
import time
import warnings
from dataclasses import replace

#: paper figures (section 4.2, SPEC.md section 4): N and m.  The paper calls them
#: "traction" without saying which force it sums; the report sets both our net
#: traction (drawbar pull) and our gross traction (rim torque / R) beside them.
PAPER = {
    "traction_N": 1360.0, "sinkage_m": 0.053, "adhesion": 1360.0 / 4535.0,
    "polished_traction_N": 907.0, "polished_sinkage_m": 0.045,
    "load_series_N": {4535: 1360.0, 4695: 1408.0, 4855: 1460.0, 5075: 1480.0},
    "depth_series_N": {0.015: 1587.0, 0.0375: 1360.0, 0.070: 1133.0},
    "pressure_trend": "traction and sinkage fall as the pressure rises (0.20/0.25/0.30 MPa)",
}


def _figures(res) -> dict:
    s = res.steady
    return {"net_traction_N": s["net_traction"].mean, "net_traction_se_N": s["net_traction"].se,
            "gross_traction_N": s["gross_traction"].mean,
            "gross_traction_se_N": s["gross_traction"].se,
            "motion_resistance_N": s["motion_resistance"].mean,
            "sinkage_m": s["sinkage"].mean, "sinkage_se_m": s["sinkage"].se,
            "adhesion": s["adhesion"].mean, "adhesion_se": s["adhesion"].se,
            "gross_adhesion": s["gross_adhesion"].mean,
            "vertical_force_N": s["vertical_force"].mean,
            "pavement_force_z_N": s["pavement_force_z"].mean,
            "rut_depth_m": res.rut.get("mean_depth"),
            "wall_time_s": res.info["wall_time_s"], "time_split_s": res.info["time_split_s"],
            "steps": res.info["steps"], "particles": res.info["particles"],
            "frozen_particles_max": res.info["active_domain"]["frozen_particles_max"],
            "energy_residual": res.info["energy_balance"]["residual_over_external_work"]}


def _side_by_side(ours: float, paper: float) -> dict:
    return {"ours": ours, "paper": paper, "ratio": ours / paper if paper else None}


def _both(fig: dict, paper: float) -> dict:
    """Our net and gross traction (N) beside one traction figure of the paper."""
    return {"net": _side_by_side(fig["net_traction_N"], paper),
            "gross": _side_by_side(fig["gross_traction_N"], paper)}


def study_set(base, trends: bool) -> dict:
    """The paper's section-4.2 drives on top of ``base`` (a DriveConfig): the
    default alone, or with ``trends`` also the polished tread, the 8 mm half
    tread, the loads 4695/4855/5075 N, the pressures 0.20/0.30 MPa and the snow
    depths 15 and 70 mm.  The depth series holds the spacing, as the issue
    asks (15 mm is then two layers, at 7 mm as at 10 mm: the bed builder
    fills the depth with round(depth / spacing) layers)."""
    runs = {"default": base}
    if trends:
        runs["polished"] = replace(base, tread="polished", tread_height=0.0)
        runs["half_tread"] = replace(base, tread_height=0.008)
        for load in (4695.0, 4855.0, 5075.0):
            runs[f"load_{load:.0f}"] = replace(base, load=load)
        for pr in (0.20e6, 0.30e6):
            runs[f"pressure_{pr / 1e6:.2f}"] = replace(base, pressure=pr)
        runs["depth_0.015"] = replace(base, depth=0.015)
        runs["depth_0.070"] = replace(base, depth=0.070)
    return runs


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trends", action="store_true",
                   help="also the tread, load, pressure and depth series of section 4.2")
    p.add_argument("--reduced", action="store_true",
                   help="the reduced drive of `snowtire drive` instead of the paper scale "
                        "(about 2 min per drive instead of 20-30)")
    p.add_argument("--snow", choices=("paper", "densifying"), default="paper",
                   help="paper: the cap-less Drucker-Prager snow of the paper's Table 4 (the "
                        "default); densifying: the same with the densification cap "
                        "(snowtire.materials.densifying_snow, CRREL's 500 kg/m^3)")
    p.add_argument("--steady", type=float, default=None, help="steady time (s)")
    p.add_argument("--out", default=None, help="folder for the results files")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    from snowtire.drive import DriveConfig, run_drive
    from snowtire.materials import densifying_snow

    base = DriveConfig() if args.reduced else DriveConfig.paper()
    if args.snow == "densifying":
        base = replace(base, material=densifying_snow())
    if args.steady is not None:
        base = replace(base, steady_time=args.steady, bed_length=None)
    t0 = time.perf_counter()
    figs = {}
    for name, cfg in study_set(base, args.trends).items():
        out = None if args.out is None else f"{args.out}/{name}"
        figs[name] = _figures(run_drive(cfg, out=out))
        print(json.dumps({name: figs[name]}, default=float), flush=True)
    d = figs["default"]
    report = {
        "scenario": ("reduced drive (DriveConfig())" if args.reduced
                     else "paper-scale drive (DriveConfig.paper())"),
        "snow": args.snow,
        "traction_N": _both(d, PAPER["traction_N"]),
        "sinkage_m": _side_by_side(d["sinkage_m"], PAPER["sinkage_m"]),
        "adhesion": _side_by_side(d["adhesion"], PAPER["adhesion"]),
        "gross_adhesion": _side_by_side(d["gross_adhesion"], PAPER["adhesion"]),
    }
    if args.trends:
        report["polished_traction_N"] = _both(figs["polished"], PAPER["polished_traction_N"])
        report["polished_sinkage_m"] = _side_by_side(figs["polished"]["sinkage_m"],
                                                     PAPER["polished_sinkage_m"])
        report["load_series_N"] = {
            str(load): _both(figs["default" if load == 4535 else f"load_{load}"], tr)
            for load, tr in PAPER["load_series_N"].items()}
        report["depth_series_N"] = {
            str(depth): _both(figs["default" if depth == 0.0375 else f"depth_{depth:.3f}"], tr)
            for depth, tr in PAPER["depth_series_N"].items()}
        lo, hi = figs["pressure_0.20"], figs["pressure_0.30"]
        report["pressure_trend"] = {
            "paper": PAPER["pressure_trend"],
            "ours_net_traction_N": [lo["net_traction_N"], d["net_traction_N"],
                                    hi["net_traction_N"]],
            "ours_gross_traction_N": [lo["gross_traction_N"], d["gross_traction_N"],
                                      hi["gross_traction_N"]],
            "ours_sinkage_m": [lo["sinkage_m"], d["sinkage_m"], hi["sinkage_m"]]}
    report["runs"] = figs
    report["total_wall_time_s"] = time.perf_counter() - t0
    print(json.dumps(report, indent=1, default=float))


if __name__ == "__main__":
    main()
