"""The tire-on-snow drive of paper section 4 (Figs. 10-13): a 600-12 tire,
inflated and loaded, driven over an SPH snow bed on a pavement.

>>> from snowtire.drive import DriveConfig, run_drive
>>> result = run_drive(DriveConfig())          # the reduced default (snowtire drive)
>>> result.steady["net_traction"].mean, result.steady["sinkage"].mean   # N, m

One :class:`snowtire.Simulation` holds the snow (``snow``), the tire
(``tire``) and a rigid pavement (``pavement``), with three node-to-surface
friction contacts: snow on the tire, snow on the pavement and the tire on the
pavement (the last one acts when the snow is thin).  Each body steps at its
own rate (multi-rate stepping, docs/theory.md section 25).

Set-up (documented choices; docs/theory.md section 28):

* Coordinates: x along the track (the tire drives towards +x), y across it,
  z up; the axle lies along y through the rim centre, which starts at the
  origin.  The rim turns with positive omega_y when rolling forward.
* Rim degrees of freedom: the forward speed (x) and the spin (ry) are
  prescribed; the vertical motion (z) is free under the applied load; lateral
  motion and camber (y, rx, rz) are fixed.
* Wheel load: ``load`` (default 4535 N, paper section 4.1) is the total
  vertical force the ground carries, so the force applied on the axle is the
  load less the weight of the tire and rim (gravity acts on both).  The
  vertical contact force then averages to the load; the result checks it.
* Rim: ``rim_mass`` 8 kg and inertia (0.08, 0.15, 0.08) kg m^2 (a pressed
  steel 12-inch rim; an engineering choice, the paper gives none), plus a
  vertical dashpot of ``suspension_damping`` N s/m (a shock absorber, about
  critical for the rim mass on 150 N/mm): it damps the settling bounce, and
  its force averages to zero at steady sinkage.
* Phases: inflate (separately, rim fixed, damped; the inflated shape is
  cached and reused), settle onto the snow under a load ramped up over
  ``settle_time`` (tire mass damping 250 1/s while at rest), ramp the forward
  speed and the spin together over ``ramp_time`` (smooth 1 - cos ramp), then
  drive steadily for ``steady_time``; optionally a run-out
  (``run_out_time``): speed and spin ramped down together, the rim held at
  rest under the load until the thrown snow has landed, so the rut is read
  at rest (the steady means are taken before it).
* Slip: driving S = 1 - v/(omega R) (default) or SAE S = (omega R - v)/v, R
  the effective rolling radius from a free-rolling run on bare pavement at the
  same load and pressure (``rolling_radius``, cached), or the unloaded radius.
* Bed sides and ends: symmetry planes (frictionless mirror walls: the bed
  stands for a wider and longer one); the bed floor: the pavement contact,
  friction 0.60 / 0.40 (paper Table 5).

Outputs are interval means over each output interval (impulses accumulated
over every step in C++, divided by the interval), SI units; see
:class:`DriveResult`.
"""
from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
import sys
import time as _time
import warnings
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from ._validate import (
    InputError,
    allocation,
    boolean,
    choice,
    finite,
    finite_array,
    in_range,
    index_array,
    instance,
    non_negative,
    number,
    path_like,
    positive,
    vector,
)
from .fem import FESettings
from .materials import SnowMaterial
from .simulation import NTS_STIFFNESS_SCALE, Simulation
from .stats import SteadyMean, batch_means, ratio_means

#: slip definitions: driving (terramechanics, NUMERICS.md) and SAE
SLIP_DEFINITIONS = ("driving", "sae")
#: tread kinds of the paper (section 4.2.1)
TREADS = ("polished", "radial", "s_shape")
#: tire mass damping while the tire settles at rest (1/s), the rigs' value
#: (about 0.25 x critical for the first vertical mode); 0 once it moves, since
#: mass damping would also drag the rigid motion
SETTLE_MASS_DAMPING = 250.0
#: fraction of the settle phase held with the rim free under the load
#: after the force-controlled descent (the vertical bounce dies out in it)
SETTLE_HOLD = 0.3
#: units of the rut's scalar figures in the results file (others are "-")
RUT_UNITS = {"mean_depth": "m", "mean_depth_se": "m", "steady_from_x": "m", "pitch_m": "m"}
#: particles faster than this (m/s) count as still moving in the rut report
RUT_REST_SPEED = 0.5
#: percentile of the particle heights in a rut bin taken as its top layer
#: (of the particles attached to the snow: see RUT_DETACHED_GAP)
RUT_SURFACE_PERCENTILE = 90.0
#: a particle more than this many spacings above the next lower one in its
#: rut bin is detached from the snow (in flight) and not read as its surface
RUT_DETACHED_GAP = 2.0
#: the run-out ends once the steady part of the rut has fewer than this
#: share of its particles moving (faster than RUT_REST_SPEED)
RUT_SETTLED_FRACTION = 0.05
#: simulated time (s) between two settledness checks of the run-out
RUN_OUT_CHECK_INTERVAL = 1.0e-3
#: a snow particle faster than this share of the snow's p-wave speed is
#: reported as a numerical jet (the drive warns): the tire moves the snow at
#: a few m/s, and no physical particle outruns the snow's waves (the reduced
#: default drive's fastest particle reaches 0.15 of it; 0.45 before the
#: contact search's edge fix)
JET_WARNING_FRACTION = 1.0
#: the plastic-work map (DriveResult.plastic_map): bin sizes (m) along the
#: track, in height above the pavement and across the track, and its reach
#: along the track about the rim centre (m; the reduced drive's plastic work
#: lies within -0.09 and +0.18 m of the axle).  Heights run from the pavement
#: to PLASTIC_MAP_HEADROOM above the snow's top.  A documented choice: 5 mm
#: resolves the lug pitch (38 mm) and the 2.5 mm height bins the basal layer
#: of a 5 mm bed; the work of particles outside the bins is reported apart
PLASTIC_MAP_BINS = (0.005, 0.0025, 0.005)
PLASTIC_MAP_REACH = (-0.3, 0.3)
PLASTIC_MAP_HEADROOM = 0.03
#: control interval (s): rim speeds are updated between these chunks
CONTROL_INTERVAL = 1.0e-4
G = 9.81
#: normal damping of the snow's contacts (fraction of critical): the generic
#: contact default of Simulation.add_contact.  Measured in the reduced default
#: drive (docs/drive.md section 4): with the edge fix of the contact search,
#: 0.3 (at the current step) and 1 (at the step at rest) give about the same
#: fastest particle (19.5 and 18.4 m/s) and tractions within their noise
CONTACT_DAMPING = 0.3
#: bed ahead of the rim's end position where DriveConfig.ahead is None:
#: AHEAD_BASE (m) + AHEAD_PER_DEPTH x the snow depth.  The snow the tire
#: pushes ahead of it moves at RUT_REST_SPEED (0.5 m/s) up to 0.245 m ahead
#: of the axle at 37.5 mm of snow and 0.40 m at 70 mm (measured in the reduced
#: drive: about 0.065 m + 4.8 x depth); this adds 6-9 cm to that
#: (docs/drive.md section 4, "The bed's front end")
AHEAD_BASE = 0.1
AHEAD_PER_DEPTH = 5.5
#: the drive watches the snow within this many spacings of the bed's front end
#: (its mirror plane): snow there faster than RUT_REST_SPEED during the steady
#: phase means the snow pushed ahead of the tire has reached the end, and the
#: drive warns (series["front_end_speed"], info["front_end"])
FRONT_END_ZONE = 2.0


def _contact_damping_limit(stiffness_scale: float) -> float:
    """The largest stable normal damping ratio (fraction of critical) of a
    penalty contact of SOFT = 1 scale s against a rigid surface, stepped by
    central differences: omega dt = sqrt(s/2) for k = s 1/2 m/dt^2, and the
    damped bound omega dt <= 2 (sqrt(1 + zeta^2) - zeta) gives
    zeta <= (1 - (omega dt/2)^2) / (omega dt).  s = 0.1 allows 4.4."""
    w = math.sqrt(0.5 * positive("stiffness_scale", stiffness_scale))
    return (1.0 - 0.25 * w * w) / w if w > 0.0 else math.inf


