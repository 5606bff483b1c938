"""Snow material parameters (SI units) and their constitutive models.

Defaults are a documented starting set, not a measurement
(../shared/VALIDATION.md section C: "a starting set to calibrate from"):
density 350 kg/m^3 (compacted road snow is 350-550), Young's modulus 5 MPa
(the quasi-static low end used by explicit SPH; Scapozza's fit gives 16 MPa at
300 kg/m^3), Poisson ratio 0.2 (snow 0.2-0.3), Mohr-Coulomb friction angle 22 deg
(snow 20-25 deg), cohesion 1.5 kPa (0.5-6 kPa, Wong's Bekker table), dilatancy 0.

Inputs are Mohr-Coulomb phi and c.  The Drucker-Prager cone is matched to
Mohr-Coulomb by ``cone``: "compression" (outer cone, matches triaxial
compression; the 3D default), "extension" (inner cone) or "plane_strain"
(Bui et al. 2008, the 2D default).  The paper's own angle beta in its eq. (4)
is a p-q slope, not phi.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from . import _core
from ._validate import (
    InputError,
    boolean,
    choice,
    in_open_interval,
    in_range,
    integer,
    non_negative,
    positive,
)
from .mechanisms import Mechanisms

_CONES = {
    "compression": _core.ConeMatching.compression,
    "extension": _core.ConeMatching.extension,
    "plane_strain": _core.ConeMatching.plane_strain,
}


def _dimension(value, name: str = "dim") -> int:
    """The spatial dimension: 2 (plane strain) or 3; 2.5 or True is refused."""
    return choice(name, integer(name, value), (2, 3))


def _set(obj, name: str, value) -> None:
    """Store a converted field on a frozen dataclass."""
    object.__setattr__(obj, name, value)


class _IsotropicElastic:
    """Elastic constants derived from youngs_modulus (Pa) and poisson_ratio (-)."""

    def _check_moduli(self) -> None:
        """The derived moduli and wave speed must be positive finite numbers (a
        subnormal E such as 5e-324 underflows to G = 0; a huge one overflows)."""
        for what, value in (("bulk modulus", self.bulk_modulus),
                            ("shear modulus", self.shear_modulus),
                            ("P-wave speed", self.p_wave_speed())):
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(
                    f"youngs_modulus = {self.youngs_modulus!r} Pa with poisson_ratio = "
                    f"{self.poisson_ratio!r} and density = {self.density!r} kg/m^3 gives a "
                    f"{what} of {value!r}: not a positive finite number")

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3 (1 - 2 nu)) (Pa)."""
        return self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) (Pa)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    def p_wave_speed(self, density: float | None = None) -> float:
        """sqrt((K + 4G/3) / rho) (m/s): sets the explicit time step."""
        rho = self.density if density is None else positive("density", density, "kg/m^3")
        return math.sqrt((self.bulk_modulus + 4.0 * self.shear_modulus / 3.0) / rho)


