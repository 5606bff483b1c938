"""The catalogue of snow mechanisms: switchable terms of the C++ snow model.

Each mechanism is a real extension of the constitutive model that SPH beds,
drives and the material-point driver all run (``_core.SnowModel``; forms in
``cpp/include/snowtire/sph/constitutive.hpp`` and docs/theory.md section 19).
Every mechanism has one or two *effect* parameters (0 switches it off: the
baseline exactly) and may have *shape* parameters (fixed at their defaults in the
screening, bounded in a fit) and *reference* states (where the term leaves the
baseline unchanged; a diagnosis centres them on the data).

Use::

    SnowMaterial(mechanisms={"rate_dependence": {"rate_coefficient": 0.05}})

Names, units and physical ranges are in :data:`CATALOGUE`; values are given in
the units of each parameter's name (degrees where it says deg) and converted to
the model's SI/radians here.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ._validate import InputError, _show, finite, text

__all__ = ["CATALOGUE", "MECHANISM_NAMES", "Mechanisms", "MechanismSpec", "Parameter"]


@dataclass(frozen=True)
class Parameter:
    """One mechanism parameter.

    Attributes:
        name: the user's name (with its unit where it has one).
        field: the C++ ``SnowMechanisms`` field.
        unit: SI unit (deg for angles; converted to rad for the model).
        default: value when not given (0 for an effect parameter).
        bounds: physical range (a fit stays inside it).
        role: "effect" (0 = off), "shape" or "reference".
        source: where the range/default comes from.
    """

    name: str
    field: str
    unit: str
    default: float
    bounds: tuple
    role: str
    source: str = ""

    def __post_init__(self):
        text("name", self.name)
        text("field", self.field)
        text("unit", self.unit)
        if self.role not in ("effect", "shape", "reference"):
            raise InputError(f"role must be one of ['effect', 'shape', 'reference'], got "
                             f"{_show(self.role)}")
        try:
            lo, hi = (float(b) for b in self.bounds)
        except (TypeError, ValueError):
            raise InputError(f"bounds must be (low, high) numbers, got {_show(self.bounds)}") \
                from None
        if not lo <= hi:
            raise InputError(f"bounds must be (low, high) with low <= high, got {self.bounds!r}")
        d = finite("default", self.default, self.unit)
        if not lo <= d <= hi:
            raise InputError(f"default {d!r} ({self.unit}) must lie within bounds {self.bounds!r}")

    def to_model(self, value: float) -> float:
        """The value in the model's units (deg -> rad)."""
        value = finite(self.name, value, self.unit)
        return math.radians(value) if self.unit == "deg" else float(value)


@dataclass(frozen=True)
class MechanismSpec:
    """A catalogue entry: parameters, the sign physics fixes for the effect
    (+1: the effect parameter is >= 0), the covariate along which a held-out
    fold extrapolates, and the signature it leaves in data."""

    name: str
    parameters: tuple
    covariate: str
    signature: str
    source: str

    def __post_init__(self):
        text("name", self.name)
        if not isinstance(self.parameters, tuple) or not self.parameters or not all(
                isinstance(p, Parameter) for p in self.parameters):
            raise InputError(f"parameters must be a non-empty tuple of Parameter, got "
                             f"{_show(self.parameters)}")
        if not any(p.role == "effect" for p in self.parameters):
            raise InputError(f"mechanism {self.name!r} needs at least one effect parameter")
        text("covariate", self.covariate)

    @property
    def effects(self) -> tuple:
        return tuple(p for p in self.parameters if p.role == "effect")

    @property
    def shapes(self) -> tuple:
        return tuple(p for p in self.parameters if p.role == "shape")

    @property
    def references(self) -> tuple:
        return tuple(p for p in self.parameters if p.role == "reference")

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise InputError(f"mechanism {self.name!r} has no parameter {name!r}; its parameters: "
                         f"{[p.name for p in self.parameters]}")