@dataclass
class DriveConfig:
    """Parameters of a drive (SI units).  The defaults are the reduced drive of
    ``snowtire drive``; ``DriveConfig.paper()`` gives the paper's resolution.

    Tire: tread ("polished", "radial", "s_shape"; paper 4.2.1), tread_height
        (m, 0.017 the paper's default lug), pressure (Pa, 0.25 MPa paper 4.1),
        resolution (tire mesh refinement; 1 = the default ~6,500-hex mesh,
        0.5 = 3,210 hexes), mass_scaling_dt (s, DT2MS target; 2 us adds 3 %
        of the tire mass at resolution 0.5, reported), bulk_ratio (K/mu of the
        rubber), rim_mass (kg), rim_inertia ((3,) kg m^2), suspension_damping
        (N s/m on the rim's vertical motion).
    Operating point: load (N, total vertical ground force, paper 4535 N),
        speed (m/s, paper 8.33), slip (-, 0.2 by default: the adhesion peak;
        None: free rolling, zero rim torque), slip_definition ("driving" or
        "sae"), radius ("rolling": effective rolling radius from a free-rolling
        run on bare pavement, cached; "unloaded": the inflated lug-tip radius;
        or a number in m).
    Snow bed: depth (m, paper 37.5 mm), spacing (m, particle spacing; the
        paper's 112,503 particles are about 7 mm), width (m, across the
        track), material (SnowMaterial), lattice_shift (fraction of a spacing
        the lattice is shifted along the track: the noise runs use 0, 1/3,
        2/3), behind (m of bed behind the start), ahead (m of bed ahead of the
        rim's end position; None: ``ahead_length()``, 0.1 m + 5.5 x the
        depth, so that the snow pushed ahead of the tire does not reach the
        bed's end during the steady phase; the drive warns where it does:
        info["front_end"]), bed_length (m; None: what the travel
        needs), active_margin (active domain: snow more than this many
        contact lengths ahead of or behind the contact patch is frozen, see
        ``active_window``; None: off; the paper-scale set-up uses 2).
    Contact: snow_tire_friction (mu_s, mu_k; paper Table 5 0.30 / 0.15),
        decay (LS-DYNA DC, s/m; 0 keeps mu = mu_s), contact_stiffness (the
        snow-tire SOFT=1 stiffness scale), contact_damping (normal damping of
        the snow-tire and snow-pavement contacts, fraction of critical;
        0.3, CONTACT_DAMPING; at most the explicit damper's stability limit,
        4.4 at the default stiffness),
        contact_depth (m, the deepest snow-tire penetration treated as
        contact; None: one spacing),
        hold_contact_forces (evaluate the snow-tire pair once per snow step and
        hold its forces over the tire's substeps; False: at every tire substep).
    Phases: settle_time, ramp_time, steady_time (s); run_out_time (s, 0: none):
        after the steady phase the rim is brought to rest (speed and spin
        ramped down together over ``ramp_time``, or the whole run-out if
        shorter) and held there under the load while the thrown snow lands, so
        that the rut is read at rest; the run-out ends early once the steady
        part of the rut is settled (moving fraction below
        RUT_SETTLED_FRACTION); the steady means are taken before it;
        settle_speed (m/s, the
        rim's descent speed while the ground carries nothing; it slows in
        proportion as the ground takes the load); gap (m, initial clearance
        of the lug tips above the snow); output_interval (s).
    Output: paraview_every (s; 0: no ParaView series).
    Rolling radius: rolling_time (s): each leg of the ``rolling_radius``
        zero-torque sweep lasts 2 rolling_time.  The sweep's radius holds
        within its jackknife SE from 20 to 50 ms (292.40 +- 2.11 / 292.33 +-
        1.28 / 290.91 +- 1.54 mm at 20 / 30 / 50 ms; docs/drive.md section
        1); ``paper()`` keeps 0.08 s (294.80 +- 0.42 mm at resolution 1).
    """

    tread: str = "radial"
    tread_height: float = 0.017
    pressure: float = 0.25e6
    resolution: float = 0.5
    mass_scaling_dt: float = 2.0e-6
    bulk_ratio: float = 20.0
    rim_mass: float = 8.0
    rim_inertia: tuple = (0.08, 0.15, 0.08)
    suspension_damping: float = 2500.0
    load: float = 4535.0
    speed: float = 8.33
    slip: float | None = 0.2
    slip_definition: str = "driving"
    radius: object = "rolling"
    depth: float = 0.0375
    spacing: float = 0.01
    width: float = 0.25
    material: SnowMaterial = field(default_factory=SnowMaterial)
    lattice_shift: float = 0.0
    behind: float = 0.15
    ahead: float | None = None
    bed_length: float | None = None
    active_margin: float | None = None
    snow_tire_friction: tuple = (0.30, 0.15)
    decay: float = 0.0
    contact_stiffness: float = 0.1
    contact_damping: float = CONTACT_DAMPING
    contact_depth: float | None = None
    hold_contact_forces: bool = True
    settle_time: float = 0.03
    settle_speed: float = 2.5
    ramp_time: float = 0.015
    steady_time: float = 0.06
    run_out_time: float = 0.0
    gap: float = 0.001
    output_interval: float = 5.0e-4
    paraview_every: float = 0.01
    rolling_time: float = 0.03

    def __post_init__(self):
        self.validate()

    def __new__(cls, *args, **kwargs):
        # an unknown field gets the package's InputError naming it and the
        # fields, not the dataclass __init__'s bare TypeError
        names = [f.name for f in fields(cls)]
        for k in kwargs:
            if k not in names:
                raise InputError(f"DriveConfig got an unknown field {k!r} (= {kwargs[k]!r}); "
                                 f"the fields are {names}")
        if len(args) > len(names):
            raise InputError(f"DriveConfig takes at most {len(names)} positional fields, got "
                             f"{len(args)}")
        return super().__new__(cls)

    @classmethod
    def paper(cls, **kw) -> DriveConfig:
        """The paper-scale set-up (SPEC.md section 4): default 600-12 mesh,
        7 mm spacing (about 112,500 particles on 3 m x 0.35 m x 37.5 mm),
        0.3 s simulated.  ``kw``: DriveConfig fields to override."""
        names = [f.name for f in fields(cls)]
        for k in kw:
            if k not in names:
                raise InputError(f"DriveConfig.paper got an unknown field {k!r} "
                                 f"(= {kw[k]!r}); the fields are {names}")
        base = dict(resolution=1.0, spacing=0.007, width=0.35, settle_time=0.03,
                    ramp_time=0.03, steady_time=0.24, bed_length=3.0, behind=0.2,
                    active_margin=2.0, rolling_time=0.08)
        base.update(kw)
        return cls(**base)

    def validate(self) -> DriveConfig:
        """Raise InputError naming the field and the value for bad input; store
        every number as a float (tuples of floats); returns self.  Runs on
        construction and again wherever a configuration is used (a field may
        have been changed since)."""
        from .materials import ElasticMaterial
        from .tire import TIRE_600_12

        c = TIRE_600_12
        self.tread = choice("tread", self.tread, TREADS)
        self.tread_height = non_negative("tread_height", self.tread_height, "m")
        if self.tread_height >= 0.5 * c.section_height:
            raise InputError(f"tread_height {self.tread_height!r} m must stay below half the "
                             f"600-12's section height ({0.5 * c.section_height:g} m)")
        self.pressure = positive("pressure", self.pressure, "Pa")
        # resolution 1 is the default 600-12 mesh (6,480 hexes); 16 would be 1.7 million
        self.resolution = in_range("resolution", self.resolution, 1e-3, 16.0)
        # the mesh grows about as resolution^2 from ~6,500 hexes at 1 (a few kB each)
        allocation("resolution", 6500.0 * max(self.resolution, 1.0) ** 2, 8192.0,
                   f"resolution {self.resolution!r} would mesh the tire too finely")
        self.mass_scaling_dt = non_negative("mass_scaling_dt", self.mass_scaling_dt, "s")
        self.bulk_ratio = positive("bulk_ratio", self.bulk_ratio)
        self.rim_mass = non_negative("rim_mass", self.rim_mass, "kg")
        inertia = vector("rim_inertia", self.rim_inertia, 3, "kg m^2")
        if min(inertia) < 0.0:
            raise InputError(f"rim_inertia must be 3 numbers >= 0 (kg m^2), "
                             f"got {self.rim_inertia!r}")
        self.rim_inertia = inertia
        self.suspension_damping = non_negative("suspension_damping", self.suspension_damping,
                                               "N s/m")
        self.load = positive("load", self.load, "N")
        self.speed = positive("speed", self.speed, "m/s")
        self.slip_definition = choice("slip_definition", self.slip_definition,
                                      SLIP_DEFINITIONS)
        if self.slip is not None:
            s = number("slip", self.slip)
            if not math.isfinite(s):
                raise InputError(f"slip must be a finite ratio (or None: free rolling), "
                                 f"got {self.slip!r}")
            if self.slip_definition == "driving" and not (-1.0 < s < 1.0):
                raise InputError(f"slip ratio must lie in (-1, 1) under the driving "
                                 f"definition S = 1 - v/(omega R), got {self.slip!r}")
            if self.slip_definition == "sae" and s <= -1.0:
                raise InputError(f"slip ratio must exceed -1 under the SAE definition "
                                 f"(omega R - v)/v, got {self.slip!r}")
            self.slip = s
        self.radius = _radius_option(self.radius, 0.5 * c.rim_diameter, 0.5 * c.outer_diameter)
        # 0.1 mm: below it a 1 m bed holds more particles than any 2-core run can step
        self.spacing = in_range("spacing", self.spacing, 1e-4, 1.0, "m")
        self.depth = positive("depth", self.depth, "m")
        if self.depth < self.spacing:
            raise InputError(f"snow depth {self.depth!r} m is below one particle spacing "
                             f"({self.spacing!r} m)")
        self.width = positive("width", self.width, "m")
        if self.width < self.spacing:
            raise InputError(f"width {self.width!r} m is below one particle spacing "
                             f"({self.spacing!r} m)")
        instance("material", self.material, (SnowMaterial, ElasticMaterial))
        shift = number("lattice_shift", self.lattice_shift)
        if not (math.isfinite(shift) and 0.0 <= shift < 1.0):
            raise InputError(f"lattice_shift must be a fraction of a spacing in [0, 1), "
                             f"got {self.lattice_shift!r}")
        self.lattice_shift = shift
        self.behind = non_negative("behind", self.behind, "m")
        if self.ahead is not None:
            self.ahead = non_negative("ahead", self.ahead, "m")
        if self.bed_length is not None:
            self.bed_length = positive("bed_length", self.bed_length, "m")
        if self.active_margin is not None:
            self.active_margin = positive("active_margin", self.active_margin,
                                          "contact lengths")
        mu = vector("snow_tire_friction", self.snow_tire_friction, 2)
        if mu[1] > mu[0] or min(mu) < 0:
            raise InputError(f"snow_tire_friction must be (mu_s, mu_k) with 0 <= mu_k <= mu_s, "
                             f"got {self.snow_tire_friction!r}")
        self.snow_tire_friction = mu
        self.decay = non_negative("decay", self.decay, "s/m")
        self.contact_stiffness = positive("contact_stiffness", self.contact_stiffness)
        zeta = non_negative("contact_damping", self.contact_damping)
        zeta_max = _contact_damping_limit(max(self.contact_stiffness, NTS_STIFFNESS_SCALE))
        if zeta > zeta_max:
            raise InputError(f"contact_damping {self.contact_damping!r} (fraction of critical) "
                             f"exceeds {zeta_max:.3g}, the explicit damper's stability limit at "
                             f"contact_stiffness {self.contact_stiffness!r}")
        self.contact_damping = zeta
        if self.contact_depth is not None:
            self.contact_depth = positive("contact_depth", self.contact_depth, "m")
        self.hold_contact_forces = boolean("hold_contact_forces", self.hold_contact_forces)
        for name in ("settle_time", "ramp_time", "steady_time", "output_interval"):
            setattr(self, name, positive(name, getattr(self, name), "s"))
        if self.output_interval > self.steady_time:
            raise InputError(f"output_interval {self.output_interval!r} s must not exceed "
                             f"steady_time ({self.steady_time!r} s): the steady means need "
                             f"records in the steady phase")
        self.run_out_time = non_negative("run_out_time", self.run_out_time, "s")
        self.settle_speed = positive("settle_speed", self.settle_speed, "m/s")
        gap = number("gap", self.gap, "m")
        if not math.isfinite(gap):
            raise InputError(f"gap must be a finite number (m), got {self.gap!r}")
        if gap < 0.0:
            raise InputError(f"gap must be >= 0 m: the tire would start inside the snow "
                             f"(gap {self.gap!r} m)")
        self.gap = gap
        self.paraview_every = non_negative("paraview_every", self.paraview_every, "s")
        self.rolling_time = positive("rolling_time", self.rolling_time, "s")
        need = self.required_length()
        if self.bed_length is not None and self.bed_length < need - 1e-9:
            raise InputError(f"bed_length {self.bed_length!r} m is too short for the requested "
                             f"travel: it needs {need:.4g} m (behind {self.behind} m + travel "
                             f"{self.travel():.4g} m + ahead {self.ahead_length():.4g} m)")
        length = self.bed_length if self.bed_length is not None else need
        allocation("spacing", length * self.width * self.depth / self.spacing ** 3, 2048.0,
                   f"the {length:.3g} x {self.width:.3g} x {self.depth:.3g} m bed at spacing "
                   f"{self.spacing!r} m; use a coarser spacing or a smaller bed")
        return self

    def travel(self) -> float:
        """Distance (m) the rim covers: half the ramp, the steady phase and
        the stopping distance of the run-out (half its ramp-down)."""
        return self.speed * (0.5 * self.ramp_time + self.steady_time
                             + 0.5 * self.stop_time)

    @property
    def stop_time(self) -> float:
        """Time (s) over which the run-out brings the rim to rest (0: no run-out)."""
        return min(self.ramp_time, self.run_out_time)

    @property
    def steady_end(self) -> float:
        """Time (s) at which the steady phase ends (inflation excluded)."""
        return self.settle_time + self.ramp_time + self.steady_time

    def ahead_length(self) -> float:
        """Bed (m) ahead of the rim's end position: ``ahead``, or where that is
        None, AHEAD_BASE + AHEAD_PER_DEPTH x depth (0.306 m at 37.5 mm), so
        that the snow pushed ahead of the tire stays clear of the bed's front
        end (a mirror plane) through the steady phase.  At 70 mm on 0.15 m
        it reached the end, and the steady net traction read -120 +- 215 N
        against 172 +- 42 N on 0.45 m (docs/drive.md section 4, "The bed's
        front end")."""
        if self.ahead is not None:
            return self.ahead
        return AHEAD_BASE + AHEAD_PER_DEPTH * self.depth

    def required_length(self) -> float:
        """Bed length (m) the travel needs (behind + travel + ahead_length())."""
        return self.behind + self.travel() + self.ahead_length()

    @property
    def duration(self) -> float:
        """Longest simulated time of the drive (s), inflation excluded: the
        phases and the whole run-out (which may end early once settled)."""
        return self.steady_end + self.run_out_time

    def to_dict(self) -> dict:
        d = asdict(self)
        d["material"] = self.material.to_dict()
        return d


RADIUS_OPTIONS = ("rolling", "unloaded")


def _radius_option(value, lo: float, hi: float):
    """DriveConfig.radius: "rolling", "unloaded" or a length (m) in (lo, hi]: between
    the rim's radius and 1.2 x the tire's outer radius (a radius in mm, or the
    diameter, is refused)."""
    if isinstance(value, str):
        return choice("radius", value, RADIUS_OPTIONS)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"radius must be 'rolling', 'unloaded' or a positive length in m, "
                         f"got {value!r}")
    r = positive("radius", value, "m")
    if not lo < r <= 1.2 * hi:
        raise InputError(f"radius {value!r} m must lie in ({lo:g}, {1.2 * hi:g}] m: between "
                         f"the rim radius and 1.2 x the 600-12's outer radius {hi:g} m")
    return r


def _config(cfg, name: str = "cfg") -> DriveConfig:
    """A DriveConfig, validated (its fields may have changed since construction)."""
    instance(name, cfg, DriveConfig)
    return cfg.validate()


def _flag(name: str, value, allow_none: bool = False):
    if allow_none and value is None:
        return None
    return boolean(name, value)


