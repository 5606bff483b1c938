"""Property-based fuzzing of the main constructors (issue 12).

Each constructor gets random finite, non-finite, negative, zero, huge, tiny,
wrong-type and wrong-shape values (strings such as '5e6', None, bools,
complex numbers, numpy scalars, lists and arrays of the wrong shape), mixed
into otherwise valid arguments drawn around the defaults.  The only outcomes
allowed are

* ``snowtire.InputError`` (with a message), or
* an object whose documented invariants hold (stored numbers are Python
  floats and finite, positive masses and moduli, the exact bed mass, ...);

never a crash, a hang (more than ``HANG_S`` s in one call) or another
exception type.

Two layers:

* ``test_sweep``: deterministic, one field at a time, every value of the
  catalogue (``SPECIAL_NUMBERS``, ``WRONG_VALUES``, the default in other
  clothing, vectors with one component replaced or of the wrong shape) on top
  of the valid base arguments; it lists every failing (field, value).
* hypothesis tests: several fields fuzzed at once over valid values drawn
  around the defaults (random floats too), shrunk to a minimal example.

Valid boxes are kept small by the strategies (a valid bed draw holds at most a
few thousand particles); fuzzed spacings and corners are either valid or far
out (tiny spacings, 1e12 / 1e300 corners), and the code must refuse those huge
particle counts itself.  Nothing is stepped.  While these tests run, the
address space is capped (``MEMORY_CAP``), so that an allocation the code does not
check fails with MemoryError instead of exhausting the machine.

Hypothesis profiles (registered here, not in conftest): "ci", the default, is
derandomised with a fixed number of examples, no deadline (the hang guard
instead) and no example database, so a run is reproducible; "dev" draws ten
times as many, randomly, with a 2 s deadline.  ``HYPOTHESIS_PROFILE=dev``
picks it.  Time budget (ci profile, one thread): ~40 s measured, 60 s allowed.
"""
from __future__ import annotations

import contextlib
import copy
import dataclasses
import decimal
import faulthandler
import fractions
import math
import numbers
import os
import re
import reprlib
import resource
import signal
import warnings
from typing import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as hs
from hypothesis.control import currently_in_test_context

import snowtire as st
from snowtire import drive, fem, material_point, plate
from snowtire import tire as tire_mod

# ---------------------------------------------------------------- profiles
CI_EXAMPLES = 100
settings.register_profile(
    "ci", derandomize=True, max_examples=CI_EXAMPLES, deadline=None, database=None,
    print_blob=True, suppress_health_check=[HealthCheck.too_slow],
    # no explain phase: it re-runs a failing example many times over (minutes)
    phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink])
