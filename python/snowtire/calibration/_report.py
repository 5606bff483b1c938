"""The readable report of a diagnosis: OUT/report.md with a mechanism table,
the fitted parameters, the held-out gain, and (when matplotlib is installed)
plots of data vs baseline vs extended and of residuals against covariates."""
from __future__ import annotations

import math
import os

import numpy as np

__all__ = ["write_report"]


def _f(v, fmt="{:.4g}"):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return fmt.format(v)


def _plots(diag, out) -> dict:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return {}
    paths = {}
    # data vs baseline vs extended, one panel per curve type (first 6 experiments each)
    kinds = {}
    for eid, curves in diag.curves.items():
        for yn, c in curves.items():
            kinds.setdefault((diag.covariates[eid]["test_type"], yn), []).append((eid, c))
    fig, axes = plt.subplots(1, len(kinds), figsize=(5 * len(kinds), 4), squeeze=False)
    for ax, ((tt, yn), items) in zip(axes[0], sorted(kinds.items())):
        for _eid, c in items[:6]:
            ax.plot(c["x"], c["y"], ".", ms=2)
            if c["baseline"] is not None:
                ax.plot(c["x"], c["baseline"], "k--", lw=0.8)
            if c["extended"] is not None:
                ax.plot(c["x"], c["extended"], "r-", lw=0.8)
        ax.set_title(f"{tt}: {yn}\n(dots data, -- baseline, red extended)", fontsize=8)
        ax.set_xlabel(items[0][1] and "x")
    fig.tight_layout()
    paths["curves"] = os.path.join(out, "curves.png")
    fig.savefig(paths["curves"], dpi=110)
    plt.close(fig)
    # whitened baseline residual (mean per experiment) against covariates
    covs = [c for c in ("confining_pressure_Pa", "normal_stress_Pa", "strain_rate_1_s",
                        "density_kg_m3", "temperature_C", "load_N", "snow_depth_m",
                        "inflation_Pa", "plate_width_m")
            if any(c in v for v in diag.covariates.values())]
    fig, axes = plt.subplots(1, len(covs), figsize=(4 * len(covs), 3.2), squeeze=False)
    for ax, cv in zip(axes[0], covs):
        xs, ys = [], []
        for eid, rs in diag.residuals.items():
            v = diag.covariates[eid].get(cv)
            if v is None:
                continue
            for r in rs.values():
                xs.append(v)
                ys.append(float(np.mean(r)))
        ax.plot(xs, ys, "o", ms=3)
        ax.axhline(0.0, color="k", lw=0.5)
        if cv == "strain_rate_1_s" and xs:
            ax.set_xscale("log")
        ax.set_xlabel(cv)
        ax.set_ylabel("mean whitened residual")
    fig.tight_layout()
    paths["residuals"] = os.path.join(out, "residuals.png")
    fig.savefig(paths["residuals"], dpi=110)
    plt.close(fig)
    return paths