@dataclass(frozen=True)
class SnowMaterial(_IsotropicElastic):
    """Drucker-Prager snow.

    Attributes (SI):
        density: initial density rho_0 (kg/m^3).
        youngs_modulus: E (Pa).
        poisson_ratio: nu (-), in (-1, 0.5).
        friction_angle: Mohr-Coulomb phi (degrees), in (0, 90).
        cohesion: Mohr-Coulomb c (Pa), >= 0.
        dilatancy_angle: psi (degrees), 0 <= psi <= phi (0: no plastic volume change).
        cone: Mohr-Coulomb matching of the cone, or None for the default of the
            dimension ("compression" in 3D, "plane_strain" in 2D).
        mechanisms: switched-on terms of the extended snow model,
            {name: {parameter: value}} (snowtire.mechanisms.CATALOGUE: names,
            units, ranges); empty: the Drucker-Prager baseline.
        temperature: snow temperature (deg C) the temperature term reads; None:
            its reference (no effect).
    """

    density: float = 350.0
    youngs_modulus: float = 5.0e6
    poisson_ratio: float = 0.2
    friction_angle: float = 22.0
    cohesion: float = 1.5e3
    dilatancy_angle: float = 0.0
    cone: str | None = None
    mechanisms: Mechanisms = field(default_factory=Mechanisms)
    temperature: float | None = None

    def __post_init__(self):
        # the checks return floats: a string such as '5e6' is refused, never stored
        _set(self, "density", positive("density", self.density, "kg/m^3"))
        _set(self, "youngs_modulus", positive("youngs_modulus", self.youngs_modulus, "Pa"))
        _set(self, "poisson_ratio",
             in_open_interval("poisson_ratio", self.poisson_ratio, -1.0, 0.5))
        _set(self, "friction_angle",
             in_open_interval("friction_angle", self.friction_angle, 0.0, 90.0, "deg"))
        _set(self, "cohesion", non_negative("cohesion", self.cohesion, "Pa"))
        _set(self, "dilatancy_angle", non_negative("dilatancy_angle", self.dilatancy_angle, "deg"))
        if self.dilatancy_angle > self.friction_angle:
            raise InputError(
                f"dilatancy_angle ({self.dilatancy_angle} deg) must not exceed "
                f"friction_angle ({self.friction_angle} deg)")
        if self.cone is not None:
            cone = str(self.cone) if isinstance(self.cone, str) else self.cone  # np.str_
            _set(self, "cone", choice("cone", cone, list(_CONES)))
        _set(self, "mechanisms", Mechanisms(self.mechanisms))
        if self.temperature is not None:
            _set(self, "temperature", in_range("temperature", self.temperature, -90.0, 0.0,
                                               "deg C"))
        il = self.mechanisms.get("interlocking")
        if il and self.friction_angle + il["peak_friction_increase_deg"] >= 90.0:
            raise InputError(f"friction_angle ({self.friction_angle} deg) + interlocking "
                             f"peak_friction_increase_deg ({il['peak_friction_increase_deg']}) "
                             "must stay below 90 deg")
        self._check_moduli()
        if not math.radians(self.friction_angle) > 0.0:          # a subnormal angle
            raise InputError(f"friction_angle must lie in (0.0, 90.0) (deg), got "
                             f"{self.friction_angle!r} (zero in radians)")
        for dim in (2, 3):
            alpha, k = self.drucker_prager(dim)
            if not (math.isfinite(alpha) and math.isfinite(k)):
                raise InputError(
                    f"cohesion = {self.cohesion!r} Pa with friction_angle = "
                    f"{self.friction_angle!r} deg gives Drucker-Prager constants alpha = "
                    f"{alpha!r}, k = {k!r} Pa ({self.cone_for(dim)} cone): not finite")

    def cone_for(self, dim: int) -> str:
        """The cone matching used in ``dim`` dimensions (2 or 3)."""
        dim = _dimension(dim)
        return self.cone or ("compression" if dim == 3 else "plane_strain")

    def drucker_prager(self, dim: int = 3) -> tuple[float, float]:
        """(alpha, k) of f = sqrt(J2) + alpha I1 - k (k in Pa) for this dimension's cone."""
        return _core.drucker_prager_constants(
            math.radians(self.friction_angle), self.cohesion, _CONES[self.cone_for(dim)])

    @property
    def extended(self) -> bool:
        """True when any mechanism is switched on."""
        return len(self.mechanisms) > 0

    def model(self, dim: int = 3, extended: bool | None = None) -> _core.ConstitutiveModel:
        """The C++ constitutive model (shared by SPH and the material-point driver).

        ``extended`` None: ``_core.SnowModel`` when a mechanism is on, else the
        baseline ``_core.DruckerPrager``; True: always SnowModel (with every term
        off it performs the baseline's arithmetic); False: DruckerPrager (refused
        when a mechanism is on)."""
        if extended is not None:
            extended = boolean("extended", extended)
        if extended is None:
            extended = self.extended
        if not extended and self.extended:
            raise InputError(f"model(extended=False): this material has mechanisms "
                             f"{list(self.mechanisms)} switched on")
        if extended:
            return _core.SnowModel(
                self.youngs_modulus, self.poisson_ratio, math.radians(self.friction_angle),
                self.cohesion, math.radians(self.dilatancy_angle), _CONES[self.cone_for(dim)],
                self.mechanisms.core())
        return _core.DruckerPrager(
            self.youngs_modulus, self.poisson_ratio, math.radians(self.friction_angle),
            self.cohesion, math.radians(self.dilatancy_angle), _CONES[self.cone_for(dim)])

    def to_dict(self) -> dict:
        d = asdict(self)
        d["mechanisms"] = self.mechanisms.to_dict()
        return {"type": "SnowMaterial", **d,
                "units": {"density": "kg/m^3", "youngs_modulus": "Pa", "friction_angle": "deg",
                          "cohesion": "Pa", "dilatancy_angle": "deg", "temperature": "deg C",
                          "mechanisms": "see snowtire.mechanisms.CATALOGUE"}}


