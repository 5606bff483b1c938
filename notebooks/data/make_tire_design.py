"""Regenerate the stored drive design of notebooks/tire_interlocking.ipynb.

Runs the reduced drive (snowtire.drive, DriveConfig defaults) at a 12.5 mm
particle spacing over a 30-run Latin hypercube (a third on the baseline face,
interlocking off) of the snow friction angle, the snow-tire contact friction,
the interlocking peak-friction increase, the slip ratio and the wheel load,
and writes tire_design_12.5mm.json (snowtire.calibration.emulator.Emulator.save).
About 1.5-3 minutes per run on 2 cores: ~1-1.5 hours in all.  The file is
rewritten after every run, so an interrupted run keeps what it had.

    python notebooks/data/make_tire_design.py [--runs 30] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from snowtire.calibration.emulator import EmulatorInput, latin_hypercube, tire_runner
from snowtire.drive import DriveConfig

#: the design's fixed resolution (the numerical factor) and conditions
SPACING = 0.0125
#: the interlocking hump's shape, fixed at the top of its catalogue range (5 %
#: plastic strain) so the peak reaches the large strains of the snow under a lug
PEAK_PLASTIC_STRAIN = 0.05
INPUTS = [
    EmulatorInput("friction_angle", 18.0, 32.0, "parameter", "deg"),
    EmulatorInput("contact_friction", 0.20, 0.50, "parameter", "-"),
    EmulatorInput("interlocking.peak_friction_increase_deg", 0.0, 10.0, "mechanism", "deg"),
    EmulatorInput("slip_ratio", 0.05, 0.35, "covariate", "-"),
    EmulatorInput("load_N", 3500.0, 5500.0, "covariate", "N"),
]


SHAPES = {"interlocking": {"peak_plastic_strain": PEAK_PLASTIC_STRAIN}}


def base_config(spacing: float = SPACING) -> DriveConfig:
    return DriveConfig(spacing=spacing)


def fixed_conditions(cfg: DriveConfig) -> dict:
    return {"inflation_Pa": cfg.pressure, "speed_m_s": cfg.speed, "snow_depth_m": cfg.depth,
            "tread": cfg.tread, "density_kg_m3": cfg.material.density}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", default=str(Path(__file__).parent))
    a = ap.parse_args(argv)
    X = latin_hypercube(INPUTS, a.runs, seed=a.seed, baseline_fraction=1 / 3)
    # every third run on the baseline face, so that a design stopped early
    # still has its share of baseline runs
    n_base = int(round(a.runs / 3))
    base_rows, other = list(range(a.runs - n_base, a.runs)), list(range(a.runs - n_base))
    order = []
    while base_rows or other:
        order += other[:2] + base_rows[:1]
        other, base_rows = other[2:], base_rows[1:]
    X = X[order]
    cfg = base_config()
    run = tire_runner(cfg, shapes=SHAPES)
    out = Path(a.out) / "tire_design_12.5mm.json"
    rows, outs, ses, walls = [], {}, {}, []
    for j, x in enumerate(X):
        values = {i.name: float(v) for i, v in zip(INPUTS, x)}
        t0 = time.perf_counter()
        o, s = run(values)
        walls.append(time.perf_counter() - t0)
        rows.append(x.tolist())
        for k in o:
            outs.setdefault(k, []).append(float(o[k]))
            ses.setdefault(k, []).append(float(s[k]))
        doc = {"test_type": "tire_traction",
               "resolution": {"spacing_m": SPACING, "tire_resolution": cfg.resolution},
               "fixed": fixed_conditions(cfg),
               "source": ("snowtire reduced drive (DriveConfig defaults, spacing 12.5 mm, "
                          "interlocking peak_plastic_strain 0.05), made by "
                          "notebooks/data/make_tire_design.py"),
               "seed": 0, "restarts": 4,
               "inputs": [{"name": i.name, "low": i.low, "high": i.high, "kind": i.kind,
                           "unit": i.unit} for i in INPUTS],
               "X": rows, "outputs": outs, "output_se": ses, "wall_s": walls}
        out.write_text(json.dumps(doc, indent=1))
        print(f"run {j + 1}/{len(X)} {values} -> {o} (+- {s}) {walls[-1]:.0f} s", flush=True)
    print("mean wall per run", float(np.mean(walls)))


if __name__ == "__main__":
    main()
