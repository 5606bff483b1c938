"""Building SPH particle sets: settings, lattice blocks, the bed builder.

Smoothing length as LS-DYNA defines it (paper Table 5): each part gets
h0 = CSLH x (largest nearest-neighbour distance in the part), CSLH = 1.2; h
then evolves with the velocity divergence, dh/dt = h div(v) / dim, clamped to
[HMIN h0, HMAX h0] with HMIN = 0.2 (Table 5's "scaling factor") and HMAX = 2.0
(LS-DYNA's default; the paper does not give it).  A block whose box is not a whole
number of spacings has per-axis spacings Delta_i (exact mass, see lattice_spacings);
its nearest-neighbour distance would be min Delta_i, so it gets h0 = CSLH x its
volume-equivalent spacing (prod Delta_i)^(1/dim) instead, which is Delta on a cubic
lattice (cubic blocks keep the nearest-neighbour rule: h0 bit-for-bit as before).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from . import _core
from ._validate import (
    InputError,
    allocation,
    boolean,
    choice,
    finite,
    finite_array,
    in_range,
    instance,
    integer,
    memory_budget,
    non_negative,
    number,
    positive,
    text,
)
from .materials import ElasticMaterial, SnowMaterial, _dimension, _set

_KERNELS = {"cubic_spline": _core.KernelType.cubic_spline,
            "wendland_c2": _core.KernelType.wendland_c2}
_MATERIALS = (SnowMaterial, ElasticMaterial)
# cslh range: a support 2h of at least one spacing (else no neighbours) and at
# most 8 spacings (about 2000 neighbours a particle in 3D)
_CSLH = (0.5, 4.0)
#: the largest |coordinate| (m) of a box corner or a particle
_MAX_COORD = 1.0e6


def _vector(name: str, value, n: int, unit: str = "") -> tuple[float, ...]:
    """Exactly n finite numbers (not strings: '0.1' is refused), as floats."""
    return tuple(float(v) for v in finite_array(name, value, shape=(n,), unit=unit))


def _in_half_open(name: str, value, lo: float, hi: float) -> float:
    """A finite number in (lo, hi]."""
    v = number(name, value)
    if not math.isfinite(v) or not (lo < v <= hi):
        raise InputError(f"{name} must lie in ({lo}, {hi}], got {value!r}")
    return v


def _temperature(material) -> float:
    """The temperature (deg C) a material's model reads: SnowMaterial.temperature,
    NaN (unknown: the model's reference) when None or for other materials."""
    t = getattr(material, "temperature", None)
    return math.nan if t is None else float(t)


def _yield_function(model, stress: np.ndarray, internal: np.ndarray | None = None,
                    density=0.0, temperature: float = math.nan) -> np.ndarray:
    """The model's own yield function f (Pa; <= 0 admissible) of (N, 6) Voigt
    stresses (xx, yy, zz, xy, yz, zx; Pa, tension positive), with internal
    variables (N, n_internal) (None: the model's initial values), density
    (kg/m^3, a number or (N,)) and temperature (deg C; NaN: the reference).
    Drucker-Prager: sqrt(J2) + alpha I1 - k; a SnowModel adds its mechanism
    terms (curved envelope, compaction cap, ...).  One C++ call for all rows."""
    stress = np.ascontiguousarray(stress, dtype=float).reshape(-1, 6)
    return _core.yield_function_batch(model, stress, internal, np.asarray(density, float),
                                      float(temperature))


def _start_internal(model, stress: np.ndarray) -> np.ndarray:
    """Internal variables (N, n_internal) the SPH body starts a particle of
    ``model`` with at its initial stress (N, 6) (Pa): the model's initial values,
    a SnowModel's cap compaction on the cap at the initial pressure
    (_core.initial_internal; see SnowBed.add_block)."""
    return _core.initial_internal(model, np.ascontiguousarray(stress, dtype=float).reshape(-1, 6))


def _strength_scale(model, density: float, temperature: float) -> float:
    """The cone's strength sqrt(J2) at zero pressure (Pa): Drucker-Prager's k, a
    SnowModel's strength(0) in the state (temperature, density; reference rate).
    The scale of the round-off tolerance of f (not -f(0): a compaction cap puts
    f(0) = 0 on the cap)."""
    if hasattr(model, "strength"):
        return float(model.strength(0.0, 0.0, density, temperature))
    return float(getattr(model, "k", 0.0))


def _outside(f: np.ndarray, stress: np.ndarray, k: float) -> np.ndarray:
    """Which f lie outside the yield surface beyond round-off (k: _strength_scale, Pa)."""
    return f > 1e-9 * (np.abs(stress[:, :3].sum(axis=1)) + k + 1.0)


def _surface_name(model, material) -> str:
    """How a message names the model's yield surface."""
    if hasattr(model, "alpha"):
        return "Drucker-Prager cone"
    mech = list(getattr(material, "mechanisms", ()))
    cap = "; e_c on the compaction cap at the initial pressure" if "densification" in mech else ""
    return (f"yield surface of the snow model (the Drucker-Prager cone with the mechanisms "
            f"{mech}{cap})")


def _check_geostatic_in_cone(material, model, dim: int, k0: float, k0_default: bool,
                             depth: float, deepest: np.ndarray) -> None:
    """Raise InputError if a geostatic start lies outside the material's yield surface.

    Asks the model that the body will run (``model``): its yield function at the
    stress and the internal variables the body starts with (a SnowModel's cap
    compaction on the cap, _start_internal), at the material's density and
    temperature.  The stress is linear in depth, so the Drucker-Prager function
    f = sqrt(J2) + alpha I1 - k is too; a SnowModel's strength is concave in the
    pressure (curved envelope) and its cap term is 0 at the start, so f is convex
    in depth with f(0) <= 0: in both, checking the deepest particle suffices.  A
    start outside would be return-mapped in the first step, a silent jump away from
    equilibrium."""
    if not isinstance(material, SnowMaterial) or depth <= 0.0:
        return
    rho, temp = material.density, _temperature(material)
    row = np.asarray(deepest, float).reshape(1, 6)

    def f_at(frac: float) -> float:                 # f at frac x depth
        r = row * frac
        return float(_yield_function(model, r, _start_internal(model, r), rho, temp)[0])

    def outside(frac: float) -> bool:
        return bool(_outside(np.array([f_at(frac)]), row * frac, k)[0])

    k = _strength_scale(model, rho, temp)
    f = f_at(1.0)
    if not outside(1.0):
        return
    # onset depth: where f leaves the surface along the depth (bisection; for
    # Drucker-Prager's linear f(d) = (f + k) d / depth - k it is depth k / (f + k)
    # to within the round-off tolerance); no strength at zero pressure (k = 0):
    # outside at every depth
    onset = 0.0
    if k > 0.0:
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if outside(mid) else (mid, hi)
        onset = depth * 0.5 * (lo + hi)
    where = f"below a depth of {onset:.3g} m" if onset > 0.0 else "at every depth"
    jaky = 1.0 - math.sin(math.radians(material.friction_angle))
    raise InputError(
        f"geostatic initial stress with k0 = {k0:.4g}"
        f"{' (the elastic default nu/(1 - nu))' if k0_default else ''} lies outside the "
        f"{_surface_name(model, material)} {where} (f = {f:.4g} Pa at {depth:.3g} m); pass "
        f"k0 inside the cone, e.g. Jaky's at-rest value 1 - sin(phi) = {jaky:.4f}")


def _check_stress_in_cone(material, model, dim: int, stress: np.ndarray,
                          name: str = "stress") -> None:
    """Raise InputError if any initial stress lies outside the yield surface of
    the material's model (it would be return-mapped in the first step: a silent
    jump of the initial state).  The model is asked (one batched C++ call over
    (N, 6)), at the internal variables the body starts with, the material's
    density and temperature."""
    if not isinstance(material, SnowMaterial) or stress.size == 0 or not np.any(stress):
        return
    rho, temp = material.density, _temperature(material)
    f = _yield_function(model, stress, _start_internal(model, stress), rho, temp)
    k = _strength_scale(model, rho, temp)
    bad = _outside(f, stress, k)
    if bad.any():
        i = int(np.argmax(np.where(bad, f, -np.inf)))
        row = tuple(float(v) for v in stress[i])
        if hasattr(model, "alpha"):
            surface = (f"the Drucker-Prager yield surface f = sqrt(J2) + alpha I1 - k <= 0 of "
                       f"the material (alpha = {model.alpha:.4g}, k = {model.k:.4g} Pa, cone "
                       f"{material.cone_for(dim)!r})")
        else:
            surface = (f"the {_surface_name(model, material)}, f <= 0 (cone "
                       f"{material.cone_for(dim)!r}, strength at zero pressure {k:.4g} Pa)")
        raise InputError(
            f"{name} of particle {i} = {row} Pa (Voigt xx, yy, zz, xy, yz, zx; tension "
            f"positive) lies outside {surface}: f = {float(f[i]):.4g} Pa "
            f"({int(bad.sum())} of {len(f)} particle(s) outside); give a stress inside the "
            "cone (compression is negative)")


@dataclass(frozen=True)
class SPHSettings:
    """Numerical settings of the SPH solver.

    Attributes:
        kernel: "cubic_spline" (default; LS-DYNA/Bui tradition) or "wendland_c2"
            (wants CSLH >= 1.5).
        cslh: h0 / largest nearest-neighbour spacing (paper Table 5: 1.2), in (0.5, 4]
            (a support 2h of one to eight spacings).
        hmin, hmax: clamp of h / h0 (Table 5: 0.2; LS-DYNA default 2.0); hmin <= 1 <= hmax.
        variable_h: evolve h with the velocity divergence.
        gradient_correction: kernel-gradient correction (Randles & Libersky 1996;
            Bonet & Lok 1999): the velocity gradient uses B = M^-1,
            M = sum V (x_j - x_i) (x) grad W, and the momentum equation its
            energy-consistent partner  m_i a_i = sum V_i V_j (s_i B_i + s_j B_j) grad W.
            Exact for linear fields at free surfaces (A7 3D: +1.7 % instead of +5 %)
            and energy-consistent, but not angular-momentum conserving: a block
            held by friction on an incline keeps chattering (~1 cm/s) with it.
            Off by default (the paper's/LS-DYNA's standard formulation);
            docs/theory.md gives the measurements.
        cfl: dt = cfl * min h / (c + |v|), c the P-wave speed (NUMERICS: 0.2-0.3), in (0, 1].
        av_alpha, av_beta: Monaghan artificial viscosity.  Default 0.1 / 0.0 is soil
            SPH practice (Bui et al. 2008); the paper's "0-0.01" does not say which
            coefficient.  docs/theory.md reports the sensitivity.
        artificial_stress: Gray-Monaghan-Swift (2001) anti-tensile-instability term.
        as_epsilon: its coefficient (0.3, Gray et al.).
        as_n: its exponent; None = round(W(0)/W(spacing)) (3 for the cubic spline at
            CSLH 1.2, exact value 2.55): an integer avoids a pow per pair.
        velocity_damping: mass-proportional damping c (1/s), a -= c v: for quasi-static
            settling only (LS-DYNA *DAMPING_GLOBAL); 0 for dynamics.
        resort_interval: minimum steps between re-sorting particle storage by cell
            (done at a pair-list rebuild); an integer >= 0, 0 never re-sorts.
        neighbour_skin: Verlet-list skin as a fraction of the support radius 2 h_max
            (lists are rebuilt when particles have moved enough to use it up), in [0, 1].
        Flags (variable_h, gradient_correction, artificial_stress) must be True or
        False; every number is checked and stored as a float (InputError otherwise).
    """

    kernel: str = "cubic_spline"
    cslh: float = 1.2
    hmin: float = 0.2
    hmax: float = 2.0
    variable_h: bool = True
    gradient_correction: bool = False
    cfl: float = 0.2
    av_alpha: float = 0.1
    av_beta: float = 0.0
    artificial_stress: bool = False
    as_epsilon: float = 0.3
    as_n: float | None = None
    velocity_damping: float = 0.0
    resort_interval: int = 20
    neighbour_skin: float = 0.1

    def __post_init__(self):
        # each check returns the converted value (a float, an int, a bool); a string
        # such as '1.2', a fraction of a step or 0/1 for a flag is refused
        kernel_type(self.kernel)
        _set(self, "kernel", str(self.kernel))
        _set(self, "cslh", _in_half_open("cslh", self.cslh, *_CSLH))
        _set(self, "hmin", positive("hmin", self.hmin))
        _set(self, "hmax", positive("hmax", self.hmax))
        if self.hmin > 1.0 or self.hmax < 1.0:
            raise InputError(f"need hmin <= 1 <= hmax, got hmin={self.hmin}, hmax={self.hmax}")
        for flag in ("variable_h", "gradient_correction", "artificial_stress"):
            _set(self, flag, boolean(flag, getattr(self, flag)))
        _set(self, "cfl", _in_half_open("cfl", self.cfl, 0.0, 1.0))
        _set(self, "av_alpha", non_negative("av_alpha", self.av_alpha))
        _set(self, "av_beta", non_negative("av_beta", self.av_beta))
        _set(self, "as_epsilon", non_negative("as_epsilon", self.as_epsilon))
        if self.as_n is not None:
            _set(self, "as_n", positive("as_n", self.as_n))
        _set(self, "velocity_damping",
             non_negative("velocity_damping", self.velocity_damping, "1/s"))
        _set(self, "resort_interval", integer("resort_interval", self.resort_interval, 0,
                                                     2**31 - 1))
        _set(self, "neighbour_skin", in_range("neighbour_skin", self.neighbour_skin, 0.0, 1.0))

    def artificial_stress_exponent(self, dim: int) -> float:
        """The artificial-stress exponent n in ``dim`` (2 or 3) dimensions."""
        dim = _dimension(dim)
        if self.as_n is not None:
            return float(self.as_n)
        w0 = _core.kernel_value(np.array([0.0]), 1.0, _KERNELS[self.kernel], dim)[0]
        wd = _core.kernel_value(np.array([1.0 / self.cslh]), 1.0, _KERNELS[self.kernel], dim)[0]
        return float(round(w0 / wd))

    def to_params(self, dim: int, gravity) -> _core.SPHParams:
        """The core's SPHParams for ``dim`` (2 or 3) and gravity (3,) m/s^2."""
        dim = _dimension(dim)
        gravity = _vector("gravity", gravity, 3, "m/s^2")
        p = _core.SPHParams()
        p.dim = dim
        p.kernel = _KERNELS[self.kernel]
        p.cfl = self.cfl
        p.av_alpha, p.av_beta = self.av_alpha, self.av_beta
        p.artificial_stress = self.artificial_stress
        p.as_epsilon = self.as_epsilon
        p.as_n = self.artificial_stress_exponent(dim)
        p.as_q_spacing = 1.0 / self.cslh
        p.variable_h = self.variable_h
        p.gradient_correction = self.gradient_correction
        p.h_min, p.h_max = self.hmin, self.hmax
        p.gravity = list(gravity)
        p.velocity_damping = self.velocity_damping
        p.resort_interval = self.resort_interval
        p.neighbour_skin = self.neighbour_skin
        return p

    def to_dict(self) -> dict:
        return asdict(self)


# A box side within this relative round-off of a whole number of spacings counts as
# that multiple: it keeps the spacing exactly (cubic lattices bit-for-bit as before),
# and may be at most this much thinner than one spacing.
_ROUND_OFF = 1e-12
_AXES = "xyz"


def _corner(name: str, value, dim: int) -> np.ndarray:
    """A box corner: dim finite numbers (a 2D corner may give 3, z ignored)."""
    a = finite_array(name, value, unit="m")
    sizes = (2, 3) if dim == 2 else (3,)
    if a.ndim != 1 or a.size not in sizes:
        want = "2 numbers (or 3, z ignored)" if dim == 2 else "3 numbers"
        raise InputError(f"{name} corner must be {want} (m) in {dim}D, got "
                         f"{value!r} (shape {a.shape})")
    _check_coordinates(name, a)
    return a[:dim]


def _check_coordinates(name: str, a: np.ndarray) -> None:
    """Refuse coordinates beyond _MAX_COORD (m): no bed is that large, and the
    neighbour search (squared distances, cell grids) overflows near 1e154."""
    if a.size and float(np.max(np.abs(a))) > _MAX_COORD:
        i = tuple(int(k) for k in np.unravel_index(int(np.argmax(np.abs(a))), a.shape))
        raise InputError(f"{name} has a coordinate {float(a[i])!r} m at index {i}: coordinates "
                         f"must lie within +-{_MAX_COORD:g} m")


def _box(lower, upper, dim: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = _corner("lower", lower, dim), _corner("upper", upper, dim)
    if np.any(hi <= lo):
        raise InputError(f"box upper corner {tuple(hi.tolist())} must exceed lower corner "
                         f"{tuple(lo.tolist())} in every axis (m)")
    return lo, hi


#: bytes a lattice point takes while it is built (meshgrid, stacked columns, output)
_LATTICE_BYTES = 72
#: bytes a block particle takes while it is built: the lattice, its (N, 6) stress,
#: (N, 3) velocity and the temporaries of the geostatic start
_BLOCK_BYTES = 176


def _cells(lo: np.ndarray, hi: np.ndarray, spacing: float, dim: int,
           fields: tuple[str, ...] | None = None, allocating: str | None = None,
           bytes_each: int = _BLOCK_BYTES) -> tuple[list[int], tuple[float, ...]]:
    """(cell counts n_i, spacings Delta_i) of the exact-volume lattice; see lattice_spacings.

    allocating: the caller's name when it will build the points: the particle
    count is then checked against the memory budget before anything is allocated."""
    spacing = positive("spacing", spacing, "m")
    counts = []
    for d in range(dim):
        side = float(hi[d] - lo[d])
        field_name = fields[d] if fields else f"{_AXES[d]} extent (upper[{d}] - lower[{d}])"
        if side < spacing * (1.0 - _ROUND_OFF):
            raise InputError(
                f"{field_name} = {side:.6g} m is thinner than one spacing ({spacing:.6g} m): "
                "a box must be at least one spacing thick along every axis; use a smaller "
                "spacing or a thicker box")
        counts.append(_cell_count(side, spacing))
    if allocating is not None:
        _check_particle_count(allocating, lo, hi, spacing, counts, bytes_each)
    elif math.inf in counts:
        raise InputError(f"spacing = {spacing!r} m is too small for the box: the cell count "
                         "overflows a float")
    steps = []
    for d in range(dim):
        side, n = float(hi[d] - lo[d]), counts[d]
        steps.append(spacing if abs(n * spacing - side) <= _ROUND_OFF * side else side / n)
    return counts, tuple(steps)


def _cell_count(side: float, spacing: float):
    """Cells along a side: side / spacing to the nearest whole number, at least 1
    (int; inf when it overflows).  Halves round up, also where the side's own
    round-off puts it a hair below one (a 37.5 mm bed at 5 mm built as
    z_top - depth reads 7.4999999999999 spacings: 8 cells, not 7)."""
    q = side / spacing * (1.0 + _ROUND_OFF) + 0.5     # inf for a spacing near 1e-308
    return max(1, math.floor(q)) if math.isfinite(q) else math.inf


def _lattice_count(sides, spacing: float) -> float:
    """Particles of the exact-volume lattice of a box (float: inf when it overflows)."""
    total = 1.0
    for side in sides:
        total *= float(_cell_count(side, spacing))
    return total


def _check_particle_count(what: str, lo, hi, spacing: float, counts, bytes_each: int) -> None:
    """Refuse a lattice whose points would not fit the memory budget, before building it:
    the message gives the count, the bytes and the spacing that would fit."""
    total = math.prod(float(n) for n in counts)
    budget = memory_budget()
    if math.isfinite(total) and total * bytes_each <= budget:
        return
    sides = [float(h - l) for l, h in zip(lo, hi)]
    if _lattice_count(sides, min(sides)) * bytes_each > budget:
        hint = (f"no spacing fits this box: even a spacing of its thinnest side "
                f"({min(sides):.4g} m) gives {_lattice_count(sides, min(sides)):.3g} particles; "
                "use a smaller box")
    else:                                   # bisect (in log) for the smallest spacing that fits
        a, b = math.log(spacing), math.log(min(sides))
        for _ in range(60):
            m = 0.5 * (a + b)
            a, b = (a, m) if _lattice_count(sides, math.exp(m)) * bytes_each <= budget else (m, b)
        hint = f"a spacing of at least {math.exp(b):.3g} m would fit"
    box = " x ".join(f"{v:.4g}" for v in sides)
    grid = " x ".join(f"{n:.4g}" for n in counts)
    allocation(f"{what} with spacing = {spacing!r} m", total, bytes_each,
               f"a {box} m box holds {grid} = {total:.3g} particles ({bytes_each} bytes each) "
               f"at that spacing; {hint}")


def lattice_spacings(lower, upper, spacing: float, dim: int = 3) -> tuple[float, ...]:
    """Per-axis spacings of the exact-volume lattice of the box [lower, upper].

    Along each axis i of side L_i the box holds n_i = floor(L_i / spacing + 1/2) cells
    (the nearest whole number, halves rounded up) of side Delta_i = L_i / n_i, so
    the cells tile the box exactly: N prod(Delta_i) = prod(L_i).  Delta_i / spacing
    lies in [0.75, 1.5) (n_i = 1: [1, 1.5); n_i >= 2: within 1/(2 n_i) of 1).  A side
    within 1e-12 (relative) of a whole number of spacings keeps Delta_i = spacing
    exactly, so cubic lattices are bit-for-bit those of the former rule.

    Args:
        lower, upper: box corners (m), dim values (a 2D box may give 3, z ignored).
        spacing: nominal spacing Delta (m, > 0).
    Returns:
        (Delta_x, Delta_y[, Delta_z]) in m.
    Raises:
        InputError: bad corners, or a side thinner than one spacing
            (L_i < Delta (1 - 1e-12)): such a box cannot hold one whole cell.
    """
    dim = _dimension(dim)
    lo, hi = _box(lower, upper, dim)
    return _cells(lo, hi, spacing, dim)[1]


def _lattice_points(lo: np.ndarray, counts, spacings, dim: int) -> np.ndarray:
    axes = [lo[d] + spacings[d] * (np.arange(counts[d]) + 0.5) for d in range(dim)]
    grid = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([g.reshape(-1) for g in grid], axis=1)
    if dim == 2:
        pts = np.hstack([pts, np.zeros((pts.shape[0], 1))])
    return pts


def lattice(lower, upper, spacing: float, dim: int = 3) -> np.ndarray:
    """Cell-centred lattice filling the box [lower, upper] exactly.

    The per-axis spacings are lattice_spacings(lower, upper, spacing, dim): a side
    that is a whole number of spacings keeps Delta (a cubic lattice, as before);
    otherwise Delta_i = L_i / round(L_i / Delta).  Particles sit Delta_i / 2 inside
    the faces, so the box volume is exactly N prod(Delta_i).

    Args:
        lower, upper: box corners (m), length dim (3D) or 2 (2D) or 3 with z ignored.
        spacing: nominal lattice spacing Delta (m).
    Returns:
        (N, 3) positions (m); z = 0 in 2D.
    Raises:
        InputError: a side thinner than one spacing (see lattice_spacings); bad
            corners, spacing or dim; more points than the memory budget allows
            (checked before allocating, naming the count, the bytes and a spacing
            that would fit).
    """
    dim = _dimension(dim)
    lo, hi = _box(lower, upper, dim)
    counts, steps = _cells(lo, hi, spacing, dim, allocating="lattice",
                           bytes_each=_LATTICE_BYTES)
    return _lattice_points(lo, counts, steps, dim)


@dataclass
class _Part:
    """A group of particles of one material and motion.

    spacing: nominal spacing (m): for a block its volume-equivalent spacing
        volume^(1/dim) (= Delta on a cubic lattice), for a point set the spacing
        given; used for the overlap check and, by Simulation, the SPH contact
        thickness.
    volume: volume of each particle (m^3; m^2 in 2D, per metre of depth):
        mass = density x volume.
    spacings: a block's per-axis spacings Delta_i (m), vertical last; None for a
        point set.
    lower, upper: a block's box corners (m, dim values), None for a point set.
    """

    name: str
    material: object
    positions: np.ndarray
    spacing: float
    velocity: np.ndarray
    kinematic: bool
    stress: np.ndarray
    volume: float
    spacings: tuple | None = None
    lower: tuple | None = None
    upper: tuple | None = None

    @property
    def min_spacing(self) -> float:
        """Smallest lattice spacing (m): min Delta_i for a block, spacing otherwise."""
        return min(self.spacings) if self.spacings else self.spacing

    @property
    def contact_thickness(self) -> float:
        """Half the vertical cell (m): the gap between a block's top (bottom) particle
        layer and its box's top (bottom) face; spacing / 2 for a point set."""
        return 0.5 * (self.spacings[-1] if self.spacings else self.spacing)

    @property
    def face_area(self) -> float:
        """Horizontal cell area (m^2; m in 2D): volume / vertical cell of a block,
        spacing^(dim - 1) for a point set."""
        if self.spacings:
            return self.volume / self.spacings[-1]
        return self.volume / self.spacing


@dataclass
class SnowBed:
    """Builder for an SPH body: add parts (blocks or point sets), then hand to Simulation.

    Attributes:
        dim: 3, or 2 for plane strain (x horizontal, y vertical, z ignored).
        settings: numerical settings (SPHSettings).
        extended: the constitutive model of the SnowMaterials (SnowMaterial.model):
            None: each material's default (``_core.SnowModel`` when a mechanism is
            on, else the Drucker-Prager baseline); True: SnowModel for every
            SnowMaterial (with every term off it runs the baseline's arithmetic, to
            round-off); False: the baseline (refused for a material with a
            mechanism on).
    The temperature each material's model reads is SnowMaterial.temperature (deg C;
    None: the model's reference).
    """

    dim: int = 3
    settings: SPHSettings = field(default_factory=SPHSettings)
    parts: list = field(default_factory=list)
    extended: bool | None = None

    def __post_init__(self):
        self.dim = _dimension(self.dim)
        instance("settings", self.settings, SPHSettings)
        instance("parts", self.parts, list)
        for i, p in enumerate(self.parts):
            instance(f"parts[{i}]", p, _Part, "part made by add_block or add_points")
        if self.extended is not None:
            self.extended = boolean("extended", self.extended)

    def _model(self, material):
        """The C++ constitutive model the SPH body runs for ``material`` (one of the
        bed's SnowMaterial / ElasticMaterial; see ``extended``)."""
        if isinstance(material, SnowMaterial) and self.extended is not None:
            return material.model(self.dim, extended=self.extended)
        return material.model(self.dim)

    def _models(self, materials) -> list:
        """The models of ``materials`` (assemble()["materials"]), in that order."""
        return [self._model(m) for m in materials]

    @property
    def vertical_axis(self) -> int:
        return 2 if self.dim == 3 else 1

    def add_block(self, material, lower, upper, spacing: float, *, name: str | None = None,
                  velocity=(0.0, 0.0, 0.0), kinematic: bool = False,
                  geostatic_gravity: float | None = None, k0: float | None = None) -> _Part:
        """Fill the box [lower, upper] (m) with particles of nominal spacing (m); exact mass.

        Along each axis the box side L_i is cut into n_i = round(L_i / spacing) equal
        cells of Delta_i = L_i / n_i (lattice_spacings); one particle sits at each
        cell centre, Delta_i / 2 inside the faces, with volume prod(Delta_i), so the
        part's mass is exactly density x box volume.  A side that is a whole number of
        spacings keeps Delta_i = spacing (a cubic lattice, as before).

        Args:
            material: SnowMaterial or ElasticMaterial.
            lower, upper: box corners (m): dim numbers (a 2D box may give 3, z ignored).
            velocity: initial velocity (3,) m/s (z = 0 in 2D).
            kinematic: particles keep their velocity (clamps, moving rigs).
            geostatic_gravity: if given (m/s^2, > 0), start from the geostatic state
                sigma_v = -rho g depth below the box top (upper[vertical]), lateral
                k0 sigma_v.  A SnowModel with the densification cap then starts each
                particle on its cap (normally consolidated): the plastic compaction
                e_c = lambda p0 / (p0 + p_y) at the initial mean pressure p0 (Pa),
                the inverse of p_c = p_y e_c / (lambda - e_c), so the first step does
                not compact the loaded snow at once (the SPH body does this for any
                initial stress; _core.initial_internal).
            k0: lateral ratio (>= 0) of the geostatic start; default nu / (1 - nu)
                (elastic, VALIDATION A7).  Only with geostatic_gravity.
        Raises:
            InputError: a box side thinner than one spacing (L_i < spacing), naming
                the axis; a geostatic start outside the yield cone; k0 without
                geostatic_gravity; more particles than the memory budget allows
                (checked before allocating: the count, the bytes and a spacing that
                would fit); a bad material, corner, spacing, velocity, flag or name.
        Warns:
            UserWarning: a non-kinematic block with fewer than 4 particle layers
                along the vertical axis (z in 3D, y in 2D).
        """
        return self._block(material, lower, upper, spacing, name=name, velocity=velocity,
                           kinematic=kinematic, geostatic_gravity=geostatic_gravity, k0=k0)

    def _block(self, material, lower, upper, spacing, *, name=None, velocity=(0.0, 0.0, 0.0),
               kinematic=False, geostatic_gravity=None, k0=None, fields=None,
               stacklevel=3, gravity_name="geostatic_gravity", caller="add_block") -> _Part:
        material, name, kinematic = self._part_args(material, name, kinematic)
        vel = self._velocity(velocity, None)
        lo, hi = _box(lower, upper, self.dim)
        if geostatic_gravity is not None:
            g = positive(gravity_name, geostatic_gravity, "m/s^2")
            kk = None if k0 is None else non_negative("k0", k0)
        elif k0 is not None:
            raise InputError(f"k0 = {k0!r} is given but {gravity_name} is None: k0 only sets "
                             f"the lateral stress of the geostatic start; give "
                             f"{gravity_name} or leave k0 out")
        counts, steps = _cells(lo, hi, spacing, self.dim, fields, allocating=caller)
        pts = _lattice_points(lo, counts, steps, self.dim)
        ax = self.vertical_axis
        if counts[ax] < 4 and not kinematic:
            warnings.warn(
                f"block {name!r} has {counts[ax]} particle layer(s) along "
                f"{_AXES[ax]} ({hi[ax] - lo[ax]:.4g} m at spacing {steps[ax]:.4g} m); fewer "
                "than 4 layers barely resolve the depth (stress gradient, bending): use a "
                "smaller spacing", UserWarning, stacklevel=stacklevel)
        stress = np.zeros((pts.shape[0], 6))
        if geostatic_gravity is not None:
            nu = material.poisson_ratio
            k0_default = kk is None
            kk = nu / (1.0 - nu) if k0_default else kk
            top = float(hi[ax])                     # the true top: the box face
            deepest = material.density * g * (top - float(lo[ax])) * max(1.0, kk)
            if not math.isfinite(deepest):
                raise InputError(f"{gravity_name} = {geostatic_gravity!r} m/s^2 gives a "
                                 f"non-finite initial stress ({deepest:.3g} Pa at the bottom)")
            sv = -material.density * g * (top - pts[:, ax])
            for d in range(3):
                stress[:, d] = kk * sv
            stress[:, ax] = sv
            _check_geostatic_in_cone(material, self._model(material), self.dim, kk, k0_default,
                                     float(np.max(top - pts[:, ax])), stress[np.argmin(sv)])
        if all(s == steps[0] for s in steps):        # cubic (bitwise as before if = spacing)
            nominal, volume = steps[0], steps[0] ** self.dim
        else:
            volume = float(np.prod(steps))
            nominal = volume ** (1.0 / self.dim)
        part = _Part(name, material, pts, float(nominal),
                     np.ascontiguousarray(np.broadcast_to(vel, (pts.shape[0], 3))),
                     kinematic, stress, volume)
        self.parts.append(part)
        part.spacings = steps
        part.lower, part.upper = tuple(float(v) for v in lo), tuple(float(v) for v in hi)
        return part

    def _part_args(self, material, name, kinematic):
        instance("material", material, _MATERIALS, "SnowMaterial or ElasticMaterial")
        name = f"part{len(self.parts)}" if name is None else text("name", name)
        return material, name, boolean("kinematic", kinematic)

    def _velocity(self, velocity, n: int | None) -> np.ndarray:
        """(3,) or, when n is given, (n, 3) initial velocities (m/s); z = 0 in 2D."""
        v = finite_array("velocity", velocity, unit="m/s")
        if v.shape != (3,) and (n is None or v.shape != (n, 3)):
            want = "(3,)" if n is None else f"(3,) or ({n}, 3) (one row per particle)"
            raise InputError(f"velocity must have shape {want} (m/s), got shape {v.shape}")
        if self.dim == 2 and np.any(v[..., 2] != 0.0):
            raise InputError(f"velocity must have z = 0 in a 2D bed (the core would set it "
                             f"to 0), got {_first_nonzero_z(v)}")
        return v

    def add_points(self, material, positions, spacing: float, *, name: str | None = None,
                   velocity=(0.0, 0.0, 0.0), kinematic: bool = False, stress=None,
                   volume: float | None = None) -> _Part:
        """Add particles at given positions (N, 3) m.

        Args:
            material: SnowMaterial or ElasticMaterial.
            positions: (N, 3) finite positions (m); z = 0 in 2D.
            spacing: nominal particle spacing (m): the overlap check (half of it) and
                Simulation's SPH contact thickness use it.
            velocity: (3,) or (N, 3) initial velocity (m/s).
            stress: (N, 6) or (6,) initial Voigt stress (Pa, tension positive; xx, yy,
                zz, xy, yz, zx), default zero.  For a SnowMaterial every row must lie
                inside the yield surface of its model (f <= 0: the Drucker-Prager cone,
                with a SnowModel's mechanism terms; a densification cap starts on the
                cap at each row's pressure, see add_block).
            volume: volume of each particle (m^3; m^2 in 2D); default spacing^dim.
                Mass = density x volume.
        Raises:
            InputError: a bad material, array shape, non-finite value, a stress
                outside the yield surface, a non-positive spacing or volume.
        """
        material, name, kinematic = self._part_args(material, name, kinematic)
        spacing = positive("spacing", spacing, "m")
        unit = "m^3" if self.dim == 3 else "m^2"
        if volume is None:
            vol = spacing ** self.dim if spacing < 1e100 else math.inf   # no OverflowError
            field, value = "spacing", spacing
        else:
            vol = positive("volume", volume, unit)
            field, value = "volume", volume
        mass = material.density * vol
        if not (math.isfinite(mass) and vol > 0.0 and mass > 0.0):
            raise InputError(f"{field} = {value!r} gives a particle volume of {vol:.3g} {unit} "
                             f"and mass of {mass:.3g} kg: not a positive finite number")
        pts = finite_array("positions", positions, shape=(None, 3), unit="m")
        _check_coordinates("positions", pts)
        n = pts.shape[0]
        if n == 0:
            raise InputError("positions: a part needs at least one particle, got shape (0, 3)")
        if self.dim == 2 and np.any(pts[:, 2] != 0.0):
            raise InputError(f"positions must have z = 0 in a 2D bed (the core would set it "
                             f"to 0), got {_first_nonzero_z(pts)}")
        vel = np.ascontiguousarray(np.broadcast_to(self._velocity(velocity, n), (n, 3)))
        if stress is None:
            s = np.zeros((n, 6))
        else:
            s = finite_array("stress", stress, unit="Pa")
            if s.shape not in ((6,), (n, 6)):
                raise InputError(f"stress must have shape ({n}, 6) (one Voigt row xx, yy, zz, "
                                 f"xy, yz, zx per particle, Pa) or (6,), got shape {s.shape}")
            s = np.ascontiguousarray(np.broadcast_to(s, (n, 6)))
            _check_stress_in_cone(material, self._model(material), self.dim, s)
        part = _Part(name, material, pts, spacing, vel, kinematic, s, vol)
        self.parts.append(part)
        return part

    @property
    def n_particles(self) -> int:
        return sum(p.positions.shape[0] for p in self.parts)

    def assemble(self) -> dict:
        """Concatenate the parts into flat arrays, with checks.

        Returns a dict of arrays: x (N,3), v (N,3), mass (N,), rho (N,), h (N,),
        material (N,) int32, motion (N,) int8, sigma (N,6), part (N,) int32, the
        list of distinct material objects ("materials") and their temperatures
        ("temperature", (M,) deg C, NaN: unknown, for the SPH body's models).
        """
        if not self.parts:
            raise InputError("the snow bed has no particles: add a block first")
        materials: list = []
        out = {k: [] for k in ("x", "v", "mass", "rho", "h", "material", "motion", "sigma", "part")}
        for ip, p in enumerate(self.parts):
            if p.material not in materials:
                materials.append(p.material)
            n = p.positions.shape[0]
            if p.spacings is not None and any(s != p.spacings[0] for s in p.spacings):
                nn = p.spacing          # non-cubic block: volume-equivalent spacing
            elif n > 1:
                d, _ = cKDTree(p.positions[:, : self.dim]).query(p.positions[:, : self.dim], k=2)
                nn = float(d[:, 1].max())
            else:
                nn = p.spacing
            h0 = self.settings.cslh * nn
            out["x"].append(p.positions)
            out["v"].append(p.velocity)
            out["mass"].append(np.full(n, p.material.density * p.volume))
            out["rho"].append(np.full(n, p.material.density))
            out["h"].append(np.full(n, h0))
            out["material"].append(np.full(n, materials.index(p.material), np.int32))
            out["motion"].append(np.full(n, 1 if p.kinematic else 0, np.int8))
            out["sigma"].append(p.stress)
            out["part"].append(np.full(n, ip, np.int32))
        arrays = {k: np.concatenate(v) for k, v in out.items()}
        _check_overlaps(arrays["x"][:, : self.dim], self.parts)
        arrays["materials"] = materials
        arrays["temperature"] = np.array([_temperature(m) for m in materials], float)
        return arrays


def road_bed(material, length: float, width: float, depth: float, spacing: float, *,
             origin=(0.0, 0.0, 0.0), gravity: float | None = 9.81, lattice_shift: float = 0.0,
             settings: SPHSettings | None = None, k0: float | None = None,
             name: str = "snow") -> SnowBed:
    """A 3D snow bed for a drive: one block of snow lying on the pavement, exact mass.

    The block fills the box
        x in [ox + shift, ox + length + shift],
        y in [oy - width / 2, oy + width / 2]   (centred on the track y = oy),
        z in [oz, oz + depth]                    (oz: the pavement top),
    with (ox, oy, oz) = origin and shift = lattice_shift x Delta_x, on the exact-mass
    lattice of SnowBed.add_block: Delta_i = L_i / round(L_i / spacing) along each
    axis, particles at the cell centres, mass = density x length x width x depth.

    lattice_shift moves the whole box (and so its lattice) along x by that fraction
    of the along-track cell Delta_x = length / round(length / spacing); the cells stay
    whole, so mass, particle count, depth and the geostatic state are those of the
    unshifted bed and only the bed's x-extent moves by the shift.  Three drives at
    lattice_shift 0, 1/3, 2/3 sample the lattice phase under the tire (the "noise"
    of a drive: their spread).

    Args:
        material: SnowMaterial (or ElasticMaterial).
        length, width, depth: box sides (m, > 0); each at least one spacing
            (depth: the snow depth, e.g. the paper's 0.0375).
        spacing: nominal particle spacing Delta (m, > 0; the paper's bed ~0.007).
        origin: (3,) m: the bed's rear end (x), centre line (y) and bottom (z).
        gravity: magnitude g (m/s^2, > 0) of the geostatic start sigma_zz =
            -rho g (oz + depth - z), sigma_xx = sigma_yy = k0 sigma_zz; None starts
            stress-free.  Use the simulation's |gravity|.
        lattice_shift: along-track shift of the box in cells (finite; 0 none).
        settings: SPHSettings (default SPHSettings()).
        k0: lateral ratio of the geostatic start (default nu / (1 - nu); see
            SnowBed.add_block).
        name: the part's name.
    Returns:
        SnowBed (dim 3) with one part; its ``parts[0].lower`` / ``.upper`` are the
        box corners and ``.spacings`` the (Delta_x, Delta_y, Delta_z).
    Raises:
        InputError: a non-positive or non-finite size or spacing, a side thinner than
            one spacing (naming length, width or depth), a non-finite origin or
            lattice_shift, a geostatic start outside the yield cone.
    Warns:
        UserWarning: fewer than 4 particle layers in the depth.
    """
    instance("material", material, _MATERIALS, "SnowMaterial or ElasticMaterial")
    length = positive("length", length, "m")
    width = positive("width", width, "m")
    depth = positive("depth", depth, "m")
    spacing = positive("spacing", spacing, "m")
    ox, oy, oz = _vector("origin", origin, 3, "m")
    shift = finite("lattice_shift", lattice_shift, "cells")
    if settings is not None:
        instance("settings", settings, SPHSettings)
    name = text("name", name)
    if gravity is not None:
        g = number("gravity", gravity, "m/s^2")
        if not (math.isfinite(g) and g > 0.0):
            raise InputError(f"gravity must be a positive finite number (m/s^2; the "
                             f"geostatic_gravity of the block) or None, got {gravity!r}")
        gravity = g
    fields = ("length", "width", "depth")
    dx = _cells(np.zeros(3), np.array([length, width, depth]), spacing, 3, fields,
                allocating="road_bed")[1][0]
    x0 = ox + shift * dx
    bed = SnowBed(dim=3, settings=settings or SPHSettings())
    bed._block(material, (x0, oy - 0.5 * width, oz), (x0 + length, oy + 0.5 * width, oz + depth),
               spacing, name=name, geostatic_gravity=gravity, k0=k0, fields=fields,
               stacklevel=3, gravity_name="gravity", caller="road_bed")
    return bed


def _first_nonzero_z(a: np.ndarray) -> str:
    rows = a.reshape(-1, 3)
    i = int(np.argmax(rows[:, 2] != 0.0))
    return f"z = {float(rows[i, 2])!r} in row {i}" if rows.shape[0] > 1 else \
        f"{tuple(float(v) for v in rows[0])}"


def _check_overlaps(x: np.ndarray, parts) -> None:
    """Reject particles closer than half the smallest spacing (duplicates, overlapping parts)."""
    tol = 0.5 * min(p.min_spacing for p in parts)
    pairs = cKDTree(x).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        i, j = (int(k) for k in pairs[0])
        raise InputError(
            f"{len(pairs)} particle pair(s) overlap (closer than {tol:.3g} m, half the spacing): "
            f"e.g. particles {i} and {j} at {tuple(round(float(c), 6) for c in x[i])} m; "
            "remove duplicates or move overlapping parts apart")


def kernel_type(name: str):
    """The core's KernelType of a kernel name ("cubic_spline" or "wendland_c2")."""
    if not isinstance(name, str):
        raise InputError(f"kernel must be one of {sorted(_KERNELS)} (a string), got "
                         f"{name!r}")
    return _KERNELS[choice("kernel", str(name), sorted(_KERNELS))]


def _distances(r) -> np.ndarray:
    r = finite_array("r", r, unit="m")
    if r.size and r.min() < 0.0:
        raise InputError(f"r must be distances >= 0 (m), got {float(r.min())!r}")
    return r


def kernel_value(r, h: float, kernel: str = "cubic_spline", dim: int = 3) -> np.ndarray:
    """W(r, h) (1/m^dim), support 2h; r (m, finite, >= 0) any shape -> same shape."""
    h, kt, dim = positive("h", h, "m"), kernel_type(kernel), _dimension(dim)
    r = _distances(r)
    return _core.kernel_value(r.reshape(-1), h, kt, dim).reshape(r.shape)


def kernel_dwdr(r, h: float, kernel: str = "cubic_spline", dim: int = 3) -> np.ndarray:
    """dW/dr (1/m^(dim+1)); r (m, finite, >= 0) any shape -> same shape."""
    h, kt, dim = positive("h", h, "m"), kernel_type(kernel), _dimension(dim)
    r = _distances(r)
    return _core.kernel_dwdr(r.reshape(-1), h, kt, dim).reshape(r.shape)


def nominal_neighbours(cslh: float, dim: int = 3) -> float:
    """Expected neighbours inside 2h on a lattice: (4/3) pi (2 cslh)^3 - 1 (3D)."""
    r = 2.0 * positive("cslh", cslh)
    return (4.0 / 3.0 * math.pi * r**3 if _dimension(dim) == 3 else math.pi * r**2) - 1.0


__all__ = ["SPHSettings", "SnowBed", "lattice", "lattice_spacings", "road_bed", "kernel_value",
           "kernel_dwdr", "nominal_neighbours"]