P = Parameter
CATALOGUE = {
    "densification": MechanismSpec(
        "densification",
        (P("max_compaction", "cap_max_compaction", "-", 0.0, (0.0, 0.4), "effect",
           "ln(rho_final / rho_0): 350 -> 500 kg/m^3 is 0.36 (VALIDATION B3, CRREL)"),
         P("compaction_pressure_Pa", "cap_pressure", "Pa", 30.0e3, (3.0e3, 300.0e3), "shape",
           "pressure of half the compaction; 10-100 kPa for settled snow (engineering choice)")),
        "confining_pressure_Pa",
        "irreversible compaction; oedometer stress hardening; triaxial contraction rising "
        "with confinement",
        "flat compaction cap, locking law p_c = p_y e_c / (lambda - e_c): compaction "
        "saturates at lambda (Meschke, Liu & Mang 1996 cap model for snow; locking form an "
        "engineering choice)"),
    "rate_dependence": MechanismSpec(
        "rate_dependence",
        (P("rate_coefficient", "rate_coefficient", "-", 0.0, (0.0, 0.4), "effect",
           "d ln(strength) / d ln(rate) 0.03-0.33 in ductile snow (Mellor 1975; Shapiro et "
           "al. 1997)"),
         P("reference_strain_rate_1_s", "rate_reference", "1/s", 1.0e-4, (1e-9, 1e3),
           "reference", "middle of the ductile range (VALIDATION C)")),
        "strain_rate_1_s",
        "peak strength trending with log strain rate",
        "strength x max(0.1, 1 + m ln(rate / rate_ref)): logarithmic (Johnson-Cook form)"),
    "interlocking": MechanismSpec(
        "interlocking",
        (P("peak_friction_increase_deg", "peak_friction_increase", "deg", 0.0, (0.0, 15.0),
           "effect", "phi_peak - phi_crit 0-15 deg (Bolton 1986)"),
         P("peak_plastic_strain", "peak_plastic_strain", "-", 0.01, (1e-3, 0.05), "shape",
           "peak near 1 % plastic strain (engineering choice)")),
        "confining_pressure_Pa",
        "peak above the critical-state plateau with dilation; excess proportional to pressure",
        "phi_m = phi + dphi 2t/(1+t^2), t = kappa/kappa_p; psi_m = psi + (phi_m - phi)/0.8 "
        "(Bolton 1986 stress-dilatancy)"),
    "cohesion_softening": MechanismSpec(
        "cohesion_softening",
        (P("peak_cohesion_increase_Pa", "peak_cohesion_increase", "Pa", 0.0, (0.0, 10.0e3),
           "effect", "peak cohesions 0.5-6 kPa (VALIDATION B2)"),
         P("softening_plastic_strain", "softening_plastic_strain", "-", 0.01, (1e-3, 0.05),
           "shape", "bonds break within 0.05-5 % strain (Camponovo & Schweizer 2001)")),
        "confining_pressure_Pa",
        "peak then softening, largest at low confinement (constant excess)",
        "c_m = c + dc / (1 + (kappa / kappa_s)^2): bond breakage, residual = the baseline c"),
    "curved_envelope": MechanismSpec(
        "curved_envelope",
        (P("envelope_curvature", "envelope_curvature", "-", 0.0, (0.0, 0.8), "effect",
           "power-law envelopes 1 - b = 0.5-0.95 (de Mello 1977; Scapozza & Bartelt 2003)"),
         P("reference_pressure_Pa", "envelope_reference_pressure", "Pa", 30.0e3, (1e2, 1e7),
           "reference", "mid confinement of snow triaxial tests (VALIDATION C)")),
        "confining_pressure_Pa",
        "curvature of the failure line across confinements; apparent friction falling with "
        "pressure",
        "P(p) = p / (1 - b + b p / p_ref) in Y = k + 3 alpha P(p): hyperbolic"),
    "density_modulus": MechanismSpec(
        "density_modulus",
        (P("modulus_density_exponent", "modulus_density_exponent", "-", 0.0, (0.0, 8.0),
           "effect", "E ~ rho^n, n = 3-5.1 (Scapozza 2004; VALIDATION C)"),
         P("reference_density_kg_m3", "density_reference", "kg/m^3", 350.0, (1.0, 1000.0),
           "reference", "the default snow (SPEC)")),
        "density_kg_m3",
        "initial stiffness trending with density while strength fits",
        "E = E_0 (rho / rho_ref)^n, rho the current density (power law)"),
    "temperature": MechanismSpec(
        "temperature",
        (P("modulus_temperature_coefficient_1_K", "modulus_temperature_coefficient", "1/K",
           0.0, (0.0, 0.12), "effect",
           "stiffness x2 over -20 to -2 deg C (Camponovo & Schweizer 2001; Shapiro 1997)"),
         P("strength_temperature_coefficient_1_K", "strength_temperature_coefficient", "1/K",
           0.0, (0.0, 0.12), "effect", "cohesion with temperature (Matsushita et al. 2012)"),
         P("reference_temperature_C", "temperature_reference", "deg C", -8.0, (-60.0, 0.0),
           "reference", "cold-laboratory middle")),
        "temperature_C",
        "stiffness (strongly) and strength (mildly) trending with temperature",
        "E x max(0.1, 1 - a_E (T - T_ref)), cohesion x max(0.1, 1 - a_s (T - T_ref)): linear"),
}
del P
MECHANISM_NAMES = tuple(CATALOGUE)