# ---------------------------------------------------------------- the tire
def build_tire(cfg: DriveConfig):
    """The FETire of the drive's set-up (not inflated)."""
    from .tire import TIRE_600_12, FETire, build_tire_mesh, paper_tread

    cfg = _config(cfg)

    tread = paper_tread(cfg.tread, cfg.tread_height if cfg.tread != "polished" else 0.0)
    mesh = build_tire_mesh(TIRE_600_12, tread, resolution=cfg.resolution)
    with warnings.catch_warnings():      # Drucker ranges are reported in info
        warnings.simplefilter("ignore")
        return FETire(mesh, FESettings(mass_scaling_dt=cfg.mass_scaling_dt),
                      bulk_ratio=cfg.bulk_ratio, rim_mass=cfg.rim_mass,
                      rim_inertia=tuple(cfg.rim_inertia))


def _tire_key(cfg: DriveConfig, *extra) -> str:
    keys = ("tread", "tread_height", "pressure", "resolution", "mass_scaling_dt", "bulk_ratio",
            "rim_mass", "rim_inertia")
    d = {k: getattr(cfg, k) for k in keys}
    from . import __version__
    d["version"] = __version__
    d["extra"] = list(extra)
    return hashlib.sha1(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def cache_dir() -> Path:
    """Folder of cached tire states and rolling radii: $SNOWTIRE_CACHE, or
    ~/.cache/snowtire."""
    return Path(os.environ.get("SNOWTIRE_CACHE", Path.home() / ".cache" / "snowtire"))


_MEMORY: dict = {}


def _cached(key: str, suffix: str, compute, load, save):
    """compute() once per key: kept in memory and in cache_dir()/key+suffix
    (read with load(path), written with save(path, value); an unreadable or
    unwritable file is ignored)."""
    if key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"{key}{suffix}"
    if path.exists():
        try:
            _MEMORY[key] = load(path)
            return _MEMORY[key]
        except (OSError, ValueError):
            pass
    value = compute()
    _MEMORY[key] = value
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save(path, value)
    except OSError:
        pass
    return value


def inflated_positions(cfg: DriveConfig, inflation_time: float = 0.02,
                       hold_time: float = 0.01) -> np.ndarray:
    """(N, 3) node positions (m) of the drive's tire inflated to cfg.pressure on
    a fixed rim under gravity (ramp ``inflation_time``, hold ``hold_time``,
    mass damping 250 1/s), cached in memory and in ``cache_dir()``."""
    cfg = _config(cfg)
    inflation_time = positive("inflation_time", inflation_time, "s")
    hold_time = non_negative("hold_time", hold_time, "s")

    def compute():
        tire = build_tire(cfg)
        sim = Simulation(dim=3)
        sim.add_tire(tire)
        p = tire.core.params
        p.mass_damping = SETTLE_MASS_DAMPING
        tire.core.params = p
        tire.inflate(cfg.pressure, ramp_time=inflation_time)
        sim.advance(until=inflation_time + hold_time, record_every=1000)
        return np.array(tire.core.x)

    return _cached("inflated-" + _tire_key(cfg, inflation_time, hold_time), ".npy", compute,
                   np.load, np.save)


def _ready_tire(cfg: DriveConfig):
    """A tire of the set-up in its inflated shape, at rest, at full pressure.
    The load is checked against the tire's weight before the inflation runs."""
    tire = build_tire(cfg)
    _check_load(tire, cfg)
    x = inflated_positions(cfg)
    np.asarray(tire.core.x)[:] = x
    np.asarray(tire.core.v)[:] = 0.0
    tire.inflate(cfg.pressure, ramp_time=0.0)
    return tire


def lug_tip_radius(x: np.ndarray, outer) -> float:
    """Largest distance (m) of the outer nodes from the axle (y axis).
    x: (N, 3) node positions (m); outer: non-empty node indices into x."""
    x = finite_array("x", x, shape=(None, 3), unit="m")
    outer = index_array("outer", outer, size=x.shape[0])
    if outer.size == 0:
        raise InputError("outer must hold at least one node index, got an empty array")
    p = x[outer.reshape(-1)]
    return float(np.hypot(p[:, 0], p[:, 2]).max())


def _tire_weight(tire, cfg) -> float:
    m = np.asarray(tire.core.mass)
    return G * (float(m[np.isfinite(m)].sum()) + cfg.rim_mass)


def _check_load(tire, cfg) -> None:
    """The load is the ground force, tire and rim weight included: it must exceed it."""
    weight = _tire_weight(tire, cfg)
    if cfg.load < weight:
        raise InputError(f"load {cfg.load!r} N is below the weight of the tire and rim "
                         f"({weight:.1f} N): the axle would have to pull the tire up")


def _smooth(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return 0.5 * (1.0 - math.cos(math.pi * s))


def _spin(cfg: DriveConfig, v: float, radius: float) -> float:
    """Rim spin (rad/s) for forward speed v (m/s) at the configured slip."""
    s = 0.0 if cfg.slip is None else float(cfg.slip)
    if cfg.slip_definition == "driving":
        return v / (radius * (1.0 - s))
    return (1.0 + s) * v / radius


def slip_ratio(v: float, omega: float, radius: float, definition: str = "driving") -> float:
    """Slip ratio of forward speed v (m/s) and spin omega (rad/s) at radius R (m):
    driving 1 - v/(omega R) (omega nonzero), SAE (omega R - v)/v (v nonzero)."""
    choice("definition", definition, SLIP_DEFINITIONS)
    v = finite("v", v, "m/s")
    omega = finite("omega", omega, "rad/s")
    radius = positive("radius", radius, "m")
    if definition == "driving":
        if omega == 0.0:
            raise InputError(f"omega must be nonzero under the driving definition "
                             f"1 - v/(omega R), got {omega!r}")
    elif v == 0.0:
        raise InputError(f"v must be nonzero under the SAE definition (omega R - v)/v, "
                         f"got {v!r}")
    return _slip(v, omega, radius, definition)


def _slip(v, omega, radius, definition):
    if definition == "driving":
        return 1.0 - v / (omega * radius)
    return (omega * radius - v) / v


class _Rim:
    """Rim control: z free under the axle load with a dashpot; x and ry
    prescribed (ry free when free rolling)."""

    def __init__(self, tire, cfg: DriveConfig):
        self.c, self.cfg = tire.core, cfg
        self.weight = _tire_weight(tire, cfg)
        self.axle_load = cfg.load - self.weight
        if self.axle_load < 0:
            raise InputError(f"load {cfg.load} N is below the weight of the tire and rim "
                             f"({self.weight:.1f} N)")
        pr = list(self.c.rigid_prescribed)
        pr[2] = 0
        self.c.rigid_prescribed = pr
        damp = [0.0] * 6
        damp[2] = cfg.suspension_damping
        self.c.rigid_damping = damp

    def settle(self, fz: float, speed: float) -> None:
        """Force-controlled descent at rest: the rim moves down at
        ``speed`` (1 - fz / load) (m/s), fz the vertical contact force (N), so
        it slows as the ground takes the load."""
        pr = list(self.c.rigid_prescribed)
        pr[2], pr[4] = 1, 1
        self.c.rigid_prescribed = pr
        vel = list(self.c.rigid_velocity)
        vel[0] = vel[4] = 0.0
        vel[2] = -speed * max(0.0, 1.0 - fz / self.cfg.load)
        self.c.rigid_velocity = vel

    def release(self) -> None:
        """Free the vertical motion (from rest) under the axle load."""
        pr = list(self.c.rigid_prescribed)
        pr[2] = 0
        self.c.rigid_prescribed = pr
        vel = list(self.c.rigid_velocity)
        vel[2] = 0.0
        self.c.rigid_velocity = vel

    def set(self, v: float, omega: float | None, load_fraction: float) -> None:
        vel = list(self.c.rigid_velocity)
        vel[0] = v
        pr = list(self.c.rigid_prescribed)
        if omega is None:
            pr[4] = 0
        else:
            pr[4] = 1
            vel[4] = omega
        self.c.rigid_prescribed = pr
        self.c.rigid_velocity = vel
        load = [0.0] * 6
        # the axle load, plus the weight of the rim's own mass (gravity acts on
        # the tire's nodes inside the C++ body, not on the rim's extra mass)
        load[2] = -(load_fraction * self.axle_load + G * self.cfg.rim_mass)
        self.c.rigid_load = load


# ------------------------------------------------------- rolling radius
#: the zero-torque sweep of the rolling radius: the sweep's half-range in
#: radius (-) about the first estimate, and the start of each leg left out
#: of the fit (s)
ROLLING_SWEEP_RANGE = 0.03
ROLLING_SWEEP_SKIP = 0.005
#: the shortest sweep leg (s): legs of 40-100 ms agree within 0.3 % at the
#: reduced set-up, legs of 20 and 30 ms gave 299.1 and 281.2 mm (the torque's
#: lag and the tread ring's ringing no longer average out)
ROLLING_MIN_LEG = 0.04
#: the band (Hz) searched for the tire's torsional mode in the sweep's torque
#: (measured 97 Hz at resolution 0.5, 85 Hz at resolution 1)
ROLLING_MODE_BAND = (40.0, 250.0)


def fit_zero_torque_sweep(time, omega, sign, torque, omega_guess, period,
                          band=ROLLING_MODE_BAND) -> dict:
    """The zero-torque spin of a rolling-radius sweep (``rolling_radius``).

    Fits the rim torque by least squares as
    T = a + b (omega - omega_guess) + c sign + [p_l cos(2 pi f t) +
    q_l sin(2 pi f t)] on each leg l: a line in the spin, the torque's lag
    behind the sweep (c, opposite on the two legs), and the tire's undamped
    torsional mode, a sinusoid of its own amplitude and phase on each leg
    (the sweep's turn excites it anew).  f is the frequency in ``band`` (Hz,
    0.5 Hz steps) that leaves the least residual.  The spin of zero mean
    torque is omega_guess - a / b.

    Args:
        time: (K,) sample times (s).
        omega: (K,) the prescribed spin (rad/s).
        sign: (K,) the sign of d omega / dt: -1 on the falling leg, +1 on
            the rising one.
        torque: (K,) interval-mean rim torque (N m).
        omega_guess: the spin the line is centred on (rad/s).
        period: the lug passage (s): the jackknife deletes one whole lug
            passage of one leg at a time.
        band: (low, high) Hz searched for the mode; None: no mode term.
    Returns:
        {"omega" (rad/s), "omega_se" (rad/s, delete-one-block jackknife),
        "slope" (b, N m s/rad), "lag" (c, N m), "mode_frequency" (Hz; NaN
        without a mode), "residual_rms" (N m), "blocks" (-)}.
    Raises InputError for arrays of different shapes, fewer than 8 samples,
    non-finite values, or a sign other than -1 / +1 with both legs present.
    """
    t = finite_array("time", time, shape=(None,), unit="s")
    n_s = t.size
    w = finite_array("omega", omega, shape=(n_s,), unit="rad/s")
    sgn = finite_array("sign", sign, shape=(n_s,))
    T = finite_array("torque", torque, shape=(n_s,), unit="N m")
    if n_s < 8:
        raise InputError(f"time must hold at least 8 samples, got {n_s}")
    if not (np.all(np.abs(sgn) == 1.0) and np.any(sgn < 0) and np.any(sgn > 0)):
        raise InputError("sign must be -1 on the falling and +1 on the rising leg, with both "
                         f"legs present, got the values {np.unique(sgn)}")
    omega_guess = positive("omega_guess", omega_guess, "rad/s")
    period = positive("period", period, "s")
    legs = (sgn < 0, sgn > 0)

    def design(f):
        cols = [np.ones_like(w), w - omega_guess, sgn]
        if f is not None:
            for m in legs:
                cols += [np.where(m, np.cos(2.0 * np.pi * f * t), 0.0),
                         np.where(m, np.sin(2.0 * np.pi * f * t), 0.0)]
        return np.column_stack(cols)

    def solve(A, m=slice(None)):
        x, *_ = np.linalg.lstsq(A[m], T[m], rcond=None)
        return x, float(np.sqrt(np.mean((T[m] - A[m] @ x) ** 2)))

    def zero(x):
        return omega_guess - x[0] / x[1] if x[1] != 0.0 else math.nan

    f_best = None
    if band is not None:
        if not isinstance(band, (tuple, list)) or len(band) != 2:
            raise InputError(f"band must be (low, high) in Hz or None, got {band!r}")
        lo, hi = (positive("band", v, "Hz") for v in band)
        if not hi > lo:
            raise InputError(f"band must rise, got {band!r} Hz")
        rms = {float(f): solve(design(f))[1] for f in np.arange(lo, hi + 1e-9, 0.5)}
        f_best = min(rms, key=rms.get)
    A = design(f_best)
    x, res = solve(A)
    # jackknife blocks: whole lug passages counted from each leg's start
    t0 = np.where(legs[0], t[legs[0]].min(), t[legs[1]].min())
    block = np.floor((t - t0) / period).astype(int) * 2 + (sgn > 0)
    ids = np.unique(block)
    drop = np.array([zero(solve(A, block != k)[0]) for k in ids])
    n = len(ids)
    se = float(np.sqrt((n - 1) / n * np.sum((drop - drop.mean()) ** 2))) if n > 1 else math.nan
    return {"omega": float(zero(x)), "omega_se": se, "slope": float(x[1]), "lag": float(x[2]),
            "mode_frequency": math.nan if f_best is None else f_best,
            "residual_rms": res, "blocks": n}


def rolling_radius(cfg: DriveConfig, *, settle_time: float = 0.02, ramp_time: float = 0.01,
                   roll_time: float = 0.03) -> dict:
    """Effective rolling radius R = v / omega_0 (m) of the tire on bare rigid
    pavement at cfg's load, pressure and speed (tire-road friction 0.8 / 0.5,
    paper section 4.1): omega_0 is the spin at which the mean rim torque is
    zero (free rolling in the mean).

    The spin is prescribed, not left free: a free rim rattles against the
    tire's torsional stiffness (no damping in the rubber), with the spin
    swinging by +-40 % every few ms, so a mean over a short window is off by
    up to 6 % in R (docs/drive.md section 1).  After the ramp at the classic
    estimate R_g (loaded radius + a third of the deflection), the spin
    sweeps linearly from v / (R_g (1 - r)) to v / (R_g (1 + r)) and back,
    r = ROLLING_SWEEP_RANGE, each leg over 2 ``roll_time`` (s; at least
    ROLLING_MIN_LEG), and the rim
    torque (interval means over CONTROL_INTERVAL) is fitted by least squares
    as T = a + b omega + c sign(d omega/dt) (c: the lag of the torque behind
    the sweep, opposite on the two legs), the first ROLLING_SWEEP_SKIP of
    each leg left out.  omega_0 = -a / b.  The fit also carries the tire's
    torsional mode (the tread ring ringing against the prescribed rim spin,
    about 97 Hz at resolution 0.5 and 85 Hz at 1, undamped), a sinusoid of
    its own amplitude and phase on each leg at the frequency that fits best:
    it holds about 4/5 of the torque's variance, and without it the radius
    scatters by 2-8 mm (``fit_zero_torque_sweep``; docs/drive.md section 1).

    Cached in memory and in ``cache_dir()``.  Returns {"radius",
    "unloaded_radius", "loaded_radius" (axle height above the road at speed),
    "omega" (rad/s), "radius_se" (m, jackknife over lug passages),
    "torque_slope" (b, N m s/rad), "torque_lag" (c, N m),
    "torque_mode_frequency" (Hz), "torque_residual_rms" (N m), "wall_time"
    (s)} (SI).  Raises
    RuntimeError where the torque does not fall with the spin's radius or
    the radius lies outside the loaded-to-unloaded radius."""
    cfg = _config(cfg)
    settle_time = positive("settle_time", settle_time, "s")
    ramp_time = positive("ramp_time", ramp_time, "s")
    roll_time = positive("roll_time", roll_time, "s")
    key = "rolling-" + _tire_key(cfg, cfg.load, cfg.speed, settle_time, ramp_time, roll_time,
                                 "zero-torque sweep with the torsional mode",
                                 ROLLING_SWEEP_RANGE, ROLLING_SWEEP_SKIP, ROLLING_MIN_LEG,
                                 ROLLING_MODE_BAND)
    return _cached(key, ".json",
                   lambda: _free_rolling(cfg, settle_time, ramp_time, roll_time),
                   lambda path: json.loads(path.read_text()),
                   lambda path, v: path.write_text(json.dumps(v)))


def _free_rolling(cfg: DriveConfig, settle_time: float, ramp_time: float,
                  roll_time: float) -> dict:
    """The zero-torque sweep of ``rolling_radius`` (uncached)."""
    t_wall = _time.perf_counter()
    tire = _ready_tire(cfg)
    outer = tire.mesh.node_sets["outer"]
    x = np.asarray(tire.core.x)
    r_free = lug_tip_radius(x, outer)
    z_road = float(x[outer, 2].min()) - cfg.gap
    c = tire.core
    leg = max(2.0 * roll_time, ROLLING_MIN_LEG)
    sim = Simulation(dim=3)
    sim.add_tire(tire)
    length = cfg.speed * (0.5 * ramp_time + 2.5 * leg) + 0.6   # half a leg up, two legs
    sim.add_pavement((-0.3, -0.2, z_road - 0.05), (length, 0.2, z_road), segment_size=0.02)
    sim.add_contact("tire", "pavement", name="tire_pavement")
    rim = _Rim(tire, cfg)
    p = c.params
    p.mass_damping = SETTLE_MASS_DAMPING
    c.params = p
    samples = []     # (time s, spin rad/s, its rate sign, mean torque N m) per control interval

    def run(until, spin, record=None):
        while sim.time < until - 1e-12:
            t = sim.time
            w = spin(t)
            rim.set(speed(t), w, load(t))
            i0, e0 = float(c.rigid_reaction_impulse[4]), float(c.rigid_elapsed)
            sim.advance(until=min(t + CONTROL_INTERVAL, until), record_every=10**9)
            if record is not None and t >= record[0]:
                de = float(c.rigid_elapsed) - e0
                if de > 0:
                    samples.append((t, w, record[1],
                                    (float(c.rigid_reaction_impulse[4]) - i0) / de))

    def load(t):
        return _smooth(t / (0.6 * settle_time)) if t < settle_time else 1.0

    def speed(t):
        return cfg.speed * _smooth((t - settle_time) / ramp_time) if t >= settle_time else 0.0

    run(settle_time, lambda t: 0.0)
    p.mass_damping = 0.0
    c.params = p
    loaded = float(c.rigid_center[2]) - z_road
    guess = loaded + (r_free - loaded) / 3.0     # the classic estimate
    run(settle_time + ramp_time, lambda t: speed(t) / guess)   # speed and spin ramp together
    w_hi = cfg.speed / (guess * (1.0 - ROLLING_SWEEP_RANGE))
    w_lo = cfg.speed / (guess * (1.0 + ROLLING_SWEEP_RANGE))
    w_g = cfg.speed / guess
    t0 = sim.time                                 # from the estimate up to w_hi
    run(t0 + 0.5 * leg, lambda t: w_g + (w_hi - w_g) * (t - t0) / (0.5 * leg))
    t1 = sim.time                                 # down to w_lo, then back up
    run(t1 + leg, lambda t: w_hi + (w_lo - w_hi) * (t - t1) / leg,
        record=(t1 + ROLLING_SWEEP_SKIP, -1.0))
    t2 = sim.time
    run(t2 + leg, lambda t: w_lo + (w_hi - w_lo) * (t - t2) / leg,
        record=(t2 + ROLLING_SWEEP_SKIP, 1.0))
    ts, w, sgn, torque = (np.array(v) for v in zip(*samples))
    fit = fit_zero_torque_sweep(ts, w, sgn, torque, w_g, _lug_period(w_g))
    b, rms = fit["slope"], fit["residual_rms"]
    loaded = float(c.rigid_center[2]) - z_road       # at speed
    if not b > 0.0:
        raise RuntimeError(f"the rim torque does not rise with the spin in the rolling-radius "
                           f"sweep (slope {b:.4g} N m s/rad, residual {rms:.4g} N m)")
    omega = fit["omega"]
    radius = cfg.speed / omega
    # the effective rolling radius of a pneumatic tire lies between its loaded
    # and unloaded radius (1 % above, for growth at speed)
    if not loaded <= radius <= 1.01 * r_free:
        raise RuntimeError(f"the rolling radius {radius:.5g} m lies outside the loaded "
                           f"{loaded:.5g} m to unloaded {r_free:.5g} m radius (the sweep "
                           f"covered {guess * (1 - ROLLING_SWEEP_RANGE):.5g}-"
                           f"{guess * (1 + ROLLING_SWEEP_RANGE):.5g} m)")
    return {"radius": radius, "unloaded_radius": r_free, "loaded_radius": loaded,
            "omega": omega, "radius_se": radius * fit["omega_se"] / omega,
            "torque_slope": b, "torque_lag": fit["lag"],
            "torque_mode_frequency": fit["mode_frequency"], "torque_residual_rms": rms,
            "wall_time": _time.perf_counter() - t_wall}


# ------------------------------------------------------------ the result
#: units of the drive series
SERIES_UNITS = {
    "time": "s", "net_traction": "N", "gross_traction": "N", "motion_resistance": "N",
    "vertical_force": "N", "rim_torque": "N m", "rim_reaction_x": "N", "rim_reaction_z": "N",
    "adhesion": "-", "gross_adhesion": "-", "contact_area": "m^2", "sinkage": "m",
    "rim_z": "m", "speed": "m/s", "spin": "rad/s", "slip": "-",
    "snow_force_x": "N", "snow_force_z": "N", "pavement_force_x": "N", "pavement_force_z": "N",
    "snow_contact_area": "m^2", "pavement_contact_area": "m^2",
    "tire_kinetic_energy": "J", "tire_internal_energy": "J", "tire_hourglass_energy": "J",
    "tire_external_work": "J", "snow_kinetic_energy": "J", "snow_elastic_energy": "J",
    "snow_plastic_dissipation": "J", "snow_viscous_dissipation": "J", "snow_gravity_work": "J",
    "contact_friction_dissipation": "J", "contact_damping_dissipation": "J",
    "contact_stored_energy": "J", "snow_frozen_kinetic": "J", "snow_frozen_boundary_work": "J",
    "frozen_particles": "-", "external_work": "J", "energy_total": "J",
    "energy_residual": "J", "snow_max_speed": "m/s", "front_end_speed": "m/s",
    "tire_contact_work": "J",
    "rim_power": "W", "drawbar_power": "W", "contact_power": "W",
    "friction_power": "W", "contact_damping_power": "W", "plastic_power": "W",
    "viscous_power": "W",
}
#: interval-mean powers (W) from the rates of cumulative energies (J):
#: name -> (energy series, sign).  contact_power: the power the tire gives
#: the contacts (snow and pavement), minus the rate of the contacts' work on it
POWER_RATES = {"contact_power": ("tire_contact_work", -1.0),
               "friction_power": ("contact_friction_dissipation", 1.0),
               "contact_damping_power": ("contact_damping_dissipation", 1.0),
               "plastic_power": ("snow_plastic_dissipation", 1.0),
               "viscous_power": ("snow_viscous_dissipation", 1.0)}
#: the series _power_series derives after the run (not recorded per row)
POWER_SERIES = ("rim_power", "drawbar_power", *POWER_RATES)
#: series averaged in the steady window
STEADY = ("net_traction", "gross_traction", "motion_resistance", "vertical_force",
          "rim_torque", "adhesion", "gross_adhesion", "contact_area", "sinkage",
          "rim_reaction_x", "rim_reaction_z", "pavement_force_z", "spin",
          "rim_power", "drawbar_power", "contact_power",
          "friction_power", "contact_damping_power", "plastic_power", "viscous_power")
#: steady figures that are not the mean of one series: tractive_efficiency =
#: drawbar power / rim power, the ratio of the two steady means (stats.ratio_means;
#: (net / gross)(1 - S_R) under the driving slip)
STEADY_RATIOS = {"tractive_efficiency": ("drawbar_power", "rim_power")}
#: units of every steady figure
STEADY_UNITS = {**SERIES_UNITS, "tractive_efficiency": "-"}


@dataclass
class DriveResult:
    """Record of a drive.  series: (K,) arrays per output interval (interval
    means of forces, torque and area; point values at the interval's end for
    positions, speeds and energies), units in SERIES_UNITS.  steady: SteadyMean
    per STEADY series over the steady window (batch-means SE over whole lug
    passages).  rut: the rut profile along the track centre after the tire
    passed (x m, surface height m, rut depth m, displacement along x m).
    info: scalars (radius, weight, steps and step per body, time split,
    wall time, ...).  config: the DriveConfig as a dict.

    plastic_map: where the snow's plastic work goes, in the tire's frame,
    over the output intervals wholly inside the steady window ("window", s):
    each particle's plastic-work increment, binned at its position relative
    to the rim centre at the interval's end (PLASTIC_MAP_BINS), as a mean
    power per bin (W).  (array, unit) entries: "along_height" (n_along,
    n_height) W, along the track (+ forward of the axle) by height above the
    pavement; "along_across" (n_along, n_across) W, along by across the
    track; and their bin edges "along_edges", "height_edges", "across_edges"
    (m).  Scalars: "total_power_W" (the map plus "outside_power_W", the work
    of particles outside its bins; equal to "series_plastic_power_W", the
    window mean of series["plastic_power"], to round-off) and "shares" of
    the total: "ahead_of_axle", "behind_axle", "basal_layer" (within one
    particle spacing of the pavement), "under_tread" (|y| below half the
    tread width) and "outside_bins".  Empty when the drive has no steady
    window."""

    series: dict
    steady: dict
    rut: dict
    info: dict
    config: dict
    sim_config: dict = field(default_factory=dict)
    plastic_map: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("series", "steady", "rut", "info", "config", "sim_config", "plastic_map"):
            instance(name, getattr(self, name), dict, "dict")
        n = None
        for k, v in self.series.items():
            if k not in SERIES_UNITS:
                raise InputError(f"series has an unknown name {k!r}; the names are "
                                 f"{list(SERIES_UNITS)}")
            a = np.asarray(v) if not isinstance(v, (str, bytes)) else None
            if a is None or a.ndim != 1 or a.dtype.kind not in "iuf":
                raise InputError(f"series[{k!r}] must be a 1-D array of numbers, "
                                 f"got {_short(v)}")
            if n is not None and a.size != n:
                raise InputError(f"series[{k!r}] has {a.size} entries, the others {n}")
            n = a.size
        for k, m in self.steady.items():
            if k not in STEADY_UNITS:
                raise InputError(f"steady has an unknown name {k!r}; the names are "
                                 f"{list(STEADY) + list(STEADY_RATIOS)}")
            instance(f"steady[{k!r}]", m, SteadyMean)
        prof = self.rut.get("profile", {})
        instance("rut['profile']", prof, dict, "dict")
        for k, v in prof.items():
            if not (isinstance(v, tuple) and len(v) == 2 and isinstance(v[1], str)):
                raise InputError(f"rut['profile'][{k!r}] must be (array, unit), got {_short(v)}")

    def summary(self) -> dict:
        """Headline figures (SI): steady means and SEs, rut depth, radius."""
        out = {}
        for k, m in self.steady.items():
            out[k] = m.mean
            out[f"{k}_se"] = m.se
        out["rut_depth"] = self.rut.get("mean_depth", math.nan)
        out["rut_depth_se"] = self.rut.get("mean_depth_se", math.nan)
        out["effective_radius"] = self.info["radius"]
        return out

    def save(self, path) -> Path:
        """HDF5 in the one results format: /history/<series> (attr ``unit``),
        /rut/<field> (attr ``unit``), /plastic_map/<array> (attr ``unit``; its
        scalars as JSON attrs of the group), root attrs ``config`` (JSON: the drive's
        configuration, the simulation's, info and the steady means) and
        ``units_note``.  ``snowtire.read_history`` reads it.  path: a .h5 or
        .hdf5 file."""
        import h5py

        path = Path(_h5_path("path", path))
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        cfg = {"drive": self.config, "simulation": self.sim_config, "info": self.info,
               "steady": {k: m.to_dict() for k, m in self.steady.items()},
               "rut": {k: v for k, v in self.rut.items() if k != "profile"},
               "rut_units": {k: RUT_UNITS.get(k, "-") for k in self.rut if k != "profile"},
               "steady_units": {k: STEADY_UNITS[k] for k in self.steady}}
        with h5py.File(tmp, "w") as f:
            f.attrs["config"] = json.dumps(cfg, default=_json_default)
            f.attrs["units_note"] = "SI units; forces on the tire, x along the track, z up"
            g = f.create_group("history")
            for k, v in self.series.items():
                g.create_dataset(k, data=np.asarray(v, dtype=float)).attrs["unit"] = SERIES_UNITS[k]
            r = f.create_group("rut")
            for k, (v, unit) in self.rut.get("profile", {}).items():
                r.create_dataset(k, data=np.asarray(v, dtype=float)).attrs["unit"] = unit
            pm = f.create_group("plastic_map")
            for k, v in self.plastic_map.items():
                if isinstance(v, tuple) and len(v) == 2 and isinstance(v[1], str):
                    pm.create_dataset(k, data=np.asarray(v[0], dtype=float)).attrs["unit"] = v[1]
                else:
                    pm.attrs[k] = json.dumps(v, default=_json_default)
        os.replace(tmp, path)
        return path


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def _h5_path(name: str, path) -> str:
    p = path_like(name, path)
    if Path(p).suffix.lower() not in (".h5", ".hdf5"):
        raise InputError(f"{name} must name an HDF5 file (.h5 or .hdf5), got {p!r}")
    return p


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, SteadyMean):
        return o.to_dict()
    return str(o)


# --------------------------------------------------------------- the drive
def build_drive(cfg: DriveConfig):
    """The drive's Simulation and parts: (sim, tire, rim, geometry dict)."""
    from .sph import road_bed

    cfg = _config(cfg)
    tire = _ready_tire(cfg)
    outer = tire.mesh.node_sets["outer"]
    x = np.asarray(tire.core.x)
    z_low = float(x[outer, 2].min())
    z_top = z_low - cfg.gap
    z_bottom = z_top - cfg.depth
    length = cfg.bed_length if cfg.bed_length is not None else cfg.required_length()
    x0 = -cfg.behind
    bed = road_bed(cfg.material, length, cfg.width, cfg.depth, cfg.spacing,
                   origin=(x0, 0.0, z_bottom), gravity=G, lattice_shift=cfg.lattice_shift)
    sim = Simulation(bed)
    sim.add_tire(tire)
    half = 0.5 * cfg.width
    # the lattice shift moves the bed box along x (sph.road_bed)
    x0, x1 = float(bed.parts[0].lower[0]), float(bed.parts[0].upper[0])
    length = x1 - x0
    sim.add_pavement((x0 - 0.05, -half - 0.05, z_bottom - 0.05),
                     (x0 + length + 0.05, half + 0.05, z_bottom), segment_size=0.05)
    # side and end boundaries: symmetry planes (frictionless mirror walls)
    sim.add_symmetry_plane((0.0, -half, 0.0), (0.0, 1.0, 0.0), name="side_ymin")
    sim.add_symmetry_plane((0.0, half, 0.0), (0.0, -1.0, 0.0), name="side_ymax")
    sim.add_symmetry_plane((x0, 0.0, 0.0), (1.0, 0.0, 0.0), name="end_xmin")
    sim.add_symmetry_plane((x0 + length, 0.0, 0.0), (-1.0, 0.0, 0.0), name="end_xmax")
    mu_s, mu_k = cfg.snow_tire_friction
    # the deepest penetration treated as contact: one spacing (twice the
    # particles' contact thickness; measured overlaps stay below 2.1 mm at
    # 10 mm), not the default half segment (up to 37 mm on the coarse
    # sidewall), which made 2-3x more particles candidates of the search
    depth = cfg.contact_depth if cfg.contact_depth is not None else cfg.spacing
    sim.add_contact("snow", "tire", name="snow_tire", friction=mu_s, friction_kinetic=mu_k,
                    decay=cfg.decay, stiffness_scale=cfg.contact_stiffness, depth=depth,
                    check_overlap=False, hold_forces=cfg.hold_contact_forces,
                    damping_ratio=cfg.contact_damping)
    sim.add_contact("snow", "pavement", name="snow_pavement", check_overlap=False,
                    damping_ratio=cfg.contact_damping)
    sim.add_contact("tire", "pavement", name="tire_pavement", check_overlap=False)
    # the tire must start clear of the snow (the gap is >= 0 by validation;
    # this catches a bed built over the tire by other means)
    snow_top = float(np.asarray(sim.snow.positions)[:, 2].max())
    if snow_top > z_low:
        raise InputError(f"the tire starts inside the snow: lug tips at z = {z_low:.4g} m, "
                         f"snow particles up to z = {snow_top:.4g} m")
    rim = _Rim(tire, cfg)
    sim._snow_x0 = np.array(sim.snow.by_id("positions"))   # build order, for the rut
    for c in sim.contacts.values():
        c.core.moment_center = [0.0, 0.0, 0.0]
    geo = {"z_low": z_low, "z_top": z_top, "z_bottom": z_bottom, "x0": x0, "length": length,
           "rim_z0": float(tire.core.rigid_center[2]),
           "unloaded_radius": lug_tip_radius(x, outer)}
    return sim, tire, rim, geo


class _Progress:
    def __init__(self, total: float, quiet: bool, stream=sys.stderr):
        self.total, self.quiet, self.stream = total, quiet, stream
        self.last = -1
        self.t0 = _time.perf_counter()

    def update(self, t: float, note: str = "") -> None:
        if self.quiet:
            return
        pct = int(100 * min(t / self.total, 1.0))
        if pct == self.last:
            return
        self.last = pct
        n = pct // 4
        el = _time.perf_counter() - self.t0
        self.stream.write(f"\r[{'#' * n}{'.' * (25 - n)}] {pct:3d}%  t = {t * 1e3:6.1f} ms  "
                          f"{el:6.1f} s  {note}")
        self.stream.flush()
        if pct >= 100:
            self.stream.write("\n")


def run_drive(cfg: DriveConfig | None = None, *, out: Path | str | None = None,
              quiet: bool = True, progress: bool | None = None) -> DriveResult:
    """Run a drive; returns a DriveResult (and writes ``out``/drive.h5 and the
    ParaView series ``out``/paraview/{snow,tire}.pvd when ``out`` is given).

    Args:
        cfg: DriveConfig (default: the reduced drive).
        out: output folder, or None for no files.
        quiet: no printed lines; progress: show a progress bar on stderr
            (default: not quiet).
    """
    cfg = DriveConfig() if cfg is None else _config(cfg)
    if out is not None:
        out = path_like("out", out)
    quiet = _flag("quiet", quiet)
    progress = _flag("progress", progress, allow_none=True)
    t_wall = _time.perf_counter()
    if cfg.radius == "rolling":
        rr = rolling_radius(cfg, roll_time=cfg.rolling_time)
        radius = rr["radius"]
    else:
        rr = None
    sim, tire, rim, geo = build_drive(cfg)
    if cfg.radius == "unloaded":
        radius = geo["unloaded_radius"]
    elif rr is None:
        radius = float(cfg.radius)
    t_setup = _time.perf_counter() - t_wall
    contacts = sim.contacts
    writers = []
    if out is not None:
        from .io import MeshSeriesWriter, ParticleSeriesWriter
        out = Path(out)
        if cfg.paraview_every > 0:
            writers = [ParticleSeriesWriter(out / "paraview", prefix="snow"),
                       MeshSeriesWriter(out / "paraview", sim.bodies["tire"], prefix="tire")]
    prog = _Progress(cfg.duration, quiet if progress is None else not progress)
    c = tire.core
    # settle: force-controlled descent, then the rim is released (free z
    # under the axle load) for the last SETTLE_HOLD of the settle phase
    t_release = cfg.settle_time * (1.0 - SETTLE_HOLD)
    omega_full = _spin(cfg, cfg.speed, radius)
    t_ramp0 = cfg.settle_time
    t_steady0 = cfg.settle_time + cfg.ramp_time
    t_stop0 = cfg.steady_end
    t_end = cfg.duration
    rows: list[dict] = []

    def integrals():
        d = {"t": sim.time, "rim_t": c.rigid_elapsed,
             "rim_react": np.array(c.rigid_reaction_impulse)}
        for name, h in contacts.items():
            d[name] = (h.core.elapsed, np.array(h.core.impulse), h.core.area_time)
        return d

    prev = integrals()
    marks0 = {"time": sim.time, **_energy_marks(sim, tire)}
    pmap = _PlasticMap(cfg, geo, sim, t_stop0)
    next_out = cfg.output_interval
    next_pv = 0.0
    t_out_wall = 0.0
    fz_now = 0.0
    released = False
    window = None
    n_frozen_max = 0
    run_out = {"time_s": 0.0, "settled": None, "moving_fraction_steady": None}
    next_check = t_stop0 + RUN_OUT_CHECK_INTERVAL
    while sim.time < t_end - 1e-12:
        t = sim.time
        if cfg.active_margin is not None:
            w = _active_window(cfg, float(c.rigid_center[0]), geo["unloaded_radius"])
            if w != window:
                window = w
                n_frozen_max = max(n_frozen_max, sim.snow.set_active_window(*w)[0])
        if t < t_release:
            rim.settle(fz_now, cfg.settle_speed)
        else:
            if not released:
                rim.release()
                released = True
            s = _smooth((t - t_ramp0) / cfg.ramp_time) if t >= t_ramp0 else 0.0
            if t >= t_stop0 - 1e-12:     # run-out: ramp down, then hold at rest
                s = 1.0 - _smooth((t - t_stop0) / cfg.stop_time) if cfg.stop_time > 0 else 0.0
            free = cfg.slip is None and t >= t_steady0
            rim.set(cfg.speed * s, None if free else omega_full * s, 1.0)
        before = integrals()
        sim.advance(until=min(t + CONTROL_INTERVAL, t_end), record_every=10**9)
        fz_now = _tire_contact_force(before, integrals())[0][2]
        if sim.time >= next_out - 1e-12 or sim.time >= t_end - 1e-12:
            t0w = _time.perf_counter()
            cur = integrals()
            rows.append(_row(cfg, sim, tire, geo, radius, prev, cur))
            pmap.add(prev["t"], cur["t"], c.rigid_center)
            prev = cur
            next_out += cfg.output_interval
            t_out_wall += _time.perf_counter() - t0w
            r = rows[-1]
            prog.update(sim.time, f"Fx {r['net_traction']:8.1f} N  Fz {r['vertical_force']:7.1f} N"
                                  f"  sinkage {1e3 * r['sinkage']:5.1f} mm")
        if writers and sim.time >= next_pv - 1e-12:
            t0w = _time.perf_counter()
            for w in writers:
                w.write(sim)
            next_pv += cfg.paraview_every
            t_out_wall += _time.perf_counter() - t0w
        if cfg.run_out_time > 0 and sim.time >= next_check - 1e-12:
            next_check += RUN_OUT_CHECK_INTERVAL
            moving = rut_profile(sim, tire, cfg, geo).get("moving_fraction_steady", math.nan)
            run_out.update(time_s=sim.time - t_stop0, moving_fraction_steady=moving,
                           settled=bool(moving < RUT_SETTLED_FRACTION))
            # settled, and the rim at rest (the last control chunk began
            # after the ramp-down)
            if run_out["settled"] and (sim.time - CONTROL_INTERVAL
                                       >= t_stop0 + cfg.stop_time - 1e-12):
                if rows[-1]["time"] < sim.time - 1e-12:     # close the last interval
                    cur = integrals()
                    rows.append(_row(cfg, sim, tire, geo, radius, prev, cur))
                    prev = cur
                break
    prog.update(prog.total)
    for r in rows:   # balance since the drive's start (the tire starts inflated)
        r["energy_residual"] = ((r["energy_total"] - rows[0]["energy_total"])
                                - (r["external_work"] - rows[0]["external_work"]))
    series = {k: np.array([r[k] for r in rows]) for k in SERIES_UNITS if k not in POWER_SERIES}
    series.update(_power_series(series, marks0))
    steady = _steady(cfg, series, radius, t_steady0, t_stop0)
    rut = rut_profile(sim, tire, cfg, geo, pitch=_ground_pitch(cfg, series, t_steady0, t_stop0))
    plastic_map = pmap.result(steady["net_traction"].window, series,
                              tire.mesh.construction.tread_width)
    info = _info(cfg, sim, tire, geo, radius, rr, t_wall, t_setup, t_out_wall, steady)
    info["run_out"] = {**run_out, "run_out_time_s": cfg.run_out_time,
                       "stop_time_s": cfg.stop_time,
                       "settled_fraction_threshold": RUT_SETTLED_FRACTION,
                       "rest_speed_m_s": RUT_REST_SPEED}
    info["active_domain"] = {
        "margin_contact_lengths": cfg.active_margin,
        "contact_length_estimate_m": _contact_length(cfg, geo["unloaded_radius"]),
        "frozen_particles_max": int(n_frozen_max), "frozen_particles_end": sim.snow.n_frozen,
        "window_end_m": list(window) if window is not None else None}
    vmax = series["snow_max_speed"]
    k = int(np.argmax(vmax)) if len(vmax) else 0
    c_snow = cfg.material.p_wave_speed()
    info["fastest_particle"] = {"speed_m_s": float(vmax[k]) if len(vmax) else 0.0,
                                "time_s": float(series["time"][k]) if len(vmax) else 0.0,
                                "snow_wave_speed_m_s": c_snow}
    if len(vmax) and vmax[k] > JET_WARNING_FRACTION * c_snow:
        warnings.warn(f"a snow particle moved at {vmax[k]:.3g} m/s at t = "
                      f"{series['time'][k]:.4g} s, {vmax[k] / c_snow:.2f} x the snow's wave "
                      f"speed {c_snow:.3g} m/s: a numerical jet (a particle squeezed between "
                      f"penalty contacts); the steady figures may be affected "
                      f"(series['snow_max_speed'])", stacklevel=2)
    _check_front_end(cfg, series, t_steady0, t_stop0, info)
    w_ext = series["external_work"] - series["external_work"][0]
    scale = float(np.max(np.abs(w_ext))) if len(w_ext) else 0.0
    info["energy_balance"] = {
        "external_work_J": float(w_ext[-1]) if len(w_ext) else 0.0,
        "residual_J": float(series["energy_residual"][-1]) if len(w_ext) else 0.0,
        "residual_over_external_work": (float(np.max(np.abs(series["energy_residual"]))) / scale
                                        if scale > 0 else float("nan")),
        "friction_dissipation_J": float(series["contact_friction_dissipation"][-1]
                                        - series["contact_friction_dissipation"][0]),
    }
    res = DriveResult(series, steady, rut, info, cfg.to_dict(), sim.config(), plastic_map)
    if out is not None:
        res.save(Path(out) / "drive.h5")
    return res


def _energy_marks(sim, tire, e_s=None) -> dict:
    """The cumulative energies (J) of POWER_RATES at this instant (e_s: the
    snow's energies() when the caller has them)."""
    e_s = sim.snow.energies() if e_s is None else e_s
    out = {"tire_contact_work": tire.core.contact_work(),
           "snow_plastic_dissipation": e_s["plastic"], "snow_viscous_dissipation": e_s["viscous"],
           "contact_friction_dissipation": 0.0, "contact_damping_dissipation": 0.0}
    for h in sim.contacts.values():
        out["contact_friction_dissipation"] += h.core.energy.friction_dissipation
        out["contact_damping_dissipation"] += h.core.energy.damping_dissipation
    return out


def _power_series(series, marks0) -> dict:
    """The power series (W, interval means; SERIES_UNITS) of a drive's series:
    rim_power = rim torque x spin (the spin drive's power), drawbar_power =
    net traction x forward speed, and the POWER_RATES: the rates of cumulative
    energies over each output interval, the first from the drive's start
    (marks0: time s and the energies J at the start)."""
    t = series["time"]
    dt = np.diff(t, prepend=marks0["time"])
    out = {"rim_power": series["rim_torque"] * series["spin"],
           "drawbar_power": series["net_traction"] * series["speed"]}
    with np.errstate(divide="ignore", invalid="ignore"):
        for name, (energy, sign) in POWER_RATES.items():
            e = series[energy]
            out[name] = sign * np.diff(e, prepend=marks0[energy]) / np.where(dt > 0, dt, np.nan)
    return out


def _mean(prev, cur, name):
    dt = cur[name][0] - prev[name][0]
    if dt <= 0:
        return np.zeros(3), 0.0
    return (cur[name][1] - prev[name][1]) / dt, (cur[name][2] - prev[name][2]) / dt


def _tire_contact_force(prev, cur):
    """Interval means between two ``integrals()`` snapshots: (force of all
    contacts on the tire (3,) N, snow-tire force (3,) N, tire-pavement force
    of the tire on the pavement (3,) N, snow-tire area m^2, tire-pavement area m^2)."""
    f_st, a_st = _mean(prev, cur, "snow_tire")          # snow on the tire
    f_tp, a_tp = _mean(prev, cur, "tire_pavement")      # tire on the pavement
    return f_st - f_tp, f_st, f_tp, a_st, a_tp


def _row(cfg, sim, tire, geo, radius, prev, cur) -> dict:
    c = tire.core
    f_on, f_st, f_tp, a_st, a_tp = _tire_contact_force(prev, cur)
    dtr = cur["rim_t"] - prev["rim_t"]
    react = (cur["rim_react"] - prev["rim_react"]) / dtr if dtr > 0 else np.zeros(6)
    net, fz = f_on[0], f_on[2]
    torque = react[4]
    gross = torque / radius
    e_t = tire.body.energies()
    e_s = sim.snow.energies()
    marks = _energy_marks(sim, tire, e_s)
    ce = {"friction": marks["contact_friction_dissipation"],
          "damping": marks["contact_damping_dissipation"],
          "stored": sum(h.core.energy.stored for h in sim.contacts.values())}
    v, om = c.rigid_velocity[0], c.rigid_velocity[4]
    speed2 = np.sum(np.asarray(sim.snow.velocities) ** 2, axis=1)   # (n,) m^2/s^2
    return {
        "time": sim.time, "net_traction": net, "gross_traction": gross,
        "motion_resistance": gross - net, "vertical_force": fz, "rim_torque": torque,
        "rim_reaction_x": react[0], "rim_reaction_z": react[2],
        "adhesion": net / fz if fz > 0 else math.nan,
        "gross_adhesion": gross / fz if fz > 0 else math.nan,
        "contact_area": a_st + a_tp, "sinkage": (geo["rim_z0"] - cfg.gap) - c.rigid_center[2],
        "rim_z": c.rigid_center[2], "speed": v, "spin": om,
        "slip": _slip(v, om, radius, cfg.slip_definition) if v > 0 and om > 0 else math.nan,
        "snow_force_x": f_st[0], "snow_force_z": f_st[2], "pavement_force_x": -f_tp[0],
        "pavement_force_z": -f_tp[2], "snow_contact_area": a_st, "pavement_contact_area": a_tp,
        "tire_kinetic_energy": e_t["kinetic"], "tire_internal_energy": e_t["internal"],
        "tire_hourglass_energy": e_t["hourglass"], "tire_external_work": e_t["external_work"],
        "snow_kinetic_energy": e_s["kinetic"], "snow_elastic_energy": e_s["elastic"],
        "snow_plastic_dissipation": e_s["plastic"], "snow_viscous_dissipation": e_s["viscous"],
        "snow_gravity_work": e_s["gravity_work"],
        "contact_friction_dissipation": ce["friction"],
        "contact_damping_dissipation": ce["damping"], "contact_stored_energy": ce["stored"],
        # the work of everything outside the tire + snow + contact system:
        # the rim supports (speed, spin, axle load, dashpot), gravity and the
        # inflation pressure on the tire, gravity on the snow
        # (+ the frozen particles' stresses on the active snow, with an
        # active domain; the kinetic energy removed by freezing is a sink)
        "external_work": (e_t["external_work"] - c.contact_work() + e_s["gravity_work"]
                          + e_s["frozen_boundary_work"]),
        "snow_frozen_kinetic": e_s["frozen_kinetic"],
        "tire_contact_work": marks["tire_contact_work"],
        "snow_frozen_boundary_work": e_s["frozen_boundary_work"],
        "frozen_particles": sim.snow.n_frozen,
        # the fastest snow particle at the record (a point value): the lugs
        # throw snow at a few m/s; one near the snow's sound speed is a
        # numerical jet (see run_drive's warning)
        "snow_max_speed": float(np.sqrt(np.max(speed2))) if sim.snow.n else 0.0,
        "front_end_speed": _front_end_speed(cfg, sim, geo, speed2),
        "energy_total": (e_t["kinetic"] + e_t["internal"] + e_t["hourglass"] + e_t["damping"]
                         + e_s["kinetic"] + e_s["elastic"] + e_s["plastic"] + e_s["viscous"]
                         + e_s["frozen_kinetic"]
                         + ce["friction"] + ce["damping"] + ce["stored"]),
    }


def _check_front_end(cfg, series, t_steady0, t_stop0, info) -> None:
    """info["front_end"]: the fastest snow near the bed's front end during the
    steady phase; warns where it moved faster than RUT_REST_SPEED there."""
    t, v = series["time"], series["front_end_speed"]
    steady = (t > t_steady0) & (t <= t_stop0 + 1e-12)
    k = int(np.argmax(np.where(steady, v, -1.0))) if np.any(steady) else None
    vmax = float(v[k]) if k is not None else 0.0
    info["front_end"] = {"max_speed_steady_m_s": vmax,
                         "time_s": float(t[k]) if k is not None else None,
                         "zone_m": FRONT_END_ZONE * cfg.spacing, "ahead_m": cfg.ahead_length(),
                         "reached": vmax > RUT_REST_SPEED}
    if vmax > RUT_REST_SPEED:
        warnings.warn(f"the snow pushed ahead of the tire reached the bed's front end during "
                      f"the steady phase (snow there at {vmax:.3g} m/s at t = {t[k]:.4g} s, "
                      f"with {cfg.ahead_length():.3g} m of bed ahead of the rim's end "
                      f"position): the steady figures may be affected; give DriveConfig.ahead "
                      f"more length (series['front_end_speed'])", stacklevel=3)


def _front_end_speed(cfg, sim, geo, speed2) -> float:
    """Fastest snow particle (m/s, a point value) within FRONT_END_ZONE
    spacings of the bed's front end: about zero until the snow pushed ahead
    of the tire arrives there.  speed2: (n,) squared particle speeds (m^2/s^2)."""
    x_end = geo["x0"] + geo["length"]
    near = np.asarray(sim.snow.positions)[:, 0] > x_end - FRONT_END_ZONE * cfg.spacing
    return float(np.sqrt(np.max(speed2[near]))) if np.any(near) else 0.0


def steady_window(cfg: DriveConfig, contact_length: float) -> tuple[float, float]:
    """(start, end) s of the steady window: from the transit of the front
    contact length ``contact_length`` (m) after the ramp (the patch then lies
    on snow the ramp did not touch) to the end of the steady phase (a
    run-out is never included); it starts no earlier than the
    last 70 % and no later than the last 50 % of the steady phase."""
    return _steady_window(_config(cfg), non_negative("contact_length", contact_length, "m"))


def _steady_window(cfg, contact_length):
    t0 = cfg.settle_time + cfg.ramp_time
    t1 = cfg.steady_end
    start = max(t0 + contact_length / cfg.speed, t1 - 0.7 * cfg.steady_time)
    return min(start, t1 - 0.5 * cfg.steady_time), t1


def contact_length_estimate(cfg: DriveConfig, unloaded_radius: float) -> float:
    """Contact length (m) the active domain is sized by: the half chord of
    the unloaded lug-tip circle (radius ``unloaded_radius`` m) cut at the
    depth of the snow plus the tire's deflection under the load on a rigid
    road, sqrt(2 R (depth + load / k)), k = 250 N/mm (the reduced tire's
    measured 253 N/mm at 4535 N; VALIDATION B5 band).  For the reduced
    default drive it gives 0.183 m against a measured extent of the loaded
    segments of 0.168 m (0.103 m ahead of the axle, 0.065 m behind); the
    drive reports the measured extent beside it (info["contact_extent_m"])."""
    return _contact_length(_config(cfg), positive("unloaded_radius", unloaded_radius, "m"))


def _contact_length(cfg, unloaded_radius):
    deflection = cfg.load / 250.0e3
    return math.sqrt(2.0 * unloaded_radius * (cfg.depth + deflection))


def active_window(cfg: DriveConfig, rim_x: float, unloaded_radius: float) -> tuple[float, float]:
    """(lo, hi) m along the track of the active snow with the rim centre at
    ``rim_x``: half a contact length plus ``active_margin`` contact lengths
    on either side (so at least ``active_margin`` lengths of snow beyond the
    patch's ends stay active), rounded outwards to whole particle spacings so
    that the window moves (and the pair lists are rebuilt) once per spacing
    travelled.  Needs cfg.active_margin (not None)."""
    cfg = _config(cfg)
    if cfg.active_margin is None:
        raise InputError("active_window needs cfg.active_margin (contact lengths), got None "
                         "(the active domain is off)")
    return _active_window(cfg, finite("rim_x", rim_x, "m"),
                          positive("unloaded_radius", unloaded_radius, "m"))


def _active_window(cfg, rim_x, unloaded_radius):
    lc = _contact_length(cfg, unloaded_radius)
    reach = (0.5 + cfg.active_margin) * lc
    dx = cfg.spacing
    return (math.floor((rim_x - reach) / dx) * dx, math.ceil((rim_x + reach) / dx) * dx)


def lug_period(cfg: DriveConfig, omega: float) -> float:
    """Time (s) between two lugs passing (15 pitches on the 600-12; the
    polished tire's body mesh has the same pitch structure).  omega: the rim's
    spin (rad/s), nonzero."""
    _config(cfg)
    omega = finite("omega", omega, "rad/s")
    if omega == 0.0:
        raise InputError("omega must be nonzero (rad/s): a still rim passes no lugs, got 0.0")
    return _lug_period(omega)


def _lug_period(omega):
    from .tire import paper_tread

    n = paper_tread("radial", 0.017).pitch_count
    return 2.0 * math.pi / (abs(omega) * n)


class _PlasticMap:
    """The snow's plastic work in the tire's frame over the steady window:
    per output interval, each particle's plastic-work increment (J, from
    SnowView.plastic_work) is binned at its position at the interval's end,
    relative to the rim centre.  The window is known only at the end (it
    follows the steady sinkage and whole lug passages), so every interval
    that may lie in it is kept (float32: 15 MB at paper scale)."""

    def __init__(self, cfg, geo, sim, t_stop0):
        self.snow = sim.snow
        dx, dz, dy = PLASTIC_MAP_BINS
        lo, hi = PLASTIC_MAP_REACH
        self.edges = {
            "along": np.linspace(lo, hi, int(round((hi - lo) / dx)) + 1),
            "height": np.arange(0.0, cfg.depth + PLASTIC_MAP_HEADROOM + 0.5 * dz, dz),
            "across": np.linspace(-0.5 * cfg.width, 0.5 * cfg.width,
                                  max(1, int(round(cfg.width / dy))) + 1)}
        self.z_floor = geo["z_bottom"]
        self.spacing = cfg.spacing
        # the steady window opens no earlier than 0.7 steady_time before the
        # steady phase ends (_steady_window); earlier intervals are never in it
        self.t_first = t_stop0 - 0.7 * cfg.steady_time - 1e-12
        self.t_stop0 = t_stop0
        self.w_prev = None
        self.kept = []            # (t0, t1, along-height J, along-across J, outside J)

    def add(self, t0: float, t1: float, rim_center) -> None:
        """Bin the increments of the interval (t0, t1] (s); rim_center: (3,) m."""
        w = np.array(self.snow.by_id("plastic_work"))
        if self.w_prev is None or t1 <= self.t_first or t0 >= self.t_stop0 + 1e-12:
            self.w_prev = w
            return
        dw = np.maximum(w - self.w_prev, 0.0)     # >= 0 per step; round-off only
        self.w_prev = w
        on = np.flatnonzero(dw > 0.0)
        x = self.snow.by_id("positions")[on]
        a = x[:, 0] - float(rim_center[0])
        h = x[:, 2] - self.z_floor
        e = self.edges
        # one set of particles for both maps: those inside the three ranges
        y = x[:, 1]
        inside = ((a >= e["along"][0]) & (a <= e["along"][-1]) & (h >= e["height"][0])
                  & (h <= e["height"][-1]) & (y >= e["across"][0]) & (y <= e["across"][-1]))
        a, h, y, wk = a[inside], h[inside], y[inside], dw[on][inside]
        ah = np.histogram2d(a, h, bins=(e["along"], e["height"]), weights=wk)[0]
        aa = np.histogram2d(a, y, bins=(e["along"], e["across"]), weights=wk)[0]
        outside = float(dw.sum() - wk.sum())
        self.kept.append((t0, t1, ah.astype(np.float32), aa.astype(np.float32), outside))

    def result(self, window, series, tread_width: float) -> dict:
        """The map over the output intervals lying wholly in ``window`` (s):
        plastic power per bin (W) and its shares (see DriveResult)."""
        w0, w1 = float(window[0]), float(window[1])
        parts = [k for k in self.kept if k[0] >= w0 - 1e-9 and k[1] <= w1 + 1e-9]
        if not parts:                  # no steady window (a NaN window keeps none)
            return {}
        e = self.edges
        t0 = min(p[0] for p in parts)
        t1 = max(p[1] for p in parts)
        span = t1 - t0
        ah = np.sum([p[2] for p in parts], axis=0, dtype=float) / span
        aa = np.sum([p[3] for p in parts], axis=0, dtype=float) / span
        outside = sum(p[4] for p in parts) / span
        total = float(ah.sum() + outside)
        t = series["time"]
        dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.0))
        m = (t - dt >= t0 - 1e-9) & (t <= t1 + 1e-9)
        series_power = float(np.sum(series["plastic_power"][m] * dt[m]) / np.sum(dt[m]))
        ac = 0.5 * (e["along"][1:] + e["along"][:-1])
        hc = 0.5 * (e["height"][1:] + e["height"][:-1])
        yc = 0.5 * (e["across"][1:] + e["across"][:-1])
        share = (lambda v: float(v) / total) if total > 0 else (lambda v: math.nan)
        return {
            "along_height": (ah, "W"), "along_across": (aa, "W"),
            "along_edges": (e["along"], "m"), "height_edges": (e["height"], "m"),
            "across_edges": (e["across"], "m"),
            "window": (t0, t1), "total_power_W": total, "outside_power_W": outside,
            "series_plastic_power_W": series_power,
            "shares": {
                "ahead_of_axle": share(ah[ac > 0.0].sum()),
                "behind_axle": share(ah[ac <= 0.0].sum()),
                "basal_layer": share(ah[:, hc < self.spacing].sum()),
                "under_tread": share(aa[:, np.abs(yc) < 0.5 * tread_width].sum()),
                "outside_bins": share(outside)},
            "basal_layer_height_m": self.spacing, "tread_width_m": tread_width}


