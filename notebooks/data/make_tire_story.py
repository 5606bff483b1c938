"""Regenerate the stored second-resolution runs of notebooks/tire_interlocking.ipynb.

1. Loads the drive design (tire_design_12.5mm.json, from make_tire_design.py).
2. Builds the "measured" mu-slip data: the B4 Magic-Formula snow curve at
   three loads (snowtire.calibration.emulator.magic_formula_data, the
   notebook's own call).
3. Fits the baseline through the emulator (snowtire.calibration.emulator).
4. Reruns the drive at that fitted baseline at the README's 10 mm spacing, at
   every condition of the data (9 drives, about 2 minutes each on 2 cores),
   and writes tire_resolution_check_10mm.json (a RunTable).

    python notebooks/data/make_tire_story.py [--design FILE] [--out DIR]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from make_tire_design import SHAPES, base_config  # noqa: E402

from snowtire.calibration.emulator import (  # noqa: E402
    EXAMPLES,
    Emulator,
    RunTable,
    calibrate_emulated,
    diagnose_emulated,
    magic_formula_data,
    tire_runner,
)

#: the notebook's data set (keep in step with notebooks/tire_interlocking.ipynb)
LOADS = (3600.0, 4535.0, 5400.0)
SLIPS = (0.05, 0.15, 0.3)
SIGMA = 0.02
SEED = 13
FINE_SPACING = 0.01


def story_data():
    return magic_formula_data(loads=LOADS, slips=SLIPS, sigma=SIGMA, replicates=2, seed=SEED)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default=str(EXAMPLES / "tire_design_12.5mm.json"))
    ap.add_argument("--out", default=str(EXAMPLES))
    a = ap.parse_args(argv)
    em = Emulator.load(a.design)
    print(em, em.validation(), flush=True)
    fit = calibrate_emulated(story_data(), em)
    print("baseline fit", fit.to_dict(), flush=True)
    values = dict(fit.parameters)
    conditions = [{"slip_ratio": s, "load_N": w} for w in LOADS for s in SLIPS]
    run = tire_runner(base_config(FINE_SPACING), shapes=SHAPES)
    t0 = time.perf_counter()
    table = RunTable.run(run, values, conditions, y_name="adhesion_coefficient", rtol=2e-3,
                         resolution={"spacing_m": FINE_SPACING,
                                     "tire_resolution": base_config().resolution})
    out = Path(a.out) / "tire_resolution_check_10mm.json"
    table.save(out)
    print("wrote", out, "in", time.perf_counter() - t0, "s", table.to_dict(), flush=True)
    d = diagnose_emulated(story_data(), em, resolution_check=table)
    print(d.summary())
    print(d.to_dict()["info"]["numerical"], d.to_dict()["mechanisms"])


if __name__ == "__main__":
    main()