@dataclass(frozen=True)
class ElasticMaterial(_IsotropicElastic):
    """Linear elastic solid (the elastic limit of the same SPH solver).

    Attributes: density (kg/m^3), youngs_modulus (Pa), poisson_ratio (-).
    """

    density: float
    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self):
        _set(self, "density", positive("density", self.density, "kg/m^3"))
        _set(self, "youngs_modulus", positive("youngs_modulus", self.youngs_modulus, "Pa"))
        _set(self, "poisson_ratio",
             in_open_interval("poisson_ratio", self.poisson_ratio, -1.0, 0.5))
        self._check_moduli()

    def model(self, dim: int = 3) -> _core.ConstitutiveModel:
        """The C++ constitutive model (the same in 2D and 3D; dim is checked)."""
        _dimension(dim)
        return _core.LinearElastic(self.youngs_modulus, self.poisson_ratio)

    def to_dict(self) -> dict:
        return {"type": "ElasticMaterial", **asdict(self)}


#: CRREL's final density for shallow snow under contact pressures up to 210 kPa
#: (VALIDATION.md B3: Richmond 1995, CRREL Report 95-7)
CRREL_FINAL_DENSITY = 500.0
#: pressure of half the compaction on the densification cap (Pa): the middle
#: of the 10-100 kPa of settled snow (snowtire.mechanisms.CATALOGUE; an
#: engineering choice)
DENSIFYING_COMPACTION_PRESSURE = 30.0e3


def densifying_snow(final_density: float = CRREL_FINAL_DENSITY,
                    compaction_pressure: float = DENSIFYING_COMPACTION_PRESSURE,
                    **fields) -> SnowMaterial:
    """Drucker-Prager snow with the densification cap switched on, so that
    compaction saturates at ``final_density`` (kg/m^3): the locking strain is
    max_compaction = ln(final_density / density).  The default 500 kg/m^3 is
    CRREL's final density under contact pressures up to 210 kPa (VALIDATION.md
    B3), the tire's range; ``compaction_pressure`` (Pa) is the cap pressure of
    half that compaction.  ``fields``: other SnowMaterial fields (density
    defaults to 350 kg/m^3).  Raises InputError where final_density is not
    above the density, or the compaction leaves the mechanism's range."""
    base = SnowMaterial(**fields)
    rho_f = positive("final_density", final_density, "kg/m^3")
    if not rho_f > base.density:
        raise InputError(f"final_density ({final_density!r} kg/m^3) must exceed the snow's "
                         f"density ({base.density!r} kg/m^3): the cap only compacts")
    p = positive("compaction_pressure", compaction_pressure, "Pa")
    mech = base.mechanisms.to_dict()          # a fresh dict of plain dicts
    mech["densification"] = {"max_compaction": math.log(rho_f / base.density),
                             "compaction_pressure_Pa": p}
    return SnowMaterial(**{**fields, "mechanisms": mech})