def _steady_spin(series, t_steady0, t_end) -> tuple[np.ndarray, float]:
    """(mask of the steady records, their mean rim spin in rad/s; NaN if none)."""
    t = series["time"]
    steady = (t > t_steady0) & (t <= t_end + 1e-12)
    return steady, float(np.nanmean(series["spin"][steady])) if np.any(steady) else math.nan


def _steady(cfg, series, radius, t_steady0, t_end) -> dict:
    t = series["time"]
    dt = np.diff(t, prepend=t[0] - cfg.output_interval)
    steady, omega = _steady_spin(series, t_steady0, t_end)
    period = _lug_period(omega if np.any(steady) else 1.0)
    # front contact length: about sqrt(2 R delta) (the half chord of a wheel
    # sunk by delta), delta the steady sinkage
    sink = float(np.nanmean(series["sinkage"][steady]))
    lc = math.sqrt(2.0 * radius * max(sink, 1e-3))
    win = _steady_window(cfg, lc)
    out = {}
    for k in STEADY:
        out[k] = batch_means(t, series[k], win, period, dt=dt)
    for k, (num, den) in STEADY_RATIOS.items():
        if out[den].mean > 0.0:
            out[k] = ratio_means(t, series[num], series[den], win, period, dt=dt)
    return out


def _ground_pitch(cfg, series, t_steady0, t_stop0) -> float | None:
    """Distance (m) the rim travels per lug passage in the steady phase:
    the spacing of the lug marks along the rut (None without a steady spin)."""
    omega = _steady_spin(series, t_steady0, t_stop0)[1]
    return cfg.speed * _lug_period(omega) if omega > 0.0 else None