class Mechanisms(Mapping):
    """An immutable, hashable {mechanism name: {parameter name: value}} with
    every given value checked against the catalogue (name, finiteness, range).

    Missing parameters take their defaults; a mechanism whose effect
    parameters are all 0 is off (and dropped)."""

    def __init__(self, spec=None):
        if spec is None:
            spec = {}
        if isinstance(spec, Mechanisms):
            self._items = spec._items
            return
        if not isinstance(spec, Mapping):
            raise InputError(f"mechanisms must be a mapping {{name: {{parameter: value}}}}, "
                             f"got {_show(spec)}")
        items = []
        for name, params in spec.items():
            name = text("mechanisms key", name)
            if name not in CATALOGUE:
                raise InputError(f"mechanisms: unknown mechanism {name!r}; known: "
                                 f"{list(CATALOGUE)}")
            cat = CATALOGUE[name]
            if params is None:
                params = {}
            if not isinstance(params, Mapping):
                raise InputError(f"mechanisms[{name!r}] must be a mapping {{parameter: value}}, "
                                 f"got {_show(params)}")
            vals = {}
            for pname, v in params.items():
                p = cat.parameter(text(f"mechanisms[{name!r}] key", pname))
                v = finite(f"mechanisms[{name!r}][{pname!r}]", v, p.unit)
                lo, hi = p.bounds
                if not lo <= v <= hi:
                    raise InputError(f"mechanisms[{name!r}][{pname!r}] must lie in [{lo}, {hi}] "
                                     f"({p.unit}; {p.source}), got {v!r}")
                vals[p.name] = v
            full = {p.name: vals.get(p.name, p.default) for p in cat.parameters}
            if any(full[p.name] != 0.0 for p in cat.effects):
                items.append((name, tuple(sorted(full.items()))))
        self._items = tuple(sorted(items))

    def __getitem__(self, name):
        for n, params in self._items:
            if n == name:
                return dict(params)
        raise KeyError(name)

    def __iter__(self):
        return (n for n, _ in self._items)

    def __len__(self):
        return len(self._items)

    def __hash__(self):
        return hash(self._items)

    def __eq__(self, other):
        if isinstance(other, Mechanisms):
            return self._items == other._items
        if isinstance(other, Mapping):
            try:
                return self._items == Mechanisms(other)._items
            except InputError:
                return False
        return NotImplemented

    def __repr__(self):
        return f"Mechanisms({self.to_dict()!r})"

    def to_dict(self) -> dict:
        """{name: {parameter: value}} (plain dicts, the catalogue's units)."""
        return {n: dict(p) for n, p in self._items}

    def core(self):
        """The C++ ``SnowMechanisms`` (SI, radians) of the switched-on terms."""
        from . import _core

        m = _core.SnowMechanisms()
        for name, params in self._items:
            for pname, v in params:
                p = CATALOGUE[name].parameter(pname)
                setattr(m, p.field, p.to_model(v))
        return m
