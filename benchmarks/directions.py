"""Direction report (issue 10): runs the drives of the issue's direction
checks on one snow and prints, as JSON, each direction with its figures and
whether it holds under the issue's criterion |delta| > 2 sqrt(SE1^2 + SE2^2)
(batch-means standard errors).

    python benchmarks/directions.py                     # the paper's cap-less snow
    python benchmarks/directions.py --snow densifying   # the snow with a compaction cap

The slow tests of tests/test_drive.py assert the same directions on the
default (cap-less) snow; this script lets a user check them for another snow
(for instance a calibrated one) without editing the tests.  It runs twelve
reduced drives (about 20-30 min on 2 cores): the default, polished, load
5075 N, pressures 0.20 / 0.30 MPa, 15 mm of snow, slip 0.05 and 0.4, free
rolling, cohesion 0.5 / 20 kPa and friction angle 30 deg.  The shares of the
issue:

* traction with lugs above polished;
* traction and sinkage rising with load (4535 -> 5075 N, the paper's span);
* sinkage falling with inflation pressure (0.20 -> 0.30 MPa);
* thin snow (15 mm) bringing tire-pavement contact;
* mu_L at S_R = 0.2 in the band 0.15-0.40 (VALIDATION.md B4);
* mu_L rising from S_R = 0.05 to 0.2 (and whether it falls at 0.4, reported);
* free rolling: net traction negative and below 0.2 x the load;
* mu_L responding to the snow's cohesion (0.5 -> 20 kPa) and friction angle
  (22 -> 30 deg) at fixed contact friction;
* energy residual below 5 % of the external work, frictional dissipation >= 0.
"""
from __future__ import annotations

import argparse
import json
import time
import warnings
from dataclasses import replace


def _pair(name, a, b, rises: bool, key: str) -> dict:
    """One direction between two SteadyMeans: holds when b moves the stated
    way from a and the move is resolved."""
    from snowtire.stats import differs
    ok = (b.mean > a.mean if rises else b.mean < a.mean) and differs(a, b)
    return {"direction": name, "quantity": key, "from": [a.mean, a.se], "to": [b.mean, b.se],
            "holds": bool(ok)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--snow", choices=("paper", "densifying"), default="paper",
                   help="paper: the cap-less Drucker-Prager snow of the paper's Table 4; "
                        "densifying: the same with the densification cap "
                        "(snowtire.materials.densifying_snow, CRREL's 500 kg/m^3)")
    p.add_argument("--lattice-shift", type=float, default=0.0,
                   help="bed lattice shift, fraction of a spacing along the track (-)")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    from snowtire.drive import DriveConfig, run_drive
    from snowtire.materials import densifying_snow

    base = DriveConfig(lattice_shift=args.lattice_shift)
    if args.snow == "densifying":
        base = replace(base, material=densifying_snow())
    snow = base.material
    runs = {
        "default": base,
        "polished": replace(base, tread="polished", tread_height=0.0),
        "load_5075": replace(base, load=5075.0),
        "pressure_0.20": replace(base, pressure=0.20e6),
        "pressure_0.30": replace(base, pressure=0.30e6),
        # 15 mm at 7.5 mm spacing: two layers (the drive warns)
        "thin_snow": replace(base, depth=0.015, spacing=0.0075),
        "slip_0.05": replace(base, slip=0.05),
        "slip_0.4": replace(base, slip=0.4),
        "free_rolling": replace(base, slip=None),
        "cohesion_500": replace(base, material=replace(snow, cohesion=500.0)),
        "cohesion_20000": replace(base, material=replace(snow, cohesion=20000.0)),
        "friction_angle_30": replace(base, material=replace(snow, friction_angle=30.0)),
    }
    t0 = time.perf_counter()
    res = {}
    for name, cfg in runs.items():
        res[name] = run_drive(cfg)
        s = res[name].steady
        print(json.dumps({name: {"net_traction_N": [s["net_traction"].mean, s["net_traction"].se],
                                 "sinkage_m": [s["sinkage"].mean, s["sinkage"].se],
                                 "adhesion": [s["adhesion"].mean, s["adhesion"].se],
                                 "wall_time_s": res[name].info["wall_time_s"]}}), flush=True)
    st = {k: r.steady for k, r in res.items()}
    d = st["default"]
    checks = [
        _pair("lugs above polished", st["polished"]["net_traction"], d["net_traction"], True,
              "net_traction_N"),
        _pair("traction rises with load", d["net_traction"], st["load_5075"]["net_traction"],
              True, "net_traction_N"),
        _pair("sinkage rises with load", d["sinkage"], st["load_5075"]["sinkage"], True,
              "sinkage_m"),
        _pair("sinkage falls with pressure", st["pressure_0.20"]["sinkage"],
              st["pressure_0.30"]["sinkage"], False, "sinkage_m"),
        _pair("thin snow brings tire-pavement contact", d["pavement_force_z"],
              st["thin_snow"]["pavement_force_z"], True, "pavement_force_z_N"),
        _pair("mu_L rises from S_R 0.05 to 0.2", st["slip_0.05"]["adhesion"], d["adhesion"],
              True, "adhesion"),
        _pair("mu_L responds to cohesion", st["cohesion_500"]["adhesion"],
              st["cohesion_20000"]["adhesion"], True, "adhesion"),
        _pair("mu_L responds to friction angle", d["adhesion"],
              st["friction_angle_30"]["adhesion"], True, "adhesion"),
    ]
    mu = d["adhesion"]
    checks.append({"direction": "mu_L at S_R 0.2 in 0.15-0.40", "quantity": "adhesion",
                   "value": [mu.mean, mu.se], "holds": bool(0.15 <= mu.mean <= 0.40)})
    free = st["free_rolling"]["net_traction"]
    checks.append({"direction": "free rolling: small negative net traction",
                   "quantity": "net_traction_N", "value": [free.mean, free.se],
                   "holds": bool(free.mean < -2.0 * free.se
                                 and abs(free.mean) < 0.2 * base.load)})
    eb = res["default"].info["energy_balance"]
    checks.append({"direction": "energy residual < 5 % of external work, friction >= 0",
                   "quantity": "residual_over_external_work",
                   "value": [eb["residual_over_external_work"], eb["friction_dissipation_J"]],
                   "holds": bool(eb["residual_over_external_work"] < 0.05
                                 and eb["friction_dissipation_J"] >= 0.0)})
    hi = st["slip_0.4"]["adhesion"]
    report = {"scenario": "reduced drive (DriveConfig())", "snow": args.snow,
              "lattice_shift": args.lattice_shift, "checks": checks,
              "all_hold": all(c["holds"] for c in checks),
              "reported": {"mu_L_at_S_R_0.4": [hi.mean, hi.se],
                           "mu_L_falls_past_0.2": bool(hi.mean < mu.mean),
                           "net_traction_with_pressure_N": [
                               st["pressure_0.20"]["net_traction"].mean, d["net_traction"].mean,
                               st["pressure_0.30"]["net_traction"].mean]},
              "total_wall_time_s": time.perf_counter() - t0}
    print(json.dumps(report, indent=1, default=float))


if __name__ == "__main__":
    main()