def rut_profile(sim, tire, cfg: DriveConfig, geo: dict, pitch: float | None = None) -> dict:
    """The rut after the tire passed: along the track centre (|y| below a
    quarter of the tread width), in bins of one spacing along x, from the
    bed's rear end to half a radius behind the axle:

    * surface_height (m): the RUT_SURFACE_PERCENTILE-th percentile of the
      particle heights in the bin plus half a layer (the top layer of a bed
      of >= 4 layers holds the top quarter of its particles; a percentile,
      unlike the highest particle, ignores the few particles the lugs throw
      up and that are still in flight), of the particles still attached to
      the snow: those above a vertical gap of more than RUT_DETACHED_GAP
      spacings are in flight, so a nearly cleared bin is not read from them;
    * rut_depth (m): the initial top minus that; negative where snow piled up
      (a bin the tire cleared of snow reads the bed floor, geo["z_bottom"]);
    * displacement_x (m): mean x displacement of the particles above the
      percentile height minus half a layer;
    * moving_fraction (-): the share of the bin's particles faster than
      RUT_REST_SPEED (snow still flowing when the run ended).

    mean_depth: the mean rut depth over the part the tire crossed in steady
    driving; moving_fraction_steady the same for the moving share.  With
    ``pitch`` (m, the distance the rim travels per lug passage: the lugs
    print one mark per pitch, so neighbouring bins are correlated), also
    mean_depth_se (m), the batch-means standard error of mean_depth over
    batches of whole pitches along the track (as the steady means batch
    whole lug periods in time), and mean_depth_batches; NaN and the batch
    count where the steady part holds fewer than two pitches.

    sim: the drive's Simulation (with snow), tire: its FETire, cfg: its
    DriveConfig, geo: build_drive's geometry dict (x0, z_top, unloaded_radius;
    z_bottom, the bed floor, defaults to z_top - depth)."""
    from .tire import FETire

    if pitch is not None:
        pitch = positive("pitch", pitch, "m")
    instance("sim", sim, Simulation)
    if sim.snow is None:
        raise InputError("sim must hold the snow (a Simulation with an SPH bed), got one "
                         "without snow")
    instance("tire", tire, FETire)
    cfg = _config(cfg)
    instance("geo", geo, dict, "dict")
    for k, check in (("x0", finite), ("z_top", finite), ("unloaded_radius", positive)):
        if k not in geo:
            raise InputError(f"geo must hold {k!r} (build_drive's geometry), got keys "
                             f"{sorted(geo)}")
        check(f"geo[{k!r}]", geo[k], "m")
    snow = sim.snow
    x = np.array(snow.positions)
    ref = getattr(sim, "_snow_x0", None)
    ids = np.asarray(snow.id)
    half_track = 0.25 * tire.mesh.construction.tread_width
    speed = np.linalg.norm(np.asarray(snow.velocities), axis=1)
    sel = np.abs(x[:, 1]) < half_track
    dz = cfg.depth / max(1, round(cfg.depth / cfg.spacing))
    rim_x = float(tire.core.rigid_center[0])
    x_hi = rim_x - 0.5 * geo["unloaded_radius"]
    edges = np.arange(geo["x0"], x_hi + cfg.spacing, cfg.spacing)
    if len(edges) < 2:
        return {"profile": {}, "mean_depth": math.nan}
    nb = len(edges) - 1
    b = np.digitize(x[sel, 0], edges) - 1
    ok = (b >= 0) & (b < nb)
    zsel, bb = x[sel, 2][ok], b[ok]
    moving = (speed[sel][ok] > RUT_REST_SPEED).astype(float)
    top = np.full(nb, np.nan)
    order = np.argsort(bb, kind="stable")
    starts = np.searchsorted(bb[order], np.arange(nb + 1))
    for k in range(nb):
        zk = np.sort(zsel[order[starts[k]:starts[k + 1]]])
        if zk.size:
            # particles detached from the snow (more than RUT_DETACHED_GAP
            # spacings above the particle below them) are in flight, not
            # the surface: a nearly cleared bin is not read from them
            gap = np.flatnonzero(np.diff(zk) > RUT_DETACHED_GAP * cfg.spacing)
            if gap.size:
                zk = zk[:gap[0] + 1]
            top[k] = np.percentile(zk, RUT_SURFACE_PERCENTILE)
    count = np.bincount(bb, minlength=nb)
    # a bin with no particle left is cleared down to the pavement: its
    # surface is the bed floor (and nothing in it moves)
    moving_fraction = np.where(count > 0, np.bincount(bb, moving, minlength=nb)
                               / np.maximum(count, 1), 0.0)
    floor = finite("geo['z_bottom']", geo.get("z_bottom", geo["z_top"] - cfg.depth), "m")
    surface = np.where(count > 0, top + 0.5 * dz, floor)
    depth = geo["z_top"] - surface
    disp = np.full(nb, np.nan)
    if ref is not None:
        ux = (x[:, 0] - np.asarray(ref)[ids][:, 0])[sel][ok]
        near_top = zsel >= top[bb] - 0.5 * dz
        s = np.bincount(bb[near_top], ux[near_top], minlength=nb)
        n = np.bincount(bb[near_top], minlength=nb)
        disp = np.where(n > 0, s / np.maximum(n, 1), np.nan)
    centres = 0.5 * (edges[:-1] + edges[1:])
    x_steady = cfg.speed * 0.5 * cfg.ramp_time
    m = (centres >= x_steady) & np.isfinite(depth)
    out = {"profile": {"x": (centres, "m"), "surface_height": (surface, "m"),
                       "rut_depth": (depth, "m"), "displacement_x": (disp, "m"),
                       "moving_fraction": (moving_fraction, "-")},
           "mean_depth": float(np.mean(depth[m])) if m.any() else math.nan,
           "moving_fraction_steady": float(np.mean(moving_fraction[m])) if m.any() else math.nan,
           "steady_from_x": x_steady}
    if pitch is not None:
        out.update(pitch_m=pitch, mean_depth_se=math.nan, mean_depth_batches=0)
        if m.any():
            # the bins' right edges play the samples' end times, the pitch the period
            bm = batch_means(edges[1:][m], depth[m], (edges[:-1][m][0], edges[1:][m][-1]),
                             pitch, dt=np.full(int(m.sum()), cfg.spacing))
            out.update(mean_depth_se=bm.se, mean_depth_batches=bm.n_batches)
    return out