def write_report(diag, out) -> dict:
    """Write OUT/report.md (and PNG plots when matplotlib is available)."""
    plots = _plots(diag, out)
    d = diag.to_dict()
    L = [f"# snowtire diagnosis: **{diag.outcome}**", ""]
    if diag.causes:
        L.append(f"Accepted causes, most important first: **{', '.join(diag.causes)}**.")
    if diag.ambiguous:
        a = diag.ambiguous
        L.append(f"The data cannot tell **{a['mechanisms'][0]}** from **{a['mechanisms'][1]}** "
                 f"(fingerprint cosine {a['cosine']:.3f}). The experiment that would separate "
                 f"them: {a['separating_experiment']['description']}.")
    route = "emulated plate/tire" if d["info"].get("route") == "emulator" else "lab"
    L += ["", f"{d['info']['n_experiments']} {route} experiments, {d['info']['n_points']} points; "
          f"{d['info']['evaluations']} model evaluations in {d['info']['seconds']:.1f} s.", ""]
    g = diag.gof
    L += ["## Goodness of fit", "",
          f"- baseline reduced chi-square (whitened by the noise model): "
          f"{g['baseline_chi2_reduced']:.3f}",
          f"- final model: {g['chi2_reduced']:.3f} (equivalence tolerance 1 + "
          f"{g['tolerance']}: {'passes' if g['passes'] else 'fails'})", ""]
    h = diag.heldout
    L += ["## Held-out error", "",
          f"Folds: {h['folds']} ({h['n_folds']}); error unit: {h['error_unit']}.", "",
          f"- baseline {h['baseline_error']:.1f}, extended {h['extended_error']:.1f}",
          f"- gain 1 - err_ext/err_base = {_f(h['gain'], '{:.4f}')} +- "
          f"{_f(h['gain_se'], '{:.4f}')}", ""]
    L += ["## Mechanisms", "",
          "| mechanism | statistic | q (BH) | identifiability | gain | gain SE | "
          "extrapolation gain | effect | verdict |",
          "|---|---|---|---|---|---|---|---|---|"]
    for m, s in diag.mechanisms.items():
        eff = ", ".join(f"{k} = {v:.4g} +- {s['effect_se'][k]:.2g}"
                        for k, v in s.get("effect", {}).items())
        L.append(f"| {m} | {_f(s.get('statistic'), '{:.2f}')} | {_f(s.get('q_value'), '{:.3g}')}"
                 f" | {_f(s.get('identifiability'), '{:.3f}')} | {_f(s.get('gain'), '{:.4f}')} "
                 f"| {_f(s.get('gain_se'), '{:.4f}')} | {_f(s.get('extrapolation_gain'), '{:.4f}')}"
                 f" | {eff or '-'} | {s['verdict']} |")
    L += ["", "## Parameters", "", "| parameter | baseline | extended | unit |",
          "|---|---|---|---|"]
    for k, v in diag.baseline["parameters"].items():
        L.append(f"| {k} | {v:.5g} | {diag.extended['parameters'][k]:.5g} | "
                 f"{diag.baseline['units'][k]} |")
    for m, ps in diag.extended["mechanisms"].items():
        for k, v in ps.items():
            L.append(f"| {m}: {k} | 0 | {v:.5g} | (catalogue) |")
    if diag.detectable:
        L += ["", "## Smallest detectable effects (80 % power)", ""]
        for m, ps in diag.detectable.items():
            L.append(f"- {m}: " + ", ".join(f"{k} {v:.3g}" for k, v in ps.items()))
    L += ["", "## Noise model", ""]
    for t, v in diag.noise.items():
        if "description" in v:
            L.append(f"- {t}: {v['description']}")
        else:
            L.append(f"- {t}: point factor {v['point_factor']:.3f}, offset {v['offset']:.4f} "
                     f"of the curve scale, from {v['source']}")
    edge = diag.info.get("baseline_at_design_edge")
    if edge:
        L += ["", f"**The re-tuned baseline sits at the edge of the emulator's design** for "
              f"{', '.join(edge)}: the best baseline may lie outside the design, so extend it "
              f"before reading a misfit as the model's."]
    num = diag.info.get("numerical")
    if num:
        L += ["", "## Numerical check (particle resolution)", "",
              f"- second resolution {num['resolution']}: baseline shift RMS "
              f"{num['shift_rms_over_noise']:.2f} noise sd",
              f"- reduced chi-square {num['chi2_reduced_baseline']:.3f} at the emulator's "
              f"resolution, {num['chi2_reduced_second_resolution']:.3f} refitted with the "
              f"second resolution's shift: the resolution "
              f"{'explains' if num['explains_misfit'] else 'does not explain'} the misfit"]
    for name, p in plots.items():
        L += ["", f"![{name}]({os.path.basename(p)})"]
    path = os.path.join(out, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(L) + "\n")
    return {"report": path, **plots}
