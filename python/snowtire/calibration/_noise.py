"""The measurement-noise model of a diagnosis: a per-point part and a
per-curve offset, estimated from replicates, and the whitening it implies.

Model (per curve type t = (test type, y name); docs/discrepancy.md, "Noise"):

    y_i = eta_i + f_t sigma_i eps_i + tau_t S_c zeta_c,    eps, zeta ~ N(0, 1)

with sigma_i the stated ``y_sigma`` (or, where a curve has none, S_c: the noise
is then relative to the curve scale), S_c = max |y| of curve c (a property of
the data, so the model is unit-free), f_t a factor on the stated precision and
tau_t the relative per-curve offset (a lab's zeroing or specimen-to-specimen
variation: correlated within a curve, so n points are not n independent
pieces of evidence).

Estimation, model-free, from replicate sets (same test type and conditions,
the same x): the deviations d_k = y_k - mean over the set.  Within a curve the
offset cancels on removing the curve mean of d_k / sigma: the pooled
within-curve variance gives f_t^2.  The curve means of d_k / S give
tau_t^2 (1 - 1/K) plus the point part, which is subtracted.  A type without
replicates takes f_t = 1 (the stated precision; if none, the residual RMS of
the fit within curves) and tau_t from the curve means of the fit's residuals:
conservative (a discrepancy there counts as noise) and said in the result.

Whitening: with D = diag(f^2 sigma^2) and v = (tau S)^2 the covariance of a
curve is C = D + v 1 1^T; e = (I - c u u^T) D^(-1/2) r, u = D^(-1/2) 1 / |.|,
c = 1 - 1 / sqrt(1 + v |D^(-1/2) 1|^2), has e^T e = r^T C^-1 r.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .thresholds import DUPLICATE_RTOL

__all__ = ["NoiseModel", "estimate_noise"]


@dataclass
class NoiseModel:
    """Per curve type: factor f on sigma, relative offset tau, how estimated.

    types: {"test_type/y_name": {"point_factor", "offset", "relative_point",
    "source", "replicate_sets"}}."""

    types: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {k: dict(v) for k, v in self.types.items()}


class Whitener:
    """e = W^(1/2) r for every curve of a LabEvaluator-ordered vector."""

    def __init__(self, slices, curve_types, y, y_sigma, noise: NoiseModel):
        self.n = y.size
        self.scale_inv = np.empty(self.n)           # 1 / (f sigma)
        self.blocks = []                            # (slice, u (unit), c)
        for (_eid, _yn, sl), t in zip(slices, curve_types):
            nt = noise.types[t]
            yc, sc = y[sl], y_sigma[sl]
            S = max(float(np.abs(yc).max()), 1e-300)
            if np.all(np.isfinite(sc)):
                s = nt["point_factor"] * sc
            else:
                s = np.full(yc.size, nt["relative_point"] * S)
            s = np.maximum(s, 1e-12 * S)
            inv = 1.0 / s
            self.scale_inv[sl] = inv
            v = (nt["offset"] * S) ** 2
            u = inv.copy()
            u2 = float(u @ u)
            c = 1.0 - 1.0 / np.sqrt(1.0 + v * u2)
            self.blocks.append((sl, u / np.sqrt(u2), c))

    def __call__(self, r: np.ndarray) -> np.ndarray:
        """Whiten a residual vector (N,) or the columns of a matrix (N, k)."""
        z = r * (self.scale_inv if r.ndim == 1 else self.scale_inv[:, None])
        out = z.copy()
        for sl, u, c in self.blocks:
            if c == 0.0:
                continue
            zb = z[sl]
            out[sl] = zb - c * np.outer(u, u @ zb) if zb.ndim > 1 else zb - c * u * (u @ zb)
        return out


def _unique_curves(curves):
    """Drop exact copies (a duplicated record is not a replicate)."""
    keep = []
    for c in curves:
        if any(c.y.shape == k.y.shape and np.allclose(c.y, k.y, rtol=DUPLICATE_RTOL, atol=0.0)
               for k in keep):
            continue
        keep.append(c)
    return keep


def estimate_noise(data, replicate_sets, curve_types, slices, y, y_sigma, residual=None):
    """The NoiseModel of the data (see the module docstring).

    Args:
        data: MeasuredData; replicate_sets: list of tuples of experiment ids.
        curve_types: the type key of every curve in ``slices`` order.
        residual: (N,) residual of a fit, used only for types without replicates.
    """
    acc = {t: {"ss_w": 0.0, "dof_w": 0.0, "ss_m": 0.0, "pt_m": 0.0, "dof_m": 0.0, "sets": 0,
               "rel_ss": 0.0, "rel_dof": 0.0}
           for t in set(curve_types)}
    for ids in replicate_sets:
        tt = data.experiments[ids[0]].test_type
        for yn in {t.split("/", 1)[1] for t in acc if t.startswith(tt + "/")}:
            t = f"{tt}/{yn}"
            cs = [data.observations[i][yn] for i in ids if yn in data.observations.get(i, {})]
            cs = [c for c in _unique_curves(cs)]
            if len(cs) < 2 or any(c.x.shape != cs[0].x.shape or not np.allclose(c.x, cs[0].x)
                                  for c in cs):
                continue
            Y = np.array([c.y for c in cs])
            k, n = Y.shape
            if n < 3:
                continue
            S = np.abs(Y).max(axis=1)
            sig = np.array([c.y_sigma if c.y_sigma is not None else np.full(n, np.nan)
                            for c in cs])
            D = Y - Y.mean(axis=0)
            a = acc[t]
            a["sets"] += 1
            # relative point noise (for curves without y_sigma), within curves
            Dr = D / S.mean()
            Dc = Dr - Dr.mean(axis=1, keepdims=True)
            a["rel_ss"] += float((Dc ** 2).sum())
            a["rel_dof"] += (k - 1) * (n - 1)
            if np.all(np.isfinite(sig)):
                sm = sig.mean(axis=0)
                # the offset is constant in y units: remove each curve's
                # (precision-weighted) mean deviation first, then standardise
                w = 1.0 / sm ** 2
                dbar = (D * w).sum(axis=1, keepdims=True) / w.sum()
                Z = (D - dbar) / sm
                a["ss_w"] += float((Z ** 2).sum())
                a["dof_w"] += (k - 1) * (n - 1)
                pt = float((sm ** 2).mean() / n) / S.mean() ** 2     # point part of a curve mean
            else:
                pt = float((Dc ** 2).sum()) / ((k - 1) * (n - 1)) / n
            m = D.mean(axis=1) / S.mean()
            a["ss_m"] += float((m ** 2).sum())
            a["dof_m"] += k - 1
            a["pt_m"] += pt * (k - 1)
    types = {}
    for t, a in acc.items():
        f = float(np.sqrt(a["ss_w"] / a["dof_w"])) if a["dof_w"] > 0 else 1.0
        rel = float(np.sqrt(a["rel_ss"] / a["rel_dof"])) if a["rel_dof"] > 0 else np.nan
        if a["dof_m"] > 0:
            pt = a["pt_m"] / a["dof_m"]
            # the point part with sigma is scaled by f^2; the relative one is measured as is
            tau2 = a["ss_m"] / a["dof_m"] - (f ** 2 if a["dof_w"] > 0 else 1.0) * pt
            tau = float(np.sqrt(max(tau2, 0.0)))
            source = f"replicates ({a['sets']} sets)"
        else:
            tau, source = np.nan, "residuals (no replicates)"
        types[t] = {"point_factor": f, "offset": tau, "relative_point": rel, "source": source,
                    "replicate_sets": a["sets"]}
    # types without replicate information: from the residual of a fit
    if residual is not None:
        for t, v in types.items():
            idx = [sl for ct, (_, _, sl) in zip(curve_types, slices) if ct == t]
            if not np.isfinite(v["offset"]) or not np.isfinite(v["relative_point"]):
                means, within, dof = [], 0.0, 0
                for sl in idx:
                    S = max(float(np.abs(y[sl]).max()), 1e-300)
                    r = residual[sl] / S
                    means.append(r.mean())
                    within += float(((r - r.mean()) ** 2).sum())
                    dof += r.size - 1
                if not np.isfinite(v["relative_point"]):
                    v["relative_point"] = float(np.sqrt(within / max(dof, 1)))
                if not np.isfinite(v["offset"]):
                    v["offset"] = float(np.sqrt(np.mean(np.square(means)))) if means else 0.0
    for v in types.values():
        for key, default in (("offset", 0.0), ("relative_point", 0.02)):
            if not np.isfinite(v[key]):
                v[key] = default
    return NoiseModel(types)