def rut_trace(rut: dict, pitch: float) -> dict:
    """The trace of the steady part of a rut profile (``DriveResult.rut``), as
    the paper reads its Fig. 12: the largest difference between elevation and
    depression of the snow surface along the track centre (m; the paper finds
    it at most about the tread height), and the wavelength (m) at which the
    surface varies most, to read against the lug pitch ``pitch`` (m; the lugs
    print one mark per pitch).  Returns {"peak_to_trough", "dominant_wavelength",
    "pitch", "pitch_amplitude" (m, the surface's Fourier amplitude at the
    pitch), "n_bins"}."""
    instance("rut", rut, dict, "dict (DriveResult.rut)")
    pitch = positive("pitch", pitch, "m")
    prof = rut.get("profile", {})
    instance("rut['profile']", prof, dict, "dict")
    if prof:
        for k in ("x", "surface_height"):
            v = prof.get(k)
            if not (isinstance(v, tuple) and len(v) == 2):
                raise InputError(f"rut['profile'][{k!r}] must be (array, unit), got {_short(v)}")
        xs = finite_array("rut['profile']['x']", prof["x"][0], shape=(None,), unit="m")
        zs = np.asarray(prof["surface_height"][0])
        if zs.shape != xs.shape:
            raise InputError(f"rut['profile']['surface_height'] must have the shape of x "
                             f"{xs.shape}, got shape {zs.shape}")
    if not prof:
        return {"peak_to_trough": math.nan, "dominant_wavelength": math.nan, "pitch": pitch,
                "pitch_amplitude": math.nan, "n_bins": 0}
    x, z = prof["x"][0], prof["surface_height"][0]
    keep = (x >= rut.get("steady_from_x", -np.inf)) & np.isfinite(z)
    x, z = x[keep], z[keep]
    if len(x) < 4:
        return {"peak_to_trough": math.nan, "dominant_wavelength": math.nan, "pitch": pitch,
                "pitch_amplitude": math.nan, "n_bins": int(len(x))}
    dz = z - z.mean()
    dx = float(np.median(np.diff(x)))
    spec = np.abs(np.fft.rfft(dz)) * 2.0 / len(dz)
    freq = np.fft.rfftfreq(len(dz), dx)
    k = 1 + int(np.argmax(spec[1:])) if len(spec) > 1 else 0
    # amplitude at the pitch: projection on the pitch's sine and cosine
    w = 2.0 * np.pi / pitch
    amp = float(np.hypot(*(2.0 / len(dz) * np.array([np.sum(dz * np.cos(w * x)),
                                                        np.sum(dz * np.sin(w * x))]))))
    return {"peak_to_trough": float(z.max() - z.min()),
            "dominant_wavelength": float(1.0 / freq[k]) if k > 0 else math.nan,
            "pitch": pitch, "pitch_amplitude": amp, "n_bins": int(len(x))}


