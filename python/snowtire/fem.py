"""Explicit FE tire pieces: Yeoh rubber, orthotropic cords, the hex8 FE body.

Materials (paper Tables 2 and 3, from its ref. [37]; SI units):

* ``YeohMaterial``: W = C10 x + C20 x^2 + C30 x^3 + K/2 (J - 1)^2, x = I1bar - 3.
  Table 2 gives D = 0 (incompressible); an explicit code needs a finite bulk
  modulus K.  Default K = 20 mu, mu = 2 C10 (nu ~ 0.475, the Abaqus/Explicit
  default for an incompressible input; ../shared/NUMERICS.md): the rubber step
  stays near the SPH step.  ``bulk_ratio`` (K/mu) is exposed; A3 convergence
  with K/mu is measured in tests/test_fem_materials.py.
* Table 2's belt (7530 kg/m^3) and carcass (3850 kg/m^3) rubber densities are
  far above rubber's 1100-1200: they look like rubber + cord homogenised.
  Those presets carry ``homogenised=True``; when cords are modelled as their
  own orthotropic layer (Table 3), do not count the cord mass twice (issue 3).
* ``OrthotropicMaterial``: Table 3 belt / cord_ply / bead.  V_ba, V_ca, V_cb
  are read as LS-DYNA's minor ratios (PRBA, PRCA, PRCB), so the major ratio is
  nu_ab = nu_ba E_a / E_b (0.375 for the belt).  Large-strain form:
  Saint Venant-Kirchhoff in the fibre frame fixed in the reference
  configuration (S = C:E, Green-Lagrange E), which is the linear orthotropic
  law at small strain and rotates exactly with the material.
* Drucker stability (``drucker_unstable``): Table 2's bead rubber loses it in
  uniaxial loading near lambda 0.87-0.91 and 1.10-1.14 (computed, see the
  test); every preset is checked by ``check_presets``.

The body: ``FEBody`` (8-node hexahedra, VTK node order; one-point mean-strain
integration, assumed-strain hourglass control by default (Flanagan-Belytschko
stiffness form selectable), lumped mass, central differences in the shared
``Stepper``; follower pressure, a rigid node group, per-DOF constraints, mass
damping and DT2MS mass scaling).  cpp/include/snowtire/fem/fe_body.hpp
documents the element, its hourglass forms and its stable-step bound.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from . import _core
from ._validate import InputError, finite_array, non_negative, positive

MPA = 1.0e6

# Table 2: density (kg/m^3), C10, C20, C30 (MPa); D = 0 in the paper.
YEOH_TABLE2 = {
    "tread": (1130.0, 2.37, -9.87, 43.66),
    "belt_rubber": (7530.0, 5.65, -35.12, 145.76),
    "carcass_rubber": (3850.0, 3.67, -14.73, 77.87),
    "inner_liner": (1140.0, 2.13, -14.91, 67.67),
    "sidewall": (1080.0, 2.26, -10.00, 45.30),
    "apex": (1150.0, 2.15, -7.84, 33.91),
    "bead_filler": (1170.0, 4.76, -12.97, 65.78),
    "bead_rubber": (1230.0, 4.55, -39.05, 179.76),
}
HOMOGENISED = {"belt_rubber", "carcass_rubber"}

# Table 3: density, E_a, E_b, E_c (MPa), nu_ba, nu_ca, nu_cb, G_ab, G_bc, G_ca (MPa)
ORTHO_TABLE3 = {
    "belt": (4990.0, 80641.06, 57.49, 57.49, 2.67e-4, 2.67e-4, 0.49, 13.99, 19.29, 13.99),
    "cord_ply": (1140.0, 22002.34, 24.27, 24.27, 4.49e-4, 4.49e-4, 0.49, 6.01, 8.14, 6.01),
    "bead": (7800.0, 149403.06, 281.65, 281.65, 6.26e-4, 6.26e-4, 0.49, 64.96, 94.51, 64.96),
}

_MODES = {"uniaxial": 0, "equibiaxial": 1, "pure_shear": 2}


@dataclass(frozen=True)
class YeohMaterial:
    """Yeoh rubber (SI: Pa, kg/m^3).  bulk_modulus None -> bulk_ratio * 2 C10."""

    c10: float
    c20: float = 0.0
    c30: float = 0.0
    density: float = 1130.0
    bulk_ratio: float = 20.0
    bulk_modulus: float | None = None
    name: str = "yeoh"
    homogenised: bool = False

    def __post_init__(self):
        positive("c10", self.c10, "Pa")
        for n in ("c20", "c30"):
            if not np.isfinite(getattr(self, n)):
                raise InputError(f"{n} must be finite, got {getattr(self, n)!r}")
        positive("density", self.density, "kg/m^3")
        positive("bulk_ratio", self.bulk_ratio)
        if self.bulk_modulus is not None:
            positive("bulk_modulus", self.bulk_modulus, "Pa")

    @classmethod
    def preset(cls, name: str, bulk_ratio: float = 20.0) -> YeohMaterial:
        """Table 2 compound: tread, belt_rubber, carcass_rubber, inner_liner,
        sidewall, apex, bead_filler, bead_rubber."""
        if name not in YEOH_TABLE2:
            raise InputError(f"unknown Yeoh preset {name!r}; known: {sorted(YEOH_TABLE2)}")
        rho, c10, c20, c30 = YEOH_TABLE2[name]
        return cls(c10 * MPA, c20 * MPA, c30 * MPA, rho, bulk_ratio, None, name,
                   name in HOMOGENISED)

    @property
    def shear_modulus(self) -> float:
        return 2.0 * self.c10

    @property
    def bulk(self) -> float:
        if self.bulk_modulus is not None:
            return self.bulk_modulus
        return self.bulk_ratio * self.shear_modulus

    def to_core(self):
        return _core.Yeoh(self.c10, self.c20, self.c30, self.bulk, self.density)

    def incompressible_stress(self, mode: str, stretch) -> np.ndarray:
        """VALIDATION A3 closed form (true stress, Pa)."""
        m = self.to_core()
        k = _mode(mode)
        return np.array([m.incompressible_stress(k, float(s)) for s in np.atleast_1d(stretch)])


@dataclass(frozen=True)
class OrthotropicMaterial:
    """Orthotropic cord layer (SI).  nu_ba, nu_ca, nu_cb: LS-DYNA minor ratios."""

    ea: float
    eb: float
    ec: float
    nu_ba: float
    nu_ca: float
    nu_cb: float
    gab: float
    gbc: float
    gca: float
    density: float
    name: str = "orthotropic"

    def __post_init__(self):
        for n in ("ea", "eb", "ec", "gab", "gbc", "gca"):
            positive(n, getattr(self, n), "Pa")
        for n in ("nu_ba", "nu_ca", "nu_cb"):
            v = getattr(self, n)
            if not np.isfinite(v) or abs(v) >= 1.0:
                raise InputError(f"{n} must lie in (-1, 1), got {v!r}")
        positive("density", self.density, "kg/m^3")

    @classmethod
    def preset(cls, name: str) -> OrthotropicMaterial:
        """Table 3: belt, cord_ply, bead."""
        if name not in ORTHO_TABLE3:
            raise InputError(f"unknown orthotropic preset {name!r}; known: {sorted(ORTHO_TABLE3)}")
        rho, ea, eb, ec, nba, nca, ncb, gab, gbc, gca = ORTHO_TABLE3[name]
        return cls(ea * MPA, eb * MPA, ec * MPA, nba, nca, ncb, gab * MPA, gbc * MPA, gca * MPA,
                   rho, name)

    @property
    def nu_ab(self) -> float:
        return self.nu_ba * self.ea / self.eb

    def compliance(self) -> np.ndarray:
        """6x6 local compliance (a, b, c, ab, bc, ca; engineering shear), 1/Pa."""
        S = np.zeros((6, 6))
        S[0, 0], S[1, 1], S[2, 2] = 1 / self.ea, 1 / self.eb, 1 / self.ec
        S[0, 1] = S[1, 0] = -self.nu_ba / self.eb
        S[0, 2] = S[2, 0] = -self.nu_ca / self.ec
        S[1, 2] = S[2, 1] = -self.nu_cb / self.ec
        S[3, 3], S[4, 4], S[5, 5] = 1 / self.gab, 1 / self.gbc, 1 / self.gca
        return S

    def to_core(self):
        try:
            return _core.Orthotropic(self.ea, self.eb, self.ec, self.nu_ba, self.nu_ca, self.nu_cb,
                                     self.gab, self.gbc, self.gca, self.density)
        except ValueError as e:
            raise InputError(str(e)) from None


def _mode(mode: str) -> int:
    if mode not in _MODES:
        raise InputError(f"mode must be one of {sorted(_MODES)}, got {mode!r}")
    return _MODES[mode]


def _core_material(m):
    if isinstance(m, (YeohMaterial, OrthotropicMaterial)):
        return m.to_core()
    if isinstance(m, _core.FEMaterial):
        return m
    raise InputError("material must be a YeohMaterial or OrthotropicMaterial, "
                     f"got {type(m).__name__}")


def cauchy_stress(material, F, fibre=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Cauchy stress (Pa, 3x3) of a homogeneous deformation gradient F."""
    F = np.asarray(F, dtype=float)
    if F.shape != (3, 3) or not np.all(np.isfinite(F)):
        raise InputError(f"F must be a finite 3x3 matrix, got shape {F.shape}")
    if np.linalg.det(F) <= 0.0:
        raise InputError(f"F must have det(F) > 0, got {np.linalg.det(F)!r}")
    return _core_material(material).cauchy(F, np.asarray(fibre, dtype=float))


