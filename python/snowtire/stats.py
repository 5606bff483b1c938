"""Steady-state statistics of correlated time series (drives, rigs).

A drive's traction is sampled as interval means (one per output interval),
and consecutive samples are correlated: the lugs pass at about 80 Hz at
8.33 m/s, so a sample carries the phase of the lug passage.  The standard
error of a steady mean is therefore computed from *batch means* over whole
periods of that passage (Flyvbjerg & Petersen 1989, J. Chem. Phys. 91, 461;
Law & Kelton, *Simulation Modeling and Analysis*, ch. 9): the window is cut
into B batches of whole periods, and SE = std(batch means, ddof=1) / sqrt(B).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ._validate import (
    InputError,
    _as_float_array,
    finite_array,
    instance,
    integer,
    non_negative,
    number,
    positive,
)


def _vector(name: str, value, n: int, unit: str = "") -> tuple[float, ...]:
    """Exactly n finite numbers (not strings: '0.1' is refused), as floats."""
    return tuple(float(v) for v in finite_array(name, value, shape=(n,), unit=unit))


def _real_or_nan(name: str, value, minimum: float | None = None) -> float:
    """A real number; NaN (unknown) allowed, else finite and >= minimum."""
    v = number(name, value)
    if not math.isnan(v) and (not math.isfinite(v) or (minimum is not None and v < minimum)):
        lim = "" if minimum is None else f" >= {minimum}"
        raise InputError(f"{name} must be a finite number{lim} or NaN, got {value!r}")
    return v


@dataclass
class SteadyMean:
    """A steady-state average with its uncertainty.

    mean: the time-weighted mean over the window (unit of the series).
    se: standard error from batch means (same unit); NaN with fewer than 2 batches.
    window: (start, end) times of the window (s).
    n_batches: batches used; batch_length: s, each a whole number of periods.
    """

    mean: float
    se: float
    window: tuple
    n_batches: int
    batch_length: float

    def __post_init__(self):
        self.mean = _real_or_nan("mean", self.mean)
        self.se = _real_or_nan("se", self.se, 0.0)
        if isinstance(self.window, (str, bytes)) or not hasattr(self.window, "__len__") \
                or len(self.window) != 2:
            raise InputError(f"window must be (start, end) in s, got {self.window!r}")
        self.window = tuple(_real_or_nan(f"window[{i}]", w) for i, w in enumerate(self.window))
        self.n_batches = integer("n_batches", self.n_batches, minimum=0)
        self.batch_length = _real_or_nan("batch_length", self.batch_length, 0.0)

    def to_dict(self) -> dict:
        return asdict(self)


def interval_means(elapsed, integral) -> np.ndarray:
    """Interval means of a quantity from its running integral.

    Args:
        elapsed: (K,) running integration time (s) at each sample.
        integral: (K,) or (K, m) running integral (quantity x s) at the samples.
    Returns:
        (K-1,) or (K-1, m): the mean over each interval between samples;
        NaN where no time passed.
    """
    t = finite_array("elapsed", elapsed, shape=(None,), unit="s")
    q = _as_float_array("integral", integral)
    if q.ndim not in (1, 2) or q.shape[0] != t.shape[0]:
        raise InputError(f"integral must have shape ({t.shape[0]},) or ({t.shape[0]}, m) "
                         f"(one row per sample of elapsed), got shape {q.shape}")
    dt = np.diff(t)
    dq = np.diff(q, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = dq / (dt if dq.ndim == 1 else dt[:, None])
    out[dt <= 0.0] = np.nan
    return out


def _batches(t_end, values, window, period, dt, min_batches, name="values"):
    """The batching of batch_means: (kept samples' values (M,) and lengths
    (M,), window start s, span s, the batches' sample masks over the kept
    samples (empty below min_batches whole periods), whole periods in the
    span, batch length s)."""
    t = finite_array("t_end", t_end, shape=(None,), unit="s")
    if t.size == 0:
        raise InputError("t_end must hold at least one sample, got shape (0,)")
    v = _as_float_array(name, values)          # NaN samples are skipped
    if v.shape != t.shape:
        raise InputError(f"{name} must have shape {t.shape} (one per t_end), got shape "
                         f"{v.shape}")
    period = positive("period", period, "s")
    lo, hi = _vector("window", window, 2, "s")
    if not hi > lo:
        raise InputError(f"window end {hi} s must exceed its start {lo} s")
    min_batches = integer("min_batches", min_batches, minimum=1)
    if dt is None:
        dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if t.size > 1 else 0.0))
    else:
        dt = finite_array("dt", dt, unit="s")
        if dt.shape != t.shape:
            raise InputError(f"dt must have shape {t.shape} (one per t_end), got shape "
                             f"{dt.shape}")
    t0 = t - dt
    sel = (t0 >= lo - 1e-12) & (t <= hi + 1e-12) & np.isfinite(v) & (dt > 0.0)
    if not sel.any():
        raise InputError(f"no samples lie inside the window [{lo}, {hi}] s")
    ts, vs, ws = t[sel], v[sel], dt[sel]
    start = float((ts - ws).min())
    span = float(ts.max()) - start
    n_periods = int(math.floor(span / period + 1e-9))
    if n_periods < min_batches:
        return vs, ws, start, span, [], n_periods, period
    per_batch = max(1, n_periods // min_batches) if n_periods < 2 * min_batches else 1
    # as many batches as whole periods allow (one period each) unless that
    # leaves fewer than min_batches
    n_b = n_periods // per_batch
    blen = per_batch * period
    mid = ts - 0.5 * ws
    masks = [m for m in ((mid >= start + b * blen) & (mid < start + (b + 1) * blen)
                         for b in range(n_b)) if m.any()]
    return vs, ws, start, span, masks, n_b, blen


def batch_means(t_end, values, window, period, *, dt=None, min_batches: int = 2) -> SteadyMean:
    """Steady mean and batch-means standard error of interval-mean samples.

    Args:
        t_end: (K,) end time of each sample's interval (s).
        values: (K,) interval means.
        window: (start, end) s: only intervals lying wholly inside count.
        period: s, the correlation period (the lug passage); each batch is the
            largest whole number of periods that gives at least ``min_batches``
            batches (at least one period each).
        dt: (K,) interval lengths (s); default from the differences of t_end
            (the first interval then takes the second's length).
    Returns:
        SteadyMean.  With fewer than ``min_batches`` whole periods in the
        window, se is NaN and n_batches says how many there were.
    """
    vs, ws, start, span, masks, n_b, blen = _batches(t_end, values, window, period, dt,
                                                     min_batches)
    mean = float(np.sum(vs * ws) / np.sum(ws))
    if not masks:
        return SteadyMean(mean, math.nan, (start, start + span), n_b, blen)
    means = np.asarray([np.sum(vs[m] * ws[m]) / np.sum(ws[m]) for m in masks])
    se = float(np.std(means, ddof=1) / math.sqrt(len(means))) if len(means) >= 2 else math.nan
    return SteadyMean(mean, se, (start, start + n_b * blen), len(means), blen)


def ratio_means(t_end, numerator, denominator, window, period, *, dt=None,
                min_batches: int = 2) -> SteadyMean:
    """Steady ratio of two interval-mean series, mean(numerator) /
    mean(denominator) over the window (the ratio of the means, not the mean
    of the per-interval ratios, which a denominator near zero in one
    interval would dominate), with the batch-means standard error of the
    batch ratios (the batches of batch_means).  Arguments as batch_means;
    numerator, denominator: (K,).  An interval counts where both are finite.
    Raises InputError where the denominator's window mean is zero."""
    num = _as_float_array("numerator", numerator)
    den = _as_float_array("denominator", denominator)
    if num.shape != den.shape:
        raise InputError(f"denominator must have the numerator's shape {num.shape}, got "
                         f"{den.shape}")
    both = np.where(np.isfinite(num) & np.isfinite(den), 0.0, np.nan)
    n, w, start, span, masks, n_b, blen = _batches(t_end, num + both, window, period, dt,
                                                   min_batches, "numerator")
    d = _batches(t_end, den + both, window, period, dt, min_batches, "denominator")[0]
    if np.sum(d * w) == 0.0:
        raise InputError("the denominator's mean over the window is 0: no ratio")
    mean = float(np.sum(n * w) / np.sum(d * w))
    if not masks:
        return SteadyMean(mean, math.nan, (start, start + span), n_b, blen)
    r = np.asarray([np.sum(n[m] * w[m]) / np.sum(d[m] * w[m]) for m in masks])
    se = float(np.std(r, ddof=1) / math.sqrt(len(r))) if len(r) >= 2 else math.nan
    return SteadyMean(mean, se, (start, start + n_b * blen), len(r), blen)


def differs(a: SteadyMean, b: SteadyMean, k: float = 2.0) -> bool:
    """True when |a - b| > k sqrt(se_a^2 + se_b^2) (k = 2 by default, >= 0)."""
    instance("a", a, SteadyMean)
    instance("b", b, SteadyMean)
    k = non_negative("k", k)
    return abs(a.mean - b.mean) > k * math.hypot(a.se, b.se)