def _info(cfg, sim, tire, geo, radius, rr, t_wall, t_setup, t_out, steady) -> dict:
    clocks = sim.clock_report()
    c = tire.core
    body_time = {n: clocks[n]["wall_time_s"] for n in sim.bodies}
    contact_time = {n: clocks[n]["wall_time_s"] for n in sim.contacts if n in clocks}
    fz = steady["vertical_force"].mean
    info = {
        "radius": radius, "radius_kind": cfg.radius if isinstance(cfg.radius, str) else "given",
        "unloaded_radius": geo["unloaded_radius"],
        "rolling_radius_run": rr, "tire_weight_N": _tire_weight(tire, cfg),
        "axle_load_N": cfg.load - _tire_weight(tire, cfg),
        "omega_rad_s": _spin(cfg, cfg.speed, radius) if cfg.slip is not None else None,
        "steps": {n: int(clocks[n]["steps"]) for n in sim.bodies},
        "dt_s": {n: float(clocks[n]["dt_s"]) for n in sim.bodies},
        "ratio": {n: int(clocks[n]["ratio"]) for n in sim.bodies},
        "wall_time_s": _time.perf_counter() - t_wall, "setup_time_s": t_setup,
        "time_split_s": {"sph": body_time.get("snow", 0.0), "fe": body_time.get("tire", 0.0),
                         "contact": float(sum(contact_time.values())), "output": t_out},
        "contact_time_s": contact_time,
        "particles": int(sim.snow.n), "elements": int(c.n_elements),
        "added_mass_kg": float(c.added_mass), "tire_mass_kg": float(c.physical_mass),
        "vertical_balance": {
            "vertical_force_N": fz, "load_N": cfg.load,
            "rim_support_plus_weight_N": -steady["rim_reaction_z"].mean + _tire_weight(tire, cfg),
        },
        "bed": {k: geo[k] for k in ("x0", "length", "z_top", "z_bottom")},
        "drucker_unstable_elements": tire.drucker_report(),
        "max_snow_penetration_m": {n: float(h.core.max_penetration)
                                   for n, h in sim.contacts.items()},
    }
    # pass-through checks at the end: particle centres below the pavement by
    # more than half a layer, or behind the tire surface by more than their
    # contact thickness
    z = np.asarray(sim.snow.positions)[:, 2]
    dz = cfg.depth / max(1, round(cfg.depth / cfg.spacing))
    info["particles_below_pavement"] = int(np.sum(z < geo["z_bottom"] - 0.5 * dz))
    # snow thrown up: the highest particle above the initial surface, and the
    # particles still faster than the rest speed at the end
    speed = np.linalg.norm(np.asarray(sim.snow.velocities), axis=1)
    info["highest_particle_above_surface_m"] = float(z.max() - geo["z_top"])
    info["particles_in_flight"] = int(np.sum(speed > RUT_REST_SPEED))
    st = sim.contacts["snow_tire"].core
    n_in, deepest, _, _ = st.overlap(st.params.law.contact_distance)
    info["particles_inside_tire"] = int(n_in)
    # measured contact extent along the track: the tire segments that carry
    # snow-tire normal force at the last evaluation (centroids)
    fseg = np.asarray(st.segment_force)
    quads = np.asarray(st.quads)
    loaded = quads[fseg > 0.0]
    if len(loaded):
        cx = np.asarray(c.x)[loaded][:, :, 0].mean(axis=1)
        info["contact_extent_m"] = float(cx.max() - cx.min())
        info["contact_extent_behind_axle_m"] = float(c.rigid_center[0] - cx.min())
        info["contact_extent_ahead_of_axle_m"] = float(cx.max() - c.rigid_center[0])
    else:
        info["contact_extent_m"] = 0.0
    info["deepest_inside_tire_m"] = float(deepest)
    return info


__all__ = ["DriveConfig", "DriveResult", "run_drive", "build_drive", "rolling_radius",
           "inflated_positions", "slip_ratio", "rut_profile", "steady_window", "lug_period",
           "fit_zero_torque_sweep",
           "active_window", "contact_length_estimate", "rut_trace",
           "SERIES_UNITS", "STEADY", "STEADY_RATIOS", "STEADY_UNITS", "TREADS", "SLIP_DEFINITIONS"]