def drucker_unstable(material: YeohMaterial, mode: str = "uniaxial",
                     stretch_range=(0.5, 3.0), n: int = 5001) -> list[tuple[float, float]]:
    """Stretch intervals where the incompressible Yeoh response in ``mode``
    violates Drucker stability (d sigma / d lambda <= 0); ends refined by root finding."""
    k = _mode(mode)
    m = material.to_core()
    lo = positive("stretch_range[0]", stretch_range[0])
    hi = positive("stretch_range[1]", stretch_range[1])
    lam = np.linspace(lo, hi, int(n))
    s = np.array([m.incompressible_slope(k, float(x)) for x in lam])
    bad = s <= 0.0
    out = []
    i = 0
    while i < len(lam):
        if not bad[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(lam) and bad[j + 1]:
            j += 1
        def f(x):
            return m.incompressible_slope(k, x)
        a = lam[i] if i == 0 else brentq(f, lam[i - 1], lam[i])
        b = lam[j] if j == len(lam) - 1 else brentq(f, lam[j], lam[j + 1])
        out.append((float(a), float(b)))
        i = j + 1
    return out


def check_presets(stretch_range=(0.5, 3.0)) -> dict:
    """{preset: {mode: unstable intervals}} for every Table 2 compound."""
    return {name: {mode: drucker_unstable(YeohMaterial.preset(name), mode, stretch_range)
                   for mode in _MODES} for name in YEOH_TABLE2}


#: hourglass forms and their default coefficients
HOURGLASS_FORMS = {"assumed_strain": 1.0, "flanagan_belytschko": 0.1}


@dataclass(frozen=True)
class FESettings:
    """Settings of an FE body (SI).

    hourglass_form: "assumed_strain" (default: co-rotated, per mode and
        direction, the bending energy of a rectangular element without the
        parasitic shear, after Belytschko & Bindeman 1993; a layer one element
        thick bends right) or "flanagan_belytschko" (isotropic stiffness
        k = kappa G V0 sum|g|^2 / 8, which over-stiffens thin elements in
        bending by ~(length/thickness)^2).  cpp/include/snowtire/fem/fe_body.hpp.
    hourglass_coefficient: kappa; None = 1.0 for assumed_strain (exact
        rectangular bending) and 0.1 for flanagan_belytschko (LS-DYNA's QM
        default for its stiffness forms).
    dt_safety: multiplies the element eigenvalue bound (0.9, LS-DYNA's TSSFAC).
    gravity: (3,) m/s^2.
    mass_damping: alpha (1/s) of the nodal damping force -alpha m v; 0 for
        dynamics; quasi-static rigs use about twice the lowest angular
        frequency of interest (critical damping of that mode).  The dissipated
        energy is reported (``damping_energy``).
    mass_scaling_dt: LS-DYNA DT2MS < 0 semantics (s): elements whose stable
        step is below it get density added to reach it; 0 = off.  The added
        mass is reported (``added_mass``); use it for quasi-static rigs, not
        for dynamics whose inertia matters.
    vectorised: run the batched element kernel (8 elements at a time, SIMD
        across elements, the CPU's AVX-512/AVX2 chosen at load time) where it
        applies: Yeoh and orthotropic materials with the assumed-strain form.
        False forces the scalar loop (same results to round-off); the
        Flanagan-Belytschko form always uses it.
    """

    hourglass_coefficient: float | None = None
    dt_safety: float = 0.9
    gravity: tuple = (0.0, 0.0, 0.0)
    mass_damping: float = 0.0
    mass_scaling_dt: float = 0.0
    hourglass_form: str = "assumed_strain"
    vectorised: bool = True

    def __post_init__(self):
        if self.hourglass_form not in HOURGLASS_FORMS:
            raise InputError(f"hourglass_form must be one of {sorted(HOURGLASS_FORMS)}, "
                             f"got {self.hourglass_form!r}")
        if self.hourglass_coefficient is None:
            object.__setattr__(self, "hourglass_coefficient",
                               HOURGLASS_FORMS[self.hourglass_form])
        non_negative("hourglass_coefficient", self.hourglass_coefficient)
        positive("dt_safety", self.dt_safety)
        non_negative("mass_damping", self.mass_damping, "1/s")
        non_negative("mass_scaling_dt", self.mass_scaling_dt, "s")
        g = finite_array("gravity", self.gravity)
        if g.shape != (3,):
            raise InputError(f"gravity must have 3 components, got shape {g.shape}")


class FEBody:
    """FE body from nodes (N,3), hexes (E,8, VTK order), material index (E,),
    fibre (E,3) and a list of materials.

    Run it in a ``snowtire.Simulation`` (``sim.add_fe_body(body, name)``).  Its
    state is read through ``view`` (``snowtire.views.FEView``: positions,
    velocities, forces, external_forces, masses, stress, jacobian, ...,
    zero-copy numpy views in SI units) and ``energies()``; loads and
    constraints are set with ``prescribe``, ``set_pressure`` and ``set_rigid``.
    ``core`` is the C++ body (low-level access, e.g. in tests)."""

    def __init__(self, nodes, hexes, material_index, materials, fibre=None,
                 settings: FESettings | None = None):
        nodes = finite_array("nodes", nodes, (3,))
        hexes = np.asarray(hexes)
        if hexes.ndim != 2 or hexes.shape[1] != 8:
            raise InputError(f"hexes must have shape (E, 8), got {hexes.shape}")
        hexes = hexes.astype(np.int64)
        mi = np.asarray(material_index, dtype=np.int64).reshape(-1)
        if mi.shape[0] != hexes.shape[0]:
            raise InputError(f"material_index must have {hexes.shape[0]} entries, "
                             f"got {mi.shape[0]}")
        if mi.size and (mi.min() < 0 or mi.max() >= len(materials)):
            raise InputError(f"material_index values must lie in [0, {len(materials)}), "
                             f"got range [{mi.min()}, {mi.max()}]")
        if fibre is None:
            fibre = np.tile([1.0, 0.0, 0.0], (hexes.shape[0], 1))
        fibre = finite_array("fibre", fibre, (3,))
        self.materials = list(materials)
        self.material_index = mi
        self.hexes = hexes
        self.settings = settings or FESettings()
        p = _core.FEParams()
        p.hourglass_coefficient = self.settings.hourglass_coefficient
        p.hourglass_form = getattr(_core.HourglassForm, self.settings.hourglass_form)
        p.dt_safety = self.settings.dt_safety
        p.gravity = list(self.settings.gravity)
        p.mass_damping = self.settings.mass_damping
        p.mass_scaling_dt = self.settings.mass_scaling_dt
        p.vectorised = bool(self.settings.vectorised)
        try:
            self.core = _core.FEBody(nodes, hexes, mi.astype(np.int32), fibre,
                                     [_core_material(m) for m in self.materials], p)
        except ValueError as e:
            raise InputError(str(e)) from None

    @property
    def view(self):
        """Documented numpy views of the nodes and elements (``snowtire.views.FEView``)."""
        from .views import FEView
        return FEView(self.core)

    def boundary_faces(self) -> np.ndarray:
        """(F, 4) faces used by exactly one hex, outward ordered (node ids)."""
        from .tire.mesh import boundary_faces
        return boundary_faces(self.hexes)

    def face_elements(self, faces) -> np.ndarray:
        """(F,) the element that owns each boundary face (node ids (F, 4))."""
        from .tire.mesh import HEX_FACES
        allf = np.sort(self.hexes[:, HEX_FACES].reshape(-1, 4), axis=1)
        key = {tuple(r): k // 6 for k, r in enumerate(allf)}
        return np.array([key[tuple(r)] for r in np.sort(np.asarray(faces), axis=1)], dtype=np.int64)

    def bulk_moduli(self) -> np.ndarray:
        """(E,) small-strain bulk modulus of each element's material (Pa)."""
        k = []
        for m in self.materials:
            if isinstance(m, YeohMaterial):
                k.append(m.bulk)
            elif isinstance(m, OrthotropicMaterial):
                k.append(1.0 / float(np.sum(m.compliance()[:3, :3])))
            else:
                k.append(np.nan)
        return np.asarray(k)[self.material_index]

    def evaluate(self) -> None:
        """Evaluate the nodal forces, element stresses and energies at the current
        positions without stepping (pressure at t = 0); read them from ``view``."""
        self.core.evaluate()

    def stable_dt(self) -> float:
        """The body's stable time step at its current state (s), mass scaling included."""
        return self.core.stable_dt()

    def energies(self) -> dict:
        """Energies (J): kinetic, internal (strain), hourglass, damping (dissipated
        by mass damping) and external_work (all non-internal forces and the
        constraint reactions).  Balance: kinetic + internal + hourglass +
        damping = external_work."""
        c = self.core
        return {"kinetic": c.kinetic_energy(), "internal": c.internal_energy(),
                "hourglass": c.hourglass_energy(), "damping": c.damping_energy(),
                "external_work": c.external_work()}

    def prescribe(self, nodes, velocity=(0.0, 0.0, 0.0), dofs=(True, True, True)) -> None:
        """Prescribe the velocity (m/s; (3,) or (len(nodes), 3)) of the DOFs
        flagged in ``dofs`` (x, y, z) of ``nodes``."""
        nodes = self._node_ids("nodes", nodes)
        vel = finite_array("velocity", velocity).reshape(-1)
        try:
            self.core.set_prescribed(nodes, vel, [bool(d) for d in dofs])
        except ValueError as e:
            raise InputError(str(e)) from None

    def set_pressure(self, faces, pressure: float, ramp_time: float = 0.0,
                     start_time: float = 0.0) -> None:
        """Follower pressure (Pa, >= 0) on ``faces`` ((F, 4) node ids, right-hand
        normal out of the body), ramped smoothly from 0 at ``start_time`` to
        ``pressure`` at ``start_time + ramp_time`` (s)."""
        faces = np.asarray(faces)
        if faces.ndim != 2 or faces.shape[1] != 4:
            raise InputError(f"faces must have shape (F, 4), got {faces.shape}")
        p = float(pressure)
        if not np.isfinite(p) or p < 0.0:
            raise InputError(f"pressure must be a finite gauge pressure >= 0 Pa, got {pressure!r}")
        non_negative("ramp_time", ramp_time, "s")
        try:
            self.core.set_pressure_faces(faces.astype(np.int64))
            self.core.set_pressure(p, float(start_time), float(ramp_time))
        except ValueError as e:
            raise InputError(str(e)) from None

    def set_rigid(self, nodes, center=(0.0, 0.0, 0.0), extra_mass: float = 0.0,
                  extra_inertia=(0.0, 0.0, 0.0)) -> None:
        """Make ``nodes`` one rigid body (the rim) about ``center`` (m), with the
        rim's own mass (kg) and world-axis inertia (kg m^2) added.  Its six DOFs
        (x, y, z, rx, ry, rz) start prescribed at zero velocity; change them
        with ``rigid_prescribed``, ``rigid_velocity`` and ``rigid_load``."""
        nodes = self._node_ids("nodes", nodes)
        c = finite_array("center", center).reshape(-1)
        inertia = finite_array("extra_inertia", extra_inertia).reshape(-1)
        if c.shape != (3,) or inertia.shape != (3,):
            raise InputError("center and extra_inertia must have 3 components")
        non_negative("extra_mass", extra_mass, "kg")
        try:
            self.core.set_rigid(nodes, float(extra_mass), inertia.tolist(), c.tolist())
        except ValueError as e:
            raise InputError(str(e)) from None

    def _node_ids(self, name, nodes) -> np.ndarray:
        ids = np.asarray(nodes).reshape(-1)
        if ids.size and not np.issubdtype(ids.dtype, np.integer):
            raise InputError(f"{name} must be integer node ids, got dtype {ids.dtype}")
        ids = ids.astype(np.int64)
        n = self.core.n_nodes
        if ids.size and (ids.min() < 0 or ids.max() >= n):
            raise InputError(f"{name} must lie in [0, {n}), got range [{ids.min()}, {ids.max()}]")
        return ids


#: tire-mesh material names (snowtire.tire.REGION_MATERIAL) -> presets
MESH_MATERIAL_PRESET = {
    "tread_rubber": ("yeoh", "tread"), "belt_rubber": ("yeoh", "belt_rubber"),
    "carcass_rubber": ("yeoh", "carcass_rubber"), "inner_liner_rubber": ("yeoh", "inner_liner"),
    "sidewall_rubber": ("yeoh", "sidewall"), "apex_rubber": ("yeoh", "apex"),
    "bead_filler_rubber": ("yeoh", "bead_filler"), "bead_rubber": ("yeoh", "bead_rubber"),
    "belt_layer": ("ortho", "belt"), "cord_ply_layer": ("ortho", "cord_ply"),
    "bead": ("ortho", "bead"),
}


#: density (kg/m^3) of the rubber around explicit cord layers: the mean of
#: Table 2's six plain compounds (tread, inner liner, sidewall, apex, bead
#: filler, bead rubber: 1130-1230, mean 1150).  Table 2's belt (7530) and
#: carcass (3850) densities include the cords; with the cords meshed as
#: their own Table 3 layers, using them again would count the cord mass twice.
SKIM_RUBBER_DENSITY = 1150.0


def materials_for_mesh(material_names, bulk_ratio: float = 20.0,
                       homogenised_density: bool = False):
    """(material_index (E,), materials) for per-element mesh material names
    (``TireMesh.material``).

    Cord representation: the belts, carcass ply and bead bundle are their own
    solid hex layers (one element through each gauge) with Table 3's
    orthotropic constants and densities, the fibre direction per element.
    The direction-aware element bound keeps their step near the in-plane
    size (about 1 us, measured in ``benchmarks/fem_step.py``) where a
    thickness-based estimate would give ~10x less.  The rubber around them
    (belt and carcass "rubber" regions) keeps Table 2's Yeoh constants but
    takes ``SKIM_RUBBER_DENSITY`` so that cord mass is not counted twice;
    ``homogenised_density=True`` restores Table 2's densities (only right for a
    mesh without separate cord layers).
    """
    names = list(dict.fromkeys(np.asarray(material_names).tolist()))
    mats = []
    for n in names:
        if n not in MESH_MATERIAL_PRESET:
            raise InputError(f"no preset for mesh material {n!r}; "
                             f"known: {sorted(MESH_MATERIAL_PRESET)}")
        kind, preset = MESH_MATERIAL_PRESET[n]
        if kind == "yeoh":
            m = YeohMaterial.preset(preset, bulk_ratio)
            if m.homogenised and not homogenised_density:
                m = replace(m, density=SKIM_RUBBER_DENSITY, homogenised=False)
            mats.append(m)
        else:
            mats.append(OrthotropicMaterial.preset(preset))
    lookup = {n: i for i, n in enumerate(names)}
    return np.array([lookup[n] for n in np.asarray(material_names).tolist()], dtype=np.int64), mats