settings.register_profile(
    "dev", max_examples=10 * CI_EXAMPLES, deadline=2000,
    suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def _examples(fraction: float) -> settings:
    """Settings with ``fraction`` of the profile's max_examples."""
    return settings(max_examples=max(3, int(round(settings.default.max_examples * fraction))))


# ------------------------------------------------------------ hang guard
#: one call taking longer than this fails (a hang)
HANG_S = 5.0
#: a call stuck in C++ cannot be interrupted by SIGALRM (no bytecode runs):
#: faulthandler then aborts the process with a traceback once a test has run
#: this long (armed per test: re-arming it per call costs ~3 ms)
HARD_HANG_S = 900.0


def _event(what: str) -> None:
    """Count an outcome in hypothesis' statistics (outside a hypothesis test: nothing)."""
    if currently_in_test_context():
        event(what)


class Hang(Exception):
    """A call ran longer than HANG_S."""


def _on_alarm(signum, frame):
    raise Hang(f"call took more than {HANG_S} s")


#: address space this module's tests may use (bytes): what the package's own
#: allocation checks allow (memory_budget) plus 4 GiB for the interpreter and
#: libraries.  An unchecked huge allocation then fails with MemoryError (a
#: finding) instead of taking the machine's memory.
MEMORY_CAP = st._validate.memory_budget() + 4 * 2**30


@pytest.fixture(autouse=True)
def _guards():
    """Per test: the hard hang watchdog and the address-space cap."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = MEMORY_CAP if hard == resource.RLIM_INFINITY else min(MEMORY_CAP, hard)
    if soft == resource.RLIM_INFINITY or soft > cap:
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    faulthandler.dump_traceback_later(HARD_HANG_S, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextlib.contextmanager
def _time_limit():
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def attempt(fn, *args, **kwargs):
    """Call fn under the hang guard: (True, value) or (False, the InputError).

    Any other exception (or a Hang) propagates.  The documented UserWarnings
    (few particle layers, mesh aspect ratios) are silenced; numpy's
    ComplexWarning (a complex input silently cut to its real part) is an
    error; other warnings pass through to pytest's summary.
    """
    with _time_limit(), warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        try:
            value = fn(*args, **kwargs)
        except st.InputError as e:
            assert str(e).strip(), f"InputError without a message from {fn!r}"
            _event("refused (InputError)")
            return False, e
    _event("accepted")
    return True, value


# ------------------------------------------------------------ value catalogue
NAN, INF = float("nan"), float("inf")
FMAX = 1.7976931348623157e308

#: numbers at and beyond the edges: zero, signs, huge, tiny, non-finite, big ints
SPECIAL_NUMBERS = [0, 0.0, -0.0, -1, -1.0, 1e300, -1e300, 1e12, -1e12, 1e-300, -1e-300,
                   5e-324, FMAX, -FMAX, NAN, INF, -INF, 10**400, -10**400, 2**64]


class _Floaty:
    """Not a number, though float() works on it."""

    def __float__(self):
        return 5.0

    def __repr__(self):
        return "_Floaty()"


#: values of the wrong type or shape for a scalar field (deep-copied before use)
WRONG_VALUES = [
    "5e6", "1.2", "0", "-1", "nan", "inf", "", " 3 ", "abc", b"5", None, True, False,
    np.bool_(True), 1 + 2j, complex(5e6, 0.0), np.complex128(1.0), [1.0], [1.0, 2.0],
    (1.0, 2.0, 3.0), [[1.0]], [], (), {}, {"a": 1}, {1.0}, np.array([1.0]),
    np.array([1.0, 2.0]), np.zeros((2, 2)), np.array([]), np.array("5e6"),
    np.array([np.nan]), np.array(True), decimal.Decimal("5e6"), _Floaty(), object(),
    np.float16(1.0), np.uint8(3), np.longdouble("1e400"), fractions.Fraction(1, 3),
    np.datetime64("2020-01-01"), slice(1), float, st.SnowMaterial,
]


class _Repr(reprlib.Repr):
    def repr_int(self, x, level):
        d = len(str(abs(x)))
        if d <= 20:
            return repr(x)
        sign = "-" if x < 0 else ""
        return f"{sign}10**{d - 1}" if abs(x) == 10 ** (d - 1) else f"<int of {d} digits>"


_REPR = _Repr()
_REPR.maxlist, _REPR.maxtuple, _REPR.maxstring, _REPR.maxother = 8, 8, 30, 60


def _short(v) -> str:
    if isinstance(v, np.ndarray):
        r = f"array({_REPR.repr(v.tolist())}, dtype={v.dtype})"
    else:
        r = _REPR.repr(v)
    return r if len(r) <= 100 else r[:97] + "..."


def clothes(v) -> list:
    """A valid number in other clothing: numpy scalars, strings, lists, complex, ..."""
    out = [-v, str(v), np.float32(v), np.float64(v), [v], np.array(v), np.array([v]),
           complex(v), decimal.Decimal(repr(v)), fractions.Fraction(v)]
    if math.isfinite(v) and abs(v) < 2**62:
        out.append(np.int64(round(v)))
    return out


def vector_variants(base) -> list:
    """Vectors (or (N, k) arrays): one component far out or of a wrong type, and
    wrong lengths, shapes and dtypes."""
    a = np.asarray(base, dtype=float)
    flat = a.reshape(-1)
    out = []
    for i in sorted({0, flat.size - 1}):
        for v in SPECIAL_NUMBERS + ["0", None, 1j, True]:
            b = a.tolist()
            if a.ndim == 1:
                b[i] = v
            else:
                b[i // a.shape[1]][i % a.shape[1]] = v
            out.append(b)
    out += [a[:-1], np.append(a.reshape(-1), 0.0) if a.ndim == 1 else a[:, :-1],
            a.reshape(-1, 1) if a.ndim == 1 else a.reshape(a.shape + (1,)),
            [a.tolist()], np.array([str(x) for x in flat]).reshape(a.shape),
            a.astype(np.float32), a.astype(complex), a != 0, a.astype(object),
            iter(flat.tolist()), {tuple(flat.tolist())}, a.tolist(), tuple(flat.tolist()),
            np.zeros((0,) + a.shape[1:]), [[0.0], [0.0, 0.0]], a * 1e300, -a - 1.0]
    return out


def sweep_values(base) -> list:
    """Everything the sweep puts in a field whose valid base value is ``base``."""
    vals = SPECIAL_NUMBERS + WRONG_VALUES
    if isinstance(base, numbers.Real) and not isinstance(base, bool):
        vals = vals + clothes(float(base))
    elif isinstance(base, (tuple, list, np.ndarray)):
        vals = vals + vector_variants(base)
    return vals


# ------------------------------------------------------------ strategies
_special = hs.sampled_from(SPECIAL_NUMBERS)
_wrong = hs.sampled_from(range(len(WRONG_VALUES))).map(lambda i: copy.deepcopy(WRONG_VALUES[i]))
_strings = hs.one_of(hs.sampled_from(["5e6", "1e-3", "0.2", "nan", "None", "True"]),
                     hs.text(max_size=6))
_numpy_noise = hs.one_of(hs.floats(width=32).map(np.float32), hs.floats().map(np.float64),
                         hs.integers(-2**63, 2**63 - 1).map(np.int64))


def noise(valid, nums=None):
    """Valid values, the valid numbers ``nums`` (default: valid) in other clothing,
    and everything else a scalar field may be given."""
    nums = valid if nums is None else nums
    return hs.one_of(valid, nums.flatmap(lambda v: hs.sampled_from(clothes(float(v)))),
                     hs.floats(), hs.integers(), _special, _wrong, _strings, _numpy_noise)


@dataclasses.dataclass
class Field:
    valid: object                # strategy of valid values
    fuzz: object                 # strategy of anything (valid included); None: not fuzzed
    base: object = None          # the valid value the sweep starts from
    sweep: list | None = None    # the sweep's values (default: sweep_values(base))


def num(lo, hi, *, default=None, optional=False, integer=False) -> Field:
    """A number field, valid in [lo, hi] (or None when optional)."""
    nums = hs.integers(lo, hi) if integer else hs.floats(lo, hi)
    if default is not None:
        nums = hs.one_of(hs.just(default), nums)
    valid = hs.one_of(hs.none(), nums) if optional else nums
    base = default if default is not None else (None if optional else lo)
    return Field(valid, noise(valid, nums), base)


def count(lo, hi, *, default) -> Field:
    """A count that sizes an allocation the code does not check: valid in [lo, hi];
    fuzzed only with far-out values (a moderately large count would be a valid,
    slow and memory-hungry draw, so arbitrary integers are not tried)."""
    nums = hs.one_of(hs.just(default), hs.integers(lo, hi))
    return Field(nums, hs.one_of(
        nums, nums.flatmap(lambda v: hs.sampled_from(clothes(float(v)))), _special, _wrong,
        _strings, hs.integers(max_value=0), hs.floats(max_value=0.0),
        hs.floats(0.0, float(hi)), hs.sampled_from([1e12, 2**64, 10**400, 1e300, 2.5])),
        default)


def flag(default=False) -> Field:
    valid = hs.one_of(hs.booleans(), hs.booleans().map(np.bool_))
    return Field(valid, hs.one_of(valid, hs.sampled_from([0, 1, 0.0, "yes", "False", None]),
                                  noise(valid, hs.integers(0, 1))), default)


def options(*values, default=None) -> Field:
    valid = hs.sampled_from(values)
    wrong = [v.upper() if isinstance(v, str) else v for v in values if v is not None]
    return Field(valid, hs.one_of(valid, hs.sampled_from(wrong + ["", " "]),
                                  noise(hs.integers(0, 3))),
                 values[0] if default is None else default)


def text_field(default="x") -> Field:
    valid = hs.one_of(hs.just(default), hs.text(min_size=1, max_size=8))
    return Field(valid, hs.one_of(valid, hs.just(""), noise(hs.integers(0, 3))), default)


def vector_fuzz(valid_vec):
    """Vectors: valid, one component replaced, wrong lengths, shapes and types."""
    return hs.one_of(valid_vec, valid_vec.map(list), valid_vec.map(np.array),
                     valid_vec.flatmap(lambda v: hs.sampled_from(vector_variants(v))),
                     noise(hs.floats(0.0, 1.0)))


def vec(lo, hi, n=3, default=None, optional=False) -> Field:
    valid = hs.tuples(*[hs.floats(lo, hi)] * n)
    if default is not None:
        valid = hs.one_of(hs.just(default), valid)
    fuzz = vector_fuzz(valid)
    if optional:
        valid, fuzz = hs.one_of(hs.none(), valid), hs.one_of(hs.none(), fuzz)
    return Field(valid, fuzz, default)


@hs.composite
def perturbed(draw, spec: dict, max_bad: int = 3, keep_base: bool = False):
    """Keyword arguments: every field valid (or its base), then up to max_bad fuzzed."""
    kw = {n: (copy.deepcopy(f.base) if keep_base else draw(f.valid)) for n, f in spec.items()}
    fuzzable = sorted(n for n, f in spec.items() if f.fuzz is not None)
    for name in draw(hs.lists(hs.sampled_from(fuzzable), max_size=max_bad, unique=True)):
        kw[name] = draw(spec[name].fuzz)
    return kw


# ------------------------------------------------------------ invariant helpers
def is_float(x) -> bool:
    """A finite Python float (not a numpy scalar, str, bool or int)."""
    return type(x) is float and math.isfinite(x)


def _real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def check_floats(obj, names, given: dict | None = None):
    """Each field is a finite Python float, equal to the number given (if a number)."""
    for n in names:
        v = getattr(obj, n)
        assert is_float(v), f"{type(obj).__name__}.{n} = {v!r} ({type(v).__name__})"
        if given is not None and n in given and _real(given[n]):
            assert v == float(given[n]), f"{n}: stored {v!r}, given {given[n]!r}"


def check_float_tuple(value, n, name):
    assert isinstance(value, tuple) and len(value) == n, f"{name} = {value!r}"
    assert all(is_float(x) for x in value), f"{name} = {value!r}"


def finite_positive(x, name):
    assert isinstance(x, numbers.Real) and math.isfinite(x) and x > 0, f"{name} = {x!r}"


@dataclasses.dataclass
class Target:
    """A constructor under test: build(**kw) -> object, check(object, kw)."""

    build: Callable
    spec: dict
    check: Callable
    keep_base: bool = False      # hypothesis: fields not fuzzed keep their base value

    def base(self) -> dict:
        return {n: copy.deepcopy(f.base) for n, f in self.spec.items()}


TARGETS: dict[str, Target] = {}

# ================================================================ materials
SNOW_SPEC = {
    "density": num(50.0, 1000.0, default=350.0),
    "youngs_modulus": num(1e5, 1e8, default=5e6),
    "poisson_ratio": num(-0.9, 0.49, default=0.2),
    "friction_angle": num(1.0, 60.0, default=22.0),
    "cohesion": num(0.0, 1e4, default=1.5e3),
    "dilatancy_angle": num(0.0, 1.0, default=0.0),
    "cone": options(None, "compression", "extension", "plane_strain"),
}


def check_isotropic(m, kw):
    check_floats(m, ("density", "youngs_modulus", "poisson_ratio"), kw)
    assert m.density > 0 and m.youngs_modulus > 0
    assert -1.0 < m.poisson_ratio < 0.5
    # derived moduli positive and finite (the "bulk and shear moduli > 0")
    finite_positive(m.bulk_modulus, "bulk_modulus")
    finite_positive(m.shear_modulus, "shear_modulus")
    for dim in (2, 3):
        m.model(dim)                    # the C++ model takes what Python accepted


def check_snow(m, kw):
    check_isotropic(m, kw)
    check_floats(m, ("friction_angle", "cohesion", "dilatancy_angle"), kw)
    assert 0.0 < m.friction_angle < 90.0 and m.cohesion >= 0.0
    assert 0.0 <= m.dilatancy_angle <= m.friction_angle
    assert m.cone in (None, "compression", "extension", "plane_strain")
    for dim in (2, 3):
        alpha, k = m.drucker_prager(dim)
        assert math.isfinite(alpha) and math.isfinite(k) and k >= 0.0, \
            f"drucker_prager({dim}) = ({alpha!r}, {k!r})"


TARGETS["SnowMaterial"] = Target(st.SnowMaterial, SNOW_SPEC, check_snow)
TARGETS["ElasticMaterial"] = Target(
    st.ElasticMaterial, {k: SNOW_SPEC[k] for k in ("density", "youngs_modulus", "poisson_ratio")},
    check_isotropic)

# ================================================================ SPH settings
SPH_SPEC = {
    "kernel": options("cubic_spline", "wendland_c2"),
    "cslh": num(0.51, 4.0, default=1.2),
    "hmin": num(0.05, 1.0, default=0.2),
    "hmax": num(1.0, 5.0, default=2.0),
    "variable_h": flag(True),
    "gradient_correction": flag(),
    "cfl": num(0.01, 1.0, default=0.2),
    "av_alpha": num(0.0, 2.0, default=0.1),
    "av_beta": num(0.0, 2.0, default=0.0),
    "artificial_stress": flag(),
    "as_epsilon": num(0.0, 1.0, default=0.3),
    "as_n": num(1.0, 5.0, optional=True),
    "velocity_damping": num(0.0, 100.0, default=0.0),
    "resort_interval": num(0, 100, default=20, integer=True),
    "neighbour_skin": num(0.0, 1.0, default=0.1),
}


def check_sph(s, kw):
    assert s.kernel in ("cubic_spline", "wendland_c2")
    check_floats(s, ("cslh", "hmin", "hmax", "cfl", "av_alpha", "av_beta", "as_epsilon",
                     "velocity_damping", "neighbour_skin"), kw)
    assert 0.5 < s.cslh <= 4.0 and 0.0 < s.hmin <= 1.0 <= s.hmax and 0.0 < s.cfl <= 1.0
    assert min(s.av_alpha, s.av_beta, s.as_epsilon, s.velocity_damping) >= 0.0
    assert 0.0 <= s.neighbour_skin <= 1.0
    for f in ("variable_h", "gradient_correction", "artificial_stress"):
        assert type(getattr(s, f)) is bool, f"{f} = {getattr(s, f)!r}"
    assert s.as_n is None or (is_float(s.as_n) and s.as_n > 0)
    assert type(s.resort_interval) is int and s.resort_interval >= 0
    for dim, g in ((3, (0.0, 0.0, -9.81)), (2, (0.0, -9.81, 0.0))):
        finite_positive(s.artificial_stress_exponent(dim), "artificial_stress_exponent")
        p = s.to_params(dim, g)
        assert p.dim == dim and p.cfl == s.cfl


TARGETS["SPHSettings"] = Target(st.SPHSettings, SPH_SPEC, check_sph)

# ================================================================ FE materials
YEOH_SPEC = {
    "c10": num(1e5, 1e7, default=2.37e6),
    "c20": num(-5e7, 5e7, default=0.0),
    "c30": num(-1e8, 2e8, default=0.0),
    "density": num(500.0, 8000.0, default=1130.0),
    "bulk_ratio": num(2.0, 100.0, default=20.0),
    "bulk_modulus": num(1e6, 1e9, optional=True),
    "name": text_field("yeoh"),
    "homogenised": flag(),
}


def check_yeoh(m, kw):
    check_floats(m, ("c10", "c20", "c30", "density", "bulk_ratio"), kw)
    assert m.c10 > 0 and m.density > 0 and m.bulk_ratio > 0
    assert m.bulk_modulus is None or (is_float(m.bulk_modulus) and m.bulk_modulus > 0)
    assert isinstance(m.name, str) and m.name and type(m.homogenised) is bool
    finite_positive(m.shear_modulus, "shear_modulus")
    finite_positive(m.bulk, "bulk")           # bulk_ratio * 2 C10 when bulk_modulus is None
    ok, core = attempt(m.to_core)
    assert ok, f"to_core refused an accepted material: {core}"


TARGETS["YeohMaterial"] = Target(fem.YeohMaterial, YEOH_SPEC, check_yeoh)


def _ortho_spec(preset):
    rho, ea, eb, ec, nba, nca, ncb, gab, gbc, gca = fem.ORTHO_TABLE3[preset]
    mpa = fem.MPA

    def around(v):
        return num(0.8 * v, 1.25 * v, default=v)

    return {"ea": around(ea * mpa), "eb": around(eb * mpa), "ec": around(ec * mpa),
            "nu_ba": around(nba), "nu_ca": around(nca), "nu_cb": num(0.0, 0.49, default=ncb),
            "gab": around(gab * mpa), "gbc": around(gbc * mpa), "gca": around(gca * mpa),
            "density": around(rho), "name": text_field(preset)}


def check_ortho(m, kw):
    moduli = ("ea", "eb", "ec", "gab", "gbc", "gca")
    check_floats(m, moduli + ("nu_ba", "nu_ca", "nu_cb", "density"), kw)
    assert all(getattr(m, n) > 0 for n in moduli) and m.density > 0
    assert all(-1.0 < getattr(m, n) < 1.0 for n in ("nu_ba", "nu_ca", "nu_cb"))
    S = m.compliance()
    assert np.isfinite(S).all(), f"compliance not finite: {S}"
    assert np.linalg.eigvalsh(S).min() > 0.0      # documented: positive definite
    assert math.isfinite(m.nu_ab)
    attempt(m.to_core)                            # InputError (wrapped) or a core material


for _p in fem.ORTHO_TABLE3:
    TARGETS[f"OrthotropicMaterial[{_p}]"] = Target(fem.OrthotropicMaterial, _ortho_spec(_p),
                                                   check_ortho)

FE_SPEC = {
    "hourglass_coefficient": num(0.0, 2.0, optional=True),
    "dt_safety": num(0.01, 1.0, default=0.9),
    "gravity": vec(-20.0, 20.0, default=(0.0, 0.0, 0.0)),
    "mass_damping": num(0.0, 500.0, default=0.0),
    "mass_scaling_dt": num(0.0, 1e-5, default=0.0),
    "hourglass_form": options("assumed_strain", "flanagan_belytschko"),
    "vectorised": flag(True),
}


def check_fe(s, kw):
    check_floats(s, ("hourglass_coefficient", "dt_safety", "mass_damping", "mass_scaling_dt"),
                 {k: v for k, v in kw.items() if v is not None})
    assert s.hourglass_form in fem.HOURGLASS_FORMS
    if kw["hourglass_coefficient"] is None:
        assert s.hourglass_coefficient == fem.HOURGLASS_FORMS[s.hourglass_form]
    assert s.hourglass_coefficient >= 0 and 0 < s.dt_safety <= 1
    assert s.mass_damping >= 0 and s.mass_scaling_dt >= 0
    check_float_tuple(s.gravity, 3, "gravity")
    assert type(s.vectorised) is bool


TARGETS["FESettings"] = Target(fem.FESettings, FE_SPEC, check_fe)

# ================================================================ tire geometry
_TC_FLOATS = ("outer_diameter", "section_width", "section_height", "rim_diameter", "rim_width",
              "tread_width", "crown_radius", "crown_rubber", "belt_gauge", "carcass_gauge",
              "turnup_height", "inner_liner", "sidewall_gauge", "bead_width", "bead_height",
              "apex_height", "carcass_rubber", "bead_arc_radius", "flange_height")


def _tc_spec(c):
    spec = {n: num(0.97 * getattr(c, n), 1.03 * getattr(c, n), default=getattr(c, n))
            for n in _TC_FLOATS}
    spec["tread_height_at_od"] = num(0.0, 0.03, default=c.tread_height_at_od)
    spec["belt_widths"] = vec(0.0, 0.2, 2, default=c.belt_widths)
    spec["belt_angle_deg"] = num(10.0, 60.0, default=c.belt_angle_deg)
    spec["carcass_angle_deg"] = num(45.0, 90.0, default=c.carcass_angle_deg)
    spec["carcass_plies"] = num(1, 4, default=c.carcass_plies, integer=True)
    spec["rated_load"] = num(100.0, 1000.0, default=c.rated_load, optional=True)
    ipr = c.inflation_pressure_range or (1.5e5, 3e5)
    spec["inflation_pressure_range"] = Field(
        hs.one_of(hs.none(), hs.just(ipr)),
        hs.one_of(hs.none(), vector_fuzz(hs.just(ipr)), hs.just(ipr[::-1]), hs.just((0.0, 1e5))),
        ipr)
    spec["name"] = text_field(c.name)
    spec["sources"] = Field(hs.just(dict(c.sources)), hs.one_of(
        hs.just({}), hs.just({"outer_diameter": "x"}), hs.just({"bogus": "x"}),
        hs.just({"name": 5}), hs.just({5: "x"}), hs.sampled_from(["abc", None, [("a", "b")]])),
        dict(c.sources))
    return spec


def check_construction(t, kw):
    check_floats(t, _TC_FLOATS + ("tread_height_at_od", "belt_angle_deg", "carcass_angle_deg"),
                 kw)
    assert all(getattr(t, n) > 0 for n in _TC_FLOATS)
    assert 0.0 <= t.tread_height_at_od < 0.5 * t.section_height
    check_float_tuple(t.belt_widths, 2, "belt_widths")
    b1, b2 = t.belt_widths
    assert 0 < b2 < b1 < t.tread_width
    assert 0 < t.belt_angle_deg < 90 and 0 < t.carcass_angle_deg <= 90
    assert type(t.carcass_plies) is int and t.carcass_plies >= 1
    assert t.rated_load is None or (is_float(t.rated_load) and t.rated_load > 0)
    if t.inflation_pressure_range is not None:
        check_float_tuple(t.inflation_pressure_range, 2, "inflation_pressure_range")
        lo, hi = t.inflation_pressure_range
        assert 0 < lo <= hi
    assert abs(0.5 * (t.outer_diameter - t.rim_diameter) - t.section_height) <= 5e-4
    assert t.tread_width < t.section_width and t.rim_width < t.section_width
    assert t.crown_radius > 0.5 * t.tread_width
    assert t.bead_height < t.flange_height < t.apex_height < t.turnup_height
    assert isinstance(t.name, str) and t.name
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in t.sources.items())


for _name, _c in tire_mod.TIRES.items():
    TARGETS[f"TireConstruction[{_name}]"] = Target(
        (lambda c: lambda **kw: dataclasses.replace(c, **kw))(_c), _tc_spec(_c),
        check_construction, keep_base=True)

TREAD_SPEC = {
    "kind": options("radial", "s_shape", "polished"),
    "height": num(0.0, 0.03, default=0.017),
    "pitch_count": num(1, 40, default=15, integer=True),
    "lug_top_width": num(0.01, 0.025, default=0.025),
    "lug_base_width": num(0.025, 0.04, default=0.032),
    "lug_angle_deg": num(0.0, 50.0, default=0.0),
    "s_arc_radius_ratio": num(0.5, 3.0, default=0.6),
    "sources": Field(hs.just({}), hs.one_of(hs.just({"kind": "x"}), hs.just({"bogus": "x"}),
                                            hs.just({"height": 1.0}),
                                            hs.sampled_from([None, "x", [1]])), {}),
}


def check_tread(t, kw):
    assert t.kind in tire_mod.TREAD_KINDS
    check_floats(t, ("height", "lug_top_width", "lug_base_width", "lug_angle_deg",
                     "s_arc_radius_ratio"), kw)
    assert t.height >= 0 and (t.kind != "polished" or t.height == 0.0)
    assert type(t.pitch_count) is int and t.pitch_count >= 1
    assert 0 < t.lug_top_width <= t.lug_base_width
    assert 0 <= t.lug_angle_deg < 60 and t.s_arc_radius_ratio > 0
    if t.kind == "s_shape":
        ratio_min = 0.5 / math.cos(math.radians(t.lug_angle_deg))
        assert t.s_arc_radius_ratio > ratio_min
        delta = math.degrees(math.asin(ratio_min / t.s_arc_radius_ratio))
        assert t.lug_angle_deg + delta < 80.0
    assert t.has_lugs == (t.kind != "polished" and t.height > 0)


TARGETS["TreadPattern"] = Target(tire_mod.TreadPattern, TREAD_SPEC, check_tread)

# ================================================================ DriveConfig
_C = tire_mod.TIRE_600_12
_snow_materials = hs.builds(
    st.SnowMaterial, density=hs.floats(100.0, 600.0), youngs_modulus=hs.floats(1e5, 1e8),
    poisson_ratio=hs.floats(0.0, 0.45), friction_angle=hs.floats(10.0, 45.0),
    cohesion=hs.floats(0.0, 1e4), dilatancy_angle=hs.floats(0.0, 5.0),
    cone=hs.sampled_from([None, "compression", "extension", "plane_strain"]))
_elastic_materials = hs.builds(st.ElasticMaterial, density=hs.floats(100.0, 3000.0),
                               youngs_modulus=hs.floats(1e5, 1e9),
                               poisson_ratio=hs.floats(0.0, 0.45))
VALID_MATERIAL = hs.one_of(hs.just(st.SnowMaterial()), _snow_materials, _elastic_materials)
WRONG_MATERIALS = [None, "snow", 350.0, {"density": 350.0}, st.SnowMaterial, st.SPHSettings(),
                   fem.YeohMaterial.preset("tread"), [st.SnowMaterial()]]
MATERIAL = Field(VALID_MATERIAL, hs.one_of(VALID_MATERIAL, hs.sampled_from(WRONG_MATERIALS),
                                           _wrong), st.SnowMaterial())


@hs.composite
def _friction(draw):
    mu_s = draw(hs.floats(0.0, 1.0))
    return (mu_s, mu_s * draw(hs.floats(0.0, 1.0)))


DRIVE_SPEC = {
    "tread": options("radial", "polished", "s_shape"),
    "tread_height": num(0.0, 0.03, default=0.017),
    "pressure": num(1e5, 4e5, default=0.25e6),
    "resolution": num(0.25, 2.0, default=0.5),
    "mass_scaling_dt": num(0.0, 5e-6, default=2e-6),
    "bulk_ratio": num(5.0, 50.0, default=20.0),
    "rim_mass": num(0.0, 20.0, default=8.0),
    "rim_inertia": vec(0.0, 1.0, default=(0.08, 0.15, 0.08)),
    "suspension_damping": num(0.0, 5000.0, default=2500.0),
    "load": num(1000.0, 8000.0, default=4535.0),
    "speed": num(1.0, 20.0, default=8.33),
    "slip": num(-0.9, 0.9, default=0.2, optional=True),
    "slip_definition": options("driving", "sae"),
    "radius": Field(
        hs.one_of(hs.sampled_from(["rolling", "unloaded"]),
                  hs.floats(0.5 * _C.rim_diameter + 1e-3, 0.6 * _C.outer_diameter)),
        noise(hs.floats(0.2, 0.35)), "rolling"),
    "depth": num(0.02, 0.06, default=0.0375),
    "spacing": num(0.005, 0.02, default=0.01),
    "width": num(0.1, 0.4, default=0.25),
    "material": MATERIAL,
    "lattice_shift": num(0.0, 0.99, default=0.0),
    "behind": num(0.0, 0.3, default=0.15),
    "ahead": num(0.0, 0.3, optional=True),
    "bed_length": num(3.5, 5.0, optional=True),
    "active_margin": num(0.5, 5.0, optional=True),
    "snow_tire_friction": Field(
        hs.one_of(hs.just((0.30, 0.15)), _friction()),
        hs.one_of(vector_fuzz(_friction()), hs.just((0.1, 0.3)), hs.just((-0.1, -0.2))),
        (0.30, 0.15)),
    "decay": num(0.0, 10.0, default=0.0),
    "contact_stiffness": num(0.01, 1.0, default=0.1),
    # below 1.24, the damper's stability limit at the largest fuzzed stiffness
    "contact_damping": num(0.0, 1.2, default=0.3),
    "contact_depth": num(1e-3, 0.02, optional=True),
    "hold_contact_forces": flag(True),
    "settle_time": num(0.01, 0.05, default=0.03),
    "settle_speed": num(0.5, 5.0, default=2.5),
    "ramp_time": num(0.005, 0.03, default=0.015),
    "steady_time": num(0.03, 0.1, default=0.06),
    "run_out_time": num(0.0, 0.2, default=0.0),
    "gap": num(0.0, 0.005, default=0.001),
    "output_interval": num(1e-4, 1e-3, default=5e-4),
    "paraview_every": num(0.0, 0.05, default=0.01),
    "rolling_time": num(0.01, 0.1, default=0.03),
}
_DRIVE_FLOATS = ("tread_height", "pressure", "resolution", "mass_scaling_dt", "bulk_ratio",
                 "rim_mass", "suspension_damping", "load", "speed", "depth", "spacing", "width",
                 "lattice_shift", "behind", "decay", "contact_stiffness",
                 "contact_damping", "settle_time",
                 "settle_speed", "ramp_time", "steady_time", "run_out_time", "gap",
                 "output_interval", "paraview_every", "rolling_time")


def check_drive_fields(cfg, kw):
    check_floats(cfg, _DRIVE_FLOATS, kw)
    for n in ("slip", "ahead", "bed_length", "active_margin", "contact_depth"):
        v = getattr(cfg, n)
        assert v is None or is_float(v), f"{n} = {v!r}"
    check_float_tuple(cfg.rim_inertia, 3, "rim_inertia")
    assert min(cfg.rim_inertia) >= 0
    check_float_tuple(cfg.snow_tire_friction, 2, "snow_tire_friction")
    mu_s, mu_k = cfg.snow_tire_friction
    assert 0 <= mu_k <= mu_s
    assert cfg.tread in drive.TREADS and cfg.slip_definition in drive.SLIP_DEFINITIONS
    assert cfg.radius in drive.RADIUS_OPTIONS or (
        is_float(cfg.radius) and 0.5 * _C.rim_diameter < cfg.radius <= 0.6 * _C.outer_diameter)
    assert type(cfg.hold_contact_forces) is bool
    assert isinstance(cfg.material, (st.SnowMaterial, st.ElasticMaterial))
    for n in ("pressure", "resolution", "bulk_ratio", "load", "speed", "depth", "spacing",
              "width", "contact_stiffness", "settle_time", "settle_speed", "ramp_time",
              "steady_time", "output_interval", "rolling_time"):
        assert getattr(cfg, n) > 0, n
    assert cfg.tread_height < 0.5 * _C.section_height
    assert cfg.depth >= cfg.spacing and cfg.width >= cfg.spacing
    assert 0.0 <= cfg.lattice_shift < 1.0
    assert cfg.output_interval <= cfg.steady_time
    if cfg.slip is not None:
        assert (-1 < cfg.slip < 1) if cfg.slip_definition == "driving" else cfg.slip > -1
    assert cfg.gap >= 0 and cfg.run_out_time >= 0
    assert 0 <= cfg.contact_damping <= drive._contact_damping_limit(cfg.contact_stiffness)
    assert cfg.stop_time <= cfg.run_out_time and cfg.duration >= cfg.steady_end
    if cfg.bed_length is not None:
        assert cfg.bed_length >= cfg.required_length() - 1e-9
    for v in (cfg.travel(), cfg.ahead_length(), cfg.required_length(), cfg.duration):
        assert math.isfinite(v) and v >= 0


def check_drive(cfg, kw):
    check_drive_fields(cfg, kw)
    before = cfg.to_dict()
    ok, again = attempt(cfg.validate)         # documented: validated again where used
    assert ok and again is cfg, f"validate() refused an accepted config: {again}"
    assert cfg.to_dict() == before


TARGETS["DriveConfig"] = Target(drive.DriveConfig, DRIVE_SPEC, check_drive)

# ================================================================ plate.BekkerSnow
BEKKER_SPEC = {
    "name": text_field("U.S."),
    "n": num(0.5, 2.0, default=1.6),
    "k_c": num(-1e4, 1e5, default=4.37e3),
    "k_phi": num(0.0, 1e6, default=196.72e3),
    "cohesion": num(0.0, 1e4, default=1.03e3),
    "friction_angle": num(1.0, 60.0, default=19.7),
    "source": text_field("Wong"),
}


def check_bekker(b, kw):
    check_floats(b, ("n", "k_c", "k_phi", "cohesion", "friction_angle"), kw)
    assert b.n > 0 and b.cohesion >= 0 and 0 < b.friction_angle < 90
    assert isinstance(b.name, str) and b.name and isinstance(b.source, str) and b.source


TARGETS["BekkerSnow"] = Target(plate.BekkerSnow, BEKKER_SPEC, check_bekker)

# ================================================================ material_point.triaxial
TRIAXIAL_SPEC = {
    "material": Field(VALID_MATERIAL, hs.one_of(
        MATERIAL.fuzz, hs.just(st.SnowMaterial().model(3)), hs.just(fem.YeohMaterial(1e6))),
        st.SnowMaterial()),
    "confining_pressure": num(0.0, 1e5, default=1e4),
    "axial_strain": num(1e-4, 0.3, default=0.1),
    "n_points": count(1, 30, default=10),
    "kind": options("compression", "extension"),
    "consolidation_points": count(1, 10, default=5),
}


def check_triaxial(r, kw):
    n, nc = int(kw["n_points"]), int(kw["consolidation_points"])
    rows = n + nc + 1
    assert isinstance(r, material_point.PathResult)
    assert r.stress.shape == (rows, 6) and np.isfinite(r.stress).all()
    assert r.strain.shape == (rows, 6) and np.isfinite(r.strain).all()
    assert r.eps_p.shape == (rows,) and np.isfinite(r.eps_p).all()
    assert (r.eps_p >= 0.0).all(), "equivalent plastic strain below 0"
    assert r.iterations.shape == (rows - 1,) and r.reference_row == nc
    # documented: the final engineering axial strain (outputs compression positive)
    e = float(kw["axial_strain"])
    want = e if kw["kind"] == "compression" else -e
    assert float(r.axial_strain[-1]) == pytest.approx(want, rel=1e-9, abs=1e-12)


TARGETS["triaxial"] = Target(material_point.triaxial, TRIAXIAL_SPEC, check_triaxial)

# ================================================================ lattice / boxes
#: corner components far out: the code must refuse them or handle them
CORNER_SPECIAL = [0.0, -0.0, NAN, INF, -INF, 1e12, -1e12, 1e300, -1e300, FMAX, -FMAX,
                  1e-300, 5e-324, 10**400]
WRONG_CORNERS = [None, "0,0,0", 0.0, 1.0, [0.0], [0.0] * 5, [[0.0, 0.0, 0.0]], np.zeros((3, 1)),
                 [None] * 3, ["0"] * 3, [1j, 0.0, 0.0], np.array(["a", "b", "c"]),
                 [True, False, True], np.array([True] * 3), {}, [[0.0], [0.0, 0.0]],
                 np.array([0.0, 0.0, 0.0], dtype=object), set(), np.zeros(0)]


def _box_sides(lower, upper, dim):
    lo = np.asarray(lower, dtype=float).reshape(-1)[:dim]
    hi = np.asarray(upper, dtype=float).reshape(-1)[:dim]
    return lo, hi, hi - lo


def check_spacings(steps, kw):
    """lattice_spacings' documented rule: n_i = round(L_i / Delta), Delta_i = L_i / n_i,
    Delta_i / Delta in [0.75, 1.5).  Returns the cell counts n_i."""
    dim, spacing = int(kw["dim"]), float(kw["spacing"])
    _, _, sides = _box_sides(kw["lower"], kw["upper"], dim)
    assert isinstance(steps, tuple) and len(steps) == dim, f"spacings {steps!r}"
    counts = []
    for d, (step, side) in enumerate(zip(steps, sides)):
        assert is_float(step) and step > 0.0, f"Delta_{d} = {step!r}"
        ratio = step / spacing
        assert 0.75 * (1 - 1e-12) <= ratio < 1.5, f"Delta_{d} / spacing = {ratio!r}"
        n = side / step
        assert abs(n - round(n)) <= 1e-9 * max(1.0, n), f"L_{d} / Delta_{d} = {n!r}"
        counts.append(round(n))
    return counts


def check_lattice(pts, kw):
    dim = int(kw["dim"])
    ok, steps = attempt(st.lattice_spacings, **kw)
    assert ok, f"lattice accepted what lattice_spacings refuses: {steps}"
    counts = check_spacings(steps, kw)
    lo, hi, sides = _box_sides(kw["lower"], kw["upper"], dim)
    assert isinstance(pts, np.ndarray) and pts.dtype == float and pts.ndim == 2
    assert pts.shape[1] == 3 and pts.shape[0] == math.prod(counts) >= 1
    assert np.isfinite(pts).all()
    if dim == 2:
        assert (pts[:, 2] == 0.0).all()
    # cell centres, Delta_i / 2 inside the faces; the cells tile the box exactly
    assert (pts[:, :dim] > lo).all() and (pts[:, :dim] < hi).all()
    assert pts.shape[0] * math.prod(steps) == pytest.approx(float(np.prod(sides)), rel=1e-9)


def _dim_field(dim):
    return Field(hs.just(dim), hs.one_of(
        hs.sampled_from([2, 3, 2.0, 3.0, np.int64(3)]),
        hs.sampled_from([0, 1, 4, -3, 2.5, True, "3", None, NAN, INF, 10**400]), _wrong), dim)


def corner_sweep(corner) -> list:
    """A corner's sweep: one component far out, wrong shapes and types, and the
    scalar catalogue; no other finite box (a valid 1 m box at 0.02 m would be a
    slow draw of ~10^5 particles, not a test of the checks)."""
    out = []
    for i in (0, len(corner) - 1):
        for v in CORNER_SPECIAL + ["0", None, 1j, True]:
            c = list(corner)
            c[i] = v
            out.append(c)
    a = np.asarray(corner, dtype=float)
    return out + copy.deepcopy(WRONG_CORNERS) + [
        v for v in SPECIAL_NUMBERS + WRONG_VALUES
        if not (isinstance(v, (tuple, list, np.ndarray)) and np.size(v) >= 2)] + [
        a[:-1], np.append(a, 0.0), a.reshape(-1, 1), [a.tolist()], [str(x) for x in a],
        a.astype(np.float32), a.astype(complex), a != 0, a.astype(object), iter(a.tolist()),
        a * 1e300, a - 1e300]


def _box_spec(dim):
    base_lo, base_hi = (0.0,) * dim, (0.1, 0.08, 0.06)[:dim]
    return {"lower": Field(hs.just(base_lo), None, base_lo, corner_sweep(base_lo)),
            "upper": Field(hs.just(base_hi), None, base_hi, corner_sweep(base_hi)),
            "spacing": Field(hs.just(0.02), None, 0.02)}


def _lattice_spacings_check(steps, kw):
    check_spacings(steps, kw)


for _d in (3, 2):
    TARGETS[f"lattice[{_d}D]"] = Target(st.lattice, {**_box_spec(_d), "dim": _dim_field(_d)},
                                        check_lattice)
    TARGETS[f"lattice_spacings[{_d}D]"] = Target(
        st.lattice_spacings, {**_box_spec(_d), "dim": _dim_field(_d)}, _lattice_spacings_check)


# ================================================================ SnowBed.add_block
def _velocity_field(dim):
    valid = hs.one_of(hs.just((0.0, 0.0, 0.0)),
                      hs.tuples(hs.floats(-10, 10), hs.floats(-10, 10),
                                hs.floats(-10, 10) if dim == 3 else hs.just(0.0)))
    return Field(valid, vector_fuzz(valid), (0.0, 0.0, 0.0))


def build_block(*, bed_dim, settings, **kw):
    ok, bed = attempt(st.SnowBed, dim=bed_dim, settings=settings)
    if not ok:
        raise bed
    try:
        part = bed.add_block(kw.pop("material"), kw.pop("lower"), kw.pop("upper"),
                             kw.pop("spacing"), **kw)
    except st.InputError:
        assert bed.parts == [], "a refused block left a part in the bed"
        raise
    return bed, part


def check_block(obj, kw):
    bed, part = obj
    assert bed.dim in (2, 3) and type(bed.dim) is int
    dim, ax = bed.dim, bed.vertical_axis
    m = kw["material"]
    lo, hi, sides = _box_sides(kw["lower"], kw["upper"], dim)
    n = part.positions.shape[0]
    assert bed.parts == [part] and bed.n_particles == n >= 1
    # the exact-fill rule: n_i = round(L_i / Delta) cells of Delta_i = L_i / n_i
    counts = check_spacings(part.spacings, {**kw, "dim": dim})
    assert n == math.prod(counts)
    finite_positive(part.volume, "part.volume")
    ok, a = attempt(bed.assemble)
    assert ok, f"a single accepted block does not assemble: {a}"
    x, mass = a["x"], a["mass"]
    assert x.shape == (n, 3) and np.isfinite(x).all()
    if dim == 2:
        assert (x[:, 2] == 0.0).all()
    assert (x[:, :dim] > lo).all() and (x[:, :dim] < hi).all(), "particle outside its box"
    assert np.isfinite(mass).all() and (mass > 0.0).all(), f"masses {mass[:3]} ..."
    assert float(mass.sum()) == pytest.approx(m.density * float(np.prod(sides)), rel=1e-9)
    assert (a["rho"] == m.density).all()
    assert np.isfinite(a["h"]).all() and (a["h"] > 0.0).all()
    assert np.isfinite(a["v"]).all(), "velocities not finite"
    assert np.isfinite(a["sigma"]).all(), f"initial stress not finite: {a['sigma'][0]}"
    assert (a["v"] == np.asarray(kw["velocity"], dtype=float).reshape(-1)).all()
    assert (a["motion"] == (1 if kw["kinematic"] else 0)).all()
    sigma = a["sigma"]
    if kw["geostatic_gravity"] is None:
        assert (sigma == 0.0).all()
    else:
        # sigma_v = -rho g (top - z), lateral k0 sigma_v (default nu / (1 - nu))
        g = float(kw["geostatic_gravity"])
        sv = -m.density * g * (hi[ax] - x[:, ax])
        k0 = m.poisson_ratio / (1 - m.poisson_ratio) if kw["k0"] is None else float(kw["k0"])
        atol = 1e-12 * m.density * g * sides[ax]
        np.testing.assert_allclose(sigma[:, ax], sv, rtol=1e-9, atol=atol)
        for d in range(3):
            if d != ax:
                np.testing.assert_allclose(sigma[:, d], k0 * sv, rtol=1e-9, atol=atol)
        assert (sigma[:, 3:] == 0.0).all()


def _block_spec(dim):
    return {
        **_box_spec(dim),
        "material": MATERIAL,
        "name": Field(hs.one_of(hs.none(), hs.text(min_size=1, max_size=5)),
                      hs.one_of(hs.none(), hs.just(""), noise(hs.integers(0, 3))), None),
        "velocity": _velocity_field(dim),
        "kinematic": flag(),
        "geostatic_gravity": num(1.0, 20.0, optional=True),
        "k0": Field(hs.none(), noise(hs.one_of(hs.none(), hs.floats(0.0, 1.0)),
                                     hs.floats(0.0, 1.0)), None),
        "bed_dim": _dim_field(dim),
        "settings": Field(hs.just(st.SPHSettings()), hs.one_of(
            hs.just(st.SPHSettings(cslh=1.5)), hs.sampled_from([None, "default", {}]), _wrong),
            st.SPHSettings()),
    }


for _d in (3, 2):
    TARGETS[f"SnowBed.add_block[{_d}D]"] = Target(build_block, _block_spec(_d), check_block)


# ================================================================ SnowBed.add_points
WRONG_POSITIONS = [None, "points", 0.0, [0.0, 0.0, 0.0], [[0.0, 0.0]], [[0.0, 0.0, 0.0, 0.0]],
                   np.zeros((2, 3, 1)), np.zeros((0, 3)), [], [[0.0, 0.0, "a"]],
                   [[0.0, 0.0, None]], np.array([[1j, 0.0, 0.0]]), np.ones((2, 3), dtype=bool),
                   [[0.0, 0.0, 0.0], [1.0, 1.0]], np.array([[0.0, 0.0, 0.0]], dtype=object)]


def build_points(*, bed_dim, **kw):
    bed = st.SnowBed(dim=bed_dim)
    try:
        part = bed.add_points(kw.pop("material"), kw.pop("positions"), kw.pop("spacing"), **kw)
    except st.InputError:
        assert bed.parts == [], "a refused point set left a part in the bed"
        raise
    return bed, part


def check_points(obj, kw):
    bed, part = obj
    dim = bed.dim
    pos = np.asarray(kw["positions"], dtype=float)
    n = pos.shape[0]
    m = kw["material"]
    spacing = float(kw["spacing"])
    volume = spacing ** dim if kw["volume"] is None else float(kw["volume"])
    assert bed.parts == [part] and bed.n_particles == n
    ok, a = attempt(bed.assemble)         # the overlap check may refuse duplicates here
    if not ok:
        return
    assert (a["x"] == pos).all()
    mass = a["mass"]
    assert np.isfinite(mass).all() and (mass > 0.0).all(), f"masses {mass[:3]} ..."
    assert mass == pytest.approx(np.full(n, m.density * volume), rel=1e-12)
    assert (a["rho"] == m.density).all()
    assert np.isfinite(a["h"]).all() and (a["h"] > 0.0).all(), f"h = {a['h'][:3]}"
    assert a["v"].shape == (n, 3) and np.isfinite(a["v"]).all()
    assert (a["v"] == np.broadcast_to(np.asarray(kw["velocity"], dtype=float), (n, 3))).all()
    sigma = a["sigma"]
    assert sigma.shape == (n, 6) and np.isfinite(sigma).all()
    if kw["stress"] is None:
        assert (sigma == 0.0).all()
    else:
        assert (sigma == np.broadcast_to(np.asarray(kw["stress"], dtype=float), (n, 6))).all()
    assert (a["motion"] == (1 if kw["kinematic"] else 0)).all()


def _points_spec(dim):
    pts = 0.01 * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    if dim == 3:
        pts = np.vstack([pts, pts + [0.0, 0.0, 0.01]])
    return {
        "material": MATERIAL,
        "positions": Field(hs.just(pts), None, pts),
        "spacing": Field(hs.just(0.01), None, 0.01),
        "name": Field(hs.none(), None, None),
        "velocity": _velocity_field(dim),
        "kinematic": flag(),
        "stress": Field(hs.none(), None, None),
        "volume": num(1e-9, 1e-3, optional=True),
        "bed_dim": Field(hs.just(dim), None, dim),
    }


for _d in (3, 2):
    TARGETS[f"SnowBed.add_points[{_d}D]"] = Target(build_points, _points_spec(_d), check_points)


# ================================================================ Simulation
class _SmallBed:
    """Placeholder for a fresh small bed (built per call)."""

    def __repr__(self):
        return "<small bed>"

    def __deepcopy__(self, memo):
        return self


SMALL_BED = _SmallBed()


def _small_bed(dim, cfl=0.2):
    bed = st.SnowBed(dim=dim, settings=st.SPHSettings(cfl=cfl))
    hi = (0.04, 0.04, 0.04) if dim == 3 else (0.06, 0.06)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        bed.add_block(st.SnowMaterial(), (0.0, 0.0, 0.0)[:dim], hi, 0.01)
    return bed


_BEDS = {3: _small_bed(3), 2: _small_bed(2)}


def build_simulation(*, bed, bed_dim, **kw):
    if bed is SMALL_BED:
        bed = _BEDS[bed_dim]
    return st.Simulation(bed, **kw), bed


def check_simulation(obj, kw):
    sim, bed = obj
    want_dim = bed.dim if bed is not None else (3 if kw["dim"] is None else int(kw["dim"]))
    assert sim.dim == want_dim
    check_float_tuple(sim.gravity, 3, "gravity")
    if sim.dim == 2:
        assert sim.gravity[2] == 0.0
    if kw["gravity"] is None:
        assert sim.gravity == ((0.0, 0.0, -9.81) if sim.dim == 3 else (0.0, -9.81, 0.0))
    else:      # vector() takes any array of 3 numbers, e.g. of shape (1, 3)
        assert sim.gravity == tuple(np.asarray(kw["gravity"], dtype=float).reshape(-1))
    assert sim.stepper.dt_scale == float(kw["dt_scale"]) > 0.0
    assert sim.stepper.max_ratio == int(kw["max_ratio"]) >= 1
    assert sim.stepper.multi_rate == bool(kw["multi_rate"])
    if kw["fixed_dt"] is not None:
        assert sim.stepper.fixed_dt == float(kw["fixed_dt"]) > 0.0
    if bed is not None:
        if kw["fixed_dt"] is None:        # documented: cfl * dt_scale <= SPH_COURANT_LIMIT
            assert bed.settings.cfl * sim.stepper.dt_scale <= 0.3 * (1 + 1e-12)
        v = sim.snow
        assert v.n == bed.n_particles
        assert np.isfinite(v.positions).all()
        assert np.isfinite(v.masses).all() and (v.masses > 0).all()
        assert float(v.masses.sum()) == pytest.approx(
            float(bed.assemble()["mass"].sum()), rel=1e-12)


def _simulation_spec(dim):
    g3 = (0.0, 0.0, -9.81) if dim == 3 else (0.0, -9.81, 0.0)
    valid_g = hs.one_of(hs.just(g3), hs.tuples(hs.floats(-20, 20), hs.floats(-20, 20),
                                               hs.floats(-20, 20) if dim == 3 else hs.just(0.0)))
    return {
        "bed": Field(hs.just(SMALL_BED), hs.one_of(hs.just(SMALL_BED), hs.none(),
                                                   hs.sampled_from(WRONG_MATERIALS)), SMALL_BED),
        "bed_dim": Field(hs.just(dim), None, dim),
        "gravity": Field(hs.one_of(hs.none(), valid_g),
                         hs.one_of(hs.none(), vector_fuzz(valid_g)), g3),
        "dt_scale": num(0.05, 1.5, default=1.0),
        "fixed_dt": Field(hs.none(), noise(hs.one_of(hs.none(), hs.floats(1e-8, 1e-4)),
                                           hs.floats(1e-8, 1e-4)), None),
        "multi_rate": flag(True),
        "max_ratio": num(1, 256, default=64, integer=True),
        "dim": Field(hs.one_of(hs.none(), hs.just(dim)), _dim_field(dim).fuzz, None),
    }


for _d in (3, 2):
    TARGETS[f"Simulation[{_d}D]"] = Target(build_simulation, _simulation_spec(_d),
                                           check_simulation)


# ================================================================ the sweep
#: fields the sweep leaves alone (placeholders, not user input)
_NOT_SWEPT = {"bed_dim"}


def _sweep_one(target: Target, kw: dict):
    """None if the call is fine (refused or checked), else the failure (one line)."""
    try:
        ok, obj = attempt(target.build, **copy.deepcopy(kw))
        if ok:
            target.check(obj, kw)
    except Exception as e:  # noqa: BLE001 - every other exception is the finding
        msg = " ".join(str(e).split())
        msg = re.sub(r" at 0x[0-9a-f]+", "", msg.split(" Invoked with")[0])
        if isinstance(e, AssertionError):
            msg = msg.split(" + where")[0]
        return f"{type(e).__name__}: {msg[:200]}"
    return None


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_sweep(name):
    """Every catalogue value in every field, one field at a time, on the valid base.
    The failure lists each distinct problem once, with the (field = value)s that
    give it."""
    target = TARGETS[name]
    base = target.base()
    problem = _sweep_one(target, base)
    assert problem is None, f"{name}: the valid base arguments fail: {problem}"
    failures: dict[str, list[str]] = {}
    for field in target.spec:
        if field in _NOT_SWEPT:
            continue
        f = target.spec[field]
        for value in (sweep_values(f.base) if f.sweep is None else f.sweep):
            kw = dict(base)
            kw[field] = copy.deepcopy(value)
            problem = _sweep_one(target, kw)
            if problem is not None:
                failures.setdefault(problem, []).append(f"{field}={_short(value)}")
    report = [f"{p}\n      from {'; '.join(where)}" for p, where in failures.items()]
    assert not failures, (f"{name}: {sum(map(len, failures.values()))} failing value(s), "
                          f"{len(failures)} distinct problem(s):\n  " + "\n  ".join(report))


# ================================================================ hypothesis: fields together
_SIMPLE = sorted(n for n in TARGETS if not n.startswith(("lattice", "SnowBed", "Simulation")))


@_examples(1.0)
@pytest.mark.parametrize("name", _SIMPLE)
@given(data=hs.data())
def test_fuzz(name, data):
    """Up to three fields fuzzed at once, the others valid (drawn around the defaults)."""
    target = TARGETS[name]
    kw = data.draw(perturbed(target.spec, keep_base=target.keep_base), label="kwargs")
    ok, obj = attempt(target.build, **copy.deepcopy(kw))
    if ok:
        target.check(obj, kw)


@hs.composite
def box(draw, dim: int, max_cells: int):
    """(lower, upper, spacing) of a valid box of at most max_cells cells per axis,
    its corners at most a few spacings from the origin (so that replacing a
    corner by zeros keeps the box small)."""
    s = draw(hs.floats(1e-3, 1.0))
    lo = [s * draw(hs.floats(-5.0, 5.0)) for _ in range(dim)]
    hi = [lo[d] + s * draw(hs.floats(1.0, float(max_cells))) for d in range(dim)]
    if dim == 2 and draw(hs.booleans()):          # a 2D corner may give 3 numbers
        z = draw(hs.floats(-1.0, 1.0))
        lo, hi = lo + [z], hi + [draw(hs.sampled_from([z, z + 1.0, -z]))]
    wrap = draw(hs.sampled_from([tuple, list, np.array]))
    return wrap(lo), wrap(hi), s


@hs.composite
def fuzz_corner(draw, corner, other):
    kind = draw(hs.integers(0, 5))
    c = list(np.asarray(corner, dtype=float))
    if kind == 0:                                  # one component far out
        c[draw(hs.integers(0, len(c) - 1))] = draw(hs.sampled_from(CORNER_SPECIAL))
        return c
    if kind == 1:
        return copy.deepcopy(draw(hs.sampled_from(WRONG_CORNERS)))
    if kind == 2:
        return copy.deepcopy(other)               # a degenerate or inverted box
    if kind == 3:
        return [0.0] * len(c)
    if kind == 4:
        return np.array(c, dtype=np.float32)
    return [str(x) for x in c]


def fuzz_spacing(s):
    """The valid spacing, or far-out ones (a box has at most ~15 cells per axis: a
    moderately smaller spacing would be a valid, slow draw and is not tried)."""
    return hs.one_of(
        hs.just(s), hs.sampled_from([0.0, -0.0, -s, NAN, INF, -INF, 1e-300, 5e-324, 1e300,
                                     1e12, FMAX, 10**400, -(10**400), s * 1e-7]),
        hs.floats(max_value=0.0), hs.floats(min_value=0.0, max_value=1e-100),
        hs.floats(min_value=1e3), _wrong, _strings, hs.sampled_from(clothes(s)))


@hs.composite
def box_args(draw, dim, extra: dict):
    """Box arguments (lower, upper, spacing), up to two of them fuzzed, with
    ``extra``'s fields drawn valid and up to two of them fuzzed."""
    lo, hi, s = draw(box(dim, 15 if dim == 3 else 40))
    kw = draw(perturbed(extra, max_bad=2))
    kw.update(lower=lo, upper=hi, spacing=s)
    for name in draw(hs.lists(hs.sampled_from(["lower", "upper", "spacing"]), max_size=2,
                              unique=True)):
        if name == "lower":
            kw[name] = draw(fuzz_corner(lo, hi))
        elif name == "upper":
            kw[name] = draw(fuzz_corner(hi, lo))
        else:
            kw[name] = draw(fuzz_spacing(s))
    return kw


def _not_box(spec):
    return {k: f for k, f in spec.items() if k not in ("lower", "upper", "spacing")}


@_examples(1.0)
@given(dim=hs.sampled_from([3, 2]), data=hs.data())
def test_fuzz_lattice(dim, data):
    kw = data.draw(box_args(dim, {"dim": _dim_field(dim)}), label="kwargs")
    ok_s, steps = attempt(st.lattice_spacings, **kw)
    if ok_s:
        check_spacings(steps, kw)
    ok, pts = attempt(st.lattice, **kw)
    if ok:
        check_lattice(pts, kw)


@_examples(1.0)
@given(dim=hs.sampled_from([3, 2]), data=hs.data())
def test_fuzz_add_block(dim, data):
    target = TARGETS[f"SnowBed.add_block[{dim}D]"]
    kw = data.draw(box_args(dim, _not_box(target.spec)), label="kwargs")
    ok, obj = attempt(target.build, **copy.deepcopy(kw))
    if ok:
        target.check(obj, kw)


@hs.composite
def points_args(draw, dim):
    s = draw(hs.floats(1e-3, 0.1))
    cells = draw(hs.lists(hs.tuples(hs.integers(0, 5), hs.integers(0, 5),
                                    hs.integers(0, 5) if dim == 3 else hs.just(0)),
                          min_size=1, max_size=12, unique=True))
    n = len(cells)
    jitter = np.array(draw(hs.lists(hs.floats(-0.2, 0.2), min_size=3 * n, max_size=3 * n)))
    pts = s * (np.array(cells, dtype=float) + jitter.reshape(n, 3))
    if dim == 2:
        pts[:, 2] = 0.0
    kw = draw(perturbed(_points_spec(dim), max_bad=0))
    kw.update(positions=pts, spacing=s)
    for name in draw(hs.lists(hs.sampled_from(sorted(kw)), max_size=2, unique=True)):
        if name == "material":
            kw[name] = draw(MATERIAL.fuzz)
        elif name == "positions":
            kind = draw(hs.integers(0, 4))
            if kind == 0:
                p = pts.copy()
                p[draw(hs.integers(0, n - 1)), draw(hs.integers(0, 2))] = draw(
                    hs.sampled_from(CORNER_SPECIAL[:-1]))
                kw[name] = p
            elif kind == 1:
                kw[name] = copy.deepcopy(draw(hs.sampled_from(WRONG_POSITIONS)))
            elif kind == 2:
                kw[name] = np.vstack([pts, pts[:1]])          # a duplicate particle
            elif kind == 3:
                kw[name] = pts.tolist()
            else:
                kw[name] = pts * draw(hs.sampled_from([1e12, 1e300, 1e-300]))
        elif name == "spacing":
            kw[name] = draw(hs.one_of(fuzz_spacing(s), hs.floats(1e-6, 10.0)))
        elif name == "velocity":
            valid = hs.tuples(hs.floats(-5, 5), hs.floats(-5, 5),
                              hs.floats(-5, 5) if dim == 3 else hs.just(0.0))
            kw[name] = draw(hs.one_of(
                vector_fuzz(valid), valid.map(lambda v: np.tile(v, (n, 1))),   # per particle
                valid.map(lambda v: np.tile(v, (n + 1, 1)))))
        elif name == "stress":
            p = draw(hs.floats(0.0, 1e4))
            iso = (-p, -p, -p, 0.0, 0.0, 0.0)
            kw[name] = draw(hs.one_of(
                hs.just(iso), hs.just(np.tile(iso, (n, 1))), hs.just(np.zeros((n + 1, 6))),
                hs.just((p + 1e5, 0.0, 0.0, 0.0, 0.0, 0.0)),          # tension: outside
                vector_fuzz(hs.just(iso))))
        elif name == "volume":
            kw[name] = draw(num(1e-9, 1e-3, optional=True).fuzz)
        elif name == "kinematic":
            kw[name] = draw(flag().fuzz)
        elif name == "name":
            kw[name] = draw(text_field().fuzz)
    return kw


@_examples(1.0)
@given(dim=hs.sampled_from([3, 2]), data=hs.data())
def test_fuzz_add_points(dim, data):
    target = TARGETS[f"SnowBed.add_points[{dim}D]"]
    kw = data.draw(points_args(dim), label="kwargs")
    ok, obj = attempt(target.build, **copy.deepcopy(kw))
    if ok:
        target.check(obj, kw)


@_examples(1.0)
@given(dim=hs.sampled_from([3, 2]), cfl=hs.sampled_from([0.2, 0.1, 0.3, 0.25]),
       data=hs.data())
def test_fuzz_simulation(dim, cfl, data):
    """Construction only (a fresh small bed of the drawn cfl), never a step."""
    target = TARGETS[f"Simulation[{dim}D]"]
    spec = dict(target.spec)
    spec["dt_scale"] = num(0.05, 0.3 / cfl, default=1.0)
    kw = data.draw(perturbed(spec, max_bad=2), label="kwargs")
    if kw["bed"] is SMALL_BED:
        kw["bed"] = _small_bed(dim, cfl)
    ok, obj = attempt(target.build, **kw)
    if ok:
        target.check(obj, kw)


@_examples(0.1)
@given(hs.sampled_from(sorted(n for n in TARGETS if n.startswith("TireConstruction"))),
       hs.sampled_from([("polished", 0.0), ("radial", 0.017), ("s_shape", 0.008)]),
       hs.data())
def test_fuzz_tire_mesh_at_the_coarsest_resolution(name, tread, data):
    """A few valid constructions (gauges and angles changed) go on to a mesh at
    resolution 0.25: InputError or a mesh, never another exception."""
    target = TARGETS[name]
    fields = ["crown_rubber", "belt_gauge", "inner_liner", "sidewall_gauge", "carcass_gauge",
              "belt_angle_deg", "crown_radius"]
    changes = {n: data.draw(target.spec[n].valid, label=n)
               for n in data.draw(hs.lists(hs.sampled_from(fields), max_size=3, unique=True))}
    ok, c = attempt(target.build, **changes)
    if not ok:
        return
    ok, mesh = attempt(tire_mod.build_tire_mesh, c, tire_mod.paper_tread(*tread), 0.25)
    if ok:
        assert np.isfinite(mesh.nodes).all() and mesh.n_elements > 0
        assert mesh.hexes.min() >= 0 and mesh.hexes.max() < mesh.n_nodes


@_examples(0.5)
@given(hs.sampled_from(sorted(DRIVE_SPEC)).flatmap(
    lambda n: hs.tuples(hs.just(n), DRIVE_SPEC[n].fuzz)))
def test_fuzz_drive_config_field_changed_after_construction(change):
    """A DriveConfig field set after construction is checked by validate()."""
    name, value = change
    cfg = drive.DriveConfig()
    setattr(cfg, name, value)
    ok, _ = attempt(cfg.validate)
    if ok:
        check_drive_fields(cfg, {name: value})
