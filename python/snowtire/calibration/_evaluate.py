"""Fast, repeated model evaluation of a set of lab experiments (the engine of
:mod:`snowtire.calibration.diagnosis`).

The lab paths (triaxial, oedometer, direct shear as simple shear; the same
paths as :mod:`snowtire.calibration.fit`) depend only on the experiments, not on
the parameters, so they are built once; each evaluation is one C++
material-point run per experiment (``_core.run_material_point``, the update
the SPH step calls), threaded over experiments (the C++ call releases the GIL).
Every run gets its experiment's density (then the current density of the
path), nominal strain rate and temperature in the model's context, so rate,
density and temperature terms see the lab conditions.
"""
from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .. import _core
from .. import material_point as mp
from ..materials import SnowMaterial
from .data import CURVES, LAB_TESTS, MeasuredData
from .fit import CONSOLIDATION_POINTS, _consolidation, _grid

__all__ = ["LabEvaluator"]


@dataclass
class _Path:
    eid: str
    test_type: str
    density: float
    rate: float
    temperature: float
    dL: np.ndarray
    mode: np.ndarray
    target: np.ndarray
    start: int                       # row of the consolidated state
    where: dict                      # y_name -> rows of the data x in the output


def _path(test_type, condition, grid):
    """(dL, mode, target, start) of a lab path on a strain grid from 0."""
    nc = CONSOLIDATION_POINTS
    n = grid.size - 1
    dL1 = np.zeros((n, 9))
    m1 = np.zeros((n, 6), np.int32)
    t1 = np.zeros((n, 6))
    if test_type == "triaxial":
        dL0, m0, t0 = _consolidation(nc, [0, 1, 2, 3, 4, 5], 0.0)
        t0[:, :3] = -condition * np.linspace(0.0, 1.0, nc + 1)[1:, None]
        dL1[:, 8] = np.diff(np.log1p(-grid))
        m1[:, :2] = mp.STRESS
        t1[:, :2] = -condition
    elif test_type == "oedometer":
        dL0, m0, t0 = np.zeros((0, 9)), np.zeros((0, 6), np.int32), np.zeros((0, 6))
        nc = 0
        dL1[:, 8] = np.diff(np.log1p(-grid))
    else:
        dL0, m0, t0 = _consolidation(nc, [2], condition)
        dL1[:, 2] = np.diff(grid)                       # L_xz: v_x = gamma_dot z
        m1[:, 2] = mp.STRESS
        t1[:, 2] = -condition
    return (np.ascontiguousarray(np.vstack([dL0, dL1])),
            np.ascontiguousarray(np.vstack([m0, m1]), dtype=np.int32),
            np.ascontiguousarray(np.vstack([t0, t1])), nc)


def experiment_condition(e) -> float:
    """The controlling stress (Pa) of a lab experiment: confining pressure
    (triaxial), normal stress (direct shear), 0 (oedometer)."""
    if e.test_type == "direct_shear":
        return float(e.conditions["normal_stress_Pa"])
    return float(e.conditions.get("confining_pressure_Pa", 0.0))


class LabEvaluator:
    """Model predictions y(material) at every measured point of ``eids``.

    Args:
        data: MeasuredData.
        eids: the lab experiment ids (order kept; observations in each
            experiment's curve order, y names in CURVES order).
        max_increment: longest engineering-strain step (shear strain for
            direct shear) between measured points.
        extra: optional {eid: tuple of y names} to predict beyond the measured
            curves (same x as the experiment's first curve); used to design a
            separating experiment.
        threads: worker threads (default: the CPU count, at most 8).

    Attributes:
        y (N,): the measured values; curve_slices: list of (eid, y_name, slice).
    """

    def __init__(self, data: MeasuredData, eids, max_increment: float, threads: int | None = None,
                 experiments=None):
        self.paths = []
        ys, sig, slices = [], [], []
        start = 0
        exps = experiments or {}
        for eid in eids:
            e = exps.get(eid) or data.experiments[eid]
            curves = exps.get(eid + "/curves") or data.observations[eid]
            tt = e.test_type
            if tt not in LAB_TESTS:
                raise ValueError(f"not a lab experiment: {eid!r} ({tt})")
            scale = 1.0 / e.conditions["specimen_height_m"] if tt == "direct_shear" else 1.0
            names = [yn for yn in CURVES[tt][1] if yn in curves]
            xs = {yn: np.asarray(curves[yn].x, float) * scale for yn in names}
            grid = _grid(np.concatenate([xs[yn] for yn in names]), max_increment)
            dL, mode, target, nc = _path(tt, experiment_condition(e), grid)
            where = {yn: np.searchsorted(grid, xs[yn]) + nc for yn in names}
            rate = e.conditions.get("strain_rate_1_s")
            temp = e.conditions.get("temperature_C")
            self.paths.append(_Path(eid, tt, float(e.density_kg_m3),
                                    -1.0 if rate is None else float(rate),
                                    math.nan if temp is None else float(temp),
                                    dL, mode, target, nc, where))
            for yn in names:
                c = curves[yn]
                n = c.y.size
                ys.append(np.asarray(c.y, float))
                s = c.y_sigma if c.y_sigma is not None else np.full(n, np.nan)
                sig.append(np.asarray(s, float))
                slices.append((eid, yn, slice(start, start + n)))
                start += n
        self.y = np.concatenate(ys) if ys else np.zeros(0)
        self.y_sigma = np.concatenate(sig) if sig else np.zeros(0)
        self.curve_slices = slices
        self.n = start
        self.threads = max(1, min(8, threads or os.cpu_count() or 1))
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        self.evaluations = 0

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    @staticmethod
    def _one(model, p: _Path) -> dict:
        out = _core.run_material_point(model, np.zeros(6), p.dL, p.mode, p.target, p.density,
                                       1.0, strain_rate=p.rate, temperature=p.temperature)
        st, sn = out["stress"], out["strain"]
        res = {}
        for yn, rows in p.where.items():
            if yn == "deviatoric_stress_Pa":
                v = -st[:, 2] + 0.5 * (st[:, 0] + st[:, 1])
            elif yn == "volumetric_strain":
                v = -np.expm1((sn[:, :3] - sn[p.start, :3]).sum(axis=1))
            elif yn == "axial_stress_Pa":
                v = -st[:, 2]
            else:                                   # shear_stress_Pa
                v = st[:, 5]
            res[yn] = v[rows]
        return res

    def predict_dict(self, material: SnowMaterial) -> dict:
        """{eid: {y_name: array}} for a SnowMaterial (always the extended C++
        model, which reproduces the baseline to round-off with every term off).
        Raises RuntimeError where the driver fails."""
        model = material.model(3, extended=True)
        self.evaluations += 1
        if self._pool is None:
            outs = [self._one(model, p) for p in self.paths]
        else:
            outs = list(self._pool.map(lambda p: self._one(model, p), self.paths))
        return {p.eid: o for p, o in zip(self.paths, outs)}

    def __call__(self, material: SnowMaterial) -> np.ndarray:
        """(N,) predictions in the order of ``y``."""
        d = self.predict_dict(material)
        out = np.empty(self.n)
        for eid, yn, sl in self.curve_slices:
            out[sl] = d[eid][yn]
        return out
